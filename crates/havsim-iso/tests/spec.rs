//! Weightings as data: specs other than W_h run through the filter, the meters and every
//! instruction set; invalid specs are rejected with the reason.

use havsim_iso::metrics::{MeterBank, SiteMeter};
use havsim_iso::weightings::{W_H, W_H_BAND_LIMITED};
use havsim_iso::{
    Design, IsoError, Section, Simd, Stage, WeightingFilter, WeightingSpec, analog_magnitude,
};
use std::f64::consts::PI;

/// A four-section weighting with ISO 2631-1 W_k's parameters (band limiting 0.4–100 Hz, a-v
/// transition at 12.5 Hz, upward step 2.37 → 3.35 Hz), built only from the public types: what
/// adding a weighting to `weightings.rs` looks like.
const FOUR_SECTIONS: WeightingSpec = WeightingSpec {
    name: "W_k (test)",
    clause: "ISO 2631-1:1997 Table A.2",
    gain: 1.0,
    sections: &[
        Section {
            stage: Stage::HighPass {
                f_hz: 0.4,
                q: std::f64::consts::FRAC_1_SQRT_2,
            },
            design: Design::Bilinear,
        },
        Section {
            stage: Stage::LowPass {
                f_hz: 100.0,
                q: std::f64::consts::FRAC_1_SQRT_2,
            },
            design: Design::MagnitudeMatched {
                match_hz: 100.0,
                max_fraction_of_fs: 0.4,
            },
        },
        Section {
            stage: Stage::Transition {
                f3_hz: 12.5,
                f4_hz: 12.5,
                q4: 0.63,
            },
            design: Design::CorrectedMatchedZ {
                match_hz: 100.0,
                max_fraction_of_fs: 0.25,
            },
        },
        Section {
            stage: Stage::UpwardStep {
                f5_hz: 2.37,
                q5: 0.91,
                f6_hz: 3.35,
                q6: 0.91,
            },
            design: Design::MagnitudeMatched {
                match_hz: 100.0,
                max_fraction_of_fs: 0.4,
            },
        },
    ],
};

fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed | 1;
    (0..n)
        .map(|i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5 + (i as f64 * 0.01).sin()
        })
        .collect()
}

#[test]
fn four_section_spec_filter_matches_its_analog_response() {
    assert_eq!(FOUR_SECTIONS.validate(), Ok(()));
    // The upward step alone: |H_s| → (f5/f6)² far below f5 and → 1 far above f6.
    let without_step: &'static WeightingSpec = Box::leak(Box::new(WeightingSpec {
        sections: &FOUR_SECTIONS.sections[..3],
        ..FOUR_SECTIONS
    }));
    let step = |f: f64| analog_magnitude(&FOUR_SECTIONS, f) / analog_magnitude(without_step, f);
    assert!((step(0.05) / (2.37f64 / 3.35).powi(2) - 1.0).abs() < 1e-3);
    assert!((step(80.0) - 1.0).abs() < 1e-2, "{}", step(80.0));
    for fs in [2500.0, 10_000.0] {
        let filt = WeightingFilter::new(&FOUR_SECTIONS, fs).unwrap();
        assert_eq!(filt.coefficients().len(), 4);
        for f in [1.0, 2.0, 4.0, 8.0, 16.0, 31.5, 63.0, 80.0] {
            let a = analog_magnitude(&FOUR_SECTIONS, f);
            let d = filt.digital_magnitude(f);
            assert!((d / a - 1.0).abs() < 0.01, "fs {fs} at {f} Hz: {d} vs {a}");
        }
    }
}

#[test]
fn four_section_meter_measures_a_sine_and_bank_equals_site_meter() {
    let fs = 2500.0;
    let f = 10.0;
    let amp = 3.0;
    let x: Vec<f64> = (0..(40.0 * fs) as usize)
        .map(|i| amp * (2.0 * PI * f * i as f64 / fs).sin())
        .collect();
    let mut m = SiteMeter::without_bands(&FOUR_SECTIONS, fs, 20.0).unwrap();
    m.process(&x);
    let got = m.finish();
    let want = amp / 2f64.sqrt() * analog_magnitude(&FOUR_SECTIONS, f);
    assert!(
        (got.a_w_rms / want - 1.0).abs() < 0.01,
        "{} vs {want}",
        got.a_w_rms
    );
    let y = noise(30_000, 7);
    let mut one = SiteMeter::without_bands(&FOUR_SECTIONS, fs, 1.0).unwrap();
    one.process(&y);
    let mut bank = MeterBank::new(&FOUR_SECTIONS, 3, fs, 1.0, false).unwrap();
    bank.process(&[&x[..30_000], &y, &x[..30_000]]);
    assert_eq!(bank.finish()[1], one.finish());
}

/// The band-limited signal is tapped after the two band-limiting sections, so a W_h-bl meter
/// reports a_w = a_bl, both bit-identical to a W_h meter's a_bl.
#[test]
fn band_limited_meter_equals_the_band_limited_tap_of_w_h() {
    let fs = 10_000.0;
    let x = noise(50_000, 11);
    let mut wh = SiteMeter::without_bands(&W_H, fs, 0.5).unwrap();
    let mut bl = SiteMeter::without_bands(&W_H_BAND_LIMITED, fs, 0.5).unwrap();
    wh.process(&x);
    bl.process(&x);
    let (wh, bl) = (wh.finish(), bl.finish());
    assert_eq!(bl.a_w_rms, bl.a_bl_rms);
    assert_eq!(bl.a_bl_rms, wh.a_bl_rms);
    assert!(wh.a_w_rms < bl.a_w_rms);
}

/// Every instruction set this CPU has gives bit-identical bank results (with bands, for a
/// three- and a four-section weighting); one it lacks is refused with a clear error.
#[test]
fn every_instruction_set_gives_identical_bank_results() {
    let fs = 10_000.0;
    let sig: Vec<Vec<f64>> = (0..5).map(|c| noise(60_000, 100 + c)).collect();
    let planar: Vec<&[f64]> = sig.iter().map(|s| s.as_slice()).collect();
    for spec in [&W_H, &FOUR_SECTIONS] {
        let run = |simd: Simd| {
            let mut b = MeterBank::new(spec, 5, fs, 0.5, true)
                .unwrap()
                .with_simd(simd)?;
            assert_eq!(b.simd(), simd);
            b.process(&planar);
            Ok::<_, IsoError>(b.finish())
        };
        let scalar = run(Simd::Scalar).unwrap();
        let mut ran = vec![Simd::Scalar];
        for simd in [Simd::Avx2, Simd::Avx512] {
            match run(simd) {
                Ok(m) => {
                    assert_eq!(m, scalar, "{} {simd}", spec.name);
                    ran.push(simd);
                }
                Err(e) => {
                    assert_eq!(e, IsoError::SimdUnavailable { simd });
                    assert!(e.to_string().contains(&simd.to_string()), "{e}");
                }
            }
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                assert!(ran.contains(&Simd::Avx2));
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                assert!(ran.contains(&Simd::Avx512));
            }
        }
        eprintln!("{}: compared {ran:?}", spec.name);
    }
}

#[test]
fn invalid_specs_are_rejected_with_the_reason() {
    let spec = |sections: &'static [Section]| WeightingSpec {
        name: "bad",
        clause: "none",
        gain: 1.0,
        sections,
    };
    let low = W_H_BAND_LIMITED.sections[1];
    let high = W_H_BAND_LIMITED.sections[0];
    let transition = W_H.sections[2];
    let bilinear_low: &'static [Section] = Box::leak(Box::new([Section {
        design: Design::Bilinear,
        ..low
    }]));
    let nan_f: &'static [Section] = Box::leak(Box::new([Section {
        stage: Stage::LowPass {
            f_hz: f64::NAN,
            q: 0.7,
        },
        ..low
    }]));
    let late: &'static [Section] = Box::leak(Box::new([transition, high, low]));
    let five: &'static [Section] = Box::leak(Box::new([high, low, transition, transition, low]));
    for (sections, says) in [
        (&[][..], "sections"),
        (bilinear_low, "design"),
        (nan_f, "finite"),
        (late, "first"),
        (five, "sections"),
    ] {
        let e = spec(sections).validate().unwrap_err();
        assert!(matches!(e, IsoError::WeightingSpec { .. }), "{e:?}");
        assert!(e.to_string().contains(says), "{e}");
        let leaked: &'static WeightingSpec = Box::leak(Box::new(spec(sections)));
        assert_eq!(WeightingFilter::new(leaked, 10_000.0).unwrap_err(), e);
    }
    // A valid filter spec that a meter cannot run: no band-limiting pair in front.
    let low_only: &'static WeightingSpec =
        Box::leak(Box::new(spec(&W_H_BAND_LIMITED.sections[1..])));
    assert!(WeightingFilter::new(low_only, 10_000.0).is_ok());
    let e = SiteMeter::without_bands(low_only, 10_000.0, 1.0).unwrap_err();
    assert!(e.to_string().contains("band-limiting"), "{e}");
    assert!(MeterBank::new(low_only, 2, 10_000.0, 1.0, true).is_err());
}
