//! The table of `parafault statics`, the force dual of `recover` (issue 14): actuator
//! efforts for a required platform wrench (eq. 1 dual: the wrench map H = -J^T), the
//! static failures, the wrench held and its loss, and within effort or tension bounds the
//! largest scale of the wrench held, the capacity margin and the wrench set.

use parafault::robot::{Robot, StaticsReport};
use parafault::statics::{StaticFailure, StaticMode, WrenchVerdict};

use super::cells::{
    fixed_list, num, num_row, pose_text, row, scale6, verdict_text, wrench_labels, wrench_units,
    yes_no, Text,
};

/// The `statics` table of [`Robot::statics_set`]'s `report` at the pose `pose` (task
/// coordinates: m, rad; angles printed in degrees) for the required wrench `wrench` (on
/// the platform at P, base frame; N and N m) with the static failures `failures` (legs
/// and joints from 0). Every line ends with a newline: this is the CLI's standard output.
pub fn table(
    robot: &Robot,
    pose: &[f64],
    wrench: &[f64],
    failures: &[StaticFailure],
    report: &StaticsReport,
) -> String {
    let (w, r, legs) = (wrench, report, robot.legs());
    let m = w.len();
    let mut t = Text::default();
    t.line(format!(
        "{}: pose {}, wrench W = [{}] ({}; on the platform, at P, base frame)",
        robot.name(),
        pose_text(pose),
        fixed_list(w),
        wrench_units(m)
    ));
    t.line("\nactuator efforts (N for P, N m for R; cables: tension in N)");
    t.line(row(
        "actuator",
        r.actuators.iter().map(|a| format!("{}.{}", a.leg, a.joint)),
    ));
    let fail_cells = r.actuators.iter().map(|a| {
        let leg = a.leg.wrapping_sub(1);
        let joint = legs.get(leg).and_then(|l| l.joint_index(&a.joint));
        failures
            .iter()
            .find(|f| f.leg == leg && Some(f.joint) == joint)
            .or_else(|| {
                failures
                    .iter()
                    .find(|f| f.leg == leg && f.mode == StaticMode::Broken)
            })
            .map_or("-".to_string(), |f| f.mode.to_string())
    });
    t.line(row("failed", fail_cells));
    t.line(row(
        "limit",
        r.actuators.iter().map(|a| match a.limit {
            None => "-".to_string(),
            Some(l) if l.min == -l.max => format!("+-{}", l.max),
            Some(l) => format!("{}:{}", l.min, l.max),
        }),
    ));
    t.line(num_row("tau_h (no failure)", r.healthy_efforts.iter()));
    if let Some(c) = &r.dtau_corr {
        t.line(num_row("dtau_corr (eq. 9 dual)", c.iter()));
    }
    t.line(num_row("efforts", r.efforts.iter()));
    if let Some(h) = &r.wrench_map {
        t.line(format!(
            "\nwrench map H = -J^T (eq. 1), rows {}",
            wrench_labels(m).join(", ")
        ));
        for hr in h {
            t.line(num_row("", hr.iter()));
        }
    }
    t.line(format!("\nwrenches at P, base frame ({})", wrench_units(m)));
    t.line(row("", wrench_labels(m).iter().map(|s| s.to_string())));
    t.line(num_row("W", w.iter()));
    if let Some(l) = &r.lost_wrench {
        t.line(num_row("dW_f (eq. 5 dual)", l.iter()));
    }
    t.line(num_row("W held", r.wrench.iter()));
    t.line(num_row("dW", r.dwrench.iter()));
    t.line(row(
        "held",
        r.recoverable.iter().map(|b| yes_no(*b).to_string()),
    ));
    t.line(format!(
        "\nconstraint rows: {}, internal-force space: dimension {}",
        r.constraint_rows,
        r.internal_forces.len()
    ));
    let bounded = r.actuators.iter().any(|a| a.limit.is_some());
    if bounded {
        let names: Vec<String> = r
            .at_limits
            .iter()
            .filter_map(|&k| r.actuators.get(k.wrapping_sub(1)))
            .map(|a| format!("{}.{}", a.leg, a.joint))
            .collect();
        t.line(format!(
            "within bounds: {}; largest scale of W held s = {}; at a limit: {}",
            if r.feasible {
                "feasible"
            } else {
                "not feasible"
            },
            scale6(r.scale),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        ));
    }
    if bounded && !r.feasible && r.scale.is_none() {
        t.line(
            "no wrench of the form s W (s >= 0) is held within the bounds: efforts and W held above ignore them",
        );
    }
    if let Some(c) = r.capacity_margin {
        t.line(format!(
            "capacity margin (distance of W to the boundary of the available wrench set, > 0 inside): {}",
            num(c)
        ));
    }
    if let Some(c) = r.wrench_closure {
        t.line(format!("wrench closure of the cables: {}", yes_no(c)));
    }
    if let Some(ws) = &r.wrench_set {
        t.line(format!(
            "\nwrench set W + [-B, B], B = [{}]: {} ({} vertices; W itself {})",
            fixed_list(&ws.r#box),
            if ws.feasible {
                "held (every vertex within the bounds)"
            } else {
                "not held"
            },
            ws.vertices,
            if ws.centre_feasible {
                "held"
            } else {
                "not held"
            }
        ));
        let wv = &ws.worst_vertex;
        t.line(format!(
            "worst vertex #{} [{}]: {}, scale {}",
            wv.index,
            fixed_list(&wv.wrench),
            if wv.feasible { "held" } else { "not held" },
            scale6(wv.scale)
        ));
        t.line(format!(
            "largest scale of the box about W held: {}",
            ws.box_scale
                .map_or("none (unbounded, or W not held)".to_string(), |s| format!(
                    "{s:.6}"
                ))
        ));
    }
    let why = match r.verdict {
        WrenchVerdict::Full => "W held, dW = 0",
        WrenchVerdict::Partial => "only the closest wrench held, dW != 0",
        WrenchVerdict::Infeasible => "stuck efforts that no equilibrium balances",
    };
    t.line(format!("\nverdict: {} ({why})", verdict_text(r.verdict)));
    t.done()
}
