//! The platform-level section shared by `recover`, `inspect`, `map`, `simulate` and
//! `check`: the `--fail LEG.JOINT=MODE` vocabulary of the library
//! ([`parafault::failure::parse_mode`]: jam, vel:V or a number, scale:K, free, broken)
//! and the report of [`parafault::platform`] (control, reach, commands, redundancy).

use anyhow::Result;
use parafault::failure::{parse_mode, Failure};
use parafault::joint::JointKind;
use parafault::leg::Leg;
use parafault::platform::{ModeFamily, PlatformError};
use parafault::robot::{PlatformReport, RobotError};

use crate::input::{self, bad};
use crate::output::{num, row, twist_labels};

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

/// The platform section of the `recover` table.
pub fn print_platform(legs: &[Leg], dim: usize, failures: &[Failure], a: &PlatformReport) {
    let labels = twist_labels(dim);
    let names: Vec<String> = failures
        .iter()
        .map(|f| {
            format!(
                "{}.{}={}",
                f.leg + 1,
                legs[f.leg].joints[f.joint].name,
                f.mode.label()
            )
        })
        .collect();
    crate::outln!(
        "\nplatform (every leg together; failures: {})",
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    );
    crate::outln!(
        "  control: rank {} of {} ({} constraint rows){}",
        a.constraint_rank,
        dim,
        a.constraint_rows,
        if a.controlled {
            ", controlled".to_string()
        } else {
            format!(
                ", UNCONTROLLED along {}",
                a.uncontrolled_directions
                    .iter()
                    .map(|d| format!(
                        "[{}]",
                        d.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let lost: Vec<String> = a.lost_legs.iter().map(|l| l.to_string()).collect();
    if !lost.is_empty() {
        crate::outln!("  lost legs: {}", lost.join(", "));
    }
    if !a.consistent {
        crate::outln!(
            "  reach: the legs' fixed motions admit no common twist (binding residual {:.3e}): the mechanism binds",
            a.binding_residual
        );
    }
    crate::outln!(
        "{}",
        row("  component", labels.iter().map(|s| s.to_string()))
    );
    crate::outln!("{}", row("  achievable V*", a.v.iter().map(|x| num(*x))));
    crate::outln!("{}", row("  dV = V - V*", a.dv.iter().map(|x| num(*x))));
    crate::outln!(
        "{}",
        row(
            "  recoverable",
            a.recoverable
                .iter()
                .map(|b| if *b { "yes" } else { "no" }.to_string())
        )
    );
    crate::outln!("  commands for V* (joint velocities, m/s for P, rad/s for R):");
    for c in &a.legs {
        let leg = &legs[c.leg - 1];
        let cells: Vec<String> = leg
            .joints
            .iter()
            .zip(c.q_dot.iter())
            .map(|(j, q)| format!("{}={}", j.name, num(*q)))
            .collect();
        crate::outln!("    leg {}: {}", c.leg, cells.join("  "));
    }
    crate::outln!(
        "  redundancy: actuation {} (constraint rows - {dim}), kinematic per leg [{}], legs that can be lost keeping control: {}",
        a.redundancy.actuation,
        a.redundancy
            .kinematic
            .iter()
            .map(|k| k.map_or("lost".to_string(), |x| x.to_string()))
            .collect::<Vec<_>>()
            .join(", "),
        if a.redundancy.losable_legs.is_empty() {
            "none".to_string()
        } else {
            a.redundancy
                .losable_legs
                .iter()
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    crate::outln!("platform-level verdict: {}", a.verdict.as_str());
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

/// `LEG.JOINT` names of a failure set (`leg 2` for a broken leg).
pub fn set_name(legs: &[Leg], failures: &[Failure]) -> String {
    failures
        .iter()
        .map(|f| {
            if f.mode == parafault::failure::FailureMode::Broken {
                format!("leg {}", f.leg + 1)
            } else {
                format!("{}.{}", f.leg + 1, legs[f.leg].joints[f.joint].name)
            }
        })
        .collect::<Vec<_>>()
        .join("+")
}
