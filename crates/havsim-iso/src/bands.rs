//! The ISO facts several stages share, defined once: the one-third-octave bands of the W_h
//! frequency range, the lowest sample rate the weighting can be realised at, and the range of
//! the ISO 5349-2 axis factor.

/// Nominal one-third-octave band centres of the W_h range 6.3–1250 Hz (ISO 5349-1 Table A.2;
/// IEC 61260-1 base-10 band numbers 8..=31), Hz. Used for band analysis, for the simulator's
/// accuracy check and band correction, and for the default frequency lists.
pub const THIRD_OCTAVE_CENTRES_HZ: [f64; N_BANDS] = [
    6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0,
    200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0,
];

/// Band numbers n of [`THIRD_OCTAVE_CENTRES_HZ`]: exact centres 10^(n/10) Hz.
pub const BAND_NUMBERS: std::ops::RangeInclusive<i32> = 8..=31;

/// Number of one-third-octave bands in the W_h range (24).
pub const N_BANDS: usize = 24;

/// Lowest sample rate havsim accepts, Hz: W_h's band-limiting pole pair at 1258.9 Hz must lie
/// below the Nyquist frequency with margin (the bilinear design is exact only well below it).
pub const MIN_SAMPLE_RATE_HZ: f64 = 2500.0;

/// The ISO 5349-2 (6.1.2) factor by which a single-axis measurement may be multiplied to
/// estimate the vector sum a_hv: from 1.0 (one dominant axis) to 1.7 (three equal axes).
pub const AXIS_FACTOR_RANGE: std::ops::RangeInclusive<f64> = 1.0..=1.7;
