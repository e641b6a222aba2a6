//! The built-in frequency weightings, as [`WeightingSpec`] data: the one file to edit to add a
//! weighting.
//!
//! How to add one: see the [crate documentation](crate#adding-a-weighting).

use crate::weighting::{Design, Section, Stage, WeightingSpec};

/// W_h's parameters, exactly as in ISO 8041-1:2017 Table 3 (not the rounded ISO 5349-1 ones).
pub mod wh {
    use std::f64::consts::PI;

    /// f1 = 10^0.8 Hz: corner of the band-limiting high-pass.
    pub const F1_HZ: f64 = 6.309_573_444_801_933;
    /// f2 = 10^3.1 Hz: corner of the band-limiting low-pass.
    pub const F2_HZ: f64 = 1_258.925_411_794_167_2;
    /// f3 = 100/(2π) Hz: zero of the a-v transition.
    pub const F3_HZ: f64 = 100.0 / (2.0 * PI);
    /// f4 = f3: poles of the a-v transition.
    pub const F4_HZ: f64 = F3_HZ;
    /// Q1 = 1/√2.
    pub const Q1: f64 = std::f64::consts::FRAC_1_SQRT_2;
    /// Q2 = 1/√2.
    pub const Q2: f64 = std::f64::consts::FRAC_1_SQRT_2;
    /// Q4 = 0.64.
    pub const Q4: f64 = 0.64;
}

/// The W_h-bl band limiting H_h·H_l, shared by W_h and W_h-bl.
const WH_BAND_LIMITING: [Section; 2] = [
    Section {
        stage: Stage::HighPass {
            f_hz: wh::F1_HZ,
            q: wh::Q1,
        },
        design: Design::Bilinear,
    },
    Section {
        stage: Stage::LowPass {
            f_hz: wh::F2_HZ,
            q: wh::Q2,
        },
        design: Design::MagnitudeMatched {
            match_hz: wh::F2_HZ,
            max_fraction_of_fs: 0.4,
        },
    },
];

/// W_h = H_h·H_l·H_t, the hand-arm weighting of ISO 5349-1 / ISO 8041-1.
pub const W_H: WeightingSpec = WeightingSpec {
    name: "W_h",
    clause: "ISO 5349-1:2001 Annex A; ISO 8041-1:2017 5.4, Table 3",
    gain: 1.0,
    sections: &[
        WH_BAND_LIMITING[0],
        WH_BAND_LIMITING[1],
        Section {
            stage: Stage::Transition {
                f3_hz: wh::F3_HZ,
                f4_hz: wh::F4_HZ,
                q4: wh::Q4,
            },
            // Matched at f2 (not at its own corners) so the slope is exact up to the band edge.
            design: Design::CorrectedMatchedZ {
                match_hz: wh::F2_HZ,
                max_fraction_of_fs: 0.25,
            },
        },
    ],
};

/// W_h-bl = H_h·H_l: the band-limiting part of W_h alone (6.3–1259 Hz, flat in between), used
/// for "unweighted" band-limited values.
pub const W_H_BAND_LIMITED: WeightingSpec = WeightingSpec {
    name: "W_h-bl",
    clause: "ISO 8041-1:2017 5.4, Table 3 (band limiting of W_h)",
    gain: 1.0,
    sections: &WH_BAND_LIMITING,
};
