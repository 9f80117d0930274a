//! Generalized inverses with explicit tolerances: the SVD pseudo-inverse of sec. 3.2
//! (which is eq. 10 and eq. 21 wherever those exist), the weighted inverse of eq. 12,
//! range projectors `J J^#` (eq. 11, 14-16) and left null spaces (note 4 of
//! `docs/paper-values.md`).
//!
//! The matrices are small (3x2 up to 6x12). Every rank decision goes through
//! [`Tolerances`]: a singular value counts when `sigma_k > max(rank_atol, rank_rtol * sigma_1)`.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Numerical tolerances of every rank, singularity and verdict decision.
///
/// Defaults: `rank_atol = 1e-12`, `rank_rtol = 1e-9`, `zero_atol = 1e-9`,
/// `zero_rtol = 1e-9`, `ik_residual = 1e-12`, `ik_max_iterations = 100`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Absolute floor of the rank threshold (same unit as the matrix entries).
    pub rank_atol: f64,
    /// Rank threshold relative to the largest singular value.
    pub rank_rtol: f64,
    /// A twist component counts as zero when `|x| <= zero_atol + zero_rtol * scale`
    /// (m/s or rad/s), where `scale` is the size of the motion involved.
    pub zero_atol: f64,
    /// Relative part of the zero test, see `zero_atol`.
    pub zero_rtol: f64,
    /// Inverse kinematics stops when the pose error (m and rad, max-norm) is below this.
    pub ik_residual: f64,
    /// Inverse kinematics gives up after this many Newton steps from one seed.
    pub ik_max_iterations: usize,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            rank_atol: 1e-12,
            rank_rtol: 1e-9,
            zero_atol: 1e-9,
            zero_rtol: 1e-9,
            ik_residual: 1e-12,
            ik_max_iterations: 100,
        }
    }
}

impl Tolerances {
    /// The threshold below which a singular value is treated as zero, given the largest one.
    pub fn rank_threshold(&self, sigma_1: f64) -> f64 {
        self.rank_atol.max(self.rank_rtol * sigma_1)
    }

    /// Whether a twist or velocity component `x` is zero at the given scale.
    pub fn is_zero(&self, x: f64, scale: f64) -> bool {
        x.abs() <= self.zero_atol + self.zero_rtol * scale
    }
}

/// Errors of the linear algebra layer.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LinalgError {
    /// A matrix entry was NaN or infinite.
    #[error("matrix has a non-finite entry")]
    NonFinite,
    /// The SVD iteration did not converge (it does for every finite matrix in practice).
    #[error("singular value decomposition did not converge")]
    SvdNotConverged,
    /// Joint weights must be positive and finite, one per column.
    #[error("weights must be {expected} positive finite numbers, got {got:?}")]
    BadWeights {
        /// Number of weights needed (columns of the matrix).
        expected: usize,
        /// What was given.
        got: Vec<f64>,
    },
}

/// A generalized inverse with what was learnt while computing it.
#[derive(Clone, Debug)]
pub struct GeneralizedInverse {
    /// `A^#`, n x m for an m x n matrix `A`.
    pub inverse: DMatrix<f64>,
    /// Numerical rank of `A` (of `A W^1/2` when weighted).
    pub rank: usize,
    /// Singular values of `A` (of `A W^1/2` when weighted), sorted descending, length min(m, n).
    pub singular_values: DVector<f64>,
}

fn check_finite(a: &DMatrix<f64>) -> Result<(), LinalgError> {
    if a.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(LinalgError::NonFinite)
    }
}

/// One-sided Jacobi (Hestenes) orthogonalisation of the columns of `g`: returns `(W, V)`
/// with `g V = W`, `V` orthogonal and the columns of `W` mutually orthogonal. The column
/// norms of `W` are the singular values of `g`, to high relative accuracy.
///
/// Why not `nalgebra::SVD`: on rank-deficient matrices with zero columns (exactly the
/// reduced Jacobians `J_f` of eq. 7) its singular vectors can lose orthogonality at the
/// 1e-7 level, which shows in `J_f J_f^#`. Jacobi rotations keep it at 1e-16 and are
/// cheap at these sizes.
fn jacobi(mut w: DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    check_finite(&w)?;
    let n = w.ncols();
    let mut v = DMatrix::<f64>::identity(n, n);
    // Columns shorter than eps |g|_F are numerically zero: rotating them gains nothing.
    let tiny = (f64::EPSILON * w.norm()).powi(2);
    let orth_tol = (w.nrows().max(1) as f64) * f64::EPSILON;
    const MAX_SWEEPS: usize = 60;
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for i in 0..n {
            for j in (i + 1)..n {
                let alpha = w.column(i).norm_squared();
                let beta = w.column(j).norm_squared();
                let gamma = w.column(i).dot(&w.column(j));
                // Orthogonal to rounding: a dot product of `rows` terms carries an
                // error of about rows * eps |x| |y|, so a stricter test can cycle.
                if alpha <= tiny || beta <= tiny || gamma.abs() <= orth_tol * (alpha * beta).sqrt()
                {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for m in [&mut w, &mut v] {
                    for r in 0..m.nrows() {
                        let (x, y) = (m[(r, i)], m[(r, j)]);
                        m[(r, i)] = c * x - s * y;
                        m[(r, j)] = s * x + c * y;
                    }
                }
            }
        }
        if !rotated {
            return Ok((w, v));
        }
    }
    Err(LinalgError::SvdNotConverged)
}

/// `(left, sigma, right)` of [`thin_svd`].
type ThinSvd = (DMatrix<f64>, Vec<f64>, DMatrix<f64>);

/// Thin SVD parts of an m x n matrix as `(left, sigma, right)` pairs: `a = sum_j sigma_j
/// left_j right_j^T` over j < min(m, n); vectors of zero singular values are zero.
fn thin_svd(a: &DMatrix<f64>) -> Result<ThinSvd, LinalgError> {
    let (m, n) = a.shape();
    let tall = n <= m;
    let (w, v) = jacobi(if tall { a.clone() } else { a.transpose() })?;
    let sigma: Vec<f64> = (0..w.ncols()).map(|j| w.column(j).norm()).collect();
    let mut unit = w;
    for (j, s) in sigma.iter().enumerate() {
        if *s > 0.0 {
            unit.column_mut(j).unscale_mut(*s);
        }
    }
    // tall: a V = W, so left = W / sigma, right = V; wide: a^T V = W, so left = V, right = W / sigma.
    Ok(if tall {
        (unit, sigma, v)
    } else {
        (v, sigma, unit)
    })
}

/// Singular values of `a`, sorted descending, length min(rows, cols).
///
/// # Errors
///
/// [`LinalgError::NonFinite`] for a NaN or infinite entry,
/// [`LinalgError::SvdNotConverged`] if the SVD does not converge.
pub fn singular_values(a: &DMatrix<f64>) -> Result<DVector<f64>, LinalgError> {
    if a.is_empty() {
        return Ok(DVector::zeros(0));
    }
    let (_, mut s, _) = thin_svd(a)?;
    s.sort_by(|x, y| y.total_cmp(x));
    Ok(DVector::from_vec(s))
}

/// The k-th singular value (1-based) of an m x n matrix, 0 when k > min(m, n).
///
/// With `k = m` this is `sigma_min` of sec. 3.2 (`docs/notation.md`): the m-th singular value of the
/// m x l leg Jacobian, zero when fewer than m columns are left.
pub fn kth_singular_value(sv: &DVector<f64>, k: usize) -> f64 {
    if k == 0 {
        return f64::NAN;
    }
    sv.get(k - 1).copied().unwrap_or(0.0)
}

/// Moore-Penrose pseudo-inverse through the SVD, `A^+ = V S^+ U^T`, with the rank
/// threshold of [`Tolerances::rank_threshold`] (sec. 3.2). Equals eq. 10 when `A` has
/// full row rank and eq. 21 when it has full column rank. Zero columns of `A` give zero
/// rows of `A^+`, which is how eq. 7's zeroed columns drop out of eq. 9.
///
/// # Errors
///
/// As [`singular_values`].
pub fn pinv(a: &DMatrix<f64>, tol: &Tolerances) -> Result<GeneralizedInverse, LinalgError> {
    let (m, n) = a.shape();
    let k = m.min(n);
    if k == 0 {
        return Ok(GeneralizedInverse {
            inverse: DMatrix::zeros(n, m),
            rank: 0,
            singular_values: DVector::zeros(0),
        });
    }
    let (left, s, right) = thin_svd(a)?;
    let sigma_1 = s.iter().cloned().fold(0.0, f64::max);
    let threshold = tol.rank_threshold(sigma_1);
    let mut inverse = DMatrix::zeros(n, m);
    let mut rank = 0;
    for (j, &sj) in s.iter().enumerate() {
        if sj > threshold {
            rank += 1;
            // A^+ += right_j left_j^T / sigma_j
            inverse += (right.column(j) / sj) * left.column(j).transpose();
        }
    }
    let mut sorted = s;
    sorted.sort_by(|x, y| y.total_cmp(x));
    Ok(GeneralizedInverse {
        inverse,
        rank,
        singular_values: DVector::from_vec(sorted),
    })
}

/// Weighted generalized inverse of eq. 12, `A^# = W A^T (A W A^T)^-1`, computed as
/// `W^1/2 (A W^1/2)^+` so that it also holds when `A` loses rank. `weights` is the
/// diagonal of `W` (one positive entry per column); the solution `x = A^# b` minimises
/// `x^T W^-1 x` among the least-squares solutions of `A x = b`.
///
/// # Errors
///
/// [`LinalgError::BadWeights`] for weights of the wrong length or not positive and
/// finite; otherwise as [`singular_values`].
pub fn weighted_pinv(
    a: &DMatrix<f64>,
    weights: &[f64],
    tol: &Tolerances,
) -> Result<GeneralizedInverse, LinalgError> {
    let n = a.ncols();
    if weights.len() != n || weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(LinalgError::BadWeights {
            expected: n,
            got: weights.to_vec(),
        });
    }
    let half = DVector::from_iterator(n, weights.iter().map(|w| w.sqrt()));
    let mut scaled = a.clone();
    for (j, h) in half.iter().enumerate() {
        scaled.column_mut(j).scale_mut(*h);
    }
    let mut g = pinv(&scaled, tol)?;
    for (i, h) in half.iter().enumerate() {
        g.inverse.row_mut(i).scale_mut(*h);
    }
    Ok(g)
}

/// Either inverse: weighted (eq. 12) when weights are given, plain (sec. 3.2) otherwise.
///
/// # Errors
///
/// As [`weighted_pinv`] (with weights) or [`pinv`].
pub fn generalized_inverse(
    a: &DMatrix<f64>,
    weights: Option<&[f64]>,
    tol: &Tolerances,
) -> Result<GeneralizedInverse, LinalgError> {
    match weights {
        Some(w) => weighted_pinv(a, w, tol),
        None => pinv(a, tol),
    }
}

/// Orthonormal basis of the left null space of `a` (m x n): an m x (m - rank) matrix `N`
/// with `N^T a = 0`. Used for the constraint rows `N_i^T` of note 4.
///
/// # Errors
///
/// As [`singular_values`].
pub fn left_null_space(a: &DMatrix<f64>, tol: &Tolerances) -> Result<DMatrix<f64>, LinalgError> {
    let m = a.nrows();
    if a.ncols() == 0 {
        return Ok(DMatrix::identity(m, m));
    }
    // a^T V = W with V an orthogonal m x m matrix: columns of V whose W column vanishes
    // span the left null space.
    let (w, v) = jacobi(a.transpose())?;
    let s: Vec<f64> = (0..m).map(|j| w.column(j).norm()).collect();
    let sigma_1 = s.iter().cloned().fold(0.0, f64::max);
    let threshold = tol.rank_threshold(sigma_1);
    let null: Vec<usize> = (0..m).filter(|&j| s[j] <= threshold).collect();
    let mut n = DMatrix::zeros(m, null.len());
    for (k, &j) in null.iter().enumerate() {
        n.column_mut(k).copy_from(&v.column(j));
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinv_of_full_row_rank_matches_eq_10() {
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.0, 0.0, 1.0, 3.0]);
        let g = pinv(&a, &Tolerances::default()).unwrap();
        let closed = a.transpose() * (&a * a.transpose()).try_inverse().unwrap();
        assert!((g.inverse - closed).amax() < 1e-12);
        assert_eq!(g.rank, 2);
    }

    #[test]
    fn zero_columns_give_zero_rows() {
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 2.0, 3.0, 0.0, 1.0]);
        let g = pinv(&a, &Tolerances::default()).unwrap();
        assert!(g.inverse.row(1).amax() < 1e-15);
    }

    #[test]
    fn weighted_inverse_matches_eq_12_at_full_rank() {
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.5, -1.0, 1.0, 3.0]);
        let w = [2.0, 0.5, 1.5];
        let g = weighted_pinv(&a, &w, &Tolerances::default()).unwrap();
        let wm = DMatrix::from_diagonal(&DVector::from_row_slice(&w));
        let closed = &wm * a.transpose() * (&a * &wm * a.transpose()).try_inverse().unwrap();
        assert!((g.inverse - closed).amax() < 1e-12);
    }

    #[test]
    fn left_null_space_is_orthonormal_and_annihilates() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let n = left_null_space(&a, &Tolerances::default()).unwrap();
        assert_eq!(n.ncols(), 1);
        assert!((n.transpose() * &a).amax() < 1e-12);
        assert!(((n.transpose() * &n)[(0, 0)] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn reduced_jacobian_projector_is_exact() {
        // Regression: nalgebra's SVD left J_f J_f^# J_f - J_f at 4e-7 for this J_f.
        let a = DMatrix::from_row_slice(
            3,
            4,
            &[
                0.0,
                0.0,
                0.808736084303203,
                -1.1e-16,
                0.0,
                0.0,
                0.588171697675026,
                0.25,
                0.0,
                0.0,
                0.0,
                1.0,
            ],
        );
        let g = pinv(&a, &Tolerances::default()).unwrap();
        assert!((&a * &g.inverse * &a - &a).amax() < 1e-15);
        assert_eq!(g.rank, 2);
    }

    #[test]
    fn singular_values_of_wide_and_tall_agree() {
        let a = DMatrix::from_row_slice(2, 3, &[3.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
        assert_eq!(singular_values(&a).unwrap().as_slice(), &[3.0, 2.0]);
        assert_eq!(
            singular_values(&a.transpose()).unwrap().as_slice(),
            &[3.0, 2.0]
        );
    }

    #[test]
    fn non_finite_is_an_error_not_a_panic() {
        let a = DMatrix::from_row_slice(1, 2, &[f64::NAN, 1.0]);
        assert_eq!(
            pinv(&a, &Tolerances::default()).unwrap_err(),
            LinalgError::NonFinite
        );
    }

    #[test]
    fn jacobi_converges_when_rounding_keeps_gamma_at_eps() {
        // Passive columns of a 3-PRPR leg met in a simulation: with the plain eps test the
        // rotation left gamma = +-3.3e-16 against a bound of 3.1e-16 on every sweep.
        let a = DMatrix::from_column_slice(
            3,
            2,
            &[
                1.5065225072629422,
                -0.134134338475028,
                1.0,
                0.130801098943082,
                -0.21305180711573904,
                1.0,
            ],
        );
        let g = pinv(&a, &Tolerances::default()).unwrap();
        assert_eq!(g.rank, 2);
        assert!((&g.inverse * &a - DMatrix::<f64>::identity(2, 2)).amax() < 1e-14);
        let n = left_null_space(&a, &Tolerances::default()).unwrap();
        assert_eq!(n.ncols(), 1);
        assert!((n.transpose() * &a).amax() < 1e-14);
    }
}

#[cfg(test)]
mod jacobi_regression {
    use super::*;

    /// Regression: a well-conditioned 6x6 leg Jacobian (a 6-PUPS leg with one column
    /// removed, singular values 2.03 .. 0.437) made the Jacobi sweeps cycle at the
    /// rounding level and report `SvdNotConverged`.
    #[test]
    fn jacobi_converges_on_a_well_conditioned_6x6() {
        let cols = [
            -0.9826944356673428,
            -0.14605281776271697,
            -0.11393077078653198,
            0.0,
            0.0,
            0.0,
            0.0,
            -1.2000000000000002,
            -0.5660444431189781,
            1.0,
            0.0,
            0.0,
            0.9321999537134704,
            -0.2897884714478792,
            -0.7913997705692438,
            0.0,
            0.9390263471761194,
            -0.3438451967224118,
            0.28285293045899973,
            -0.2552185247818558,
            0.9245851633781118,
            0.0,
            0.0,
            0.0,
            -0.0202046677950507,
            0.1692748211349148,
            -0.4138804323743288,
            0.016893291607531516,
            0.9257348306653761,
            0.37779576492016237,
            -0.11715299232691481,
            -0.14945607233262959,
            -0.20056512075117744,
            0.8408427386295444,
            0.06242707691215349,
            -0.5376675078170261,
        ];
        let a = DMatrix::from_column_slice(6, 6, &cols);
        let sv = singular_values(&a).unwrap();
        // numpy.linalg.svd of the same matrix.
        let want = [
            2.03266442, 1.65189285, 1.23290851, 0.78087111, 0.65972564, 0.43681335,
        ];
        for (s, w) in sv.iter().zip(want) {
            assert!((s - w).abs() < 1e-7, "{sv:?}");
        }
    }
}
