//! `parafault statics`: the force dual of `recover` at one pose (issue 14): actuator
//! efforts for a required platform wrench, static failures (`free`, `effort:T`, `jam`,
//! `broken`), the wrench held, and within effort or tension bounds the largest scale of
//! the wrench held. A table laid out like `recover`'s, or one JSON object.

use anyhow::Result;
use parafault::joint::EffortLimit;
use parafault::leg::Leg;
use parafault::robot::RobotError;
use parafault::statics::{StaticFailure, StaticMode, StaticsOptions};

use crate::cli::StaticsArgs;
use crate::input::{self, bad};

/// The `--fail LEG.JOINT=MODE` flags (the joint reference parsed as every other command
/// does, the mode by the library).
pub fn failures(legs: &[Leg], flags: &[String]) -> Result<Vec<StaticFailure>> {
    failures_of("--fail", legs, flags)
}

/// [`failures`] of the flag `flag` (`--fail`, or `map --wrench-fail`), named in messages.
pub fn failures_of(flag: &str, legs: &[Leg], flags: &[String]) -> Result<Vec<StaticFailure>> {
    let mut out: Vec<StaticFailure> = Vec::new();
    for f in flags {
        let (leg, joint, v) = input::joint_ref(flag, legs, f, None, false)?;
        let mode = StaticMode::parse(v).map_err(|e| bad(format!("{flag}: {e}")))?;
        let j = &legs[leg].joints[joint];
        if matches!(mode, StaticMode::Free | StaticMode::Effort(_)) && !j.actuation.is_active() {
            return Err(bad(format!(
                "{flag}: joint '{}' of leg {} is passive: only an actuator can be free or stuck at an effort (use jam or broken)",
                j.name,
                leg + 1
            )));
        }
        if out.iter().any(|g| g.leg == leg && g.joint == joint) {
            return Err(bad(format!(
                "{flag}: joint '{}' of leg {} is given twice",
                j.name,
                leg + 1
            )));
        }
        out.push(StaticFailure { leg, joint, mode });
    }
    Ok(out)
}

/// The `--effort-limit LEG.JOINT=MAX` or `=MIN:MAX` flags.
pub fn effort_limits(legs: &[Leg], flags: &[String]) -> Result<Vec<(usize, usize, EffortLimit)>> {
    let mut out = Vec::new();
    for f in flags {
        let (leg, joint, v) = input::joint_ref("--effort-limit", legs, f, None, false)?;
        let j = &legs[leg].joints[joint];
        if !j.actuation.is_active() {
            return Err(bad(format!(
                "--effort-limit: joint '{}' of leg {} is passive: only actuators have effort limits",
                j.name,
                leg + 1
            )));
        }
        let unit = if j.kind == parafault::joint::JointKind::Prismatic {
            "N"
        } else {
            "N m"
        };
        let what = format!("MAX or MIN:MAX in {unit}, MIN <= MAX");
        let lim = match v.split_once(':') {
            Some((lo, hi)) => EffortLimit {
                min: input::number("--effort-limit", lo.trim(), &what)?,
                max: input::number("--effort-limit", hi.trim(), &what)?,
            },
            None => {
                let m = input::number("--effort-limit", v, &what)?;
                if m < 0.0 {
                    return Err(bad(format!(
                        "--effort-limit: '{f}': MAX must be >= 0 (|tau| <= MAX)"
                    )));
                }
                EffortLimit::symmetric(m)
            }
        };
        if lim.min > lim.max {
            return Err(bad(format!(
                "--effort-limit: '{f}': MIN must not exceed MAX"
            )));
        }
        out.push((leg, joint, lim));
    }
    Ok(out)
}

/// Runs the command.
pub fn run(a: &StaticsArgs) -> Result<()> {
    let robot = input::load_robot(&a.pose.model)?;
    let dim = robot.dimension();
    let coords = input::pose("--pose", &a.pose.pose, dim)?;
    let what = if dim == 3 {
        "FX,FY,MZ in N, N, N m"
    } else {
        "FX,FY,FZ,NX,NY,NZ in N and N m"
    };
    let w = input::numbers("--wrench", &a.wrench, dim, what)?;
    let fixed = input::fixed_joints(robot.legs(), &a.pose.joints)?;
    let config = input::configuration(&robot, &coords, &fixed)?;
    let fails = failures(robot.legs(), &a.fails)?;
    let limits = effort_limits(robot.legs(), &a.effort_limit)?;
    let n_act: usize = robot
        .legs()
        .iter()
        .map(|l| l.joints.iter().filter(|j| j.actuation.is_active()).count())
        .sum();
    let weights = match &a.weights {
        None => None,
        Some(t) => {
            let v = input::numbers(
                "--weights",
                t,
                n_act,
                "one positive weight per actuator, model order",
            )?;
            if let Some(x) = v.iter().find(|x| **x <= 0.0) {
                return Err(bad(format!(
                    "--weights: {x} is not positive; weights must be > 0"
                )));
            }
            Some(v)
        }
    };
    let opts = StaticsOptions {
        weights,
        limits,
        model_limits: true,
    };
    let wbox = match &a.wrench_box {
        Some(t) => Some(input::wrench_box(t, dim)?),
        None => None,
    };
    let r = robot
        .statics_set(&config, &w, wbox.as_deref(), &fails, &opts)
        .map_err(|e| match e {
            RobotError::Statics(parafault::statics::StaticsError::Solver(s)) => {
                anyhow::anyhow!("statics: {s}")
            }
            RobotError::Linalg(e) => anyhow::Error::new(e),
            e => bad(e.to_string()),
        })?;
    if a.json {
        crate::outln!("{}", serde_json::to_value(&r)?);
        return Ok(());
    }
    crate::output::print(&parafault_io::report::statics::table(
        &robot, &coords, &w, &fails, &r,
    ));
    Ok(())
}
