//! `havsim transmissibility`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use havsim::response::{TransmissibilityPoint, default_sweep, log_sweep, transmissibility};
use havsim_model::{Model, Site};

use super::ModelArgs;
use crate::output::{self, Format, Table, sig};
use crate::plot::{Panel, Series, log_log_panels};

/// Frequency response of each site to the handle's motion, |T| = a_site / a_handle.
#[derive(clap::Args, Debug)]
#[command(after_help = "EXAMPLES:
  havsim transmissibility --freq 12,145,1250 --site fingers
  havsim transmissibility --glove bare --glove my-glove.toml --plot fig4.svg
  havsim transmissibility --format csv > t.csv

Without --glove: bare and both built-in gloves (air-bladder, gel-filled). More: havsim docs model")]
pub struct Args {
    #[command(flatten)]
    models: ModelArgs,
    /// Frequencies in Hz, comma-separated (e.g. 12,145,1250). Overrides the sweep.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "F1,F2,...",
        allow_negative_numbers = true
    )]
    freq: Vec<String>,
    /// Lowest frequency of the logarithmic sweep, Hz.
    #[arg(long, default_value_t = 2.0)]
    fmin: f64,
    /// Highest frequency of the sweep, Hz.
    #[arg(long, default_value_t = 2000.0)]
    fmax: f64,
    /// Number of sweep frequencies.
    #[arg(long, default_value_t = 301)]
    points: usize,
    /// Sites to report (repeatable): fingers, palm, forearm, glove-fingers, glove-palm.
    /// Default: fingers, palm, forearm.
    #[arg(long = "site", value_name = "SITE")]
    sites: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Also write the paper's Fig. 4 (one panel per site, one line per glove) to this SVG file.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

fn parse_freqs(list: &[String]) -> Result<Vec<f64>> {
    list.iter()
        .map(|s| {
            let f: f64 = s.trim().parse().map_err(|_| anyhow::anyhow!("--freq: '{s}' is not a number (give frequencies in Hz, e.g. --freq 12,145,1250)"))?;
            if !(f.is_finite() && f > 0.0) {
                bail!("--freq: {s} Hz is not a frequency > 0");
            }
            Ok(f)
        })
        .collect()
}

pub(crate) fn parse_sites(list: &[String], default: &[Site]) -> Result<Vec<Site>> {
    if list.is_empty() {
        return Ok(default.to_vec());
    }
    list.iter()
        .map(|s| s.parse::<Site>().map_err(anyhow::Error::msg))
        .collect()
}

/// The seed paper's Fig. 4: one log-log panel per site, one line per glove.
pub fn fig4_svg(
    models: &[Model],
    sites: &[Site],
    rows: &[TransmissibilityPoint],
) -> Result<String> {
    let panels: Vec<Panel> = sites
        .iter()
        .map(|s| Panel {
            title: s.to_string(),
            series: models
                .iter()
                .filter(|m| m.coordinate_of(*s).is_some())
                .map(|m| Series {
                    name: m.name.clone(),
                    points: rows
                        .iter()
                        .filter(|r| r.glove == havsim::Subject::of(m) && r.site == s.as_str())
                        .map(|r| (r.freq_hz, r.magnitude))
                        .collect(),
                })
                .collect(),
        })
        .collect();
    log_log_panels(
        "Transmissibility |a_site / a_handle| (model estimate)",
        "frequency (Hz)",
        "transmissibility",
        &panels,
    )
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(p) = &a.plot {
        havsim_signal::write::check_writable(p)?;
    }
    let models = a.models.load()?;
    let sites = parse_sites(&a.sites, &[Site::Fingers, Site::Palm, Site::Forearm])?;
    let explicit = !a.freq.is_empty();
    let freqs = if explicit {
        parse_freqs(&a.freq)?
    } else if (a.fmin, a.fmax, a.points) == (2.0, 2000.0, 301) {
        default_sweep()
    } else {
        log_sweep(a.fmin, a.fmax, a.points).map_err(anyhow::Error::msg)?
    };
    let rows = transmissibility(&models, &sites, &freqs);
    if let Some(path) = &a.plot {
        let svg = fig4_svg(&models, &sites, &rows)?;
        output::write_atomic(path, svg.as_bytes())?;
        eprintln!("havsim: wrote {}", path.display());
    }
    let text = match a.format {
        Format::Json => output::json(&serde_json::json!({
            "quantity": "transmissibility T_site = a_site / a_handle (model estimate)",
            "model": models.first().map(|m| m.model_name.clone()),
            "results": rows,
        }))?,
        f => {
            let mut t = Table::new(&[
                ("glove", ""),
                ("site", ""),
                ("freq_hz", "Hz"),
                ("magnitude", "1"),
                ("phase_deg", "deg"),
            ]);
            for r in &rows {
                let (freq, mag, ph) = if f == Format::Csv {
                    (
                        format!("{}", r.freq_hz),
                        format!("{:.8e}", r.magnitude),
                        format!("{:.4}", r.phase_deg),
                    )
                } else {
                    (
                        sig(r.freq_hz, 4),
                        sig(r.magnitude, 5),
                        format!("{:.1}", r.phase_deg),
                    )
                };
                t.push(vec![r.glove.to_string(), r.site.clone(), freq, mag, ph]);
            }
            t.render(f)
        }
    };
    output::print(&text)?;
    Ok(ExitCode::SUCCESS)
}
