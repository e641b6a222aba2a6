//! Tests of plans apart from state (instruction sets, the planner's cache) and of models with
//! several handle inputs.

use super::*;
use crate::tests::noise;
use havsim_model::ModelFile;

fn model(g: &str) -> Model {
    Model::for_glove(g).unwrap()
}

fn multi_out(sim: &mut MultiSimulator, u: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; sim.outputs().len() * u.len()];
    sim.process(u, &mut out);
    out
}

/// Every model with all its sites.
fn spec_of<'a>(models: &'a [Model], sites: &'a [Vec<Site>]) -> Vec<(&'a Model, &'a [Site])> {
    models.iter().zip(sites).map(|(m, s)| (m, &s[..])).collect()
}

#[test]
fn every_isa_gives_the_same_bits() {
    // The kernels are the same fused multiply-adds in every build (f64::mul_add is exactly
    // rounded in software too), so scalar, AVX2 and AVX-512 agree bit for bit.
    let models: Vec<Model> = ["bare", "air-bladder", "gel-filled"].map(model).into();
    let sites: Vec<Vec<Site>> = models.iter().map(|m| m.sites()).collect();
    let spec = spec_of(&models, &sites);
    let u = noise(3000, 7);
    let isas = Isa::available();
    assert!(isas.contains(&Isa::scalar()));
    let mut reference: Option<(Vec<f64>, Vec<Vec<f64>>)> = None;
    for isa in isas {
        let planner = Planner::with_isa(isa);
        let mut multi = planner.multi_simulator(&spec, 10_000.0).unwrap();
        assert_eq!(multi.plan().isa(), isa);
        let fused = multi_out(&mut multi, &u);
        let single: Vec<Vec<f64>> = spec
            .iter()
            .map(|(m, s)| {
                let mut sim = planner
                    .simulator(m, s, 10_000.0, Integrator::Exact)
                    .unwrap();
                assert_eq!(sim.plan().isa(), Some(isa));
                let mut out = vec![0.0; s.len() * u.len()];
                sim.process(&u, &mut out);
                out
            })
            .collect();
        match &reference {
            None => reference = Some((fused, single)),
            Some((f, s)) => {
                assert!(
                    f.iter()
                        .zip(&fused)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{isa}"
                );
                assert_eq!(s.len(), single.len());
                for (a, b) in s.iter().zip(&single) {
                    assert!(
                        a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
                        "{isa}"
                    );
                }
            }
        }
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma")
    {
        assert_eq!(Isa::detect().as_str(), "avx512");
        assert!(Isa::avx2().is_some());
    }
}

#[test]
fn streams_share_a_plan_and_not_their_state() {
    let m = model("gel-filled");
    let sites = m.sites();
    let mut a = Simulator::new(&m, &sites, 10_000.0, Integrator::Exact).unwrap();
    let u = noise(500, 3);
    let mut first = vec![0.0; sites.len() * u.len()];
    a.process(&u, &mut first);
    // a clone carries a's state; a new stream of the same plan starts at rest
    let mut b = a.clone();
    let mut c = Simulator::from_plan(a.plan().clone());
    assert!(Arc::ptr_eq(a.plan(), b.plan()) && Arc::ptr_eq(a.plan(), c.plan()));
    let (mut ya, mut yb, mut yc) = (first.clone(), first.clone(), first.clone());
    a.process(&u, &mut ya);
    b.process(&u, &mut yb);
    c.process(&u, &mut yc);
    assert_eq!(ya, yb);
    assert_eq!(yc, first);
    assert_ne!(ya, first);
}

#[test]
fn planner_keys_by_content_not_name() {
    let planner = Planner::new();
    let bare = model("bare");
    let mut stiffer = model("bare");
    stiffer.matrices.k[(0, 0)] *= 1.5; // same name, other matrices
    let sites = bare.default_sites().to_vec();
    let p1 = planner
        .plan_multi(&[(&bare, &sites)], 10_000.0, Options::default())
        .unwrap();
    let p2 = planner
        .plan_multi(&[(&bare, &sites)], 10_000.0, Options::default())
        .unwrap();
    let p3 = planner
        .plan_multi(&[(&stiffer, &sites)], 10_000.0, Options::default())
        .unwrap();
    let p4 = planner
        .plan_multi(&[(&bare, &sites)], 12_800.0, Options::default())
        .unwrap();
    let p5 = planner
        .plan_multi(&[(&bare, &sites[..1])], 10_000.0, Options::default())
        .unwrap();
    assert!(Arc::ptr_eq(&p1, &p2));
    for other in [&p3, &p4, &p5] {
        assert!(!Arc::ptr_eq(&p1, other));
    }
    assert_eq!(planner.len(), 4);
    // what the planner gives is what planning directly gives
    let u = noise(400, 1);
    let mut direct = MultiSimulator::new(&[(&stiffer, &sites)], 10_000.0).unwrap();
    let mut cached = MultiSimulator::from_plan(p3);
    assert_eq!(multi_out(&mut direct, &u), multi_out(&mut cached, &u));
    // errors are answered (and cached) too
    assert!(
        planner
            .plan_multi(&[(&bare, &sites)], 100.0, Options::default())
            .is_err()
    );
    assert_eq!(planner.len(), 5);
}

#[test]
fn a_plan_asked_for_at_once_is_planned_once() {
    let planner = Arc::new(Planner::new());
    let m = Arc::new(model("air-bladder"));
    let handles: Vec<_> = (0..4)
        .map(|_| {
            let (planner, m) = (planner.clone(), m.clone());
            std::thread::spawn(move || {
                let sites = m.sites();
                planner
                    .plan_multi(&[(&m, &sites)], 10_000.0, Options::default())
                    .unwrap()
            })
        })
        .collect();
    let plans: Vec<Arc<MultiPlan>> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert!(plans.iter().all(|p| Arc::ptr_eq(p, &plans[0])));
    assert_eq!(planner.len(), 1);
}

/// The bare bent-arm model with the palm driven by a second handle input `z_h2`: driving both
/// inputs with one signal is the built-in model.
fn two_inputs() -> Model {
    let text = include_str!("../../havsim-model/data/bent-arm.toml")
        .replace("inputs = [\"z_hh\"]", "inputs = [\"z_hh\", \"z_h2\"]")
        .replace(
            "deflection = { z_p = 1, z_hh = -1 }",
            "deflection = { z_p = 1, z_h2 = -1 }",
        );
    let file = ModelFile::parse(&text, "two-inputs.toml").unwrap();
    assert_eq!(file.inputs, ["z_hh", "z_h2"]);
    Model::build(&file, None).unwrap()
}

#[test]
fn two_inputs_superpose_in_frequency() {
    let two = two_inputs();
    let one = model("bare");
    let sites = one.sites();
    let ss2 = two.state_space(&sites).unwrap();
    let ss1 = one.state_space(&sites).unwrap();
    assert_eq!((ss2.n_inputs(), ss1.n_inputs()), (2, 1));
    for f in [6.3, 12.0, 100.0, 500.0, 1250.0] {
        let h2 = ss2.freqresp(f).unwrap();
        let h1 = ss1.freqresp(f).unwrap();
        let q2 = two.input_responses(f).unwrap();
        for (r, s) in sites.iter().enumerate() {
            let i = two.coordinate_of(*s).unwrap();
            // each column of the state space is the second-order solve of that input
            for j in 0..2 {
                assert!((h2[(r, j)] - q2[(i, j)]).norm() < 1e-9 * q2[(i, j)].norm().max(1e-6));
            }
            // and the two inputs together are the single-input model
            let sum = h2[(r, 0)] + h2[(r, 1)];
            assert!(
                (sum - h1[(r, 0)]).norm() < 1e-9 * h1[(r, 0)].norm(),
                "{s} {f} Hz"
            );
        }
    }
}

#[test]
fn two_inputs_superpose_in_time() {
    let two = two_inputs();
    let sites = two.sites();
    let (n, fs) = (4000, 10_000.0);
    let (u, v) = (noise(n, 11), noise(n, 12));
    let zero = vec![0.0; n];
    for integrator in [Integrator::Exact, Integrator::ExactDense] {
        let run = |a: &[f64], b: &[f64]| {
            let mut sim = Simulator::new(&two, &sites, fs, integrator).unwrap();
            let mut out = vec![0.0; sites.len() * n];
            sim.process_inputs(&[a, b], &mut out);
            out
        };
        let both = run(&u, &v);
        let (only_u, only_v) = (run(&u, &zero), run(&zero, &v));
        let peak = both.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        for k in 0..both.len() {
            // linear in the inputs: equal up to rounding
            assert!(
                (both[k] - only_u[k] - only_v[k]).abs() < 1e-12 * peak,
                "{integrator}"
            );
        }
    }
    // the fused kernel runs several inputs too, bit for bit as the single model's
    let mut multi = MultiSimulator::new(&[(&two, &sites)], fs).unwrap();
    let mut fused = vec![0.0; sites.len() * n];
    multi.process_inputs(&[&u, &v], &mut fused);
    let mut sim = Simulator::new(&two, &sites, fs, Integrator::Exact).unwrap();
    let mut single = vec![0.0; sites.len() * n];
    sim.process_inputs(&[&u, &v], &mut single);
    assert_eq!(fused, single);
    // and the same signal on both inputs is the built-in single-input model, to the accuracy
    // of the two discretisations (each within 0.5 % of the model over the band)
    let one = model("bare");
    let mut sim1 = Simulator::new(&one, &sites, fs, Integrator::Exact).unwrap();
    let mut y1 = vec![0.0; sites.len() * n];
    sim1.process(&u, &mut y1);
    let mut y2 = vec![0.0; sites.len() * n];
    Simulator::new(&two, &sites, fs, Integrator::Exact)
        .unwrap()
        .process_inputs(&[&u, &u], &mut y2);
    let peak = y1.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    let worst = y1
        .iter()
        .zip(&y2)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(worst < 0.02 * peak, "{worst} of {peak}");
}

#[test]
fn models_with_other_inputs_are_not_fused_together() {
    let (two, one) = (two_inputs(), model("bare"));
    let sites = one.sites();
    let err = MultiSimulator::new(&[(&one, &sites), (&two, &sites)], 10_000.0).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::InputsDiffer {
                inputs: 2,
                first: 1,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn halves_give_the_rows_of_the_whole_plan_bit_for_bit() {
    let models: Vec<Model> = ["bare", "air-bladder", "gel-filled"].map(model).into();
    let sites: Vec<Vec<Site>> = models.iter().map(|m| m.sites()).collect();
    let spec = spec_of(&models, &sites);
    let u = noise(2000, 13);
    for isa in Isa::available() {
        let mut whole = Planner::with_isa(isa)
            .multi_simulator(&spec, 10_000.0)
            .unwrap();
        let all = multi_out(&mut whole, &u);
        let Some([a, b]) = whole.plan().halves() else {
            panic!("three models have halves")
        };
        assert!(a.halves().is_none() && b.halves().is_none());
        let (mut a, mut b) = (
            MultiSimulator::from_plan(a.clone()),
            MultiSimulator::from_plan(b.clone()),
        );
        // The first ⌈3/2⌉ = 2 models, then the third, with the whole plan's model indices.
        assert_eq!(
            a.outputs(),
            &whole.outputs()[..sites[0].len() + sites[1].len()]
        );
        assert_eq!(b.outputs(), &whole.outputs()[a.outputs().len()..]);
        let halves = [multi_out(&mut a, &u), multi_out(&mut b, &u)].concat();
        assert_eq!(halves.len(), all.len());
        assert!(
            all.iter()
                .zip(&halves)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{isa}"
        );
    }
    let one = [(&models[0], &sites[0][..])];
    assert!(
        MultiSimulator::new(&one, 10_000.0)
            .unwrap()
            .plan()
            .halves()
            .is_none()
    );
}
