//! # havsim-iso
//!
//! The standards side of havsim: the ISO 5349-1 / ISO 8041-1 hand-arm frequency weighting W_h
//! (exact analog transfer function and a streaming digital filter), per-site vibration metrics
//! (weighted r.m.s., MTVV, peak, crest factor, one-third-octave bands), daily exposure A(8) with
//! HSE points, and the ISO 10819 glove test spectra.
//!
//! See `docs/iso.md` in the repository for the definitions, formulas and measured accuracy.

mod error;
mod weighting;

pub mod exposure;
pub mod iso10819;
pub mod metrics;

pub use error::IsoError;
pub use weighting::{
    F1_HZ, F2_HZ, F3_HZ, F4_HZ, MIN_SAMPLE_RATE_HZ, Q1, Q2, Q4, Weighting, WeightingFilter,
    analog_magnitude, analog_response,
};
