//! The spectral engine's glove evaluation after the one-off spectrum of 60 s of a grinder at
//! 20 kHz: a planned glove (modal form reused: the optimiser's inner loop once the glove is
//! planned), a glove planned afresh (poles, residues and their check), and the one-off
//! spectrum itself. `cargo bench -p havsim --bench spectral -- --warm-up-time 1
//! --measurement-time 3`.

// criterion_group! defines an undocumented public function.
#![allow(missing_docs)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use havsim::spectral::{ModalResponse, Quadrature, Welch};
use havsim_iso::weightings::W_H;
use havsim_model::Model;
use havsim_signal::SignalSource;
use havsim_synth::{Profile, ProfileParams, Synth};

const FS: f64 = 20_000.0;

fn grinder() -> Vec<f64> {
    let mut params = ProfileParams::new(Profile::Grinder);
    params.duration_s = 60.0;
    params.sample_rate_hz = FS;
    let mut src = Synth::new(Profile::Grinder, params).expect("profile");
    let mut x = Vec::new();
    let mut buf = vec![0.0; 8192];
    loop {
        let n = src.read_frames(&mut buf).expect("synth");
        if n == 0 {
            break;
        }
        x.extend_from_slice(&buf[..n]);
    }
    x
}

fn spectrum(x: &[f64]) -> Quadrature {
    let mut welch = Welch::new(FS, None);
    for block in x.chunks(8192) {
        welch.push(block);
    }
    Quadrature::new(&welch.finish(), &W_H)
}

fn bench(c: &mut Criterion) {
    let x = grinder();
    let quad = spectrum(&x);
    let glove = Model::for_glove("gel-filled").expect("built-in glove");
    let sites = glove.default_sites().to_vec();
    let planned = ModalResponse::new(&glove, &sites);
    assert!(planned.is_modal());
    let mut out = vec![[0.0; 2]; sites.len()];
    let mut g = c.benchmark_group("spectral glove evaluation (60 s at 20 kHz)");
    g.throughput(Throughput::Elements(1));
    g.bench_function("planned glove, 3 sites", |b| {
        b.iter(|| quad.site_mean_squares(&planned, &mut out))
    });
    g.bench_function("new glove (plan + evaluate), 3 sites", |b| {
        b.iter(|| {
            let r = ModalResponse::new(&glove, &sites);
            quad.site_mean_squares(&r, &mut out)
        })
    });
    g.finish();
    let mut g = c.benchmark_group("spectral one-off");
    g.sample_size(10);
    g.throughput(Throughput::Elements(x.len() as u64));
    g.bench_function("spectrum and quadrature of 60 s at 20 kHz", |b| {
        b.iter(|| spectrum(&x))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
