//! Throughput and memory facts (ignored by default: `cargo test -p havsim-synth --release
//! --test throughput -- --ignored --nocapture`).

use std::time::Instant;

use havsim_signal::write::{Format, write_source};
use havsim_signal::{ReadOptions, SignalSource, open};
use havsim_synth::{Profile, ProfileParams, Synth};

fn drain(s: &mut dyn SignalSource) -> u64 {
    let c = s.info().channels();
    let mut buf = vec![0.0; 4096 * c];
    let mut n = 0u64;
    loop {
        let k = s.read_frames(&mut buf).unwrap();
        if k == 0 {
            break;
        }
        n += k as u64;
    }
    n
}

#[test]
#[ignore]
fn throughput() {
    let secs = 120.0;
    for p in Profile::ALL {
        let t = Instant::now();
        let mut s = Synth::new(
            p,
            ProfileParams {
                duration_s: secs,
                ..ProfileParams::new(p)
            },
        )
        .unwrap();
        let build = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let n = drain(&mut s);
        let run = t.elapsed().as_secs_f64();
        let rep = s.finish();
        println!(
            "synth {p:13}: {n} samples; measuring pass {build:.2} s, real pass {run:.2} s ({:.1} Msample/s); rms {:.2} m/s2, crest {:.2}",
            n as f64 / run / 1e6,
            rep.channels[0].rms,
            rep.channels[0].crest_factor()
        );
    }
    let d = tempfile::tempdir().unwrap();
    for fmt in [Format::Wav, Format::Csv] {
        let p = d
            .path()
            .join(if fmt == Format::Wav { "g.wav" } else { "g.csv" });
        let mut s = Synth::new(
            Profile::Grinder,
            ProfileParams {
                duration_s: secs,
                ..ProfileParams::new(Profile::Grinder)
            },
        )
        .unwrap();
        let t = Instant::now();
        write_source(&mut s, &p, fmt).unwrap();
        let w = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut r = open(&p, &ReadOptions::default()).unwrap();
        let n = drain(&mut r);
        let rd = t.elapsed().as_secs_f64();
        println!(
            "{fmt:?}: {} MB, write {w:.2} s, read {n} frames in {rd:.2} s ({:.1} Mframe/s)",
            std::fs::metadata(&p).unwrap().len() / 1_000_000,
            n as f64 / rd / 1e6
        );
    }
}
