//! The checks every source shares, in one layer: a format decoder delivers frames in m/s²,
//! [`Checked`] refuses non-finite values, counts clipping at integer full scale, keeps the
//! running statistics and adds the DC-offset and clipping warnings to the final report.

use std::path::PathBuf;

use crate::error::{SignalError, SignalWarning};
use crate::stats::Stats;
use crate::{SignalInfo, SignalReport, SignalSource, frames_fit};

/// A format reader or generator before the shared checks: frames in m/s², nothing counted.
pub trait Decoder: Send {
    /// Description of the signal.
    fn info(&self) -> &SignalInfo;

    /// As [`SignalSource::read_frames`]; `out` has room for at least one frame.
    fn read_frames(&mut self, out: &mut [f64]) -> Result<usize, SignalError>;

    /// The positive and negative full-scale values (m/s²) of integer samples: runs of two or
    /// more samples at them count as clipping. `None` for float input.
    fn full_scale(&self) -> Option<(f64, f64)> {
        None
    }

    /// Warnings only known once `frames` frames were read (e.g. a drifting CSV time column);
    /// they follow [`SignalInfo::warnings`] in the report.
    fn end_warnings(&mut self, frames: u64) -> Vec<SignalWarning> {
        let _ = frames;
        Vec::new()
    }
}

/// A [`Decoder`] with the checks: what every [`SignalSource`] of havsim is made of.
#[derive(Debug, Clone)]
pub struct Checked<D> {
    inner: D,
    stats: Stats,
}

impl<D: Decoder> Checked<D> {
    /// Wraps `inner`; nothing is read yet.
    pub fn new(inner: D) -> Self {
        let stats = Stats::new(&inner.info().channel_names);
        Checked { inner, stats }
    }

    /// The decoder.
    pub fn get_ref(&self) -> &D {
        &self.inner
    }

    /// Frames delivered so far.
    pub fn frames(&self) -> u64 {
        self.stats.frames
    }
}

impl<D: Decoder> SignalSource for Checked<D> {
    fn info(&self) -> &SignalInfo {
        self.inner.info()
    }

    fn read_frames(&mut self, out: &mut [f64]) -> Result<usize, SignalError> {
        let c = self.inner.info().channels();
        frames_fit(out.len(), c)?;
        if c == 0 {
            return Ok(0);
        }
        let n = self.inner.read_frames(out)?;
        let rails = self.inner.full_scale();
        for frame in out[..n * c].chunks_exact(c) {
            for (ch, &x) in frame.iter().enumerate() {
                if !x.is_finite() {
                    let info = self.inner.info();
                    let at = self.stats.frames;
                    return Err(SignalError::NonFinite {
                        path: PathBuf::from(&info.source),
                        location: format!(
                            "sample frame {at} (t = {:.6} s), channel \"{}\"",
                            at as f64 / info.sample_rate_hz,
                            info.channel_names[ch]
                        ),
                        value: x,
                    });
                }
                if let Some((hi, lo)) = rails {
                    // Values are codes times a positive gain: the same order, the same rails.
                    let rail = if x >= hi {
                        1
                    } else if x <= lo {
                        -1
                    } else {
                        0
                    };
                    self.stats.rail(ch, rail);
                }
                self.stats.push(ch, x);
            }
            // Count the frame only once it is complete.
            self.stats.frames += 1;
        }
        Ok(n)
    }

    fn finish(&mut self) -> SignalReport {
        let mut warnings = self.inner.info().warnings.clone();
        warnings.extend(self.inner.end_warnings(self.stats.frames));
        self.stats
            .report(self.inner.info().sample_rate_hz, warnings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MemorySource, SignalSource};

    /// One channel of given values, rails at ±1, one warning at open and one at the end.
    struct Toy {
        info: SignalInfo,
        values: Vec<f64>,
        pos: usize,
    }

    impl Decoder for Toy {
        fn info(&self) -> &SignalInfo {
            &self.info
        }
        fn read_frames(&mut self, out: &mut [f64]) -> Result<usize, SignalError> {
            let n = out.len().min(self.values.len() - self.pos);
            out[..n].copy_from_slice(&self.values[self.pos..self.pos + n]);
            self.pos += n;
            Ok(n)
        }
        fn full_scale(&self) -> Option<(f64, f64)> {
            Some((1.0, -1.0))
        }
        fn end_warnings(&mut self, frames: u64) -> Vec<SignalWarning> {
            vec![SignalWarning::Other(format!("{frames} frames"))]
        }
    }

    fn toy(values: Vec<f64>) -> Checked<Toy> {
        let mut info = MemorySource::mono("toy", 10_000.0, "z", vec![])
            .unwrap()
            .info()
            .clone();
        info.warnings.push(SignalWarning::Other("at open".into()));
        Checked::new(Toy {
            info,
            values,
            pos: 0,
        })
    }

    #[test]
    fn clipping_warnings_and_statistics_come_from_the_layer() {
        let mut s = toy(vec![0.0, 1.0, 1.0, 1.0, -1.0, -1.0, 0.5, -1.0]);
        let mut buf = [0.0; 3];
        while s.read_frames(&mut buf).unwrap() > 0 {}
        let r = s.finish();
        assert_eq!(r.frames, 8);
        assert_eq!(
            (r.channels[0].clipped_samples, r.channels[0].clipped_runs),
            (5, 2)
        );
        assert_eq!(r.channels[0].peak, 1.0);
        let texts: Vec<String> = r.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(texts[..2], ["at open", "8 frames"]);
        assert!(matches!(r.warnings[2], SignalWarning::Clipping { .. }));
    }

    #[test]
    fn a_non_finite_value_names_its_frame() {
        let mut s = toy(vec![0.0, 0.5, f64::INFINITY]);
        let mut buf = [0.0; 2];
        assert_eq!(s.read_frames(&mut buf).unwrap(), 2);
        let e = s.read_frames(&mut buf).unwrap_err().to_string();
        assert!(e.contains("sample frame 2") && e.contains("inf"), "{e}");
    }
}
