//! Model files (TOML) and the built-in models: the file schema (`schema.rs`),
//! the checks and builder with U/S expansion (`build.rs`), loading and parsing
//! (here) and the built-in models ([`builtin`]).
//!
//! A model file describes the legs of a manipulator as chains of joints (see
//! [`crate::leg`] for the frames). Lengths in m, angles in rad, except keys that end in
//! `_deg`. The format is documented in the README ("Model files"); every key is checked:
//! unknown keys, missing fields, duplicate joint names, non-finite numbers, legs with no
//! joints and axes of zero length are errors that name the file and the key.
//!
//! Spatial models (`dimension = 6`) may write a universal or spherical joint as one entry,
//! `type = "U"` / `"S"`, expanded into two / three passive revolute joints `NAME1..` about
//! `axes` meeting at one point (see [`crate::spherical`] for their joint-parameter
//! singularity); error keys number the file's entries.

mod build;
mod builtin;
mod schema;

pub use builtin::{builtin, builtin_names, BUILTINS};

use std::path::Path;

use thiserror::Error;

use build::Builder;
use schema::ModelFile;

use crate::leg::Leg;
use crate::manipulator::Manipulator;
use crate::screw::Pose;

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
    /// Likely unit slips the file passes with (`parafault check` prints them): a value in
    /// a radian field (the angles of `home_pose`, a revolute joint's `home`, `min`, `max`)
    /// outside [-2 pi, 2 pi], such as degrees written where radians are read.
    pub unit_warnings: Vec<String>,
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

/// Largest model file read (bytes): the built-ins are about 2 KB; a manipulator of
/// [`MAX_LEGS`] legs of [`MAX_JOINTS`] joints fits in far less. Reading stops there, so a
/// device such as `/dev/urandom` or a huge file is refused at once.
pub const MAX_MODEL_BYTES: u64 = 1 << 20;

/// Most legs a model may have.
pub const MAX_LEGS: usize = 64;

/// Most joint entries a leg may have in a model file (a `U` or `S` entry counts once).
pub const MAX_JOINTS: usize = 32;

/// Loads a built-in model by name, or else a model file by path (at most
/// [`MAX_MODEL_BYTES`] of UTF-8 text).
///
/// # Errors
///
/// [`ModelError::NotFound`] when the name is no built-in and no readable file;
/// [`ModelError::Invalid`] for a file over the size limit or not UTF-8 text; otherwise as
/// [`parse`].
pub fn load(name_or_path: &str) -> Result<Model, ModelError> {
    if let Some(text) = builtin(name_or_path) {
        return parse(text, &format!("builtin:{name_or_path}"));
    }
    let not_found = |e: std::io::Error| ModelError::NotFound {
        name: name_or_path.to_string(),
        reason: e.to_string(),
        builtins: builtin_names().join(", "),
    };
    let invalid = |message: String| ModelError::Invalid {
        file: name_or_path.to_string(),
        key: "(file)".to_string(),
        message,
    };
    let file = std::fs::File::open(Path::new(name_or_path)).map_err(not_found)?;
    let mut bytes = Vec::new();
    use std::io::Read as _;
    file.take(MAX_MODEL_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(not_found)?;
    if bytes.len() as u64 > MAX_MODEL_BYTES {
        return Err(invalid(format!(
            "the file is larger than {MAX_MODEL_BYTES} bytes, the limit for a model file; \
             is it a model (TOML text)?"
        )));
    }
    let text = String::from_utf8(bytes)
        .map_err(|_| invalid("the file is not UTF-8 text; a model is a TOML file".into()))?;
    parse(&text, name_or_path)
}

/// Parses and validates a model from TOML text; `file` names it in errors.
///
/// # Errors
///
/// [`ModelError::Syntax`] for TOML syntax, unknown keys, missing fields or values of
/// the wrong type (with the line); [`ModelError::Invalid`] for a value that parses but
/// is not valid (naming the key).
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
    check_sizes(&raw, file)?;
    Builder { file }.build(raw)
}

/// Refuses more than [`MAX_LEGS`] legs or [`MAX_JOINTS`] joint entries per leg before
/// anything is built (a model of 10^5 legs made `inspect` allocate 160 GB).
fn check_sizes(raw: &ModelFile, file: &str) -> Result<(), ModelError> {
    let invalid = |key: String, message: String| ModelError::Invalid {
        file: file.to_string(),
        key,
        message,
    };
    if raw.legs.len() > MAX_LEGS {
        return Err(invalid(
            "legs".into(),
            format!("{} legs; at most {MAX_LEGS} are supported", raw.legs.len()),
        ));
    }
    for (i, leg) in raw.legs.iter().enumerate() {
        if leg.joints.len() > MAX_JOINTS {
            return Err(invalid(
                format!("legs[{}].joints", i + 1),
                format!(
                    "{} joints; at most {MAX_JOINTS} per leg are supported",
                    leg.joints.len()
                ),
            ));
        }
    }
    Ok(())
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
