//! The optimum within limits over every failure set of up to `k` jammed joints of a
//! leg, and the check that joint velocities are within their limits.

use nalgebra::DVector;

use super::{optimal, slack, LimitedMethod, LimitsError};
use crate::failure::JointFailure;
use crate::joint::VelocityLimit;
use crate::leg::LegJacobian;
use crate::linalg::Tolerances;
use crate::recovery::{RecoveryOptions, Verdict};
use crate::screw::Twist;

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
///
/// # Errors
///
/// As [`optimal`](super::optimal), and [`LimitsError::Recovery`] when the rates of eq.
/// 24 cannot be computed.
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
