//! Replay: one pass over a signal drives every model (bare and gloves), and W_h meters at the
//! handle and at each body site accumulate the ISO 5349 metrics.
//!
//! Per block of frames: the drive axis (z_h) feeds each model's discretised simulator; the
//! simulator writes the site accelerations, one contiguous slice per site; a [`SiteMeter`] per
//! site weights and accumulates them. Nothing grows with the signal's length. Models run in
//! parallel (rayon) block by block when there are several.

use havsim_iso::metrics::{SiteMeter, SiteMetrics};
use havsim_model::{Model, Site};
use havsim_signal::SignalSource;
use havsim_sim::{Integrator, Simulator};
use rayon::prelude::*;
use serde::Serialize;

use crate::JobError;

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
    /// Run the models of one block in parallel.
    pub parallel: bool,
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

struct Lane {
    name: String,
    sites: Vec<Site>,
    sim: Simulator,
    meters: Vec<SiteMeter>,
    y: Vec<f64>,
}

impl Lane {
    fn process(&mut self, u: &[f64]) {
        let n = u.len();
        let y = &mut self.y[..n * self.sites.len()];
        self.sim.process(u, y);
        for (s, meter) in self.meters.iter_mut().enumerate() {
            meter.process(&y[s * n..(s + 1) * n]);
        }
    }
}

fn meter(fs: f64, settle: f64, bands: bool) -> Result<SiteMeter, JobError> {
    Ok(if bands {
        SiteMeter::new(fs, settle)?
    } else {
        SiteMeter::without_bands(fs, settle)?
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

    let mut lanes = Vec::with_capacity(models.len());
    for m in models {
        let sites: Vec<Site> = opts
            .sites
            .iter()
            .copied()
            .filter(|s| m.coordinate_of(*s).is_some())
            .collect();
        if sites.is_empty() {
            continue; // e.g. the glove surfaces asked of the bare hand
        }
        let sim = Simulator::new(m, &sites, fs, opts.integrator)?;
        for w in sim.warnings() {
            if !warnings.contains(w) {
                warnings.push(w.clone());
            }
        }
        let meters = sites
            .iter()
            .map(|_| meter(fs, opts.settle_s, opts.bands))
            .collect::<Result<Vec<_>, _>>()?;
        lanes.push(Lane {
            name: m.name.clone(),
            y: vec![0.0; BLOCK_FRAMES * sites.len()],
            sites,
            sim,
            meters,
        });
    }

    // Handle meters: the drive axis (with bands), and the other two axes when there are three.
    let mut drive_meter = meter(fs, opts.settle_s, opts.bands)?;
    let other_axes: Vec<usize> = info
        .axes
        .map(|a| {
            a.iter()
                .copied()
                .filter(|&c| c != info.drive_channel)
                .collect()
        })
        .unwrap_or_default();
    let mut axis_meters = other_axes
        .iter()
        .map(|_| meter(fs, opts.settle_s, false))
        .collect::<Result<Vec<_>, _>>()?;

    let mut frames = vec![0.0; BLOCK_FRAMES * ch];
    let mut u = vec![0.0; BLOCK_FRAMES];
    let mut axis_buf = vec![0.0; BLOCK_FRAMES];
    loop {
        let n = source.read_frames(&mut frames)?;
        if n == 0 {
            break;
        }
        for (k, v) in u[..n].iter_mut().enumerate() {
            *v = frames[k * ch + info.drive_channel];
        }
        drive_meter.process(&u[..n]);
        for (m, &c) in axis_meters.iter_mut().zip(&other_axes) {
            for (k, v) in axis_buf[..n].iter_mut().enumerate() {
                *v = frames[k * ch + c];
            }
            m.process(&axis_buf[..n]);
        }
        let u = &u[..n];
        if opts.parallel && lanes.len() > 1 {
            lanes.par_iter_mut().for_each(|lane| lane.process(u));
        } else {
            for lane in &mut lanes {
                lane.process(u);
            }
        }
    }
    let report = source.finish();
    for w in &report.warnings {
        let w = w.to_string();
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }

    let handle = drive_meter.finish();
    if handle.samples == 0 {
        return Err(JobError::Invalid(format!(
            "{}: nothing left to evaluate: the signal lasts {:.3} s and --settle drops {} s",
            info.source, report.duration_s, opts.settle_s
        )));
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
                let a_hw = if c == info.drive_channel {
                    handle.a_w_rms
                } else {
                    let i = other_axes.iter().position(|&o| o == c).unwrap_or(0);
                    axis_meters[i].finish().a_w_rms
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
        notes: info.notes.clone(),
        warnings,
    };

    let a8 = |a: f64| {
        opts.daily_hours
            .map(|h| havsim_iso::exposure::partial_exposure(a, h))
    };
    let mut results = Vec::new();
    let bare: Vec<(Site, f64)> = lanes
        .iter()
        .find(|l| l.name == "bare")
        .map(|l| {
            l.sites
                .iter()
                .zip(&l.meters)
                .map(|(s, m)| (*s, m.finish().a_w_rms))
                .collect()
        })
        .unwrap_or_default();
    let handle_row =
        |glove: &str| site_row(glove, "handle", &handle, handle.a_w_rms, None, a8(a_hv));
    if lanes.is_empty() {
        results.push(handle_row("-"));
    }
    for lane in &lanes {
        results.push(handle_row(&lane.name));
        for (site, meter) in lane.sites.iter().zip(&lane.meters) {
            let m = meter.finish();
            let change = bare
                .iter()
                .find(|(s, _)| s == site)
                .map(|(_, b)| 100.0 * (m.a_w_rms / b - 1.0));
            results.push(site_row(
                &lane.name,
                site.as_str(),
                &m,
                handle.a_w_rms,
                change,
                a8(m.a_w_rms),
            ));
        }
    }
    Ok(ReplayResult {
        signal,
        daily_hours: opts.daily_hours,
        integrator: opts.integrator.to_string(),
        results,
        note: MODEL_ESTIMATE_NOTE.to_string(),
    })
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
    use havsim_iso::{Weighting, analog_magnitude};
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
                            * analog_magnitude(Weighting::Wh, f))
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
            .map(|&(f, a)| (a * analog_magnitude(Weighting::Wh, f)).powi(2))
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
        let w = |f: f64, a: f64| a * analog_magnitude(Weighting::Wh, f) / 2f64.sqrt();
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
}
