//! One-degree-of-freedom joints of a leg (sec. 2): revolute or prismatic, active,
//! passive or lockable, with optional position range and velocity limit.
//!
//! Units: revolute positions in rad and velocities in rad/s; prismatic in m and m/s.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Serialize;

/// Revolute (R) or prismatic (P).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation about the joint axis; position in rad.
    Revolute,
    /// Translation along the joint axis; position in m.
    Prismatic,
}

impl JointKind {
    /// `"R"` or `"P"`, as in a leg's layout string (RPR, PRPR).
    pub fn letter(self) -> char {
        match self {
            JointKind::Revolute => 'R',
            JointKind::Prismatic => 'P',
        }
    }

    /// Unit of position (`"rad"` or `"m"`).
    pub fn unit(self) -> &'static str {
        match self {
            JointKind::Revolute => "rad",
            JointKind::Prismatic => "m",
        }
    }

    /// Unit of velocity (`"rad/s"` or `"m/s"`).
    pub fn velocity_unit(self) -> &'static str {
        match self {
            JointKind::Revolute => "rad/s",
            JointKind::Prismatic => "m/s",
        }
    }
}

/// Slack (rad or m) of every joint position range check: a value counts as inside
/// `[min, max]` when it lies within `RANGE_SLACK` of it (rounding of the inverse
/// kinematics, not a modelling tolerance).
pub const RANGE_SLACK: f64 = 1e-12;

/// How a joint is driven (sec. 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Actuation {
    /// Driven by an actuator.
    Active,
    /// Moves freely as the closed chain dictates.
    Passive,
    /// Passive but can be locked before a failure and released after it (sec. 3.1);
    /// counted as passive by the control analysis.
    Lockable,
}

impl Actuation {
    /// Whether an actuator drives the joint.
    pub fn is_active(self) -> bool {
        matches!(self, Actuation::Active)
    }
}

/// Velocity limit `min <= q_dot <= max` (rad/s or m/s), `min <= 0 <= max`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VelocityLimit {
    /// Lower bound, at most 0.
    pub min: f64,
    /// Upper bound, at least 0.
    pub max: f64,
}

impl VelocityLimit {
    /// Symmetric limit `|q_dot| <= max`.
    pub fn symmetric(max: f64) -> Self {
        VelocityLimit { min: -max, max }
    }

    /// Whether `q_dot` is within the limit, allowing `slack` beyond it.
    pub fn contains(&self, q_dot: f64, slack: f64) -> bool {
        q_dot >= self.min - slack && q_dot <= self.max + slack
    }
}

/// Effort limit `min <= tau <= max` of an actuator (N for a prismatic joint, N m for a
/// revolute one; for a cable, the tension `t`, see [`Joint::cable`]); `min <= max`, either
/// may be infinite. Used by the statics ([`crate::statics`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EffortLimit {
    /// Lower bound (N or N m).
    pub min: f64,
    /// Upper bound (N or N m).
    pub max: f64,
}

impl EffortLimit {
    /// Symmetric limit `|tau| <= max`.
    pub fn symmetric(max: f64) -> Self {
        EffortLimit { min: -max, max }
    }
}

/// A joint of a leg, placed in the frame of the link before it.
///
/// The leg frame chain starts at the base point A_i with the orientation of the base
/// frame; joint k sits at `origin` (m) in the frame left by joint k-1 and moves along or
/// about `axis` (unit vector in that same frame). Revolute joints rotate the frames after
/// them, prismatic joints translate them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Joint {
    /// Name, unique within the leg (`d`, `alpha`, `l`, `beta` in the paper).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Active, passive or lockable.
    pub actuation: Actuation,
    /// Position of the joint frame in the previous link frame (m).
    #[serde(skip)]
    pub origin: Vector3<f64>,
    /// Unit axis in the joint frame.
    #[serde(skip)]
    pub axis: Unit<Vector3<f64>>,
    /// Home position (rad or m): the seed of inverse kinematics and the value a redundant
    /// joint takes when none is given.
    pub home: f64,
    /// A redundant joint is held at a given value by inverse kinematics (such as the rail
    /// joint d_i of the 3-PRPR); the other joints are solved for.
    pub redundant: bool,
    /// Lower end of the position range (rad or m), if any.
    pub min: Option<f64>,
    /// Upper end of the position range (rad or m), if any.
    pub max: Option<f64>,
    /// Velocity limit, if any.
    pub velocity_limit: Option<VelocityLimit>,
    /// Effort limit of an active joint (`effort_limit` in a model file; a cable's
    /// `tension`), if any: the statics ([`crate::statics`]) keep the effort within it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub effort_limit: Option<EffortLimit>,
    /// Whether the joint is the actuated length of a cable (it can only pull: its effort
    /// is reported as the tension `t = -tau >= 0`, `tau` the effort along the joint axis
    /// pointing from the anchor A_i to the attachment B_i).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub cable: bool,
}

impl Joint {
    /// Rigid motion of the joint at position `q`, in its own frame.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }

    /// Whether position `q` lies in the joint's range (inclusive, `slack` beyond it allowed).
    pub fn in_range(&self, q: f64, slack: f64) -> bool {
        self.min.is_none_or(|lo| q >= lo - slack) && self.max.is_none_or(|hi| q <= hi + slack)
    }
}
