//! `havsim batch`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use havsim::batch::{BatchResult, run_batch};
use havsim::response::{default_sweep, transmissibility};
use havsim::scenario::Scenario;
use havsim_model::Model;

use crate::outdir::OutputDir;
use crate::output::{self, Format, Table, sig};
use crate::plot::{Panel, Series, grouped_bars, log_log_panels};

/// Evaluate every tool × glove of a scenario in parallel: which glove helps which part of the
/// hand, by how much, and the day's A(8).
#[derive(clap::Args, Debug)]
#[command(after_help = "EXAMPLES:
  havsim batch scenarios/workshop.toml
  havsim batch day.toml --out results/monday --jobs 2
  havsim batch day.toml --format json > day.json

The day's exposure at the handle and its verdict are printed as havsim exposure gives them.
More: havsim docs scenarios, havsim docs outputs")]
pub struct Args {
    /// The scenario file (TOML; `havsim docs scenarios`).
    scenario: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Folder for the results, plots and report.md. Default: the scenario's `out`, else
    /// results/<scenario name> in the current folder. It must be new, empty or written by
    /// havsim before; it is locked while the batch runs and replaced as a whole set
    /// (`havsim docs limits`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// A model file instead of the scenario's (or the built-in) model.
    #[arg(long = "model", value_name = "FILE")]
    model: Option<PathBuf>,
    /// Override the scenario's integrator: exact or dopri5. Default: the scenario's (exact).
    #[arg(long, value_parser = super::parse_integrator)]
    integrator: Option<havsim_sim::Integrator>,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn slug(s: &str) -> String {
    let s: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    s.split('-')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("-")
}

fn pct(c: Option<f64>) -> String {
    c.map_or_else(|| "-".into(), |c| format!("{c:+.1}"))
}

/// The per-tool table: tool, glove, site, a_w, change, A(8); `csv`: full precision and empty
/// cells where the table shows "-".
fn tool_table(r: &BatchResult, csv: bool) -> Table {
    let mut columns = vec![
        ("tool", ""),
        ("glove", ""),
        ("site", ""),
        ("a_w_rms", "m/s2"),
        ("change_vs_bare", "%"),
        ("a8", "m/s2"),
        ("a8_from", ""),
        ("duration_h", "h"),
    ];
    if csv {
        columns.extend(super::AXIS_COLUMNS); // the handle's axes and a_hv
    }
    let mut t = Table::new(&columns);
    for tool in &r.tools {
        for row in &tool.results {
            let (a_w, change, a8) = if csv {
                (
                    format!("{:.6e}", row.a_w_rms),
                    row.change_vs_bare_pct
                        .map_or_else(String::new, |c| format!("{c:.3}")),
                    format!("{:.6e}", row.a8),
                )
            } else {
                (
                    sig(row.a_w_rms, 4),
                    pct(row.change_vs_bare_pct),
                    sig(row.a8, 3),
                )
            };
            t.push(vec![
                tool.tool.clone(),
                row.glove.to_string(),
                row.site.to_string(),
                a_w,
                change,
                a8,
                row.detail.a8_from.as_str().into(),
                format!("{}", tool.duration_h),
            ]);
            if csv && let Some(last) = t.rows.last_mut() {
                last.extend(super::axis_cells(
                    &tool.signal,
                    row.site == havsim::Place::Handle,
                ));
            }
        }
    }
    t
}

/// The day's A(8) per glove and site; `csv`: full precision and empty cells for people's "-".
fn day_table(r: &BatchResult, csv: bool) -> Table {
    let mut t = Table::new(&[
        ("glove", ""),
        ("site", ""),
        ("day_a8", "m/s2"),
        ("change_vs_bare", "%"),
        ("complete", ""),
        ("missing_tools", ""),
    ]);
    for d in &r.day {
        let (a8, change) = if csv {
            (
                format!("{:.6e}", d.a8),
                d.change_vs_bare_pct
                    .map_or_else(String::new, |c| format!("{c:.3}")),
            )
        } else {
            (sig(d.a8, 3), pct(d.change_vs_bare_pct))
        };
        t.push(vec![
            d.glove.to_string(),
            d.site.to_string(),
            a8,
            change,
            if d.complete { "yes" } else { "NO" }.into(),
            d.missing.join("; "),
        ]);
    }
    t
}

fn ranking_table(r: &BatchResult) -> Table {
    let mut t = Table::new(&[("tool", ""), ("site", ""), ("gloves_best_first", "")]);
    for tool in &r.tools {
        for rk in &tool.ranking {
            let list: Vec<String> = rk
                .gloves
                .iter()
                .zip(&rk.a_w_rms)
                .map(|(g, a)| format!("{g} ({})", sig(*a, 3)))
                .collect();
            t.push(vec![
                tool.tool.clone(),
                rk.site.to_string(),
                list.join(" < "),
            ]);
        }
    }
    t
}

fn render(r: &BatchResult, format: Format) -> Result<String> {
    Ok(match format {
        Format::Json => output::json(r)?,
        Format::Csv => tool_table(r, true).render_csv(),
        f => {
            let heading = |s: &str| {
                if f == Format::Markdown {
                    format!("\n## {s}\n\n")
                } else {
                    format!("\n{s}\n")
                }
            };
            // Names and paths come from the user: escaped for the format.
            let esc = |s: &str| {
                if f == Format::Markdown {
                    output::md_text(s)
                } else {
                    output::plain_text(s)
                }
            };
            let mut out = String::new();
            if f == Format::Markdown {
                out.push_str(&format!(
                    "# Batch glove evaluation: {}\n\nModel: {}\n",
                    esc(&r.scenario),
                    esc(&r.model)
                ));
            } else {
                out.push_str(&format!(
                    "scenario {}: {} tools x {} gloves, model {}\n",
                    esc(&r.scenario),
                    r.tools.len() + r.failures.iter().filter(|x| x.glove.is_none()).count(),
                    r.gloves.len(),
                    r.model
                ));
            }
            out.push_str(&heading("Tools"));
            for tool in &r.tools {
                let line = super::signal_line(&tool.tool, &tool.signal);
                let bullet = if f == Format::Markdown { "- " } else { "" };
                out.push_str(&format!(
                    "{bullet}{}; {} h a day\n",
                    esc(&line),
                    tool.duration_h
                ));
            }
            out.push_str(&heading(
                "Per tool, glove and site (a8 for the tool's daily duration)",
            ));
            out.push_str(&tool_table(r, false).render(f));
            out.push_str(&heading(
                if r.day.iter().all(|d| d.complete) {
                    "The day, all tools (A(8) at the handle is the compliance value)"
                } else {
                    "The day: INCOMPLETE, failed tools are missing from A(8) (rows marked NO understate the day)"
                },
            ));
            out.push_str(&day_table(r, false).render(f));
            if let Some(e) = &r.exposure {
                out.push_str(&heading(
                    "Daily exposure at the handle (as havsim exposure gives it)",
                ));
                out.push_str(&super::exposure::render(e, f)?);
            }
            out.push_str(&heading(
                "Gloves ranked per tool and site (lowest a_w first)",
            ));
            out.push_str(&ranking_table(r).render(f));
            if !r.failures.is_empty() {
                out.push_str(&heading("Failed"));
                for x in &r.failures {
                    out.push_str(&format!(
                        "- {}{}: {}\n",
                        esc(&x.tool),
                        x.glove
                            .as_ref()
                            .map(|g| format!(" ({})", esc(g.as_str())))
                            .unwrap_or_default(),
                        esc(&output::report_error(&x.error))
                    ));
                }
            }
            out.push_str(&format!("\n{}\n{}\n", r.note, super::replay::A8_FROM_NOTE));
            out
        }
    })
}

fn write_outputs(out: &mut OutputDir, r: &BatchResult, models: &[Model]) -> Result<()> {
    let mut put = |name: &str, text: &str| out.put(name, text.as_bytes());
    put("results.csv", &render(r, Format::Csv)?)?;
    put("results.json", &render(r, Format::Json)?)?;
    put("day.csv", &day_table(r, true).render_csv())?;

    // Fig. 4 for the scenario's gloves
    let freqs = default_sweep();
    let sites = [
        havsim_model::Site::Fingers,
        havsim_model::Site::Palm,
        havsim_model::Site::Forearm,
    ];
    let pts = transmissibility(models, &sites, &freqs);
    put(
        "transmissibility.svg",
        &super::transmissibility::fig4_svg(models, &sites, &pts)?,
    )?;

    let mut md = render(r, Format::Markdown)?;
    if let Ok(tests) = havsim::glove_test::glove_test(models) {
        let mut t = Table::new(&[
            ("glove", ""),
            ("site", ""),
            ("tr_m", "1"),
            ("tr_h", "1"),
            ("passes", ""),
        ]);
        for g in &tests {
            t.push(vec![
                g.glove.clone(),
                g.site.clone(),
                format!("{:.3}", g.tr_m),
                format!("{:.3}", g.tr_h),
                if g.passes { "yes" } else { "no" }.into(),
            ]);
        }
        md.push_str(&format!(
            "\n## Virtual ISO 10819-style glove test\n\nAt the glove's inner surfaces: palm = z_tp (the standard's palm adapter), fingers = z_tf (beyond the standard).\n\n{}\n{}\n",
            t.render_markdown(),
            havsim::glove_test::GLOVE_TEST_NOTE
        ));
    }
    md.push_str("\n## Plots\n\n![transmissibility](transmissibility.svg)\n\n");
    let mut plot_names = Vec::new();
    for (i, tool) in r.tools.iter().enumerate() {
        let s = match slug(&tool.tool) {
            s if s.is_empty() => format!("tool-{}", i + 1),
            s => s,
        };
        let spectra_name = out.unique_name(&format!("spectra-{s}"), "svg");
        let bars_name = out.unique_name(&format!("bars-{s}"), "svg");
        plot_names.push((spectra_name, bars_name));
    }
    let mut put = |name: &str, text: &str| out.put(name, text.as_bytes());
    for (tool, (spectra_name, bars_name)) in r.tools.iter().zip(&plot_names) {
        let site_names: Vec<havsim::Place> = {
            let mut v: Vec<havsim::Place> = Vec::new();
            for row in &tool.results {
                if !v.contains(&row.site) {
                    v.push(row.site);
                }
            }
            v
        };
        let spectra: Vec<Panel> = site_names
            .iter()
            .map(|site| Panel {
                title: site.to_string(),
                series: tool
                    .results
                    .iter()
                    .filter(|row| &row.site == site)
                    .map(|row| Series {
                        name: row.glove.to_string(),
                        points: row
                            .detail
                            .bands
                            .iter()
                            .map(|b| (b.nominal_hz, b.rms))
                            .collect(),
                    })
                    .collect(),
            })
            .collect();
        put(
            spectra_name,
            &log_log_panels(
                &format!("{}: one-third-octave spectra", tool.tool),
                "band (Hz)",
                "r.m.s. (m/s^2)",
                &spectra,
            )?,
        )?;
        let series: Vec<(String, Vec<f64>)> = r
            .gloves
            .iter()
            .map(|g| {
                (
                    g.clone(),
                    site_names
                        .iter()
                        .map(|site| {
                            tool.results
                                .iter()
                                .find(|x| x.glove.as_str() == g && &x.site == site)
                                .map_or(f64::NAN, |x| x.a_w_rms)
                        })
                        .collect(),
                )
            })
            .collect();
        put(
            bars_name,
            &grouped_bars(
                &format!(
                    "{}: W_h-weighted r.m.s. per site (model estimate)",
                    tool.tool
                ),
                "a_w (m/s^2)",
                &site_names.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
                &series,
            )?,
        )?;
        md.push_str(&format!(
            "### {}\n\n![a_w per site]({bars_name})\n\n![spectra]({spectra_name})\n\n",
            output::md_text(&tool.tool)
        ));
    }
    put("report.md", &md)?;
    Ok(())
}

pub fn run(a: Args) -> Result<ExitCode> {
    let mut scenario = Scenario::from_path(&a.scenario)?;
    if let Some(i) = a.integrator {
        scenario.integrator = i;
    }
    if a.model.is_some() {
        scenario.model = a.model.clone();
    }
    let models = havsim::models::load_models(scenario.model.as_deref(), &scenario.gloves)?;
    let total = scenario.tools.len() * models.len();
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} tool x glove runs, {elapsed}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let progress = |done: usize, _total: usize| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    };
    // The output folder is checked and locked before the computation, not after it.
    // Never silently nothing: without --out or the scenario's `out`, results/<scenario name>.
    let dir = a.out.clone().or(scenario.out.clone()).unwrap_or_else(|| {
        let name = slug(&scenario.name);
        Path::new("results").join(if name.is_empty() {
            "scenario".into()
        } else {
            name
        })
    });
    let mut out_dir = OutputDir::prepare(&dir)?;
    let r = run_batch(&scenario, &models, a.jobs, &progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    for tool in &r.tools {
        for w in &tool.signal.warnings {
            eprintln!("havsim: warning: {}: {w}", tool.tool);
        }
    }
    if let Some(e) = &r.exposure {
        super::report_warnings(&[], &e.warnings);
    }
    for f in &r.failures {
        eprintln!(
            "havsim: error: tool '{}'{}: {}",
            f.tool,
            f.glove
                .as_ref()
                .map(|g| format!(" with glove {g}"))
                .unwrap_or_default(),
            f.error
        );
    }
    // Files and stdout carry the errors without quoted excerpts of the input (stderr above
    // has them in full).
    let mut r = r;
    for f in &mut r.failures {
        f.error = output::report_error(&f.error);
    }
    write_outputs(&mut out_dir, &r, &models)?;
    let files = out_dir.commit()?;
    eprintln!("havsim: wrote {} files to {}", files.len(), dir.display());
    output::print(&render(&r, a.format)?)?;
    Ok(if r.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
