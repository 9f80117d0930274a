//! The outputs of `parafault simulate` (sec. 3.3 run over time): `timeseries.csv` and
//! `summary.json`.

use std::io::Write as _;
use std::path::Path as FsPath;

use parafault::failure::FailureMode;
use parafault::manipulator::Manipulator;
use parafault::sim::{Controller, FailureEvent, Summary, Trajectory};
use serde_json::{json, Value};

use crate::{Error, Result};

/// Task coordinate names (CSV headers and plots).
pub fn coord_names(m: usize) -> &'static [&'static str] {
    if m == 3 {
        &["px", "py", "phi"]
    } else {
        &["px", "py", "pz", "roll", "pitch", "yaw"]
    }
}

/// Labels of the twist components (planar `vx, vy, wz`; spatial six).
pub fn twist_labels(m: usize) -> &'static [&'static str] {
    if m == 3 {
        &["vx", "vy", "wz"]
    } else {
        &["vx", "vy", "vz", "wx", "wy", "wz"]
    }
}

/// The text of a failure mode in `--fail` syntax: `jam`, `vel:V`, `scale:K`, `free`,
/// `broken` ([`FailureMode::label`]).
pub fn mode_text(m: &FailureMode) -> String {
    m.label()
}

/// The JSON object of one controller's summary, without its `controller` key.
pub fn summary_object(s: &Summary) -> Value {
    let mut v = serde_json::to_value(s).unwrap_or(Value::Null);
    if let Value::Object(o) = &mut v {
        o.remove("controller");
    }
    v
}

/// The `summary.json` of a run: the model, the path spec `path`, `duration`, time step
/// `dt` (s), controller gain `gain` (1/s), the failure `events` and, for one controller, its
/// summary at top level, or, with `compare`, one object per controller.
#[allow(clippy::too_many_arguments)]
pub fn summary_json<const M: usize>(
    robot: &Manipulator<M>,
    path: &str,
    dt: f64,
    gain: f64,
    compare: bool,
    duration: f64,
    events: &[FailureEvent],
    outcomes: &[(Controller, Trajectory<M>)],
) -> Value {
    let ev: Vec<Value> = events
        .iter()
        .map(|e| {
            json!({
                "time": e.time,
                "leg": e.leg + 1,
                "joint": robot.legs()[e.leg].joints[e.joint].name,
                "mode": mode_text(&e.mode),
            })
        })
        .collect();
    let mut top = json!({
        "model": robot.name(),
        "path": path,
        "duration": duration,
        "dt": dt,
        "gain": gain,
        "failures": ev,
        "units": "m, rad, s; errors in m and rad",
    });
    let Value::Object(obj) = &mut top else {
        return top;
    };
    if compare {
        for (c, t) in outcomes {
            obj.insert(c.as_str().to_string(), summary_object(&t.summary()));
        }
    } else if let Some((c, t)) = outcomes.first() {
        obj.insert("controller".into(), json!(c.as_str()));
        if let Value::Object(s) = summary_object(&t.summary()) {
            obj.extend(s);
        }
    }
    top
}

/// Writes `timeseries.csv` to `file`: one row per controller and sample, task
/// coordinates in m and rad, twists in m/s and rad/s, joint values in their units.
///
/// # Errors
///
/// The file cannot be created or written.
pub fn write_timeseries<const M: usize>(
    file: &FsPath,
    robot: &Manipulator<M>,
    outcomes: &[(Controller, Trajectory<M>)],
) -> Result<()> {
    let f = std::fs::File::create(file).map_err(Error::file("cannot create timeseries.csv"))?;
    let mut w = std::io::BufWriter::new(f);
    let names = coord_names(M);
    let mut header: Vec<String> = vec!["controller".into(), "t".into()];
    header.extend(names.iter().map(|n| format!("desired_{n}")));
    header.extend(names.iter().map(|n| n.to_string()));
    header.extend(["position_error".into(), "orientation_error".into()]);
    header.extend(twist_labels(M).iter().map(|n| format!("actual_{n}")));
    let joints: Vec<String> = robot
        .legs()
        .iter()
        .enumerate()
        .flat_map(|(i, l)| {
            l.joints
                .iter()
                .map(move |j| format!("{}.{}", i + 1, j.name))
        })
        .collect();
    header.extend(joints.iter().map(|j| format!("q_{j}")));
    header.extend(joints.iter().map(|j| format!("qdot_{j}")));
    header.extend(
        [
            "verdict",
            "saturated",
            "binding_residual",
            "uncontrolled",
            "sigma_min",
            "task_scale",
            "closure_error",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    writeln!(w, "{}", header.join(",")).map_err(Error::file("timeseries.csv"))?;
    for (c, t) in outcomes {
        for s in &t.samples {
            let mut cells: Vec<String> = vec![c.as_str().into(), format!("{}", s.t)];
            cells.extend(s.desired.iter().map(|x| format!("{x}")));
            cells.extend(s.actual.iter().map(|x| format!("{x}")));
            cells.push(format!("{}", s.position_error));
            cells.push(format!("{}", s.orientation_error));
            cells.extend(s.twist.iter().map(|x| format!("{x}")));
            cells.extend(s.q.iter().flat_map(|q| q.iter().map(|x| format!("{x}"))));
            cells.extend(
                s.q_dot
                    .iter()
                    .flat_map(|q| q.iter().map(|x| format!("{x}"))),
            );
            cells.push(s.verdict.map_or("none", |v| v.as_str()).into());
            cells.push(
                s.saturated
                    .iter()
                    .map(|&(l, j)| format!("{}.{}", l + 1, robot.legs()[l].joints[j].name))
                    .collect::<Vec<_>>()
                    .join(";"),
            );
            cells.push(format!("{}", s.residual));
            cells.push(format!("{}", s.uncontrolled));
            cells.push(format!("{}", s.sigma_min));
            cells.push(s.task_scale.map_or(String::new(), |x| format!("{x}")));
            cells.push(format!("{}", s.closure_error));
            writeln!(w, "{}", cells.join(",")).map_err(Error::file("timeseries.csv"))?;
        }
    }
    w.flush()
        .map_err(Error::file("cannot write timeseries.csv"))?;
    Ok(())
}
