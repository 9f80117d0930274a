//! Inverse kinematics of a leg: closed forms ([`closed`]: UPS and PUPS legs of
//! Gough-Stewart platforms, Paden-Kahan subproblems) and Newton iterations on the eq. 3
//! Jacobian for every other layout ([`newton`]); the entry points [`Leg::inverse`] and
//! [`Leg::inverse_newton`] are here.
//!
//! Layering, with no import circle: [`crate::leg`] (kinematics) <- [`newton`] <-
//! [`closed`] (polishes its solutions with Newton steps) <- this file (tries the closed
//! form, then Newton). `leg` imports none of them.

pub mod closed;
pub mod newton;

pub use closed::{closed_form, subproblem1, subproblem2, ups_layout, UpsLayout};

use nalgebra::DVector;

use crate::leg::{KinematicsError, Leg};
use crate::linalg::Tolerances;
use crate::screw::Pose;

impl Leg {
    /// Inverse kinematics: joint values that put the platform at `target` through this leg.
    ///
    /// Redundant joints are held at `fixed[k]` when given, at their home value otherwise.
    /// Spatial tasks (`m = 6`) on legs of the UPS layout (after held joints) are solved in
    /// closed form ([`closed`]); every other leg by Newton steps `dq = J_free^+ e`
    /// (SVD pseudo-inverse with the rank tolerance, halving the step while the pose error
    /// grows; see [`Leg::inverse_newton`]). The first seed is `seed` (or the home
    /// configuration); further seeds turn free revolute joints by pi. The assembly branch
    /// is the first solution found whose joints all lie in their ranges (for the closed
    /// form: the branch nearest the seed): the home configuration and the ranges of the
    /// model choose it. Revolute values are wrapped to (-pi, pi]. `leg` is the leg's index
    /// (for errors). No seed converging is an error carrying the smallest residual:
    /// [`KinematicsError::NotConverged`] if that seed ran out of iterations,
    /// [`KinematicsError::Unreachable`] if it stalled.
    ///
    /// # Errors
    ///
    /// [`KinematicsError::WrongLength`] or [`KinematicsError::NonFinite`] for a bad
    /// seed or held value; [`KinematicsError::OutOfRange`] when every solution found
    /// leaves a joint range; [`KinematicsError::NotConverged`] or
    /// [`KinematicsError::Unreachable`] when no seed converges (see above).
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
    /// the closed form of [`closed`] is not tried). Same arguments and result.
    ///
    /// # Errors
    ///
    /// As [`Leg::inverse`].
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
        let q0 = self.first_seed(leg, fixed, seed)?;
        if m == 6 && closed_form {
            if let Some(r) = closed::closed_form(self, leg, target, &q0, tol) {
                return r;
            }
        }
        self.newton_inverse(leg, target, m, q0, tol)
    }
}
