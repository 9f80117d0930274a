//! The optimum within joint velocity limits (see [`crate::limits`]): minimum-norm
//! correction reproducing `V`, else the largest task scale (Saturation in the Null
//! Space), else box least squares; solved with [`crate::solvers`].

use nalgebra::{DMatrix, DVector};

use super::{
    check_limits, finish, slack, LimitedMethod, LimitedRecovery, LimitsError, SCALE_RESIDUAL,
};
use crate::failure::{validate, FailureError, JointFailure};
use crate::joint::VelocityLimit;
use crate::leg::LegJacobian;
use crate::linalg::{pinv, LinalgError};
use crate::recovery::{to_dmatrix, RecoveryError, RecoveryOptions};
use crate::screw::Twist;
use crate::solvers::{bvls, min_norm_qp};

/// The optimum within limits (see the module documentation): minimum-norm correction
/// reproducing `V` where one exists within the limits, else the largest task scale `s`,
/// else box-constrained least squares. Arguments as for [`paper_iteration`](super::paper_iteration); the metric
/// is `opts.weights` (eq. 12) when given.
///
/// # Errors
///
/// [`LimitsError::WrongLength`] or [`LimitsError::BadLimit`] for limits that do not fit
/// the leg; [`LimitsError::Recovery`] for a bad failure set, weights or rate vector;
/// [`LimitsError::Linalg`] for non-finite input; [`LimitsError::NotConverged`] when a
/// solver of [`crate::solvers`] cycles.
pub fn optimal<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    limits: &[Option<VelocityLimit>],
    opts: &RecoveryOptions,
) -> Result<LimitedRecovery<M>, LimitsError> {
    let l = j.ncols();
    check_limits(l, limits)?;
    if q_dot.len() != l {
        return Err(RecoveryError::WrongLength {
            what: "q_dot",
            expected: l,
            got: q_dot.len(),
        }
        .into());
    }
    validate(0, l, failures).map_err(|e: FailureError| RecoveryError::from(e))?;
    if let Some(w) = &opts.weights {
        if w.len() != l || w.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(LinalgError::BadWeights {
                expected: l,
                got: w.clone(),
            }
            .into());
        }
    }
    if v.iter().chain(q_dot.iter()).any(|x| !x.is_finite()) {
        return Err(LinalgError::NonFinite.into());
    }
    let tol = &opts.tolerances;
    let mut q_dot_f = q_dot.clone();
    for f in failures {
        q_dot_f[f.joint] = f.velocity;
    }
    let healthy: Vec<usize> = (0..l)
        .filter(|k| !failures.iter().any(|f| f.joint == *k))
        .collect();
    let h = healthy.len();
    let jd = to_dmatrix(j);
    // b = V - J_c q_dot_c
    let mut b = DVector::from_column_slice(v.as_slice());
    for f in failures {
        b -= jd.column(f.joint) * f.velocity;
    }
    // y = W^-1/2 (x - c), x = c + W^1/2 y, c = q_dot_H
    let half: Vec<f64> = healthy
        .iter()
        .map(|&k| opts.weights.as_ref().map_or(1.0, |w| w[k].sqrt()))
        .collect();
    let c = DVector::from_fn(h, |i, _| q_dot[healthy[i]]);
    let ah = DMatrix::from_fn(M, h, |r, i| jd[(r, healthy[i])]);
    let ay = DMatrix::from_fn(M, h, |r, i| ah[(r, i)] * half[i]);
    let (mut lo, mut hi) = (vec![f64::NEG_INFINITY; h], vec![f64::INFINITY; h]);
    for (i, &k) in healthy.iter().enumerate() {
        if let Some(lim) = limits[k] {
            lo[i] = (lim.min - c[i]) / half[i];
            hi[i] = (lim.max - c[i]) / half[i];
        }
    }
    let t = if h == 0 {
        DVector::zeros(M)
    } else {
        &ah * (pinv(&ah, tol)?.inverse * &b)
    };
    let ac = &ah * &c;
    let size = v.amax() + b.amax() + t.amax() + ac.amax();
    let feasible_tol = SCALE_RESIDUAL * (1.0 + size);
    let exact_possible = (&b - &t).iter().all(|x| tol.is_zero(*x, size));
    let solve_at = |s: f64| -> Result<(DVector<f64>, Vec<i8>, bool), LimitsError> {
        let e = &t * s - &ac;
        let (y, st) = bvls(&ay, &e, &lo, &hi, tol)?;
        let ok = (&ay * &y - &e).amax() <= feasible_tol;
        Ok((y, st, ok))
    };
    let to_q = |y: &DVector<f64>| -> DVector<f64> {
        let mut q = q_dot_f.clone();
        for (i, &k) in healthy.iter().enumerate() {
            let x = c[i] + half[i] * y[i];
            q[k] = match limits[k] {
                Some(lim) => x.clamp(lim.min, lim.max),
                None => x,
            };
        }
        q
    };
    let at_bound = |q: &DVector<f64>| -> Vec<usize> {
        healthy
            .iter()
            .copied()
            .filter(|&k| {
                limits[k].is_some_and(|lim| {
                    let s = slack(tol, &lim);
                    (q[k] - lim.min).abs() <= s || (q[k] - lim.max).abs() <= s
                })
            })
            .collect()
    };
    let (y1, st1, ok1) = solve_at(1.0)?;
    let (s, y0, st0) = if ok1 {
        (1.0, y1, st1)
    } else {
        let (y0, st0, ok0) = solve_at(0.0)?;
        if !ok0 {
            // even s = 0 breaks a limit: box-constrained least squares on b
            let e = &b - &ac;
            let (y, _) = bvls(&ay, &e, &lo, &hi, tol)?;
            let q = to_q(&y);
            let sat = at_bound(&q);
            return Ok(finish(
                j,
                v,
                &q_dot_f,
                q,
                sat,
                None,
                LimitedMethod::BoxLeastSquares,
                tol,
            ));
        }
        // The residual rho(s) = min over the box of |J_H x - s T| is convex in s, zero on
        // [0, s*]: Newton steps from the infeasible side never pass s* (the tangent lies
        // below rho), so a feasible Newton point is s* itself; bisection every fourth
        // step keeps the bracket shrinking.
        let (mut s_lo, mut s_hi) = (0.0f64, 1.0f64);
        let zero = (y0.clone(), st0.clone());
        let (mut y_lo, mut st_lo) = (y0, st0);
        let newton = |s: f64, y: &DVector<f64>| -> Option<f64> {
            let r = &ay * y - (&t * s - &ac);
            let rt = r.dot(&t);
            (rt < 0.0).then(|| s + r.norm_squared() / rt)
        };
        let mut next = newton(1.0, &y1);
        for step in 0..64 {
            if s_hi - s_lo <= 1e-13 {
                break;
            }
            let cand = match next {
                Some(c) if step % 4 != 3 && c > s_lo && c < s_hi => c,
                _ => 0.5 * (s_lo + s_hi),
            };
            let (y, st, ok) = solve_at(cand)?;
            if ok {
                s_lo = cand;
                y_lo = y;
                st_lo = st;
                if next == Some(cand) {
                    break; // a feasible Newton point is s*
                }
            } else {
                s_hi = cand;
                next = newton(cand, &y);
            }
        }
        if s_lo <= SCALE_RESIDUAL {
            // a scale at the precision of the search is no motion at all: report s = 0
            (0.0, zero.0, zero.1)
        } else {
            (s_lo, y_lo, st_lo)
        }
    };
    let y = min_norm_qp(&ay, y0, st0, &lo, &hi, tol)?;
    let q = to_q(&y);
    let sat = at_bound(&q);
    let method = if s == 1.0 && exact_possible {
        LimitedMethod::Exact
    } else {
        LimitedMethod::Scaled
    };
    Ok(finish(j, v, &q_dot_f, q, sat, Some(s), method, tol))
}
