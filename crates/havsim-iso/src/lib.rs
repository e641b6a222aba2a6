//! # havsim-iso
//!
//! The standards side of havsim: the ISO 5349-1 / ISO 8041-1 hand-arm frequency weighting W_h
//! (exact analog transfer function and a streaming digital filter), per-site vibration metrics
//! (weighted r.m.s., MTVV, peak, crest factor, one-third-octave bands), daily exposure A(8) with
//! HSE points, and the ISO 10819 glove test spectra.
//!
//! See `docs/iso.md` in the repository for the definitions, formulas and measured accuracy.
//!
//! ```
//! use havsim_iso::{Weighting, WeightingFilter, analog_magnitude, exposure, metrics::SiteMeter};
//!
//! // Exact analog weighting at the ISO 8041-1 reference point.
//! assert!((analog_magnitude(Weighting::Wh, 79.577) - 0.2020).abs() < 1e-4);
//!
//! // Weight a signal in place, block by block.
//! let fs = 20_000.0;
//! let mut filt = WeightingFilter::new(Weighting::Wh, fs)?;
//! let mut block = vec![1.0; 1024];
//! filt.process(&mut block);
//!
//! // Metrics of one site (raw acceleration in, m/s²).
//! let mut meter = SiteMeter::without_bands(fs, 1.0)?;
//! let x: Vec<f64> = (0..(3.0 * fs) as usize)
//!     .map(|i| 10.0 * (2.0 * std::f64::consts::PI * 80.0 * i as f64 / fs).sin())
//!     .collect();
//! meter.process(&x);
//! let m = meter.finish();
//! assert!((m.a_w_rms - 10.0 / 2f64.sqrt() * analog_magnitude(Weighting::Wh, 80.0)).abs() < 1e-2);
//!
//! // Daily exposure: ISO 5349-2 Annex E.
//! assert!((exposure::partial_exposure(7.4, 2.5) - 4.1).abs() < 0.05);
//! # Ok::<(), havsim_iso::IsoError>(())
//! ```

mod antialias;
mod error;
mod kernel;
mod weighting;
mod welch;

pub mod bands;

pub mod exposure;
pub mod iso10819;
pub mod metrics;

pub use bands::{AXIS_FACTOR_RANGE, THIRD_OCTAVE_CENTRES_HZ};
pub use error::IsoError;
pub use weighting::{
    F1_HZ, F2_HZ, F3_HZ, F4_HZ, MIN_SAMPLE_RATE_HZ, Q1, Q2, Q4, Weighting, WeightingFilter,
    analog_magnitude, analog_response,
};
