//! Replay: one pass over a signal drives every model (bare and gloves), and W_h meters at the
//! handle and at each body site accumulate the ISO 5349 metrics.
//!
//! Per block of frames: the drive axis (z_h) feeds each model's discretised simulator; the
//! simulator writes the site accelerations, one contiguous slice per site; a SIMD bank of W_h
//! meters ([`MeterBank`]) weights and accumulates the handle and every site. Nothing grows with
//! the signal's length. With `parallel`, reading and simulating run on one core while the
//! metering of the previous block runs on another.

use havsim_iso::metrics::{MeterBank, SiteMeter, SiteMetrics};
use havsim_iso::weightings::W_H;
use havsim_model::{Model, Site};
use havsim_signal::SignalSource;
use havsim_sim::{Integrator, MultiSimulator, Simulator};
use serde::Serialize;

use crate::JobError;

/// Seconds of pre-roll (the first frame held constant) before a recording with a DC offset:
/// the slowest decay of model and filters is ~0.07 s, so after 1 s what is left of the
/// start-up step is below 1e-6 of it.
pub const PREROLL_S: f64 = 1.0;

/// Most pre-roll frames, whatever the sample rate (1 s at 1 MHz): a tiny file declaring 1 GHz
/// would otherwise pre-roll 10⁹ frames.
pub const MAX_PREROLL_FRAMES: usize = 1 << 20;

/// Most work one replay may take, in state updates (frames × total model states, the pre-roll
/// included): 10¹² is ~25 min of one core; an 8-hour recording at 25.6 kHz through three gloved
/// models is 1.2·10¹¹.
pub const MAX_WORK: f64 = 1e12;

/// Frames per block: large enough to amortise per-block work, small enough to stay in cache.
pub const BLOCK_FRAMES: usize = 8192;

/// What a replay computes.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// Body sites to evaluate (those a model lacks are skipped for it).
    pub sites: Vec<Site>,
    /// Seconds dropped at the start of every meter (start-up transient), s.
    pub settle_s: f64,
    /// Exact stepping or the ode_solvers reference.
    pub integrator: Integrator,
    /// Compute one-third-octave band spectra (for plots; costs time).
    pub bands: bool,
    /// Daily exposure duration, h: when set, A(8) is reported at every site.
    pub daily_hours: Option<f64>,
    /// Read and simulate on one thread while another meters (two cores); results are
    /// identical either way.
    pub parallel: bool,
    /// Plans shared between replays (a batch plans each model once per sample rate).
    pub plans: Option<std::sync::Arc<PlanCache>>,
}

/// Planned fused simulators, keyed by the models' names, their sites and the sample rate:
/// planning (matrix exponentials, modal form, band-correction fit) costs milliseconds per
/// model, so a batch of many short clips plans each model once. Model names are unique within
/// a job ([`crate::models::load_models`] checks), which makes them a sound key there.
#[derive(Debug, Default)]
pub struct PlanCache {
    plans: std::sync::Mutex<Vec<(String, MultiSimulator)>>,
}

impl PlanCache {
    fn get_or_plan(
        &self,
        spec: &[(&Model, &[Site])],
        fs: f64,
    ) -> Result<MultiSimulator, havsim_sim::SimError> {
        let mut key = format!("{:x}", fs.to_bits());
        for (m, sites) in spec {
            key.push('|');
            key.push_str(&m.name);
            for s in *sites {
                key.push(',');
                key.push_str(s.as_str());
            }
        }
        if let Ok(plans) = self.plans.lock()
            && let Some((_, m)) = plans.iter().find(|(k, _)| *k == key)
        {
            return Ok(m.clone());
        }
        let m = MultiSimulator::new(spec, fs)?;
        if let Ok(mut plans) = self.plans.lock() {
            plans.push((key, m.clone()));
        }
        Ok(m)
    }
}

impl Default for ReplayOptions {
    fn default() -> Self {
        ReplayOptions {
            sites: vec![Site::Fingers, Site::Palm, Site::Forearm],
            settle_s: 0.0,
            integrator: Integrator::Exact,
            bands: false,
            daily_hours: None,
            parallel: true,
            plans: None,
        }
    }
}

/// One axis of the handle signal with its W_h-weighted r.m.s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisValue {
    /// Channel name.
    pub channel: String,
    /// W_h-weighted r.m.s. a_hw, m/s².
    pub a_hw: f64,
}

/// What the signal was, and the handle's vibration total value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalSummary {
    /// File path or synthetic profile description.
    pub source: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Duration read, s.
    pub duration_s: f64,
    /// Seconds dropped at the start of every meter, s.
    pub settle_s: f64,
    /// The channel that drives the model (the z_h axis).
    pub drive_channel: String,
    /// W_h-weighted r.m.s. of the drive axis at the handle, m/s².
    pub a_hw_drive: f64,
    /// The three axes, when the signal has them.
    pub axes: Option<Vec<AxisValue>>,
    /// Vibration total value at the handle a_hv, m/s²: √(Σ a_hw²) over three axes, or the
    /// drive axis times `axis_factor`.
    pub a_hv: f64,
    /// ISO 5349-2 factor applied to a single measured axis (1.0 when three axes were used).
    pub axis_factor: f64,
    /// How a_hv was obtained, in words.
    pub a_hv_method: String,
    /// The unit the samples were read in (`m/s²`, `g`, `mm/s²`) and where it came from
    /// (`header`, `--units`, `default`, `internal`).
    pub units: String,
    /// Where [`SignalSummary::units`] came from.
    pub units_source: String,
    /// The unit as a type, for checks (plausibility) downstream.
    #[serde(skip)]
    pub units_applied: havsim_signal::Units,
    /// How the file was read (which channel and why, ...).
    pub notes: Vec<String>,
    /// Warnings about the signal and the simulation (clipping, DC offset, low sample rate, ...).
    pub warnings: Vec<String>,
}

/// One-third-octave band value at a site.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandValue {
    /// Nominal centre frequency, Hz.
    pub nominal_hz: f64,
    /// Unweighted band r.m.s., m/s².
    pub rms: f64,
    /// W_h-weighted band r.m.s., m/s².
    pub weighted_rms: f64,
}

/// The metrics at one site for one glove.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SiteResult {
    /// `bare` or the glove's name.
    pub glove: String,
    /// `handle` or a body site.
    pub site: String,
    /// W_h-weighted r.m.s. a_w, m/s² (single z_h axis).
    pub a_w_rms: f64,
    /// Band-limited (W_h-bl) unweighted r.m.s., m/s².
    pub a_bl_rms: f64,
    /// Maximum transient vibration value: largest 1 s running r.m.s. of the weighted signal, m/s².
    pub mtvv: f64,
    /// Peak of the weighted signal over its r.m.s.
    pub crest_factor: f64,
    /// a_w,site / a_w,handle (of the drive axis), dimensionless.
    pub transmissibility: f64,
    /// Change of a_w at this site against the bare hand, % (negative: the glove helps).
    pub change_vs_bare_pct: Option<f64>,
    /// With a daily duration: A(8) this exposure would give, m/s². At the handle it is the
    /// compliance value, from a_hv; at a body site it is a model estimate from the site's a_w.
    pub a8: Option<f64>,
    /// What `a8` is computed from: `a_hv` at the handle (all axes, or the drive axis times the
    /// axis factor: the compliance value), `a_w` at a body site (its single z_h axis).
    pub a8_from: &'static str,
    /// One-third-octave bands 6.3–1250 Hz, when asked for.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bands: Vec<BandValue>,
}

/// Everything a replay reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayResult {
    /// The signal.
    pub signal: SignalSummary,
    /// Daily duration used for A(8), h.
    pub daily_hours: Option<f64>,
    /// Integrator used.
    pub integrator: String,
    /// Per glove, per site (handle first).
    pub results: Vec<SiteResult>,
    /// What these numbers are.
    pub note: String,
}

/// The statement every transmitted value carries.
pub const MODEL_ESTIMATE_NOTE: &str = "Values at the fingers, palm and forearm are model estimates of transmitted vibration (single z_h axis); ISO 5349 gives no credit for gloves, and the A(8) for compliance is the handle's.";

/// The discretised models of a replay: one fused kernel for exact stepping, or one simulator
/// per model (the dense and Dopri5 references). Either writes the same planar rows.
enum Engine {
    Fused(MultiSimulator),
    Each(Vec<(Simulator, usize)>),
}

impl Engine {
    /// `Err` once a simulator failed (Dopri5 on an interval).
    fn status(&self) -> Result<(), havsim_sim::SimError> {
        match self {
            Engine::Fused(_) => Ok(()),
            Engine::Each(sims) => sims.iter().try_for_each(|(s, _)| s.status()),
        }
    }

    fn process(&mut self, u: &[f64], y: &mut [f64]) {
        match self {
            Engine::Fused(m) => m.process(u, y),
            Engine::Each(sims) => {
                let mut at = 0;
                for (sim, rows) in sims {
                    let len = *rows * u.len();
                    sim.process(u, &mut y[at..at + len]);
                    at += len;
                }
            }
        }
    }
}

/// One block in flight between the two stages: the drive axis, the other two axes (when three
/// are present) and the simulated site rows, all planar.
struct Block {
    n: usize,
    u: Vec<f64>,
    axes: Vec<f64>,
    y: Vec<f64>,
}

/// Stage 1: read a block and simulate it. Returns false at the end of the signal.
struct Producer<'a> {
    source: &'a mut dyn SignalSource,
    engine: Option<Engine>,
    frames: Vec<f64>,
    ch: usize,
    drive: usize,
    other_axes: Vec<usize>,
    /// Frames of pre-roll still to send (see [`PREROLL_S`]).
    preroll_left: usize,
    /// Per channel, the value the pre-roll holds: the first frame, m/s².
    start: Vec<f64>,
    /// The first block, read ahead to learn the first frame, not yet sent.
    stashed: Option<usize>,
}

impl Producer<'_> {
    fn fill(&mut self, b: &mut Block) -> Result<bool, JobError> {
        let ch = self.ch;
        let n = if self.preroll_left > 0 {
            let n = self.preroll_left.min(BLOCK_FRAMES);
            self.preroll_left -= n;
            b.u[..n].fill(self.start[self.drive]);
            for (a, &c) in self.other_axes.iter().enumerate() {
                b.axes[a * n..(a + 1) * n].fill(self.start[c]);
            }
            n
        } else {
            let n = match self.stashed.take() {
                Some(n) => n,
                None => self.source.read_frames(&mut self.frames)?,
            };
            if n == 0 {
                b.n = 0;
                return Ok(false);
            }
            for (k, v) in b.u[..n].iter_mut().enumerate() {
                *v = self.frames[k * ch + self.drive];
            }
            for (a, &c) in self.other_axes.iter().enumerate() {
                for (k, v) in b.axes[a * n..(a + 1) * n].iter_mut().enumerate() {
                    *v = self.frames[k * ch + c];
                }
            }
            n
        };
        b.n = n;
        if let Some(engine) = &mut self.engine {
            let rows = b.y.len() / BLOCK_FRAMES;
            engine.process(&b.u[..n], &mut b.y[..rows * n]);
        }
        Ok(true)
    }
}

/// Stage 2: W_h meters on the handle (channel 0) and every simulated row, one SIMD bank, and
/// plain meters on the two other handle axes.
struct Consumer {
    bank: MeterBank,
    axis_meters: Vec<SiteMeter>,
}

impl Consumer {
    fn take(&mut self, b: &Block) {
        let n = b.n;
        let rows = b.y.len() / BLOCK_FRAMES;
        let mut inputs: [&[f64]; 64] = [&[]; 64];
        inputs[0] = &b.u[..n];
        for r in 0..rows {
            inputs[1 + r] = &b.y[r * n..(r + 1) * n];
        }
        self.bank.process(&inputs[..1 + rows]);
        for (a, m) in self.axis_meters.iter_mut().enumerate() {
            m.process(&b.axes[a * n..(a + 1) * n]);
        }
    }
}

/// Most rows one replay can meter (models × sites); 63 is 21 gloves at three sites.
pub const MAX_ROWS: usize = 63;

fn meter(fs: f64, settle: f64, bands: bool) -> Result<SiteMeter, JobError> {
    Ok(if bands {
        SiteMeter::new(&W_H, fs, settle)?
    } else {
        SiteMeter::without_bands(&W_H, fs, settle)?
    })
}

/// Replays `source` through every model. With no models, only the handle is evaluated.
pub fn replay(
    source: &mut dyn SignalSource,
    models: &[Model],
    opts: &ReplayOptions,
) -> Result<ReplayResult, JobError> {
    let info = source.info().clone();
    let fs = info.sample_rate_hz;
    let ch = info.channels();
    if !(opts.settle_s.is_finite() && opts.settle_s >= 0.0) {
        return Err(JobError::Invalid(format!(
            "--settle must be a time >= 0 s, not {}",
            opts.settle_s
        )));
    }
    let mut warnings: Vec<String> = info.warnings.iter().map(|w| w.to_string()).collect();
    if info.axes.is_some() && info.axis_factor != 1.0 {
        warnings.push(format!(
            "axis factor {} not applied: the signal has three axes, so a_hv uses all three",
            info.axis_factor
        ));
    }
    let push_warning = |w: String, warnings: &mut Vec<String>| {
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    };

    // (model index, site) of every simulated row, in output order.
    for m in models {
        for s in opts.sites.iter().filter(|s| m.coordinate_of(**s).is_none()) {
            push_warning(
                format!(
                    "the {} model has no {s} site (glove surfaces exist only with a glove): skipped for it",
                    m.name
                ),
                &mut warnings,
            );
        }
    }
    let plans: Vec<(usize, Vec<Site>)> = models
        .iter()
        .enumerate()
        .map(|(i, m)| {
            (
                i,
                opts.sites
                    .iter()
                    .copied()
                    .filter(|s| m.coordinate_of(*s).is_some())
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, s)| !s.is_empty()) // e.g. the glove surfaces asked of the bare hand
        .collect();
    let rows: Vec<(usize, Site)> = plans
        .iter()
        .flat_map(|(i, s)| s.iter().map(move |&site| (*i, site)))
        .collect();
    if rows.len() > MAX_ROWS {
        return Err(JobError::Invalid(format!(
            "{} model x site rows in one replay; at most {MAX_ROWS}: run fewer gloves or sites at a time",
            rows.len()
        )));
    }
    let per_model =
        |integrator: Integrator, warnings: &mut Vec<String>| -> Result<Engine, JobError> {
            let mut sims = Vec::with_capacity(plans.len());
            for (i, s) in &plans {
                let sim = Simulator::new(&models[*i], s, fs, integrator)?;
                for w in sim.warnings() {
                    push_warning(w.clone(), warnings);
                }
                sims.push((sim, s.len()));
            }
            Ok(Engine::Each(sims))
        };
    let engine = if rows.is_empty() {
        None
    } else if opts.integrator == Integrator::Exact {
        let spec: Vec<(&Model, &[Site])> = plans
            .iter()
            .map(|(i, s)| (&models[*i], s.as_slice()))
            .collect();
        let planned = match &opts.plans {
            Some(cache) => cache.get_or_plan(&spec, fs),
            None => MultiSimulator::new(&spec, fs),
        };
        match planned {
            Ok(m) => {
                for w in m.warnings() {
                    push_warning(w.clone(), &mut warnings);
                }
                Some(Engine::Fused(m))
            }
            // A user's model whose state matrix has no usable modal form: the same exact step,
            // dense; its accuracy was measured and passed like every plan's.
            Err(havsim_sim::SimError::NoModalForm(name)) => {
                push_warning(
                    format!(
                        "the {name} model has no usable modal form (defective or ill-conditioned eigenvectors); using the dense exact step (slower; its accuracy is checked as for every model)"
                    ),
                    &mut warnings,
                );
                Some(per_model(Integrator::ExactDense, &mut warnings)?)
            }
            Err(e) => return Err(e.into()),
        }
    } else {
        Some(per_model(opts.integrator, &mut warnings)?)
    };

    let other_axes: Vec<usize> = info
        .axes
        .map(|a| {
            a.iter()
                .copied()
                .filter(|&c| c != info.drive_channel)
                .collect()
        })
        .unwrap_or_default();
    // Read the first block ahead. A recording with a DC offset (the first block's mean above
    // the DC-offset warning's threshold) would hit model and filters, which start from rest,
    // with a step. Then they first run on the first frame held constant (the pre-roll), as
    // scipy's lfilter_zi·x[0] does, and start in that steady state with no step at t = 0; the
    // meters skip the pre-roll. Recordings without an offset start from rest, as before.
    let mut frames = vec![0.0; BLOCK_FRAMES * ch];
    let first_n = source.read_frames(&mut frames)?;
    let offset = (0..ch).any(|c| {
        let (mut sum, mut sum2) = (0.0, 0.0);
        for k in 0..first_n {
            let x = frames[k * ch + c];
            sum += x;
            sum2 += x * x;
        }
        let n = first_n.max(1) as f64;
        let (mean, rms) = (sum / n, (sum2 / n).sqrt());
        mean.abs() > havsim_signal::DC_OFFSET_MIN_MS2
            && mean.abs() > havsim_signal::DC_OFFSET_FRACTION_OF_RMS * rms
    });
    let start: Vec<f64> = frames[..ch].to_vec();
    let preroll = if first_n > 0 && offset {
        (PREROLL_S * fs).round().min(MAX_PREROLL_FRAMES as f64) as usize
    } else {
        0
    };
    // Refuse absurd jobs up front, with the estimate (frames known for WAV and synthetic).
    if let Some(frames) = info.frames {
        let states: usize = plans.iter().map(|(i, _)| 2 * models[*i].dof()).sum();
        check_work(&info.source, frames as f64 + preroll as f64, states)?;
    }
    let meter_settle_s = opts.settle_s + preroll as f64 / fs;
    let mut consumer = Consumer {
        bank: MeterBank::new(&W_H, 1 + rows.len(), fs, meter_settle_s, opts.bands)?,
        axis_meters: other_axes
            .iter()
            .map(|_| meter(fs, meter_settle_s, false))
            .collect::<Result<Vec<_>, _>>()?,
    };
    let new_block = || Block {
        n: 0,
        u: vec![0.0; BLOCK_FRAMES],
        axes: vec![0.0; BLOCK_FRAMES * other_axes.len()],
        y: vec![0.0; BLOCK_FRAMES * rows.len()],
    };
    let mut producer = Producer {
        source,
        engine,
        frames,
        ch,
        drive: info.drive_channel,
        other_axes: other_axes.clone(),
        preroll_left: preroll,
        start,
        stashed: Some(first_n),
    };

    let consumer = if opts.parallel {
        // Two stages on two cores: reading and simulating block k+1 while block k is metered.
        // Blocks circulate between the stages, so nothing is allocated per block.
        std::thread::scope(|scope| -> Result<Consumer, JobError> {
            let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Block>(2);
            let (empty_tx, empty_rx) = std::sync::mpsc::sync_channel::<Block>(3);
            for _ in 0..3 {
                let _ = empty_tx.send(new_block());
            }
            let metering = scope.spawn(move || {
                for b in full_rx {
                    consumer.take(&b);
                    if empty_tx.send(b).is_err() {
                        break;
                    }
                }
                consumer
            });
            let mut result = Ok(());
            for mut b in empty_rx.iter() {
                match producer.fill(&mut b) {
                    Ok(true) => {
                        if full_tx.send(b).is_err() {
                            break;
                        }
                    }
                    Ok(false) => break,
                    Err(e) => {
                        result = Err(e);
                        break;
                    }
                }
            }
            drop(full_tx);
            let consumer = metering
                .join()
                .map_err(|_| JobError::Invalid("the metering thread failed".into()))?;
            result.map(|_| consumer)
        })?
    } else {
        let mut b = new_block();
        while producer.fill(&mut b)? {
            consumer.take(&b);
        }
        consumer
    };
    let report = producer.source.finish();
    for w in &report.warnings {
        push_warning(w.to_string(), &mut warnings);
    }
    if let Some(engine) = &producer.engine {
        engine.status()?;
    }

    let metrics = consumer.bank.finish();
    let handle = &metrics[0];
    if handle.samples == 0 {
        return Err(JobError::Invalid(format!(
            "{}: nothing left to evaluate: the signal lasts {:.3} s and --settle drops {} s",
            info.source, report.duration_s, opts.settle_s
        )));
    }
    check_evaluated_duration(
        handle.samples as f64 / fs,
        &info.source,
        opts.settle_s,
        &mut warnings,
    )?;
    let drive_rms = report
        .channels
        .get(info.drive_channel)
        .map_or(0.0, |c| c.rms);
    let silent = handle.a_w_rms <= 1e-9 * drive_rms || handle.a_w_rms == 0.0;
    if silent {
        push_warning(
            "the handle signal has no W_h-weighted content (a_w = 0): transmissibility and changes are undefined (shown as -); is this the right channel and file?".into(),
            &mut warnings,
        );
    }
    let drive_name = info
        .channel_names
        .get(info.drive_channel)
        .cloned()
        .unwrap_or_default();
    let (axes, a_hv, axis_factor, method) = match info.axes {
        Some(a) => {
            let mut values = Vec::with_capacity(3);
            let mut sum2 = 0.0_f64;
            for &c in &a {
                let a_hw = match other_axes.iter().position(|&o| o == c) {
                    Some(i) => consumer.axis_meters[i].finish().a_w_rms,
                    None => handle.a_w_rms,
                };
                sum2 += a_hw * a_hw;
                values.push(AxisValue {
                    channel: info.channel_names[c].clone(),
                    a_hw,
                });
            }
            (
                Some(values),
                sum2.sqrt(),
                1.0,
                "three axes: a_hv = sqrt(a_hwx^2 + a_hwy^2 + a_hwz^2)".to_string(),
            )
        }
        None => (
            None,
            handle.a_w_rms * info.axis_factor,
            info.axis_factor,
            format!(
                "one axis ({drive_name}): a_hv = {} x a_hw (ISO 5349-2 axis factor)",
                info.axis_factor
            ),
        ),
    };
    let signal = SignalSummary {
        source: info.source.clone(),
        sample_rate_hz: fs,
        duration_s: report.duration_s,
        settle_s: opts.settle_s,
        drive_channel: drive_name,
        a_hw_drive: handle.a_w_rms,
        axes,
        a_hv,
        axis_factor,
        a_hv_method: method,
        units: info.units.to_string(),
        units_source: info.units_source.to_string(),
        units_applied: info.units,
        notes: info.notes.clone(),
        warnings,
    };

    let a8 = |a: f64| {
        opts.daily_hours
            .map(|h| havsim_iso::exposure::partial_exposure(a, h))
    };
    let bare = models.iter().position(|m| m.name == "bare");
    let bare_at = |site: Site| {
        rows.iter()
            .position(|&(m, s)| Some(m) == bare && s == site)
            .map(|r| metrics[1 + r].a_w_rms)
    };
    let mut results = Vec::new();
    // a silent handle leaves ratios undefined (shown as "-"), not huge
    let reference = if silent { 0.0 } else { handle.a_w_rms };
    if plans.is_empty() {
        results.push(site_row("-", "handle", handle, reference, None, a8(a_hv)));
    }
    for (i, _) in &plans {
        let name = &models[*i].name;
        results.push(site_row(name, "handle", handle, reference, None, a8(a_hv)));
        for (r, &(m, site)) in rows.iter().enumerate() {
            if m != *i {
                continue;
            }
            let mm = &metrics[1 + r];
            let change = bare_at(site).map(|b| 100.0 * (mm.a_w_rms / b - 1.0));
            results.push(site_row(
                name,
                site.as_str(),
                mm,
                reference,
                change.filter(|_| !silent),
                a8(mm.a_w_rms),
            ));
        }
    }
    check_finite(&results)?;
    Ok(ReplayResult {
        signal,
        daily_hours: opts.daily_hours,
        integrator: opts.integrator.to_string(),
        results,
        note: MODEL_ESTIMATE_NOTE.to_string(),
    })
}

/// Shortest evaluated time that gives an r.m.s. at all: one period of W_h's lowest
/// one-third-octave band (6.3 Hz). Below it the value is meaningless and refused.
pub const MIN_EVALUATED_S: f64 = 1.0 / 6.3;

/// Below this the r.m.s. is uncertain and a warning says so: ISO 5349-2 advises against
/// measurement samples shorter than 8 s (its low-frequency bands need the time).
pub const SHORT_EVALUATED_S: f64 = 8.0;

/// Refuses a record too short for any r.m.s., warns about one too short for a reliable one.
fn check_evaluated_duration(
    evaluated_s: f64,
    source: &str,
    settle_s: f64,
    warnings: &mut Vec<String>,
) -> Result<(), JobError> {
    let after = if settle_s > 0.0 {
        format!(" (after --settle {settle_s} s)")
    } else {
        String::new()
    };
    if evaluated_s < MIN_EVALUATED_S {
        return Err(JobError::Invalid(format!(
            "{source}: only {evaluated_s:.4} s left to evaluate{after}, less than one period of W_h's lowest band (6.3 Hz, {MIN_EVALUATED_S:.3} s): no meaningful r.m.s.; use a recording of at least {SHORT_EVALUATED_S} s"
        )));
    }
    if evaluated_s < SHORT_EVALUATED_S {
        let w = format!(
            "only {evaluated_s:.2} s evaluated{after}: the r.m.s. of a record this short is uncertain, most at low frequency; ISO 5349-2 advises samples of at least {SHORT_EVALUATED_S} s"
        );
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }
    Ok(())
}

/// Refuses a job of `frames` through models with `states` states in all when it exceeds
/// [`MAX_WORK`], with the estimate in the message.
pub fn check_work(source: &str, frames: f64, states: usize) -> Result<(), JobError> {
    let work = frames * (states.max(1) as f64);
    if work.is_nan() || work > MAX_WORK {
        return Err(JobError::Invalid(format!(
            "{source}: {frames:.3e} frames x {states} model states = {work:.2e} state updates, more than the {MAX_WORK:.0e} one run may take (~25 min of one core); shorten the signal or run fewer gloves"
        )));
    }
    Ok(())
}

/// A result that is not a finite number is an error for the run, never a number ("-" in a
/// table would look like "not applicable"). Ratios of a silent handle are NaN by design.
fn check_finite(results: &[SiteResult]) -> Result<(), JobError> {
    for r in results {
        let values = [
            ("a_w", r.a_w_rms),
            ("a_bl", r.a_bl_rms),
            ("MTVV", r.mtvv),
            ("A(8)", r.a8.unwrap_or(0.0)),
        ];
        if let Some((what, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
            let whose = if r.site == "handle" {
                "the handle signal".to_string()
            } else {
                format!("the {} model at the {}", r.glove, r.site)
            };
            return Err(JobError::Invalid(format!(
                "{whose} gives {what} = {v}, not a finite number: no result is reported; check the signal's scale and the model's parameters (docs/limits.md)"
            )));
        }
    }
    Ok(())
}

fn site_row(
    glove: &str,
    site: &str,
    m: &SiteMetrics,
    handle_a_w: f64,
    change: Option<f64>,
    a8: Option<f64>,
) -> SiteResult {
    SiteResult {
        glove: glove.to_string(),
        site: site.to_string(),
        a_w_rms: m.a_w_rms,
        a_bl_rms: m.a_bl_rms,
        mtvv: m.mtvv,
        crest_factor: m.crest_factor,
        transmissibility: if handle_a_w > 0.0 {
            m.a_w_rms / handle_a_w
        } else {
            f64::NAN
        },
        change_vs_bare_pct: if glove == "bare" { None } else { change },
        a8,
        a8_from: if site == "handle" { "a_hv" } else { "a_w" },
        bands: m
            .bands
            .iter()
            .map(|b| BandValue {
                nominal_hz: b.nominal_hz,
                rms: b.rms,
                weighted_rms: b.weighted_rms,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::load_models;
    use havsim_iso::analog_magnitude;
    use havsim_signal::MemorySource;

    const FS: f64 = 10_000.0;

    /// A sum of sines whose frequencies have whole cycles in the evaluated window.
    fn multisine(duration_s: f64, tones: &[(f64, f64)]) -> Vec<f64> {
        let n = (duration_s * FS) as usize;
        (0..n)
            .map(|k| {
                let t = k as f64 / FS;
                tones
                    .iter()
                    .map(|(f, a)| a * (2.0 * std::f64::consts::PI * f * t).sin())
                    .sum()
            })
            .collect()
    }

    const TONES: [(f64, f64); 5] = [
        (8.0, 3.0),
        (31.5, 5.0),
        (125.0, 10.0),
        (400.0, 20.0),
        (1000.0, 30.0),
    ];

    fn run(models: &[Model], opts: &ReplayOptions) -> ReplayResult {
        let x = multisine(10.0, &TONES);
        let mut src = MemorySource::mono("multisine", FS, "z", x).unwrap();
        replay(&mut src, models, opts).unwrap()
    }

    #[test]
    fn sum_of_sines_gives_the_exact_steady_state_a_w_at_every_site() {
        let models = load_models(None, &[]).unwrap();
        let opts = ReplayOptions {
            settle_s: 2.0,
            daily_hours: Some(2.0),
            ..ReplayOptions::default()
        };
        let r = run(&models, &opts);
        for m in &models {
            for site in [Site::Fingers, Site::Palm, Site::Forearm] {
                let want = (TONES
                    .iter()
                    .map(|&(f, a)| {
                        (a * m.transmissibility(site, f).unwrap().norm()
                            * analog_magnitude(&W_H, f))
                        .powi(2)
                    })
                    .sum::<f64>()
                    / 2.0)
                    .sqrt();
                let row = r
                    .results
                    .iter()
                    .find(|x| x.glove == m.name && x.site == site.as_str())
                    .unwrap();
                assert!(
                    (row.a_w_rms / want - 1.0).abs() < 0.005,
                    "{} {site}: {} vs {want}",
                    m.name,
                    row.a_w_rms
                );
                let a8 = row.a8.unwrap();
                assert!(
                    (a8 - row.a_w_rms * 0.5).abs() < 1e-12,
                    "A(8) for 2 h is a_w/2"
                );
            }
        }
        let handle_want = (TONES
            .iter()
            .map(|&(f, a)| (a * analog_magnitude(&W_H, f)).powi(2))
            .sum::<f64>()
            / 2.0)
            .sqrt();
        assert!(
            (r.signal.a_hv / handle_want - 1.0).abs() < 0.002,
            "{} vs {handle_want}",
            r.signal.a_hv
        );
        assert_eq!(r.signal.axis_factor, 1.0);
        // transmissibility column and change against bare are consistent with a_w
        let bare_f = r
            .results
            .iter()
            .find(|x| x.glove == "bare" && x.site == "fingers")
            .unwrap()
            .a_w_rms;
        let air = r
            .results
            .iter()
            .find(|x| x.glove == "air-bladder" && x.site == "fingers")
            .unwrap();
        assert!(
            (air.change_vs_bare_pct.unwrap() - 100.0 * (air.a_w_rms / bare_f - 1.0)).abs() < 1e-9
        );
        assert!((air.transmissibility - air.a_w_rms / r.signal.a_hw_drive).abs() < 1e-12);
    }

    #[test]
    fn parallel_and_serial_agree_and_dopri5_agrees() {
        let models = load_models(None, &[]).unwrap();
        let base = ReplayOptions {
            settle_s: 1.0,
            ..ReplayOptions::default()
        };
        let a = run(&models, &base);
        let b = run(
            &models,
            &ReplayOptions {
                parallel: false,
                ..base.clone()
            },
        );
        assert_eq!(a, b);
        let bare = load_models(None, &["bare".into()]).unwrap();
        let x = multisine(2.0, &TONES);
        let opts = ReplayOptions {
            settle_s: 1.0,
            ..base
        };
        let mut src = MemorySource::mono("m", FS, "z", x.clone()).unwrap();
        let exact = replay(&mut src, &bare, &opts).unwrap();
        let mut src = MemorySource::mono("m", FS, "z", x).unwrap();
        let dopri = replay(
            &mut src,
            &bare,
            &ReplayOptions {
                integrator: Integrator::Dopri5,
                ..opts
            },
        )
        .unwrap();
        for (e, d) in exact.results.iter().zip(&dopri.results) {
            assert!((e.a_w_rms / d.a_w_rms - 1.0).abs() < 1e-3, "{e:?} {d:?}");
        }
    }

    #[test]
    fn three_axes_give_the_vibration_total_value() {
        // x, y, z channels: a_hv = sqrt(ax^2 + ay^2 + az^2), the model driven by z
        let n = (4.0 * FS) as usize;
        let mut data = Vec::with_capacity(3 * n);
        for k in 0..n {
            let t = k as f64 / FS;
            let s = |f: f64, a: f64| a * (2.0 * std::f64::consts::PI * f * t).sin();
            data.extend([s(80.0, 2.0), s(125.0, 4.0), s(160.0, 8.0)]);
        }
        let info = havsim_signal::SignalInfo {
            source: "xyz".into(),
            sample_rate_hz: FS,
            channel_names: vec!["x".into(), "y".into(), "z".into()],
            frames: Some(n as u64),
            drive_channel: 2,
            axes: Some([0, 1, 2]),
            axis_factor: 1.0,
            notes: vec![],
            warnings: vec![],
            units: havsim_signal::Units::MetresPerSecondSquared,
            units_source: havsim_signal::UnitsSource::Internal,
        };
        let mut src = MemorySource::new(info, data).unwrap();
        let r = replay(
            &mut src,
            &[],
            &ReplayOptions {
                settle_s: 1.0,
                ..ReplayOptions::default()
            },
        )
        .unwrap();
        let w = |f: f64, a: f64| a * analog_magnitude(&W_H, f) / 2f64.sqrt();
        let want = (w(80.0, 2.0).powi(2) + w(125.0, 4.0).powi(2) + w(160.0, 8.0).powi(2)).sqrt();
        assert!(
            (r.signal.a_hv / want - 1.0).abs() < 0.002,
            "{} vs {want}",
            r.signal.a_hv
        );
        assert!((r.signal.a_hw_drive / w(160.0, 8.0) - 1.0).abs() < 0.002);
        assert_eq!(r.signal.axes.as_ref().unwrap().len(), 3);
    }

    #[test]
    fn missing_sites_and_a_silent_signal_are_warned() {
        let models = load_models(None, &[]).unwrap();
        let opts = ReplayOptions {
            sites: vec![Site::GlovePalm],
            ..ReplayOptions::default()
        };
        let r = run(&models, &opts);
        assert!(
            r.signal
                .warnings
                .iter()
                .any(|w| w.contains("bare model has no glove-palm")),
            "{:?}",
            r.signal.warnings
        );
        let mut src = MemorySource::mono("zero", FS, "z", vec![0.0; 20_000]).unwrap();
        let r = replay(&mut src, &models, &ReplayOptions::default()).unwrap();
        assert!(
            r.signal
                .warnings
                .iter()
                .any(|w| w.contains("no W_h-weighted content"))
        );
    }

    #[test]
    fn a_dc_offset_does_not_inflate_a_w() {
        // 4 m/s² at 125 Hz on a 10 m/s² offset, no --settle: the pre-roll starts model and
        // filters in the offset's steady state, so a_w is the sine's alone at every site.
        let models = load_models(None, &[]).unwrap();
        let clean = multisine(10.0, &[(125.0, 4.0)]);
        let offset: Vec<f64> = clean.iter().map(|x| x + 10.0).collect();
        let mut a = MemorySource::mono("clean", FS, "z", clean).unwrap();
        let mut b = MemorySource::mono("offset", FS, "z", offset).unwrap();
        let ra = replay(&mut a, &models, &ReplayOptions::default()).unwrap();
        let rb = replay(&mut b, &models, &ReplayOptions::default()).unwrap();
        for (x, y) in ra.results.iter().zip(&rb.results) {
            assert!(
                (y.a_w_rms / x.a_w_rms - 1.0).abs() < 0.005,
                "{} {}: {} vs {}",
                x.glove,
                x.site,
                y.a_w_rms,
                x.a_w_rms
            );
        }
        assert!(
            (rb.signal.duration_s - 10.0).abs() < 1e-9,
            "the pre-roll is not part of the signal"
        );
    }

    #[test]
    fn a_shared_plan_gives_the_same_results() {
        let models = load_models(None, &[]).unwrap();
        let cache = std::sync::Arc::new(PlanCache::default());
        let opts = ReplayOptions {
            settle_s: 1.0,
            plans: Some(cache.clone()),
            ..ReplayOptions::default()
        };
        let first = run(&models, &opts);
        let second = run(&models, &opts); // from the cache
        assert_eq!(first, second);
        assert_eq!(
            first,
            run(
                &models,
                &ReplayOptions {
                    plans: None,
                    ..opts
                }
            )
        );
        assert_eq!(cache.plans.lock().unwrap().len(), 1);
    }

    #[test]
    fn settle_longer_than_the_signal_is_an_error() {
        let models = load_models(None, &["bare".into()]).unwrap();
        let x = multisine(1.0, &TONES);
        let mut src = MemorySource::mono("short", FS, "z", x).unwrap();
        let e = replay(
            &mut src,
            &models,
            &ReplayOptions {
                settle_s: 5.0,
                ..ReplayOptions::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("nothing left to evaluate"), "{e}");
    }

    #[test]
    fn regression_degenerate_records_print_numbers_without_a_warning() {
        let models = load_models(None, &["bare".into()]).unwrap();
        // A 10 ms record, and --settle leaving a handful of samples: refused.
        for (dur, settle) in [(0.01, 0.0), (1.0, 0.999)] {
            let mut src = MemorySource::mono("short", FS, "z", multisine(dur, &TONES)).unwrap();
            let opts = ReplayOptions {
                settle_s: settle,
                ..ReplayOptions::default()
            };
            let e = replay(&mut src, &models, &opts).unwrap_err().to_string();
            assert!(e.contains("no meaningful r.m.s."), "{e}");
        }
        // 2 s: a number, with a warning that says why it is uncertain.
        let mut src = MemorySource::mono("short", FS, "z", multisine(2.0, &TONES)).unwrap();
        let r = replay(&mut src, &models, &ReplayOptions::default()).unwrap();
        assert!(
            r.signal
                .warnings
                .iter()
                .any(|w| w.contains("2.00 s evaluated") && w.contains("8 s")),
            "{:?}",
            r.signal.warnings
        );
        // 10 s: no such warning.
        let r = run(&models, &ReplayOptions::default());
        assert!(
            !r.signal.warnings.iter().any(|w| w.contains("evaluated")),
            "{:?}",
            r.signal.warnings
        );
    }

    fn one_axis(fs: f64, data: Vec<f64>) -> MemorySource {
        let info = havsim_signal::SignalInfo {
            source: "mem".into(),
            sample_rate_hz: fs,
            channel_names: vec!["z".into()],
            frames: None,
            drive_channel: 0,
            axes: None,
            axis_factor: 1.0,
            notes: vec![],
            warnings: vec![],
            units: havsim_signal::Units::MetresPerSecondSquared,
            units_source: havsim_signal::UnitsSource::Internal,
        };
        MemorySource::new(info, data).unwrap()
    }

    #[test]
    fn regression_preroll_of_a_billion_frames() {
        // 200 frames of DC declared at 1 GHz pre-rolled 10⁹ frames (76 s, D17). Sources now
        // refuse rates above 1 MHz; at 1 MHz the meters alone (no model) pre-roll at most
        // MAX_PREROLL_FRAMES
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut src = one_axis(1e6, vec![10.0; 200]);
            let _ = tx.send(replay(&mut src, &[], &ReplayOptions::default()).is_ok());
        });
        let t = std::time::Instant::now();
        rx.recv_timeout(std::time::Duration::from_secs(20))
            .expect("the replay answers within seconds");
        assert!(t.elapsed().as_secs_f64() < 20.0);
        // 1 GHz: the source itself refuses the rate
        let info = one_axis(FS, vec![0.0]).info().clone();
        let e = MemorySource::new(
            havsim_signal::SignalInfo {
                sample_rate_hz: 1e9,
                ..info
            },
            vec![10.0; 200],
        )
        .unwrap_err();
        assert!(e.to_string().contains("1 MHz"), "{e}");
    }

    #[test]
    fn regression_overflowing_signal_gives_nan_with_exit_0() {
        // a signal whose square overflows gave a_w = inf and NaN ratios, reported as results
        let data: Vec<f64> = multisine(1.0, &[(125.0, 1e300)]);
        let mut src = one_axis(FS, data);
        let e = replay(
            &mut src,
            &load_models(None, &["bare".into()]).unwrap(),
            &ReplayOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("not a finite number"), "{e}");
    }

    #[test]
    fn regression_dense_fallback_claims_same_results() {
        // the dense fallback's note said "same results"; on a stiff glove that was false (D7)
        let dir = std::env::temp_dir().join(format!("havsim-replay-stiff-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("stiff.toml");
        let text = include_str!("../../havsim-model/data/gloves/gel-filled.toml")
            .replace("name = \"gel-filled\"", "name = \"stiff\"")
            .replace("c4 = { value = 75,", "c4 = { value = 1e9,")
            .replace("c5 = { value = 163,", "c5 = { value = 1e9,");
        std::fs::write(&path, text).unwrap();
        let models = load_models(None, &[path.to_str().unwrap().to_string()]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let mut src = one_axis(FS, multisine(3.0, &[(125.0, 4.0)]));
        let opts = ReplayOptions {
            settle_s: 1.0,
            ..ReplayOptions::default()
        };
        let r = replay(&mut src, &models, &opts).unwrap();
        assert!(
            r.signal
                .warnings
                .iter()
                .all(|w| !w.contains("same results")),
            "{:?}",
            r.signal.warnings
        );
        let fingers = r.results.iter().find(|x| x.site == "fingers").unwrap();
        let want = 4.0 * analog_magnitude(&W_H, 125.0) / 2f64.sqrt()
            * models[0]
                .transmissibility(Site::Fingers, 125.0)
                .unwrap()
                .norm();
        assert!(
            (fingers.a_w_rms / want - 1.0).abs() < 0.01,
            "{} vs {want}",
            fingers.a_w_rms
        );
    }
}
