//! Legs and platform together: a pose gives every leg's joint values, leg Jacobians
//! (eq. 3), the stacked constraints of the active joints (note 4 of `docs/paper-values.md`)
//! and, where it exists, the manipulator Jacobian of eq. 1 (eq. 18-21 for the 3-RPR).
//!
//! `M` is the task dimension: 3 (planar, twists `[vx, vy, wz]`) or 6 (spatial).

use nalgebra::{DMatrix, DVector, SVector};
use thiserror::Error;

use crate::leg::{KinematicsError, Leg, LegJacobian};
use crate::linalg::{left_null_space, pinv, singular_values, LinalgError, Tolerances};
use crate::screw::{pose_from_coords, task_components, Pose};

/// Errors in putting a manipulator together.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ManipulatorError {
    /// Only planar (3) and spatial (6) tasks exist.
    #[error("task dimension {0} is not supported (3 = planar, 6 = spatial)")]
    Dimension(usize),
    /// A manipulator needs at least one leg.
    #[error("a manipulator needs at least one leg")]
    NoLegs,
    /// A leg with no joint (its index, from 0; the message prints it from 1).
    #[error("leg {} has no joints", .0 + 1)]
    EmptyLeg(usize),
}

/// A redundant joint held at a given value: leg and joint from 0, value in rad or m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointValue {
    /// Leg index, from 0.
    pub leg: usize,
    /// Joint index within the leg, from 0.
    pub joint: usize,
    /// Position (rad or m).
    pub value: f64,
}

/// A parallel manipulator with task dimension `M`. It exists only once validated.
#[derive(Clone, Debug)]
pub struct Manipulator<const M: usize> {
    name: String,
    description: String,
    legs: Vec<Leg>,
    /// Tolerances of every rank, verdict and inverse-kinematics decision.
    pub tolerances: Tolerances,
}

/// Joint values of every leg at one platform pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Configuration {
    /// The platform pose.
    pub pose: Pose,
    /// Joint values of each leg (rad and m), revolute angles in (-pi, pi].
    pub q: Vec<DVector<f64>>,
}

/// Whether and how the active joints control the platform (note 4 of `docs/paper-values.md`).
///
/// Per leg, with `N_i` an orthonormal basis of the left null space of the leg's passive
/// columns, `N_i^T V = N_i^T J_a,i q_dot_a,i`. Stacked: `A V = B q_dot_a`.
#[derive(Clone, Debug)]
pub struct Control<const M: usize> {
    /// Stacked `N_i^T`, `K x M` (rows of each leg in leg order).
    pub constraints: DMatrix<f64>,
    /// Stacked block-diagonal `N_i^T J_a,i`, `K x n_a` (active joints in leg order).
    pub actuation: DMatrix<f64>,
    /// Leg of each constraint row (from 0).
    pub row_leg: Vec<usize>,
    /// (leg, joint) of each active joint, in column order of `actuation` (from 0).
    pub active: Vec<(usize, usize)>,
    /// Singular values of `constraints`, descending.
    pub singular_values: DVector<f64>,
    /// Rank of `constraints`.
    pub rank: usize,
    /// Whether the active joint velocities fix the twist: rank `M`.
    pub controlled: bool,
    /// The Jacobian `J` of eq. 1 with `q_dot_a = -J V` (`n_a x M`), when every leg gives
    /// as many constraints as it has active joints and those are independent: `J =
    /// -B^-1 A`. `None` with kinematic redundancy in the legs (3-PRPR) or at an actuation
    /// singularity.
    pub jacobian: Option<DMatrix<f64>>,
}

impl<const M: usize> Manipulator<M> {
    /// Builds a manipulator from its legs; checks the dimension and that no leg is empty.
    ///
    /// # Errors
    ///
    /// [`ManipulatorError::Dimension`] when `M` is not 3 or 6,
    /// [`ManipulatorError::NoLegs`] without legs, [`ManipulatorError::EmptyLeg`] for a
    /// leg with no joint.
    pub fn new(
        name: impl Into<String>,
        description: impl Into<String>,
        legs: Vec<Leg>,
        tolerances: Tolerances,
    ) -> Result<Self, ManipulatorError> {
        if task_components(M).is_none() {
            return Err(ManipulatorError::Dimension(M));
        }
        if legs.is_empty() {
            return Err(ManipulatorError::NoLegs);
        }
        if let Some(i) = legs.iter().position(|l| l.is_empty()) {
            return Err(ManipulatorError::EmptyLeg(i));
        }
        Ok(Manipulator {
            name: name.into(),
            description: description.into(),
            legs,
            tolerances,
        })
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The legs, in model order.
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// Pose of task coordinates (see [`pose_from_coords`]).
    pub fn pose(&self, coords: &SVector<f64, M>) -> Pose {
        pose_from_coords(coords)
    }

    /// Inverse kinematics of every leg (see [`Leg::inverse`]); redundant joints take the
    /// values in `fixed`, their home values otherwise. `seed` (one vector per leg) starts
    /// the Newton iterations, as a trajectory does from the previous pose.
    ///
    /// # Errors
    ///
    /// [`KinematicsError::NonFinite`] for a non-finite pose; otherwise the first leg's
    /// error of [`Leg::inverse`].
    pub fn inverse_kinematics(
        &self,
        pose: &Pose,
        fixed: &[JointValue],
        seed: Option<&[DVector<f64>]>,
    ) -> Result<Configuration, KinematicsError> {
        let t = pose.translation.vector;
        if t.iter()
            .chain(pose.rotation.coords.iter())
            .any(|x| !x.is_finite())
        {
            return Err(KinematicsError::NonFinite { what: "pose" });
        }
        let mut q = Vec::with_capacity(self.legs.len());
        for (i, leg) in self.legs.iter().enumerate() {
            let mut values = vec![None; leg.len()];
            for f in fixed.iter().filter(|f| f.leg == i) {
                if let Some(slot) = values.get_mut(f.joint) {
                    *slot = Some(f.value);
                }
            }
            let s = seed.and_then(|s| s.get(i)).map(|v| v.as_slice());
            q.push(leg.inverse(i, pose, M, &values, s, &self.tolerances)?);
        }
        Ok(Configuration { pose: *pose, q })
    }

    /// Leg Jacobian of leg `leg` (from 0) at the configuration (eq. 3).
    pub fn leg_jacobian(&self, config: &Configuration, leg: usize) -> Option<LegJacobian<M>> {
        Some(
            self.legs
                .get(leg)?
                .jacobian::<M>(config.q.get(leg)?.as_slice()),
        )
    }

    /// All leg Jacobians at the configuration.
    pub fn leg_jacobians(&self, config: &Configuration) -> Vec<LegJacobian<M>> {
        self.legs
            .iter()
            .zip(&config.q)
            .map(|(l, q)| l.jacobian::<M>(q.as_slice()))
            .collect()
    }

    /// Control analysis of note 4 at the configuration.
    ///
    /// # Errors
    ///
    /// [`LinalgError`] when an SVD fails (non-finite joint values).
    pub fn control(&self, config: &Configuration) -> Result<Control<M>, LinalgError> {
        let tol = &self.tolerances;
        let mut rows: Vec<DMatrix<f64>> = Vec::new();
        let mut blocks: Vec<DMatrix<f64>> = Vec::new();
        let mut row_leg = Vec::new();
        let mut active = Vec::new();
        for (i, (leg, q)) in self.legs.iter().zip(&config.q).enumerate() {
            let j = leg.jacobian::<M>(q.as_slice());
            let (act, pas): (Vec<usize>, Vec<usize>) =
                (0..leg.len()).partition(|&k| leg.joints[k].actuation.is_active());
            let jp = DMatrix::from_fn(M, pas.len(), |r, c| j[(r, pas[c])]);
            let ja = DMatrix::from_fn(M, act.len(), |r, c| j[(r, act[c])]);
            let n = left_null_space(&jp, tol)?;
            let nt = n.transpose();
            blocks.push(&nt * ja);
            row_leg.extend(std::iter::repeat_n(i, nt.nrows()));
            rows.push(nt);
            active.extend(act.iter().map(|&k| (i, k)));
        }
        let k: usize = rows.iter().map(|r| r.nrows()).sum();
        let na = active.len();
        let mut a = DMatrix::zeros(k, M);
        let mut b = DMatrix::zeros(k, na);
        let (mut r0, mut c0) = (0, 0);
        for (r, bl) in rows.iter().zip(&blocks) {
            a.rows_mut(r0, r.nrows()).copy_from(r);
            b.view_mut((r0, c0), (bl.nrows(), bl.ncols())).copy_from(bl);
            r0 += r.nrows();
            c0 += bl.ncols();
        }
        let sv = singular_values(&a)?;
        let rank = pinv(&a, tol)?.rank;
        let jacobian = if k == na && k > 0 {
            let g = pinv(&b, tol)?;
            (g.rank == na).then(|| -(g.inverse * &a))
        } else {
            None
        };
        Ok(Control {
            constraints: a,
            actuation: b,
            row_leg,
            active,
            singular_values: sv,
            rank,
            controlled: rank == M,
            jacobian,
        })
    }
}
