use super::*;
use havsim_iso::weightings::W_H;
use havsim_model::{Model, Site};

const FS: f64 = 10_000.0;

fn tones(duration_s: f64, tones: &[(f64, f64)]) -> Vec<f64> {
    (0..(duration_s * FS) as usize)
        .map(|k| {
            let t = k as f64 / FS;
            tones
                .iter()
                .map(|(f, a)| a * (2.0 * std::f64::consts::PI * f * t).sin())
                .sum()
        })
        .collect()
}

fn spectrum(x: &[f64]) -> PowerSpectrum {
    let mut w = Welch::new(FS, None);
    for chunk in x.chunks(777) {
        w.push(chunk);
    }
    w.finish()
}

#[test]
fn the_bins_sum_to_the_tapered_mean_square_for_any_signal() {
    // Parseval with uniform sample weights inside the end tapers: exact for a non-stationary
    // signal too. The tapers, written out: a Hann rise over the first TAPER_S, a fall over the
    // last.
    let mut x = tones(7.3, &[(31.0, 3.0), (400.0, 1.0)]);
    for (k, v) in x.iter_mut().enumerate() {
        *v *= if k < 20_000 { 0.1 } else { 1.0 } + 0.001 * k as f64 % 3.0;
    }
    let (l, t) = (x.len(), (psd::TAPER_S * FS) as usize);
    let hann = |u: f64| 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
    let w = |i: usize| {
        let rise = if i < t {
            hann((i as f64 + 0.5) / t as f64)
        } else {
            1.0
        };
        let fall = if i >= l - t {
            hann(((l - i) as f64 - 0.5) / t as f64)
        } else {
            1.0
        };
        rise * fall
    };
    let num: f64 = x.iter().enumerate().map(|(i, v)| (w(i) * v).powi(2)).sum();
    let den: f64 = (0..l).map(|i| w(i).powi(2)).sum();
    let s = spectrum(&x);
    assert!(
        (s.mean_square() / (num / den) - 1.0).abs() < 1e-12,
        "{} vs {}",
        s.mean_square(),
        num / den
    );
    assert!(s.df_hz <= MAX_BIN_WIDTH_HZ);
    assert_eq!(s.samples, l as u64);
    // a short record: both tapers a quarter of it
    let short = tones(0.8, &[(100.0, 2.0)]);
    let mut welch = Welch::new(FS, Some(short.len() as u64));
    welch.push(&short);
    let ms = welch.finish().mean_square();
    assert!((ms / 2.0 - 1.0).abs() < 0.01, "{ms}");
}

#[test]
fn a_tone_between_bins_gives_its_weighted_rms() {
    // 81.37 Hz sits between bins; the handle's W_h r.m.s. is the analog one of the endless
    // tone, up to the edge term of a 12 s record (the weighting's ring-out after the end)
    let x = tones(12.0, &[(81.37, 5.0)]);
    let q = Quadrature::new(&spectrum(&x), &W_H);
    let want = 5.0 / 2f64.sqrt() * analog_magnitude(&W_H, 81.37);
    let got = q.handle_mean_squares()[0].sqrt();
    assert!((got / want - 1.0).abs() < 1e-3, "{got} vs {want}");
}

#[test]
fn modal_form_equals_the_second_order_solve() {
    for glove in ["bare", "air-bladder", "gel-filled"] {
        let m = Model::for_glove(glove).unwrap();
        let sites = m.sites();
        let r = ModalResponse::new(&m, &sites);
        assert!(r.is_modal(), "{glove}");
        for f in [0.3, 3.3, 12.0, 47.0, 333.0, 1700.0, 4999.0] {
            for (i, s) in sites.iter().enumerate() {
                let want = m.transmissibility(*s, f).unwrap();
                let got = r.transmissibility(i, f).unwrap();
                // relative, except where |T| is below the floor (there the sum of residues cancels)
                assert!(
                    (got - want).norm()
                        < MODAL_CHECK_TOLERANCE * want.norm().max(modal::MODAL_CHECK_FLOOR),
                    "{glove} {s} {f} Hz: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn the_node_quadrature_equals_the_bin_by_bin_sum() {
    // independent path: the second-order solve at every bin, no nodes, no modes
    let x = tones(
        10.0,
        &[
            (9.7, 2.0),
            (47.0, 3.0),
            (150.0, 10.0),
            (600.0, 20.0),
            (2200.0, 30.0),
        ],
    );
    let s = spectrum(&x);
    let q = Quadrature::new(&s, &W_H);
    assert!(q.nodes_hz().len() < 250);
    for glove in ["bare", "gel-filled"] {
        let m = Model::for_glove(glove).unwrap();
        let sites = [Site::FINGERS, Site::PALM, Site::FOREARM];
        let r = ModalResponse::new(&m, &sites);
        let mut out = [[0.0; 2]; 3];
        q.site_mean_squares(&r, &mut out);
        for (i, site) in sites.iter().enumerate() {
            let direct: f64 = (1..s.power.len())
                .map(|k| {
                    let f = s.freq_hz(k);
                    s.power[k]
                        * (analog_magnitude(&W_H, f) * m.transmissibility(*site, f).unwrap().norm())
                            .powi(2)
                })
                .sum();
            assert!(
                (out[i][0] / direct - 1.0).abs() < 1e-4,
                "{glove} {site}: {} vs {direct}",
                out[i][0]
            );
        }
    }
}

#[test]
fn the_welch_memory_does_not_grow_with_the_signal() {
    let mut w = Welch::new(FS, None);
    let before = w.heap_bytes();
    let block = tones(1.0, &[(100.0, 1.0)]);
    for _ in 0..30 {
        w.push(&block);
    }
    assert_eq!(w.heap_bytes(), before);
}

#[test]
fn engine_names_round_trip() {
    for e in [Engine::Time, Engine::Spectral] {
        assert_eq!(e.to_string().parse::<Engine>().unwrap(), e);
    }
    assert!("fast".parse::<Engine>().unwrap_err().contains("spectral"));
}

#[test]
fn spectral_and_time_domain_replays_agree_on_stationary_signals() {
    // 10 s of two synthetic tools: every body site within 0.5 % (docs/spectral.md has every
    // profile, and those that miss it at the forearm); the handle row is the time-domain one
    // in both
    use crate::models::load_models;
    use crate::replay::{ReplayOptions, replay};
    use havsim_synth::{Profile, ProfileParams, Synth};
    let models = load_models(None, &[]).unwrap();
    for p in [Profile::HammerDrill, Profile::Iso10819M] {
        let run = |engine| {
            let mut params = ProfileParams::new(p);
            params.duration_s = 10.0;
            let mut src = Synth::new(p, params).unwrap();
            let opts = ReplayOptions {
                engine,
                ..ReplayOptions::default()
            };
            replay(&mut src, &models, &opts).unwrap()
        };
        let (t, s) = (run(Engine::Time), run(Engine::Spectral));
        assert_eq!(s.integrator, "spectral");
        for (a, b) in t.results.iter().zip(&s.results) {
            assert_eq!((&a.glove, &a.site), (&b.glove, &b.site));
            if a.site == crate::Place::Handle {
                assert_eq!(a, b, "the handle row is metered the same way");
                continue;
            }
            let d = b.a_w_rms / a.a_w_rms - 1.0;
            assert!(
                d.abs() < 0.005,
                "{p:?} {} {}: {:+.3} %",
                a.glove,
                a.site,
                100.0 * d
            );
            assert!(b.mtvv.is_nan() && b.crest_factor.is_nan(), "not computed");
        }
    }
}

#[test]
fn a_dc_offset_does_not_inflate_the_spectral_a_w() {
    // 4 m/s² at 125 Hz on a 10 m/s² offset: the same body-site a_w as without it
    use crate::models::load_models;
    use crate::replay::{ReplayOptions, replay};
    use havsim_signal::MemorySource;
    let models = load_models(None, &[]).unwrap();
    let clean = tones(10.0, &[(125.0, 4.0)]);
    let offset: Vec<f64> = clean.iter().map(|x| x + 10.0).collect();
    let opts = ReplayOptions {
        engine: Engine::Spectral,
        ..ReplayOptions::default()
    };
    let mut a = MemorySource::mono("clean", FS, "z", clean).unwrap();
    let mut b = MemorySource::mono("offset", FS, "z", offset).unwrap();
    let ra = replay(&mut a, &models, &opts).unwrap();
    let rb = replay(&mut b, &models, &opts).unwrap();
    for (x, y) in ra.results.iter().zip(&rb.results) {
        assert!(
            (y.a_w_rms / x.a_w_rms - 1.0).abs() < 0.005,
            "{} {}: {} vs {}",
            x.glove,
            x.site,
            y.a_w_rms,
            x.a_w_rms
        );
    }
    assert!(ra.note.contains("Spectral engine"));
}

#[test]
fn a_non_stationary_recording_is_warned_and_a_stationary_one_is_not() {
    // 10 s of 125 Hz, the first 5 s at a tenth of the level: MTVV/a_w = 1.4 > 1.3
    use crate::models::load_models;
    use crate::replay::{ReplayOptions, replay};
    use havsim_signal::MemorySource;
    let models = load_models(None, &["bare".into()]).unwrap();
    let steady = tones(10.0, &[(125.0, 4.0)]);
    let mut burst = steady.clone();
    for v in &mut burst[..50_000] {
        *v *= 0.1;
    }
    let opts = ReplayOptions {
        engine: Engine::Spectral,
        ..ReplayOptions::default()
    };
    let warned = |x: Vec<f64>| {
        let mut src = MemorySource::mono("m", FS, "z", x).unwrap();
        let r = replay(&mut src, &models, &opts).unwrap();
        r.signal
            .warnings
            .iter()
            .any(|w| w.contains("not stationary"))
    };
    assert!(warned(burst));
    assert!(!warned(steady));
}
