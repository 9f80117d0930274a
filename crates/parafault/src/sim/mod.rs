//! Trajectory simulation with joint failures: sec. 3.3 ("at each pose, the mobile platform
//! velocity should be monitored...") run over time.
//!
//! At each instant `t` the controller asks for the twist `V_c = V_d(t) + K e`, where
//! `V_d` is the path's twist ([`path`]), `e` the pose error `[p_d - p; theta]`
//! ([`pose_error`], task components) and `K` the closed-loop inverse-kinematics gain
//! (1/s; `K = 0` is open loop). Every leg plans its joint rates for `V_c` by eq. 24
//! (minimum norm, `q_dot = J^# V_c`). After a failure the platform-level analysis of
//! [`crate::platform`] (sec. 2) gives the achievable twist `V*` closest to `V_c` (the legs
//! together: jams and wrong velocities fixed, free joints uncommanded, broken legs
//! removed); when `V_c` is not reachable the controllers `paper` and `optimal` re-plan
//! every leg for `V*` instead, so that no healthy leg is driven for a twist its
//! neighbours cannot follow (the closure then holds to the integrator's accuracy whenever
//! the mechanism does not bind). A broken leg is left out of the platform motion and its
//! joints stop. Then:
//!
//! * [`Controller::None`]: every active joint gets its planned rate, as if nothing failed.
//! * [`Controller::Paper`]: on each leg with a failed joint of known velocity, the
//!   healthy active joints get the recovered rates `q_dot_f + dq_corr` of sec. 3.1
//!   (eq. 9, 13, 30) with the paper's limit iteration of sec. 3.1.3
//!   ([`paper_iteration`]: a healthy joint that passes its limit is held there and the
//!   recovery solved again). Free joints have no known velocity and are left out of the
//!   correction.
//! * [`Controller::Optimal`]: the best correction within the joint velocity limits
//!   ([`optimal`]: minimum-norm correction reaching `V_c`, else the largest task scale
//!   `s` of SNS, else box least squares).
//!
//! The corrections treat every healthy joint of the failed leg as the paper does, passive
//! ones included; only the active entries are sent, and the passive joints then move as
//! the chain dictates (the same velocities whenever the legs agree). Active joints with a
//! velocity limit saturate at it (an actuator cannot run faster); such joints, and the
//! joints a limited recovery holds at a limit, are reported as saturated. The verdict of a
//! sample is that of the recovery the controller applied (limited for `paper` and
//! `optimal`); for `none`, the paper's unlimited verdict (what sec. 3.1 could recover). Failed joints run at their failure velocity
//! ([`FailureMode::actual_velocity`] of their planned rate), and the platform moves with
//! the twist all legs allow ([`motion`], note 4 of `docs/paper-values.md`).
//!
//! Integration: classical 4th-order Runge-Kutta on the joint positions and the platform
//! position, and its Munthe-Kaas form on the orientation (`R_{k+1} = exp(u) R_k`, stage
//! rates corrected by `dexp^-1_u(w) = w - u x w / 2 + u x (u x w) / 12`), so the global
//! error falls as `dt^4` (planar rotations commute and the scheme is plain RK4 there).
//! The failure set is held constant over a step: a failure takes effect at the first step
//! starting at or after its time (put failure times on the time grid for full order).
//! Measured on `paper-3prpr` (circle of radius 0.25 m in 2 s, leg 1's `l` jammed at 1 s,
//! no recovery; `cargo run --release -p parafault --example sim_convergence`): end-pose
//! error 2.2e-6, 1.3e-7, 8.8e-9, 5.9e-10, 3.8e-11 for `dt` = 0.1, 0.05, 0.025, 0.0125,
//! 0.00625 s, a factor 15-17 per halving (`tests/sim.rs` checks the factor, planar and
//! spatial).

pub mod events;
pub mod motion;
pub mod path;

use nalgebra::{DVector, SVector, UnitQuaternion, Vector3, Vector6};
use serde::Serialize;
use thiserror::Error;

use crate::failure::{parse_mode, Failure, FailureMode, JointFailure};
use crate::joint::VelocityLimit;
use crate::leg::{KinematicsError, LegJacobian};
use crate::limits::{optimal, paper_iteration, LimitsError};
use crate::linalg::LinalgError;
use crate::manipulator::{JointValue, Manipulator};
use crate::platform::{analyse_roles, joint_roles, PlatformOptions, PlatformVerdict};
use crate::recovery::{joint_rates, recover_from_rates, RecoveryError, RecoveryOptions, Verdict};
use crate::screw::{coords_from_pose, embed, pose_error, select, Pose, Twist};

pub use events::FailureEvent;

/// Relative slack of the time grid: a failure at time `t_f` is in effect from the first
/// sample at or after `t_f - TIME_SLACK * dt` (absorbs rounding of `n * dt`).
pub const TIME_SLACK: f64 = 1e-9;
pub use motion::{platform_motion, PlatformMotion};
pub use path::{Path, PathError};

/// Errors of a simulation.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The path is ill-formed.
    #[error(transparent)]
    Path(#[from] PathError),
    /// A failure event does not fit the model.
    #[error("failure of joint {} of leg {}: {reason}", .joint + 1, .leg + 1)]
    BadEvent {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Joint index within the leg, from 0 (the message prints it from 1).
        joint: usize,
        /// What is wrong.
        reason: String,
    },
    /// Time step, duration or gain not valid, or too many steps.
    #[error("time step {dt} s over {duration} s: {problem}")]
    BadStep {
        /// Time step (s).
        dt: f64,
        /// Duration (s).
        duration: f64,
        /// Closed-loop gain (1/s).
        gain: f64,
        /// What is wrong.
        problem: StepProblem,
    },
    /// The task weights are not `M` positive finite numbers.
    #[error("task weights must be {expected} positive finite numbers, got {got:?}")]
    BadTaskWeights {
        /// Task dimension `M`.
        expected: usize,
        /// What was given.
        got: Vec<f64>,
    },
    /// The start pose of the path is out of reach.
    #[error("start of the path: {0}")]
    Start(#[from] KinematicsError),
    /// The recovery computation failed.
    #[error(transparent)]
    Recovery(#[from] RecoveryError),
    /// The platform-level analysis failed (non-finite state).
    #[error("at t = {t} s: platform analysis: {reason}")]
    Platform {
        /// Time (s).
        t: f64,
        /// What failed.
        reason: String,
    },
    /// The linear algebra failed (non-finite state: the run went through a singularity).
    #[error("at t = {t} s: {source}")]
    Linalg {
        /// Time (s).
        t: f64,
        /// The cause.
        source: LinalgError,
    },
    /// The recovery under joint velocity limits failed.
    #[error(transparent)]
    Limits(#[from] LimitsError),
    /// The sample sink of [`simulate_with`] stopped the run (e.g. its file could not be
    /// written).
    #[error("at t = {t} s: the samples could not be stored: {reason}")]
    Sink {
        /// Time of the sample (s).
        t: f64,
        /// What the sink reported.
        reason: String,
    },
}

/// What is wrong with the time grid or gain of [`SimOptions`] ([`SimError::BadStep`]).
#[derive(Debug, Error, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum StepProblem {
    /// The time step is not positive and finite.
    #[error("the time step must be positive")]
    Dt,
    /// The duration is not positive and finite.
    #[error("the duration must be positive")]
    Duration,
    /// The gain is negative or not finite.
    #[error("the gain must be finite and >= 0")]
    Gain,
    /// More steps than [`SimOptions::max_steps`].
    #[error("too many steps ({steps})")]
    TooManySteps {
        /// Steps the run would take: `ceil(duration / dt)`.
        steps: f64,
    },
}

/// What the healthy joints do after a failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Controller {
    /// No recovery: the commands planned as if nothing failed.
    None,
    /// Sec. 3.1 correction on each failed leg (eq. 9, 13, 30).
    Paper,
    /// The best correction within the joint velocity limits.
    Optimal,
}

impl Controller {
    /// `"none"`, `"paper"` or `"optimal"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Controller::None => "none",
            Controller::Paper => "paper",
            Controller::Optimal => "optimal",
        }
    }
}

/// Options of a run.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Time step (s), positive.
    pub dt: f64,
    /// Duration of the run (s), positive; the last step is shortened to end on it.
    pub duration: f64,
    /// Closed-loop inverse-kinematics gain `K` (1/s), `>= 0`; 0 = open loop.
    pub gain: f64,
    /// The controller.
    pub controller: Controller,
    /// Values of redundant joints at the start (inverse kinematics at `x_d(0)`).
    pub fixed: Vec<JointValue>,
    /// Weights and `lambda` of eq. 24 and sec. 3.1. Its `tolerances` are replaced by the
    /// manipulator's ([`Manipulator::tolerances`], their one owner).
    pub recovery: RecoveryOptions,
    /// Largest number of steps accepted (guards against a typo in `dt`).
    pub max_steps: usize,
    /// Diagonal task weight `W_t` of the platform-level re-plan (`M` positive finite
    /// entries, one per twist component at P in the base frame): after a failure the
    /// achievable twist `V*` minimises `(V* - V_c)^T W_t (V* - V_c)` (sec. 2,
    /// [`crate::platform`]), so a heavier component drifts less (e.g. `[1, 1, 100]` puts
    /// the orientation of a planar platform before its position). `None`: `W_t = I`.
    pub task_weights: Option<Vec<f64>>,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: 0.01,
            duration: 1.0,
            gain: 0.0,
            controller: Controller::Paper,
            fixed: Vec::new(),
            recovery: RecoveryOptions::default(),
            max_steps: 10_000_000,
            task_weights: None,
        }
    }
}

/// One time sample of a run (state at `t` and the rates evaluated there).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample<const M: usize> {
    /// Time (s).
    pub t: f64,
    /// Desired task coordinates (m, rad).
    pub desired: SVector<f64, M>,
    /// Actual task coordinates (m, rad).
    pub actual: SVector<f64, M>,
    /// Desired twist `V_d` at P, base frame.
    pub desired_twist: Twist<M>,
    /// Commanded twist `V_c = V_d + K e`.
    pub commanded_twist: Twist<M>,
    /// Actual platform twist.
    pub twist: Twist<M>,
    /// `|p_d - p|` (m).
    pub position_error: f64,
    /// Rotation angle between desired and actual orientation (rad).
    pub orientation_error: f64,
    /// Joint positions per leg (rad, m).
    pub q: Vec<DVector<f64>>,
    /// Joint velocities per leg (rad/s, m/s).
    pub q_dot: Vec<DVector<f64>>,
    /// Worst verdict of sec. 3.1 over the failed legs (`None` before any failure); partial
    /// also when a direction is uncontrolled.
    pub verdict: Option<Verdict>,
    /// (leg, joint) of every active joint held at its velocity limit, from 0.
    pub saturated: Vec<(usize, usize)>,
    /// Binding residual of the stacked constraints.
    pub residual: f64,
    /// Number of uncontrolled twist directions.
    pub uncontrolled: usize,
    /// Those directions: an orthonormal basis of unit twists (at P, base frame) along which
    /// no driven joint fixes the platform's motion.
    pub uncontrolled_directions: Vec<Twist<M>>,
    /// Smallest (`M`-th) singular value of the stacked constraints: near 0 close to an
    /// actuation singularity, where small joint errors give large platform motion.
    pub sigma_min: f64,
    /// Smallest task scale `s` of the optimal recovery on the failed legs (`< 1`: the
    /// limits allow only part of the correction); `None` when no scaling took place.
    pub task_scale: Option<f64>,
    /// Largest pose mismatch between the platform and the forward kinematics of any
    /// surviving leg (max-norm over the task components, m and rad): integration error,
    /// or legs binding.
    pub closure_error: f64,
    /// Platform-level verdict of the active failures for `V_c` ([`crate::platform`]);
    /// `None` before any failure.
    pub platform_verdict: Option<PlatformVerdict>,
    /// The twist the controllers planned every leg for: the achievable twist `V*` closest
    /// to `V_c` after a failure (the controllers `paper` and `optimal`), `V_c` otherwise.
    pub target_twist: Twist<M>,
    /// Legs lost to a `broken` joint (from 0).
    pub lost_legs: Vec<usize>,
}

/// A verdict held over a time span.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerdictSpan {
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// `"none"` (no failure yet), `"full"` or `"partial"`.
    pub verdict: &'static str,
}

/// Twist directions no driven joint controls, at one time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Uncontrolled {
    /// Time (s).
    pub time: f64,
    /// Orthonormal unit twists at P (base frame), one list of `M` components each.
    pub directions: Vec<Vec<f64>>,
}

/// Figures of a run (units: m, rad, s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Controller (not serialised: `summary.json` names it by its key, or at top level
    /// for a single controller, see `parafault_io::simulate::SimulateSummary`).
    #[serde(skip_serializing)]
    pub controller: Controller,
    /// Earliest failure time, `None` without failures.
    pub fail_time: Option<f64>,
    /// Largest `|p_d - p|` (m).
    pub max_position_error: f64,
    /// Root mean square of `|p_d - p|` over the samples (m).
    pub rms_position_error: f64,
    /// Largest orientation error (rad).
    pub max_orientation_error: f64,
    /// Position error at the end (m).
    pub final_position_error: f64,
    /// Time with at least one saturated joint (s).
    pub saturated_time: f64,
    /// Largest binding residual.
    pub max_binding_residual: f64,
    /// Time with an uncontrolled direction (s).
    pub uncontrolled_time: f64,
    /// The first sample with uncontrolled directions: its time (s) and the directions
    /// (unit twists `[vx, vy, wz]` or `[vx, vy, vz, wx, wy, wz]`).
    pub first_uncontrolled: Option<Uncontrolled>,
    /// Largest leg closure error (m and rad).
    pub max_closure_error: f64,
    /// Smallest `sigma_min` of the stacked constraints over the samples where they have
    /// full rank (no uncontrolled direction); `None` if there is no such sample. Near 0:
    /// the run passes near an actuation singularity.
    pub min_sigma: Option<f64>,
    /// Smallest task scale of the optimal recovery (`None`: never scaled).
    pub min_task_scale: Option<f64>,
    /// Verdict over time.
    pub verdicts: Vec<VerdictSpan>,
    /// Warnings (also printed by the command line): the closure error or the binding
    /// residual passing [`CLOSURE_WARNING`] / [`BINDING_WARNING`], the platform
    /// uncontrolled before any failure or becoming uncontrolled after one.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Closure error (m and rad, max-norm) above which a run is reported as tearing the
/// platform apart rather than integrating accurately.
pub const CLOSURE_WARNING: f64 = 1e-6;
/// Binding residual `|A V - b|` (m/s and rad/s) above which the legs are reported as
/// fighting each other.
pub const BINDING_WARNING: f64 = 1e-6;

/// The result of a run.
#[derive(Clone, Debug)]
pub struct Trajectory<const M: usize> {
    /// Controller used.
    pub controller: Controller,
    /// Samples at `t = 0, dt, 2 dt, ..., duration`.
    pub samples: Vec<Sample<M>>,
    /// The failure events.
    pub events: Vec<FailureEvent>,
}

struct Rates<const M: usize> {
    twist: Twist<M>,
    q_dot: Vec<DVector<f64>>,
    lost: Vec<bool>,
    platform_verdict: Option<PlatformVerdict>,
    target: Twist<M>,
    commanded: Twist<M>,
    desired_twist: Twist<M>,
    verdict: Option<Verdict>,
    saturated: Vec<(usize, usize)>,
    residual: f64,
    uncontrolled: usize,
    uncontrolled_directions: Vec<Twist<M>>,
    sigma_min: f64,
    task_scale: Option<f64>,
}

fn clamp(v: f64, limit: Option<VelocityLimit>) -> (f64, bool) {
    match limit {
        Some(l) if v > l.max => (l.max, true),
        Some(l) if v < l.min => (l.min, true),
        _ => (v, false),
    }
}

struct Sim<'a, const M: usize> {
    robot: &'a Manipulator<M>,
    path: &'a Path<M>,
    events: &'a [FailureEvent],
    opts: &'a SimOptions,
    /// `opts.recovery` with the manipulator's tolerances.
    recovery: RecoveryOptions,
}

impl<const M: usize> Sim<'_, M> {
    fn rates(
        &self,
        t: f64,
        active: &[FailureEvent],
        pose: &Pose,
        q: &[DVector<f64>],
    ) -> Result<Rates<M>, SimError> {
        let (xd, vd) = self.path.desired(t);
        let e = select::<M>(&pose_error(&xd, pose));
        let vc = vd + e * self.opts.gain;
        let legs = self.robot.legs();
        let lost: Vec<bool> = (0..legs.len())
            .map(|i| {
                active
                    .iter()
                    .any(|f| f.leg == i && f.mode == FailureMode::Broken)
            })
            .collect();
        let all_j: Vec<LegJacobian<M>> = legs
            .iter()
            .zip(q)
            .map(|(leg, qi)| leg.jacobian::<M>(qi.as_slice()))
            .collect();
        let plans: Vec<DVector<f64>> = all_j
            .iter()
            .map(|j| joint_rates(j, &vc, &self.recovery))
            .collect::<Result<_, _>>()?;
        // Platform level (sec. 2): the twist every leg can still follow. After a failure
        // the controllers re-plan every leg for it instead of V_c (platform-level.md,
        // "Commands for V*"); V_c itself when it stays reachable or the legs bind.
        let mut target = vc;
        let mut platform_verdict = None;
        if !active.is_empty() {
            let failures: Vec<Failure> = active
                .iter()
                .map(|f| Failure {
                    leg: f.leg,
                    joint: f.joint,
                    mode: f.mode,
                })
                .collect();
            let roles =
                joint_roles(legs, &failures, Some(&plans)).map_err(|e| SimError::BadEvent {
                    leg: active[0].leg + 1,
                    joint: active[0].joint + 1,
                    reason: e.to_string(),
                })?;
            let popts = PlatformOptions {
                task_weights: self.opts.task_weights.clone(),
                tolerances: self.robot.tolerances,
            };
            let a = analyse_roles(&all_j, &roles, &vc, &popts).map_err(|e| SimError::Platform {
                t,
                reason: e.to_string(),
            })?;
            platform_verdict = Some(a.verdict);
            let full = a.reach.recoverable.iter().all(|&b| b);
            if self.opts.controller != Controller::None && a.reach.consistent && !full {
                target = a.reach.v;
            }
        }
        let mut jacobians: Vec<LegJacobian<M>> = Vec::with_capacity(legs.len());
        let mut driven = Vec::with_capacity(legs.len());
        let mut verdict: Option<Verdict> = None;
        let mut saturated = Vec::new();
        let mut task_scale: Option<f64> = None;
        for (i, (leg, j)) in legs.iter().zip(all_j).enumerate() {
            if lost[i] {
                continue;
            }
            // The failed joints run at their failure velocity of the plan for V_c.
            let failed_plan = &plans[i];
            let plan = if target == vc {
                failed_plan.clone()
            } else {
                joint_rates(&j, &target, &self.recovery)?
            };
            let fails: Vec<&FailureEvent> = active.iter().filter(|f| f.leg == i).collect();
            let known: Vec<JointFailure> = fails
                .iter()
                .filter_map(|f| {
                    f.mode
                        .actual_velocity(failed_plan[f.joint])
                        .map(|velocity| JointFailure {
                            joint: f.joint,
                            velocity,
                        })
                })
                .collect();
            let mut command = plan.clone();
            if !fails.is_empty() {
                let limits: Vec<Option<VelocityLimit>> =
                    leg.joints.iter().map(|jt| jt.velocity_limit).collect();
                let rec = &self.recovery;
                let leg_verdict = match self.opts.controller {
                    Controller::None => recover_from_rates(&j, &vc, &plan, &known, rec)?.verdict,
                    Controller::Paper | Controller::Optimal => {
                        let r = if self.opts.controller == Controller::Paper {
                            paper_iteration(&j, &target, &plan, &known, &limits, rec)?
                        } else {
                            optimal(&j, &target, &plan, &known, &limits, rec)?
                        };
                        for &k in &r.saturated {
                            if !saturated.contains(&(i, k)) {
                                saturated.push((i, k));
                            }
                        }
                        if let Some(s) = r.scale {
                            task_scale = Some(task_scale.map_or(s, |x: f64| x.min(s)));
                        }
                        command = r.q_dot;
                        r.verdict
                    }
                };
                verdict = Some(verdict.map_or(leg_verdict, |v| v.worst(leg_verdict)));
            }
            let mut d: Vec<Option<f64>> = Vec::with_capacity(leg.len());
            for (k, joint) in leg.joints.iter().enumerate() {
                let failed = fails.iter().find(|f| f.joint == k);
                let rate = match failed {
                    Some(f) => f.mode.actual_velocity(failed_plan[k]),
                    None if joint.actuation.is_active() => {
                        let (v, sat) = clamp(command[k], joint.velocity_limit);
                        if sat && !saturated.contains(&(i, k)) {
                            saturated.push((i, k));
                        }
                        Some(v)
                    }
                    None => None,
                };
                d.push(rate);
            }
            jacobians.push(j);
            driven.push(d);
        }
        let m = platform_motion(&jacobians, &driven, &self.robot.tolerances)
            .map_err(|source| SimError::Linalg { t, source })?;
        // Joint rates back in model order; a lost leg's joints stop (it no longer follows
        // the platform).
        let mut surviving = m.joint_rates.clone().into_iter();
        let q_dot: Vec<DVector<f64>> = legs
            .iter()
            .zip(&lost)
            .map(|(leg, &gone)| {
                if gone {
                    DVector::zeros(leg.len())
                } else {
                    surviving
                        .next()
                        .unwrap_or_else(|| DVector::zeros(leg.len()))
                }
            })
            .collect();
        let uncontrolled = m.uncontrolled_count();
        let uncontrolled_directions = (0..uncontrolled)
            .map(|c| Twist::<M>::from_fn(|r, _| m.uncontrolled[(r, c)]))
            .collect();
        if uncontrolled > 0 && !active.is_empty() {
            verdict = Some(Verdict::Partial);
        }
        // Re-planned for V* != V_c: part of the commanded twist is lost, whatever the
        // failed legs' recoveries of V* say.
        if target != vc || (!active.is_empty() && lost.iter().any(|&g| g) && verdict.is_none()) {
            verdict = Some(match platform_verdict {
                Some(PlatformVerdict::Full) if target == vc => Verdict::Full,
                _ => Verdict::Partial,
            });
        }
        Ok(Rates {
            twist: m.twist,
            q_dot,
            lost,
            platform_verdict,
            target,
            commanded: vc,
            desired_twist: vd,
            verdict,
            saturated,
            residual: m.residual,
            uncontrolled,
            uncontrolled_directions,
            sigma_min: m.sigma_min,
            task_scale,
        })
    }

    fn sample(&self, t: f64, pose: &Pose, q: &[DVector<f64>], r: Rates<M>) -> Sample<M> {
        let (xd, _) = self.path.desired(t);
        let e = pose_error(&xd, pose);
        let closure_error = self
            .robot
            .legs()
            .iter()
            .zip(q)
            .zip(&r.lost)
            .filter(|(_, gone)| !**gone)
            .map(|((leg, qi), _)| {
                select::<M>(&pose_error(&leg.forward(qi.as_slice()), pose)).amax()
            })
            .fold(0.0, f64::max);
        let position_error = if M == 3 {
            e.fixed_rows::<2>(0).norm()
        } else {
            e.fixed_rows::<3>(0).norm()
        };
        Sample {
            t,
            desired: coords_from_pose::<M>(&xd),
            actual: coords_from_pose::<M>(pose),
            desired_twist: r.desired_twist,
            commanded_twist: r.commanded,
            twist: r.twist,
            position_error,
            orientation_error: e.fixed_rows::<3>(3).norm(),
            q: q.to_vec(),
            q_dot: r.q_dot,
            verdict: r.verdict,
            saturated: r.saturated,
            residual: r.residual,
            uncontrolled: r.uncontrolled,
            uncontrolled_directions: r.uncontrolled_directions,
            sigma_min: r.sigma_min,
            task_scale: r.task_scale,
            closure_error,
            platform_verdict: r.platform_verdict,
            target_twist: r.target,
            lost_legs: r
                .lost
                .iter()
                .enumerate()
                .filter(|(_, g)| **g)
                .map(|(i, _)| i)
                .collect(),
        }
    }
}

/// Applies a spatial displacement `u = [dp; dtheta]` to a pose: `p + dp`, `exp(dtheta) R`.
fn displace(pose: &Pose, u: &Vector6<f64>) -> Pose {
    let mut out = *pose;
    out.translation.vector += Vector3::new(u[0], u[1], u[2]);
    out.rotation = UnitQuaternion::from_scaled_axis(Vector3::new(u[3], u[4], u[5])) * pose.rotation;
    out
}

/// `dexp^-1_u (k)` on the angular part (truncated after the `B_2` term, enough for order 4).
fn dexpinv(u: &Vector6<f64>, k: &Vector6<f64>) -> Vector6<f64> {
    let uw = Vector3::new(u[3], u[4], u[5]);
    let kw = Vector3::new(k[3], k[4], k[5]);
    let c1 = uw.cross(&kw);
    let w = kw - c1 * 0.5 + uw.cross(&c1) / 12.0;
    Vector6::new(k[0], k[1], k[2], w.x, w.y, w.z)
}

fn axpy(q: &[DVector<f64>], a: f64, dq: &[DVector<f64>]) -> Vec<DVector<f64>> {
    q.iter().zip(dq).map(|(x, d)| x + d * a).collect()
}

/// Checks a run before it starts, as [`simulate`] does first: the time grid, gain and
/// step count of `opts`, the failure `events`, the task weights and the inverse kinematics
/// of the start pose. A front end calls it to refuse bad input before it creates any
/// output.
///
/// # Errors
///
/// [`SimError::BadStep`], [`SimError::BadEvent`], [`SimError::BadTaskWeights`] or
/// [`SimError::Start`], as [`simulate`].
pub fn check<const M: usize>(
    robot: &Manipulator<M>,
    path: &Path<M>,
    events: &[FailureEvent],
    opts: &SimOptions,
) -> Result<(), SimError> {
    prepare(robot, path, events, opts).map(|_| ())
}

/// The checks of [`check`]; returns the step count and the start configuration.
fn prepare<const M: usize>(
    robot: &Manipulator<M>,
    path: &Path<M>,
    events: &[FailureEvent],
    opts: &SimOptions,
) -> Result<(usize, crate::manipulator::Configuration), SimError> {
    let (dt, duration) = (opts.dt, opts.duration);
    let bad = |problem| SimError::BadStep {
        dt,
        duration,
        gain: opts.gain,
        problem,
    };
    if !(duration.is_finite() && duration > 0.0) {
        return Err(bad(StepProblem::Duration));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(bad(StepProblem::Dt));
    }
    if !(opts.gain.is_finite() && opts.gain >= 0.0) {
        return Err(bad(StepProblem::Gain));
    }
    let steps_f = (duration / dt - 1e-9).ceil().max(1.0);
    if steps_f > opts.max_steps as f64 {
        return Err(bad(StepProblem::TooManySteps { steps: steps_f }));
    }
    let steps = steps_f as usize;
    events::validate(robot.legs(), events)?;
    if let Some(w) = &opts.task_weights {
        if w.len() != M || w.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(SimError::BadTaskWeights {
                expected: M,
                got: w.clone(),
            });
        }
    }
    let (x0, _) = path.desired(0.0);
    let config = robot.inverse_kinematics(&x0, &opts.fixed, None)?;
    Ok((steps, config))
}

/// Runs a simulation: the platform starts on the path at `t = 0` (inverse kinematics with
/// `opts.fixed` for the redundant joints) and moves under the controller for
/// `opts.duration`. `on_step` is called after every step with (steps done, steps in all).
/// Every sample is kept in memory: [`simulate_with`] streams them instead.
///
/// # Errors
///
/// Those of [`simulate_with`] except [`SimError::Sink`].
pub fn simulate<const M: usize>(
    robot: &Manipulator<M>,
    path: &Path<M>,
    events: &[FailureEvent],
    opts: &SimOptions,
    on_step: &mut dyn FnMut(usize, usize),
) -> Result<Trajectory<M>, SimError> {
    let mut samples = Vec::new();
    simulate_with(robot, path, events, opts, on_step, &mut |s| {
        samples.push(s);
        Ok(())
    })?;
    Ok(Trajectory {
        controller: opts.controller,
        samples,
        events: events.to_vec(),
    })
}

/// [`simulate`] with the samples handed to `on_sample` one by one, in time order, instead
/// of kept: memory stays bounded however long the run (a writer streams them to disk).
/// Returns the figures of the run, equal to [`Trajectory::summary`] of the same samples
/// (accumulated as they pass, [`SummaryBuilder`]). An `Err(reason)` of `on_sample` stops
/// the run with [`SimError::Sink`].
///
/// # Errors
///
/// [`SimError::BadStep`] for a bad `dt`, gain or step count; [`SimError::BadEvent`] for
/// bad events; [`SimError::BadTaskWeights`] for task weights that are not `M` positive
/// finite numbers; [`SimError::Start`] when the start pose is unreachable;
/// [`SimError::Recovery`], [`SimError::Limits`] or [`SimError::Linalg`] when a step's
/// computation fails.
pub fn simulate_with<const M: usize>(
    robot: &Manipulator<M>,
    path: &Path<M>,
    events: &[FailureEvent],
    opts: &SimOptions,
    on_step: &mut dyn FnMut(usize, usize),
    on_sample: &mut dyn FnMut(Sample<M>) -> Result<(), String>,
) -> Result<Summary, SimError> {
    let (steps, config) = prepare(robot, path, events, opts)?;
    let dt = opts.dt;
    let duration = opts.duration;
    let sim = Sim {
        robot,
        path,
        events,
        opts,
        recovery: robot.with_own_tolerances(&opts.recovery),
    };
    let (x0, _) = path.desired(0.0);
    let mut pose = x0;
    let mut q = config.q;
    let slack = TIME_SLACK * dt;
    let mut figures = SummaryBuilder::new(opts.controller, events);
    let mut emit = |s: Sample<M>| {
        figures.push(&s);
        let t = s.t;
        on_sample(s).map_err(|reason| SimError::Sink { t, reason })
    };
    for n in 0..=steps {
        let t = (n as f64 * dt).min(duration);
        let active: Vec<FailureEvent> = sim
            .events
            .iter()
            .filter(|e| e.active_at(t, slack))
            .copied()
            .collect();
        let k1 = sim.rates(t, &active, &pose, &q)?;
        if n == steps {
            emit(sim.sample(t, &pose, &q, k1))?;
            break;
        }
        let h = ((n + 1) as f64 * dt).min(duration) - t;
        let v1 = embed(&k1.twist);
        let u2 = v1 * (h / 2.0);
        let k2 = sim.rates(
            t + h / 2.0,
            &active,
            &displace(&pose, &u2),
            &axpy(&q, h / 2.0, &k1.q_dot),
        )?;
        let v2 = dexpinv(&u2, &embed(&k2.twist));
        let u3 = v2 * (h / 2.0);
        let k3 = sim.rates(
            t + h / 2.0,
            &active,
            &displace(&pose, &u3),
            &axpy(&q, h / 2.0, &k2.q_dot),
        )?;
        let v3 = dexpinv(&u3, &embed(&k3.twist));
        let u4 = v3 * h;
        let k4 = sim.rates(
            t + h,
            &active,
            &displace(&pose, &u4),
            &axpy(&q, h, &k3.q_dot),
        )?;
        let v4 = dexpinv(&u4, &embed(&k4.twist));
        let u = (v1 + (v2 + v3) * 2.0 + v4) * (h / 6.0);
        let dq: Vec<DVector<f64>> = (0..q.len())
            .map(|i| &k1.q_dot[i] + (&k2.q_dot[i] + &k3.q_dot[i]) * 2.0 + &k4.q_dot[i])
            .collect();
        let q_next = axpy(&q, h / 6.0, &dq);
        emit(sim.sample(t, &pose, &q, k1))?;
        pose = displace(&pose, &u);
        q = q_next;
        let finite = pose.translation.vector.iter().all(|x| x.is_finite())
            && q.iter().all(|v| v.iter().all(|x| x.is_finite()));
        if !finite {
            return Err(SimError::Linalg {
                t: t + h,
                source: LinalgError::NonFinite,
            });
        }
        on_step(n + 1, steps);
    }
    Ok(figures.finish())
}

impl<const M: usize> Trajectory<M> {
    /// Earliest failure time (s), `None` without failures ([`Summary::fail_time`]).
    pub fn fail_time(&self) -> Option<f64> {
        self.events
            .iter()
            .map(|e| e.time)
            .min_by(|a, b| a.total_cmp(b))
    }

    /// The first sample at which the earliest failure is in effect, with the slack of the
    /// time grid that the simulation itself uses ([`FailureEvent::active_at`] with
    /// `TIME_SLACK * dt`, `dt` the sample spacing). `None` without failures or when the
    /// failure comes after the last sample.
    pub fn fail_sample(&self) -> Option<&Sample<M>> {
        let ft = self.fail_time()?;
        let dt = match self.samples.as_slice() {
            [a, b, ..] => b.t - a.t,
            _ => 0.0,
        };
        let slack = TIME_SLACK * dt;
        self.samples.iter().find(|s| s.t >= ft - slack)
    }

    /// The figures of the run ([`SummaryBuilder`] over the samples).
    pub fn summary(&self) -> Summary {
        let mut b = SummaryBuilder::new(self.controller, &self.events);
        for x in &self.samples {
            b.push(x);
        }
        b.finish()
    }
}

/// The figures of a run ([`Summary`]) accumulated sample by sample, so that a streamed
/// run ([`simulate_with`]) needs no sample kept: maxima, the mean square of the position
/// error, the time each condition holds (each sample stands for the step that follows
/// it), the verdict spans and the first samples of interest. Summing in time order, it
/// gives the same bits as a pass over the stored samples.
#[derive(Clone, Debug)]
pub struct SummaryBuilder {
    controller: Controller,
    fail_time: Option<f64>,
    n: usize,
    sum_sq_position: f64,
    max_position: f64,
    max_orientation: f64,
    final_position: f64,
    saturated_time: f64,
    max_residual: f64,
    uncontrolled_time: f64,
    first_uncontrolled: Option<Uncontrolled>,
    max_closure: f64,
    min_sigma: Option<f64>,
    min_task_scale: Option<f64>,
    verdicts: Vec<VerdictSpan>,
    /// (t, uncontrolled before any failure, uncontrolled after one) of the first such samples.
    uncontrolled_before: Option<(f64, usize)>,
    uncontrolled_after: Option<(f64, usize)>,
    /// The previous sample's time, saturation, uncontrolled flag and verdict.
    prev: Option<(f64, bool, bool, &'static str)>,
}

impl SummaryBuilder {
    /// An empty builder for a run of `controller` with the failure `events`.
    pub fn new(controller: Controller, events: &[FailureEvent]) -> Self {
        SummaryBuilder {
            controller,
            fail_time: events.iter().map(|e| e.time).min_by(|a, b| a.total_cmp(b)),
            n: 0,
            sum_sq_position: 0.0,
            max_position: 0.0,
            max_orientation: 0.0,
            final_position: 0.0,
            saturated_time: 0.0,
            max_residual: 0.0,
            uncontrolled_time: 0.0,
            first_uncontrolled: None,
            max_closure: 0.0,
            min_sigma: None,
            min_task_scale: None,
            verdicts: Vec::new(),
            uncontrolled_before: None,
            uncontrolled_after: None,
            prev: None,
        }
    }

    /// Adds the next sample (time order).
    pub fn push<const M: usize>(&mut self, x: &Sample<M>) {
        let min = |cur: &mut Option<f64>, v: f64| {
            if cur.is_none_or(|c| v.total_cmp(&c).is_lt()) {
                *cur = Some(v);
            }
        };
        self.n += 1;
        self.sum_sq_position += x.position_error.powi(2);
        self.max_position = self.max_position.max(x.position_error);
        self.max_orientation = self.max_orientation.max(x.orientation_error);
        self.final_position = x.position_error;
        self.max_residual = self.max_residual.max(x.residual);
        self.max_closure = self.max_closure.max(x.closure_error);
        if x.uncontrolled == 0 {
            min(&mut self.min_sigma, x.sigma_min);
        }
        if let Some(s) = x.task_scale {
            min(&mut self.min_task_scale, s);
        }
        if x.uncontrolled > 0 {
            if self.first_uncontrolled.is_none() {
                self.first_uncontrolled = Some(Uncontrolled {
                    time: x.t,
                    directions: x
                        .uncontrolled_directions
                        .iter()
                        .map(|d| d.iter().copied().collect())
                        .collect(),
                });
            }
            let slot = if x.platform_verdict.is_none() {
                &mut self.uncontrolled_before
            } else {
                &mut self.uncontrolled_after
            };
            slot.get_or_insert((x.t, x.uncontrolled));
        }
        if let Some((t0, saturated, uncontrolled, verdict)) = self.prev {
            let h = x.t - t0;
            if saturated {
                self.saturated_time += h;
            }
            if uncontrolled {
                self.uncontrolled_time += h;
            }
            match self.verdicts.last_mut() {
                Some(last) if last.verdict == verdict => last.end = x.t,
                _ => self.verdicts.push(VerdictSpan {
                    start: t0,
                    end: x.t,
                    verdict,
                }),
            }
        }
        self.prev = Some((
            x.t,
            !x.saturated.is_empty(),
            x.uncontrolled > 0,
            x.verdict.map_or("none", Verdict::as_str),
        ));
    }

    /// The figures of the samples pushed so far.
    pub fn finish(self) -> Summary {
        let mut warnings = Vec::new();
        if let Some((t, k)) = self.uncontrolled_before {
            warnings.push(format!(
                "the platform is uncontrolled before any failure (t = {t} s, {k} direction(s)): an actuation singularity"
            ));
        }
        if let Some((t, k)) = self.uncontrolled_after {
            warnings.push(format!(
                "the platform becomes uncontrolled after the failure (t = {t} s, {k} direction(s) no commanded joint fixes)"
            ));
        }
        let closure = self.max_closure;
        if closure > CLOSURE_WARNING {
            warnings.push(format!(
                "closure error reaches {closure:.3e} (m and rad, above {CLOSURE_WARNING:e}): the legs no longer meet at the platform"
            ));
        }
        let binding = self.max_residual;
        if binding > BINDING_WARNING {
            warnings.push(format!(
                "binding residual reaches {binding:.3e} (above {BINDING_WARNING:e}): the legs' motions contradict each other"
            ));
        }
        Summary {
            controller: self.controller,
            fail_time: self.fail_time,
            max_position_error: self.max_position,
            rms_position_error: (self.sum_sq_position / self.n.max(1) as f64).sqrt(),
            max_orientation_error: self.max_orientation,
            final_position_error: self.final_position,
            saturated_time: self.saturated_time,
            max_binding_residual: self.max_residual,
            uncontrolled_time: self.uncontrolled_time,
            first_uncontrolled: self.first_uncontrolled,
            max_closure_error: self.max_closure,
            min_sigma: self.min_sigma,
            min_task_scale: self.min_task_scale,
            warnings,
            verdicts: self.verdicts,
        }
    }
}

/// Convenience for the failure modes of the command line: a `FailureMode` from its text
/// ([`crate::failure::parse_mode`]: jam, vel:V or a number, scale:K, free, broken).
pub fn failure_mode(text: &str) -> Option<FailureMode> {
    parse_mode(text).ok()
}
