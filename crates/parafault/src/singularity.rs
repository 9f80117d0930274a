//! Leg singularities and monitoring (sec. 3.2-3.3) and the fault-tolerance measures of
//! every failure set.
//!
//! Per leg (`M x l` Jacobian `J` of eq. 3): the singular values of `J`, its rank (a
//! singular value counts when `sigma_k > Tolerances::rank_threshold(sigma_1)`), the
//! condition number `sigma_1 / sigma_M` and whether the leg is singular (rank < M,
//! sec. 3.2), and for a required twist `V` the paper's `V_perp = (I - J J^#) V` (sec. 3.2,
//! 3.3): zero when the leg allows `V`.
//!
//! Per failure set `F` of locked (jammed) joints: the reduced Jacobian `J_f` of eq. 7,
//! its rank, `sigma_min` (the M-th singular value of the `M x (l - |F|)` matrix of healthy
//! columns, 0 when fewer than M columns remain; the worst case over single failures is
//! the measure of Maciejewski and Roberts), the relative manipulability
//! `r = sqrt(det(J_f J_f^T) / det(J J^T))` over the healthy columns and, with a twist,
//! `V_perp = (I - J_f J_f^#) V` (eq. 14-15) and the verdict. For a jam `V_perp` is
//! exactly the remaining error `dV_r` of eq. 11 (`docs/paper-values.md`, "why dV_r = V_perp for
//! a jam"), so the verdict here is that of [`crate::recovery::recover`] for the same jams.
//!
//! The manipulator level is [`Manipulator::control`] (the stacked `N_i^T` of note 4 of
//! `docs/paper-values.md`, rank M = controlled, the Jacobian of eq. 1 where it exists) plus
//! [`inspect`], which puts everything together at one pose. The paper's manipulator test
//! `(I - J^# J) V` is zero at every regular pose and is not used (note 4).
//!
//! [`failure_measures`] is the reference that faster kernels (workspace maps) must match:
//! it enumerates the failure sets in the order of [`failure_sets`] and uses the Jacobi
//! SVD of [`crate::linalg`] for every number.

use nalgebra::DMatrix;
use thiserror::Error;

use crate::leg::LegJacobian;
use crate::linalg::{pinv, singular_values, LinalgError, Tolerances};
use crate::manipulator::{Configuration, Control, Manipulator};
use crate::recovery::{to_dmatrix, Verdict};
use crate::screw::Twist;

/// Errors of the singularity and measure computations.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SingularityError {
    /// The linear algebra failed (a non-finite Jacobian entry).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// The twist has a NaN or infinite component.
    #[error("twist has a non-finite component")]
    NonFiniteTwist,
    /// A failure set names a joint the leg does not have, or one joint twice.
    #[error(
        "failure set {joints:?} (from 0) is not a set of distinct joints of a leg with {l} joints"
    )]
    BadFailureSet {
        /// The joints given (from 0).
        joints: Vec<usize>,
        /// Number of joints of the leg.
        l: usize,
    },
    /// The configuration does not fit the manipulator (wrong number of legs).
    #[error("configuration has {got} legs, the manipulator {expected}")]
    WrongConfiguration {
        /// Legs of the manipulator.
        expected: usize,
        /// Legs in the configuration.
        got: usize,
    },
}

/// Singularity analysis of one leg at one pose (sec. 3.2).
#[derive(Clone, Debug, PartialEq)]
pub struct LegSingularity<const M: usize> {
    /// Singular values of `J` (eq. 3), descending, length `min(M, l)`.
    pub singular_values: Vec<f64>,
    /// Numerical rank of `J`.
    pub rank: usize,
    /// `sigma_1 / sigma_M`; `f64::INFINITY` when the leg is singular (rank < M).
    pub condition: f64,
    /// Whether the leg has lost a degree of freedom: rank < M (sec. 3.2).
    pub singular: bool,
    /// With a twist: `V_perp = (I - J J^#) V` at P, base frame (m/s, rad/s); zero when
    /// the leg allows `V` (sec. 3.2-3.3).
    pub v_perp: Option<Twist<M>>,
    /// With a twist: whether every component of `v_perp` is zero by
    /// `Tolerances::is_zero(x, |V|_inf)`.
    pub allows_twist: Option<bool>,
}

/// The measures of one failure set of one leg: its joints locked (jammed).
#[derive(Clone, Debug, PartialEq)]
pub struct FailureMeasure {
    /// The failed joints, from 0, ascending.
    pub joints: Vec<usize>,
    /// Rank of `J_f` (eq. 7), threshold relative to the largest singular value of `J_f`.
    pub rank: usize,
    /// The M-th singular value of the healthy columns of `J_f` (0 with fewer than M of them).
    pub sigma_min: f64,
    /// `r = sqrt(det(J_f J_f^T) / det(J J^T))` = `prod_{k<=M} sigma_k(J_f) / prod_{k<=M}
    /// sigma_k(J)`: 1 with no failure, 0 when `J_f` loses rank. When the leg itself is
    /// singular (rank J < M) the ratio is 0/0 and is reported as 0.
    pub relative_manipulability: f64,
    /// With a twist: `Full` when `V_perp` (eq. 14-15) is zero, i.e. the healthy joints
    /// recover the jams completely (eq. 11), `Partial` otherwise. Zero means every
    /// component has `|x| <= zero_atol + zero_rtol * |V|_inf` ([`Tolerances::is_zero`]
    /// at the scale `|V|_inf`); `V_perp` is computed with the SVD pseudo-inverse of the
    /// healthy columns at the rank threshold of `rank`.
    pub verdict: Option<Verdict>,
    /// With a twist: Euclidean norm of `V_perp = (I - J_f J_f^#) V` (mixed m/s and rad/s,
    /// as the twist itself).
    pub v_perp_norm: Option<f64>,
}

/// The failure sets of a leg with `l` joints, of 1 up to `k` joints (at most `l`), in the
/// documented order: all single joints in joint order, then all pairs in lexicographic
/// order, then triples, and so on. Joints from 0. `k = 0` gives no set.
///
/// For `l = 4, k = 2`: `[0], [1], [2], [3], [0,1], [0,2], [0,3], [1,2], [1,3], [2,3]`.
pub fn failure_sets(l: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for size in 1..=k.min(l) {
        let mut c: Vec<usize> = (0..size).collect();
        loop {
            out.push(c.clone());
            // next combination in lexicographic order
            let mut i = size;
            let mut advanced = false;
            while i > 0 {
                i -= 1;
                if c[i] < l - size + i {
                    c[i] += 1;
                    for j in i + 1..size {
                        c[j] = c[j - 1] + 1;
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
    out
}

fn check_twist<const M: usize>(v: Option<&Twist<M>>) -> Result<(), SingularityError> {
    match v {
        Some(v) if v.iter().any(|x| !x.is_finite()) => Err(SingularityError::NonFiniteTwist),
        _ => Ok(()),
    }
}

/// Product of the first `M` singular values (0 for missing ones).
fn volume(sv: &[f64], m: usize) -> f64 {
    (0..m).map(|k| sv.get(k).copied().unwrap_or(0.0)).product()
}

/// Singularity analysis of one leg (sec. 3.2): singular values, rank, condition number,
/// and with a twist `V` (at P, base frame, m/s and rad/s) the paper's `V_perp`.
///
/// # Errors
///
/// [`SingularityError::Linalg`] when an SVD fails, [`SingularityError::NonFiniteTwist`]
/// for a non-finite twist.
pub fn leg_singularity<const M: usize>(
    j: &LegJacobian<M>,
    twist: Option<&Twist<M>>,
    tol: &Tolerances,
) -> Result<LegSingularity<M>, SingularityError> {
    check_twist(twist)?;
    let a = to_dmatrix(j);
    let g = pinv(&a, tol)?;
    let sv: Vec<f64> = g.singular_values.iter().copied().collect();
    let rank = g.rank;
    let singular = rank < M;
    let condition = if singular {
        f64::INFINITY
    } else {
        sv[0] / sv[M - 1]
    };
    let (v_perp, allows) = match twist {
        Some(v) => {
            let vd = nalgebra::DVector::from_column_slice(v.as_slice());
            let p = &a * (&g.inverse * &vd);
            let vp = Twist::<M>::from_fn(|r, _| v[r] - p[r]);
            let scale = v.amax();
            (Some(vp), Some(vp.iter().all(|x| tol.is_zero(*x, scale))))
        }
        None => (None, None),
    };
    Ok(LegSingularity {
        singular_values: sv,
        rank,
        condition,
        singular,
        v_perp,
        allows_twist: allows,
    })
}

/// The measures of one failure set (`joints` from 0, distinct; empty = no failure, which
/// gives `r = 1` at a regular leg). `twist`: the required `V` at P, base frame.
///
/// # Errors
///
/// [`SingularityError::BadFailureSet`] for joints that do not exist or repeat,
/// [`SingularityError::NonFiniteTwist`] for a non-finite twist,
/// [`SingularityError::Linalg`] when an SVD fails.
pub fn failure_measure<const M: usize>(
    j: &LegJacobian<M>,
    joints: &[usize],
    twist: Option<&Twist<M>>,
    tol: &Tolerances,
) -> Result<FailureMeasure, SingularityError> {
    check_twist(twist)?;
    let l = j.ncols();
    let bad = || SingularityError::BadFailureSet {
        joints: joints.to_vec(),
        l,
    };
    for (i, &h) in joints.iter().enumerate() {
        if h >= l || joints[..i].contains(&h) {
            return Err(bad());
        }
    }
    let full_sv = singular_values(&to_dmatrix(j))?;
    let full_sv: Vec<f64> = full_sv.iter().copied().collect();
    measure_with(j, &full_sv, joints, twist, tol)
}

fn measure_with<const M: usize>(
    j: &LegJacobian<M>,
    full_sv: &[f64],
    joints: &[usize],
    twist: Option<&Twist<M>>,
    tol: &Tolerances,
) -> Result<FailureMeasure, SingularityError> {
    let l = j.ncols();
    let healthy: Vec<usize> = (0..l).filter(|k| !joints.contains(k)).collect();
    let a = DMatrix::from_fn(M, healthy.len(), |r, c| j[(r, healthy[c])]);
    let g = pinv(&a, tol)?;
    let sv: Vec<f64> = g.singular_values.iter().copied().collect();
    let sigma_min = sv.get(M - 1).copied().unwrap_or(0.0);
    let full_rank = pinv_rank_from(full_sv, tol) == M;
    let relative_manipulability = if full_rank {
        volume(&sv, M) / volume(full_sv, M)
    } else {
        0.0
    };
    let (verdict, v_perp_norm) = match twist {
        Some(v) => {
            let vd = nalgebra::DVector::from_column_slice(v.as_slice());
            let vp = &vd - &a * (&g.inverse * &vd);
            let scale = v.amax();
            let full = vp.iter().all(|x| tol.is_zero(*x, scale));
            (
                Some(if full {
                    Verdict::Full
                } else {
                    Verdict::Partial
                }),
                Some(vp.norm()),
            )
        }
        None => (None, None),
    };
    let mut sorted = joints.to_vec();
    sorted.sort_unstable();
    Ok(FailureMeasure {
        joints: sorted,
        rank: g.rank,
        sigma_min,
        relative_manipulability,
        verdict,
        v_perp_norm,
    })
}

/// Rank from descending singular values with the rule of [`Tolerances::rank_threshold`].
fn pinv_rank_from(sv: &[f64], tol: &Tolerances) -> usize {
    let s1 = sv.first().copied().unwrap_or(0.0);
    let t = tol.rank_threshold(s1);
    sv.iter().filter(|&&s| s > t).count()
}

/// The measures of every failure set of up to `k` joints of a leg (`M x l` Jacobian `J`,
/// eq. 3), in the order of [`failure_sets`]`(l, k)`. With a twist `V` (at P, base frame)
/// each set also gets its verdict and `|V_perp|`. This is the per-pose reference of the
/// fault-tolerance measures.
///
/// # Errors
///
/// As [`failure_measure`].
pub fn failure_measures<const M: usize>(
    j: &LegJacobian<M>,
    k: usize,
    twist: Option<&Twist<M>>,
    tol: &Tolerances,
) -> Result<Vec<FailureMeasure>, SingularityError> {
    check_twist(twist)?;
    let full_sv = singular_values(&to_dmatrix(j))?;
    let full_sv: Vec<f64> = full_sv.iter().copied().collect();
    failure_sets(j.ncols(), k)
        .iter()
        .map(|s| measure_with(j, &full_sv, s, twist, tol))
        .collect()
}

/// Worst case over the single failures of some legs: `(min sigma_min, min r)` over every
/// measure with exactly one joint. `(inf, inf)` when there is none.
pub fn worst_single_failure<'a>(
    measures: impl IntoIterator<Item = &'a FailureMeasure>,
) -> (f64, f64) {
    let mut s = f64::INFINITY;
    let mut r = f64::INFINITY;
    for m in measures.into_iter().filter(|m| m.joints.len() == 1) {
        s = s.min(m.sigma_min);
        r = r.min(m.relative_manipulability);
    }
    (s, r)
}

/// One leg at one pose: its Jacobian, singularity analysis and failure measures.
#[derive(Clone, Debug)]
pub struct LegInspection<const M: usize> {
    /// Leg index, from 0.
    pub leg: usize,
    /// The leg Jacobian `J` (eq. 3).
    pub jacobian: LegJacobian<M>,
    /// Singular values, rank, condition, `V_perp`.
    pub singularity: LegSingularity<M>,
    /// Every failure set of up to `k` joints, order of [`failure_sets`].
    pub failures: Vec<FailureMeasure>,
}

/// Everything of sec. 3.2-3.3 and the measures at one pose.
#[derive(Clone, Debug)]
pub struct PoseInspection<const M: usize> {
    /// Per leg, in model order.
    pub legs: Vec<LegInspection<M>>,
    /// Control analysis (note 4): stacked `N_i^T`, rank, controlled, eq. 1 Jacobian.
    pub control: Control<M>,
    /// With a twist: the platform may have `V` under control of the active joints: every
    /// leg allows `V` (its `V_perp` is zero) and the platform is controlled (note 4).
    pub allows_twist: Option<bool>,
    /// Minimum over all legs and single failures of `sigma_min` (Maciejewski and Roberts).
    pub worst_single_failure_sigma_min: f64,
    /// Minimum over all legs and single failures of the relative manipulability.
    pub min_single_failure_relative_manipulability: f64,
}

/// Inspects a manipulator at a configuration: every leg's singularity analysis and
/// failure measures (sets of up to `k` joints), the control analysis of note 4 and, with a
/// twist `V` (at P, base frame), whether the platform may have it. Tolerances are the
/// manipulator's.
///
/// # Errors
///
/// [`SingularityError::WrongConfiguration`] when the configuration does not fit the
/// manipulator; otherwise as [`leg_singularity`].
pub fn inspect<const M: usize>(
    robot: &Manipulator<M>,
    config: &Configuration,
    twist: Option<&Twist<M>>,
    k: usize,
) -> Result<PoseInspection<M>, SingularityError> {
    check_twist(twist)?;
    let tol = &robot.tolerances;
    if config.q.len() != robot.legs().len() {
        return Err(SingularityError::WrongConfiguration {
            expected: robot.legs().len(),
            got: config.q.len(),
        });
    }
    let mut legs = Vec::with_capacity(robot.legs().len());
    for (i, j) in robot.leg_jacobians(config).into_iter().enumerate() {
        let singularity = leg_singularity(&j, twist, tol)?;
        let failures = failure_measures(&j, k, twist, tol)?;
        legs.push(LegInspection {
            leg: i,
            jacobian: j,
            singularity,
            failures,
        });
    }
    let control = robot.control(config)?;
    let allows_twist = twist.map(|_| {
        control.controlled
            && legs
                .iter()
                .all(|l| l.singularity.allows_twist.unwrap_or(false))
    });
    let (s, r) = worst_single_failure(legs.iter().flat_map(|l| l.failures.iter()));
    Ok(PoseInspection {
        legs,
        control,
        allows_twist,
        worst_single_failure_sigma_min: s,
        min_single_failure_relative_manipulability: r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_sets_order() {
        let s = failure_sets(4, 2);
        let want: Vec<Vec<usize>> = vec![
            vec![0],
            vec![1],
            vec![2],
            vec![3],
            vec![0, 1],
            vec![0, 2],
            vec![0, 3],
            vec![1, 2],
            vec![1, 3],
            vec![2, 3],
        ];
        assert_eq!(s, want);
        assert_eq!(failure_sets(3, 5).len(), 3 + 3 + 1);
        assert!(failure_sets(3, 0).is_empty());
        assert_eq!(failure_sets(5, 3).len(), 5 + 10 + 10);
    }
}
