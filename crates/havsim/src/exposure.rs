//! Daily exposure: several tools, each an a_hv (given, or evaluated from a signal at the
//! handle: W_h, all axes) and a daily duration → A(8), HSE points, EAV/ELV, time to reach them,
//! and the ISO 5349-1 Annex C years to finger blanching.

use std::path::{Path, PathBuf};

use havsim_iso::exposure::{self as iso, DailyExposure, ExposureBand, ToolExposure};
use havsim_signal::ReadOptions;
use serde::Serialize;

use crate::JobError;
use crate::replay::{ReplayOptions, SignalSummary, replay};

/// A tool as given: `NAME=VALUE@DURATION`, VALUE an a_hv in m/s² or a signal file.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolSpec {
    /// Label.
    pub name: String,
    /// The magnitude.
    pub value: ToolValue,
    /// Daily duration, h.
    pub duration_h: f64,
}

/// How a tool's a_hv is known.
#[derive(Debug, Clone, PartialEq)]
pub enum ToolValue {
    /// Given, m/s².
    Ahv(f64),
    /// Evaluated from this signal file at the handle.
    Signal(PathBuf),
}

impl ToolSpec {
    /// Parses `NAME=VALUE@DURATION` (e.g. `grinder=4.2@2h`, `drill=signals/drill.wav@1h30m`).
    pub fn parse(arg: &str) -> Result<ToolSpec, JobError> {
        let bad = |why: &str| {
            JobError::Invalid(format!(
                "--tool '{arg}': {why}; write NAME=VALUE@DURATION, e.g. grinder=4.2@2h or drill=drill.wav@45m"
            ))
        };
        let (name, rest) = arg.split_once('=').ok_or_else(|| bad("no '='"))?;
        let (value, duration) = rest
            .rsplit_once('@')
            .ok_or_else(|| bad("no '@' before the duration"))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(bad("the name is empty"));
        }
        let duration_h = iso::parse_duration_h(duration.trim())
            .map_err(|e| JobError::Invalid(format!("--tool '{arg}': {e}")))?;
        let value = match value.trim().parse::<f64>() {
            Ok(a) if a.is_finite() && a > 0.0 => ToolValue::Ahv(a),
            Ok(a) => return Err(bad(&format!("the magnitude {a} m/s² must be a number > 0"))),
            Err(_) if value.trim().is_empty() => return Err(bad("the value is empty")),
            Err(_) => ToolValue::Signal(PathBuf::from(value.trim())),
        };
        Ok(ToolSpec {
            name: name.to_string(),
            value,
            duration_h,
        })
    }
}

/// One tool's share of the day.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToolReport {
    /// Label.
    pub name: String,
    /// Vibration total value a_hv, m/s².
    pub a_hv: f64,
    /// Daily duration, h.
    pub duration_h: f64,
    /// Partial daily exposure A_i(8) = a_hv·√(T/8 h), m/s².
    pub a8: f64,
    /// HSE exposure points, 2·a_hv²·T with T in hours.
    pub points: f64,
    /// Time with this tool alone to reach the EAV (2.5 m/s²), h.
    pub time_to_eav_h: f64,
    /// Time with this tool alone to reach the ELV (5 m/s²), h.
    pub time_to_elv_h: f64,
    /// When a_hv came from a signal: what was evaluated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub signal: Option<SignalSummary>,
}

/// The day's exposure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExposureReport {
    /// Daily exposure A(8) = √(Σ A_i(8)²), m/s².
    pub a8: f64,
    /// Total HSE points (100 = EAV, 400 = ELV).
    pub points: f64,
    /// Total exposure time, h.
    pub total_duration_h: f64,
    /// A(8) ≥ 2.5 m/s².
    pub exceeds_eav: bool,
    /// A(8) ≥ 5 m/s².
    pub exceeds_elv: bool,
    /// `below EAV`, `above EAV` or `above ELV`.
    pub band: String,
    /// ISO 5349-1 Annex C: D_y = 31.8·A(8)^−1.06 years to 10 % prevalence of finger blanching.
    pub years_to_blanching: f64,
    /// Per tool.
    pub tools: Vec<ToolReport>,
}

/// The a_hv of a signal file at the handle (W_h, all three axes when present).
/// `settle_s` seconds at the start are left out (the filters' start-up step).
pub fn handle_ahv(
    path: &Path,
    read: &ReadOptions,
    settle_s: f64,
) -> Result<SignalSummary, JobError> {
    let mut src = havsim_signal::open(path, read)?;
    let r = replay(
        &mut src,
        &[],
        &ReplayOptions {
            settle_s,
            ..ReplayOptions::default()
        },
    )?;
    Ok(r.signal)
}

/// Evaluates a working day; signal files are read with `read`, dropping `settle_s` seconds.
pub fn daily_exposure(
    tools: &[ToolSpec],
    read: &ReadOptions,
    settle_s: f64,
) -> Result<ExposureReport, JobError> {
    if tools.is_empty() {
        return Err(JobError::Invalid(
            "no tools: give at least one --tool NAME=VALUE@DURATION".into(),
        ));
    }
    let mut day = DailyExposure::new(Vec::new())?;
    let mut reports = Vec::with_capacity(tools.len());
    for t in tools {
        let (a_hv, signal) = match &t.value {
            ToolValue::Ahv(a) => (*a, None),
            ToolValue::Signal(p) => {
                let s = handle_ahv(p, read, settle_s)?;
                (s.a_hv, Some(s))
            }
        };
        if a_hv.is_nan() || a_hv <= 0.0 {
            return Err(JobError::Invalid(format!(
                "tool '{}': a_hv is {a_hv} m/s²; a tool's magnitude must be > 0",
                t.name
            )));
        }
        let tool = ToolExposure::new(t.name.clone(), a_hv, t.duration_h)?;
        reports.push(ToolReport {
            name: t.name.clone(),
            a_hv,
            duration_h: t.duration_h,
            a8: tool.partial_a8(),
            points: tool.points(),
            time_to_eav_h: iso::time_to_eav_h(a_hv),
            time_to_elv_h: iso::time_to_elv_h(a_hv),
            signal,
        });
        day.push(tool)?;
    }
    let band = match day.band() {
        ExposureBand::BelowEav => "below EAV",
        ExposureBand::AboveEav => "above EAV",
        ExposureBand::AboveElv => "above ELV",
    };
    Ok(ExposureReport {
        a8: day.a8(),
        points: day.points(),
        total_duration_h: day.total_duration_h(),
        exceeds_eav: day.a8() >= iso::EAV,
        exceeds_elv: day.a8() >= iso::ELV,
        band: band.to_string(),
        years_to_blanching: day.years_to_blanching(),
        tools: reports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn day(tools: &[&str]) -> ExposureReport {
        let specs: Vec<ToolSpec> = tools.iter().map(|t| ToolSpec::parse(t).unwrap()).collect();
        daily_exposure(&specs, &ReadOptions::default(), 0.0).unwrap()
    }

    #[test]
    fn iso_5349_2_annex_e_examples() {
        let r = day(&["breaker=7.4@2.5h"]);
        assert!((r.a8 - 4.1).abs() < 0.05, "{}", r.a8);
        let r = day(&["saw=4.6@2h", "trimmer=6.0@1h", "other=3.6@2h"]);
        let partial: Vec<f64> = r.tools.iter().map(|t| t.a8).collect();
        for (got, want) in partial.iter().zip([2.30, 2.12, 1.80]) {
            assert!((got - want).abs() < 0.005, "{partial:?}");
        }
        assert!((r.a8 - 3.61).abs() < 0.005, "{}", r.a8);
        assert!(r.exceeds_eav && !r.exceeds_elv);
    }

    #[test]
    fn hse_points_and_times() {
        let r = day(&["grinder=5@3h"]);
        assert!((r.points - 150.0).abs() < 1e-9);
        assert!((r.tools[0].time_to_eav_h - 2.0).abs() < 1e-12);
        assert!((r.tools[0].time_to_elv_h - 8.0).abs() < 1e-12);
        assert!((r.years_to_blanching - 31.8 * r.a8.powf(-1.06)).abs() < 1e-9);
    }

    #[test]
    fn bad_tools_are_errors() {
        for bad in [
            "grinder",
            "grinder=4",
            "=4@2h",
            "g=0@2h",
            "g=-3@2h",
            "g=4@0h",
            "g=4@-2h",
            "g=4@soon",
            "g=@2h",
        ] {
            assert!(ToolSpec::parse(bad).is_err(), "{bad}");
        }
        let specs: Vec<ToolSpec> = ["a=3@20h", "b=3@5h"]
            .iter()
            .map(|t| ToolSpec::parse(t).unwrap())
            .collect();
        let e = daily_exposure(&specs, &ReadOptions::default(), 0.0).unwrap_err();
        assert!(e.to_string().contains("24"), "{e}");
        assert!(matches!(
            ToolSpec::parse("d=missing.wav@1h").unwrap().value,
            ToolValue::Signal(_)
        ));
    }
}
