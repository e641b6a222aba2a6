//! Natural frequencies, damping ratios and mode shapes.
//!
//! Undamped modes solve K φ = ω² M φ (M is diagonal: the symmetric problem
//! M^-½ K M^-½ is solved instead). Damped modes are the eigenvalues λ = −ζω_n ± jω_d of the
//! state matrix A; each complex pair gives ω_n = |λ|, ζ = −Re λ / |λ|, f_d = Im λ / 2π. Real
//! eigenvalues are overdamped motions, reported by their time constant.

use nalgebra::{Complex, DMatrix, DVector};

use crate::Model;

/// An undamped natural mode.
#[derive(Debug, Clone, PartialEq)]
pub struct UndampedMode {
    /// Undamped natural frequency, Hz.
    pub freq_hz: f64,
    /// The coordinate with the largest share of the mode's kinetic energy.
    pub dominant: String,
}

/// A damped (complex) mode.
#[derive(Debug, Clone, PartialEq)]
pub struct DampedMode {
    /// Damped natural frequency f_d = Im λ / 2π, Hz.
    pub damped_freq_hz: f64,
    /// Natural frequency |λ| / 2π, Hz.
    pub natural_freq_hz: f64,
    /// Damping ratio ζ = −Re λ / |λ|, dimensionless.
    pub damping_ratio: f64,
    /// The coordinate with the largest share of the mode's kinetic energy.
    pub dominant: String,
}

/// All modes of a model, sorted by frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Undamped modes, one per degree of freedom.
    pub undamped: Vec<UndampedMode>,
    /// Underdamped modes (complex-conjugate eigenvalue pairs).
    pub damped: Vec<DampedMode>,
    /// Overdamped motions: time constants −1/λ, s, of the real eigenvalues.
    pub overdamped_time_constants_s: Vec<f64>,
}

fn dominant(model: &Model, energy: impl Fn(usize) -> f64) -> String {
    let n = model.dof();
    let best = (0..n)
        .max_by(|&a, &b| energy(a).total_cmp(&energy(b)))
        .unwrap_or(0);
    model.coordinates[best].name.clone()
}

pub(crate) fn modes(model: &Model) -> Modes {
    let mats = &model.matrices;
    let n = model.dof();
    let m_isqrt = mats.m.diagonal().map(|m| 1.0 / m.sqrt());
    let kt = DMatrix::from_fn(n, n, |i, j| m_isqrt[i] * mats.k[(i, j)] * m_isqrt[j]);
    let eig = kt.symmetric_eigen();
    let mut undamped: Vec<UndampedMode> = (0..n)
        .map(|r| {
            let w2 = eig.eigenvalues[r].max(0.0);
            // mass-normalised shape ψ = M^½ φ: its squares are the kinetic-energy shares.
            let psi = eig.eigenvectors.column(r);
            UndampedMode {
                freq_hz: w2.sqrt() / (2.0 * std::f64::consts::PI),
                dominant: dominant(model, |i| psi[i] * psi[i]),
            }
        })
        .collect();
    undamped.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));

    let ss = crate::StateSpace::from_second_order(mats, &[], Vec::new());
    let lambdas = ss.a.complex_eigenvalues();
    let mut damped = Vec::new();
    let mut overdamped = Vec::new();
    for lam in lambdas.iter() {
        let scale = lam.norm().max(1.0);
        if lam.im.abs() <= 1e-9 * scale {
            if lam.re < 0.0 {
                overdamped.push(-1.0 / lam.re);
            }
            continue;
        }
        if lam.im < 0.0 {
            continue;
        }
        let shape = eigenvector(&ss.a, *lam);
        damped.push(DampedMode {
            damped_freq_hz: lam.im / (2.0 * std::f64::consts::PI),
            natural_freq_hz: lam.norm() / (2.0 * std::f64::consts::PI),
            damping_ratio: -lam.re / lam.norm(),
            dominant: dominant(model, |i| {
                shape
                    .as_ref()
                    .map_or(0.0, |v| v[i].norm_sqr() * mats.m[(i, i)])
            }),
        });
    }
    damped.sort_by(|a, b| a.natural_freq_hz.total_cmp(&b.natural_freq_hz));
    overdamped.sort_by(|a, b| b.total_cmp(a));
    Modes {
        undamped,
        damped,
        overdamped_time_constants_s: overdamped,
    }
}

/// The displacement part of A's eigenvector for λ, by one step of inverse iteration.
fn eigenvector(a: &DMatrix<f64>, lam: Complex<f64>) -> Option<DVector<Complex<f64>>> {
    let n2 = a.nrows();
    let shift = lam * Complex::new(1.0 + 1e-9, 1e-9);
    let mut m = a.map(|x| Complex::new(x, 0.0));
    for i in 0..n2 {
        m[(i, i)] -= shift;
    }
    let rhs = DVector::from_element(n2, Complex::new(1.0, 0.0));
    let v = m.lu().solve(&rhs)?;
    Some(v.rows(0, n2 / 2).into_owned())
}
