//! The crate's error type.

/// Everything that can go wrong in `havsim-iso`. Each message says what is wrong and what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IsoError {
    /// The sample rate is too low or not a finite number.
    #[error(
        "sample rate {fs_hz} Hz is not usable for the W_h weighting: it must be a finite number of \
         at least {min_hz} Hz (ISO 8041-1 needs the filter to hold its tolerance up to 1995 Hz); \
         resample or simulate at a higher rate (10 kHz or more is recommended)"
    )]
    SampleRate {
        /// The rejected sample rate, Hz.
        fs_hz: f64,
        /// The lowest accepted sample rate, Hz.
        min_hz: f64,
    },
    /// The settling time is negative or not finite.
    #[error(
        "settling time {settle_s} s is not valid: give a finite number of seconds >= 0 \
         (e.g. 2.0 to drop the first 2 s while the weighting filter settles)"
    )]
    SettleTime {
        /// The rejected settling time, s.
        settle_s: f64,
    },
    /// A vibration magnitude is negative or not finite.
    #[error(
        "{what} = {value} m/s² is not a valid vibration magnitude: give a finite r.m.s. \
         acceleration >= 0 m/s²"
    )]
    Acceleration {
        /// What the value is (e.g. "a_hv of tool 'grinder'").
        what: String,
        /// The rejected value, m/s².
        value: f64,
    },
    /// An exposure duration is zero, negative or not finite.
    #[error(
        "{what} = {value} h is not a valid exposure duration: give a finite duration > 0 h \
         (e.g. 2.5 for 2 h 30 min)"
    )]
    Duration {
        /// What the value is.
        what: String,
        /// The rejected value, hours.
        value: f64,
    },
    /// The tools of one day add up to more than 24 h.
    #[error(
        "the exposure durations add up to {}, more than the 24 h of a day: check the \
         units (hours, not minutes) or split the data into separate days",
        crate::exposure::hours_text(*total_h)
    )]
    DayTooLong {
        /// Sum of the durations, hours.
        total_h: f64,
    },
    /// A duration string could not be parsed.
    #[error(
        "cannot read the duration {input:?}: {reason}. Accepted forms: a positive number with a \
         unit h, m (or min) or s, alone or combined largest first, e.g. \"2h\", \"45m\", \"1.5h\", \
         \"1h30m\", \"90s\""
    )]
    ParseDuration {
        /// The text that was given.
        input: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A weighting specification that cannot be realised as a filter or a meter.
    #[error(
        "the weighting {name} cannot be used: {reason}; correct its entry in \
         havsim_iso::weightings (see \"Adding a weighting\" in the havsim-iso docs)"
    )]
    WeightingSpec {
        /// The weighting's name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An instruction set was requested that this CPU does not have.
    #[error(
        "the CPU does not support the {simd} instruction set: request another one, or let \
         the meter detect the best available"
    )]
    SimdUnavailable {
        /// The instruction set requested.
        simd: crate::Simd,
    },
    /// A parameter outside its valid range (generic).
    #[error("{0}")]
    Invalid(String),
}
