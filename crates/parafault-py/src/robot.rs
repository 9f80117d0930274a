//! `parafault.load`, `parafault.models`, the `Robot` class and its per-pose results
//! (`Configuration`, `Recovery`, `LegRecovery`, `Inspection`).
//!
//! Each method validates its Python arguments into engine values, calls the library's
//! dimension-erased façade `parafault::robot::Robot` (`inverse_kinematics`, `leg_jacobian`
//! eq. 3, `recover` sec. 3.1 eq. 4-16, `inspect` sec. 3.2-3.3) and hands back its report
//! structs: attributes as numpy arrays, `to_dict()` as the reports' serde serialisation,
//! which is the CLI's JSON.

use numpy::{PyArray1, PyArray2};
use parafault::failure::{parse_mode, validate_set, Failure, FailureMode, JointFailure};
use parafault::joint::{Actuation, JointKind, VelocityLimit};
use parafault::manipulator::{Configuration as Config, JointValue};
use parafault::model;
use parafault::platform::ModeFamily;
use parafault::robot::{
    LegRecoveryReport, PlatformReport, RecoverOptions, RecoveryReport, Robot as Facade,
};
use parafault::screw::coords_from_pose;
use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::convert::{self, array1, array2};
use crate::errors;

/// Loads a built-in model by name, or else a model file (TOML) by path.
#[pyfunction]
pub fn load(name_or_path: &str) -> PyResult<Robot> {
    let robot = Facade::load(name_or_path).map_err(errors::robot)?;
    Ok(Robot { robot })
}

/// The built-in models: a list of dicts `{"name", "dimension", "kind", "description"}`.
#[pyfunction]
pub fn models(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let out = PyList::empty(py);
    for (name, text) in model::BUILTINS {
        let m = model::parse(text, &format!("builtin:{name}")).map_err(errors::model)?;
        let d = PyDict::new(py);
        d.set_item("name", *name)?;
        d.set_item("dimension", m.dimension())?;
        d.set_item(
            "kind",
            if m.dimension() == 3 {
                "planar"
            } else {
                "spatial"
            },
        )?;
        d.set_item("description", m.description())?;
        out.append(d)?;
    }
    Ok(out)
}

/// A validated manipulator model (planar m = 3 or spatial m = 6).
#[pyclass(frozen, module = "parafault")]
pub struct Robot {
    pub(crate) robot: Facade,
}

/// Joint values of every leg at one platform pose.
#[pyclass(frozen, module = "parafault")]
pub struct Configuration {
    pub(crate) config: Config,
    dimension: usize,
}

/// Every quantity of sec. 3.1 for one failed leg (the keys of `recover --json`).
#[pyclass(frozen, module = "parafault")]
pub struct LegRecovery {
    r: LegRecoveryReport,
}

/// The result of `Robot.recover`: one `LegRecovery` per failed leg and the platform
/// verdict (the worst). With one failed leg its attributes are also the leg's.
#[pyclass(frozen, module = "parafault")]
pub struct Recovery {
    legs: Vec<Py<LegRecovery>>,
    report: RecoveryReport,
    /// The platform-level analysis after every failure (sec. 2; `recover --json`'s
    /// `platform`).
    platform: PlatformReport,
    /// What `str()` needs besides the reports: the table of `parafault recover`.
    table: RecoverTable,
}

/// The inputs of a recovery that its table prints ([`parafault_io::report::recover`]):
/// kept so that `str()` renders it only when asked.
struct RecoverTable {
    robot: Py<Robot>,
    /// Task coordinates (m, rad).
    pose: Vec<f64>,
    /// The required twist (m/s, rad/s).
    twist: Vec<f64>,
    /// Every failure, legs and joints from 0.
    failures: Vec<Failure>,
    /// The joint velocity limits the recovery ran with.
    limits: Option<Vec<Vec<Option<VelocityLimit>>>>,
}

fn joint_kind(k: JointKind) -> &'static str {
    match k {
        JointKind::Revolute => "R",
        JointKind::Prismatic => "P",
    }
}

fn actuation(a: Actuation) -> &'static str {
    if a.is_active() {
        "active"
    } else {
        "passive"
    }
}

impl Robot {
    fn legs_ref(&self) -> &[parafault::leg::Leg] {
        self.robot.legs()
    }

    /// `joints={"1.d": 0.2}`: values of redundant joints (as the CLI's `--joint`).
    fn fixed(&self, joints: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<JointValue>> {
        let mut out = Vec::new();
        let Some(d) = joints else { return Ok(out) };
        let legs = self.legs_ref();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| errors::input("joints: keys are \"LEG.JOINT\" strings"))?;
            let (leg, joint) = convert::joint_key("joints", legs, &key, None)?;
            let j = &legs[leg].joints[joint];
            if !j.redundant {
                return Err(errors::input(format!(
                    "joints: joint '{}' of leg {} is not redundant: inverse kinematics solves it (mark it `redundant = true` in the model to hold it)",
                    j.name,
                    leg + 1
                )));
            }
            let value: f64 = v.extract().map_err(|_| {
                errors::input(format!("joints: '{key}': a number in {}", j.kind.unit()))
            })?;
            if !value.is_finite() {
                return Err(errors::input(format!(
                    "joints: '{key}': {value} is not finite ({})",
                    j.kind.unit()
                )));
            }
            out.push(JointValue { leg, joint, value });
        }
        Ok(out)
    }

    fn configuration(
        &self,
        pose: &Bound<'_, PyAny>,
        joints: Option<&Bound<'_, PyDict>>,
        degrees: bool,
    ) -> PyResult<Config> {
        Ok(self.pose_configuration(pose, joints, degrees)?.1)
    }

    /// The task coordinates of `pose` (m, rad) and the joint values there.
    pub(crate) fn pose_configuration(
        &self,
        pose: &Bound<'_, PyAny>,
        joints: Option<&Bound<'_, PyDict>>,
        degrees: bool,
    ) -> PyResult<(Vec<f64>, Config)> {
        let m = self.robot.dimension();
        let coords = convert::pose_coords(pose, m, degrees)?;
        let fixed = self.fixed(joints)?;
        let config = self
            .robot
            .inverse_kinematics(&coords, &fixed)
            .map_err(|e| errors::robot_at("pose", e))?;
        Ok((coords, config))
    }

    /// `fail={"1.d": 5.0, "1.beta": "jam", "2.l": "free"}`: every failure with its mode
    /// (`jam`, a number or `"vel:V"`, `free`, `broken`; the platform analysis), and the
    /// jam and velocity failures grouped by leg, legs in order of first mention (sec. 3.1).
    #[allow(clippy::type_complexity)]
    fn failures(
        &self,
        fail: &Bound<'_, PyDict>,
        leg: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(Vec<Failure>, Vec<(usize, Vec<JointFailure>)>)> {
        let legs = self.legs_ref();
        let default_leg = leg.map(|l| convert::leg_arg("leg", legs, l)).transpose()?;
        let mut out: Vec<(usize, Vec<JointFailure>)> = Vec::new();
        let mut all: Vec<Failure> = Vec::new();
        if fail.is_empty() {
            return Err(errors::input(
                "fail: give at least one failed joint, e.g. fail={\"1.d\": 5.0}",
            ));
        }
        for (k, v) in fail.iter() {
            let key: String = k.extract().map_err(|_| {
                errors::input("fail: keys are \"LEG.JOINT\" strings (or \"JOINT\" with leg=)")
            })?;
            let (l, joint) = convert::joint_key("fail", legs, &key, default_leg)?;
            let unit = legs[l].joints[joint].kind.unit();
            let unit = if unit == "rad" { "rad/s" } else { "m/s" };
            let what = format!(
                "the actual velocity in {unit}, or \"jam\", \"vel:V\", \"free\", \"broken\""
            );
            let mode = if v.is_instance_of::<PyString>() {
                let text: String = v.extract()?;
                parse_mode(&text)
                    .map_err(|e| errors::input(format!("fail: '{key}': {e} ({what})")))?
            } else {
                let x: f64 = v
                    .extract()
                    .map_err(|_| errors::input(format!("fail: '{key}': {what}")))?;
                if !x.is_finite() {
                    return Err(errors::input(format!(
                        "fail: '{key}': {x} is not finite ({what})"
                    )));
                }
                FailureMode::Velocity(x)
            };
            all.push(Failure {
                leg: l,
                joint,
                mode,
            });
            let velocity = match mode {
                FailureMode::Jammed => 0.0,
                FailureMode::Velocity(x) => x,
                FailureMode::Scaled(_) => {
                    return Err(errors::input(format!(
                        "fail: '{key}': scale:K needs a commanded velocity: only simulate takes it"
                    )))
                }
                FailureMode::Free | FailureMode::Broken => continue,
            };
            let i = match out.iter().position(|(x, _)| *x == l) {
                Some(i) => i,
                None => {
                    out.push((l, Vec::new()));
                    out.len() - 1
                }
            };
            out[i].1.push(JointFailure { joint, velocity });
        }
        validate_set(legs, &all).map_err(|e| errors::input(format!("fail: {e}")))?;
        Ok((all, out))
    }
}

fn per_joint(
    arg: &str,
    obj: Option<&Bound<'_, PyAny>>,
    fails: &[(usize, Vec<JointFailure>)],
    legs: &[parafault::leg::Leg],
) -> PyResult<Option<Vec<f64>>> {
    let Some(o) = obj else { return Ok(None) };
    let v = convert::vector(arg, o, 0, "one number per joint of the failed leg")?;
    for (l, _) in fails {
        let n = legs[*l].len();
        if v.len() != n {
            return Err(errors::input(format!(
                "{arg}: leg {} has {n} joints, got {} values",
                l + 1,
                v.len()
            )));
        }
    }
    Ok(Some(v))
}

/// `limits=True` (the model's velocity limits) or `{"LEG.JOINT": MAX or (MIN, MAX)}`
/// overriding them (m/s or rad/s), as the CLI's `--limits` / `--limit`.
fn limits(
    legs: &[parafault::leg::Leg],
    obj: &Bound<'_, PyAny>,
    default_leg: Option<usize>,
) -> PyResult<Option<Vec<Vec<Option<VelocityLimit>>>>> {
    let mut out: Vec<Vec<Option<VelocityLimit>>> = legs
        .iter()
        .map(|l| l.joints.iter().map(|j| j.velocity_limit).collect())
        .collect();
    if let Ok(b) = obj.extract::<bool>() {
        return Ok(b.then_some(out));
    }
    let d = obj.cast::<PyDict>().map_err(|_| {
        errors::input(
            "limits: True (the model's velocity limits) or {\"LEG.JOINT\": MAX or (MIN, MAX)}",
        )
    })?;
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| errors::input("limits: keys are \"LEG.JOINT\" strings"))?;
        let (l, joint) = convert::joint_key("limits", legs, &key, default_leg)?;
        let unit = if legs[l].joints[joint].kind.unit() == "rad" {
            "rad/s"
        } else {
            "m/s"
        };
        let lim = if let Ok(m) = v.extract::<f64>() {
            if !(m.is_finite() && m >= 0.0) {
                return Err(errors::input(format!(
                    "limits: '{key}': MAX must be finite and >= 0 (|q_dot| <= MAX, {unit})"
                )));
            }
            VelocityLimit::symmetric(m)
        } else {
            let (min, max): (f64, f64) = v.extract().map_err(|_| {
                errors::input(format!("limits: '{key}': MAX or (MIN, MAX) in {unit}"))
            })?;
            if !(min.is_finite() && max.is_finite()) || min > 0.0 || max < 0.0 {
                return Err(errors::input(format!(
                    "limits: '{key}': the range must contain 0 (MIN <= 0 <= MAX), as in model files"
                )));
            }
            VelocityLimit { min, max }
        };
        out[l][joint] = Some(lim);
    }
    Ok(Some(out))
}

fn row_major(rows: &[Vec<f64>]) -> (usize, usize, Vec<f64>) {
    let n = rows.first().map_or(0, |r| r.len());
    (rows.len(), n, rows.iter().flatten().copied().collect())
}

/// The class of `Robot.statics`'s result: a `dict` (the object of `parafault statics
/// --json`) whose `str()` is the table `parafault statics` prints; it pickles and copies
/// as a plain dict. Defined in Python: under the stable ABI (3.9) a Rust class cannot
/// subclass `dict`.
static STATICS: pyo3::sync::PyOnceLock<Py<pyo3::types::PyType>> = pyo3::sync::PyOnceLock::new();

fn statics_type(py: Python<'_>) -> PyResult<&Bound<'_, pyo3::types::PyType>> {
    STATICS
        .get_or_try_init(py, || {
            let m = PyModule::from_code(
                py,
                c"class Statics(dict):\n    \"\"\"The dict of `parafault statics --json`; str() is the table `parafault statics` prints.\"\"\"\n    __slots__ = ('_table',)\n    def __str__(self):\n        return self._table\n    def __reduce__(self):\n        return (dict, (dict(self),))\nStatics.__module__ = 'parafault'\n",
                c"parafault/_statics.py",
                c"parafault._statics",
            )?;
            Ok(m.getattr("Statics")?.cast_into::<pyo3::types::PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// A report as Python objects: its serde serialisation (the CLI's JSON) read by `json`.
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(x)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The `weights_task=` argument (`--weights-task`): one positive weight per twist
/// component of a model of dimension `m`.
fn task_weights(w: Option<&Bound<'_, PyAny>>, m: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(w) = w else { return Ok(None) };
    let w = convert::vector(
        "weights_task",
        w,
        m,
        "one positive weight per twist component",
    )?;
    if let Some(x) = w.iter().find(|x| x.is_nan() || **x <= 0.0) {
        return Err(errors::input(format!(
            "weights_task: {x} is not positive; weights must be > 0"
        )));
    }
    Ok(Some(w))
}

#[pymethods]
impl Robot {
    /// Model name.
    #[getter]
    fn name(&self) -> &str {
        self.robot.name()
    }

    /// One-line description.
    #[getter]
    fn description(&self) -> &str {
        self.robot.description()
    }

    /// Task dimension m: 3 (planar) or 6 (spatial).
    #[getter]
    fn dimension(&self) -> usize {
        self.robot.dimension()
    }

    /// The legs in model order: list of dicts `{"name", "layout", "joints": [...]}`, each
    /// joint `{"name", "kind" ("R"/"P"), "actuation" ("active"/"passive"), "redundant",
    /// "home", "range" ([min, max] in rad or m, None for an open end), "velocity_limit"
    /// ([min, max] in rad/s or m/s, or None)}`.
    #[getter]
    fn legs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for l in self.legs_ref() {
            let d = PyDict::new(py);
            d.set_item("name", &l.name)?;
            d.set_item("layout", l.layout())?;
            let js = PyList::empty(py);
            for j in &l.joints {
                let jd = PyDict::new(py);
                jd.set_item("name", &j.name)?;
                jd.set_item("kind", joint_kind(j.kind))?;
                jd.set_item("actuation", actuation(j.actuation))?;
                jd.set_item("redundant", j.redundant)?;
                jd.set_item("home", j.home)?;
                jd.set_item("range", (j.min, j.max))?;
                jd.set_item("velocity_limit", j.velocity_limit.map(|v| (v.min, v.max)))?;
                js.append(jd)?;
            }
            d.set_item("joints", js)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The model's home pose as task coordinates (planar `[px, py, phi]`, spatial `[x, y,
    /// z, roll, pitch, yaw]`; m and rad), or None when the model gives none.
    #[getter]
    fn home_pose<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        Some(array1(py, &self.robot.home_pose()?))
    }

    /// Inverse kinematics of every leg at `pose` (task coordinates, radians unless
    /// `degrees=True`); `joints={"1.d": 0.2}` holds redundant joints.
    #[pyo3(signature = (pose, joints=None, *, degrees=false))]
    fn inverse_kinematics(
        &self,
        pose: &Bound<'_, PyAny>,
        joints: Option<&Bound<'_, PyDict>>,
        degrees: bool,
    ) -> PyResult<Configuration> {
        Ok(Configuration {
            config: self.configuration(pose, joints, degrees)?,
            dimension: self.robot.dimension(),
        })
    }

    /// The `m x l` Jacobian of leg `leg` (from 1, or its name) at `pose` (eq. 3): column k
    /// is joint k's unit twist at P in the base frame.
    #[pyo3(signature = (pose, leg, joints=None, *, degrees=false))]
    fn leg_jacobian<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        leg: &Bound<'py, PyAny>,
        joints: Option<&Bound<'py, PyDict>>,
        degrees: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let l = convert::leg_arg("leg", self.legs_ref(), leg)?;
        let config = self.configuration(pose, joints, degrees)?;
        let j = self.robot.leg_jacobian(&config, l).map_err(errors::robot)?;
        // DMatrix is column-major: transpose into rows
        let data: Vec<f64> = j.transpose().as_slice().to_vec();
        array2(py, j.nrows(), j.ncols(), &data)
    }

    /// Sec. 3.1 (eq. 4-16) at `pose` for the required twist `twist` (at P, base frame)
    /// with the failures `fail` (`{"LEG.JOINT": velocity or "jam"}`).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (pose, twist, fail, *, leg=None, weights=None, lambda_=None, limits=None, joints=None, degrees=false, weights_task=None))]
    fn recover(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        twist: &Bound<'_, PyAny>,
        fail: &Bound<'_, PyDict>,
        leg: Option<&Bound<'_, PyAny>>,
        weights: Option<&Bound<'_, PyAny>>,
        lambda_: Option<&Bound<'_, PyAny>>,
        limits: Option<&Bound<'_, PyAny>>,
        joints: Option<&Bound<'_, PyDict>>,
        degrees: bool,
        weights_task: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Recovery> {
        let this = slf.get();
        let m = this.robot.dimension();
        let (coords, config) = this.pose_configuration(pose, joints, degrees)?;
        let v = convert::vector("twist", twist, m, convert::twist_what(m))?;
        let (all_fails, fails) = this.failures(fail, leg)?;
        let task_weights = task_weights(weights_task, m)?;
        let platform = this
            .robot
            .platform(&config, &v, &all_fails, task_weights.as_deref())
            .map_err(errors::robot)?;
        let legs = this.legs_ref();
        let weights = per_joint("weights", weights, &fails, legs)?;
        if let Some(x) = weights.as_ref().and_then(|w| w.iter().find(|x| **x <= 0.0)) {
            return Err(errors::input(format!(
                "weights: {x} is not positive; weights must be > 0"
            )));
        }
        let lambda = per_joint("lambda_", lambda_, &fails, legs)?;
        let default_leg = leg.map(|l| convert::leg_arg("leg", legs, l)).transpose()?;
        let limits = match limits {
            Some(l) => crate::robot::limits(legs, l, default_leg)?,
            None => None,
        };
        if let Some(lims) = &limits {
            for (l, _) in &fails {
                if lims[*l].iter().all(|x| x.is_none()) {
                    return Err(errors::input(format!(
                        "limits: leg {} of model '{}' has no velocity limits; give them as limits={{\"{}.JOINT\": MAX}} (the paper's models have none)",
                        l + 1,
                        this.robot.name(),
                        l + 1
                    )));
                }
            }
        }
        let opts = RecoverOptions {
            weights,
            lambda,
            limits,
        };
        let report = this
            .robot
            .recover(&config, &v, &fails, &opts)
            .map_err(errors::robot)?;
        let legs = report
            .legs
            .iter()
            .map(|r| Py::new(py, LegRecovery { r: r.clone() }))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Recovery {
            legs,
            report,
            platform,
            table: RecoverTable {
                robot: slf.clone().unbind(),
                pose: coords,
                twist: v,
                failures: all_fails,
                limits: opts.limits,
            },
        })
    }

    /// Statics at `pose` (issue 14, `parafault statics --json` as a dict): actuator
    /// efforts for the platform wrench `wrench` (at P, base frame, N and N m; a payload
    /// L is held by W = -L) with the static failures `fail` (`{"LEG.JOINT": "free" |
    /// "effort:T" | "jam" | "broken"}`), effort limits `effort_limits`
    /// (`{"LEG.JOINT": MAX or (MIN, MAX)}`, overriding the model's) and actuator
    /// `weights` (one per actuator, > 0). `wrench_box` (one half-width >= 0 per wrench
    /// component, N and N m) adds `wrench_set`: whether the whole set `wrench + [-B, B]`
    /// is held, as `statics --wrench-box`.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (pose, wrench, fail=None, *, effort_limits=None, weights=None, joints=None, degrees=false, wrench_box=None))]
    fn statics<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        wrench: &Bound<'py, PyAny>,
        fail: Option<&Bound<'py, PyDict>>,
        effort_limits: Option<&Bound<'py, PyDict>>,
        weights: Option<&Bound<'py, PyAny>>,
        joints: Option<&Bound<'py, PyDict>>,
        degrees: bool,
        wrench_box: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use parafault::statics::StaticsOptions;
        let wbox = wrench_box
            .map(|b| box_arg(b, self.robot.dimension()))
            .transpose()?;
        let m = self.robot.dimension();
        let (coords, config) = self.pose_configuration(pose, joints, degrees)?;
        let what = if m == 3 {
            "[fx, fy, mz] in N, N, N m"
        } else {
            "[fx, fy, fz, nx, ny, nz] in N and N m"
        };
        let w = convert::vector("wrench", wrench, m, what)?;
        let legs = self.legs_ref();
        let fails = static_failures("fail", legs, fail)?;
        let mut limits = Vec::new();
        if let Some(l) = effort_limits {
            for (k, v) in l.iter() {
                let key: String = k
                    .extract()
                    .map_err(|_| errors::input("effort_limits: keys are \"LEG.JOINT\" strings"))?;
                let (leg, joint) = convert::joint_key("effort_limits", legs, &key, None)?;
                let lim = if let Ok(x) = v.extract::<f64>() {
                    if x.is_nan() || x < 0.0 {
                        return Err(errors::input(format!(
                            "effort_limits: '{key}': MAX must be >= 0"
                        )));
                    }
                    parafault::joint::EffortLimit::symmetric(x)
                } else {
                    let (a, b): (f64, f64) = v.extract().map_err(|_| {
                        errors::input(format!("effort_limits: '{key}': MAX or (MIN, MAX)"))
                    })?;
                    parafault::joint::EffortLimit { min: a, max: b }
                };
                limits.push((leg, joint, lim));
            }
        }
        let weights = match weights {
            None => None,
            Some(wt) => {
                let n: usize = legs
                    .iter()
                    .map(|l| l.joints.iter().filter(|j| j.actuation.is_active()).count())
                    .sum();
                Some(convert::vector(
                    "weights",
                    wt,
                    n,
                    "one weight per actuator",
                )?)
            }
        };
        let opts = StaticsOptions {
            weights,
            limits,
            model_limits: true,
        };
        let r = self
            .robot
            .statics_set(&config, &w, wbox.as_deref(), &fails, &opts)
            .map_err(errors::robot)?;
        let table = parafault_io::report::statics::table(&self.robot, &coords, &w, &fails, &r);
        let d = statics_type(py)?.call1((to_py(py, &r)?,))?;
        d.setattr(
            "_table",
            table.strip_suffix('\n').unwrap_or(&table).to_string(),
        )?;
        Ok(d)
    }

    /// Sec. 3.2-3.3 at `pose`: every leg's singular values, rank, condition and (with
    /// `twist`) V_perp, the measures of every failure set of up to `failures` joints, the
    /// stacked constraints of note 4 and the eq. 1 Jacobian (`inspect --json`); `modes`
    /// (`"jam"`, `"free"`, `"broken"`, a sequence or a comma-separated string) are the
    /// failure modes of the platform-level survey, as `inspect --modes` (sec. 2).
    /// `wrench` (N, N m at P, base frame) adds the single-actuator-failure survey in
    /// statics under `wrench_survey`, as `inspect --wrench`.
    /// `wrench_box` (half-widths >= 0, with `wrench`): the survey asks whether the whole
    /// set `wrench + [-B, B]` is held, as `inspect --wrench-box`.
    #[pyo3(signature = (pose, twist=None, failures=2, *, modes=None, wrench=None, joints=None, degrees=false, wrench_box=None))]
    #[allow(clippy::too_many_arguments)]
    fn inspect(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        twist: Option<&Bound<'_, PyAny>>,
        failures: usize,
        modes: Option<&Bound<'_, PyAny>>,
        wrench: Option<&Bound<'_, PyAny>>,
        joints: Option<&Bound<'_, PyDict>>,
        degrees: bool,
        wrench_box: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<crate::inspect::Inspection> {
        let this = slf.get();
        let modes = match modes {
            Some(obj) => survey_modes(obj)?,
            None => vec![ModeFamily::Jam],
        };
        let m = this.robot.dimension();
        let (coords, config) = this.pose_configuration(pose, joints, degrees)?;
        let v = twist
            .map(|t| convert::vector("twist", t, m, convert::twist_what(m)))
            .transpose()?;
        let max_l = this.legs_ref().iter().map(|l| l.len()).max().unwrap_or(0);
        if failures > max_l {
            return Err(errors::input(format!(
                "failures: {failures} is more joints than a leg has (at most {max_l})"
            )));
        }
        let report = this
            .robot
            .inspect_modes(&config, v.as_deref(), failures, &modes)
            .map_err(errors::robot)?;
        let survey = match wrench {
            Some(obj) => {
                let what = if m == 3 {
                    "fx, fy, mz in N, N, N m"
                } else {
                    "fx, fy, fz, nx, ny, nz in N and N m"
                };
                let w = convert::vector("wrench", obj, m, what)?;
                let o = parafault::statics::StaticsOptions::default();
                let r = match wrench_box {
                    None => this.robot.wrench_survey(&config, &w, &o),
                    Some(b) => {
                        let b = box_arg(b, m)?;
                        this.robot.wrench_survey_set(&config, &w, &b, &o)
                    }
                };
                Some(r.map_err(errors::robot)?)
            }
            None if wrench_box.is_some() => {
                return Err(errors::input("wrench_box: only with wrench="))
            }
            None => None,
        };
        crate::inspect::Inspection::new(
            py,
            crate::inspect::InspectTable {
                robot: slf.clone().unbind(),
                pose: coords,
                twist: v,
                failures,
                report,
                survey,
            },
        )
    }

    /// The fault-tolerance map of the x-y slice `x` x `y` (each `(min, max, n)`, m) at
    /// orientation `phi` (rad; spatial: yaw, with `fix={"z", "roll", "pitch"}`), or of the
    /// N-D grid `grid` (instead of x, y, phi, fix: the text of `parafault map --grid`, e.g.
    /// "x=-0.1:0.1:5,z=0.9:1.1:3,yaw=-10:10:3", or a dict such as
    /// `{"x": (-0.1, 0.1, 5), "z": 1.0}`; m and degrees as on the CLI, the first axis
    /// fastest), for the required `twist` (None: a set counts as recoverable when J_f
    /// keeps rank m, i.e. for every twist), failure sets of up to `failures` jammed joints
    /// per leg, and the platform-level columns of `modes` (e.g. `("jam", "free")`, as
    /// `--modes`). Runs on `threads` threads (default: all cores) with the GIL released;
    /// `shard=(i, n)` computes part i of n (from 1), as `parafault map --shard I/N`.
    /// `per_set=True` also keeps the rows of `sets.csv` (`--per-set`, for `write`).
    /// A map of more than 10^8 poses, or whose files would take more than 8 GB, raises
    /// `InputError` unless `force=True` (`--force`), before anything is allocated.
    /// `wrench`: the wrench-feasible workspace, as `--wrench` (W at P in the base frame,
    /// N and N m: columns `wrench_feasible`, `wrench_scale`, with `modes`
    /// `n_full_wrench_<mode>`, `tolerant_wrench_<mode>`); `wrench_fail`: the static
    /// failures in force for it, `{"LEG.JOINT": "MODE"}` as `statics(fail=)` (as
    /// `--wrench-fail`; not with `modes`).
    #[allow(clippy::too_many_arguments)]
    /// `wrench_box` (half-widths >= 0, with `wrench`): `wrench_feasible` then means the
    /// whole set `wrench + [-B, B]` is held, as `--wrench-box`.
    #[pyo3(signature = (x=None, y=None, phi=0.0, twist=None, failures=2, threads=None, shard=None, *, limits=false, fix=None, degrees=false, grid=None, modes=None, per_set=false, force=false, wrench=None, wrench_fail=None, wrench_box=None))]
    fn map(
        &self,
        py: Python<'_>,
        x: Option<(f64, f64, usize)>,
        y: Option<(f64, f64, usize)>,
        phi: f64,
        twist: Option<&Bound<'_, PyAny>>,
        failures: usize,
        threads: Option<usize>,
        shard: Option<(usize, usize)>,
        limits: bool,
        fix: Option<&Bound<'_, PyDict>>,
        degrees: bool,
        grid: Option<&Bound<'_, PyAny>>,
        modes: Option<&Bound<'_, PyAny>>,
        per_set: bool,
        force: bool,
        wrench: Option<&Bound<'_, PyAny>>,
        wrench_fail: Option<&Bound<'_, PyDict>>,
        wrench_box: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<crate::map::MapResult> {
        let m = self.robot.dimension();
        let what = if grid.is_some() { "grid" } else { "x, y" };
        let (grid, fixed) = match (grid, x, y) {
            (Some(g), None, None) => {
                if fix.is_some() || phi != 0.0 {
                    return Err(errors::input(
                        "grid: give every coordinate in grid=, not also phi= or fix=",
                    ));
                }
                crate::map::grid_arg(m, g)?
            }
            (Some(_), _, _) => {
                return Err(errors::input(
                    "grid: give every coordinate in grid=, not also x= or y=",
                ))
            }
            (None, Some(x), Some(y)) => {
                let x = crate::map::axis("x", x)?;
                let y = crate::map::axis("y", y)?;
                let mut fixed = crate::map::fixed_coords(m, phi, fix)?;
                if degrees {
                    for (i, c) in fixed.iter_mut().enumerate() {
                        if i >= 3 || i == m - 1 {
                            *c = c.to_radians();
                        }
                    }
                }
                (parafault::map::Grid { x, y }.into(), fixed)
            }
            (None, _, _) => {
                return Err(errors::input(
                    "x, y: both are needed (or grid=\"NAME=MIN:MAX:N,...\")",
                ))
            }
        };
        let modes = crate::map::modes_arg(modes)?;
        let wrench = match wrench {
            Some(w) => {
                let what = if m == 3 {
                    "[fx, fy, mz] in N, N, N m"
                } else {
                    "[fx, fy, fz, nx, ny, nz] in N and N m"
                };
                let w = convert::vector("wrench", w, m, what)?;
                let fails = static_failures("wrench_fail", self.legs_ref(), wrench_fail)?;
                if !fails.is_empty() && !modes.is_empty() {
                    return Err(errors::input(
                        "wrench_fail: not with modes (the single failures of modes are those of the intact manipulator)",
                    ));
                }
                let b = wrench_box.map(|b| box_arg(b, m)).transpose()?;
                Some((w, fails, b))
            }
            None if wrench_fail.is_some_and(|d| !d.is_empty()) => {
                return Err(errors::input("wrench_fail: only with wrench="))
            }
            None if wrench_box.is_some() => {
                return Err(errors::input("wrench_box: only with wrench="))
            }
            None => None,
        };
        let twist = twist
            .map(|t| convert::vector("twist", t, m, convert::twist_what(m)))
            .transpose()?;
        if limits && twist.is_none() {
            return Err(errors::input(
                "limits: needs twist=: the recovery within limits scales a required twist",
            ));
        }
        if failures == 0 {
            return Err(errors::input("failures: must be at least 1"));
        }
        let threads = match threads {
            Some(0) => return Err(errors::input("threads: must be at least 1")),
            Some(t) => t,
            None => std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
        };
        let shard = match shard {
            Some((i, n)) => parafault::map::Shard::new(i, n).map_err(|_| {
                errors::input(format!(
                    "shard: expected (i, n) with 1 <= i <= n, got ({i}, {n})"
                ))
            })?,
            None => parafault::map::Shard::whole(),
        };
        let req = crate::map::MapRequest {
            grid,
            fixed,
            twist,
            failures,
            threads,
            shard,
            limits,
            modes,
            wrench,
            per_set,
            force,
            what,
        };
        self.robot.visit(crate::map::MapVisit { py, req })
    }

    /// Follows `path` over time with joint failures `fail` (`{"LEG.JOINT": "MODE@T"}`,
    /// MODE one of jam, vel:V, scale:K, free; or MODE alone with `fail_at=T`), once per
    /// controller ("none", "paper", "optimal"), with a 4th-order Runge-Kutta step `dt`
    /// (s) over `duration` (s) and closed-loop gain `gain` (1/s). The GIL is released.
    #[allow(clippy::too_many_arguments)]
    /// `weights_task` (one positive weight per twist component, `--weights-task`): the
    /// controllers drive every leg for the achievable twist V* minimising
    /// sum W_k (V*_k - V_c,k)^2 after a failure.
    #[pyo3(signature = (path, duration=None, dt=0.01, fail=None, controllers=None, *, fail_at=None, gain=0.0, joints=None, degrees=false, weights_task=None))]
    fn simulate(
        &self,
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        duration: Option<f64>,
        dt: f64,
        fail: Option<&Bound<'_, PyDict>>,
        controllers: Option<&Bound<'_, PyAny>>,
        fail_at: Option<f64>,
        gain: f64,
        joints: Option<&Bound<'_, PyDict>>,
        degrees: bool,
        weights_task: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<crate::sim::Simulation> {
        let m = self.robot.dimension();
        let task_weights = task_weights(weights_task, m)?;
        let (spec, text) = crate::sim::path_spec(m, path, degrees)?;
        let names: Vec<String> = match controllers {
            None => vec!["none".into(), "paper".into()],
            Some(c) if c.is_instance_of::<PyString>() => vec![c.extract()?],
            Some(c) => c.extract().map_err(|_| {
                errors::input("controllers: a sequence of \"none\", \"paper\", \"optimal\"")
            })?,
        };
        if names.is_empty() {
            return Err(errors::input("controllers: give at least one controller"));
        }
        let mut cs = Vec::with_capacity(names.len());
        for n in &names {
            let c = crate::sim::controller(n)?;
            if cs.contains(&c) {
                return Err(errors::input(format!("controllers: '{n}' is given twice")));
            }
            cs.push(c);
        }
        let req = crate::sim::SimRequest {
            task_weights,
            path: spec,
            path_text: text,
            duration,
            dt,
            gain,
            controllers: cs,
            fixed: self.fixed(joints)?,
            fail: crate::sim::events(self.legs_ref(), fail, fail_at)?,
        };
        self.robot.visit(crate::sim::SimVisit { py, req })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot('{}', dimension={}, legs={})",
            self.robot.name(),
            self.robot.dimension(),
            self.robot.legs().len()
        )
    }
}

#[pymethods]
impl Configuration {
    /// The platform pose as task coordinates (m and rad).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.coords())
    }

    /// Joint values of each leg (rad and m; revolute angles in (-pi, pi]), one array per leg.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray1<f64>>> {
        self.config
            .q
            .iter()
            .map(|q| array1(py, q.as_slice()))
            .collect()
    }

    fn __len__(&self) -> usize {
        self.config.q.len()
    }

    /// Joint values of leg `leg` (from 1).
    fn __getitem__<'py>(&self, py: Python<'py>, leg: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if leg == 0 || leg > self.config.q.len() {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "leg {leg} does not exist (legs are numbered 1 to {})",
                self.config.q.len()
            )));
        }
        Ok(array1(py, self.config.q[leg - 1].as_slice()))
    }

    /// `{"pose": [...], "q": [[...] per leg]}`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("pose", self.coords())?;
        let q: Vec<Vec<f64>> = self
            .config
            .q
            .iter()
            .map(|q| q.as_slice().to_vec())
            .collect();
        d.set_item("q", q)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Configuration(q={:?})",
            self.config
                .q
                .iter()
                .map(|q| q.as_slice().to_vec())
                .collect::<Vec<_>>()
        )
    }
}

impl Configuration {
    fn coords(&self) -> Vec<f64> {
        match self.dimension {
            3 => coords_from_pose::<3>(&self.config.pose).as_slice().to_vec(),
            _ => coords_from_pose::<6>(&self.config.pose).as_slice().to_vec(),
        }
    }
}

#[pymethods]
impl LegRecovery {
    /// Leg number, from 1.
    #[getter]
    fn leg(&self) -> usize {
        self.r.leg
    }
    /// Joint values of the leg (rad and m).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.q)
    }
    /// The leg Jacobian J (eq. 3), m x l.
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (m, n, data) = row_major(&self.r.jacobian);
        array2(py, m, n, &data)
    }
    /// Required joint velocities (eq. 24).
    #[getter]
    fn q_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.q_dot)
    }
    /// Joint velocities after the failure (eq. 4).
    #[getter]
    fn q_dot_f<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.q_dot_f)
    }
    /// Twist after the failure V_f = J q_dot_f (eq. 4).
    #[getter]
    fn v_f<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.v_f)
    }
    /// Lost twist dV_f = V - V_f (eq. 5).
    #[getter]
    fn dv_f<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.dv_f)
    }
    /// V_perp = (I - J_f J_f^#) V (eq. 14).
    #[getter]
    fn v_perp<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.v_perp)
    }
    /// "full" or "partial" (from dV_r, eq. 8, 11).
    #[getter]
    fn verdict(&self) -> &'static str {
        self.r.verdict.as_str()
    }
    /// Per twist component: fully recovered.
    #[getter]
    fn recoverable(&self) -> Vec<bool> {
        self.r.recoverable.clone()
    }
    /// Correctional joint velocities (eq. 9, 13).
    #[getter]
    fn dq_corr<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.dq_corr)
    }
    /// Recovered joint velocities q_dot_f + dq_corr (eq. 30).
    #[getter]
    fn q_dot_r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.q_dot_r)
    }
    /// Recovered twist V_r = J q_dot_r (eq. 6).
    #[getter]
    fn v_r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.v_r)
    }
    /// Remaining error dV_r = V - V_r (eq. 8, 11).
    #[getter]
    fn dv_r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.dv_r)
    }
    /// Eq. 16 as printed: the recoverable part of the lost twist.
    #[getter]
    fn dv_f_held<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.r.dv_f_held)
    }
    /// Rank of J_f (eq. 7).
    #[getter]
    fn rank_f(&self) -> usize {
        self.r.rank_f
    }
    /// Spatial legs with U/S joints: `{"groups": [{"joints", "measure", "singular"}],
    /// "leg_sigma_min"}`; None otherwise.
    #[getter]
    fn joint_parameter_singularity<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.r
            .joint_parameter_singularity
            .as_ref()
            .map(|g| to_py(py, g))
            .transpose()
    }
    /// With `limits`: `{"paper": {...}, "optimal": {...}, "differ"}`, the recoveries
    /// within the joint velocity limits (sec. 3.1.3: `q_dot`, `dq_corr`, `v`, `dv`,
    /// `saturated` (joints from 1), `scale`, `method`, `verdict`); None otherwise.
    #[getter]
    fn limited<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.r.limited.as_ref().map(|g| to_py(py, g)).transpose()
    }

    /// The object of `parafault recover --json` for this leg (lists, not arrays).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.r)
    }

    fn __repr__(&self) -> String {
        // three decimals, as the paper's Table 1 (the attributes hold full precision)
        let f = |v: &[f64]| parafault_io::report::cells::num_list(v);
        format!(
            "LegRecovery(leg={}, verdict='{}', v_f=[{}], dq_corr=[{}])",
            self.r.leg,
            self.r.verdict.as_str(),
            f(&self.r.v_f),
            f(&self.r.dq_corr)
        )
    }
}

#[pymethods]
impl Recovery {
    /// "full" when every failed leg recovers the twist, else "partial".
    #[getter]
    fn verdict(&self) -> &'static str {
        self.report.verdict.as_str()
    }

    /// One `LegRecovery` per failed leg, in order of first mention in `fail`.
    #[getter]
    fn legs(&self, py: Python<'_>) -> Vec<Py<LegRecovery>> {
        self.legs.iter().map(|l| l.clone_ref(py)).collect()
    }

    /// With one failed leg: that leg's attribute (`q_dot`, `v_f`, `dq_corr`, ...).
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.legs.as_slice() {
            [one] => one.bind(py).getattr(name),
            _ => Err(PyAttributeError::new_err(format!(
                "Recovery has no attribute '{name}' (failures on {} legs: use .legs[i].{name})",
                self.legs.len()
            ))),
        }
    }

    /// The platform-level analysis after every failure (sec. 2, note 4): the `platform`
    /// object of `parafault recover --json` (`verdict`, `controlled`,
    /// `controlled_before_failure`, `constraint_rank`, `uncontrolled_directions`, `v`,
    /// `dv`, `recoverable`, `legs` [{`leg`, `q_dot`}], `lost_legs`, `redundancy`, ...).
    #[getter]
    fn platform<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.platform)
    }

    /// The object of `parafault recover --json`: the leg's object with one failed leg,
    /// `{"verdict", "legs": [...]}` with several, `{"legs": []}` with only free or broken
    /// joints; each with the key `platform`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = match self.report.legs.as_slice() {
            [one] => to_py(py, one)?,
            [] => {
                let d = PyDict::new(py);
                d.set_item("legs", PyList::empty(py))?;
                d.into_any()
            }
            _ => to_py(py, &self.report)?,
        };
        d.set_item("platform", to_py(py, &self.platform)?)?;
        Ok(d)
    }

    /// The table of `parafault recover` for the same inputs (its standard output without
    /// the last newline): every leg laid out like the paper's Table 1, then the
    /// platform section.
    fn __str__(&self, py: Python<'_>) -> String {
        let t = &self.table;
        let text = parafault_io::report::recover::table(
            &t.robot.bind(py).get().robot,
            &t.pose,
            &t.twist,
            &t.failures,
            t.limits.as_deref(),
            &self.report,
            &self.platform,
        );
        text.strip_suffix('\n').unwrap_or(&text).to_string()
    }

    fn __repr__(&self) -> String {
        let legs: Vec<String> = self.legs.iter().map(|l| l.get().__repr__()).collect();
        format!(
            "Recovery(verdict='{}', legs=[{}])",
            self.report.verdict.as_str(),
            legs.join(", ")
        )
    }
}

/// The `modes=` of `Robot.inspect`: a sequence of `"jam"`, `"free"`, `"broken"` or one
/// comma-separated string, none twice (the CLI's `--modes`).
fn survey_modes(obj: &Bound<'_, PyAny>) -> PyResult<Vec<ModeFamily>> {
    let texts: Vec<String> = if let Ok(s) = obj.extract::<String>() {
        s.split(',').map(str::to_string).collect()
    } else {
        obj.extract().map_err(|_| {
            errors::input("modes: expected a sequence of \"jam\", \"free\", \"broken\"")
        })?
    };
    if texts.is_empty() {
        return Err(errors::input(
            "modes: give at least one of jam, free, broken",
        ));
    }
    let mut out = Vec::new();
    for t in &texts {
        let m = ModeFamily::parse(t).map_err(|_| {
            errors::input(format!(
                "modes: '{}' is not a failure mode of the survey (jam, free, broken)",
                t.trim()
            ))
        })?;
        if out.contains(&m) {
            return Err(errors::input(format!(
                "modes: '{}' is given twice",
                m.as_str()
            )));
        }
        out.push(m);
    }
    Ok(out)
}

/// `wrench_box`: one half-width `b_k >= 0` per wrench component (N, N m).
fn box_arg(b: &Bound<'_, PyAny>, m: usize) -> PyResult<Vec<f64>> {
    let what = if m == 3 {
        "[bx, by, bmz] >= 0 in N, N, N m"
    } else {
        "[bx, by, bz, bnx, bny, bnz] >= 0 in N and N m"
    };
    let v = convert::vector("wrench_box", b, m, what)?;
    if let Some(x) = v.iter().find(|x| **x < 0.0) {
        return Err(errors::input(format!(
            "wrench_box: {x} is negative (expected half-widths {what})"
        )));
    }
    Ok(v)
}

/// The static failures of argument `arg`, `{"LEG.JOINT": "MODE"}` (MODE `free`,
/// `effort:T`, `jam` or `broken`; the joint reference as every other argument), none
/// without it.
fn static_failures(
    arg: &str,
    legs: &[parafault::leg::Leg],
    fail: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<parafault::statics::StaticFailure>> {
    use parafault::statics::{StaticFailure, StaticMode};
    let mut fails = Vec::new();
    if let Some(f) = fail {
        for (k, v) in f.iter() {
            let key: String = k
                .extract()
                .map_err(|_| errors::input(format!("{arg}: keys are \"LEG.JOINT\" strings")))?;
            let (leg, joint) = convert::joint_key(arg, legs, &key, None)?;
            let text: String = v.extract().map_err(|_| {
                errors::input(format!(
                    "{arg}: '{key}': give \"free\", \"effort:T\", \"jam\" or \"broken\""
                ))
            })?;
            let mode = StaticMode::parse(&text)
                .map_err(|e| errors::input(format!("{arg}: '{key}': {e}")))?;
            fails.push(StaticFailure { leg, joint, mode });
        }
    }
    Ok(fails)
}
