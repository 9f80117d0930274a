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
//! platform level after any failure set ([`platform`]: control, reach, commands, sec. 2).
//!
//! Conventions: twists at the platform point P in the base frame, linear part first
//! (planar `[vx, vy, wz]`, spatial `[vx, vy, vz, wx, wy, wz]`); SI units and radians.
//!
//! ```
//! use parafault::prelude::*;
//!
//! // Table 1 of the paper, case 1: leg 1 of the 3-PRPR, rail joint d running at 5 m/s.
//! let model = parafault::model::load("paper-3prpr").unwrap();
//! let AnyManipulator::Planar(robot) = &model.manipulator else { unreachable!() };
//! let pose = robot.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
//! let config = robot.inverse_kinematics(&pose, &[], None).unwrap();
//! let j = robot.leg_jacobian(&config, 0).unwrap();
//! let v = Vector3::new(1.0, 2.0, 0.873);
//! let failures = [JointFailure { joint: 0, velocity: 5.0 }];
//! let r = recover(&j, &v, &failures, &RecoveryOptions::default()).unwrap();
//! assert_eq!(r.verdict, Verdict::Full);
//! assert!((r.v_f[0] - 5.086).abs() < 1e-3);
//! ```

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
pub mod screw;
pub mod sim;
pub mod singularity;
pub mod spherical;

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
    pub use crate::screw::{Pose, Twist};
    pub use crate::singularity::{failure_measures, inspect, FailureMeasure};
    pub use nalgebra::{DVector, Vector3, Vector6};
}
