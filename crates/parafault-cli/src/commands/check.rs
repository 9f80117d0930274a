//! `parafault check MODEL`: validates a model and prints its legs, joints and limits.

use anyhow::Result;
use parafault::joint::JointKind;
use parafault::model::AnyManipulator;
use parafault::spherical::{joint_parameter_singularities, leg_sigma_min};

use crate::cli::CheckArgs;
use crate::input::{bad, load_model};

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
pub fn singularity_lines(
    legs: &[parafault::leg::Leg],
    q: &[parafault::nalgebra::DVector<f64>],
    dim: usize,
    tol: &parafault::linalg::Tolerances,
) -> Result<()> {
    let mut header = false;
    for (i, (leg, qi)) in legs.iter().zip(q).enumerate() {
        let groups = joint_parameter_singularities(leg, qi.as_slice(), tol)?;
        if groups.is_empty() {
            continue;
        }
        if !header {
            crate::outln!("singularities at the home pose (sigma_min; 0 = singular):");
            header = true;
        }
        let sigma = if dim == 3 {
            leg_sigma_min::<3>(leg, qi.as_slice())?
        } else {
            leg_sigma_min::<6>(leg, qi.as_slice())?
        };
        let cells: Vec<String> = crate::output::joint_parameter_cells(&groups);
        crate::outln!(
            "  leg {}: leg {:.3} (ideal spherical joints); joint parameters {}",
            i + 1,
            sigma,
            cells.join(", ")
        );
    }
    Ok(())
}

/// Warnings about the home pose: a leg singularity (sec. 3.2: rank J_i < m) or an
/// actuation singularity (the active joints do not control the platform: rank of the
/// stacked N_i^T below m, note 4 of `paper-values.md`).
fn home_warnings<const M: usize>(
    m: &parafault::manipulator::Manipulator<M>,
    pose: &parafault::screw::Pose,
    q: &[parafault::nalgebra::DVector<f64>],
) -> Result<Vec<String>> {
    let config = parafault::manipulator::Configuration {
        pose: *pose,
        q: q.to_vec(),
    };
    let mut out = Vec::new();
    for (i, j) in m.leg_jacobians(&config).iter().enumerate() {
        let s = parafault::singularity::leg_singularity(j, None, &m.tolerances)?;
        if s.singular {
            out.push(format!(
                "the home pose is a leg singularity of leg {} (rank {} of {M}, sec. 3.2)",
                i + 1,
                s.rank
            ));
        }
    }
    let c = m.control(&config)?;
    if !c.controlled {
        out.push(format!(
            "the home pose is an actuation singularity: the active joints do not control the platform (rank {} of {M} of the stacked constraints, note 4); choose another `home_pose`",
            c.rank
        ));
    }
    Ok(out)
}

/// Runs the check.
pub fn run(a: &CheckArgs) -> Result<()> {
    let model = load_model(&a.model)?;
    let dim = model.dimension();
    crate::outln!(
        "{} ({}): {}",
        model.name(),
        model.source,
        model.description()
    );
    crate::outln!(
        "{} manipulator, task dimension {dim}, {} legs",
        if dim == 3 { "planar" } else { "spatial" },
        model.legs().len()
    );
    for (i, leg) in model.legs().iter().enumerate() {
        let p = leg.platform_point;
        crate::outln!(
            "\nleg {} '{}' {}: A = [{:.4}, {:.4}, {:.4}] m (base frame), B = [{:.4}, {:.4}, {:.4}] m (platform frame)",
            i + 1,
            leg.name,
            leg.layout(),
            leg.base.x,
            leg.base.y,
            leg.base.z,
            p.x,
            p.y,
            p.z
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
            let unit = if j.kind == JointKind::Revolute {
                "rad/s"
            } else {
                "m/s"
            };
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
    let mut n_warnings = 0;
    if let Some(pose) = &model.home_pose {
        let solved = match &model.manipulator {
            AnyManipulator::Planar(m) => m.inverse_kinematics(pose, &[], None).map(|c| c.q),
            AnyManipulator::Spatial(m) => m.inverse_kinematics(pose, &[], None).map(|c| c.q),
        };
        match solved {
            Ok(q) => {
                crate::outln!("home pose reached by every leg:");
                for (i, qi) in q.iter().enumerate() {
                    let vals: Vec<String> = qi.iter().map(|x| format!("{x:.4}")).collect();
                    crate::outln!("  leg {}: q = [{}] (rad, m)", i + 1, vals.join(", "));
                }
                let tol = match &model.manipulator {
                    AnyManipulator::Planar(m) => m.tolerances,
                    AnyManipulator::Spatial(m) => m.tolerances,
                };
                singularity_lines(model.legs(), &q, dim, &tol)?;
                let warnings = match &model.manipulator {
                    AnyManipulator::Planar(m) => home_warnings(m, pose, &q)?,
                    AnyManipulator::Spatial(m) => home_warnings(m, pose, &q)?,
                };
                n_warnings = warnings.len();
                for w in warnings {
                    crate::outln!("warning: {w}");
                }
            }
            Err(e) => {
                return Err(bad(format!(
                    "{}: key `home_pose`: {e}; give a pose that every leg reaches",
                    model.source
                )))
            }
        }
    }
    if n_warnings == 0 {
        crate::outln!("model OK");
    } else {
        crate::outln!("model OK, with {n_warnings} warning(s) about its home pose");
    }
    Ok(())
}
