//! Real block-diagonal (modal) form of a [`Plan`] and the fused stepping kernel.
//!
//! Φ = W·Λ·W⁻¹ with W built from the eigenvectors of A: each complex pair λ = a ± jb with
//! eigenvector vr ± j·vi contributes the columns (vr, vi) and the 2×2 block
//! `e^{aT}·[[cos bT, sin bT], [−sin bT, cos bT]]`; real eigenvalues are packed two to a 2×2
//! diagonal block. In z = W⁻¹·x a step costs O(n) instead of O(n²), the output matrix is folded
//! in (C·W), and all blocks of several models can be stepped together in SIMD lanes
//! (`LANES` blocks per group, structure of arrays).
//!
//! Plan apart from state: a [`ModalBank`] is immutable (shared behind an `Arc` by every stream
//! of a plan); a [`ModalState`] is one stream's z′ and input history. Single-input banks step
//! with the original fused kernel; a bank with more inputs adds each further input's term with
//! the same fused multiply-adds, so input 0 alone is bit for bit the single-input result.

use nalgebra::{Complex, DMatrix, DVector};

use crate::isa::{Isa, Kind};
use crate::plan::{FEEDTHROUGH_TAPS, Plan};

/// Blocks per group: one 512-bit vector of f64 per coefficient.
pub(crate) const LANES: usize = 8;

/// Samples per chunk of the chunked kernel: the recurrence runs a chunk, then the output rows
/// run over it with samples in SIMD lanes (no horizontal sum per row and sample). 32 keeps the
/// scratch of three groups (24 KB) in L1.
const CHUNK: usize = 32;

/// The modal form of one plan: 2×2 blocks, their inputs and the folded output rows.
#[derive(Debug, Clone)]
pub(crate) struct ModalForm {
    /// (a11, a12, a21, a22) per block.
    pub blocks: Vec<[f64; 4]>,
    /// Per input, (hr, hi) per block: input u[k−1] of the folded state z′[k] = z[k] − g1·u[k],
    /// which obeys z′[k] = Λ·z′[k−1] + (g0 + Λ·g1)·u[k−1]; the C·g1·u[k] term moves into `e[0]`.
    pub inputs: Vec<Vec<[f64; 2]>>,
    /// Per output row: (cr, ci) per block.
    pub rows: Vec<Vec<[f64; 2]>>,
    /// Per input, per output row: feed-through taps.
    pub e: Vec<Vec<[f64; FEEDTHROUGH_TAPS]>>,
}

fn null_vector(a: &DMatrix<f64>, lam: Complex<f64>) -> Option<DVector<Complex<f64>>> {
    let n = a.nrows();
    let m = DMatrix::from_fn(n, n, |i, j| {
        let d = if i == j { lam } else { Complex::new(0.0, 0.0) };
        Complex::new(a[(i, j)], 0.0) - d
    });
    // bounded: nalgebra's plain svd() never returns on some badly scaled matrices
    let svd = m.try_svd(false, true, f64::EPSILON, 1000 + 200 * n)?;
    let vt = svd.v_t?;
    let (imin, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (i, &s)| if s < b.1 { (i, s) } else { b },
            );
    let mut v = DVector::from_fn(n, |j, _| vt[(imin, j)].conj());
    // Normalise: largest component real and positive, unit norm.
    let (jmax, _) =
        v.iter().enumerate().fold(
            (0, 0.0),
            |b, (j, c)| if c.norm() > b.1 { (j, c.norm()) } else { b },
        );
    let ph = v[jmax].conj() / v[jmax].norm();
    v *= ph;
    let nv = v.norm();
    let v = v / Complex::new(nv, 0.0);
    v.iter()
        .all(|c| c.re.is_finite() && c.im.is_finite())
        .then_some(v)
}

impl ModalForm {
    /// Decomposes `plan`; `None` if A is defective or too ill-conditioned for the modal form to
    /// reproduce Φ to 1e-9 (the caller then steps the dense form).
    pub fn new(plan: &Plan) -> Option<ModalForm> {
        // Eigenvectors of the balanced D⁻¹·A·D (W = D·W_b): far better conditioned than those
        // of A, whose position and velocity states differ in scale by ~10⁴.
        let d = crate::expm::balance(&plan.a);
        let n = plan.a.nrows();
        let ab = DMatrix::from_fn(n, n, |i, j| plan.a[(i, j)] * d[j] / d[i]);
        let a = &ab;
        let t = 1.0 / plan.sample_rate_hz;
        if a.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let eig = a
            .clone()
            .try_schur(f64::EPSILON, 1000 + 200 * n)?
            .complex_eigenvalues();
        let scale = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
        let tol = 1e-9 * scale;
        let mut complex: Vec<Complex<f64>> = eig.iter().copied().filter(|l| l.im > tol).collect();
        let mut real: Vec<f64> = eig
            .iter()
            .filter(|l| l.im.abs() <= tol)
            .map(|l| l.re)
            .collect();
        complex.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
        real.sort_by(|x, y| x.total_cmp(y));
        if 2 * complex.len() + real.len() != n {
            return None;
        }
        let mut w = DMatrix::<f64>::zeros(n, n);
        let mut blocks = Vec::new();
        let mut col = 0;
        for &l in &complex {
            let v = null_vector(a, l)?;
            for i in 0..n {
                w[(i, col)] = v[i].re;
                w[(i, col + 1)] = v[i].im;
            }
            let r = (l.re * t).exp();
            let (s, c) = (l.im * t).sin_cos();
            blocks.push([r * c, r * s, -r * s, r * c]);
            col += 2;
        }
        for pair in real.chunks(2) {
            for (k, &l) in pair.iter().enumerate() {
                let v = null_vector(a, Complex::new(l, 0.0))?;
                for i in 0..n {
                    w[(i, col + k)] = v[i].re;
                }
            }
            let l2 = if pair.len() == 2 {
                (pair[1] * t).exp()
            } else {
                0.0
            };
            blocks.push([(pair[0] * t).exp(), 0.0, 0.0, l2]);
            col += 2;
        }
        // An odd number of real eigenvalues leaves the last block's second coordinate unused:
        // W gets a padding column only in the reduced system below (not here).
        let used = col - (real.len() % 2);
        let w = DMatrix::from_fn(n, used, |i, j| w[(i, j)] * d[i]);
        let wi = w.clone().try_inverse()?;
        // Check W·Λ·W⁻¹ = Φ.
        let mut lam = DMatrix::<f64>::zeros(used, used);
        for (b, blk) in blocks.iter().enumerate() {
            let i = 2 * b;
            lam[(i, i)] = blk[0];
            if i + 1 < used {
                lam[(i, i + 1)] = blk[1];
                lam[(i + 1, i)] = blk[2];
                lam[(i + 1, i + 1)] = blk[3];
            }
        }
        let recon = &w * &lam * &wi;
        let miss = (&recon - &plan.phi).norm();
        if miss.is_nan() || miss > 1e-9 * plan.phi.norm() {
            return None;
        }
        let cw = &plan.c * &w;
        let get = |v: &DVector<f64>, i: usize| if i < used { v[i] } else { 0.0 };
        let rows: Vec<Vec<[f64; 2]>> = (0..cw.nrows())
            .map(|r| {
                (0..blocks.len())
                    .map(|b| {
                        let ci = if 2 * b + 1 < used {
                            cw[(r, 2 * b + 1)]
                        } else {
                            0.0
                        };
                        [cw[(r, 2 * b)], ci]
                    })
                    .collect()
            })
            .collect();
        let mut inputs = Vec::with_capacity(plan.gamma0.len());
        let mut e = Vec::with_capacity(plan.gamma0.len());
        for ((gamma0, gamma1), plan_e) in plan.gamma0.iter().zip(&plan.gamma1).zip(&plan.e) {
            let g0 = &wi * gamma0;
            let g1 = &wi * gamma1;
            let g1v = |i: usize| get(&g1, i);
            inputs.push(
                (0..blocks.len())
                    .map(|b| {
                        let [a11, a12, a21, a22] = blocks[b];
                        let (g1r, g1i) = (g1v(2 * b), g1v(2 * b + 1));
                        [
                            get(&g0, 2 * b) + a11 * g1r + a12 * g1i,
                            get(&g0, 2 * b + 1) + a21 * g1r + a22 * g1i,
                        ]
                    })
                    .collect::<Vec<[f64; 2]>>(),
            );
            e.push(
                (0..plan_e.nrows())
                    .map(|r| {
                        let mut e: [f64; FEEDTHROUGH_TAPS] =
                            std::array::from_fn(|m| plan_e[(r, m)]);
                        e[0] += rows[r]
                            .iter()
                            .enumerate()
                            .map(|(b, c)| c[0] * g1v(2 * b) + c[1] * g1v(2 * b + 1))
                            .sum::<f64>();
                        e
                    })
                    .collect::<Vec<_>>(),
            );
        }
        let all_finite = blocks.iter().flatten().all(|v| v.is_finite())
            && inputs
                .iter()
                .flatten()
                .flatten()
                .all(|v: &f64| v.is_finite())
            && rows.iter().flatten().flatten().all(|v| v.is_finite())
            && e.iter().flatten().flatten().all(|v: &f64| v.is_finite());
        if !all_finite {
            return None;
        }
        Some(ModalForm {
            blocks,
            inputs,
            rows,
            e,
        })
    }
}

/// `LANES` 2×2 blocks, structure of arrays, with input 0's coefficients.
#[derive(Debug, Clone, Copy, Default)]
struct Group {
    a11: [f64; LANES],
    a12: [f64; LANES],
    a21: [f64; LANES],
    a22: [f64; LANES],
    hr: [f64; LANES],
    hi: [f64; LANES],
}

/// One further input's coefficients for the `LANES` blocks of a group.
#[derive(Debug, Clone, Copy, Default)]
struct InputLanes {
    hr: [f64; LANES],
    hi: [f64; LANES],
}

/// One output row: its model's groups and the folded output coefficients.
#[derive(Debug, Clone)]
struct Row {
    first_group: usize,
    cr: Vec<[f64; LANES]>,
    ci: Vec<[f64; LANES]>,
    /// Feed-through taps of input 0.
    e: [f64; FEEDTHROUGH_TAPS],
    /// Feed-through taps of inputs 1, 2, …
    e_more: Vec<[f64; FEEDTHROUGH_TAPS]>,
}

/// Several modal forms stepped together from the same inputs: the immutable part of a plan.
#[derive(Debug, Clone)]
pub(crate) struct ModalBank {
    groups: Vec<Group>,
    /// Inputs 1, 2, …: per input, per group (empty for a single-input bank).
    more_inputs: Vec<Vec<InputLanes>>,
    rows: Vec<Row>,
    /// When every model fits one group (the built-in ones do): the rows of each group.
    group_rows: Option<Vec<Vec<usize>>>,
    isa: Isa,
}

/// One stream's state of a [`ModalBank`]: folded state z′ per group, input history.
#[derive(Debug, Clone)]
pub(crate) struct ModalState {
    zr: Vec<[f64; LANES]>,
    zi: Vec<[f64; LANES]>,
    /// u_j[k−1] and u_j[k−2] per input j.
    u1: Vec<f64>,
    u2: Vec<f64>,
    /// Scratch of the chunked kernel: per group, the folded state after each step of a chunk,
    /// sample-major (`[g][k][zr 0..LANES, zi 0..LANES]`) and then state-major
    /// (`[g][lane][k]`), so the output rows run with samples in SIMD lanes.
    by_sample: Vec<[f64; 2 * LANES]>,
    by_state: Vec<[f64; CHUNK]>,
}

impl ModalState {
    pub fn reset(&mut self) {
        self.zr.iter_mut().for_each(|z| *z = [0.0; LANES]);
        self.zi.iter_mut().for_each(|z| *z = [0.0; LANES]);
        self.u1.iter_mut().for_each(|u| *u = 0.0);
        self.u2.iter_mut().for_each(|u| *u = 0.0);
    }
}

impl ModalBank {
    /// Stacks `forms` (which all take the same number of inputs) for the kernel built for `isa`.
    pub fn new(forms: &[ModalForm], isa: Isa) -> ModalBank {
        let n_inputs = forms.first().map_or(1, |f| f.inputs.len());
        let mut groups = Vec::new();
        let mut more_inputs = vec![Vec::new(); n_inputs.saturating_sub(1)];
        let mut rows = Vec::new();
        for f in forms {
            let first = groups.len();
            let ng = f.blocks.len().div_ceil(LANES);
            for gi in 0..ng {
                let mut g = Group::default();
                let mut more = vec![InputLanes::default(); more_inputs.len()];
                for l in 0..LANES {
                    let b = gi * LANES + l;
                    if b < f.blocks.len() {
                        let [a11, a12, a21, a22] = f.blocks[b];
                        (g.a11[l], g.a12[l], g.a21[l], g.a22[l]) = (a11, a12, a21, a22);
                        (g.hr[l], g.hi[l]) = (f.inputs[0][b][0], f.inputs[0][b][1]);
                        for (j, x) in more.iter_mut().enumerate() {
                            (x.hr[l], x.hi[l]) = (f.inputs[j + 1][b][0], f.inputs[j + 1][b][1]);
                        }
                    }
                }
                groups.push(g);
                for (j, x) in more.into_iter().enumerate() {
                    more_inputs[j].push(x);
                }
            }
            for (r, coefs) in f.rows.iter().enumerate() {
                let mut cr = vec![[0.0; LANES]; ng];
                let mut ci = vec![[0.0; LANES]; ng];
                for (b, c) in coefs.iter().enumerate() {
                    cr[b / LANES][b % LANES] = c[0];
                    ci[b / LANES][b % LANES] = c[1];
                }
                rows.push(Row {
                    first_group: first,
                    cr,
                    ci,
                    e: f.e[0][r],
                    e_more: f.e[1..].iter().map(|e| e[r]).collect(),
                });
            }
        }
        let ng = groups.len();
        let group_rows = rows.iter().all(|r| r.cr.len() == 1).then(|| {
            (0..ng)
                .map(|g| {
                    (0..rows.len())
                        .filter(|&r| rows[r].first_group == g)
                        .collect()
                })
                .collect()
        });
        ModalBank {
            groups,
            more_inputs,
            rows,
            group_rows,
            isa,
        }
    }

    /// A stream at rest.
    pub fn state(&self) -> ModalState {
        let ng = self.groups.len();
        let m = self.n_inputs();
        ModalState {
            zr: vec![[0.0; LANES]; ng],
            zi: vec![[0.0; LANES]; ng],
            u1: vec![0.0; m],
            u2: vec![0.0; m],
            by_sample: vec![[0.0; 2 * LANES]; ng * CHUNK],
            by_state: vec![[0.0; CHUNK]; ng * 2 * LANES],
        }
    }

    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    pub fn n_inputs(&self) -> usize {
        1 + self.more_inputs.len()
    }

    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Planar output: row r of sample k at `output[r·len + k]`; one input slice per input, all
    /// of one length.
    pub fn process(&self, st: &mut ModalState, inputs: &[&[f64]], output: &mut [f64]) {
        let len = inputs.first().map_or(0, |u| u.len());
        assert!(
            inputs.len() == self.n_inputs() && inputs.iter().all(|u| u.len() == len),
            "give {} input slices of one length",
            self.n_inputs()
        );
        assert_eq!(
            output.len(),
            self.rows.len() * len,
            "output must hold {} rows × {} samples (planar)",
            self.rows.len(),
            len
        );
        match self.isa.kind() {
            Kind::Scalar => self.dispatch::<false>(st, inputs, output),
            // SAFETY: an Isa of this kind exists only after `Isa::avx512` detected the features.
            #[cfg(target_arch = "x86_64")]
            Kind::Avx512 => unsafe { self.process_avx512(st, inputs, output) },
            // SAFETY: an Isa of this kind exists only after `Isa::avx2` detected the features.
            #[cfg(target_arch = "x86_64")]
            Kind::Avx2 => unsafe { self.process_avx2(st, inputs, output) },
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn process_avx512(&self, st: &mut ModalState, inputs: &[&[f64]], output: &mut [f64]) {
        self.dispatch::<true>(st, inputs, output)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn process_avx2(&self, st: &mut ModalState, inputs: &[&[f64]], output: &mut [f64]) {
        self.dispatch::<true>(st, inputs, output)
    }

    /// Up to four groups (e.g. bare + two gloves = 3): the state and the step coefficients live
    /// in fixed-size locals the compiler keeps in registers. More: the same arithmetic with the
    /// state in memory. Several inputs: the general kernel.
    #[inline(always)]
    fn dispatch<const SIMD: bool>(
        &self,
        st: &mut ModalState,
        inputs: &[&[f64]],
        output: &mut [f64],
    ) {
        let [input] = inputs else {
            return self.several_inputs(st, inputs, output);
        };
        if self.group_rows.is_none() {
            return self.dynamic::<SIMD>(st, input, output);
        }
        match self.groups.len() {
            1 => self.fixed::<SIMD, 1>(st, input, output),
            2 => self.fixed::<SIMD, 2>(st, input, output),
            3 => self.fixed::<SIMD, 3>(st, input, output),
            4 => self.fixed::<SIMD, 4>(st, input, output),
            _ => self.dynamic::<SIMD>(st, input, output),
        }
    }

    /// One step of one group (the same expression in every kernel, so they agree bit for bit).
    #[inline(always)]
    fn step(g: &Group, zr: &mut [f64; LANES], zi: &mut [f64; LANES], u1: f64) {
        for l in 0..LANES {
            let (r, i) = (zr[l], zi[l]);
            zr[l] = g.a11[l].mul_add(r, g.a12[l].mul_add(i, g.hr[l] * u1));
            zi[l] = g.a21[l].mul_add(r, g.a22[l].mul_add(i, g.hi[l] * u1));
        }
    }

    /// One output value (same order of operations in every kernel).
    #[inline(always)]
    fn out(row: &Row, zr: &[[f64; LANES]], zi: &[[f64; LANES]], u: f64, u1: f64, u2: f64) -> f64 {
        let mut acc = [0.0f64; LANES];
        for ((cr, ci), (zr, zi)) in row.cr.iter().zip(&row.ci).zip(zr.iter().zip(zi)) {
            for l in 0..LANES {
                acc[l] = cr[l].mul_add(zr[l], ci[l].mul_add(zi[l], acc[l]));
            }
        }
        Self::tree(&acc) + Self::feedthrough(&row.e, u, u1, u2)
    }

    /// The lanes' sum, always in this order.
    #[inline(always)]
    fn tree(acc: &[f64; LANES]) -> f64 {
        ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
    }

    #[inline(always)]
    fn feedthrough(e: &[f64; FEEDTHROUGH_TAPS], u: f64, u1: f64, u2: f64) -> f64 {
        e[0].mul_add(u, e[1].mul_add(u1, e[2] * u2))
    }

    /// Up to four groups: state and step coefficients in fixed-size locals the compiler keeps
    /// in registers.
    #[inline(always)]
    fn fixed<const SIMD: bool, const G: usize>(
        &self,
        st: &mut ModalState,
        input: &[f64],
        output: &mut [f64],
    ) {
        let groups: [Group; G] = std::array::from_fn(|g| self.groups[g]);
        let mut zr: [[f64; LANES]; G] = std::array::from_fn(|g| st.zr[g]);
        let mut zi: [[f64; LANES]; G] = std::array::from_fn(|g| st.zi[g]);
        let len = input.len();
        for at in (0..len).step_by(CHUNK) {
            let chunk = &input[at..len.min(at + CHUNK)];
            let mut u1 = st.u1[0];
            for (k, &u) in chunk.iter().enumerate() {
                for g in 0..G {
                    Self::step(&groups[g], &mut zr[g], &mut zi[g], u1);
                    Self::keep(&mut st.by_sample[g * CHUNK + k], &zr[g], &zi[g]);
                }
                u1 = u;
            }
            self.outputs::<SIMD>(st, chunk, at, len, output);
        }
        st.zr[..G].copy_from_slice(&zr);
        st.zi[..G].copy_from_slice(&zi);
    }

    /// Any number of groups, state in memory; the same arithmetic as [`Self::fixed`].
    #[inline(always)]
    fn dynamic<const SIMD: bool>(&self, st: &mut ModalState, input: &[f64], output: &mut [f64]) {
        let len = input.len();
        for at in (0..len).step_by(CHUNK) {
            let chunk = &input[at..len.min(at + CHUNK)];
            let mut u1 = st.u1[0];
            for (k, &u) in chunk.iter().enumerate() {
                for (g, grp) in self.groups.iter().enumerate() {
                    let (zr, zi) = (&mut st.zr[g], &mut st.zi[g]);
                    Self::step(grp, zr, zi, u1);
                    Self::keep(&mut st.by_sample[g * CHUNK + k], zr, zi);
                }
                u1 = u;
            }
            self.outputs::<SIMD>(st, chunk, at, len, output);
        }
    }

    #[inline(always)]
    fn keep(to: &mut [f64; 2 * LANES], zr: &[f64; LANES], zi: &[f64; LANES]) {
        to[..LANES].copy_from_slice(zr);
        to[LANES..].copy_from_slice(zi);
    }

    /// The output rows of one chunk (its states in `st.by_sample`), written at `at` of each
    /// planar row of length `len`; then the input history moves past the chunk. Per sample the
    /// same operations as [`Self::out`], with samples in SIMD lanes.
    #[inline(always)]
    fn outputs<const SIMD: bool>(
        &self,
        st: &mut ModalState,
        chunk: &[f64],
        at: usize,
        len: usize,
        output: &mut [f64],
    ) {
        let n = chunk.len();
        assert!(n <= CHUNK);
        for g in 0..self.groups.len() {
            transpose::<SIMD>(
                &st.by_sample[g * CHUNK..g * CHUNK + n],
                &mut st.by_state[g * 2 * LANES..(g + 1) * 2 * LANES],
            );
        }
        // u[k−1], u[k−2] of every sample of the chunk.
        let (mut h1, mut h2) = ([0.0; CHUNK], [0.0; CHUNK]);
        let (mut u1, mut u2) = (st.u1[0], st.u2[0]);
        for k in 0..n {
            (h1[k], h2[k]) = (u1, u2);
            u2 = u1;
            u1 = chunk[k];
        }
        (st.u1[0], st.u2[0]) = (u1, u2);
        for (r, row) in self.rows.iter().enumerate() {
            let out = &mut output[r * len + at..r * len + at + n];
            let f = row.first_group;
            let zs = &st.by_state[f * 2 * LANES..(f + row.cr.len()) * 2 * LANES];
            if let ([cr], [ci]) = (row.cr.as_slice(), row.ci.as_slice()) {
                for k in 0..n {
                    let mut acc = [0.0f64; LANES];
                    for l in 0..LANES {
                        acc[l] = cr[l].mul_add(zs[l][k], ci[l].mul_add(zs[LANES + l][k], 0.0));
                    }
                    out[k] = Self::tree(&acc) + Self::feedthrough(&row.e, chunk[k], h1[k], h2[k]);
                }
            } else {
                let mut acc = [[0.0f64; CHUNK]; LANES];
                for ((cr, ci), zs) in row.cr.iter().zip(&row.ci).zip(zs.chunks_exact(2 * LANES)) {
                    for l in 0..LANES {
                        for k in 0..n {
                            acc[l][k] =
                                cr[l].mul_add(zs[l][k], ci[l].mul_add(zs[LANES + l][k], acc[l][k]));
                        }
                    }
                }
                for k in 0..n {
                    let a: [f64; LANES] = std::array::from_fn(|l| acc[l][k]);
                    out[k] = Self::tree(&a) + Self::feedthrough(&row.e, chunk[k], h1[k], h2[k]);
                }
            }
        }
    }

    /// The reference the chunked kernels must equal bit for bit: one step and one output per
    /// sample, state in memory.
    #[cfg(test)]
    fn per_sample(&self, st: &mut ModalState, input: &[f64], output: &mut [f64]) {
        let len = input.len();
        let (mut u1, mut u2) = (st.u1[0], st.u2[0]);
        for (k, &u) in input.iter().enumerate() {
            for ((g, zr), zi) in self.groups.iter().zip(&mut st.zr).zip(&mut st.zi) {
                Self::step(g, zr, zi, u1);
            }
            for (r, row) in self.rows.iter().enumerate() {
                let (f, n) = (row.first_group, row.cr.len());
                output[r * len + k] = Self::out(row, &st.zr[f..f + n], &st.zi[f..f + n], u, u1, u2);
            }
            u2 = u1;
            u1 = u;
        }
        (st.u1[0], st.u2[0]) = (u1, u2);
    }

    /// Several inputs: input 0's terms exactly as in the single-input kernels, each further
    /// input's added with one more fused multiply-add (state in memory).
    #[inline(always)]
    fn several_inputs(&self, st: &mut ModalState, inputs: &[&[f64]], output: &mut [f64]) {
        let len = inputs.first().map_or(0, |u| u.len());
        for k in 0..len {
            for (gi, g) in self.groups.iter().enumerate() {
                let mut hu_r = [0.0; LANES];
                let mut hu_i = [0.0; LANES];
                for l in 0..LANES {
                    hu_r[l] = g.hr[l] * st.u1[0];
                    hu_i[l] = g.hi[l] * st.u1[0];
                }
                for (more, &u1) in self.more_inputs.iter().zip(&st.u1[1..]) {
                    let x = &more[gi];
                    for l in 0..LANES {
                        hu_r[l] = x.hr[l].mul_add(u1, hu_r[l]);
                        hu_i[l] = x.hi[l].mul_add(u1, hu_i[l]);
                    }
                }
                let (zr, zi) = (&mut st.zr[gi], &mut st.zi[gi]);
                for l in 0..LANES {
                    let (r, i) = (zr[l], zi[l]);
                    zr[l] = g.a11[l].mul_add(r, g.a12[l].mul_add(i, hu_r[l]));
                    zi[l] = g.a21[l].mul_add(r, g.a22[l].mul_add(i, hu_i[l]));
                }
            }
            for (r, row) in self.rows.iter().enumerate() {
                let n = row.cr.len();
                let f = row.first_group;
                let (zr, zi) = (&st.zr[f..f + n], &st.zi[f..f + n]);
                let mut y = Self::out(row, zr, zi, inputs[0][k], st.u1[0], st.u2[0]);
                for (j, e) in row.e_more.iter().enumerate() {
                    y += Self::feedthrough(e, inputs[j + 1][k], st.u1[j + 1], st.u2[j + 1]);
                }
                output[r * len + k] = y;
            }
            for (j, u) in inputs.iter().enumerate() {
                st.u2[j] = st.u1[j];
                st.u1[j] = u[k];
            }
        }
    }
}

/// `to[s][k] = from[k][s]`: a chunk's states from sample-major to state-major. Data movement
/// only, so the SIMD and the portable way give the same bits.
#[inline(always)]
fn transpose<const SIMD: bool>(from: &[[f64; 2 * LANES]], to: &mut [[f64; CHUNK]]) {
    #[cfg(target_arch = "x86_64")]
    let done = if SIMD {
        // SAFETY: SIMD is true only in the kernels built for AVX2 or AVX-512 (which includes
        // AVX2), and an `Isa` of those kinds exists only where detection found them.
        unsafe { transpose_avx2(from, to) };
        from.len() - from.len() % 4
    } else {
        0
    };
    #[cfg(not(target_arch = "x86_64"))]
    let done = 0;
    for (k, z) in from.iter().enumerate().skip(done) {
        for (s, &v) in z.iter().enumerate() {
            to[s][k] = v;
        }
    }
}

/// The whole groups of 4 samples of [`transpose`], in 4 × 4 blocks in registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn transpose_avx2(from: &[[f64; 2 * LANES]], to: &mut [[f64; CHUNK]]) {
    use std::arch::x86_64::*;
    assert!(to.len() >= 2 * LANES && from.len() <= CHUNK);
    for k in (0..from.len() - from.len() % 4).step_by(4) {
        for s in (0..2 * LANES).step_by(4) {
            // SAFETY: rows k..k+4 exist (k + 4 <= from.len()), each holds 2·LANES values and
            // s + 4 <= 2·LANES; the stores go to to[s..s+4][k..k+4] with k + 4 <= CHUNK.
            unsafe {
                let r0 = _mm256_loadu_pd(from[k].as_ptr().add(s));
                let r1 = _mm256_loadu_pd(from[k + 1].as_ptr().add(s));
                let r2 = _mm256_loadu_pd(from[k + 2].as_ptr().add(s));
                let r3 = _mm256_loadu_pd(from[k + 3].as_ptr().add(s));
                let t0 = _mm256_unpacklo_pd(r0, r1);
                let t1 = _mm256_unpackhi_pd(r0, r1);
                let t2 = _mm256_unpacklo_pd(r2, r3);
                let t3 = _mm256_unpackhi_pd(r2, r3);
                _mm256_storeu_pd(
                    to[s].as_mut_ptr().add(k),
                    _mm256_permute2f128_pd(t0, t2, 0x20),
                );
                _mm256_storeu_pd(
                    to[s + 1].as_mut_ptr().add(k),
                    _mm256_permute2f128_pd(t1, t3, 0x20),
                );
                _mm256_storeu_pd(
                    to[s + 2].as_mut_ptr().add(k),
                    _mm256_permute2f128_pd(t0, t2, 0x31),
                );
                _mm256_storeu_pd(
                    to[s + 3].as_mut_ptr().add(k),
                    _mm256_permute2f128_pd(t1, t3, 0x31),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stable modal form of `blocks` random 2×2 blocks and `rows` output rows.
    fn form(blocks: usize, rows: usize, seed: u64) -> ModalForm {
        let v = crate::tests::noise(4 * blocks + 2 * blocks * (rows + 1) + 3 * rows, seed);
        let mut it = v.into_iter();
        let mut next = || it.next().unwrap_or(0.0);
        let blocks: Vec<[f64; 4]> = (0..blocks)
            .map(|_| {
                let (r, th) = (0.9 + 0.09 * next().abs(), 0.5 * next());
                [r * th.cos(), r * th.sin(), -r * th.sin(), r * th.cos()]
            })
            .collect();
        let inputs = vec![blocks.iter().map(|_| [next(), next()]).collect()];
        let rows: Vec<Vec<[f64; 2]>> = (0..rows)
            .map(|_| blocks.iter().map(|_| [next(), next()]).collect())
            .collect();
        let e = vec![rows.iter().map(|_| [next(), next(), next()]).collect()];
        ModalForm {
            blocks,
            inputs,
            rows,
            e,
        }
    }

    #[test]
    fn chunked_kernels_equal_the_per_sample_reference() {
        // Fixed kernels (1–4 groups), the general one (5 groups; rows over two groups), every
        // instruction set, blocks of every length around the chunk and the 4-sample transpose.
        let cases: Vec<Vec<ModalForm>> = vec![
            vec![form(6, 3, 1)],
            vec![form(6, 3, 1), form(8, 3, 2), form(8, 4, 3)],
            (0..5).map(|i| form(7, 2, 10 + i)).collect(),
            vec![form(11, 3, 4), form(5, 2, 5)],
        ];
        let u = crate::tests::noise(500, 9);
        let sizes = [1usize, 2, 3, 4, 5, 31, 32, 33, 64, 65, 100, 160];
        for forms in &cases {
            for isa in Isa::available() {
                let bank = ModalBank::new(forms, isa);
                let rows = bank.n_rows();
                let mut reference = vec![0.0; rows * u.len()];
                bank.per_sample(&mut bank.state(), &u, &mut reference);
                let mut st = bank.state();
                let (mut at, mut i) = (0, 0);
                while at < u.len() {
                    let n = sizes[i % sizes.len()].min(u.len() - at);
                    let mut out = vec![0.0; rows * n];
                    bank.process(&mut st, &[&u[at..at + n]], &mut out);
                    for r in 0..rows {
                        for k in 0..n {
                            let (a, b) = (out[r * n + k], reference[r * u.len() + at + k]);
                            assert_eq!(a.to_bits(), b.to_bits(), "{isa} row {r} sample {}", at + k);
                        }
                    }
                    (at, i) = (at + n, i + 1);
                }
            }
        }
    }
}
