//! End-to-end tests of the `havsim` binary: what a user types, what they see.

use std::path::Path;
use std::process::{Command, Output};

fn havsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_havsim"))
        .args(args)
        .output()
        .expect("the havsim binary runs")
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

/// Reference values from tests/reference/model_freqresp.py (independent: numpy, matrices typed
/// from the paper's equations).
fn reference(glove: &str, site: &str, freq: &str) -> f64 {
    let csv = include_str!("reference/transmissibility.csv");
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[0] == glove
            && f[1] == site
            && f[2].parse::<f64>().unwrap() == freq.parse::<f64>().unwrap()
        {
            return f[3].parse().unwrap();
        }
    }
    panic!("no reference for {glove} {site} {freq}");
}

#[test]
fn transmissibility_csv_matches_the_independent_reference() {
    let out = ok(&[
        "transmissibility",
        "--glove",
        "bare",
        "--glove",
        "air-bladder",
        "--glove",
        "gel-filled",
        "--freq",
        "12,145,1250",
        "--format",
        "csv",
    ]);
    let mut lines = out.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, "glove,site,freq_hz,magnitude,phase_deg");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3 * 3 * 3);
    for r in &rows {
        let want = reference(r[0], r[1], r[2]);
        let got: f64 = r[3].parse().unwrap();
        assert!((got - want).abs() < 0.005 * want, "{r:?}: want {want}");
    }
}

#[test]
fn transmissibility_default_sweep_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("fig4.svg");
    let out = ok(&[
        "transmissibility",
        "--format",
        "csv",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let rows = out.lines().count() - 1;
    assert_eq!(rows, 3 * 3 * 301);
    let first: Vec<&str> = out.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[2], "2");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("fingers") && text.contains("air-bladder"));
}

#[test]
fn transmissibility_json_and_table() {
    let out = ok(&[
        "transmissibility",
        "--glove",
        "bare",
        "--freq",
        "145",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["results"].as_array().unwrap().len(), 3);
    assert_eq!(v["results"][0]["site"], "fingers");
    let table = ok(&["transmissibility", "--glove", "bare", "--freq", "145"]);
    assert!(table.lines().next().unwrap().contains("freq_hz [Hz]"));
}

#[test]
fn bad_frequencies_are_errors() {
    assert!(fails(&["transmissibility", "--freq", "0"]).contains("not a frequency > 0"));
    assert!(fails(&["transmissibility", "--freq", "-5"]).contains("not a frequency > 0"));
    assert!(fails(&["transmissibility", "--freq", "abc"]).contains("not a number"));
    assert!(
        fails(&["transmissibility", "--fmin", "100", "--fmax", "10"]).contains("must be above")
    );
}

#[test]
fn unknown_glove_and_bad_glove_file() {
    assert!(fails(&["transmissibility", "--glove", "leather"]).contains("no such glove"));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.toml");
    std::fs::write(
        &p,
        "[glove]\nname = \"g\"\n[parameters]\nk4 = { value = -1, unit = \"N/m\" }\n",
    )
    .unwrap();
    let e = fails(&["transmissibility", "--glove", p.to_str().unwrap()]);
    assert!(e.contains("g.toml:4:") && e.contains("negative"), "{e}");
}

#[test]
fn user_glove_file_works() {
    // a copy of the built-in air-bladder glove gives the built-in numbers
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("mine.toml");
    let text = include_str!("../crates/havsim-model/data/gloves/air-bladder.toml")
        .replace("name = \"air-bladder\"", "name = \"mine\"");
    std::fs::write(&p, text).unwrap();
    let a = ok(&[
        "transmissibility",
        "--glove",
        p.to_str().unwrap(),
        "--freq",
        "500",
        "--format",
        "csv",
    ]);
    let b = ok(&[
        "transmissibility",
        "--glove",
        "air-bladder",
        "--freq",
        "500",
        "--format",
        "csv",
    ]);
    assert_eq!(a.replace("mine,", "air-bladder,"), b);
}

#[test]
fn model_command_reports_modes_and_estimates() {
    let out = ok(&["model"]);
    assert!(out.contains("144.64") && out.contains("57.68"), "{out}");
    let out = ok(&["model", "--glove", "gel-filled", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dof"], 8);
    let est: Vec<f64> = v["paper_estimates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["freq_hz"].as_f64().unwrap())
        .collect();
    assert!(
        (est[0] - 155.38).abs() < 0.01 && (est[1] - 54.97).abs() < 0.01,
        "{est:?}"
    );
    assert_eq!(v["undamped_modes"].as_array().unwrap().len(), 8);
    assert!(Path::new(env!("CARGO_BIN_EXE_havsim")).exists());
}
