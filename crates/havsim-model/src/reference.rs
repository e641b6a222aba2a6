//! Reference driving-point impedances (ISO 10068:2012) and a model's distance from them.
//!
//! The values are data (`data/iso10068.toml`, with their source), not constants in code. The
//! comparison at each band: the model's |Z| and arg Z against the reference's mean and its
//! lower–upper range; the overall score (docs/model.md, "How far a model is from ISO 10068"):
//!
//! - r.m.s. log-magnitude error, dB: √(mean over bands of (20·log10(|Z| / |Z_mean|))²);
//! - r.m.s. relative error, %: 100·√(mean of (|Z| / |Z_mean| − 1)²);
//! - r.m.s. phase error, degrees: √(mean of (arg Z − phase_mean)²), the difference wrapped to
//!   (−180, 180];
//! - the bands where |Z| (or arg Z) is outside the reference range.

use nalgebra::Complex;
use serde::Deserialize;

use crate::Model;
use crate::error::ModelError;

/// The ISO 10068 data file's text (embedded).
pub const ISO10068_TOML: &str = include_str!("../data/iso10068.toml");

pub use crate::axis::Axis;

/// One band of a reference: modulus (N·s/m) and phase (degrees), mean and range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceBand {
    /// Nominal one-third-octave centre, Hz.
    pub freq_hz: f64,
    /// Mean |Z|, N·s/m.
    pub mean: f64,
    /// Lower limit of |Z|, N·s/m.
    pub lower: f64,
    /// Upper limit of |Z|, N·s/m.
    pub upper: f64,
    /// Mean arg Z, degrees.
    pub phase_mean_deg: f64,
    /// Lower limit of arg Z, degrees.
    pub phase_lower_deg: f64,
    /// Upper limit of arg Z, degrees.
    pub phase_upper_deg: f64,
}

impl ReferenceBand {
    /// The mean as a complex impedance, N·s/m.
    pub fn mean_impedance(&self) -> Complex<f64> {
        Complex::from_polar(self.mean, self.phase_mean_deg.to_radians())
    }
}

/// A reference impedance for one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpedanceReference {
    /// Short name, `iso10068`.
    pub name: String,
    /// The standard it reproduces.
    pub standard: String,
    /// Where the numbers were taken from.
    pub source: String,
    /// The axis.
    pub axis: Axis,
    /// The bands, in frequency order.
    pub bands: Vec<ReferenceBand>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    reference: RawHeader,
    x: RawAxis,
    y: RawAxis,
    z: RawAxis,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeader {
    name: String,
    standard: String,
    source: String,
    freq_hz: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    mean: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    phase_mean: Vec<f64>,
    phase_lower: Vec<f64>,
    phase_upper: Vec<f64>,
}

impl ImpedanceReference {
    /// The ISO 10068:2012 reference for `axis` (from [`ISO10068_TOML`]).
    pub fn iso10068(axis: Axis) -> Result<ImpedanceReference, ModelError> {
        ImpedanceReference::parse(ISO10068_TOML, "<built-in iso10068.toml>", axis)
    }

    /// Parses a reference file (the layout of `data/iso10068.toml`) for `axis`.
    pub fn parse(text: &str, file: &str, axis: Axis) -> Result<ImpedanceReference, ModelError> {
        let raw: RawFile =
            toml::from_str(text).map_err(|e| crate::file::toml_error(file, text, e))?;
        let a = match axis {
            Axis::X => raw.x,
            Axis::Y => raw.y,
            Axis::Z => raw.z,
        };
        let f = &raw.reference.freq_hz;
        let n = f.len();
        for (what, v) in [
            ("mean", &a.mean),
            ("lower", &a.lower),
            ("upper", &a.upper),
            ("phase_mean", &a.phase_mean),
            ("phase_lower", &a.phase_lower),
            ("phase_upper", &a.phase_upper),
        ] {
            if v.len() != n {
                return Err(ModelError::new(
                    file,
                    None,
                    format!(
                        "[{}] {what} has {} values for {n} frequencies; give one per frequency",
                        axis.letter(),
                        v.len()
                    ),
                ));
            }
        }
        let bands: Vec<ReferenceBand> = (0..n)
            .map(|i| ReferenceBand {
                freq_hz: f[i],
                mean: a.mean[i],
                lower: a.lower[i],
                upper: a.upper[i],
                phase_mean_deg: a.phase_mean[i],
                phase_lower_deg: a.phase_lower[i],
                phase_upper_deg: a.phase_upper[i],
            })
            .collect();
        for (i, b) in bands.iter().enumerate() {
            let ordered = b.freq_hz > 0.0
                && (i == 0 || b.freq_hz > bands[i - 1].freq_hz)
                && 0.0 < b.lower
                && b.lower <= b.mean
                && b.mean <= b.upper
                && b.phase_lower_deg <= b.phase_mean_deg
                && b.phase_mean_deg <= b.phase_upper_deg;
            if !ordered {
                return Err(ModelError::new(
                    file,
                    None,
                    format!(
                        "[{}] band {} Hz: frequencies must rise, and lower <= mean <= upper (modulus > 0 and phase)",
                        axis.letter(),
                        b.freq_hz
                    ),
                ));
            }
        }
        Ok(ImpedanceReference {
            name: raw.reference.name,
            standard: raw.reference.standard,
            source: raw.reference.source,
            axis,
            bands,
        })
    }

    /// The reference frequencies, Hz.
    pub fn freqs_hz(&self) -> Vec<f64> {
        self.bands.iter().map(|b| b.freq_hz).collect()
    }

    /// Compares `model`'s impedance band by band. `None` if the model has no response at a band.
    pub fn compare(&self, model: &Model) -> Option<Comparison> {
        let bands = self
            .bands
            .iter()
            .map(|b| Some(BandComparison::new(*b, model.impedance(b.freq_hz)?)))
            .collect::<Option<Vec<_>>>()?;
        Some(Comparison::from_bands(bands))
    }
}

/// A model's impedance at one reference band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandComparison {
    /// The reference band.
    pub reference: ReferenceBand,
    /// The model's Z, N·s/m.
    pub model: Complex<f64>,
    /// 20·log10(|Z| / |Z_mean|), dB.
    pub error_db: f64,
    /// arg Z − phase mean, degrees, wrapped to (−180, 180].
    pub phase_error_deg: f64,
    /// lower ≤ |Z| ≤ upper.
    pub inside_modulus: bool,
    /// phase lower ≤ arg Z ≤ phase upper.
    pub inside_phase: bool,
}

impl BandComparison {
    fn new(reference: ReferenceBand, model: Complex<f64>) -> BandComparison {
        let mag = model.norm();
        let phase = model.arg().to_degrees();
        BandComparison {
            reference,
            model,
            error_db: 20.0 * (mag / reference.mean).log10(),
            phase_error_deg: wrap_deg(phase - reference.phase_mean_deg),
            inside_modulus: reference.lower <= mag && mag <= reference.upper,
            inside_phase: reference.phase_lower_deg <= phase && phase <= reference.phase_upper_deg,
        }
    }
}

/// The band-by-band comparison and its overall score (module docs for the definitions).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// One per reference band.
    pub bands: Vec<BandComparison>,
    /// r.m.s. log-magnitude error, dB.
    pub rms_db: f64,
    /// r.m.s. relative modulus error, %.
    pub rms_percent: f64,
    /// r.m.s. phase error, degrees.
    pub rms_phase_deg: f64,
    /// Bands (Hz) where |Z| is outside the reference range.
    pub outside_modulus: Vec<f64>,
    /// Bands (Hz) where arg Z is outside the reference range.
    pub outside_phase: Vec<f64>,
}

impl Comparison {
    fn from_bands(bands: Vec<BandComparison>) -> Comparison {
        let n = bands.len().max(1) as f64;
        let rms = |f: &dyn Fn(&BandComparison) -> f64| {
            (bands.iter().map(|b| f(b).powi(2)).sum::<f64>() / n).sqrt()
        };
        Comparison {
            rms_db: rms(&|b| b.error_db),
            rms_percent: 100.0 * rms(&|b| b.model.norm() / b.reference.mean - 1.0),
            rms_phase_deg: rms(&|b| b.phase_error_deg),
            outside_modulus: bands
                .iter()
                .filter(|b| !b.inside_modulus)
                .map(|b| b.reference.freq_hz)
                .collect(),
            outside_phase: bands
                .iter()
                .filter(|b| !b.inside_phase)
                .map(|b| b.reference.freq_hz)
                .collect(),
            bands,
        }
    }
}

/// `deg` wrapped to (−180, 180].
fn wrap_deg(deg: f64) -> f64 {
    let w = deg.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_data_file_holds_the_transcribed_table() {
        // spot values typed in again from biodynamics.md's table (an independent transcription)
        let z = ImpedanceReference::iso10068(Axis::Z).unwrap();
        assert_eq!(z.bands.len(), 18);
        assert_eq!(z.freqs_hz()[0], 10.0);
        assert_eq!(z.freqs_hz()[17], 500.0);
        let b = z.bands[6]; // 40 Hz
        assert_eq!(
            (b.freq_hz, b.mean, b.lower, b.upper),
            (40.0, 315.0, 240.0, 358.0)
        );
        assert_eq!(
            (b.phase_mean_deg, b.phase_lower_deg, b.phase_upper_deg),
            (-1.0, -13.0, 6.0)
        );
        let x = ImpedanceReference::iso10068(Axis::X).unwrap();
        assert_eq!((x.bands[0].mean, x.bands[17].upper), (38.0, 442.0));
        let y = ImpedanceReference::iso10068(Axis::Y).unwrap();
        assert_eq!((y.bands[7].phase_mean_deg, y.bands[17].lower), (-1.0, 66.0));
        assert!(z.source.contains("not checked against the standard"));
    }

    #[test]
    fn the_seed_bare_model_is_far_below_the_iso_z_mean_at_high_frequency() {
        let bare = Model::for_glove("bare").unwrap();
        let z = ImpedanceReference::iso10068(Axis::Z).unwrap();
        let c = z.compare(&bare).unwrap();
        // independent: the score recomputed from the seed's |Z| of biodynamics.md
        let seed = [
            123.0, 184.0, 186.0, 185.0, 190.0, 197.0, 209.0, 209.0, 173.0, 122.0, 85.0, 59.0, 39.0,
            31.0, 28.0, 28.0, 29.0, 29.0,
        ];
        let db: f64 = (z
            .bands
            .iter()
            .zip(seed)
            .map(|(b, s)| (20.0 * (s / b.mean).log10()).powi(2))
            .sum::<f64>()
            / 18.0)
            .sqrt();
        assert!((c.rms_db - db).abs() < 0.05, "{} vs {db}", c.rms_db);
        // 200–500 Hz: below the lower limit (issue 14)
        for f in [200.0, 250.0, 315.0, 400.0, 500.0] {
            assert!(c.outside_modulus.contains(&f), "{f}");
        }
        let b = c
            .bands
            .iter()
            .find(|b| b.reference.freq_hz == 250.0)
            .unwrap();
        assert!(!b.inside_modulus && b.error_db < -15.0);
    }

    #[test]
    fn a_model_equal_to_the_mean_scores_zero() {
        let z = ImpedanceReference::iso10068(Axis::Z).unwrap();
        let bands: Vec<_> = z
            .bands
            .iter()
            .map(|b| BandComparison::new(*b, b.mean_impedance()))
            .collect();
        let c = Comparison::from_bands(bands);
        assert!(
            c.rms_db.abs() < 1e-9 && c.rms_percent.abs() < 1e-9 && c.rms_phase_deg.abs() < 1e-9
        );
        assert!(c.outside_modulus.is_empty() && c.outside_phase.is_empty());
        assert_eq!(wrap_deg(190.0), -170.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
    }

    #[test]
    fn the_refitted_built_in_model_reproduces_its_documented_score() {
        // docs/model.md, "A bent-arm variant refitted to ISO 10068 z_h"
        let text = crate::file::builtin_model_toml("bent-arm-iso10068-z").unwrap();
        let file = crate::ModelFile::parse(text, "refit").unwrap();
        assert_eq!(file.name, "bent-arm-iso10068-z");
        let bare = Model::build(&file, None).unwrap();
        let c = ImpedanceReference::iso10068(Axis::Z)
            .unwrap()
            .compare(&bare)
            .unwrap();
        assert!((c.rms_db - 0.564).abs() < 0.0005, "{}", c.rms_db);
        assert!((c.rms_percent - 6.42).abs() < 0.005, "{}", c.rms_percent);
        assert!(
            (c.rms_phase_deg - 6.21).abs() < 0.005,
            "{}",
            c.rms_phase_deg
        );
        assert!(c.outside_modulus.is_empty());
        // only the seven fitted parameters differ from the paper's, each saying so
        let paper = crate::ModelFile::builtin();
        let fitted: Vec<&str> = file
            .parameters
            .iter()
            .filter(|(n, p)| paper.parameters[*n].value != p.value)
            .map(|(n, p)| {
                assert!(
                    p.source.starts_with("fit to iso10068:z ("),
                    "{n}: {}",
                    p.source
                );
                n.as_str()
            })
            .collect();
        assert_eq!(fitted, ["c1", "c2", "c_w", "k2", "k_w", "m_f", "m_p"]);
        let networks = |t: &str| t[t.find("\n[bare]").unwrap()..].to_string();
        assert_eq!(networks(text), networks(crate::file::BUILTIN_MODEL_TOML));
        for g in crate::BUILTIN_GLOVES {
            let glove = crate::Glove::builtin(g.name).unwrap();
            assert!(Model::build(&file, Some(&glove)).is_ok(), "{}", g.name);
        }
    }

    #[test]
    fn axis_names_parse() {
        assert_eq!("z".parse::<Axis>().unwrap(), Axis::Z);
        assert_eq!("x_h".parse::<Axis>().unwrap(), Axis::X);
        assert!("w".parse::<Axis>().unwrap_err().contains("x, y or z"));
    }
}
