//! Simulate: the site acceleration time series, streamed to a writer.

use havsim_model::{Model, Site};
use havsim_signal::{SignalReport, SignalSource};
use havsim_sim::{Integrator, Simulator};

use crate::JobError;

/// Channel names of [`simulate`]'s output: `handle`, then `SITE` (one model) or `GLOVE:SITE`.
pub fn channel_names(models: &[Model], sites: &[Site]) -> Vec<String> {
    let mut names = vec!["handle".to_string()];
    for m in models {
        for s in sites.iter().filter(|s| m.coordinate_of(**s).is_some()) {
            names.push(if models.len() == 1 {
                s.to_string()
            } else {
                format!("{}:{s}", m.name)
            });
        }
    }
    names
}

/// Streams `source` through every model and hands interleaved frames (handle, then each model's
/// sites, as [`channel_names`]) to `write`, block by block. Returns the warnings and the report.
pub fn simulate(
    source: &mut dyn SignalSource,
    models: &[Model],
    sites: &[Site],
    integrator: Integrator,
    mut write: impl FnMut(&[f64]) -> Result<(), JobError>,
) -> Result<(Vec<String>, SignalReport), JobError> {
    let info = source.info().clone();
    let fs = info.sample_rate_hz;
    let ch = info.channels();
    let mut warnings: Vec<String> = info.warnings.iter().map(|w| w.to_string()).collect();
    let mut sims = Vec::new();
    for m in models {
        let s: Vec<Site> = sites
            .iter()
            .copied()
            .filter(|s| m.coordinate_of(*s).is_some())
            .collect();
        if s.is_empty() {
            continue;
        }
        let sim = Simulator::new(m, &s, fs, integrator)?;
        warnings.extend(
            sim.warnings()
                .iter()
                .filter(|w| !warnings.contains(w))
                .cloned()
                .collect::<Vec<_>>(),
        );
        sims.push((sim, s.len()));
    }
    let out_ch = 1 + sims.iter().map(|(_, n)| n).sum::<usize>();
    const BLOCK: usize = 4096;
    let mut frames = vec![0.0; BLOCK * ch];
    let mut u = vec![0.0; BLOCK];
    let mut y = vec![0.0; BLOCK * sims.iter().map(|(_, n)| *n).max().unwrap_or(0)];
    let mut out = vec![0.0; BLOCK * out_ch];
    loop {
        let n = source.read_frames(&mut frames)?;
        if n == 0 {
            break;
        }
        for k in 0..n {
            u[k] = frames[k * ch + info.drive_channel];
            out[k * out_ch] = u[k];
        }
        let mut col = 1;
        for (sim, ns) in &mut sims {
            sim.process(&u[..n], &mut y[..n * *ns]);
            for s in 0..*ns {
                for k in 0..n {
                    out[k * out_ch + col + s] = y[s * n + k];
                }
            }
            col += *ns;
        }
        write(&out[..n * out_ch])?;
    }
    for (sim, _) in &sims {
        sim.status()?;
    }
    let report = source.finish();
    for w in &report.warnings {
        let w = w.to_string();
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }
    Ok((warnings, report))
}
