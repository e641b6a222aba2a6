//! Tri-axial replay results: per glove and site, the W_h-weighted value along each handle axis
//! and their vector sum (text, CSV, Markdown, JSON).

use super::replay::{axes_text, handle_a8_line};
use super::{Format, ReportError, Table, json, sig};
use crate::triaxial::TriaxialResult;

/// Table, CSV, Markdown or JSON of a tri-axial replay.
pub fn render(r: &TriaxialResult, format: Format) -> Result<String, ReportError> {
    if format == Format::Json {
        return json(r);
    }
    let csv = format == Format::Csv;
    let mut t = Table::new(&[
        ("glove", ""),
        ("site", ""),
        ("a_w_x", "m/s2"),
        ("a_w_y", "m/s2"),
        ("a_w_z", "m/s2"),
        ("a_hv", "m/s2"),
        ("change_vs_bare", "%"),
        ("a8", "m/s2"),
        ("glove_axes", ""),
    ]);
    // CSV: full precision, empty cells for undefined values; table: rounded, "-".
    let num = |x: f64| {
        if csv { format!("{x:.6e}") } else { sig(x, 4) }
    };
    let none = || if csv { String::new() } else { "-".to_string() };
    for row in &r.results {
        let change = row.change_vs_bare_pct.filter(|c| c.is_finite());
        t.push(vec![
            row.glove.to_string(),
            row.site.to_string(),
            num(row.a_w_xyz[0]),
            num(row.a_w_xyz[1]),
            num(row.a_w_xyz[2]),
            num(row.a_hv),
            change.map_or_else(none, |c| {
                if csv {
                    format!("{c:.6e}")
                } else {
                    format!("{c:+.1}")
                }
            }),
            row.a8
                .map_or_else(none, |a| if csv { format!("{a:.6e}") } else { sig(a, 3) }),
            row.glove_axes.clone(),
        ]);
    }
    if csv {
        return Ok(t.render_csv());
    }
    let s = &r.signal;
    let mut out = format!(
        "signal {}: {} s at {} Hz, three axes\nmodel set {}: x_h {}, y_h {}, z_h {}\nhandle a_hv = {} m/s2",
        s.source,
        sig(s.duration_s, 4),
        s.sample_rate_hz,
        r.model_set,
        r.axis_models[0],
        r.axis_models[1],
        r.axis_models[2],
        sig(s.a_hv, 4),
    );
    if let Some(axes) = axes_text(s) {
        out.push_str(&format!(" ({axes})"));
    }
    out.push('\n');
    out.push_str(&handle_a8_line(s.a_hv, r.daily_hours));
    out.push('\n');
    out.push_str(&t.render(format));
    out.push_str(&format!("\n{}\n", r.note));
    Ok(out)
}
