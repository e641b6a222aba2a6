//! The per-sample work of a site meter, for W channels in lockstep.
//!
//! All state is `[f64; W]` arrays and each sample runs the same scalar recipe once per lane, so
//! the compiler vectorises across channels (two lanes per SSE2 register, four per AVX2
//! register). [`SiteMeter`](crate::metrics::SiteMeter) runs it with W = 1 and
//! [`MeterBank`](crate::metrics::MeterBank) with W = 4, so both do exactly the same
//! floating-point operations per channel and give bit-identical results.
//!
//! Per lane and sample: the weighting's N transposed-direct-form-II biquads (N = 2..=4, fixed
//! at compile time; the band-limited signal is the output of the first two), Σa_w², Σa_bl², the
//! peak |a_w|, the exponential running mean square and its maximum; with bands also the four
//! anti-alias biquads.

use crate::antialias::SECTIONS;
use crate::weighting::MAX_SECTIONS;

/// Partial sums are folded into the totals every FLUSH evaluated samples, counted from the
/// first evaluated sample, so the sums do not depend on how the signal is split into blocks.
pub(crate) const FLUSH: u64 = 1024;

/// Sections of the band-limiting high- and low-pass, which every meter's weighting starts
/// with: their output is the band-limited signal.
pub(crate) const BAND_LIMITING: usize = 2;

/// How many weighting sections the kernel runs (a type, so an unsupported count cannot reach
/// the kernel).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sections {
    /// Band limiting only.
    Two,
    /// Band limiting and one more stage (W_h).
    Three,
    /// Band limiting and two more stages.
    Four,
}

impl Sections {
    /// The layout for `n` sections, if the kernel has one.
    pub(crate) fn of(n: usize) -> Option<Self> {
        match n {
            2 => Some(Self::Two),
            3 => Some(Self::Three),
            4 => Some(Self::Four),
            _ => None,
        }
    }
}

/// Weighting coefficients shared by all lanes (each section [b0, b1, b2, a1, a2]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coefs {
    /// The weighting sections; those past `sections` are unused.
    pub(crate) w: [[f64; 5]; MAX_SECTIONS],
    pub(crate) sections: Sections,
    /// Smoothing factor of the running mean square.
    pub(crate) alpha: f64,
}

/// Coefficients of the anti-alias sections (kept with the band analysis, not in [`Coefs`], so
/// a meter without bands stays small).
pub(crate) type AntiAlias = [[f64; 5]; SECTIONS];

/// The anti-alias filter and decimation factor a run with bands feeds the band analysis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decimating<'a> {
    /// Anti-alias coefficients.
    pub(crate) aa: &'a AntiAlias,
    /// Every `factor`-th evaluated sample is kept.
    pub(crate) factor: u64,
}

impl Decimating<'static> {
    /// Stand-in for runs without bands (never evaluated).
    pub(crate) const NONE: Self = Self {
        aa: &[[1.0, 0.0, 0.0, 0.0, 0.0]; SECTIONS],
        factor: 1,
    };
}

/// Filter states and accumulators of W lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lanes<const W: usize> {
    /// (s1, s2) of the weighting sections.
    w: [[[f64; W]; 2]; MAX_SECTIONS],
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
        w: [[[0.0; W]; 2]; MAX_SECTIONS],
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

/// Runs `xs` through W lanes and the first N weighting sections. EVAL: accumulate the metrics;
/// BANDS: run the anti-alias filter (and, with EVAL, write its output to `out`).
#[inline(always)]
fn run<const W: usize, const N: usize, const EVAL: bool, const BANDS: bool>(
    st: &mut Lanes<W>,
    c: &Coefs,
    aa: &AntiAlias,
    xs: &[[f64; W]],
    out: &mut [[f64; W]],
) {
    const { assert!(N >= BAND_LIMITING && N <= MAX_SECTIONS) };
    if EVAL && BANDS {
        assert!(out.len() >= xs.len());
    }
    // Every state in a local of its exact size (the used sections only): copying the whole
    // `Lanes`, sized for MAX_SECTIONS, ran the 4-lane bank 20 % slower.
    let mut ws: [[[f64; W]; 2]; N] = std::array::from_fn(|k| st.w[k]);
    let mut aas = st.aa;
    let mut part_w2 = st.part_w2;
    let mut part_bl2 = st.part_bl2;
    let mut peak = st.peak;
    let mut run = st.run;
    let mut max_ms = st.max_ms;
    let alpha = c.alpha;
    for (n, x) in xs.iter().enumerate() {
        let mut o = [0.0; W];
        for l in 0..W {
            let x = x[l];
            // Constant indices (N is a constant), so the states stay in registers.
            let [a, b] = &mut ws[0];
            let y = tick(&c.w[0], &mut a[l], &mut b[l], x);
            let [a, b] = &mut ws[1];
            let bl = tick(&c.w[1], &mut a[l], &mut b[l], y);
            let mut w = bl;
            if N > 2 {
                let [a, b] = &mut ws[2];
                w = tick(&c.w[2], &mut a[l], &mut b[l], w);
            }
            if N > 3 {
                let [a, b] = &mut ws[3];
                w = tick(&c.w[3], &mut a[l], &mut b[l], w);
            }
            if BANDS {
                let [a, b] = &mut aas[0];
                let v = tick(&aa[0], &mut a[l], &mut b[l], x);
                let [a, b] = &mut aas[1];
                let v = tick(&aa[1], &mut a[l], &mut b[l], v);
                let [a, b] = &mut aas[2];
                let v = tick(&aa[2], &mut a[l], &mut b[l], v);
                let [a, b] = &mut aas[3];
                o[l] = tick(&aa[3], &mut a[l], &mut b[l], v);
            }
            if EVAL {
                let w2 = w * w;
                part_w2[l] += w2;
                part_bl2[l] += bl * bl;
                peak[l] = peak[l].max(w.abs());
                run[l] += alpha * (w2 - run[l]);
                max_ms[l] = max_ms[l].max(run[l]);
            }
        }
        if EVAL && BANDS {
            out[n] = o;
        }
    }
    st.w[..N].copy_from_slice(&ws);
    st.aa = aas;
    st.part_w2 = part_w2;
    st.part_bl2 = part_bl2;
    st.peak = peak;
    st.run = run;
    st.max_ms = max_ms;
}

/// An instruction set for the lane kernels. All give bit-identical results (nothing is
/// fused: the same operations run, only more lanes per instruction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Simd {
    /// Portable Rust for the build target (SSE2 on baseline x86_64: two lanes per instruction).
    Scalar,
    /// AVX2 and FMA (x86_64): four lanes per instruction.
    Avx2,
    /// AVX-512F (x86_64).
    Avx512,
}

impl std::fmt::Display for Simd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Simd::Scalar => "scalar",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        })
    }
}

/// An instruction set the running CPU has: only [`Isa::detect`] and [`Isa::forced`] make one,
/// and both check the CPU, which is what makes the `unsafe` calls in [`dispatch`] sound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Isa(Simd);

impl Isa {
    /// The portable path (always available).
    pub(crate) const SCALAR: Isa = Isa(Simd::Scalar);

    /// The set meters use unless told otherwise: AVX2 when present. AVX-512 is used only when
    /// forced (its speed on these short dependency chains has not been measured; some CPUs
    /// lower their clock for it).
    pub(crate) fn detect() -> Self {
        Self::forced(Simd::Avx2).unwrap_or(Self::SCALAR)
    }

    /// `simd` if this CPU has it.
    pub(crate) fn forced(simd: Simd) -> Option<Self> {
        let ok = match simd {
            Simd::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        };
        ok.then_some(Isa(simd))
    }

    /// Which set this is.
    pub(crate) fn simd(self) -> Simd {
        self.0
    }
}

/// Defines `run` compiled out of line under the given attributes (one function per instruction
/// set).
macro_rules! outlined_run {
    ($(#[$attr:meta])* $name:ident) => {
        $(#[$attr])*
        fn $name<const W: usize, const N: usize, const EVAL: bool, const BANDS: bool>(
            st: &mut Lanes<W>,
            c: &Coefs,
            aa: &AntiAlias,
            xs: &[[f64; W]],
            out: &mut [[f64; W]],
        ) {
            run::<W, N, EVAL, BANDS>(st, c, aa, xs, out);
        }
    };
}

// The portable path is out of line too: inlined into its callers (one copy per section count)
// it made the site meter up to 30 % slower.
outlined_run!(
    #[inline(never)]
    run_scalar
);
outlined_run!(
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    run_avx2
);
outlined_run!(
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    run_avx512
);

#[inline(always)]
fn dispatch_isa<const W: usize, const N: usize, const EVAL: bool, const BANDS: bool>(
    isa: Isa,
    st: &mut Lanes<W>,
    c: &Coefs,
    aa: &AntiAlias,
    xs: &[[f64; W]],
    out: &mut [[f64; W]],
) {
    match isa.0 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Isa` holding `Avx2` is only made after detecting AVX2 and FMA on this CPU.
        Simd::Avx2 => unsafe { run_avx2::<W, N, EVAL, BANDS>(st, c, aa, xs, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Isa` holding `Avx512` is only made after detecting AVX-512F on this CPU
        // (which implies AVX2 and FMA).
        Simd::Avx512 => unsafe { run_avx512::<W, N, EVAL, BANDS>(st, c, aa, xs, out) },
        _ => run_scalar::<W, N, EVAL, BANDS>(st, c, aa, xs, out),
    }
}

#[inline(always)]
fn dispatch<const W: usize, const EVAL: bool, const BANDS: bool>(
    isa: Isa,
    st: &mut Lanes<W>,
    c: &Coefs,
    aa: &AntiAlias,
    xs: &[[f64; W]],
    out: &mut [[f64; W]],
) {
    match c.sections {
        Sections::Two => dispatch_isa::<W, 2, EVAL, BANDS>(isa, st, c, aa, xs, out),
        Sections::Three => dispatch_isa::<W, 3, EVAL, BANDS>(isa, st, c, aa, xs, out),
        Sections::Four => dispatch_isa::<W, 4, EVAL, BANDS>(isa, st, c, aa, xs, out),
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
    /// `frames[first + factor]`, … (evaluated sample j is kept when j % factor == 0), with
    /// `aa` and `factor` from `dec`.
    #[inline(always)]
    pub(crate) fn feed<const BANDS: bool>(
        &mut self,
        c: &Coefs,
        isa: Isa,
        dec: Decimating<'_>,
        mut xs: &[[f64; W]],
        out: &mut [[f64; W]],
        mut sink: impl FnMut(&[[f64; W]], usize),
    ) {
        let Decimating { aa, factor } = dec;
        while !xs.is_empty() {
            if self.settle_left > 0 {
                let k = (self.settle_left.min(xs.len() as u64)) as usize;
                dispatch::<W, false, BANDS>(isa, &mut self.lanes, c, aa, &xs[..k], &mut []);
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
                dispatch::<W, true, true>(isa, &mut self.lanes, c, aa, now, &mut out[..k]);
                sink(&out[..k], ((factor - self.n % factor) % factor) as usize);
            } else {
                dispatch::<W, true, false>(isa, &mut self.lanes, c, aa, now, &mut []);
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
    use crate::WeightingFilter;
    use crate::antialias::Decimation;
    use crate::weightings::W_H;

    /// Every instruction set this CPU has gives bit-identical results to the scalar path, and
    /// W = 4 lanes give the same as W = 1 per lane.
    #[test]
    fn every_isa_and_width_agrees_bitwise() {
        let fs = 20_000.0;
        let dec = Decimation::new(fs);
        let (w, n) = WeightingFilter::new(&W_H, fs).unwrap().section_coefs();
        let c = Coefs {
            w,
            sections: Sections::of(n).unwrap(),
            alpha: 1e-3,
        };
        let aa = dec.coefs();
        let dec = Decimating { aa: &aa, factor: 6 };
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
            core.feed::<true>(&c, isa, dec, &xs, &mut out, |o, first| {
                kept.extend(o.iter().skip(first).step_by(6).copied());
            });
            (core.lanes, kept)
        };
        let (base, base_kept) = run_with(Isa::SCALAR);
        assert!(!base_kept.is_empty());
        let mut ran = Vec::new();
        for simd in [Simd::Avx2, Simd::Avx512] {
            let Some(isa) = Isa::forced(simd) else {
                continue;
            };
            assert_eq!(isa.simd(), simd);
            let (fast, fast_kept) = run_with(isa);
            assert_eq!(format!("{base:?}"), format!("{fast:?}"), "{simd}");
            assert_eq!(base_kept, fast_kept, "{simd}");
            ran.push(simd);
        }
        #[cfg(target_arch = "x86_64")]
        {
            let has = |f: bool, s: Simd| !f || ran.contains(&s);
            assert!(has(std::arch::is_x86_feature_detected!("avx2"), Simd::Avx2));
            assert!(has(
                std::arch::is_x86_feature_detected!("avx512f"),
                Simd::Avx512
            ));
        }
        eprintln!("compared with the scalar path: {ran:?}");
        for l in 0..4 {
            let one: Vec<[f64; 1]> = xs.iter().map(|x| [x[l]]).collect();
            let mut core = Core::<1>::new(300);
            let mut out = vec![[0.0; 1]; 100];
            let mut kept = Vec::new();
            core.feed::<true>(&c, Isa::SCALAR, dec, &one, &mut out, |o, first| {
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
