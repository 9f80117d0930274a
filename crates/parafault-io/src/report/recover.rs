//! The table of `parafault recover`, laid out like the paper's Table 1: per failed leg
//! the joint velocities (eq. 24, 27, 9/13, 30), the leg Jacobian (eq. 3), the twists of
//! sec. 3.1 (eq. 4-16) and the verdict; within joint velocity limits the comparison of
//! sec. 3.1.3; then the platform section ([`super::platform::section`]).

use parafault::failure::{Failure, FailureMode};
use parafault::joint::{JointKind, VelocityLimit};
use parafault::leg::Leg;
use parafault::recovery::Verdict;
use parafault::robot::PlatformReport;
use parafault::robot::{LegRecoveryReport, LimitedComparisonReport, RecoveryReport, Robot};

use super::cells::{
    fixed_list, joint_parameter_cells, num, num_row, pose_text, row, scale6, twist_labels,
    twist_units, yes_no, Text,
};

/// The `recover` table of [`Robot::recover`]'s `report` and [`Robot::platform`]'s
/// `platform` at the pose `pose` (task coordinates: m, rad; angles printed in degrees)
/// for the required twist `twist` (at P, base frame; m/s, rad/s) and the failures
/// `failures` (legs and joints from 0; a jam or a velocity prints in the row
/// `failed: q_dot_ch`). `limits`: the joint velocity limits of every joint of every leg
/// the recovery ran with (`RecoverOptions::limits`), printed above the sec. 3.1.3
/// comparison. Every line ends with a newline: this is the CLI's standard output.
///
/// Table 1, case 1 of the paper (joint d of leg 1 at 5 m/s instead of 0.914):
///
/// ```
/// use parafault::failure::{Failure, FailureMode, JointFailure};
/// use parafault::robot::{RecoverOptions, Robot};
///
/// let robot = Robot::load("paper-3prpr")?;
/// let (pose, v) = ([1.0, 0.5, (-30.0f64).to_radians()], [1.0, 2.0, 0.873]);
/// let config = robot.inverse_kinematics(&pose, &[])?;
/// let jam_or_vel = [(0, vec![JointFailure { joint: 0, velocity: 5.0 }])];
/// let r = robot.recover(&config, &v, &jam_or_vel, &RecoverOptions::default())?;
/// let failures = [Failure { leg: 0, joint: 0, mode: FailureMode::Velocity(5.0) }];
/// let p = robot.platform(&config, &v, &failures, None)?;
/// let text = parafault_io::report::recover::table(&robot, &pose, &v, &failures, None, &r, &p);
/// assert!(text.contains("\nV_f (eq. 4)                5.086     2.000     0.873\n"));
/// assert!(text.contains("\ndq_corr (eq. 9/13)         0.000     0.707    -3.305    -0.707\n"));
/// # Ok::<(), parafault::robot::RobotError>(())
/// ```
pub fn table(
    robot: &Robot,
    pose: &[f64],
    twist: &[f64],
    failures: &[Failure],
    limits: Option<&[Vec<Option<VelocityLimit>>]>,
    report: &RecoveryReport,
    platform: &PlatformReport,
) -> String {
    let dim = twist.len();
    let mut t = Text::default();
    t.line(format!(
        "{}: pose {}, twist V = [{}] ({})",
        robot.name(),
        pose_text(pose),
        fixed_list(twist),
        twist_units(dim)
    ));
    for r in &report.legs {
        let i = r.leg.saturating_sub(1);
        let Some(leg) = robot.legs().get(i) else {
            continue;
        };
        leg_table(&mut t, leg, twist, failures, r);
        if let (Some(lims), Some(c)) = (limits, &r.limited) {
            limited(
                &mut t,
                leg,
                r.leg,
                lims.get(i).map_or(&[], |l| l.as_slice()),
                c,
            );
        }
    }
    if report.legs.len() > 1 {
        t.line(format!(
            "\nplatform verdict: {} (worst over the failed legs)",
            report.verdict.as_str()
        ));
    }
    t.push(&super::platform::section(
        robot.legs(),
        dim,
        failures,
        platform,
    ));
    t.done()
}

/// The cell of joint `k` (from 0) of leg `leg` (from 0) in the row `failed: q_dot_ch`:
/// `jam`, the actual velocity, or `-`.
fn failed_cell(failures: &[Failure], leg: usize, k: usize) -> String {
    let velocity = failures
        .iter()
        .filter(|f| f.leg == leg && f.joint == k)
        .find_map(|f| match f.mode {
            FailureMode::Jammed => Some(0.0),
            FailureMode::Velocity(x) => Some(x),
            _ => None,
        });
    match velocity {
        None => "-".to_string(),
        Some(0.0) => "jam".into(),
        Some(v) => format!("{v:.3}"),
    }
}

fn leg_table(t: &mut Text, l: &Leg, v: &[f64], failures: &[Failure], r: &LegRecoveryReport) {
    let m = v.len();
    t.line(format!(
        "\nleg {} ({}), joint velocities (m/s for P, rad/s for R)",
        r.leg,
        l.layout()
    ));
    t.line(row("joint", l.joints.iter().map(|j| j.name.clone())));
    let q: Vec<String> = l
        .joints
        .iter()
        .zip(r.q.iter())
        .map(|(j, x)| match j.kind {
            JointKind::Revolute => format!("{:.3}d", x.to_degrees()),
            JointKind::Prismatic => format!("{x:.3}"),
        })
        .collect();
    t.line(row("q (m, deg)", q));
    t.line(num_row("q_dot (eq. 24)", r.q_dot.iter()));
    let leg = r.leg.saturating_sub(1);
    t.line(row(
        "failed: q_dot_ch",
        (0..l.len()).map(|k| failed_cell(failures, leg, k)),
    ));
    t.line(num_row("q_dot_f (eq. 27)", r.q_dot_f.iter()));
    t.line(num_row("dq_corr (eq. 9/13)", r.dq_corr.iter()));
    t.line(num_row("q_dot_r (eq. 30)", r.q_dot_r.iter()));
    t.line(format!(
        "\nleg Jacobian J (eq. 3), rows {}",
        twist_labels(m).join(", ")
    ));
    for jr in &r.jacobian {
        t.line(num_row("", jr.iter()));
    }
    t.line(format!("\ntwists at P, base frame ({})", twist_units(m)));
    t.line(row("", twist_labels(m).iter().map(|s| s.to_string())));
    t.line(num_row("V", v.iter()));
    t.line(num_row("V_f (eq. 4)", r.v_f.iter()));
    t.line(num_row("dV_f (eq. 5)", r.dv_f.iter()));
    t.line(num_row("V_perp (eq. 14)", r.v_perp.iter()));
    t.line(num_row("V_r (eq. 6)", r.v_r.iter()));
    t.line(num_row("dV_r (eq. 11)", r.dv_r.iter()));
    t.line(num_row("eq. 16 (recoverable)", r.dv_f_held.iter()));
    t.line(row(
        "recovered",
        r.recoverable.iter().map(|b| yes_no(*b).to_string()),
    ));
    if let Some(g) = &r.joint_parameter_singularity {
        t.line(format!(
            "\njoint-parameter singularity (sigma_min of U/S axes, 0 = gimbal lock): {}",
            joint_parameter_cells(&g.groups).join(", ")
        ));
        t.line(format!(
            "leg singularity (sigma_min, ideal spherical joints): {:.3}",
            g.leg_sigma_min
        ));
    }
    t.line(format!(
        "\nverdict: {} recovery (rank J_f = {}; from dV_r{})",
        r.verdict.as_str(),
        r.rank_f,
        if r.verdict == Verdict::Full {
            " = 0"
        } else {
            " != 0"
        }
    ));
}

fn limited(
    t: &mut Text,
    l: &Leg,
    leg_no: usize,
    lims: &[Option<VelocityLimit>],
    c: &LimitedComparisonReport,
) {
    let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
    t.line(format!(
        "\nwithin joint velocity limits (sec. 3.1.3), leg {leg_no}"
    ));
    t.line(row("joint", l.joints.iter().map(|j| j.name.clone())));
    t.line(row(
        "limit",
        lims.iter().map(|x| match x {
            None => "-".to_string(),
            Some(v) if v.min == -v.max => format!("+-{}", num(v.max)),
            Some(v) => format!("{}:{}", num(v.min), num(v.max)),
        }),
    ));
    t.line(num_row("q_dot paper iteration", c.paper.q_dot.iter()));
    t.line(num_row("q_dot optimum", c.optimal.q_dot.iter()));
    t.line(row(
        "",
        twist_labels(c.paper.v.len()).iter().map(|s| s.to_string()),
    ));
    t.line(num_row("V paper iteration", c.paper.v.iter()));
    t.line(num_row("dV paper iteration", c.paper.dv.iter()));
    t.line(num_row("V optimum", c.optimal.v.iter()));
    t.line(num_row("dV optimum", c.optimal.dv.iter()));
    let names = |ks: &[usize]| {
        if ks.is_empty() {
            "none".to_string()
        } else {
            ks.iter()
                .filter_map(|&k| l.joints.get(k.wrapping_sub(1)).map(|j| j.name.clone()))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    t.line(format!(
        "paper iteration: {} recovery, |dV| = {}, held at a limit: {}",
        c.paper.verdict.as_str(),
        num(norm(&c.paper.dv)),
        names(&c.paper.saturated)
    ));
    t.line(format!(
        "optimum: {} ({}), scale s = {}, |dV| = {}, at a limit: {}",
        c.optimal.method.as_str(),
        c.optimal.verdict.as_str(),
        scale6(c.optimal.scale),
        num(norm(&c.optimal.dv)),
        names(&c.optimal.saturated)
    ));
    t.line(format!(
        "the two {}",
        if c.differ { "differ" } else { "agree" }
    ));
}
