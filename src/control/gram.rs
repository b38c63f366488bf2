//! The quantities of [`crate::control::factor::Factored`] from a Cholesky factorisation of the
//! Gram matrix, where that matrix is well conditioned.
//!
//! For a model matrix `M` with `k = min(rows, cols)`, let `X` be its `k` short-side vectors as
//! rows (`X = M` if `M` is wide, `X = Mᵀ` if it is tall), `G = XXᵀ` the `k × k` Gram matrix
//! (`MMᵀ` or `MᵀM`), `G = LLᵀ` and `Y = G⁻¹X = L⁻ᵀ(L⁻¹X)`. Then
//! - `det G = Π L_ii²` (Eq. 25, 26);
//! - a wide `M`: `M⁺x = Yᵀx`, `(I − M⁺M)x = x − Yᵀ(Xx)` (Eq. 12–14), `adj(G)M = det G · Y`;
//! - a tall `M`: `M⁺x = Yx`, the kernel is `{0}`, `M·adj(G) = det G · Yᵀ`.
//!
//! The cost is that of `G` and two triangular products, about five thousand multiply–adds for the
//! paper robot's `12 × 18` `B_p`, against tens of thousands for the Jacobi sweeps. The arrays
//! live in one buffer at offsets fixed by the shape, so that their relative placement, and with
//! it the time of a selection, does not depend on where the allocator puts them.
//!
//! ## When it is used
//! Forming `G` squares the condition number. The factorisation is therefore accepted only when
//! a guaranteed bound on `κ₂(G)` is at most [`GRAM_CONDITION_MAX`]: `λ_max(G) ≤ tr G` and
//! `λ_max(G⁻¹) ≤ tr G⁻¹ = ‖L⁻¹‖_F²`, so `κ₂(G) ≤ κ̂ = tr G · ‖L⁻¹‖_F²` (at most `k²` times the
//! true `κ₂`). The rounding of `G` and Cholesky's backward error are each below about
//! `(len + k + 1)·ε·tr G` in norm, and `|δ log det G| ≤ ‖δG‖₂ tr G⁻¹`, so to first order the
//! relative error of `det G` is at most `(len + k + 1)·ε·κ̂`. Otherwise (and for a non-positive
//! pivot or a non-finite entry) the caller factors by Jacobi. An accepted `G` is far from rank
//! deficiency: every singular value of `M` is above the rank tolerance, so the pseudo-inverse
//! truncates nothing, as the SVD's would not.

use crate::control::factor::{dot4, orient};
use crate::math::{MatX, VecX};

/// The largest accepted bound `κ̂` on `κ₂(G)`: the first-order bound on the relative error of
/// `det G` is then `(len + k + 1)·ε·κ̂ ≈ 7e-8` for the paper robot's `12 × 18` `B_p`.
pub const GRAM_CONDITION_MAX: f64 = 1e7;

/// A Cholesky factorisation of the Gram matrix of a model matrix `M`, and `Y` (module docs).
#[derive(Debug, Clone, Default)]
pub struct GramFactor {
    rows: usize,
    cols: usize,
    /// Every array in one buffer, at offsets fixed by the shape ([`Layout`]).
    buf: Vec<f64>,
    layout: Layout,
    det: f64,
    /// `tr G · ‖L⁻¹‖_F²`, the bound on `κ₂(G)` of the last factorisation.
    condition_bound: f64,
}

/// Offsets into [`GramFactor::buf`], each array starting on a multiple of eight `f64`s: `X`,
/// `L⁻¹X` and `Y` (`k × len` row-major), `G` then `L` in its lower triangle, and `L⁻¹` in its
/// lower triangle (`k × k` row-major).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Layout {
    z: usize,
    y: usize,
    l: usize,
    l_inv: usize,
    end: usize,
}

impl Layout {
    fn of(rows: usize, cols: usize) -> Self {
        let k = rows.min(cols);
        let padded = |n: usize| n.div_ceil(8) * 8;
        let z = padded(rows * cols);
        let y = z + padded(rows * cols);
        let l = y + padded(rows * cols);
        let l_inv = l + padded(k * k);
        let end = l_inv + padded(k * k);
        Layout {
            z,
            y,
            l,
            l_inv,
            end,
        }
    }
}

/// The arrays of one factorisation, borrowed apart.
struct Parts<'a> {
    x: &'a mut [f64],
    z: &'a mut [f64],
    y: &'a mut [f64],
    l: &'a mut [f64],
    l_inv: &'a mut [f64],
}

impl GramFactor {
    fn wide(&self) -> bool {
        self.rows <= self.cols
    }

    fn k(&self) -> usize {
        self.rows.min(self.cols)
    }

    fn len(&self) -> usize {
        self.rows.max(self.cols)
    }

    fn parts(&mut self) -> Parts<'_> {
        let (k, n, at) = (self.k(), self.rows * self.cols, self.layout);
        let (x, rest) = self.buf.split_at_mut(at.z);
        let (z, rest) = rest.split_at_mut(at.y - at.z);
        let (y, rest) = rest.split_at_mut(at.l - at.y);
        let (l, l_inv) = rest.split_at_mut(at.l_inv - at.l);
        Parts {
            x: &mut x[..n],
            z: &mut z[..n],
            y: &mut y[..n],
            l: &mut l[..k * k],
            l_inv: &mut l_inv[..k * k],
        }
    }

    /// Row `i` of `X`.
    fn x_row(&self, i: usize) -> &[f64] {
        let len = self.len();
        &self.buf[i * len..(i + 1) * len]
    }

    /// Row `i` of `Y = G⁻¹X`.
    fn y_row(&self, i: usize) -> &[f64] {
        let (len, at) = (self.len(), self.layout.y);
        &self.buf[at + i * len..at + (i + 1) * len]
    }

    /// Factors the Gram matrix of `m`. True if accepted (see the module docs); then
    /// [`GramFactor::det`] holds, and with `solve` also `Y` for the products below.
    pub fn factor(&mut self, m: &MatX, solve: bool) -> bool {
        (self.rows, self.cols) = m.shape();
        self.layout = Layout::of(self.rows, self.cols);
        if self.buf.len() < self.layout.end {
            self.buf.resize(self.layout.end, 0.0);
        }
        let (k, len) = (self.k(), self.len());
        let p = self.parts();
        orient(m, p.x);
        gram(p.x, p.l, k, len);
        let trace: f64 = (0..k).map(|i| p.l[i * k + i]).sum();
        if !cholesky(p.l, k) {
            self.condition_bound = f64::INFINITY;
            return false;
        }
        let bound = trace * invert_l(p.l, p.l_inv, k);
        let det = (0..k).map(|i| p.l[i * k + i] * p.l[i * k + i]).product();
        // A NaN bound compares false: refused.
        let accepted = bound <= GRAM_CONDITION_MAX;
        if accepted && solve {
            triangular_combination(p.l_inv, p.x, p.z, k, len, false);
            triangular_combination(p.l_inv, p.z, p.y, k, len, true);
        }
        self.condition_bound = bound;
        self.det = det;
        accepted
    }

    /// `tr G · ‖L⁻¹‖_F²`, the bound on `κ₂(G)` of the last factorisation (infinite at a pivot
    /// that is not positive).
    pub fn condition_bound(&self) -> f64 {
        self.condition_bound
    }

    /// `det G`.
    pub fn det(&self) -> f64 {
        self.det
    }

    /// `out = M⁺x`: `Yᵀx = Σ_i x_i y_i` for a wide `M` (`M⁺ = MᵀG⁻¹`), `(y_i·x)_i` for a tall
    /// one (`M⁺ = G⁻¹Mᵀ`).
    pub fn pinv_mul(&self, x: &VecX, out: &mut VecX) {
        let (x, out) = (x.as_slice(), out.as_mut_slice());
        if self.wide() {
            out.fill(0.0);
            for (i, xi) in x.iter().enumerate() {
                for (o, y) in out.iter_mut().zip(self.y_row(i)) {
                    *o += xi * y;
                }
            }
        } else {
            for (i, o) in out.iter_mut().enumerate() {
                *o = dot4(self.y_row(i), x);
            }
        }
    }

    /// `out = (I − M⁺M)x`: `x − Σ_i (x_i·x) y_i` for a wide `M` (`M⁺M = YᵀX`), 0 for a tall
    /// one (full column rank).
    pub fn kernel_projection(&self, x: &VecX, out: &mut VecX) {
        if !self.wide() {
            out.fill(0.0);
            return;
        }
        let (x, out) = (x.as_slice(), out.as_mut_slice());
        out.copy_from_slice(x);
        for i in 0..self.k() {
            let coef = dot4(self.x_row(i), x);
            for (o, y) in out.iter_mut().zip(self.y_row(i)) {
                *o -= coef * y;
            }
        }
    }

    /// Jacobi's factor, into `out` (column-major, the shape of `M`): `adj(G)M = det G · Y` for
    /// a wide `M`, `M·adj(G) = det G · Yᵀ` for a tall one (whose column-major storage is the
    /// rows of `Y`).
    pub fn adjugate_factor(&self, out: &mut [f64]) {
        let (k, len, det) = (self.k(), self.len(), self.det);
        let y = &self.buf[self.layout.y..self.layout.y + k * len];
        if self.wide() {
            for (e, column) in out.chunks_exact_mut(k).enumerate() {
                for (i, o) in column.iter_mut().enumerate() {
                    *o = det * y[i * len + e];
                }
            }
        } else {
            for (o, v) in out.iter_mut().zip(y) {
                *o = det * v;
            }
        }
    }
}

/// `G = XXᵀ` into the lower triangle of `l` (`x`: `k` rows of length `len`).
fn gram(x: &[f64], l: &mut [f64], k: usize, len: usize) {
    for i in 0..k {
        for j in 0..=i {
            l[i * k + j] = dot4(&x[i * len..(i + 1) * len], &x[j * len..(j + 1) * len]);
        }
    }
}

/// `L` in place of `G` (lower triangle); false at a pivot that is not positive and finite.
fn cholesky(l: &mut [f64], k: usize) -> bool {
    for j in 0..k {
        let (above, rest) = l.split_at_mut((j + 1) * k);
        let row_j = &mut above[j * k..];
        let d = row_j[j] - row_j[..j].iter().map(|v| v * v).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let pivot = d.sqrt();
        row_j[j] = pivot;
        for row_i in rest.chunks_exact_mut(k) {
            let s: f64 = row_i[..j].iter().zip(&row_j[..j]).map(|(a, b)| a * b).sum();
            row_i[j] = (row_i[j] - s) / pivot;
        }
    }
    true
}

/// `L⁻¹` into `l_inv`, row by row (`row_i = (e_i − Σ_{p<i} L_ip row_p) / L_ii`); returns
/// `‖L⁻¹‖_F²`.
fn invert_l(l: &[f64], l_inv: &mut [f64], k: usize) -> f64 {
    l_inv.fill(0.0);
    let mut frobenius_sq = 0.0;
    for i in 0..k {
        let (done, rest) = l_inv.split_at_mut(i * k);
        let row_i = &mut rest[..k];
        row_i[i] = 1.0;
        let l_row = &l[i * k..(i + 1) * k];
        for (p, row_p) in done.chunks_exact(k).enumerate() {
            let f = l_row[p];
            for (o, v) in row_i[..=p].iter_mut().zip(&row_p[..=p]) {
                *o -= f * v;
            }
        }
        let inv_pivot = 1.0 / l_row[i];
        for o in &mut row_i[..=i] {
            *o *= inv_pivot;
            frobenius_sq += *o * *o;
        }
    }
    frobenius_sq
}

/// `out_i = Σ_p T_ip · rows_p` for the lower-triangular `T` (`p ≤ i`), or for `Tᵀ` (`p ≥ i`,
/// `T_pi`) with `transposed` (`rows`, `out`: `k` rows of length `len`).
///
/// Each entry of `out_i` is summed in increasing `p`, one product at a time; four rows `p` go in
/// one pass over the entries (`((o + f_p r_p) + f_{p+1} r_{p+1}) + …`, the same additions in
/// the same order as four passes), so that `out_i` is loaded and stored once per four rows.
fn triangular_combination(
    t: &[f64],
    rows: &[f64],
    out: &mut [f64],
    k: usize,
    len: usize,
    transposed: bool,
) {
    let coef = |i: usize, p: usize| {
        if transposed {
            t[p * k + i]
        } else {
            t[i * k + p]
        }
    };
    for (i, o) in out.chunks_exact_mut(len).enumerate() {
        o.fill(0.0);
        let (mut p, end) = if transposed { (i, k) } else { (0, i + 1) };
        while p + 4 <= end {
            let f = [coef(i, p), coef(i, p + 1), coef(i, p + 2), coef(i, p + 3)];
            let (r0, r) = rows[p * len..(p + 4) * len].split_at(len);
            let (r1, r) = r.split_at(len);
            let (r2, r3) = r.split_at(len);
            for ((((a, b0), b1), b2), b3) in o.iter_mut().zip(r0).zip(r1).zip(r2).zip(r3) {
                *a = *a + f[0] * b0 + f[1] * b1 + f[2] * b2 + f[3] * b3;
            }
            p += 4;
        }
        for p in p..end {
            let f = coef(i, p);
            for (a, b) in o.iter_mut().zip(&rows[p * len..(p + 1) * len]) {
                *a += f * b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::factor::{Factored, Kernels};
    use crate::math::{MatX, VecX};

    fn sample(rows: usize, cols: usize, seed: f64) -> MatX {
        MatX::from_fn(rows, cols, |r, c| {
            (seed + 0.37 * r as f64 * (c as f64 + 1.3) + 0.11 * c as f64).sin()
        })
    }

    /// `κ₂` of the Gram matrix of the short side, from nalgebra's SVD of `m`.
    fn gram_condition(m: &MatX) -> f64 {
        let s = m.clone().svd(false, false).singular_values;
        let (max, min) = (s.max(), s.min());
        (max / min).powi(2)
    }

    fn factored(m: &MatX, kernels: Kernels) -> Factored {
        let mut f = Factored::new();
        f.set_kernels(kernels);
        f.factor(m);
        f
    }

    /// `m` with its singular values replaced by a geometric ladder from 1 to `1/sqrt(kappa)`,
    /// so that its Gram matrix has condition `kappa`.
    fn with_gram_condition(m: &MatX, kappa: f64) -> MatX {
        let svd = m.clone().svd(true, true);
        let k = svd.singular_values.len();
        let s = VecX::from_fn(k, |i, _| kappa.powf(-0.5 * i as f64 / (k - 1) as f64));
        svd.u.unwrap() * MatX::from_diagonal(&s) * svd.v_t.unwrap()
    }

    #[test]
    fn the_condition_bound_holds_and_is_at_most_k_squared_times_the_condition() {
        for (r, c, kappa) in [
            (12, 18, 1e2_f64),
            (12, 18, 1e5),
            (12, 6, 30.0),
            (14, 18, 1e6),
            (9, 9, 1e3),
        ] {
            let m = with_gram_condition(&sample(r, c, 0.4 + kappa.log10()), kappa);
            let true_kappa = gram_condition(&m);
            assert!(
                (true_kappa / kappa - 1.0).abs() < 1e-6,
                "{true_kappa} vs {kappa}"
            );
            let f = factored(&m, Kernels::Gram);
            let k = r.min(c) as f64;
            let bound = f.gram_condition_bound();
            assert!(
                bound >= true_kappa * (1.0 - 1e-9),
                "{r}x{c}: {bound} < {true_kappa}"
            );
            assert!(
                bound <= k * k * true_kappa,
                "{r}x{c}: {bound} vs {true_kappa}"
            );
        }
    }

    #[test]
    fn a_well_conditioned_gram_matrix_gives_the_svd_quantities() {
        // Wide, tall and square, including the paper robot's shapes (12 × 18 and 12 × 6 in
        // phase 1, 14 × 18 in phase 2): V, M⁺x, the kernel projection and both adjugate
        // factors agree with the reference Jacobi SVD to the first-order bound
        // (len + k + 1)·ε·κ̂ of the module docs.
        for (r, c) in [(12, 18), (12, 6), (14, 18), (14, 9), (6, 6), (17, 6)] {
            for kappa in [10.0, 1e3, 1e5] {
                let m = with_gram_condition(&sample(r, c, 0.3 + r as f64), kappa);
                let gram = factored(&m, Kernels::Gram);
                let reference = factored(&m, Kernels::Reference);
                assert!(gram.by_gram() && gram.converged(), "{r}x{c} {kappa:e}");
                let tol = (r + c + 1) as f64 * f64::EPSILON * gram.gram_condition_bound();
                for by_rows in [true, false] {
                    let (a, b) = (gram.gram_det(by_rows), reference.gram_det(by_rows));
                    assert!((a - b).abs() <= tol * b.abs(), "{r}x{c} det {a:e} vs {b:e}");
                }
                let close = |a: &VecX, b: &VecX| (a - b).norm() <= tol * (1.0 + b.norm());
                let x = VecX::from_fn(r, |i, _| (1.0 + i as f64).cos());
                let y = VecX::from_fn(c, |i, _| (0.5 + i as f64).sin());
                let (mut p, mut q) = (VecX::zeros(c), VecX::zeros(c));
                gram.pinv_mul(&x, &mut p);
                reference.pinv_mul(&x, &mut q);
                assert!(close(&p, &q), "{r}x{c} pinv");
                gram.kernel_projection(&y, &mut p);
                reference.kernel_projection(&y, &mut q);
                assert!(close(&p, &q), "{r}x{c} kernel {}", (&p - &q).norm());
                let (mut wg, mut wr) = (MatX::zeros(0, 0), MatX::zeros(0, 0));
                for by_rows in [true, false] {
                    gram.adjugate_factor(by_rows, &mut wg);
                    reference.adjugate_factor(by_rows, &mut wr);
                    let big = wr.abs().max();
                    assert_eq!(wg.shape(), (r, c));
                    assert!(
                        (&wg - &wr).abs().max() <= tol * big.max(1e-300),
                        "{r}x{c} adj"
                    );
                }
            }
        }
    }

    #[test]
    fn an_ill_conditioned_singular_or_non_finite_matrix_is_left_to_jacobi() {
        let well = with_gram_condition(&sample(12, 18, 0.9), 1e3);
        let mut rank_deficient = sample(12, 18, 0.2);
        let combo = rank_deficient.row(0) + 2.0 * rank_deficient.row(1);
        rank_deficient.row_mut(11).copy_from(&combo);
        let mut non_finite = well.clone();
        non_finite[(3, 4)] = f64::NAN;
        for (m, what) in [
            (with_gram_condition(&well, 1e8), "κ = 1e8"),
            (
                with_gram_condition(&well, GRAM_CONDITION_MAX * 1.01),
                "κ just over the limit",
            ),
            (rank_deficient, "rank-deficient"),
            (non_finite, "NaN entry"),
        ] {
            let gram = factored(&m, Kernels::Gram);
            let fast = factored(&m, Kernels::Fast);
            assert!(!gram.by_gram(), "{what}");
            let bits = |f: &Factored| {
                f.singular_values()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                bits(&gram),
                bits(&fast),
                "{what}: the fast Jacobi factorisation"
            );
            assert_eq!(gram.converged(), fast.converged(), "{what}");
        }
        // A warm start after a Gram factorisation is a cold one: there are no rotations to
        // start from.
        let mut f = factored(&well, Kernels::Gram);
        assert!(f.by_gram());
        let ill = with_gram_condition(&well, 1e9);
        f.refactor(&ill);
        let cold = factored(&ill, Kernels::Fast);
        assert!(!f.by_gram());
        assert_eq!(f.sweeps, cold.sweeps);
    }
}
