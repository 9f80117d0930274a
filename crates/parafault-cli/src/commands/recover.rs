//! `parafault recover`: every quantity of sec. 3.1 at one pose, for failures on one or
//! several legs, as a table laid out like the paper's Table 1 or as JSON.

use anyhow::Result;
use parafault::failure::{validate_set, Failure, FailureMode, JointFailure};
use parafault::joint::{JointKind, VelocityLimit};
use parafault::limits::{recover_limited, LimitedComparison, LimitedRecovery};
use parafault::manipulator::{Configuration, Manipulator};
use parafault::model::AnyManipulator;
use parafault::platform::{analyse, PlatformOptions};
use parafault::recovery::{LegRecovery, RecoveryOptions};
use parafault::screw::Twist;
use parafault::spherical::{joint_parameter_singularities, leg_sigma_min};
use serde_json::{json, Value};

use crate::cli::RecoverArgs;
use crate::commands::platform;
use crate::input::{self, bad};
use crate::output::{num, num_row, row, rows_json, twist_labels, twist_units, vec_json};

/// Runs the command.
pub fn run(a: &RecoverArgs) -> Result<()> {
    let model = input::load_model(&a.pose.model)?;
    match &model.manipulator {
        AnyManipulator::Planar(m) => run_m(m, a),
        AnyManipulator::Spatial(m) => run_m(m, a),
    }
}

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
    let mut out: Vec<(usize, Vec<JointFailure>)> = Vec::new();
    let mut all: Vec<Failure> = Vec::new();
    for f in flags {
        let (l, joint, v) = input::joint_ref("--fail", legs, f, default_leg)?;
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
        let (l, joint, v) = input::joint_ref("--limit", legs, f, default_leg)?;
        let unit = if legs[l].joints[joint].kind == JointKind::Revolute {
            "rad/s"
        } else {
            "m/s"
        };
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

fn run_m<const M: usize>(robot: &Manipulator<M>, a: &RecoverArgs) -> Result<()> {
    let coords = input::pose::<M>("--pose", &a.pose.pose)?;
    let v = input::twist::<M>("--twist", &a.twist)?;
    let fixed = input::fixed_joints(robot.legs(), &a.pose.joints)?;
    let pose = robot.pose(&coords);
    let config = input::configuration(robot, &pose, &fixed)?;
    let (all_fails, fails) = failures(robot.legs(), &a.fails, a.leg)?;
    let popts = PlatformOptions {
        task_weights: platform::task_weights::<M>(&a.weights_task)?,
        tolerances: robot.tolerances,
    };
    let healthy = analyse(robot, &config, &v, &[], &popts)
        .map_err(|e| platform::platform_error("--fail", e))?;
    if !healthy.control.controlled {
        eprintln!(
            "warning: the platform is uncontrolled at this pose before any failure (constraint rank {} of {M}: an actuation singularity)",
            healthy.control.rank
        );
    }
    let plat = analyse(robot, &config, &v, &all_fails, &popts)
        .map_err(|e| platform::platform_error("--fail", e))?;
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
    let opts = RecoveryOptions {
        weights,
        lambda: per_joint_list("--lambda", &a.lambda, &legs, &sizes)?,
        tolerances: robot.tolerances,
    };
    let result = robot
        .recover(&config, &v, &fails, &opts)
        .map_err(|e| bad(e.to_string()))?;
    let limited: Option<Vec<LimitedComparison<M>>> = if a.limits || !a.limit.is_empty() {
        let lims = limits(robot.legs(), &a.limit, a.leg)?;
        let mut out = Vec::new();
        for ((l, r), (_, fs)) in result.legs.iter().zip(&fails) {
            if lims[*l].iter().all(|x| x.is_none()) {
                return Err(bad(format!(
                    "--limits: leg {} of model '{}' has no velocity limits; give them with --limit JOINT=MAX (the paper's models have none)",
                    l + 1,
                    robot.name()
                )));
            }
            out.push(
                recover_limited(&r.jacobian, &v, &r.q_dot, fs, &lims[*l], &opts).map_err(|e| {
                    match e {
                        // a solver that did not converge is not the user's input
                        parafault::limits::LimitsError::NotConverged { .. } => {
                            anyhow::anyhow!("recovery within limits on leg {}: {e}", l + 1)
                        }
                        _ => bad(format!("--limit: {e}")),
                    }
                })?,
            );
        }
        Some(out)
    } else {
        None
    };
    if a.json {
        let objs: Vec<Value> = result
            .legs
            .iter()
            .enumerate()
            .map(|(i, (l, r))| {
                let mut o = leg_json(*l, &config, r);
                let groups = joint_parameter_json(robot, *l, &config)?;
                if let Value::Object(map) = &mut o {
                    if let Some(lim) = &limited {
                        map.insert("limited".into(), limited_json(&lim[i]));
                    }
                    if let Some(g) = groups {
                        map.insert("joint_parameter_singularity".into(), g);
                    }
                }
                Ok(o)
            })
            .collect::<Result<_>>()?;
        let mut out = if objs.len() == 1 {
            objs.into_iter().next().unwrap_or(Value::Null)
        } else if objs.is_empty() {
            json!({ "legs": objs })
        } else {
            json!({ "verdict": result.verdict.as_str(), "legs": objs })
        };
        if let Value::Object(map) = &mut out {
            let mut p = platform::platform_json(&plat);
            if let Value::Object(pm) = &mut p {
                pm.insert(
                    "controlled_before_failure".into(),
                    json!(healthy.control.controlled),
                );
            }
            map.insert("platform".into(), p);
        }
        crate::outln!("{out}");
    } else {
        crate::outln!(
            "{}: pose {}, twist V = [{}] ({})",
            robot.name(),
            pose_text::<M>(&coords),
            v.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            twist_units(M)
        );
        for (i, (l, r)) in result.legs.iter().enumerate() {
            print_leg(robot, *l, &config, &v, &fails, r);
            if let Some(lim) = &limited {
                let lims = limits(robot.legs(), &a.limit, a.leg)?;
                print_limited(robot, *l, &lims[*l], &lim[i]);
            }
        }
        if result.legs.len() > 1 {
            crate::outln!(
                "\nplatform verdict: {} (worst over the failed legs)",
                result.verdict.as_str()
            );
        }
        platform::print_platform(robot, &all_fails, &plat);
    }
    Ok(())
}

fn pose_text<const M: usize>(c: &parafault::nalgebra::SVector<f64, M>) -> String {
    if M == 3 {
        format!(
            "p = ({:.3}, {:.3}) m, phi = {:.3} deg",
            c[0],
            c[1],
            c[2].to_degrees()
        )
    } else {
        format!(
            "p = ({:.3}, {:.3}, {:.3}) m, roll/pitch/yaw = ({:.3}, {:.3}, {:.3}) deg",
            c[0],
            c[1],
            c[2],
            c[3].to_degrees(),
            c[4].to_degrees(),
            c[5].to_degrees()
        )
    }
}

/// The joint-parameter singularity of the leg's U/S revolute groups (see
/// `parafault::spherical`) as JSON, `None` for a leg without such groups (planar legs keep
/// the keys of issue 2 only): a list of `{joints, measure, singular}`, plus the leg's
/// sigma_min with ideal spherical joints under `leg_sigma_min`.
pub fn joint_parameter_json<const M: usize>(
    robot: &Manipulator<M>,
    leg: usize,
    config: &Configuration,
) -> Result<Option<Value>> {
    let l = &robot.legs()[leg];
    let q = config.q[leg].as_slice();
    let groups = joint_parameter_singularities(l, q, &robot.tolerances)?;
    if groups.is_empty() {
        return Ok(None);
    }
    Ok(Some(json!({
        "groups": groups.iter().map(|g| json!({
            "joints": g.joints,
            "measure": g.measure,
            "singular": g.singular,
        })).collect::<Vec<_>>(),
        "leg_sigma_min": leg_sigma_min::<M>(l, q)?,
    })))
}

/// The JSON object of one leg (keys of the CLI contract, issue 2).
pub fn leg_json<const M: usize>(leg: usize, config: &Configuration, r: &LegRecovery<M>) -> Value {
    json!({
        "leg": leg + 1,
        "q": vec_json(config.q[leg].iter()),
        "jacobian": rows_json(&r.jacobian),
        "q_dot": vec_json(r.q_dot.iter()),
        "q_dot_f": vec_json(r.q_dot_f.iter()),
        "v_f": vec_json(r.v_f.iter()),
        "dv_f": vec_json(r.dv_f.iter()),
        "v_perp": vec_json(r.v_perp.iter()),
        "verdict": r.verdict.as_str(),
        "recoverable": r.recoverable,
        "dq_corr": vec_json(r.dq_corr.iter()),
        "q_dot_r": vec_json(r.q_dot_r.iter()),
        "v_r": vec_json(r.v_r.iter()),
        "dv_r": vec_json(r.dv_r.iter()),
        "dv_f_held": vec_json(r.dv_f_held.iter()),
        "rank_f": r.rank_f,
    })
}

fn print_leg<const M: usize>(
    robot: &Manipulator<M>,
    leg: usize,
    config: &Configuration,
    v: &Twist<M>,
    fails: &[(usize, Vec<JointFailure>)],
    r: &LegRecovery<M>,
) {
    let l = &robot.legs()[leg];
    let failed = fails
        .iter()
        .find(|(x, _)| *x == leg)
        .map(|(_, f)| f.as_slice())
        .unwrap_or(&[]);
    crate::outln!(
        "\nleg {} ({}), joint velocities (m/s for P, rad/s for R)",
        leg + 1,
        l.layout()
    );
    crate::outln!("{}", row("joint", l.joints.iter().map(|j| j.name.clone())));
    let q: Vec<String> = l
        .joints
        .iter()
        .zip(config.q[leg].iter())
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
        twist_labels(M).join(", ")
    );
    for i in 0..M {
        crate::outln!("{}", num_row("", r.jacobian.row(i).iter()));
    }
    crate::outln!("\ntwists at P, base frame ({})", twist_units(M));
    crate::outln!("{}", row("", twist_labels(M).iter().map(|s| s.to_string())));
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
    let q = config.q[leg].as_slice();
    if let Ok(groups) = joint_parameter_singularities(l, q, &robot.tolerances) {
        if !groups.is_empty() {
            let cells: Vec<String> = crate::output::joint_parameter_cells(&groups);
            crate::outln!(
                "\njoint-parameter singularity (sigma_min of U/S axes, 0 = gimbal lock): {}",
                cells.join(", ")
            );
            if let Ok(s) = leg_sigma_min::<M>(l, q) {
                crate::outln!("leg singularity (sigma_min, ideal spherical joints): {s:.3}");
            }
        }
    }
    crate::outln!(
        "\nverdict: {} recovery (rank J_f = {}; from dV_r{})",
        r.verdict.as_str(),
        r.rank_f,
        if r.verdict == parafault::recovery::Verdict::Full {
            " = 0"
        } else {
            " != 0"
        }
    );
}

fn one_limited_json<const M: usize>(r: &LimitedRecovery<M>) -> Value {
    json!({
        "q_dot": vec_json(r.q_dot.iter()),
        "dq_corr": vec_json(r.dq_corr.iter()),
        "v": vec_json(r.v.iter()),
        "dv": vec_json(r.dv.iter()),
        "saturated": r.saturated.iter().map(|k| k + 1).collect::<Vec<_>>(),
        "scale": r.scale,
        "method": r.method.as_str(),
        "verdict": r.verdict.as_str(),
    })
}

/// The `limited` object: `paper`, `optimal` (each with `q_dot`, `v`, `dv`, `saturated`
/// (joints from 1), `scale`, `method`, plus `dq_corr`, `verdict`) and `differ`.
pub fn limited_json<const M: usize>(c: &LimitedComparison<M>) -> Value {
    json!({
        "paper": one_limited_json(&c.paper),
        "optimal": one_limited_json(&c.optimal),
        "differ": c.differ,
    })
}

fn print_limited<const M: usize>(
    robot: &Manipulator<M>,
    leg: usize,
    lims: &[Option<VelocityLimit>],
    c: &LimitedComparison<M>,
) {
    let l = &robot.legs()[leg];
    crate::outln!(
        "\nwithin joint velocity limits (sec. 3.1.3), leg {}",
        leg + 1
    );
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
    crate::outln!("{}", row("", twist_labels(M).iter().map(|s| s.to_string())));
    crate::outln!("{}", num_row("V paper iteration", c.paper.v.iter()));
    crate::outln!("{}", num_row("dV paper iteration", c.paper.dv.iter()));
    crate::outln!("{}", num_row("V optimum", c.optimal.v.iter()));
    crate::outln!("{}", num_row("dV optimum", c.optimal.dv.iter()));
    let names = |ks: &[usize]| {
        if ks.is_empty() {
            "none".to_string()
        } else {
            ks.iter()
                .map(|&k| l.joints[k].name.clone())
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    crate::outln!(
        "paper iteration: {} recovery, |dV| = {}, held at a limit: {}",
        c.paper.verdict.as_str(),
        num(c.paper.dv.norm()),
        names(&c.paper.saturated)
    );
    crate::outln!(
        "optimum: {} ({}), scale s = {}, |dV| = {}, at a limit: {}",
        c.optimal.method.as_str(),
        c.optimal.verdict.as_str(),
        c.optimal
            .scale
            .map_or("none".to_string(), |s| format!("{s:.6}")),
        num(c.optimal.dv.norm()),
        names(&c.optimal.saturated)
    );
    crate::outln!("the two {}", if c.differ { "differ" } else { "agree" });
}
