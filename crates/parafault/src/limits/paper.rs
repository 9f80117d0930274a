//! The paper's iteration of sec. 3.1.3 under joint velocity limits: hold the joint that
//! passes its limit most, recover again (see [`crate::limits`]).

use nalgebra::DVector;

use super::{check_limits, finish, slack, LimitedMethod, LimitedRecovery, LimitsError};
use crate::failure::{validate, JointFailure};
use crate::joint::VelocityLimit;
use crate::leg::LegJacobian;
use crate::recovery::{recover_from_rates, RecoveryError, RecoveryOptions};
use crate::screw::Twist;

/// The paper's iteration of sec. 3.1.3 (see the module documentation). `q_dot`: the
/// required joint velocities (eq. 24); `failures`: failed joints from 0 with their actual
/// velocities; `limits`: one optional limit per joint (failed joints' limits are ignored:
/// they move as they fail). Uses [`recover_from_rates`] at every step.
///
/// # Errors
///
/// [`LimitsError::WrongLength`] or [`LimitsError::BadLimit`] for limits that do not fit
/// the leg; [`LimitsError::Recovery`] when a recovery step fails (bad failure set,
/// weights, lengths, non-finite input).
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
