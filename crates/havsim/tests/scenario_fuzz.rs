//! Property test of scenario files (reliability issue, "Done when"): random magnitudes in every
//! numeric key (1e-300…1e300, NaN, inf, negative) never panic, never hang (each case bounded),
//! and never give a non-finite number in a batch that succeeds.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use havsim::batch::run_batch;
use havsim::models::load_models;
use havsim::scenario::Scenario;
use proptest::prelude::*;

/// A TOML number: mostly a sensible value in `lo..hi` (so that many cases run a whole batch),
/// else any magnitude 1e-300…1e300 of either sign, 0, or TOML's `nan` and `inf`.
fn magnitude(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (lo..hi).prop_map(|x| format!("{x}")),
        1 => (-300i32..=300, any::<bool>(), 1u32..10).prop_map(|(e, neg, m)| format!(
            "{}{m}e{e}",
            if neg { "-" } else { "" }
        )),
        1 => prop_oneof![Just("nan"), Just("inf"), Just("-inf"), Just("0")].prop_map(String::from),
    ]
}

/// settle_s, tool hours, axis_factor, duration_s, sample_rate_hz, ahv.
fn values() -> impl Strategy<Value = Vec<String>> {
    (
        magnitude(0.0, 0.5),
        magnitude(0.5, 8.0),
        magnitude(1.0, 1.7),
        magnitude(0.5, 2.0),
        magnitude(5000.0, 20000.0),
        magnitude(0.5, 20.0),
    )
        .prop_map(|(a, b, c, d, e, f)| vec![a, b, c, d, e, f])
}

fn scenario_text(v: &[String]) -> String {
    format!(
        "[scenario]\nname = \"fuzz\"\ngloves = [\"bare\"]\n[options]\nsettle_s = {}\n\
         [[tools]]\nname = \"t\"\nduration = \"{}h\"\naxis_factor = {}\nsynth = \"grinder\"\n\
         [tools.params]\nduration_s = {}\nsample_rate_hz = {}\nahv = {}\n",
        v[0], v[1], v[2], v[3], v[4], v[5]
    )
}

/// Runs `f` on a thread; fails the case if it takes longer than `secs` or panics.
fn bounded<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("no answer within {secs} s"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the case panicked"),
    }
}

static RAN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_scenario_magnitudes_never_panic_hang_or_give_nan(
        v in values()
    ) {
        let text = scenario_text(&v);
        let outcome = bounded(30, move || {
            let s = Scenario::parse(&text, Path::new("fuzz.toml")).map_err(|e| e.to_string())?;
            let models = load_models(None, &["bare".into()]).map_err(|e| e.to_string())?;
            run_batch(&s, &models, Some(1), &|_, _| {}).map_err(|e| e.to_string())
        });
        if let Ok(r) = outcome {
            RAN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            for t in &r.tools {
                prop_assert!(t.handle_a8.is_finite(), "{:?}", v);
                for row in &t.results {
                    prop_assert!(row.a_w_rms.is_finite(), "{:?}: {}", v, row.a_w_rms);
                }
            }
            for d in &r.day {
                prop_assert!(d.a8.is_finite() || !d.complete, "{:?}", v);
            }
        }
    }
}

#[test]
fn the_property_test_runs_whole_batches() {
    // Not vacuous: run the property's cases here too and count the batches that completed.
    random_scenario_magnitudes_never_panic_hang_or_give_nan();
    assert!(
        RAN.load(std::sync::atomic::Ordering::Relaxed) >= 3,
        "only {} cases got past the parser",
        RAN.load(std::sync::atomic::Ordering::Relaxed)
    );
}
