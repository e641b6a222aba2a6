//! Per-site vibration metrics over a stream of blocks.
//!
//! A [`SiteMeter`] takes the raw (unweighted) acceleration of one measurement site, in m/s²,
//! block by block, and accumulates everything in fixed-size state (memory does not grow with
//! the signal length):
//!
//! - the weighted r.m.s. a_w (ISO 5349-1 clause 4.2, eq. A.1, with the meter's
//!   [`WeightingSpec`], W_h for hand-arm vibration) and the band-limited unweighted r.m.s.
//!   (the spec's band-limiting stages alone, W_h-bl for W_h);
//! - the MTVV: the maximum of the running r.m.s. of the weighted signal, exponential averaging
//!   with τ = 1 s (ISO 8041-1 / ISO 2631-1 eq. 3);
//! - the weighted peak and crest factor;
//! - the one-third-octave band r.m.s. 6.3–1250 Hz (unweighted and weighted), from a
//!   Welch-averaged power spectrum (Hann window, 50 % overlap, bins ≤ 0.25 Hz) of the signal
//!   low-passed by an elliptic anti-alias filter and decimated to ≈ 3.3–4 kHz.
//!
//! [`MeterBank`] runs several sites in lockstep (SIMD across channels) with bit-identical
//! results.
//!
//! The first `settle_s` seconds run through the filters (so their transient dies out) but are
//! left out of every metric.

use crate::antialias::Decimation;
use crate::kernel::{AntiAlias, BAND_LIMITING, Coefs, Core, Decimating, Isa, Sections};
use crate::welch::{WelchChannel, WelchPlan, WelchWork};
use crate::{IsoError, MAX_SECTIONS, WeightingFilter, WeightingSpec};
use std::sync::Arc;

pub use crate::kernel::Simd;

/// Time constant of the exponential running r.m.s. used for the MTVV, s.
pub const RUNNING_RMS_TAU_S: f64 = 1.0;
/// Widest FFT bin the band analysis uses, Hz (the 6.3 Hz band is 1.46 Hz wide).
pub const MAX_BIN_WIDTH_HZ: f64 = 0.25;
use crate::bands::THIRD_OCTAVE_CENTRES_HZ as NOMINAL;
pub use crate::bands::{BAND_NUMBERS, N_BANDS};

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
    /// Weighted r.m.s. acceleration in the band, m/s² (each spectral bin weighted by the
    /// exact analog |W(f)|² of the meter's weighting).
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
    /// Weighted r.m.s. acceleration a_w, m/s² (ISO 5349-1 eq. A.1).
    pub a_w_rms: f64,
    /// r.m.s. of the band-limited (unweighted) signal, m/s².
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

/// Samples per lane the kernels run between bookkeeping steps (scratch buffers hold this many
/// frames).
const CHUNK: usize = 256;

/// Channels per lockstep group of a [`MeterBank`]: one AVX2 register of f64 (two SSE2
/// registers). Wider groups (8 lanes) ran no faster: the filter states no longer fit in the
/// 16 vector registers.
const LANES: usize = 4;

fn check_settle(settle_s: f64) -> Result<(), IsoError> {
    if !settle_s.is_finite() || settle_s < 0.0 {
        return Err(IsoError::SettleTime { settle_s });
    }
    Ok(())
}

fn coefs(spec: &'static WeightingSpec, fs: f64) -> Result<Coefs, IsoError> {
    let filter = WeightingFilter::new(spec, fs)?;
    let (w, n) = filter.section_coefs();
    let sections = Sections::of(n)
        .filter(|_| spec.band_limiting_sections() == BAND_LIMITING)
        .ok_or_else(|| IsoError::WeightingSpec {
            name: spec.name.to_string(),
            reason: format!(
                "a meter needs exactly the band-limiting high-pass and low-pass first and \
                 {BAND_LIMITING} to {MAX_SECTIONS} sections in all (it has {n} sections, {} \
                 band-limiting)",
                spec.band_limiting_sections()
            ),
        })?;
    Ok(Coefs {
        w,
        sections,
        alpha: 1.0 - (-1.0 / (RUNNING_RMS_TAU_S * fs)).exp(),
    })
}

fn metrics_of<const W: usize>(core: &Core<W>, l: usize, fs: f64, bands: Vec<Band>) -> SiteMetrics {
    let (sw2, sbl2) = core.lanes.sums(l);
    let n = core.n.max(1) as f64;
    let a_w_rms = (sw2 / n).sqrt();
    let peak = core.lanes.peak[l];
    SiteMetrics {
        a_w_rms,
        a_bl_rms: (sbl2 / n).sqrt(),
        mtvv: core.lanes.max_ms[l].sqrt(),
        peak_w: peak,
        crest_factor: if a_w_rms > 0.0 { peak / a_w_rms } else { 0.0 },
        duration_s: core.n as f64 / fs,
        samples: core.n,
        bands,
    }
}

/// The band analysis of one [`SiteMeter`].
#[derive(Clone)]
struct SiteBands {
    dec: Decimation,
    aa: AntiAlias,
    plan: Arc<WelchPlan>,
    work: WelchWork,
    welch: WelchChannel,
    out: Vec<[f64; 1]>,
}

/// Streaming per-site meter: see the [module docs](self).
///
/// `process` allocates nothing. Without bands the state is a few hundred bytes inline; with
/// bands add the Welch buffers of the decimated signal (about 32 bytes per FFT point, the FFT
/// having ≈ 4·fs_d points for fs_d ≈ 4–5 kHz: ≈ 0.6 MB at any rate from 8 to 51.2 kHz, see
/// [`SiteMeter::heap_bytes`]). The FFT plan and window are shared by all meters with the same
/// FFT length. Memory does not grow with the signal length.
///
/// For several sites sampled together, [`MeterBank`] gives the same results several times
/// faster.
#[derive(Clone)]
pub struct SiteMeter {
    spec: &'static WeightingSpec,
    fs: f64,
    coefs: Coefs,
    core: Core<1>,
    bands: Option<Box<SiteBands>>,
}

impl std::fmt::Debug for SiteMeter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SiteMeter")
            .field("weighting", &self.spec.name)
            .field("sample_rate_hz", &self.fs)
            .field("settle_samples_left", &self.core.settle_left)
            .field("samples", &self.core.n)
            .field("bands", &self.bands.is_some())
            .finish()
    }
}

impl SiteMeter {
    /// A meter for the weighting `spec` with one-third-octave band analysis.
    ///
    /// `sample_rate_hz` in Hz (≥ 2500, see [`WeightingFilter::new`]); `settle_s`, in s, is the
    /// initial time left out of every metric while the filters settle (≥ 0; 1/f1 ≈ 0.16 s is
    /// the high-pass time scale, 1–2 s is a safe choice).
    ///
    /// ```
    /// use havsim_iso::{analog_magnitude, metrics::SiteMeter, weightings::W_H};
    /// let fs = 10_000.0;
    /// let mut meter = SiteMeter::new(&W_H, fs, 1.0)?;
    /// let x: Vec<f64> = (0..(6.0 * fs) as usize)
    ///     .map(|i| 2.0 * (2.0 * std::f64::consts::PI * 125.0 * i as f64 / fs).sin())
    ///     .collect();
    /// meter.process(&x);
    /// let m = meter.finish();
    /// let want = 2.0 / 2f64.sqrt() * analog_magnitude(&W_H, 125.0);
    /// assert!((m.a_w_rms - want).abs() < 1e-3 * want);
    /// assert_eq!(m.bands.len(), 24);
    /// # Ok::<(), havsim_iso::IsoError>(())
    /// ```
    ///
    /// # Errors
    /// [`IsoError::SampleRate`], [`IsoError::SettleTime`] or [`IsoError::WeightingSpec`] (a
    /// meter needs the two band-limiting sections first and 2 to 4 sections in all).
    pub fn new(
        spec: &'static WeightingSpec,
        sample_rate_hz: f64,
        settle_s: f64,
    ) -> Result<Self, IsoError> {
        let mut m = Self::without_bands(spec, sample_rate_hz, settle_s)?;
        let dec = Decimation::new(sample_rate_hz);
        let plan = WelchPlan::get(WelchPlan::length_for(dec.rate_hz));
        m.bands = Some(Box::new(SiteBands {
            work: WelchWork::new(&plan),
            welch: WelchChannel::new(&plan),
            out: vec![[0.0]; CHUNK],
            aa: dec.coefs(),
            dec,
            plan,
        }));
        Ok(m)
    }

    /// A meter without the band analysis (faster, a few hundred bytes of state):
    /// [`SiteMetrics::bands`] will be empty.
    ///
    /// # Errors
    /// As [`SiteMeter::new`].
    pub fn without_bands(
        spec: &'static WeightingSpec,
        sample_rate_hz: f64,
        settle_s: f64,
    ) -> Result<Self, IsoError> {
        let coefs = coefs(spec, sample_rate_hz)?;
        check_settle(settle_s)?;
        Ok(Self {
            spec,
            fs: sample_rate_hz,
            coefs,
            core: Core::new((settle_s * sample_rate_hz).round() as u64),
            bands: None,
        })
    }

    /// The sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// The weighting the meter applies.
    pub fn spec(&self) -> &'static WeightingSpec {
        self.spec
    }

    /// FFT bin width of the band analysis, Hz (`None` without bands).
    pub fn bin_width_hz(&self) -> Option<f64> {
        self.bands.as_ref().map(|b| b.dec.rate_hz / b.plan.n as f64)
    }

    /// Sample rate of the decimated signal the band spectrum is taken of, Hz (`None` without
    /// bands; equal to the sample rate below about 7 kHz, where there is no decimation).
    pub fn band_sample_rate_hz(&self) -> Option<f64> {
        self.bands.as_ref().map(|b| b.dec.rate_hz)
    }

    /// Heap memory this meter owns, bytes (0 without bands). The FFT plan and window, shared
    /// with every other meter of the same FFT length, are not counted.
    pub fn heap_bytes(&self) -> usize {
        self.bands.as_ref().map_or(0, |b| {
            std::mem::size_of::<SiteBands>()
                + b.work.heap_bytes()
                + b.welch.heap_bytes()
                + b.out.capacity() * 8
        })
    }

    /// Feeds a block of raw (unweighted) site acceleration, m/s². Any block size; the result
    /// does not depend on how the signal is split into blocks.
    pub fn process(&mut self, block: &[f64]) {
        let (xs, _) = block.as_chunks::<1>();
        match self.bands.as_deref_mut() {
            None => self.core.feed::<false>(
                &self.coefs,
                Isa::SCALAR,
                Decimating::NONE,
                xs,
                &mut [],
                |_, _| {},
            ),
            Some(SiteBands {
                dec,
                aa,
                plan,
                work,
                welch,
                out,
            }) => {
                let factor = dec.factor;
                let dec = Decimating {
                    aa,
                    factor: factor as u64,
                };
                self.core
                    .feed::<true>(&self.coefs, Isa::SCALAR, dec, xs, out, |o, first| {
                        welch.push_lane(plan, work, o, 0, first, factor);
                    });
            }
        }
    }

    /// The metrics so far (the meter can go on afterwards). All zero before any evaluated
    /// sample.
    pub fn finish(&self) -> SiteMetrics {
        let bands = match &self.bands {
            None => Vec::new(),
            Some(b) => b.welch.bands(&b.plan, &b.dec, self.spec),
        };
        metrics_of(&self.core, 0, self.fs, bands)
    }
}

/// Where a bank's samples come from.
trait FrameSource {
    /// Writes samples pos..pos + xs.len() of channels first..first + used into lanes 0..used.
    fn fill<const W: usize>(&self, xs: &mut [[f64; W]], first: usize, used: usize, pos: usize);
}

/// One slice per channel.
struct Planar<'a>(&'a [&'a [f64]]);

impl FrameSource for Planar<'_> {
    #[inline(always)]
    fn fill<const W: usize>(&self, xs: &mut [[f64; W]], first: usize, used: usize, pos: usize) {
        let k = xs.len();
        if used == W {
            // Frame by frame: W loads, one W-wide store.
            let src: [&[f64]; W] = std::array::from_fn(|l| &self.0[first + l][pos..pos + k]);
            for (n, d) in xs.iter_mut().enumerate() {
                *d = std::array::from_fn(|l| src[l][n]);
            }
        } else {
            for (l, src) in self.0[first..first + used].iter().enumerate() {
                for (d, &v) in xs.iter_mut().zip(&src[pos..pos + k]) {
                    d[l] = v;
                }
            }
        }
    }
}

/// Frames of k channels.
struct Interleaved<'a> {
    frames: &'a [f64],
    k: usize,
}

impl FrameSource for Interleaved<'_> {
    #[inline(always)]
    fn fill<const W: usize>(&self, xs: &mut [[f64; W]], first: usize, used: usize, pos: usize) {
        let k = self.k;
        for (d, f) in xs.iter_mut().zip(self.frames[pos * k..].chunks_exact(k)) {
            d[..used].copy_from_slice(&f[first..first + used]);
        }
    }
}

/// A group of W channels run in lockstep, with its transposition scratch.
#[derive(Clone)]
struct Group<const W: usize> {
    first: usize,
    used: usize,
    core: Core<W>,
    xs: Vec<[f64; W]>,
    out: Vec<[f64; W]>,
}

impl<const W: usize> Group<W> {
    fn new(first: usize, used: usize, settle: u64, bands: bool) -> Self {
        Self {
            first,
            used,
            core: Core::new(settle),
            xs: vec![[0.0; W]; CHUNK],
            out: vec![[0.0; W]; if bands { CHUNK } else { 0 }],
        }
    }

    fn heap_bytes(&self) -> usize {
        (self.xs.capacity() + self.out.capacity()) * W * 8
    }

    /// Runs `len` samples of the group's channels from `src` (lanes ≥ used stay zero).
    fn run(
        &mut self,
        len: usize,
        c: &Coefs,
        isa: Isa,
        bands: Option<&mut BankBands>,
        src: &impl FrameSource,
    ) {
        let mut pos = 0;
        match bands {
            None => {
                while pos < len {
                    let k = CHUNK.min(len - pos);
                    let xs = &mut self.xs[..k];
                    src.fill(xs, self.first, self.used, pos);
                    self.core
                        .feed::<false>(c, isa, Decimating::NONE, xs, &mut [], |_, _| {});
                    pos += k;
                }
            }
            Some(b) => {
                let factor = b.dec.factor;
                let dec = Decimating {
                    aa: &b.aa,
                    factor: factor as u64,
                };
                let chans = &mut b.welch[self.first..self.first + self.used];
                while pos < len {
                    let k = CHUNK.min(len - pos);
                    let xs = &mut self.xs[..k];
                    src.fill(xs, self.first, self.used, pos);
                    self.core
                        .feed::<true>(c, isa, dec, xs, &mut self.out, |o, first| {
                            for (l, ch) in chans.iter_mut().enumerate() {
                                ch.push_lane(&b.plan, &mut b.work, o, l, first, factor);
                            }
                        });
                    pos += k;
                }
            }
        }
    }
}

/// Band analysis of a [`MeterBank`]: one Welch state per channel, shared work buffers.
#[derive(Clone)]
struct BankBands {
    dec: Decimation,
    aa: AntiAlias,
    plan: Arc<WelchPlan>,
    work: WelchWork,
    welch: Vec<WelchChannel>,
}

/// K site meters run in lockstep: the same metrics as K independent [`SiteMeter`]s
/// (bit-identical: every channel goes through exactly the same floating-point operations), but
/// with the filter states of 4 channels in one `[f64; 4]` array so that each operation is
/// a SIMD instruction across channels. AVX2 is used when the CPU has it (detected at run time);
/// otherwise the portable build (SSE2 on x86_64: two channels per instruction);
/// [`MeterBank::with_simd`] forces a set, e.g. to test each against the others.
///
/// Input is planar ([`MeterBank::process`]: one slice per channel) or interleaved
/// ([`MeterBank::process_interleaved`]). `process` allocates nothing. With bands, each channel
/// owns its Welch segment buffer and power accumulator (≈ 12 bytes per FFT point, ≈ 0.25 MB
/// at 8–51.2 kHz) and the FFT work buffers are shared by the bank.
///
/// ```
/// use havsim_iso::metrics::{MeterBank, SiteMeter};
/// use havsim_iso::weightings::W_H;
/// let fs = 10_000.0;
/// let sig: Vec<Vec<f64>> = (0..4)
///     .map(|c| (0..30_000).map(|i| ((i * (c + 3)) % 17) as f64 - 8.0).collect())
///     .collect();
/// let mut bank = MeterBank::new(&W_H, 4, fs, 1.0, false)?;
/// let planar: Vec<&[f64]> = sig.iter().map(|s| s.as_slice()).collect();
/// bank.process(&planar);
/// let m = bank.finish();
/// let mut one = SiteMeter::without_bands(&W_H, fs, 1.0)?;
/// one.process(&sig[2]);
/// assert_eq!(m[2], one.finish());
/// # Ok::<(), havsim_iso::IsoError>(())
/// ```
#[derive(Clone)]
pub struct MeterBank {
    spec: &'static WeightingSpec,
    channels: usize,
    fs: f64,
    coefs: Coefs,
    isa: Isa,
    groups: Vec<Group<LANES>>,
    bands: Option<Box<BankBands>>,
}

impl std::fmt::Debug for MeterBank {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeterBank")
            .field("weighting", &self.spec.name)
            .field("channels", &self.channels)
            .field("sample_rate_hz", &self.fs)
            .field("bands", &self.bands.is_some())
            .field("simd", &self.simd())
            .finish()
    }
}

impl MeterBank {
    /// `channels` meters for the weighting `spec` at `sample_rate_hz` (Hz, ≥ 2500), dropping
    /// the first `settle_s` seconds (as [`SiteMeter::new`]); `bands`: with the one-third-octave
    /// band analysis.
    ///
    /// # Errors
    /// [`IsoError::SampleRate`], [`IsoError::SettleTime`], [`IsoError::WeightingSpec`] (as
    /// [`SiteMeter::new`]), or [`IsoError::Invalid`] for zero channels.
    pub fn new(
        spec: &'static WeightingSpec,
        channels: usize,
        sample_rate_hz: f64,
        settle_s: f64,
        bands: bool,
    ) -> Result<Self, IsoError> {
        let coefs = coefs(spec, sample_rate_hz)?;
        check_settle(settle_s)?;
        if channels == 0 {
            return Err(IsoError::Invalid(
                "a meter bank needs at least one channel (one per measurement site)".into(),
            ));
        }
        let settle = (settle_s * sample_rate_hz).round() as u64;
        let groups = (0..channels)
            .step_by(LANES)
            .map(|first| Group::new(first, (channels - first).min(LANES), settle, bands))
            .collect();
        let bands = bands.then(|| {
            let dec = Decimation::new(sample_rate_hz);
            let plan = WelchPlan::get(WelchPlan::length_for(dec.rate_hz));
            Box::new(BankBands {
                work: WelchWork::new(&plan),
                welch: (0..channels).map(|_| WelchChannel::new(&plan)).collect(),
                aa: dec.coefs(),
                dec,
                plan,
            })
        });
        Ok(Self {
            spec,
            channels,
            fs: sample_rate_hz,
            coefs,
            isa: Isa::detect(),
            groups,
            bands,
        })
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// The weighting the meters apply.
    pub fn spec(&self) -> &'static WeightingSpec {
        self.spec
    }

    /// The SIMD instruction set in use.
    pub fn simd(&self) -> Simd {
        self.isa.simd()
    }

    /// The bank with its instruction set forced to `simd` instead of the detected one (every
    /// set gives bit-identical results; this is for tests and benchmarks).
    ///
    /// ```
    /// use havsim_iso::{Simd, metrics::MeterBank, weightings::W_H};
    /// let bank = MeterBank::new(&W_H, 2, 10_000.0, 1.0, false)?.with_simd(Simd::Scalar)?;
    /// assert_eq!(bank.simd(), Simd::Scalar);
    /// # Ok::<(), havsim_iso::IsoError>(())
    /// ```
    ///
    /// # Errors
    /// [`IsoError::SimdUnavailable`] if this CPU does not have `simd`.
    pub fn with_simd(mut self, simd: Simd) -> Result<Self, IsoError> {
        self.isa = Isa::forced(simd).ok_or(IsoError::SimdUnavailable { simd })?;
        Ok(self)
    }

    /// FFT bin width of the band analysis, Hz (`None` without bands).
    pub fn bin_width_hz(&self) -> Option<f64> {
        self.bands.as_ref().map(|b| b.dec.rate_hz / b.plan.n as f64)
    }

    /// Sample rate of the decimated band signal, Hz (`None` without bands).
    pub fn band_sample_rate_hz(&self) -> Option<f64> {
        self.bands.as_ref().map(|b| b.dec.rate_hz)
    }

    /// Heap memory the bank owns, bytes (the shared FFT plan and window not counted).
    pub fn heap_bytes(&self) -> usize {
        let groups: usize = self
            .groups
            .iter()
            .map(|g| g.heap_bytes() + std::mem::size_of::<Group<LANES>>())
            .sum();
        groups
            + self.bands.as_ref().map_or(0, |b| {
                std::mem::size_of::<BankBands>()
                    + b.work.heap_bytes()
                    + b.welch.iter().map(WelchChannel::heap_bytes).sum::<usize>()
            })
    }

    /// Feeds one block per channel (planar): `inputs[c]` is the raw (unweighted) acceleration
    /// of channel c, m/s². Any block length; the result does not depend on the split.
    ///
    /// # Panics
    /// If `inputs.len()` is not the number of channels or the slices differ in length.
    pub fn process(&mut self, inputs: &[&[f64]]) {
        assert_eq!(
            inputs.len(),
            self.channels,
            "MeterBank::process: one input slice per channel"
        );
        let len = inputs[0].len();
        assert!(
            inputs.iter().all(|x| x.len() == len),
            "MeterBank::process: all channels' blocks must have the same length"
        );
        self.run(len, &Planar(inputs));
    }

    /// Feeds interleaved frames: `frames[i·K + c]` is sample i of channel c (K channels).
    ///
    /// # Panics
    /// If `frames.len()` is not a multiple of the number of channels.
    pub fn process_interleaved(&mut self, frames: &[f64]) {
        let k = self.channels;
        assert!(
            frames.len().is_multiple_of(k),
            "MeterBank::process_interleaved: the length must be a multiple of the channel count"
        );
        self.run(frames.len() / k, &Interleaved { frames, k });
    }

    fn run(&mut self, len: usize, src: &impl FrameSource) {
        let (c, isa) = (&self.coefs, self.isa);
        for g in &mut self.groups {
            g.run(len, c, isa, self.bands.as_deref_mut(), src);
        }
    }

    /// The metrics of every channel so far, in channel order.
    pub fn finish(&self) -> Vec<SiteMetrics> {
        let mut out = Vec::with_capacity(self.channels);
        for g in &self.groups {
            self.finish_group(g, &mut out);
        }
        out
    }

    fn finish_group<const W: usize>(&self, g: &Group<W>, out: &mut Vec<SiteMetrics>) {
        for l in 0..g.used {
            let bands = match &self.bands {
                None => Vec::new(),
                Some(b) => b.welch[g.first + l].bands(&b.plan, &b.dec, self.spec),
            };
            out.push(metrics_of(&g.core, l, self.fs, bands));
        }
    }
}
