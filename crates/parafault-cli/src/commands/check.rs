//! `parafault check MODEL`: validates a model and prints its legs, joints and limits.

use anyhow::Result;
use parafault::joint::JointKind;
use parafault::manipulator::Configuration;
use parafault::nalgebra::DVector;
use parafault::robot::Robot;

use crate::cli::CheckArgs;

/// What a leg code such as `PrPr` means (`check`, `inspect`, `models`).
pub const LEG_CODES: &str = "(leg codes such as PrPr: one letter per joint from the base, P prismatic, R revolute; upper case active (driven), lower case passive)";
use crate::input::{bad, load_robot};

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

/// Leg singularity (sec. 3.2, with ideal spherical joints) and joint-parameter
/// singularity of the U/S revolute groups at joint values `q`, one line per leg with groups.
fn singularity_lines(robot: &Robot, q: &[DVector<f64>]) -> Result<()> {
    let mut header = false;
    for (i, qi) in q.iter().enumerate() {
        let Some(g) = robot.joint_parameter(i, qi.as_slice())? else {
            continue;
        };
        if !header {
            crate::outln!("singularities at the home pose (sigma_min; 0 = singular):");
            header = true;
        }
        crate::outln!(
            "  leg {}: leg {:.3} (ideal spherical joints); joint parameters {}",
            i + 1,
            g.leg_sigma_min,
            crate::output::joint_parameter_cells(&g.groups).join(", ")
        );
    }
    Ok(())
}

/// Warnings about the home pose: a leg singularity (sec. 3.2: rank J_i < m) or an
/// actuation singularity (the active joints do not control the platform: rank of the
/// stacked N_i^T below m, note 4 of `paper-values.md`).
fn home_warnings(robot: &Robot, config: &Configuration) -> Result<Vec<String>> {
    let dim = robot.dimension();
    let p = robot.inspect_modes(config, None, 0, &[])?;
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
    Ok(out)
}

/// Runs the check.
pub fn run(a: &CheckArgs) -> Result<()> {
    let model = load_robot(&a.model)?;
    let dim = model.dimension();
    crate::outln!(
        "{} ({}): {}",
        model.name(),
        model.source(),
        model.description()
    );
    crate::outln!(
        "{} manipulator, task dimension {dim}, {} legs",
        if dim == 3 { "planar" } else { "spatial" },
        model.legs().len()
    );
    // Planar models live in the x-y plane: their points without the z that is always 0.
    let point = |v: &parafault::nalgebra::Vector3<f64>| {
        if dim == 3 {
            format!("[{:.4}, {:.4}]", v.x, v.y)
        } else {
            format!("[{:.4}, {:.4}, {:.4}]", v.x, v.y, v.z)
        }
    };
    for (i, leg) in model.legs().iter().enumerate() {
        crate::outln!(
            "\nleg {} '{}' {}: A = {} m (base frame), B = {} m (platform frame)",
            i + 1,
            leg.name,
            leg.layout(),
            point(&leg.base),
            point(&leg.platform_point)
        );
        crate::outln!(
            "  {:<3} {:<10} {:<10} {:<9} {:<10} {:<24} {:<20}",
            "#",
            "joint",
            "type",
            "drive",
            "home",
            "range",
            "velocity limit"
        );
        for (k, j) in leg.joints.iter().enumerate() {
            let home = match j.kind {
                JointKind::Revolute => format!("{:.2} deg", j.home.to_degrees()),
                JointKind::Prismatic => format!("{:.3} m", j.home),
            };
            let unit = j.kind.velocity_unit();
            let vel = j
                .velocity_limit
                .map_or("-".into(), |v| format!("[{}, {}] {unit}", v.min, v.max));
            crate::outln!(
                "  {:<3} {:<10} {:<10} {:<9} {:<10} {:<24} {:<20}",
                k + 1,
                j.name,
                format!("{:?}", j.kind).to_lowercase(),
                format!("{:?}{}", j.actuation, if j.redundant { "*" } else { "" }).to_lowercase(),
                home,
                range(j.min, j.max, j.kind),
                vel
            );
        }
    }
    crate::outln!(
        "\n(* redundant: held at its home value or --joint LEG.JOINT=VALUE by inverse kinematics)"
    );
    crate::outln!("{LEG_CODES}");
    let mut n_warnings = model.model().unit_warnings.len();
    for w in &model.model().unit_warnings {
        crate::outln!("warning: {w}");
    }
    if let Some(c) = model.home_pose() {
        crate::outln!(
            "home pose: {} = [{}] (m and rad)",
            crate::input::pose_list(&c).replace("-0.000 ", "0.000 "),
            c.iter()
                .map(|x| format!("{}", x + 0.0))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(solved) = model.home_configuration() {
        match solved {
            Ok(config) => {
                let q = &config.q;
                crate::outln!("home pose reached by every leg:");
                for (i, qi) in q.iter().enumerate() {
                    let leg = &model.legs()[i];
                    let vals: Vec<String> = qi
                        .iter()
                        .zip(&leg.joints)
                        .map(|(x, j)| match j.kind {
                            JointKind::Revolute => format!(
                                "{} deg",
                                crate::output::unsigned_zero(format!("{:.2}", x.to_degrees()))
                            ),
                            JointKind::Prismatic => {
                                format!("{} m", crate::output::unsigned_zero(format!("{x:.4}")))
                            }
                        })
                        .collect();
                    crate::outln!("  leg {}: q = [{}]", i + 1, vals.join(", "));
                }
                singularity_lines(&model, q)?;
                let warnings = home_warnings(&model, &config)?;
                n_warnings += warnings.len();
                for w in warnings {
                    crate::outln!("warning: {w}");
                }
            }
            Err(e) => {
                return Err(bad(format!(
                    "{}: key `home_pose`: {e}; give a pose that every leg reaches",
                    model.source()
                )))
            }
        }
    }
    if n_warnings == 0 {
        crate::outln!("model OK");
    } else {
        crate::outln!(
            "model OK, with {n_warnings} warning{}",
            if n_warnings == 1 { "" } else { "s" }
        );
    }
    Ok(())
}
