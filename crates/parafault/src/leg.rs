//! A leg: a serial chain of joints from the base point A_i to the platform point B_i,
//! with its forward and inverse kinematics and its Jacobian (eq. 3; eq. 22-23 for the
//! paper's 3-PRPR).
//!
//! Frames: the chain starts at A_i with the base frame's orientation; joint k sits at its
//! `origin` in the frame left by joint k-1 (see [`Joint`]). After the last joint, `end`
//! (m, last link frame) leads to B_i, and the platform frame Gamma is the last link frame
//! turned by `platform_rotation`, with its origin P placed so that B_i sits at
//! `platform_point` (m, platform frame). The Jacobian columns are the joint screws at P in
//! the base frame, so that `V = J q_dot` (eq. 3).

use nalgebra::{Const, DVector, Dyn, Isometry3, OMatrix, Translation3, UnitQuaternion};
use nalgebra::{Matrix6xX, Vector3};
use thiserror::Error;

use crate::joint::{Joint, JointKind, RANGE_SLACK};
use crate::screw::{prismatic_screw, revolute_screw, task_components, Pose};

/// The `M x l` Jacobian of a leg with `l` joints: column k is the screw of joint k at P in
/// the base frame (eq. 3), task components only.
pub type LegJacobian<const M: usize> = OMatrix<f64, Const<M>, Dyn>;

/// Errors of forward and inverse kinematics.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum KinematicsError {
    /// No joint values reach the pose (the residual is the smallest pose error found, m and rad).
    #[error("pose is out of reach of leg {} (closest pose error {residual:.3e})", .leg + 1)]
    Unreachable {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Smallest max-norm pose error reached by the Newton iterations.
        residual: f64,
    },
    /// The Newton iterations ran out of steps while still improving: no answer is
    /// returned rather than an unconverged one.
    #[error("inverse kinematics of leg {} did not converge in {iterations} Newton steps (pose error {residual:.3e})", .leg + 1)]
    NotConverged {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Newton steps taken from the best seed (`Tolerances::ik_max_iterations`).
        iterations: usize,
        /// Max-norm pose error (m and rad) reached.
        residual: f64,
    },
    /// The pose is reached only with a joint outside its position range.
    #[error("pose needs joint {joint} of leg {} at {value:.6} {unit}, outside its range [{min}, {max}]", .leg + 1)]
    OutOfRange {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Joint name.
        joint: String,
        /// The position it would need.
        value: f64,
        /// Unit of the position.
        unit: &'static str,
        /// Lower end of the range (`-inf` if none).
        min: f64,
        /// Upper end of the range (`inf` if none).
        max: f64,
    },
    /// A given joint vector has the wrong length.
    #[error("leg {} has {expected} joints, got {got} values", .leg + 1)]
    WrongLength {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Number of joints of the leg.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// A pose, joint value or seed was NaN or infinite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// What held it.
        what: &'static str,
    },
}

/// A leg of a parallel manipulator.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// Name of the leg (for reports).
    pub name: String,
    /// Base attachment point A_i in the base frame (m).
    pub base: Vector3<f64>,
    /// Platform attachment point B_i in the platform frame (m).
    pub platform_point: Vector3<f64>,
    /// Offset from the last joint frame to B_i, in the last link frame (m).
    pub end: Vector3<f64>,
    /// Orientation of the platform frame in the last link frame.
    pub platform_rotation: UnitQuaternion<f64>,
    /// The joints from A_i to B_i.
    pub joints: Vec<Joint>,
}

/// Where the frames of a leg are for given joint values (base frame).
#[derive(Clone, Debug)]
pub struct LegFrames {
    /// Frame of each joint before its own motion: its origin lies on the joint axis.
    pub joints: Vec<Isometry3<f64>>,
    /// Point B_i (m).
    pub b: Vector3<f64>,
    /// Platform pose reached through this leg.
    pub platform: Pose,
}

impl Leg {
    /// Number of joints `l`.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether the leg has no joint (never true for a validated model).
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Layout string such as `"PRPR"`, active joints underlined in the paper; here the
    /// active ones are upper case and the others lower case (`"PrPr"`).
    pub fn layout(&self) -> String {
        self.joints
            .iter()
            .map(|j| {
                let c = j.kind.letter();
                if j.actuation.is_active() {
                    c
                } else {
                    c.to_ascii_lowercase()
                }
            })
            .collect()
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Home joint values.
    pub fn home(&self) -> DVector<f64> {
        DVector::from_iterator(self.len(), self.joints.iter().map(|j| j.home))
    }

    pub(crate) fn check_len(&self, leg: usize, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.len() {
            return Err(KinematicsError::WrongLength {
                leg,
                expected: self.len(),
                got: q.len(),
            });
        }
        if q.iter().any(|x| !x.is_finite()) {
            return Err(KinematicsError::NonFinite {
                what: "joint values",
            });
        }
        Ok(())
    }

    /// Frames of the chain at joint values `q` (rad and m, one per joint, length checked
    /// by the callers that take user input).
    pub fn frames(&self, q: &[f64]) -> LegFrames {
        let mut t =
            Isometry3::from_parts(Translation3::from(self.base), UnitQuaternion::identity());
        let mut joints = Vec::with_capacity(self.len());
        for (j, &qk) in self.joints.iter().zip(q) {
            let f = t * Translation3::from(j.origin);
            joints.push(f);
            t = f * j.motion(qk);
        }
        let b_frame = t * Translation3::from(self.end);
        let b = b_frame.translation.vector;
        let rot = b_frame.rotation * self.platform_rotation;
        let p = b - rot * self.platform_point;
        LegFrames {
            joints,
            b,
            platform: Isometry3::from_parts(Translation3::from(p), rot),
        }
    }

    /// Forward kinematics: the platform pose that joint values `q` give through this leg.
    pub fn forward(&self, q: &[f64]) -> Pose {
        self.frames(q).platform
    }

    /// Spatial Jacobian `6 x l` at P: column k is `[w x (p - c); w]` for a revolute joint
    /// with axis `w` through `c`, `[u; 0]` for a prismatic one along `u`.
    pub fn jacobian6_from(&self, frames: &LegFrames) -> Matrix6xX<f64> {
        let p = frames.platform.translation.vector;
        let mut j = Matrix6xX::zeros(self.len());
        for (k, (joint, f)) in self.joints.iter().zip(&frames.joints).enumerate() {
            let axis = f.rotation * joint.axis.into_inner();
            let col = match joint.kind {
                JointKind::Revolute => revolute_screw(&axis, &f.translation.vector, &p),
                JointKind::Prismatic => prismatic_screw(&axis),
            };
            j.set_column(k, &col);
        }
        j
    }

    /// The leg Jacobian of eq. 3 (`M x l`, task components of [`Leg::jacobian6_from`]) at `q`.
    pub fn jacobian<const M: usize>(&self, q: &[f64]) -> LegJacobian<M> {
        let j6 = self.jacobian6_from(&self.frames(q));
        select_rows::<M>(&j6)
    }

    /// The first joint outside its position range, as an error.
    pub fn range_violation(&self, leg: usize, q: &[f64]) -> Option<KinematicsError> {
        self.joints.iter().zip(q).find_map(|(j, &v)| {
            (!j.in_range(v, RANGE_SLACK)).then(|| KinematicsError::OutOfRange {
                leg,
                joint: j.name.clone(),
                value: v,
                unit: j.kind.unit(),
                min: j.min.unwrap_or(f64::NEG_INFINITY),
                max: j.max.unwrap_or(f64::INFINITY),
            })
        })
    }

    /// Points of the chain for drawing: A_i, each joint origin, B_i (base frame, m).
    pub fn points(&self, q: &[f64]) -> Vec<Vector3<f64>> {
        let f = self.frames(q);
        let mut pts = vec![self.base];
        pts.extend(f.joints.iter().map(|t| t.translation.vector));
        pts.push(f.b);
        pts
    }
}

/// Task rows of a spatial Jacobian (components of [`task_components`]).
pub fn select_rows<const M: usize>(j6: &Matrix6xX<f64>) -> LegJacobian<M> {
    let comps = task_components(M).unwrap_or(&[0, 1, 2, 3, 4, 5]);
    LegJacobian::<M>::from_fn(j6.ncols(), |r, c| j6[(comps[r.min(comps.len() - 1)], c)])
}
