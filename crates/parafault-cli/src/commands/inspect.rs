//! `parafault inspect`: sec. 3.2-3.3 at one pose (leg singular values, rank, condition,
//! V_perp; the stacked constraints N_i^T of note 4 and the eq. 1 Jacobian) and the
//! fault-tolerance measures of every failure set of up to K joints, as tables or JSON.

use anyhow::{Context, Result};
use parafault::statics::StaticsOptions;

use crate::cli::InspectArgs;
use crate::commands::platform;
use crate::input::{self, bad};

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
    crate::output::print(&parafault_io::report::inspect::table(
        &robot,
        &coords,
        twist.as_deref(),
        a.failures,
        &p,
        survey.as_ref(),
    ));
    Ok(())
}
