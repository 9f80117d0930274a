//! The table of `parafault inspect`: sec. 3.2-3.3 at one pose (per leg the singular
//! values, rank, condition and V_perp of sec. 3.2, the fault-tolerance measures of every
//! failure set), the stacked constraints N_i^T of note 4 with the eq. 1 Jacobian, the
//! platform-level survey of single failures (sec. 2) and, with a wrench, the statics
//! survey.

use parafault::robot::{InspectionReport, Robot, SurveySummary, WrenchSurvey};

use super::cells::{
    joint_name, num, num_list, num_or_none, num_row, pose_list, row, set_name, twist_labels,
    twist_units, verdict_text, yes_no, Text,
};

/// The `inspect` table of [`Robot::inspect_modes`]'s `report` at the pose `pose` (task
/// coordinates: m, rad; angles printed in degrees), with the required twist `twist` if
/// any (at P, base frame; m/s, rad/s), for failure sets of up to `failures` joints (the
/// `k` the report was computed with), and the statics survey `survey` of
/// [`Robot::wrench_survey`] if any. Every line ends with a newline: this is the CLI's
/// standard output.
pub fn table(
    robot: &Robot,
    pose: &[f64],
    twist: Option<&[f64]>,
    failures: usize,
    report: &InspectionReport,
    survey: Option<&WrenchSurvey>,
) -> String {
    let p = report;
    let dim = robot.dimension();
    let mut t = Text::default();
    t.line(format!(
        "{}: pose [{}], failure sets of up to {} joint{}{}",
        robot.name(),
        pose_list(pose),
        failures,
        if failures == 1 { "" } else { "s" },
        twist.map_or(String::new(), |v| format!(
            ", twist V = [{}] ({})",
            num_list(v),
            twist_units(dim)
        ))
    ));
    for s in &p.legs {
        let Some(leg) = s.leg.checked_sub(1).and_then(|i| robot.legs().get(i)) else {
            continue;
        };
        t.line(format!(
            "\nleg {} ({}): rank {} of {}, condition {}, {}",
            s.leg,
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
        ));
        t.line(num_row("singular values", s.singular_values.iter()));
        if let Some(vp) = &s.v_perp {
            t.line(format!(
                "{}  ({})",
                num_row("V_perp (sec. 3.2)", vp.iter()),
                if s.allows_twist == Some(true) {
                    "allows V"
                } else {
                    "does NOT allow V"
                }
            ));
        }
        if s.failures.iter().any(|f| f.measure().is_some()) {
            let mut header = vec!["rank".to_string(), "sigma_min".into(), "r".into()];
            if twist.is_some() {
                header.push("|V_perp|".into());
                header.push("verdict".into());
            }
            t.line(row("  failed joints", header));
            for m in s.failures.iter().filter_map(|f| f.measure()) {
                let names: Vec<&str> = m
                    .joints
                    .iter()
                    .filter_map(|&k| leg.joints.get(k.wrapping_sub(1)).map(|j| j.name.as_str()))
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
                t.line(row(&format!("  {}", names.join("+")), cells));
            }
        }
    }
    let c = &p.manipulator;
    t.line(format!(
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
    ));
    t.line(row("", twist_labels(dim).iter().map(|s| s.to_string())));
    for (leg, r) in c.row_leg.iter().zip(&c.constraints) {
        t.line(num_row(&format!("  leg {}", leg + 1), r.iter()));
    }
    t.line(num_row("singular values", c.singular_values.iter()));
    match &c.jacobian {
        Some(j) => {
            t.line("Jacobian of eq. 1 (q_dot_a = -J V), rows = active joints:");
            for ((leg, k), r) in c.active.iter().zip(j) {
                let name = robot
                    .legs()
                    .get(*leg)
                    .map_or_else(|| (k + 1).to_string(), |l| joint_name(l, *k));
                t.line(num_row(&format!("  {}.{name}", leg + 1), r.iter()));
            }
        }
        None => t.line(
            "Jacobian of eq. 1: none (kinematic redundancy in the legs, or an actuation singularity)",
        ),
    }
    if let Some(allows) = c.allows_twist {
        t.line(format!("platform allows V: {}", yes_no(allows)));
    }
    if failures > 0 {
        t.line(format!(
            "\nworst single failure: sigma_min = {}, smallest relative manipulability r = {}",
            num(p.worst_single_failure_sigma_min),
            num(p.min_single_failure_relative_manipulability)
        ));
    }
    platform_survey(&mut t, robot, twist.is_some(), p);
    if let Some(s) = survey {
        wrench_survey(&mut t, s);
    }
    t.done()
}

/// The statics survey of `--wrench`: one line per single failure.
fn wrench_survey(t: &mut Text, s: &WrenchSurvey) {
    t.line(format!(
        "\nstatics, W = [{}] (within the model's effort/tension bounds): intact {}, {}, scale {}",
        num_list(&s.wrench),
        verdict_text(s.verdict),
        if s.feasible {
            "feasible"
        } else {
            "not feasible"
        },
        num_or_none(s.scale)
    ));
    if let Some(b) = &s.wrench_box {
        t.line(format!(
            "  (the set W + [-B, B], B = [{}]: feasible = every box vertex held, scale = of the box about W)",
            num_list(b)
        ));
    }
    t.line(row(
        "  failure",
        ["verdict", "feasible", "scale", "margin"].map(String::from),
    ));
    for e in &s.failures {
        let name = if e.mode == "broken" {
            format!("leg {} broken", e.leg)
        } else {
            format!("{}.{} {}", e.leg, e.joint, e.mode)
        };
        t.line(row(
            &format!("  {name}"),
            [
                verdict_text(e.verdict).to_string(),
                yes_no(e.feasible).to_string(),
                num_or_none(e.scale),
                num_or_none(e.capacity_margin),
            ],
        ));
    }
    let tol: Vec<String> = s
        .tolerant
        .iter()
        .map(|(m, t)| format!("{m}: {}", yes_no(*t)))
        .collect();
    t.line(format!(
        "  W held after every single failure: {}",
        tol.join(", ")
    ));
}

/// The platform-level lines: per surveyed mode, how many single failures leave the
/// platform controlled with V (or every twist) achievable, and which do not.
fn platform_survey(t: &mut Text, robot: &Robot, with_twist: bool, p: &InspectionReport) {
    t.line(format!(
        "\nplatform level (every leg together), single failures per mode, {}:",
        if with_twist {
            "verdict for V"
        } else {
            "full = every twist still achievable"
        }
    ));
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
                    set_name(robot.legs(), std::slice::from_ref(f)),
                    v.as_str()
                )
            })
            .collect();
        t.line(format!(
            "  {:<7} {} of {} full, tolerant: {}{}",
            mode.as_str(),
            n_full_single,
            n_single,
            yes_no(*tolerant),
            if not_full.is_empty() {
                String::new()
            } else {
                format!(" ({})", not_full.join(", "))
            }
        ));
    }
}
