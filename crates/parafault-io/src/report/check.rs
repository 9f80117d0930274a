//! The text of `parafault check MODEL`: the model's legs (base point A and platform
//! point B in metres), joints, ranges and velocity limits, its unit warnings and, at the
//! home pose, every leg's joint values, the leg and joint-parameter singularities
//! (sec. 3.2) and the warnings of a singular home pose (note 4).

use parafault::joint::JointKind;
use parafault::manipulator::Configuration;
use parafault::robot::{InspectionReport, JointParameterReport, Robot};

use super::cells::{joint_parameter_cells, pose_list, unsigned_zero, Text};

/// What a leg code such as `PrPr` means (`check`, `inspect`, `models`).
pub const LEG_CODES: &str = "(leg codes such as PrPr: one letter per joint from the base, P prismatic, R revolute; upper case active (driven), lower case passive)";

/// What `check` computes at the model's home pose.
#[derive(Clone, Copy, Debug)]
pub struct Home<'a> {
    /// The joint values of every leg at the home pose
    /// ([`Robot::home_configuration`]).
    pub config: &'a Configuration,
    /// Per leg, [`Robot::joint_parameter`] at those joint values (None for a leg without
    /// U/S joint groups).
    pub joint_parameter: &'a [Option<JointParameterReport>],
    /// [`Robot::inspect_modes`] at the home pose (no twist, no failure sets): the leg
    /// and actuation singularities.
    pub inspection: &'a InspectionReport,
}

fn range(min: Option<f64>, max: Option<f64>, kind: JointKind) -> String {
    let show = |x: f64| match kind {
        JointKind::Revolute => format!("{:.2} deg", x.to_degrees()),
        JointKind::Prismatic => format!("{x:.3} m"),
    };
    match (min, max) {
        (None, None) => "-".into(),
        (lo, hi) => format!(
            "[{}, {}]",
            lo.map_or("-inf".into(), show),
            hi.map_or("inf".into(), show)
        ),
    }
}

/// The model part of `check`: name, source and description, the legs and their joints
/// (home values in deg or m, ranges, velocity limits in rad/s or m/s), the unit warnings
/// of the model file and the home pose (m, angles in degrees). Every line ends with a
/// newline.
pub fn model(robot: &Robot) -> String {
    let dim = robot.dimension();
    let mut t = Text::default();
    t.line(format!(
        "{} ({}): {}",
        robot.name(),
        robot.source(),
        robot.description()
    ));
    t.line(format!(
        "{} manipulator, task dimension {dim}, {} legs",
        if dim == 3 { "planar" } else { "spatial" },
        robot.legs().len()
    ));
    // Planar models live in the x-y plane: their points without the z that is always 0.
    let point = |v: &parafault::nalgebra::Vector3<f64>| {
        if dim == 3 {
            format!("[{:.4}, {:.4}]", v.x, v.y)
        } else {
            format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z)
        }
    };
    for (i, leg) in robot.legs().iter().enumerate() {
        t.line(format!(
            "\nleg {} '{}' {}: A = {} m (base frame), B = {} m (platform frame)",
            i + 1,
            leg.name,
            leg.layout(),
            point(&leg.base),
            point(&leg.platform_point)
        ));
        t.line(format!(
            "  {:<3} {:<10} {:<10} {:<9} {:<10} {:<24} {:<20}",
            "#", "joint", "type", "drive", "home", "range", "velocity limit"
        ));
        for (k, j) in leg.joints.iter().enumerate() {
            let home = match j.kind {
                JointKind::Revolute => format!("{:.2} deg", j.home.to_degrees()),
                JointKind::Prismatic => format!("{:.3} m", j.home),
            };
            let unit = j.kind.velocity_unit();
            let vel = j
                .velocity_limit
                .map_or("-".into(), |v| format!("[{}, {}] {unit}", v.min, v.max));
            t.line(format!(
                "  {:<3} {:<10} {:<10} {:<9} {:<10} {:<24} {:<20}",
                k + 1,
                j.name,
                format!("{:?}", j.kind).to_lowercase(),
                format!("{:?}{}", j.actuation, if j.redundant { "*" } else { "" }).to_lowercase(),
                home,
                range(j.min, j.max, j.kind),
                vel
            ));
        }
    }
    t.line(
        "\n(* redundant: held at its home value or --joint LEG.JOINT=VALUE by inverse kinematics)",
    );
    t.line(LEG_CODES);
    for w in &robot.model().unit_warnings {
        t.line(format!("warning: {w}"));
    }
    if let Some(c) = robot.home_pose() {
        t.line(format!(
            "home pose: {} = [{}] (m and rad)",
            pose_list(&c).replace("-0.000 ", "0.000 "),
            c.iter()
                .map(|x| format!("{}", x + 0.0))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    t.done()
}

/// Warnings about the home pose: a leg singularity (sec. 3.2: rank J_i < m) or an
/// actuation singularity (the active joints do not control the platform: rank of the
/// stacked N_i^T below m, note 4).
fn home_warnings(dim: usize, p: &InspectionReport) -> Vec<String> {
    let mut out = Vec::new();
    for l in p.legs.iter().filter(|l| l.singular) {
        out.push(format!(
            "the home pose is a leg singularity of leg {} (rank {} of {dim}, sec. 3.2)",
            l.leg, l.rank
        ));
    }
    if !p.manipulator.controlled {
        out.push(format!(
            "the home pose is an actuation singularity: the active joints do not control the platform (rank {} of {dim} of the stacked constraints, note 4); choose another `home_pose`",
            p.manipulator.rank
        ));
    }
    out
}

/// The whole text of `check`: [`model`], then with `home` (None when the model has no
/// home pose) the joint values of every leg at the home pose (deg and m), the leg and
/// joint-parameter singularities (sigma_min, 0 = singular), the home-pose warnings, and
/// the last line `model OK` with the number of warnings. Every line ends with a newline.
pub fn table(robot: &Robot, home: Option<&Home<'_>>) -> String {
    let dim = robot.dimension();
    let mut t = Text::default();
    t.push(&model(robot));
    let mut n_warnings = robot.model().unit_warnings.len();
    if let Some(h) = home {
        t.line("home pose reached by every leg:");
        for (i, (qi, leg)) in h.config.q.iter().zip(robot.legs()).enumerate() {
            let vals: Vec<String> = qi
                .iter()
                .zip(&leg.joints)
                .map(|(x, j)| match j.kind {
                    JointKind::Revolute => {
                        format!("{} deg", unsigned_zero(format!("{:.2}", x.to_degrees())))
                    }
                    JointKind::Prismatic => format!("{} m", unsigned_zero(format!("{x:.4}"))),
                })
                .collect();
            t.line(format!("  leg {}: q = [{}]", i + 1, vals.join(", ")));
        }
        let mut header = false;
        for (i, g) in h.joint_parameter.iter().enumerate() {
            let Some(g) = g else { continue };
            if !header {
                t.line("singularities at the home pose (sigma_min; 0 = singular):");
                header = true;
            }
            t.line(format!(
                "  leg {}: leg {:.3} (ideal spherical joints); joint parameters {}",
                i + 1,
                g.leg_sigma_min,
                joint_parameter_cells(&g.groups).join(", ")
            ));
        }
        let warnings = home_warnings(dim, h.inspection);
        n_warnings += warnings.len();
        for w in warnings {
            t.line(format!("warning: {w}"));
        }
    }
    if n_warnings == 0 {
        t.line("model OK");
    } else {
        t.line(format!(
            "model OK, with {n_warnings} warning{}",
            if n_warnings == 1 { "" } else { "s" }
        ));
    }
    t.done()
}
