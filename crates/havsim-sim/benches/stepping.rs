//! Stepping throughput: dense vs modal, bare vs gloved, multi-glove, block sizes.
//! `cargo bench -p havsim-sim --bench stepping`
//! Throughput is reported in model-samples ("glove-samples"): input samples × models.

// criterion_group! defines an undocumented public function.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use havsim_model::{Model, Site};
use havsim_sim::{Integrator, MultiSimulator, Simulator};
use std::hint::black_box;

const FS: f64 = 10_000.0;

fn signal(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let t = k as f64 / FS;
            (2.0 * std::f64::consts::PI * 125.0 * t).sin() + 0.3 * (7.0 * k as f64).sin()
        })
        .collect()
}

fn single(c: &mut Criterion) {
    let n = 8192;
    let u = signal(n);
    let mut g = c.benchmark_group("single");
    g.throughput(Throughput::Elements(n as u64));
    for glove in ["bare", "gel-filled"] {
        let m = Model::for_glove(glove).unwrap();
        let sites = m.sites();
        for integ in [Integrator::Exact, Integrator::ExactDense] {
            let mut sim = Simulator::new(&m, &sites, FS, integ).unwrap();
            let mut out = vec![0.0; sites.len() * n];
            g.bench_function(BenchmarkId::new(format!("{glove}/{integ}"), n), |b| {
                b.iter(|| sim.process(black_box(&u), black_box(&mut out)))
            });
        }
    }
    g.finish();
}

fn multi(c: &mut Criterion) {
    let models: Vec<Model> = ["bare", "air-bladder", "gel-filled"]
        .iter()
        .map(|g| Model::for_glove(g).unwrap())
        .collect();
    // Four sites per model, as the replay job weights them (bare: its three).
    let four = [Site::FINGERS, Site::PALM, Site::FOREARM, Site::GLOVE_PALM];
    let three = [Site::FINGERS, Site::PALM, Site::FOREARM];
    let spec: Vec<(&Model, &[Site])> = vec![
        (&models[0], &three[..]),
        (&models[1], &four[..]),
        (&models[2], &four[..]),
    ];
    let mut g = c.benchmark_group("multi3");
    for n in [64usize, 1024, 16384] {
        let u = signal(n);
        let mut sim = MultiSimulator::new(&spec, FS).unwrap();
        let mut out = vec![0.0; sim.outputs().len() * n];
        g.throughput(Throughput::Elements(3 * n as u64));
        g.bench_function(BenchmarkId::new("bare+2gloves/exact", n), |b| {
            b.iter(|| sim.process(black_box(&u), black_box(&mut out)))
        });
    }
    // The same three models as three separate modal Simulators (one pass each).
    let n = 16384;
    let u = signal(n);
    let mut sims: Vec<Simulator> = spec
        .iter()
        .map(|(m, s)| Simulator::new(m, s, FS, Integrator::Exact).unwrap())
        .collect();
    let mut outs: Vec<Vec<f64>> = spec.iter().map(|(_, s)| vec![0.0; s.len() * n]).collect();
    g.throughput(Throughput::Elements(3 * n as u64));
    g.bench_function(BenchmarkId::new("bare+2gloves/3-separate", n), |b| {
        b.iter(|| {
            for (s, o) in sims.iter_mut().zip(outs.iter_mut()) {
                s.process(black_box(&u), black_box(o));
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = single, multi
}
criterion_main!(benches);
