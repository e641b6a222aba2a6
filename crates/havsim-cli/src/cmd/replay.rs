//! `havsim replay`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use havsim::replay::{ReplayOptions, ReplayResult, replay};
use havsim_model::Site;

use super::{ModelArgs, SignalArgs, parse_integrator, report_warnings};
use crate::cmd::transmissibility::parse_sites;
use crate::output::{self, Format, Table, sig};
use crate::plot::{Panel, Series, log_log_panels};

/// Replay a recorded or synthetic signal through the hand-arm model, bare and gloved, and report
/// ISO 5349 W_h-weighted vibration at the handle, fingers, palm and forearm.
#[derive(clap::Args, Debug)]
#[command(after_help = "EXAMPLES:
  havsim replay signals/grinder.wav --daily-hours 2 --settle 0.5
  havsim replay logger.csv --units g --glove bare --format csv > grinder.csv
  havsim replay signals/hammer-drill.wav --glove air-bladder --bands --plot spectra.svg

Without --glove: bare and both built-in gloves (air-bladder, gel-filled). Without --daily-hours:
no A(8). More: havsim docs signals, havsim docs outputs")]
pub struct Args {
    /// The signal: a WAV or CSV file of handle acceleration.
    signal: PathBuf,
    #[command(flatten)]
    models: ModelArgs,
    #[command(flatten)]
    read: SignalArgs,
    /// Sites to evaluate (repeatable). Default: fingers, palm, forearm.
    #[arg(long = "site", value_name = "SITE")]
    sites: Vec<String>,
    /// Daily exposure with this tool, hours: adds the A(8) at every site. Default: none.
    #[arg(long, value_name = "H")]
    daily_hours: Option<f64>,
    /// Seconds dropped at the start (start-up transient).
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    settle: f64,
    /// exact or dopri5 (the ode_solvers reference; slow).
    #[arg(long, default_value = "exact", value_parser = parse_integrator)]
    integrator: havsim_sim::Integrator,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Also compute the one-third-octave band r.m.s. (6.3–1250 Hz) at every site: in the JSON,
    /// and as a second table.
    #[arg(long)]
    bands: bool,
    /// Also plot the one-third-octave spectra at each site, one line per glove, to this SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(h) = a.daily_hours
        && !(h.is_finite() && h > 0.0 && h <= 24.0)
    {
        anyhow::bail!("--daily-hours must be more than 0 and at most 24 h, not {h}");
    }
    if let Some(p) = &a.plot {
        havsim_signal::write::check_writable(p)?;
    }
    let models = a.models.load()?;
    let sites = parse_sites(&a.sites, &[Site::Fingers, Site::Palm, Site::Forearm])?;
    let mut src = havsim_signal::open(&a.signal, &a.read.read_options()?)?;
    let opts = ReplayOptions {
        sites,
        settle_s: a.settle,
        integrator: a.integrator,
        bands: a.bands || a.plot.is_some(),
        daily_hours: a.daily_hours,
        parallel: true,
        plans: None,
    };
    let r = replay(&mut src, &models, &opts)
        .with_context(|| format!("replaying {}", a.signal.display()))?;
    report_warnings(&r.signal.notes, &r.signal.warnings);
    let units = r.signal.units_applied;
    if let Some(w) = havsim::exposure::plausibility_warning(
        &a.signal.display().to_string(),
        r.signal.a_hv,
        units,
    ) {
        report_warnings(&[], &[w]); // a units mistake is the usual cause
    }
    if let Some(path) = &a.plot {
        let svg = spectra_plot(
            &r,
            &format!("One-third-octave spectra: {}", a.signal.display()),
        )?;
        output::write_atomic(path, svg.as_bytes())?;
        eprintln!("havsim: wrote {}", path.display());
    }
    let mut text = render(&r, a.format)?;
    if a.bands && matches!(a.format, Format::Table | Format::Markdown) {
        text.push_str(&format!(
            "\nOne-third-octave bands\n{}",
            band_table(&r).render(a.format)
        ));
    }
    output::print(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// The one-third-octave spectra at each site, one line per glove.
pub fn spectra_plot(r: &ReplayResult, title: &str) -> Result<String> {
    let mut sites: Vec<havsim::Place> = Vec::new();
    for row in &r.results {
        if !sites.contains(&row.site) {
            sites.push(row.site);
        }
    }
    let panels: Vec<Panel> = sites
        .iter()
        .map(|s| Panel {
            title: s.to_string(),
            series: r
                .results
                .iter()
                .filter(|row| &row.site == s && !row.bands.is_empty())
                .map(|row| Series {
                    name: row.glove.to_string(),
                    points: row.bands.iter().map(|b| (b.nominal_hz, b.rms)).collect(),
                })
                .collect(),
        })
        .collect();
    log_log_panels(
        title,
        "one-third-octave band (Hz)",
        "r.m.s. (m/s^2)",
        &panels,
    )
}

/// What the a8_from column means.
pub const A8_FROM_NOTE: &str = "a8_from: a_hv = the handle's vibration total value (all axes, or the drive axis x the axis factor; the compliance figure); a_w = the site's single z_h-axis weighted value (a model estimate).";

/// Band r.m.s. per glove and site, one row per band.
fn band_table(r: &ReplayResult) -> Table {
    let mut t = Table::new(&[
        ("glove", ""),
        ("site", ""),
        ("band_hz", "Hz"),
        ("rms", "m/s2"),
        ("weighted_rms", "m/s2"),
    ]);
    for row in &r.results {
        for b in &row.bands {
            t.push(vec![
                row.glove.to_string(),
                row.site.to_string(),
                sig(b.nominal_hz, 3),
                sig(b.rms, 4),
                sig(b.weighted_rms, 4),
            ]);
        }
    }
    t
}

/// Table, CSV, Markdown or JSON of a replay.
pub fn render(r: &ReplayResult, format: Format) -> Result<String> {
    if format == Format::Json {
        return output::json(r);
    }
    let csv = format == Format::Csv;
    let mut columns = vec![
        ("glove", ""),
        ("site", ""),
        ("a_w_rms", "m/s2"),
        ("a_bl_rms", "m/s2"),
        ("mtvv", "m/s2"),
        ("crest_factor", "1"),
        ("transmissibility", "1"),
        ("change_vs_bare", "%"),
        ("a8", "m/s2"),
        ("a8_from", ""),
    ];
    if csv {
        columns.extend(super::AXIS_COLUMNS);
    }
    let mut t = Table::new(&columns);
    // CSV: full precision, empty cells for undefined values; table: rounded, "-".
    let num = |x: f64, digits: usize| {
        if csv {
            if x.is_finite() {
                format!("{x:.6e}")
            } else {
                String::new()
            }
        } else {
            sig(x, digits)
        }
    };
    let opt = |x: Option<f64>, digits: usize| {
        x.map_or_else(
            || if csv { String::new() } else { "-".into() },
            |v| num(v, digits),
        )
    };
    for row in &r.results {
        let change = row.change_vs_bare_pct.filter(|c| c.is_finite());
        t.push(vec![
            row.glove.to_string(),
            row.site.to_string(),
            num(row.a_w_rms, 4),
            num(row.a_bl_rms, 4),
            num(row.mtvv, 4),
            if csv {
                num(row.crest_factor, 3)
            } else if row.crest_factor.is_finite() {
                format!("{:.2}", row.crest_factor)
            } else {
                "-".into()
            },
            if csv {
                num(row.transmissibility, 3)
            } else if row.transmissibility.is_finite() {
                format!("{:.3}", row.transmissibility)
            } else {
                "-".into()
            },
            if csv {
                opt(change, 3)
            } else {
                change.map_or_else(|| "-".into(), |c| format!("{c:+.1}"))
            },
            opt(row.a8, 3),
            if row.a8.is_some() {
                row.a8_from.as_str().into()
            } else {
                String::new()
            },
        ]);
        if csv && let Some(last) = t.rows.last_mut() {
            last.extend(super::axis_cells(
                &r.signal,
                row.site == havsim::Place::Handle,
            ));
        }
    }
    if format == Format::Csv {
        return Ok(t.render_csv());
    }
    let s = &r.signal;
    let mut out = format!(
        "signal {}: {} s at {} Hz, drive axis {}\nhandle a_hv = {} m/s2 ({})\n",
        s.source,
        sig(s.duration_s, 4),
        s.sample_rate_hz,
        s.drive_channel,
        sig(s.a_hv, 4),
        s.a_hv_method
    );
    if let Some(axes) = super::axes_text(s) {
        out.push_str(&format!("handle axes: {axes}\n"));
    }
    if let Some(h) = r.daily_hours {
        out.push_str(&format!(
            "daily exposure {h} h: A(8) = {} m/s2 at the handle (compliance value)\n",
            sig(havsim_iso::exposure::partial_exposure(s.a_hv, h), 3)
        ));
    }
    out.push('\n');
    out.push_str(&t.render(format));
    out.push_str(&format!("\n{}\n{A8_FROM_NOTE}\n", r.note));
    Ok(out)
}
