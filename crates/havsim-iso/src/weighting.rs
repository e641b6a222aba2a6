//! The ISO 8041-1 frequency weighting W_h and its band-limiting W_h-bl: exact analog transfer
//! functions and a streaming digital realisation.

use crate::IsoError;
use std::f64::consts::PI;

/// f1 = 10^0.8 Hz: corner of the band-limiting high-pass (ISO 8041-1:2017 Table 3).
pub const F1_HZ: f64 = 6.309_573_444_801_933;
/// f2 = 10^3.1 Hz: corner of the band-limiting low-pass (ISO 8041-1:2017 Table 3).
pub const F2_HZ: f64 = 1_258.925_411_794_167_2;
/// f3 = f4 = 100/(2π) Hz: corners of the weighting stage (ISO 8041-1:2017 Table 3).
pub const F3_HZ: f64 = 100.0 / (2.0 * PI);
/// f4 = f3 (ISO 8041-1:2017 Table 3).
pub const F4_HZ: f64 = F3_HZ;
/// Q1 = Q2 = 1/√2 (ISO 8041-1:2017 Table 3).
pub const Q1: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Q2 = 1/√2 (ISO 8041-1:2017 Table 3).
pub const Q2: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Q4 = 0.64 (ISO 8041-1:2017 Table 3).
pub const Q4: f64 = 0.64;
pub use crate::bands::MIN_SAMPLE_RATE_HZ;

/// Which frequency weighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// W_h = H_h·H_l·H_t, the hand-arm weighting of ISO 5349-1 / ISO 8041-1.
    Wh,
    /// W_h-bl = H_h·H_l: the band-limiting part of W_h alone (6.3–1259 Hz, flat in between),
    /// used for "unweighted" band-limited values.
    WhBandLimited,
}

#[derive(Debug, Clone, Copy)]
struct C {
    re: f64,
    im: f64,
}

impl C {
    fn mul(self, o: C) -> C {
        C {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
    fn div(self, o: C) -> C {
        let d = o.re * o.re + o.im * o.im;
        C {
            re: (self.re * o.re + self.im * o.im) / d,
            im: (self.im * o.re - self.re * o.im) / d,
        }
    }
}

/// H_h(f), H_l(f), H_t(f) as complex numbers (s = j2πf).
fn stages(freq_hz: f64) -> (C, C, C) {
    // Write each stage in terms of x = f/f_i so that s/ω_i = j·f/f_i exactly.
    let one = C { re: 1.0, im: 0.0 };
    // H_h = 1 / (1 + ω1/(Q1 s) + (ω1/s)^2); with u = f1/f: ω1/s = -j u, (ω1/s)^2 = -u^2.
    let hh = if freq_hz == 0.0 {
        C { re: 0.0, im: 0.0 }
    } else {
        let u = F1_HZ / freq_hz;
        one.div(C {
            re: 1.0 - u * u,
            im: -u / Q1,
        })
    };
    // H_l = 1 / (1 + s/(Q2 ω2) + (s/ω2)^2); x = f/f2: s/ω2 = j x.
    let x = freq_hz / F2_HZ;
    let hl = one.div(C {
        re: 1.0 - x * x,
        im: x / Q2,
    });
    // H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + (s/ω4)^2).
    let x3 = freq_hz / F3_HZ;
    let x4 = freq_hz / F4_HZ;
    let ht = C { re: 1.0, im: x3 }.div(C {
        re: 1.0 - x4 * x4,
        im: x4 / Q4,
    });
    (hh, hl, ht)
}

/// The exact analog transfer function of `w` at `freq_hz` (Hz, ≥ 0), as (re, im).
///
/// Uses the exact ISO 8041-1:2017 Table 3 parameters (f1 = 10^0.8 Hz, f2 = 10^3.1 Hz,
/// f3 = f4 = 100/(2π) Hz, Q1 = Q2 = 1/√2, Q4 = 0.64, K = 1), not the rounded ISO 5349-1 ones.
pub fn analog_response(w: Weighting, freq_hz: f64) -> (f64, f64) {
    let f = freq_hz.abs();
    let (hh, hl, ht) = stages(f);
    let mut h = hh.mul(hl);
    if w == Weighting::Wh {
        h = h.mul(ht);
    }
    if freq_hz < 0.0 {
        (h.re, -h.im)
    } else {
        (h.re, h.im)
    }
}

/// |W(f)|: the magnitude of the exact analog weighting at `freq_hz` (Hz). Dimensionless.
///
/// For example `analog_magnitude(Weighting::Wh, 500.0 / (2π)) ≈ 0.2020` (ISO 8041-1 reference
/// point, 79.577 Hz).
pub fn analog_magnitude(w: Weighting, freq_hz: f64) -> f64 {
    let (re, im) = analog_response(w, freq_hz);
    re.hypot(im)
}

/// One second-order section, transposed direct form II.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    s1: f64,
    s2: f64,
}

impl Biquad {
    #[inline(always)]
    pub(crate) fn tick(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.s1;
        self.s1 = self.b1 * x - self.a1 * y + self.s2;
        self.s2 = self.b2 * x - self.a2 * y;
        y
    }

    fn reset(&mut self) {
        self.s1 = 0.0;
        self.s2 = 0.0;
    }

    /// A section with coefficients [b0, b1, b2, a1, a2] and zero state.
    pub(crate) fn from_coefs(c: [f64; 5]) -> Self {
        Self {
            b0: c[0],
            b1: c[1],
            b2: c[2],
            a1: c[3],
            a2: c[4],
            s1: 0.0,
            s2: 0.0,
        }
    }

    /// The coefficients [b0, b1, b2, a1, a2].
    pub(crate) fn coefs(&self) -> [f64; 5] {
        [self.b0, self.b1, self.b2, self.a1, self.a2]
    }

    /// Complex response at `om` rad/sample, as (re, im).
    pub(crate) fn response_parts(&self, om: f64) -> (f64, f64) {
        let h = self.response(om);
        (h.re, h.im)
    }

    /// Complex response at normalised angular frequency `om` (rad/sample).
    fn response(&self, om: f64) -> C {
        let (s1, c1) = om.sin_cos();
        let (s2, c2) = (2.0 * om).sin_cos();
        let num = C {
            re: self.b0 + self.b1 * c1 + self.b2 * c2,
            im: -(self.b1 * s1 + self.b2 * s2),
        };
        let den = C {
            re: 1.0 + self.a1 * c1 + self.a2 * c2,
            im: -(self.a1 * s1 + self.a2 * s2),
        };
        num.div(den)
    }
}

/// Denominator 1 + a1 z^-1 + a2 z^-2 whose poles are the exact images z = e^{pT} of the analog
/// poles of 1 + s/(Q ω0) + (s/ω0)^2 (impulse-invariant pole mapping).
fn matched_poles(f0_hz: f64, q: f64, fs: f64) -> (f64, f64) {
    let w0t = 2.0 * PI * f0_hz / fs;
    let zeta = 1.0 / (2.0 * q);
    let r = (-zeta * w0t).exp();
    let a1 = if zeta < 1.0 {
        -2.0 * r * (w0t * (1.0 - zeta * zeta).sqrt()).cos()
    } else {
        -2.0 * r * (w0t * (zeta * zeta - 1.0).sqrt()).cosh()
    };
    (a1, r * r)
}

/// Magnitude-matched second-order section (M. Vicanek, "Matched Second Order Digital Filters",
/// 2016): exact pole mapping, and a numerator whose squared magnitude equals the analog
/// |H|^2 at DC, at Nyquist and at `fm_hz`.
fn matched_biquad(a1: f64, a2: f64, mag2: impl Fn(f64) -> f64, fm_hz: f64, fs: f64) -> Biquad {
    // |A(e^jω)|^2 = A0 φ0 + A1 φ1 + A2 φ2 with φ0 = cos^2(ω/2), φ1 = sin^2(ω/2), φ2 = 4 φ0 φ1.
    let a0c = (1.0 + a1 + a2).powi(2);
    let a1c = (1.0 - a1 + a2).powi(2);
    let a2c = -4.0 * a2;
    let b0c = mag2(0.0) * a0c;
    let b1c = mag2(fs / 2.0) * a1c;
    let om = 2.0 * PI * fm_hz / fs;
    let p1 = (om / 2.0).sin().powi(2);
    let p0 = 1.0 - p1;
    let p2 = 4.0 * p0 * p1;
    let amag2 = a0c * p0 + a1c * p1 + a2c * p2;
    let b2c = (mag2(fm_hz) * amag2 - b0c * p0 - b1c * p1) / p2;
    let sb0 = b0c.sqrt();
    let sb1 = b1c.sqrt();
    let w = 0.5 * (sb0 + sb1);
    let disc = (w * w + b2c).max(0.0);
    let b0 = 0.5 * (w + disc.sqrt());
    let b1 = 0.5 * (sb0 - sb1);
    let b2 = w - b0;
    Biquad {
        b0,
        b1,
        b2,
        a1,
        a2,
        s1: 0.0,
        s2: 0.0,
    }
}

/// Bilinear-transform high-pass 1/(1 + ω0/(Q s) + (ω0/s)^2), pre-warped at f0.
fn bilinear_highpass(f0_hz: f64, q: f64, fs: f64) -> Biquad {
    let k = (PI * f0_hz / fs).tan(); // pre-warped ω0·T/2
    let norm = 1.0 / (1.0 + k / q + k * k);
    Biquad {
        b0: norm,
        b1: -2.0 * norm,
        b2: norm,
        a1: 2.0 * (k * k - 1.0) * norm,
        a2: (1.0 - k / q + k * k) * norm,
        s1: 0.0,
        s2: 0.0,
    }
}

fn mag2_lowpass(f: f64) -> f64 {
    let x = f / F2_HZ;
    1.0 / ((1.0 - x * x).powi(2) + (x / Q2).powi(2))
}

fn mag2_weighting_stage(f: f64) -> f64 {
    let x3 = f / F3_HZ;
    let x4 = f / F4_HZ;
    (1.0 + x3 * x3) / ((1.0 - x4 * x4).powi(2) + (x4 / Q4).powi(2))
}

/// Streaming digital realisation of a [`Weighting`] at a fixed sample rate.
///
/// A cascade of second-order sections, processed in place: the band-limiting high-pass H_h
/// (bilinear, pre-warped at f1), the band-limiting low-pass H_l (magnitude-matched section:
/// exact pole mapping, numerator matched to the analog magnitude at DC, Nyquist and f2) and,
/// for [`Weighting::Wh`], the weighting stage H_t (matched-z poles and zero plus a correction
/// zero that makes the 1/f slope exact). At every fs ≥ 10 kHz the magnitude is within 0.05 %
/// of [`analog_magnitude`] at every one-third-octave centre 6.3–1250 Hz; the phase differs by
/// an almost pure time advance of ≈ 1.05 samples, which changes no metric.
/// See `docs/iso.md` for the measured accuracy. The state is a few `f64`s; `process` never
/// allocates, and splitting a signal into blocks of any size gives bit-identical output.
#[derive(Debug, Clone)]
pub struct WeightingFilter {
    weighting: Weighting,
    sample_rate_hz: f64,
    sections: [Biquad; 3],
    n_sections: usize,
}

impl WeightingFilter {
    /// A filter for `w` at `sample_rate_hz` (Hz).
    ///
    /// # Errors
    /// [`IsoError::SampleRate`] if the rate is not finite or below
    /// [`MIN_SAMPLE_RATE_HZ`] (2500 Hz).
    pub fn new(w: Weighting, sample_rate_hz: f64) -> Result<Self, IsoError> {
        let fs = sample_rate_hz;
        if !fs.is_finite() || fs < MIN_SAMPLE_RATE_HZ {
            return Err(IsoError::SampleRate {
                fs_hz: fs,
                min_hz: MIN_SAMPLE_RATE_HZ,
            });
        }
        let hp = bilinear_highpass(F1_HZ, Q1, fs);
        let (a1, a2) = matched_poles(F2_HZ, Q2, fs);
        let lp = matched_biquad(a1, a2, mag2_lowpass, lp_match_hz(fs), fs);
        let ht = weighting_stage(fs);
        let (sections, n_sections) = match w {
            Weighting::Wh => ([hp, lp, ht], 3),
            Weighting::WhBandLimited => ([hp, lp, Biquad::default()], 2),
        };
        Ok(Self {
            weighting: w,
            sample_rate_hz: fs,
            sections,
            n_sections,
        })
    }

    /// Filters `block` in place (m/s² in, weighted m/s² out). Any block length, including
    /// zero; the state carries over, so consecutive blocks give the same result as one block.
    pub fn process(&mut self, block: &mut [f64]) {
        let n = self.n_sections;
        if n == 3 {
            let [s0, s1, s2] = &mut self.sections;
            for x in block.iter_mut() {
                *x = s2.tick(s1.tick(s0.tick(*x)));
            }
        } else {
            let [s0, s1, _] = &mut self.sections;
            for x in block.iter_mut() {
                *x = s1.tick(s0.tick(*x));
            }
        }
    }

    /// Filters one sample.
    #[inline]
    pub fn process_sample(&mut self, x: f64) -> f64 {
        let mut y = x;
        for s in &mut self.sections[..self.n_sections] {
            y = s.tick(y);
        }
        y
    }

    /// Clears the state (as freshly constructed).
    pub fn reset(&mut self) {
        for s in &mut self.sections {
            s.reset();
        }
    }

    /// The coefficients of the second-order sections in cascade order, each
    /// `[b0, b1, b2, a1, a2]` of H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²), realised in
    /// transposed direct form II (y = b0·x + s1; s1 ← b1·x − a1·y + s2; s2 ← b2·x − a2·y).
    /// Three sections for [`Weighting::Wh`], two for [`Weighting::WhBandLimited`].
    pub fn coefficients(&self) -> Vec<[f64; 5]> {
        self.sections[..self.n_sections]
            .iter()
            .map(Biquad::coefs)
            .collect()
    }

    /// The three sections of a [`Weighting::Wh`] filter (H_h, H_l, H_t).
    pub(crate) fn wh_sections(&self) -> [[f64; 5]; 3] {
        debug_assert_eq!(self.n_sections, 3);
        [
            self.sections[0].coefs(),
            self.sections[1].coefs(),
            self.sections[2].coefs(),
        ]
    }

    /// The weighting this filter realises.
    pub fn weighting(&self) -> Weighting {
        self.weighting
    }

    /// The sample rate it was designed for, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The digital filter's complex response at `freq_hz` (its transfer function evaluated on
    /// the unit circle), as (re, im). Compare with [`analog_response`].
    pub fn digital_response(&self, freq_hz: f64) -> (f64, f64) {
        let om = 2.0 * PI * freq_hz / self.sample_rate_hz;
        let mut h = C { re: 1.0, im: 0.0 };
        for s in &self.sections[..self.n_sections] {
            h = h.mul(s.response(om));
        }
        (h.re, h.im)
    }

    /// |H(e^{j2πf/fs})|: the digital filter's magnitude at `freq_hz`.
    pub fn digital_magnitude(&self, freq_hz: f64) -> f64 {
        let (re, im) = self.digital_response(freq_hz);
        re.hypot(im)
    }
}

/// Mid match frequency of the low-pass section.
fn lp_match_hz(fs: f64) -> f64 {
    F2_HZ.min(0.4 * fs)
}

/// Match frequency of the weighting-stage section's correction zero.
fn ht_match_hz(fs: f64) -> f64 {
    F2_HZ.min(0.25 * fs)
}

/// The weighting stage H_t as a matched-z section with a correction zero.
///
/// Poles and the zero at -ω3 are mapped exactly (z = e^{sT}); the gain makes DC exact. Above
/// the corners this realises the analog 1/f slope times (πf/fs)/sin(πf/fs), so a second zero at
/// z = c (0 < c < 1, c ≈ 7 − √48 for fs → ∞) cancels that: c is solved so that the magnitude
/// is exact at [`ht_match_hz`].
fn weighting_stage(fs: f64) -> Biquad {
    let (a1, a2) = matched_poles(F4_HZ, Q4, fs);
    let z0 = (-2.0 * PI * F3_HZ / fs).exp();
    let fm = ht_match_hz(fs);
    let target = mag2_weighting_stage(fm).sqrt();
    let make = |c: f64| {
        let g = (1.0 + a1 + a2) / ((1.0 - z0) * (1.0 - c));
        Biquad {
            b0: g,
            b1: -g * (z0 + c),
            b2: g * z0 * c,
            a1,
            a2,
            s1: 0.0,
            s2: 0.0,
        }
    };
    let om = 2.0 * PI * fm / fs;
    let (mut lo, mut hi) = (-0.5, 0.9);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        let m = make(mid).response(om);
        if m.re.hypot(m.im) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    make(0.5 * (lo + hi))
}
