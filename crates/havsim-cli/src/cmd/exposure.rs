//! `havsim exposure`.

use std::process::ExitCode;

use anyhow::Result;
use havsim::exposure::{ExposureReport, ToolSpec, daily_exposure};

use super::SignalArgs;
use crate::output::{self, Format, Table, sig};

/// Daily exposure A(8) from several tools: HSE points, whether the action value (EAV) is
/// reached and the limit value (ELV) exceeded, and the time to reach them.
#[derive(clap::Args, Debug)]
#[command(after_help = "EXAMPLES:
  havsim exposure --tool grinder=4@2h --tool drill=9@1h
  havsim exposure --tool logger=day.csv:g@2h --settle 0.5       # a logger file in g
  havsim exposure --tool grinder=4@2h --format csv > day.csv

VALUE is an a_hv in m/s² (a number), or a signal file evaluated at the handle (W_h, all axes).
`:UNITS` after the value (`:g`, `:m/s2`) gives its units, for that tool only (default: --units).
The day is judged on A(8) as printed (0.01 m/s²): the action value is reached at 2.50 m/s² or
more, the limit value exceeded only above 5.00 m/s². More: havsim docs hygienists, havsim docs outputs")]
pub struct Args {
    /// A tool: NAME=VALUE@DURATION or NAME=VALUE:UNITS@DURATION, DURATION like 2h, 45m, 1.5h,
    /// 1h30m, 90s. Repeatable.
    #[arg(
        long = "tool",
        value_name = "NAME=VALUE[:UNITS]@DURATION",
        required = true
    )]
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

/// Hours for tables: `1h51m`, `45m`; past a day `> 24h` (no working day reaches it).
fn hours(h: f64) -> String {
    if !h.is_finite() || h > 24.0 {
        return "> 24h".into();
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
    super::report_warnings(&[], &r.warnings);
    output::print(&render(&r, a.format)?)?;
    Ok(ExitCode::SUCCESS)
}

/// The exposure report in `format`; CSV at full precision with the day as its last row.
pub fn render(r: &ExposureReport, format: Format) -> Result<String> {
    if format == Format::Json {
        return output::json(r);
    }
    if format == Format::Csv {
        let mut t = Table::new(&[
            ("tool", ""),
            ("a_hv", ""),
            ("duration_h", ""),
            ("a8", ""),
            ("points", ""),
            ("time_to_eav_h", ""),
            ("time_to_elv_h", ""),
            ("eav_reached", ""),
            ("elv_exceeded", ""),
            ("band", ""),
        ]);
        // `{}` prints the shortest text that reads back as the same f64
        for tool in &r.tools {
            t.push(vec![
                tool.name.clone(),
                format!("{}", tool.a_hv),
                format!("{}", tool.duration_h),
                format!("{}", tool.a8),
                format!("{}", tool.points),
                format!("{}", tool.time_to_eav_h),
                format!("{}", tool.time_to_elv_h),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
        t.push(vec![
            "day".into(),
            String::new(),
            format!("{}", r.total_duration_h),
            format!("{}", r.a8),
            format!("{}", r.points),
            format!("{}", r.time_to_eav_h),
            format!("{}", r.time_to_elv_h),
            r.eav_reached.to_string(),
            r.elv_exceeded.to_string(),
            r.band.clone(),
        ]);
        return Ok(t.render_csv());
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
    let mut out = t.render(format);
    for tool in &r.tools {
        if let Some(s) = &tool.signal {
            out.push_str(&format!("{}\n", super::signal_line(&tool.name, s)));
        }
    }
    out.push_str(&day_text(r));
    Ok(out)
}

/// The day in words: A(8), points and band, the verdict, the Annex C line.
pub fn day_text(r: &ExposureReport) -> String {
    format!(
        "\nDaily exposure A(8) = {:.2} m/s2, {:.0} points ({}; EAV 2.5 m/s2 = 100 points, ELV 5 m/s2 = 400 points)\n{}.\n{}\n",
        r.a8, r.points, r.band, r.verdict, r.blanching
    )
}
