//! The handle axes of the basicentric coordinate system (ISO 5349-1, ISO 10068).

use std::fmt;
use std::str::FromStr;

/// A handle axis of the basicentric coordinate system (ISO 5349-1, ISO 10068).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Axis {
    /// x_h: through the palm, back of the hand to palm.
    X,
    /// y_h: along the handle.
    Y,
    /// z_h: along the third metacarpal; in the standard grip posture, along the forearm's line
    /// (the seed's bent-arm model's axis).
    Z,
}

impl Axis {
    /// The three axes in report order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// `x_h`, `y_h` or `z_h`.
    pub fn as_str(self) -> &'static str {
        match self {
            Axis::X => "x_h",
            Axis::Y => "y_h",
            Axis::Z => "z_h",
        }
    }

    /// `x`, `y` or `z`.
    pub fn letter(self) -> &'static str {
        &self.as_str()[..1]
    }

    /// 0, 1, 2 for x, y, z.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Axis, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" | "x_h" | "xh" => Ok(Axis::X),
            "y" | "y_h" | "yh" => Ok(Axis::Y),
            "z" | "z_h" | "zh" => Ok(Axis::Z),
            _ => Err(format!(
                "unknown axis '{s}': give x, y or z (x_h, y_h, z_h)"
            )),
        }
    }
}
