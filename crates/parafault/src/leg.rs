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

use nalgebra::{Const, DMatrix, DVector, Dyn, Isometry3, OMatrix, Translation3, UnitQuaternion};
use nalgebra::{Matrix6xX, Vector3};
use thiserror::Error;

use crate::joint::{Joint, JointKind};
use crate::linalg::{pinv, Tolerances};
use crate::screw::{
    pose_error, prismatic_screw, revolute_screw, task_components, wrap_angle, Pose,
};

/// The `M x l` Jacobian of a leg with `l` joints: column k is the screw of joint k at P in
/// the base frame (eq. 3), task components only.
pub type LegJacobian<const M: usize> = OMatrix<f64, Const<M>, Dyn>;

/// Errors of forward and inverse kinematics.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum KinematicsError {
    /// No joint values reach the pose (the residual is the smallest pose error found, m and rad).
    #[error("pose is out of reach of leg {leg} (closest pose error {residual:.3e})")]
    Unreachable {
        /// Leg number, from 1.
        leg: usize,
        /// Smallest max-norm pose error reached by the Newton iterations.
        residual: f64,
    },
    /// The Newton iterations ran out of steps while still improving: no answer is
    /// returned rather than an unconverged one.
    #[error("inverse kinematics of leg {leg} did not converge in {iterations} Newton steps (pose error {residual:.3e})")]
    NotConverged {
        /// Leg number, from 1.
        leg: usize,
        /// Newton steps taken from the best seed (`Tolerances::ik_max_iterations`).
        iterations: usize,
        /// Max-norm pose error (m and rad) reached.
        residual: f64,
    },
    /// The pose is reached only with a joint outside its position range.
    #[error("pose needs joint {joint} of leg {leg} at {value:.6} {unit}, outside its range [{min}, {max}]")]
    OutOfRange {
        /// Leg number, from 1.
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
    #[error("leg {leg} has {expected} joints, got {got} values")]
    WrongLength {
        /// Leg number, from 1.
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

    fn check_len(&self, leg: usize, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.len() {
            return Err(KinematicsError::WrongLength {
                leg: leg + 1,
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

    /// Inverse kinematics: joint values that put the platform at `target` through this leg.
    ///
    /// Redundant joints are held at `fixed[k]` when given, at their home value otherwise.
    /// Spatial tasks (`m = 6`) on legs of the UPS layout (after held joints) are solved in
    /// closed form ([`crate::ik`]); every other leg by Newton steps `dq = J_free^+ e`
    /// (SVD pseudo-inverse with the rank tolerance, halving the step while the pose error
    /// grows; see [`Leg::inverse_newton`]). The first seed is `seed` (or the home
    /// configuration); further seeds turn free revolute joints by pi. The assembly branch
    /// is the first solution found whose joints all lie in their ranges (for the closed
    /// form: the branch nearest the seed): the home configuration and the ranges of the
    /// model choose it. Revolute values are wrapped to (-pi, pi]. `leg` is the leg's index
    /// (for errors). No seed converging is an error carrying the smallest residual:
    /// [`KinematicsError::NotConverged`] if that seed ran out of iterations,
    /// [`KinematicsError::Unreachable`] if it stalled.
    pub fn inverse(
        &self,
        leg: usize,
        target: &Pose,
        m: usize,
        fixed: &[Option<f64>],
        seed: Option<&[f64]>,
        tol: &Tolerances,
    ) -> Result<DVector<f64>, KinematicsError> {
        self.inverse_with(leg, target, m, fixed, seed, tol, true)
    }

    /// [`Leg::inverse`] by Newton iterations only, for every layout (the general path;
    /// the closed form of [`crate::ik`] is not tried). Same arguments and result.
    pub fn inverse_newton(
        &self,
        leg: usize,
        target: &Pose,
        m: usize,
        fixed: &[Option<f64>],
        seed: Option<&[f64]>,
        tol: &Tolerances,
    ) -> Result<DVector<f64>, KinematicsError> {
        self.inverse_with(leg, target, m, fixed, seed, tol, false)
    }

    #[allow(clippy::too_many_arguments)]
    fn inverse_with(
        &self,
        leg: usize,
        target: &Pose,
        m: usize,
        fixed: &[Option<f64>],
        seed: Option<&[f64]>,
        tol: &Tolerances,
        closed_form: bool,
    ) -> Result<DVector<f64>, KinematicsError> {
        let comps = task_components(m).unwrap_or(&[0, 1, 2, 3, 4, 5]);
        let n = self.len();
        let mut q0: Vec<f64> = match seed {
            Some(s) => {
                self.check_len(leg, s)?;
                s.to_vec()
            }
            None => self.joints.iter().map(|j| j.home).collect(),
        };
        for (k, j) in self.joints.iter().enumerate() {
            if j.redundant {
                q0[k] = fixed.get(k).copied().flatten().unwrap_or(j.home);
            }
        }
        if q0.iter().any(|x| !x.is_finite()) {
            return Err(KinematicsError::NonFinite {
                what: "joint values",
            });
        }
        if m == 6 && closed_form {
            if let Some(r) = crate::ik::closed_form(self, leg, target, &q0, tol) {
                return r;
            }
        }
        let free: Vec<usize> = (0..n).filter(|&k| !self.joints[k].redundant).collect();
        let flippable: Vec<usize> = free
            .iter()
            .copied()
            .filter(|&k| self.joints[k].kind == JointKind::Revolute)
            .take(4)
            .collect();
        let mut best_residual = f64::INFINITY;
        let mut best_exhausted = false;
        let mut out_of_range: Option<KinematicsError> = None;
        for mask in 0u32..(1u32 << flippable.len()) {
            let mut q = q0.clone();
            for (b, &k) in flippable.iter().enumerate() {
                if mask & (1 << b) != 0 {
                    q[k] += std::f64::consts::PI;
                }
            }
            let (residual, exhausted) = self.polish(&mut q, target, comps, &free, tol);
            if residual < best_residual {
                best_residual = residual;
                best_exhausted = exhausted;
            }
            if residual > tol.ik_residual {
                continue;
            }
            for (k, j) in self.joints.iter().enumerate() {
                if j.kind == JointKind::Revolute {
                    q[k] = wrap_angle(q[k]);
                }
            }
            match self.range_violation(leg, &q) {
                None => return Ok(DVector::from_vec(q)),
                Some(e) => {
                    out_of_range.get_or_insert(e);
                }
            }
        }
        Err(out_of_range.unwrap_or(if best_exhausted {
            KinematicsError::NotConverged {
                leg: leg + 1,
                iterations: tol.ik_max_iterations,
                residual: best_residual,
            }
        } else {
            KinematicsError::Unreachable {
                leg: leg + 1,
                residual: best_residual,
            }
        }))
    }

    fn residual(&self, q: &[f64], target: &Pose, comps: &[usize]) -> (f64, DVector<f64>) {
        let e6 = pose_error(target, &self.forward(q));
        let e = DVector::from_iterator(comps.len(), comps.iter().map(|&c| e6[c]));
        (e.amax(), e)
    }

    /// Newton iterations on the joints `free` (indices) towards `target`, over the pose
    /// error components `comps` (indices of `[v; w]`); returns the final max-norm residual
    /// (m and rad) and whether the iterations ran out (`Tolerances::ik_max_iterations`)
    /// while still improving.
    pub(crate) fn polish(
        &self,
        q: &mut [f64],
        target: &Pose,
        comps: &[usize],
        free: &[usize],
        tol: &Tolerances,
    ) -> (f64, bool) {
        let (mut r, mut e) = self.residual(q, target, comps);
        for _ in 0..tol.ik_max_iterations {
            if r <= tol.ik_residual || !r.is_finite() {
                return (r, false);
            }
            let j6 = self.jacobian6_from(&self.frames(q));
            let jf = DMatrix::from_fn(comps.len(), free.len(), |row, col| {
                j6[(comps[row], free[col])]
            });
            let Ok(g) = pinv(&jf, tol) else { break };
            let dq = g.inverse * &e;
            let mut step = 1.0;
            let mut improved = false;
            for _ in 0..30 {
                let mut trial = q.to_vec();
                for (c, &k) in free.iter().enumerate() {
                    trial[k] += step * dq[c];
                }
                let (rt, et) = self.residual(&trial, target, comps);
                if rt < r {
                    q.copy_from_slice(&trial);
                    r = rt;
                    e = et;
                    improved = true;
                    break;
                }
                step *= 0.5;
            }
            if !improved {
                return (r, false);
            }
        }
        (r, r > tol.ik_residual)
    }

    /// The first joint outside its position range, as an error.
    pub fn range_violation(&self, leg: usize, q: &[f64]) -> Option<KinematicsError> {
        const SLACK: f64 = 1e-12;
        self.joints.iter().zip(q).find_map(|(j, &v)| {
            (!j.in_range(v, SLACK)).then(|| KinematicsError::OutOfRange {
                leg: leg + 1,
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
