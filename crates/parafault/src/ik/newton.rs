//! Newton inverse kinematics of any leg (the general path of [`Leg::inverse`], whose
//! entry point in [`super`] tries the closed form of [`super::closed`] first).
//!
//! Newton steps `dq = J_free^+ e` on the eq. 3 Jacobian of the leg's free (non-redundant)
//! joints, `J_free^+` the SVD pseudo-inverse with the rank tolerance of [`Tolerances`],
//! halving the step while the pose error grows. These are inherent methods of
//! [`Leg`] written here, so that the kinematics layer (`leg.rs`) does not import the
//! inverse kinematics that uses it; this file imports neither [`super`] nor
//! [`super::closed`] (which uses its polishing).

use nalgebra::{DMatrix, DVector};

use crate::joint::JointKind;
use crate::leg::{KinematicsError, Leg};
use crate::linalg::{pinv, Tolerances};
use crate::screw::{pose_error, task_components, wrap_angle, Pose};

impl Leg {
    /// The first seed of the inverse kinematics: `seed` (or the home configuration)
    /// with the redundant joints held at `fixed[k]` (or their home values).
    pub(crate) fn first_seed(
        &self,
        leg: usize,
        fixed: &[Option<f64>],
        seed: Option<&[f64]>,
    ) -> Result<Vec<f64>, KinematicsError> {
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
        Ok(q0)
    }

    /// Newton iterations from the seed `q0` (and from the seeds that turn free revolute
    /// joints by pi), the general path of [`Leg::inverse`].
    ///
    /// The residual test is `Tolerances::ik_residual`, raised to `1e-14 |p|` for a target
    /// far from the base origin (`|p|` in m, past 100 m): a residual of 1e-12 m is below
    /// the spacing of doubles near `|p| = 10^4` m, so a branch could never be accepted there
    /// and the IK would disagree with the map's closed-form kernel on reachability.
    pub(crate) fn newton_inverse(
        &self,
        leg: usize,
        target: &Pose,
        m: usize,
        q0: Vec<f64>,
        tol: &Tolerances,
    ) -> Result<DVector<f64>, KinematicsError> {
        let comps = task_components(m).unwrap_or(&[0, 1, 2, 3, 4, 5]);
        let far = 1e-14 * target.translation.vector.norm();
        let scaled;
        let tol = if far > tol.ik_residual {
            scaled = Tolerances {
                ik_residual: far,
                ..*tol
            };
            &scaled
        } else {
            tol
        };
        let n = self.len();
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
                leg,
                iterations: tol.ik_max_iterations,
                residual: best_residual,
            }
        } else {
            KinematicsError::Unreachable {
                leg,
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
}
