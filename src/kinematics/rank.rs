//! Rank, singular values, the pseudo-inverse, and the singular configurations of Sec. 5.1.
//!
//! Everything goes through one SVD (nalgebra's Golub–Kahan bidiagonalisation with implicit
//! shifts), capped at [`SVD_MAX_NITER`] iterations: a matrix with a non-finite entry, or one
//! whose iteration does not converge in the budget, gives a [`RankError`] instead of a loop
//! without end or a panic. The numerical rank counts singular values above
//! `tol = max(rows, cols) · ε · σ_max` (the LAPACK/NumPy convention); the pseudo-inverse inverts
//! exactly those. `V2 = det(AᵀA)` and `V3 = det(BBᵀ)` are the products of the squared singular
//! values, which stays accurate where forming the Gram matrix would not.

use nalgebra::SVD;
use thiserror::Error;

use crate::math::MatX;

/// Relative tolerance factor of the numerical rank: `tol = max(rows, cols) · RANK_EPS · σ_max`.
pub const RANK_EPS: f64 = f64::EPSILON;

/// Iteration budget of one SVD. nalgebra counts one implicit-shift QR step on the bidiagonal
/// matrix as an iteration; the model matrices (at most 20 × 18) need a few dozen, so the budget
/// is reached only by a matrix on which the iteration stalls.
pub const SVD_MAX_NITER: usize = 1000;

/// The convergence tolerance of nalgebra's `svd()`, `5 ε`, kept so that results do not change.
const SVD_EPS: f64 = 5.0 * f64::EPSILON;

/// Why an SVD-based quantity could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RankError {
    #[error("the {rows}x{cols} matrix has a non-finite entry at row {row}, column {col}")]
    NonFinite {
        rows: usize,
        cols: usize,
        row: usize,
        col: usize,
    },
    #[error("the SVD of the {rows}x{cols} matrix did not converge in {max_niter} iterations")]
    NotConverged {
        rows: usize,
        cols: usize,
        max_niter: usize,
    },
    #[error("pseudo-inverse of the {rows}x{cols} matrix: {reason}")]
    PseudoInverse {
        rows: usize,
        cols: usize,
        reason: &'static str,
    },
}

/// The SVD of a non-empty matrix with at most `max_niter` iterations.
fn svd(
    m: &MatX,
    vectors: bool,
    max_niter: usize,
) -> Result<SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, RankError> {
    let (rows, cols) = m.shape();
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        // Column-major storage.
        return Err(RankError::NonFinite {
            rows,
            cols,
            row: i % rows,
            col: i / rows,
        });
    }
    m.clone()
        .try_svd(vectors, vectors, SVD_EPS, max_niter)
        .ok_or(RankError::NotConverged {
            rows,
            cols,
            max_niter,
        })
}

/// Singular values in decreasing order, with an iteration budget (see [`SVD_MAX_NITER`]).
fn singular_values_within(m: &MatX, max_niter: usize) -> Result<Vec<f64>, RankError> {
    if m.nrows() == 0 || m.ncols() == 0 {
        return Ok(Vec::new());
    }
    let mut s: Vec<f64> = svd(m, false, max_niter)?
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|a, b| b.total_cmp(a));
    Ok(s)
}

/// Singular values in decreasing order.
pub fn singular_values(m: &MatX) -> Result<Vec<f64>, RankError> {
    singular_values_within(m, SVD_MAX_NITER)
}

/// The rank tolerance for a matrix with largest singular value `sigma_max`.
pub fn rank_tolerance(rows: usize, cols: usize, sigma_max: f64) -> f64 {
    rows.max(cols) as f64 * RANK_EPS * sigma_max
}

/// Numerical rank (see the module docs for the tolerance).
pub fn numerical_rank(m: &MatX) -> Result<usize, RankError> {
    let s = singular_values(m)?;
    let Some(&max) = s.first() else { return Ok(0) };
    let tol = rank_tolerance(m.nrows(), m.ncols(), max);
    Ok(s.iter().filter(|&&v| v > tol).count())
}

/// Moore–Penrose pseudo-inverse by SVD, inverting the singular values above the rank tolerance.
pub fn pinv(m: &MatX) -> Result<MatX, RankError> {
    let (rows, cols) = m.shape();
    if rows == 0 || cols == 0 {
        return Ok(MatX::zeros(cols, rows));
    }
    let svd = svd(m, true, SVD_MAX_NITER)?;
    let max = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let tol = rank_tolerance(rows, cols, max);
    svd.pseudo_inverse(tol)
        .map_err(|reason| RankError::PseudoInverse { rows, cols, reason })
}

/// `det(AᵀA)` for a matrix with at least as many rows as columns (Eq. 25); 0 otherwise.
pub fn gram_det_columns(a: &MatX) -> Result<f64, RankError> {
    if a.nrows() < a.ncols() {
        return Ok(0.0);
    }
    Ok(singular_values(a)?.iter().map(|s| s * s).product())
}

/// `det(BBᵀ)` for a matrix with at most as many rows as columns (Eq. 26); 0 otherwise.
pub fn gram_det_rows(b: &MatX) -> Result<f64, RankError> {
    if b.nrows() > b.ncols() {
        return Ok(0.0);
    }
    Ok(singular_values(b)?.iter().map(|s| s * s).product())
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
    pub fn of(a: &MatX, b: &MatX) -> Result<Self, RankError> {
        let sa = singular_values(a)?;
        let sb = singular_values(b)?;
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
        Ok(Conditioning {
            rank_a: numerical_rank(a)?,
            rank_b: numerical_rank(b)?,
            singular_values_a: sa,
            singular_values_b: sb,
            relative_min_a,
            relative_min_b,
            near,
        })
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
        assert_eq!(numerical_rank(&m).unwrap(), 2);
        let p = pinv(&m).unwrap();
        let mpm = &m * &p * &m;
        assert!((mpm - &m).abs().max() < 1e-12);
        let pmp = &p * &m * &p;
        assert!((pmp - &p).abs().max() < 1e-12);
        assert!(gram_det_rows(&m).unwrap().abs() < 1e-20);
    }

    #[test]
    fn conditioning_names_the_nearer_singular_configuration() {
        let a = MatX::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let b = MatX::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert_eq!(Conditioning::of(&a, &b).unwrap().near, None);
        // A loses column rank (second column tiny): configuration I.
        let a_sing = MatX::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1e-6, 1.0, 0.0]);
        let c = Conditioning::of(&a_sing, &b).unwrap();
        assert_eq!(c.near, Some(Singularity::I));
        assert!(c.relative_min_a < NEAR_SINGULAR);
        // B loses row rank (rows nearly parallel): configuration II.
        let b_sing = MatX::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 1.0, 1e-7, 0.0]);
        let c = Conditioning::of(&a, &b_sing).unwrap();
        assert_eq!(c.near, Some(Singularity::II));
        assert_eq!(c.rank_b, 2);
        assert!(c.relative_min_b < NEAR_SINGULAR);
    }

    #[test]
    fn gram_determinants_match_direct_products() {
        let a = MatX::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 7.0]);
        let direct = (a.transpose() * &a).determinant();
        assert!((gram_det_columns(&a).unwrap() - direct).abs() < 1e-9 * direct.abs());
        let b = a.transpose();
        assert!((gram_det_rows(&b).unwrap() - direct).abs() < 1e-9 * direct.abs());
    }

    fn sample(rows: usize, cols: usize) -> MatX {
        MatX::from_fn(rows, cols, |r, c| {
            (0.2 + 0.37 * r as f64 * (c as f64 + 1.3)).sin()
        })
    }

    #[test]
    fn an_svd_that_does_not_converge_in_its_budget_is_an_error() {
        let m = sample(14, 18);
        // The default budget suffices, and gives nalgebra's uncapped result.
        let capped = singular_values(&m).unwrap();
        let mut uncapped: Vec<f64> = m
            .clone()
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect();
        uncapped.sort_by(|a, b| b.total_cmp(a));
        assert_eq!(capped, uncapped);
        // One iteration cannot diagonalise a 14x18 bidiagonal matrix.
        assert_eq!(
            singular_values_within(&m, 1),
            Err(RankError::NotConverged {
                rows: 14,
                cols: 18,
                max_niter: 1
            })
        );
    }

    #[test]
    fn a_non_finite_entry_is_an_error_not_a_panic() {
        let mut m = sample(4, 6);
        m[(2, 5)] = f64::NAN;
        let err = RankError::NonFinite {
            rows: 4,
            cols: 6,
            row: 2,
            col: 5,
        };
        assert_eq!(singular_values(&m), Err(err.clone()));
        assert_eq!(pinv(&m), Err(err.clone()));
        m[(2, 5)] = f64::INFINITY;
        assert_eq!(numerical_rank(&m), Err(err.clone()));
        assert!(Conditioning::of(&m, &m.transpose()).is_err());
    }
}
