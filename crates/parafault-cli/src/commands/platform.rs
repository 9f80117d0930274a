//! The platform-level section shared by `recover`, `inspect`, `map`, `simulate` and
//! `check`: the `--fail LEG.JOINT=MODE` vocabulary of the library
//! ([`parafault::failure::parse_mode`]: jam, vel:V or a number, scale:K, free, broken)
//! and the report of [`parafault::platform`] (control, reach, commands, redundancy).

use anyhow::Result;
use parafault::failure::{parse_mode, Failure};
use parafault::joint::JointKind;
use parafault::leg::Leg;
use parafault::platform::{ModeFamily, PlatformError};
use parafault::robot::RobotError;

use crate::input::{self, bad};

/// Unit of a joint's velocity.
pub fn unit(legs: &[Leg], leg: usize, joint: usize) -> &'static str {
    if legs[leg].joints[joint].kind == JointKind::Revolute {
        "rad/s"
    } else {
        "m/s"
    }
}

/// One `--fail` value `text` whose mode part is `mode_text`, on joint `joint` of leg
/// `leg` (from 0): the mode read by the library.
pub fn failure(
    flag: &str,
    legs: &[Leg],
    text: &str,
    mode_text: &str,
    leg: usize,
    joint: usize,
) -> Result<Failure> {
    let mode = parse_mode(mode_text).map_err(|e| match e {
        parafault::failure::FailureError::UnknownMode { .. } => bad(format!(
            "{flag}: '{mode_text}' is not a number or a failure mode in '{text}' (jam, vel:V or V in {}, scale:K, free, broken)",
            unit(legs, leg, joint)
        )),
        _ => bad(format!("{flag}: '{text}': {e}")),
    })?;
    Ok(Failure { leg, joint, mode })
}

/// A library error of the platform analysis: bad input (exit 2) when it is the user's.
pub fn platform_error(flag: &str, e: PlatformError) -> anyhow::Error {
    match e {
        PlatformError::Failure(_) | PlatformError::BadTaskWeights { .. } => {
            bad(format!("{flag}: {e}"))
        }
        _ => anyhow::anyhow!("platform analysis: {e}"),
    }
}

/// A façade error of [`parafault::robot::Robot::platform`]: bad input (exit 2) when it
/// is the user's.
pub fn robot_error(flag: &str, e: RobotError) -> anyhow::Error {
    match e {
        RobotError::Platform(p) => platform_error(flag, p),
        RobotError::Linalg(_) => anyhow::anyhow!("platform analysis: {e}"),
        e => bad(e.to_string()),
    }
}

/// The `--weights-task W1,..` flag: one positive number per twist component (`dim`).
pub fn task_weights(text: &Option<String>, dim: usize) -> Result<Option<Vec<f64>>> {
    let Some(t) = text else { return Ok(None) };
    let w = input::numbers(
        "--weights-task",
        t,
        dim,
        "one positive weight per twist component",
    )?;
    if let Some(x) = w.iter().find(|x| x.is_nan() || **x <= 0.0) {
        return Err(bad(format!(
            "--weights-task: {x} is not positive; weights must be > 0"
        )));
    }
    Ok(Some(w))
}

/// The `--modes jam,free,broken` flag (each at most once, at least one).
pub fn modes(text: &str) -> Result<Vec<ModeFamily>> {
    let mut out = Vec::new();
    for t in text.split(',') {
        let m = ModeFamily::parse(t).map_err(|_| {
            bad(format!(
                "--modes: '{}' is not a failure mode of the survey (jam, free, broken)",
                t.trim()
            ))
        })?;
        if out.contains(&m) {
            return Err(bad(format!("--modes: '{}' is given twice", m.as_str())));
        }
        out.push(m);
    }
    Ok(out)
}
