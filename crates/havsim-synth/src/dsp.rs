//! Small DSP building blocks for the synthesiser: biquads, Gaussian noise, sinusoid
//! oscillators, and a Goertzel tone estimator.

use std::f64::consts::PI;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Direct-form-I biquad, normalised (a0 = 1).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    x1: f64,
    x2: f64,
    y1: f64,
    y2: f64,
}

impl Biquad {
    fn from_coeffs(b0: f64, b1: f64, b2: f64, a0: f64, a1: f64, a2: f64) -> Self {
        Biquad {
            b0: b0 / a0,
            b1: b1 / a0,
            b2: b2 / a0,
            a1: a1 / a0,
            a2: a2 / a0,
            x1: 0.0,
            x2: 0.0,
            y1: 0.0,
            y2: 0.0,
        }
    }

    /// Second-order low-pass (bilinear transform, pre-warped at `f0`), quality `q`
    /// (1/√2: Butterworth).
    pub(crate) fn lowpass(f0: f64, q: f64, fs: f64) -> Self {
        let w0 = 2.0 * PI * f0 / fs;
        let (s, c) = w0.sin_cos();
        let alpha = s / (2.0 * q);
        Biquad::from_coeffs(
            (1.0 - c) / 2.0,
            1.0 - c,
            (1.0 - c) / 2.0,
            1.0 + alpha,
            -2.0 * c,
            1.0 - alpha,
        )
    }

    /// Second-order high-pass (bilinear, pre-warped at `f0`), quality `q`.
    pub(crate) fn highpass(f0: f64, q: f64, fs: f64) -> Self {
        let w0 = 2.0 * PI * f0 / fs;
        let (s, c) = w0.sin_cos();
        let alpha = s / (2.0 * q);
        Biquad::from_coeffs(
            (1.0 + c) / 2.0,
            -(1.0 + c),
            (1.0 + c) / 2.0,
            1.0 + alpha,
            -2.0 * c,
            1.0 - alpha,
        )
    }

    /// Second-order band-pass with unit peak gain at `f0`, quality `q`.
    pub(crate) fn bandpass(f0: f64, q: f64, fs: f64) -> Self {
        let w0 = 2.0 * PI * f0 / fs;
        let (s, c) = w0.sin_cos();
        let alpha = s / (2.0 * q);
        Biquad::from_coeffs(alpha, 0.0, -alpha, 1.0 + alpha, -2.0 * c, 1.0 - alpha)
    }

    /// Resonator: a mass-spring-damper's acceleration response to a force impulse, as a
    /// band-pass at natural frequency `f0` with damping ratio `zeta` (q = 1 / (2ζ)).
    pub(crate) fn resonator(f0: f64, zeta: f64, fs: f64) -> Self {
        Biquad::bandpass(f0, 1.0 / (2.0 * zeta), fs)
    }

    #[inline]
    pub(crate) fn tick(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.b1 * self.x1 + self.b2 * self.x2
            - self.a1 * self.y1
            - self.a2 * self.y2;
        self.x2 = self.x1;
        self.x1 = x;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }

    pub(crate) fn reset(&mut self) {
        self.x1 = 0.0;
        self.x2 = 0.0;
        self.y1 = 0.0;
        self.y2 = 0.0;
    }
}

/// A chain of biquads.
#[derive(Debug, Clone, Default)]
pub(crate) struct Chain(pub(crate) Vec<Biquad>);

impl Chain {
    #[inline]
    pub(crate) fn tick(&mut self, mut x: f64) -> f64 {
        for b in &mut self.0 {
            x = b.tick(x);
        }
        x
    }

    /// Σ h[n]² of the impulse response: the output variance for unit-variance white input.
    pub(crate) fn power_gain(&self, fs: f64) -> f64 {
        let mut c = self.clone();
        for b in &mut c.0 {
            b.reset();
        }
        let mut sum = 0.0;
        let mut x = 1.0;
        let max = (fs * 20.0) as usize + 1000;
        let mut quiet = 0usize;
        for _ in 0..max {
            let y = c.tick(x);
            x = 0.0;
            let y2 = y * y;
            sum += y2;
            if y2 < 1e-30 * sum.max(1e-300) {
                quiet += 1;
                if quiet > 1000 {
                    break;
                }
            } else {
                quiet = 0;
            }
        }
        sum
    }
}

/// Deterministic Gaussian white noise: StdRng seeded from a u64, Box–Muller.
#[derive(Debug)]
pub(crate) struct Gauss {
    rng: StdRng,
    spare: Option<f64>,
}

impl Gauss {
    pub(crate) fn new(seed: u64) -> Self {
        Gauss {
            rng: StdRng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform in [0, 1).
    #[inline]
    pub(crate) fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// Standard normal.
    #[inline]
    pub(crate) fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        // 1 − u ∈ (0, 1]: the logarithm is finite.
        let u1 = 1.0 - self.rng.random::<f64>();
        let u2 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// A sinusoid a·sin(2π f t + φ) by complex rotation, re-anchored exactly every 4096 samples
/// (no phase drift over hours).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Osc {
    amp: f64,
    cycles_per_sample: f64,
    phase0: f64,
    n: u64,
    re: f64,
    im: f64,
    wr: f64,
    wi: f64,
}

impl Osc {
    pub(crate) fn new(freq_hz: f64, fs: f64, amp: f64, phase_rad: f64) -> Self {
        let cps = freq_hz / fs;
        let (wi, wr) = (2.0 * PI * cps).sin_cos();
        let (im, re) = phase_rad.sin_cos();
        Osc {
            amp,
            cycles_per_sample: cps,
            phase0: phase_rad,
            n: 0,
            re,
            im,
            wr,
            wi,
        }
    }

    #[inline]
    pub(crate) fn tick(&mut self) -> f64 {
        let y = self.amp * self.im;
        self.n += 1;
        if self.n.is_multiple_of(4096) {
            let cyc = (self.cycles_per_sample * self.n as f64).fract();
            let (im, re) = (self.phase0 + 2.0 * PI * cyc).sin_cos();
            self.re = re;
            self.im = im;
        } else {
            let re = self.re * self.wr - self.im * self.wi;
            let im = self.re * self.wi + self.im * self.wr;
            self.re = re;
            self.im = im;
        }
        y
    }
}

/// Amplitude (peak, same unit as `x`) of the sinusoidal component of `x` at `freq_hz`, by the
/// Goertzel algorithm with a Hann window (amplitude-corrected). Use a record of many periods;
/// the frequency resolution is about 2·fs/len.
pub fn tone_amplitude(x: &[f64], sample_rate_hz: f64, freq_hz: f64) -> f64 {
    let n = x.len();
    if n < 2 {
        return 0.0;
    }
    let w = 2.0 * PI * freq_hz / sample_rate_hz;
    let coeff = 2.0 * w.cos();
    let (mut s1, mut s2) = (0.0f64, 0.0f64);
    let mut wsum = 0.0;
    for (i, &v) in x.iter().enumerate() {
        let win = 0.5 - 0.5 * (2.0 * PI * i as f64 / (n - 1) as f64).cos();
        wsum += win;
        let s = v * win + coeff * s1 - s2;
        s2 = s1;
        s1 = s;
    }
    let re = s1 - s2 * w.cos();
    let im = s2 * w.sin();
    2.0 * (re * re + im * im).sqrt() / wsum
}
