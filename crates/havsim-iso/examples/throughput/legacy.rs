//! The SiteMeter as it was before the lean band analysis and the meter bank (havsim-iso at
//! commit 5ea0d73), kept here only as the baseline the throughput example compares against:
//! scalar filter, Welch spectrum of the full-rate signal (power-of-two FFT, per-meter plan and
//! window). Same filter coefficients as `WeightingFilter`.

#![allow(dead_code)] // only what the benchmark needs is used

use havsim_iso::metrics::{Band, SiteMetrics, third_octave_bands};
use havsim_iso::weightings::{W_H, wh::F1_HZ};
use havsim_iso::{WeightingFilter, analog_magnitude};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use std::sync::Arc;

const RUNNING_RMS_TAU_S: f64 = 1.0;
const MAX_BIN_WIDTH_HZ: f64 = 0.25;

#[derive(Clone, Copy)]
struct Biquad {
    c: [f64; 5],
    s1: f64,
    s2: f64,
}

impl Biquad {
    #[inline(always)]
    fn tick(&mut self, x: f64) -> f64 {
        let y = self.c[0] * x + self.s1;
        self.s1 = self.c[1] * x - self.c[3] * y + self.s2;
        self.s2 = self.c[2] * x - self.c[4] * y;
        y
    }
}

#[derive(Clone)]
struct Filter {
    sections: [Biquad; 3],
}

impl Filter {
    #[inline(always)]
    fn tick_both(&mut self, x: f64) -> (f64, f64) {
        let [s0, s1, s2] = &mut self.sections;
        let bl = s1.tick(s0.tick(x));
        (bl, s2.tick(bl))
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
pub struct LegacySiteMeter {
    fs: f64,
    settle_left: u64,
    filter: Filter,
    sum_w2: f64,
    sum_bl2: f64,
    n: u64,
    peak: f64,
    alpha: f64,
    run_ms: f64,
    max_ms: f64,
    welch: Option<Box<Welch>>,
}

impl LegacySiteMeter {
    /// A meter with one-third-octave band analysis.
    ///
    /// `sample_rate_hz` in Hz (≥ 2500, see [`WeightingFilter::new`]); `settle_s`, in s, is the
    /// initial time left out of every metric while the filters settle (≥ 0; 1/f1 ≈ 0.16 s is
    /// the high-pass time scale, 1–2 s is a safe choice).
    ///
    pub fn new(sample_rate_hz: f64, settle_s: f64) -> Self {
        let mut m = Self::without_bands(sample_rate_hz, settle_s);
        m.welch = Some(Box::new(Welch::new(sample_rate_hz)));
        m
    }

    /// A meter without the band analysis (faster, a few hundred bytes of state):
    /// [`SiteMetrics::bands`] will be empty.
    ///
    pub fn without_bands(sample_rate_hz: f64, settle_s: f64) -> Self {
        let c = WeightingFilter::new(&W_H, sample_rate_hz)
            .expect("valid rate")
            .coefficients();
        let b = |i: usize| Biquad {
            c: c[i],
            s1: 0.0,
            s2: 0.0,
        };
        let filter = Filter {
            sections: [b(0), b(1), b(2)],
        };
        assert!(settle_s >= 0.0);
        Self {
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
        }
    }

    /// Heap bytes of the band analysis (window, buffers, accumulator; FFT twiddles not counted).
    pub fn heap_bytes(&self) -> usize {
        self.welch.as_ref().map_or(0, |w| {
            (w.window.capacity() + w.buf.capacity() + w.input.capacity() + w.acc.capacity()) * 8
                + (w.output.capacity() + w.scratch.capacity()) * 16
        })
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
                wms += part * analog_magnitude(&W_H, f.max(F1_HZ * 1e-3)).powi(2);
            }
            b.rms = ms.sqrt();
            b.weighted_rms = wms.sqrt();
        }
        bands
    }
}
