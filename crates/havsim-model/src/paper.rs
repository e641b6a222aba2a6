//! The seed paper's closed-form resonance estimates (Sabu et al. 2022, equations 6–9).
//!
//! Single-mass approximations: the finger bones on k1 + k3 (+ the glove's k7, carrying m5), and
//! the palm bones on k2 + k3 + k_w (+ k7, carrying m6). They are the paper's, not havsim's
//! modal analysis ([`crate::Model::modes`]); `havsim model` prints both.

use crate::Model;

/// One closed-form estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// What it estimates.
    pub label: &'static str,
    /// The formula, with parameter names.
    pub formula: &'static str,
    /// Frequency, Hz.
    pub freq_hz: f64,
}

fn f_hz(k: f64, m: f64) -> f64 {
    (k / m).sqrt() / (2.0 * std::f64::consts::PI)
}

/// The estimates for `model`; empty when the model lacks the paper's parameter names.
pub fn resonance_estimates(model: &Model) -> Vec<Estimate> {
    let p = |n: &str| model.parameters.get(n).map(|p| p.value);
    let gloved = model.glove.is_some();
    let mut out = Vec::new();
    if let (Some(k1), Some(k3), Some(m_f)) = (p("k1"), p("k3"), p("m_f")) {
        if gloved {
            if let (Some(k7), Some(m5)) = (p("k7"), p("m5")) {
                out.push(Estimate {
                    label: "fingers (eq. 7, gloved)",
                    formula: "sqrt((k1+k3+k7)/(m_f+m5))/2pi",
                    freq_hz: f_hz(k1 + k3 + k7, m_f + m5),
                });
            }
        } else {
            out.push(Estimate {
                label: "fingers (eq. 6)",
                formula: "sqrt((k1+k3)/m_f)/2pi",
                freq_hz: f_hz(k1 + k3, m_f),
            });
        }
    }
    if let (Some(k2), Some(k3), Some(k_w), Some(m_p)) = (p("k2"), p("k3"), p("k_w"), p("m_p")) {
        if gloved {
            if let (Some(k7), Some(m6)) = (p("k7"), p("m6")) {
                out.push(Estimate {
                    label: "palm (eq. 9, gloved)",
                    formula: "sqrt((k2+k3+k_w+k7)/(m_p+m6))/2pi",
                    freq_hz: f_hz(k2 + k3 + k_w + k7, m_p + m6),
                });
            }
        } else {
            out.push(Estimate {
                label: "palm (eq. 8)",
                formula: "sqrt((k2+k3+k_w)/m_p)/2pi",
                freq_hz: f_hz(k2 + k3 + k_w, m_p),
            });
        }
    }
    out
}
