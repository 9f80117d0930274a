//! Model files (TOML) and the built-in models.
//!
//! A model file describes the legs of a manipulator as chains of joints (see
//! [`crate::leg`] for the frames). Lengths in m, angles in rad, except keys that end in
//! `_deg`. The format is documented in the README ("Model files"); every key is checked:
//! unknown keys, missing fields, duplicate joint names, non-finite numbers, legs with no
//! joints and axes of zero length are errors that name the file and the key.

mod builtin;

pub use builtin::{builtin, builtin_names, BUILTINS};

use std::path::Path;

use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde::Deserialize;
use thiserror::Error;

use crate::joint::{Actuation, Joint, JointKind, VelocityLimit};
use crate::leg::Leg;
use crate::linalg::Tolerances;
use crate::manipulator::{Manipulator, ManipulatorError};
use crate::screw::{pose_from_coords, Pose};

/// Errors in reading or checking a model.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// Neither a built-in name nor a readable file.
    #[error("no built-in model or file named '{name}' ({reason}); built-in models: {builtins}")]
    NotFound {
        /// What was asked for.
        name: String,
        /// Why the file could not be read.
        reason: String,
        /// The built-in names, comma-separated.
        builtins: String,
    },
    /// TOML syntax, an unknown key, a missing field or a value of the wrong type.
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// File (or `builtin:NAME`).
        file: String,
        /// Line of the error, from 1 (0 if unknown).
        line: usize,
        /// What is wrong, as the TOML reader says it.
        message: String,
    },
    /// A value that parses but is not valid.
    #[error("{file}: key `{key}`: {message}")]
    Invalid {
        /// File (or `builtin:NAME`).
        file: String,
        /// Key path such as `legs[1].joints[2].axis`, numbered from 1.
        key: String,
        /// What is wrong and how to fix it.
        message: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    name: String,
    #[serde(default)]
    description: String,
    dimension: usize,
    #[serde(default)]
    home_pose: Option<Vec<f64>>,
    legs: Vec<LegFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LegFile {
    #[serde(default)]
    name: Option<String>,
    base: Vec<f64>,
    #[serde(default)]
    platform: Option<Vec<f64>>,
    #[serde(default)]
    platform_polar: Option<PolarFile>,
    #[serde(default)]
    end: Option<Vec<f64>>,
    #[serde(default)]
    platform_angle_deg: Option<f64>,
    #[serde(default)]
    platform_rotation_deg: Option<Vec<f64>>,
    #[serde(default)]
    joints: Vec<JointFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolarFile {
    r: f64,
    theta_deg: f64,
}

#[derive(Debug, Deserialize, Clone, Copy)]
enum KindFile {
    #[serde(rename = "revolute", alias = "R")]
    Revolute,
    #[serde(rename = "prismatic", alias = "P")]
    Prismatic,
}

#[derive(Debug, Deserialize, Clone, Copy, Default)]
#[serde(rename_all = "lowercase")]
enum ActuationFile {
    Active,
    #[default]
    Passive,
    Lockable,
}

#[derive(Debug, Deserialize)]
#[serde(
    untagged,
    expecting = "`velocity_limit` must be one number (|q_dot| <= v) or [min, max] with min <= 0 <= max"
)]
enum LimitFile {
    Symmetric(f64),
    Range(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: String,
    #[serde(rename = "type")]
    kind: KindFile,
    #[serde(default)]
    actuation: ActuationFile,
    #[serde(default)]
    axis: Option<Vec<f64>>,
    #[serde(default)]
    origin: Option<Vec<f64>>,
    #[serde(default)]
    home: f64,
    #[serde(default)]
    redundant: bool,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
    #[serde(default)]
    velocity_limit: Option<LimitFile>,
}

/// A loaded model: a planar or a spatial manipulator.
#[derive(Clone, Debug)]
pub enum AnyManipulator {
    /// Task dimension 3, twists `[vx, vy, wz]`, poses `[px, py, phi]`.
    Planar(Manipulator<3>),
    /// Task dimension 6, twists `[vx, vy, vz, wx, wy, wz]`, poses `[x, y, z, roll, pitch, yaw]`.
    Spatial(Manipulator<6>),
}

/// A model as read: the manipulator, its optional home pose and where it came from.
#[derive(Clone, Debug)]
pub struct Model {
    /// The manipulator.
    pub manipulator: AnyManipulator,
    /// Home pose of the platform (`home_pose` key), if the file gives one.
    pub home_pose: Option<Pose>,
    /// `builtin:NAME` or the file path.
    pub source: String,
}

impl Model {
    /// Task dimension: 3 or 6.
    pub fn dimension(&self) -> usize {
        match self.manipulator {
            AnyManipulator::Planar(_) => 3,
            AnyManipulator::Spatial(_) => 6,
        }
    }

    /// Model name.
    pub fn name(&self) -> &str {
        match &self.manipulator {
            AnyManipulator::Planar(m) => m.name(),
            AnyManipulator::Spatial(m) => m.name(),
        }
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        match &self.manipulator {
            AnyManipulator::Planar(m) => m.description(),
            AnyManipulator::Spatial(m) => m.description(),
        }
    }

    /// The legs.
    pub fn legs(&self) -> &[Leg] {
        match &self.manipulator {
            AnyManipulator::Planar(m) => m.legs(),
            AnyManipulator::Spatial(m) => m.legs(),
        }
    }
}

/// Loads a built-in model by name, or else a model file by path.
pub fn load(name_or_path: &str) -> Result<Model, ModelError> {
    if let Some(text) = builtin(name_or_path) {
        return parse(text, &format!("builtin:{name_or_path}"));
    }
    let path = Path::new(name_or_path);
    match std::fs::read_to_string(path) {
        Ok(text) => parse(&text, name_or_path),
        Err(e) => Err(ModelError::NotFound {
            name: name_or_path.to_string(),
            reason: e.to_string(),
            builtins: builtin_names().join(", "),
        }),
    }
}

/// Parses and validates a model from TOML text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<Model, ModelError> {
    let raw: ModelFile = toml::from_str(text).map_err(|e| {
        // Count newlines on bytes: a span need not fall on a character boundary.
        let line = e
            .span()
            .map(|s| {
                let end = s.start.min(text.len());
                text.as_bytes()[..end]
                    .iter()
                    .filter(|b| **b == b'\n')
                    .count()
                    + 1
            })
            .unwrap_or(0);
        let message = e.message().trim().replace('\n', " ");
        let fix = syntax_fix(&message);
        ModelError::Syntax {
            file: file.to_string(),
            line,
            message: format!("{message}; {fix}"),
        }
    })?;
    Builder { file }.build(raw)
}

/// How to fix an error of the TOML reader, from its message.
fn syntax_fix(message: &str) -> &'static str {
    if message.starts_with("missing field") {
        "add it (the model format is in the README, \"Model files\")"
    } else if message.starts_with("unknown field") {
        "remove it or correct its spelling"
    } else if message.starts_with("unknown variant") {
        "use one of the values listed"
    } else if message.starts_with("invalid type") || message.starts_with("invalid value") {
        "give a value of the expected type"
    } else if message.starts_with('`') {
        "see the README, \"Model files\""
    } else {
        "fix the TOML syntax at this line"
    }
}

struct Builder<'a> {
    file: &'a str,
}

impl Builder<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            file: self.file.to_string(),
            key: key.into(),
            message: message.into(),
        }
    }

    fn finite(&self, key: &str, x: f64) -> Result<f64, ModelError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(
                key,
                format!("{x} is not a finite number; give a finite value"),
            ))
        }
    }

    /// A point or vector: 2 components in a planar model (z = 0), 3 in a spatial one.
    fn vector(&self, key: &str, v: &[f64], dim: usize) -> Result<Vector3<f64>, ModelError> {
        let n = if dim == 3 { 2 } else { 3 };
        if v.len() != n {
            return Err(self.err(
                key,
                format!(
                    "needs {n} numbers in a {} model, got {}",
                    if dim == 3 { "planar" } else { "spatial" },
                    v.len()
                ),
            ));
        }
        for x in v {
            self.finite(key, *x)?;
        }
        Ok(Vector3::new(v[0], v[1], if n == 3 { v[2] } else { 0.0 }))
    }

    fn build(&self, raw: ModelFile) -> Result<Model, ModelError> {
        let dim = raw.dimension;
        if dim != 3 && dim != 6 {
            return Err(self.err(
                "dimension",
                format!("{dim} is not a task dimension; use 3 (planar) or 6 (spatial)"),
            ));
        }
        if raw.legs.is_empty() {
            return Err(self.err("legs", "a model needs at least one [[legs]] table"));
        }
        let legs = raw
            .legs
            .iter()
            .enumerate()
            .map(|(i, l)| self.leg(i, l, dim))
            .collect::<Result<Vec<_>, _>>()?;
        let tol = Tolerances::default();
        let home_pose = match &raw.home_pose {
            None => None,
            Some(c) => {
                if c.len() != dim {
                    return Err(self.err(
                        "home_pose",
                        format!("needs {dim} task coordinates, got {}", c.len()),
                    ));
                }
                for x in c {
                    self.finite("home_pose", *x)?;
                }
                Some(if dim == 3 {
                    pose_from_coords(&nalgebra::SVector::<f64, 3>::from_column_slice(c))
                } else {
                    pose_from_coords(&nalgebra::SVector::<f64, 6>::from_column_slice(c))
                })
            }
        };
        let to_err = |e: ManipulatorError| self.err("legs", e.to_string());
        let manipulator = if dim == 3 {
            AnyManipulator::Planar(
                Manipulator::new(raw.name, raw.description, legs, tol).map_err(to_err)?,
            )
        } else {
            AnyManipulator::Spatial(
                Manipulator::new(raw.name, raw.description, legs, tol).map_err(to_err)?,
            )
        };
        Ok(Model {
            manipulator,
            home_pose,
            source: self.file.to_string(),
        })
    }

    fn leg(&self, i: usize, l: &LegFile, dim: usize) -> Result<Leg, ModelError> {
        let key = |k: &str| format!("legs[{}].{k}", i + 1);
        let base = self.vector(&key("base"), &l.base, dim)?;
        let platform_point = match (&l.platform, &l.platform_polar) {
            (Some(_), Some(_)) => {
                return Err(self.err(key("platform"), "give `platform` or `platform_polar`, not both"))
            }
            (Some(p), None) => self.vector(&key("platform"), p, dim)?,
            (None, Some(pp)) => {
                if dim != 3 {
                    return Err(self.err(
                        key("platform_polar"),
                        "only planar models take `platform_polar`; give `platform = [x, y, z]`",
                    ));
                }
                let r = self.finite(&key("platform_polar.r"), pp.r)?;
                let t = self.finite(&key("platform_polar.theta_deg"), pp.theta_deg)?.to_radians();
                Vector3::new(r * t.cos(), r * t.sin(), 0.0)
            }
            (None, None) => {
                return Err(self.err(
                    key("platform"),
                    "missing: give the platform point B_i as `platform = [x, y]` (platform frame, m) or `platform_polar = { r = .., theta_deg = .. }`",
                ))
            }
        };
        let end = match &l.end {
            Some(e) => self.vector(&key("end"), e, dim)?,
            None => Vector3::zeros(),
        };
        let platform_rotation = match (dim, l.platform_angle_deg, &l.platform_rotation_deg) {
            (3, a, None) => UnitQuaternion::from_euler_angles(
                0.0,
                0.0,
                self.finite(&key("platform_angle_deg"), a.unwrap_or(0.0))?
                    .to_radians(),
            ),
            (3, _, Some(_)) => {
                return Err(self.err(
                    key("platform_rotation_deg"),
                    "planar models take `platform_angle_deg` instead",
                ))
            }
            (_, Some(_), _) => {
                return Err(self.err(
                    key("platform_angle_deg"),
                    "spatial models take `platform_rotation_deg = [roll, pitch, yaw]` instead",
                ))
            }
            (_, None, r) => {
                let r = r.clone().unwrap_or_else(|| vec![0.0; 3]);
                if r.len() != 3 {
                    return Err(self.err(
                        key("platform_rotation_deg"),
                        "needs [roll, pitch, yaw] in degrees",
                    ));
                }
                for x in &r {
                    self.finite(&key("platform_rotation_deg"), *x)?;
                }
                UnitQuaternion::from_euler_angles(
                    r[0].to_radians(),
                    r[1].to_radians(),
                    r[2].to_radians(),
                )
            }
        };
        if l.joints.is_empty() {
            return Err(self.err(
                key("joints"),
                "a leg needs at least one joint: add [[legs.joints]] tables after its [[legs]]",
            ));
        }
        let mut joints: Vec<Joint> = Vec::with_capacity(l.joints.len());
        for (k, jf) in l.joints.iter().enumerate() {
            let jkey = |f: &str| format!("legs[{}].joints[{}].{f}", i + 1, k + 1);
            if jf.name.trim().is_empty() {
                return Err(self.err(jkey("name"), "joint names must not be empty"));
            }
            if joints.iter().any(|j| j.name == jf.name) {
                return Err(self.err(
                    jkey("name"),
                    format!(
                        "joint name '{}' is used twice in this leg; give each joint its own name",
                        jf.name
                    ),
                ));
            }
            joints.push(self.joint(&jkey, jf, dim)?);
        }
        Ok(Leg {
            name: l.name.clone().unwrap_or_else(|| format!("{}", i + 1)),
            base,
            platform_point,
            end,
            platform_rotation,
            joints,
        })
    }

    fn joint(
        &self,
        jkey: &dyn Fn(&str) -> String,
        jf: &JointFile,
        dim: usize,
    ) -> Result<Joint, ModelError> {
        let kind = match jf.kind {
            KindFile::Revolute => JointKind::Revolute,
            KindFile::Prismatic => JointKind::Prismatic,
        };
        let axis = match (dim, kind, &jf.axis) {
            (3, JointKind::Revolute, None) => Vector3::z(),
            (3, JointKind::Revolute, Some(_)) => {
                return Err(self.err(
                    jkey("axis"),
                    "planar revolute joints turn about +z: remove `axis`",
                ))
            }
            (_, _, Some(a)) => self.vector(&jkey("axis"), a, dim)?,
            (_, _, None) => {
                return Err(self.err(
                    jkey("axis"),
                    "missing: give the joint axis in the link frame",
                ))
            }
        };
        let Some(axis) = Unit::try_new(axis, 1e-12) else {
            return Err(self.err(jkey("axis"), "the axis has zero length"));
        };
        let origin = match &jf.origin {
            Some(o) => self.vector(&jkey("origin"), o, dim)?,
            None => Vector3::zeros(),
        };
        let home = self.finite(&jkey("home"), jf.home)?;
        let min = jf.min.map(|x| self.finite(&jkey("min"), x)).transpose()?;
        let max = jf.max.map(|x| self.finite(&jkey("max"), x)).transpose()?;
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo > hi {
                return Err(self.err(jkey("min"), format!("min {lo} is above max {hi}")));
            }
        }
        let velocity_limit = match &jf.velocity_limit {
            None => None,
            Some(LimitFile::Symmetric(v)) => {
                let v = self.finite(&jkey("velocity_limit"), *v)?;
                if v < 0.0 {
                    return Err(self.err(jkey("velocity_limit"), "a symmetric limit must be >= 0"));
                }
                Some(VelocityLimit::symmetric(v))
            }
            Some(LimitFile::Range(r)) => {
                if r.len() != 2 {
                    return Err(self.err(
                        jkey("velocity_limit"),
                        "give one number (symmetric) or [min, max]",
                    ));
                }
                let lo = self.finite(&jkey("velocity_limit"), r[0])?;
                let hi = self.finite(&jkey("velocity_limit"), r[1])?;
                if lo > 0.0 || hi < 0.0 {
                    return Err(self.err(
                        jkey("velocity_limit"),
                        "[min, max] must have min <= 0 <= max",
                    ));
                }
                Some(VelocityLimit { min: lo, max: hi })
            }
        };
        Ok(Joint {
            name: jf.name.clone(),
            kind,
            actuation: match jf.actuation {
                ActuationFile::Active => Actuation::Active,
                ActuationFile::Passive => Actuation::Passive,
                ActuationFile::Lockable => Actuation::Lockable,
            },
            origin,
            axis,
            home,
            redundant: jf.redundant,
            min,
            max,
            velocity_limit,
        })
    }
}
