//! Throughput and memory of the weighting filter, the site meter and the meter bank, against
//! the pre-bank `SiteMeter` (kept in `legacy.rs`) measured in the same run:
//!
//! ```text
//! CARGO_TARGET_DIR=/work/target-iso cargo run --release -p havsim-iso --example throughput [secs]
//! ```
//!
//! `secs` (default 300) is the simulated signal length per measurement. Each figure is the
//! best of three runs, in ns per channel-sample (one sample of one site), and the ratio to the
//! legacy meter with the same band setting.

mod legacy;

use havsim_iso::metrics::{MeterBank, SiteMeter};
use havsim_iso::{Weighting, WeightingFilter};
use legacy::LegacySiteMeter;
use std::hint::black_box;
use std::time::Instant;

const BLOCK: usize = 4096;

/// Deterministic broadband test signal, different per channel.
fn signal(channel: usize) -> Vec<f64> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64 ^ (channel as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03);
    (0..BLOCK)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0
        })
        .collect()
}

/// Best of three: seconds for `blocks` calls of `f`.
fn best(blocks: usize, mut f: impl FnMut()) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..blocks {
                f();
            }
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

struct Row {
    name: String,
    ns: f64,
    base: Option<f64>,
    mem: String,
}

fn main() {
    let secs: f64 = std::env::args()
        .nth(1)
        .map_or(300.0, |a| a.parse().expect("secs: a number"));
    let sigs: Vec<Vec<f64>> = (0..12).map(signal).collect();
    let probe = MeterBank::new(4, 20_000.0, 1.0, false).unwrap();
    println!(
        "signal {secs} s per measurement, best of 3, bank SIMD: {}\n",
        probe.simd()
    );
    for fs in [10_000.0, 20_000.0] {
        let blocks = ((secs * fs) / BLOCK as f64).ceil() as usize;
        let n = (blocks * BLOCK) as f64;
        let mut rows = Vec::new();

        let mut f = WeightingFilter::new(Weighting::Wh, fs).unwrap();
        let mut buf = sigs[0].clone();
        let t = best(blocks, || {
            buf.copy_from_slice(&sigs[0]);
            f.process(&mut buf);
        });
        black_box(&buf);
        let filter_ns = t / n * 1e9;

        let mut legacy_ns = [0.0; 2];
        for (i, bands) in [false, true].into_iter().enumerate() {
            let mut m = if bands {
                LegacySiteMeter::new(fs, 1.0)
            } else {
                LegacySiteMeter::without_bands(fs, 1.0)
            };
            let t = best(blocks, || m.process(&sigs[0]));
            black_box(m.finish());
            legacy_ns[i] = t / n * 1e9;
            rows.push(Row {
                name: format!(
                    "legacy SiteMeter, {}",
                    if bands { "bands" } else { "no bands" }
                ),
                ns: legacy_ns[i],
                base: Some(legacy_ns[i]),
                mem: kb(m.heap_bytes()),
            });
        }
        rows.insert(
            0,
            Row {
                name: "WeightingFilter (W_h)".into(),
                ns: filter_ns,
                base: Some(legacy_ns[0]),
                mem: "72 B".into(),
            },
        );
        for (i, bands) in [false, true].into_iter().enumerate() {
            let mut m = if bands {
                SiteMeter::new(fs, 1.0).unwrap()
            } else {
                SiteMeter::without_bands(fs, 1.0).unwrap()
            };
            let t = best(blocks, || m.process(&sigs[0]));
            black_box(m.finish());
            rows.push(Row {
                name: format!("SiteMeter, {}", if bands { "bands" } else { "no bands" }),
                ns: t / n * 1e9,
                base: Some(legacy_ns[i]),
                mem: kb(m.heap_bytes()),
            });
        }
        for k in [4usize, 12] {
            for (i, bands) in [false, true].into_iter().enumerate() {
                let mut bank = MeterBank::new(k, fs, 1.0, bands).unwrap();
                let planar: Vec<&[f64]> = sigs[..k].iter().map(|s| s.as_slice()).collect();
                let t = best(blocks, || bank.process(&planar));
                black_box(bank.finish());
                rows.push(Row {
                    name: format!(
                        "MeterBank K = {k}, {}",
                        if bands { "bands" } else { "no bands" }
                    ),
                    ns: t / (n * k as f64) * 1e9,
                    base: Some(legacy_ns[i]),
                    mem: format!("{} per channel", kb(bank.heap_bytes() / k)),
                });
            }
        }
        println!("fs = {fs} Hz");
        println!(
            "| {:34} | {:>10} | {:>10} | {:>12} | {:>20} |",
            "stage", "ns/ch-smp", "M ch-smp/s", "× legacy", "memory"
        );
        for r in &rows {
            let ratio = r
                .base
                .map_or(String::from("-"), |b| format!("{:.2}", b / r.ns));
            println!(
                "| {:34} | {:10.2} | {:10.1} | {:>12} | {:>20} |",
                r.name,
                r.ns,
                1e3 / r.ns,
                ratio,
                r.mem
            );
        }
        println!();
    }
}

fn kb(bytes: usize) -> String {
    if bytes == 0 {
        "< 1 kB".into()
    } else {
        format!("{:.0} kB", bytes as f64 / 1000.0)
    }
}
