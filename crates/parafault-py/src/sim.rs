//! `Robot.simulate`: a task path followed over time with joint failures
//! (`parafault::sim::simulate`, sec. 3.3 run over time) under one or several controllers,
//! the GIL released while it runs. Results: per-controller time series as numpy arrays
//! (the columns of the CLI's `timeseries.csv`), `.to_arrow()`, the object of its
//! `summary.json`, and `.write(dir)`: the files of `parafault simulate --out DIR`
//! (`timeseries.csv`, `summary.json` and the plots of `parafault_io::plot::simulate`).

use std::path::{Path as FsPath, PathBuf};

use numpy::PyArray1;
use parafault::manipulator::{JointValue, Manipulator};
use parafault::nalgebra::SVector;
use parafault::sim::path::Spline;
use parafault::sim::{
    failure_mode, simulate, Controller, FailureEvent, Path, SimError, SimOptions, Trajectory,
};
use parafault_io::plot::simulate::{plot_stride, simulate_plots, PlotSamples};
use parafault_io::simulate::{coord_names, twist_labels, TimeseriesWriter};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::convert;
use crate::errors;

/// Largest number of steps of one run (the CLI's guard against a typo in dt).
const MAX_STEPS: u64 = 5_000_000;

/// A path as given: the CLI's spec string (`line:`/`circle:`, angles in degrees) or a
/// tuple (`("line", start, end)`, `("circle", center, radius)`, `("waypoints", times,
/// poses)`, angles in rad unless `degrees=True`).
pub enum PathSpec {
    Line(Vec<f64>, Vec<f64>),
    Circle(Vec<f64>, f64),
    Waypoints(Vec<f64>, Vec<Vec<f64>>),
}

fn to_radians(m: usize, v: &mut [f64]) {
    let from = if m == 3 { 2 } else { 3 };
    for x in &mut v[from..] {
        *x = x.to_radians();
    }
}

/// Parses the `path` argument; returns the spec (radians) and its text for the summary.
pub fn path_spec(m: usize, obj: &Bound<'_, PyAny>, degrees: bool) -> PyResult<(PathSpec, String)> {
    let pose_what = convert::pose_what(m, degrees);
    if obj.is_instance_of::<PyString>() {
        let s: String = obj.extract()?;
        if let Some(rest) = s.strip_prefix("line:") {
            let v = numbers(rest, 2 * m, "line:X0,...,X1,... in m and degrees")?;
            let (mut a, mut b) = (v[..m].to_vec(), v[m..].to_vec());
            to_radians(m, &mut a);
            to_radians(m, &mut b);
            return Ok((PathSpec::Line(a, b), s));
        }
        if let Some(rest) = s.strip_prefix("circle:") {
            let n = if m == 3 { 4 } else { 7 };
            let v = numbers(rest, n, "circle:CENTER...,R,ANGLES... in m and degrees")?;
            let lin = if m == 3 { 2 } else { 3 };
            let mut c = vec![0.0; m];
            c[..lin].copy_from_slice(&v[..lin]);
            c[lin..].copy_from_slice(&v[lin + 1..]);
            to_radians(m, &mut c);
            return Ok((PathSpec::Circle(c, v[lin]), s));
        }
        return Err(errors::input(format!(
            "path: '{s}' is not line:... or circle:... (or give a tuple: (\"line\", start, end), (\"circle\", center, radius), (\"waypoints\", times, poses))"
        )));
    }
    let t = obj.cast::<PyTuple>().map_err(|_| {
        errors::input("path: a \"line:...\"/\"circle:...\" string or a tuple (\"line\", start, end), (\"circle\", center, radius), (\"waypoints\", times, poses)")
    })?;
    let kind: String = t.get_item(0).and_then(|k| k.extract()).map_err(|_| {
        errors::input("path: the tuple starts with \"line\", \"circle\" or \"waypoints\"")
    })?;
    let deg = |mut v: Vec<f64>| {
        if degrees {
            to_radians(m, &mut v);
        }
        v
    };
    let text = t.repr().map(|r| r.to_string()).unwrap_or_default();
    match (kind.as_str(), t.len()) {
        ("line", 3) => {
            let a = convert::vector("path start", &t.get_item(1)?, m, pose_what)?;
            let b = convert::vector("path end", &t.get_item(2)?, m, pose_what)?;
            Ok((PathSpec::Line(deg(a), deg(b)), text))
        }
        ("circle", 3) => {
            let c = convert::vector("path center", &t.get_item(1)?, m, pose_what)?;
            let r: f64 = t
                .get_item(2)?
                .extract()
                .map_err(|_| errors::input("path: the circle's radius is a number (m)"))?;
            Ok((PathSpec::Circle(deg(c), r), text))
        }
        ("waypoints", 3) => {
            let times = convert::vector("path times", &t.get_item(1)?, 0, "times in s")?;
            let poses: Vec<Bound<'_, PyAny>> = t
                .get_item(2)?
                .try_iter()?
                .collect::<PyResult<_>>()
                .map_err(|_| errors::input("path: waypoint poses are a sequence of poses"))?;
            let mut v = Vec::with_capacity(poses.len());
            for p in &poses {
                v.push(deg(convert::vector("path waypoint", p, m, pose_what)?));
            }
            Ok((PathSpec::Waypoints(times, v), text))
        }
        _ => Err(errors::input(format!(
            "path: unknown path {text} (\"line\", start, end), (\"circle\", center, radius) or (\"waypoints\", times, poses)"
        ))),
    }
}

fn numbers(text: &str, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let mut out = Vec::new();
    for p in text.split(',').map(str::trim) {
        let x: f64 = p
            .parse()
            .map_err(|_| errors::input(format!("path: '{p}' is not a number (expected {what})")))?;
        if !x.is_finite() {
            return Err(errors::input(format!(
                "path: '{p}' is not a finite number (expected {what})"
            )));
        }
        out.push(x);
    }
    if out.len() != n {
        return Err(errors::input(format!(
            "path: expected {n} comma-separated numbers ({what}), got {}",
            out.len()
        )));
    }
    Ok(out)
}

fn build_path<const M: usize>(spec: &PathSpec, duration: Option<f64>) -> PyResult<Path<M>> {
    let v = |x: &[f64]| SVector::<f64, M>::from_column_slice(x);
    let need = || {
        duration
            .ok_or_else(|| errors::input("duration: needed with a line or circle path (seconds)"))
    };
    let err = |e: parafault::sim::PathError| errors::input(format!("path: {e}"));
    match spec {
        PathSpec::Line(a, b) => Path::line(v(a), v(b), need()?).map_err(err),
        PathSpec::Circle(c, r) => Path::circle(v(c), *r, need()?).map_err(err),
        PathSpec::Waypoints(t, p) => {
            let s = Spline::new(t.clone(), p.iter().map(|x| v(x)).collect())
                .map_err(|e| errors::input(format!("path: {e}")))?;
            Ok(Path::Waypoints(s))
        }
    }
}

/// One controller name.
pub fn controller(text: &str) -> PyResult<Controller> {
    match text.trim().to_ascii_lowercase().as_str() {
        "none" => Ok(Controller::None),
        "paper" => Ok(Controller::Paper),
        "optimal" => Ok(Controller::Optimal),
        _ => Err(errors::input(format!(
            "controllers: '{text}' is not a controller (none, paper or optimal)"
        ))),
    }
}

/// `fail={"1.d": "jam@0.5", "2.l": "vel:0.1"}` (time after `@`, or `fail_at`).
pub fn events(
    legs: &[parafault::leg::Leg],
    fail: Option<&Bound<'_, PyDict>>,
    fail_at: Option<f64>,
) -> PyResult<Vec<FailureEvent>> {
    let mut out = Vec::new();
    let Some(d) = fail else {
        if fail_at.is_some() {
            return Err(errors::input(
                "fail_at: give the failed joints with fail={\"LEG.JOINT\": MODE}",
            ));
        }
        return Ok(out);
    };
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| errors::input("fail: keys are \"LEG.JOINT\" strings"))?;
        let (leg, joint) = convert::joint_key("fail", legs, &key, None)?;
        let value: String = v.extract().map_err(|_| {
            errors::input(format!(
                "fail: '{key}': a mode string (jam, vel:V, scale:K, free), optionally @T"
            ))
        })?;
        let (mode_str, time) = match value.rsplit_once('@') {
            Some((m, t)) => (
                m.to_string(),
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        errors::input(format!("fail: '{key}': '{t}' is not a failure time in s"))
                    })?,
            ),
            None => match fail_at {
                Some(t) => (value.clone(), t),
                None => {
                    return Err(errors::input(format!(
                        "fail: '{key}': '{value}' has no time: write MODE@T or give fail_at=T"
                    )))
                }
            },
        };
        let unit = if legs[leg].joints[joint].kind.unit() == "rad" {
            "rad/s"
        } else {
            "m/s"
        };
        let mode = failure_mode(&mode_str).ok_or_else(|| {
            errors::input(format!(
                "fail: '{mode_str}' is not a failure mode (jam, vel:V in {unit}, scale:K, free)"
            ))
        })?;
        if time < 0.0 {
            return Err(errors::input(format!(
                "fail: failure time {time} s is before the start (t = 0)"
            )));
        }
        out.push(FailureEvent {
            time,
            leg,
            joint,
            mode,
        });
    }
    Ok(out)
}

fn sim_error(e: SimError) -> PyErr {
    match e {
        SimError::Path(p) => errors::input(format!("path: {p}")),
        SimError::BadEvent { .. } => errors::input(format!("fail: {e}")),
        SimError::BadStep { .. } => errors::input(format!("dt/duration/gain: {e}")),
        SimError::Start(k) => {
            errors::KinematicsError::new_err(format!("path: the start pose is not reachable: {k}"))
        }
        other => pyo3::exceptions::PyRuntimeError::new_err(format!("simulation failed: {other}")),
    }
}

/// What `Robot.simulate` was asked for, validated.
pub struct SimRequest {
    pub path: PathSpec,
    pub path_text: String,
    pub duration: Option<f64>,
    pub dt: f64,
    pub gain: f64,
    pub controllers: Vec<Controller>,
    pub fixed: Vec<JointValue>,
    pub fail: Vec<FailureEvent>,
    /// `weights_task=` (`--weights-task`): one positive weight per twist component.
    pub task_weights: Option<Vec<f64>>,
}

/// One controller's run: the columns of timeseries.csv for its rows.
struct Series {
    controller: Controller,
    columns: Vec<(String, Column)>,
}

enum Column {
    F64(Vec<f64>),
    I64(Vec<i64>),
    Str(Vec<String>),
    /// task_scale: empty in the CSV when there is none
    OptF64(Vec<Option<f64>>),
}

/// The result of `Robot.simulate`.
#[pyclass(frozen, module = "parafault")]
pub struct Simulation {
    /// The controllers run, in order.
    controllers: Vec<Controller>,
    /// The runs, kept to give their columns and to write their files.
    runs: Box<dyn Runs>,
    /// The text of summary.json (pretty, with its final newline, as the CLI writes it).
    summary: String,
    /// The per-controller table `parafault simulate` prints
    /// ([`parafault_io::report::simulate::table`]), without its last newline.
    table: String,
}

/// The runs of a simulation over the task dimension (type-erased).
trait Runs: Send + Sync {
    /// The columns of run `k` (in the order run).
    fn series(&self, k: usize) -> Series;
    /// Writes the files of `parafault simulate --out` into the new directory `dir`.
    fn write(&self, dir: &FsPath, summary: &str) -> parafault_io::Result<()>;
}

/// What the runs of `Robot.simulate` on a manipulator of task dimension `M` keep.
struct RunsOf<const M: usize> {
    robot: Manipulator<M>,
    path: Path<M>,
    dt: f64,
    duration: f64,
    events: Vec<FailureEvent>,
    outcomes: Vec<(Controller, Trajectory<M>)>,
}

impl<const M: usize> Runs for RunsOf<M> {
    fn series(&self, k: usize) -> Series {
        let (c, t) = &self.outcomes[k];
        series(&self.robot, *c, t)
    }

    fn write(&self, dir: &FsPath, summary: &str) -> parafault_io::Result<()> {
        let mut csv = TimeseriesWriter::create(&dir.join("timeseries.csv"), &self.robot)?;
        for (c, t) in &self.outcomes {
            for s in &t.samples {
                csv.push(*c, s)?;
            }
        }
        csv.finish()?;
        std::fs::write(dir.join("summary.json"), summary)
            .map_err(parafault_io::Error::file("cannot write summary.json"))?;
        // the samples the CLI's plots draw: every one up to MAX_PLOT_SAMPLES per run
        // (steps counted as `parafault simulate` counts them)
        let steps = (self.duration / self.dt).ceil();
        let stride = if steps.is_finite() && steps >= 0.0 {
            plot_stride(steps as usize + 1)
        } else {
            1
        };
        if stride == 1 {
            simulate_plots(dir, &self.robot, &self.path, &self.outcomes)?;
        } else {
            let kept: Vec<(Controller, Trajectory<M>)> = self
                .outcomes
                .iter()
                .map(|(c, t)| {
                    let mut p = PlotSamples::new(stride, self.dt, &self.events);
                    for s in &t.samples {
                        p.offer(s.clone());
                    }
                    (*c, p.into_trajectory(*c, &self.events))
                })
                .collect();
            simulate_plots(dir, &self.robot, &self.path, &kept)?;
        }
        Ok(())
    }
}

/// An error of [`parafault_io::outdir::write_dir`] or of the files written into it.
enum WriteError {
    Dir(parafault_io::outdir::OutDirError),
    File(parafault_io::Error),
}

impl From<parafault_io::outdir::OutDirError> for WriteError {
    fn from(e: parafault_io::outdir::OutDirError) -> Self {
        WriteError::Dir(e)
    }
}

fn series<const M: usize>(robot: &Manipulator<M>, c: Controller, t: &Trajectory<M>) -> Series {
    let s = &t.samples;
    let mut cols: Vec<(String, Column)> = Vec::new();
    cols.push(("t".into(), Column::F64(s.iter().map(|x| x.t).collect())));
    for (k, n) in coord_names(M).iter().enumerate() {
        cols.push((
            format!("desired_{n}"),
            Column::F64(s.iter().map(|x| x.desired[k]).collect()),
        ));
    }
    for (k, n) in coord_names(M).iter().enumerate() {
        cols.push((
            n.to_string(),
            Column::F64(s.iter().map(|x| x.actual[k]).collect()),
        ));
    }
    cols.push((
        "position_error".into(),
        Column::F64(s.iter().map(|x| x.position_error).collect()),
    ));
    cols.push((
        "orientation_error".into(),
        Column::F64(s.iter().map(|x| x.orientation_error).collect()),
    ));
    for (k, n) in twist_labels(M).iter().enumerate() {
        cols.push((
            format!("actual_{n}"),
            Column::F64(s.iter().map(|x| x.twist[k]).collect()),
        ));
    }
    let legs = robot.legs();
    for (prefix, rates) in [("q", false), ("qdot", true)] {
        for (i, l) in legs.iter().enumerate() {
            for (j, jt) in l.joints.iter().enumerate() {
                let v = s
                    .iter()
                    .map(|x| {
                        let q = if rates { &x.q_dot } else { &x.q };
                        q.get(i).and_then(|q| q.get(j)).copied().unwrap_or(f64::NAN)
                    })
                    .collect();
                cols.push((format!("{prefix}_{}.{}", i + 1, jt.name), Column::F64(v)));
            }
        }
    }
    cols.push((
        "verdict".into(),
        Column::Str(
            s.iter()
                .map(|x| x.verdict.map_or("none", |v| v.as_str()).to_string())
                .collect(),
        ),
    ));
    cols.push((
        "saturated".into(),
        Column::Str(
            s.iter()
                .map(|x| {
                    x.saturated
                        .iter()
                        .map(|&(l, j)| format!("{}.{}", l + 1, legs[l].joints[j].name))
                        .collect::<Vec<_>>()
                        .join(";")
                })
                .collect(),
        ),
    ));
    cols.push((
        "binding_residual".into(),
        Column::F64(s.iter().map(|x| x.residual).collect()),
    ));
    cols.push((
        "uncontrolled".into(),
        Column::I64(s.iter().map(|x| x.uncontrolled as i64).collect()),
    ));
    cols.push((
        "sigma_min".into(),
        Column::F64(s.iter().map(|x| x.sigma_min).collect()),
    ));
    cols.push((
        "task_scale".into(),
        Column::OptF64(s.iter().map(|x| x.task_scale).collect()),
    ));
    cols.push((
        "closure_error".into(),
        Column::F64(s.iter().map(|x| x.closure_error).collect()),
    ));
    Series {
        controller: c,
        columns: cols,
    }
}

/// `Robot.simulate` through the façade's one dispatch point (`Robot::visit`).
pub struct SimVisit<'py> {
    pub py: Python<'py>,
    pub req: SimRequest,
}

impl parafault::robot::ManipulatorVisitor for SimVisit<'_> {
    type Output = PyResult<Simulation>;
    fn visit<const M: usize>(self, robot: &Manipulator<M>) -> Self::Output {
        run(self.py, robot, self.req)
    }
}

/// Runs every controller of `req` on `robot` (GIL released).
pub fn run<const M: usize>(
    py: Python<'_>,
    robot: &Manipulator<M>,
    req: SimRequest,
) -> PyResult<Simulation> {
    let path = build_path::<M>(&req.path, req.duration)?;
    let duration = req.duration.unwrap_or_else(|| path.duration());
    if !(duration.is_finite() && duration > 0.0) {
        return Err(errors::input(format!(
            "duration: {duration} s is not positive"
        )));
    }
    if !(req.dt.is_finite() && req.dt > 0.0) {
        return Err(errors::input(format!("dt: {} s is not positive", req.dt)));
    }
    if req.dt > duration {
        return Err(errors::input(format!(
            "dt: {} s is longer than the run ({duration} s)",
            req.dt
        )));
    }
    if !(req.gain.is_finite() && req.gain >= 0.0) {
        return Err(errors::input(format!(
            "gain: {} must be finite and >= 0",
            req.gain
        )));
    }
    let steps = (duration / req.dt - 1e-9).ceil().max(1.0) as u64;
    if steps > MAX_STEPS {
        return Err(errors::input(format!(
            "dt: {steps} steps is too many; use a larger time step"
        )));
    }
    let outcomes = py.detach(|| {
        let mut out = Vec::new();
        for &c in &req.controllers {
            let opts = SimOptions {
                dt: req.dt,
                duration,
                gain: req.gain,
                controller: c,
                fixed: req.fixed.clone(),
                recovery: robot.recovery_options(),
                max_steps: MAX_STEPS as usize,
                task_weights: req.task_weights.clone(),
            };
            let t = simulate(robot, &path, &req.fail, &opts, &mut |_, _| {})?;
            out.push((c, t));
        }
        Ok::<_, SimError>(out)
    });
    let outcomes = outcomes.map_err(sim_error)?;
    // each run's figures once, for summary.json and for the table
    let figures: Vec<_> = outcomes.iter().map(|(c, t)| (*c, t.summary())).collect();
    let table = parafault_io::report::simulate::table(robot.name(), robot.description(), &figures);
    let summary = parafault_io::simulate::SimulateSummary::from_summaries(
        robot,
        &req.path_text,
        req.dt,
        req.gain,
        outcomes.len() != 1,
        duration,
        &req.fail,
        figures,
    )
    .to_value()
    .and_then(|v| Ok(serde_json::to_string_pretty(&v)? + "\n"))
    .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(Simulation {
        table: table.strip_suffix('\n').unwrap_or(&table).to_string(),
        controllers: outcomes.iter().map(|(c, _)| *c).collect(),
        runs: Box::new(RunsOf {
            robot: robot.clone(),
            path,
            dt: req.dt,
            duration,
            events: req.fail,
            outcomes,
        }),
        summary,
    })
}

fn column<'py>(py: Python<'py>, c: &Column) -> PyResult<Bound<'py, PyAny>> {
    Ok(match c {
        Column::F64(v) => PyArray1::from_slice(py, v).into_any(),
        Column::I64(v) => PyArray1::from_slice(py, v).into_any(),
        Column::Str(v) => PyList::new(py, v)?.into_any(),
        // None -> NaN in the numpy view
        Column::OptF64(v) => {
            PyArray1::from_vec(py, v.iter().map(|x| x.unwrap_or(f64::NAN)).collect()).into_any()
        }
    })
}

#[pymethods]
impl Simulation {
    /// The controllers run, in order (`"none"`, `"paper"`, `"optimal"`).
    #[getter]
    fn controllers(&self) -> Vec<&'static str> {
        self.controllers.iter().map(|c| c.as_str()).collect()
    }

    /// The time series of `controller`: a dict of the columns of timeseries.csv (without
    /// `controller`): `t`, `desired_<coord>`, `<coord>`, `position_error` (m),
    /// `orientation_error` (rad), `actual_<v>` (twist), `q_<leg>.<joint>`,
    /// `qdot_<leg>.<joint>`, `binding_residual`, `uncontrolled`, `sigma_min`,
    /// `task_scale` (NaN where none), `closure_error` as numpy arrays; `verdict` and
    /// `saturated` as lists of str.
    fn series<'py>(&self, py: Python<'py>, controller: &str) -> PyResult<Bound<'py, PyDict>> {
        let c = crate::sim::controller(controller)?;
        let s = self
            .controllers
            .iter()
            .position(|&k| k == c)
            .map(|k| self.runs.series(k))
            .ok_or_else(|| {
                errors::input(format!(
                    "controller: '{controller}' was not run (run: {})",
                    self.controllers().join(", ")
                ))
            })?;
        let d = PyDict::new(py);
        for (name, col) in &s.columns {
            d.set_item(name, column(py, col)?)?;
        }
        Ok(d)
    }

    /// The summary of each controller (`Summary` of the library, as in summary.json).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (&self.summary,))
    }

    /// Every controller's rows as one pyarrow Table with the columns of timeseries.csv
    /// (`controller` first; `task_scale` null where the CSV is empty).
    fn to_arrow<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pa = py.import("pyarrow")?;
        let all: Vec<Series> = (0..self.controllers.len())
            .map(|k| self.runs.series(k))
            .collect();
        let Some(first) = all.first() else {
            return pa.getattr("table")?.call1((PyDict::new(py),));
        };
        let names: Vec<&str> = std::iter::once("controller")
            .chain(first.columns.iter().map(|(n, _)| n.as_str()))
            .collect();
        let arrays = PyList::empty(py);
        let ctrl: Vec<&str> = all
            .iter()
            .flat_map(|s| {
                let n = match s.columns.first() {
                    Some((_, Column::F64(v))) => v.len(),
                    _ => 0,
                };
                std::iter::repeat_n(s.controller.as_str(), n)
            })
            .collect();
        arrays.append(pa.call_method1("array", (ctrl,))?)?;
        for k in 0..first.columns.len() {
            let parts = PyList::empty(py);
            for s in &all {
                let c = &s.columns[k].1;
                let a = match c {
                    Column::OptF64(v) => {
                        let kw = PyDict::new(py);
                        kw.set_item("type", pa.getattr("float64")?.call0()?)?;
                        pa.call_method("array", (v.clone(),), Some(&kw))?
                    }
                    _ => pa.call_method1("array", (column(py, c)?,))?,
                };
                parts.append(a)?;
            }
            arrays.append(pa.call_method1("concat_arrays", (parts,))?)?;
        }
        let kw = PyDict::new(py);
        kw.set_item("names", names)?;
        pa.getattr("Table")?
            .call_method("from_arrays", (arrays,), Some(&kw))
    }

    /// Writes the files of `parafault simulate --out DIR` into directory `dir` (same
    /// bytes for the same run): `timeseries.csv`, `summary.json`, `path.svg`, `path.png`,
    /// `errors.png` and `joints.png`. Whole or not at all: staged in a temporary directory
    /// beside `dir`, which then replaces `dir`. The GIL is released.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| {
            parafault_io::outdir::write_dir(&dir, "dir", |tmp| {
                self.runs
                    .write(tmp, &self.summary)
                    .map_err(WriteError::File)
            })
        })
        .map_err(|e| match e {
            WriteError::Dir(d) => errors::input(d.to_string()),
            WriteError::File(f) => errors::other(f),
        })
    }

    /// The table `parafault simulate` prints for the same run (its standard output but
    /// the closing `wrote DIR` line): per controller the tracking errors, saturated time,
    /// binding residual and verdict spans.
    fn __str__(&self) -> String {
        self.table.clone()
    }

    fn __repr__(&self) -> String {
        format!("Simulation(controllers={:?})", self.controllers())
    }
}
