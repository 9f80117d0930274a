//! Recovering lost velocity on a leg (sec. 3.1, eq. 4-16).
//!
//! Given a leg Jacobian `J` (`M x l`, eq. 3), the required platform twist `V` and the
//! failed joints with their actual velocities, this computes every quantity of sec. 3.1:
//! `q_dot` (eq. 24), `q_dot_f` and `V_f` (eq. 4), `dV_f` (eq. 5), `J_f` (eq. 7),
//! `V_perp` (eq. 14-15), `dq_corr` (eq. 9, 13), `q_dot_r` and `V_r` (eq. 6), `dV_r`
//! (eq. 8, 11) and eq. 16 as printed.
//!
//! The verdict comes from `dV_r`, not from `V_perp`: they agree for jams, but when a
//! failed joint still moves only `dV_r` is right (note 1 of `docs/paper-values.md`).

use nalgebra::{Const, DMatrix, DVector, Dyn, OMatrix};
use serde::Serialize;
use thiserror::Error;

use crate::failure::{validate, FailureError, JointFailure};
use crate::leg::LegJacobian;
use crate::linalg::{generalized_inverse, GeneralizedInverse, LinalgError, Tolerances};
use crate::manipulator::{Configuration, Manipulator};
use crate::screw::Twist;

/// Whether the healthy joints can give back the whole required twist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// `dV_r = 0`: the platform keeps its twist (eq. 15, and eq. 11 in general).
    Full,
    /// `dV_r != 0`: part of the twist is lost (eq. 14).
    Partial,
}

impl Verdict {
    /// The worse of two verdicts.
    pub fn worst(self, other: Verdict) -> Verdict {
        if self == Verdict::Partial || other == Verdict::Partial {
            Verdict::Partial
        } else {
            Verdict::Full
        }
    }

    /// `"full"` or `"partial"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Full => "full",
            Verdict::Partial => "partial",
        }
    }
}

/// Errors of the recovery computation.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RecoveryError {
    /// The failure set does not fit the leg.
    #[error(transparent)]
    Failure(#[from] FailureError),
    /// The linear algebra failed (non-finite input or bad weights).
    #[error(transparent)]
    Linalg(#[from] LinalgError),
    /// Finite inputs so large that the result overflows (a NaN or infinity in `what`).
    #[error("the {what} overflows: the twist or the joint velocities are too large")]
    Overflow {
        /// The first quantity that is not finite.
        what: &'static str,
    },
    /// A vector has the wrong length.
    #[error("{what} needs {expected} values, got {got}")]
    WrongLength {
        /// Which vector.
        what: &'static str,
        /// Length needed (number of joints of the leg).
        expected: usize,
        /// Length given.
        got: usize,
    },
}

/// Options of the recovery: joint weights (eq. 12), null-space vector (eq. 24), tolerances.
#[derive(Clone, Debug, Default)]
pub struct RecoveryOptions {
    /// Diagonal of the weighting matrix `W` of eq. 12, one positive entry per joint; the
    /// minimum-norm solutions then minimise `q_dot^T W^-1 q_dot`. `None`: `W = I`.
    pub weights: Option<Vec<f64>>,
    /// The arbitrary vector `lambda` of eq. 24 (one per joint), projected onto the null
    /// space of `J`. `None`: zero.
    pub lambda: Option<Vec<f64>>,
    /// Rank and verdict tolerances of the leg-level functions of this module, which have
    /// no manipulator. One owner: the manipulator's [`Manipulator::tolerances`] rule every
    /// manipulator-level computation ([`Manipulator::recover`], simulations, maps), which
    /// replace this field by them; [`Manipulator::recovery_options`] gives options carrying
    /// them for the leg-level functions.
    pub tolerances: Tolerances,
}

/// Every quantity of sec. 3.1 for one leg. Twists at P in the base frame (m/s, rad/s),
/// joint velocities in rad/s or m/s, in the leg's joint order.
#[derive(Clone, Debug, PartialEq)]
pub struct LegRecovery<const M: usize> {
    /// The leg Jacobian `J` (eq. 3) the recovery was computed with.
    pub jacobian: LegJacobian<M>,
    /// Required joint velocities `q_dot` (eq. 24, or as given).
    pub q_dot: DVector<f64>,
    /// Velocities after the failure, failed entries replaced by `q_dot_ch` (eq. 4).
    pub q_dot_f: DVector<f64>,
    /// Platform twist after the failure, `V_f = J q_dot_f` (eq. 4).
    pub v_f: Twist<M>,
    /// Lost twist `dV_f = V - V_f = J (q_dot - q_dot_f)` (eq. 5).
    pub dv_f: Twist<M>,
    /// Reduced Jacobian, failed columns zero (eq. 7).
    pub j_f: LegJacobian<M>,
    /// `V_perp = (I - J_f J_f^#) V` (eq. 14): the paper's criterion.
    pub v_perp: Twist<M>,
    /// Correction from the healthy joints, `dq_corr = J_f^# J (q_dot - q_dot_f)` (eq. 9, 13);
    /// zero at the failed joints.
    pub dq_corr: DVector<f64>,
    /// Recovered joint velocities `q_dot_f + dq_corr` (eq. 30).
    pub q_dot_r: DVector<f64>,
    /// Recovered twist `V_r = J q_dot_r` (eq. 6).
    pub v_r: Twist<M>,
    /// Remaining error `dV_r = V - V_r`, equal to `(I - J_f J_f^#) J (q_dot - q_dot_f)`
    /// (eq. 8, 11) whenever `V = J q_dot`.
    pub dv_r: Twist<M>,
    /// Eq. 16 as printed, `J_f J_f^# J (q_dot - q_dot_f)`: the part of the lost twist that
    /// the healthy joints could give back (equal to `dV_f` when `J_f` has full row rank).
    pub dv_f_held: Twist<M>,
    /// Rank of `J_f` (of `J_f W^1/2` with weights).
    pub rank_f: usize,
    /// `Full` when `dV_r` is zero within the tolerances.
    pub verdict: Verdict,
    /// Per twist component: whether it is fully recovered (`dV_r[k]` zero).
    pub recoverable: Vec<bool>,
}

/// `J` as a dynamic matrix (for the SVD layer).
pub fn to_dmatrix<const M: usize>(j: &LegJacobian<M>) -> DMatrix<f64> {
    DMatrix::from_column_slice(M, j.ncols(), j.as_slice())
}

fn inverse_of<const M: usize>(
    j: &LegJacobian<M>,
    opts: &RecoveryOptions,
) -> Result<(OMatrix<f64, Dyn, Const<M>>, GeneralizedInverse), RecoveryError> {
    if let Some(w) = &opts.weights {
        if w.len() != j.ncols() {
            return Err(RecoveryError::WrongLength {
                what: "weights",
                expected: j.ncols(),
                got: w.len(),
            });
        }
    }
    let g = generalized_inverse(&to_dmatrix(j), opts.weights.as_deref(), &opts.tolerances)?;
    let inv = OMatrix::<f64, Dyn, Const<M>>::from_column_slice_generic(
        Dyn(j.ncols()),
        Const::<M>,
        g.inverse.as_slice(),
    );
    Ok((inv, g))
}

/// Joint velocities for the twist `V`, eq. 24: `q_dot = J^# V + (I - J^# J) lambda`,
/// with `J^#` weighted by `W` (eq. 12) when weights are given. `J` is `M x l` (eq. 3), `V`
/// the required twist at P in the base frame (m/s, rad/s); the result has one entry per
/// joint (rad/s or m/s), the minimum-norm solution when `lambda` is `None`.
///
/// # Errors
///
/// [`RecoveryError::Linalg`] for a non-finite twist or `lambda` or bad weights,
/// [`RecoveryError::WrongLength`] when `weights` or `lambda` do not have one entry per
/// joint.
///
/// # Example
///
/// Sec. 4.2, eq. 25-26: leg 1 of the 3-PRPR, `V = [1, 1, 0]`.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::joint_rates;
/// let j = LegJacobian::<3>::from_row_slice(&[
///     1.0, 0.0, 1.0, 0.0, //
///     0.0, 2.0, 0.0, 0.25, //
///     0.0, 1.0, 0.0, 1.0,
/// ]);
/// let q_dot = joint_rates(&j, &Vector3::new(1.0, 1.0, 0.0), &RecoveryOptions::default())?;
/// // eq. 26: [0.500, 0.571, 0.500, -0.571]
/// for (got, want) in q_dot.iter().zip([0.5, 0.571, 0.5, -0.571]) {
///     assert!((got - want).abs() < 1e-3);
/// }
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn joint_rates<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    opts: &RecoveryOptions,
) -> Result<DVector<f64>, RecoveryError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(LinalgError::NonFinite.into());
    }
    let (inv, _) = inverse_of(j, opts)?;
    let mut q_dot = &inv * v;
    if let Some(lambda) = &opts.lambda {
        if lambda.len() != j.ncols() {
            return Err(RecoveryError::WrongLength {
                what: "lambda",
                expected: j.ncols(),
                got: lambda.len(),
            });
        }
        let lam = DVector::from_column_slice(lambda);
        if lam.iter().any(|x| !x.is_finite()) {
            return Err(LinalgError::NonFinite.into());
        }
        q_dot += &lam - &inv * (j * &lam);
    }
    Ok(q_dot)
}

/// Checks that `q_dot` has one entry per joint of `J`.
fn check_rates<const M: usize>(
    j: &LegJacobian<M>,
    q_dot: &DVector<f64>,
    what: &'static str,
) -> Result<(), RecoveryError> {
    if q_dot.len() != j.ncols() {
        return Err(RecoveryError::WrongLength {
            what,
            expected: j.ncols(),
            got: q_dot.len(),
        });
    }
    Ok(())
}

/// Eq. 4 on validated failures: the failed entries of `q_dot` replaced by their actual
/// velocities `q_dot_ch`.
fn replace_failed(q_dot: &DVector<f64>, failures: &[JointFailure]) -> DVector<f64> {
    let mut q_dot_f = q_dot.clone();
    for f in failures {
        if let Some(x) = q_dot_f.get_mut(f.joint) {
            *x = f.velocity;
        }
    }
    q_dot_f
}

/// Eq. 7 on validated failures: the failed columns of `J` set to zero.
fn zero_failed<const M: usize>(j: &LegJacobian<M>, failures: &[JointFailure]) -> LegJacobian<M> {
    let mut j_f = j.clone();
    for f in failures {
        if f.joint < j_f.ncols() {
            j_f.column_mut(f.joint).fill(0.0);
        }
    }
    j_f
}

/// Joint velocities after the failure, eq. 4: `q_dot_f` is `q_dot` with the entry of
/// each failed joint replaced by its actual velocity (rad/s or m/s; zero for a jam).
/// Joints numbered from 0.
///
/// # Errors
///
/// [`RecoveryError::Failure`] when a failed joint does not exist, is given twice or has a
/// non-finite velocity (errors name leg index 0: a lone vector belongs to no leg).
///
/// # Example
///
/// Sec. 4.2, eq. 27: joint d of leg 1 jammed.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::q_dot_f;
/// let q_dot = DVector::from_vec(vec![0.5, 0.571, 0.5, -0.571]); // eq. 26
/// let f = q_dot_f(&q_dot, &[JointFailure::jam(0)])?;
/// assert_eq!(f.as_slice(), &[0.0, 0.571, 0.5, -0.571]); // eq. 27
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn q_dot_f(
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
) -> Result<DVector<f64>, RecoveryError> {
    validate(0, q_dot.len(), failures)?;
    Ok(replace_failed(q_dot, failures))
}

/// The reduced Jacobian of eq. 7: `J_f` is the leg Jacobian `J` (`M x l`, eq. 3) with the
/// column of every failed joint set to zero (the failed joints no longer answer commands).
///
/// # Errors
///
/// [`RecoveryError::Failure`] when a failed joint does not exist, is given twice or has a
/// non-finite velocity (errors name leg index 0).
///
/// # Example
///
/// Sec. 4.2: eq. 25's `J1` with joint d jammed loses its first column.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::j_f;
/// let j = LegJacobian::<3>::from_row_slice(&[
///     1.0, 0.0, 1.0, 0.0, //
///     0.0, 2.0, 0.0, 0.25, //
///     0.0, 1.0, 0.0, 1.0,
/// ]);
/// let jf = j_f(&j, &[JointFailure::jam(0)])?;
/// assert_eq!(jf.column(0).as_slice(), &[0.0, 0.0, 0.0]);
/// assert_eq!(jf.column(2), j.column(2));
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn j_f<const M: usize>(
    j: &LegJacobian<M>,
    failures: &[JointFailure],
) -> Result<LegJacobian<M>, RecoveryError> {
    validate(0, j.ncols(), failures)?;
    Ok(zero_failed(j, failures))
}

/// The lost twist of eq. 5: `dV_f = J (q_dot - q_dot_f)`, the platform motion (at P, base
/// frame, m/s and rad/s) that the failed joints take away when the healthy joints keep
/// their velocities. Equals `V - V_f` (eq. 4) when `V = J q_dot`.
///
/// # Errors
///
/// [`RecoveryError::WrongLength`] when `q_dot` or `q_dot_f` does not have one entry per
/// column of `J`.
///
/// # Example
///
/// Sec. 4.2, eq. 26-28: jamming d of leg 1 loses `[0.5, 0, 0]` of `V = [1, 1, 0]`.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::dv_f;
/// let j = LegJacobian::<3>::from_row_slice(&[
///     1.0, 0.0, 1.0, 0.0, //
///     0.0, 2.0, 0.0, 0.25, //
///     0.0, 1.0, 0.0, 1.0,
/// ]);
/// let q_dot = DVector::from_vec(vec![0.5, 0.571, 0.5, -0.571]); // eq. 26
/// let q_dot_f = DVector::from_vec(vec![0.0, 0.571, 0.5, -0.571]); // eq. 27
/// let lost = dv_f(&j, &q_dot, &q_dot_f)?;
/// assert!((lost - Vector3::new(0.5, 0.0, 0.0)).amax() < 1e-12);
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn dv_f<const M: usize>(
    j: &LegJacobian<M>,
    q_dot: &DVector<f64>,
    q_dot_f: &DVector<f64>,
) -> Result<Twist<M>, RecoveryError> {
    check_rates(j, q_dot, "q_dot")?;
    check_rates(j, q_dot_f, "q_dot_f")?;
    Ok(j * (q_dot - q_dot_f))
}

/// The correction of eq. 9 (eq. 13 with weights): `dq_corr = J_f^# J (q_dot - q_dot_f)`,
/// the change of the healthy joints' velocities (rad/s or m/s, zero at failed joints) that
/// gives back as much of the lost twist as `range(J_f)` allows. `J_f` is the reduced
/// Jacobian of eq. 7 ([`j_f`]), `J^#` the generalized inverse of eq. 12 with the
/// weights of `opts`.
///
/// # Errors
///
/// [`RecoveryError::WrongLength`] for rate vectors or weights of the wrong length,
/// [`RecoveryError::Linalg`] when the inverse cannot be computed (non-finite entries).
///
/// # Example
///
/// Sec. 4.2, eq. 29: after jamming d, the leg's second prismatic joint l makes up for it.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::{dq_corr, j_f};
/// let j = LegJacobian::<3>::from_row_slice(&[
///     1.0, 0.0, 1.0, 0.0, //
///     0.0, 2.0, 0.0, 0.25, //
///     0.0, 1.0, 0.0, 1.0,
/// ]);
/// let jam = [JointFailure::jam(0)];
/// let q_dot = DVector::from_vec(vec![0.5, 0.571, 0.5, -0.571]); // eq. 26
/// let q_dot_f = DVector::from_vec(vec![0.0, 0.571, 0.5, -0.571]); // eq. 27
/// let corr = dq_corr(&j, &j_f(&j, &jam)?, &q_dot, &q_dot_f, &RecoveryOptions::default())?;
/// for (got, want) in corr.iter().zip([0.0, 0.0, 0.5, 0.0]) {
///     assert!((got - want).abs() < 1e-9); // eq. 29
/// }
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn dq_corr<const M: usize>(
    j: &LegJacobian<M>,
    j_f: &LegJacobian<M>,
    q_dot: &DVector<f64>,
    q_dot_f: &DVector<f64>,
    opts: &RecoveryOptions,
) -> Result<DVector<f64>, RecoveryError> {
    let lost = dv_f(j, q_dot, q_dot_f)?;
    let (jf_inv, _) = inverse_of(j_f, opts)?;
    Ok(&jf_inv * lost)
}

/// The remaining error of eq. 8: `dV_r = V - V_r` with `V_r = J q_dot_r` (eq. 6) and
/// `q_dot_r = q_dot_f + dq_corr` the recovered joint velocities (eq. 30). Equal to eq. 11,
/// `(I - J_f J_f^#) J (q_dot - q_dot_f)`, whenever `V = J q_dot`; when the leg cannot give
/// `V` at all (`V != J q_dot`) that shortfall shows here too. Twists at P, base frame.
///
/// # Errors
///
/// [`RecoveryError::WrongLength`] when `q_dot_r` does not have one entry per joint.
///
/// # Example
///
/// Sec. 4.2, eq. 30-31: the recovered rates give back `V = [1, 1, 0]` exactly.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::dv_r;
/// let j = LegJacobian::<3>::from_row_slice(&[
///     1.0, 0.0, 1.0, 0.0, //
///     0.0, 2.0, 0.0, 0.25, //
///     0.0, 1.0, 0.0, 1.0,
/// ]);
/// let q_dot_r = DVector::from_vec(vec![0.0, 4.0 / 7.0, 1.0, -4.0 / 7.0]); // eq. 30
/// let err = dv_r(&j, &Vector3::new(1.0, 1.0, 0.0), &q_dot_r)?;
/// assert!(err.amax() < 1e-12); // full recovery
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn dv_r<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot_r: &DVector<f64>,
) -> Result<Twist<M>, RecoveryError> {
    check_rates(j, q_dot_r, "q_dot_r")?;
    Ok(v - j * q_dot_r)
}

/// Eq. 16 as printed: `J_f J_f^# J (q_dot - q_dot_f)`, the part of the lost twist
/// `dV_f` (eq. 5) that lies in `range(J_f)`, i.e. what the healthy joints can give back
/// (note 3 of `docs/paper-values.md`). Equal to `dV_f` when `J_f` has full row rank
/// (eq. 32). Twist at P, base frame.
///
/// # Errors
///
/// As [`dq_corr`].
///
/// # Example
///
/// Sec. 4.2, eq. 32: `[0.5, 0, 0]`.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::{dv_f_held, j_f};
/// let j = LegJacobian::<3>::from_row_slice(&[
///     1.0, 0.0, 1.0, 0.0, //
///     0.0, 2.0, 0.0, 0.25, //
///     0.0, 1.0, 0.0, 1.0,
/// ]);
/// let q_dot = DVector::from_vec(vec![0.5, 0.571, 0.5, -0.571]); // eq. 26
/// let q_dot_f = DVector::from_vec(vec![0.0, 0.571, 0.5, -0.571]); // eq. 27
/// let jf = j_f(&j, &[JointFailure::jam(0)])?;
/// let held = dv_f_held(&j, &jf, &q_dot, &q_dot_f, &RecoveryOptions::default())?;
/// assert!((held - Vector3::new(0.5, 0.0, 0.0)).amax() < 1e-9);
/// # Ok::<(), parafault::recovery::RecoveryError>(())
/// ```
pub fn dv_f_held<const M: usize>(
    j: &LegJacobian<M>,
    j_f: &LegJacobian<M>,
    q_dot: &DVector<f64>,
    q_dot_f: &DVector<f64>,
    opts: &RecoveryOptions,
) -> Result<Twist<M>, RecoveryError> {
    let lost = dv_f(j, q_dot, q_dot_f)?;
    let (jf_inv, _) = inverse_of(j_f, opts)?;
    Ok((j_f * &jf_inv) * lost)
}

/// The whole of sec. 3.1 for one leg, `q_dot` from eq. 24.
///
/// # Errors
///
/// As [`joint_rates`] and [`recover_from_rates`].
pub fn recover<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    failures: &[JointFailure],
    opts: &RecoveryOptions,
) -> Result<LegRecovery<M>, RecoveryError> {
    let q_dot = joint_rates(j, v, opts)?;
    recover_from_rates(j, v, &q_dot, failures, opts)
}

/// The whole of sec. 3.1 for one leg, with the required joint velocities `q_dot` given
/// (as a simulation commands them). `V` is the twist the leg should produce; when
/// `V != J q_dot` (a singular leg that does not allow `V`) the difference shows in `dV_r`.
/// Failed joints are numbered from 0. Calls the equation functions of this module: eq. 4
/// ([`q_dot_f`]), 5 ([`dv_f`]), 7 ([`j_f`]), 9 ([`dq_corr`]), 8/11 ([`dv_r`]), 14
/// ([`v_perp`]) and 16 ([`dv_f_held`]), with `J_f^#` computed once.
///
/// # Errors
///
/// [`RecoveryError::WrongLength`] for a `q_dot`, weights or `lambda` of the wrong length;
/// [`RecoveryError::Failure`] for a failure set that does not fit the leg (a lone
/// Jacobian belongs to no leg: errors name leg index 0, use
/// [`Manipulator::recover`](crate::manipulator::Manipulator::recover) for the leg's own
/// index); [`RecoveryError::Linalg`] for non-finite input; [`RecoveryError::Overflow`] when
/// a result overflows.
pub fn recover_from_rates<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    opts: &RecoveryOptions,
) -> Result<LegRecovery<M>, RecoveryError> {
    check_rates(j, q_dot, "q_dot")?;
    validate(0, j.ncols(), failures)?;
    recover_validated(j, v, q_dot, failures, opts)
}

/// [`recover_from_rates`] on a failure set already validated against the leg.
fn recover_validated<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    opts: &RecoveryOptions,
) -> Result<LegRecovery<M>, RecoveryError> {
    let q_dot_f = replace_failed(q_dot, failures); // eq. 4
    let j_f = zero_failed(j, failures); // eq. 7
    let (jf_inv, g) = inverse_of(&j_f, opts)?;
    let projector = &j_f * &jf_inv; // J_f J_f^#, onto range(J_f)
    let lost = dv_f(j, q_dot, &q_dot_f)?; // J (q_dot - q_dot_f), eq. 5
    let v_f: Twist<M> = j * &q_dot_f; // eq. 4
    let dv_f = v - v_f;
    let v_perp = v - projector * v; // eq. 14
    let mut dq_corr = &jf_inv * lost; // eq. 9
    for f in failures {
        if let Some(x) = dq_corr.get_mut(f.joint) {
            *x = 0.0; // exactly zero already; keep it exact
        }
    }
    let q_dot_r = &q_dot_f + &dq_corr; // eq. 30
    let v_r: Twist<M> = j * &q_dot_r; // eq. 6
    let dv_r = dv_r(j, v, &q_dot_r)?; // eq. 8
    let dv_f_held = projector * lost; // eq. 16
    let outputs: [(&'static str, &[f64]); 9] = [
        ("joint velocity q_dot", q_dot.as_slice()),
        ("twist V_f", v_f.as_slice()),
        ("lost twist dV_f", dv_f.as_slice()),
        ("twist V_perp", v_perp.as_slice()),
        ("correction dq_corr", dq_corr.as_slice()),
        ("recovered joint velocity q_dot_r", q_dot_r.as_slice()),
        ("recovered twist V_r", v_r.as_slice()),
        ("remaining error dV_r", dv_r.as_slice()),
        ("eq. 16 twist", dv_f_held.as_slice()),
    ];
    if let Some((what, _)) = outputs
        .iter()
        .find(|(_, x)| x.iter().any(|y| !y.is_finite()))
    {
        return Err(RecoveryError::Overflow { what });
    }
    let tol = &opts.tolerances;
    let scale = v.amax() + lost.amax() + (j * q_dot).amax();
    let recoverable: Vec<bool> = dv_r.iter().map(|x| tol.is_zero(*x, scale)).collect();
    let verdict = if recoverable.iter().all(|&b| b) {
        Verdict::Full
    } else {
        Verdict::Partial
    };
    Ok(LegRecovery {
        jacobian: j.clone(),
        q_dot: q_dot.clone(),
        q_dot_f,
        v_f,
        dv_f,
        j_f,
        v_perp,
        dq_corr,
        q_dot_r,
        v_r,
        dv_r,
        dv_f_held,
        rank_f: g.rank,
        verdict,
        recoverable,
    })
}

/// `V_perp = (I - J J^#) V`, eq. 14: the part of the twist `V` (at P, base frame) outside
/// the range of `J`. With the reduced Jacobian `J_f` of eq. 7 ([`j_f`]) this is the paper's
/// full-recovery criterion (eq. 14-15: zero when the healthy joints can give `V` back; exact
/// for jams, see note 1 of `docs/paper-values.md`); with the leg Jacobian of a leg with no
/// failure it says whether the leg allows `V` at all (sec. 3.2-3.3).
///
/// # Errors
///
/// [`RecoveryError::WrongLength`] for weights of the wrong length,
/// [`RecoveryError::Linalg`] when the inverse cannot be computed (non-finite entries).
///
/// # Example
///
/// Table 1, case 2: leg 1 of the 3-PRPR at p = (1, 0.5), phi = -30 deg, revolute joints
/// alpha and beta jammed, `V = [1, 2, 0.873]`: the rotation cannot be recovered.
///
/// ```
/// use parafault::prelude::*;
/// use parafault::recovery::{j_f, v_perp};
/// let model = parafault::model::load("paper-3prpr")?;
/// let AnyManipulator::Planar(robot) = &model.manipulator else {
///     return Err("paper-3prpr is planar".into());
/// };
/// let pose = robot.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
/// let config = robot.inverse_kinematics(&pose, &[], None)?;
/// let j = robot.leg_jacobian(&config, 0).ok_or("leg 1")?;
/// let jf = j_f(&j, &[JointFailure::jam(1), JointFailure::jam(3)])?;
/// let vp = v_perp(&jf, &Vector3::new(1.0, 2.0, 0.873), &RecoveryOptions::default())?;
/// assert!((vp - Vector3::new(0.0, 0.0, 0.873)).amax() < 1e-3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn v_perp<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    opts: &RecoveryOptions,
) -> Result<Twist<M>, RecoveryError> {
    let (inv, _) = inverse_of(j, opts)?;
    Ok(v - j * (&inv * v))
}

/// Result of failures on one or several legs: each failed leg analysed, the worst verdict.
#[derive(Clone, Debug)]
pub struct ManipulatorRecovery<const M: usize> {
    /// (leg index from 0, its recovery), in the order the legs were given.
    pub legs: Vec<(usize, LegRecovery<M>)>,
    /// Partial if any leg is partial.
    pub verdict: Verdict,
}

/// Sec. 3.1 on a whole manipulator. Written in the recovery layer (an inherent method
/// of [`Manipulator`] defined here) so that the kinematics of `manipulator.rs` does not
/// know about failures.
impl<const M: usize> Manipulator<M> {
    /// Recovery options with no weights, no `lambda` and this manipulator's tolerances:
    /// what the leg-level functions ([`recover`], [`joint_rates`]...) need to decide as the
    /// manipulator does.
    pub fn recovery_options(&self) -> RecoveryOptions {
        RecoveryOptions {
            weights: None,
            lambda: None,
            tolerances: self.tolerances,
        }
    }

    /// `opts` with this manipulator's tolerances (the one owner of them).
    pub(crate) fn with_own_tolerances(&self, opts: &RecoveryOptions) -> RecoveryOptions {
        RecoveryOptions {
            tolerances: self.tolerances,
            ..opts.clone()
        }
    }

    /// Sec. 3.1 on every leg that has failures. `failures` holds (leg from 0, its failed
    /// joints); a leg may appear once. `V` is the required twist at P (base frame); each
    /// failure set is validated once, against its own leg. The platform verdict is the
    /// worst of the legs'. The weights and `lambda` come from `opts`, the tolerances from
    /// the manipulator ([`Manipulator::tolerances`]), whatever `opts.tolerances` holds.
    ///
    /// # Errors
    ///
    /// [`RecoveryError::Failure`] for a leg that does not exist, a leg given twice or a
    /// failure set that does not fit its leg (naming that leg); otherwise as
    /// [`recover`].
    pub fn recover(
        &self,
        config: &Configuration,
        v: &Twist<M>,
        failures: &[(usize, Vec<JointFailure>)],
        opts: &RecoveryOptions,
    ) -> Result<ManipulatorRecovery<M>, RecoveryError> {
        let opts = &self.with_own_tolerances(opts);
        let mut legs = Vec::with_capacity(failures.len());
        let mut verdict = Verdict::Full;
        for (i, (leg, fs)) in failures.iter().enumerate() {
            let Some(j) = self.leg_jacobian(config, *leg) else {
                return Err(FailureError::NoSuchLeg {
                    leg: *leg,
                    legs: self.legs().len(),
                }
                .into());
            };
            if failures[..i].iter().any(|(l, _)| l == leg) {
                return Err(FailureError::Duplicate {
                    leg: *leg,
                    joint: fs.first().map_or(0, |f| f.joint),
                }
                .into());
            }
            validate(*leg, j.ncols(), fs)?;
            let q_dot = joint_rates(&j, v, opts)?;
            let r = recover_validated(&j, v, &q_dot, fs, opts)?;
            verdict = verdict.worst(r.verdict);
            legs.push((*leg, r));
        }
        Ok(ManipulatorRecovery { legs, verdict })
    }
}
