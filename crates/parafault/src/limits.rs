//! Recovery under joint velocity limits (sec. 3.1.3): the paper's iteration and the
//! optimum within limits (minimum-norm QP, else task scaling).
//!
//! The paper (sec. 3.1.3, eq. 15) accepts the correction of eq. 9 "provided that the overall
//! joint velocities `q_dot_f + dq_corr` will not surpass the limit of the remaining
//! joints. Otherwise, the procedure could be repeated for the joint ... that reaches/exceeds
//! the limit." Two answers are computed here, for one leg (`M x l` Jacobian `J`, eq. 3):
//!
//! * [`paper_iteration`]: the recovery of [`recover_from_rates`] (eq. 9, 13) is computed;
//!   of the healthy joints whose recovered velocity passes its limit, the one with the
//!   largest `|q_dot| / limit` (the limit on the side it passes) is held at that limit and
//!   treated as a failed joint with that velocity; the recovery is solved again, one joint
//!   at a time, until no healthy joint passes its limit or no healthy joint is left.
//! * [`optimal`]: with `b = V - J_c q_dot_c` the twist the healthy joints must add to the
//!   failed joints' contribution `J_c q_dot_c`, and `T = P_f b` its part in range(`J_f`)
//!   (`P_f = J_f J_f^#`, eq. 11), the healthy velocities `x` minimise the correction
//!   `(x - q_dot_H)^T W^-1 (x - q_dot_H)` (eq. 12's metric, `W = I` by default) subject to
//!   `J_H x = s T` and every healthy joint inside its limits, with the largest `s` in
//!   `[0, 1]` for which that is feasible: `s = 1` and `b = T` reproduce `V` exactly; `s <
//!   1` is the task scaling of Saturation in the Null Space (Flacco, De Luca and Khatib,
//!   2012), the platform reaching `J_c q_dot_c + s T`, same direction, smaller. Failed
//!   joints keep their failed velocity and are not scaled. When even `s = 0` is infeasible
//!   (only possible for limits that exclude 0, since `x = 0` reaches `0 T`), the answer is
//!   the box-constrained least-squares `min |J_H x - b|` over the limits.
//!
//! The two differ in general. Sec. 4.2 pose, leg 1 of the 3-PRPR, `V = [1, 1, 0]`, rail
//! `d` jammed, `|l_dot| <= 0.8` m/s: eq. 9 asks `l_dot = 1`; the paper's iteration holds
//! `l` at 0.8 and the revolute joints then give `V = [0.8, 1, 0]` (twist error 0.2, the
//! direction of motion changed); the optimum scales the task to `s = 0.8`, `V = [0.8, 0.8,
//! 0]` (error 0.28, same direction). The optimum's correction is never larger than the
//! iteration's where the iteration reproduces `V` (a property test).
//!
//! ```
//! use parafault::joint::VelocityLimit;
//! use parafault::limits::{recover_limited, LimitedMethod};
//! use parafault::prelude::*;
//! use parafault::recovery::joint_rates;
//!
//! // eq. 25: leg 1 of the 3-PRPR at the sec. 4.2 pose; V = [1, 1, 0]; d jammed.
//! let j = LegJacobian::<3>::from_row_slice(&[
//!     1.0, 0.0, 1.0, 0.0, //
//!     0.0, 2.0, 0.0, 0.25, //
//!     0.0, 1.0, 0.0, 1.0,
//! ]);
//! let v = Vector3::new(1.0, 1.0, 0.0);
//! let opts = RecoveryOptions::default();
//! let q_dot = joint_rates(&j, &v, &opts).unwrap();
//! let limits = [None, None, Some(VelocityLimit::symmetric(0.8)), None];
//! let r = recover_limited(&j, &v, &q_dot, &[JointFailure::jam(0)], &limits, &opts).unwrap();
//! assert!((r.paper.v - Vector3::new(0.8, 1.0, 0.0)).amax() < 1e-9);
//! assert_eq!(r.optimal.method, LimitedMethod::Scaled);
//! assert!((r.optimal.scale.unwrap() - 0.8).abs() < 1e-9);
//! assert!((r.optimal.v - Vector3::new(0.8, 0.8, 0.0)).amax() < 1e-9);
//! assert!(r.differ);
//! ```
//!
//! Solvers: a bounded-variable least-squares (Stark and Parker's BVLS, active set, finite)
//! decides feasibility at a scale and gives the fallback; the largest scale is found by
//! safeguarded Newton steps on the convex residual `min |J_H x - s T|` from the
//! infeasible side (they never pass the largest scale), with bisection as a fallback
//! (the feasible scales form an interval containing 0);
//! the minimum-norm correction at that scale comes from a primal active-set QP started
//! at the BVLS point. Sizes are tiny (`l <= 12`), all dense with the Jacobi SVD of
//! [`crate::linalg`] for the least-squares steps.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

use crate::failure::{validate, FailureError, JointFailure};
use crate::joint::VelocityLimit;
use crate::leg::LegJacobian;
use crate::linalg::{pinv, LinalgError, Tolerances};
use crate::recovery::{recover_from_rates, to_dmatrix, RecoveryError, RecoveryOptions, Verdict};
use crate::screw::Twist;

/// A task scale counts as feasible when the bounded least-squares residual
/// `|J_H x - s T|_inf` is at most `SCALE_RESIDUAL * (1 + size)`, `size` the largest entry
/// of `V`, `b`, `T` and `J_H q_dot_H`. This is the precision of the search on `s`, not a
/// modelling tolerance: it is tight so that the twist reached is `J_c q_dot_c + s T` to
/// ~1e-12 and `s` is never overestimated by more than that; an ill-conditioned `J_H`
/// errs on the safe side (a slightly smaller `s`).
pub const SCALE_RESIDUAL: f64 = 1e-12;

/// Errors of the limited recovery.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LimitsError {
    /// The unlimited recovery failed (bad failure set, weights, lengths).
    #[error(transparent)]
    Recovery(#[from] RecoveryError),
    /// The linear algebra failed (non-finite input).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// `limits` must have one entry per joint of the leg.
    #[error("limits need {expected} entries (one per joint), got {got}")]
    WrongLength {
        /// Joints of the leg.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A limit with `min > max` or a NaN.
    #[error("velocity limit of joint {joint} (from 1) is not a range: [{min}, {max}]")]
    BadLimit {
        /// Joint number, from 1.
        joint: usize,
        /// Lower bound given.
        min: f64,
        /// Upper bound given.
        max: f64,
    },
    /// An active-set solver hit its iteration cap (degenerate cycling; not seen in tests).
    #[error("{solver} did not converge in {iterations} iterations")]
    NotConverged {
        /// Which solver.
        solver: &'static str,
        /// Iterations done.
        iterations: usize,
    },
}

/// How a limited recovery was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LimitedMethod {
    /// The paper's iteration (sec. 3.1.3), whatever twist it reaches.
    PaperIteration,
    /// Minimum-norm correction reproducing `V` exactly within limits (`s = 1`).
    Exact,
    /// Task scaling: the platform reaches `J_c q_dot_c + s T` (`s` in `[0, 1]`; `s = 1`
    /// with `b != T` is the paper's partial recovery, within limits).
    Scaled,
    /// Even `s = 0` breaks a limit: box-constrained least squares `min |J_H x - b|`.
    BoxLeastSquares,
}

impl LimitedMethod {
    /// `"paper-iteration"`, `"exact"`, `"scaled"` or `"box-least-squares"`.
    pub fn as_str(self) -> &'static str {
        match self {
            LimitedMethod::PaperIteration => "paper-iteration",
            LimitedMethod::Exact => "exact",
            LimitedMethod::Scaled => "scaled",
            LimitedMethod::BoxLeastSquares => "box-least-squares",
        }
    }
}

/// A recovery within velocity limits, for one leg. Joint velocities in the leg's joint
/// order (m/s, rad/s); twists at P in the base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitedRecovery<const M: usize> {
    /// Joint velocities: failed joints at their failed velocity, healthy ones corrected.
    pub q_dot: DVector<f64>,
    /// Correction `q_dot - q_dot_f` (zero at the failed joints; at the joints the paper's
    /// iteration held, the step to their limit).
    pub dq_corr: DVector<f64>,
    /// Twist reached, `J q_dot`.
    pub v: Twist<M>,
    /// Remaining twist error `V - J q_dot`.
    pub dv: Twist<M>,
    /// Healthy joints (from 0) at a limit: for the paper's iteration the joints held, in
    /// the order they were held; for the optimum the joints whose velocity is at a bound,
    /// ascending.
    pub saturated: Vec<usize>,
    /// Task scale `s` of the optimum; `None` for the paper's iteration (it does not scale)
    /// and for the box least-squares fallback (no feasible scale).
    pub scale: Option<f64>,
    /// How it was obtained.
    pub method: LimitedMethod,
    /// `Full` when `dv` is zero within the tolerances.
    pub verdict: Verdict,
}

/// Both limited recoveries and whether they differ.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitedComparison<const M: usize> {
    /// The paper's iteration.
    pub paper: LimitedRecovery<M>,
    /// The optimum within limits.
    pub optimal: LimitedRecovery<M>,
    /// Whether their joint velocities differ (beyond the zero tolerance).
    pub differ: bool,
}

fn check_limits(l: usize, limits: &[Option<VelocityLimit>]) -> Result<(), LimitsError> {
    if limits.len() != l {
        return Err(LimitsError::WrongLength {
            expected: l,
            got: limits.len(),
        });
    }
    for (k, lim) in limits.iter().enumerate() {
        if let Some(v) = lim {
            if v.min.is_nan() || v.max.is_nan() || v.min > v.max {
                return Err(LimitsError::BadLimit {
                    joint: k + 1,
                    min: v.min,
                    max: v.max,
                });
            }
        }
    }
    Ok(())
}

fn slack(tol: &Tolerances, lim: &VelocityLimit) -> f64 {
    tol.zero_atol + tol.zero_rtol * lim.min.abs().max(lim.max.abs()).min(1e300)
}

#[allow(clippy::too_many_arguments)]
fn finish<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot_f: &DVector<f64>,
    q: DVector<f64>,
    saturated: Vec<usize>,
    scale: Option<f64>,
    method: LimitedMethod,
    tol: &Tolerances,
) -> LimitedRecovery<M> {
    let reached: Twist<M> = j * &q;
    let dv = v - reached;
    let size = v.amax() + reached.amax();
    let verdict = if dv.iter().all(|x| tol.is_zero(*x, size)) {
        Verdict::Full
    } else {
        Verdict::Partial
    };
    LimitedRecovery {
        dq_corr: &q - q_dot_f,
        q_dot: q,
        v: reached,
        dv,
        saturated,
        scale,
        method,
        verdict,
    }
}

/// The paper's iteration of sec. 3.1.3 (see the module documentation). `q_dot`: the
/// required joint velocities (eq. 24); `failures`: failed joints from 0 with their actual
/// velocities; `limits`: one optional limit per joint (failed joints' limits are ignored:
/// they move as they fail). Uses [`recover_from_rates`] at every step.
pub fn paper_iteration<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    limits: &[Option<VelocityLimit>],
    opts: &RecoveryOptions,
) -> Result<LimitedRecovery<M>, LimitsError> {
    let l = j.ncols();
    check_limits(l, limits)?;
    validate(0, l, failures).map_err(RecoveryError::from)?;
    let tol = &opts.tolerances;
    let mut held: Vec<JointFailure> = failures.to_vec();
    let mut saturated = Vec::new();
    let first = recover_from_rates(j, v, q_dot, failures, opts)?;
    let q_dot_f = first.q_dot_f.clone();
    let mut r = first;
    loop {
        let mut worst: Option<(usize, f64, f64)> = None; // (joint, ratio, bound)
        for (k, lim) in limits.iter().enumerate() {
            let Some(lim) = lim else { continue };
            if held.iter().any(|f| f.joint == k) {
                continue;
            }
            let x = r.q_dot_r[k];
            if lim.contains(x, slack(tol, lim)) {
                continue;
            }
            let bound = if x > lim.max { lim.max } else { lim.min };
            let ratio = if bound == 0.0 {
                f64::INFINITY
            } else {
                x / bound
            };
            if worst.is_none_or(|(_, w, _)| ratio > w) {
                worst = Some((k, ratio, bound));
            }
        }
        let Some((k, _, bound)) = worst else { break };
        held.push(JointFailure {
            joint: k,
            velocity: bound,
        });
        saturated.push(k);
        r = recover_from_rates(j, v, q_dot, &held, opts)?;
        if held.len() == l {
            break;
        }
    }
    Ok(finish(
        j,
        v,
        &q_dot_f,
        r.q_dot_r,
        saturated,
        None,
        LimitedMethod::PaperIteration,
        tol,
    ))
}

/// Bounded-variable least squares (Stark and Parker, 1995): `min |A x - b|` with
/// `lo <= x <= hi` (bounds may be infinite, `lo <= hi`). Returns `x` and which variables
/// are at a bound (`-1` lower, `1` upper, `0` free). Free-set steps are minimum-norm
/// least-squares solutions through the SVD pseudo-inverse.
fn bvls(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerances,
) -> Result<(DVector<f64>, Vec<i8>), LimitsError> {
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
                return Err(LimitsError::NotConverged {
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

fn sub_columns(a: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), cols.len(), |r, c| a[(r, cols[c])])
}

/// Primal active-set QP: `min 1/2 |y|^2` with `A y = A y0` and `lo <= y <= hi`, started at
/// the feasible `y0` with the bound states of [`bvls`]; Bland's rule (lowest index) picks
/// the bound to release, the first blocking bound (lowest step) is added.
fn min_norm_qp(
    a: &DMatrix<f64>,
    y0: DVector<f64>,
    state0: Vec<i8>,
    lo: &[f64],
    hi: &[f64],
    tol: &Tolerances,
) -> Result<DVector<f64>, LimitsError> {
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
    let rank = |cols: &[usize]| -> Result<usize, LimitsError> {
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
    Err(LimitsError::NotConverged {
        solver: "minimum-norm QP",
        iterations: cap,
    })
}

/// The optimum within limits (see the module documentation): minimum-norm correction
/// reproducing `V` where one exists within the limits, else the largest task scale `s`,
/// else box-constrained least squares. Arguments as for [`paper_iteration`]; the metric
/// is `opts.weights` (eq. 12) when given.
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

/// Both limited recoveries for one leg and whether they differ. Arguments as for
/// [`paper_iteration`].
pub fn recover_limited<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    limits: &[Option<VelocityLimit>],
    opts: &RecoveryOptions,
) -> Result<LimitedComparison<M>, LimitsError> {
    let paper = paper_iteration(j, v, q_dot, failures, limits, opts)?;
    let optimal = optimal(j, v, q_dot, failures, limits, opts)?;
    let size = paper.q_dot.amax() + optimal.q_dot.amax();
    let differ = (&paper.q_dot - &optimal.q_dot)
        .iter()
        .any(|x| !opts.tolerances.is_zero(*x, size));
    Ok(LimitedComparison {
        paper,
        optimal,
        differ,
    })
}

/// The optimum within limits for one failure set of locked (jammed) joints.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitedFailure {
    /// The jammed joints, from 0, ascending.
    pub joints: Vec<usize>,
    /// `Full` when the optimum reproduces `V` exactly within the limits
    /// ([`LimitedMethod::Exact`]).
    pub verdict: Verdict,
    /// Task scale of the optimum (`None` for the box least-squares fallback).
    pub scale: Option<f64>,
    /// How the optimum was obtained.
    pub method: LimitedMethod,
}

/// [`optimal`] for every failure set of up to `k` joints of a leg, all jammed, in the
/// order of [`crate::singularity::failure_sets`], with `q_dot` from eq. 24 for `V` (at P,
/// base frame). The within-limits counterpart of
/// [`crate::singularity::failure_measures`]: how many failure sets stay fully recoverable
/// within the limits, and the smallest task scale.
pub fn limited_failures<const M: usize>(
    j: &LegJacobian<M>,
    k: usize,
    v: &Twist<M>,
    limits: &[Option<VelocityLimit>],
    opts: &RecoveryOptions,
) -> Result<Vec<LimitedFailure>, LimitsError> {
    let q_dot = crate::recovery::joint_rates(j, v, opts)?;
    crate::singularity::failure_sets(j.ncols(), k)
        .into_iter()
        .map(|set| {
            let jams: Vec<JointFailure> = set.iter().map(|&h| JointFailure::jam(h)).collect();
            let o = optimal(j, v, &q_dot, &jams, limits, opts)?;
            Ok(LimitedFailure {
                joints: set,
                verdict: if o.method == LimitedMethod::Exact {
                    Verdict::Full
                } else {
                    Verdict::Partial
                },
                scale: o.scale,
                method: o.method,
            })
        })
        .collect()
}

/// Whether every healthy joint of `q_dot` is inside its limit (failed joints excluded),
/// with the slack of the zero tolerance.
pub fn within_limits(
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    limits: &[Option<VelocityLimit>],
    tol: &Tolerances,
) -> bool {
    limits.iter().enumerate().all(|(k, lim)| {
        failures.iter().any(|f| f.joint == k)
            || lim.is_none_or(|lim| {
                q_dot
                    .get(k)
                    .is_some_and(|&x| lim.contains(x, slack(tol, &lim)))
            })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
