//! Generic solvers of small dense problems with bounds, used by the velocity limits of
//! [`crate::limits`]: bounded-variable least squares (Stark and Parker's BVLS, active
//! set, finite) and a minimum-norm QP with an equality constraint and bounds (primal
//! active set). Sizes are tiny (`n <= 12` columns); least-squares steps use the Jacobi
//! SVD pseudo-inverse of [`crate::linalg`]. No knowledge of legs or failures.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use crate::linalg::{pinv, LinalgError, Tolerances};

/// Errors of the solvers.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SolverError {
    /// The linear algebra failed (non-finite input).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// An active-set solver hit its iteration cap (degenerate cycling; not seen in tests).
    #[error("{solver} did not converge in {iterations} iterations")]
    NotConverged {
        /// Which solver.
        solver: &'static str,
        /// Iterations done.
        iterations: usize,
    },
}

/// Bounded-variable least squares (Stark and Parker, 1995): `min |A x - b|` with
/// `lo <= x <= hi` (bounds may be infinite, `lo <= hi`; one bound pair per column of
/// `A`). Returns `x` and which variables are at a bound (`-1` lower, `1` upper, `0`
/// free). Free-set steps are minimum-norm least-squares solutions through the SVD
/// pseudo-inverse with the rank tolerance of `tol`.
///
/// # Errors
///
/// [`SolverError::Linalg`] for non-finite input, [`SolverError::NotConverged`] when the
/// active set cycles past its iteration cap.
pub fn bvls(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerances,
) -> Result<(DVector<f64>, Vec<i8>), SolverError> {
    let n = a.ncols();
    let mut x = DVector::from_fn(n, |i, _| 0.0f64.clamp(lo[i], hi[i]));
    let mut state: Vec<i8> = (0..n)
        .map(|i| {
            if lo[i] == hi[i] || (x[i] == lo[i] && lo[i] > 0.0) {
                -1
            } else if x[i] == hi[i] && hi[i] < 0.0 {
                1
            } else {
                0
            }
        })
        .collect();
    let scale = a.amax() * (b.amax() + a.amax() * x.amax()) + f64::MIN_POSITIVE;
    let eps_w = 1e-13 * scale;
    let mut blocked = vec![false; n];
    let cap = 20 * (n + 1) * (n + 1);
    let mut iterations = 0;
    let mut just_freed: Option<usize> = None;
    let mut last_freed: Option<(usize, f64)> = None;
    loop {
        // inner loop: least squares on the free set, kept feasible by interpolation
        loop {
            iterations += 1;
            if iterations > cap {
                return Err(SolverError::NotConverged {
                    solver: "bounded least squares",
                    iterations,
                });
            }
            let free: Vec<usize> = (0..n).filter(|&i| state[i] == 0).collect();
            if free.is_empty() {
                break;
            }
            let mut rhs = b.clone();
            for i in (0..n).filter(|&i| state[i] != 0) {
                rhs -= a.column(i) * x[i];
            }
            let af = sub_columns(a, &free);
            let z = pinv(&af, tol)?.inverse * rhs;
            let mut alpha = 1.0f64;
            let mut hit: Option<usize> = None;
            for (c, &i) in free.iter().enumerate() {
                let d = z[c] - x[i];
                let t = if z[c] < lo[i] {
                    (lo[i] - x[i]) / d
                } else if z[c] > hi[i] {
                    (hi[i] - x[i]) / d
                } else {
                    continue;
                };
                let t = t.clamp(0.0, 1.0);
                if hit.is_none() || t < alpha {
                    alpha = t;
                    hit = Some(i);
                }
            }
            let Some(stop) = hit else {
                for (c, &i) in free.iter().enumerate() {
                    x[i] = z[c];
                }
                break;
            };
            if alpha == 0.0 && just_freed == Some(stop) {
                // the variable just freed cannot move inward: keep it bound
                state[stop] = if x[stop] <= lo[stop] { -1 } else { 1 };
                blocked[stop] = true;
                just_freed = None;
                continue;
            }
            for (c, &i) in free.iter().enumerate() {
                let xi = x[i] + alpha * (z[c] - x[i]);
                let span = 1e-14 * (1.0 + xi.abs());
                if z[c] < lo[i] && (i == stop || xi <= lo[i] + span) {
                    x[i] = lo[i];
                    state[i] = -1;
                } else if z[c] > hi[i] && (i == stop || xi >= hi[i] - span) {
                    x[i] = hi[i];
                    state[i] = 1;
                } else {
                    x[i] = xi.clamp(lo[i], hi[i]);
                }
            }
            just_freed = None;
        }
        // a freed variable that bought no decrease stays blocked until something does
        let res = (b - a * &x).norm();
        if let Some((t, before)) = last_freed.take() {
            if res < before * (1.0 - 1e-12) {
                blocked.iter_mut().for_each(|b| *b = false);
            } else {
                blocked[t] = true;
            }
        }
        // outer step: free the bound variable whose gradient points most into the box
        let w = a.transpose() * (b - a * &x);
        let mut best: Option<(usize, f64)> = None;
        for i in 0..n {
            if blocked[i] || state[i] == 0 || lo[i] == hi[i] {
                continue;
            }
            let into = if state[i] == -1 { w[i] } else { -w[i] };
            if into > eps_w && best.is_none_or(|(_, m)| into > m) {
                best = Some((i, into));
            }
        }
        let Some((t, _)) = best else {
            return Ok((x, state));
        };
        state[t] = 0;
        just_freed = Some(t);
        last_freed = Some((t, res));
    }
}

/// The columns `cols` of `a`, in that order.
pub fn sub_columns(a: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), cols.len(), |r, c| a[(r, cols[c])])
}

/// Primal active-set QP: `min 1/2 |y|^2` with `A y = A y0` and `lo <= y <= hi`, started at
/// the feasible `y0` with the bound states of [`bvls`]; Bland's rule (lowest index) picks
/// the bound to release, the first blocking bound (lowest step) is added.
///
/// # Errors
///
/// [`SolverError::Linalg`] for non-finite input, [`SolverError::NotConverged`] past the
/// iteration cap.
pub fn min_norm_qp(
    a: &DMatrix<f64>,
    y0: DVector<f64>,
    state0: Vec<i8>,
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerances,
) -> Result<DVector<f64>, SolverError> {
    let n = a.ncols();
    let mut y = y0;
    let mut state = state0;
    for i in 0..n {
        if lo[i] == hi[i] {
            state[i] = -1;
            y[i] = lo[i];
        }
    }
    let movable: Vec<usize> = (0..n).filter(|&i| lo[i] < hi[i]).collect();
    let rank = |cols: &[usize]| -> Result<usize, SolverError> {
        Ok(if cols.is_empty() {
            0
        } else {
            pinv(&sub_columns(a, cols), tol)?.rank
        })
    };
    let r = rank(&movable)?;
    // make the working set independent: free bound variables until A_F has rank r, so
    // that the multipliers act uniquely on the bounds
    let mut free: Vec<usize> = movable.iter().copied().filter(|&i| state[i] == 0).collect();
    let mut have = rank(&free)?;
    for &i in &movable {
        if have == r {
            break;
        }
        if state[i] != 0 {
            let mut trial = free.clone();
            trial.push(i);
            let k = rank(&trial)?;
            if k > have {
                state[i] = 0;
                free = trial;
                have = k;
            }
        }
    }
    let cap = 50 * (n + 1);
    for _ in 0..cap {
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == 0).collect();
        let af = sub_columns(a, &free);
        let yf = DVector::from_fn(free.len(), |c, _| y[free[c]]);
        let g = pinv(&af, tol)?;
        // step to the minimum on the current face: p = -(I - A_F^+ A_F) y_F
        let p = -(&yf - &g.inverse * (&af * &yf));
        let size = 1.0 + y.amax();
        if p.amax() <= 1e-10 * size {
            // multipliers: y_F = A_F^T mu; a bound stays when its sign is right
            let mu = g.inverse.transpose() * &yf;
            let at_mu = a.transpose() * mu;
            let mut worst: Option<(usize, f64)> = None;
            for i in (0..n).filter(|&i| state[i] != 0 && lo[i] < hi[i]) {
                let nu = y[i] - at_mu[i];
                // lower bound: the objective must grow upward (nu >= 0); upper: nu <= 0
                let wrong = if state[i] == -1 { -nu } else { nu };
                // Bland's rule (lowest index first) against cycling at degenerate points
                if wrong > 1e-12 * size && worst.is_none() {
                    worst = Some((i, wrong));
                }
            }
            match worst {
                None => return Ok(y),
                Some((i, _)) => state[i] = 0,
            }
            continue;
        }
        let tiny = 1e-14 * p.amax();
        let mut alpha = 1.0f64;
        let mut hit: Option<(usize, i8)> = None;
        for (c, &i) in free.iter().enumerate() {
            let t = if p[c] < -tiny && lo[i].is_finite() {
                (lo[i] - y[i]) / p[c]
            } else if p[c] > tiny && hi[i].is_finite() {
                (hi[i] - y[i]) / p[c]
            } else {
                continue;
            };
            let t = t.max(0.0);
            if t < alpha {
                alpha = t;
                hit = Some((i, if p[c] < 0.0 { -1 } else { 1 }));
            }
        }
        for (c, &i) in free.iter().enumerate() {
            y[i] = (y[i] + alpha * p[c]).clamp(lo[i], hi[i]);
        }
        if let Some((i, s)) = hit {
            // a blocking bound is independent of the working set (p_i != 0 on the face)
            state[i] = s;
            y[i] = if s == -1 { lo[i] } else { hi[i] };
        }
    }
    Err(SolverError::NotConverged {
        solver: "minimum-norm QP",
        iterations: cap,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn bvls_matches_a_clamped_solution() {
        // identity: the solution is b clamped to the box
        let a = DMatrix::identity(3, 3);
        let b = DVector::from_row_slice(&[2.0, -3.0, 0.5]);
        let (x, st) = bvls(&a, &b, &[-1.0; 3], &[1.0; 3], &Tolerances::default()).unwrap();
        assert!((x - DVector::from_row_slice(&[1.0, -1.0, 0.5])).amax() < 1e-14);
        assert_eq!(st, vec![1, -1, 0]);
    }
}
