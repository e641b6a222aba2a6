//! Exact first-order-hold discretisation and the band correction.
//!
//! # Discretisation
//! For `ẋ = A·x + B·u` with u linear between samples, one step of length T is exact:
//! `x[k+1] = Φ·x[k] + Γ0·u[k] + Γ1·u[k+1]`, and Φ, Γ0, Γ1 are blocks of one matrix exponential
//! of an augmented matrix (Van Loan). We use the 3n-wide form
//! `exp([[A·T, I·T, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Q0+Q1, Q1], …]`, so that
//! Γ0 = Q0·B and Γ1 = Q1·B for *any* input vector B (the band correction below needs that).
//!
//! # Band correction
//! A sampled input does not say what happens between samples; the frequency-domain truth
//! `T_site(jω)` corresponds to the band-limited reading of the samples, which first-order hold
//! approximates with a sinc² droop (−5 % at 1250 Hz at 10 kHz). The correction keeps the exact
//! FOH step of the same A (same poles, same stability) and fits, by weighted linear least squares
//! over 0.5 Hz … min(1400 Hz, 0.35·fs), a replacement input vector B′ and a three-tap causal
//! feed-through FIR E per site, so that the discrete response
//! `H_d(z) = C·(zI − Φ)⁻¹·(Q0 + z·Q1)·B′ + Σ_m E_m·z⁻ᵐ` matches `T_site(jω)` in magnitude
//! and phase. DC is pinned (static gain exact). The corrected simulator is therefore *the exact
//! FOH simulation of the continuous system (A, B′, C) plus a causal FIR on the input*: any
//! integrator (ode_solvers' Dopri5 included) can run the identical pipeline. No latency.

use nalgebra::{Complex, DMatrix, DVector};

use crate::expm::try_expm;
use havsim_model::{Site, StateSpace};

/// One-third-octave band centres over which accuracy is measured (Hz): havsim-iso's table.
pub use havsim_iso::THIRD_OCTAVE_CENTRES_HZ;

/// Number of feed-through taps of the band correction (u[k], u[k−1], u[k−2]).
pub const FEEDTHROUGH_TAPS: usize = 3;

/// How closely the discrete simulator reproduces the model's frequency response
/// (`Model::transmissibility`) over the one-third-octave centres 6.3–1250 Hz, every site.
/// Computed analytically from the discrete transfer function when the simulator is planned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Worst | |H_d| / |T_site| − 1 |, as a fraction (0.005 = 0.5 %).
    pub max_magnitude_error: f64,
    /// Worst |arg(H_d / T_site)|, radians.
    pub max_phase_error_rad: f64,
    /// Band centre (Hz) where the magnitude error is worst.
    pub worst_freq_hz: f64,
    /// Site where the magnitude error is worst.
    pub worst_site: Site,
}

/// Everything a kernel needs: `x[k] = Φ·x[k−1] + Σ_j (Γ0_j·u_j[k−1] + Γ1_j·u_j[k])`,
/// `y[k] = C·x[k] + Σ_j Σ_m E_j[:, m]·u_j[k−m]`, with one Γ0_j, Γ1_j, E_j per input j. Each
/// input is planned on its own (the band correction fits one column of B′ and one FIR per
/// input), so a single-input plan is exactly what it always was.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    pub sample_rate_hz: f64,
    pub a: DMatrix<f64>,
    /// Input vectors of the continuous system actually simulated (B′ when corrected, else B),
    /// one per input.
    pub b: Vec<DVector<f64>>,
    pub c: DMatrix<f64>,
    pub phi: DMatrix<f64>,
    pub gamma0: Vec<DVector<f64>>,
    pub gamma1: Vec<DVector<f64>>,
    /// Feed-through FIR per input, sites × FEEDTHROUGH_TAPS (zero when uncorrected).
    pub e: Vec<DMatrix<f64>>,
    pub outputs: Vec<Site>,
    pub accuracy: Accuracy,
}

/// The continuous response of every output (rows) to every input (columns) at f Hz.
pub(crate) type Truth<'a> = &'a dyn Fn(f64) -> Option<DMatrix<Complex<f64>>>;

/// Column `j` of `truth(f)`, if it has `outputs` rows and more than `j` columns.
fn column_of(truth: Truth<'_>, f: f64, outputs: usize, j: usize) -> Option<Vec<Complex<f64>>> {
    let t = truth(f)?;
    (t.nrows() == outputs && j < t.ncols()).then(|| t.column(j).iter().copied().collect())
}

/// Why planning failed, in words (the caller names the model).
pub(crate) type Reason = String;

/// Most iterations the SVD may take (nalgebra's default is unbounded, and it never returns on
/// some badly scaled matrices): per column, far more than the ~2 a converging SVD needs.
fn svd_iterations(cols: usize) -> usize {
    1000 + 200 * cols
}

fn finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Φ, Q0, Q1 for step T (see the module doc); `None` if the exponential cannot be computed.
pub(crate) fn foh_matrices(
    a: &DMatrix<f64>,
    t: f64,
) -> Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(3 * n, 3 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    for i in 0..n {
        m[(i, n + i)] = t;
        m[(n + i, 2 * n + i)] = 1.0;
    }
    let e = try_expm(&m)?;
    let phi = e.view((0, 0), (n, n)).into_owned();
    let q1 = e.view((0, 2 * n), (n, n)).into_owned();
    let q0 = e.view((0, n), (n, n)) - &q1;
    Some((phi, q0, q1))
}

fn cx(v: f64) -> Complex<f64> {
    Complex::new(v, 0.0)
}

/// `C·(zI − Φ)⁻¹·M` for complex z, M real n×k; `None` if zI − Φ is singular.
fn resolvent_times(
    phi: &DMatrix<f64>,
    c: &DMatrix<f64>,
    m: &DMatrix<Complex<f64>>,
    z: Complex<f64>,
) -> Option<DMatrix<Complex<f64>>> {
    let n = phi.nrows();
    let zi = DMatrix::from_fn(n, n, |i, j| {
        let d = if i == j { z } else { cx(0.0) };
        d - cx(phi[(i, j)])
    });
    let x = zi.lu().solve(m)?;
    Some(c.map(cx) * x)
}

impl Plan {
    /// Plans the simulation of `ss` at `sample_rate_hz`; `correct` enables the band correction.
    /// `truth(f)` is the continuous response of every output to every input at f Hz
    /// (f = 0: the static gain):
    /// the band correction is fitted to it and the accuracy measured against it. Pass the
    /// model's second-order response: `ss.freqresp` loses every digit on stiff gloves (B grows
    /// like c², 10²¹ at c = 10⁸ N·s/m, and it is 480 % off there), while the FOH step itself
    /// stays exact. Fails, with the reason, if a matrix is not finite or a decomposition does
    /// not converge.
    pub fn new(
        ss: &StateSpace,
        sample_rate_hz: f64,
        correct: bool,
        truth: Truth<'_>,
    ) -> Result<Plan, Reason> {
        if !(finite(&ss.a) && ss.b.iter().all(|v| v.is_finite()) && finite(&ss.c)) {
            return Err(
                "its state-space matrices are not finite (parameters too large or too small)"
                    .into(),
            );
        }
        let t = 1.0 / sample_rate_hz;
        let (phi, q0, q1) = foh_matrices(&ss.a, t).ok_or_else(|| {
            format!("the matrix exponential e^(A·T) at {sample_rate_hz} Hz cannot be computed (too stiff or not finite)")
        })?;
        let s = ss.c.nrows();
        let (mut b, mut e, mut gamma0, mut gamma1) = (vec![], vec![], vec![], vec![]);
        for j in 0..ss.n_inputs() {
            let (bj, ej) = if correct {
                let truth_j = |f: f64| column_of(truth, f, s, j);
                fit_correction(&ss.c, sample_rate_hz, &phi, &q0, &q1, &truth_j)?
            } else {
                (
                    ss.b.column(j).into_owned(),
                    DMatrix::zeros(s, FEEDTHROUGH_TAPS),
                )
            };
            let (g0, g1) = (&q0 * &bj, &q1 * &bj);
            if !(finite(&phi) && finite(&ej) && g0.iter().chain(g1.iter()).all(|v| v.is_finite())) {
                return Err(
                    "its discretised matrices (Φ, Γ0, Γ1, feed-through) are not finite".into(),
                );
            }
            b.push(bj);
            e.push(ej);
            gamma0.push(g0);
            gamma1.push(g1);
        }
        let mut plan = Plan {
            sample_rate_hz,
            a: ss.a.clone(),
            b,
            c: ss.c.clone(),
            phi,
            gamma0,
            gamma1,
            e,
            outputs: ss.outputs.clone(),
            accuracy: Accuracy {
                max_magnitude_error: 0.0,
                max_phase_error_rad: 0.0,
                worst_freq_hz: 0.0,
                worst_site: ss.outputs.first().copied().unwrap_or(Site::FINGERS),
            },
        };
        plan.accuracy = plan.measure_by(&THIRD_OCTAVE_CENTRES_HZ, truth);
        Ok(plan)
    }

    /// Discrete frequency response of every output (rows) to every input (columns) at
    /// `freq_hz`; `None` if it does not exist (a pole on the unit circle).
    pub fn response(&self, freq_hz: f64) -> Option<DMatrix<Complex<f64>>> {
        let z = Complex::from_polar(
            1.0,
            2.0 * std::f64::consts::PI * freq_hz / self.sample_rate_hz,
        );
        let mut h = DMatrix::zeros(self.c.nrows(), self.gamma0.len());
        for (j, ((g0, g1), e)) in self
            .gamma0
            .iter()
            .zip(&self.gamma1)
            .zip(&self.e)
            .enumerate()
        {
            let g = DMatrix::from_fn(self.phi.nrows(), 1, |i, _| cx(g0[i]) + z * g1[i]);
            let r = resolvent_times(&self.phi, &self.c, &g, z)?;
            for s in 0..self.c.nrows() {
                let mut hs = r[(s, 0)];
                for m in 0..FEEDTHROUGH_TAPS {
                    hs += cx(e[(s, m)]) * z.powi(-(m as i32));
                }
                h[(s, j)] = hs;
            }
        }
        Some(h)
    }

    /// Worst error of [`Plan::response`] against the continuous truth (outputs × inputs,
    /// `None` if unknown) over `freqs`. Anything not finite (no response, a NaN) counts as an
    /// infinite error, so that it can never pass for an accurate plan.
    pub fn measure_by(
        &self,
        freqs: &[f64],
        truth: impl Fn(f64) -> Option<DMatrix<Complex<f64>>>,
    ) -> Accuracy {
        let mut acc = self.accuracy;
        acc.max_magnitude_error = 0.0;
        acc.max_phase_error_rad = 0.0;
        let outputs = self.c.nrows();
        for &f in freqs {
            let (Some(truth), Some(h)) = (truth(f), self.response(f)) else {
                acc.max_magnitude_error = f64::INFINITY;
                acc.max_phase_error_rad = f64::INFINITY;
                acc.worst_freq_hz = f;
                return acc;
            };
            if truth.shape() != h.shape() || h.nrows() != outputs {
                acc.max_magnitude_error = f64::INFINITY;
                acc.max_phase_error_rad = f64::INFINITY;
                acc.worst_freq_hz = f;
                return acc;
            };
            for (s, j) in (0..h.ncols()).flat_map(|j| (0..outputs).map(move |s| (s, j))) {
                let r = h[(s, j)] / truth[(s, j)];
                let mut mag = (r.norm() - 1.0).abs();
                let mut ph = r.arg().abs();
                if !mag.is_finite() || !ph.is_finite() {
                    (mag, ph) = (f64::INFINITY, f64::INFINITY);
                }
                if mag > acc.max_magnitude_error {
                    acc.max_magnitude_error = mag;
                    acc.worst_freq_hz = f;
                    acc.worst_site = self.outputs[s];
                }
                acc.max_phase_error_rad = acc.max_phase_error_rad.max(ph);
            }
        }
        acc
    }
}

/// Weighted least-squares fit of one input's B′ column and E (module doc), against that
/// input's `truth` (one value per output). Returns (B′, E).
fn fit_correction(
    c: &DMatrix<f64>,
    fs: f64,
    phi: &DMatrix<f64>,
    q0: &DMatrix<f64>,
    q1: &DMatrix<f64>,
    truth: &dyn Fn(f64) -> Option<Vec<Complex<f64>>>,
) -> Result<(DVector<f64>, DMatrix<f64>), Reason> {
    let n = phi.nrows();
    let s = c.nrows();
    let nt = FEEDTHROUGH_TAPS;
    let nu = n + s * nt;
    let fb = (1400.0f64).min(0.35 * fs);
    // (frequency, weight): in band (log-spaced), above band (lightly, to keep it tame), DC.
    let mut grid: Vec<(f64, f64)> = Vec::new();
    let nb = 200;
    for i in 0..nb {
        let f = 0.5 * (fb / 0.5f64).powf(i as f64 / (nb - 1) as f64);
        grid.push((f, 1.0));
    }
    let no = 60;
    for i in 0..no {
        let f = fb + (0.45 * fs - fb) * i as f64 / (no - 1) as f64;
        grid.push((f, 1e-3));
    }
    grid.push((0.0, 1e4));
    let rows = grid.len() * s * 2;
    let mut lhs = DMatrix::<f64>::zeros(rows, nu);
    let mut rhs = DVector::<f64>::zeros(rows);
    let q0c = q0.map(cx);
    let q1c = q1.map(cx);
    let dc: Vec<f64> = truth(0.0)
        .filter(|t| t.len() == s)
        .ok_or("it has no static equilibrium (singular stiffness)")?
        .iter()
        .map(|t| t.re)
        .collect();
    let mut r = 0;
    for &(f, w) in &grid {
        let truth: Vec<Complex<f64>> = if f == 0.0 {
            dc.iter().map(|&v| cx(v)).collect()
        } else {
            truth(f)
                .filter(|t| t.len() == s)
                .ok_or_else(|| format!("its frequency response at {f:.1} Hz does not exist"))?
        };
        let z = Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * f / fs);
        let m = &q0c + &q1c * z;
        let res = resolvent_times(phi, c, &m, z).ok_or_else(|| {
            format!("its discrete system has a pole on the unit circle at {f:.1} Hz")
        })?;
        let peak = truth.iter().map(|t| t.norm()).fold(0.0, f64::max);
        for si in 0..s {
            let sc = w / truth[si].norm().max(1e-6 * peak).max(1e-300);
            let mut row = vec![Complex::new(0.0, 0.0); nu];
            for j in 0..n {
                row[j] = res[(si, j)];
            }
            for m in 0..nt {
                row[n + si * nt + m] = z.powi(-(m as i32));
            }
            for (j, v) in row.iter().enumerate() {
                lhs[(r, j)] = v.re * sc;
                lhs[(r + 1, j)] = v.im * sc;
            }
            rhs[r] = truth[si].re * sc;
            rhs[r + 1] = truth[si].im * sc;
            r += 2;
        }
    }
    // Column scaling, then a truncated-SVD solve (the columns are nearly dependent).
    let scale: Vec<f64> = (0..nu)
        .map(|j| {
            let v = lhs.column(j).norm();
            if v > 0.0 { v } else { 1.0 }
        })
        .collect();
    for (j, sj) in scale.iter().enumerate() {
        lhs.column_mut(j).iter_mut().for_each(|v| *v /= sj);
    }
    if !finite(&lhs) || rhs.iter().any(|v| !v.is_finite()) {
        return Err(
            "the band-correction fit has non-finite terms (the model is too stiff or badly scaled)"
                .into(),
        );
    }
    let svd = lhs
        .try_svd(true, true, f64::EPSILON, svd_iterations(nu))
        .ok_or("the band-correction fit (an SVD) does not converge (the model is too stiff or badly scaled)")?;
    let smax = svd.singular_values.max();
    let sol = svd
        .solve(&rhs, 1e-13 * smax)
        .map_err(|e| format!("the band-correction fit cannot be solved: {e}"))?;
    let b = DVector::from_fn(n, |i, _| sol[i] / scale[i]);
    let mut e = DMatrix::from_fn(s, nt, |si, m| sol[n + si * nt + m] / scale[n + si * nt + m]);
    // Pin the static gain exactly: H_d(1) = C·(I − Φ)⁻¹·(Q0 + Q1)·B′ + Σ_m E_m = −C·A⁻¹·B.
    let id = DMatrix::<f64>::identity(n, n);
    let x = (&id - phi)
        .lu()
        .solve(&((q0 + q1) * &b))
        .ok_or("I − Φ is singular (a state that never decays)")?;
    let h1 = c * x;
    for si in 0..s {
        let sum: f64 = e.row(si).iter().sum();
        e[(si, 0)] += dc[si] - h1[si] - sum;
    }
    Ok((b, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expm::expm;
    use havsim_model::Model;

    #[test]
    fn van_loan_forms_agree() {
        // The (n+2)-wide augmented matrix of the brief gives the same Γ0, Γ1 as Q0·B, Q1·B.
        let m = Model::for_glove("air-bladder").unwrap();
        let ss = m.state_space(&m.sites()).unwrap();
        let n = ss.a.nrows();
        let t = 1.0 / 12_800.0;
        let mut aug = DMatrix::zeros(n + 2, n + 2);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * t));
        for i in 0..n {
            aug[(i, n)] = ss.b[(i, 0)] * t;
        }
        aug[(n, n + 1)] = 1.0;
        let e = expm(&aug);
        let g1 = e.view((0, n + 1), (n, 1)).into_owned();
        let g0 = e.view((0, n), (n, 1)) - &g1;
        let (phi, q0, q1) = foh_matrices(&ss.a, t).unwrap();
        let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).norm() / b.norm();
        assert!(rel(&phi, &e.view((0, 0), (n, n)).into_owned()) < 1e-12);
        assert!((&q0 * &ss.b - &g0).norm() < 1e-11 * g0.norm());
        assert!((&q1 * &ss.b - &g1).norm() < 1e-11 * g1.norm());
    }

    #[test]
    fn freqresp_is_model_transmissibility() {
        let m = Model::for_glove("gel-filled").unwrap();
        let ss = m.state_space(&m.sites()).unwrap();
        for f in [6.3, 100.0, 1250.0] {
            let h = ss.freqresp(f).unwrap();
            for (i, s) in ss.outputs.iter().enumerate() {
                let t = m.transmissibility(*s, f).unwrap();
                assert!((h[i] - t).norm() < 1e-9 * t.norm());
            }
        }
    }
}
