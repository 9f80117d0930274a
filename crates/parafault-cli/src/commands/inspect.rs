//! `parafault inspect`: sec. 3.2-3.3 at one pose (leg singular values, rank, condition,
//! V_perp; the stacked constraints N_i^T of note 4 and the eq. 1 Jacobian) and the
//! fault-tolerance measures of every failure set of up to K joints, as tables or JSON.

use anyhow::{Context, Result};
use parafault::manipulator::Manipulator;
use parafault::model::AnyManipulator;
use parafault::platform::{survey, ModeFamily, ModeSurvey, PlatformVerdict};
use parafault::singularity::{inspect, FailureMeasure, PoseInspection};
use serde_json::{json, Value};

use crate::cli::InspectArgs;
use crate::commands::platform;
use crate::input::{self, bad};
use crate::output::{num, num_row, row, rows_json, twist_labels, twist_units, vec_json};

/// Runs the command.
pub fn run(a: &InspectArgs) -> Result<()> {
    let model = input::load_model(&a.pose.model)?;
    match &model.manipulator {
        AnyManipulator::Planar(m) => run_m(m, a),
        AnyManipulator::Spatial(m) => run_m(m, a),
    }
}

/// A finite number as JSON, `null` for infinity (a singular leg's condition number, a
/// worst case over no failure set).
fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn failure_json(m: &FailureMeasure) -> Value {
    json!({
        "joints": m.joints.iter().map(|j| j + 1).collect::<Vec<_>>(),
        "rank": m.rank,
        "sigma_min": m.sigma_min,
        "relative_manipulability": m.relative_manipulability,
        "verdict": m.verdict.map(|v| v.as_str()),
        "v_perp_norm": m.v_perp_norm,
    })
}

/// The JSON object of `inspect` (keys of issue 3).
pub fn inspection_json<const M: usize>(
    config: &parafault::manipulator::Configuration,
    p: &PoseInspection<M>,
) -> Value {
    let legs: Vec<Value> = p
        .legs
        .iter()
        .map(|l| {
            json!({
                "leg": l.leg + 1,
                "q": vec_json(config.q[l.leg].iter()),
                "jacobian": rows_json(&l.jacobian),
                "singular_values": vec_json(l.singularity.singular_values.iter()),
                "rank": l.singularity.rank,
                "condition": finite(l.singularity.condition),
                "singular": l.singularity.singular,
                "v_perp": l.singularity.v_perp.as_ref().map(|v| vec_json(v.iter())),
                "failures": l.failures.iter().map(failure_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    let c = &p.control;
    json!({
        "legs": legs,
        "manipulator": {
            "constraints": rows_json(&c.constraints),
            "singular_values": vec_json(c.singular_values.iter()),
            "rank": c.rank,
            "controlled": c.controlled,
            "jacobian": c.jacobian.as_ref().map(rows_json),
            "allows_twist": p.allows_twist,
        },
        "worst_single_failure_sigma_min": finite(p.worst_single_failure_sigma_min),
        "min_single_failure_relative_manipulability":
            finite(p.min_single_failure_relative_manipulability),
    })
}

fn run_m<const M: usize>(robot: &Manipulator<M>, a: &InspectArgs) -> Result<()> {
    let coords = input::pose::<M>("--pose", &a.pose.pose)?;
    let twist = a
        .twist
        .as_deref()
        .map(|t| input::twist::<M>("--twist", t))
        .transpose()?;
    let fixed = input::fixed_joints(robot.legs(), &a.pose.joints)?;
    let pose = robot.pose(&coords);
    let config = input::configuration(robot, &pose, &fixed)?;
    let max_l = robot.legs().iter().map(|l| l.len()).max().unwrap_or(0);
    if a.failures > max_l {
        return Err(bad(format!(
            "--failures: {} is more joints than a leg has (at most {max_l})",
            a.failures
        )));
    }
    let modes = platform::modes(&a.modes)?;
    let p = inspect(robot, &config, twist.as_ref(), a.failures).context("inspecting the pose")?;
    let surveys = survey(robot, &config, twist.as_ref(), &modes, a.failures)
        .context("platform-level survey")?;
    if a.json {
        let mut out = inspection_json(&config, &p);
        add_survey_json(&mut out, &surveys);
        // Spatial legs with U/S groups: their joint-parameter singularity (issue 4), apart
        // from the leg singularity above.
        if let Some(legs) = out.get_mut("legs").and_then(Value::as_array_mut) {
            for (i, obj) in legs.iter_mut().enumerate() {
                if let (Some(g), Value::Object(map)) = (
                    crate::commands::recover::joint_parameter_json(robot, i, &config)?,
                    obj,
                ) {
                    map.insert("joint_parameter_singularity".into(), g);
                }
            }
        }
        crate::outln!("{out}");
        return Ok(());
    }
    crate::outln!(
        "{}: pose [{}], failure sets of up to {} joint{}{}",
        robot.name(),
        coords
            .iter()
            .enumerate()
            .map(|(i, x)| if (M == 3 && i == 2) || (M == 6 && i >= 3) {
                format!("{:.3} deg", x.to_degrees())
            } else {
                format!("{x:.3} m")
            })
            .collect::<Vec<_>>()
            .join(", "),
        a.failures,
        if a.failures == 1 { "" } else { "s" },
        twist.map_or(String::new(), |v| format!(
            ", twist V = [{}] ({})",
            v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "),
            twist_units(M)
        ))
    );
    for l in &p.legs {
        let leg = &robot.legs()[l.leg];
        let s = &l.singularity;
        crate::outln!(
            "\nleg {} ({}): rank {} of {}, condition {}, {}",
            l.leg + 1,
            leg.layout(),
            s.rank,
            M,
            if s.condition.is_finite() {
                format!("{:.3}", s.condition)
            } else {
                "inf".into()
            },
            if s.singular { "SINGULAR" } else { "regular" }
        );
        crate::outln!("{}", num_row("singular values", s.singular_values.iter()));
        if let Some(vp) = &s.v_perp {
            crate::outln!(
                "{}  ({})",
                num_row("V_perp (sec. 3.2)", vp.iter()),
                if s.allows_twist == Some(true) {
                    "allows V"
                } else {
                    "does NOT allow V"
                }
            );
        }
        if !l.failures.is_empty() {
            let mut header = vec!["rank".to_string(), "sigma_min".into(), "r".into()];
            if twist.is_some() {
                header.push("|V_perp|".into());
                header.push("verdict".into());
            }
            crate::outln!("{}", row("  failed joints", header));
            for m in &l.failures {
                let names: Vec<&str> = m
                    .joints
                    .iter()
                    .map(|&k| leg.joints[k].name.as_str())
                    .collect();
                let mut cells = vec![
                    m.rank.to_string(),
                    num(m.sigma_min),
                    num(m.relative_manipulability),
                ];
                if let (Some(n), Some(v)) = (m.v_perp_norm, m.verdict) {
                    cells.push(num(n));
                    cells.push(v.as_str().into());
                }
                crate::outln!("{}", row(&format!("  {}", names.join("+")), cells));
            }
        }
    }
    let c = &p.control;
    crate::outln!(
        "\nmanipulator: stacked constraints N_i^T ({} x {}, note 4), rank {} of {}: {}",
        c.constraints.nrows(),
        M,
        c.rank,
        M,
        if c.controlled {
            "the active joints control the platform"
        } else {
            "NOT controlled by the active joints"
        }
    );
    crate::outln!("{}", row("", twist_labels(M).iter().map(|s| s.to_string())));
    for r in 0..c.constraints.nrows() {
        crate::outln!(
            "{}",
            num_row(
                &format!("  leg {}", c.row_leg[r] + 1),
                c.constraints.row(r).iter()
            )
        );
    }
    crate::outln!("{}", num_row("singular values", c.singular_values.iter()));
    match &c.jacobian {
        Some(j) => {
            crate::outln!("Jacobian of eq. 1 (q_dot_a = -J V), rows = active joints:");
            for (r, (leg, k)) in c.active.iter().enumerate() {
                crate::outln!(
                    "{}",
                    num_row(
                        &format!("  {}.{}", leg + 1, robot.legs()[*leg].joints[*k].name),
                        j.row(r).iter()
                    )
                );
            }
        }
        None => crate::outln!(
            "Jacobian of eq. 1: none (kinematic redundancy in the legs, or an actuation singularity)"
        ),
    }
    if let Some(allows) = p.allows_twist {
        crate::outln!("platform allows V: {}", if allows { "yes" } else { "no" });
    }
    if a.failures > 0 {
        crate::outln!(
            "\nworst single failure: sigma_min = {}, smallest relative manipulability r = {}",
            num(p.worst_single_failure_sigma_min),
            num(p.min_single_failure_relative_manipulability)
        );
    }
    print_survey(robot, twist.is_some(), &surveys);
    Ok(())
}

/// Adds the platform verdicts of the survey to the `inspect` JSON: `mode` and
/// `platform_verdict` on each jam entry of `legs[i].failures`, free sets appended there
/// (`joints`, `mode`, `platform_verdict`, `constraint_rank`), broken legs under
/// `leg_failures`, and `tolerant` = `{mode: bool}` at the top level.
fn add_survey_json(out: &mut Value, surveys: &[ModeSurvey]) {
    let mut tolerant = serde_json::Map::new();
    let mut leg_failures = Vec::new();
    let Value::Object(top) = out else { return };
    for s in surveys {
        tolerant.insert(s.family.as_str().into(), json!(s.tolerant));
        if let Some(legs) = top.get_mut("legs").and_then(Value::as_array_mut) {
            for (i, leg) in legs.iter_mut().enumerate() {
                let Some(list) = leg.get_mut("failures").and_then(Value::as_array_mut) else {
                    continue;
                };
                let mine = s.entries.iter().filter(|e| e.failures[0].leg == i);
                match s.family {
                    ModeFamily::Jam => {
                        for (obj, e) in list.iter_mut().zip(mine) {
                            if let Value::Object(m) = obj {
                                m.insert("mode".into(), json!("jam"));
                                m.insert("platform_verdict".into(), json!(e.verdict.as_str()));
                            }
                        }
                    }
                    ModeFamily::Free => {
                        for e in mine {
                            list.push(json!({
                                "joints": e.failures.iter().map(|f| f.joint + 1).collect::<Vec<_>>(),
                                "mode": "free",
                                "platform_verdict": e.verdict.as_str(),
                                "constraint_rank": e.constraint_rank,
                            }));
                        }
                    }
                    ModeFamily::Broken => {}
                }
            }
        }
        if s.family == ModeFamily::Broken {
            for e in &s.entries {
                leg_failures.push(json!({
                    "legs": e.failures.iter().map(|f| f.leg + 1).collect::<Vec<_>>(),
                    "mode": "broken",
                    "platform_verdict": e.verdict.as_str(),
                    "constraint_rank": e.constraint_rank,
                }));
            }
        }
    }
    if surveys.iter().any(|s| s.family == ModeFamily::Broken) {
        top.insert("leg_failures".into(), Value::Array(leg_failures));
    }
    top.insert("tolerant".into(), Value::Object(tolerant));
}

fn print_survey<const M: usize>(robot: &Manipulator<M>, with_twist: bool, surveys: &[ModeSurvey]) {
    crate::outln!(
        "\nplatform level (every leg together), single failures per mode, {}:",
        if with_twist {
            "verdict for V"
        } else {
            "full = every twist still achievable"
        }
    );
    for s in surveys {
        let singles: Vec<_> = s.entries.iter().filter(|e| e.failures.len() == 1).collect();
        let not_full: Vec<String> = singles
            .iter()
            .filter(|e| e.verdict != PlatformVerdict::Full)
            .map(|e| {
                format!(
                    "{} {}",
                    platform::set_name(robot.legs(), &e.failures),
                    e.verdict.as_str()
                )
            })
            .collect();
        crate::outln!(
            "  {:<7} {} of {} full, tolerant: {}{}",
            s.family.as_str(),
            s.n_full_single,
            singles.len(),
            if s.tolerant { "yes" } else { "no" },
            if not_full.is_empty() {
                String::new()
            } else {
                format!(" ({})", not_full.join(", "))
            }
        );
    }
}
