//! # parafault
//!
//! Fault tolerance of parallel manipulators after joint failure: what platform motion a
//! jammed or misbehaving joint takes away, whether the healthy joints of the leg can give
//! it back fully or only partly, and which correctional joint velocities do it. The
//! method and the equation numbers cited throughout are those of "Motion Recovery after
//! Joint Failure in Parallel Manipulators" (sec. 3, eq. 1-24).
//!
//! Data flows one way: model ([`model`]) -> pose ([`screw`]) -> leg Jacobians ([`leg`],
//! [`manipulator`]) -> failure ([`failure`]) -> recovery per leg ([`recovery`]) and at
//! platform level after any failure set ([`platform`]: control, reach, commands, sec. 2);
//! [`robot`] puts a dimension-erased façade over all of it.
//!
//! # Layers
//!
//! A module imports only from layers below its own (check with `grep -rn "use crate::"
//! crates/parafault/src`); modules of one layer do not import each other in a circle.
//!
//! 1. [`linalg`], [`screw`]: generalized inverses, projectors, rank; twists and poses.
//! 2. [`joint`], [`failure`]: joints; the failure vocabulary (sec. 2).
//! 3. [`leg`]: a leg's forward kinematics and Jacobian (eq. 3, 23); [`mod@reference`]: `LEG.JOINT`
//!    references by number or name.
//! 4. [`ik`]: inverse kinematics of a leg, closed forms and Newton
//!    ([`ik::closed`] uses [`ik::newton`]'s polishing; `leg` does not import `ik`).
//! 5. [`manipulator`], [`spherical`]: legs and platform, kinematics only (no failures).
//! 6. [`recovery`]: sec. 3.1 per leg (eq. 4-16, 24) and
//!    [`Manipulator::recover`](manipulator::Manipulator::recover) for a whole manipulator;
//!    [`platform`]: the platform-level analysis after any failure set (sec. 2, note 4).
//! 7. [`solvers`]: generic bounded least squares and minimum-norm QP (own error type).
//! 8. [`limits`], [`singularity`]: velocity limits (paper iteration, optimum, sweep over
//!    failure sets) and sec. 3.2-3.3 monitoring and measures.
//!    [`statics`]: the force dual (leg wrenches, actuator efforts, wrench recovery,
//!    bounded problems through clarabel).
//! 9. [`model`]: file schema, builder (U/S expansion) and loading of models, built-ins.
//! 10. [`sim`], [`map`]: trajectories with failures; workspace sweeps.
//! 11. [`robot`]: the dimension-erased façade every front end calls.
//!
//! Conventions: twists at the platform point P in the base frame, linear part first
//! (planar `[vx, vy, wz]`, spatial `[vx, vy, vz, wx, wy, wz]`); SI units and radians.
//!
//! The [`robot::Robot`] façade is the entry point for planar and spatial models alike
//! (poses, twists and joint vectors as slices, serialisable reports out); the
//! const-generic [`manipulator::Manipulator`] underneath is there for speed.
//!
//! ```
//! use parafault::prelude::*;
//!
//! // Table 1 of the paper, case 1: leg 1 of the 3-PRPR, rail joint d running at 5 m/s.
//! let robot = Robot::load("paper-3prpr")?;
//! let config = robot.inverse_kinematics(&[1.0, 0.5, (-30.0f64).to_radians()], &[])?;
//! let failures = [(0, vec![JointFailure { joint: 0, velocity: 5.0 }])];
//! let r = robot.recover(&config, &[1.0, 2.0, 0.873], &failures, &RecoverOptions::default())?;
//! assert_eq!(r.verdict, Verdict::Full);
//! assert!((r.legs[0].v_f[0] - 5.086).abs() < 1e-3);
//! # Ok::<(), parafault::robot::RobotError>(())
//! ```

#![deny(missing_docs)]

pub mod failure;
pub mod ik;
pub mod joint;
pub mod leg;
pub mod limits;
pub mod linalg;
pub mod manipulator;
pub mod map;
pub mod model;
pub mod platform;
pub mod recovery;
pub mod reference;
pub mod robot;
pub mod screw;
pub mod sim;
pub mod singularity;
pub mod solvers;
pub mod spherical;
pub mod statics;

pub use nalgebra;

/// The names most programs need.
pub mod prelude {
    pub use crate::failure::{parse_mode, Failure, FailureMode, JointFailure};
    pub use crate::leg::{KinematicsError, Leg, LegJacobian};
    pub use crate::linalg::Tolerances;
    pub use crate::manipulator::{Configuration, JointValue, Manipulator};
    pub use crate::model::{AnyManipulator, Model};
    pub use crate::platform::{analyse, PlatformAnalysis, PlatformOptions, PlatformVerdict};
    pub use crate::recovery::{recover, LegRecovery, RecoveryOptions, Verdict};
    pub use crate::robot::{RecoverOptions, Robot, RobotError};
    pub use crate::screw::{Pose, Twist};
    pub use crate::singularity::{failure_measures, inspect, FailureMeasure};
    pub use nalgebra::{DVector, Vector3, Vector6};
}
