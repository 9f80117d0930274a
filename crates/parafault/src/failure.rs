//! What failed (sec. 2, 3.1): a joint of a leg and how it now moves.
//!
//! One failure vocabulary for every front end, the failure modes of sec. 2 ("the joint is
//! broken, ... jammed, ... or the displacement/velocity ... is not at the desired level";
//! "the back-drivable active joint ... reduces to a passive joint"):
//!
//! | text | [`FailureMode`] | meaning |
//! |---|---|---|
//! | `jam` | `Jammed` | velocity 0 (an active or a passive joint seized, eq. 27) |
//! | `vel:V` or a bare number `V` | `Velocity(V)` | runs at `V` rad/s or m/s (eq. 4) |
//! | `scale:K` | `Scaled(K)` | runs at `K` times its command (simulations) |
//! | `free` | `Free` | an active joint reduced to a passive one: not commanded any more |
//! | `broken` | `Broken` | the joint breaks: its leg and every constraint it put on the platform are lost |
//!
//! [`parse_mode`] reads the text; [`validate_set`] checks a whole failure set against the
//! legs (joints exist, none twice, `free` only on an active joint, at least one leg left).
//! A jammed joint has zero velocity; a joint at a different velocity moves at
//! `q_dot_ch != q_dot_h` (sec. 3.1, eq. 4). Joints are numbered from 0 in the library and
//! from 1 on the command line.

use thiserror::Error;

use crate::leg::Leg;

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
    /// The joint broke: the leg is lost with every constraint it put on the platform (sec. 2).
    Broken,
}

impl FailureMode {
    /// Actual velocity of the joint when `commanded` is asked of it; `None` for a free joint,
    /// whose velocity the chain decides, and for a broken one (its leg no longer counts).
    pub fn actual_velocity(&self, commanded: f64) -> Option<f64> {
        match *self {
            FailureMode::Jammed => Some(0.0),
            FailureMode::Velocity(v) => Some(v),
            FailureMode::Scaled(k) => Some(k * commanded),
            FailureMode::Free | FailureMode::Broken => None,
        }
    }

    /// The mode as [`parse_mode`] reads it back: `jam`, `vel:V`, `scale:K`, `free`, `broken`.
    pub fn label(&self) -> String {
        match *self {
            FailureMode::Jammed => "jam".into(),
            FailureMode::Velocity(v) => format!("vel:{v}"),
            FailureMode::Scaled(k) => format!("scale:{k}"),
            FailureMode::Free => "free".into(),
            FailureMode::Broken => "broken".into(),
        }
    }

    /// The mode's family name without its value: `jam`, `vel`, `scale`, `free`, `broken`.
    pub fn family(&self) -> &'static str {
        match *self {
            FailureMode::Jammed => "jam",
            FailureMode::Velocity(_) => "vel",
            FailureMode::Scaled(_) => "scale",
            FailureMode::Free => "free",
            FailureMode::Broken => "broken",
        }
    }
}

/// Reads a failure mode: `jam`, `free`, `broken` (any case), `vel:V` or a bare number `V`
/// (rad/s or m/s), `scale:K`. Values must be finite.
///
/// ```
/// use parafault::failure::{parse_mode, FailureMode};
/// assert_eq!(parse_mode("jam").unwrap(), FailureMode::Jammed);
/// assert_eq!(parse_mode("0.5").unwrap(), FailureMode::Velocity(0.5));
/// assert_eq!(parse_mode("vel:-2").unwrap(), FailureMode::Velocity(-2.0));
/// assert_eq!(parse_mode("free").unwrap(), FailureMode::Free);
/// assert!(parse_mode("loose").is_err());
/// ```
pub fn parse_mode(text: &str) -> Result<FailureMode, FailureError> {
    let t = text.trim();
    let unknown = || FailureError::UnknownMode {
        text: t.to_string(),
    };
    match t.to_ascii_lowercase().as_str() {
        "jam" => return Ok(FailureMode::Jammed),
        "free" => return Ok(FailureMode::Free),
        "broken" => return Ok(FailureMode::Broken),
        _ => {}
    }
    let finite = |v: &str| -> Result<f64, FailureError> {
        let x: f64 = v.trim().parse().map_err(|_| unknown())?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(FailureError::NonFiniteMode {
                text: t.to_string(),
            })
        }
    };
    if let Some((kind, value)) = t.split_once(':') {
        return match kind.trim().to_ascii_lowercase().as_str() {
            "vel" => Ok(FailureMode::Velocity(finite(value)?)),
            "scale" => Ok(FailureMode::Scaled(finite(value)?)),
            _ => Err(unknown()),
        };
    }
    Ok(FailureMode::Velocity(finite(t)?))
}

/// A failed joint anywhere on the manipulator: leg and joint from 0, and how it fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Failure {
    /// Leg index, from 0.
    pub leg: usize,
    /// Joint index within the leg, from 0.
    pub joint: usize,
    /// How the joint fails.
    pub mode: FailureMode,
}

/// Checks a failure set against the legs: legs and joints exist, no joint twice, values
/// finite, `free` only on an active joint, and at least one leg not broken.
pub fn validate_set(legs: &[Leg], failures: &[Failure]) -> Result<(), FailureError> {
    for (n, f) in failures.iter().enumerate() {
        let Some(leg) = legs.get(f.leg) else {
            return Err(FailureError::NoSuchLeg {
                leg: f.leg + 1,
                legs: legs.len(),
            });
        };
        let Some(joint) = leg.joints.get(f.joint) else {
            return Err(FailureError::NoSuchJoint {
                leg: f.leg + 1,
                joint: f.joint + 1,
                joints: leg.len(),
            });
        };
        let value = match f.mode {
            FailureMode::Velocity(v) | FailureMode::Scaled(v) => v,
            _ => 0.0,
        };
        if !value.is_finite() {
            return Err(FailureError::NonFinite {
                leg: f.leg + 1,
                joint: f.joint + 1,
            });
        }
        if f.mode == FailureMode::Free && !joint.actuation.is_active() {
            return Err(FailureError::FreeOnPassive {
                leg: f.leg + 1,
                joint: joint.name.clone(),
            });
        }
        if failures[..n]
            .iter()
            .any(|g| g.leg == f.leg && g.joint == f.joint)
        {
            return Err(FailureError::Duplicate {
                leg: f.leg + 1,
                joint: f.joint + 1,
            });
        }
    }
    let lost = |i: usize| {
        failures
            .iter()
            .any(|f| f.leg == i && f.mode == FailureMode::Broken)
    };
    if (0..legs.len()).all(lost) {
        return Err(FailureError::NoLegLeft { legs: legs.len() });
    }
    Ok(())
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
    /// Text that is no failure mode.
    #[error(
        "'{text}' is not a failure mode (expected jam, free, broken, vel:V or a number V, scale:K)"
    )]
    UnknownMode {
        /// The text given.
        text: String,
    },
    /// A mode with a value that is not finite (`vel:inf`).
    #[error("'{text}': the failure mode's value is not finite")]
    NonFiniteMode {
        /// The text given.
        text: String,
    },
    /// `free` on a joint that is passive already.
    #[error(
        "joint '{joint}' of leg {leg} is passive already: only an active joint can become free"
    )]
    FreeOnPassive {
        /// Leg number, from 1.
        leg: usize,
        /// Joint name.
        joint: String,
    },
    /// Every leg is broken: no manipulator is left.
    #[error("the failures break all {legs} legs: no leg is left")]
    NoLegLeft {
        /// Number of legs of the model.
        legs: usize,
    },
    /// `scale:K` needs a commanded velocity, which only a simulation has.
    #[error("joint {joint} of leg {leg}: scale:K needs a commanded velocity (simulate only)")]
    ScaleNeedsCommand {
        /// Leg number, from 1.
        leg: usize,
        /// Joint number, from 1.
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
