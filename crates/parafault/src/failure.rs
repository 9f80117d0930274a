//! What failed (sec. 2, 3.1): a joint of a leg and how it now moves.
//!
//! A jammed joint has zero velocity; a joint at a different velocity moves at
//! `q_dot_ch != q_dot_h` (sec. 3.1, eq. 4). Joints are numbered from 0 in the library and
//! from 1 on the command line.

use thiserror::Error;

/// How a failed joint moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FailureMode {
    /// Displacement constant, velocity zero (`q_dot_ch = 0`).
    Jammed,
    /// Runs at this constant velocity whatever it is commanded (rad/s or m/s).
    Velocity(f64),
    /// Runs at this multiple of its commanded velocity.
    Scaled(f64),
    /// An active joint that became passive (back-drivable): it moves as the chain dictates.
    Free,
}

impl FailureMode {
    /// Actual velocity of the joint when `commanded` is asked of it; `None` for a free joint,
    /// whose velocity the chain decides.
    pub fn actual_velocity(&self, commanded: f64) -> Option<f64> {
        match *self {
            FailureMode::Jammed => Some(0.0),
            FailureMode::Velocity(v) => Some(v),
            FailureMode::Scaled(k) => Some(k * commanded),
            FailureMode::Free => None,
        }
    }
}

/// One failed joint of a leg with its actual velocity `q_dot_ch` (rad/s or m/s; 0 = jammed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFailure {
    /// Joint index within the leg, from 0.
    pub joint: usize,
    /// Actual velocity of the failed joint.
    pub velocity: f64,
}

impl JointFailure {
    /// A jam of joint `joint` (eq. 27).
    pub fn jam(joint: usize) -> Self {
        JointFailure {
            joint,
            velocity: 0.0,
        }
    }
}

/// Errors in describing a failure.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FailureError {
    /// The leg does not exist.
    #[error("leg {} does not exist (the model has {legs} legs)", .leg + 1)]
    NoSuchLeg {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Number of legs.
        legs: usize,
    },
    /// The joint does not exist on that leg.
    #[error("joint {} does not exist on leg {} (it has {joints} joints)", .joint + 1, .leg + 1)]
    NoSuchJoint {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Joint index within the leg, from 0 (the message prints it from 1).
        joint: usize,
        /// Number of joints of the leg.
        joints: usize,
    },
    /// The same joint was named twice.
    #[error("joint {} of leg {} is failed twice", .joint + 1, .leg + 1)]
    Duplicate {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Joint index within the leg, from 0 (the message prints it from 1).
        joint: usize,
    },
    /// A failure velocity was NaN or infinite.
    #[error("failure velocity of joint {} of leg {} is not finite", .joint + 1, .leg + 1)]
    NonFinite {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Joint index within the leg, from 0 (the message prints it from 1).
        joint: usize,
    },
}

/// Checks a leg's failure set: joints exist, none twice, velocities finite.
/// `leg` is the leg index from 0, `joints` its number of joints.
///
/// # Errors
///
/// [`FailureError::NoSuchJoint`], [`FailureError::NonFinite`] or
/// [`FailureError::Duplicate`] for the first failure that does not exist on the leg,
/// has a non-finite velocity or names a joint twice.
pub fn validate(leg: usize, joints: usize, failures: &[JointFailure]) -> Result<(), FailureError> {
    for (i, f) in failures.iter().enumerate() {
        if f.joint >= joints {
            return Err(FailureError::NoSuchJoint {
                leg,
                joint: f.joint,
                joints,
            });
        }
        if !f.velocity.is_finite() {
            return Err(FailureError::NonFinite {
                leg,
                joint: f.joint,
            });
        }
        if failures[..i].iter().any(|g| g.joint == f.joint) {
            return Err(FailureError::Duplicate {
                leg,
                joint: f.joint,
            });
        }
    }
    Ok(())
}
