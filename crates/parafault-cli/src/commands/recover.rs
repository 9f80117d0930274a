//! `parafault recover`: every quantity of sec. 3.1 at one pose, for failures on one or
//! several legs, as a table laid out like the paper's Table 1 or as JSON.

use anyhow::Result;
use parafault::failure::{validate_set, Failure, FailureMode, JointFailure};
use parafault::joint::{JointKind, VelocityLimit};
use parafault::leg::Leg;
use parafault::limits::LimitsError;
use parafault::recovery::Verdict;
use parafault::robot::{LegRecoveryReport, LimitedComparisonReport, RecoverOptions, RobotError};

use crate::cli::RecoverArgs;
use crate::commands::platform;
use crate::input::{self, bad};
use crate::output::{num, num_row, row, twist_labels, twist_units};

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
    crate::outln!(
        "{}: pose {}, twist V = [{}] ({})",
        robot.name(),
        input::pose_text(&coords),
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        twist_units(dim)
    );
    for (r, (_, fs)) in result.legs.iter().zip(&fails) {
        let leg = &robot.legs()[r.leg - 1];
        print_leg(leg, &v, fs, r);
        if let (Some(lims), Some(c)) = (&opts.limits, &r.limited) {
            print_limited(leg, r.leg, &lims[r.leg - 1], c);
        }
    }
    if result.legs.len() > 1 {
        crate::outln!(
            "\nplatform verdict: {} (worst over the failed legs)",
            result.verdict.as_str()
        );
    }
    platform::print_platform(robot.legs(), dim, &all_fails, &plat);
    Ok(())
}

fn print_leg(l: &Leg, v: &[f64], failed: &[JointFailure], r: &LegRecoveryReport) {
    let m = v.len();
    crate::outln!(
        "\nleg {} ({}), joint velocities (m/s for P, rad/s for R)",
        r.leg,
        l.layout()
    );
    crate::outln!("{}", row("joint", l.joints.iter().map(|j| j.name.clone())));
    let q: Vec<String> = l
        .joints
        .iter()
        .zip(r.q.iter())
        .map(|(j, x)| match j.kind {
            JointKind::Revolute => format!("{:.3}d", x.to_degrees()),
            JointKind::Prismatic => format!("{x:.3}"),
        })
        .collect();
    crate::outln!("{}", row("q (m, deg)", q));
    crate::outln!("{}", num_row("q_dot (eq. 24)", r.q_dot.iter()));
    let fail_cells = (0..l.len()).map(|k| {
        failed
            .iter()
            .find(|f| f.joint == k)
            .map_or("-".to_string(), |f| {
                if f.velocity == 0.0 {
                    "jam".into()
                } else {
                    format!("{:.3}", f.velocity)
                }
            })
    });
    crate::outln!("{}", row("failed: q_dot_ch", fail_cells));
    crate::outln!("{}", num_row("q_dot_f (eq. 27)", r.q_dot_f.iter()));
    crate::outln!("{}", num_row("dq_corr (eq. 9/13)", r.dq_corr.iter()));
    crate::outln!("{}", num_row("q_dot_r (eq. 30)", r.q_dot_r.iter()));
    crate::outln!(
        "\nleg Jacobian J (eq. 3), rows {}",
        twist_labels(m).join(", ")
    );
    for jr in &r.jacobian {
        crate::outln!("{}", num_row("", jr.iter()));
    }
    crate::outln!("\ntwists at P, base frame ({})", twist_units(m));
    crate::outln!("{}", row("", twist_labels(m).iter().map(|s| s.to_string())));
    crate::outln!("{}", num_row("V", v.iter()));
    crate::outln!("{}", num_row("V_f (eq. 4)", r.v_f.iter()));
    crate::outln!("{}", num_row("dV_f (eq. 5)", r.dv_f.iter()));
    crate::outln!("{}", num_row("V_perp (eq. 14)", r.v_perp.iter()));
    crate::outln!("{}", num_row("V_r (eq. 6)", r.v_r.iter()));
    crate::outln!("{}", num_row("dV_r (eq. 11)", r.dv_r.iter()));
    crate::outln!("{}", num_row("eq. 16 (recoverable)", r.dv_f_held.iter()));
    crate::outln!(
        "{}",
        row(
            "recovered",
            r.recoverable.iter().map(|b| if *b {
                "yes".to_string()
            } else {
                "no".to_string()
            })
        )
    );
    if let Some(g) = &r.joint_parameter_singularity {
        crate::outln!(
            "\njoint-parameter singularity (sigma_min of U/S axes, 0 = gimbal lock): {}",
            crate::output::joint_parameter_cells(&g.groups).join(", ")
        );
        crate::outln!(
            "leg singularity (sigma_min, ideal spherical joints): {:.3}",
            g.leg_sigma_min
        );
    }
    crate::outln!(
        "\nverdict: {} recovery (rank J_f = {}; from dV_r{})",
        r.verdict.as_str(),
        r.rank_f,
        if r.verdict == Verdict::Full {
            " = 0"
        } else {
            " != 0"
        }
    );
}

fn print_limited(
    l: &Leg,
    leg_no: usize,
    lims: &[Option<VelocityLimit>],
    c: &LimitedComparisonReport,
) {
    let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
    crate::outln!("\nwithin joint velocity limits (sec. 3.1.3), leg {leg_no}");
    crate::outln!("{}", row("joint", l.joints.iter().map(|j| j.name.clone())));
    crate::outln!(
        "{}",
        row(
            "limit",
            lims.iter().map(|x| match x {
                None => "-".to_string(),
                Some(v) if v.min == -v.max => format!("+-{}", num(v.max)),
                Some(v) => format!("{}:{}", num(v.min), num(v.max)),
            })
        )
    );
    crate::outln!("{}", num_row("q_dot paper iteration", c.paper.q_dot.iter()));
    crate::outln!("{}", num_row("q_dot optimum", c.optimal.q_dot.iter()));
    crate::outln!(
        "{}",
        row(
            "",
            twist_labels(c.paper.v.len()).iter().map(|s| s.to_string())
        )
    );
    crate::outln!("{}", num_row("V paper iteration", c.paper.v.iter()));
    crate::outln!("{}", num_row("dV paper iteration", c.paper.dv.iter()));
    crate::outln!("{}", num_row("V optimum", c.optimal.v.iter()));
    crate::outln!("{}", num_row("dV optimum", c.optimal.dv.iter()));
    let names = |ks: &[usize]| {
        if ks.is_empty() {
            "none".to_string()
        } else {
            ks.iter()
                .filter_map(|&k| l.joints.get(k - 1).map(|j| j.name.clone()))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    crate::outln!(
        "paper iteration: {} recovery, |dV| = {}, held at a limit: {}",
        c.paper.verdict.as_str(),
        num(norm(&c.paper.dv)),
        names(&c.paper.saturated)
    );
    crate::outln!(
        "optimum: {} ({}), scale s = {}, |dV| = {}, at a limit: {}",
        c.optimal.method.as_str(),
        c.optimal.verdict.as_str(),
        c.optimal
            .scale
            .map_or("none".to_string(), |s| format!("{s:.6}")),
        num(norm(&c.optimal.dv)),
        names(&c.optimal.saturated)
    );
    crate::outln!("the two {}", if c.differ { "differ" } else { "agree" });
}
