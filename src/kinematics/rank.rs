//! Rank, singular values, the pseudo-inverse, and the singular configurations of Sec. 5.1.
//!
//! Everything goes through one SVD (nalgebra). The numerical rank counts singular values above
//! `tol = max(rows, cols) · ε · σ_max` (the LAPACK/NumPy convention); the pseudo-inverse inverts
//! exactly those. `V2 = det(AᵀA)` and `V3 = det(BBᵀ)` are the products of the squared singular
//! values, which stays accurate where forming the Gram matrix would not.

use crate::math::MatX;

/// Relative tolerance factor of the numerical rank: `tol = max(rows, cols) · RANK_EPS · σ_max`.
pub const RANK_EPS: f64 = f64::EPSILON;

/// Singular values in decreasing order.
pub fn singular_values(m: &MatX) -> Vec<f64> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Vec::new();
    }
    let mut s: Vec<f64> = m
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// The rank tolerance for a matrix with largest singular value `sigma_max`.
pub fn rank_tolerance(rows: usize, cols: usize, sigma_max: f64) -> f64 {
    rows.max(cols) as f64 * RANK_EPS * sigma_max
}

/// Numerical rank (see the module docs for the tolerance).
pub fn numerical_rank(m: &MatX) -> usize {
    let s = singular_values(m);
    let Some(&max) = s.first() else { return 0 };
    let tol = rank_tolerance(m.nrows(), m.ncols(), max);
    s.iter().filter(|&&v| v > tol).count()
}

/// Moore–Penrose pseudo-inverse by SVD, inverting the singular values above the rank tolerance.
pub fn pinv(m: &MatX) -> MatX {
    let (rows, cols) = m.shape();
    if rows == 0 || cols == 0 {
        return MatX::zeros(cols, rows);
    }
    let svd = m.clone().svd(true, true);
    let max = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let tol = rank_tolerance(rows, cols, max);
    match svd.pseudo_inverse(tol) {
        Ok(p) => p,
        // Only fails when U or Vᵀ were not computed, which we always request.
        Err(_) => MatX::zeros(cols, rows),
    }
}

/// `det(AᵀA)` for a matrix with at least as many rows as columns (Eq. 25); 0 otherwise.
pub fn gram_det_columns(a: &MatX) -> f64 {
    if a.nrows() < a.ncols() {
        return 0.0;
    }
    singular_values(a).iter().map(|s| s * s).product()
}

/// `det(BBᵀ)` for a matrix with at most as many rows as columns (Eq. 26); 0 otherwise.
pub fn gram_det_rows(b: &MatX) -> f64 {
    if b.nrows() > b.ncols() {
        return 0.0;
    }
    singular_values(b).iter().map(|s| s * s).product()
}

/// The singular configurations of Sec. 5.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Singularity {
    /// I: `A_σ` loses column rank — the motion is not uniquely defined.
    I,
    /// II: `B_σ` loses row rank — the input becomes excessive.
    II,
}

/// How close a pair `(A_p, B_p)` is to the singular configurations.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Conditioning {
    pub rank_a: usize,
    pub rank_b: usize,
    /// Singular values of `A_p`, decreasing.
    pub singular_values_a: Vec<f64>,
    /// Singular values of `B_p`, decreasing.
    pub singular_values_b: Vec<f64>,
    /// `σ_min/σ_max` of `A_p` (0 when it lacks full column rank).
    pub relative_min_a: f64,
    /// `σ_min/σ_max` of `B_p` (0 when it lacks full row rank).
    pub relative_min_b: f64,
    /// The configuration the posture is nearest to, if either ratio is below [`NEAR_SINGULAR`].
    pub near: Option<Singularity>,
}

/// A relative smallest singular value below this counts as "near" a singular configuration.
pub const NEAR_SINGULAR: f64 = 1e-3;

impl Conditioning {
    /// Analyses `A_p` (needs full column rank) and `B_p` (needs full row rank).
    pub fn of(a: &MatX, b: &MatX) -> Self {
        let sa = singular_values(a);
        let sb = singular_values(b);
        let rel = |s: &[f64], full: usize| match (s.first(), s.len() >= full) {
            (Some(&max), true) if max > 0.0 => s[full - 1] / max,
            _ => 0.0,
        };
        let relative_min_a = rel(&sa, a.ncols());
        let relative_min_b = rel(&sb, b.nrows());
        let near = if relative_min_a.min(relative_min_b) >= NEAR_SINGULAR {
            None
        } else if relative_min_a <= relative_min_b {
            Some(Singularity::I)
        } else {
            Some(Singularity::II)
        };
        Conditioning {
            rank_a: numerical_rank(a),
            rank_b: numerical_rank(b),
            singular_values_a: sa,
            singular_values_b: sb,
            relative_min_a,
            relative_min_b,
            near,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_is_a_generalised_inverse() {
        let m = MatX::from_row_slice(
            3,
            4,
            &[1.0, 2.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 3.0, 1.0, 1.0],
        );
        // Row 3 = row 1 + row 2: rank 2.
        assert_eq!(numerical_rank(&m), 2);
        let p = pinv(&m);
        let mpm = &m * &p * &m;
        assert!((mpm - &m).abs().max() < 1e-12);
        let pmp = &p * &m * &p;
        assert!((pmp - &p).abs().max() < 1e-12);
        assert!(gram_det_rows(&m).abs() < 1e-20);
    }

    #[test]
    fn conditioning_names_the_nearer_singular_configuration() {
        let a = MatX::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let b = MatX::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert_eq!(Conditioning::of(&a, &b).near, None);
        // A loses column rank (second column tiny): configuration I.
        let a_sing = MatX::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1e-6, 1.0, 0.0]);
        let c = Conditioning::of(&a_sing, &b);
        assert_eq!(c.near, Some(Singularity::I));
        assert!(c.relative_min_a < NEAR_SINGULAR);
        // B loses row rank (rows nearly parallel): configuration II.
        let b_sing = MatX::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 1.0, 1e-7, 0.0]);
        let c = Conditioning::of(&a, &b_sing);
        assert_eq!(c.near, Some(Singularity::II));
        assert_eq!(c.rank_b, 2);
        assert!(c.relative_min_b < NEAR_SINGULAR);
    }

    #[test]
    fn gram_determinants_match_direct_products() {
        let a = MatX::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 7.0]);
        let direct = (a.transpose() * &a).determinant();
        assert!((gram_det_columns(&a) - direct).abs() < 1e-9 * direct.abs());
        let b = a.transpose();
        assert!((gram_det_rows(&b) - direct).abs() < 1e-9 * direct.abs());
    }
}
