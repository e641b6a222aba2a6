//! The dense exact kernel (O(n²) per step, the reference form of the modal kernel) and the
//! ode_solvers Dopri5 reference integrator.

use nalgebra::{DMatrix, DVector};
use ode_solvers::{Dopri5, OutputType, System};

use crate::plan::{FEEDTHROUGH_TAPS, Plan};

/// `x[k] = Φ·x[k−1] + Γ0·u[k−1] + Γ1·u[k]`, `y[k] = C·x[k] + Σ E_m·u[k−m]`, dense.
#[derive(Debug, Clone)]
pub(crate) struct DenseKernel {
    n: usize,
    /// Φ row-major.
    phi: Vec<f64>,
    g0: Vec<f64>,
    g1: Vec<f64>,
    /// C row-major.
    c: Vec<f64>,
    e: Vec<[f64; FEEDTHROUGH_TAPS]>,
    x: Vec<f64>,
    xn: Vec<f64>,
    u1: f64,
    u2: f64,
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
        let n = plan.phi.nrows();
        DenseKernel {
            n,
            phi: row_major(&plan.phi),
            g0: plan.gamma0.iter().copied().collect(),
            g1: plan.gamma1.iter().copied().collect(),
            c: row_major(&plan.c),
            e: taps(&plan.e),
            x: vec![0.0; n],
            xn: vec![0.0; n],
            u1: 0.0,
            u2: 0.0,
        }
    }

    pub fn reset(&mut self) {
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.u1 = 0.0;
        self.u2 = 0.0;
    }

    pub fn process(&mut self, input: &[f64], output: &mut [f64]) {
        let n = self.n;
        let len = input.len();
        let rows = self.e.len();
        for (k, &u) in input.iter().enumerate() {
            for i in 0..n {
                let mut s = self.g0[i] * self.u1 + self.g1[i] * u;
                let phi = &self.phi[i * n..(i + 1) * n];
                for (p, x) in phi.iter().zip(&self.x) {
                    s += p * x;
                }
                self.xn[i] = s;
            }
            std::mem::swap(&mut self.x, &mut self.xn);
            for r in 0..rows {
                let c = &self.c[r * n..(r + 1) * n];
                let mut y = 0.0;
                for (c, x) in c.iter().zip(&self.x) {
                    y += c * x;
                }
                let e = &self.e[r];
                output[r * len + k] = y + e[0] * u + e[1] * self.u1 + e[2] * self.u2;
            }
            self.u2 = self.u1;
            self.u1 = u;
        }
    }
}

/// ẋ = A·x + B·(u0 + slope·t) on one sample interval.
struct Interval<'a> {
    a: &'a DMatrix<f64>,
    b: &'a DVector<f64>,
    u0: f64,
    slope: f64,
}

impl System<f64, DVector<f64>> for Interval<'_> {
    fn system(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        let u = self.u0 + self.slope * t;
        self.a.mul_to(x, dx);
        dx.axpy(u, self.b, 1.0);
    }
}

/// Relative tolerance of the Dopri5 reference.
pub(crate) const DOPRI_RTOL: f64 = 1e-11;

/// ode_solvers' Dopri5, restarted on every sample interval with the input linear inside it, so
/// its steps never straddle a kink of the input. Integrates the same continuous system (A, B′)
/// as the exact kernel and adds the same feed-through FIR, so the two differ only by the
/// integration error.
#[derive(Debug, Clone)]
pub(crate) struct DopriKernel {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DMatrix<f64>,
    e: Vec<[f64; FEEDTHROUGH_TAPS]>,
    t: f64,
    x: DVector<f64>,
    u1: f64,
    u2: f64,
    /// Largest |u| so far: sets the absolute tolerance.
    u_scale: f64,
    /// The model's name, for errors.
    name: String,
    /// Samples stepped since the start or the last reset.
    sample: u64,
    /// The first failure (sample, ode_solvers' message): outputs are NaN from there on.
    failed: Option<(u64, String)>,
}

impl DopriKernel {
    pub fn new(plan: &Plan, name: &str) -> DopriKernel {
        DopriKernel {
            a: plan.a.clone(),
            b: plan.b.clone(),
            c: plan.c.clone(),
            e: taps(&plan.e),
            t: 1.0 / plan.sample_rate_hz,
            x: DVector::zeros(plan.a.nrows()),
            u1: 0.0,
            u2: 0.0,
            u_scale: 0.0,
            name: name.to_string(),
            sample: 0,
            failed: None,
        }
    }

    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.u1 = 0.0;
        self.u2 = 0.0;
        self.u_scale = 0.0;
        self.sample = 0;
        self.failed = None;
    }

    pub fn status(&self) -> Result<(), crate::SimError> {
        match &self.failed {
            None => Ok(()),
            Some((sample, reason)) => Err(crate::SimError::Integration {
                model: self.name.clone(),
                sample: *sample,
                reason: reason.clone(),
            }),
        }
    }

    pub fn process(&mut self, input: &[f64], output: &mut [f64]) {
        let len = input.len();
        for (k, &u) in input.iter().enumerate() {
            self.u_scale = self.u_scale.max(u.abs());
            if self.failed.is_some() {
                for r in 0..self.e.len() {
                    output[r * len + k] = f64::NAN;
                }
                continue;
            }
            if self.u_scale > 0.0 {
                let sys = Interval {
                    a: &self.a,
                    b: &self.b,
                    u0: self.u1,
                    slope: (u - self.u1) / self.t,
                };
                let atol = 1e-13 * self.u_scale;
                let mut solver =
                    Dopri5::new(sys, 0.0, self.t, self.t, self.x.clone(), DOPRI_RTOL, atol);
                // Sparse output: the state at every accepted step; the last one is x(T).
                // (Dense output would interpolate the final point; see docs/simulation.md.)
                solver.set_output(OutputType::Sparse);
                let outcome = solver.integrate();
                match (outcome, solver.y_out().last()) {
                    (Ok(_), Some(x)) => self.x.copy_from(x),
                    (Err(e), _) => self.failed = Some((self.sample, e.to_string())),
                    (Ok(_), None) => {
                        self.failed =
                            Some((self.sample, "no state at the end of the interval".into()))
                    }
                }
                if self.failed.is_some() {
                    for r in 0..self.e.len() {
                        output[r * len + k] = f64::NAN;
                    }
                    self.sample += 1;
                    continue;
                }
            }
            for r in 0..self.e.len() {
                let y = self.c.row(r).dot(&self.x.transpose());
                let e = &self.e[r];
                output[r * len + k] = y + e[0] * u + e[1] * self.u1 + e[2] * self.u2;
            }
            self.u2 = self.u1;
            self.u1 = u;
            self.sample += 1;
        }
    }
}
