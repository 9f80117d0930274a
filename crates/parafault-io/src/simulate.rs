//! The outputs of `parafault simulate` (sec. 3.3 run over time): `timeseries.csv` and
//! `summary.json`.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::Path as FsPath;

use parafault::failure::FailureMode;
use parafault::manipulator::Manipulator;
use parafault::sim::{Controller, FailureEvent, Summary, Trajectory};
use serde::Serialize;
use serde_json::Value;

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

/// One failure event of `summary.json`: time (s), leg (from 1), joint name and mode in
/// `--fail` syntax ([`mode_text`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FailureRecord {
    /// Time of the failure (s).
    pub time: f64,
    /// Leg number, from 1.
    pub leg: usize,
    /// Joint name (model file).
    pub joint: String,
    /// `jam`, `vel:V`, `scale:K`, `free` or `broken`.
    pub mode: String,
}

/// The `summary.json` of `parafault simulate` (and `Simulation.summary` in Python): the
/// run's inputs and, for one controller, its [`Summary`] at top level with the key
/// `controller`, or, with `compare`, one [`Summary`] object per controller under its
/// name (`none`, `paper`, `optimal`). Units: m, rad, s.
///
/// Serialise it through [`SimulateSummary::to_value`]: the file has always listed its keys
/// in alphabetical order (that of a `serde_json` object), which the struct's field order
/// does not give.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulateSummary {
    /// Model name.
    pub model: String,
    /// The path spec as given (`line:...`, `circle:...` or a waypoint file).
    pub path: String,
    /// Duration of the run (s).
    pub duration: f64,
    /// Time step (s).
    pub dt: f64,
    /// Controller gain (1/s).
    pub gain: f64,
    /// The failure events.
    pub failures: Vec<FailureRecord>,
    /// The units of the figures.
    pub units: &'static str,
    /// The one controller of a run without `compare`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<Controller>,
    /// Its figures, at top level.
    #[serde(flatten)]
    pub single: Option<Summary>,
    /// With `compare`: the figures of each controller under its name.
    #[serde(flatten)]
    pub compare: BTreeMap<&'static str, Summary>,
}

impl SimulateSummary {
    /// The summary of a run: the model, the path spec `path`, `duration`, time step `dt`
    /// (s), controller gain `gain` (1/s), the failure `events` and, for one controller,
    /// its summary at top level, or, with `compare`, one object per controller.
    #[allow(clippy::too_many_arguments)]
    pub fn new<const M: usize>(
        robot: &Manipulator<M>,
        path: &str,
        dt: f64,
        gain: f64,
        compare: bool,
        duration: f64,
        events: &[FailureEvent],
        outcomes: &[(Controller, Trajectory<M>)],
    ) -> Self {
        let failures = events
            .iter()
            .map(|e| FailureRecord {
                time: e.time,
                leg: e.leg + 1,
                joint: robot.legs()[e.leg].joints[e.joint].name.clone(),
                mode: mode_text(&e.mode),
            })
            .collect();
        let (controller, single, compare) = if compare {
            let runs = outcomes
                .iter()
                .map(|(c, t)| (c.as_str(), t.summary()))
                .collect();
            (None, None, runs)
        } else {
            match outcomes.first() {
                Some((c, t)) => (Some(*c), Some(t.summary()), BTreeMap::new()),
                None => (None, None, BTreeMap::new()),
            }
        };
        SimulateSummary {
            model: robot.name().to_string(),
            path: path.to_string(),
            duration,
            dt,
            gain,
            failures,
            units: "m, rad, s; errors in m and rad",
            controller,
            single,
            compare,
        }
    }

    /// The JSON object, keys in alphabetical order at every level (as `summary.json`).
    ///
    /// # Errors
    ///
    /// [`Error::Json`] if a figure cannot be serialised.
    pub fn to_value(&self) -> Result<Value> {
        Ok(serde_json::to_value(self)?)
    }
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
