//! The platform section of the `recover` table (sec. 2, note 4): every leg together
//! after the failures: control (rank of the stacked constraints N_i^T), the achievable
//! twist V* closest to V, the joint velocities commanding it, and the redundancy left.

use parafault::failure::Failure;
use parafault::leg::Leg;
use parafault::robot::PlatformReport;

use super::cells::{joint_name, num, num_list, row, twist_labels, Text};

/// The platform section of [`parafault::robot::Robot::platform`]'s report `report` for
/// the failures `failures` (legs and joints from 0) of the manipulator with legs `legs`
/// and task dimension `dim`; twists at P in the base frame (m/s, rad/s). Starts with an
/// empty line, every line ends with a newline.
pub fn section(legs: &[Leg], dim: usize, failures: &[Failure], report: &PlatformReport) -> String {
    let a = report;
    let mut t = Text::default();
    let names: Vec<String> = failures
        .iter()
        .map(|f| {
            let joint = legs
                .get(f.leg)
                .map_or_else(|| (f.joint + 1).to_string(), |l| joint_name(l, f.joint));
            format!("{}.{joint}={}", f.leg + 1, f.mode.label())
        })
        .collect();
    t.line(format!(
        "\nplatform (every leg together; failures: {})",
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    ));
    t.line(format!(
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
                    .map(|d| format!("[{}]", num_list(d)))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    ));
    let lost: Vec<String> = a.lost_legs.iter().map(|l| l.to_string()).collect();
    if !lost.is_empty() {
        t.line(format!("  lost legs: {}", lost.join(", ")));
    }
    if !a.consistent {
        t.line(format!(
            "  reach: the legs' fixed motions admit no common twist (binding residual {:.3e}): the mechanism binds",
            a.binding_residual
        ));
    }
    t.line(row(
        "  component",
        twist_labels(dim).iter().map(|s| s.to_string()),
    ));
    t.line(row("  achievable V*", a.v.iter().map(|x| num(*x))));
    t.line(row("  dV = V - V*", a.dv.iter().map(|x| num(*x))));
    t.line(row(
        "  recoverable",
        a.recoverable
            .iter()
            .map(|b| super::cells::yes_no(*b).to_string()),
    ));
    t.line("  commands for V* (joint velocities, m/s for P, rad/s for R):");
    for c in &a.legs {
        let cells: Vec<String> = match c.leg.checked_sub(1).and_then(|i| legs.get(i)) {
            Some(leg) => leg
                .joints
                .iter()
                .zip(c.q_dot.iter())
                .map(|(j, q)| format!("{}={}", j.name, num(*q)))
                .collect(),
            None => c.q_dot.iter().map(|q| num(*q)).collect(),
        };
        t.line(format!("    leg {}: {}", c.leg, cells.join("  ")));
    }
    t.line(format!(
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
    ));
    t.line(format!("platform-level verdict: {}", a.verdict.as_str()));
    t.done()
}
