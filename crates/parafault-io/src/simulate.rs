//! The outputs of `parafault simulate` (sec. 3.3 run over time): `timeseries.csv` and
//! `summary.json`.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::Path as FsPath;

use parafault::failure::FailureMode;
use parafault::manipulator::Manipulator;
use parafault::sim::{Controller, FailureEvent, Sample, Summary, Trajectory};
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
        let figures: Vec<(Controller, Summary)> =
            outcomes.iter().map(|(c, t)| (*c, t.summary())).collect();
        Self::from_summaries(robot, path, dt, gain, compare, duration, events, figures)
    }

    /// [`SimulateSummary::new`] from the figures of each controller's run (a streamed
    /// run, [`parafault::sim::simulate_with`], keeps no trajectory).
    #[allow(clippy::too_many_arguments)]
    pub fn from_summaries<const M: usize>(
        robot: &Manipulator<M>,
        path: &str,
        dt: f64,
        gain: f64,
        compare: bool,
        duration: f64,
        events: &[FailureEvent],
        figures: Vec<(Controller, Summary)>,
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
            let runs = figures.into_iter().map(|(c, s)| (c.as_str(), s)).collect();
            (None, None, runs)
        } else {
            match figures.into_iter().next() {
                Some((c, s)) => (Some(c), Some(s), BTreeMap::new()),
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

/// `timeseries.csv` written row by row as the samples come (the header first), so that a
/// streamed run ([`parafault::sim::simulate_with`]) holds no sample in memory: columns
/// `controller, t`, the desired and actual task coordinates, `position_error`,
/// `orientation_error`, the actual twist, `q_` and `qdot_` of every joint (`LEG.JOINT`,
/// legs from 1), `verdict, saturated, binding_residual, uncontrolled, sigma_min,
/// task_scale, closure_error`.
pub struct TimeseriesWriter<'a, const M: usize> {
    w: std::io::BufWriter<std::fs::File>,
    robot: &'a Manipulator<M>,
    line: String,
}

impl<'a, const M: usize> TimeseriesWriter<'a, M> {
    /// Creates `file` and writes the header.
    ///
    /// # Errors
    ///
    /// The file cannot be created or written.
    pub fn create(file: &FsPath, robot: &'a Manipulator<M>) -> Result<Self> {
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
        Ok(TimeseriesWriter {
            w,
            robot,
            line: String::new(),
        })
    }

    /// Writes the row of sample `s` of controller `c`.
    ///
    /// # Errors
    ///
    /// The file cannot be written.
    pub fn push(&mut self, c: Controller, s: &Sample<M>) -> Result<()> {
        use std::fmt::Write as _;
        let l = &mut self.line;
        l.clear();
        // writing into a String cannot fail
        let _ = write!(l, "{},{}", c.as_str(), s.t);
        let numbers = s
            .desired
            .iter()
            .chain(s.actual.iter())
            .chain([&s.position_error, &s.orientation_error])
            .chain(s.twist.iter())
            .chain(s.q.iter().flat_map(|q| q.iter()))
            .chain(s.q_dot.iter().flat_map(|q| q.iter()));
        for x in numbers {
            let _ = write!(l, ",{x}");
        }
        let _ = write!(l, ",{},", s.verdict.map_or("none", |v| v.as_str()));
        for (k, &(leg, j)) in s.saturated.iter().enumerate() {
            let sep = if k == 0 { "" } else { ";" };
            let name = &self.robot.legs()[leg].joints[j].name;
            let _ = write!(l, "{sep}{}.{name}", leg + 1);
        }
        let _ = write!(l, ",{},{},{},", s.residual, s.uncontrolled, s.sigma_min);
        if let Some(x) = s.task_scale {
            let _ = write!(l, "{x}");
        }
        let _ = writeln!(l, ",{}", s.closure_error);
        self.w
            .write_all(l.as_bytes())
            .map_err(Error::file("cannot write timeseries.csv"))
    }

    /// Flushes the file.
    ///
    /// # Errors
    ///
    /// The file cannot be written.
    pub fn finish(mut self) -> Result<()> {
        self.w
            .flush()
            .map_err(Error::file("cannot write timeseries.csv"))
    }
}
