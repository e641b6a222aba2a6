//! SiteMeter: r.m.s., settle, block independence, MTVV, bands.

use havsim_iso::metrics::{N_BANDS, SiteMeter, SiteMetrics, third_octave_bands};
use havsim_iso::weightings::{W_H, W_H_BAND_LIMITED};
use havsim_iso::{IsoError, analog_magnitude};
use std::f64::consts::PI;

fn sine(fs: f64, f: f64, amp: f64, secs: f64) -> Vec<f64> {
    let n = (secs * fs).round() as usize;
    (0..n)
        .map(|i| amp * (2.0 * PI * f * i as f64 / fs).sin())
        .collect()
}

fn run(m: &mut SiteMeter, x: &[f64], block: usize) -> SiteMetrics {
    for c in x.chunks(block) {
        m.process(c);
    }
    m.finish()
}

/// Tiny deterministic Gaussian noise (xorshift64* + Box–Muller).
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.max(1);
    let mut u = move || {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        ((s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| (-2.0 * u().ln()).sqrt() * (2.0 * PI * u()).cos())
        .collect()
}

#[test]
fn sine_rms_is_a_over_root2_times_weighting() {
    let fs = 20_000.0;
    for (f, amp) in [
        (8.0, 3.0),
        (31.5, 10.0),
        (80.0, 1.0),
        (500.0, 50.0),
        (1250.0, 20.0),
    ] {
        let mut m = SiteMeter::without_bands(&W_H, fs, 1.0).unwrap();
        let r = run(&mut m, &sine(fs, f, amp, 11.0), 4096);
        let aw = amp / 2f64.sqrt() * analog_magnitude(&W_H, f);
        let abl = amp / 2f64.sqrt() * analog_magnitude(&W_H_BAND_LIMITED, f);
        assert!(
            (r.a_w_rms / aw - 1.0).abs() < 1e-3,
            "{f}: {} vs {aw}",
            r.a_w_rms
        );
        assert!(
            (r.a_bl_rms / abl - 1.0).abs() < 1e-3,
            "{f}: {} vs {abl}",
            r.a_bl_rms
        );
        // Peak of a sine is √2·rms, and so is the crest factor; the sampled peak can miss the
        // true one by up to half a sample: a factor cos(πf/fs).
        let low = (PI * f / fs).cos() * 0.999;
        let cf = r.crest_factor / 2f64.sqrt();
        assert!(cf > low && cf < 1.001, "{f}: crest {}", r.crest_factor);
        let pk = r.peak_w / (aw * 2f64.sqrt());
        assert!(pk > low && pk < 1.001, "{f}: peak {}", r.peak_w);
        // Steady signal: MTVV ≈ a_w (ripple of the τ = 1 s average is < 1 %).
        assert!(
            r.mtvv >= r.a_w_rms * 0.99 && r.mtvv < r.a_w_rms * 1.01,
            "{f}: {}",
            r.mtvv
        );
        assert!((r.duration_s - 10.0).abs() < 1e-9);
        assert_eq!(r.samples, 200_000);
    }
}

#[test]
fn settle_drops_the_first_samples() {
    let fs = 10_000.0;
    let mut x = sine(fs, 80.0, 2.0, 12.0);
    // A huge shock in the first 0.5 s, inside the settling time.
    for v in &mut x[1000..1100] {
        *v += 1.0e4;
    }
    let mut with = SiteMeter::without_bands(&W_H, fs, 2.0).unwrap();
    let r = run(&mut with, &x, 1000);
    let clean = 2.0 / 2f64.sqrt() * analog_magnitude(&W_H, 80.0);
    assert!(
        (r.a_w_rms / clean - 1.0).abs() < 1e-3,
        "{} vs {clean}",
        r.a_w_rms
    );
    assert!(r.peak_w < 1.01 * clean * 2f64.sqrt());
    assert!((r.duration_s - 10.0).abs() < 1e-9);
    // Without settle the shock dominates.
    let mut without = SiteMeter::without_bands(&W_H, fs, 0.0).unwrap();
    let r0 = run(&mut without, &x, 1000);
    assert!(r0.peak_w > 100.0 * r.peak_w);
    assert!((r0.duration_s - 12.0).abs() < 1e-9);
    // A signal shorter than the settling time evaluates nothing.
    let mut short = SiteMeter::new(&W_H, fs, 20.0).unwrap();
    let rs = run(&mut short, &x, 1000);
    assert_eq!((rs.samples, rs.a_w_rms, rs.mtvv), (0, 0.0, 0.0));
    assert_eq!(rs.bands.len(), N_BANDS);
    assert!(rs.bands.iter().all(|b| b.rms == 0.0));
}

#[test]
fn block_size_independent() {
    let fs = 10_000.0;
    let x: Vec<f64> = noise(200_000, 7);
    let mut a = SiteMeter::new(&W_H, fs, 0.5).unwrap();
    let ra = run(&mut a, &x, x.len());
    for block in [1usize, 7, 1000, 65_537] {
        let mut b = SiteMeter::new(&W_H, fs, 0.5).unwrap();
        let rb = run(&mut b, &x, block);
        let close = |p: f64, q: f64| (p - q).abs() <= 1e-12 * p.abs().max(q.abs()).max(1e-300);
        assert!(close(ra.a_w_rms, rb.a_w_rms) && close(ra.a_bl_rms, rb.a_bl_rms));
        assert_eq!(
            (ra.mtvv, ra.peak_w, ra.samples),
            (rb.mtvv, rb.peak_w, rb.samples)
        );
        assert_eq!(ra.bands, rb.bands, "block {block}");
    }
}

#[test]
fn mtvv_of_a_burst() {
    // 3 s quiet, a 63 Hz burst (0.1 s raised-cosine ramps around a 0.5 s plateau, so the
    // weighting filter's own start/stop transients are negligible), 3 s quiet.
    let fs = 10_000.0;
    let (f, amp) = (63.0, 10.0);
    let (ramp, plateau) = (0.1, 0.5);
    let nb = ((2.0 * ramp + plateau) * fs) as usize;
    let env = |i: usize| {
        let t = i as f64 / fs;
        let edge = t.min(2.0 * ramp + plateau - t);
        if edge >= ramp {
            1.0
        } else {
            0.5 - 0.5 * (PI * edge / ramp).cos()
        }
    };
    let quiet = (3.0 * fs) as usize;
    let mut x = vec![0.0; quiet];
    x.extend((0..nb).map(|i| env(i) * amp * (2.0 * PI * f * i as f64 / fs).sin()));
    x.extend(vec![0.0; quiet]);
    let mut m = SiteMeter::without_bands(&W_H, fs, 1.0).unwrap();
    let r = run(&mut m, &x, 512);
    let a_burst = amp / 2f64.sqrt() * analog_magnitude(&W_H, f);
    // Expected: exponential running mean square (τ = 1 s) of the envelope's power,
    // ms(t) = (1/τ)∫ a_burst²·e(ξ)²·exp(−(t − ξ)/τ) dξ, integrated in closed steps.
    let (decay, dt) = ((-1.0 / fs).exp(), 1.0 / fs);
    let (mut ms, mut max_ms, mut energy) = (0.0f64, 0.0f64, 0.0);
    for i in 0..nb + quiet {
        let p = if i < nb {
            a_burst * a_burst * env(i).powi(2)
        } else {
            0.0
        };
        ms = ms * decay + p * dt;
        max_ms = max_ms.max(ms);
        energy += p * dt;
    }
    let expected = max_ms.sqrt();
    assert!(
        (r.mtvv / expected - 1.0).abs() < 0.005,
        "MTVV {} vs {expected}",
        r.mtvv
    );
    // Rough closed form for the plateau alone: a_burst·√(1 − e^{−D/τ}), D ≈ 0.5 + 2·0.1·3/8.
    let rough = a_burst * (1.0 - (-0.575f64).exp()).sqrt();
    assert!((r.mtvv / rough - 1.0).abs() < 0.03, "{} vs {rough}", r.mtvv);
    // Over the evaluated time (all but the 1 s settle), a_w is the burst energy spread out.
    let aw = (energy / r.duration_s).sqrt();
    assert!(
        (r.a_w_rms / aw - 1.0).abs() < 0.005,
        "{} vs {aw}",
        r.a_w_rms
    );
    assert!(r.mtvv_ratio() > 2.0);
}

#[test]
fn band_edges_are_base_10() {
    let b = third_octave_bands();
    assert_eq!(b.len(), 24);
    assert_eq!(b[0].nominal_hz, 6.3);
    assert_eq!(b[23].nominal_hz, 1250.0);
    for (i, band) in b.iter().enumerate() {
        let n = 8 + i as i32;
        assert!((band.centre_hz - 10f64.powf(f64::from(n) / 10.0)).abs() < 1e-9);
        assert!((band.upper_hz / band.centre_hz - 10f64.powf(0.05)).abs() < 1e-12);
        assert!((band.centre_hz / band.lower_hz - 10f64.powf(0.05)).abs() < 1e-12);
        if i > 0 {
            assert!((band.lower_hz - b[i - 1].upper_hz).abs() < 1e-9);
        }
        assert!((band.nominal_hz / band.centre_hz - 1.0).abs() < 0.03);
    }
}

#[test]
fn sine_lands_in_its_band() {
    let fs = 10_000.0;
    let mut m = SiteMeter::new(&W_H, fs, 1.0).unwrap();
    assert!(m.bin_width_hz().unwrap() <= 0.25);
    // Superpose sines in bands far enough apart to check each independently.
    let tones = [
        (6.3, 1.0, 0usize),
        (20.0, 2.0, 5),
        (100.0, 3.0, 12),
        (500.0, 4.0, 19),
        (1250.0, 5.0, 23),
    ];
    let mut x = vec![0.0; (41.0 * fs) as usize];
    for &(f, a, _) in &tones {
        for (i, v) in x.iter_mut().enumerate() {
            *v += a * (2.0 * PI * f * i as f64 / fs).sin();
        }
    }
    let r = run(&mut m, &x, 10_000);
    for &(f, a, idx) in &tones {
        let b = &r.bands[idx];
        assert!(b.lower_hz < f && f < b.upper_hz);
        let want = a / 2f64.sqrt();
        assert!(
            (b.rms / want - 1.0).abs() < 0.01,
            "{f} Hz: band rms {} vs {want}",
            b.rms
        );
        let ww = want * analog_magnitude(&W_H, f);
        assert!(
            (b.weighted_rms / ww - 1.0).abs() < 0.01,
            "{f}: {} vs {ww}",
            b.weighted_rms
        );
    }
    // Bands without a tone hold only leakage (Hann sidelobes): < 1 % of the smallest tone.
    let tone_idx: Vec<usize> = tones.iter().map(|t| t.2).collect();
    for (i, b) in r.bands.iter().enumerate() {
        if !tone_idx.contains(&i) {
            assert!(
                b.rms < 0.01 * 1.0 / 2f64.sqrt(),
                "band {} Hz: {}",
                b.nominal_hz,
                b.rms
            );
        }
    }
}

#[test]
fn short_signal_still_gets_bands() {
    // Shorter than one Welch segment: a single periodogram of what there is.
    let fs = 10_000.0;
    let mut m = SiteMeter::new(&W_H, fs, 0.0).unwrap();
    let r = run(&mut m, &sine(fs, 80.0, 3.0, 2.0), 777);
    let b = &r.bands[11];
    assert_eq!(b.nominal_hz, 80.0);
    assert!(
        (b.rms / (3.0 / 2f64.sqrt()) - 1.0).abs() < 0.02,
        "{}",
        b.rms
    );
}

#[test]
fn band_powers_add_up_for_broadband_noise() {
    let fs = 10_000.0;
    let x = noise((121.0 * fs) as usize, 42);
    let mut m = SiteMeter::new(&W_H, fs, 1.0).unwrap();
    let r = run(&mut m, &x, 8192);
    let sum_bl: f64 = r.bands.iter().map(|b| b.rms * b.rms).sum();
    let sum_w: f64 = r
        .bands
        .iter()
        .map(|b| b.weighted_rms * b.weighted_rms)
        .sum();
    // White noise: the bands span 5.62–1413 Hz, the W_h-bl noise bandwidth is ≈ 1391 Hz, so
    // Σ band² exceeds a_bl² by ≈ 1 %.
    let ratio_bl = sum_bl.sqrt() / r.a_bl_rms;
    let ratio_w = sum_w.sqrt() / r.a_w_rms;
    println!("Σbands/a_bl = {ratio_bl:.4}, Σweighted/a_w = {ratio_w:.4}");
    assert!((ratio_bl - 1.0).abs() < 0.02, "{ratio_bl}");
    assert!((ratio_w - 1.0).abs() < 0.02, "{ratio_w}");
}

#[test]
fn rejects_bad_arguments() {
    assert!(matches!(
        SiteMeter::new(&W_H, 1000.0, 1.0).unwrap_err(),
        IsoError::SampleRate { .. }
    ));
    for s in [-1.0, f64::NAN, f64::INFINITY] {
        let e = SiteMeter::without_bands(&W_H, 10_000.0, s).unwrap_err();
        assert!(matches!(e, IsoError::SettleTime { .. }));
        assert!(e.to_string().contains("settling time"));
    }
}

#[test]
fn state_is_small_and_sendable() {
    fn send_sync<T: Send + Sync + Clone>() {}
    send_sync::<SiteMeter>();
    assert!(std::mem::size_of::<SiteMeter>() <= 512);
}

/// The 1250 Hz band is the one closest to the anti-alias filter's edge: a 1250 Hz tone must
/// land in it within 1 % at every rate.
#[test]
fn tone_at_1250_hz_lands_in_the_top_band() {
    for fs in [10_000.0, 20_000.0, 48_000.0] {
        let mut m = SiteMeter::new(&W_H, fs, 1.0).unwrap();
        assert!(m.bin_width_hz().unwrap() <= 0.25);
        let r = run(&mut m, &sine(fs, 1250.0, 4.0, 13.0), 4096);
        let b = &r.bands[23];
        let want = 4.0 / 2f64.sqrt();
        assert!(
            (b.rms / want - 1.0).abs() < 0.01,
            "fs {fs}: 1250 band {} vs {want}",
            b.rms
        );
        let ww = want * analog_magnitude(&W_H, 1250.0);
        assert!((b.weighted_rms / ww - 1.0).abs() < 0.01, "fs {fs}");
        // And little of it anywhere else (Hann leakage into the 1000 Hz band only).
        let others: f64 = r.bands[..23].iter().map(|b| b.rms * b.rms).sum();
        assert!(others.sqrt() < 0.01 * want, "fs {fs}: {}", others.sqrt());
    }
}

/// Tones above the top band edge (1413 Hz) stay out of the 1250 Hz band: just above the edge
/// (in the anti-alias filter's passband), and at the frequencies that alias onto 1250 Hz after
/// decimation (fs_d ∓ 1250, 2·fs_d − 1250), which the filter attenuates by ≥ 70 dB.
#[test]
fn tones_above_the_top_band_do_not_leak_into_it() {
    for fs in [10_000.0, 20_000.0, 48_000.0] {
        let probe = SiteMeter::new(&W_H, fs, 1.0).unwrap();
        let fd = probe.band_sample_rate_hz().unwrap();
        assert!(fd < fs / 1.9, "fs {fs}: decimated to {fd}");
        let tones = [
            (1450.0, 0.01),
            (1500.0, 0.01),
            (fd - 1250.0, 1e-3),
            (fd + 1250.0, 1e-3),
            (2.0 * fd - 1250.0, 1e-3),
        ];
        for (f, tol) in tones.into_iter().filter(|t| t.0 < 0.45 * fs) {
            let mut m = SiteMeter::new(&W_H, fs, 1.0).unwrap();
            let amp = 10.0;
            let r = run(&mut m, &sine(fs, f, amp, 13.0), 4096);
            let top = r.bands[23].rms;
            let total: f64 = r.bands.iter().map(|b| b.rms * b.rms).sum::<f64>().sqrt();
            let rms = amp / 2f64.sqrt();
            println!(
                "fs {fs}: tone {f:.1} Hz → 1250 band {:.2e} of the tone",
                top / rms
            );
            assert!(
                top < tol * rms,
                "fs {fs}, tone {f} Hz: 1250 band {top} vs tone {rms}"
            );
            assert!(
                total < tol.max(0.01) * rms,
                "fs {fs}, tone {f} Hz: bands {total}"
            );
        }
    }
}

#[test]
fn band_memory_is_under_1_mb_at_every_rate() {
    for fs in [
        2_500.0, 5_000.0, 6_400.0, 7_000.0, 8_000.0, 10_000.0, 12_000.0, 16_000.0, 20_000.0,
        25_600.0, 44_100.0, 48_000.0, 51_200.0,
    ] {
        let m = SiteMeter::new(&W_H, fs, 1.0).unwrap();
        let bytes = m.heap_bytes();
        println!(
            "fs {fs}: band rate {:.1} Hz, bins {:.3} Hz, {bytes} bytes",
            m.band_sample_rate_hz().unwrap(),
            m.bin_width_hz().unwrap()
        );
        assert!(m.bin_width_hz().unwrap() <= 0.25);
        assert!(bytes <= 1_000_000, "fs {fs}: {bytes} bytes");
        assert_eq!(
            SiteMeter::without_bands(&W_H, fs, 1.0)
                .unwrap()
                .heap_bytes(),
            0
        );
    }
}
