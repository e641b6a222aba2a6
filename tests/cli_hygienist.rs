//! End-to-end tests for hygienists: verdicts, help, docs, templates, installation.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn havsim_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_havsim"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the havsim binary runs")
}

fn havsim(args: &[&str]) -> Output {
    havsim_in(&root(), args)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(args: &[&str]) -> String {
    let o = havsim(args);
    assert!(o.status.success(), "havsim {args:?} failed: {}", stderr(&o));
    stdout(&o)
}

fn fails(args: &[&str]) -> String {
    let o = havsim(args);
    assert!(!o.status.success(), "havsim {args:?} should fail");
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    stderr(&o)
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = ok(args);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

#[test]
fn regression_exposure_json_says_reached_and_exceeded_as_the_directive_does() {
    let v = json(&["exposure", "--tool", "breaker=5@8h", "--format", "json"]);
    assert_eq!(v["eav_reached"], true);
    assert_eq!(v["elv_exceeded"], false, "exactly 5.00 is at the limit, not above");
    assert_eq!(v["band"], "at ELV");
    assert!(v.get("exceeds_eav").is_none() && v.get("exceeds_elv").is_none());
    let v = json(&[
        "exposure", "--tool", "a=4@2h", "--tool", "b=9@1h", "--format", "json",
    ]);
    assert!(v["points"].as_f64().unwrap() > 100.0);
    assert_eq!(v["eav_reached"], true);
    assert_eq!(v["elv_exceeded"], false);
    assert_eq!(v["band"], "EAV reached");
    assert!(v["verdict"].as_str().unwrap().contains("the action value is exceeded"));
    for t in v["tools"].as_array().unwrap() {
        for k in ["points", "time_to_eav_h", "time_to_elv_h"] {
            assert!(t[k].is_number(), "{k}: {t}");
        }
    }
    let v = json(&["exposure", "--tool", "a=12@4h", "--format", "json"]);
    assert_eq!(v["elv_exceeded"], true);
    assert_eq!(v["band"], "ELV exceeded");
    let table = ok(&["exposure", "--tool", "breaker=5@8h"]);
    assert!(table.contains("at the limit value"), "{table}");
}

#[test]
fn regression_exposure_csv_ends_with_the_day_at_full_precision() {
    let out = ok(&[
        "exposure", "--tool", "saw=4.6@2h", "--tool", "trimmer=6.0@1h", "--tool",
        "other=3.6@2h", "--format", "csv",
    ]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 3 + 1, "{out}");
    assert!(lines[0].starts_with("tool,a_hv,duration_h,a8,points,time_to_eav_h,time_to_elv_h"));
    let day: Vec<&str> = lines[4].split(',').collect();
    assert_eq!(day[0], "day");
    let a8: f64 = day[3].parse().unwrap();
    let want = ((4.6f64.powi(2) * 2.0 + 36.0 + 3.6f64.powi(2) * 2.0) / 8.0).sqrt();
    assert!((a8 - want).abs() < 1e-12, "{a8} vs {want}: not full precision");
    assert_eq!(&day[7..], ["true", "false", "EAV reached"]);
    // times are numbers of hours, not 1h51m
    let saw: Vec<&str> = lines[1].split(',').collect();
    assert!((saw[5].parse::<f64>().unwrap() - 8.0 * (2.5f64 / 4.6).powi(2)).abs() < 1e-12);
    assert!(!out.contains("h0") && !out.contains("m,"), "{out}");
}

#[test]
fn regression_exposure_times_past_a_day_are_not_hours_and_minutes() {
    let out = ok(&["exposure", "--tool", "sander=0.8@1h"]);
    assert!(out.contains("> 24h") && !out.contains("100h"), "{out}");
}

#[test]
fn regression_tool_magnitude_with_unit_is_a_form_error() {
    let e = fails(&["exposure", "--tool", "a=4m/s2@2h"]);
    assert!(
        e.contains("neither a number nor an existing signal file") && !e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn exposure_takes_units_per_tool_and_warns_about_implausible_ones() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("g.wav");
    ok(&[
        "synth", "grinder", "--duration", "2", "--fs", "10000", "--ahv", "0.2", "-o",
        f.to_str().unwrap(),
    ]);
    let f = f.to_str().unwrap();
    // read as m/s²: 0.2 m/s², implausibly low, and the warning says what g would give
    let o = havsim(&["exposure", "--tool", &format!("logger={f}@2h"), "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!((v["tools"][0]["a_hv"].as_f64().unwrap() - 0.2).abs() < 0.01);
    let e = stderr(&o);
    assert!(e.contains("check the units") && e.contains("in g would be 1.96"), "{e}");
    // the same file in g, for this tool only
    let o = havsim(&[
        "exposure", "--tool", &format!("logger={f}:g@2h"), "--tool", "other=3@1h", "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let a = v["tools"][0]["a_hv"].as_f64().unwrap();
    assert!((a - 0.2 * 9.80665).abs() < 0.02, "{a}");
    assert!(!stderr(&o).contains("check the units"), "{}", stderr(&o));
    let o = havsim(&["exposure", "--tool", "x=80@1h"]);
    assert!(stderr(&o).contains("unusually high"), "{}", stderr(&o));
}

#[test]
fn regression_annex_c_years_only_inside_the_range_it_covers() {
    let v = json(&["exposure", "--tool", "a=1@2h", "--format", "json"]);
    assert!(v["years_to_blanching"].is_null());
    let t = ok(&["exposure", "--tool", "a=1@2h"]);
    assert!(t.contains("outside the 2–20 m/s²") && !t.contains("years of such days"), "{t}");
    let t = ok(&["exposure", "--tool", "a=5@3h"]);
    assert!(t.contains("years of such days") && t.contains("covers A(8) 2–20 m/s²"), "{t}");
}
