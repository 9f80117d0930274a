//! Platform-level failure analysis: what the whole manipulator can still do after any set
//! of failures (sec. 2 of the paper; note 4 of `paper-values.md`; the definitions of
//! `platform-level.md`). The per-leg quantities of sec. 3 ([`crate::recovery`]) stay as
//! they are; this module puts the legs together.
//!
//! Sec. 2: "When a joint breaks the manipulator loses the corresponding leg and the
//! constraints imposed by that leg. When the back-drivable active joint of a leg fails and
//! reduces to a passive joint, the mobile platform loses a constraint unless the leg is
//! redundantly actuated such as the manipulator of Figure 2(c)."
//!
//! **Joint roles** ([`JointRole`], [`joint_roles`]): on every surviving leg a joint is
//! *commanded* (a healthy active joint), *uncommanded* (a passive joint or an active joint
//! that went `free`: its rate is what the closure makes it) or *fixed* (a `jam` at rate 0,
//! a wrong velocity `vel:V` at rate V, `scale:K` at K times its eq. 24 rate for V). A
//! `broken` joint removes its whole leg.
//!
//! **Control** ([`PlatformControl`]): split leg i's Jacobian (eq. 3, `M x l_i`, columns at
//! P in the base frame) into known-rate columns `J_i,k` (commanded + fixed) and
//! uncommanded ones `J_i,u`; `N_i` is an orthonormal basis of the left null space of
//! `J_i,u` (`N_i = I` without uncommanded joints). Every leg gives
//! `N_i^T V = N_i^T J_i,k q_dot_i,k`; stacked over the surviving legs into `C`
//! (`sum c_i x M`), the platform twist is determined by the known rates iff `rank C = M`
//! (note 4), and `null(C)` holds the uncontrolled twist directions.
//!
//! **Reach** ([`Reach`]): leg i allows exactly the affine set
//! `A_i = c_i + range(J_i,nf)`, `c_i = sum over fixed joints of column x rate`, `J_i,nf`
//! the non-fixed columns. With `Q_i` an orthonormal basis of the left null space of
//! `J_i,nf`, `A_i = {V : Q_i^T (V - c_i) = 0}`; stacked, `A V = b`. The achievable twist
//! closest to the required `V` is `V* = V + A^# (b - A V)` with the pseudo-inverse, or with
//! a diagonal task weight `W_t` the `W_t`-weighted inverse `W_t^-1/2 (A W_t^-1/2)^+`,
//! which minimises `(V* - V)^T W_t (V* - V)` (a larger weight keeps that component's error
//! smaller: the component priority of the paper's per-component criterion, eq. 14). When
//! `A V = b` has no solution the legs' fixed motions admit no common twist: the mechanism
//! binds (verdict `inconsistent`, `V*` is then the least-squares compromise). For a single
//! failed leg `V* = V` iff `dV_r = 0` (eq. 11).
//!
//! **Commands** ([`LegCommand`]): every surviving leg's joint rates for `V*`: the fixed
//! joints at their rates and the minimum-norm solution over the non-fixed ones,
//! `q_dot_nf = J_i,nf^+ (V* - c_i)` (eq. 24 with the fixed columns moved to the right-hand
//! side). On a failed leg this is the paper's `q_dot_f + dq_corr` of eq. 9 and 30 for the
//! twist `V*` whenever `J_i,nf` has independent columns (the usual case: one failure on a
//! leg with `l_i = M + 1`); otherwise the two differ by a self-motion of the leg and this is
//! its minimum-norm member. Every healthy leg is driven for `V*`, never for a `V` its
//! neighbours cannot follow.
//!
//! **Redundancy** ([`Redundancy`]): degree of actuation redundancy `sum c_i - M`, kinematic
//! redundancy per leg (non-fixed joints minus `M`; `l_i - M` without failures) and the
//! legs whose loss (on top of the given failures) leaves the platform controlled.
//!
//! **Verdict** ([`PlatformVerdict`]): `inconsistent` if `A V = b` has no solution, else
//! `uncontrolled` if `rank C < M`, else `full` if `V* = V`, else `partial`.
//!
//! Every rank decision uses [`Tolerances::rank_threshold`]; a twist component is zero when
//! `|x| <= zero_atol + zero_rtol * scale` with `scale = |V|_inf + |b|_inf` (m/s, rad/s).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use thiserror::Error;

use crate::failure::{validate_set, Failure, FailureError, FailureMode};
use crate::leg::{Leg, LegJacobian};
use crate::linalg::{left_null_space, pinv, weighted_pinv, LinalgError, Tolerances};
use crate::manipulator::{Configuration, Manipulator};
use crate::recovery::{joint_rates, RecoveryError, RecoveryOptions};
use crate::screw::Twist;

/// Errors of the platform-level analysis.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlatformError {
    /// The failure set does not fit the manipulator.
    #[error(transparent)]
    Failure(#[from] FailureError),
    /// The linear algebra failed (a non-finite Jacobian entry or twist).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// The eq. 24 rates (needed for `scale:K`) could not be computed.
    #[error(transparent)]
    Recovery(#[from] RecoveryError),
    /// The task weights are not `M` positive finite numbers.
    #[error("task weights must be {expected} positive finite numbers, got {got:?}")]
    BadTaskWeights {
        /// Task dimension `M`.
        expected: usize,
        /// What was given.
        got: Vec<f64>,
    },
    /// The Jacobians, roles or configuration do not fit the manipulator.
    #[error("{what}: expected {expected}, got {got}")]
    Mismatch {
        /// What does not fit.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// The required twist has a NaN or infinite component.
    #[error("the required twist has a non-finite component")]
    NonFiniteTwist,
}

/// What a joint of a surviving leg is after the failures (`platform-level.md`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointRole {
    /// A healthy active joint: its rate is the controller's choice.
    Commanded,
    /// A passive joint, or an active joint that went `free`: the closure decides its rate.
    Uncommanded,
    /// A jammed joint (rate 0) or one at a wrong velocity (rad/s or m/s).
    Fixed(f64),
}

/// Roles of every joint of every leg; `None` for a leg lost to a `broken` joint.
pub type Roles = Vec<Option<Vec<JointRole>>>;

/// The platform-level verdict after a failure set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlatformVerdict {
    /// Controlled and `V* = V`: the platform keeps the required twist.
    Full,
    /// Controlled, consistent, but `V* != V`: part of the twist is lost.
    Partial,
    /// The commanded rates no longer determine the twist (`rank C < M`).
    Uncontrolled,
    /// The legs' fixed motions admit no common twist: the mechanism binds.
    Inconsistent,
}

impl PlatformVerdict {
    /// `"full"`, `"partial"`, `"uncontrolled"` or `"inconsistent"`.
    pub fn as_str(self) -> &'static str {
        match self {
            PlatformVerdict::Full => "full",
            PlatformVerdict::Partial => "partial",
            PlatformVerdict::Uncontrolled => "uncontrolled",
            PlatformVerdict::Inconsistent => "inconsistent",
        }
    }
}

/// Options of the platform analysis.
#[derive(Clone, Debug, Default)]
pub struct PlatformOptions {
    /// Diagonal task weight `W_t` (`M` positive entries, one per twist component): `V*`
    /// minimises `(V* - V)^T W_t (V* - V)`. `None`: `W_t = I`.
    pub task_weights: Option<Vec<f64>>,
    /// Rank and zero tolerances.
    pub tolerances: Tolerances,
}

/// Control after the failures (note 4 of `paper-values.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct PlatformControl<const M: usize> {
    /// Stacked `N_i^T` of the surviving legs, `K x M` (leg order).
    pub constraints: DMatrix<f64>,
    /// Leg of each row of `constraints` (from 0).
    pub row_leg: Vec<usize>,
    /// Singular values of `constraints`, descending (length `min(K, M)`).
    pub singular_values: Vec<f64>,
    /// `rank C`.
    pub rank: usize,
    /// `rank C = M`: the commanded (and fixed) rates determine the twist.
    pub controlled: bool,
    /// Orthonormal basis of `null(C)`: unit twists (at P, base frame) no known rate fixes.
    pub uncontrolled: Vec<Twist<M>>,
}

/// Reach after the failures: the achievable twist closest to `V`.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach<const M: usize> {
    /// Stacked `Q_i^T`, `R x M`: `A` of `A V = b`.
    pub rows: DMatrix<f64>,
    /// Leg of each row of `rows` (from 0).
    pub row_leg: Vec<usize>,
    /// Stacked `Q_i^T c_i`: `b` (m/s, rad/s).
    pub rhs: DVector<f64>,
    /// Whether `A V = b` has a solution (the legs admit a common twist).
    pub consistent: bool,
    /// `|A V* - b|_inf`: zero when consistent, how hard the legs bind otherwise.
    pub binding_residual: f64,
    /// The achievable twist `V*` closest to `V` (weighted metric with task weights).
    pub v: Twist<M>,
    /// `dV = V - V*`.
    pub dv: Twist<M>,
    /// Per twist component: `dV[k]` zero.
    pub recoverable: Vec<bool>,
    /// Every surviving leg's `J_i,nf` has rank `M` (no row): every twist is allowed.
    pub unconstrained: bool,
}

/// Joint rates of one surviving leg for the achievable twist.
#[derive(Clone, Debug, PartialEq)]
pub struct LegCommand {
    /// Leg index, from 0.
    pub leg: usize,
    /// Rate of every joint in model order (rad/s, m/s): fixed joints at their rates, the
    /// others the minimum-norm solution of `J_i,nf q = V* - c_i`.
    pub q_dot: DVector<f64>,
    /// `|J_i q_dot - V*|_inf`: zero when the leg allows `V*`.
    pub residual: f64,
}

/// Redundancy after the failures.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Redundancy {
    /// Degree of actuation redundancy: constraint rows minus `M` (negative: fewer rows than
    /// the task needs).
    pub actuation: isize,
    /// Per leg (model order): non-fixed joints minus `M` (`l_i - M` without failures);
    /// `None` for a lost leg.
    pub kinematic: Vec<Option<isize>>,
    /// Surviving legs (from 0) whose loss, on top of the failures, leaves the platform
    /// controlled.
    pub losable_legs: Vec<usize>,
}

/// The whole platform-level analysis at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PlatformAnalysis<const M: usize> {
    /// The roles the analysis used.
    pub roles: Roles,
    /// Control.
    pub control: PlatformControl<M>,
    /// Reach.
    pub reach: Reach<M>,
    /// Commands of every surviving leg, in leg order.
    pub legs: Vec<LegCommand>,
    /// Redundancy.
    pub redundancy: Redundancy,
    /// The verdict.
    pub verdict: PlatformVerdict,
}

impl<const M: usize> PlatformAnalysis<M> {
    /// Whether the platform stays controlled and every twist remains achievable (the test
    /// of a map without a required twist): `rank C = M` and no leg constrains the twist.
    pub fn tolerant_for_every_twist(&self) -> bool {
        self.control.controlled && self.reach.unconstrained
    }
}

/// The roles of every joint after the failures (validated with
/// [`crate::failure::validate_set`]). `planned[i]` are leg i's eq. 24 rates for the required
/// twist, used only by `scale:K` (fixed at `K` times the planned rate).
pub fn joint_roles(
    legs: &[Leg],
    failures: &[Failure],
    planned: Option<&[DVector<f64>]>,
) -> Result<Roles, FailureError> {
    validate_set(legs, failures)?;
    let mut roles: Roles = legs
        .iter()
        .map(|leg| {
            Some(
                leg.joints
                    .iter()
                    .map(|j| {
                        if j.actuation.is_active() {
                            JointRole::Commanded
                        } else {
                            JointRole::Uncommanded
                        }
                    })
                    .collect(),
            )
        })
        .collect();
    for f in failures {
        let Some(r) = roles[f.leg].as_mut() else {
            continue;
        };
        r[f.joint] = match f.mode {
            FailureMode::Jammed => JointRole::Fixed(0.0),
            FailureMode::Velocity(v) => JointRole::Fixed(v),
            FailureMode::Scaled(k) => {
                let rate = planned
                    .and_then(|p| p.get(f.leg))
                    .and_then(|q| q.get(f.joint))
                    .ok_or(FailureError::ScaleNeedsCommand {
                        leg: f.leg + 1,
                        joint: f.joint + 1,
                    })?;
                JointRole::Fixed(k * rate)
            }
            FailureMode::Free => JointRole::Uncommanded,
            FailureMode::Broken => {
                roles[f.leg] = None;
                continue;
            }
        };
    }
    Ok(roles)
}

fn columns<const M: usize>(j: &LegJacobian<M>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(M, cols.len(), |r, c| j[(r, cols[c])])
}

fn stack<const M: usize>(blocks: &[DMatrix<f64>]) -> DMatrix<f64> {
    let k: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut a = DMatrix::zeros(k, M);
    let mut r0 = 0;
    for b in blocks {
        a.rows_mut(r0, b.nrows()).copy_from(b);
        r0 += b.nrows();
    }
    a
}

fn rank_of(a: &DMatrix<f64>, tol: &Tolerances) -> Result<usize, LinalgError> {
    if a.nrows() == 0 {
        return Ok(0);
    }
    Ok(pinv(a, tol)?.rank)
}

/// The platform-level analysis from leg Jacobians (eq. 3, `M x l_i`, at P in the base
/// frame) and joint roles: control, reach for the required twist `v` (m/s, rad/s),
/// commands, redundancy, verdict.
pub fn analyse_roles<const M: usize>(
    jacobians: &[LegJacobian<M>],
    roles: &Roles,
    v: &Twist<M>,
    opts: &PlatformOptions,
) -> Result<PlatformAnalysis<M>, PlatformError> {
    analyse_inner(jacobians, roles, v, opts, true)
}

/// `analyse_roles`; without `complete`, only control, reach and the verdict (commands and
/// redundancy left empty: the surveys of maps need no more).
fn analyse_inner<const M: usize>(
    jacobians: &[LegJacobian<M>],
    roles: &Roles,
    v: &Twist<M>,
    opts: &PlatformOptions,
    complete: bool,
) -> Result<PlatformAnalysis<M>, PlatformError> {
    let tol = &opts.tolerances;
    if roles.len() != jacobians.len() {
        return Err(PlatformError::Mismatch {
            what: "legs in the roles",
            expected: jacobians.len(),
            got: roles.len(),
        });
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PlatformError::NonFiniteTwist);
    }
    let inverse_weights = match &opts.task_weights {
        None => None,
        Some(w) => {
            if w.len() != M || w.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(PlatformError::BadTaskWeights {
                    expected: M,
                    got: w.clone(),
                });
            }
            Some(w.iter().map(|x| 1.0 / x).collect::<Vec<f64>>())
        }
    };
    // Per surviving leg: control rows N_i^T, reach rows Q_i^T, c_i, non-fixed columns.
    let mut ctrl_blocks = Vec::new();
    let mut ctrl_leg = Vec::new();
    let mut reach_blocks = Vec::new();
    let mut reach_leg = Vec::new();
    let mut rhs = Vec::new();
    struct Part<const M: usize> {
        leg: usize,
        nonfixed: Vec<usize>,
        c: Twist<M>,
        jnf_pinv: DMatrix<f64>,
    }
    let mut parts: Vec<Part<M>> = Vec::new();
    let mut kinematic = Vec::with_capacity(jacobians.len());
    for (i, (j, r)) in jacobians.iter().zip(roles).enumerate() {
        let Some(r) = r else {
            kinematic.push(None);
            continue;
        };
        if r.len() != j.ncols() {
            return Err(PlatformError::Mismatch {
                what: "joint roles of a leg",
                expected: j.ncols(),
                got: r.len(),
            });
        }
        let unc: Vec<usize> = (0..r.len())
            .filter(|&k| r[k] == JointRole::Uncommanded)
            .collect();
        let nonfixed: Vec<usize> = (0..r.len())
            .filter(|&k| !matches!(r[k], JointRole::Fixed(_)))
            .collect();
        let mut c = Twist::<M>::zeros();
        for (k, role) in r.iter().enumerate() {
            if let JointRole::Fixed(rate) = role {
                c += j.column(k) * *rate;
            }
        }
        let n = left_null_space(&columns(j, &unc), tol)?.transpose();
        ctrl_leg.extend(std::iter::repeat_n(i, n.nrows()));
        ctrl_blocks.push(n);
        let jnf = columns(j, &nonfixed);
        let q = left_null_space(&jnf, tol)?.transpose();
        let cq = &q * DVector::from_column_slice(c.as_slice());
        rhs.extend(cq.iter());
        reach_leg.extend(std::iter::repeat_n(i, q.nrows()));
        reach_blocks.push(q);
        kinematic.push(Some(nonfixed.len() as isize - M as isize));
        parts.push(Part {
            leg: i,
            nonfixed,
            c,
            jnf_pinv: if complete {
                pinv(&jnf, tol)?.inverse
            } else {
                DMatrix::zeros(0, 0)
            },
        });
    }

    // Control.
    let cmat = stack::<M>(&ctrl_blocks);
    let (singular_values, rank) = if cmat.nrows() == 0 {
        (Vec::new(), 0)
    } else {
        let g = pinv(&cmat, tol)?;
        (g.singular_values.iter().copied().collect(), g.rank)
    };
    let null = left_null_space(&cmat.transpose(), tol)?;
    let uncontrolled: Vec<Twist<M>> = (0..null.ncols())
        .map(|c| Twist::<M>::from_fn(|r, _| null[(r, c)]))
        .collect();
    let control = PlatformControl {
        row_leg: ctrl_leg.clone(),
        singular_values,
        rank,
        controlled: rank == M,
        uncontrolled,
        constraints: cmat,
    };

    // Reach.
    let a = stack::<M>(&reach_blocks);
    let b = DVector::from_vec(rhs);
    let vd = DVector::from_column_slice(v.as_slice());
    let scale = v.amax() + b.amax();
    let (vstar, binding_residual) = if a.nrows() == 0 {
        (vd.clone(), 0.0)
    } else {
        let g = match &inverse_weights {
            Some(w) => weighted_pinv(&a, w, tol)?,
            None => pinv(&a, tol)?,
        };
        let vs = &vd + &g.inverse * (&b - &a * &vd);
        let res = (&a * &vs - &b).amax();
        (vs, res)
    };
    let consistent = tol.is_zero(binding_residual, scale);
    let vstar = Twist::<M>::from_column_slice(vstar.as_slice());
    let dv = v - vstar;
    let recoverable: Vec<bool> = dv.iter().map(|x| tol.is_zero(*x, scale)).collect();
    let full = recoverable.iter().all(|&x| x);
    let reach = Reach {
        unconstrained: a.nrows() == 0,
        rows: a,
        row_leg: reach_leg,
        rhs: b,
        consistent,
        binding_residual,
        v: vstar,
        dv,
        recoverable,
    };

    // Commands.
    let mut legs = Vec::with_capacity(parts.len());
    for p in parts.iter().filter(|_| complete) {
        let j = &jacobians[p.leg];
        let Some(r) = &roles[p.leg] else { continue };
        let target = DVector::from_column_slice((vstar - p.c).as_slice());
        let qnf = &p.jnf_pinv * target;
        let mut q = DVector::zeros(j.ncols());
        for (k, role) in r.iter().enumerate() {
            if let JointRole::Fixed(rate) = role {
                q[k] = *rate;
            }
        }
        for (c, &k) in p.nonfixed.iter().enumerate() {
            q[k] = qnf[c];
        }
        let residual = (j * &q - vstar).amax();
        legs.push(LegCommand {
            leg: p.leg,
            q_dot: q,
            residual,
        });
    }

    // Redundancy: which single surviving leg can go with the platform still controlled.
    let mut losable_legs = Vec::new();
    for p in parts.iter().filter(|_| complete) {
        let kept: Vec<DMatrix<f64>> = ctrl_blocks
            .iter()
            .zip(parts.iter())
            .filter(|(_, q)| q.leg != p.leg)
            .map(|(blk, _)| blk.clone())
            .collect();
        if rank_of(&stack::<M>(&kept), tol)? == M {
            losable_legs.push(p.leg);
        }
    }
    let redundancy = Redundancy {
        actuation: control.constraints.nrows() as isize - M as isize,
        kinematic,
        losable_legs,
    };

    let verdict = if !reach.consistent {
        PlatformVerdict::Inconsistent
    } else if !control.controlled {
        PlatformVerdict::Uncontrolled
    } else if full {
        PlatformVerdict::Full
    } else {
        PlatformVerdict::Partial
    };
    Ok(PlatformAnalysis {
        roles: roles.clone(),
        control,
        reach,
        legs,
        redundancy,
        verdict,
    })
}

/// The platform-level analysis of a manipulator at a configuration after `failures`, for
/// the required twist `v` (at P, base frame, m/s and rad/s). `scale:K` failures run at `K`
/// times the joint's eq. 24 rate for `v` (minimum norm, no weights).
pub fn analyse<const M: usize>(
    robot: &Manipulator<M>,
    config: &Configuration,
    v: &Twist<M>,
    failures: &[Failure],
    opts: &PlatformOptions,
) -> Result<PlatformAnalysis<M>, PlatformError> {
    if config.q.len() != robot.legs().len() {
        return Err(PlatformError::Mismatch {
            what: "legs in the configuration",
            expected: robot.legs().len(),
            got: config.q.len(),
        });
    }
    let jacobians = robot.leg_jacobians(config);
    let planned = if failures
        .iter()
        .any(|f| matches!(f.mode, FailureMode::Scaled(_)))
    {
        let ro = RecoveryOptions {
            tolerances: opts.tolerances,
            ..RecoveryOptions::default()
        };
        Some(
            jacobians
                .iter()
                .map(|j| joint_rates(j, v, &ro))
                .collect::<Result<Vec<_>, _>>()?,
        )
    } else {
        None
    };
    let roles = joint_roles(robot.legs(), failures, planned.as_deref())?;
    analyse_roles(&jacobians, &roles, v, opts)
}

/// A failure mode as a family, for surveys of every single failure (`inspect --modes`,
/// `map --modes`): `jam` (velocity 0), `free` (an active joint reduced to passive),
/// `broken` (a leg lost).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ModeFamily {
    /// Jammed joints (any joint).
    Jam,
    /// Freed active joints.
    Free,
    /// Broken legs.
    Broken,
}

impl ModeFamily {
    /// `"jam"`, `"free"` or `"broken"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ModeFamily::Jam => "jam",
            ModeFamily::Free => "free",
            ModeFamily::Broken => "broken",
        }
    }

    /// Reads `jam`, `free` or `broken`.
    pub fn parse(text: &str) -> Result<ModeFamily, FailureError> {
        match text.trim().to_ascii_lowercase().as_str() {
            "jam" => Ok(ModeFamily::Jam),
            "free" => Ok(ModeFamily::Free),
            "broken" => Ok(ModeFamily::Broken),
            _ => Err(FailureError::UnknownMode {
                text: text.trim().to_string(),
            }),
        }
    }

    fn mode(self) -> FailureMode {
        match self {
            ModeFamily::Jam => FailureMode::Jammed,
            ModeFamily::Free => FailureMode::Free,
            ModeFamily::Broken => FailureMode::Broken,
        }
    }
}

/// The failure sets a survey of mode `family` visits, of 1 up to `k` failures: for `jam`
/// every set of up to `k` joints of one leg, for `free` every set of up to `k` active
/// joints of one leg (legs in order, sets in the order of
/// [`crate::singularity::failure_sets`]), for `broken` every set of up to `k` legs short of
/// all of them (a broken leg is named by its first joint).
pub fn mode_failure_sets(legs: &[Leg], family: ModeFamily, k: usize) -> Vec<Vec<Failure>> {
    use crate::singularity::failure_sets;
    let mode = family.mode();
    let mut out = Vec::new();
    match family {
        ModeFamily::Jam | ModeFamily::Free => {
            for (i, leg) in legs.iter().enumerate() {
                let eligible: Vec<usize> = (0..leg.len())
                    .filter(|&j| family == ModeFamily::Jam || leg.joints[j].actuation.is_active())
                    .collect();
                for set in failure_sets(eligible.len(), k) {
                    out.push(
                        set.iter()
                            .map(|&c| Failure {
                                leg: i,
                                joint: eligible[c],
                                mode,
                            })
                            .collect(),
                    );
                }
            }
        }
        ModeFamily::Broken => {
            let n = legs.len();
            for set in failure_sets(n, k.min(n.saturating_sub(1))) {
                out.push(
                    set.iter()
                        .map(|&leg| Failure {
                            leg,
                            joint: 0,
                            mode,
                        })
                        .collect(),
                );
            }
        }
    }
    out
}

/// One failure set of a survey and its platform verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyEntry {
    /// The failures (all of the survey's mode).
    pub failures: Vec<Failure>,
    /// The platform verdict: for a required twist, that of [`analyse`]; without one, `full`
    /// when every twist stays achievable (controlled and no leg constrains the twist),
    /// `uncontrolled` when `rank C < M`, `partial` otherwise.
    pub verdict: PlatformVerdict,
    /// `rank C` after the failures.
    pub constraint_rank: usize,
}

/// Every failure set of one mode at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct ModeSurvey {
    /// The mode.
    pub family: ModeFamily,
    /// The sets, in the order of [`mode_failure_sets`].
    pub entries: Vec<SurveyEntry>,
    /// Single failures with verdict `full`.
    pub n_full_single: usize,
    /// Whether every single failure of the mode leaves the platform controlled with the
    /// required twist (or every twist) achievable: all single failures `full`.
    pub tolerant: bool,
}

/// The platform verdict of a failure set, and `rank C`: for the twist `v`, or without one
/// for every twist (see [`SurveyEntry::verdict`]).
pub fn survey_verdict<const M: usize>(
    jacobians: &[LegJacobian<M>],
    roles: &Roles,
    v: Option<&Twist<M>>,
    tol: &Tolerances,
) -> Result<(PlatformVerdict, usize), PlatformError> {
    let opts = PlatformOptions {
        task_weights: None,
        tolerances: *tol,
    };
    let zero = Twist::<M>::zeros();
    let a = analyse_inner(jacobians, roles, v.unwrap_or(&zero), &opts, false)?;
    let verdict = match v {
        Some(_) => a.verdict,
        None if !a.reach.consistent => PlatformVerdict::Inconsistent,
        None if !a.control.controlled => PlatformVerdict::Uncontrolled,
        None if a.reach.unconstrained => PlatformVerdict::Full,
        None => PlatformVerdict::Partial,
    };
    Ok((verdict, a.control.rank))
}

/// Surveys every failure set of up to `k` failures (`k = 0`: the single ones) of each
/// mode at a configuration (see [`mode_failure_sets`]), with the platform verdict of each, for the twist `v` (at P,
/// base frame) or for every twist.
pub fn survey<const M: usize>(
    robot: &Manipulator<M>,
    config: &Configuration,
    v: Option<&Twist<M>>,
    modes: &[ModeFamily],
    k: usize,
) -> Result<Vec<ModeSurvey>, PlatformError> {
    let jacobians = robot.leg_jacobians(config);
    let mut out = Vec::with_capacity(modes.len());
    for &family in modes {
        let mut entries = Vec::new();
        for failures in mode_failure_sets(robot.legs(), family, k.max(1)) {
            let roles = joint_roles(robot.legs(), &failures, None)?;
            let (verdict, constraint_rank) =
                survey_verdict(&jacobians, &roles, v, &robot.tolerances)?;
            entries.push(SurveyEntry {
                failures,
                verdict,
                constraint_rank,
            });
        }
        let singles: Vec<&SurveyEntry> = entries.iter().filter(|e| single(e)).collect();
        let n_full_single = singles
            .iter()
            .filter(|e| e.verdict == PlatformVerdict::Full)
            .count();
        let tolerant = n_full_single == singles.len();
        out.push(ModeSurvey {
            family,
            entries,
            n_full_single,
            tolerant,
        });
    }
    Ok(out)
}

fn single(e: &SurveyEntry) -> bool {
    e.failures.len() == 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{load, AnyManipulator};
    use nalgebra::Vector3;

    fn planar(name: &str) -> Manipulator<3> {
        match load(name).unwrap().manipulator {
            AnyManipulator::Planar(m) => m,
            AnyManipulator::Spatial(_) => unreachable!(),
        }
    }

    fn at(robot: &Manipulator<3>, x: f64, y: f64, phi_deg: f64) -> Configuration {
        let pose = robot.pose(&Vector3::new(x, y, phi_deg.to_radians()));
        robot.inverse_kinematics(&pose, &[], None).unwrap()
    }

    fn opts(robot: &Manipulator<3>) -> PlatformOptions {
        PlatformOptions {
            task_weights: None,
            tolerances: robot.tolerances,
        }
    }

    fn fail(leg: usize, robot: &Manipulator<3>, joint: &str, mode: FailureMode) -> Failure {
        Failure {
            leg,
            joint: robot.legs()[leg].joint_index(joint).unwrap(),
            mode,
        }
    }

    const V: [f64; 3] = [1.0, 2.0, 0.873];

    #[test]
    fn healthy_3rpr_is_controlled_and_gives_back_v() {
        let r = planar("paper-3rpr");
        let c = at(&r, 0.3, -0.2, -30.0);
        let v = Vector3::from(V);
        let a = analyse(&r, &c, &v, &[], &opts(&r)).unwrap();
        assert_eq!(a.verdict, PlatformVerdict::Full);
        assert_eq!(a.control.rank, 3);
        // One row per leg: the leg line through A_i and B_i (eq. 19), 3 - 3 = 0.
        assert_eq!(a.redundancy.actuation, 0);
        assert_eq!(a.redundancy.kinematic, vec![Some(0); 3]);
        // Losing any leg of a non-redundant 3-RPR leaves rank 2.
        assert!(a.redundancy.losable_legs.is_empty());
        assert!((a.reach.v - v).amax() < 1e-12);
    }

    /// 3-RPR, actuator l_i free: leg i has only uncommanded joints, its J_u is the whole
    /// (regular) leg Jacobian, its left null space is empty, so C keeps the two rows of
    /// the other legs: rank 2, one uncontrolled direction, which is the twist the two
    /// remaining leg lines do not see: orthogonal to both rows.
    #[test]
    fn rpr_free_actuator_leaves_one_uncontrolled_direction() {
        let r = planar("paper-3rpr");
        let c = at(&r, 0.3, -0.2, -30.0);
        let v = Vector3::from(V);
        for leg in 0..3 {
            let f = fail(leg, &r, "l", FailureMode::Free);
            let a = analyse(&r, &c, &v, &[f], &opts(&r)).unwrap();
            assert_eq!(a.control.rank, 2, "leg {leg}");
            assert_eq!(a.control.uncontrolled.len(), 1);
            assert_eq!(a.verdict, PlatformVerdict::Uncontrolled);
            let u = a.control.uncontrolled[0];
            assert!((u.norm() - 1.0).abs() < 1e-12);
            assert!(
                (&a.control.constraints * DVector::from_column_slice(u.as_slice())).amax() < 1e-12
            );
            assert!(a.control.row_leg.iter().all(|&l| l != leg));
        }
    }

    /// 3-PRPR (Fig. 2a), rail d_i free: leg i's uncommanded columns are d (1, 0, 0),
    /// alpha and beta, three independent columns at a regular pose, so leg i gives no
    /// constraint row: rank 2. Its jam: J_nf = [alpha, l, beta] is the 3-RPR leg
    /// Jacobian, of rank 3, so A_i is the whole plane of twists and V is reached.
    #[test]
    fn prpr_free_rail_uncontrolled_and_its_jam_full() {
        let r = planar("paper-3prpr");
        let v = Vector3::from(V);
        for (x, y) in [(1.0, 0.5), (-0.7, 0.3), (0.2, -0.9)] {
            let c = at(&r, x, y, -30.0);
            for leg in 0..3 {
                let free = fail(leg, &r, "d", FailureMode::Free);
                let a = analyse(&r, &c, &v, &[free], &opts(&r)).unwrap();
                assert_eq!(a.control.rank, 2);
                assert!(!a.control.row_leg.contains(&leg));
                assert_eq!(a.verdict, PlatformVerdict::Uncontrolled);
                let jam = fail(leg, &r, "d", FailureMode::Jammed);
                let a = analyse(&r, &c, &v, &[jam], &opts(&r)).unwrap();
                assert_eq!(a.verdict, PlatformVerdict::Full, "{x} {y} leg {leg}");
                assert!(a.reach.unconstrained);
            }
        }
    }

    /// Fig. 2(c), 3-RPR with alpha_i and l_i active: a healthy leg has one passive column
    /// (beta), so c_i = 2 and C has 6 rows (actuation redundancy 3). Freeing one actuator
    /// of leg i leaves two uncommanded columns and c_i = 1: 2 + 2 + 1 = 5 rows of rank 3,
    /// and with no fixed joint every leg allows every twist: full. A jammed beta (passive)
    /// leaves leg i with J_nf = [alpha, l], a plane of twists: partial for a V outside it.
    #[test]
    fn fig2c_free_actuators_controlled_passive_jam_partial() {
        let r = planar("paper-fig2c");
        let v = Vector3::from(V);
        let c = at(&r, 0.3, -0.2, -30.0);
        let a = analyse(&r, &c, &v, &[], &opts(&r)).unwrap();
        assert_eq!(a.redundancy.actuation, 3);
        assert_eq!(a.redundancy.losable_legs, vec![0, 1, 2]);
        for leg in 0..3 {
            for joint in ["alpha", "l"] {
                let f = fail(leg, &r, joint, FailureMode::Free);
                let a = analyse(&r, &c, &v, &[f], &opts(&r)).unwrap();
                assert_eq!(a.control.constraints.nrows(), 5);
                assert_eq!(a.control.rank, 3);
                assert_eq!(a.verdict, PlatformVerdict::Full, "leg {leg} {joint}");
            }
            let f = fail(leg, &r, "beta", FailureMode::Jammed);
            let a = analyse(&r, &c, &v, &[f], &opts(&r)).unwrap();
            assert!(a.control.controlled);
            assert_eq!(a.verdict, PlatformVerdict::Partial);
            // V* lies in leg i's plane range(J_nf) and is the orthogonal projection of V.
            let j = &r.leg_jacobians(&c)[leg];
            let jnf = columns(j, &[0, 1]);
            let proj = &jnf * pinv(&jnf, &r.tolerances).unwrap().inverse;
            let want = &proj * DVector::from_column_slice(v.as_slice());
            assert!((DVector::from_column_slice(a.reach.v.as_slice()) - want).amax() < 1e-12);
        }
    }

    /// Fig. 2(b), four PRPR legs: each healthy leg gives one row (the line of the leg
    /// through B_i), four rows of rank 3; any three of the lines are not concurrent at
    /// these poses, so losing any one leg keeps control.
    #[test]
    fn fig2b_any_one_leg_can_be_lost() {
        let r = planar("paper-fig2b");
        let v = Vector3::from(V);
        for (x, y) in [(0.0, 0.0), (0.4, -0.3), (-0.6, 0.5)] {
            let c = at(&r, x, y, -30.0);
            let a = analyse(&r, &c, &v, &[], &opts(&r)).unwrap();
            assert_eq!(a.redundancy.actuation, 1);
            assert_eq!(a.redundancy.losable_legs, vec![0, 1, 2, 3]);
            for leg in 0..4 {
                let f = fail(leg, &r, "l", FailureMode::Broken);
                let a = analyse(&r, &c, &v, &[f], &opts(&r)).unwrap();
                assert!(a.control.controlled, "{x} {y} leg {leg}");
                assert_eq!(a.verdict, PlatformVerdict::Full);
                assert_eq!(a.legs.len(), 3);
            }
        }
    }

    #[test]
    fn no_leg_left_and_free_on_passive_are_errors() {
        let r = planar("paper-3rpr");
        let c = at(&r, 0.0, 0.0, -30.0);
        let v = Vector3::from(V);
        let all: Vec<Failure> = (0..3)
            .map(|leg| fail(leg, &r, "alpha", FailureMode::Broken))
            .collect();
        assert_eq!(
            analyse(&r, &c, &v, &all, &opts(&r)).unwrap_err(),
            PlatformError::Failure(FailureError::NoLegLeft { legs: 3 })
        );
        let f = fail(0, &r, "beta", FailureMode::Free);
        assert!(matches!(
            analyse(&r, &c, &v, &[f], &opts(&r)).unwrap_err(),
            PlatformError::Failure(FailureError::FreeOnPassive { leg: 1, .. })
        ));
    }

    /// Fixed rates that cannot hold together: every joint of leg 1 at rate 0 allows only
    /// V = 0 (A_1 = {0}); every joint of leg 2 at 1 rad/s or m/s allows only
    /// J_2 [1, 1, 1] != 0. No common twist: A V = b has no solution, the mechanism binds.
    #[test]
    fn contradicting_fixed_rates_are_inconsistent() {
        let r = planar("paper-3rpr");
        let c = at(&r, 0.3, -0.2, -30.0);
        let v = Vector3::from(V);
        let mut fs = Vec::new();
        for (leg, rate) in [(0, 0.0), (1, 1.0)] {
            for joint in ["alpha", "l", "beta"] {
                fs.push(fail(leg, &r, joint, FailureMode::Velocity(rate)));
            }
        }
        let a = analyse(&r, &c, &v, &fs, &opts(&r)).unwrap();
        assert!(!a.reach.consistent);
        assert_eq!(a.verdict, PlatformVerdict::Inconsistent);
    }

    /// A task weight moves the error to the cheap components: with leg 1's beta jammed on
    /// Fig. 2(c) (a plane of twists, one row q^T V = 0), a heavy weight on wz keeps
    /// dV_wz near zero.
    #[test]
    fn task_weight_puts_orientation_first() {
        let r = planar("paper-fig2c");
        let c = at(&r, 0.3, -0.2, -30.0);
        let v = Vector3::from(V);
        let f = fail(0, &r, "beta", FailureMode::Jammed);
        let plain = analyse(&r, &c, &v, &[f], &opts(&r)).unwrap();
        let mut o = opts(&r);
        o.task_weights = Some(vec![1.0, 1.0, 1e6]);
        let heavy = analyse(&r, &c, &v, &[f], &o).unwrap();
        assert!(heavy.reach.dv[2].abs() < 1e-4 * plain.reach.dv.amax());
        assert!(heavy.reach.dv[2].abs() < plain.reach.dv[2].abs());
        // Both reachable: the single row holds.
        let q = plain.reach.rows.row(0);
        for a in [&plain, &heavy] {
            let vs = DVector::from_column_slice(a.reach.v.as_slice());
            assert!((q * vs)[0].abs() < 1e-12);
        }
        o.task_weights = Some(vec![1.0, 0.0, 1.0]);
        assert!(matches!(
            analyse(&r, &c, &v, &[f], &o).unwrap_err(),
            PlatformError::BadTaskWeights { .. }
        ));
    }
}
