//! `parafault inspect`: sec. 3.2-3.3 at one pose (leg singular values, rank, condition,
//! V_perp; the stacked constraints N_i^T of note 4 and the eq. 1 Jacobian) and the
//! fault-tolerance measures of every failure set of up to K joints, as tables or JSON.

use anyhow::{Context, Result};
use parafault::robot::{InspectionReport, SurveySummary, WrenchSurvey};
use parafault::statics::{StaticsOptions, WrenchVerdict};

use crate::cli::InspectArgs;
use crate::commands::platform;
use crate::input::{self, bad};
use crate::output::{num, num_row, row, twist_labels, twist_units};

/// Runs the command.
pub fn run(a: &InspectArgs) -> Result<()> {
    let robot = input::load_robot(&a.pose.model)?;
    let dim = robot.dimension();
    let coords = input::pose("--pose", &a.pose.pose, dim)?;
    let twist = a
        .twist
        .as_deref()
        .map(|t| input::twist("--twist", t, dim))
        .transpose()?;
    let fixed = input::fixed_joints(robot.legs(), &a.pose.joints)?;
    let config = input::configuration(&robot, &coords, &fixed)?;
    let max_l = robot.legs().iter().map(|l| l.len()).max().unwrap_or(0);
    if a.failures > max_l {
        return Err(bad(format!(
            "--failures: {} is more joints than a leg has (at most {max_l})",
            a.failures
        )));
    }
    let modes = platform::modes(&a.modes)?;
    let p = robot
        .inspect_modes(&config, twist.as_deref(), a.failures, &modes)
        .context("inspecting the pose")?;
    let survey = match &a.wrench {
        Some(text) => {
            let what = if dim == 3 {
                "FX,FY,MZ in N, N, N m"
            } else {
                "FX,FY,FZ,NX,NY,NZ in N and N m"
            };
            let w = input::numbers("--wrench", text, dim, what)?;
            let s = match &a.wrench_box {
                None => robot.wrench_survey(&config, &w, &StaticsOptions::default()),
                Some(t) => {
                    let b = input::wrench_box(t, dim)?;
                    robot.wrench_survey_set(&config, &w, &b, &StaticsOptions::default())
                }
            };
            Some(s.context("the statics survey of --wrench")?)
        }
        None => None,
    };
    if a.json {
        let mut v = serde_json::to_value(&p)?;
        if let (Some(s), serde_json::Value::Object(o)) = (&survey, &mut v) {
            o.insert("wrench_survey".into(), serde_json::to_value(s)?);
        }
        crate::outln!("{}", v);
        return Ok(());
    }
    crate::outln!(
        "{}: pose [{}], failure sets of up to {} joint{}{}",
        robot.name(),
        input::pose_list(&coords),
        a.failures,
        if a.failures == 1 { "" } else { "s" },
        twist.as_ref().map_or(String::new(), |v| format!(
            ", twist V = [{}] ({})",
            v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", "),
            twist_units(dim)
        ))
    );
    for l in &p.legs {
        let leg = &robot.legs()[l.leg - 1];
        let s = l;
        crate::outln!(
            "\nleg {} ({}): rank {} of {}, condition {}, {}",
            l.leg,
            leg.layout(),
            s.rank,
            dim,
            // As the JSON (null): an infinite condition number is a singular Jacobian.
            if s.condition.is_finite() {
                format!("{:.3}", s.condition)
            } else {
                "none (singular)".into()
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
        if l.failures.iter().any(|f| f.measure().is_some()) {
            let mut header = vec!["rank".to_string(), "sigma_min".into(), "r".into()];
            if twist.is_some() {
                header.push("|V_perp|".into());
                header.push("verdict".into());
            }
            crate::outln!("{}", row("  failed joints", header));
            for m in l.failures.iter().filter_map(|f| f.measure()) {
                let names: Vec<&str> = m
                    .joints
                    .iter()
                    .filter_map(|&k| leg.joints.get(k - 1).map(|j| j.name.as_str()))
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
    let c = &p.manipulator;
    crate::outln!(
        "\nmanipulator: stacked constraints N_i^T ({} x {}, note 4), rank {} of {}: {}",
        c.constraints.len(),
        dim,
        c.rank,
        dim,
        if c.controlled {
            "the active joints control the platform"
        } else {
            "NOT controlled by the active joints"
        }
    );
    crate::outln!(
        "{}",
        row("", twist_labels(dim).iter().map(|s| s.to_string()))
    );
    for (leg, r) in c.row_leg.iter().zip(&c.constraints) {
        crate::outln!("{}", num_row(&format!("  leg {}", leg + 1), r.iter()));
    }
    crate::outln!("{}", num_row("singular values", c.singular_values.iter()));
    match &c.jacobian {
        Some(j) => {
            crate::outln!("Jacobian of eq. 1 (q_dot_a = -J V), rows = active joints:");
            for ((leg, k), r) in c.active.iter().zip(j) {
                crate::outln!(
                    "{}",
                    num_row(
                        &format!("  {}.{}", leg + 1, robot.legs()[*leg].joints[*k].name),
                        r.iter()
                    )
                );
            }
        }
        None => crate::outln!(
            "Jacobian of eq. 1: none (kinematic redundancy in the legs, or an actuation singularity)"
        ),
    }
    if let Some(allows) = c.allows_twist {
        crate::outln!("platform allows V: {}", if allows { "yes" } else { "no" });
    }
    if a.failures > 0 {
        crate::outln!(
            "\nworst single failure: sigma_min = {}, smallest relative manipulability r = {}",
            num(p.worst_single_failure_sigma_min),
            num(p.min_single_failure_relative_manipulability)
        );
    }
    print_survey(robot.legs(), twist.is_some(), &p);
    if let Some(s) = &survey {
        print_wrench_survey(s);
    }
    Ok(())
}

/// `full`, `partial` or `infeasible` (the JSON's words).
fn verdict_text(v: WrenchVerdict) -> &'static str {
    match v {
        WrenchVerdict::Full => "full",
        WrenchVerdict::Partial => "partial",
        WrenchVerdict::Infeasible => "infeasible",
    }
}

/// The statics survey of `--wrench`: one line per single failure.
fn print_wrench_survey(s: &WrenchSurvey) {
    let scale = |x: Option<f64>| x.map_or("none".to_string(), num);
    crate::outln!(
        "\nstatics, W = [{}] (within the model's effort/tension bounds): intact {}, {}, scale {}",
        s.wrench
            .iter()
            .map(|x| num(*x))
            .collect::<Vec<_>>()
            .join(", "),
        verdict_text(s.verdict),
        if s.feasible {
            "feasible"
        } else {
            "not feasible"
        },
        scale(s.scale)
    );
    if let Some(b) = &s.wrench_box {
        crate::outln!(
            "  (the set W + [-B, B], B = [{}]: feasible = every box vertex held, scale = of the box about W)",
            b.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
        );
    }
    crate::outln!(
        "{}",
        row(
            "  failure",
            ["verdict", "feasible", "scale", "margin"].map(String::from)
        )
    );
    for e in &s.failures {
        let name = if e.mode == "broken" {
            format!("leg {} broken", e.leg)
        } else {
            format!("{}.{} {}", e.leg, e.joint, e.mode)
        };
        crate::outln!(
            "{}",
            row(
                &format!("  {name}"),
                [
                    verdict_text(e.verdict).to_string(),
                    if e.feasible { "yes" } else { "no" }.to_string(),
                    scale(e.scale),
                    scale(e.capacity_margin),
                ]
            )
        );
    }
    let tol: Vec<String> = s
        .tolerant
        .iter()
        .map(|(m, t)| format!("{m}: {}", if *t { "yes" } else { "no" }))
        .collect();
    crate::outln!("  W held after every single failure: {}", tol.join(", "));
}

/// The platform-level lines: per surveyed mode, how many single failures leave the
/// platform controlled with V (or every twist) achievable, and which do not.
fn print_survey(legs: &[parafault::leg::Leg], with_twist: bool, p: &InspectionReport) {
    crate::outln!(
        "\nplatform level (every leg together), single failures per mode, {}:",
        if with_twist {
            "verdict for V"
        } else {
            "full = every twist still achievable"
        }
    );
    for s in &p.surveys {
        let SurveySummary {
            mode,
            n_full_single,
            n_single,
            tolerant,
            not_full,
        } = s;
        let not_full: Vec<String> = not_full
            .iter()
            .map(|(f, v)| {
                format!(
                    "{} {}",
                    platform::set_name(legs, std::slice::from_ref(f)),
                    v.as_str()
                )
            })
            .collect();
        crate::outln!(
            "  {:<7} {} of {} full, tolerant: {}{}",
            mode.as_str(),
            n_full_single,
            n_single,
            if *tolerant { "yes" } else { "no" },
            if not_full.is_empty() {
                String::new()
            } else {
                format!(" ({})", not_full.join(", "))
            }
        );
    }
}
