//! Output formats: aligned tables for people, CSV and JSON for programs, and atomic files.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// How a command prints its results.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned columns with units in the header, for people.
    Table,
    /// Comma-separated values with a header row.
    Csv,
    /// JSON, one document.
    Json,
    /// A Markdown table.
    Markdown,
}

/// A table of strings: a header row (with units) and data rows.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column headers, as CSV names (`freq_hz`) — the table format shows `units` too.
    pub columns: Vec<String>,
    /// Units per column for the table format (empty for none).
    pub units: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these (column, unit) pairs.
    pub fn new(columns: &[(&str, &str)]) -> Table {
        Table {
            columns: columns.iter().map(|c| c.0.to_string()).collect(),
            units: columns.iter().map(|c| c.1.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }

    /// Column names with their units in `open`…`close`, where they have one.
    fn headers(&self, open: char, close: char) -> Vec<String> {
        self.columns
            .iter()
            .zip(self.units.iter().chain(std::iter::repeat(&String::new())))
            .map(|(c, u)| {
                if u.is_empty() {
                    c.clone()
                } else {
                    format!("{c} {open}{u}{close}")
                }
            })
            .collect()
    }

    /// Aligned columns: text left, numbers right; units in brackets after the names.
    pub fn render_text(&self) -> String {
        let head = self.headers('[', ']');
        let n = head.len();
        let mut width: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
        for r in &self.rows {
            for (i, c) in r.iter().enumerate().take(n) {
                width[i] = width[i].max(c.chars().count());
            }
        }
        let numeric: Vec<bool> = (0..n)
            .map(|i| {
                self.rows.iter().all(|r| {
                    r.get(i).is_none_or(|c| {
                        c.is_empty()
                            || c == "-"
                            || c.trim_start_matches(['+', '-'])
                                .chars()
                                .next()
                                .is_some_and(|ch| ch.is_ascii_digit())
                    })
                })
            })
            .collect();
        let mut out = String::new();
        let line = |cells: &[String], out: &mut String| {
            let mut parts = Vec::with_capacity(n);
            for i in 0..n {
                let c = cells.get(i).map(String::as_str).unwrap_or("");
                let pad = width[i].saturating_sub(c.chars().count());
                parts.push(if numeric[i] {
                    format!("{}{c}", " ".repeat(pad))
                } else {
                    format!("{c}{}", " ".repeat(pad))
                });
            }
            out.push_str(parts.join("  ").trim_end());
            out.push('\n');
        };
        line(&head, &mut out);
        let rule: Vec<String> = width.iter().map(|w| "-".repeat(*w)).collect();
        out.push_str(&rule.join("  "));
        out.push('\n');
        for r in &self.rows {
            line(r, &mut out);
        }
        out
    }

    /// CSV with the plain column names as header.
    pub fn render_csv(&self) -> String {
        let mut out = String::new();
        out.push_str(
            &self
                .columns
                .iter()
                .map(|c| csv_cell(c))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
        for r in &self.rows {
            out.push_str(&r.iter().map(|c| csv_cell(c)).collect::<Vec<_>>().join(","));
            out.push('\n');
        }
        out
    }

    /// A Markdown pipe table, units in the header.
    pub fn render_markdown(&self) -> String {
        let head = self.headers('(', ')');
        let mut out = format!(
            "| {} |\n|{}|\n",
            head.join(" | "),
            vec!["---"; head.len()].join("|")
        );
        for r in &self.rows {
            out.push_str(&format!("| {} |\n", r.join(" | ")));
        }
        out
    }

    /// Renders in `format` (JSON is the caller's: it has the typed results).
    pub fn render(&self, format: Format) -> String {
        match format {
            Format::Csv => self.render_csv(),
            Format::Markdown => self.render_markdown(),
            Format::Table | Format::Json => self.render_text(),
        }
    }
}

fn csv_cell(c: &str) -> String {
    if c.contains([',', '"', '\n']) {
        format!("\"{}\"", c.replace('"', "\"\""))
    } else {
        c.to_string()
    }
}

/// A number with `sig` significant digits, plain notation where readable.
pub fn sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "-".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), x);
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{x:.decimals$}")
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename, so
/// an interrupted run never leaves a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| -> Result<()> {
        let mut f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move the result into {}", path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Prints `text` to stdout; a closed pipe (`| head`) is not an error.
pub fn print(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("cannot write to standard output"),
    }
}

/// Serialises `value` as pretty JSON with a trailing newline.
pub fn json<T: serde::Serialize>(value: &T) -> Result<String> {
    let mut s =
        serde_json::to_string_pretty(value).context("cannot serialise the results as JSON")?;
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_aligns_and_csv_quotes() {
        let mut t = Table::new(&[("glove", ""), ("freq_hz", "Hz")]);
        t.push(vec!["bare".into(), "12".into()]);
        t.push(vec!["a,b".into(), "1250".into()]);
        let text = t.render_text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "glove  freq_hz [Hz]");
        assert_eq!(lines[2], "bare             12");
        assert_eq!(t.render_csv(), "glove,freq_hz\nbare,12\n\"a,b\",1250\n");
    }

    #[test]
    fn sig_digits() {
        assert_eq!(sig(1.23456, 4), "1.235");
        assert_eq!(sig(0.000123456, 3), "0.000123");
        assert_eq!(sig(0.0000123456, 3), "1.23e-5");
        assert_eq!(sig(144.6389, 5), "144.64");
        assert_eq!(sig(0.0, 3), "0");
    }

    #[test]
    fn atomic_write_replaces_whole_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
