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
        hound::Error::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            SignalError::BadWav {
                path: path.into(),
                detail: "the header is cut short (file truncated?)".into(),
            }
        }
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
            hound::Error::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
                SignalError::Truncated {
                    path: self.path.clone(),
                    frame,
                    time_s: frame as f64 / self.info.sample_rate_hz,
                    expected_frames: self.total_frames,
                }
            }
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
    for _ in 0..1024 {
        let mut ch = [0u8; 8];
        if f.read_exact(&mut ch).is_err() {
            return Ok(0);
        }
        let len = u32::from_le_bytes([ch[4], ch[5], ch[6], ch[7]]);
        match &ch[..4] {
            b"fmt " => {
                let mut fmt = [0u8; 16];
                if len < 16 || f.read_exact(&mut fmt).is_err() {
                    return Ok(0);
                }
                let channels = u16::from_le_bytes([fmt[2], fmt[3]]);
                let align = u16::from_le_bytes([fmt[12], fmt[13]]);
                return Ok(align.checked_div(channels).unwrap_or(0));
            }
            b"data" => return Ok(0),
            _ => {
                if f.seek(SeekFrom::Current(len as i64)).is_err() {
                    return Ok(0);
                }
            }
        }
    }
    Ok(0)
}
