//! Daily vibration exposure: vibration total value, A(8), HSE points, time to the action and
//! limit values, and the ISO 5349-1 Annex C blanching estimate.
//!
//! Sources: ISO 5349-1:2001 clauses 4–5 and Annex C; ISO 5349-2:2001 Annex E; Directive
//! 2002/44/EC Art. 3; HSE INDG175 / L140 (exposure points).

use crate::IsoError;

/// Exposure action value (EAV), A(8) in m/s² (Directive 2002/44/EC Art. 3.1(b)).
pub const EAV: f64 = 2.5;
/// Exposure limit value (ELV), A(8) in m/s² (Directive 2002/44/EC Art. 3.1(a)).
pub const ELV: f64 = 5.0;
/// Reference duration T0 of A(8), hours (ISO 5349-1 clause 5.2).
pub const T0_H: f64 = 8.0;

/// Vibration total value a_hv = √(a_hwx² + a_hwy² + a_hwz²), m/s² (ISO 5349-1 eq. 1).
///
/// Inputs are the W_h-weighted r.m.s. accelerations of the three axes, m/s².
pub fn vibration_total_value(a_hwx: f64, a_hwy: f64, a_hwz: f64) -> f64 {
    (a_hwx * a_hwx + a_hwy * a_hwy + a_hwz * a_hwz).sqrt()
}

/// Partial daily exposure A_i(8) = a_hv·√(T_i/T0), m/s² (ISO 5349-1 eq. 2 / ISO 5349-2 eq. 2).
///
/// `a_hv` in m/s², `duration_h` in hours. E.g. 7.4 m/s² for 2.5 h gives 4.14 m/s².
pub fn partial_exposure(a_hv: f64, duration_h: f64) -> f64 {
    a_hv * (duration_h / T0_H).sqrt()
}

/// Daily exposure A(8) = √((1/T0)·Σ a_hv,i²·T_i) = √(Σ A_i(8)²), m/s² (ISO 5349-1 eq. 3).
///
/// `tools` holds (a_hv in m/s², duration in hours) per tool or operation. Unchecked: see
/// [`DailyExposure`] for a validated version.
///
/// ```
/// use havsim_iso::exposure::daily_exposure;
/// // 7.4 m/s² for 2.5 h and 3.2 m/s² for 4 h: √((7.4²·2.5 + 3.2²·4)/8) m/s².
/// let a8 = daily_exposure(&[(7.4, 2.5), (3.2, 4.0)]);
/// assert!((a8 - 4.715).abs() < 0.001);
/// ```
pub fn daily_exposure(tools: &[(f64, f64)]) -> f64 {
    (tools.iter().map(|&(a, t)| a * a * t).sum::<f64>() / T0_H).sqrt()
}

/// HSE exposure points = (a_hv/2.5)²·(T/8 h)·100 = 2·a_hv²·T, with T in hours. 100 points is the EAV,
/// 400 points the ELV; points of several tools add. E.g. 5 m/s² for 3 h is 150 points.
pub fn points(a_hv: f64, duration_h: f64) -> f64 {
    (a_hv / EAV).powi(2) * (duration_h / T0_H) * 100.0
}

/// Exposure time that reaches the EAV, hours: 8 h·(2.5/a_hv)². Infinite for a_hv = 0.
pub fn time_to_eav_h(a_hv: f64) -> f64 {
    T0_H * (EAV / a_hv).powi(2)
}

/// Exposure time that reaches the ELV, hours: 8 h·(5/a_hv)². Infinite for a_hv = 0.
pub fn time_to_elv_h(a_hv: f64) -> f64 {
    T0_H * (ELV / a_hv).powi(2)
}

/// ISO 5349-1:2001 Annex C: D_y = 31.8·A(8)^−1.06, years. The group-mean lifetime exposure
/// after which 10 % of an exposed group is expected to show vibration-induced finger blanching.
/// An epidemiological estimate for groups, not a prediction for a person. Infinite for A(8) = 0.
/// Unchecked: outside [`BLANCHING_A8_RANGE`] use [`years_to_blanching_checked`].
pub fn years_to_blanching(a8: f64) -> f64 {
    31.8 * a8.powf(-1.06)
}

/// The A(8) range, m/s², over which havsim prints the Annex C relation: the span of the data
/// behind it (Annex C, figure C.1: about 2 to 20 m/s²; below 2 m/s² blanching is infrequent and
/// the relation is not stated). Outside it there is no number to give.
pub const BLANCHING_A8_RANGE: (f64, f64) = (2.0, 20.0);

/// [`years_to_blanching`] inside [`BLANCHING_A8_RANGE`] (judged on A(8) as reported, 0.01 m/s²),
/// `None` outside it.
pub fn years_to_blanching_checked(a8: f64) -> Option<f64> {
    let a = a8_as_reported(a8);
    (BLANCHING_A8_RANGE.0..=BLANCHING_A8_RANGE.1)
        .contains(&a)
        .then(|| years_to_blanching(a8))
}

/// A(8) as reports print it, rounded to 0.01 m/s². Verdicts are judged on this value, so a
/// printed "5.00" is never called "exceeded" and float noise on an exact 2.5 never "below".
pub fn a8_as_reported(a8: f64) -> f64 {
    (a8 * 100.0).round() / 100.0
}

/// The action value is *reached or exceeded*: A(8) ≥ 2.5 m/s² (Directive 2002/44/EC Art. 5.2).
pub fn eav_reached(a8: f64) -> bool {
    a8_as_reported(a8) >= EAV
}

/// The limit value is *exceeded*: A(8) > 5 m/s² (Art. 5.3: it "shall not be exceeded"); exactly
/// 5.00 is at the limit, not above it.
pub fn elv_exceeded(a8: f64) -> bool {
    a8_as_reported(a8) > ELV
}

/// Hours as people read them in messages: `24 h 0.1 s`, `1 h 30 min`, `45 min 10 s`; never
/// `24.000027777777778 h`. Seconds are rounded to 1 ms.
pub fn hours_text(h: f64) -> String {
    if !h.is_finite() || !(0.0..1e6).contains(&h) {
        return format!("{h:.3e} h");
    }
    let ms = (h * 3.6e6).round() as u64;
    let (hh, rest) = (ms / 3_600_000, ms % 3_600_000);
    let (mm, rest) = (rest / 60_000, rest % 60_000);
    let mut parts = Vec::new();
    if hh > 0 {
        parts.push(format!("{hh} h"));
    }
    if mm > 0 {
        parts.push(format!("{mm} min"));
    }
    if rest > 0 || parts.is_empty() {
        let s = format!("{:.3}", rest as f64 / 1000.0);
        parts.push(format!(
            "{} s",
            s.trim_end_matches('0').trim_end_matches('.')
        ));
    }
    parts.join(" ")
}

/// Parses a duration such as `"2h"`, `"45m"`, `"45min"`, `"1.5h"`, `"1h30m"`, `"90s"`,
/// `"1h 30m 15s"` into hours.
///
/// Each part is a non-negative decimal number and a unit `h`, `m`/`min` or `s`
/// (case-insensitive); parts come largest unit first, each unit at most once. A bare number
/// without unit is rejected (ambiguous).
///
/// # Errors
/// [`IsoError::ParseDuration`], naming the accepted forms, for empty text, a missing or
/// unknown unit, a repeated or out-of-order unit, a non-finite value, or a total ≤ 0.
pub fn parse_duration_h(s: &str) -> Result<f64, IsoError> {
    let err = |reason: &str| IsoError::ParseDuration {
        input: s.to_string(),
        reason: reason.to_string(),
    };
    let text = s.trim().to_ascii_lowercase();
    if text.is_empty() {
        return Err(err("it is empty"));
    }
    let mut rest = text.as_str();
    let mut total_h = 0.0;
    let mut last_rank = 0u8; // 1 = h, 2 = m, 3 = s
    while !rest.is_empty() {
        rest = rest.trim_start();
        let num_len = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(rest.len());
        if num_len == 0 {
            if rest.starts_with('-') {
                return Err(err("durations cannot be negative"));
            }
            return Err(err("expected a number"));
        }
        let value: f64 = rest[..num_len]
            .parse()
            .map_err(|_| err("it contains a malformed number"))?;
        rest = rest[num_len..].trim_start();
        let unit_len = rest
            .find(|c: char| !c.is_ascii_alphabetic())
            .unwrap_or(rest.len());
        let unit = &rest[..unit_len];
        let (rank, factor) = match unit {
            "h" | "hr" | "hrs" | "hour" | "hours" => (1, 1.0),
            "m" | "min" | "mins" | "minute" | "minutes" => (2, 1.0 / 60.0),
            "s" | "sec" | "secs" | "second" | "seconds" => (3, 1.0 / 3600.0),
            "" => return Err(err("a number has no unit")),
            _ => return Err(err(&format!("unknown unit {unit:?}"))),
        };
        if rank <= last_rank {
            return Err(err(
                "units must appear once each, largest first (h, then m, then s)",
            ));
        }
        last_rank = rank;
        total_h += value * factor;
        rest = &rest[unit_len..];
    }
    if !total_h.is_finite() {
        return Err(err("the value is not finite"));
    }
    if total_h <= 0.0 {
        return Err(err("the duration must be greater than zero"));
    }
    Ok(total_h)
}

/// One tool (or operation) of a working day, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolExposure {
    /// A label for reports (may be empty).
    pub name: String,
    /// Vibration total value a_hv, m/s² (finite, ≥ 0).
    pub a_hv: f64,
    /// Daily exposure duration, hours (finite, > 0, ≤ 24).
    pub duration_h: f64,
}

impl ToolExposure {
    /// A validated tool exposure.
    ///
    /// # Errors
    /// [`IsoError::Acceleration`] if `a_hv` is not finite or negative; [`IsoError::Duration`]
    /// if `duration_h` is not finite or ≤ 0; [`IsoError::DayTooLong`] if it exceeds 24 h.
    pub fn new(name: impl Into<String>, a_hv: f64, duration_h: f64) -> Result<Self, IsoError> {
        let name = name.into();
        if !a_hv.is_finite() || a_hv < 0.0 {
            return Err(IsoError::Acceleration {
                what: format!("a_hv of tool {name:?}"),
                value: a_hv,
            });
        }
        if !duration_h.is_finite() || duration_h <= 0.0 {
            return Err(IsoError::Duration {
                what: format!("duration of tool {name:?}"),
                value: duration_h,
            });
        }
        if duration_h > 24.0 {
            return Err(IsoError::DayTooLong {
                total_h: duration_h,
            });
        }
        Ok(Self {
            name,
            a_hv,
            duration_h,
        })
    }

    /// A validated tool exposure with the duration as text (see [`parse_duration_h`]).
    ///
    /// # Errors
    /// As [`ToolExposure::new`] and [`parse_duration_h`].
    pub fn parse(name: impl Into<String>, a_hv: f64, duration: &str) -> Result<Self, IsoError> {
        Self::new(name, a_hv, parse_duration_h(duration)?)
    }

    /// Partial daily exposure A_i(8), m/s².
    pub fn partial_a8(&self) -> f64 {
        partial_exposure(self.a_hv, self.duration_h)
    }

    /// HSE exposure points of this tool.
    pub fn points(&self) -> f64 {
        points(self.a_hv, self.duration_h)
    }
}

/// Where a daily exposure stands against the Directive 2002/44/EC values (judged on A(8) as
/// reported, see [`a8_as_reported`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ExposureBand {
    /// A(8) below the EAV (2.5 m/s²).
    BelowEav,
    /// EAV ≤ A(8) < ELV: the action value is reached or exceeded; action required.
    EavReached,
    /// A(8) = ELV (5.00 m/s²): at the limit value, not above it.
    AtElv,
    /// A(8) > ELV: the limit value is exceeded.
    ElvExceeded,
}

impl ExposureBand {
    /// The band of a daily exposure A(8), m/s².
    pub fn of(a8: f64) -> ExposureBand {
        let a = a8_as_reported(a8);
        if a > ELV {
            ExposureBand::ElvExceeded
        } else if a == ELV {
            ExposureBand::AtElv
        } else if a >= EAV {
            ExposureBand::EavReached
        } else {
            ExposureBand::BelowEav
        }
    }

    /// Short text for reports and JSON: `below EAV`, `EAV reached`, `at ELV`, `ELV exceeded`.
    pub fn label(self) -> &'static str {
        match self {
            ExposureBand::BelowEav => "below EAV",
            ExposureBand::EavReached => "EAV reached",
            ExposureBand::AtElv => "at ELV",
            ExposureBand::ElvExceeded => "ELV exceeded",
        }
    }
}

/// A validated working day of tool exposures, and its daily exposure report.
///
/// ```
/// use havsim_iso::exposure::{DailyExposure, ExposureBand, ToolExposure};
/// let mut day = DailyExposure::default();
/// day.push(ToolExposure::new("grinder", 7.4, 2.5)?)?;
/// day.push(ToolExposure::parse("drill", 3.2, "4h")?)?;
/// assert!((day.a8() - 4.715).abs() < 0.001);
/// assert_eq!(day.band(), ExposureBand::EavReached);
/// assert!((day.points() - 355.7).abs() < 0.1);
/// // More than 24 h in one day is refused.
/// assert!(day.push(ToolExposure::new("saw", 2.0, 20.0)?).is_err());
/// # Ok::<(), havsim_iso::IsoError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DailyExposure {
    tools: Vec<ToolExposure>,
}

impl DailyExposure {
    /// A validated day.
    ///
    /// # Errors
    /// [`IsoError::DayTooLong`] if the durations add up to more than 24 h.
    pub fn new(tools: Vec<ToolExposure>) -> Result<Self, IsoError> {
        let total_h: f64 = tools.iter().map(|t| t.duration_h).sum();
        if total_h > 24.0 {
            return Err(IsoError::DayTooLong { total_h });
        }
        Ok(Self { tools })
    }

    /// Validates and builds a day from (a_hv m/s², duration h) pairs.
    ///
    /// # Errors
    /// As [`ToolExposure::new`] for each pair, and [`IsoError::DayTooLong`].
    pub fn from_pairs(pairs: &[(f64, f64)]) -> Result<Self, IsoError> {
        let tools = pairs
            .iter()
            .enumerate()
            .map(|(i, &(a, t))| ToolExposure::new(format!("#{}", i + 1), a, t))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(tools)
    }

    /// Adds a tool.
    ///
    /// # Errors
    /// [`IsoError::DayTooLong`] if the day would exceed 24 h (the day is left unchanged).
    pub fn push(&mut self, tool: ToolExposure) -> Result<(), IsoError> {
        let total_h = self.total_duration_h() + tool.duration_h;
        if total_h > 24.0 {
            return Err(IsoError::DayTooLong { total_h });
        }
        self.tools.push(tool);
        Ok(())
    }

    /// The tools.
    pub fn tools(&self) -> &[ToolExposure] {
        &self.tools
    }

    /// Total exposure duration, hours.
    pub fn total_duration_h(&self) -> f64 {
        self.tools.iter().map(|t| t.duration_h).sum()
    }

    /// Daily exposure A(8), m/s² (ISO 5349-1 eq. 3). 0 for an empty day.
    pub fn a8(&self) -> f64 {
        self.tools
            .iter()
            .map(|t| t.partial_a8().powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Total HSE exposure points.
    pub fn points(&self) -> f64 {
        self.tools.iter().map(ToolExposure::points).sum()
    }

    /// Where A(8) stands against the EAV and ELV.
    pub fn band(&self) -> ExposureBand {
        ExposureBand::of(self.a8())
    }

    /// ISO 5349-1 Annex C group estimate D_y for this A(8), years (see [`years_to_blanching`]).
    pub fn years_to_blanching(&self) -> f64 {
        years_to_blanching(self.a8())
    }
}
