//! ISO 10819 anti-vibration glove test: the M and H test spectra, pass limits, and the exact
//! spectral transmissibility TR_s of a model.
//!
//! ISO 10819:2013: a glove is an anti-vibration glove if its corrected palm transmissibility,
//! in one-third-octave bands, is TR_M ≤ 0.90 over 25–200 Hz and TR_H ≤ 0.60 over 200–1250 Hz.
//! The 1996 edition's random test spectra at the handle, as this project defines them: the PSD
//! is ∝ |H_hp(f)·H_lp(f)|², second-order Butterworth high-pass at f_lo and low-pass at f_hi
//! (M: 31.5–200 Hz, 16.7 m/s² unweighted r.m.s.; H: 200–1000 Hz, 92.2 m/s²), and
//! TR_s = a_w,palm / a_w,handle with both W_h-weighted. Results computed on the model are
//! model estimates, not a certification.

use crate::analog_magnitude;
use crate::weightings::W_H;

/// ISO 10819:2013 pass limit on TR_M (25–200 Hz): an anti-vibration glove has TR_M ≤ 0.90.
pub const TR_M_MAX: f64 = 0.90;
/// ISO 10819:2013 pass limit on TR_H (200–1250 Hz): an anti-vibration glove has TR_H ≤ 0.60.
pub const TR_H_MAX: f64 = 0.60;

/// Frequencies from [`FREQ_MIN_HZ`] to [`FREQ_MAX_HZ`] cover the spectra for the integrals.
pub const FREQ_MIN_HZ: f64 = 1.0;
/// Upper end of the integration range, Hz.
pub const FREQ_MAX_HZ: f64 = 10_000.0;
/// Log-spaced points used by [`transmissibility`] and [`TestSpectrum::psd_scale`].
pub const INTEGRATION_POINTS: usize = 2001;

/// One of the two ISO 10819:1996 random test spectra.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TestSpectrum {
    /// Medium-frequency spectrum: band-pass 31.5–200 Hz, 16.7 m/s² unweighted r.m.s.
    M,
    /// High-frequency spectrum: band-pass 200–1000 Hz, 92.2 m/s² unweighted r.m.s.
    H,
}

impl TestSpectrum {
    /// Both spectra.
    pub const ALL: [TestSpectrum; 2] = [TestSpectrum::M, TestSpectrum::H];

    /// Corner frequencies (f_lo, f_hi) of the Butterworth band-pass, Hz.
    pub fn band_edges_hz(self) -> (f64, f64) {
        match self {
            TestSpectrum::M => (31.5, 200.0),
            TestSpectrum::H => (200.0, 1000.0),
        }
    }

    /// Target unweighted r.m.s. of the handle acceleration, m/s² (16.7 or 92.2).
    pub fn target_rms(self) -> f64 {
        match self {
            TestSpectrum::M => 16.7,
            TestSpectrum::H => 92.2,
        }
    }

    /// The one-third-octave range the 2013 edition evaluates TR over, Hz
    /// (M: 25–200, H: 200–1250).
    pub fn evaluation_range_hz(self) -> (f64, f64) {
        match self {
            TestSpectrum::M => (25.0, 200.0),
            TestSpectrum::H => (200.0, 1250.0),
        }
    }

    /// Pass limit on TR_s ([`TR_M_MAX`] or [`TR_H_MAX`]).
    pub fn pass_limit(self) -> f64 {
        match self {
            TestSpectrum::M => TR_M_MAX,
            TestSpectrum::H => TR_H_MAX,
        }
    }

    /// Relative PSD shape |H_hp(f)·H_lp(f)|² = x⁴/(1 + x⁴) · 1/(1 + y⁴), x = f/f_lo,
    /// y = f/f_hi (dimensionless, → 1 mid-band).
    pub fn relative_psd(self, freq_hz: f64) -> f64 {
        let (lo, hi) = self.band_edges_hz();
        let x4 = (freq_hz / lo).powi(4);
        let y4 = (freq_hz / hi).powi(4);
        x4 / (1.0 + x4) / (1.0 + y4)
    }

    /// Scale c such that c·[`relative_psd`](Self::relative_psd) integrates over all frequencies
    /// to [`target_rms`](Self::target_rms)², (m/s²)²/Hz.
    pub fn psd_scale(self) -> f64 {
        static SCALE: std::sync::OnceLock<[f64; 2]> = std::sync::OnceLock::new();
        let scales = SCALE.get_or_init(|| {
            TestSpectrum::ALL.map(|s| {
                let total = log_integral(0.01, 1.0e6, 20_001, |f| s.relative_psd(f));
                s.target_rms().powi(2) / total
            })
        });
        scales[self as usize]
    }

    /// The absolute handle PSD, (m/s²)²/Hz, one-sided.
    pub fn psd(self, freq_hz: f64) -> f64 {
        self.psd_scale() * self.relative_psd(freq_hz)
    }

    /// W_h-weighted r.m.s. of the handle acceleration for this spectrum, m/s².
    pub fn weighted_rms(self) -> f64 {
        let c = self.psd_scale();
        log_integral(FREQ_MIN_HZ, FREQ_MAX_HZ, INTEGRATION_POINTS, |f| {
            c * self.relative_psd(f) * analog_magnitude(&W_H, f).powi(2)
        })
        .sqrt()
    }

    /// Does a transmissibility `tr` for this spectrum pass (tr ≤ limit)?
    pub fn passes(self, tr: f64) -> bool {
        tr <= self.pass_limit()
    }
}

/// ∫_a^b g(f) df by the trapezoid rule on a log-spaced grid of `n` points.
fn log_integral(a: f64, b: f64, n: usize, mut g: impl FnMut(f64) -> f64) -> f64 {
    let (la, lb) = (a.ln(), b.ln());
    let h = (lb - la) / (n - 1) as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let f = (la + h * i as f64).exp();
        let w = if i == 0 || i == n - 1 { 0.5 } else { 1.0 };
        sum += w * g(f) * f; // df = f du
    }
    sum * h
}

/// The log-spaced frequency grid (Hz) [`transmissibility`] evaluates `t_mag` on, so a caller
/// can precompute |T(f)| (e.g. from a model) at exactly these points.
pub fn frequency_grid() -> Vec<f64> {
    let (la, lb) = (FREQ_MIN_HZ.ln(), FREQ_MAX_HZ.ln());
    let h = (lb - la) / (INTEGRATION_POINTS - 1) as f64;
    (0..INTEGRATION_POINTS)
        .map(|i| (la + h * i as f64).exp())
        .collect()
}

/// Exact spectral transmissibility
/// TR_s = √(∫|T(f)|²·|W_h(f)|²·S(f) df / ∫|W_h(f)|²·S(f) df), dimensionless.
///
/// `t_mag(f)` is the site-to-handle transmissibility magnitude |T_site(f)| at `f` Hz. The
/// integrals run over [`frequency_grid`] (1 Hz–10 kHz, log-spaced, trapezoid rule); the
/// weighted spectrum is negligible outside it. A long random simulation with the spectrum must
/// converge to this value.
pub fn transmissibility(s: TestSpectrum, mut t_mag: impl FnMut(f64) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    let last = INTEGRATION_POINTS - 1;
    for (i, f) in frequency_grid().into_iter().enumerate() {
        let w = if i == 0 || i == last { 0.5 } else { 1.0 };
        // Trapezoid in ln f: df = f·d(ln f); the constant step cancels in the ratio.
        let g = w * f * s.relative_psd(f) * analog_magnitude(&W_H, f).powi(2);
        let t = t_mag(f);
        den += g;
        num += g * t * t;
    }
    (num / den).sqrt()
}

/// ISO 10819:2013 criterion: both TR_M ≤ 0.90 and TR_H ≤ 0.60.
pub fn is_anti_vibration_glove(tr_m: f64, tr_h: f64) -> bool {
    TestSpectrum::M.passes(tr_m) && TestSpectrum::H.passes(tr_h)
}
