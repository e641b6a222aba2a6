//! Driving-point quantities at the handle: mechanical impedance and apparent mass.
//!
//! Sign convention (docs/model.md, "Driving-point impedance"): F is the force the handle exerts
//! on the hand-arm, positive along +z_hh, and v = ż_hh the handle velocity. With the first
//! handle input moving as u = e^{jωt} and the others held still,
//!
//!   F = Σ_e (k_e + jω c_e)·v_e,u·δ_e − ω²·m_h,   δ_e = v_eᵀ q + v_e,u
//!
//! over the elements e whose deflection contains the input (coefficient v_e,u; −1 for an
//! element from the handle to a coordinate, so that (k + jωc)(u − q)), plus the inertia of the
//! masses riding on the handle (m_h). Then Z = F / (jω u) in N·s/m and the apparent mass
//! F / (−ω² u) = Z / (jω) in kg. A passive model has Re Z ≥ 0: ½·Re Z·|v|² is the power the
//! hand-arm absorbs.

use std::collections::BTreeMap;

use nalgebra::Complex;

use crate::Model;
use crate::error::ModelError;
use crate::file::{Network, Parameter, Unit};

/// The driving-point response at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivingPoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Mechanical impedance Z = F/v, N·s/m.
    pub impedance: Complex<f64>,
    /// Apparent mass F/a = Z/(jω), kg.
    pub apparent_mass: Complex<f64>,
}

/// The sum of the network's handle masses, kg. A handle mass the parameters do not give (a
/// glove file without m2) counts as 0, as it does for the body's equations.
pub(crate) fn handle_mass(
    network: &Network,
    parameters: &BTreeMap<String, Parameter>,
) -> Result<f64, ModelError> {
    let mut sum = 0.0;
    for name in &network.handle_masses {
        let Some(p) = parameters.get(name) else {
            continue;
        };
        if p.unit != Unit::Kilogram {
            return Err(ModelError::new(
                &p.file,
                Some(p.line),
                format!(
                    "parameter '{name}' rides on the handle as a mass and must be in kg, not {}",
                    p.unit.symbol()
                ),
            ));
        }
        sum += p.value;
    }
    Ok(sum)
}

impl Model {
    /// Mass riding on the handle (glove masses m2 + m3 for the built-in gloved network), kg.
    pub fn handle_mass_kg(&self) -> f64 {
        self.handle_mass_kg
    }

    /// Impedance and apparent mass at the first handle input (module docs: the sign convention).
    /// `None` at 0 Hz (v = 0) or if the dynamic stiffness is singular there.
    pub fn driving_point(&self, freq_hz: f64) -> Option<DrivingPoint> {
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        if !(w.is_finite() && w > 0.0) {
            return None;
        }
        let q = self.frequency_response(freq_hz)?;
        let mut force = Complex::new(-w * w * self.handle_mass_kg, 0.0);
        for e in &self.elements {
            let Some(&vu) = e.v_inputs.first() else {
                continue;
            };
            if vu == 0.0 {
                continue;
            }
            let delta =
                e.v.iter()
                    .zip(q.iter())
                    .map(|(&v, &qi)| qi * v)
                    .sum::<Complex<f64>>()
                    + vu;
            force += Complex::new(e.k, w * e.c) * vu * delta;
        }
        let jw = Complex::new(0.0, w);
        let impedance = force / jw;
        Some(DrivingPoint {
            freq_hz,
            impedance,
            apparent_mass: impedance / jw,
        })
    }

    /// Mechanical impedance Z = F/v at the handle, N·s/m ([`Model::driving_point`]).
    pub fn impedance(&self, freq_hz: f64) -> Option<Complex<f64>> {
        self.driving_point(freq_hz).map(|d| d.impedance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ModelFile;

    const TWO: f64 = std::f64::consts::TAU;

    /// A chain handle –(k1, c1)– m1 –(k2, c2)– m2, held by the handle alone.
    fn chain(m1: f64, m2: f64, k1: f64, c1: f64, k2: f64, c2: f64) -> Model {
        let text = format!(
            r#"[model]
name = "chain"
[parameters]
m1 = {{ value = {m1}, unit = "kg" }}
m2 = {{ value = {m2}, unit = "kg" }}
k1 = {{ value = {k1}, unit = "N/m" }}
c1 = {{ value = {c1}, unit = "N s/m" }}
k2 = {{ value = {k2}, unit = "N/m" }}
c2 = {{ value = {c2}, unit = "N s/m" }}
[bare]
coordinates = [
  {{ name = "x1", kind = "translation", inertia = ["m1"], site = "fingers" }},
  {{ name = "x2", kind = "translation", inertia = ["m2"], site = "palm" }},
]
elements = [
  {{ name = "handle-m1", k = "k1", c = "c1", deflection = {{ x1 = 1, z_hh = -1 }} }},
  {{ name = "m1-m2", k = "k2", c = "c2", deflection = {{ x2 = 1, x1 = -1 }} }},
]
"#
        );
        Model::build(&ModelFile::parse(&text, "chain.toml").unwrap(), None).unwrap()
    }

    #[test]
    fn one_mass_on_a_spring_matches_the_analytic_impedance() {
        // handle –(k, c)– m: F = (k + jωc)·(−ω²m)/(k + jωc − ω²m), Z = F/(jω)
        let (m, k, c) = (0.5, 2.0e4, 30.0);
        let text = format!(
            r#"[model]
name = "one-mass"
[parameters]
m = {{ value = {m}, unit = "kg" }}
k = {{ value = {k}, unit = "N/m" }}
c = {{ value = {c}, unit = "N s/m" }}
[bare]
coordinates = [{{ name = "x", kind = "translation", inertia = ["m"], site = "palm" }}]
elements = [{{ name = "handle-m", k = "k", c = "c", deflection = {{ x = 1, z_hh = -1 }} }}]
"#
        );
        let model = Model::build(&ModelFile::parse(&text, "one.toml").unwrap(), None).unwrap();
        for f in [3.0, 10.0, 31.8, 100.0, 500.0] {
            let w = TWO * f;
            let kc = Complex::new(k, w * c);
            let want = kc * (-w * w * m) / (kc - w * w * m) / Complex::new(0.0, w);
            let got = model.impedance(f).unwrap();
            assert!(
                (got - want).norm() < 1e-6 * want.norm(),
                "{f} Hz: {got} vs {want}"
            );
        }
    }

    #[test]
    fn two_mass_chain_matches_the_analytic_impedance_and_its_limits() {
        let (m1, m2, k1, c1, k2, c2) = (0.2, 1.0, 5.0e4, 40.0, 8.0e3, 20.0);
        let model = chain(m1, m2, k1, c1, k2, c2);
        for f in [1.0, 20.0, 80.0, 400.0] {
            let w = TWO * f;
            // m2 behind (k2, c2) loads m1 with z2 = (k2 + jωc2)(−ω²m2)/(k2 + jωc2 − ω²m2)
            // (a force per displacement), m1 adds −ω²m1, and (k1, c1) is in series with both.
            let s1 = Complex::new(k1, w * c1);
            let s2 = Complex::new(k2, w * c2);
            let load = s2 * (-w * w * m2) / (s2 - w * w * m2) - w * w * m1;
            let f_per_u = s1 * load / (s1 + load);
            let want = f_per_u / Complex::new(0.0, w);
            let got = model.impedance(f).unwrap();
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{f} Hz: {got} vs {want}"
            );
        }
        // far below both resonances the arm moves rigidly: apparent mass → m1 + m2
        let low = model.driving_point(0.05).unwrap().apparent_mass;
        assert!((low.re - (m1 + m2)).abs() < 1e-3 * (m1 + m2), "{low}");
        assert!(low.im.abs() < 1e-2);
        // far above: the springs decouple the masses, the damper to the handle remains: Z → c1
        let high = model.impedance(1e6).unwrap();
        assert!((high.re - c1).abs() < 1e-3 * c1, "{high}");
    }

    #[test]
    fn a_passive_model_absorbs_power_at_every_frequency() {
        let bare = Model::for_glove("bare").unwrap();
        let gel = Model::for_glove("gel-filled").unwrap();
        for i in 0..200 {
            let f = 2.0 * 1000f64.powf(i as f64 / 199.0);
            assert!(bare.impedance(f).unwrap().re > 0.0, "{f}");
            assert!(gel.impedance(f).unwrap().re > 0.0, "{f}");
        }
    }

    #[test]
    fn the_seed_bare_model_gives_the_reference_impedance() {
        // biodynamics.md: |Z| of the seed's bare model at the ISO 10068 bands, computed there
        // from Z = F/v, F = Σ (k + jωc)(z_hh − q) over the handle elements
        let bands = [
            10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0, 200.0,
            250.0, 315.0, 400.0, 500.0,
        ];
        let want = [
            123.0, 184.0, 186.0, 185.0, 190.0, 197.0, 209.0, 209.0, 173.0, 122.0, 85.0, 59.0, 39.0,
            31.0, 28.0, 28.0, 29.0, 29.0,
        ];
        let bare = Model::for_glove("bare").unwrap();
        for (f, z) in bands.iter().zip(want) {
            let got = bare.impedance(*f).unwrap().norm();
            assert!(
                (got - z).abs() <= 0.5 + 0.005 * z,
                "{f} Hz: |Z| = {got}, want {z}"
            );
        }
        // high-frequency limit: the handle dampers c1 + c2 (the bones decouple behind k1, k2)
        let z = bare.impedance(1e6).unwrap();
        assert!((z.re - (23.85 + 6.39)).abs() < 0.01, "{z}");
    }

    #[test]
    fn glove_masses_on_the_handle_add_their_inertia() {
        let gel = Model::for_glove("gel-filled").unwrap();
        assert_eq!(gel.handle_mass_kg(), 0.0005); // m2 + m3, model.md Table 2
        let mut no_m2 = crate::Glove::builtin("gel-filled").unwrap();
        no_m2.parameters.get_mut("m2").unwrap().value = 0.0;
        let without = Model::build(&ModelFile::builtin(), Some(&no_m2)).unwrap();
        for f in [10.0, 100.0, 500.0] {
            let d = gel.impedance(f).unwrap() - without.impedance(f).unwrap();
            let want = Complex::new(0.0, TWO * f * 0.0005); // jω·m2
            assert!((d - want).norm() < 1e-9, "{f}: {d}");
        }
    }
}
