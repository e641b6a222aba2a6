//! Throughput and memory of the weighting filter, the site meter and the meter bank, against
//! the pre-bank `SiteMeter` (kept in `legacy.rs`) measured in the same run:
//!
//! ```text
//! cargo run --release -p havsim-iso --example throughput [secs]
//! ```
//!
//! `secs` (default 300) is the signal length per measurement, fed in 5 rounds that visit every
//! case in turn (so a burst of load on a shared machine hits all cases alike); the best round
//! counts. Figures: ns per channel-sample (one sample of one site) and the speed-up over the
//! legacy meter with the same band setting (for the WeightingFilter: over the legacy meter
//! without bands). An optional second argument keeps only the cases whose name contains it.

mod legacy;

use havsim_iso::WeightingFilter;
use havsim_iso::metrics::{MeterBank, SiteMeter};
use havsim_iso::weightings::W_H;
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

/// One measured configuration: `run(blocks)` feeds that many blocks (per channel).
struct Case<'a> {
    name: String,
    channels: usize,
    /// Index of the legacy case this one is compared with.
    base: Option<usize>,
    mem: String,
    run: Box<dyn FnMut(usize) + 'a>,
    best: f64,
}

fn main() {
    let mut args = std::env::args().skip(1);
    let secs: f64 = args
        .next()
        .map_or(300.0, |a| a.parse().expect("secs: a number"));
    let only = args.next();
    let reps = 5;
    let sigs: Vec<Vec<f64>> = (0..12).map(signal).collect();
    let planar: Vec<&[f64]> = sigs.iter().map(|s| s.as_slice()).collect();
    let probe = MeterBank::new(&W_H, 4, 20_000.0, 1.0, false).unwrap();
    println!(
        "signal {secs} s per measurement in {reps} interleaved rounds (best kept), bank SIMD: {}\n",
        probe.simd()
    );
    for fs in [10_000.0, 20_000.0] {
        let blocks = ((secs * fs) / BLOCK as f64 / reps as f64).ceil() as usize;
        let n = (blocks * BLOCK) as f64;
        let mut cases: Vec<Case> = Vec::new();

        let mut f = WeightingFilter::new(&W_H, fs).unwrap();
        let mut buf = sigs[0].clone();
        let s0 = &sigs[0];
        cases.push(Case {
            name: "WeightingFilter (W_h)".into(),
            channels: 1,
            base: Some(1),
            mem: "72 B".into(),
            run: Box::new(move |b| {
                for _ in 0..b {
                    buf.copy_from_slice(s0);
                    f.process(&mut buf);
                }
                black_box(&buf);
            }),
            best: f64::INFINITY,
        });
        for bands in [false, true] {
            let mut m = if bands {
                LegacySiteMeter::new(fs, 1.0)
            } else {
                LegacySiteMeter::without_bands(fs, 1.0)
            };
            cases.push(Case {
                name: format!("legacy SiteMeter, {}", label(bands)),
                channels: 1,
                base: None,
                mem: kb(m.heap_bytes()),
                run: Box::new(move |b| {
                    for _ in 0..b {
                        m.process(s0);
                    }
                    black_box(&m);
                }),
                best: f64::INFINITY,
            });
        }
        for bands in [false, true] {
            let mut m = if bands {
                SiteMeter::new(&W_H, fs, 1.0).unwrap()
            } else {
                SiteMeter::without_bands(&W_H, fs, 1.0).unwrap()
            };
            cases.push(Case {
                name: format!("SiteMeter, {}", label(bands)),
                channels: 1,
                base: Some(1 + bands as usize),
                mem: kb(m.heap_bytes()),
                run: Box::new(move |b| {
                    for _ in 0..b {
                        m.process(s0);
                    }
                    black_box(&m);
                }),
                best: f64::INFINITY,
            });
        }
        for k in [4usize, 12] {
            for bands in [false, true] {
                let mut bank = MeterBank::new(&W_H, k, fs, 1.0, bands).unwrap();
                let input = &planar[..k];
                cases.push(Case {
                    name: format!("MeterBank K = {k}, {}", label(bands)),
                    channels: k,
                    base: Some(1 + bands as usize),
                    mem: format!("{} per channel", kb(bank.heap_bytes() / k)),
                    run: Box::new(move |b| {
                        for _ in 0..b {
                            bank.process(input);
                        }
                        black_box(&bank);
                    }),
                    best: f64::INFINITY,
                });
            }
        }
        if let Some(o) = &only {
            cases.retain(|c| c.name.contains(o.as_str()));
        }
        for _ in 0..reps {
            for c in &mut cases {
                let t = Instant::now();
                (c.run)(blocks);
                c.best = c.best.min(t.elapsed().as_secs_f64());
            }
        }
        let ns: Vec<f64> = cases
            .iter()
            .map(|c| c.best / (n * c.channels as f64) * 1e9)
            .collect();
        println!("fs = {fs} Hz");
        println!(
            "| {:34} | {:>10} | {:>10} | {:>10} | {:>20} |",
            "stage", "ns/ch-smp", "M ch-smp/s", "× legacy", "memory"
        );
        for (c, &t) in cases.iter().zip(&ns) {
            let ratio = match c.base {
                Some(b) if only.is_none() => format!("{:.2}", ns[b] / t),
                _ => "1".into(),
            };
            println!(
                "| {:34} | {:10.2} | {:10.1} | {:>10} | {:>20} |",
                c.name,
                t,
                1e3 / t,
                ratio,
                c.mem
            );
        }
        println!();
    }
}

fn label(bands: bool) -> &'static str {
    if bands { "bands" } else { "no bands" }
}

fn kb(bytes: usize) -> String {
    if bytes == 0 {
        "< 1 kB".into()
    } else {
        format!("{:.0} kB", bytes as f64 / 1000.0)
    }
}
