//! One singular value decomposition per model matrix and step, into reusable buffers.
//!
//! Every quantity of the joint input (Eq. 12–14) and of `V2`, `V3` and their gradients
//! (Eq. 25, 26) comes from the SVD of `A_p` and of `B_p`: the pseudo-inverses, the projector onto
//! the kernel of `B_p`, the Gram determinants and the adjugate factors of Jacobi's formula.
//! [`Factored`] computes each SVD once and derives all of them, without allocating once its
//! buffers have grown to the largest matrix seen.
//!
//! ## Algorithm
//! One-sided Jacobi (Hestenes): plane rotations orthogonalise the rows of `X` (the matrix, or its
//! transpose, whichever has fewer rows) until every pair of rows is orthogonal to working
//! precision (`|x_i·x_j| ≤ ε‖x_i‖‖x_j‖`, `ε` = [`ORTHOGONALITY_TOL`]); then `σ_i = ‖x_i‖` and the
//! singular vectors of the long side are `x_i/σ_i`. One-sided Jacobi computes small singular
//! values to high *relative* accuracy, which matters here: `V3 = Π σ_i²` of `B_p` reaches 1e-12 in
//! the door mission, and its gradient is what steers the robot away from singularity II.
//!
//! The singular vectors of the short side are never formed: `M v_i = σ_i u_i`, so
//! `M⁺ = Σ_{σ_i > tol} v_i (M v_i)ᵀ / σ_i²` and `M·adj(MᵀM) = Σ_i cof_i (M v_i) v_iᵀ` need only
//! `v_i` (right singular vectors, for a matrix with at least as many rows as columns) — or the
//! mirror image for a wide matrix. The rank tolerance is the one of
//! [`crate::kinematics::rank::rank_tolerance`], as for the allocating `pinv`.
//!
//! ## Three sets of kernels
//! [`Kernels::Reference`] (the default, used by the control step) sums every dot product in
//! element order. [`Kernels::Fast`] sums them in four interleaved partial sums, which the
//! compiler keeps in vector registers and which cut the latency of the dependent chain of
//! additions by about four: the same algorithm, the same convergence test, results that differ
//! only by rounding. Both start a warm factorisation from a row-major copy of the matrix, which
//! gives the same bits as reading it in place. [`Kernels::Gram`] (used by the mode selection's
//! predictions) takes the Cholesky factorisation of the Gram matrix where it is well
//! conditioned ([`crate::control::gram`]) and otherwise factors as [`Kernels::Fast`], cold.

use crate::control::gram::GramFactor;
use crate::kinematics::rank::rank_tolerance;
use crate::math::{MatX, VecX};

/// Two rows count as orthogonal when `|x_i·x_j| ≤ ORTHOGONALITY_TOL·‖x_i‖‖x_j‖`.
pub const ORTHOGONALITY_TOL: f64 = 1e-15;
/// The default sweep budget: the iteration stops after this many sweeps and reports that it did
/// not converge ([`Factored::converged`]). It converges in 7–11 sweeps from a cold start and in
/// 3–6 from a warm one.
pub const MAX_SWEEPS: usize = 40;

/// How [`Factored`] sums its dot products (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Kernels {
    /// In element order: the control step's kernels.
    #[default]
    Reference,
    /// In four interleaved partial sums.
    Fast,
    /// A Cholesky factorisation of the Gram matrix where it is well conditioned
    /// ([`crate::control::gram`]), else [`Kernels::Fast`]: the selection's kernels.
    Gram,
}

/// The SVD of one matrix `M` (`rows × cols`) and what the controller derives from it.
#[derive(Debug, Clone, Default)]
pub struct Factored {
    rows: usize,
    cols: usize,
    /// `M` is wide (`rows ≤ cols`): `x` holds the rows of `M`; else the columns.
    wide: bool,
    /// `k = min(rows, cols)` vectors of length `len = max(rows, cols)`, row-major; after
    /// [`Factored::factor`], `x_i = σ_i · (singular vector of the long side)`.
    x: Vec<f64>,
    /// `σ_i`, unordered.
    sigma: Vec<f64>,
    /// The unit singular vectors of the *short* side, `k × k` row-major: `short[i]` is the
    /// combination of the original rows (wide) or columns (tall) that gives `x_i`.
    short: Vec<f64>,
    /// `‖x_i‖²`, kept up to date through a sweep (recomputed at its start).
    norm_sq: Vec<f64>,
    tol: f64,
    /// Sweeps used by the last factorisation.
    pub sweeps: usize,
    /// The last factorisation ended with a sweep that rotated no pair.
    converged: bool,
    /// Sweep budget; 0 means [`MAX_SWEEPS`].
    max_sweeps: usize,
    kernels: Kernels,
    /// The short-side vectors are those of the last factorisation (false after
    /// [`Factored::factor_values`], which does not accumulate them).
    vectors: bool,
    /// `M` oriented and row-major (`k × len`): the rows (wide) or columns (tall) of `M`.
    oriented: Vec<f64>,
    /// The fast kernels' pair order and the rotations of one round.
    order: Vec<usize>,
    round: Vec<PairRotation>,
    /// With [`Kernels::Gram`]: the Cholesky factorisation, and whether the last factorisation
    /// is that one (else Jacobi's).
    gram: GramFactor,
    by_gram: bool,
}

/// One rotation of a round of [`Factored::round_robin_sweep`].
#[derive(Debug, Clone, Copy, Default)]
struct PairRotation {
    i: usize,
    j: usize,
    gamma: f64,
    active: bool,
    c: f64,
    s: f64,
    t: f64,
}

impl Factored {
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the kernels (see the module docs).
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }

    /// Sets the sweep budget (at least 1; [`MAX_SWEEPS`] by default).
    pub fn set_max_sweeps(&mut self, sweeps: usize) {
        self.max_sweeps = sweeps.max(1);
    }

    /// The sweep budget.
    pub fn max_sweeps(&self) -> usize {
        if self.max_sweeps == 0 {
            MAX_SWEEPS
        } else {
            self.max_sweeps
        }
    }

    /// Whether the last factorisation converged within the sweep budget: its last sweep found
    /// every pair of rows orthogonal. When false the singular values and vectors are those of
    /// the last sweep, not accurate to working precision, and every derived quantity with them.
    /// False before the first factorisation.
    pub fn converged(&self) -> bool {
        self.converged
    }

    fn k(&self) -> usize {
        self.rows.min(self.cols)
    }

    fn len(&self) -> usize {
        self.rows.max(self.cols)
    }

    /// Factors `m` from scratch. Reuses the buffers (no allocation once they are large enough).
    pub fn factor(&mut self, m: &MatX) {
        self.factor_from(m, false, true);
    }

    /// Factors `m`, starting from the rotation of the previous factorisation when it had the
    /// same shape: for a matrix close to the previous one (the next step of a prediction) the
    /// rows are then nearly orthogonal already and about four sweeps (3–6, the last one only
    /// confirming) finish the job instead of seven to eleven. The result satisfies the same convergence test as [`Factored::factor`]; it
    /// differs from it only by rounding.
    pub fn refactor(&mut self, m: &MatX) {
        let warm = self.warm_possible(m);
        self.factor_from(m, warm, true);
    }

    /// The singular values of `m` only, started like [`Factored::refactor`] (`warm`) or
    /// [`Factored::factor`]: the same rotations, hence bit for bit the same singular values and
    /// [`Factored::gram_det`], without accumulating the short-side vectors. What needs them
    /// ([`Factored::pinv_mul`], [`Factored::adjugate_factor`], the projection of a tall matrix)
    /// must not be used until the next full factorisation, and the next warm start is a cold one.
    pub fn factor_values(&mut self, m: &MatX, warm: bool) {
        let warm = warm && self.warm_possible(m);
        self.factor_from(m, warm, false);
    }

    fn warm_possible(&self, m: &MatX) -> bool {
        m.shape() == (self.rows, self.cols) && self.sweeps > 0 && self.vectors
    }

    fn factor_from(&mut self, m: &MatX, warm: bool, vectors: bool) {
        let (rows, cols) = m.shape();
        self.rows = rows;
        self.cols = cols;
        self.wide = rows <= cols;
        let (k, len) = (self.k(), self.len());
        self.x.resize(k * len, 0.0);
        self.sigma.resize(k, 0.0);
        self.short.resize(k * k, 0.0);
        self.norm_sq.resize(k, 0.0);
        self.by_gram = self.kernels == Kernels::Gram && self.try_gram(m, vectors);
        if self.by_gram {
            return;
        }
        match (warm, self.kernels) {
            (true, Kernels::Fast | Kernels::Gram) => self.warm_start_oriented(m),
            (true, Kernels::Reference) => self.warm_start_in_place(m),
            (false, _) => {
                let entry = |i: usize, e: usize| if self.wide { m[(i, e)] } else { m[(e, i)] };
                for i in 0..k {
                    for e in 0..len {
                        self.x[i * len + e] = entry(i, e);
                    }
                    for e in 0..k {
                        self.short[i * k + e] = if i == e { 1.0 } else { 0.0 };
                    }
                }
            }
        }
        self.vectors = vectors;
        match self.kernels {
            Kernels::Reference => self.sweep_until_orthogonal::<false>(vectors),
            Kernels::Fast | Kernels::Gram => self.sweep_until_orthogonal::<true>(vectors),
        }
        let mut max = 0.0_f64;
        for i in 0..k {
            let row = &self.x[i * len..(i + 1) * len];
            let s = row.iter().map(|v| v * v).sum::<f64>().sqrt();
            self.sigma[i] = s;
            max = max.max(s);
        }
        self.tol = rank_tolerance(rows, cols, max);
    }

    /// The Cholesky factorisation of the Gram matrix, if accepted ([`crate::control::gram`]).
    /// Then there are no singular values or vectors: the next warm start is a cold one.
    fn try_gram(&mut self, m: &MatX, vectors: bool) -> bool {
        if !self.gram.factor(m, vectors) {
            return false;
        }
        self.sigma.clear();
        self.sweeps = 0;
        self.converged = true;
        self.vectors = false;
        true
    }

    /// `x_i = Σ_l short[i][l] · (row or column l of m)`, reading `m` where it is.
    fn warm_start_in_place(&mut self, m: &MatX) {
        let (k, len) = (self.k(), self.len());
        let entry = |i: usize, e: usize| if self.wide { m[(i, e)] } else { m[(e, i)] };
        for i in 0..k {
            for e in 0..len {
                let mut v = 0.0;
                for l in 0..k {
                    v += self.short[i * k + l] * entry(l, e);
                }
                self.x[i * len + e] = v;
            }
        }
    }

    /// [`Factored::warm_start_in_place`] from a row-major copy of `m`, as contiguous `x_i +=
    /// short[i][l] · m_l`: every entry is the same sum in the same order, so the same bits.
    fn warm_start_oriented(&mut self, m: &MatX) {
        let (k, len) = (self.k(), self.len());
        self.oriented.resize(k * len, 0.0);
        orient(m, &mut self.oriented);
        for i in 0..k {
            let x = &mut self.x[i * len..(i + 1) * len];
            x.fill(0.0);
            for l in 0..k {
                let f = self.short[i * k + l];
                for (o, v) in x.iter_mut().zip(&self.oriented[l * len..(l + 1) * len]) {
                    *o += f * v;
                }
            }
        }
    }

    /// Sweeps over every pair of rows until one rotates none or the budget is spent. The
    /// reference orders the pairs cyclically by rows; the fast kernels in rounds of disjoint
    /// pairs (the round-robin order of parallel Jacobi methods, which converges as the cyclic
    /// one does), so that the square roots and divisions of a round's rotations do not wait for
    /// each other.
    fn sweep_until_orthogonal<const FAST: bool>(&mut self, vectors: bool) {
        let (k, len) = (self.k(), self.len());
        let dot = if FAST { dot4 } else { dot };
        self.sweeps = 0;
        self.converged = false;
        for sweep in 1..=self.max_sweeps() {
            self.sweeps = sweep;
            for i in 0..k {
                let row = &self.x[i * len..(i + 1) * len];
                self.norm_sq[i] = dot(row, row);
            }
            let rotated = if FAST {
                self.round_robin_sweep(vectors)
            } else {
                let mut rotated = false;
                for i in 0..k {
                    for j in i + 1..k {
                        rotated |= self.rotate_pair(i, j, vectors);
                    }
                }
                rotated
            };
            if !rotated {
                self.converged = true;
                break;
            }
        }
    }

    /// One sweep of the fast kernels: `m − 1` rounds (`m` = k rounded up to even) of `m/2`
    /// disjoint pairs (circle method: position 0 fixed, the others turned by one each round; a
    /// pair with the padding index is skipped). Each round computes every pair's dot product,
    /// then every rotation, then applies them. True if any pair rotated.
    fn round_robin_sweep(&mut self, vectors: bool) -> bool {
        let (k, len) = (self.k(), self.len());
        let m = k + (k & 1);
        self.order.clear();
        self.order.extend(0..m);
        let mut rotated = false;
        for _ in 1..m {
            self.round.clear();
            for p in 0..m / 2 {
                let (a, b) = (self.order[p], self.order[m - 1 - p]);
                if a < k && b < k {
                    let (i, j) = (a.min(b), a.max(b));
                    let gamma = dot4(
                        &self.x[i * len..(i + 1) * len],
                        &self.x[j * len..(j + 1) * len],
                    );
                    self.round.push(PairRotation {
                        i,
                        j,
                        gamma,
                        ..PairRotation::default()
                    });
                }
            }
            for r in &mut self.round {
                let (alpha, beta) = (self.norm_sq[r.i], self.norm_sq[r.j]);
                r.active =
                    !(r.gamma == 0.0 || r.gamma.abs() <= ORTHOGONALITY_TOL * (alpha * beta).sqrt());
                // The reference's t, c = cos θ and s = sin θ (`rotate_pair`) without forming
                // ζ = (β − α)/(2γ): with δ = β − α, τ = 2γ·sign(δ) and D = |δ| + √(δ² + 4γ²)
                // (both sides of t = sign(ζ)/(|ζ| + √(1 + ζ²)) multiplied by |2γ|), t = τ/D,
                // c = 1/√(1 + t²) = D/√(D² + τ²) and s = c·t = τ/√(D² + τ²): two roots and one
                // division on the dependent chain instead of two roots and three divisions.
                // δ² and γ² are squares of squared row norms of model matrices (entries of
                // order 1), far from overflow and underflow.
                let delta = beta - alpha;
                let tau = 2.0 * r.gamma * if delta < 0.0 { -1.0 } else { 1.0 };
                let d = delta.abs() + (delta * delta + 4.0 * r.gamma * r.gamma).sqrt();
                let inv = 1.0 / (d * d + tau * tau).sqrt();
                (r.c, r.s, r.t) = (d * inv, tau * inv, tau / d);
            }
            for r in &self.round {
                if !r.active {
                    continue;
                }
                rotated = true;
                rotate(&mut self.x, len, r.i, r.j, r.c, r.s);
                if vectors {
                    rotate(&mut self.short, k, r.i, r.j, r.c, r.s);
                }
                self.norm_sq[r.i] -= r.t * r.gamma;
                self.norm_sq[r.j] += r.t * r.gamma;
            }
            self.order[1..].rotate_right(1);
        }
        rotated
    }

    /// Orthogonalises rows `i` and `j` of `x` by one rotation; false if they already are (the
    /// reference kernels).
    fn rotate_pair(&mut self, i: usize, j: usize, vectors: bool) -> bool {
        let (k, len) = (self.k(), self.len());
        let (alpha, beta) = (self.norm_sq[i], self.norm_sq[j]);
        let gamma = dot(
            &self.x[i * len..(i + 1) * len],
            &self.x[j * len..(j + 1) * len],
        );
        if gamma == 0.0 || gamma.abs() <= ORTHOGONALITY_TOL * (alpha * beta).sqrt() {
            return false;
        }
        // The rotation that zeroes the off-diagonal of [[α, γ], [γ, β]] (Rutishauser's form):
        // tan θ = t, the root of t² + 2ζt − 1 = 0 of smaller magnitude.
        let zeta = (beta - alpha) / (2.0 * gamma);
        let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
        let c = 1.0 / (1.0 + t * t).sqrt();
        let s = c * t;
        rotate(&mut self.x, len, i, j, c, s);
        if vectors {
            rotate(&mut self.short, k, i, j, c, s);
        }
        // The rotated norms (Rutishauser): ‖x_i‖² − tγ and ‖x_j‖² + tγ.
        self.norm_sq[i] = alpha - t * gamma;
        self.norm_sq[j] = beta + t * gamma;
        true
    }

    /// The singular values, unordered (none after a factorisation by the Gram matrix,
    /// [`Factored::by_gram`]).
    pub fn singular_values(&self) -> &[f64] {
        &self.sigma
    }

    /// `det(MᵀM)` for a tall `M` (Eq. 25) or `det(MMᵀ)` for a wide one (Eq. 26): `Π σ_i²` when the
    /// Gram matrix is the `k × k` one, 0 when it is the larger, rank-deficient one.
    pub fn gram_det(&self, by_rows: bool) -> f64 {
        if by_rows != self.wide && self.rows != self.cols {
            return 0.0;
        }
        if self.by_gram {
            return self.gram.det();
        }
        self.sigma.iter().map(|s| s * s).product()
    }

    /// Whether the last factorisation was the Cholesky one of the Gram matrix
    /// ([`Kernels::Gram`], accepted), not Jacobi's.
    pub fn by_gram(&self) -> bool {
        self.by_gram
    }

    /// The bound on `κ₂` of the Gram matrix of the last [`Kernels::Gram`] factorisation
    /// ([`crate::control::gram`]; infinite at a pivot that is not positive).
    #[cfg(test)]
    pub(crate) fn gram_condition_bound(&self) -> f64 {
        self.gram.condition_bound()
    }

    /// `out = M⁺ x` (`x` of length `rows`, `out` of length `cols`).
    pub fn pinv_mul(&self, x: &VecX, out: &mut VecX) {
        if self.by_gram {
            self.gram.pinv_mul(x, out);
            return;
        }
        let (x, out) = (x.as_slice(), out.as_mut_slice());
        out.fill(0.0);
        let (k, len) = (self.k(), self.len());
        for i in 0..k {
            let s = self.sigma[i];
            if s <= self.tol {
                continue;
            }
            let long = &self.x[i * len..(i + 1) * len];
            let short = &self.short[i * k..(i + 1) * k];
            if self.wide {
                // M = Σ σ_i short_i long_iᵀ/σ_i... : M⁺x = Σ (long_i/σ_i)(short_i·x)/σ_i.
                let coef = dot(short, x) / (s * s);
                for (o, l) in out.iter_mut().zip(long) {
                    *o += coef * l;
                }
            } else {
                let coef = dot(long, x) / (s * s);
                for (o, v) in out.iter_mut().zip(short) {
                    *o += coef * v;
                }
            }
        }
    }

    /// `out = (I − M⁺M) x`: `x` without its part in the row space of `M` (Eq. 14).
    pub fn kernel_projection(&self, x: &VecX, out: &mut VecX) {
        if self.by_gram {
            self.gram.kernel_projection(x, out);
            return;
        }
        let (x, out) = (x.as_slice(), out.as_mut_slice());
        out.copy_from_slice(x);
        let (k, len) = (self.k(), self.len());
        for i in 0..k {
            let s = self.sigma[i];
            if s <= self.tol {
                continue;
            }
            if self.wide {
                let v = &self.x[i * len..(i + 1) * len];
                let coef = dot(v, x) / (s * s);
                for (o, e) in out.iter_mut().zip(v) {
                    *o -= coef * e;
                }
            } else {
                let v = &self.short[i * k..(i + 1) * k];
                let coef = dot(v, x);
                for (o, e) in out.iter_mut().zip(v) {
                    *o -= coef * e;
                }
            }
        }
    }

    /// Jacobi's factor of the Gram determinant: `M·adj(MᵀM)` for a tall `M` (`by_rows` false),
    /// `adj(MMᵀ)·M` for a wide one (`by_rows` true); zero when that Gram matrix is the larger,
    /// rank-deficient one (its determinant is identically 0). Both are `Σ_i cof_i σ_i u_i v_iᵀ`
    /// with `cof_i = Π_{l≠i} σ_l²`. Written into `out` (`rows × cols`).
    pub fn adjugate_factor(&self, by_rows: bool, out: &mut MatX) {
        if out.shape() != (self.rows, self.cols) {
            *out = MatX::zeros(self.rows, self.cols);
        }
        let larger_gram = by_rows != self.wide && self.rows != self.cols;
        if self.by_gram && !larger_gram {
            self.gram.adjugate_factor(out.as_mut_slice());
            return;
        }
        out.fill(0.0);
        if larger_gram {
            return;
        }
        let (k, len) = (self.k(), self.len());
        for i in 0..k {
            let cof: f64 = (0..k)
                .filter(|&l| l != i)
                .map(|l| self.sigma[l] * self.sigma[l])
                .product();
            if cof == 0.0 {
                continue;
            }
            // σ_i u_i v_iᵀ = short_i ⊗ x_i (wide: rows × cols) or x_i ⊗ short_i (tall).
            let long = &self.x[i * len..(i + 1) * len];
            let short = &self.short[i * k..(i + 1) * k];
            let (col_vec, row_vec) = if self.wide {
                (short, long)
            } else {
                (long, short)
            };
            #[cfg(test)]
            if reference::COLUMN_VIEWS.with(std::cell::Cell::get) {
                for (c, r) in row_vec.iter().enumerate() {
                    let f = cof * r;
                    for (o, v) in out.column_mut(c).iter_mut().zip(col_vec) {
                        *o += f * v;
                    }
                }
                continue;
            }
            // Column-major storage: column c of `out` gains (cof·row_vec[c])·col_vec, written
            // through the slice of each column (the same operations in the same order as
            // through nalgebra's column views, without their per-element indexing).
            let column_len = col_vec.len();
            for (column, r) in out.as_mut_slice().chunks_exact_mut(column_len).zip(row_vec) {
                let f = cof * r;
                for (o, v) in column.iter_mut().zip(col_vec) {
                    *o += f * v;
                }
            }
        }
    }
}

/// The adjugate factor written through nalgebra's column views, kept as the reference the
/// tests compare with.
#[cfg(test)]
pub(crate) mod reference {
    thread_local! {
        /// While set, adjugate factors on this thread are written through column views.
        pub(crate) static COLUMN_VIEWS: std::cell::Cell<bool> =
            const { std::cell::Cell::new(false) };
    }

    /// Runs `f` with the reference adjugate factor on this thread.
    pub(crate) fn with_column_views<T>(f: impl FnOnce() -> T) -> T {
        COLUMN_VIEWS.with(|c| c.set(true));
        let out = f();
        COLUMN_VIEWS.with(|c| c.set(false));
        out
    }
}

/// The `min(rows, cols)` short-side vectors of `m` as rows of `out`, row-major: the rows of a
/// wide `m` (a transposed copy of its column-major storage), the columns of a tall one (a copy).
pub(crate) fn orient(m: &MatX, out: &mut [f64]) {
    let (rows, cols) = m.shape();
    if rows <= cols {
        for (c, column) in m.as_slice().chunks_exact(rows).enumerate() {
            for (i, v) in column.iter().enumerate() {
                out[i * cols + c] = *v;
            }
        }
    } else {
        out.copy_from_slice(m.as_slice());
    }
}

fn rotate(m: &mut [f64], len: usize, i: usize, j: usize, c: f64, s: f64) {
    let (head, tail) = m.split_at_mut(j * len);
    let xi = &mut head[i * len..(i + 1) * len];
    let xj = &mut tail[..len];
    for (a, b) in xi.iter_mut().zip(xj.iter_mut()) {
        let (p, q) = (*a, *b);
        *a = c * p - s * q;
        *b = s * p + c * q;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a·b` in four interleaved partial sums `s_r = Σ_{e ≡ r mod 4} a_e b_e`, added as
/// `(s_0 + s_2) + (s_1 + s_3)` and then the remainder in order ([`Kernels::Fast`]).
#[inline]
pub(crate) fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut s = [0.0; 4];
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut total = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        total += x * y;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rank::{gram_det_columns, gram_det_rows, pinv};

    fn sample(rows: usize, cols: usize, seed: f64) -> MatX {
        MatX::from_fn(rows, cols, |r, c| {
            (seed + 0.37 * r as f64 * (c as f64 + 1.3) + 0.11 * c as f64).sin()
        })
    }

    fn adjugate_by_definition(m: &MatX, by_rows: bool) -> MatX {
        // adj(G) = det(G)·G⁻¹ for an invertible Gram matrix G.
        if by_rows {
            let g = m * m.transpose();
            let det = g.determinant();
            g.try_inverse().unwrap() * det * m
        } else {
            let g = m.transpose() * m;
            let det = g.determinant();
            m * (g.try_inverse().unwrap() * det)
        }
    }

    #[test]
    fn agrees_with_nalgebra_on_wide_tall_and_rank_deficient_matrices() {
        let mut rank_deficient = sample(5, 8, 0.4);
        let combo = rank_deficient.row(0) + 2.0 * rank_deficient.row(1);
        rank_deficient.row_mut(4).copy_from(&combo);
        for m in [
            sample(14, 18, 0.2),
            sample(17, 6, 1.0),
            sample(20, 9, 2.0),
            sample(6, 6, 0.7),
            rank_deficient.clone(),
            rank_deficient.transpose(),
        ] {
            let mut f = Factored::new();
            f.factor(&m);
            let mut ours: Vec<f64> = f.singular_values().to_vec();
            ours.sort_by(|a, b| b.total_cmp(a));
            let theirs = m.clone().svd(false, false).singular_values;
            for (a, b) in ours.iter().zip(theirs.iter()) {
                assert!((a - b).abs() < 1e-12 * (1.0 + b), "{a} vs {b}");
            }
            let x = VecX::from_fn(m.nrows(), |i, _| (1.0 + i as f64).cos());
            let mut out = VecX::zeros(m.ncols());
            f.pinv_mul(&x, &mut out);
            assert!((&out - pinv(&m).unwrap() * &x).norm() < 1e-10 * (1.0 + out.norm()));
            let y = VecX::from_fn(m.ncols(), |i, _| (0.5 + i as f64).sin());
            f.kernel_projection(&y, &mut out);
            let expected = &y - pinv(&m).unwrap() * (&m * &y);
            assert!((&out - expected).norm() < 1e-10);
            // Relative agreement, or both at rounding level of the scale Π σ_max² (rank-deficient).
            let scale = theirs[0].powi(2 * theirs.len() as i32);
            let (g_rows, g_cols) = (gram_det_rows(&m).unwrap(), gram_det_columns(&m).unwrap());
            assert!((f.gram_det(true) - g_rows).abs() <= 1e-10 * g_rows.abs() + 1e-14 * scale);
            assert!((f.gram_det(false) - g_cols).abs() <= 1e-10 * g_cols.abs() + 1e-14 * scale);
        }
    }

    #[test]
    fn adjugate_factor_matches_its_definition() {
        let mut out = MatX::zeros(0, 0);
        for (m, by_rows) in [
            (sample(14, 18, 0.2), true),
            (sample(17, 6, 1.0), false),
            (sample(6, 6, 0.7), true),
            (sample(6, 6, 0.7), false),
        ] {
            let mut f = Factored::new();
            f.factor(&m);
            f.adjugate_factor(by_rows, &mut out);
            let expected = adjugate_by_definition(&m, by_rows);
            assert!(
                (&out - &expected).abs().max() < 1e-9 * (1.0 + expected.abs().max()),
                "{:?}",
                m.shape()
            );
        }
        // The Gram matrix of the long side is singular: its determinant and factor are 0.
        let mut f = Factored::new();
        f.factor(&sample(14, 18, 0.2));
        f.adjugate_factor(false, &mut out);
        assert_eq!(out.abs().max(), 0.0);
        assert_eq!(f.gram_det(false), 0.0);
    }

    #[test]
    fn a_warm_start_gives_the_same_factorisation_in_fewer_sweeps() {
        let m0 = sample(14, 18, 0.2);
        let m1 = &m0 + sample(14, 18, 3.0) * 1e-3;
        let mut cold = Factored::new();
        cold.factor(&m1);
        let mut warm = Factored::new();
        warm.factor(&m0);
        warm.refactor(&m1);
        assert!(
            warm.sweeps < cold.sweeps,
            "{} vs {}",
            warm.sweeps,
            cold.sweeps
        );
        let mut a: Vec<f64> = cold.singular_values().to_vec();
        let mut b: Vec<f64> = warm.singular_values().to_vec();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-13 * (1.0 + x));
        }
        let x = VecX::from_fn(14, |i, _| (1.0 + i as f64).cos());
        let (mut p, mut q) = (VecX::zeros(18), VecX::zeros(18));
        cold.pinv_mul(&x, &mut p);
        warm.pinv_mul(&x, &mut q);
        assert!((p - q).norm() < 1e-12);
        // A different shape falls back to a cold start.
        warm.refactor(&sample(12, 18, 0.5));
        cold.factor(&sample(12, 18, 0.5));
        assert_eq!(warm.sweeps, cold.sweeps);
    }

    #[test]
    fn the_slice_adjugate_factor_is_bit_identical_to_the_column_view_one() {
        // Wide, tall, square and rank-deficient shapes, both Gram sides, including the shapes
        // of the paper robot's matrices (12 × 18 and 12 × 6 in phase 1, 14 × 18 in phase 2).
        let mut rank_deficient = sample(5, 8, 0.4);
        let combo = rank_deficient.row(0) + 2.0 * rank_deficient.row(1);
        rank_deficient.row_mut(4).copy_from(&combo);
        let mut shapes = vec![rank_deficient.clone(), rank_deficient.transpose()];
        for (r, c) in [
            (12, 18),
            (12, 6),
            (14, 18),
            (14, 6),
            (17, 6),
            (6, 6),
            (2, 9),
        ] {
            for seed in 0..4 {
                shapes.push(sample(r, c, 0.3 + seed as f64));
            }
        }
        let (mut fast, mut slow) = (MatX::zeros(0, 0), MatX::zeros(0, 0));
        for m in &shapes {
            let mut f = Factored::new();
            f.factor(m);
            for by_rows in [true, false] {
                f.adjugate_factor(by_rows, &mut fast);
                reference::with_column_views(|| f.adjugate_factor(by_rows, &mut slow));
                let bits = |x: &MatX| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&slow), "{:?} {by_rows}", m.shape());
                assert_eq!(fast.shape(), m.shape());
            }
        }
    }

    #[test]
    fn a_budget_too_small_to_converge_is_reported() {
        let m = sample(14, 18, 0.2);
        let mut f = Factored::new();
        assert!(!f.converged(), "nothing factored yet");
        f.factor(&m);
        assert!(f.converged());
        let needed = f.sweeps;
        assert!(
            needed > 2,
            "a cold start needs several sweeps, took {needed}"
        );
        // One sweep fewer than needed: the last sweep still rotated, so it is not converged
        // (the confirming sweep is missing).
        f.set_max_sweeps(needed - 1);
        f.factor(&m);
        assert_eq!(f.sweeps, needed - 1);
        assert!(!f.converged());
        // Two sweeps leave the rows measurably non-orthogonal, and the flag says so.
        f.set_max_sweeps(2);
        f.factor(&m);
        assert!(!f.converged());
        let (k, len) = (f.k(), f.len());
        let worst = (0..k)
            .flat_map(|i| (i + 1..k).map(move |j| (i, j)))
            .map(|(i, j)| {
                let (xi, xj) = (&f.x[i * len..(i + 1) * len], &f.x[j * len..(j + 1) * len]);
                dot(xi, xj).abs() / (dot(xi, xi) * dot(xj, xj)).sqrt()
            })
            .fold(0.0, f64::max);
        assert!(
            worst > 1e3 * ORTHOGONALITY_TOL,
            "worst relative dot {worst:e}"
        );
        // Exactly the sweeps needed is enough, and a warm start from the unconverged state
        // converges within the default budget.
        f.set_max_sweeps(needed);
        f.factor(&m);
        assert!(f.converged());
        f.set_max_sweeps(1);
        f.factor(&m);
        assert!(!f.converged());
        f.set_max_sweeps(MAX_SWEEPS);
        f.refactor(&m);
        assert!(f.converged());
    }

    #[test]
    fn the_fast_kernels_give_the_reference_factorisation_up_to_rounding() {
        // Cold and warm, wide, tall, square and rank-deficient: singular values, M⁺x, the kernel
        // projection and both adjugate factors agree with the reference kernels to 1e-12
        // relative, in about as many sweeps.
        let mut rank_deficient = sample(5, 8, 0.4);
        let combo = rank_deficient.row(0) + 2.0 * rank_deficient.row(1);
        rank_deficient.row_mut(4).copy_from(&combo);
        let mut shapes = vec![rank_deficient.clone(), rank_deficient.transpose()];
        for (r, c) in [(11, 18), (12, 6), (14, 18), (15, 9), (6, 6), (19, 18)] {
            shapes.push(sample(r, c, 0.3 + r as f64));
        }
        for m0 in &shapes {
            let m1 = m0 + sample(m0.nrows(), m0.ncols(), 3.0) * 1e-3;
            let mut fast = Factored::new();
            fast.set_kernels(Kernels::Fast);
            let mut reference = Factored::new();
            for f in [&mut fast, &mut reference] {
                f.factor(m0);
                f.refactor(&m1);
                assert!(f.converged());
            }
            assert!(fast.sweeps <= reference.sweeps + 1, "{:?}", m0.shape());
            let sorted = |f: &Factored| {
                let mut v = f.singular_values().to_vec();
                v.sort_by(f64::total_cmp);
                v
            };
            let (a, b) = (sorted(&fast), sorted(&reference));
            let scale = b.last().copied().unwrap_or(1.0);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-13 * scale, "{x} vs {y}");
            }
            let x = VecX::from_fn(m1.nrows(), |i, _| (1.0 + i as f64).cos());
            let y = VecX::from_fn(m1.ncols(), |i, _| (0.5 + i as f64).sin());
            let (mut p, mut q) = (VecX::zeros(m1.ncols()), VecX::zeros(m1.ncols()));
            fast.pinv_mul(&x, &mut p);
            reference.pinv_mul(&x, &mut q);
            assert!((&p - &q).norm() <= 1e-12 * (1.0 + q.norm()));
            fast.kernel_projection(&y, &mut p);
            reference.kernel_projection(&y, &mut q);
            assert!((&p - &q).norm() <= 1e-12 * (1.0 + q.norm()));
            let (mut wf, mut wr) = (MatX::zeros(0, 0), MatX::zeros(0, 0));
            for by_rows in [true, false] {
                fast.adjugate_factor(by_rows, &mut wf);
                reference.adjugate_factor(by_rows, &mut wr);
                let big = wr.abs().max();
                assert!((&wf - &wr).abs().max() <= 1e-12 * (1.0 + big), "{by_rows}");
            }
            // The values-only factorisation makes the same rotations: the same bits.
            let mut values = Factored::new();
            values.set_kernels(Kernels::Fast);
            values.factor(m0);
            values.factor_values(&m1, true);
            let bits = |f: &Factored| {
                f.singular_values()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&values), bits(&fast));
            assert_eq!(
                values.gram_det(true).to_bits(),
                fast.gram_det(true).to_bits()
            );
        }
    }

    #[test]
    fn small_singular_values_keep_their_relative_accuracy() {
        // diag(1, 1e-7, 1e-9) turned by fixed rotations: σ_min² = 1e-18 must come out right.
        let d = MatX::from_diagonal(&VecX::from_vec(vec![1.0, 1e-7, 1e-9]));
        let q1 = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let q2 = nalgebra::Rotation3::from_euler_angles(-1.2, 0.4, 0.9);
        let r1 = MatX::from_fn(3, 3, |r, c| q1.matrix()[(r, c)]);
        let r2 = MatX::from_fn(3, 3, |r, c| q2.matrix()[(r, c)]);
        let m = r1 * d * r2;
        let mut f = Factored::new();
        f.factor(&m);
        let det = f.gram_det(true);
        assert!((det - 1e-32).abs() < 1e-6 * 1e-32, "det = {det:e}");
    }
}
