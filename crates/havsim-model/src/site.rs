//! Site names: places on the body (or glove) whose motion havsim reports, declared by model files.
//!
//! A [`Site`] is a small `Copy` name. Names are interned process-wide (one leaked string per
//! distinct name), so a site costs one pointer and compares in a few instructions; the set stays
//! tiny because names come from a few model files.

use std::fmt;
use std::str::FromStr;
use std::sync::Mutex;

/// A place on the body (or glove) whose motion havsim reports: a name declared by a model file
/// (`site = "..."` on a coordinate). The built-in model's five are associated constants.
#[derive(Clone, Copy)]
pub struct Site(&'static str);

/// Longest site name, characters.
pub const MAX_SITE_NAME: usize = 40;

/// Most distinct site names one process accepts: the built-in five plus what model files
/// declare. Guards the interner (which never frees) against a flood of generated names.
pub const MAX_SITE_NAMES: usize = 1024;

/// Every declared name, in declaration order (the built-in five first).
static DECLARED: Mutex<Vec<&'static str>> = Mutex::new(Vec::new());

const BUILTIN: [Site; 5] = [
    Site::FINGERS,
    Site::PALM,
    Site::FOREARM,
    Site::GLOVE_FINGERS,
    Site::GLOVE_PALM,
];

fn declared() -> std::sync::MutexGuard<'static, Vec<&'static str>> {
    // A panic while holding the lock cannot leave the list half-updated (one push), so a
    // poisoned lock is still sound to use.
    let mut d = DECLARED.lock().unwrap_or_else(|e| e.into_inner());
    if d.is_empty() {
        d.extend(BUILTIN.iter().map(|s| s.0));
    }
    d
}

impl Site {
    /// Finger bones, z_f.
    pub const FINGERS: Site = Site("fingers");
    /// Palm bones, z_p (the paper's "wrist" plots).
    pub const PALM: Site = Site("palm");
    /// Forearm, z_fa.
    pub const FOREARM: Site = Site("forearm");
    /// Inner surface of the glove at the fingers (finger skin + glove mass m1), z_tf.
    pub const GLOVE_FINGERS: Site = Site("glove-fingers");
    /// Inner surface of the glove at the palm (palm skin + glove mass m4), z_tp: where the
    /// ISO 10819 palm adapter sits.
    pub const GLOVE_PALM: Site = Site("glove-palm");

    /// Declares a site name (as a model file does): lowercase ASCII letters, digits and `-`,
    /// starting with a letter. Declaring a name twice gives the same site.
    pub fn new(name: &str) -> Result<Site, String> {
        let valid = name.len() <= MAX_SITE_NAME
            && name.starts_with(|c: char| c.is_ascii_lowercase())
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-');
        if !valid {
            return Err(format!(
                "'{name}' is not a site name: use lowercase letters, digits and '-', starting with a letter, at most {MAX_SITE_NAME} characters"
            ));
        }
        let mut d = declared();
        if let Some(&s) = d.iter().find(|s| **s == name) {
            return Ok(Site(s));
        }
        if d.len() >= MAX_SITE_NAMES {
            return Err(format!(
                "too many distinct site names (more than {MAX_SITE_NAMES}) in this run; name sites from a short list"
            ));
        }
        let s: &'static str = Box::leak(name.to_owned().into_boxed_str());
        d.push(s);
        Ok(Site(s))
    }

    /// A site some model file has declared (the built-in five always are); `None` otherwise.
    pub fn known(name: &str) -> Option<Site> {
        declared().iter().find(|s| **s == name).map(|&s| Site(s))
    }

    /// Every declared site name, in declaration order (the built-in five first).
    pub fn declared() -> Vec<Site> {
        declared().iter().map(|&s| Site(s)).collect()
    }

    /// The name users type and reports print.
    pub fn as_str(self) -> &'static str {
        self.0
    }
}

impl PartialEq for Site {
    fn eq(&self, other: &Site) -> bool {
        // Interned names share a pointer; the constants may not, so fall back to the text.
        std::ptr::eq(self.0, other.0) || self.0 == other.0
    }
}

impl Eq for Site {}

impl std::hash::Hash for Site {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.0.hash(state);
    }
}

impl fmt::Debug for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Site({:?})", self.0)
    }
}

impl fmt::Display for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}

/// Parses what a user typed: a site some model file has declared. Whether a particular model
/// has it is checked where the model is known ([`crate::Model::state_space`]).
impl FromStr for Site {
    type Err = String;
    fn from_str(s: &str) -> Result<Site, String> {
        Site::known(s).ok_or_else(|| {
            let names: Vec<&str> = Site::declared().iter().map(|s| s.as_str()).collect();
            format!("unknown site '{s}'; sites are {}", names.join(", "))
        })
    }
}

/// The names of `sites`, comma-separated, for messages.
pub(crate) fn list(sites: &[Site]) -> String {
    sites
        .iter()
        .map(|s| s.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked_and_interned() {
        assert_eq!(Site::new("fingers"), Ok(Site::FINGERS));
        let a = Site::new("left-thumb2").unwrap();
        let b = Site::new("left-thumb2").unwrap();
        assert!(std::ptr::eq(a.as_str(), b.as_str()));
        assert_eq!("left-thumb2".parse::<Site>(), Ok(a));
        for bad in ["", "Fingers", "2nd", "a b", "a_b", &"x".repeat(41)] {
            assert!(Site::new(bad).is_err(), "{bad}");
        }
        let e = "elbow".parse::<Site>().unwrap_err();
        assert!(
            e.starts_with(
                "unknown site 'elbow'; sites are fingers, palm, forearm, glove-fingers, glove-palm"
            ),
            "{e}"
        );
    }
}
