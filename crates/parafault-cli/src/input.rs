//! Raw flags -> validated inputs. Every error here is bad input (exit code 2) and names
//! the flag or model key that fixes it.

use anyhow::Result;
use parafault::leg::Leg;
use parafault::manipulator::{Configuration, JointValue};
use parafault::reference::{self, RefError};
use parafault::robot::Robot;

/// Marks an error as bad input: the process exits with code 2.
#[derive(Debug)]
pub struct BadInput(pub String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// A bad-input error with this message.
pub fn bad(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(msg.into()))
}

/// Loads a built-in model or a model file.
pub fn load_robot(name: &str) -> Result<Robot> {
    Robot::load(name).map_err(|e| bad(e.to_string()))
}

/// Parses `A,B,C` into exactly `n` finite numbers (`n = 0`: any count).
pub fn numbers(flag: &str, text: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let mut out = Vec::with_capacity(parts.len());
    for p in &parts {
        let x: f64 = p
            .parse()
            .map_err(|_| bad(format!("{flag}: '{p}' is not a number (expected {what})")))?;
        if !x.is_finite() {
            return Err(bad(format!(
                "{flag}: '{p}' is not a finite number (expected {what})"
            )));
        }
        out.push(x);
    }
    if n != 0 && out.len() != n {
        return Err(bad(format!(
            "{flag}: expected {n} comma-separated numbers ({what}), got {}",
            out.len()
        )));
    }
    Ok(out)
}

/// `--wrench-box` for task dimension `dim`: one half-width `b_k >= 0` per wrench
/// component (N, N m).
pub fn wrench_box(text: &str, dim: usize) -> Result<Vec<f64>> {
    let what = if dim == 3 {
        "BX,BY,BMZ >= 0 in N, N, N m"
    } else {
        "BX,BY,BZ,BNX,BNY,BNZ >= 0 in N and N m"
    };
    let b = numbers("--wrench-box", text, dim, what)?;
    if let Some(x) = b.iter().find(|x| **x < 0.0) {
        return Err(bad(format!(
            "--wrench-box: {x} is negative (expected half-widths {what})"
        )));
    }
    Ok(b)
}

/// The pose flag for task dimension `dim`: planar PX,PY,PHI_DEG; spatial
/// X,Y,Z,ROLL,PITCH,YAW (angles in degrees on the command line, radians from here on).
pub fn pose(flag: &str, text: &str, dim: usize) -> Result<Vec<f64>> {
    let what = if dim == 3 {
        "PX,PY,PHI_DEG in m, m, degrees"
    } else {
        "X,Y,Z,ROLL,PITCH,YAW in m and degrees"
    };
    let mut v = numbers(flag, text, dim, what)?;
    for (i, x) in v.iter_mut().enumerate() {
        if is_angle(i, dim) {
            *x = x.to_radians();
        }
    }
    Ok(v)
}

/// Whether task coordinate `i` of a pose of dimension `dim` is an angle (planar phi;
/// spatial roll, pitch, yaw).
fn is_angle(i: usize, dim: usize) -> bool {
    i >= if dim == 3 { 2 } else { 3 }
}

/// Largest magnitude of a twist component (m/s or rad/s): far past any manipulator, and
/// small enough that the products of eq. 4-16 (twists times Jacobian entries, their
/// squares in the norms) stay finite and the verdict is not decided on overflowed values.
pub const MAX_TWIST: f64 = 1e6;

/// A twist flag for task dimension `dim` (m/s, rad/s), each component at most
/// [`MAX_TWIST`] in magnitude.
pub fn twist(flag: &str, text: &str, dim: usize) -> Result<Vec<f64>> {
    let what = if dim == 3 {
        "VX,VY,WZ in m/s, m/s, rad/s"
    } else {
        "VX,VY,VZ,WX,WY,WZ in m/s and rad/s"
    };
    let v = numbers(flag, text, dim, what)?;
    if let Some(x) = v.iter().find(|x| x.abs() > MAX_TWIST) {
        return Err(bad(format!(
            "{flag}: component {x} is larger than {MAX_TWIST:e} in magnitude (m/s, rad/s); results would overflow"
        )));
    }
    Ok(v)
}

/// Resolves a leg given by number (from 1) or name to its index
/// ([`parafault::reference::parse_leg`]).
pub fn leg_index(flag: &str, legs: &[Leg], text: &str) -> Result<usize> {
    reference::parse_leg(legs, text).map_err(|e| bad(format!("{flag}: {e}")))
}

/// A `[LEG.]JOINT=VALUE` reference: (leg index, joint index, value text), the reference
/// resolved by [`parafault::reference::parse_joint_ref`]. Without `LEG.`, the leg is
/// `default_leg` (an error if there is none; `has_leg_flag`: the command has a `--leg`
/// flag the message may point to).
pub fn joint_ref<'a>(
    flag: &str,
    legs: &[Leg],
    text: &'a str,
    default_leg: Option<usize>,
    has_leg_flag: bool,
) -> Result<(usize, usize, &'a str)> {
    let Some((lhs, value)) = text.split_once('=') else {
        return Err(bad(format!(
            "{flag}: '{text}' should be JOINT=VALUE or LEG.JOINT=VALUE"
        )));
    };
    match reference::parse_joint_ref(legs, lhs, default_leg) {
        Ok(r) => Ok((r.leg, r.joint, value.trim())),
        Err(RefError::NoLeg { .. }) => {
            let or_leg = if has_leg_flag { " or give --leg" } else { "" };
            Err(bad(format!(
                "{flag}: '{text}' names no leg: write it LEG.{}={}, e.g. 1.{text}{or_leg}",
                lhs.trim(),
                value.trim()
            )))
        }
        Err(e) => Err(bad(format!("{flag}: {e}"))),
    }
}

/// A finite number from a flag's value.
pub fn number(flag: &str, text: &str, what: &str) -> Result<f64> {
    let x: f64 = text
        .parse()
        .map_err(|_| bad(format!("{flag}: '{text}' is not a number ({what})")))?;
    if !x.is_finite() {
        return Err(bad(format!("{flag}: '{text}' is not finite ({what})")));
    }
    Ok(x)
}

/// `--joint LEG.JOINT=VALUE` flags: values of redundant joints.
pub fn fixed_joints(legs: &[Leg], flags: &[String]) -> Result<Vec<JointValue>> {
    let mut out = Vec::new();
    for f in flags {
        let (leg, joint, v) = joint_ref("--joint", legs, f, None, false)?;
        let j = &legs[leg].joints[joint];
        if out
            .iter()
            .any(|o: &JointValue| o.leg == leg && o.joint == joint)
        {
            return Err(bad(format!(
                "--joint: joint '{}' of leg {} is given twice; give each joint once",
                j.name,
                leg + 1
            )));
        }
        if !j.redundant {
            return Err(bad(format!(
                "--joint: joint '{}' of leg {} is not redundant: inverse kinematics solves it (mark it `redundant = true` in the model to hold it)",
                j.name,
                leg + 1
            )));
        }
        let value = number("--joint", v, j.kind.unit())?;
        out.push(JointValue { leg, joint, value });
    }
    Ok(out)
}

/// Solves every leg at the pose (m, rad), as bad input when the pose is out of reach.
pub fn configuration(robot: &Robot, pose: &[f64], fixed: &[JointValue]) -> Result<Configuration> {
    robot
        .inverse_kinematics(pose, fixed)
        .map_err(|e| bad(format!("--pose: {e}")))
}
