//! A virtual ISO 10819-style glove test on the model.
//!
//! The handle is excited with the M (31.5–200 Hz) and H (200–1000 Hz) random spectra of
//! `iso.md`; TR_s = a_w,site / a_w,handle with both W_h-weighted, at the glove's inner palm
//! surface (`glove-palm`, z_tp: where the standard's palm adapter sits) and, beyond the standard,
//! at its inner finger surface (`glove-fingers`, z_tf). Exactly, from the frequency response:
//!
//! TR_s² = ∫|T_site(f)|²·|W_h(f)|²·S(f) df / ∫|W_h(f)|²·S(f) df,
//!
//! or by a long random simulation with the spectrum, which must converge to it. A model estimate,
//! not a certification.

use havsim_iso::iso10819::{self, TestSpectrum};
use havsim_model::{Model, Site};
use havsim_sim::Integrator;
use havsim_synth::{Profile, ProfileParams, Synth};
use serde::Serialize;

use crate::JobError;
use crate::identity::{Place, Subject};
use crate::replay::{ReplayOptions, replay};

/// What every glove-test output says.
pub const GLOVE_TEST_NOTE: &str = "Virtual ISO 10819-style test on the biodynamic model: a model estimate, not a certification. ISO 10819:2013 limits: TR_M <= 0.90, TR_H <= 0.60 (palm).";

/// One glove at one site.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GloveTestResult {
    /// Glove name.
    pub glove: String,
    /// `palm` (the glove's inner palm surface, z_tp) or `fingers` (inner finger surface, z_tf).
    pub site: String,
    /// Transmissibility over the M spectrum, dimensionless.
    pub tr_m: f64,
    /// Transmissibility over the H spectrum, dimensionless.
    pub tr_h: f64,
    /// TR_M ≤ 0.90 and TR_H ≤ 0.60 (the standard judges the palm; the finger row is informative).
    pub passes: bool,
    /// `frequency response` (exact) or `simulation, N s at F Hz`.
    pub method: String,
}

const SITES: [(Site, &str); 2] = [(Site::GLOVE_PALM, "palm"), (Site::GLOVE_FINGERS, "fingers")];

fn gloved(models: &[Model]) -> Result<Vec<&Model>, JobError> {
    let g: Vec<&Model> = models
        .iter()
        .filter(|m| m.coordinate_of(Site::GLOVE_PALM).is_some())
        .collect();
    if g.is_empty() {
        return Err(JobError::NeedsGlove);
    }
    Ok(g)
}

/// Exact TR_M and TR_H from the frequency response, for every gloved model (bare is skipped).
///
/// ```
/// let models = havsim::models::load_models(None, &["air-bladder".into()])?;
/// let rows = havsim::glove_test::glove_test(&models)?;
/// assert_eq!(rows.len(), 2); // palm, fingers
/// assert!(rows.iter().all(|r| r.tr_m > 0.0 && r.tr_h > 0.0));
/// # Ok::<(), havsim::JobError>(())
/// ```
pub fn glove_test(models: &[Model]) -> Result<Vec<GloveTestResult>, JobError> {
    let grid = iso10819::frequency_grid();
    let mut out = Vec::new();
    for m in gloved(models)? {
        let responses: Vec<_> = grid.iter().map(|&f| m.frequency_response(f)).collect();
        for (site, label) in SITES {
            let i = m.coordinate_of(site).ok_or_else(|| JobError::NoSite {
                model: m.name.clone(),
                site,
            })?;
            let mag: Vec<f64> = responses
                .iter()
                .map(|q| q.as_ref().map_or(f64::NAN, |q| q[i].norm()))
                .collect();
            let tr = |s: TestSpectrum| {
                let mut k = 0;
                iso10819::transmissibility(s, |_| {
                    k += 1;
                    mag[k - 1]
                })
            };
            let (tr_m, tr_h) = (tr(TestSpectrum::M), tr(TestSpectrum::H));
            out.push(GloveTestResult {
                glove: m.name.clone(),
                site: label.into(),
                tr_m,
                tr_h,
                passes: iso10819::is_anti_vibration_glove(tr_m, tr_h),
                method: "frequency response".into(),
            });
        }
    }
    Ok(out)
}

/// TR_M and TR_H by simulating `duration_s` of each random spectrum at `sample_rate_hz`
/// (after `settle_s`), through the time-domain engine and W_h meters. Also returns the
/// simulation's warnings (its measured accuracy, a short signal, ...), each once.
///
/// ```
/// use havsim_sim::Integrator;
///
/// let models = havsim::models::load_models(None, &["gel-filled".into()])?;
/// let (rows, _warnings) =
///     havsim::glove_test::glove_test_simulated(&models, 1.0, 10_000.0, 1, Integrator::Exact)?;
/// assert_eq!(rows[0].site, "palm");
/// # Ok::<(), havsim::JobError>(())
/// ```
pub fn glove_test_simulated(
    models: &[Model],
    duration_s: f64,
    sample_rate_hz: f64,
    seed: u64,
    integrator: Integrator,
) -> Result<(Vec<GloveTestResult>, Vec<String>), JobError> {
    let mut warnings: Vec<String> = Vec::new();
    let gloved: Vec<Model> = gloved(models)?.into_iter().cloned().collect();
    let settle_s = 1.0;
    let mut tr = Vec::new();
    for (profile, spectrum) in [
        (Profile::Iso10819M, TestSpectrum::M),
        (Profile::Iso10819H, TestSpectrum::H),
    ] {
        let mut p = ProfileParams::new(profile);
        p.duration_s = duration_s + settle_s;
        p.sample_rate_hz = sample_rate_hz;
        p.seed = seed;
        let mut src = Synth::new(profile, p)?;
        let opts = ReplayOptions {
            sites: vec![Site::GLOVE_PALM, Site::GLOVE_FINGERS],
            settle_s,
            integrator,
            ..ReplayOptions::default()
        };
        let r = replay(&mut src, &gloved, &opts)?;
        for w in r.signal.warnings {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        tr.push((spectrum, r.results));
    }
    let method = format!("simulation, {duration_s} s of each spectrum at {sample_rate_hz} Hz");
    let mut out = Vec::new();
    for m in &gloved {
        let subject = Subject::of(m);
        for (site, label) in SITES {
            let find = |s: TestSpectrum| {
                tr.iter()
                    .find(|(sp, _)| *sp == s)
                    .and_then(|(_, rows)| {
                        rows.iter()
                            .find(|r| r.glove == subject && r.site == Place::Site(site))
                    })
                    .map_or(f64::NAN, |r| r.transmissibility)
            };
            let (tr_m, tr_h) = (find(TestSpectrum::M), find(TestSpectrum::H));
            if !(tr_m.is_finite() && tr_h.is_finite()) {
                return Err(JobError::GloveTestNotFinite {
                    glove: m.name.clone(),
                    place: label,
                    tr_m,
                    tr_h,
                });
            }
            out.push(GloveTestResult {
                glove: m.name.clone(),
                site: label.into(),
                tr_m,
                tr_h,
                passes: iso10819::is_anti_vibration_glove(tr_m, tr_h),
                method: method.clone(),
            });
        }
    }
    Ok((out, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::load_models;

    fn models() -> Vec<Model> {
        load_models(
            None,
            &["bare".into(), "air-bladder".into(), "gel-filled".into()],
        )
        .unwrap()
    }

    #[test]
    fn exact_values_match_the_independent_reference() {
        // tests/reference/glove_test_reference.py: numpy model, scipy quad integrals.
        let r = glove_test(&models()).unwrap();
        assert_eq!(r.len(), 4, "bare is skipped");
        let csv = include_str!("../../../tests/reference/glove_test.csv");
        for line in csv.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let row = r
                .iter()
                .find(|x| x.glove == f[0] && x.site == f[1])
                .unwrap();
            let (m, h): (f64, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
            assert!((row.tr_m - m).abs() < 1e-4 * m, "{line}: {}", row.tr_m);
            assert!((row.tr_h - h).abs() < 1e-4 * h, "{line}: {}", row.tr_h);
            assert!(
                !row.passes,
                "neither paper glove meets ISO 10819 in the model"
            );
        }
    }

    #[test]
    fn simulation_converges_to_the_exact_values() {
        let m = models();
        let exact = glove_test(&m).unwrap();
        let (sim, warnings) =
            glove_test_simulated(&m, 30.0, 10_000.0, 7, Integrator::Exact).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        for (e, s) in exact.iter().zip(&sim) {
            assert_eq!((&e.glove, &e.site), (&s.glove, &s.site));
            // 30 s of random noise: the estimate's spread is well under 1 %
            assert!((s.tr_m / e.tr_m - 1.0).abs() < 0.01, "{e:?} {s:?}");
            assert!((s.tr_h / e.tr_h - 1.0).abs() < 0.01, "{e:?} {s:?}");
        }
    }

    #[test]
    fn regression_glove_test_hides_the_simulator_warnings() {
        // below 10 kHz the simulator states its measured accuracy; glove-test dropped it
        let m = load_models(None, &["air-bladder".into()]).unwrap();
        let (_, warnings) = glove_test_simulated(&m, 2.0, 8_000.0, 1, Integrator::Exact).unwrap();
        assert!(
            warnings.iter().any(|w| w.contains("air-bladder")
                && w.contains("below 10 kHz")
                && w.contains('%')),
            "{warnings:?}"
        );
    }

    #[test]
    fn bare_alone_is_an_error() {
        let bare = load_models(None, &["bare".into()]).unwrap();
        assert!(
            glove_test(&bare)
                .unwrap_err()
                .to_string()
                .contains("needs a glove")
        );
    }
}
