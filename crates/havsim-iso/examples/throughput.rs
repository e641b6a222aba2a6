//! Rough throughput of the weighting filter and the site meter:
//! `cargo run --release -p havsim-iso --example throughput`.

use havsim_iso::metrics::SiteMeter;
use havsim_iso::{Weighting, WeightingFilter};
use std::time::Instant;

fn main() {
    let fs = 20_000.0;
    let secs = 600.0;
    let block: Vec<f64> = (0..4096)
        .map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0)
        .collect();
    let blocks = (secs * fs / block.len() as f64) as usize;
    let n = (blocks * block.len()) as f64;

    let mut f = WeightingFilter::new(Weighting::Wh, fs).unwrap();
    let mut buf = block.clone();
    let t = Instant::now();
    for _ in 0..blocks {
        buf.copy_from_slice(&block);
        f.process(&mut buf);
    }
    report("WeightingFilter(Wh)", t.elapsed().as_secs_f64(), n, fs);

    for (name, mut m) in [
        (
            "SiteMeter::without_bands",
            SiteMeter::without_bands(fs, 1.0).unwrap(),
        ),
        ("SiteMeter::new (bands)", SiteMeter::new(fs, 1.0).unwrap()),
    ] {
        let t = Instant::now();
        for _ in 0..blocks {
            m.process(&block);
        }
        let r = m.finish();
        report(name, t.elapsed().as_secs_f64(), n, fs);
        std::hint::black_box(r);
    }
}

fn report(name: &str, secs: f64, n: f64, fs: f64) {
    println!(
        "{name:28} {:6.2} ns/sample, {:8.0}x real time at {fs} Hz",
        secs / n * 1e9,
        n / fs / secs
    );
}
