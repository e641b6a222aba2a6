//! ISO 10819 test spectra and transmissibility.

use havsim_iso::analog_magnitude;
use havsim_iso::iso10819::*;
use havsim_iso::weightings::W_H;

#[test]
fn spectra_definitions() {
    assert_eq!(TestSpectrum::M.band_edges_hz(), (31.5, 200.0));
    assert_eq!(TestSpectrum::H.band_edges_hz(), (200.0, 1000.0));
    assert_eq!(TestSpectrum::M.target_rms(), 16.7);
    assert_eq!(TestSpectrum::H.target_rms(), 92.2);
    assert_eq!((TR_M_MAX, TR_H_MAX), (0.90, 0.60));
    for s in TestSpectrum::ALL {
        let (lo, hi) = s.band_edges_hz();
        // Butterworth: half power at each corner (mid-band gain ~1 for a wide band).
        assert!((s.relative_psd(lo) - 0.5).abs() < 0.02, "{s:?}");
        assert!((s.relative_psd(hi) - 0.5).abs() < 0.03, "{s:?}");
        assert!(s.relative_psd((lo * hi).sqrt()) > 0.9);
    }
}

#[test]
fn psd_integrates_to_target_rms() {
    for s in TestSpectrum::ALL {
        // Independent integration: linear grid, midpoint rule.
        let df = 0.05;
        let total: f64 = (0..400_000)
            .map(|i| s.psd((i as f64 + 0.5) * df) * df)
            .sum();
        let rms = total.sqrt();
        assert!((rms / s.target_rms() - 1.0).abs() < 2e-3, "{s:?}: {rms}");
        let aw = s.weighted_rms();
        assert!(aw > 0.0 && aw < s.target_rms());
    }
}

#[test]
fn transmissibility_limits() {
    for s in TestSpectrum::ALL {
        assert!((transmissibility(s, |_| 1.0) - 1.0).abs() < 1e-12);
        assert!((transmissibility(s, |_| 0.5) - 0.5).abs() < 1e-12);
        // TR of the weighting itself as a "glove": between its extremes over the band.
        let tr = transmissibility(s, |f| if f < 200.0 { 1.0 } else { 0.0 });
        assert!(tr > 0.0 && tr < 1.0);
    }
    // A glove that cuts everything above 150 Hz to 0.3 helps H more than M.
    let g = |f: f64| if f > 150.0 { 0.3 } else { 1.0 };
    let (m, h) = (
        transmissibility(TestSpectrum::M, g),
        transmissibility(TestSpectrum::H, g),
    );
    println!("TR_M = {m:.4}, TR_H = {h:.4}");
    assert!(h < m, "{m} {h}");
    assert!(TestSpectrum::H.passes(h));
    assert!(!TestSpectrum::M.passes(m));
    assert!(!is_anti_vibration_glove(m, h));
    assert!(is_anti_vibration_glove(0.9, 0.6));
    assert!(!is_anti_vibration_glove(0.91, 0.5));
}

#[test]
fn weighted_rms_matches_independent_integral() {
    let s = TestSpectrum::M;
    let df = 0.05;
    let ms: f64 = (0..200_000)
        .map(|i| {
            let f = (i as f64 + 0.5) * df;
            s.psd(f) * analog_magnitude(&W_H, f).powi(2) * df
        })
        .sum();
    assert!((ms.sqrt() / s.weighted_rms() - 1.0).abs() < 2e-3);
    assert_eq!(frequency_grid().len(), INTEGRATION_POINTS);
}
