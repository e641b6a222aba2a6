//! Transmissibility sweeps: the seed paper's Fig. 4 as SVG, and the table of |T| and phase.

use havsim_model::{Model, Site};

use super::plot::{Palette, Panel, Series, Shape, log_log_panels};
use super::{Format, ReportError, Table, json, sig};
use crate::response::TransmissibilityPoint;

/// The seed paper's Fig. 4: one log-log panel per site, one line per glove in its fixed
/// style; sites no model has are left out.
pub fn fig4_svg(
    models: &[Model],
    sites: &[Site],
    rows: &[TransmissibilityPoint],
) -> Result<String, ReportError> {
    let subjects: Vec<crate::Subject> = models.iter().map(crate::Subject::of).collect();
    let palette = Palette::new(&subjects.iter().map(|g| g.as_str()).collect::<Vec<_>>());
    let panels: Vec<Panel> = sites
        .iter()
        .map(|s| Panel {
            title: s.to_string(),
            series: models
                .iter()
                .filter(|m| m.coordinate_of(*s).is_some())
                .map(|m| Series {
                    name: m.name.clone(),
                    points: rows
                        .iter()
                        .filter(|r| r.glove == crate::Subject::of(m) && r.site == s.as_str())
                        .map(|r| (r.freq_hz, r.magnitude))
                        .collect(),
                    style: palette.style(crate::Subject::of(m).as_str()),
                })
                .collect(),
        })
        .collect();
    log_log_panels(
        "Transmissibility |a_site / a_handle| (model estimate)",
        "frequency (Hz)",
        "transmissibility",
        &panels,
        Shape::Lines,
    )
}

/// The sweep in `format`: one row per glove, site and frequency (CSV at full precision).
pub fn render(
    models: &[Model],
    rows: &[TransmissibilityPoint],
    format: Format,
) -> Result<String, ReportError> {
    Ok(match format {
        Format::Json => json(&serde_json::json!({
            "quantity": "transmissibility T_site = a_site / a_handle (model estimate)",
            "model": models.first().map(|m| m.model_name.clone()),
            "results": rows,
        }))?,
        f => {
            let mut t = Table::new(&[
                ("glove", ""),
                ("site", ""),
                ("freq_hz", "Hz"),
                ("magnitude", "1"),
                ("phase_deg", "deg"),
            ]);
            for r in rows {
                let (freq, mag, ph) = if f == Format::Csv {
                    (
                        format!("{}", r.freq_hz),
                        format!("{:.8e}", r.magnitude),
                        format!("{:.4}", r.phase_deg),
                    )
                } else {
                    (
                        sig(r.freq_hz, 4),
                        sig(r.magnitude, 5),
                        format!("{:.1}", r.phase_deg),
                    )
                };
                t.push(vec![r.glove.to_string(), r.site.clone(), freq, mag, ph]);
            }
            t.render(f)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::plot::tests::{assert_readable, texts};

    #[test]
    fn regression_custom_frequency_list_overprints_tick_labels() {
        let models =
            crate::models::load_models(None, &["bare".into(), "gel-filled".into()]).unwrap();
        let sites = models[0].default_sites().to_vec();
        let rows =
            crate::response::transmissibility(&models, &sites, &[300.0, 400.0, 500.0, 600.0]);
        let svg = fig4_svg(&models, &sites, &rows).unwrap();
        assert_readable(&svg);
        let t = texts(&svg);
        for f in ["300", "400", "500", "600"] {
            assert_eq!(t.iter().filter(|x| x.text == f).count(), sites.len(), "{f}");
        }
        // a site no model has (bare only: no glove-palm) gets no panel
        let palm: Vec<Site> = vec!["glove-palm".parse().unwrap(), sites[0]];
        let rows = crate::response::transmissibility(&models[..1], &palm, &[10.0, 100.0]);
        let svg = fig4_svg(&models[..1], &palm, &rows).unwrap();
        assert!(!texts(&svg).iter().any(|x| x.text == "glove-palm"));
    }
}
