//! Absurd parameters, rates and integrators: an error naming the model, never a panic, a hang
//! or a non-finite number (red-team D5, D6, D7, D12).

use super::*;
use havsim_model::{Glove, ModelFile};
use proptest::prelude::*;
use std::time::Duration;

const GEL: &str = include_str!("../../havsim-model/data/gloves/gel-filled.toml");
const BENT_ARM: &str = include_str!("../../havsim-model/data/bent-arm.toml");

/// Runs `f` on its own thread; panics if it takes longer than `secs` (a hang).
fn bounded<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(v) => v,
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            panic!("no answer within {secs} s: a hang")
        }
        Err(_) => panic!("the case panicked (see above)"),
    }
}

/// `text` with the parameter `name`'s value replaced (its unit kept).
fn with_value(text: &str, name: &str, value: &str) -> String {
    text.lines()
        .map(|l| {
            if l.split_whitespace().next() == Some(name) && l.contains("value") {
                let unit = l
                    .split("unit = \"")
                    .nth(1)
                    .and_then(|r| r.split('"').next());
                format!(
                    "{name} = {{ value = {value}, unit = \"{}\" }}",
                    unit.unwrap_or("kg")
                )
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn glove(changes: &[(&str, &str)]) -> Result<Model, havsim_model::ModelError> {
    let mut text = GEL.replace("name = \"gel-filled\"", "name = \"test-glove\"");
    for (n, v) in changes {
        text = with_value(&text, n, v);
    }
    let g = Glove::parse(&text, "test-glove.toml")?;
    Model::build(&ModelFile::builtin(), Some(&g))
}

/// Plans and, if that succeeds, runs 0.2 s of noise (Dopri5: 0.01 s): every output must be
/// finite.
fn plan_and_run(m: &Model, fs: f64, integrator: Integrator) -> Result<(), SimError> {
    let sites = m.sites();
    let mut sim = Simulator::new(m, &sites, fs, integrator)?;
    let secs = if integrator == Integrator::Dopri5 {
        0.01
    } else {
        0.2
    };
    let n = (secs * fs) as usize;
    let u: Vec<f64> = (0..n)
        .map(|k| ((k * 7919) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    let mut y = vec![0.0; sites.len() * n];
    sim.process(&u, &mut y);
    sim.status()?;
    assert!(
        y.iter().all(|v| v.is_finite()),
        "{}: planned without error but the output is not finite",
        m.name
    );
    Ok(())
}

/// Amplitude of the `f` Hz component of `y` over its last `n` samples (whole cycles).
fn amplitude(y: &[f64], fs: f64, f: f64, n: usize) -> f64 {
    let start = y.len() - n;
    let (mut a, mut b) = (0.0, 0.0);
    for (k, v) in y[start..].iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * f * (start + k) as f64 / fs;
        a += v * w.sin();
        b += v * w.cos();
    }
    2.0 * (a * a + b * b).sqrt() / n as f64
}

#[test]
fn regression_stiff_glove_damping_gives_wrong_numbers() {
    // c4 = c5 = 1e10 N·s/m gave fingers 548 m/s² for 4 at the handle (D7); −6 % at 1e8. The
    // band correction was fitted to the state-space response, which loses every digit there
    // (B grows like c²); fitted to the model's second-order response the step is right again.
    for c in ["1e7", "1e8", "1e9"] {
        let m = glove(&[("c4", c), ("c5", c)]).unwrap();
        let sites = m.sites();
        let fs = 10_000.0;
        let mut sim = Simulator::new(&m, &sites, fs, Integrator::Exact).unwrap();
        assert!(
            sim.accuracy().max_magnitude_error < ACCURACY_TARGET,
            "{c}: {:?}",
            sim.accuracy()
        );
        // time domain: a steady 125 Hz sine (where the old plan was worst) at every site
        let f = 125.0;
        let n = 20_000;
        let u: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 / fs).sin())
            .collect();
        let mut y = vec![0.0; sites.len() * n];
        sim.process(&u, &mut y);
        for (i, site) in sites.iter().enumerate() {
            let got = amplitude(&y[i * n..(i + 1) * n], fs, f, 8000);
            let want = m.transmissibility(*site, f).unwrap().norm();
            assert!(
                (got / want - 1.0).abs() < 0.005,
                "c = {c}, {site}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn regression_inaccurate_plan_is_a_number_not_an_error() {
    // a discretisation more than 5 % off the model's response is refused, naming the model
    // (the built-in gloves are ~45 % off at 2.5 kHz, where 1250 Hz is the Nyquist frequency)
    let m = glove(&[]).unwrap();
    let err = Simulator::new(&m, &m.sites(), 2_500.0, Integrator::Exact).unwrap_err();
    assert!(matches!(err, SimError::Inaccurate { .. }), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("test-glove") && msg.contains("5 %"), "{msg}");
    assert!(MultiSimulator::new(&[(&m, &m.sites())], 2_500.0).is_err());
    // just above the target a warning states the measured error
    let sim = Simulator::new(&m, &m.sites(), 8_000.0, Integrator::Exact).unwrap();
    assert!(sim.warnings()[0].contains('%'));
}

#[test]
fn regression_dopri5_panics_on_a_stiff_glove() {
    // c4 = c5 = 1e6 N·s/m panicked in kernels.rs ("Dopri5 failed…") and killed a batch (D6)
    let m = glove(&[("c4", "1e6"), ("c5", "1e6")]).unwrap();
    let err = bounded(20, move || plan_and_run(&m, 10_000.0, Integrator::Dopri5)).unwrap_err();
    assert!(matches!(err, SimError::TooStiffForDopri5 { .. }), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("test-glove") && msg.contains("exact"), "{msg}");
    // the exact step handles it
    let m = glove(&[("c4", "1e6"), ("c5", "1e6")]).unwrap();
    plan_and_run(&m, 10_000.0, Integrator::Exact).unwrap();
    // and Dopri5 still runs the built-in gloves
    plan_and_run(
        &Model::for_glove("gel-filled").unwrap(),
        10_000.0,
        Integrator::Dopri5,
    )
    .unwrap();
}

#[test]
fn regression_sample_rate_1e200_hangs_in_svd() {
    let m = Model::for_glove("bare").unwrap();
    for fs in [1e200, 1e9, 1.1e6] {
        let m = m.clone();
        let err = bounded(5, move || {
            Simulator::new(&m, &m.sites(), fs, Integrator::Exact)
        })
        .unwrap_err();
        assert_eq!(err, SimError::SampleRateTooHigh { sample_rate_hz: fs });
    }
    let m2 = m.clone();
    let err = bounded(5, move || MultiSimulator::new(&[(&m2, &m2.sites())], 1e200)).unwrap_err();
    assert!(err.to_string().contains("too high"), "{err}");
    // 1 MHz itself is planned
    let m2 = m.clone();
    bounded(30, move || {
        Simulator::new(&m2, &m2.sites(), 1e6, Integrator::Exact)
    })
    .unwrap();
    // the planner itself answers (an error) on absurd matrices instead of hanging
    let mut ss = m.state_space(&m.sites()).unwrap();
    ss.a[(8, 0)] = -1e300;
    let ss2 = ss.clone();
    assert!(
        bounded(5, move || plan::Plan::new(&ss2, 1e200, true, &|f| ss2
            .freqresp(f)))
        .is_err()
    );
    ss.a[(8, 0)] = f64::NAN;
    assert!(
        bounded(5, move || plan::Plan::new(&ss, 10_000.0, true, &|f| ss
            .freqresp(f)))
        .is_err()
    );
}

#[test]
fn regression_nan_result_with_success() {
    // k4 = 1e300 printed NaN as "-" with exit 0 (D12): the file refuses it now, and a state
    // space that still overflows is a planning error, not a NaN
    assert!(glove(&[("k4", "1e300")]).is_err());
    let m = Model::for_glove("air-bladder").unwrap();
    let mut ss = m.state_space(&m.sites()).unwrap();
    ss.b[8] = f64::INFINITY;
    let err = plan::Plan::new(&ss, 10_000.0, true, &|f| ss.freqresp(f)).unwrap_err();
    assert!(err.contains("not finite"), "{err}");
}

/// A parameter magnitude from the whole f64 range, with NaN, ±inf, 0 and negatives.
fn magnitude() -> impl Strategy<Value = String> {
    prop_oneof![
        (-300i32..=300, 1.0f64..10.0).prop_map(|(e, m)| format!("{m:.3}e{e}")),
        (-300i32..=300).prop_map(|e| format!("-1e{e}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        (0.001f64..1e6).prop_map(|v| format!("{v:e}")),
        // inside the accepted ranges, to their edges: these reach the planner
        (-6i32..=12).prop_map(|e| format!("1e{e}")),
        (-6i32..=12).prop_map(|e| format!("1e{e}")),
    ]
}

const GLOVE_PARAMS: [&str; 10] = ["m1", "m4", "m6", "c4", "c5", "c7", "k4", "k5", "k6", "k7"];
const BODY_PARAMS: [&str; 10] = [
    "m_f", "m_tf", "m_p", "J_ua", "l_us", "h", "k1", "k_w", "c1", "c_rb",
];

/// Whatever the magnitudes: an error, or a plan whose output is finite; each case bounded
/// (10 s: cases take milliseconds, but the test machines are shared).
fn check_case(model_text: Option<String>, glove_text: Option<String>, integrator: Integrator) {
    bounded(10, move || {
        let file = match &model_text {
            Some(t) => match ModelFile::parse(t, "m.toml") {
                Ok(f) => f,
                Err(_) => return,
            },
            None => ModelFile::builtin(),
        };
        let g = match &glove_text {
            Some(t) => match Glove::parse(t, "g.toml") {
                Ok(g) => Some(g),
                Err(_) => return,
            },
            None => None,
        };
        let Ok(m) = Model::build(&file, g.as_ref()) else {
            return;
        };
        let _ = m.transmissibility(Site::FINGERS, 100.0);
        let _ = m.modes();
        let _ = plan_and_run(&m, 10_000.0, integrator);
    });
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn glove_magnitudes_never_panic_hang_or_give_non_finite(
        picks in proptest::collection::vec((0usize..GLOVE_PARAMS.len(), magnitude()), 1..4),
        dopri in any::<bool>(),
    ) {
        let mut text = GEL.replace("name = \"gel-filled\"", "name = \"p\"");
        for (i, v) in &picks {
            text = with_value(&text, GLOVE_PARAMS[*i], v);
        }
        let integrator = if dopri { Integrator::Dopri5 } else { Integrator::Exact };
        check_case(None, Some(text), integrator);
    }

    #[test]
    fn model_magnitudes_never_panic_hang_or_give_non_finite(
        picks in proptest::collection::vec((0usize..BODY_PARAMS.len(), magnitude()), 1..4),
        gloved in any::<bool>(),
    ) {
        let mut text = BENT_ARM.to_string();
        for (i, v) in &picks {
            text = with_value(&text, BODY_PARAMS[*i], v);
        }
        let g = gloved.then(|| GEL.to_string());
        check_case(Some(text), g, Integrator::Exact);
    }

    #[test]
    fn sample_rates_never_panic_or_hang(e in -3.0f64..300.0, g in 0usize..3) {
        let fs = 10f64.powf(e);
        let m = Model::for_glove(["bare", "air-bladder", "gel-filled"][g]).unwrap();
        let r = bounded(10, move || Simulator::new(&m, &m.sites(), fs, Integrator::Exact).map(|_| ()));
        prop_assert!(r.is_ok() || !(5_000.0..=MAX_SAMPLE_RATE_HZ).contains(&fs), "{fs}: {r:?}");
    }
}
