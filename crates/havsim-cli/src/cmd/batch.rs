//! `havsim batch`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use havsim::batch::{BatchResult, run_batch};
use havsim::model::Model;
use havsim::report::batch::{render, slug};
use havsim::report::outputs::{BatchReport, batch_outputs};
use havsim::report::report_error;
use havsim::scenario::Scenario;

use crate::outdir::OutputDir;
use crate::output::{self, Format};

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
    integrator: Option<havsim::sim::Integrator>,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Writes every file of the batch's output set (havsim::report's registry) into the folder.
fn write_outputs(out: &mut OutputDir, r: &BatchResult, models: &[Model]) -> Result<()> {
    let report = BatchReport::new(r, models);
    for file in batch_outputs(&report)? {
        out.put(&file.name, &file.bytes)?;
    }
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
        f.error = report_error(&f.error);
    }
    write_outputs(&mut out_dir, &r, &models)?;
    let files = out_dir.commit()?;
    eprintln!("havsim: wrote {} files to {}", files.len(), dir.display());
    output::print(&render(&r, a.format.into())?)?;
    Ok(if r.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
