//! State-space form of the model with the handle accelerations as inputs.
//!
//! `model.md`, "Transmissibility and the time-domain input": with x1 = q and
//! x2 = q̇ − M⁻¹·c_in·u,
//!
//! ```text
//! A = [[0, I], [−M⁻¹K, −M⁻¹C]]
//! B = [[M⁻¹c_in], [M⁻¹(k_in − C·M⁻¹c_in)]]
//! y = C_out·x = selected entries of x1
//! ```
//!
//! u is the handle acceleration (m/s²; one column of B, c_in and k_in per handle input, z_hh
//! alone by default) and y the body-site accelerations (m/s²): for a linear
//! time-invariant model the acceleration transmissibility equals the displacement one, so the
//! measured acceleration is never integrated.

use nalgebra::{Complex, DMatrix, DVector};

use crate::Site;

/// Continuous-time state space `ẋ = A·x + B·u`, `y = C·x` (no feed-through), one input per
/// handle input of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix, n×n (n = 2 × degrees of freedom), 1/s units mixed per block.
    pub a: DMatrix<f64>,
    /// Input matrix, n × inputs (one column per handle input).
    pub b: DMatrix<f64>,
    /// Output matrix, one row per entry of `outputs`.
    pub c: DMatrix<f64>,
    /// The body site each output row measures, in row order.
    pub outputs: Vec<Site>,
}

impl StateSpace {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs (columns of B).
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Frequency response `C·(jωI − A)⁻¹·B` at `freq_hz`: outputs × inputs (one column for a
    /// single-input model, so `h[s]` is output s).
    ///
    /// An independent route to the transmissibility (the model's own
    /// [`crate::Model::input_responses`] solves the second-order form); tests compare the two.
    pub fn freqresp(&self, freq_hz: f64) -> Option<DMatrix<Complex<f64>>> {
        let n = self.n_states();
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        let mut m = DMatrix::<Complex<f64>>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = Complex::new(-self.a[(i, j)], 0.0);
            }
            m[(i, i)] += Complex::new(0.0, w);
        }
        let lu = m.lu();
        let c = self.c.map(|v| Complex::new(v, 0.0));
        let cols = (0..self.n_inputs())
            .map(|j| {
                let b = self.b.column(j).map(|v| Complex::new(v, 0.0));
                Some(&c * lu.solve(&b)?)
            })
            .collect::<Option<Vec<_>>>()?;
        Some(DMatrix::from_columns(&cols))
    }
}

impl StateSpace {
    /// Builds (A, B, C) from second-order matrices; `rows` are the coordinate indices measured.
    pub(crate) fn from_second_order(
        mats: &crate::Matrices,
        rows: &[usize],
        outputs: Vec<Site>,
    ) -> StateSpace {
        let n = mats.m.nrows();
        // M is diagonal and positive (checked at assembly), so its inverse is exact.
        let m_inv = DMatrix::from_diagonal(&mats.m.diagonal().map(|m| 1.0 / m));
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-(&m_inv * &mats.k)));
        a.view_mut((n, n), (n, n)).copy_from(&(-(&m_inv * &mats.c)));
        let mut b = DMatrix::zeros(2 * n, mats.k_in.ncols());
        for j in 0..b.ncols() {
            // per column, as vectors: the single-input B is bit for bit what it always was
            let c_in: DVector<f64> = mats.c_in.column(j).into_owned();
            let k_in: DVector<f64> = mats.k_in.column(j).into_owned();
            let b1 = &m_inv * &c_in;
            let b2 = &m_inv * (&k_in - &mats.c * &b1);
            b.view_mut((0, j), (n, 1)).copy_from(&b1);
            b.view_mut((n, j), (n, 1)).copy_from(&b2);
        }
        let mut c = DMatrix::zeros(rows.len(), 2 * n);
        for (r, &i) in rows.iter().enumerate() {
            c[(r, i)] = 1.0;
        }
        StateSpace { a, b, c, outputs }
    }
}
