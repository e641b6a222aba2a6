//! The dense exact kernel (O(n²) per step, the reference form of the modal kernel) and the
//! ode_solvers Dopri5 reference integrator.

use nalgebra::{DMatrix, DVector};
use ode_solvers::{Dopri5, OutputType, System};

use crate::plan::{FEEDTHROUGH_TAPS, Plan};

/// `x[k] = Φ·x[k−1] + Σ_j (Γ0_j·u_j[k−1] + Γ1_j·u_j[k])`, `y[k] = C·x[k] + Σ_j Σ_m E_j,m·u_j[k−m]`,
/// dense: the immutable part.
#[derive(Debug, Clone)]
pub(crate) struct DenseKernel {
    n: usize,
    /// Φ row-major.
    phi: Vec<f64>,
    /// Γ0, Γ1 per input.
    g0: Vec<Vec<f64>>,
    g1: Vec<Vec<f64>>,
    /// C row-major.
    c: Vec<f64>,
    /// Feed-through taps per input, per row.
    e: Vec<Vec<[f64; FEEDTHROUGH_TAPS]>>,
    rows: usize,
}

/// One stream's state of a [`DenseKernel`].
#[derive(Debug, Clone)]
pub(crate) struct DenseState {
    x: Vec<f64>,
    xn: Vec<f64>,
    /// u_j[k−1], u_j[k−2] per input.
    u1: Vec<f64>,
    u2: Vec<f64>,
}

impl DenseState {
    pub fn reset(&mut self) {
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.u1.iter_mut().for_each(|u| *u = 0.0);
        self.u2.iter_mut().for_each(|u| *u = 0.0);
    }
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

fn taps(e: &DMatrix<f64>) -> Vec<[f64; FEEDTHROUGH_TAPS]> {
    (0..e.nrows())
        .map(|r| std::array::from_fn(|m| e[(r, m)]))
        .collect()
}

impl DenseKernel {
    pub fn new(plan: &Plan) -> DenseKernel {
        DenseKernel {
            n: plan.phi.nrows(),
            phi: row_major(&plan.phi),
            g0: plan
                .gamma0
                .iter()
                .map(|g| g.iter().copied().collect())
                .collect(),
            g1: plan
                .gamma1
                .iter()
                .map(|g| g.iter().copied().collect())
                .collect(),
            c: row_major(&plan.c),
            e: plan.e.iter().map(taps).collect(),
            rows: plan.c.nrows(),
        }
    }

    pub fn state(&self) -> DenseState {
        let m = self.g0.len();
        DenseState {
            x: vec![0.0; self.n],
            xn: vec![0.0; self.n],
            u1: vec![0.0; m],
            u2: vec![0.0; m],
        }
    }

    /// One input slice per input, all of one length; planar output.
    pub fn process(&self, st: &mut DenseState, inputs: &[&[f64]], output: &mut [f64]) {
        let n = self.n;
        let len = inputs.first().map_or(0, |u| u.len());
        for k in 0..len {
            for i in 0..n {
                // input 0 first, as the single-input kernel always did
                let mut s = self.g0[0][i] * st.u1[0] + self.g1[0][i] * inputs[0][k];
                for (j, u) in inputs.iter().enumerate().skip(1) {
                    s += self.g0[j][i] * st.u1[j] + self.g1[j][i] * u[k];
                }
                let phi = &self.phi[i * n..(i + 1) * n];
                for (p, x) in phi.iter().zip(&st.x) {
                    s += p * x;
                }
                st.xn[i] = s;
            }
            std::mem::swap(&mut st.x, &mut st.xn);
            for r in 0..self.rows {
                let c = &self.c[r * n..(r + 1) * n];
                let mut y = 0.0;
                for (c, x) in c.iter().zip(&st.x) {
                    y += c * x;
                }
                y = feedthrough(y, &self.e, r, inputs, k, &st.u1, &st.u2);
                output[r * len + k] = y;
            }
            shift_inputs(inputs, k, &mut st.u1, &mut st.u2);
        }
    }
}

/// ẋ = A·x + Σ_j B_j·(u0_j + slope_j·t) on one sample interval.
struct Interval<'a> {
    a: &'a DMatrix<f64>,
    b: &'a [DVector<f64>],
    u0: &'a [f64],
    slope: &'a [f64],
}

impl System<f64, DVector<f64>> for Interval<'_> {
    fn system(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        self.a.mul_to(x, dx);
        for ((b, u0), slope) in self.b.iter().zip(self.u0).zip(self.slope) {
            dx.axpy(u0 + slope * t, b, 1.0);
        }
    }
}

/// Relative tolerance of the Dopri5 reference.
pub(crate) const DOPRI_RTOL: f64 = 1e-11;

/// ode_solvers' Dopri5, restarted on every sample interval with the input linear inside it, so
/// its steps never straddle a kink of the input. Integrates the same continuous system (A, B′)
/// as the exact kernel and adds the same feed-through FIR, so the two differ only by the
/// integration error. The immutable part.
#[derive(Debug, Clone)]
pub(crate) struct DopriKernel {
    a: DMatrix<f64>,
    /// B′ per input.
    b: Vec<DVector<f64>>,
    c: DMatrix<f64>,
    /// Feed-through taps per input, per row.
    e: Vec<Vec<[f64; FEEDTHROUGH_TAPS]>>,
    t: f64,
    /// The model's name, for errors.
    name: String,
}

/// One stream's state of a [`DopriKernel`].
#[derive(Debug, Clone)]
pub(crate) struct DopriState {
    x: DVector<f64>,
    /// u_j[k−1], u_j[k−2] per input.
    u1: Vec<f64>,
    u2: Vec<f64>,
    /// Largest |u| so far: sets the absolute tolerance.
    u_scale: f64,
    /// Samples stepped since the start or the last reset.
    sample: u64,
    /// The first failure (sample, ode_solvers' message): outputs are NaN from there on.
    failed: Option<(u64, String)>,
}

impl DopriState {
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.u1.iter_mut().for_each(|u| *u = 0.0);
        self.u2.iter_mut().for_each(|u| *u = 0.0);
        self.u_scale = 0.0;
        self.sample = 0;
        self.failed = None;
    }
}

impl DopriKernel {
    pub fn new(plan: &Plan, name: &str) -> DopriKernel {
        DopriKernel {
            a: plan.a.clone(),
            b: plan.b.clone(),
            c: plan.c.clone(),
            e: plan.e.iter().map(taps).collect(),
            t: 1.0 / plan.sample_rate_hz,
            name: name.to_string(),
        }
    }

    pub fn state(&self) -> DopriState {
        DopriState {
            x: DVector::zeros(self.a.nrows()),
            u1: vec![0.0; self.b.len()],
            u2: vec![0.0; self.b.len()],
            u_scale: 0.0,
            sample: 0,
            failed: None,
        }
    }

    pub fn status(&self, st: &DopriState) -> Result<(), crate::SimError> {
        match &st.failed {
            None => Ok(()),
            Some((sample, reason)) => Err(crate::SimError::Integration {
                model: self.name.clone(),
                sample: *sample,
                reason: reason.clone(),
            }),
        }
    }

    /// One input slice per input, all of one length; planar output.
    pub fn process(&self, st: &mut DopriState, inputs: &[&[f64]], output: &mut [f64]) {
        let len = inputs.first().map_or(0, |u| u.len());
        let rows = self.c.nrows();
        let mut slope = vec![0.0; inputs.len()];
        for k in 0..len {
            for u in inputs {
                st.u_scale = st.u_scale.max(u[k].abs());
            }
            if st.failed.is_some() {
                for r in 0..rows {
                    output[r * len + k] = f64::NAN;
                }
                continue;
            }
            if st.u_scale > 0.0 {
                for (j, u) in inputs.iter().enumerate() {
                    slope[j] = (u[k] - st.u1[j]) / self.t;
                }
                let sys = Interval {
                    a: &self.a,
                    b: &self.b,
                    u0: &st.u1,
                    slope: &slope,
                };
                let atol = 1e-13 * st.u_scale;
                let mut solver =
                    Dopri5::new(sys, 0.0, self.t, self.t, st.x.clone(), DOPRI_RTOL, atol);
                // Sparse output: the state at every accepted step; the last one is x(T).
                // (Dense output would interpolate the final point; see docs/simulation.md.)
                solver.set_output(OutputType::Sparse);
                let outcome = solver.integrate();
                match (outcome, solver.y_out().last()) {
                    (Ok(_), Some(x)) => st.x.copy_from(x),
                    (Err(e), _) => st.failed = Some((st.sample, e.to_string())),
                    (Ok(_), None) => {
                        st.failed = Some((st.sample, "no state at the end of the interval".into()))
                    }
                }
                if st.failed.is_some() {
                    for r in 0..rows {
                        output[r * len + k] = f64::NAN;
                    }
                    st.sample += 1;
                    continue;
                }
            }
            for r in 0..rows {
                let mut y = self.c.row(r).dot(&st.x.transpose());
                y = feedthrough(y, &self.e, r, inputs, k, &st.u1, &st.u2);
                output[r * len + k] = y;
            }
            shift_inputs(inputs, k, &mut st.u1, &mut st.u2);
            st.sample += 1;
        }
    }
}

/// `y` plus output row `r`'s band-correction feed-through of every input at sample `k`:
/// e0·u[k] + e1·u[k−1] + e2·u[k−2], added in input order (the order the kernels always used).
#[inline]
fn feedthrough(
    mut y: f64,
    e: &[Vec<[f64; FEEDTHROUGH_TAPS]>],
    r: usize,
    inputs: &[&[f64]],
    k: usize,
    u1: &[f64],
    u2: &[f64],
) -> f64 {
    for (j, u) in inputs.iter().enumerate() {
        let e = &e[j][r];
        y = y + e[0] * u[k] + e[1] * u1[j] + e[2] * u2[j];
    }
    y
}

/// Moves every input's history one sample on: u[k−2] ← u[k−1] ← u[k].
#[inline]
fn shift_inputs(inputs: &[&[f64]], k: usize, u1: &mut [f64], u2: &mut [f64]) {
    for (j, u) in inputs.iter().enumerate() {
        u2[j] = u1[j];
        u1[j] = u[k];
    }
}
