//! The model builder: checks every value of a parsed model file (naming the key that
//! is wrong), expands the `U` / `S` shorthand of spatial models into two / three passive
//! revolute joints about axes meeting at one point, and builds the legs and the
//! manipulator.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use super::schema::{
    ActuationFile, EffortLimitFile, JointFile, KindFile, LegFile, LimitFile, ModelFile,
};
use super::{AnyManipulator, Model, ModelError};
use crate::joint::{Actuation, EffortLimit, Joint, JointKind, VelocityLimit};
use crate::leg::Leg;
use crate::linalg::Tolerances;
use crate::manipulator::{Manipulator, ManipulatorError};
use crate::screw::pose_from_coords;

/// Origin, position range and velocity limit of a joint entry, checked.
struct Placement {
    origin: Vector3<f64>,
    min: Option<f64>,
    max: Option<f64>,
    velocity_limit: Option<VelocityLimit>,
}

/// Checks a parsed model file and builds the manipulator; `file` names it in errors.
pub(super) struct Builder<'a> {
    pub(super) file: &'a str,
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

    /// Builds a model from its file contents (every key checked).
    pub(super) fn build(&self, raw: ModelFile) -> Result<Model, ModelError> {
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
        let legs = raw
            .legs
            .iter()
            .enumerate()
            .map(|(i, l)| self.leg(i, l, dim, home_pose.as_ref()))
            .collect::<Result<Vec<_>, _>>()?;
        let unit_warnings = unit_warnings(raw.home_pose.as_deref(), dim, &legs);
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
            unit_warnings,
        })
    }

    fn leg(
        &self,
        i: usize,
        l: &LegFile,
        dim: usize,
        home: Option<&crate::screw::Pose>,
    ) -> Result<Leg, ModelError> {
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
        if let Some(k) = l.joints.iter().position(|j| j.kind == KindFile::Cable) {
            let jkey = |f: &str| format!("legs[{}].joints[{}].{f}", i + 1, k + 1);
            if l.joints.len() != 1 {
                return Err(self.err(
                    jkey("type"),
                    "a cable is a whole leg: give its leg no other joint entries",
                ));
            }
            if l.end.is_some()
                || l.platform_angle_deg.is_some()
                || l.platform_rotation_deg.is_some()
            {
                return Err(self.err(
                    key("end"),
                    "a cable leg takes no `end`, `platform_angle_deg` or `platform_rotation_deg`: it runs from `base` straight to the platform point",
                ));
            }
            let (joints, platform_rotation) =
                self.cable(&jkey, &l.joints[k], dim, &base, &platform_point, home)?;
            return Ok(Leg {
                name: l.name.clone().unwrap_or_else(|| format!("{}", i + 1)),
                base,
                platform_point,
                end: Vector3::zeros(),
                platform_rotation,
                joints,
            });
        }
        let mut joints: Vec<Joint> = Vec::with_capacity(l.joints.len());
        for (k, jf) in l.joints.iter().enumerate() {
            let jkey = |f: &str| format!("legs[{}].joints[{}].{f}", i + 1, k + 1);
            for joint in self.expand(&jkey, jf, dim)? {
                if joint.name.trim().is_empty() {
                    return Err(self.err(jkey("name"), "joint names must not be empty"));
                }
                if joints.iter().any(|j| j.name == joint.name) {
                    let hint = if matches!(jf.kind, KindFile::Universal | KindFile::Spherical) {
                        " (a U or S entry expands into NAME1, NAME2[, NAME3]: give each U or S entry of the leg its own `name`)"
                    } else {
                        ""
                    };
                    return Err(self.err(
                        jkey("name"),
                        format!(
                            "joint name '{}' is used twice in this leg; give each joint its own name{hint}",
                            joint.name
                        ),
                    ));
                }
                joints.push(joint);
            }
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

    /// A cable entry -> its joints and the platform rotation in the last link frame:
    /// planar R-P-R (`alpha` at A_i, the length `NAME` (default `l`) along the cable from
    /// A_i to B_i, `beta` at B_i), spatial U-P-S (`u1, u2` at A_i about two axes normal to
    /// the cable's home direction, `NAME`, `s1, s2, s3` at B_i). The length is active,
    /// `cable = true`, with `min` (default 0) / `max`, `velocity_limit` and its tension
    /// bounds `tension = [t_min, t_max]` (N, default `[0, inf]`, `0 <= t_min <= t_max`)
    /// as its effort limit. Home values put the chain at the model's home pose (or at the
    /// platform frame = base frame without one).
    #[allow(clippy::too_many_arguments)]
    fn cable(
        &self,
        jkey: &dyn Fn(&str) -> String,
        jf: &JointFile,
        dim: usize,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        home: Option<&crate::screw::Pose>,
    ) -> Result<(Vec<Joint>, UnitQuaternion<f64>), ModelError> {
        for (field, given) in [
            ("axis", jf.axis.is_some()),
            ("axes", jf.axes.is_some()),
            ("origin", jf.origin.is_some()),
            ("home", jf.home.is_some()),
            ("redundant", jf.redundant),
            ("effort_limit", jf.effort_limit.is_some()),
        ] {
            if given {
                return Err(self.err(
                    jkey(field),
                    format!("a cable takes no `{field}`: it runs from `base` to the platform point; give its bounds as `tension = [t_min, t_max]`"),
                ));
            }
        }
        let tension = match &jf.tension {
            None => EffortLimit {
                min: 0.0,
                max: f64::INFINITY,
            },
            Some(t) => {
                if t.len() != 2 || t.iter().any(|x| x.is_nan()) {
                    return Err(self.err(jkey("tension"), "give [t_min, t_max] in N"));
                }
                if !t[0].is_finite() || t[0] < 0.0 || t[0] > t[1] {
                    return Err(self.err(
                        jkey("tension"),
                        format!(
                            "need 0 <= t_min <= t_max (a cable only pulls), got [{}, {}]",
                            t[0], t[1]
                        ),
                    ));
                }
                EffortLimit {
                    min: t[0],
                    max: t[1],
                }
            }
        };
        let velocity_limit = self.velocity_limit(jkey, &jf.velocity_limit)?;
        let min = Some(self.finite(&jkey("min"), jf.min.unwrap_or(0.0))?);
        let max = jf.max.map(|x| self.finite(&jkey("max"), x)).transpose()?;
        let pose = home.copied().unwrap_or_else(crate::screw::Pose::identity);
        let b_home = pose * nalgebra::Point3::from(*b);
        let d = b_home.coords - a;
        let len = d.norm();
        if len.is_nan() || len <= 1e-9 || !len.is_finite() {
            return Err(self.err(
                jkey("type"),
                "the cable has zero length at the home pose (base = platform point)",
            ));
        }
        let u = d / len;
        let name = jf.name.clone().unwrap_or_else(|| "l".to_string());
        let rev = |name: &str, axis: Vector3<f64>, home: f64| Joint {
            name: name.to_string(),
            kind: JointKind::Revolute,
            actuation: Actuation::Passive,
            origin: Vector3::zeros(),
            axis: Unit::new_normalize(axis),
            home,
            redundant: false,
            min: None,
            max: None,
            velocity_limit: None,
            effort_limit: None,
            cable: false,
        };
        let length = |axis: Vector3<f64>| Joint {
            name: name.clone(),
            kind: JointKind::Prismatic,
            actuation: Actuation::Active,
            origin: Vector3::zeros(),
            axis: Unit::new_normalize(axis),
            home: len,
            redundant: false,
            min,
            max,
            velocity_limit,
            effort_limit: Some(tension),
            cable: true,
        };
        if dim == 3 {
            // B = A + Rot(alpha) (-l, 0): alpha is the direction from B_i to A_i.
            let alpha = (-u.y).atan2(-u.x);
            let (_, _, phi) = pose.rotation.euler_angles();
            let beta = crate::screw::wrap_angle(phi - alpha);
            Ok((
                vec![
                    rev("alpha", Vector3::z(), alpha),
                    length(-Vector3::x()),
                    rev("beta", Vector3::z(), beta),
                ],
                UnitQuaternion::identity(),
            ))
        } else {
            // U axes normal to the home direction u, the length along u, the S at B_i
            // with the home platform orientation (all revolutes at 0 at home, far from
            // the U's and the S's gimbal lock).
            let helper = if u.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let n1 = u.cross(&helper).normalize();
            let n2 = u.cross(&n1);
            Ok((
                vec![
                    rev("u1", n1, 0.0),
                    rev("u2", n2, 0.0),
                    length(u),
                    rev("s1", Vector3::x(), 0.0),
                    rev("s2", Vector3::y(), 0.0),
                    rev("s3", Vector3::z(), 0.0),
                ],
                pose.rotation,
            ))
        }
    }

    /// One file entry -> its joints: an R or P entry is one joint; a U (S) entry is two
    /// (three) passive revolute joints named `NAME1, NAME2[, NAME3]` (`NAME` = its `name`,
    /// default `u` or `s`), about `axes` (default x, y[, z] of the link frame), meeting at
    /// `origin`: the first sits at `origin`, the others at 0 in the frame of the one before.
    fn expand(
        &self,
        jkey: &dyn Fn(&str) -> String,
        jf: &JointFile,
        dim: usize,
    ) -> Result<Vec<Joint>, ModelError> {
        if jf.tension.is_some() {
            return Err(self.err(
                jkey("tension"),
                "only `type = \"cable\"` entries take `tension`; give an actuator `effort_limit` instead",
            ));
        }
        let (count, letter, default_prefix) = match jf.kind {
            KindFile::Revolute | KindFile::Prismatic => {
                return Ok(vec![self.joint(jkey, jf, dim)?])
            }
            KindFile::Cable => {
                return Err(self.err(
                    jkey("type"),
                    "a cable is a whole leg: give its leg no other joint entries",
                ))
            }
            KindFile::Universal => (2usize, "U", "u"),
            KindFile::Spherical => (3usize, "S", "s"),
        };
        if dim != 6 {
            return Err(self.err(
                jkey("type"),
                format!("`{}` ({letter}) joints need a spatial model (`dimension = 6`); in a planar model use `revolute` or `prismatic` joints", if count == 2 { "universal" } else { "spherical" }),
            ));
        }
        let reject = |field: &str, given: bool, why: &str| -> Result<(), ModelError> {
            if given {
                Err(self.err(
                    jkey(field),
                    format!("a {letter} joint takes no `{field}`: {why}"),
                ))
            } else {
                Ok(())
            }
        };
        reject(
            "axis",
            jf.axis.is_some(),
            "give its axes as `axes = [[x, y, z], ...]`",
        )?;
        reject(
            "home",
            jf.home.is_some(),
            "its revolute joints start at 0 (the axes as given)",
        )?;
        reject("redundant", jf.redundant, "it is a passive joint")?;
        if matches!(jf.actuation, ActuationFile::Active) {
            return Err(self.err(
                jkey("actuation"),
                format!("a {letter} joint is passive; write its revolute joints out to drive one"),
            ));
        }
        let axes: Vec<Vector3<f64>> = match &jf.axes {
            None => [Vector3::x(), Vector3::y(), Vector3::z()][..count].to_vec(),
            Some(a) => {
                if a.len() != count {
                    return Err(self.err(
                        jkey("axes"),
                        format!("a {letter} joint needs {count} axes, got {}", a.len()),
                    ));
                }
                a.iter()
                    .enumerate()
                    .map(|(n, v)| self.vector(&jkey(&format!("axes[{}]", n + 1)), v, dim))
                    .collect::<Result<_, _>>()?
            }
        };
        let mut units = Vec::with_capacity(count);
        for (n, a) in axes.iter().enumerate() {
            let Some(u) = unit_axis(a) else {
                return Err(self.err(
                    jkey(&format!("axes[{}]", n + 1)),
                    "the axis has zero length",
                ));
            };
            units.push(u);
        }
        // Independent axes at the zero position (the measure of `spherical` is 1 for
        // orthogonal axes); below 1e-6 the joint is locked from the start.
        let independent = if count == 2 {
            units[0].cross(&units[1]).norm()
        } else {
            units[0].cross(&units[1]).dot(&units[2]).abs()
        };
        if independent < 1e-6 {
            return Err(self.err(
                jkey("axes"),
                format!("the axes of a {letter} joint must be linearly independent"),
            ));
        }
        let prefix = jf
            .name
            .clone()
            .unwrap_or_else(|| default_prefix.to_string());
        let Placement {
            origin,
            min,
            max,
            velocity_limit,
        } = self.placement(jkey, jf, dim)?;
        Ok(units
            .into_iter()
            .enumerate()
            .map(|(n, axis)| Joint {
                name: format!("{prefix}{}", n + 1),
                kind: JointKind::Revolute,
                actuation: match jf.actuation {
                    ActuationFile::Lockable => Actuation::Lockable,
                    _ => Actuation::Passive,
                },
                origin: if n == 0 { origin } else { Vector3::zeros() },
                axis,
                home: 0.0,
                redundant: false,
                min,
                max,
                velocity_limit,
                effort_limit: None,
                cable: false,
            })
            .collect())
    }

    fn joint(
        &self,
        jkey: &dyn Fn(&str) -> String,
        jf: &JointFile,
        dim: usize,
    ) -> Result<Joint, ModelError> {
        let kind = match jf.kind {
            KindFile::Prismatic => JointKind::Prismatic,
            _ => JointKind::Revolute,
        };
        if jf.axes.is_some() {
            return Err(self.err(
                jkey("axes"),
                "only U and S joints take `axes`; give a revolute or prismatic joint one `axis`",
            ));
        }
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
        let Some(axis) = unit_axis(&axis) else {
            return Err(self.err(jkey("axis"), "the axis has zero length"));
        };
        let Placement {
            origin,
            min,
            max,
            velocity_limit,
        } = self.placement(jkey, jf, dim)?;
        let home = self.finite(&jkey("home"), jf.home.unwrap_or(0.0))?;
        let Some(name) = jf.name.clone() else {
            return Err(self.err(
                jkey("name"),
                "missing field `name`: add `name = \"..\"` (only U and S joints may leave it out)",
            ));
        };
        Ok(Joint {
            name,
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
            effort_limit: self.effort_limit(jkey, &jf.effort_limit, jf.actuation)?,
            cable: false,
        })
    }

    /// `effort_limit`: one number `|tau| <= e` or `[min, max]` with `min <= max` (N or
    /// N m), only on active joints.
    fn effort_limit(
        &self,
        jkey: &dyn Fn(&str) -> String,
        limit: &Option<EffortLimitFile>,
        actuation: ActuationFile,
    ) -> Result<Option<EffortLimit>, ModelError> {
        let key = jkey("effort_limit");
        let Some(limit) = limit else {
            return Ok(None);
        };
        if !matches!(actuation, ActuationFile::Active) {
            return Err(self.err(
                key,
                "only active joints take an effort limit (add `actuation = \"active\"` or remove it)",
            ));
        }
        let lim = match limit {
            EffortLimitFile::Symmetric(v) => {
                let v = self.finite(&key, *v)?;
                if v < 0.0 {
                    return Err(self.err(key, "a symmetric effort limit must be >= 0"));
                }
                EffortLimit::symmetric(v)
            }
            EffortLimitFile::Range(r) => {
                if r.len() != 2 {
                    return Err(self.err(key, "give one number (symmetric) or [min, max]"));
                }
                let lo = self.finite(&key, r[0])?;
                let hi = self.finite(&key, r[1])?;
                if lo > hi {
                    return Err(self.err(key, format!("min {lo} is above max {hi}")));
                }
                EffortLimit { min: lo, max: hi }
            }
        };
        Ok(Some(lim))
    }

    /// The keys every joint entry shares, checked: `origin` (default 0), the position
    /// range `min <= max` and `velocity_limit`.
    fn placement(
        &self,
        jkey: &dyn Fn(&str) -> String,
        jf: &JointFile,
        dim: usize,
    ) -> Result<Placement, ModelError> {
        let origin = match &jf.origin {
            Some(o) => self.vector(&jkey("origin"), o, dim)?,
            None => Vector3::zeros(),
        };
        let min = jf.min.map(|x| self.finite(&jkey("min"), x)).transpose()?;
        let max = jf.max.map(|x| self.finite(&jkey("max"), x)).transpose()?;
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo > hi {
                return Err(self.err(jkey("min"), format!("min {lo} is above max {hi}")));
            }
        }
        let velocity_limit = self.velocity_limit(jkey, &jf.velocity_limit)?;
        Ok(Placement {
            origin,
            min,
            max,
            velocity_limit,
        })
    }

    fn velocity_limit(
        &self,
        jkey: &dyn Fn(&str) -> String,
        limit: &Option<LimitFile>,
    ) -> Result<Option<VelocityLimit>, ModelError> {
        Ok(match limit {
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
        })
    }
}

/// The unit vector along a joint axis given in any nonzero length; `None` for a zero
/// vector.
/// Where the norm overflows (`[1e200, 0]`: inf) or underflows (`[1e-200, 0]`), the axis is
/// scaled by its largest component first, so that both give the x axis instead of a
/// zero column in the Jacobian; axes of ordinary length are normalised directly (the
/// same bits as before this guard).
fn unit_axis(a: &Vector3<f64>) -> Option<Unit<Vector3<f64>>> {
    let norm = a.norm();
    if norm.is_finite() && norm > 1e-100 {
        return Unit::try_new(*a, 0.0);
    }
    let scale = a.amax();
    if !scale.is_finite() || scale <= 0.0 {
        return None;
    }
    Unit::try_new(a / scale, 0.0)
}

/// The values of radian fields outside [-2 pi, 2 pi] ([`Model::unit_warnings`]): the
/// orientation entries of `home_pose` (planar: the third; spatial: the last three) and the
/// `home`, `min`, `max` of revolute joints, keys numbered from 1 as in the errors.
fn unit_warnings(home_pose: Option<&[f64]>, dim: usize, legs: &[crate::leg::Leg]) -> Vec<String> {
    let turn = 2.0 * std::f64::consts::PI;
    let odd = |x: f64| x.is_finite() && x.abs() > turn;
    let say = |key: String, x: f64| {
        format!(
            "`{key}` = {x} rad is outside [-2 pi, 2 pi] ({:.1} deg): degrees in a radian field? (write the key with _deg or the value in rad)",
            x.to_degrees()
        )
    };
    let mut out = Vec::new();
    let first_angle = if dim == 3 { 2 } else { 3 };
    for (k, &x) in home_pose
        .unwrap_or(&[])
        .iter()
        .enumerate()
        .skip(first_angle)
    {
        if odd(x) {
            out.push(say(format!("home_pose[{}]", k + 1), x));
        }
    }
    for (i, leg) in legs.iter().enumerate() {
        for (k, j) in leg.joints.iter().enumerate() {
            if j.kind != crate::joint::JointKind::Revolute {
                continue;
            }
            let key = |f: &str| format!("legs[{}].joints[{}].{f}", i + 1, k + 1);
            for (f, x) in [("home", Some(j.home)), ("min", j.min), ("max", j.max)] {
                if let Some(x) = x.filter(|&x| odd(x)) {
                    out.push(say(key(f), x));
                }
            }
        }
    }
    out
}
