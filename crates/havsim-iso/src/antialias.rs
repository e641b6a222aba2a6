//! The anti-alias low-pass and decimation ahead of the band analysis.
//!
//! The one-third-octave bands end at 1413 Hz (upper edge of the 1250 Hz band), so the Welch
//! spectrum does not need the full sample rate: the raw signal is low-passed by an eighth-order
//! elliptic filter (four biquads, designed here in closed form: Orfanidis, *Lecture Notes on
//! Elliptic Filter Design*, 2006, with the Landen-transformation evaluation of the Jacobi
//! functions) and every D-th sample is kept. D is the largest integer for which the aliases of
//! everything the filter has not attenuated by [`STOP_DB`] fold above the top band edge.

use crate::weighting::Biquad;
use realfft::num_complex::Complex;
use std::f64::consts::PI;

/// Upper edge of the top analysed band (1250 Hz nominal, 10^3.1·10^0.05 Hz).
pub(crate) const BAND_TOP_HZ: f64 = 1_412.537_544_622_754_4;
/// Passband edge of the anti-alias filter, Hz: ripple ≤ [`PASS_DB`] from 0 to here.
pub(crate) const PASS_HZ: f64 = 1450.0;
/// Peak-to-peak passband ripple of the anti-alias filter, dB.
pub(crate) const PASS_DB: f64 = 0.05;
/// Minimum stopband attenuation of the anti-alias filter, dB.
pub(crate) const STOP_DB: f64 = 70.0;
/// Filter order (four second-order sections).
pub(crate) const ORDER: usize = 8;
/// Number of second-order sections.
pub(crate) const SECTIONS: usize = ORDER / 2;

/// The anti-alias design for one sample rate.
#[derive(Debug, Clone)]
pub(crate) struct Decimation {
    /// Decimation factor (1: no filter, the spectrum is taken at the full rate).
    pub(crate) factor: usize,
    /// Sample rate after decimation, Hz.
    pub(crate) rate_hz: f64,
    /// Stopband edge of the filter at the full rate, Hz (attenuation ≥ STOP_DB above it).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) stop_hz: f64,
    /// The sections (identity sections when factor = 1).
    pub(crate) sections: [Biquad; SECTIONS],
    fs: f64,
}

impl Decimation {
    /// The design for input sample rate `fs` (Hz, ≥ 2500).
    pub(crate) fn new(fs: f64) -> Self {
        let design = Elliptic::new(ORDER, PASS_DB, STOP_DB);
        let wp = (PI * PASS_HZ / fs).tan();
        // Pre-warped edges; when the passband edge is near Nyquist the design is unusable and
        // there is no decimation anyway.
        let ws = wp / design.k;
        let stop_hz = ws.atan() * fs / PI;
        let factor = if 2.0 * PASS_HZ >= 0.45 * fs {
            1
        } else {
            ((fs / (stop_hz + BAND_TOP_HZ)).floor() as usize).max(1)
        };
        let sections = if factor == 1 {
            [Biquad::from_coefs([1.0, 0.0, 0.0, 0.0, 0.0]); SECTIONS]
        } else {
            let s = design.digital_sections(wp, PASS_DB);
            std::array::from_fn(|i| s[i])
        };
        Self {
            factor,
            rate_hz: fs / factor as f64,
            stop_hz,
            sections,
            fs,
        }
    }

    /// The sections' coefficients, for the kernel.
    pub(crate) fn coefs(&self) -> crate::kernel::AntiAlias {
        self.sections.map(|s| s.coefs())
    }

    /// |H(f)|² of the anti-alias filter at `freq_hz` (1 without decimation).
    pub(crate) fn mag2(&self, freq_hz: f64) -> f64 {
        if self.factor == 1 {
            return 1.0;
        }
        let om = 2.0 * PI * freq_hz / self.fs;
        self.sections
            .iter()
            .map(|s| {
                let (re, im) = s.response_parts(om);
                re * re + im * im
            })
            .product()
    }
}

/// Normalised analog elliptic low-pass prototype of even order (passband edge 1).
struct Elliptic {
    /// Selectivity k = Ω_p/Ω_s.
    k: f64,
    /// Zeros on the jΩ axis (Ω values, one per conjugate pair).
    zeros: Vec<f64>,
    /// Poles in the upper half plane (one per conjugate pair).
    poles: Vec<Complex<f64>>,
}

/// Descending Landen moduli of (k, k') until they vanish.
fn landen(k: f64, kp: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let (mut k, mut kp) = (k, kp);
    while k > 1e-16 && v.len() < 12 {
        k = (k / (1.0 + kp)).powi(2);
        kp = (1.0 - k * k).sqrt();
        v.push(k);
    }
    v
}

/// cd(uK, k) for complex u (normalised argument), by descending Landen transformations.
fn cde(u: Complex<f64>, k: f64, kp: f64) -> Complex<f64> {
    let mut w = (u * (PI / 2.0)).cos();
    for &v in landen(k, kp).iter().rev() {
        w = w * (1.0 + v) / (w * w * v + 1.0);
    }
    w
}

/// sn(uK, k) for real u.
fn sne(u: f64, k: f64, kp: f64) -> f64 {
    let mut w = (u * PI / 2.0).sin();
    for &v in landen(k, kp).iter().rev() {
        w = (1.0 + v) * w / (1.0 + v * w * w);
    }
    w
}

/// For w = j·y purely imaginary: the imaginary part of asn(w, k)/K (the inverse of sne).
fn asne_imag(y: f64, k: f64, kp: f64) -> f64 {
    let v = landen(k, kp);
    let mut y = y;
    let mut prev = k;
    for &vn in &v {
        y = y / (1.0 + (1.0 + y * y * prev * prev).sqrt()) * 2.0 / (1.0 + vn);
        prev = vn;
    }
    2.0 / PI * y.asinh()
}

impl Elliptic {
    /// Order `n` (even), passband ripple `ap_db`, stopband attenuation `as_db`: the
    /// selectivity follows from the degree equation.
    fn new(n: usize, ap_db: f64, as_db: f64) -> Self {
        assert!(n.is_multiple_of(2) && n >= 2);
        let ep = (10f64.powf(ap_db / 10.0) - 1.0).sqrt();
        let es = (10f64.powf(as_db / 10.0) - 1.0).sqrt();
        let k1 = ep / es;
        let k1p = (1.0 - k1 * k1).sqrt();
        let l = n / 2;
        let ui: Vec<f64> = (1..=l).map(|i| (2 * i - 1) as f64 / n as f64).collect();
        // ellipdeg: k' = k1'^N · Π sn(u_i K', k1')^4.
        let mut kp = k1p.powi(n as i32);
        for &u in &ui {
            kp *= sne(u, k1p, k1).powi(4);
        }
        let k = (1.0 - kp * kp).sqrt();
        let zeros = ui
            .iter()
            .map(|&u| 1.0 / (k * cde(u.into(), k, kp).re))
            .collect();
        let v0 = asne_imag(1.0 / ep, k1, k1p) / n as f64;
        let poles = ui
            .iter()
            .map(|&u| Complex::new(0.0, 1.0) * cde(Complex::new(u, -v0), k, kp))
            .collect();
        Self { k, zeros, poles }
    }

    /// Bilinear transform with the passband edge pre-warped to `wp` = tan(π f_p / fs): one
    /// section per pole pair. The DC gain is 10^(−Ap/20) (as the even-order prototype's), so
    /// the passband ripples between −Ap and 0 dB.
    fn digital_sections(&self, wp: f64, ap_db: f64) -> Vec<Biquad> {
        self.poles
            .iter()
            .zip(&self.zeros)
            .enumerate()
            .map(|(i, (&p, &z))| {
                let p = p * wp;
                let zp = (p + 1.0) / (-p + 1.0);
                let a1 = -2.0 * zp.re;
                let a2 = zp.norm_sqr();
                let oz = z * wp;
                let cos_t = (1.0 - oz * oz) / (1.0 + oz * oz);
                let dc = if i == 0 {
                    10f64.powf(-ap_db / 20.0)
                } else {
                    1.0
                };
                let g = dc * (1.0 + a1 + a2) / (2.0 - 2.0 * cos_t);
                Biquad::from_coefs([g, -2.0 * cos_t * g, g, a1, a2])
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db(m2: f64) -> f64 {
        10.0 * m2.log10()
    }

    #[test]
    fn elliptic_prototype_meets_its_specification() {
        for fs in [
            7_200.0, 8_000.0, 10_000.0, 12_000.0, 16_000.0, 20_000.0, 25_600.0, 44_100.0, 48_000.0,
            51_200.0, 96_000.0,
        ] {
            let d = Decimation::new(fs);
            assert!(d.factor >= 2, "{fs}");
            // Passband 0–1450 Hz: between −PASS_DB and 0 dB.
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            for i in 0..=2000 {
                let g = db(d.mag2(PASS_HZ * i as f64 / 2000.0));
                lo = lo.min(g);
                hi = hi.max(g);
            }
            assert!(lo >= -PASS_DB * 1.0001 && hi < 1e-9, "{fs}: {lo}..{hi}");
            // Stopband: everything that can alias into 0–1413 Hz.
            let start = d.rate_hz - BAND_TOP_HZ;
            assert!(start >= d.stop_hz * 0.999_999, "{fs}");
            let mut worst = f64::MIN;
            let steps = 20_000;
            for i in 0..=steps {
                let f = start + (fs / 2.0 - start) * i as f64 / steps as f64;
                worst = worst.max(db(d.mag2(f)));
            }
            assert!(worst <= -STOP_DB + 0.01, "{fs}: {worst} dB");
            println!(
                "fs {fs}: D = {}, fs_d = {:.1}, stop edge {:.1} Hz, ripple {:.4} dB, worst alias {:.1} dB",
                d.factor,
                d.rate_hz,
                d.stop_hz,
                hi - lo,
                worst
            );
        }
    }

    #[test]
    fn low_rates_do_not_decimate() {
        for fs in [2_500.0, 5_000.0, 6_400.0] {
            let d = Decimation::new(fs);
            assert_eq!(d.factor, 1, "{fs}");
            assert_eq!(d.mag2(1000.0), 1.0);
        }
    }
}
