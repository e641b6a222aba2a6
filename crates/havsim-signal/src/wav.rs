//! Streaming WAV reader (hound): PCM 8/16/24/32-bit integer and 32-bit float, any channel
//! count, WAVEFORMATEX and WAVE_FORMAT_EXTENSIBLE headers.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use hound::{SampleFormat, WavReader};

use crate::error::{SignalError, SignalWarning};
use crate::stats::{Stats, check_sample_rate};
use crate::{ReadOptions, SignalInfo, SignalReport, SignalSource, choose_channels, frames_fit};

/// A WAV recording read frame by frame with a fixed-size buffer.
///
/// Integer samples are normalised to [−1, 1) (divided by 2^(bits−1)) and multiplied by the
/// scale (acceleration at full scale) times the unit factor; float samples are taken in the
/// chosen units. Channel names: 3 channels are `x`, `y`, `z` by convention; otherwise `ch1` ...
/// (`z` for mono).
pub struct WavSource {
    path: PathBuf,
    reader: WavReader<BufReader<File>>,
    info: SignalInfo,
    float: bool,
    /// m/s² per integer code (or per float unit).
    gain: f64,
    /// Positive and negative full-scale codes (integer input).
    rail_hi: i32,
    rail_lo: i32,
    channels: usize,
    total_frames: u64,
    stats: Stats,
}

impl std::fmt::Debug for WavSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WavSource")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

fn hound_err(path: &Path, e: hound::Error) -> SignalError {
    match e {
        hound::Error::IoError(io) if is_eof(&io) => SignalError::BadWav {
            path: path.into(),
            detail: "the header is cut short (file truncated?)".into(),
        },
        hound::Error::IoError(io) => crate::io_err(path, io),
        hound::Error::FormatError(m) => SignalError::BadWav {
            path: path.into(),
            detail: m.to_string(),
        },
        hound::Error::Unsupported | hound::Error::TooWide => SignalError::UnsupportedWav {
            path: path.into(),
            detail: "a compressed or vendor-specific format tag, or samples wider than 32 bits"
                .into(),
        },
        other => SignalError::BadWav {
            path: path.into(),
            detail: other.to_string(),
        },
    }
}

impl WavSource {
    /// Opens `path` as a WAV file; see [`ReadOptions`] for channel, units and scale.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, SignalError> {
        opts.validate()?;
        let name = path.display().to_string();
        // Walk the RIFF chunks once to learn the container size (bytes per sample), which
        // hound does not expose; hound then parses and validates the header itself.
        let bytes = container_bytes(path)?;
        let reader = WavReader::open(path).map_err(|e| hound_err(path, e))?;
        let spec = reader.spec();
        let bits = spec.bits_per_sample;
        let float = match spec.sample_format {
            SampleFormat::Float => {
                if (bytes, bits) != (4, 32) {
                    return Err(SignalError::UnsupportedWav {
                        path: path.into(),
                        detail: format!("{bits}-bit float samples (only 32-bit float is read)"),
                    });
                }
                true
            }
            SampleFormat::Int => {
                if !matches!(
                    (bytes, bits),
                    (1, 8) | (2, 16) | (3, 24) | (4, 24) | (4, 32)
                ) {
                    return Err(SignalError::UnsupportedWav {
                        path: path.into(),
                        detail: format!(
                            "{bits} valid bits in {bytes}-byte containers (8, 16, 24 and 32-bit PCM are read)"
                        ),
                    });
                }
                false
            }
        };
        let channels = spec.channels as usize;
        let fs = spec.sample_rate as f64;
        let mut warnings: Vec<SignalWarning> = Vec::new();
        warnings.extend(check_sample_rate(&name, fs)?);
        let total_frames = reader.duration() as u64;
        if total_frames == 0 {
            return Err(SignalError::Empty {
                path: path.into(),
                what: "the WAV data chunk holds no samples (recording not finalised?)".into(),
            });
        }

        let mut notes = Vec::new();
        let unit = opts.units.factor();
        let gain = if float {
            let s = opts.scale.unwrap_or(1.0);
            if opts.scale.is_some() {
                notes.push(format!(
                    "32-bit float samples multiplied by the scale {s} (full scale 1.0)"
                ));
            }
            if unit != 1.0 {
                notes.push("32-bit float samples in g (× 9.80665 m/s²)".into());
            }
            s * unit
        } else {
            let Some(s) = opts.scale else {
                return Err(SignalError::MissingScale {
                    path: path.into(),
                    bits,
                });
            };
            notes.push(format!(
                "{bits}-bit integer samples: full scale = {s} {}",
                if unit == 1.0 { "m/s²" } else { "g" }
            ));
            s * unit / 2f64.powi(bits as i32 - 1)
        };
        let channel_names: Vec<String> = match channels {
            1 => vec!["z".into()],
            3 => {
                notes.push(
                    "3-channel WAV: channels taken as x, y, z (in that order) by convention".into(),
                );
                vec!["x".into(), "y".into(), "z".into()]
            }
            n => (1..=n).map(|i| format!("ch{i}")).collect(),
        };
        let (drive_channel, axes) =
            choose_channels(&name, &channel_names, opts.channel.as_deref(), &mut notes)?;
        let stats = Stats::new(&channel_names);
        let info = SignalInfo {
            source: name,
            sample_rate_hz: fs,
            channel_names,
            frames: Some(total_frames),
            drive_channel,
            axes,
            axis_factor: opts.axis_factor,
            notes,
            warnings,
        };
        Ok(WavSource {
            path: path.into(),
            reader,
            info,
            float,
            gain,
            rail_hi: if float {
                0
            } else {
                ((1i64 << (bits - 1)) - 1) as i32
            },
            rail_lo: if float {
                0
            } else {
                (-(1i64 << (bits - 1))) as i32
            },
            channels,
            total_frames,
            stats,
        })
    }

    fn sample_error(&self, frame: u64, ch: usize, e: hound::Error) -> SignalError {
        match e {
            hound::Error::IoError(io) if is_eof(&io) => SignalError::Truncated {
                path: self.path.clone(),
                frame,
                time_s: frame as f64 / self.info.sample_rate_hz,
                expected_frames: self.total_frames,
            },
            hound::Error::IoError(io) => crate::io_err(&self.path, io),
            other => SignalError::BadWav {
                path: self.path.clone(),
                detail: format!(
                    "sample frame {frame}, channel \"{}\": {other}",
                    self.info.channel_names[ch]
                ),
            },
        }
    }
}

impl SignalSource for WavSource {
    fn info(&self) -> &SignalInfo {
        &self.info
    }

    fn read_frames(&mut self, out: &mut [f64]) -> Result<usize, SignalError> {
        let c = self.channels;
        let max = frames_fit(out.len(), c)?;
        let left = self.total_frames - self.stats.frames;
        let n = (max as u64).min(left) as usize;
        let start = self.stats.frames;
        for f in 0..n {
            let frame = start + f as u64;
            for ch in 0..c {
                let x = if self.float {
                    let v = match self.reader.samples::<f32>().next() {
                        Some(Ok(v)) => v,
                        Some(Err(e)) => return Err(self.sample_error(frame, ch, e)),
                        None => return Err(self.sample_error(frame, ch, eof())),
                    };
                    if !v.is_finite() {
                        return Err(SignalError::NonFinite {
                            path: self.path.clone(),
                            location: format!(
                                "sample frame {frame} (t = {:.6} s), channel \"{}\"",
                                frame as f64 / self.info.sample_rate_hz,
                                self.info.channel_names[ch]
                            ),
                            value: v as f64,
                        });
                    }
                    v as f64 * self.gain
                } else {
                    let v = match self.reader.samples::<i32>().next() {
                        Some(Ok(v)) => v,
                        Some(Err(e)) => return Err(self.sample_error(frame, ch, e)),
                        None => return Err(self.sample_error(frame, ch, eof())),
                    };
                    let rail = if v >= self.rail_hi {
                        1
                    } else if v <= self.rail_lo {
                        -1
                    } else {
                        0
                    };
                    self.stats.rail(ch, rail);
                    v as f64 * self.gain
                };
                out[f * c + ch] = x;
                self.stats.push(ch, x);
            }
            // Count the frame only once it is complete.
            self.stats.frames += 1;
        }
        Ok(n)
    }

    fn finish(&mut self) -> SignalReport {
        self.stats
            .report(self.info.sample_rate_hz, self.info.warnings.clone())
    }
}

/// hound reports a short read as `ErrorKind::Other` "Failed to read enough bytes.".
fn is_eof(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::UnexpectedEof
        || (e.kind() == std::io::ErrorKind::Other && e.to_string().contains("read enough bytes"))
}

fn eof() -> hound::Error {
    hound::Error::IoError(std::io::Error::from(std::io::ErrorKind::UnexpectedEof))
}

/// Bytes per sample (block_align / channels) from the fmt chunk, or 0 when it cannot be read
/// (hound then reports the header error).
fn container_bytes(path: &Path) -> Result<u16, SignalError> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = BufReader::new(File::open(path).map_err(|e| crate::io_err(path, e))?);
    let mut head = [0u8; 12];
    if f.read_exact(&mut head).is_err() {
        return Err(SignalError::BadWav {
            path: path.into(),
            detail: "shorter than a RIFF header (12 bytes)".into(),
        });
    }
    match &head[..4] {
        b"RF64" => {
            return Err(SignalError::UnsupportedWav {
                path: path.into(),
                detail: "RF64 (WAV larger than 4 GB)".into(),
            });
        }
        b"RIFX" => {
            return Err(SignalError::UnsupportedWav {
                path: path.into(),
                detail: "big-endian RIFX".into(),
            });
        }
        _ => {}
    }
    // At most a few hundred chunks before "data"; give up quietly otherwise.
    let mut container = 0;
    for _ in 0..1024 {
        let mut ch = [0u8; 8];
        if f.read_exact(&mut ch).is_err() {
            return Ok(container);
        }
        let len = u32::from_le_bytes([ch[4], ch[5], ch[6], ch[7]]);
        match &ch[..4] {
            b"fmt " => {
                let mut fmt = [0u8; 16];
                if len < 16 || f.read_exact(&mut fmt).is_err() {
                    return Ok(0);
                }
                let tag = u16::from_le_bytes([fmt[0], fmt[1]]);
                let channels = u16::from_le_bytes([fmt[2], fmt[3]]);
                let align = u16::from_le_bytes([fmt[12], fmt[13]]);
                let bits = u16::from_le_bytes([fmt[14], fmt[15]]);
                let what = match (tag, bits) {
                    (3, b) if b != 32 => {
                        Some(format!("{b}-bit float samples (only 32-bit float is read)"))
                    }
                    (2, _) => Some("MS ADPCM compression".to_string()),
                    (6, _) | (7, _) => Some("A-law / mu-law compression".to_string()),
                    (0x55, _) => Some("MP3 compression".to_string()),
                    _ => None,
                };
                if let Some(detail) = what {
                    return Err(SignalError::UnsupportedWav {
                        path: path.into(),
                        detail,
                    });
                }
                container = align.checked_div(channels).unwrap_or(0);
                // the rest of the fmt chunk (extensible headers), then on to "data"
                if f.seek(SeekFrom::Current(len as i64 - 16)).is_err() {
                    return Ok(container);
                }
            }
            b"data" => {
                if len == u32::MAX {
                    return Err(SignalError::BadWav {
                        path: path.into(),
                        detail: "the header was never finalised (data size 0xFFFFFFFF): the recorder did not close the file; rewrite the header, e.g. `sox --ignore-length in.wav out.wav`".into(),
                    });
                }
                return Ok(container);
            }
            _ => {
                if f.seek(SeekFrom::Current(len as i64)).is_err() {
                    return Ok(container);
                }
            }
        }
    }
    Ok(container)
}

#[cfg(test)]
mod tests {
    use crate::testutil::*;
    use crate::{ReadOptions, SignalError, SignalSource, SignalWarning, Units, open, read_all};

    fn scaled(s: f64) -> ReadOptions {
        ReadOptions {
            scale: Some(s),
            ..ReadOptions::default()
        }
    }

    #[test]
    fn every_integer_format_reads_known_samples() {
        let d = tempfile::tempdir().unwrap();
        for (bits, bytes) in [(8u16, 1u16), (16, 2), (24, 3), (24, 4), (32, 4)] {
            let fsc = 1i64 << (bits - 1);
            let raw: Vec<i32> = vec![0, (fsc / 2) as i32, (-fsc) as i32, (fsc - 1) as i32, -1];
            let p = d.path().join(format!("i{bits}_{bytes}.wav"));
            wav_int(&p, bits, bytes, 1, 20_000, &raw);
            let sig = crate::read_file(&p, &scaled(100.0)).unwrap();
            assert_eq!(sig.info.channel_names, vec!["z"]);
            assert_eq!(sig.info.frames, Some(5));
            assert_eq!(sig.info.sample_rate_hz, 20_000.0);
            let want: Vec<f64> = raw.iter().map(|&r| r as f64 / fsc as f64 * 100.0).collect();
            assert_eq!(sig.data, want, "{bits}-bit in {bytes} bytes");
        }
    }

    #[test]
    fn float_extensible_and_plain_float_tag() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("f.wav");
        wav_f32(&p, 1, 10_000, &[0.5, -2.25, 10.0]);
        let sig = crate::read_file(&p, &ReadOptions::default()).unwrap();
        assert_eq!(sig.data, vec![0.5, -2.25, 10.0]);
        // Plain WAVEFORMAT with tag 3 (IEEE float), units g.
        let data: Vec<u8> = [1.0f32, -0.5]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let p = file(d.path(), "plain.wav", raw_wav(3, 1, 12_000, 32, &data));
        let opts = ReadOptions {
            units: Units::StandardGravity,
            ..ReadOptions::default()
        };
        let sig = crate::read_file(&p, &opts).unwrap();
        assert_eq!(sig.data, vec![9.80665, -0.5 * 9.80665]);
        // Plain PCM 16 tag 1.
        let data: Vec<u8> = [16384i16, -16384]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let p = file(d.path(), "pcm.wav", raw_wav(1, 1, 12_000, 16, &data));
        let sig = crate::read_file(&p, &scaled(2.0)).unwrap();
        assert_eq!(sig.data, vec![1.0, -1.0]);
    }

    #[test]
    fn three_channels_are_xyz_and_drive_is_z() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("xyz.wav");
        wav_f32(&p, 3, 20_000, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut s = open(&p, &ReadOptions::default()).unwrap();
        let info = s.info().clone();
        assert_eq!(info.channel_names, vec!["x", "y", "z"]);
        assert_eq!(info.axes, Some([0, 1, 2]));
        assert_eq!(info.drive_channel, 2);
        assert!(info.notes.iter().any(|n| n.contains("x, y, z")));
        let sig = read_all(&mut s).unwrap();
        assert_eq!(sig.drive(), vec![3.0, 6.0]);
        assert_eq!(sig.channel(0), vec![1.0, 4.0]);
    }

    #[test]
    fn channel_selection_by_number_and_name() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("st.wav");
        wav_f32(&p, 2, 20_000, &[1.0, 2.0]);
        let s = open(&p, &ReadOptions::default()).unwrap();
        assert_eq!(s.info().drive_channel, 1);
        assert!(
            s.info()
                .notes
                .iter()
                .any(|n| n.contains("last channel, z by convention"))
        );
        let o = |c: &str| ReadOptions {
            channel: Some(c.into()),
            ..ReadOptions::default()
        };
        assert_eq!(open(&p, &o("1")).unwrap().info().drive_channel, 0);
        assert_eq!(open(&p, &o("CH2")).unwrap().info().drive_channel, 1);
        let e = open(&p, &o("3")).err().unwrap();
        assert!(matches!(e, SignalError::NoSuchChannel { .. }), "{e}");
        assert!(e.to_string().contains("1 \"ch1\", 2 \"ch2\""), "{e}");
    }

    #[test]
    fn integer_without_scale_is_an_error_that_says_so() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("i16.wav");
        wav_int(&p, 16, 2, 1, 20_000, &[1, 2, 3]);
        let e = open(&p, &ReadOptions::default()).err().unwrap();
        assert!(matches!(e, SignalError::MissingScale { bits: 16, .. }));
        let m = e.to_string();
        assert!(m.contains("--scale") && m.contains("i16.wav"), "{m}");
    }

    #[test]
    fn clipping_runs_are_counted() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("clip.wav");
        let mut raw = vec![0i32; 100];
        raw[10..15].fill(32767); // one run of 5
        raw[50] = -32768; // isolated: not clipping
        raw[60..62].fill(-32768); // run of 2
        wav_int(&p, 16, 2, 1, 20_000, &raw);
        let sig = crate::read_file(&p, &scaled(50.0)).unwrap();
        let c = &sig.report.channels[0];
        assert_eq!((c.clipped_samples, c.clipped_runs), (7, 2));
        assert!(sig.report.warnings.contains(&SignalWarning::Clipping {
            channel: "z".into(),
            samples: 7,
            runs: 2
        }));
    }

    #[test]
    fn dc_offset_warning_rule() {
        let d = tempfile::tempdir().unwrap();
        let sine =
            |dc: f32| -> Vec<f32> { (0..2000).map(|i| dc + (i as f32 * 0.3).sin()).collect() };
        let p = d.path().join("dc.wav");
        wav_f32(&p, 1, 20_000, &sine(2.0));
        let sig = crate::read_file(&p, &ReadOptions::default()).unwrap();
        assert!(sig.report.warnings.iter().any(
            |w| matches!(w, SignalWarning::DcOffset { mean, .. } if (mean - 2.0).abs() < 0.01)
        ));
        // 0.3 m/s² is above 10 % of the r.m.s. but below 0.5 m/s²: no warning.
        wav_f32(&p, 1, 20_000, &sine(0.3));
        let sig = crate::read_file(&p, &ReadOptions::default()).unwrap();
        assert!(sig.report.warnings.is_empty(), "{:?}", sig.report.warnings);
    }

    #[test]
    fn sample_rate_limits() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("lo.wav");
        wav_f32(&p, 1, 8000, &[0.0; 10]);
        let sig = crate::read_file(&p, &ReadOptions::default()).unwrap();
        assert_eq!(
            sig.report.warnings,
            vec![SignalWarning::LowSampleRate {
                sample_rate_hz: 8000.0
            }]
        );
        assert_eq!(sig.info.warnings, sig.report.warnings);
        wav_f32(&p, 1, 2000, &[0.0; 10]);
        let e = open(&p, &ReadOptions::default()).err().unwrap();
        assert!(matches!(e, SignalError::SampleRateTooLow { .. }));
        assert!(e.to_string().contains("2000 Hz"), "{e}");
    }

    #[test]
    fn nan_names_the_frame_and_channel() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("nan.wav");
        wav_f32(&p, 3, 20_000, &[0.0, 0.0, 0.0, 0.0, f32::NAN, 0.0]);
        let e = crate::read_file(&p, &ReadOptions::default()).err().unwrap();
        let m = e.to_string();
        assert!(matches!(e, SignalError::NonFinite { .. }));
        assert!(m.contains("sample frame 1") && m.contains("\"y\""), "{m}");
    }

    #[test]
    fn truncated_and_empty() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("t.wav");
        wav_int(&p, 16, 2, 1, 20_000, &[1; 1000]);
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 501]).unwrap();
        let e = crate::read_file(&p, &scaled(1.0)).err().unwrap();
        assert!(
            matches!(
                e,
                SignalError::Truncated {
                    frame: 749,
                    expected_frames: 1000,
                    ..
                }
            ),
            "{e}"
        );
        // Header without samples.
        let p = file(d.path(), "e.wav", raw_wav(1, 1, 20_000, 16, &[]));
        let e = open(&p, &scaled(1.0)).err().unwrap();
        assert!(matches!(e, SignalError::Empty { .. }), "{e}");
        let p = file(d.path(), "z.wav", b"");
        assert!(matches!(
            open(&p, &scaled(1.0)).err().unwrap(),
            SignalError::Empty { .. }
        ));
    }

    #[test]
    fn unsupported_encodings_say_what_to_do() {
        let d = tempfile::tempdir().unwrap();
        let p = file(d.path(), "f64.wav", raw_wav(3, 1, 20_000, 64, &[0u8; 16]));
        let e = open(&p, &ReadOptions::default()).err().unwrap();
        assert!(matches!(e, SignalError::UnsupportedWav { .. }), "{e}");
        assert!(e.to_string().contains("64-bit float"), "{e}");
        let p = file(d.path(), "alaw.wav", raw_wav(6, 1, 20_000, 8, &[0u8; 16]));
        let e = open(&p, &ReadOptions::default()).err().unwrap();
        assert!(matches!(e, SignalError::UnsupportedWav { .. }), "{e}");
        let mut rf = raw_wav(1, 1, 20_000, 16, &[0u8; 16]);
        rf[..4].copy_from_slice(b"RF64");
        let p = file(d.path(), "rf.wav", rf);
        let e = open(&p, &ReadOptions::default()).err().unwrap();
        assert!(e.to_string().contains("RF64"), "{e}");
    }

    #[test]
    fn block_size_does_not_change_the_samples() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("b.wav");
        let raw: Vec<i32> = (0..3000).map(|i| (i * 37 % 2001) - 1000).collect();
        wav_int(&p, 24, 3, 3, 20_000, &raw);
        let whole = crate::read_file(&p, &scaled(3.0)).unwrap();
        let mut s = open(&p, &scaled(3.0)).unwrap();
        let mut got = Vec::new();
        let mut buf = [0.0; 3 * 7];
        loop {
            let n = s.read_frames(&mut buf).unwrap();
            if n == 0 {
                break;
            }
            got.extend_from_slice(&buf[..3 * n]);
        }
        assert_eq!(got, whole.data);
        assert_eq!(s.finish(), whole.report);
        // A buffer smaller than one frame is a usage error, not a silent end.
        let mut s = open(&p, &scaled(3.0)).unwrap();
        assert!(matches!(
            s.read_frames(&mut [0.0; 2]),
            Err(SignalError::Usage(_))
        ));
    }

    #[test]
    fn unfinalised_header_says_so() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("stream.wav");
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: 10_000,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(&p, spec).unwrap();
        for k in 0..1000 {
            w.write_sample((k % 100) as i16).unwrap();
        }
        w.finalize().unwrap();
        let mut bytes = std::fs::read(&p).unwrap();
        let at = bytes.windows(4).position(|x| x == b"data").unwrap();
        bytes[at + 4..at + 8].copy_from_slice(&u32::MAX.to_le_bytes());
        std::fs::write(&p, &bytes).unwrap();
        let e = open(&p, &scaled(100.0)).err().unwrap();
        assert!(e.to_string().contains("never finalised"), "{e}");
    }
}
