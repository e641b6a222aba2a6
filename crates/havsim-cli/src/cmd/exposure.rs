//! `havsim exposure`.

use std::process::ExitCode;

use anyhow::Result;
use havsim::exposure::{ToolSpec, daily_exposure};

use super::SignalArgs;
use crate::output::{self, Format, Table, sig};

/// Daily exposure A(8) from several tools: HSE points, EAV/ELV, time to reach them.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A tool: NAME=VALUE@DURATION, VALUE an a_hv in m/s² or a signal file (evaluated at the
    /// handle: W_h, all axes), DURATION like 2h, 45m, 1.5h, 1h30m, 90s. Repeatable.
    #[arg(long = "tool", value_name = "NAME=VALUE@DURATION", required = true)]
    tools: Vec<String>,
    #[command(flatten)]
    read: SignalArgs,
    /// Seconds dropped at the start of each signal file (the filters' start-up step).
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    settle: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn hours(h: f64) -> String {
    if !h.is_finite() {
        return "never".into();
    }
    let m = (h * 60.0).round() as i64;
    if m >= 60 {
        format!("{}h{:02}m", m / 60, m % 60)
    } else {
        format!("{m}m")
    }
}

pub fn run(a: Args) -> Result<ExitCode> {
    let specs = a
        .tools
        .iter()
        .map(|t| ToolSpec::parse(t))
        .collect::<Result<Vec<_>, _>>()?;
    let r = daily_exposure(&specs, &a.read.read_options()?, a.settle)?;
    for t in &r.tools {
        if let Some(s) = &t.signal {
            super::report_warnings(&s.notes, &s.warnings);
        }
    }
    if a.format == Format::Json {
        output::print(&output::json(&r)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut t = Table::new(&[
        ("tool", ""),
        ("a_hv", "m/s2"),
        ("duration_h", "h"),
        ("a8", "m/s2"),
        ("points", ""),
        ("time_to_eav", ""),
        ("time_to_elv", ""),
    ]);
    for tool in &r.tools {
        t.push(vec![
            tool.name.clone(),
            sig(tool.a_hv, 3),
            sig(tool.duration_h, 3),
            format!("{:.2}", tool.a8),
            format!("{:.0}", tool.points),
            hours(tool.time_to_eav_h),
            hours(tool.time_to_elv_h),
        ]);
    }
    let mut out = t.render(a.format);
    if a.format != Format::Csv {
        for tool in &r.tools {
            if let Some(s) = &tool.signal {
                out.push_str(&format!("{}\n", super::signal_line(&tool.name, s)));
            }
        }
        out.push_str(&format!(
            "\nDaily exposure A(8) = {:.2} m/s2, {:.0} points ({}; EAV 2.5 m/s2 = 100 points, ELV 5 m/s2 = 400 points)\n",
            r.a8, r.points, r.band
        ));
        out.push_str(&format!(
            "ISO 5349-1 Annex C: about {:.1} years of such days until 10 % of exposed workers show finger blanching\n",
            r.years_to_blanching
        ));
    }
    output::print(&out)?;
    Ok(ExitCode::SUCCESS)
}
