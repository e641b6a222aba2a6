//! The virtual ISO 10819-style glove test: TR_M and TR_H per glove and glove surface.

use super::{Format, ReportError, Table, json};
use crate::glove_test::{GLOVE_TEST_NOTE, GloveTestResult};

/// Where the glove test's sites are, for every format that has prose.
pub const SITES_NOTE: &str = "Sites are the glove's inner surfaces: palm = z_tp (where the standard's palm adapter sits), fingers = z_tf; the finger rows go beyond the standard, which judges the palm only.";

/// The glove test in `format`: one row per glove, surface and method (exact or simulated).
pub fn render(results: &[GloveTestResult], format: Format) -> Result<String, ReportError> {
    if format == Format::Json {
        return json(&serde_json::json!({ "note": GLOVE_TEST_NOTE, "results": results }));
    }
    let mut out = table(results, true).render(format);
    if format != Format::Csv {
        out.push_str(&format!("\n{GLOVE_TEST_NOTE}\n{SITES_NOTE}\n"));
    }
    Ok(out)
}

/// Glove, surface, TR_M, TR_H and passes; `full`: the command's table (a `method` column, and
/// the finger rows' verdicts in brackets: the standard judges the palm only), else the batch
/// report's short one.
fn table(results: &[GloveTestResult], full: bool) -> Table {
    let mut columns = vec![
        ("glove", ""),
        ("site", ""),
        ("tr_m", "1"),
        ("tr_h", "1"),
        ("passes", ""),
    ];
    if full {
        columns.push(("method", ""));
    }
    let mut t = Table::new(&columns);
    for r in results {
        let pass = match (full && r.site != "palm", r.passes) {
            (false, true) => "yes",
            (false, false) => "no",
            (true, true) => "(yes)",
            (true, false) => "(no)",
        };
        let mut row = vec![
            r.glove.clone(),
            r.site.clone(),
            format!("{:.3}", r.tr_m),
            format!("{:.3}", r.tr_h),
            pass.into(),
        ];
        if full {
            row.push(r.method.clone());
        }
        t.push(row);
    }
    t
}

/// The batch report's short table: glove, surface, TR_M, TR_H, passes (exact values only).
pub fn summary_table(results: &[GloveTestResult]) -> Table {
    table(results, false)
}
