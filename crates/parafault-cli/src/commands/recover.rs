//! `parafault recover`: every quantity of sec. 3.1 at one pose, for failures on one or
//! several legs, as a table laid out like the paper's Table 1 or as JSON.

use anyhow::Result;
use parafault::failure::{validate_set, Failure, FailureMode, JointFailure};
use parafault::joint::VelocityLimit;
use parafault::limits::LimitsError;
use parafault::robot::{RecoverOptions, RobotError};

use crate::cli::RecoverArgs;
use crate::commands::platform;
use crate::input::{self, bad};

/// Jam and vel failures grouped by leg (leg from 0, its failed joints).
pub type LegFailures = Vec<(usize, Vec<JointFailure>)>;

/// The failures of the `--fail` flags: every failure with its mode (for the platform
/// section), and the jam and vel failures grouped by leg, legs in order of first mention
/// (the per-leg tables of sec. 3).
pub fn failures(
    legs: &[parafault::leg::Leg],
    flags: &[String],
    leg: Option<usize>,
) -> Result<(Vec<Failure>, LegFailures)> {
    let default_leg = leg
        .map(|n| input::leg_index("--leg", legs, &n.to_string()))
        .transpose()?;
    let mut out: LegFailures = Vec::new();
    let mut all: Vec<Failure> = Vec::new();
    for f in flags {
        let (l, joint, v) = input::joint_ref("--fail", legs, f, default_leg, true)?;
        if all.iter().any(|g| g.leg == l && g.joint == joint) {
            return Err(bad(format!(
                "--fail: joint {} of leg {} is given twice",
                joint + 1,
                l + 1
            )));
        }
        let fl = platform::failure("--fail", legs, f, v, l, joint)?;
        all.push(fl);
        let velocity = match fl.mode {
            FailureMode::Jammed => 0.0,
            FailureMode::Velocity(x) => x,
            FailureMode::Scaled(_) => {
                return Err(bad(format!(
                    "--fail: '{f}': scale:K needs a commanded velocity: only `simulate` takes it (here: jam, vel:V or V, free, broken)"
                )))
            }
            FailureMode::Free | FailureMode::Broken => continue,
        };
        let i = match out.iter().position(|(x, _)| *x == l) {
            Some(i) => i,
            None => {
                out.push((l, Vec::new()));
                out.len() - 1
            }
        };
        out[i].1.push(JointFailure { joint, velocity });
    }
    validate_set(legs, &all).map_err(|e| bad(format!("--fail: {e}")))?;
    Ok((all, out))
}

fn per_joint_list(
    flag: &str,
    text: &Option<String>,
    legs: &[usize],
    sizes: &[usize],
) -> Result<Option<Vec<f64>>> {
    let Some(t) = text else { return Ok(None) };
    let v = input::numbers(flag, t, 0, "one number per joint of the failed leg")?;
    for (&l, &n) in legs.iter().zip(sizes) {
        if v.len() != n {
            return Err(bad(format!(
                "{flag}: leg {} has {n} joints, got {} values",
                l + 1,
                v.len()
            )));
        }
    }
    Ok(Some(v))
}

/// Velocity limits of every joint of every leg: the model's `velocity_limit`s, overridden
/// by the `--limit [LEG.]JOINT=MAX` or `=MIN:MAX` flags.
pub fn limits(
    legs: &[parafault::leg::Leg],
    flags: &[String],
    leg: Option<usize>,
) -> Result<Vec<Vec<Option<VelocityLimit>>>> {
    let default_leg = leg
        .map(|n| input::leg_index("--leg", legs, &n.to_string()))
        .transpose()?;
    let mut out: Vec<Vec<Option<VelocityLimit>>> = legs
        .iter()
        .map(|l| l.joints.iter().map(|j| j.velocity_limit).collect())
        .collect();
    for f in flags {
        let (l, joint, v) = input::joint_ref("--limit", legs, f, default_leg, true)?;
        let unit = legs[l].joints[joint].kind.velocity_unit();
        let what = format!("MAX or MIN:MAX in {unit}, MIN <= 0 <= MAX");
        let lim = match v.split_once(':') {
            Some((lo, hi)) => VelocityLimit {
                min: input::number("--limit", lo.trim(), &what)?,
                max: input::number("--limit", hi.trim(), &what)?,
            },
            None => {
                let m = input::number("--limit", v, &what)?;
                if m < 0.0 {
                    return Err(bad(format!(
                        "--limit: '{f}': MAX must be >= 0 (|q_dot| <= MAX)"
                    )));
                }
                VelocityLimit::symmetric(m)
            }
        };
        if lim.min > 0.0 || lim.max < 0.0 {
            return Err(bad(format!(
                "--limit: '{f}': the range must contain 0 (MIN <= 0 <= MAX), as in model files"
            )));
        }
        out[l][joint] = Some(lim);
    }
    Ok(out)
}

/// Runs the command.
pub fn run(a: &RecoverArgs) -> Result<()> {
    let robot = input::load_robot(&a.pose.model)?;
    let dim = robot.dimension();
    let coords = input::pose("--pose", &a.pose.pose, dim)?;
    let v = input::twist("--twist", &a.twist, dim)?;
    let fixed = input::fixed_joints(robot.legs(), &a.pose.joints)?;
    let config = input::configuration(&robot, &coords, &fixed)?;
    let (all_fails, fails) = failures(robot.legs(), &a.fails, a.leg)?;
    let task_weights = platform::task_weights(&a.weights_task, dim)?;
    let plat = robot
        .platform(&config, &v, &all_fails, task_weights.as_deref())
        .map_err(|e| platform::robot_error("--fail", e))?;
    let legs: Vec<usize> = fails.iter().map(|(l, _)| *l).collect();
    let sizes: Vec<usize> = legs.iter().map(|&l| robot.legs()[l].len()).collect();
    let weights = per_joint_list("--weights", &a.weights, &legs, &sizes)?;
    if let Some(w) = &weights {
        if let Some(x) = w.iter().find(|x| **x <= 0.0) {
            return Err(bad(format!(
                "--weights: {x} is not positive; weights must be > 0"
            )));
        }
    }
    let lambda = per_joint_list("--lambda", &a.lambda, &legs, &sizes)?;
    let limits = if a.limits || !a.limit.is_empty() {
        let lims = limits(robot.legs(), &a.limit, a.leg)?;
        if let Some(l) = legs.iter().find(|&&l| lims[l].iter().all(|x| x.is_none())) {
            return Err(bad(format!(
                "--limits: leg {} of model '{}' has no velocity limits; give them with --limit JOINT=MAX (the paper's models have none)",
                l + 1,
                robot.name()
            )));
        }
        Some(lims)
    } else {
        None
    };
    let opts = RecoverOptions {
        weights,
        lambda,
        limits,
    };
    let result = robot
        .recover(&config, &v, &fails, &opts)
        .map_err(|e| match e {
            // a solver that did not converge is not the user's input
            RobotError::Limits {
                leg,
                source: source @ LimitsError::NotConverged { .. },
            } => anyhow::anyhow!("recovery within limits on leg {}: {source}", leg + 1),
            RobotError::Limits { source, .. } => bad(format!("--limit: {source}")),
            RobotError::Linalg(e) => anyhow::Error::new(e),
            e => bad(e.to_string()),
        })?;
    // warned only once every flag is read: bad input stays one line on stderr
    if !plat.controlled_before_failure {
        eprintln!(
            "warning: the platform is uncontrolled at this pose before any failure (an actuation singularity: constraint rank below {dim} with every actuator healthy)"
        );
    }
    if a.json {
        let mut out = match result.legs.as_slice() {
            [one] => serde_json::to_value(one)?,
            // only free or broken failures: no leg of sec. 3.1
            [] => serde_json::json!({ "legs": [] }),
            _ => serde_json::to_value(&result)?,
        };
        if let serde_json::Value::Object(map) = &mut out {
            map.insert("platform".into(), serde_json::to_value(&plat)?);
        }
        crate::outln!("{out}");
        return Ok(());
    }
    crate::output::print(&parafault_io::report::recover::table(
        &robot,
        &coords,
        &v,
        &all_fails,
        opts.limits.as_deref(),
        &result,
        &plat,
    ));
    Ok(())
}
