//! Welch power spectrum of the decimated band signal, and the one-third-octave bands from it.
//!
//! Read-only data (FFT plan, Hann window) is planned once per length and shared by every meter
//! in the process ([`WelchPlan::get`]); each channel owns only its segment buffer and its
//! power accumulator; the FFT work buffers ([`WelchWork`]) can be shared by the channels of a
//! bank.

use crate::antialias::Decimation;
use crate::metrics::{Band, MAX_BIN_WIDTH_HZ, third_octave_bands};
use crate::{WeightingSpec, analog_magnitude};
use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use std::sync::{Arc, Mutex, OnceLock};

/// FFT plan and window for one segment length, shared (read-only) by all meters.
pub(crate) struct WelchPlan {
    pub(crate) n: usize,
    fft: Arc<dyn RealToComplex<f64>>,
    window: Box<[f64]>,
    win_pow: f64,
}

impl WelchPlan {
    /// The segment length for bins ≤ [`MAX_BIN_WIDTH_HZ`] at `rate_hz`: the smallest 2^a,
    /// 3·2^a or 5·2^a at or above rate/0.25 Hz (lengths rustfft transforms fastest; other
    /// 5-smooth lengths such as 13 500 take up to twice as long per sample).
    pub(crate) fn length_for(rate_hz: f64) -> usize {
        let min = ((rate_hz / MAX_BIN_WIDTH_HZ).ceil() as usize).max(2);
        [1usize, 3, 5]
            .iter()
            .map(|&c| {
                let mut n = 2 * c;
                while n < min {
                    n *= 2;
                }
                n
            })
            .min()
            .expect("three candidates")
    }

    /// The shared plan for length `n` (planned on first use, cached for the process).
    pub(crate) fn get(n: usize) -> Arc<WelchPlan> {
        static CACHE: OnceLock<Mutex<Vec<Arc<WelchPlan>>>> = OnceLock::new();
        let mut cache = CACHE
            .get_or_init(|| Mutex::new(Vec::new()))
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some(p) = cache.iter().find(|p| p.n == n) {
            return Arc::clone(p);
        }
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        let window = hann(n).into_boxed_slice();
        let win_pow = window.iter().map(|w| w * w).sum();
        let plan = Arc::new(WelchPlan {
            n,
            fft,
            window,
            win_pow,
        });
        cache.push(Arc::clone(&plan));
        plan
    }
}

/// FFT work buffers (contents meaningless between segments).
#[derive(Clone)]
pub(crate) struct WelchWork {
    input: Vec<f64>,
    output: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl WelchWork {
    pub(crate) fn new(plan: &WelchPlan) -> Self {
        Self {
            input: plan.fft.make_input_vec(),
            output: plan.fft.make_output_vec(),
            scratch: plan.fft.make_scratch_vec(),
        }
    }

    pub(crate) fn heap_bytes(&self) -> usize {
        self.input.capacity() * 8 + (self.output.capacity() + self.scratch.capacity()) * 16
    }
}

/// One channel's Welch state: the current segment and the accumulated power.
#[derive(Clone)]
pub(crate) struct WelchChannel {
    buf: Vec<f64>,
    filled: usize,
    acc: Vec<f64>,
    segments: u64,
}

impl WelchChannel {
    pub(crate) fn new(plan: &WelchPlan) -> Self {
        Self {
            buf: vec![0.0; plan.n],
            filled: 0,
            acc: vec![0.0; plan.n / 2 + 1],
            segments: 0,
        }
    }

    pub(crate) fn heap_bytes(&self) -> usize {
        (self.buf.capacity() + self.acc.capacity()) * 8
    }

    /// Appends lane `lane` of `frames[first]`, `frames[first + step]`, …; every full segment
    /// is transformed and the buffer slides by half.
    #[inline]
    pub(crate) fn push_lane<const W: usize>(
        &mut self,
        plan: &WelchPlan,
        work: &mut WelchWork,
        frames: &[[f64; W]],
        lane: usize,
        first: usize,
        step: usize,
    ) {
        let n = plan.n;
        let mut i = first;
        while i < frames.len() {
            let take = (n - self.filled).min((frames.len() - i).div_ceil(step));
            let dst = &mut self.buf[self.filled..self.filled + take];
            for (d, f) in dst.iter_mut().zip(frames[i..].iter().step_by(step)) {
                *d = f[lane];
            }
            self.filled += take;
            i += take * step;
            if self.filled == n {
                self.segment(plan, work);
                let half = n / 2;
                self.buf.copy_within(half.., 0);
                self.filled = n - half;
            }
        }
    }

    fn segment(&mut self, plan: &WelchPlan, work: &mut WelchWork) {
        for ((i, b), w) in work.input.iter_mut().zip(&self.buf).zip(plan.window.iter()) {
            *i = b * w;
        }
        plan.fft
            .process_with_scratch(&mut work.input, &mut work.output, &mut work.scratch)
            .expect("FFT buffers have the planned sizes");
        for (a, c) in self.acc.iter_mut().zip(&work.output) {
            *a += c.norm_sqr();
        }
        self.segments += 1;
    }

    /// One-sided power per bin, (m/s²)² (sums to the mean square), and the bin width.
    fn bin_power(&self, plan: &WelchPlan, rate_hz: f64) -> (Vec<f64>, f64) {
        let n = plan.n;
        let df = rate_hz / n as f64;
        if self.segments > 0 {
            let scale = 2.0 / (n as f64 * plan.win_pow * self.segments as f64);
            return (self.acc.iter().map(|a| a * scale).collect(), df);
        }
        // Shorter than one segment: one Hann-windowed periodogram of what there is, zero-padded.
        let len = self.filled;
        if len < 2 {
            return (vec![0.0; n / 2 + 1], df);
        }
        let w = hann(len);
        let win_pow: f64 = w.iter().map(|v| v * v).sum();
        let mut work = WelchWork::new(plan);
        for ((i, b), w) in work.input.iter_mut().zip(&self.buf[..len]).zip(&w) {
            *i = b * w;
        }
        plan.fft
            .process_with_scratch(&mut work.input, &mut work.output, &mut work.scratch)
            .expect("FFT buffers have the planned sizes");
        // Zero-padding to n keeps Σ|X|² = n·Σ|w x|² over all n bins.
        let scale = 2.0 / (n as f64 * win_pow);
        (
            work.output.iter().map(|c| c.norm_sqr() * scale).collect(),
            df,
        )
    }

    /// The 24 bands from the accumulated spectrum. Each bin is divided by the anti-alias
    /// filter's exact |H(f)|² (so its passband ripple does not bias the bands) and, for
    /// `weighted_rms`, multiplied by the exact analog |W(f)|² of `spec`.
    pub(crate) fn bands(
        &self,
        plan: &WelchPlan,
        dec: &Decimation,
        spec: &WeightingSpec,
    ) -> Vec<Band> {
        let (p, df) = self.bin_power(plan, dec.rate_hz);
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
                let part = pk * (hi - lo) / df / dec.mag2(f);
                ms += part;
                // f > 5 Hz here: the lowest band edge is 5.6 Hz and bins are ≤ 0.25 Hz wide.
                wms += part * analog_magnitude(spec, f).powi(2);
            }
            b.rms = ms.sqrt();
            b.weighted_rms = wms.sqrt();
        }
        bands
    }
}

fn hann(n: usize) -> Vec<f64> {
    // Periodic Hann (the right one for Welch averaging with 50 % overlap).
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect()
}
