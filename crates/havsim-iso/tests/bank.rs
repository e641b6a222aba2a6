//! MeterBank: identical to independent SiteMeters, block-size independent, planar = interleaved.

use havsim_iso::IsoError;
use havsim_iso::metrics::{MeterBank, SiteMeter, SiteMetrics};
use havsim_iso::weightings::W_H;
use std::f64::consts::PI;

/// Channel c: deterministic noise plus a tone, different per channel.
fn signal(c: usize, n: usize, fs: f64) -> Vec<f64> {
    let mut s = 0x2545_F491_4F6C_DD1Du64.wrapping_mul(c as u64 + 1) | 1;
    let f = 20.0 * (c as f64 + 1.0);
    (0..n)
        .map(|i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            3.0 * u + (c as f64 + 1.0) * (2.0 * PI * f * i as f64 / fs).sin()
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

fn assert_same(a: &SiteMetrics, b: &SiteMetrics, what: &str) {
    for (x, y, name) in [
        (a.a_w_rms, b.a_w_rms, "a_w"),
        (a.a_bl_rms, b.a_bl_rms, "a_bl"),
        (a.mtvv, b.mtvv, "mtvv"),
        (a.peak_w, b.peak_w, "peak"),
        (a.crest_factor, b.crest_factor, "crest"),
        (a.duration_s, b.duration_s, "duration"),
    ] {
        assert!(close(x, y), "{what} {name}: {x} vs {y}");
    }
    assert_eq!(a.samples, b.samples, "{what}");
    assert_eq!(a.bands.len(), b.bands.len(), "{what}");
    for (p, q) in a.bands.iter().zip(&b.bands) {
        assert!(
            close(p.rms, q.rms),
            "{what} band {}: {} vs {}",
            p.nominal_hz,
            p.rms,
            q.rms
        );
        assert!(
            close(p.weighted_rms, q.weighted_rms),
            "{what} band {}",
            p.nominal_hz
        );
    }
}

fn feed_bank(bank: &mut MeterBank, sig: &[Vec<f64>], block: usize) {
    let n = sig[0].len();
    let mut pos = 0;
    while pos < n {
        let end = (pos + block).min(n);
        let planar: Vec<&[f64]> = sig.iter().map(|s| &s[pos..end]).collect();
        bank.process(&planar);
        pos = end;
    }
}

#[test]
fn bank_equals_independent_site_meters() {
    for (fs, bands, ks) in [
        (10_000.0, false, &[1usize, 3, 4, 5, 8, 12, 13][..]),
        (10_000.0, true, &[4, 5][..]),
        (20_000.0, true, &[12][..]),
        (48_000.0, true, &[1][..]),
    ] {
        let secs = if bands { 9.0 } else { 3.0 };
        let n = (secs * fs) as usize;
        for &k in ks {
            let sig: Vec<Vec<f64>> = (0..k).map(|c| signal(c, n, fs)).collect();
            let mut bank = MeterBank::new(&W_H, k, fs, 0.5, bands).unwrap();
            assert_eq!(bank.channels(), k);
            feed_bank(&mut bank, &sig, 1000);
            let got = bank.finish();
            assert_eq!(got.len(), k);
            for (c, s) in sig.iter().enumerate() {
                let mut m = if bands {
                    SiteMeter::new(&W_H, fs, 0.5).unwrap()
                } else {
                    SiteMeter::without_bands(&W_H, fs, 0.5).unwrap()
                };
                for b in s.chunks(777) {
                    m.process(b);
                }
                assert_same(&got[c], &m.finish(), &format!("fs {fs} K {k} channel {c}"));
                assert_eq!(got[c].bands.is_empty(), !bands);
            }
        }
    }
}

#[test]
fn bank_is_block_size_independent_and_planar_equals_interleaved() {
    let (fs, k) = (10_000.0, 6);
    let n = 90_000;
    let sig: Vec<Vec<f64>> = (0..k).map(|c| signal(c, n, fs)).collect();
    let mut whole = MeterBank::new(&W_H, k, fs, 0.3, true).unwrap();
    feed_bank(&mut whole, &sig, n);
    let want = whole.finish();
    for block in [1usize, 7, 256, 1023, 4097] {
        let mut b = MeterBank::new(&W_H, k, fs, 0.3, true).unwrap();
        feed_bank(&mut b, &sig, block);
        assert_eq!(b.finish(), want, "block {block}");
    }
    let frames: Vec<f64> = (0..n).flat_map(|i| sig.iter().map(move |s| s[i])).collect();
    let mut inter = MeterBank::new(&W_H, k, fs, 0.3, true).unwrap();
    for f in frames.chunks(k * 333) {
        inter.process_interleaved(f);
    }
    assert_eq!(inter.finish(), want);
}

#[test]
fn bank_rejects_bad_arguments() {
    assert!(matches!(
        MeterBank::new(&W_H, 4, 1000.0, 1.0, true).unwrap_err(),
        IsoError::SampleRate { .. }
    ));
    assert!(matches!(
        MeterBank::new(&W_H, 4, 10_000.0, -1.0, true).unwrap_err(),
        IsoError::SettleTime { .. }
    ));
    let e = MeterBank::new(&W_H, 0, 10_000.0, 1.0, false).unwrap_err();
    assert!(e.to_string().contains("at least one channel"), "{e}");
}

#[test]
#[should_panic(expected = "one input slice per channel")]
fn bank_panics_on_wrong_channel_count() {
    let mut b = MeterBank::new(&W_H, 3, 10_000.0, 0.0, false).unwrap();
    b.process(&[&[0.0; 10], &[0.0; 10]]);
}

#[test]
#[should_panic(expected = "same length")]
fn bank_panics_on_ragged_blocks() {
    let mut b = MeterBank::new(&W_H, 2, 10_000.0, 0.0, false).unwrap();
    b.process(&[&[0.0; 10], &[0.0; 9]]);
}

#[test]
fn bank_memory_and_traits() {
    fn send_sync<T: Send + Sync + Clone + std::fmt::Debug>() {}
    send_sync::<MeterBank>();
    for fs in [10_000.0, 20_000.0, 51_200.0] {
        let k = 12;
        let b = MeterBank::new(&W_H, k, fs, 1.0, true).unwrap();
        let per = b.heap_bytes() / k;
        assert!(per < 400_000, "fs {fs}: {per} bytes per channel");
        let plain = MeterBank::new(&W_H, k, fs, 1.0, false).unwrap();
        assert!(plain.heap_bytes() / k < 4_000);
        assert!(b.bin_width_hz().unwrap() <= 0.25);
        assert!(plain.bin_width_hz().is_none());
    }
}
