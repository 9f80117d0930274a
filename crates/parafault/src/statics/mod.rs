//! Statics of a manipulator at a pose: the force dual of the motion recovery, after the
//! methodology of the paper's ref. \[13\] that sec. 1 builds on ("because of the duality
//! between the force/moment and motion").
//!
//! # Frames, units, signs
//!
//! A wrench `w = [f; n]` is taken at the platform point P in the base frame, dual to the
//! twist `V = [v; w]` of eq. 3 under the power pairing `w . V` (planar `[fx, fy, mz]` in
//! N, N, N m; spatial `[fx, fy, fz, nx, ny, nz]`). `W` is the wrench **the legs exert on
//! the platform**; a payload wrench `L` (gravity, a tool force) is held by `W = -L`.
//! Efforts are N for prismatic joints and N m for revolute ones, positive along the
//! joint axis (the direction of positive joint velocity). A cable pulls: its effort is
//! reported as the tension `t = -tau >= 0` (see [`crate::joint::Joint::cable`]).
//!
//! # Derivation
//!
//! Leg i with Jacobian `J_i` (eq. 3, columns = joint screws at P) exerts a wrench `w_i`
//! on the platform. Massless legs in equilibrium give, by virtual work over every motion
//! `q_dot_i` of the leg, `tau_i . q_dot_i = w_i . J_i q_dot_i`, i.e.
//!
//! `tau_i = J_i^T w_i` (joint efforts),  `sum_i w_i = W` (platform equilibrium).
//!
//! A joint that carries no effort (passive, or an actuator gone `free`) forces
//! `J_i,u^T w_i = 0`: `w_i = N_i mu_i` with `N_i` an orthonormal basis of the left null
//! space of the leg's zero-effort columns `J_i,u` — the leg's transmittable wrench space.
//! It is the same `N_i` as the control analysis of note 4 (`Manipulator::control`) and
//! of the platform-level failure analysis (uncommanded joints = passive + free), so the
//! two can be unified; it is computed here from the leg Jacobians. Stacking
//! `E = [N_1 ... N_n]` (`m x sum c_i`, `c_i` = constraint rows of leg i) and
//! `x = [mu_1; ...; mu_n]`, equilibrium is `E x = W` and each joint's effort is
//! `tau_k = g_k x` with `g_k = J_i,k^T N_i` in leg i's block.
//!
//! * With no failure and non-redundant actuation (`sum c_i = n_a = m`), `x` is unique and
//!   the efforts equal `-J^-T W` with `J` the Jacobian of eq. 1 (`q_dot_a = -J V`, so
//!   `tau . q_dot_a = W . V` gives `W = -J^T tau`). [`Statics::wrench_map`] is `-J^T`:
//!   column k = the platform wrench per unit effort of actuator k.
//! * Redundant actuation (Fig. 2(c)): `sum c_i > m`; the null space of `E` is the
//!   internal-force space (dimension `sum c_i - m` at a regular pose), efforts that load
//!   the structure without moving the platform. The efforts reported are the minimum
//!   weighted norm `sum_k tau_k^2 / w_k` over the healthy actuators (weights as the `W`
//!   of eq. 12: a larger weight lets an actuator carry more).
//! * `W` is held fully when `E x = W` has a solution with the stuck efforts (`effort:T`)
//!   met; otherwise the closest wrench `W*` (least squares, the dual of `V*`) is held and
//!   `dW = W - W*` is lost, flagged per component (`full`/`partial`). Stuck efforts that
//!   no equilibrium can balance make the case `infeasible` (the platform is pushed along
//!   a motion nothing resists).
//!
//! # Failures ([`StaticMode`])
//!
//! `free`: effort 0, the joint joins `J_i,u` (its leg's `N_i` shrinks). `effort:T`: a row
//! `g_k x = T`. `jam`: the joint is locked and carries any load as structure (no row, no
//! bound; its load is reported in its effort slot), except that a jammed cable still
//! only pulls (its tension stays >= 0, without upper bound). `broken`: the leg transmits nothing
//! (`c_i = 0`). Where the intact design has the wrench map `H = -J^T`, the dual of eq.
//! 4-9 is reported too: the lost wrench `dW_f = H (tau_h - tau_f)` (`tau_h` the intact
//! efforts, `tau_f` with the failed entries at 0 / T; a jam holds `tau_h`), and the
//! correctional efforts `dtau_corr = H_h^# dW_f` of the actuators that still carry load
//! (eq. 9 with the weighted inverse of eq. 12), recovered wrench
//! `W_r = H (tau_h - ...) + H_h dtau_corr`. `tau_h + dtau_corr` is the smallest change
//! of the intact distribution; [`Statics::efforts`] is the smallest distribution; both
//! hold the same wrench.
//!
//! **Kinematically redundant legs (3-PRPR).** A leg with more joints than `m` has a
//! self-motion `J_i q_dot_s = 0`; equilibrium of the leg needs `tau_i . q_dot_s = 0`,
//! which `tau_i = J_i^T w_i` states. When its rail actuator `d_i` goes free, `J_i,u`
//! gains the rail column and at a regular pose `N_i` becomes empty: nothing holds the
//! self-motion, the leg carries no wrench at all (`c_i = 0`), and the other two legs (one
//! row each) cannot hold a general `W`: unlike the motion case, where the healthy `l_i`
//! of the same leg recovers the twist (Table 1), the free rail costs the leg its load.
//!
//! # Bounds
//!
//! With effort limits (`effort_limit` in a model, a cable's `tension`, or
//! [`StaticsOptions::limits`]) feasibility is a QP (minimum norm within bounds) and the
//! largest holdable scale `s` of `W` an LP (`max s: E x = s W, stuck efforts met, bounds`),
//! both solved by clarabel ([`SOLVER_TOLERANCE`]); when `W` is held only in part, the
//! scale is that of the closest wrench `W*`. The actuators within [`LIMIT_SLACK`] of a
//! bound in the reported efforts (the bounded optimum when feasible, the largest scale
//! when not) are the ones at their limits.

mod conic;
mod failure;
pub mod survey;
pub mod wrench_set;

pub use conic::SOLVER_TOLERANCE;
pub use failure::{ModeError, StaticFailure, StaticMode};
pub use survey::{single_failures, survey, survey_set, Held, Survey, SurveyEntry, SurveyMode};
pub use wrench_set::{wrench_set, VertexResult, WrenchSet, WrenchSetResult};

use nalgebra::{DMatrix, DVector, SVector};
use serde::Serialize;
use thiserror::Error;

use crate::joint::EffortLimit;
use crate::linalg::{left_null_space, pinv, weighted_pinv, LinalgError, Tolerances};
use crate::manipulator::{Configuration, Manipulator};
use conic::Outcome;

/// Relative slack of the "at its limit" test: an effort within
/// `LIMIT_SLACK * max(1, |bound|)` of a bound counts as at it (interior-point solutions
/// approach active bounds to about [`SOLVER_TOLERANCE`]).
pub const LIMIT_SLACK: f64 = 1e-6;

/// Errors of the statics.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum StaticsError {
    /// A failure names a leg that does not exist.
    #[error("leg {leg} does not exist (the model has {legs} legs)")]
    NoSuchLeg {
        /// Leg, from 1.
        leg: usize,
        /// Number of legs.
        legs: usize,
    },
    /// A failure or limit names a joint that does not exist.
    #[error("joint {joint} does not exist on leg {leg} (it has {joints} joints)")]
    NoSuchJoint {
        /// Leg, from 1.
        leg: usize,
        /// Joint, from 1.
        joint: usize,
        /// Joints of the leg.
        joints: usize,
    },
    /// The same joint failed twice.
    #[error("joint {joint} of leg {leg} is failed twice")]
    Duplicate {
        /// Leg, from 1.
        leg: usize,
        /// Joint, from 1.
        joint: usize,
    },
    /// `free`, `effort:T` or an effort limit on a joint without an actuator.
    #[error("joint '{name}' of leg {leg} is passive: only an actuator can go free, be stuck at an effort or have an effort limit (jam or break it instead)")]
    Passive {
        /// Leg, from 1.
        leg: usize,
        /// Joint name.
        name: String,
    },
    /// Weights of the wrong length or not positive.
    #[error("weights: need {expected} positive finite values (one per actuator), got {got}")]
    BadWeights {
        /// Number of actuators.
        expected: usize,
        /// Number given.
        got: usize,
    },
    /// An effort limit with `min > max` or a NaN.
    #[error("effort limit of joint '{name}' of leg {leg}: need min <= max, got [{min}, {max}]")]
    BadLimit {
        /// Leg, from 1.
        leg: usize,
        /// Joint name.
        name: String,
        /// Lower bound given.
        min: f64,
        /// Upper bound given.
        max: f64,
    },
    /// A wrench or stuck effort was NaN or infinite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// What held it.
        what: &'static str,
    },
    /// A wrench-box half-width negative or not finite.
    #[error("wrench box: component {component} must be a finite value >= 0, got {value}")]
    BadBox {
        /// Component, from 0.
        component: usize,
        /// Value given.
        value: f64,
    },
    /// The linear algebra failed (non-finite joint values).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// clarabel stopped without an answer.
    #[error("the conic solver stopped without an answer: {0}")]
    Solver(String),
}

/// What an actuator does after the failures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ActuatorState {
    /// Healthy: its effort is chosen.
    Healthy,
    /// Back-drivable: effort 0.
    Free,
    /// Stuck at an effort.
    Stuck,
    /// Locked: carries any load as structure.
    Jammed,
    /// On a broken leg: carries nothing.
    Broken,
}

/// An actuator (active joint), in model order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Actuator {
    /// Leg, from 0.
    pub leg: usize,
    /// Joint within the leg, from 0.
    pub joint: usize,
    /// Whether it is a cable (its effort is a tension).
    pub cable: bool,
    /// After the failures.
    pub state: ActuatorState,
    /// Effort limit in force (N, N m; a cable's tension bounds), if any.
    pub limit: Option<EffortLimit>,
}

/// Whether the wrench is held.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WrenchVerdict {
    /// `W` is held (`dW = 0`).
    Full,
    /// Only the closest wrench `W*` is held; `dW != 0`.
    Partial,
    /// No equilibrium: stuck efforts that nothing balances.
    Infeasible,
}

/// Options of [`statics`].
#[derive(Clone, Debug, PartialEq)]
pub struct StaticsOptions {
    /// Actuator weights, one per actuator in model order (`> 0`): the efforts minimise
    /// `sum tau_k^2 / w_k`. `None`: all 1.
    pub weights: Option<Vec<f64>>,
    /// Effort limits (leg, joint from 0, bounds in N / N m; tension for a cable) that
    /// override the model's.
    pub limits: Vec<(usize, usize, EffortLimit)>,
    /// Whether the model's `effort_limit`s (and cable tensions) apply.
    pub model_limits: bool,
}

impl Default for StaticsOptions {
    fn default() -> Self {
        StaticsOptions {
            weights: None,
            limits: Vec::new(),
            model_limits: true,
        }
    }
}

/// The statics at one pose for one required wrench and failure set.
#[derive(Clone, Debug, PartialEq)]
pub struct Statics {
    /// The actuators, model order (leg order, joint order).
    pub actuators: Vec<Actuator>,
    /// Actuator efforts (N, N m; cables: tensions), one per actuator: healthy ones chosen
    /// (minimum weighted norm; within the bounds when [`Statics::feasible`]; at the
    /// largest scale when not), free 0, stuck T, jammed the load they carry, broken 0.
    pub efforts: DVector<f64>,
    /// The wrench held (N, N m; at P, base frame): `W*` without bounds; with bounds `W`
    /// when feasible, else `s W` (`s W*`) at the largest scale `s` (or `W*` when no
    /// scale is held).
    pub wrench: DVector<f64>,
    /// `W` minus the wrench held.
    pub dwrench: DVector<f64>,
    /// Per wrench component: held (`dwrench` component zero).
    pub recoverable: Vec<bool>,
    /// Without bounds: `full` when `W` is held, `partial` when only `W*` is,
    /// `infeasible` when the stuck efforts admit no equilibrium. Bounds do not change it
    /// (see `feasible`).
    pub verdict: WrenchVerdict,
    /// `W` held within every effort or tension bound (without bounds: `verdict == Full`).
    pub feasible: bool,
    /// Largest `s >= 0` with `s W` (`s W*` for a partial verdict) held within the
    /// bounds; `None` without bounds, when no bound limits it or when no `s >= 0` is held.
    pub scale: Option<f64>,
    /// Actuators (indices into `actuators`) at a bound in `efforts` (the bounded optimum
    /// when feasible, the largest scale when not).
    pub at_limits: Vec<usize>,
    /// The intact design's wrench map `-J^T` (m x n_a, column k = wrench per unit effort of
    /// actuator k; per unit tension for a cable), where eq. 1's `J` exists.
    pub wrench_map: Option<DMatrix<f64>>,
    /// Intact minimum-norm efforts for `W` (or its closest held wrench), no bounds.
    pub healthy_efforts: DVector<f64>,
    /// Dual of eq. 5: the wrench the failed actuators no longer supply (with the wrench map).
    pub lost_wrench: Option<DVector<f64>>,
    /// Dual of eq. 9: correctional efforts of the actuators still carrying load (zero for
    /// the failed ones; with the wrench map).
    pub dtau_corr: Option<DVector<f64>>,
    /// Internal-force space of the design after the failures: efforts (n_a x d, columns
    /// orthonormal in `x`) that load the structure and leave the platform wrench 0.
    pub internal_forces: DMatrix<f64>,
    /// Constraint rows `sum c_i` after the failures.
    pub constraint_rows: usize,
    /// Wrench of each leg on the platform (zero for a broken leg).
    pub leg_wrenches: Vec<DVector<f64>>,
    /// Capacity margin (N, N m mixed, Euclidean): signed distance from `W` to the boundary
    /// of the available wrench set `{H e : e within bounds}` of the actuators still
    /// carrying load (positive inside: `W` feasible with that much to spare), by the
    /// hyperplane-shifting method (Gouttefarde and Krut, 2010) over the facets of that
    /// zonotope. `None` without the wrench map, when a carrying actuator is unbounded or
    /// jammed, or when the set is flat (rank below m).
    pub capacity_margin: Option<f64>,
    /// Whether the cables still carrying load are in wrench closure (their wrench-map
    /// columns span the wrench space positively: rank m and a strictly positive tension
    /// vector in the null space), by an LP. `None` unless every carrying actuator is a
    /// cable and the wrench map exists.
    pub wrench_closure: Option<bool>,
    /// Efforts `tau_i = J_i^T w_i` of every joint of every leg (axis convention, not
    /// tensions; zero on passive and free joints).
    pub joint_efforts: Vec<DVector<f64>>,
}

/// The joints' roles and the matrices `E`, `g` of one design (a failure set).
struct Design {
    /// `E = [N_1 .. N_n]`, m x c.
    e: DMatrix<f64>,
    /// `g_k` of every joint (rows, leg-major), L x c.
    g: DMatrix<f64>,
    /// Row of `g` where each leg starts.
    offset: Vec<usize>,
    /// Leg blocks: (leg, first column, c_i).
    blocks: Vec<(usize, usize, usize)>,
}

/// Builds `E` and `g` with the zero-effort joints `zero(leg, joint)` and broken legs.
fn design<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    zero: &dyn Fn(usize, usize) -> bool,
    broken: &[bool],
    tol: &Tolerances,
) -> Result<Design, LinalgError> {
    let mut ns = Vec::new();
    let mut offset = Vec::new();
    let mut total = 0;
    for (i, leg) in m.legs().iter().enumerate() {
        offset.push(total);
        total += leg.len();
        if broken[i] {
            ns.push(DMatrix::zeros(M, 0));
            continue;
        }
        let j = m
            .leg_jacobian(config, i)
            .map(|j| crate::recovery::to_dmatrix(&j))
            .unwrap_or_else(|| DMatrix::zeros(M, leg.len()));
        let u: Vec<usize> = (0..leg.len()).filter(|&k| zero(i, k)).collect();
        let ju = DMatrix::from_fn(M, u.len(), |r, c| j[(r, u[c])]);
        ns.push(left_null_space(&ju, tol)?);
    }
    let c: usize = ns.iter().map(|n| n.ncols()).sum();
    let mut e = DMatrix::zeros(M, c);
    let mut g = DMatrix::zeros(total, c);
    let mut blocks = Vec::new();
    let mut c0 = 0;
    for (i, (leg, n)) in m.legs().iter().zip(&ns).enumerate() {
        let ci = n.ncols();
        blocks.push((i, c0, ci));
        if ci == 0 {
            continue;
        }
        e.view_mut((0, c0), (M, ci)).copy_from(n);
        if let Some(j) = m.leg_jacobian(config, i) {
            let j = crate::recovery::to_dmatrix(&j);
            let gi = j.transpose() * n;
            g.view_mut((offset[i], c0), (leg.len(), ci)).copy_from(&gi);
        }
        c0 += ci;
    }
    Ok(Design {
        e,
        g,
        offset,
        blocks,
    })
}

/// Null-space basis of `a` (n columns): `n x d` with `a Z = 0`.
fn null_space(a: &DMatrix<f64>, tol: &Tolerances) -> Result<DMatrix<f64>, LinalgError> {
    let n = a.ncols();
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    if a.nrows() == 0 {
        return Ok(DMatrix::identity(n, n));
    }
    left_null_space(&a.transpose(), tol)
}

/// Rows of `g` at the given indices.
fn rows(g: &DMatrix<f64>, idx: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(idx.len(), g.ncols(), |r, c| g[(idx[r], c)])
}

/// The unbounded solution: closest held wrench, then minimum weighted-norm efforts.
struct Hold {
    x: DVector<f64>,
    held: DVector<f64>,
    consistent: bool,
}

fn hold(
    e: &DMatrix<f64>,
    g_fix: &DMatrix<f64>,
    t_fix: &DVector<f64>,
    g_h: &DMatrix<f64>,
    w_h: &[f64],
    w: &DVector<f64>,
    tol: &Tolerances,
) -> Result<Hold, LinalgError> {
    let c = e.ncols();
    let m = e.nrows();
    if c == 0 {
        let consistent = t_fix.iter().all(|t| tol.is_zero(*t, 0.0));
        return Ok(Hold {
            x: DVector::zeros(0),
            held: DVector::zeros(m),
            consistent,
        });
    }
    // Stuck efforts first: x = x_T + Z_T y.
    let (x_t, z_t, consistent) = if g_fix.nrows() == 0 {
        (DVector::zeros(c), DMatrix::identity(c, c), true)
    } else {
        let x_t = pinv(g_fix, tol)?.inverse * t_fix;
        let res = (g_fix * &x_t - t_fix).amax();
        (x_t, null_space(g_fix, tol)?, tol.is_zero(res, t_fix.amax()))
    };
    let ez = e * &z_t;
    let y = pinv(&ez, tol)?.inverse * (w - e * &x_t);
    let held = e * (&x_t + &z_t * y);
    // Minimum weighted norm of the healthy efforts among the x holding `held`.
    let mut a = DMatrix::zeros(m + g_fix.nrows(), c);
    a.rows_mut(0, m).copy_from(e);
    a.rows_mut(m, g_fix.nrows()).copy_from(g_fix);
    let mut b = DVector::zeros(m + g_fix.nrows());
    b.rows_mut(0, m).copy_from(&held);
    b.rows_mut(m, g_fix.nrows()).copy_from(t_fix);
    let x0 = pinv(&a, tol)?.inverse * b;
    let z = null_space(&a, tol)?;
    let x = if z.ncols() == 0 || g_h.nrows() == 0 {
        x0
    } else {
        let mut dg = g_h.clone();
        for (r, wk) in w_h.iter().enumerate() {
            dg.row_mut(r).scale_mut(1.0 / wk.sqrt());
        }
        let zz = -(pinv(&(&dg * &z), tol)?.inverse * (&dg * &x0));
        x0 + z * zz
    };
    Ok(Hold {
        x,
        held,
        consistent,
    })
}

/// Statics of manipulator `m` at `config` for the required platform wrench `wrench`
/// (`W` at P, base frame, N and N m; a payload `L` is held by `W = -L`) with the static
/// failures `failures` (see the module docs for every quantity).
///
/// # Errors
///
/// [`StaticsError`] for a failure or limit naming a joint that does not exist, twice
/// or a passive one for `free`/`effort:T`/limits; bad weights; non-finite input; a
/// solver that stops without an answer.
pub fn statics<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    wrench: &SVector<f64, M>,
    failures: &[StaticFailure],
    options: &StaticsOptions,
) -> Result<Statics, StaticsError> {
    statics_with(m, config, wrench, failures, options, true)
}

/// [`statics`], with (`report`) or without the quantities that only describe the
/// result: without, the intact distribution and its duals of eq. 5 and 9, the wrench
/// map, the capacity margin and the wrench closure are not computed
/// ([`Statics::healthy_efforts`] is zero, the others `None`); the verdict, feasibility,
/// scale, efforts and wrenches are the same (a workspace map needs only those).
pub(crate) fn statics_with<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    wrench: &SVector<f64, M>,
    failures: &[StaticFailure],
    options: &StaticsOptions,
    report: bool,
) -> Result<Statics, StaticsError> {
    statics_rays(m, config, wrench, failures, options, report, &[]).map(|(s, _)| s)
}

/// How far the ray `W + s d` (`s >= 0`) stays held within the bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Ray {
    /// Held for `0 <= s <= S` (an LP optimum; `S = 0` when only `W` is).
    Scale(f64),
    /// Held for every `s >= 0`.
    Unbounded,
    /// `W` itself is not held.
    NotHeld,
}

/// [`statics_with`], and for each direction `d` of `rays` the largest `s >= 0` with
/// `W + s d` held within the same bounds and failures (an LP: `max s, E x - s d = W`,
/// stuck rows, bounds; without bounds the held set is an affine subspace through `W`,
/// so the ray is held entirely or only at `s = 0`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn statics_rays<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    wrench: &SVector<f64, M>,
    failures: &[StaticFailure],
    options: &StaticsOptions,
    report: bool,
    rays: &[DVector<f64>],
) -> Result<(Statics, Vec<Ray>), StaticsError> {
    let tol = m.tolerances;
    let legs = m.legs();
    if wrench.iter().any(|x| !x.is_finite()) {
        return Err(StaticsError::NonFinite { what: "wrench" });
    }
    let check = |leg: usize, joint: usize| -> Result<(), StaticsError> {
        let l = legs.get(leg).ok_or(StaticsError::NoSuchLeg {
            leg: leg + 1,
            legs: legs.len(),
        })?;
        if joint >= l.len() {
            return Err(StaticsError::NoSuchJoint {
                leg: leg + 1,
                joint: joint + 1,
                joints: l.len(),
            });
        }
        Ok(())
    };
    let mut broken = vec![false; legs.len()];
    for (n, f) in failures.iter().enumerate() {
        check(f.leg, f.joint)?;
        if failures[..n]
            .iter()
            .any(|g| g.leg == f.leg && g.joint == f.joint)
        {
            return Err(StaticsError::Duplicate {
                leg: f.leg + 1,
                joint: f.joint + 1,
            });
        }
        let j = &legs[f.leg].joints[f.joint];
        match f.mode {
            StaticMode::Free | StaticMode::Effort(_) if !j.actuation.is_active() => {
                return Err(StaticsError::Passive {
                    leg: f.leg + 1,
                    name: j.name.clone(),
                })
            }
            StaticMode::Effort(t) if !t.is_finite() => {
                return Err(StaticsError::NonFinite {
                    what: "stuck effort",
                })
            }
            StaticMode::Broken => broken[f.leg] = true,
            _ => {}
        }
    }
    let mode_of = |leg: usize, joint: usize| {
        failures
            .iter()
            .find(|f| f.leg == leg && f.joint == joint)
            .map(|f| f.mode)
    };
    // Actuators, their state and limits (user convention: tensions for cables).
    let mut actuators = Vec::new();
    for (i, leg) in legs.iter().enumerate() {
        for (k, j) in leg.joints.iter().enumerate() {
            if !j.actuation.is_active() {
                continue;
            }
            let state = if broken[i] {
                ActuatorState::Broken
            } else {
                match mode_of(i, k) {
                    None => ActuatorState::Healthy,
                    Some(StaticMode::Free) => ActuatorState::Free,
                    Some(StaticMode::Effort(_)) => ActuatorState::Stuck,
                    Some(StaticMode::Jam) => ActuatorState::Jammed,
                    Some(StaticMode::Broken) => ActuatorState::Broken,
                }
            };
            actuators.push(Actuator {
                leg: i,
                joint: k,
                cable: j.cable,
                state,
                limit: if options.model_limits {
                    j.effort_limit
                } else {
                    None
                },
            });
        }
    }
    for &(leg, joint, lim) in &options.limits {
        check(leg, joint)?;
        let j = &legs[leg].joints[joint];
        let Some(a) = actuators
            .iter_mut()
            .find(|a| a.leg == leg && a.joint == joint)
        else {
            return Err(StaticsError::Passive {
                leg: leg + 1,
                name: j.name.clone(),
            });
        };
        if lim.min.is_nan() || lim.max.is_nan() || lim.min > lim.max {
            return Err(StaticsError::BadLimit {
                leg: leg + 1,
                name: j.name.clone(),
                min: lim.min,
                max: lim.max,
            });
        }
        a.limit = Some(lim);
    }
    let na = actuators.len();
    let weights = match &options.weights {
        None => vec![1.0; na],
        Some(w) => {
            if w.len() != na || w.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(StaticsError::BadWeights {
                    expected: na,
                    got: w.len(),
                });
            }
            w.clone()
        }
    };
    let sign = |a: &Actuator| if a.cable { -1.0 } else { 1.0 };
    let w = DVector::from_column_slice(wrench.as_slice());

    // The design after the failures.
    let zero_after = |leg: usize, joint: usize| {
        let j = &legs[leg].joints[joint];
        match mode_of(leg, joint) {
            Some(StaticMode::Jam) => false,
            Some(StaticMode::Free) => true,
            _ => !j.actuation.is_active(),
        }
    };
    let d = design(m, config, &zero_after, &broken, &tol)?;
    let row = |a: &Actuator| d.offset[a.leg] + a.joint;
    let healthy: Vec<usize> = (0..na)
        .filter(|&k| actuators[k].state == ActuatorState::Healthy)
        .collect();
    let stuck: Vec<(usize, f64)> = actuators
        .iter()
        .enumerate()
        .filter_map(|(k, a)| match mode_of(a.leg, a.joint) {
            Some(StaticMode::Effort(t)) if a.state == ActuatorState::Stuck => {
                Some((k, sign(a) * t))
            }
            _ => None,
        })
        .collect();
    let h_rows: Vec<usize> = healthy.iter().map(|&k| row(&actuators[k])).collect();
    let g_h = rows(&d.g, &h_rows);
    let w_h: Vec<f64> = healthy.iter().map(|&k| weights[k]).collect();
    let f_rows: Vec<usize> = stuck.iter().map(|(k, _)| row(&actuators[*k])).collect();
    let g_fix = rows(&d.g, &f_rows);
    let t_fix = DVector::from_iterator(stuck.len(), stuck.iter().map(|(_, t)| *t));
    let h = hold(&d.e, &g_fix, &t_fix, &g_h, &w_h, &w, &tol)?;
    let scale_w = w.amax();
    let mut dwrench = &w - &h.held;
    let structural: Vec<bool> = dwrench.iter().map(|x| tol.is_zero(*x, scale_w)).collect();
    let verdict = if !h.consistent {
        WrenchVerdict::Infeasible
    } else if structural.iter().all(|r| *r) {
        WrenchVerdict::Full
    } else {
        WrenchVerdict::Partial
    };
    let efforts_of = |x: &DVector<f64>| {
        let tau = &d.g * x;
        DVector::from_iterator(
            na,
            actuators.iter().map(|a| match a.state {
                ActuatorState::Broken => 0.0,
                _ => sign(a) * tau[row(a)],
            }),
        )
    };
    let mut x = h.x.clone();
    let mut held = h.held.clone();

    // Bounds on healthy actuators (internal convention: tau = sign * effort).
    let bounds: Vec<(usize, f64, f64)> = healthy
        .iter()
        .enumerate()
        .filter_map(|(r, &k)| {
            let a = &actuators[k];
            a.limit.map(|l| {
                let (lo, hi) = if a.cable {
                    (-l.max, -l.min)
                } else {
                    (l.min, l.max)
                };
                (r, lo, hi)
            })
        })
        .collect();
    // A jammed winch locks its cable's length, but the cable still only pulls: its
    // tension t = -tau stays >= 0 (no upper bound: the brake holds what the cable does).
    let jammed_cables: Vec<usize> = actuators
        .iter()
        .filter(|a| a.cable && a.state == ActuatorState::Jammed)
        .map(row)
        .collect();
    let mut feasible = verdict == WrenchVerdict::Full;
    let mut scale = None;
    let mut at_limits = Vec::new();
    let mut ray_out = Vec::with_capacity(rays.len());
    let c = d.e.ncols();
    let bounded = (!bounds.is_empty() || !jammed_cables.is_empty()) && h.consistent && c > 0;
    if bounded {
        // Inequality rows: g x <= hi, -g x <= -lo (finite bounds only).
        let mut ineq: Vec<(DVector<f64>, f64)> = Vec::new();
        for &(r, lo, hi) in &bounds {
            let gr = g_h.row(r).transpose();
            if hi.is_finite() {
                ineq.push((gr.clone(), hi));
            }
            if lo.is_finite() {
                ineq.push((-gr, -lo));
            }
        }
        for &r in &jammed_cables {
            ineq.push((d.g.row(r).transpose(), 0.0));
        }
        let mut a_in = DMatrix::zeros(ineq.len(), c);
        let mut b_in = DVector::zeros(ineq.len());
        for (n, (gr, b)) in ineq.iter().enumerate() {
            a_in.row_mut(n).copy_from(&gr.transpose());
            b_in[n] = *b;
        }
        // QP: min 1/2 sum tau_k^2 / w_k, E x = W, stuck rows, bounds.
        let mut dg = g_h.clone();
        for (r, wk) in w_h.iter().enumerate() {
            dg.row_mut(r).scale_mut(1.0 / wk.sqrt());
        }
        let p = dg.transpose() * &dg;
        let ne = M + g_fix.nrows();
        let mut a_eq = DMatrix::zeros(ne, c);
        a_eq.rows_mut(0, M).copy_from(&d.e);
        a_eq.rows_mut(M, g_fix.nrows()).copy_from(&g_fix);
        let mut b_eq = DVector::zeros(ne);
        b_eq.rows_mut(0, M).copy_from(&w);
        b_eq.rows_mut(M, g_fix.nrows()).copy_from(&t_fix);
        feasible = false;
        if verdict == WrenchVerdict::Full {
            match conic::solve(&p, &DVector::zeros(c), &a_eq, &b_eq, &a_in, &b_in) {
                Outcome::Solved(sol) => {
                    feasible = true;
                    x = sol;
                    held = w.clone();
                }
                Outcome::Infeasible | Outcome::Unbounded => {}
                Outcome::Failed(s) => return Err(StaticsError::Solver(s)),
            }
        }
        // LP: max s, E x - s W = 0, stuck rows, bounds, s >= 0 (W: the wrench held
        // without bounds, W* when only part of W is).
        let target = if verdict == WrenchVerdict::Full {
            w.clone()
        } else {
            h.held.clone()
        };
        let mut a_eq_s = DMatrix::zeros(ne, c + 1);
        a_eq_s.view_mut((0, 0), (ne, c)).copy_from(&a_eq);
        for r in 0..M {
            a_eq_s[(r, c)] = -target[r];
        }
        let mut b_eq_s = DVector::zeros(ne);
        b_eq_s.rows_mut(M, g_fix.nrows()).copy_from(&t_fix);
        let ni = a_in.nrows();
        let mut a_in_s = DMatrix::zeros(ni + 1, c + 1);
        a_in_s.view_mut((0, 0), (ni, c)).copy_from(&a_in);
        a_in_s[(ni, c)] = -1.0;
        let mut b_in_s = DVector::zeros(ni + 1);
        b_in_s.rows_mut(0, ni).copy_from(&b_in);
        let mut q = DVector::zeros(c + 1);
        q[c] = -1.0;
        match conic::solve(
            &DMatrix::zeros(c + 1, c + 1),
            &q,
            &a_eq_s,
            &b_eq_s,
            &a_in_s,
            &b_in_s,
        ) {
            Outcome::Solved(sol) => {
                let s = sol[c].max(0.0);
                let xs = sol.rows(0, c).into_owned();
                scale = Some(s);
                if !feasible {
                    x = xs;
                    held = &target * s;
                }
            }
            Outcome::Infeasible | Outcome::Unbounded => {}
            Outcome::Failed(s) => return Err(StaticsError::Solver(s)),
        }
        if feasible {
            dwrench = DVector::zeros(M);
        } else if scale.is_some() {
            dwrench = &w - &held;
        }
        if feasible {
            for dir in rays {
                // max s, E x - s d = W, stuck rows, bounds, s >= 0.
                let mut a_eq_r = a_eq_s.clone();
                for r in 0..M {
                    a_eq_r[(r, c)] = -dir[r];
                }
                let mut b_eq_r = b_eq_s.clone();
                b_eq_r.rows_mut(0, M).copy_from(&w);
                ray_out.push(
                    match conic::solve(
                        &DMatrix::zeros(c + 1, c + 1),
                        &q,
                        &a_eq_r,
                        &b_eq_r,
                        &a_in_s,
                        &b_in_s,
                    ) {
                        Outcome::Solved(sol) => Ray::Scale(sol[c].max(0.0)),
                        Outcome::Unbounded => Ray::Unbounded,
                        // W itself is held, so s = 0 is: only numerically infeasible.
                        Outcome::Infeasible => Ray::Scale(0.0),
                        Outcome::Failed(s) => return Err(StaticsError::Solver(s)),
                    },
                );
            }
        }
        let tau = &g_h * &x;
        for &(r, lo, hi) in &bounds {
            let t = tau[r];
            let near = |b: f64| b.is_finite() && (t - b).abs() <= LIMIT_SLACK * b.abs().max(1.0);
            if near(lo) || near(hi) {
                at_limits.push(healthy[r]);
            }
        }
    }
    if !feasible {
        ray_out = vec![Ray::NotHeld; rays.len()];
    } else if !bounded {
        // Unbounded: W is held, the held set an affine subspace through it.
        for dir in rays {
            let wd = &w + dir;
            let hd = hold(&d.e, &g_fix, &t_fix, &g_h, &w_h, &wd, &tol)?;
            let sc = wd.amax();
            let full = (&wd - &hd.held).iter().all(|x| tol.is_zero(*x, sc));
            ray_out.push(if full {
                Ray::Unbounded
            } else {
                Ray::Scale(0.0)
            });
        }
    }
    let efforts = efforts_of(&x);
    let recoverable: Vec<bool> = dwrench.iter().map(|x| tol.is_zero(*x, scale_w)).collect();

    // Per-leg wrenches and joint efforts.
    let mut leg_wrenches = Vec::with_capacity(legs.len());
    let mut joint_efforts = Vec::with_capacity(legs.len());
    let tau_all = &d.g * &x;
    for &(i, c0, ci) in &d.blocks {
        let wi = if ci == 0 {
            DVector::zeros(M)
        } else {
            d.e.view((0, c0), (M, ci)) * x.rows(c0, ci)
        };
        leg_wrenches.push(wi);
        joint_efforts.push(tau_all.rows(d.offset[i], legs[i].len()).into_owned());
    }

    // Internal-force space after the failures (in effort space).
    let zint = null_space(&d.e, &tol)?;
    let internal_forces = if zint.ncols() == 0 {
        DMatrix::zeros(na, 0)
    } else {
        let tau = &d.g * &zint;
        DMatrix::from_fn(na, zint.ncols(), |r, col| {
            let a = &actuators[r];
            if a.state == ActuatorState::Broken {
                0.0
            } else {
                sign(a) * tau[(row(a), col)]
            }
        })
    };

    if !report {
        return Ok((
            Statics {
                capacity_margin: None,
                wrench_closure: None,
                actuators,
                efforts,
                wrench: held,
                dwrench,
                recoverable,
                verdict,
                feasible,
                scale,
                at_limits,
                wrench_map: None,
                healthy_efforts: DVector::zeros(na),
                lost_wrench: None,
                dtau_corr: None,
                internal_forces,
                constraint_rows: c,
                leg_wrenches,
                joint_efforts,
            },
            ray_out,
        ));
    }

    // The intact design: healthy efforts, wrench map, eq. 5 and eq. 9 duals.
    let no_broken = vec![false; legs.len()];
    let zero_intact = |leg: usize, joint: usize| !legs[leg].joints[joint].actuation.is_active();
    let d0 = design(m, config, &zero_intact, &no_broken, &tol)?;
    let all_rows: Vec<usize> = actuators
        .iter()
        .map(|a| d0.offset[a.leg] + a.joint)
        .collect();
    let g0 = rows(&d0.g, &all_rows);
    let empty = DMatrix::zeros(0, d0.e.ncols());
    let h0 = hold(&d0.e, &empty, &DVector::zeros(0), &g0, &weights, &w, &tol)?;
    let tau_h = &g0 * &h0.x;
    let healthy_efforts = DVector::from_iterator(
        na,
        actuators
            .iter()
            .enumerate()
            .map(|(k, a)| sign(a) * tau_h[k]),
    );
    let control = m.control(config)?;
    let wrench_map = control.jacobian.as_ref().map(|j| {
        let mut h = -j.transpose();
        for (k, a) in actuators.iter().enumerate() {
            h.column_mut(k).scale_mut(sign(a));
        }
        h
    });
    let passive_jam = failures
        .iter()
        .any(|f| f.mode == StaticMode::Jam && !legs[f.leg].joints[f.joint].actuation.is_active());
    let (lost_wrench, dtau_corr) = match (&wrench_map, passive_jam) {
        (Some(hm), false) => {
            // User convention throughout: W = H e.
            let e_f = DVector::from_iterator(
                na,
                actuators.iter().enumerate().map(|(k, a)| match a.state {
                    ActuatorState::Free | ActuatorState::Broken => 0.0,
                    ActuatorState::Stuck => stuck
                        .iter()
                        .find(|(s, _)| *s == k)
                        .map_or(0.0, |(_, t)| sign(a) * t),
                    _ => healthy_efforts[k],
                }),
            );
            let lost = hm * (&healthy_efforts - e_f);
            let carry: Vec<usize> = (0..na)
                .filter(|&k| {
                    matches!(
                        actuators[k].state,
                        ActuatorState::Healthy | ActuatorState::Jammed
                    )
                })
                .collect();
            let hh = DMatrix::from_fn(M, carry.len(), |r, col| hm[(r, carry[col])]);
            let wc: Vec<f64> = carry.iter().map(|&k| weights[k]).collect();
            let corr = weighted_pinv(&hh, &wc, &tol)?.inverse * &lost;
            let mut dt = DVector::zeros(na);
            for (n, &k) in carry.iter().enumerate() {
                dt[k] = corr[n];
            }
            (Some(lost), Some(dt))
        }
        _ => (None, None),
    };

    let (capacity_margin, wrench_closure) = match (&wrench_map, passive_jam) {
        (Some(hm), false) => wrench_set_measures::<M>(hm, &actuators, &stuck, &w, &tol)?,
        _ => (None, None),
    };

    Ok((
        Statics {
            capacity_margin,
            wrench_closure,
            actuators,
            efforts,
            wrench: held,
            dwrench,
            recoverable,
            verdict,
            feasible,
            scale,
            at_limits,
            wrench_map,
            healthy_efforts,
            lost_wrench,
            dtau_corr,
            internal_forces,
            constraint_rows: c,
            leg_wrenches,
            joint_efforts,
        },
        ray_out,
    ))
}

/// Capacity margin and wrench closure of the actuators still carrying load (see
/// [`Statics::capacity_margin`], [`Statics::wrench_closure`]); `hm` the wrench map in
/// the user convention (`W = H e`), `stuck` (actuator, internal effort).
fn wrench_set_measures<const M: usize>(
    hm: &DMatrix<f64>,
    actuators: &[Actuator],
    stuck: &[(usize, f64)],
    w: &DVector<f64>,
    tol: &Tolerances,
) -> Result<(Option<f64>, Option<bool>), StaticsError> {
    let sign = |a: &Actuator| if a.cable { -1.0 } else { 1.0 };
    let carry: Vec<usize> = (0..actuators.len())
        .filter(|&k| {
            matches!(
                actuators[k].state,
                ActuatorState::Healthy | ActuatorState::Jammed
            )
        })
        .collect();
    let hh = DMatrix::from_fn(M, carry.len(), |r, c| hm[(r, carry[c])]);
    let rank = pinv(&hh, tol)?.rank;
    // Wrench closure of cables: max s, H t = 0, s <= t_k <= 1.
    let closure = if !carry.is_empty() && carry.iter().all(|&k| actuators[k].cable) {
        if rank < M {
            Some(false)
        } else {
            let n = carry.len();
            let mut a_eq = DMatrix::zeros(M, n + 1);
            a_eq.view_mut((0, 0), (M, n)).copy_from(&hh);
            let mut a_in = DMatrix::zeros(2 * n + 1, n + 1);
            let mut b_in = DVector::zeros(2 * n + 1);
            for k in 0..n {
                a_in[(k, k)] = 1.0; // t_k <= 1
                b_in[k] = 1.0;
                a_in[(n + k, k)] = -1.0; // s - t_k <= 0
                a_in[(n + k, n)] = 1.0;
            }
            a_in[(2 * n, n)] = 1.0; // s <= 1
            b_in[2 * n] = 1.0;
            let mut q = DVector::zeros(n + 1);
            q[n] = -1.0;
            match conic::solve(
                &DMatrix::zeros(n + 1, n + 1),
                &q,
                &a_eq,
                &DVector::zeros(M),
                &a_in,
                &b_in,
            ) {
                Outcome::Solved(x) => Some(x[n] > 1e-6),
                Outcome::Infeasible | Outcome::Unbounded => Some(false),
                Outcome::Failed(s) => return Err(StaticsError::Solver(s)),
            }
        }
    } else {
        None
    };
    // Capacity margin: zonotope c + sum [-1, 1] g_k.
    let bounded = carry.iter().all(|&k| {
        actuators[k].state == ActuatorState::Healthy
            && actuators[k]
                .limit
                .is_some_and(|l| l.min.is_finite() && l.max.is_finite())
    });
    if !bounded || rank < M || carry.is_empty() {
        return Ok((None, closure));
    }
    let mut center = DVector::zeros(M);
    for &(k, t) in stuck {
        center += hm.column(k) * (sign(&actuators[k]) * t);
    }
    let mut gens = Vec::with_capacity(carry.len());
    for &k in &carry {
        let Some(l) = actuators[k].limit else {
            return Ok((None, closure));
        };
        center += hm.column(k) * (0.5 * (l.min + l.max));
        gens.push(hm.column(k) * (0.5 * (l.max - l.min)));
    }
    let d = w - center;
    let mut margin = f64::INFINITY;
    let n = gens.len();
    // Facet normals: the normal of every (M-1)-subset of generators of rank M-1.
    let mut idx: Vec<usize> = (0..M - 1).collect();
    if n >= M - 1 {
        loop {
            let sub = DMatrix::from_fn(M, M - 1, |r, c| gens[idx[c]][r]);
            let nl = left_null_space(&sub, tol)?;
            if nl.ncols() == 1 {
                let nv = nl.column(0);
                let support: f64 = gens.iter().map(|g| g.dot(&nv).abs()).sum();
                margin = margin.min(support - d.dot(&nv).abs());
            }
            // next combination
            let mut i = M - 1;
            let mut advanced = false;
            while i > 0 {
                i -= 1;
                if idx[i] < n - (M - 1) + i {
                    idx[i] += 1;
                    for j in i + 1..M - 1 {
                        idx[j] = idx[j - 1] + 1;
                    }
                    advanced = true;
                    break;
                }
            }
            if !advanced {
                break;
            }
        }
    }
    Ok((margin.is_finite().then_some(margin), closure))
}
