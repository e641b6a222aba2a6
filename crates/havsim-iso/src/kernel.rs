//! The per-sample work of a site meter, for W channels in lockstep.
//!
//! All state is `[f64; W]` arrays and each sample runs the same scalar recipe once per lane, so
//! the compiler vectorises across channels (two lanes per SSE2 register, four per AVX2
//! register). [`SiteMeter`](crate::metrics::SiteMeter) runs it with W = 1 and
//! [`MeterBank`](crate::metrics::MeterBank) with W = 4, so both do exactly the same
//! floating-point operations per channel and give bit-identical results.
//!
//! Per lane and sample: the W_h-bl stages (high-pass, low-pass) and the weighting stage (three
//! transposed-direct-form-II biquads), Σa_w², Σa_bl², the peak |a_w|, the exponential running
//! mean square and its maximum; with bands also the four anti-alias biquads.

use crate::antialias::SECTIONS;

/// Partial sums are folded into the totals every FLUSH evaluated samples, counted from the
/// first evaluated sample, so the sums do not depend on how the signal is split into blocks.
pub(crate) const FLUSH: u64 = 1024;

/// Coefficients shared by all lanes (each section [b0, b1, b2, a1, a2]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coefs {
    pub(crate) wh: [[f64; 5]; 3],
    pub(crate) aa: [[f64; 5]; SECTIONS],
    pub(crate) alpha: f64,
}

/// Filter states and accumulators of W lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lanes<const W: usize> {
    /// (s1, s2) of H_h, H_l, H_t.
    wh: [[[f64; W]; 2]; 3],
    /// (s1, s2) of the anti-alias sections.
    aa: [[[f64; W]; 2]; SECTIONS],
    part_w2: [f64; W],
    part_bl2: [f64; W],
    pub(crate) sum_w2: [f64; W],
    pub(crate) sum_bl2: [f64; W],
    pub(crate) peak: [f64; W],
    run: [f64; W],
    pub(crate) max_ms: [f64; W],
}

impl<const W: usize> Lanes<W> {
    const ZERO: Self = Self {
        wh: [[[0.0; W]; 2]; 3],
        aa: [[[0.0; W]; 2]; SECTIONS],
        part_w2: [0.0; W],
        part_bl2: [0.0; W],
        sum_w2: [0.0; W],
        sum_bl2: [0.0; W],
        peak: [0.0; W],
        run: [0.0; W],
        max_ms: [0.0; W],
    };

    /// Σa_w² and Σa_bl² of lane `l` (totals plus the partial sums not yet folded in).
    pub(crate) fn sums(&self, l: usize) -> (f64, f64) {
        (
            self.sum_w2[l] + self.part_w2[l],
            self.sum_bl2[l] + self.part_bl2[l],
        )
    }
}

#[inline(always)]
fn tick(c: &[f64; 5], s1: &mut f64, s2: &mut f64, x: f64) -> f64 {
    // Exactly `Biquad::tick` (transposed direct form II).
    let y = c[0] * x + *s1;
    *s1 = c[1] * x - c[3] * y + *s2;
    *s2 = c[2] * x - c[4] * y;
    y
}

/// Runs `xs` through W lanes. EVAL: accumulate the metrics; BANDS: run the anti-alias filter
/// (and, with EVAL, write its output to `out`).
#[inline(always)]
fn run<const W: usize, const EVAL: bool, const BANDS: bool>(
    st: &mut Lanes<W>,
    c: &Coefs,
    xs: &[[f64; W]],
    out: &mut [[f64; W]],
) {
    if EVAL && BANDS {
        assert!(out.len() >= xs.len());
    }
    let mut s = *st;
    let alpha = c.alpha;
    for (n, x) in xs.iter().enumerate() {
        let mut o = [0.0; W];
        for l in 0..W {
            let x = x[l];
            let [a, b] = &mut s.wh[0];
            let y = tick(&c.wh[0], &mut a[l], &mut b[l], x);
            let [a, b] = &mut s.wh[1];
            let bl = tick(&c.wh[1], &mut a[l], &mut b[l], y);
            let [a, b] = &mut s.wh[2];
            let w = tick(&c.wh[2], &mut a[l], &mut b[l], bl);
            if BANDS {
                let [a, b] = &mut s.aa[0];
                let v = tick(&c.aa[0], &mut a[l], &mut b[l], x);
                let [a, b] = &mut s.aa[1];
                let v = tick(&c.aa[1], &mut a[l], &mut b[l], v);
                let [a, b] = &mut s.aa[2];
                let v = tick(&c.aa[2], &mut a[l], &mut b[l], v);
                let [a, b] = &mut s.aa[3];
                o[l] = tick(&c.aa[3], &mut a[l], &mut b[l], v);
            }
            if EVAL {
                let w2 = w * w;
                s.part_w2[l] += w2;
                s.part_bl2[l] += bl * bl;
                s.peak[l] = s.peak[l].max(w.abs());
                s.run[l] += alpha * (w2 - s.run[l]);
                s.max_ms[l] = s.max_ms[l].max(s.run[l]);
            }
        }
        if EVAL && BANDS {
            out[n] = o;
        }
    }
    *st = s;
}

/// Which instruction set the lane kernels use (detected once, at construction).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// Whatever the build targets (SSE2 on baseline x86_64).
    Baseline,
    /// AVX2 (+FMA enabled, though nothing is fused: results are identical to Baseline).
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Isa {
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Isa::Avx2;
        }
        Isa::Baseline
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<const W: usize, const EVAL: bool, const BANDS: bool>(
    st: &mut Lanes<W>,
    c: &Coefs,
    xs: &[[f64; W]],
    out: &mut [[f64; W]],
) {
    run::<W, EVAL, BANDS>(st, c, xs, out);
}

#[inline(always)]
fn dispatch<const W: usize, const EVAL: bool, const BANDS: bool>(
    isa: Isa,
    st: &mut Lanes<W>,
    c: &Coefs,
    xs: &[[f64; W]],
    out: &mut [[f64; W]],
) {
    match isa {
        Isa::Baseline => run::<W, EVAL, BANDS>(st, c, xs, out),
        // SAFETY: `Isa::Avx2` is only constructed after detecting AVX2 and FMA at run time.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { run_avx2::<W, EVAL, BANDS>(st, c, xs, out) },
    }
}

/// W lanes of meter state plus the settle / evaluation bookkeeping shared by the lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Core<const W: usize> {
    pub(crate) settle_left: u64,
    /// Evaluated samples so far.
    pub(crate) n: u64,
    pub(crate) lanes: Lanes<W>,
}

impl<const W: usize> Core<W> {
    pub(crate) fn new(settle_samples: u64) -> Self {
        Self {
            settle_left: settle_samples,
            n: 0,
            lanes: Lanes::ZERO,
        }
    }

    /// Feeds `xs` (one `[f64; W]` frame per sample). With BANDS, `out` is scratch for the
    /// anti-alias output (any length ≥ 1) and `sink(frames, first)` receives each evaluated
    /// run of anti-alias output, in order: the decimated samples are `frames[first]`,
    /// `frames[first + factor]`, … (evaluated sample j is kept when j % factor == 0).
    #[inline(always)]
    pub(crate) fn feed<const BANDS: bool>(
        &mut self,
        c: &Coefs,
        isa: Isa,
        factor: u64,
        mut xs: &[[f64; W]],
        out: &mut [[f64; W]],
        mut sink: impl FnMut(&[[f64; W]], usize),
    ) {
        while !xs.is_empty() {
            if self.settle_left > 0 {
                let k = (self.settle_left.min(xs.len() as u64)) as usize;
                dispatch::<W, false, BANDS>(isa, &mut self.lanes, c, &xs[..k], &mut []);
                self.settle_left -= k as u64;
                xs = &xs[k..];
                continue;
            }
            let mut k = ((FLUSH - self.n % FLUSH).min(xs.len() as u64)) as usize;
            if BANDS {
                k = k.min(out.len());
            }
            let (now, rest) = xs.split_at(k);
            if BANDS {
                dispatch::<W, true, true>(isa, &mut self.lanes, c, now, &mut out[..k]);
                sink(&out[..k], ((factor - self.n % factor) % factor) as usize);
            } else {
                dispatch::<W, true, false>(isa, &mut self.lanes, c, now, &mut []);
            }
            self.n += k as u64;
            if self.n.is_multiple_of(FLUSH) {
                let s = &mut self.lanes;
                for l in 0..W {
                    s.sum_w2[l] += s.part_w2[l];
                    s.sum_bl2[l] += s.part_bl2[l];
                    s.part_w2[l] = 0.0;
                    s.part_bl2[l] = 0.0;
                }
            }
            xs = rest;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::antialias::Decimation;
    use crate::{Weighting, WeightingFilter};

    /// The runtime-dispatched AVX2 kernel and the baseline one give bit-identical results, and
    /// so do W = 4 lanes and W = 1 per lane.
    #[test]
    fn every_isa_and_width_agrees_bitwise() {
        let fs = 20_000.0;
        let dec = Decimation::new(fs);
        let c = Coefs {
            wh: WeightingFilter::new(Weighting::Wh, fs)
                .unwrap()
                .wh_sections(),
            aa: std::array::from_fn(|i| dec.sections[i].coefs()),
            alpha: 1e-3,
        };
        let mut s = 88_172_645_463_325_252u64;
        let xs: Vec<[f64; 4]> = (0..5000)
            .map(|_| {
                std::array::from_fn(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
            })
            .collect();
        let run_with = |isa: Isa| {
            let mut core = Core::<4>::new(300);
            let mut out = vec![[0.0; 4]; 256];
            let mut kept = Vec::new();
            core.feed::<true>(&c, isa, 6, &xs, &mut out, |o, first| {
                kept.extend(o.iter().skip(first).step_by(6).copied());
            });
            (core.lanes, kept)
        };
        let (base, base_kept) = run_with(Isa::Baseline);
        let (fast, fast_kept) = run_with(Isa::detect());
        assert_eq!(format!("{base:?}"), format!("{fast:?}"));
        assert_eq!(base_kept, fast_kept);
        assert!(!base_kept.is_empty());
        for l in 0..4 {
            let one: Vec<[f64; 1]> = xs.iter().map(|x| [x[l]]).collect();
            let mut core = Core::<1>::new(300);
            let mut out = vec![[0.0; 1]; 100];
            let mut kept = Vec::new();
            core.feed::<true>(&c, Isa::Baseline, 6, &one, &mut out, |o, first| {
                kept.extend(o.iter().skip(first).step_by(6).map(|v| v[0]));
            });
            assert_eq!(core.lanes.sums(0), base.sums(l));
            assert_eq!(core.lanes.max_ms[0], base.max_ms[l]);
            assert_eq!(core.lanes.peak[0], base.peak[l]);
            let lane: Vec<f64> = base_kept.iter().map(|v| v[l]).collect();
            assert_eq!(kept, lane);
        }
    }
}
