//! The whole replay job on an in-memory signal: bare + two gloves, W_h at the handle and three
//! sites each. Baselines in the same run: the dense exact kernel, and one thread instead of the
//! two-stage pipeline; and the planning a replay pays once. `cargo bench -p havsim --bench replay`.

// criterion_group! defines an undocumented public function.
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use havsim::models::load_models;
use havsim::replay::{ReplayOptions, replay};
use havsim_signal::MemorySource;
use havsim_sim::Integrator;

const FS: f64 = 10_000.0;
const SECONDS: f64 = 60.0;

fn signal() -> Vec<f64> {
    let n = (FS * SECONDS) as usize;
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    (0..n)
        .map(|k| {
            // a grinder-like line plus cheap deterministic noise
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let noise = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            20.0 * (2.0 * std::f64::consts::PI * 150.0 * k as f64 / FS).sin() + 10.0 * noise
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let models = load_models(None, &[]).expect("built-in models");
    let x = signal();
    let mut g = c.benchmark_group("replay 60 s at 10 kHz, bare + 2 gloves");
    g.throughput(Throughput::Elements((x.len() * models.len()) as u64)); // glove-samples
    g.sample_size(10);
    let cases = [
        ("exact, two-stage pipeline", Integrator::Exact, true, false),
        ("exact, one thread", Integrator::Exact, false, false),
        ("exact, pipeline, with bands", Integrator::Exact, true, true),
        (
            "exact-dense (baseline), one thread",
            Integrator::ExactDense,
            false,
            false,
        ),
    ];
    for (name, integrator, parallel, bands) in cases {
        let opts = ReplayOptions {
            integrator,
            parallel,
            bands,
            ..ReplayOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut src =
                    MemorySource::mono("bench", FS, "z", x.clone()).expect("valid signal");
                replay(&mut src, &models, &opts).expect("replay runs")
            })
        });
    }
    g.finish();

    // Planning (matrix exponentials, modal form, band-correction fit) is paid once per replay.
    let mut g = c.benchmark_group("planning");
    g.sample_size(10);
    g.bench_function(
        "MultiSimulator::new, bare + 2 gloves, 3 sites, 10 kHz",
        |b| {
            let sites = [
                havsim_model::Site::FINGERS,
                havsim_model::Site::PALM,
                havsim_model::Site::FOREARM,
            ];
            let spec: Vec<(&havsim_model::Model, &[havsim_model::Site])> =
                models.iter().map(|m| (m, &sites[..])).collect();
            b.iter(|| havsim_sim::MultiSimulator::new(&spec, FS).expect("plans"))
        },
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
