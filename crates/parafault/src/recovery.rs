//! Recovering lost velocity on a leg (sec. 3.1, eq. 4-16).
//!
//! Given a leg Jacobian `J` (`M x l`, eq. 3), the required platform twist `V` and the
//! failed joints with their actual velocities, this computes every quantity of sec. 3.1:
//! `q_dot` (eq. 24), `q_dot_f` and `V_f` (eq. 4), `dV_f` (eq. 5), `J_f` (eq. 7),
//! `V_perp` (eq. 14-15), `dq_corr` (eq. 9, 13), `q_dot_r` and `V_r` (eq. 6), `dV_r`
//! (eq. 8, 11) and eq. 16 as printed.
//!
//! The verdict comes from `dV_r`, not from `V_perp`: they agree for jams, but when a
//! failed joint still moves only `dV_r` is right (note 1 of `paper-values.md`).

use nalgebra::{Const, DMatrix, DVector, Dyn, OMatrix};
use serde::Serialize;
use thiserror::Error;

use crate::failure::{validate, FailureError, JointFailure};
use crate::leg::LegJacobian;
use crate::linalg::{generalized_inverse, GeneralizedInverse, LinalgError, Tolerances};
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
    /// Rank and verdict tolerances.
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
/// with `J^#` weighted by `W` (eq. 12) when weights are given.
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

/// The whole of sec. 3.1 for one leg, `q_dot` from eq. 24.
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
/// Failed joints are numbered from 0; `leg` only labels errors.
pub fn recover_from_rates<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    q_dot: &DVector<f64>,
    failures: &[JointFailure],
    opts: &RecoveryOptions,
) -> Result<LegRecovery<M>, RecoveryError> {
    let l = j.ncols();
    if q_dot.len() != l {
        return Err(RecoveryError::WrongLength {
            what: "q_dot",
            expected: l,
            got: q_dot.len(),
        });
    }
    validate(0, l, failures)?;
    let mut q_dot_f = q_dot.clone();
    let mut j_f = j.clone();
    for f in failures {
        q_dot_f[f.joint] = f.velocity;
        j_f.column_mut(f.joint).fill(0.0);
    }
    let (jf_inv, g) = inverse_of(&j_f, opts)?;
    let projector = &j_f * &jf_inv; // J_f J_f^#, onto range(J_f)
    let lost_rates = q_dot - &q_dot_f;
    let lost = j * &lost_rates; // J (q_dot - q_dot_f)
    let v_f: Twist<M> = j * &q_dot_f;
    let dv_f = v - v_f;
    let v_perp = v - projector * v;
    let mut dq_corr = &jf_inv * lost;
    for f in failures {
        dq_corr[f.joint] = 0.0; // exactly zero already; keep it exact
    }
    let q_dot_r = &q_dot_f + &dq_corr;
    let v_r: Twist<M> = j * &q_dot_r;
    let dv_r = v - v_r;
    let dv_f_held = projector * lost;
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

/// `V_perp = (I - J J^#) V` for a leg with no failure (sec. 3.2-3.3): zero when the leg
/// allows the twist `V`.
pub fn v_perp<const M: usize>(
    j: &LegJacobian<M>,
    v: &Twist<M>,
    opts: &RecoveryOptions,
) -> Result<Twist<M>, RecoveryError> {
    let (inv, _) = inverse_of(j, opts)?;
    Ok(v - j * (&inv * v))
}
