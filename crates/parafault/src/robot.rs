//! The dimension-erased façade: one [`Robot`] type for planar (task dimension 3) and
//! spatial (6) models, with poses, twists and joint vectors as slices in and
//! dimension-erased, [`Serialize`] report structs out. The command-line tool and the
//! Python binding call this API; the const-generic core ([`Manipulator<M>`]) stays
//! underneath for speed, and this module is the one place that matches on
//! [`AnyManipulator`].
//!
//! Conventions as in the rest of the crate: poses are task coordinates (planar
//! `[px, py, phi]`, spatial `[x, y, z, roll, pitch, yaw]`, m and rad, see
//! [`crate::screw::pose_from_coords`]); twists at the platform point P in the base frame,
//! linear part first (m/s, rad/s); joint values in rad or m in each leg's joint order.
//! Report fields that the JSON of the command line numbers from 1 (`leg`, `joints`,
//! `saturated`) are numbered from 1 here too; everything else is indexed from 0.

use nalgebra::{DMatrix, DVector, SVector};
use serde::Serialize;
use thiserror::Error;

use crate::failure::{Failure, JointFailure};
use crate::joint::EffortLimit;
use crate::joint::VelocityLimit;
use crate::leg::{KinematicsError, Leg};
use crate::limits::{
    recover_limited, LimitedComparison, LimitedMethod, LimitedRecovery, LimitsError,
};
use crate::linalg::{LinalgError, Tolerances};
use crate::manipulator::{Configuration, JointValue, Manipulator};
use crate::model::{AnyManipulator, Model, ModelError};
use crate::platform::{
    analyse, survey, ModeFamily, PlatformAnalysis, PlatformError, PlatformOptions, PlatformVerdict,
    Redundancy,
};
use crate::recovery::{LegRecovery, RecoveryError, RecoveryOptions, Verdict};
use crate::screw::{coords_from_pose, Twist};
use crate::singularity::{FailureMeasure, PoseInspection, SingularityError};
use crate::spherical::{joint_parameter_singularities, leg_sigma_min};
use crate::statics::{ActuatorState, StaticFailure, StaticsError, StaticsOptions, WrenchVerdict};

/// Errors of the façade. Each wraps the core error it comes from, so that a front end
/// can tell the user which input to fix.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RobotError {
    /// The model could not be loaded or is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A pose, twist or per-leg list of the wrong length.
    #[error("{what} needs {expected} values, got {got}")]
    WrongLength {
        /// Which vector.
        what: &'static str,
        /// Length needed (the task dimension, or the number of legs).
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A leg index out of range.
    #[error("leg {} does not exist (legs are numbered 1 to {legs})", .leg + 1)]
    NoSuchLeg {
        /// The leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Number of legs.
        legs: usize,
    },
    /// Inverse kinematics failed (pose out of reach, non-finite pose).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The recovery of sec. 3.1 failed (bad failure set, weights, overflow).
    #[error(transparent)]
    Recovery(#[from] RecoveryError),
    /// The recovery within velocity limits (sec. 3.1.3) failed on a leg.
    #[error("{source}")]
    Limits {
        /// The leg, from 0.
        leg: usize,
        /// What went wrong.
        source: LimitsError,
    },
    /// The inspection of sec. 3.2-3.3 failed.
    #[error(transparent)]
    Singularity(#[from] SingularityError),
    /// Linear algebra failed on non-finite values.
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// The statics failed (bad failure set, limits, weights; a solver without answer).
    #[error(transparent)]
    Statics(#[from] StaticsError),
    /// The platform-level analysis failed (bad failure set or task weights, or linear
    /// algebra on non-finite values).
    #[error(transparent)]
    Platform(#[from] PlatformError),
}

/// Code generic over the task dimension, run on a [`Robot`]'s manipulator by
/// [`Robot::visit`]: the one dispatch point for front ends that need the const-generic
/// core itself (simulation plots, map sweeps).
pub trait ManipulatorVisitor {
    /// What the visit returns.
    type Output;
    /// Runs on the manipulator, `M` = 3 (planar) or 6 (spatial).
    fn visit<const M: usize>(self, robot: &Manipulator<M>) -> Self::Output;
}

/// A loaded manipulator, planar or spatial, behind one dimension-erased API.
#[derive(Clone, Debug)]
pub struct Robot {
    model: Model,
}

/// One group of revolute joints of a U or S joint at gimbal-lock check (see
/// [`crate::spherical::JointParameterSingularity`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointGroupReport {
    /// Names of the group's joints.
    pub joints: Vec<String>,
    /// Smallest singular value of the group's unit axes (dimensionless, 0 = gimbal lock).
    pub measure: f64,
    /// Whether the group is at gimbal lock.
    pub singular: bool,
}

/// Joint-parameter singularity of a leg's U/S groups and the leg's `sigma_min` with
/// ideal spherical joints (sec. 3.2; `crate::spherical`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointParameterReport {
    /// Every U/S group of the leg.
    pub groups: Vec<JointGroupReport>,
    /// Smallest singular value of the leg Jacobian with ideal spherical joints.
    pub leg_sigma_min: f64,
}

/// One recovery within velocity limits (sec. 3.1.3), dimension-erased
/// ([`LimitedRecovery`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitedReport {
    /// Joint velocities, failed joints at their failed velocity (m/s, rad/s).
    pub q_dot: Vec<f64>,
    /// Correction from the healthy joints.
    pub dq_corr: Vec<f64>,
    /// Twist reached `J q_dot` (m/s, rad/s).
    pub v: Vec<f64>,
    /// Remaining twist error `V - J q_dot`.
    pub dv: Vec<f64>,
    /// Healthy joints at a limit, numbered from 1.
    pub saturated: Vec<usize>,
    /// Task scale `s` of the optimum, if any.
    pub scale: Option<f64>,
    /// How it was obtained.
    pub method: LimitedMethod,
    /// `Full` when `dv` is zero within the tolerances.
    pub verdict: Verdict,
}

/// The paper's iteration and the optimum within limits for one leg.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitedComparisonReport {
    /// The paper's iteration.
    pub paper: LimitedReport,
    /// The optimum within limits.
    pub optimal: LimitedReport,
    /// Whether their joint velocities differ.
    pub differ: bool,
}

/// Every quantity of sec. 3.1 for one failed leg (eq. 4-16, 24), dimension-erased
/// ([`LegRecovery`]); twists at P in the base frame, joint vectors in joint order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegRecoveryReport {
    /// The leg, numbered from 1.
    pub leg: usize,
    /// Joint values of the leg (rad, m).
    pub q: Vec<f64>,
    /// Leg Jacobian `J` (eq. 3), rows of the twist components.
    pub jacobian: Vec<Vec<f64>>,
    /// Required joint velocities (eq. 24).
    pub q_dot: Vec<f64>,
    /// Velocities after the failure (eq. 4).
    pub q_dot_f: Vec<f64>,
    /// Twist after the failure (eq. 4).
    pub v_f: Vec<f64>,
    /// Lost twist (eq. 5).
    pub dv_f: Vec<f64>,
    /// `V_perp` (eq. 14).
    pub v_perp: Vec<f64>,
    /// From `dV_r`.
    pub verdict: Verdict,
    /// Per twist component: whether it is recovered.
    pub recoverable: Vec<bool>,
    /// Correction of the healthy joints (eq. 9, 13).
    pub dq_corr: Vec<f64>,
    /// Recovered joint velocities (eq. 30).
    pub q_dot_r: Vec<f64>,
    /// Recovered twist (eq. 6).
    pub v_r: Vec<f64>,
    /// Remaining error (eq. 8, 11).
    pub dv_r: Vec<f64>,
    /// Eq. 16 as printed.
    pub dv_f_held: Vec<f64>,
    /// Rank of `J_f` (eq. 7).
    pub rank_f: usize,
    /// With velocity limits: both limited recoveries (sec. 3.1.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limited: Option<LimitedComparisonReport>,
    /// Legs with U/S joint groups: their joint-parameter singularity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_parameter_singularity: Option<JointParameterReport>,
}

/// Failures on one or several legs: each failed leg, the worst verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecoveryReport {
    /// Partial if any leg is partial.
    pub verdict: Verdict,
    /// The failed legs in the order given.
    pub legs: Vec<LegRecoveryReport>,
}

/// Options of [`Robot::recover`].
#[derive(Clone, Debug, Default)]
pub struct RecoverOptions {
    /// Joint weights of eq. 12 (one per joint of every failed leg), `None`: `W = I`.
    pub weights: Option<Vec<f64>>,
    /// The vector `lambda` of eq. 24 (one per joint), `None`: zero.
    pub lambda: Option<Vec<f64>>,
    /// Velocity limits of every joint of every leg (m/s, rad/s): with them, the limited
    /// recoveries of sec. 3.1.3 are computed for each failed leg too.
    pub limits: Option<Vec<Vec<Option<VelocityLimit>>>>,
}

/// One failure set's measures (all joints jammed), dimension-erased ([`FailureMeasure`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FailureMeasureReport {
    /// Failed joints, numbered from 1.
    pub joints: Vec<usize>,
    /// Rank of `J_f` (eq. 7).
    pub rank: usize,
    /// M-th singular value of the healthy columns.
    pub sigma_min: f64,
    /// Relative manipulability `r`.
    pub relative_manipulability: f64,
    /// With a twist: from `V_perp` (eq. 14-15).
    pub verdict: Option<Verdict>,
    /// With a twist: `|V_perp|`.
    pub v_perp_norm: Option<f64>,
    /// With the `jam` survey ([`Robot::inspect_modes`]): the mode, `jam`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mode: Option<ModeFamily>,
    /// With the `jam` survey: the platform-level verdict of jamming these joints (sec. 2;
    /// for the twist, or for every twist without one, see
    /// [`crate::platform::SurveyEntry::verdict`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub platform_verdict: Option<PlatformVerdict>,
}

/// One failure set of a platform-level survey that has no per-leg measures (`free` sets
/// of one leg, or `broken` legs), with its platform verdict (sec. 2, note 4).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlatformFailureReport {
    /// `free`: the freed joints, numbered from 1 (absent for `broken`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<usize>>,
    /// `broken`: the lost legs, numbered from 1 (absent for `free`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub legs: Option<Vec<usize>>,
    /// The mode of the survey.
    pub mode: ModeFamily,
    /// The platform verdict after the failures.
    pub platform_verdict: PlatformVerdict,
    /// Rank of the stacked constraints `C` after the failures (note 4).
    pub constraint_rank: usize,
}

/// One entry of [`LegInspectionReport::failures`]: a jammed set with its measures, or a
/// set of a platform-level survey without per-leg measures. Serialised as the inner
/// object (the JSON of `inspect` tells them apart by their keys, and by `mode`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum FailureEntryReport {
    /// Jammed joints: the measures of sec. 3.2-3.3.
    Measure(FailureMeasureReport),
    /// Freed joints: the platform verdict only.
    Platform(PlatformFailureReport),
}

impl FailureEntryReport {
    /// The measures of a jammed set, `None` for a survey-only entry.
    pub fn measure(&self) -> Option<&FailureMeasureReport> {
        match self {
            FailureEntryReport::Measure(m) => Some(m),
            FailureEntryReport::Platform(_) => None,
        }
    }
}

/// One leg at one pose (sec. 3.2): Jacobian, singular values, failure measures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegInspectionReport {
    /// The leg, numbered from 1.
    pub leg: usize,
    /// Joint values (rad, m).
    pub q: Vec<f64>,
    /// Leg Jacobian `J` (eq. 3), rows of the twist components.
    pub jacobian: Vec<Vec<f64>>,
    /// Singular values of `J`, descending.
    pub singular_values: Vec<f64>,
    /// Rank of `J`.
    pub rank: usize,
    /// `sigma_1 / sigma_M`, infinite (JSON `null`) when singular.
    pub condition: f64,
    /// Rank below the task dimension.
    pub singular: bool,
    /// With a twist: `V_perp = (I - J J^#) V`.
    pub v_perp: Option<Vec<f64>>,
    /// With a twist: whether the leg allows `V` (not in the JSON).
    #[serde(skip)]
    pub allows_twist: Option<bool>,
    /// Every failure set of up to K joints (jammed: the per-leg measures; with the `jam`
    /// survey also its platform verdict), then, with the `free` survey, every set of up to
    /// K freed active joints of this leg with its platform verdict.
    pub failures: Vec<FailureEntryReport>,
    /// Legs with U/S joint groups: their joint-parameter singularity.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_parameter_singularity: Option<JointParameterReport>,
}

/// The control analysis of note 4 of `paper-values.md`, dimension-erased.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControlReport {
    /// Stacked `N_i^T` (`K x M`), as rows.
    pub constraints: Vec<Vec<f64>>,
    /// Leg of each constraint row, from 0 (not in the JSON).
    #[serde(skip)]
    pub row_leg: Vec<usize>,
    /// (leg, joint) from 0 of each active joint, rows of `jacobian` (not in the JSON).
    #[serde(skip)]
    pub active: Vec<(usize, usize)>,
    /// Singular values of the constraints, descending.
    pub singular_values: Vec<f64>,
    /// Rank of the constraints.
    pub rank: usize,
    /// Rank equal to the task dimension.
    pub controlled: bool,
    /// Eq. 1 Jacobian (`q_dot_a = -J V`), when it exists.
    pub jacobian: Option<Vec<Vec<f64>>>,
    /// With a twist: whether the platform may have it.
    pub allows_twist: Option<bool>,
}

/// Sec. 3.2-3.3 and the fault-tolerance measures at one pose ([`PoseInspection`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InspectionReport {
    /// Per leg, model order.
    pub legs: Vec<LegInspectionReport>,
    /// Control analysis of the whole manipulator.
    pub manipulator: ControlReport,
    /// Worst `sigma_min` over single failures (infinite, JSON `null`, with none).
    pub worst_single_failure_sigma_min: f64,
    /// Smallest relative manipulability over single failures.
    pub min_single_failure_relative_manipulability: f64,
    /// Per surveyed mode ([`Robot::inspect_modes`]; `jam` with [`Robot::inspect`]):
    /// whether every single failure of that mode leaves the platform controlled with the
    /// twist (or every twist) achievable.
    pub tolerant: std::collections::BTreeMap<String, bool>,
    /// With the `broken` survey: every set of lost legs (up to K, never all).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_failures: Option<Vec<PlatformFailureReport>>,
    /// Per surveyed mode, in the order asked: (mode, single failures with verdict `full`,
    /// single failures, the single sets not `full` with their verdict). Not in the JSON
    /// (the table's summary lines).
    #[serde(skip)]
    pub surveys: Vec<SurveySummary>,
}

/// The single failures of one surveyed mode at one pose (the table lines of `inspect`).
#[derive(Clone, Debug, PartialEq)]
pub struct SurveySummary {
    /// The mode.
    pub mode: ModeFamily,
    /// Single failures whose platform verdict is `full`.
    pub n_full_single: usize,
    /// Single failures surveyed.
    pub n_single: usize,
    /// Whether all single failures are `full`.
    pub tolerant: bool,
    /// The single failures not `full`: (failure, its verdict).
    pub not_full: Vec<(Failure, PlatformVerdict)>,
}

/// Joint rates of one surviving leg for the achievable twist (platform level).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LegCommandReport {
    /// The leg, numbered from 1.
    pub leg: usize,
    /// Rate of every joint in model order (rad/s, m/s).
    pub q_dot: Vec<f64>,
}

/// Redundancy after the failures ([`Redundancy`]), legs numbered from 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RedundancyReport {
    /// Constraint rows minus the task dimension.
    pub actuation: isize,
    /// Per leg: non-fixed joints minus the task dimension, `None` (JSON `null`) when lost.
    pub kinematic: Vec<Option<isize>>,
    /// Legs whose loss on top of the failures leaves the platform controlled, from 1.
    pub losable_legs: Vec<usize>,
}

/// The platform-level analysis after a failure set (sec. 2, note 4 of `paper-values.md`;
/// [`crate::platform`]), dimension-erased: the `platform` object of `recover --json`.
/// Twists at P in the base frame (m/s, rad/s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlatformReport {
    /// `full`, `partial`, `uncontrolled` or `inconsistent`.
    pub verdict: PlatformVerdict,
    /// `rank C` equals the task dimension after the failures.
    pub controlled: bool,
    /// Whether the platform was controlled at this pose before any failure (`false`: the
    /// pose is an actuation singularity of the healthy manipulator).
    pub controlled_before_failure: bool,
    /// `rank C` of the stacked constraints `N_i^T` of the surviving legs.
    pub constraint_rank: usize,
    /// Rows of `C`.
    pub constraint_rows: usize,
    /// Orthonormal basis of the twists no known rate fixes (empty when controlled).
    pub uncontrolled_directions: Vec<Vec<f64>>,
    /// Whether the legs admit a common twist (`false`: the mechanism binds).
    pub consistent: bool,
    /// `|A V* - b|_inf` (m/s, rad/s): zero when consistent.
    pub binding_residual: f64,
    /// The achievable twist `V*` closest to `V` (task-weighted with task weights).
    pub v: Vec<f64>,
    /// `dV = V - V*`.
    pub dv: Vec<f64>,
    /// Per twist component: `dV` zero.
    pub recoverable: Vec<bool>,
    /// Every surviving leg's joint rates for `V*`.
    pub legs: Vec<LegCommandReport>,
    /// Legs lost to a `broken` joint, numbered from 1.
    pub lost_legs: Vec<usize>,
    /// Redundancy after the failures.
    pub redundancy: RedundancyReport,
}

impl PlatformReport {
    fn from_analysis<const M: usize>(a: &PlatformAnalysis<M>, before: bool) -> PlatformReport {
        let Redundancy {
            actuation,
            kinematic,
            losable_legs,
        } = &a.redundancy;
        PlatformReport {
            verdict: a.verdict,
            controlled: a.control.controlled,
            controlled_before_failure: before,
            constraint_rank: a.control.rank,
            constraint_rows: a.control.constraints.nrows(),
            uncontrolled_directions: a
                .control
                .uncontrolled
                .iter()
                .map(|d| vec(d.iter()))
                .collect(),
            consistent: a.reach.consistent,
            binding_residual: a.reach.binding_residual,
            v: vec(a.reach.v.iter()),
            dv: vec(a.reach.dv.iter()),
            recoverable: a.reach.recoverable.clone(),
            legs: a
                .legs
                .iter()
                .map(|c| LegCommandReport {
                    leg: c.leg + 1,
                    q_dot: vec(c.q_dot.iter()),
                })
                .collect(),
            lost_legs: a
                .roles
                .iter()
                .enumerate()
                .filter(|(_, r)| r.is_none())
                .map(|(i, _)| i + 1)
                .collect(),
            redundancy: RedundancyReport {
                actuation: *actuation,
                kinematic: kinematic.clone(),
                losable_legs: losable_legs.iter().map(|l| l + 1).collect(),
            },
        }
    }
}

fn rows<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

fn vec<'a>(x: impl IntoIterator<Item = &'a f64>) -> Vec<f64> {
    x.into_iter().copied().collect()
}

fn limited_report<const M: usize>(r: &LimitedRecovery<M>) -> LimitedReport {
    LimitedReport {
        q_dot: vec(r.q_dot.iter()),
        dq_corr: vec(r.dq_corr.iter()),
        v: vec(r.v.iter()),
        dv: vec(r.dv.iter()),
        saturated: r.saturated.iter().map(|k| k + 1).collect(),
        scale: r.scale,
        method: r.method,
        verdict: r.verdict,
    }
}

fn comparison_report<const M: usize>(c: &LimitedComparison<M>) -> LimitedComparisonReport {
    LimitedComparisonReport {
        paper: limited_report(&c.paper),
        optimal: limited_report(&c.optimal),
        differ: c.differ,
    }
}

fn leg_report<const M: usize>(
    leg: usize,
    q: &DVector<f64>,
    r: &LegRecovery<M>,
) -> LegRecoveryReport {
    LegRecoveryReport {
        leg: leg + 1,
        q: vec(q.iter()),
        jacobian: rows(&r.jacobian),
        q_dot: vec(r.q_dot.iter()),
        q_dot_f: vec(r.q_dot_f.iter()),
        v_f: vec(r.v_f.iter()),
        dv_f: vec(r.dv_f.iter()),
        v_perp: vec(r.v_perp.iter()),
        verdict: r.verdict,
        recoverable: r.recoverable.clone(),
        dq_corr: vec(r.dq_corr.iter()),
        q_dot_r: vec(r.q_dot_r.iter()),
        v_r: vec(r.v_r.iter()),
        dv_r: vec(r.dv_r.iter()),
        dv_f_held: vec(r.dv_f_held.iter()),
        rank_f: r.rank_f,
        limited: None,
        joint_parameter_singularity: None,
    }
}

fn failure_report(m: &FailureMeasure) -> FailureMeasureReport {
    FailureMeasureReport {
        joints: m.joints.iter().map(|j| j + 1).collect(),
        rank: m.rank,
        sigma_min: m.sigma_min,
        relative_manipulability: m.relative_manipulability,
        verdict: m.verdict,
        v_perp_norm: m.v_perp_norm,
        mode: None,
        platform_verdict: None,
    }
}

fn inspection_report<const M: usize>(
    config: &Configuration,
    p: &PoseInspection<M>,
) -> InspectionReport {
    let c = &p.control;
    InspectionReport {
        legs: p
            .legs
            .iter()
            .map(|l| LegInspectionReport {
                leg: l.leg + 1,
                q: config.q.get(l.leg).map_or_else(Vec::new, |q| vec(q.iter())),
                jacobian: rows(&l.jacobian),
                singular_values: l.singularity.singular_values.clone(),
                rank: l.singularity.rank,
                condition: l.singularity.condition,
                singular: l.singularity.singular,
                v_perp: l.singularity.v_perp.as_ref().map(|v| vec(v.iter())),
                allows_twist: l.singularity.allows_twist,
                failures: l
                    .failures
                    .iter()
                    .map(|f| FailureEntryReport::Measure(failure_report(f)))
                    .collect(),
                joint_parameter_singularity: None,
            })
            .collect(),
        manipulator: ControlReport {
            constraints: rows(&c.constraints),
            row_leg: c.row_leg.clone(),
            active: c.active.clone(),
            singular_values: vec(c.singular_values.iter()),
            rank: c.rank,
            controlled: c.controlled,
            jacobian: c.jacobian.as_ref().map(rows),
            allows_twist: p.allows_twist,
        },
        worst_single_failure_sigma_min: p.worst_single_failure_sigma_min,
        min_single_failure_relative_manipulability: p.min_single_failure_relative_manipulability,
        tolerant: Default::default(),
        leg_failures: None,
        surveys: Vec::new(),
    }
}

fn fixed<const M: usize>(what: &'static str, x: &[f64]) -> Result<SVector<f64, M>, RobotError> {
    if x.len() != M {
        return Err(RobotError::WrongLength {
            what,
            expected: M,
            got: x.len(),
        });
    }
    Ok(SVector::<f64, M>::from_column_slice(x))
}

/// One actuator of a [`StaticsReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActuatorReport {
    /// Leg, numbered from 1.
    pub leg: usize,
    /// Joint name.
    pub joint: String,
    /// Whether it is a cable (effort = tension).
    pub cable: bool,
    /// After the failures.
    pub state: ActuatorState,
    /// Effort (tension) bounds in force, if any (N, N m).
    pub limit: Option<EffortLimit>,
}

/// The statics at one pose ([`crate::statics::Statics`]), dimension-erased: wrenches
/// `[f; n]` at P in the base frame (N, N m), efforts in actuator order (legs in order,
/// joints in order; N, N m; cables: tensions).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StaticsReport {
    /// `full` / `partial` / `infeasible`, without bounds.
    pub verdict: WrenchVerdict,
    /// `W` held within every effort or tension bound.
    pub feasible: bool,
    /// One per actuator (see [`crate::statics::Statics::efforts`]).
    pub efforts: Vec<f64>,
    /// The wrench held.
    pub wrench: Vec<f64>,
    /// `W` minus the wrench held.
    pub dwrench: Vec<f64>,
    /// Per wrench component: held.
    pub recoverable: Vec<bool>,
    /// Largest scale of `W` held within the bounds, or null.
    pub scale: Option<f64>,
    /// `m x n_a` rows: column k = wrench per unit effort of actuator k (`-J^T` of eq. 1),
    /// null where eq. 1's `J` does not exist.
    pub wrench_map: Option<Vec<Vec<f64>>>,
    /// The actuators, same order as `efforts`.
    pub actuators: Vec<ActuatorReport>,
    /// Actuators at a bound in `efforts`, numbered from 1.
    pub at_limits: Vec<usize>,
    /// Intact minimum-norm efforts (no failure, no bounds).
    pub healthy_efforts: Vec<f64>,
    /// Dual of eq. 5: the wrench the failed actuators no longer supply (or null).
    pub lost_wrench: Option<Vec<f64>>,
    /// Dual of eq. 9: correctional efforts (or null).
    pub dtau_corr: Option<Vec<f64>>,
    /// Constraint rows `sum c_i` after the failures.
    pub constraint_rows: usize,
    /// Internal-force basis after the failures: one list of efforts per basis vector.
    pub internal_forces: Vec<Vec<f64>>,
    /// Wrench of each leg on the platform.
    pub leg_wrenches: Vec<Vec<f64>>,
    /// Signed distance of `W` to the boundary of the available wrench set (positive
    /// inside), or null ([`crate::statics::Statics::capacity_margin`]).
    pub capacity_margin: Option<f64>,
    /// Cables in wrench closure, or null unless every carrying actuator is a cable.
    pub wrench_closure: Option<bool>,
    /// With a wrench box ([`Robot::statics_set`]): the verdict for the whole set; absent
    /// otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrench_set: Option<WrenchSetReport>,
}

/// One single actuator failure of the statics survey ([`Robot::wrench_survey`],
/// `inspect --wrench`): what is left of holding `W`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WrenchFailureEntry {
    /// Leg, numbered from 1.
    pub leg: usize,
    /// The actuator's joint name (`broken`: the leg's first actuator, the leg is lost).
    pub joint: String,
    /// `free`, `jam` or `broken` ([`StaticMode`](crate::statics::StaticMode) without a value).
    pub mode: &'static str,
    /// `full` / `partial` / `infeasible`, without bounds.
    pub verdict: WrenchVerdict,
    /// `W` held within every effort or tension bound.
    pub feasible: bool,
    /// Largest scale of `W` held within the bounds, or null.
    pub scale: Option<f64>,
    /// Signed distance of `W` to the boundary of the available wrench set, or null.
    pub capacity_margin: Option<f64>,
}

/// The single-actuator-failure survey in statics at one pose for one required wrench
/// `W` (N, N m, at P in the base frame): the intact statics' verdict, feasibility and
/// scale, then every actuator `free` and `jam` and every leg `broken`, and per mode
/// whether `W` is still held within the bounds after every single failure of that mode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WrenchSurvey {
    /// The required wrench `W`.
    pub wrench: Vec<f64>,
    /// Intact verdict.
    pub verdict: WrenchVerdict,
    /// Intact: `W` held within the bounds.
    pub feasible: bool,
    /// Intact: the largest scale of `W` held within the bounds, or null.
    pub scale: Option<f64>,
    /// Every single failure, actuators in model order, modes `free`, `jam`, `broken`.
    pub failures: Vec<WrenchFailureEntry>,
    /// Per mode: every single failure of the mode leaves `W` held within the bounds.
    pub tolerant: std::collections::BTreeMap<&'static str, bool>,
    /// With a wrench box ([`Robot::wrench_survey_set`]): its half-widths; then every
    /// `feasible` means the whole set `W + box` is held, `scale` is the set's
    /// [`WrenchSetReport::box_scale`] and `verdict` that of its worst vertex.
    #[serde(rename = "box", skip_serializing_if = "Option::is_none")]
    pub wrench_box: Option<Vec<f64>>,
}

/// A wrench set's verdict ([`crate::statics::wrench_set()`]): `W0` plus a box.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WrenchSetReport {
    /// Box half-widths `b_k` (N, N m).
    pub r#box: Vec<f64>,
    /// Every vertex, hence the whole set, held within the bounds.
    pub feasible: bool,
    /// The centre `W0` held within the bounds.
    pub centre_feasible: bool,
    /// Number of distinct vertices evaluated.
    pub vertices: usize,
    /// The first vertex not held, or the one with the smallest scale.
    pub worst_vertex: WorstVertex,
    /// Largest `s >= 0` with `W0 + s box` held; null when unbounded or `W0` is not held.
    pub box_scale: Option<f64>,
}

/// The worst vertex of a wrench set.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorstVertex {
    /// Vertex index (bit k set: `+b_k`, over the components with `b_k > 0`).
    pub index: usize,
    /// The vertex wrench (N, N m).
    pub wrench: Vec<f64>,
    /// Its verdict without bounds.
    pub verdict: WrenchVerdict,
    /// Held within the bounds.
    pub feasible: bool,
    /// Largest scale of the vertex wrench held, or null.
    pub scale: Option<f64>,
}

/// The façade report of a statics survey.
fn survey_report<const M: usize>(
    m: &Manipulator<M>,
    wrench: &[f64],
    half_widths: Option<&[f64]>,
    s: &crate::statics::Survey,
) -> WrenchSurvey {
    let mut failures = Vec::new();
    let mut tolerant = std::collections::BTreeMap::new();
    for (sm, name) in s.modes.iter().zip(["free", "jam", "broken"]) {
        for e in &sm.entries {
            failures.push(WrenchFailureEntry {
                leg: e.failure.leg + 1,
                joint: m.legs()[e.failure.leg].joints[e.failure.joint].name.clone(),
                mode: name,
                verdict: e.held.verdict,
                feasible: e.held.feasible,
                scale: e.held.scale,
                capacity_margin: e.held.capacity_margin,
            });
        }
        tolerant.insert(name, sm.tolerant);
    }
    WrenchSurvey {
        wrench: wrench.to_vec(),
        verdict: s.base.verdict,
        feasible: s.base.feasible,
        scale: s.base.scale,
        failures,
        tolerant,
        wrench_box: half_widths.map(<[f64]>::to_vec),
    }
}

/// The generic bodies of the façade's methods, instantiated for `M` = 3 and 6.
impl Robot {
    fn statics_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        wrench: &[f64],
        failures: &[StaticFailure],
        options: &StaticsOptions,
    ) -> Result<StaticsReport, RobotError> {
        let w = fixed::<M>("wrench", wrench)?;
        let s = crate::statics::statics(m, config, &w, failures, options)?;
        let v = |x: &DVector<f64>| x.as_slice().to_vec();
        Ok(StaticsReport {
            verdict: s.verdict,
            feasible: s.feasible,
            efforts: v(&s.efforts),
            wrench: v(&s.wrench),
            dwrench: v(&s.dwrench),
            recoverable: s.recoverable.clone(),
            scale: s.scale,
            wrench_map: s.wrench_map.as_ref().map(rows),
            actuators: s
                .actuators
                .iter()
                .map(|a| ActuatorReport {
                    leg: a.leg + 1,
                    joint: m.legs()[a.leg].joints[a.joint].name.clone(),
                    cable: a.cable,
                    state: a.state,
                    limit: a.limit,
                })
                .collect(),
            at_limits: s.at_limits.iter().map(|k| k + 1).collect(),
            healthy_efforts: v(&s.healthy_efforts),
            lost_wrench: s.lost_wrench.as_ref().map(v),
            dtau_corr: s.dtau_corr.as_ref().map(v),
            constraint_rows: s.constraint_rows,
            internal_forces: s
                .internal_forces
                .column_iter()
                .map(|c| c.iter().copied().collect())
                .collect(),
            leg_wrenches: s.leg_wrenches.iter().map(v).collect(),
            capacity_margin: s.capacity_margin,
            wrench_closure: s.wrench_closure,
            wrench_set: None,
        })
    }

    fn wrench_set_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        wrench: &[f64],
        half_widths: &[f64],
        failures: &[StaticFailure],
        options: &StaticsOptions,
    ) -> Result<WrenchSetReport, RobotError> {
        let set = crate::statics::WrenchSet::new(
            fixed::<M>("wrench", wrench)?,
            fixed::<M>("wrench box", half_widths)?,
            Vec::new(),
        )?;
        let r = crate::statics::wrench_set(m, config, &set, failures, options)?;
        Ok(WrenchSetReport {
            r#box: half_widths.to_vec(),
            feasible: r.feasible,
            centre_feasible: r.centre_feasible,
            vertices: r.vertices,
            worst_vertex: WorstVertex {
                index: r.worst_vertex.index,
                wrench: r.worst_vertex.wrench,
                verdict: r.worst_vertex.verdict,
                feasible: r.worst_vertex.feasible,
                scale: r.worst_vertex.scale,
            },
            box_scale: r.box_scale,
        })
    }

    fn wrench_survey_set_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        wrench: &[f64],
        half_widths: &[f64],
        options: &StaticsOptions,
    ) -> Result<WrenchSurvey, RobotError> {
        use crate::statics::StaticMode;
        let set = crate::statics::WrenchSet::new(
            fixed::<M>("wrench", wrench)?,
            fixed::<M>("wrench box", half_widths)?,
            Vec::new(),
        )?;
        let modes = [StaticMode::Free, StaticMode::Jam, StaticMode::Broken];
        let s = crate::statics::survey_set(m, config, &set, &[], &modes, options)?;
        Ok(survey_report(m, wrench, Some(half_widths), &s))
    }

    fn wrench_survey_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        wrench: &[f64],
        options: &StaticsOptions,
    ) -> Result<WrenchSurvey, RobotError> {
        use crate::statics::StaticMode;
        let w = fixed::<M>("wrench", wrench)?;
        let modes = [StaticMode::Free, StaticMode::Jam, StaticMode::Broken];
        let s = crate::statics::survey(m, config, &w, &[], &modes, options, true)?;
        Ok(survey_report(m, wrench, None, &s))
    }

    fn recover_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        twist: &[f64],
        failures: &[(usize, Vec<JointFailure>)],
        options: &RecoverOptions,
    ) -> Result<RecoveryReport, RobotError> {
        let v = fixed::<M>("twist", twist)?;
        let opts = RecoveryOptions {
            weights: options.weights.clone(),
            lambda: options.lambda.clone(),
            ..m.recovery_options()
        };
        let r = m.recover(config, &v, failures, &opts)?;
        let mut legs = Vec::with_capacity(r.legs.len());
        for ((l, lr), (_, fs)) in r.legs.iter().zip(failures) {
            let q = config.q.get(*l).ok_or(RobotError::NoSuchLeg {
                leg: *l,
                legs: config.q.len(),
            })?;
            let mut rep = leg_report(*l, q, lr);
            if let Some(lims) = &options.limits {
                let lim = lims.get(*l).ok_or(RobotError::WrongLength {
                    what: "velocity limits (one list per leg)",
                    expected: m.legs().len(),
                    got: lims.len(),
                })?;
                let c = recover_limited(&lr.jacobian, &v, &lr.q_dot, fs, lim, &opts)
                    .map_err(|source| RobotError::Limits { leg: *l, source })?;
                rep.limited = Some(comparison_report(&c));
            }
            rep.joint_parameter_singularity = joint_parameter_m(m, *l, q.as_slice())?;
            legs.push(rep);
        }
        Ok(RecoveryReport {
            verdict: r.verdict,
            legs,
        })
    }

    fn inspect_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        twist: Option<&[f64]>,
        k: usize,
        modes: &[ModeFamily],
    ) -> Result<InspectionReport, RobotError> {
        let v = twist.map(|t| fixed::<M>("twist", t)).transpose()?;
        let p = crate::singularity::inspect(m, config, v.as_ref(), k)?;
        let mut rep = inspection_report(config, &p);
        for l in &mut rep.legs {
            if let Some(q) = config.q.get(l.leg - 1) {
                l.joint_parameter_singularity = joint_parameter_m(m, l.leg - 1, q.as_slice())?;
            }
        }
        let surveys = survey(m, config, v.as_ref(), modes, k)?;
        for s in &surveys {
            rep.tolerant.insert(s.family.as_str().into(), s.tolerant);
            rep.surveys.push(SurveySummary {
                mode: s.family,
                n_full_single: s.n_full_single,
                n_single: s.entries.iter().filter(|e| e.failures.len() == 1).count(),
                tolerant: s.tolerant,
                not_full: s
                    .entries
                    .iter()
                    .filter(|e| e.failures.len() == 1 && e.verdict != PlatformVerdict::Full)
                    .map(|e| (e.failures[0], e.verdict))
                    .collect(),
            });
            match s.family {
                ModeFamily::Jam => {
                    // The jam survey visits the sets of `inspect` in the same order
                    // (legs in order, then `failure_sets`).
                    for (i, l) in rep.legs.iter_mut().enumerate() {
                        let mine = s.entries.iter().filter(|e| e.failures[0].leg == i);
                        for (entry, e) in l.failures.iter_mut().zip(mine) {
                            if let FailureEntryReport::Measure(f) = entry {
                                f.mode = Some(ModeFamily::Jam);
                                f.platform_verdict = Some(e.verdict);
                            }
                        }
                    }
                }
                ModeFamily::Free => {
                    for (i, l) in rep.legs.iter_mut().enumerate() {
                        for e in s.entries.iter().filter(|e| e.failures[0].leg == i) {
                            l.failures
                                .push(FailureEntryReport::Platform(PlatformFailureReport {
                                    joints: Some(e.failures.iter().map(|f| f.joint + 1).collect()),
                                    legs: None,
                                    mode: ModeFamily::Free,
                                    platform_verdict: e.verdict,
                                    constraint_rank: e.constraint_rank,
                                }));
                        }
                    }
                }
                ModeFamily::Broken => {
                    rep.leg_failures = Some(
                        s.entries
                            .iter()
                            .map(|e| PlatformFailureReport {
                                joints: None,
                                legs: Some(e.failures.iter().map(|f| f.leg + 1).collect()),
                                mode: ModeFamily::Broken,
                                platform_verdict: e.verdict,
                                constraint_rank: e.constraint_rank,
                            })
                            .collect(),
                    );
                }
            }
        }
        Ok(rep)
    }

    fn platform_m<const M: usize>(
        m: &Manipulator<M>,
        config: &Configuration,
        twist: &[f64],
        failures: &[Failure],
        task_weights: Option<&[f64]>,
    ) -> Result<PlatformReport, RobotError> {
        let v: Twist<M> = fixed::<M>("twist", twist)?;
        let opts = PlatformOptions {
            task_weights: task_weights.map(<[f64]>::to_vec),
            tolerances: m.recovery_options().tolerances,
        };
        let healthy = analyse(m, config, &v, &[], &opts)?;
        let a = analyse(m, config, &v, failures, &opts)?;
        Ok(PlatformReport::from_analysis(
            &a,
            healthy.control.controlled,
        ))
    }
}

fn joint_parameter_m<const M: usize>(
    m: &Manipulator<M>,
    leg: usize,
    q: &[f64],
) -> Result<Option<JointParameterReport>, RobotError> {
    let l = m.legs().get(leg).ok_or(RobotError::NoSuchLeg {
        leg,
        legs: m.legs().len(),
    })?;
    let groups = joint_parameter_singularities(l, q, &m.tolerances)?;
    if groups.is_empty() {
        return Ok(None);
    }
    Ok(Some(JointParameterReport {
        groups: groups
            .into_iter()
            .map(|g| JointGroupReport {
                joints: g.joints,
                measure: g.measure,
                singular: g.singular,
            })
            .collect(),
        leg_sigma_min: leg_sigma_min::<M>(l, q)?,
    }))
}

/// Dispatches once on the task dimension: `$m` is a `&Manipulator<3>` or `&Manipulator<6>`.
macro_rules! dispatch {
    ($self:expr, $m:ident => $body:expr) => {
        match &$self.model.manipulator {
            AnyManipulator::Planar($m) => $body,
            AnyManipulator::Spatial($m) => $body,
        }
    };
}

impl Robot {
    /// Loads a built-in model by name, or else a model file by path ([`crate::model::load`]).
    pub fn load(name_or_path: &str) -> Result<Robot, RobotError> {
        Ok(Robot {
            model: crate::model::load(name_or_path)?,
        })
    }

    /// Wraps a model already loaded or parsed.
    pub fn from_model(model: Model) -> Robot {
        Robot { model }
    }

    /// The model underneath.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Runs dimension-generic code on the manipulator (see [`ManipulatorVisitor`]).
    pub fn visit<V: ManipulatorVisitor>(&self, v: V) -> V::Output {
        dispatch!(self, m => v.visit(m))
    }

    /// The const-generic core of a planar model, `None` for a spatial one.
    pub fn as_planar(&self) -> Option<&Manipulator<3>> {
        match &self.model.manipulator {
            AnyManipulator::Planar(m) => Some(m),
            AnyManipulator::Spatial(_) => None,
        }
    }

    /// The const-generic core of a spatial model, `None` for a planar one.
    pub fn as_spatial(&self) -> Option<&Manipulator<6>> {
        match &self.model.manipulator {
            AnyManipulator::Spatial(m) => Some(m),
            AnyManipulator::Planar(_) => None,
        }
    }

    /// Task dimension: 3 (planar) or 6 (spatial); the length of poses and twists.
    pub fn dimension(&self) -> usize {
        self.model.dimension()
    }

    /// Model name.
    pub fn name(&self) -> &str {
        self.model.name()
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        self.model.description()
    }

    /// `builtin:NAME` or the model file's path.
    pub fn source(&self) -> &str {
        &self.model.source
    }

    /// The legs, in model order (joints, kinds, limits, redundancy).
    pub fn legs(&self) -> &[Leg] {
        self.model.legs()
    }

    /// Tolerances of every rank, verdict and inverse-kinematics decision.
    pub fn tolerances(&self) -> Tolerances {
        dispatch!(self, m => m.tolerances)
    }

    /// The model's home pose as task coordinates (m, rad), if it has one.
    pub fn home_pose(&self) -> Option<Vec<f64>> {
        let pose = self.model.home_pose.as_ref()?;
        Some(match &self.model.manipulator {
            AnyManipulator::Planar(_) => coords_from_pose::<3>(pose).as_slice().to_vec(),
            AnyManipulator::Spatial(_) => coords_from_pose::<6>(pose).as_slice().to_vec(),
        })
    }

    /// Inverse kinematics of every leg at the pose given as task coordinates (m, rad);
    /// redundant joints take the values in `fixed`, their home values otherwise
    /// ([`Manipulator::inverse_kinematics`]).
    pub fn inverse_kinematics(
        &self,
        pose: &[f64],
        fixed_joints: &[JointValue],
    ) -> Result<Configuration, RobotError> {
        dispatch!(self, m => {
            let p = m.pose(&fixed("pose", pose)?);
            Ok(m.inverse_kinematics(&p, fixed_joints, None)?)
        })
    }

    /// Inverse kinematics at the model's home pose, `None` without one.
    pub fn home_configuration(&self) -> Option<Result<Configuration, RobotError>> {
        let pose = self.model.home_pose.as_ref()?;
        Some(dispatch!(self, m => m.inverse_kinematics(pose, &[], None).map_err(RobotError::from)))
    }

    /// Leg Jacobian `J` of leg `leg` (from 0) at the configuration (eq. 3), as a
    /// `dimension() x joints` matrix.
    pub fn leg_jacobian(
        &self,
        config: &Configuration,
        leg: usize,
    ) -> Result<DMatrix<f64>, RobotError> {
        let no_leg = RobotError::NoSuchLeg {
            leg,
            legs: self.legs().len(),
        };
        dispatch!(self, m => {
            let j = m.leg_jacobian(config, leg).ok_or(no_leg)?;
            Ok(crate::recovery::to_dmatrix(&j))
        })
    }

    /// Smallest singular value of leg `leg` (from 0) with ideal spherical joints at joint
    /// values `q` (sec. 3.2, `crate::spherical`).
    pub fn leg_sigma_min(&self, leg: usize, q: &[f64]) -> Result<f64, RobotError> {
        let l = self.legs().get(leg).ok_or(RobotError::NoSuchLeg {
            leg,
            legs: self.legs().len(),
        })?;
        Ok(match self.dimension() {
            3 => leg_sigma_min::<3>(l, q)?,
            _ => leg_sigma_min::<6>(l, q)?,
        })
    }

    /// Joint-parameter singularity of leg `leg`'s U/S groups at joint values `q`, `None`
    /// for a leg without such groups.
    pub fn joint_parameter(
        &self,
        leg: usize,
        q: &[f64],
    ) -> Result<Option<JointParameterReport>, RobotError> {
        dispatch!(self, m => joint_parameter_m(m, leg, q))
    }

    /// Sec. 3.1 on every failed leg at the configuration: `twist` is the required `V`
    /// (m/s, rad/s), `failures` holds (leg from 0, its failed joints); with
    /// `options.limits`, the limited recoveries of sec. 3.1.3 too.
    pub fn recover(
        &self,
        config: &Configuration,
        twist: &[f64],
        failures: &[(usize, Vec<JointFailure>)],
        options: &RecoverOptions,
    ) -> Result<RecoveryReport, RobotError> {
        dispatch!(self, m => Self::recover_m(m, config, twist, failures, options))
    }

    /// The single-actuator-failure survey in statics ([`WrenchSurvey`]): [`Robot::statics`]
    /// intact, then after each actuator `free` and `jam` (in model order) and each leg
    /// `broken` (legs with an actuator), with the same `options` (weights, effort limits).
    pub fn wrench_survey(
        &self,
        config: &Configuration,
        wrench: &[f64],
        options: &StaticsOptions,
    ) -> Result<WrenchSurvey, RobotError> {
        dispatch!(self, m => Self::wrench_survey_m(m, config, wrench, options))
    }

    /// [`Robot::wrench_survey`] for the wrench set `wrench + box(half_widths)`
    /// ([`crate::statics::survey_set()`]): each entry says whether the whole set is held.
    pub fn wrench_survey_set(
        &self,
        config: &Configuration,
        wrench: &[f64],
        half_widths: &[f64],
        options: &StaticsOptions,
    ) -> Result<WrenchSurvey, RobotError> {
        dispatch!(self, m => Self::wrench_survey_set_m(m, config, wrench, half_widths, options))
    }

    /// [`Robot::statics`] for `wrench`, plus (with `half_widths`, one `b_k >= 0` per
    /// wrench component, N and N m) the verdict for the wrench set `wrench + box`
    /// ([`crate::statics::wrench_set()`]) in [`StaticsReport::wrench_set`].
    pub fn statics_set(
        &self,
        config: &Configuration,
        wrench: &[f64],
        half_widths: Option<&[f64]>,
        failures: &[StaticFailure],
        options: &StaticsOptions,
    ) -> Result<StaticsReport, RobotError> {
        let mut r = self.statics(config, wrench, failures, options)?;
        if let Some(b) = half_widths {
            r.wrench_set = Some(
                dispatch!(self, m => Self::wrench_set_m(m, config, wrench, b, failures, options))?,
            );
        }
        Ok(r)
    }

    /// Statics at the configuration ([`crate::statics`]): `wrench` is the required
    /// platform wrench `W` at P in the base frame (N, N m; a payload `L` is held by
    /// `W = -L`), `failures` the static failures (leg, joint from 0).
    pub fn statics(
        &self,
        config: &Configuration,
        wrench: &[f64],
        failures: &[StaticFailure],
        options: &StaticsOptions,
    ) -> Result<StaticsReport, RobotError> {
        dispatch!(self, m => Self::statics_m(m, config, wrench, failures, options))
    }

    /// Sec. 3.2-3.3 at the configuration: every leg's singularity analysis, the measures
    /// of every failure set of up to `k` joints, the control analysis of note 4 and, with
    /// a twist (m/s, rad/s), whether the platform may have it.
    ///
    /// Also surveys every jam of up to `k` joints at platform level (`mode` and
    /// `platform_verdict` on each failure entry, `tolerant["jam"]`): `inspect_modes` with
    /// `[ModeFamily::Jam]`.
    pub fn inspect(
        &self,
        config: &Configuration,
        twist: Option<&[f64]>,
        k: usize,
    ) -> Result<InspectionReport, RobotError> {
        self.inspect_modes(config, twist, k, &[ModeFamily::Jam])
    }

    /// [`Robot::inspect`] with the platform-level survey of each failure mode in `modes`
    /// (sec. 2; [`crate::platform::survey`]): every set of up to `k` jammed or freed
    /// joints of one leg and of up to `k` broken legs (never all), with its platform
    /// verdict for the twist, or for every twist without one; `tolerant[mode]` tells
    /// whether every single failure of the mode leaves the platform controlled with the
    /// twist achievable.
    pub fn inspect_modes(
        &self,
        config: &Configuration,
        twist: Option<&[f64]>,
        k: usize,
        modes: &[ModeFamily],
    ) -> Result<InspectionReport, RobotError> {
        dispatch!(self, m => Self::inspect_m(m, config, twist, k, modes))
    }

    /// The platform-level analysis after any failure set (sec. 2; note 4 of
    /// `paper-values.md`; [`crate::platform::analyse`]): control (rank of the stacked
    /// `N_i^T` of the uncommanded columns of every surviving leg), reach (the achievable
    /// twist `V*` closest to the required `twist`, m/s and rad/s at P in the base frame;
    /// with `task_weights`, one positive weight per twist component, in the metric
    /// `(V* - V)^T W_t (V* - V)`), every surviving leg's joint rates for `V*` (eq. 24 with
    /// the fixed joints held) and the redundancy. `failures` may hold every mode
    /// (`jam`, `vel:V`, `free`, `broken`; `scale:K` runs at `K` times the eq. 24 rate).
    pub fn platform(
        &self,
        config: &Configuration,
        twist: &[f64],
        failures: &[Failure],
        task_weights: Option<&[f64]>,
    ) -> Result<PlatformReport, RobotError> {
        dispatch!(self, m => Self::platform_m(m, config, twist, failures, task_weights))
    }
}
