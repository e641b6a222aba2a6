//! Per-site vibration metrics over a stream of blocks.
//!
//! A [`SiteMeter`] takes the raw (unweighted) acceleration of one measurement site, in m/s²,
//! block by block, and accumulates everything in fixed-size state (memory does not grow with
//! the signal length):
//!
//! - the W_h-weighted r.m.s. a_w (ISO 5349-1 clause 4.2, eq. A.1) and the W_h-bl band-limited
//!   unweighted r.m.s.;
//! - the MTVV: the maximum of the running r.m.s. of the weighted signal, exponential averaging
//!   with τ = 1 s (ISO 8041-1 / ISO 2631-1 eq. 3);
//! - the weighted peak and crest factor;
//! - the one-third-octave band r.m.s. 6.3–1250 Hz (unweighted and W_h-weighted), from a
//!   Welch-averaged power spectrum (Hann window, 50 % overlap, bins ≤ 0.25 Hz).
//!
//! The first `settle_s` seconds run through the filters (so their transient dies out) but are
//! left out of every metric.

use crate::{F1_HZ, IsoError, Weighting, WeightingFilter, analog_magnitude};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Time constant of the exponential running r.m.s. used for the MTVV, s.
pub const RUNNING_RMS_TAU_S: f64 = 1.0;
/// Widest FFT bin the band analysis uses, Hz (the 6.3 Hz band is 1.46 Hz wide).
pub const MAX_BIN_WIDTH_HZ: f64 = 0.25;
/// Band numbers n of the one-third-octave bands analysed: centres 10^(n/10) Hz, n = 8..=31
/// (6.3 Hz to 1250 Hz nominal, IEC 61260-1 base-10).
pub const BAND_NUMBERS: std::ops::RangeInclusive<i32> = 8..=31;
/// Number of one-third-octave bands analysed (24).
pub const N_BANDS: usize = 24;

const NOMINAL: [f64; N_BANDS] = [
    6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0,
    200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0,
];

/// One one-third-octave band and its measured r.m.s. values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Exact mid-band frequency 10^(n/10), Hz.
    pub centre_hz: f64,
    /// The nominal label (6.3, 8, 10, 12.5, …, 1250), Hz.
    pub nominal_hz: f64,
    /// Lower band edge, centre·10^(−1/20), Hz.
    pub lower_hz: f64,
    /// Upper band edge, centre·10^(1/20), Hz.
    pub upper_hz: f64,
    /// Unweighted r.m.s. acceleration in the band, m/s².
    pub rms: f64,
    /// W_h-weighted r.m.s. acceleration in the band, m/s² (each spectral bin weighted by the
    /// exact analog |W_h(f)|²).
    pub weighted_rms: f64,
}

/// The 24 one-third-octave bands 6.3–1250 Hz with their edges (r.m.s. fields zero).
pub fn third_octave_bands() -> Vec<Band> {
    BAND_NUMBERS
        .zip(NOMINAL)
        .map(|(n, nominal_hz)| {
            let centre_hz = 10f64.powf(f64::from(n) / 10.0);
            let edge = 10f64.powf(1.0 / 20.0);
            Band {
                centre_hz,
                nominal_hz,
                lower_hz: centre_hz / edge,
                upper_hz: centre_hz * edge,
                rms: 0.0,
                weighted_rms: 0.0,
            }
        })
        .collect()
}

/// What a [`SiteMeter`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteMetrics {
    /// W_h-weighted r.m.s. acceleration a_w, m/s² (ISO 5349-1 eq. A.1).
    pub a_w_rms: f64,
    /// r.m.s. of the W_h-bl band-limited (unweighted) signal, m/s².
    pub a_bl_rms: f64,
    /// Maximum transient vibration value: the maximum of the exponential (τ = 1 s) running
    /// r.m.s. of the weighted signal, m/s². The running r.m.s. starts from zero at the end of
    /// the settling time.
    pub mtvv: f64,
    /// Largest |a_w(t)| of the weighted signal, m/s².
    pub peak_w: f64,
    /// Crest factor peak_w / a_w_rms (0 when a_w_rms is 0).
    pub crest_factor: f64,
    /// Evaluated duration (after the settling time), s.
    pub duration_s: f64,
    /// Number of evaluated samples.
    pub samples: u64,
    /// One-third-octave bands 6.3–1250 Hz (empty for a meter built with
    /// [`SiteMeter::without_bands`]).
    pub bands: Vec<Band>,
}

impl SiteMetrics {
    /// MTVV / a_w ratio (ISO 2631-1 clause 6.3.3 uses it to flag transients; 0 when a_w is 0).
    pub fn mtvv_ratio(&self) -> f64 {
        if self.a_w_rms > 0.0 {
            self.mtvv / self.a_w_rms
        } else {
            0.0
        }
    }
}

/// Welch power-spectrum accumulator for the band analysis.
#[derive(Clone)]
struct Welch {
    fft: Arc<dyn RealToComplex<f64>>,
    n: usize,
    window: Vec<f64>,
    win_pow: f64,
    buf: Vec<f64>,
    filled: usize,
    input: Vec<f64>,
    output: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    acc: Vec<f64>,
    segments: u64,
}

impl Welch {
    fn new(fs: f64) -> Self {
        let n = ((fs / MAX_BIN_WIDTH_HZ).ceil() as usize).next_power_of_two();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let window = hann(n);
        let win_pow = window.iter().map(|w| w * w).sum();
        Self {
            input: fft.make_input_vec(),
            output: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            acc: vec![0.0; n / 2 + 1],
            buf: vec![0.0; n],
            filled: 0,
            window,
            win_pow,
            fft,
            n,
            segments: 0,
        }
    }

    fn push(&mut self, mut x: &[f64]) {
        while !x.is_empty() {
            let take = (self.n - self.filled).min(x.len());
            self.buf[self.filled..self.filled + take].copy_from_slice(&x[..take]);
            self.filled += take;
            x = &x[take..];
            if self.filled == self.n {
                self.segment();
                let half = self.n / 2;
                self.buf.copy_within(half.., 0);
                self.filled = self.n - half;
            }
        }
    }

    fn segment(&mut self) {
        for ((i, b), w) in self.input.iter_mut().zip(&self.buf).zip(&self.window) {
            *i = b * w;
        }
        self.fft
            .process_with_scratch(&mut self.input, &mut self.output, &mut self.scratch)
            .expect("FFT buffers have the planned sizes");
        for (a, c) in self.acc.iter_mut().zip(&self.output) {
            *a += c.norm_sqr();
        }
        self.segments += 1;
    }

    /// One-sided power per bin, (m/s²)² (sums to the mean square), and the bin width.
    fn bin_power(&self, fs: f64) -> (Vec<f64>, f64) {
        let df = fs / self.n as f64;
        if self.segments > 0 {
            let scale = 2.0 / (self.n as f64 * self.win_pow * self.segments as f64);
            return (self.acc.iter().map(|a| a * scale).collect(), df);
        }
        // Shorter than one segment: one Hann-windowed periodogram of what there is, zero-padded.
        let len = self.filled;
        if len < 2 {
            return (vec![0.0; self.n / 2 + 1], df);
        }
        let w = hann(len);
        let win_pow: f64 = w.iter().map(|v| v * v).sum();
        let mut input = self.fft.make_input_vec();
        for ((i, b), w) in input.iter_mut().zip(&self.buf[..len]).zip(&w) {
            *i = b * w;
        }
        let mut output = self.fft.make_output_vec();
        let mut scratch = self.fft.make_scratch_vec();
        self.fft
            .process_with_scratch(&mut input, &mut output, &mut scratch)
            .expect("FFT buffers have the planned sizes");
        // Zero-padding to n keeps Σ|X|² = n·Σ|w x|² over all n bins.
        let scale = 2.0 / (self.n as f64 * win_pow);
        (output.iter().map(|c| c.norm_sqr() * scale).collect(), df)
    }
}

fn hann(n: usize) -> Vec<f64> {
    // Periodic Hann (the right one for Welch averaging with 50 % overlap).
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect()
}

/// Streaming per-site meter: see the [module docs](self).
///
/// `process` allocates nothing; the state is the filters, a few accumulators and, with bands,
/// the Welch buffers (about 4.5·N·8 bytes for an FFT of N = 2^⌈log2(fs/0.25 Hz)⌉ points, e.g.
/// 4.7 MB at 20 kHz). Memory does not grow with the signal length.
#[derive(Clone)]
pub struct SiteMeter {
    fs: f64,
    settle_left: u64,
    filter: WeightingFilter,
    sum_w2: f64,
    sum_bl2: f64,
    n: u64,
    peak: f64,
    alpha: f64,
    run_ms: f64,
    max_ms: f64,
    welch: Option<Box<Welch>>,
}

impl std::fmt::Debug for SiteMeter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SiteMeter")
            .field("sample_rate_hz", &self.fs)
            .field("settle_samples_left", &self.settle_left)
            .field("samples", &self.n)
            .field("bands", &self.welch.is_some())
            .finish()
    }
}

impl SiteMeter {
    /// A meter with one-third-octave band analysis.
    ///
    /// `sample_rate_hz` in Hz (≥ 2500, see [`WeightingFilter::new`]); `settle_s`, in s, is the
    /// initial time left out of every metric while the filters settle (≥ 0; 1/f1 ≈ 0.16 s is
    /// the high-pass time scale, 1–2 s is a safe choice).
    ///
    /// # Errors
    /// [`IsoError::SampleRate`] or [`IsoError::SettleTime`].
    pub fn new(sample_rate_hz: f64, settle_s: f64) -> Result<Self, IsoError> {
        let mut m = Self::without_bands(sample_rate_hz, settle_s)?;
        m.welch = Some(Box::new(Welch::new(sample_rate_hz)));
        Ok(m)
    }

    /// A meter without the band analysis (faster, a few hundred bytes of state):
    /// [`SiteMetrics::bands`] will be empty.
    ///
    /// # Errors
    /// As [`SiteMeter::new`].
    pub fn without_bands(sample_rate_hz: f64, settle_s: f64) -> Result<Self, IsoError> {
        let filter = WeightingFilter::new(Weighting::Wh, sample_rate_hz)?;
        if !settle_s.is_finite() || settle_s < 0.0 {
            return Err(IsoError::SettleTime { settle_s });
        }
        Ok(Self {
            fs: sample_rate_hz,
            settle_left: (settle_s * sample_rate_hz).round() as u64,
            filter,
            sum_w2: 0.0,
            sum_bl2: 0.0,
            n: 0,
            peak: 0.0,
            alpha: 1.0 - (-1.0 / (RUNNING_RMS_TAU_S * sample_rate_hz)).exp(),
            run_ms: 0.0,
            max_ms: 0.0,
            welch: None,
        })
    }

    /// The sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// FFT bin width of the band analysis, Hz (`None` without bands).
    pub fn bin_width_hz(&self) -> Option<f64> {
        self.welch.as_ref().map(|w| self.fs / w.n as f64)
    }

    /// Feeds a block of raw (unweighted) site acceleration, m/s². Any block size; the result
    /// does not depend on how the signal is split into blocks.
    pub fn process(&mut self, block: &[f64]) {
        let skip = (self.settle_left.min(block.len() as u64)) as usize;
        let (settle, eval) = block.split_at(skip);
        self.settle_left -= skip as u64;
        for &x in settle {
            self.filter.tick_both(x);
        }
        if eval.is_empty() {
            return;
        }
        // Partial sums per block keep the long-run sums accurate (pairwise-ish summation).
        let (mut s_w2, mut s_bl2) = (0.0, 0.0);
        let (mut peak, mut run, mut max_ms) = (self.peak, self.run_ms, self.max_ms);
        let alpha = self.alpha;
        for &x in eval {
            let (bl, w) = self.filter.tick_both(x);
            let w2 = w * w;
            s_w2 += w2;
            s_bl2 += bl * bl;
            peak = peak.max(w.abs());
            run += alpha * (w2 - run);
            max_ms = max_ms.max(run);
        }
        self.sum_w2 += s_w2;
        self.sum_bl2 += s_bl2;
        self.peak = peak;
        self.run_ms = run;
        self.max_ms = max_ms;
        self.n += eval.len() as u64;
        if let Some(w) = self.welch.as_mut() {
            w.push(eval);
        }
    }

    /// The metrics so far (the meter can go on afterwards). All zero before any evaluated
    /// sample.
    pub fn finish(&self) -> SiteMetrics {
        let n = self.n.max(1) as f64;
        let a_w_rms = (self.sum_w2 / n).sqrt();
        let bands = match &self.welch {
            None => Vec::new(),
            Some(w) => self.bands(w),
        };
        SiteMetrics {
            a_w_rms,
            a_bl_rms: (self.sum_bl2 / n).sqrt(),
            mtvv: self.max_ms.sqrt(),
            peak_w: self.peak,
            crest_factor: if a_w_rms > 0.0 {
                self.peak / a_w_rms
            } else {
                0.0
            },
            duration_s: self.n as f64 / self.fs,
            samples: self.n,
            bands,
        }
    }

    fn bands(&self, w: &Welch) -> Vec<Band> {
        let (p, df) = w.bin_power(self.fs);
        let mut bands = third_octave_bands();
        for b in &mut bands {
            let (mut ms, mut wms) = (0.0, 0.0);
            let k0 = ((b.lower_hz / df - 0.5).floor().max(0.0)) as usize;
            let k1 = ((b.upper_hz / df + 0.5).ceil() as usize).min(p.len() - 1);
            for (k, &pk) in p.iter().enumerate().take(k1 + 1).skip(k0) {
                // Fraction of bin k's interval [(k - ½)df, (k + ½)df] inside the band.
                let f = k as f64 * df;
                let lo = (f - 0.5 * df).max(b.lower_hz);
                let hi = (f + 0.5 * df).min(b.upper_hz);
                if hi <= lo {
                    continue;
                }
                let part = pk * (hi - lo) / df;
                ms += part;
                wms += part * analog_magnitude(Weighting::Wh, f.max(F1_HZ * 1e-3)).powi(2);
            }
            b.rms = ms.sqrt();
            b.weighted_rms = wms.sqrt();
        }
        bands
    }
}
