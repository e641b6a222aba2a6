//! Matrix exponential: balancing, scaling and squaring with the degree-13 Padé approximant
//! (Higham, "The scaling and squaring method for the matrix exponential revisited", SIAM J.
//! Matrix Anal. Appl. 26 (2005) 1179–1193, Algorithm 2.3 with m = 13 throughout).
//!
//! The state matrices here are badly scaled (positions next to velocities, stiff 3 g skin masses
//! on 0.4 MN/m springs give entries up to ~10⁸ s⁻²), so the matrix is first balanced with a
//! diagonal power-of-two similarity (exact in floating point), which shrinks the norm that sets
//! the number of squarings, and unbalanced afterwards.

use nalgebra::DMatrix;

/// Padé(13) coefficients b_0 … b_13.
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
/// Largest 1-norm for which Padé(13) is accurate to unit roundoff (Higham 2005, Table 2.3).
const THETA13: f64 = 5.371920351148152;

fn norm1(a: &DMatrix<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Parlett–Reinsch balancing with powers of two: returns d with D⁻¹·A·D balanced, D = diag(d).
pub(crate) fn balance(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0; n];
    let mut b = a.clone();
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let s = c + r;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * s {
                converged = false;
                d[i] *= f;
                // B ← F⁻¹ B F with F = diag(1, …, f, …, 1): column i × f, row i ÷ f.
                for j in 0..n {
                    b[(j, i)] *= f;
                    b[(i, j)] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// e^A for a real square matrix, accurate to a few units of roundoff relative to ‖e^A‖ for the
/// well-behaved (stable, balanced) matrices the simulator builds.
///
/// # Panics
/// If `a` is not square or e^A cannot be computed (a non-finite entry); the simulator itself
/// uses the fallible form.
pub fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    assert_eq!(a.nrows(), a.ncols(), "expm needs a square matrix");
    match try_expm(a) {
        Some(e) => e,
        None => panic!("expm: the matrix has a non-finite entry or e^A overflows"),
    }
}

/// Most squarings: ‖A‖₁ up to 5.4·2¹⁰⁰ (far beyond any planned model, whose stiffest entries
/// times T stay below ~1e15).
const MAX_SQUARINGS: i32 = 100;

/// [`expm`] that returns `None` instead of panicking: a non-square or non-finite matrix, a norm
/// needing more than [`MAX_SQUARINGS`], a singular Padé denominator or a non-finite result.
pub(crate) fn try_expm(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if n != a.ncols() || a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let d = balance(a);
    // Ab = D⁻¹ A D
    let ab = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let nrm = norm1(&ab);
    if !nrm.is_finite() {
        return None;
    }
    let s = if nrm > THETA13 {
        (nrm / THETA13).log2().ceil() as i32
    } else {
        0
    };
    if s > MAX_SQUARINGS {
        return None;
    }
    let scale = 0.5f64.powi(s);
    let x = &ab * scale;
    let id = DMatrix::<f64>::identity(n, n);
    let x2 = &x * &x;
    let x4 = &x2 * &x2;
    let x6 = &x4 * &x2;
    let b = &B13;
    let u_inner = &x6 * (&x6 * b[13] + &x4 * b[11] + &x2 * b[9]);
    let u = &x * (u_inner + &x6 * b[7] + &x4 * b[5] + &x2 * b[3] + &id * b[1]);
    let v = &x6 * (&x6 * b[12] + &x4 * b[10] + &x2 * b[8])
        + &x6 * b[6]
        + &x4 * b[4]
        + &x2 * b[2]
        + &id * b[0];
    let p = &v + &u;
    let q = &v - &u;
    let mut r = q.lu().solve(&p)?;
    for _ in 0..s {
        r = &r * &r;
    }
    // e^A = D e^{Ab} D⁻¹
    let e = DMatrix::from_fn(n, n, |i, j| r[(i, j)] * d[i] / d[j]);
    e.iter().all(|v| v.is_finite()).then_some(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn rotation_and_scalar() {
        let w = 37.0;
        let a = DMatrix::from_row_slice(2, 2, &[-0.5, w, -w, -0.5]);
        let e = expm(&a);
        let g = (-0.5f64).exp();
        let want =
            DMatrix::from_row_slice(2, 2, &[g * w.cos(), g * w.sin(), -g * w.sin(), g * w.cos()]);
        assert!(rel(&e, &want) < 1e-13, "{}", rel(&e, &want));
        let z = expm(&DMatrix::zeros(3, 3));
        assert_eq!(z, DMatrix::identity(3, 3));
    }

    #[test]
    fn against_eigendecomposition_stiff() {
        // V·diag(λ)·V⁻¹ with eigenvalues spread over six decades (stiff) and a non-normal V.
        let lam = [-1.0e-2, -0.5, -3.0, -40.0, -900.0, -2.0e4];
        let n = lam.len();
        let v = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else {
                0.3 * ((i * 7 + j * 3) % 5) as f64 - 0.5
            }
        });
        let vi = v.clone().try_inverse().unwrap();
        let a = &v * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&lam)) * &vi;
        let e = expm(&a);
        let want =
            &v * DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |i, _| lam[i].exp())) * &vi;
        assert!(rel(&e, &want) < 1e-12, "{}", rel(&e, &want));
    }

    #[test]
    fn gloved_state_matrix_semigroup_and_nalgebra() {
        // e^{A·2T} = (e^{A·T})², and agreement with nalgebra's own exp() on the stiff gloved A.
        let m = havsim_model::Model::for_glove("gel-filled").unwrap();
        let ss = m.state_space(&m.sites()).unwrap();
        let t = 1.0 / 10_000.0;
        let e1 = expm(&(&ss.a * t));
        let e2 = expm(&(&ss.a * (2.0 * t)));
        assert!(rel(&(&e1 * &e1), &e2) < 1e-12, "{}", rel(&(&e1 * &e1), &e2));
        let nal = (&ss.a * t).exp();
        assert!(rel(&e1, &nal) < 1e-9, "{}", rel(&e1, &nal));
    }
}
