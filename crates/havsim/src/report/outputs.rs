//! The files a batch writes, as a registry: each [`BatchOutput`] adds its files to an
//! [`OutputFiles`] set, and [`registry`] lists them in writing order. A new batch output (the
//! HTML report, a spreadsheet) is one `impl BatchOutput` added to [`registry`]; the command
//! line writes whatever the set holds, atomically, into the output folder.

use std::collections::HashSet;

use havsim_model::{Model, Site};

use super::plot::{Panel, Series, grouped_bars, log_log_panels};
use super::{Format, ReportError, md_text};
use crate::batch::BatchResult;
use crate::glove_test::{GLOVE_TEST_NOTE, GloveTestResult, glove_test};
use crate::response::{default_sweep, transmissibility};

/// What a batch's outputs are made from: the result, its models, and the derived results every
/// output shares (computed once here, not by each output).
#[derive(Debug)]
pub struct BatchReport<'a> {
    /// The batch's results.
    pub result: &'a BatchResult,
    /// The models it ran (bare and gloves), in the result's glove order.
    pub models: &'a [Model],
    /// The virtual glove test of the gloved models (exact, frequency domain), or why not.
    pub glove_test: Result<Vec<GloveTestResult>, String>,
    /// The per-tool plot file names: (spectra, bars), in tool order, unique in the set.
    pub tool_plots: Vec<(String, String)>,
}

/// Fixed file names of a batch's output set (per-tool plots come on top, named by tool).
pub const FIXED_NAMES: [&str; 6] = [
    "results.csv",
    "results.json",
    "day.csv",
    "transmissibility.svg",
    "report.md",
    "report.html",
];

impl<'a> BatchReport<'a> {
    /// Derives what the outputs share. A glove test that cannot run (no gloved model) is kept as
    /// its reason; the outputs that show the test say so or leave it out.
    pub fn new(result: &'a BatchResult, models: &'a [Model]) -> BatchReport<'a> {
        let mut names = OutputFiles::default();
        for n in FIXED_NAMES {
            names.taken.insert(n.to_string());
        }
        let tool_plots = result
            .tools
            .iter()
            .enumerate()
            .map(|(i, tool)| {
                let s = match super::batch::slug(&tool.tool) {
                    s if s.is_empty() => format!("tool-{}", i + 1),
                    s => s,
                };
                (
                    names.unique_name(&format!("spectra-{s}"), "svg"),
                    names.unique_name(&format!("bars-{s}"), "svg"),
                )
            })
            .collect();
        BatchReport {
            result,
            models,
            glove_test: glove_test(models).map_err(|e| e.to_string()),
            tool_plots,
        }
    }
}

/// One file of an output set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFile {
    /// A plain file name (no folders).
    pub name: String,
    /// Its content.
    pub bytes: Vec<u8>,
}

/// An output set being assembled: files in writing order, names unique without regard to case
/// (so they never collide on case-insensitive file systems either).
#[derive(Debug, Default)]
pub struct OutputFiles {
    files: Vec<OutputFile>,
    taken: HashSet<String>,
}

impl OutputFiles {
    /// A name `STEM.EXT` not used yet in this set: `STEM-2.EXT`, `STEM-3.EXT`… on a collision.
    pub fn unique_name(&mut self, stem: &str, ext: &str) -> String {
        let mut name = format!("{stem}.{ext}");
        let mut n = 2;
        while self.taken.contains(&name.to_lowercase()) {
            name = format!("{stem}-{n}.{ext}");
            n += 1;
        }
        self.taken.insert(name.to_lowercase());
        name
    }

    /// Adds a file.
    pub fn put(&mut self, name: &str, text: String) {
        self.taken.insert(name.to_lowercase());
        self.files.push(OutputFile {
            name: name.to_string(),
            bytes: text.into_bytes(),
        });
    }

    /// The content of the file `name` already in the set (e.g. a plot to embed), if any.
    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.files
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.bytes.as_slice())
    }

    /// The names of the files in the set, in writing order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|f| f.name.as_str())
    }

    /// The files, in writing order.
    pub fn into_files(self) -> Vec<OutputFile> {
        self.files
    }
}

/// One kind of batch output: one or more files.
pub trait BatchOutput {
    /// What it is, for documentation and errors (e.g. `results.csv`, `per-tool plots`).
    fn name(&self) -> &'static str;
    /// Adds this output's files to `files`.
    fn write(&self, report: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError>;
}

/// Every batch output, in writing order.
pub fn registry() -> Vec<Box<dyn BatchOutput>> {
    vec![
        Box::new(ResultsCsv),
        Box::new(ResultsJson),
        Box::new(DayCsv),
        Box::new(TransmissibilityPlot),
        Box::new(ToolPlots),
        Box::new(MarkdownReport),
        Box::new(HtmlReport),
    ]
}

/// All files of a batch's output set, from every output in [`registry`].
pub fn batch_outputs(report: &BatchReport) -> Result<Vec<OutputFile>, ReportError> {
    let mut files = OutputFiles::default();
    for output in registry() {
        output.write(report, &mut files)?;
    }
    Ok(files.into_files())
}

/// `results.csv`: every tool × glove × site row at full precision.
pub struct ResultsCsv;
impl BatchOutput for ResultsCsv {
    fn name(&self) -> &'static str {
        "results.csv"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        files.put("results.csv", super::batch::render(r.result, Format::Csv)?);
        Ok(())
    }
}

/// `results.json`: the whole typed result.
pub struct ResultsJson;
impl BatchOutput for ResultsJson {
    fn name(&self) -> &'static str {
        "results.json"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        files.put(
            "results.json",
            super::batch::render(r.result, Format::Json)?,
        );
        Ok(())
    }
}

/// `day.csv`: the day's A(8) per glove and site.
pub struct DayCsv;
impl BatchOutput for DayCsv {
    fn name(&self) -> &'static str {
        "day.csv"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        files.put(
            "day.csv",
            super::batch::day_table(r.result, true).render_csv(),
        );
        Ok(())
    }
}

/// `transmissibility.svg`: the seed paper's Fig. 4 for the scenario's gloves.
pub struct TransmissibilityPlot;
impl BatchOutput for TransmissibilityPlot {
    fn name(&self) -> &'static str {
        "transmissibility.svg"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        let sites: Vec<Site> = r
            .models
            .first()
            .map(|m| m.default_sites().to_vec())
            .unwrap_or_default();
        let pts = transmissibility(r.models, &sites, &default_sweep());
        files.put(
            "transmissibility.svg",
            super::response::fig4_svg(r.models, &sites, &pts)?,
        );
        Ok(())
    }
}

/// Per tool: `spectra-TOOL.svg` (one-third-octave spectra per site) and `bars-TOOL.svg`
/// (a_w per site and glove).
pub struct ToolPlots;
impl BatchOutput for ToolPlots {
    fn name(&self) -> &'static str {
        "per-tool plots"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        for (tool, (spectra_name, bars_name)) in r.result.tools.iter().zip(&r.tool_plots) {
            let site_names = super::distinct(tool.results.iter().map(|row| &row.site));
            let spectra: Vec<Panel> = site_names
                .iter()
                .map(|site| Panel {
                    title: site.to_string(),
                    series: tool
                        .results
                        .iter()
                        .filter(|row| &row.site == site)
                        .map(|row| Series {
                            name: row.glove.to_string(),
                            points: row
                                .detail
                                .bands
                                .iter()
                                .map(|b| (b.nominal_hz, b.rms))
                                .collect(),
                        })
                        .collect(),
                })
                .collect();
            files.put(
                spectra_name,
                log_log_panels(
                    &format!("{}: one-third-octave spectra", tool.tool),
                    "band (Hz)",
                    "r.m.s. (m/s^2)",
                    &spectra,
                )?,
            );
            let series: Vec<(String, Vec<f64>)> = r
                .result
                .gloves
                .iter()
                .map(|g| {
                    let values = site_names
                        .iter()
                        .map(|site| {
                            tool.results
                                .iter()
                                .find(|x| x.glove.as_str() == g && &x.site == site)
                                .map_or(f64::NAN, |x| x.a_w_rms)
                        })
                        .collect();
                    (g.clone(), values)
                })
                .collect();
            files.put(
                bars_name,
                grouped_bars(
                    &format!(
                        "{}: W_h-weighted r.m.s. per site (model estimate)",
                        tool.tool
                    ),
                    "a_w (m/s^2)",
                    &site_names.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
                    &series,
                )?,
            );
        }
        Ok(())
    }
}

/// `report.md`: the summary, the glove test and the plots, for researchers.
pub struct MarkdownReport;
impl BatchOutput for MarkdownReport {
    fn name(&self) -> &'static str {
        "report.md"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        let mut md = super::batch::render(r.result, Format::Markdown)?;
        match &r.glove_test {
            Ok(tests) => md.push_str(&format!(
                "\n## Virtual ISO 10819-style glove test\n\nAt the glove's inner surfaces: palm = z_tp (the standard's palm adapter), fingers = z_tf (beyond the standard).\n\n{}\n{}\n",
                super::glove_test::summary_table(tests).render_markdown(),
                GLOVE_TEST_NOTE
            )),
            // a bare-only scenario has nothing to test; any other failure is said, not dropped
            Err(e) if r.models.iter().any(|m| m.glove.is_some()) => md.push_str(&format!(
                "\n## Virtual ISO 10819-style glove test\n\nNot run: {}\n",
                md_text(e)
            )),
            Err(_) => {}
        }
        md.push_str("\n## Plots\n\n![transmissibility](transmissibility.svg)\n\n");
        for (tool, (spectra_name, bars_name)) in r.result.tools.iter().zip(&r.tool_plots) {
            md.push_str(&format!(
                "### {}\n\n![a_w per site]({bars_name})\n\n![spectra]({spectra_name})\n\n",
                md_text(&tool.tool)
            ));
        }
        files.put("report.md", md);
        Ok(())
    }
}

/// `report.html`: one self-contained, printable file for the people who file the assessment
/// (verdict first, then per tool, the glove test, method and provenance), the plots already in
/// the set embedded inline.
pub struct HtmlReport;
impl BatchOutput for HtmlReport {
    fn name(&self) -> &'static str {
        "report.html"
    }
    fn write(&self, r: &BatchReport, files: &mut OutputFiles) -> Result<(), ReportError> {
        let html = super::html::batch_html(r, files);
        files.put("report.html", html);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unique_names_ignore_case_and_number_collisions() {
        let mut f = OutputFiles::default();
        f.put("Bars-a.svg", String::new());
        assert_eq!(f.unique_name("bars-a", "svg"), "bars-a-2.svg");
        assert_eq!(f.unique_name("bars-a", "svg"), "bars-a-3.svg");
        assert_eq!(f.unique_name("bars-b", "svg"), "bars-b.svg");
    }

    #[test]
    fn regression_plot_names_collide() {
        let mut o = OutputFiles::default();
        let a = o.unique_name("spectra-angle-grinder", "svg");
        let b = o.unique_name("spectra-angle-grinder", "svg");
        let c = o.unique_name("SPECTRA-angle-grinder", "svg");
        assert_eq!(a, "spectra-angle-grinder.svg");
        assert_eq!(b, "spectra-angle-grinder-2.svg");
        assert_eq!(c, "SPECTRA-angle-grinder-3.svg");
    }

    #[test]
    fn registry_names_are_distinct() {
        let names: HashSet<&str> = registry().iter().map(|o| o.name()).collect();
        assert_eq!(names.len(), registry().len());
    }
}
