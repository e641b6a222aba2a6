//! Streaming CSV reader.
//!
//! Shape: optional comment lines starting with `#` (anywhere; before the header a line
//! `# sample_rate_hz = 20000` or `# sample_rate_hz: 20000` gives the rate), one header row, then
//! one row per sample. Delimiter `,`, `;` or tab (sniffed from the header). A time column named
//! `time`, `time_s`, `t` (seconds) or `time_ms` (milliseconds), optionally followed by a unit in
//! brackets, or a sample rate from the options or the comment. Every other column is an
//! acceleration channel. Blank lines are skipped.

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use crate::error::{SignalError, SignalWarning};
use crate::stats::{Stats, check_sample_rate};
use crate::{ReadOptions, SignalInfo, SignalReport, SignalSource, choose_channels, frames_fit};

/// Rows read ahead at open to estimate the sample rate from the time column.
const LOOKAHEAD_ROWS: usize = 1024;
/// Relative tolerance on each time step, plus the resolution of the printed times (at most
/// half a period).
pub const CSV_STEP_TOLERANCE: f64 = 0.01;

/// A CSV recording read row by row with a fixed buffer.
pub struct CsvSource {
    path: PathBuf,
    reader: csv::Reader<BufReader<File>>,
    record: csv::ByteRecord,
    info: SignalInfo,
    /// Index of the time field, if any, and its factor to seconds.
    time_col: Option<(usize, f64)>,
    /// Field index of each channel.
    chan_cols: Vec<usize>,
    headers: Vec<String>,
    gain: f64,
    /// Rows read ahead: (line, time, values...) flattened with stride 2 + channels.
    ahead: Vec<f64>,
    ahead_pos: usize,
    period_s: f64,
    prev_time: Option<(f64, f64)>, // (time, quantum)
    first_time: Option<f64>,
    last_time: f64,
    rate_from_time: bool,
    stats: Stats,
    done: bool,
    /// Scratch row [line, time, quantum, values...], allocated once.
    row: Vec<f64>,
}

impl std::fmt::Debug for CsvSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvSource")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

fn time_column(name: &str) -> Option<f64> {
    let mut s = name.trim().to_ascii_lowercase();
    let unit_ms = s.contains("(ms)") || s.contains("[ms]");
    if let Some(i) = s.find(['(', '[']) {
        s.truncate(i);
    }
    match s.trim() {
        "time" | "t" => Some(if unit_ms { 1e-3 } else { 1.0 }),
        "time_s" | "t_s" | "time_sec" | "seconds" => Some(1.0),
        "time_ms" | "t_ms" => Some(1e-3),
        _ => None,
    }
}

/// Resolution of a printed decimal number: 10^(exponent − digits after the point).
fn quantum(text: &[u8]) -> f64 {
    let (mant, exp) = match text.iter().position(|&b| b == b'e' || b == b'E') {
        Some(i) => {
            let e = std::str::from_utf8(&text[i + 1..])
                .ok()
                .and_then(|s| s.parse::<i32>().ok())
                .unwrap_or(0);
            (&text[..i], e)
        }
        None => (text, 0),
    };
    let decimals = match mant.iter().position(|&b| b == b'.') {
        Some(i) => mant[i + 1..].iter().filter(|b| b.is_ascii_digit()).count() as i32,
        None => 0,
    };
    10f64.powi(exp - decimals)
}

fn sniff_delimiter(header: &str) -> u8 {
    let count = |c: char| header.matches(c).count();
    let (comma, semi, tab) = (count(','), count(';'), count('\t'));
    if tab > comma && tab >= semi {
        b'\t'
    } else if semi > comma {
        b';'
    } else {
        b','
    }
}

fn parse_rate_comment(line: &str) -> Option<f64> {
    let body = line.trim_start_matches('#').trim();
    let lower = body.to_ascii_lowercase();
    let rest = lower
        .strip_prefix("sample_rate_hz")
        .or_else(|| lower.strip_prefix("sample rate hz"))
        .or_else(|| lower.strip_prefix("sample_rate"))?;
    let rest = rest.trim_start().strip_prefix(['=', ':'])?.trim();
    let num: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'))
        .collect();
    num.parse::<f64>().ok()
}

impl CsvSource {
    /// Opens `path` as CSV; see [`ReadOptions`] and the module documentation for the shape.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, SignalError> {
        opts.validate()?;
        let name = path.display().to_string();
        let ioe = |e| crate::io_err(path, e);
        let mut file = File::open(path).map_err(ioe)?;

        // Skip a UTF-8 byte-order mark.
        let mut bom = [0u8; 3];
        let n = crate::read_up_to(&mut file, &mut bom).map_err(ioe)?;
        if n == 0 {
            return Err(SignalError::Empty {
                path: path.into(),
                what: "0 bytes".into(),
            });
        }
        let start = if n == 3 && bom == [0xEF, 0xBB, 0xBF] {
            3
        } else {
            0
        };

        // Pre-read the comment lines before the header and the header itself, to find a
        // sample-rate comment and the delimiter.
        file.seek(SeekFrom::Start(start)).map_err(ioe)?;
        let mut comment_rate = None;
        let mut header_line = None;
        {
            let mut br = BufReader::new((&mut file).take(1 << 20));
            let mut raw = Vec::new();
            loop {
                raw.clear();
                match br.read_until(b'\n', &mut raw) {
                    Ok(0) => break,
                    Ok(_) => {}
                    Err(e) => return Err(ioe(e)),
                }
                let line = String::from_utf8_lossy(&raw);
                let t = line.trim();
                if t.is_empty() {
                    continue;
                }
                if t.starts_with('#') {
                    if let Some(r) = parse_rate_comment(t) {
                        comment_rate = Some(r);
                    }
                    continue;
                }
                header_line = Some(t.to_string());
                break;
            }
        }
        let Some(header_line) = header_line else {
            return Err(SignalError::Empty {
                path: path.into(),
                what: "no header row (only comments or blank lines)".into(),
            });
        };
        let delim = sniff_delimiter(&header_line);

        file.seek(SeekFrom::Start(start)).map_err(ioe)?;
        let mut reader = csv::ReaderBuilder::new()
            .delimiter(delim)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .has_headers(true)
            .flexible(false)
            .from_reader(BufReader::with_capacity(1 << 16, file));
        // Header names in UTF-8, or a legacy encoding shown lossily.
        let headers: Vec<String> = match reader.byte_headers() {
            Ok(h) => h
                .iter()
                .map(|s| String::from_utf8_lossy(s).trim().to_string())
                .collect(),
            Err(e) => return Err(csv_err(path, e)),
        };
        if headers.iter().all(|h| h.is_empty()) {
            return Err(SignalError::Empty {
                path: path.into(),
                what: "the header row is empty".into(),
            });
        }
        if let Some(h) = headers.iter().find(|h| h.is_empty()) {
            let _ = h;
            return Err(SignalError::BadCsv {
                path: path.into(),
                line: Some(1),
                detail: "a header cell is empty: every column needs a name".into(),
            });
        }
        if headers.len() == 1 && header_line.parse::<f64>().is_ok() {
            return Err(SignalError::BadCsv {
                path: path.into(),
                line: None,
                detail: format!(
                    "the first row {header_line:?} is a number, not a header row: add a header such as `time_s,z`"
                ),
            });
        }

        let mut time_col = None;
        let mut chan_cols = Vec::new();
        for (i, h) in headers.iter().enumerate() {
            match time_column(h) {
                Some(f) if time_col.is_none() => time_col = Some((i, f)),
                _ => chan_cols.push(i),
            }
        }
        if chan_cols.is_empty() {
            return Err(SignalError::BadCsv {
                path: path.into(),
                line: None,
                detail: "no acceleration column: the header has only a time column".into(),
            });
        }
        let channel_names: Vec<String> = chan_cols.iter().map(|&i| headers[i].clone()).collect();

        let mut notes = Vec::new();
        let unit = opts.units.factor();
        let gain = opts.scale.unwrap_or(1.0) * unit;
        if let Some(s) = opts.scale {
            notes.push(format!("CSV values multiplied by the scale {s}"));
        }
        if unit != 1.0 {
            notes.push("CSV values in g (× 9.80665 m/s²)".into());
        }

        let mut src = CsvSource {
            path: path.into(),
            reader,
            record: csv::ByteRecord::new(),
            info: SignalInfo {
                source: name.clone(),
                sample_rate_hz: 0.0,
                channel_names: channel_names.clone(),
                frames: None,
                drive_channel: 0,
                axes: None,
                axis_factor: opts.axis_factor,
                notes: vec![],
                warnings: vec![],
            },
            time_col,
            chan_cols,
            headers,
            gain,
            ahead: Vec::new(),
            ahead_pos: 0,
            period_s: 0.0,
            prev_time: None,
            first_time: None,
            last_time: 0.0,
            rate_from_time: false,
            stats: Stats::new(&channel_names),
            done: false,
            row: Vec::new(),
        };

        // Read ahead.
        let stride = 3 + src.chan_cols.len();
        let mut row = vec![0.0; stride];
        src.ahead = Vec::with_capacity(LOOKAHEAD_ROWS * stride);
        for _ in 0..LOOKAHEAD_ROWS {
            if !src.next_row(&mut row)? {
                break;
            }
            src.ahead.extend_from_slice(&row);
        }
        src.row = row;
        let rows = src.ahead.len() / stride;
        if rows == 0 {
            return Err(SignalError::Empty {
                path: path.into(),
                what: "a header but no data rows".into(),
            });
        }

        // Time order first: a duplicate row would spoil the rate estimate.
        if time_col.is_some() {
            for r in 1..rows {
                let (tp, t) = (src.ahead[(r - 1) * stride + 1], src.ahead[r * stride + 1]);
                if t <= tp {
                    return Err(SignalError::TimeNotIncreasing {
                        path: path.into(),
                        line: src.ahead[r * stride] as u64,
                        time_s: t,
                        previous_s: tp,
                    });
                }
            }
        }

        // Sample rate.
        let fs = if let Some(fs) = opts.sample_rate_hz {
            notes.push(format!("sample rate {fs} Hz from the options"));
            fs
        } else if let Some(fs) = comment_rate {
            notes.push(format!(
                "sample rate {fs} Hz from the `# sample_rate_hz` comment"
            ));
            fs
        } else if time_col.is_some() {
            if rows < 2 {
                return Err(SignalError::Empty {
                    path: path.into(),
                    what: "a single data row: the sample rate cannot be inferred from one time value (pass --fs, or `sample_rate_hz` in a scenario)".into(),
                });
            }
            let t0 = src.ahead[1];
            let t1 = src.ahead[(rows - 1) * stride + 1];
            let q0 = src.ahead[2].max(src.ahead[(rows - 1) * stride + 2]);
            let span = t1 - t0;
            if span <= 0.0 {
                // Unreachable after the time-order check above (which names the line); kept
                // as a guard rather than a panic.
                return Err(SignalError::BadCsv {
                    path: path.into(),
                    line: None,
                    detail: "the time column does not increase".into(),
                });
            } else {
                let est = (rows - 1) as f64 / span;
                // Snap to a whole number of Hz when that lies within the resolution of the
                // printed times.
                let snapped = est.round();
                let rel_unc = 2.0 * q0 / span + 1e-9;
                src.rate_from_time = true;
                let fs = if snapped > 0.0 && ((est - snapped) / est).abs() <= rel_unc {
                    snapped
                } else {
                    est
                };
                notes.push(format!(
                    "sample rate {fs} Hz from the time column (first {rows} rows)"
                ));
                fs
            }
        } else {
            return Err(SignalError::NoSampleRate { path: path.into() });
        };
        let mut warnings = Vec::new();
        warnings.extend(check_sample_rate(&name, fs)?);
        src.period_s = 1.0 / fs;
        // Check the time steps of the rows read ahead.
        if src.time_col.is_some() {
            let mut prev: Option<(f64, f64)> = None;
            for r in 0..rows {
                let line = src.ahead[r * stride] as u64;
                let t = src.ahead[r * stride + 1];
                let q = src.ahead[r * stride + 2];
                src.check_step(line, prev, t, q)?;
                prev = Some((t, q));
            }
            src.prev_time = prev;
            src.first_time = Some(src.ahead[1]);
            src.last_time = src.ahead[(rows - 1) * stride + 1];
        }
        let (drive, axes) =
            choose_channels(&name, &channel_names, opts.channel.as_deref(), &mut notes)?;
        src.info.sample_rate_hz = fs;
        src.info.drive_channel = drive;
        src.info.axes = axes;
        src.info.notes = notes;
        src.info.warnings = warnings;
        Ok(src)
    }

    fn check_step(
        &self,
        line: u64,
        prev: Option<(f64, f64)>,
        t: f64,
        q: f64,
    ) -> Result<(), SignalError> {
        let Some((tp, qp)) = prev else {
            return Ok(());
        };
        let step = t - tp;
        if step <= 0.0 {
            return Err(SignalError::TimeNotIncreasing {
                path: self.path.clone(),
                line,
                time_s: t,
                previous_s: tp,
            });
        }
        // Two printed times rounded to q and qp differ from the truth by at most
        // max(q, qp) together; capped at half a period so a lost sample is always caught.
        let tol = CSV_STEP_TOLERANCE * self.period_s + q.max(qp).min(0.5 * self.period_s);
        if (step - self.period_s).abs() > tol {
            return Err(SignalError::NonUniform {
                path: self.path.clone(),
                line,
                step_s: step,
                period_s: self.period_s,
                tolerance_s: tol,
            });
        }
        Ok(())
    }

    /// Reads the next data row into `row` = [line, time, time quantum, values (m/s²)...].
    /// Returns false at the end.
    fn next_row(&mut self, row: &mut [f64]) -> Result<bool, SignalError> {
        if self.done {
            return Ok(false);
        }
        match self.reader.read_byte_record(&mut self.record) {
            Ok(true) => {}
            Ok(false) => {
                self.done = true;
                return Ok(false);
            }
            Err(e) => return Err(csv_err(&self.path, e)),
        }
        let line = self.record.position().map(|p| p.line()).unwrap_or(0);
        row[0] = line as f64;
        if let Some((ti, factor)) = self.time_col {
            let text = &self.record[ti];
            let t = parse_cell(&self.path, line, &self.headers[ti], text)?;
            row[1] = t * factor;
            row[2] = quantum(text) * factor;
        }
        for (k, &ci) in self.chan_cols.iter().enumerate() {
            let v = parse_cell(&self.path, line, &self.headers[ci], &self.record[ci])?;
            row[3 + k] = v * self.gain;
        }
        Ok(true)
    }
}

fn parse_cell(path: &Path, line: u64, column: &str, text: &[u8]) -> Result<f64, SignalError> {
    let bad = || SignalError::NotANumber {
        path: path.into(),
        line,
        column: column.into(),
        text: String::from_utf8_lossy(text).into_owned(),
    };
    let s = std::str::from_utf8(text).map_err(|_| bad())?;
    let v: f64 = s.trim().parse().map_err(|_| bad())?;
    if !v.is_finite() {
        return Err(SignalError::NonFinite {
            path: path.into(),
            location: format!("line {line}, column \"{column}\""),
            value: v,
        });
    }
    Ok(v)
}

fn csv_err(path: &Path, e: csv::Error) -> SignalError {
    let line = e.position().map(|p| p.line());
    match e.into_kind() {
        csv::ErrorKind::Io(io) => crate::io_err(path, io),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => SignalError::BadCsv {
            path: path.into(),
            line,
            detail: format!("{len} fields where the header has {expected_len}"),
        },
        csv::ErrorKind::Utf8 { .. } => SignalError::BadCsv {
            path: path.into(),
            line,
            detail: "not UTF-8 text".into(),
        },
        other => SignalError::BadCsv {
            path: path.into(),
            line,
            detail: format!("{other:?}"),
        },
    }
}

impl SignalSource for CsvSource {
    fn info(&self) -> &SignalInfo {
        &self.info
    }

    fn read_frames(&mut self, out: &mut [f64]) -> Result<usize, SignalError> {
        let c = self.chan_cols.len();
        let max = frames_fit(out.len(), c)?;
        let stride = 3 + c;
        let mut n = 0;
        // Rows read ahead at open (time steps already checked).
        while n < max && self.ahead_pos < self.ahead.len() {
            let r = &self.ahead[self.ahead_pos..self.ahead_pos + stride];
            for k in 0..c {
                out[n * c + k] = r[3 + k];
                self.stats.push(k, r[3 + k]);
            }
            self.ahead_pos += stride;
            n += 1;
            self.stats.frames += 1;
        }
        if self.ahead_pos >= self.ahead.len() && !self.ahead.is_empty() {
            // Free the look-ahead buffer once it is drained.
            self.ahead = Vec::new();
            self.ahead_pos = 0;
        }
        let mut row = std::mem::take(&mut self.row);
        let res = self.stream_rows(&mut row, out, n, max);
        self.row = row;
        res
    }

    fn finish(&mut self) -> SignalReport {
        let mut warnings = self.info.warnings.clone();
        if self.rate_from_time
            && let Some(t0) = self.first_time
            && self.stats.frames > LOOKAHEAD_ROWS as u64
        {
            let overall = (self.stats.frames - 1) as f64 / (self.last_time - t0);
            let nominal = self.info.sample_rate_hz;
            if ((overall - nominal) / nominal).abs() > 1e-3 {
                warnings.push(SignalWarning::SampleRateDrift {
                    nominal_hz: nominal,
                    overall_hz: overall,
                });
            }
        }
        self.stats.report(self.info.sample_rate_hz, warnings)
    }
}

impl CsvSource {
    /// Reads rows straight from the file into `out[n * c ..]` until `max` frames.
    fn stream_rows(
        &mut self,
        row: &mut [f64],
        out: &mut [f64],
        mut n: usize,
        max: usize,
    ) -> Result<usize, SignalError> {
        let c = self.chan_cols.len();
        while n < max {
            if !self.next_row(row)? {
                break;
            }
            self.accept(row, &mut out[n * c..(n + 1) * c])?;
            n += 1;
        }
        Ok(n)
    }

    fn accept(&mut self, r: &[f64], out: &mut [f64]) -> Result<(), SignalError> {
        if self.time_col.is_some() {
            let (line, t, q) = (r[0] as u64, r[1], r[2]);
            self.check_step(line, self.prev_time, t, q)?;
            self.prev_time = Some((t, q));
            self.last_time = t;
        }
        for (k, o) in out.iter_mut().enumerate() {
            *o = r[3 + k];
            self.stats.push(k, *o);
        }
        self.stats.frames += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::testutil::*;
    use crate::{ReadOptions, SignalError, SignalWarning, Units, open, read_file};

    fn rd(text: &str) -> Result<crate::Signal, SignalError> {
        let d = tempfile::tempdir().unwrap();
        let p = file(d.path(), "a.csv", text);
        read_file(&p, &ReadOptions::default())
    }

    #[test]
    fn time_column_and_one_axis() {
        let text = csv_text(20_000.0, &["z"], 3000, |i, _| (i as f64 * 0.01).sin());
        let sig = rd(&text).unwrap();
        assert_eq!(sig.info.sample_rate_hz, 20_000.0, "{:?}", sig.info.notes);
        assert_eq!(sig.info.channel_names, vec!["z"]);
        assert_eq!(sig.info.axes, None);
        assert_eq!(sig.frames(), 3000);
        for (i, &x) in sig.data.iter().enumerate() {
            assert_eq!(x, (i as f64 * 0.01).sin());
        }
        assert!(sig.report.warnings.is_empty(), "{:?}", sig.report.warnings);
    }

    #[test]
    fn three_axes_recognised_in_several_spellings() {
        for names in [
            ["x", "y", "z"],
            ["acc_x", "acc_y", "acc_z"],
            ["ax", "ay", "az"],
            ["X [m/s2]", "Y [m/s2]", "Z [m/s2]"],
        ] {
            let text = csv_text(10_000.0, &names, 10, |i, c| (i * 3 + c) as f64);
            let sig = rd(&text).unwrap();
            assert_eq!(sig.info.axes, Some([0, 1, 2]), "{names:?}");
            assert_eq!(sig.info.drive_channel, 2);
            assert_eq!(
                sig.drive(),
                (0..10).map(|i| (i * 3 + 2) as f64).collect::<Vec<_>>()
            );
        }
        // Axes in another order, plus an extra column.
        let text = csv_text(10_000.0, &["z", "force", "x", "y"], 5, |_, c| c as f64);
        let sig = rd(&text).unwrap();
        assert_eq!(sig.info.axes, Some([2, 3, 0]));
        assert_eq!(sig.info.drive_channel, 0);
    }

    #[test]
    fn sample_rate_from_options_or_comment() {
        let d = tempfile::tempdir().unwrap();
        let p = file(d.path(), "n.csv", "z\n1\n2\n3\n");
        let e = open(&p, &ReadOptions::default()).err().unwrap();
        assert!(matches!(e, SignalError::NoSampleRate { .. }));
        assert!(e.to_string().contains("--fs"), "{e}");
        let o = ReadOptions {
            sample_rate_hz: Some(12_800.0),
            ..ReadOptions::default()
        };
        let sig = read_file(&p, &o).unwrap();
        assert_eq!(sig.info.sample_rate_hz, 12_800.0);
        assert_eq!(sig.data, vec![1.0, 2.0, 3.0]);
        let p = file(
            d.path(),
            "c.csv",
            "# logger XYZ\n# sample_rate_hz = 25600\nz\n1\n",
        );
        let sig = read_file(&p, &ReadOptions::default()).unwrap();
        assert_eq!(sig.info.sample_rate_hz, 25_600.0);
    }

    #[test]
    fn units_g_scale_comments_blank_lines_crlf_bom_semicolons() {
        let text = "\u{feff}# recorded 2024\r\ntime ; z\r\n0 ; 1\r\n\r\n# pause marker\r\n0.0001 ; 2\r\n0.0002 ; -0.5\r\n\r\n";
        let d = tempfile::tempdir().unwrap();
        let p = file(d.path(), "g.csv", text);
        let o = ReadOptions {
            units: Units::StandardGravity,
            ..ReadOptions::default()
        };
        let sig = read_file(&p, &o).unwrap();
        assert_eq!(sig.info.sample_rate_hz, 10_000.0);
        assert_eq!(sig.data, vec![9.80665, 2.0 * 9.80665, -0.5 * 9.80665]);
        // time_ms and tabs.
        let sig = rd("time_ms\tz\n0\t1\n0.05\t2\n0.1\t3\n").unwrap();
        assert_eq!(sig.info.sample_rate_hz, 20_000.0);
    }

    #[test]
    fn rounded_fixed_decimal_times_are_accepted() {
        // 48 kHz printed with 5 decimals: steps of 2e-5 or 3e-5 s around 2.083e-5 s.
        let mut s = String::from("t,z\n");
        for i in 0..5000 {
            s.push_str(&format!("{:.5},{}\n", i as f64 / 48_000.0, i % 7));
        }
        let sig = rd(&s).unwrap();
        assert!(
            (sig.info.sample_rate_hz - 48_000.0).abs() < 50.0,
            "{}",
            sig.info.sample_rate_hz
        );
        assert_eq!(sig.frames(), 5000);
    }

    #[test]
    fn bad_cells_name_line_and_column() {
        let e = rd("time,z\n0,1\n0.0001,abc\n").err().unwrap();
        assert!(
            matches!(&e, SignalError::NotANumber { line: 3, column, .. } if column == "z"),
            "{e}"
        );
        let e = rd("time,z\n0,1\n0.0001,2\n0.0002,NaN\n").err().unwrap();
        assert!(matches!(e, SignalError::NonFinite { .. }));
        assert!(e.to_string().contains("line 4, column \"z\""), "{e}");
        // Comments and blank lines count as lines, as in an editor.
        let e = rd("# c\n\ntime,z\n# c\n0,1\n0.0001,x\n").err().unwrap();
        assert!(matches!(e, SignalError::NotANumber { line: 6, .. }), "{e}");
        let e = rd("time,z\n0,1\n0.0001,\n").err().unwrap();
        assert!(matches!(e, SignalError::NotANumber { line: 3, .. }), "{e}");
        let e = rd("time,z\n0,1\n0.0001,2,3\n").err().unwrap();
        assert!(
            matches!(e, SignalError::BadCsv { line: Some(3), .. }),
            "{e}"
        );
    }

    #[test]
    fn time_checks_name_the_line() {
        let e = rd("time,z\n0,1\n0.0001,1\n0.0001,1\n").err().unwrap();
        assert!(
            matches!(e, SignalError::TimeNotIncreasing { line: 4, .. }),
            "{e}"
        );
        // A lost sample after the look-ahead window (line 2002 = row 2000).
        let mut s = String::from("time_s,z\n");
        for i in 0..3000usize {
            let k = if i >= 2000 { i + 1 } else { i };
            s.push_str(&format!("{},0\n", k as f64 / 20_000.0));
        }
        let e = rd(&s).err().unwrap();
        assert!(
            matches!(e, SignalError::NonUniform { line: 2002, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("lost samples"), "{e}");
        // 20 % jitter on one row.
        let e = rd("time,z\n0.00000,1\n0.00010,1\n0.00022,1\n0.00030,1\n")
            .err()
            .unwrap();
        assert!(matches!(e, SignalError::NonUniform { line: 4, .. }), "{e}");
    }

    #[test]
    fn structure_errors() {
        assert!(matches!(rd("").err().unwrap(), SignalError::Empty { .. }));
        assert!(matches!(
            rd("# only\n\n").err().unwrap(),
            SignalError::Empty { .. }
        ));
        assert!(matches!(
            rd("time,z\n").err().unwrap(),
            SignalError::Empty { .. }
        ));
        assert!(matches!(
            rd("time\n0\n1\n").err().unwrap(),
            SignalError::BadCsv { .. }
        ));
        assert!(matches!(
            rd("1.5\n2.5\n").err().unwrap(),
            SignalError::BadCsv { .. }
        ));
        let e = rd("time,z\n0,1\n").err().unwrap();
        assert!(e.to_string().contains("single data row"), "{e}");
    }

    #[test]
    fn drift_beyond_look_ahead_is_a_warning() {
        let mut s = String::from("time_s,z\n");
        let mut t = 0.0;
        for i in 0..20_000 {
            s.push_str(&format!("{t},{}\n", i % 3));
            t += if i < 1024 { 1e-4 } else { 1.005e-4 };
        }
        let sig = rd(&s).unwrap();
        assert!(
            sig.report
                .warnings
                .iter()
                .any(|w| matches!(w, SignalWarning::SampleRateDrift { .. })),
            "{:?}",
            sig.report.warnings
        );
    }
}
