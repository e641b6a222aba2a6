//! End-to-end tests of `havsim replay --engine spectral`.

mod common;
use common::{fails, ok};

fn csv_rows(out: &str) -> Vec<Vec<String>> {
    out.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn spectral_replay_gives_time_domain_a_w_and_says_what_it_did_not_compute() {
    let args = |engine: &str| {
        [
            "replay",
            "signals/hammer-drill.wav",
            "--engine",
            engine,
            "--format",
            "csv",
        ]
        .map(str::to_string)
    };
    let time = csv_rows(&ok(&args("time").each_ref().map(String::as_str)));
    let spectral = csv_rows(&ok(&args("spectral").each_ref().map(String::as_str)));
    assert_eq!(time.len(), spectral.len());
    for (t, s) in time.iter().zip(&spectral) {
        assert_eq!(t[..2], s[..2], "same glove and site order");
        let (a, b): (f64, f64) = (t[2].parse().unwrap(), s[2].parse().unwrap());
        // docs/spectral.md: hammer-drill.wav within 0.11 % at every site
        assert!((b / a - 1.0).abs() < 0.005, "{t:?} vs {s:?}");
        if t[1] == "handle" {
            assert_eq!(t, s, "the handle row is metered in the time domain");
        } else {
            assert!(
                s[4].is_empty() && s[5].is_empty(),
                "MTVV, crest: not computed"
            );
        }
    }
    let table = ok(&["replay", "signals/hammer-drill.wav", "--engine", "spectral"]);
    assert!(table.contains("n/a"), "{table}");
    assert!(table.contains("Spectral engine"), "{table}");
}

#[test]
fn spectral_replay_refuses_what_needs_the_time_signal() {
    let err = fails(&[
        "replay",
        "signals/hammer-drill.wav",
        "--engine",
        "spectral",
        "--bands",
    ]);
    assert!(err.contains("--engine time"), "{err}");
    let err = fails(&["replay", "signals/hammer-drill.wav", "--engine", "fast"]);
    assert!(err.contains("spectral"), "{err}");
}
