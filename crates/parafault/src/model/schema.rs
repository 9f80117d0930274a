//! The model file schema: what a TOML model file may contain, as read by serde before
//! any check (unknown keys are refused here). The checks and the building of a
//! [`Manipulator`](crate::manipulator::Manipulator) are in `build.rs`.

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ModelFile {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) dimension: usize,
    #[serde(default)]
    pub(super) home_pose: Option<Vec<f64>>,
    pub(super) legs: Vec<LegFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LegFile {
    #[serde(default)]
    pub(super) name: Option<String>,
    pub(super) base: Vec<f64>,
    #[serde(default)]
    pub(super) platform: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) platform_polar: Option<PolarFile>,
    #[serde(default)]
    pub(super) end: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) platform_angle_deg: Option<f64>,
    #[serde(default)]
    pub(super) platform_rotation_deg: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) joints: Vec<JointFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PolarFile {
    pub(super) r: f64,
    pub(super) theta_deg: f64,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
pub(super) enum KindFile {
    #[serde(rename = "revolute", alias = "R")]
    Revolute,
    #[serde(rename = "prismatic", alias = "P")]
    Prismatic,
    /// Shorthand for two revolute joints whose axes meet at one point (spatial only).
    #[serde(rename = "universal", alias = "U")]
    Universal,
    /// Shorthand for three revolute joints whose axes meet at one point (spatial only).
    #[serde(rename = "spherical", alias = "S")]
    Spherical,
    /// A cable from A_i to B_i with actuated length: R-P-R (planar) or U-P-S (spatial).
    #[serde(rename = "cable")]
    Cable,
}

#[derive(Debug, Deserialize, Clone, Copy, Default)]
#[serde(rename_all = "lowercase")]
pub(super) enum ActuationFile {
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
pub(super) enum LimitFile {
    Symmetric(f64),
    Range(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(
    untagged,
    expecting = "`effort_limit` must be one number (|tau| <= e) or [min, max] with min <= max (N or N m)"
)]
pub(super) enum EffortLimitFile {
    Symmetric(f64),
    Range(Vec<f64>),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct JointFile {
    #[serde(default)]
    pub(super) name: Option<String>,
    #[serde(rename = "type")]
    pub(super) kind: KindFile,
    #[serde(default)]
    pub(super) actuation: ActuationFile,
    #[serde(default)]
    pub(super) axis: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) axes: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    pub(super) origin: Option<Vec<f64>>,
    #[serde(default)]
    pub(super) home: Option<f64>,
    #[serde(default)]
    pub(super) redundant: bool,
    #[serde(default)]
    pub(super) min: Option<f64>,
    #[serde(default)]
    pub(super) max: Option<f64>,
    #[serde(default)]
    pub(super) velocity_limit: Option<LimitFile>,
    #[serde(default)]
    pub(super) effort_limit: Option<EffortLimitFile>,
    #[serde(default)]
    pub(super) tension: Option<Vec<f64>>,
}
