//! Running per-channel statistics and the end-of-stream report.

use crate::error::{RateAdvice, SignalWarning};

/// DC offset rule: warn when |mean| exceeds this fraction of the channel's r.m.s. ...
pub const DC_OFFSET_FRACTION_OF_RMS: f64 = 0.10;
/// ... and also exceeds this absolute value, m/s².
pub const DC_OFFSET_MIN_MS2: f64 = 0.5;
/// Sample rates below this give a warning, Hz.
pub const RECOMMENDED_SAMPLE_RATE_HZ: f64 = 10_000.0;
/// Sample rates above this give a warning, Hz.
pub const HIGH_SAMPLE_RATE_HZ: f64 = 100_000.0;
/// Sample rates above this are an error (a unit mistake), Hz.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1_000_000.0;

/// Statistics of one channel over everything read so far.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelStats {
    /// Channel name.
    pub name: String,
    /// Mean, m/s².
    pub mean: f64,
    /// Unweighted r.m.s. including the mean, m/s².
    pub rms: f64,
    /// Largest |sample|, m/s².
    pub peak: f64,
    /// Samples inside runs of ≥ 2 consecutive samples at integer full scale (0 for float input).
    pub clipped_samples: u64,
    /// Number of such runs.
    pub clipped_runs: u64,
}

impl ChannelStats {
    /// Crest factor peak / r.m.s. (0 when the r.m.s. is 0).
    pub fn crest_factor(&self) -> f64 {
        if self.rms > 0.0 {
            self.peak / self.rms
        } else {
            0.0
        }
    }
}

/// What a [`crate::SignalSource`] saw while it was read: returned by
/// [`crate::SignalSource::finish`].
#[derive(Debug, Clone, PartialEq)]
pub struct SignalReport {
    /// Frames delivered.
    pub frames: u64,
    /// Duration of the delivered frames, s.
    pub duration_s: f64,
    /// Per-channel statistics, in channel order.
    pub channels: Vec<ChannelStats>,
    /// Warnings: those known at open (also in [`crate::SignalInfo::warnings`]) and those found
    /// while reading (clipping, DC offset, sample-rate drift).
    pub warnings: Vec<SignalWarning>,
}

#[derive(Debug, Clone, Default)]
struct Chan {
    sum: f64,
    sumsq: f64,
    peak: f64,
    run: u64,
    run_rail: i8,
    clipped_samples: u64,
    clipped_runs: u64,
}

/// Running statistics (allocation-free per sample).
#[derive(Debug, Clone)]
pub(crate) struct Stats {
    names: Vec<String>,
    chans: Vec<Chan>,
    pub(crate) frames: u64,
}

impl Stats {
    pub(crate) fn new(names: &[String]) -> Self {
        Stats {
            names: names.to_vec(),
            chans: vec![Chan::default(); names.len()],
            frames: 0,
        }
    }

    /// One sample of channel `ch` (value in m/s²).
    #[inline]
    pub(crate) fn push(&mut self, ch: usize, x: f64) {
        let c = &mut self.chans[ch];
        c.sum += x;
        c.sumsq += x * x;
        let a = x.abs();
        if a > c.peak {
            c.peak = a;
        }
    }

    /// Clipping bookkeeping for integer input: `rail` is +1 / −1 at the positive / negative
    /// full-scale code, 0 otherwise.
    #[inline]
    pub(crate) fn rail(&mut self, ch: usize, rail: i8) {
        let c = &mut self.chans[ch];
        if rail != 0 && rail == c.run_rail {
            c.run += 1;
            if c.run == 2 {
                c.clipped_runs += 1;
                c.clipped_samples += 2;
            } else {
                c.clipped_samples += 1;
            }
        } else {
            c.run_rail = rail;
            c.run = if rail != 0 { 1 } else { 0 };
        }
    }

    pub(crate) fn report(
        &self,
        sample_rate_hz: f64,
        mut warnings: Vec<SignalWarning>,
    ) -> SignalReport {
        let n = self.frames.max(1) as f64;
        let channels: Vec<ChannelStats> = self
            .names
            .iter()
            .zip(&self.chans)
            .map(|(name, c)| ChannelStats {
                name: name.clone(),
                mean: if self.frames > 0 { c.sum / n } else { 0.0 },
                rms: if self.frames > 0 {
                    (c.sumsq / n).sqrt()
                } else {
                    0.0
                },
                peak: c.peak,
                clipped_samples: c.clipped_samples,
                clipped_runs: c.clipped_runs,
            })
            .collect();
        for c in &channels {
            if c.clipped_samples > 0 {
                warnings.push(SignalWarning::Clipping {
                    channel: c.name.clone(),
                    samples: c.clipped_samples,
                    runs: c.clipped_runs,
                });
            }
        }
        for c in &channels {
            if c.mean.abs() > DC_OFFSET_FRACTION_OF_RMS * c.rms && c.mean.abs() > DC_OFFSET_MIN_MS2
            {
                warnings.push(SignalWarning::DcOffset {
                    channel: c.name.clone(),
                    mean: c.mean,
                    rms: c.rms,
                });
            }
        }
        SignalReport {
            frames: self.frames,
            duration_s: self.frames as f64 / sample_rate_hz,
            channels,
            warnings,
        }
    }
}

/// Checks a sample rate: error below `limits.min_sample_rate_hz` (or not positive and finite)
/// or above [`MAX_SAMPLE_RATE_HZ`], warning below [`RECOMMENDED_SAMPLE_RATE_HZ`] or above
/// [`HIGH_SAMPLE_RATE_HZ`]. `low` and `high` are the advice given with each error.
pub fn check_sample_rate(
    source_name: &str,
    fs: f64,
    limits: &crate::Limits,
    low: RateAdvice,
    high: RateAdvice,
) -> Result<Option<SignalWarning>, crate::SignalError> {
    if fs.is_finite() && fs > MAX_SAMPLE_RATE_HZ {
        return Err(crate::SignalError::SampleRateTooHigh {
            source_name: source_name.to_string(),
            sample_rate_hz: fs,
            advice: high,
        });
    }
    if !(fs.is_finite() && fs > 0.0) || fs < limits.min_sample_rate_hz {
        return Err(crate::SignalError::SampleRateTooLow {
            source_name: source_name.to_string(),
            sample_rate_hz: fs,
            min_hz: limits.min_sample_rate_hz,
            reason: limits.min_sample_rate_reason.clone(),
            advice: low,
        });
    }
    if fs < RECOMMENDED_SAMPLE_RATE_HZ {
        Ok(Some(SignalWarning::LowSampleRate { sample_rate_hz: fs }))
    } else if fs > HIGH_SAMPLE_RATE_HZ {
        Ok(Some(SignalWarning::HighSampleRate { sample_rate_hz: fs }))
    } else {
        Ok(None)
    }
}
