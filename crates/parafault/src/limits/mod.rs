//! Recovery under joint velocity limits (sec. 3.1.3): the paper's iteration and the
//! optimum within limits (minimum-norm QP, else task scaling).
//!
//! The paper (sec. 3.1.3, eq. 15) accepts the correction of eq. 9 "provided that the overall
//! joint velocities `q_dot_f + dq_corr` will not surpass the limit of the remaining
//! joints. Otherwise, the procedure could be repeated for the joint ... that reaches/exceeds
//! the limit." Two answers are computed here, for one leg (`M x l` Jacobian `J`, eq. 3):
//!
//! * [`paper_iteration`]: the recovery of [`recover_from_rates`](crate::recovery::recover_from_rates) (eq. 9, 13) is computed;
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

use nalgebra::DVector;
use serde::Serialize;
use thiserror::Error;

use crate::failure::JointFailure;
use crate::joint::VelocityLimit;
use crate::leg::LegJacobian;
use crate::linalg::{LinalgError, Tolerances};
use crate::recovery::{RecoveryError, RecoveryOptions, Verdict};
use crate::screw::Twist;
use crate::solvers::SolverError;

mod optimum;
mod paper;
mod sweep;

pub use optimum::optimal;
pub use paper::paper_iteration;
pub use sweep::{limited_failures, within_limits, LimitedFailure};

impl From<SolverError> for LimitsError {
    fn from(e: SolverError) -> Self {
        match e {
            SolverError::Linalg(e) => LimitsError::Linalg(e),
            SolverError::NotConverged { solver, iterations } => {
                LimitsError::NotConverged { solver, iterations }
            }
        }
    }
}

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
    #[error("velocity limit of joint {} (from 1) is not a range: [{min}, {max}]", .joint + 1)]
    BadLimit {
        /// Joint index within the leg, from 0 (the message prints it from 1).
        joint: usize,
        /// Lower bound given.
        min: f64,
        /// Upper bound given.
        max: f64,
    },
    /// An active-set solver of [`crate::solvers`] hit its iteration cap (degenerate
    /// cycling; not seen in tests).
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

pub(crate) fn check_limits(l: usize, limits: &[Option<VelocityLimit>]) -> Result<(), LimitsError> {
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
                    joint: k,
                    min: v.min,
                    max: v.max,
                });
            }
        }
    }
    Ok(())
}

pub(crate) fn slack(tol: &Tolerances, lim: &VelocityLimit) -> f64 {
    tol.zero_atol + tol.zero_rtol * lim.min.abs().max(lim.max.abs()).min(1e300)
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn finish<const M: usize>(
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

/// Both limited recoveries for one leg and whether they differ. Arguments as for
/// [`paper_iteration`].
///
/// # Errors
///
/// As [`paper_iteration`] and [`optimal`].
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
