//! `Robot.map`: the fault-tolerance map of a workspace slice (`parafault::map::Sweep`:
//! at every x-y grid pose, every set of up to k jammed joints of every leg, rank of J_f
//! eq. 7, sigma_min, relative manipulability, verdict eq. 11/14), computed on a rayon
//! pool in batches with the GIL released; Ctrl-C (a pending signal) stops it between
//! batches. The rows come back as the columns of `map.parquet` and the statistics as the
//! object of `summary.json`.
//!
//! Until the shared map pipeline of `parafault-io` exists, the summary object is laid
//! out here with the keys of the CLI's `summary.json` (checked against it in the tests).

use numpy::PyArray1;
use parafault::manipulator::Manipulator;
use parafault::map::accum::{Histogram, MapStats};
use parafault::map::{Axis, Grid, MapOptions, PoseResult, Shard, Sweep};
use parafault::nalgebra::SVector;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{json, Value};

use crate::errors;

/// Cells per axis of the statistics' raster (the CLI's heatmap size).
const RASTER_CELLS: usize = 800;
/// Poses per batch and thread (the CLI's batch size); signals are checked between batches.
const BATCH_PER_THREAD: usize = 8_192;
/// Poses per rayon task.
const CHUNK: usize = 512;

/// What `Robot.map` was asked for, validated.
pub struct MapRequest {
    pub x: Axis,
    pub y: Axis,
    /// Fixed task coordinates (x, y entries unused), m and rad.
    pub fixed: Vec<f64>,
    pub twist: Option<Vec<f64>>,
    pub failures: usize,
    pub threads: usize,
    pub shard: Shard,
    pub limits: bool,
}

/// The columns of `map.parquet` (`valid[k]` false: null; unreachable poses have null
/// measures) and the summary.
#[pyclass(frozen, module = "parafault")]
pub struct MapResult {
    x: Vec<f64>,
    y: Vec<f64>,
    phi: Vec<f64>,
    reachable: Vec<bool>,
    worst_sigma_min: Vec<f64>,
    min_relative_manipulability: Vec<f64>,
    n_full: Vec<i32>,
    single_fault_tolerant: Vec<bool>,
    limited: Option<Limited>,
    summary: String,
}

struct Limited {
    n_full_limited: Vec<i32>,
    n_full_limited_valid: Vec<bool>,
    min_scale: Vec<f64>,
    min_scale_valid: Vec<bool>,
    single_fault_tolerant_limited: Vec<bool>,
}

fn map_err(e: parafault::map::MapError) -> PyErr {
    errors::input(e.to_string())
}

/// `(min, max, n)` of argument `arg`.
pub fn axis(arg: &str, t: (f64, f64, usize)) -> PyResult<Axis> {
    Axis::new(t.0, t.1, t.2).map_err(|e| errors::input(format!("{arg}: {e}")))
}

fn metadata<const M: usize>(robot: &Manipulator<M>, sweep: &Sweep<M>, shard: Shard) -> Value {
    let g = sweep.grid();
    let o = sweep.options();
    let t = &robot.tolerances;
    json!({
        "model": robot.name(),
        "grid": {
            "x": {"min": g.x.min, "max": g.x.max, "n": g.x.n},
            "y": {"min": g.y.min, "max": g.y.max, "n": g.y.n},
            "order": "x fastest: row = iy * nx + ix",
        },
        "fixed_coordinates": o.fixed.iter().copied().collect::<Vec<f64>>(),
        "phi_rad": o.fixed[M - 1],
        "twist": o.twist.map(|v| v.iter().copied().collect::<Vec<f64>>()),
        "verdict_rule": if o.twist.is_none() { "rank J_f = m (every twist)" } else { "V_perp = 0 for the twist (eq. 14-15)" },
        "max_failures": o.max_failures,
        "failure_mode": "jam",
        "sets_per_pose": sweep.sets_per_pose(),
        "limits": o.limits,
        "per_set": false,
        "fast_kernel_legs": (0..robot.legs().len()).filter(|&i| sweep.is_fast(i)).map(|i| i + 1).collect::<Vec<_>>(),
        "tolerances": {"rank_atol": t.rank_atol, "rank_rtol": t.rank_rtol, "zero_atol": t.zero_atol, "zero_rtol": t.zero_rtol},
        "shard": {"index": shard.index, "count": shard.count},
    })
}

fn hist_json(h: &Histogram) -> Value {
    json!({
        "bins": {"lo": h.lo, "hi": h.hi, "count": h.counts.len(), "log10": h.log},
        "counts": h.counts, "under": h.under, "over": h.over,
        "n": h.n, "min": if h.n > 0 { json!(h.min) } else { Value::Null },
        "max": if h.n > 0 { json!(h.max) } else { Value::Null },
        "mean": h.mean(),
    })
}

fn summary(meta: &Value, first: usize, end: usize, s: &MapStats, limits: bool) -> Value {
    let mut v = meta.clone();
    v["poses"] = json!(s.poses);
    v["pose_range"] = json!([first, end]);
    v["reachable"] = json!(s.reachable);
    v["single_fault_tolerant"] = json!(s.single_fault_tolerant);
    v["fraction_single_fault_tolerant"] = json!(s.fault_tolerant_fraction());
    v["single_fault_tolerant_within_limits"] =
        json!(limits.then_some(s.single_fault_tolerant_limited));
    v["fraction_single_fault_tolerant_within_limits"] = json!(if limits {
        (s.reachable > 0).then(|| s.single_fault_tolerant_limited as f64 / s.reachable as f64)
    } else {
        None
    });
    v["distributions"] = json!({
        "worst_sigma_min": hist_json(&s.sigma_min),
        "min_relative_manipulability": hist_json(&s.relative_manipulability),
        "n_full": hist_json(&s.n_full),
    });
    if limits {
        v["distributions"]["n_full_limited"] = hist_json(&s.n_full_limited);
        v["distributions"]["min_scale"] = hist_json(&s.min_scale);
    }
    v
}

/// `Robot.map` through the façade's one dispatch point (`Robot::visit`).
pub struct MapVisit<'py> {
    pub py: Python<'py>,
    pub req: MapRequest,
}

impl parafault::robot::ManipulatorVisitor for MapVisit<'_> {
    type Output = PyResult<MapResult>;
    fn visit<const M: usize>(self, robot: &Manipulator<M>) -> Self::Output {
        run(self.py, robot, self.req)
    }
}

/// Runs the sweep of `req` on `robot`.
pub fn run<const M: usize>(
    py: Python<'_>,
    robot: &Manipulator<M>,
    req: MapRequest,
) -> PyResult<MapResult> {
    let grid = Grid { x: req.x, y: req.y };
    let fixed = SVector::<f64, M>::from_column_slice(&req.fixed);
    let twist = req
        .twist
        .as_deref()
        .map(SVector::<f64, M>::from_column_slice);
    let mut opts = MapOptions::new(twist.unwrap_or_else(SVector::<f64, M>::zeros), fixed);
    opts.twist = twist;
    opts.max_failures = req.failures;
    opts.limits = req.limits;
    let sweep = Sweep::new(robot, grid, opts).map_err(map_err)?;
    let range = req.shard.range(grid.len());
    let n = range.len();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.threads)
        .build()
        .map_err(|e| errors::input(format!("threads: cannot start the threads ({e})")))?;
    let limits = req.limits;
    let mut out = MapResult {
        x: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        phi: Vec::with_capacity(n),
        reachable: Vec::with_capacity(n),
        worst_sigma_min: Vec::with_capacity(n),
        min_relative_manipulability: Vec::with_capacity(n),
        n_full: Vec::with_capacity(n),
        single_fault_tolerant: Vec::with_capacity(n),
        limited: limits.then(|| Limited {
            n_full_limited: Vec::with_capacity(n),
            n_full_limited_valid: Vec::with_capacity(n),
            min_scale: Vec::with_capacity(n),
            min_scale_valid: Vec::with_capacity(n),
            single_fault_tolerant_limited: Vec::with_capacity(n),
        }),
        summary: String::new(),
    };
    let mut stats = MapStats::new(&grid, sweep.sets_per_pose(), RASTER_CELLS);
    let batch = BATCH_PER_THREAD
        .checked_mul(req.threads)
        .ok_or_else(|| errors::input("threads: too many"))?;
    let phi = req.fixed[M - 1];
    let mut res: Vec<PoseResult> = Vec::new();
    let mut s = range.start;
    while s < range.end {
        let k = batch.min(range.end - s);
        res.clear();
        res.resize(k, PoseResult::default());
        py.detach(|| {
            pool.install(|| sweep.par_evaluate_into(s, &mut res, CHUNK))?;
            for (i, r) in res.iter().enumerate() {
                let p = s + i;
                let (ix, iy) = grid.indices(p);
                stats.add(ix, iy, r);
                let (x, y) = grid.point(p);
                out.push(x, y, phi, r);
            }
            Ok::<(), parafault::map::MapError>(())
        })
        .map_err(map_err)?;
        // Ctrl-C: the pending KeyboardInterrupt is raised here, between batches
        py.check_signals()?;
        s += k;
    }
    let meta = metadata(robot, &sweep, req.shard);
    out.summary = summary(&meta, range.start, range.end, &stats, limits).to_string();
    Ok(out)
}

impl MapResult {
    fn push(&mut self, x: f64, y: f64, phi: f64, r: &PoseResult) {
        self.x.push(x);
        self.y.push(y);
        self.phi.push(phi);
        self.reachable.push(r.reachable);
        // unreachable: null measures (the values are placeholders behind the mask)
        self.worst_sigma_min.push(r.worst_sigma_min);
        self.min_relative_manipulability
            .push(r.min_relative_manipulability);
        self.n_full.push(r.n_full as i32);
        self.single_fault_tolerant.push(r.all_single_full);
        if let Some(l) = &mut self.limited {
            let ok = r.n_full_limited.is_some() && r.all_single_full_limited.is_some();
            l.n_full_limited_valid.push(ok);
            l.n_full_limited.push(r.n_full_limited.unwrap_or(0) as i32);
            l.single_fault_tolerant_limited
                .push(r.all_single_full_limited.unwrap_or(false));
            l.min_scale_valid.push(r.min_scale.is_some());
            l.min_scale.push(r.min_scale.unwrap_or(0.0));
        }
    }
}

#[pymethods]
impl MapResult {
    /// Number of rows (poses of the shard).
    fn __len__(&self) -> usize {
        self.x.len()
    }

    /// The columns as numpy arrays: `{name: (values, valid)}` with `valid` a bool array
    /// (False: null, as in map.parquet; the measures of unreachable poses are null).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let all = PyArray1::from_vec(py, vec![true; self.x.len()]);
        let reach = PyArray1::from_slice(py, &self.reachable);
        d.set_item("x", (PyArray1::from_slice(py, &self.x), all.clone()))?;
        d.set_item("y", (PyArray1::from_slice(py, &self.y), all.clone()))?;
        d.set_item("phi", (PyArray1::from_slice(py, &self.phi), all.clone()))?;
        d.set_item("reachable", (reach.clone(), all))?;
        d.set_item(
            "worst_sigma_min",
            (
                PyArray1::from_slice(py, &self.worst_sigma_min),
                reach.clone(),
            ),
        )?;
        d.set_item(
            "min_relative_manipulability",
            (
                PyArray1::from_slice(py, &self.min_relative_manipulability),
                reach.clone(),
            ),
        )?;
        d.set_item(
            "n_full",
            (PyArray1::from_slice(py, &self.n_full), reach.clone()),
        )?;
        d.set_item(
            "single_fault_tolerant",
            (PyArray1::from_slice(py, &self.single_fault_tolerant), reach),
        )?;
        if let Some(l) = &self.limited {
            let v = PyArray1::from_slice(py, &l.n_full_limited_valid);
            d.set_item(
                "n_full_limited",
                (PyArray1::from_slice(py, &l.n_full_limited), v.clone()),
            )?;
            d.set_item(
                "min_scale",
                (
                    PyArray1::from_slice(py, &l.min_scale),
                    PyArray1::from_slice(py, &l.min_scale_valid),
                ),
            )?;
            d.set_item(
                "single_fault_tolerant_limited",
                (
                    PyArray1::from_slice(py, &l.single_fault_tolerant_limited),
                    v,
                ),
            )?;
        }
        Ok(d)
    }

    /// The rows as a pyarrow Table with the columns and types of map.parquet (x, y, phi,
    /// reachable, worst_sigma_min, min_relative_manipulability, n_full (int32),
    /// single_fault_tolerant; with limits n_full_limited, min_scale,
    /// single_fault_tolerant_limited), nulls where the CLI writes none.
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pa = py.import("pyarrow")?;
        let cols = self.columns(py)?;
        let types = [
            ("x", "float64", false),
            ("y", "float64", false),
            ("phi", "float64", false),
            ("reachable", "bool_", false),
            ("worst_sigma_min", "float64", true),
            ("min_relative_manipulability", "float64", true),
            ("n_full", "int32", true),
            ("single_fault_tolerant", "bool_", true),
            ("n_full_limited", "int32", true),
            ("min_scale", "float64", true),
            ("single_fault_tolerant_limited", "bool_", true),
        ];
        let fields = pyo3::types::PyList::empty(py);
        let arrays = pyo3::types::PyList::empty(py);
        for (name, ty, nullable) in types {
            let Some(c) = cols.get_item(name)? else {
                continue;
            };
            let (values, valid): (Bound<'py, PyAny>, Bound<'py, PyAny>) = c.extract()?;
            let t = pa.getattr(ty)?.call0()?;
            let kw = PyDict::new(py);
            kw.set_item("type", &t)?;
            if nullable {
                kw.set_item("mask", valid.call_method0("__invert__")?)?;
            }
            arrays.append(pa.call_method("array", (values,), Some(&kw))?)?;
            fields.append(pa.call_method1("field", (name, t, nullable))?)?;
        }
        let schema = pa.call_method1("schema", (fields,))?;
        let kw = PyDict::new(py);
        kw.set_item("schema", schema)?;
        pa.getattr("Table")?
            .call_method("from_arrays", (arrays,), Some(&kw))
    }

    /// The object of the CLI's summary.json: grid, options, tolerances, counts
    /// (`poses`, `reachable`, `single_fault_tolerant`, fractions) and `distributions`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (&self.summary,))
    }

    fn __repr__(&self) -> String {
        format!("MapResult({} poses)", self.x.len())
    }
}

/// Keeps the parsing of `fix` keys (spatial z, roll, pitch) next to the map.
pub fn fixed_coords(m: usize, phi: f64, fix: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<f64>> {
    if !phi.is_finite() {
        return Err(errors::input(format!("phi: {phi} is not finite")));
    }
    let mut c = vec![0.0; m];
    c[m - 1] = phi;
    let Some(d) = fix else { return Ok(c) };
    if m == 3 && !d.is_empty() {
        return Err(errors::input(
            "fix: only spatial models have other pose coordinates (planar: use phi=)",
        ));
    }
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| errors::input("fix: keys are \"z\", \"roll\", \"pitch\""))?;
        let idx = match key.as_str() {
            "z" => 2,
            "roll" => 3,
            "pitch" => 4,
            other => {
                return Err(errors::input(format!(
                    "fix: unknown coordinate '{other}' (z, roll or pitch; yaw is phi=)"
                )))
            }
        };
        let x: f64 = v
            .extract()
            .map_err(|_| errors::input(format!("fix: '{key}' must be a number")))?;
        if !x.is_finite() {
            return Err(errors::input(format!("fix: '{key}' = {x} is not finite")));
        }
        c[idx] = x;
    }
    Ok(c)
}
