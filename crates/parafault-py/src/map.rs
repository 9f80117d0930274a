//! `Robot.map`: the fault-tolerance map of a workspace slice (`parafault::map::Sweep`:
//! at every x-y grid pose, every set of up to k jammed joints of every leg, rank of J_f
//! eq. 7, sigma_min, relative manipulability, verdict eq. 11/14), computed on a rayon
//! pool in batches with the GIL released; Ctrl-C (a pending signal) stops it between
//! batches. The rows come back as the columns of `map.parquet` and the statistics as the
//! object of `summary.json`. The pipeline (`parafault_io::map::run`), the summary
//! (`parafault_io::map::summary`) and the files of `MapResult.write`, the PNG plots of
//! `parafault_io::plot` included, are the CLI's.

use std::path::{Path, PathBuf};

use numpy::PyArray1;
use parafault::manipulator::Manipulator;
use parafault::map::accum::MapStats;
use parafault::map::{Axis, GridSpec, MapOptions, MapWrench, PoseGrid, PoseResult, Shard, Sweep};
use parafault::nalgebra::SVector;
use parafault::platform::ModeFamily;
use parafault_io::map::{
    has_zrp, metadata, summary, summary_text, MapMeta, MapSink, ModeColumn, Row, SetsWriter,
    WrenchColumns, Writers,
};
use parafault_io::store::RowStore;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors;

/// `wrench=`, its `wrench_fail=` failures and its `wrench_box=` half-widths (N, N m).
pub type WrenchArg = (
    Vec<f64>,
    Vec<parafault::statics::StaticFailure>,
    Option<Vec<f64>>,
);

/// What `Robot.map` was asked for, validated.
pub struct MapRequest {
    /// The pose grid (x-y or N-D).
    pub grid: PoseGrid,
    /// Fixed task coordinates (x, y entries unused), m and rad.
    pub fixed: Vec<f64>,
    pub twist: Option<Vec<f64>>,
    pub failures: usize,
    pub threads: usize,
    pub shard: Shard,
    pub limits: bool,
    /// The platform-level failure modes of the `--modes` columns.
    pub modes: Vec<ModeFamily>,
    /// The `--wrench` (W at P, base frame, N and N m) and its `--wrench-fail` failures.
    /// With its `--wrench-box` half-widths (N, N m), if any.
    pub wrench: Option<WrenchArg>,
    /// Whether the per-set rows of `sets.csv` are kept (`--per-set`).
    pub per_set: bool,
    /// Whether a map past the limits of `parafault_io::size` runs (`--force`).
    pub force: bool,
    /// The argument that gave the grid, for messages (`grid`, `x, y`).
    pub what: &'static str,
}

/// The rows of a map (the columns of `map.parquet` on demand; `valid[k]` false: null,
/// unreachable poses have null measures), its metadata and its summary.
#[pyclass(frozen, module = "parafault")]
pub struct MapResult {
    /// The rows, 24 bytes a pose without limits, modes or wrench (`Vec<Row>` would take
    /// 204: README.md, "Python", "Overhead").
    rows: RowStore,
    meta: MapMeta,
    range: std::ops::Range<usize>,
    summary: String,
    /// The text of `sets.csv` (`per_set=True`).
    sets: Option<Vec<u8>>,
}

fn map_err(e: parafault::map::MapError) -> PyErr {
    errors::input(e.to_string())
}

/// `(min, max, n)` of argument `arg`.
pub fn axis(arg: &str, t: (f64, f64, usize)) -> PyResult<Axis> {
    Axis::new(t.0, t.1, t.2).map_err(|e| errors::input(format!("{arg}: {e}")))
}

/// The sink of the pipeline: keeps the rows and the statistics (no CSV text), and with
/// `per_set` the text of sets.csv.
struct Collect {
    rows: RowStore,
    stats: MapStats,
    /// Per `modes` mode: its tallies, as the CLI's writers keep them.
    modes: Vec<ModeColumn>,
    /// With a wrench: its tallies.
    wrench: Option<WrenchColumns>,
    sets: Option<SetsWriter<Vec<u8>>>,
}

impl<const M: usize> MapSink<M> for Collect {
    fn append(
        &mut self,
        sweep: &Sweep<M>,
        start: usize,
        rows: &[Row],
        _: &[u8],
    ) -> parafault_io::Result<()> {
        if let Some(sw) = self.sets.as_mut() {
            for p in start..start + rows.len() {
                sw.write(sweep, p)?;
            }
        }
        // the statistics of the run of consecutive poses, as the CLI's writers
        let mut at = self.rows.grid().cursor(start);
        self.stats
            .add_run(self.rows.grid(), &mut at, rows.iter().map(|row| &row.r));
        for row in rows {
            for (j, mc) in self.modes.iter_mut().enumerate() {
                mc.add(
                    row.r
                        .modes
                        .get(j)
                        .copied()
                        .flatten()
                        .filter(|_| row.r.reachable),
                );
            }
            if let Some(w) = self.wrench.as_mut() {
                w.add(&row.r);
            }
        }
        self.rows.extend(rows);
        Ok(())
    }

    fn wants_text(&self) -> bool {
        false
    }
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
    let grid = req.grid;
    let fixed = SVector::<f64, M>::from_column_slice(&req.fixed);
    let twist = req
        .twist
        .as_deref()
        .map(SVector::<f64, M>::from_column_slice);
    let mut opts = MapOptions::new(twist.unwrap_or_else(SVector::<f64, M>::zeros), fixed);
    opts.twist = twist;
    opts.max_failures = req.failures;
    opts.limits = req.limits;
    opts.modes = req.modes;
    opts.wrench = req.wrench.map(|(w, failures, b)| MapWrench {
        wrench: SVector::<f64, M>::from_column_slice(&w),
        failures,
        wrench_box: b.map(|b| SVector::<f64, M>::from_column_slice(&b)),
    });
    let range = req.shard.range(grid.len());
    let sweep = Sweep::new(robot, grid.clone(), opts).map_err(map_err)?;
    // the limits of `parafault map` (--force), before the rows are allocated
    if !req.force {
        parafault_io::size::check_size(range.len(), sweep.sets_per_pose(), req.per_set)
            .map_err(|e| errors::input(e.message(req.what, "force=True")))?;
    }
    let meta = metadata(robot, &sweep, req.shard, req.per_set);
    let sets = if req.per_set {
        Some(SetsWriter::to(Vec::new(), robot.legs()).map_err(io_err)?)
    } else {
        None
    };
    let mut sink = Collect {
        rows: RowStore::new(grid.clone(), &req.fixed, range.start, range.len()),
        stats: MapStats::with_axes(
            &grid,
            &grid.plane(&[]),
            sweep.sets_per_pose(),
            parafault_io::map::RASTER_CELLS,
        ),
        modes: meta.modes.0.iter().map(ModeColumn::new).collect(),
        wrench: meta
            .wrench
            .as_ref()
            .map(|w| WrenchColumns::new(w, &meta.modes)),
        sets,
    };
    let mut interrupt: Option<PyErr> = None;
    let ran = py.detach(|| {
        parafault_io::map::run(&sweep, range.clone(), req.threads, &mut sink, &mut |_| {
            // Ctrl-C: the pending KeyboardInterrupt stops the run between batches
            Python::attach(|py| py.check_signals()).map_err(|e| {
                interrupt = Some(e);
                parafault_io::Error::Interrupted
            })
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    ran.map_err(io_err)?;
    let text = summary_text(&summary(
        &meta,
        range.start,
        range.end,
        &sink.stats,
        &sink.modes,
        sink.wrench.as_ref(),
    ))
    .map_err(io_err)?;
    let sets = sink
        .sets
        .map(SetsWriter::into_inner)
        .transpose()
        .map_err(io_err)?;
    Ok(MapResult {
        rows: sink.rows,
        meta,
        range,
        summary: text,
        sets,
    })
}

fn io_err(e: parafault_io::Error) -> PyErr {
    match e {
        parafault_io::Error::Map(m) => map_err(m),
        parafault_io::Error::Threads(t) => {
            errors::input(format!("threads: cannot start the threads ({t})"))
        }
        parafault_io::Error::TooManyThreads(_) => errors::input("threads: too many"),
        other => errors::other(other),
    }
}

impl MapResult {
    /// A column of the measures (no coordinates: [`MapResult::coordinates`]).
    fn column<T: numpy::Element>(&self, py: Python<'_>, f: impl Fn(&PoseResult) -> T) -> Py<PyAny> {
        PyArray1::from_iter(py, (0..self.rows.len()).map(|k| f(&self.rows.result(k))))
            .into_any()
            .unbind()
    }

    /// The coordinate columns x, y, phi, z, roll, pitch (m, rad), in one pass.
    fn coordinates(&self) -> [Vec<f64>; 6] {
        let mut c: [Vec<f64>; 6] = Default::default();
        for v in &mut c {
            v.reserve_exact(self.rows.len());
        }
        for r in self.rows.rows() {
            for (v, x) in c
                .iter_mut()
                .zip([r.x, r.y, r.phi, r.zrp[0], r.zrp[1], r.zrp[2]])
            {
                v.push(x);
            }
        }
        c
    }

    /// Writes the map files of the CLI into the new directory `out`, staged beside it.
    fn write_files(&self, out: &Path) -> parafault_io::Result<()> {
        let mut w = Writers::new(
            out,
            self.rows.grid().clone(),
            self.meta.sets_per_pose,
            self.meta.limits,
            &self.meta.modes,
            self.meta.wrench.as_ref(),
        )?;
        for (k, row) in self.rows.rows().enumerate() {
            w.push(self.range.start + k, &row)?;
        }
        let w_modes = std::mem::take(&mut w.modes);
        let w_wrench = w.wrench.take();
        let stats = w.finish()?;
        if let Some(sets) = &self.sets {
            std::fs::write(out.join("sets.csv"), sets)
                .map_err(parafault_io::Error::file("cannot write sets.csv"))?;
        }
        // summary.json and the PNGs of `parafault map --out`, from the same accumulators
        // (the heatmaps on two threads: the bytes do not depend on it)
        let plane = self.rows.grid().plane(&self.meta.fixed_coordinates);
        parafault_io::map::finish_dir(
            out,
            &self.meta,
            self.range.clone(),
            &stats,
            &w_modes,
            w_wrench.as_ref(),
            (&plane, self.rows.grid()),
            2,
        )
    }
}

/// An error of [`parafault_io::outdir::write_dir`] or of the files written into the
/// directory, as a Python exception (`InputError` for a target that cannot be a
/// directory and for file system errors, as the other `dir` errors).
struct WriteError(PyErr);

impl From<parafault_io::outdir::OutDirError> for WriteError {
    fn from(e: parafault_io::outdir::OutDirError) -> Self {
        WriteError(errors::input(e.to_string()))
    }
}

/// Writes a directory whole or not at all, as the CLI's `--out`
/// ([`parafault_io::outdir::write_dir`]: staged beside `target`, which it then replaces
/// in one atomic exchange, under a lock; stale temporary directories of dead processes
/// removed).
fn write_dir(target: &Path, fill: impl FnOnce(&Path) -> PyResult<()>) -> PyResult<()> {
    parafault_io::outdir::write_dir(target, "dir", |tmp| fill(tmp).map_err(WriteError))
        .map_err(|e| e.0)
}

#[pymethods]
impl MapResult {
    /// Number of rows (poses of the shard).
    fn __len__(&self) -> usize {
        self.rows.len()
    }

    /// The columns as numpy arrays: `{name: (values, valid)}` with `valid` a bool array
    /// (False: null, as in map.parquet; the measures of unreachable poses are null).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let all = self.column(py, |_| true);
        let reach = self.column(py, |r| r.reachable);
        let names = ["x", "y", "phi", "z", "roll", "pitch"];
        let n = if has_zrp(self.rows.grid()) { 6 } else { 3 };
        for (name, c) in names.iter().zip(self.coordinates()).take(n) {
            d.set_item(*name, (PyArray1::from_vec(py, c), &all))?;
        }
        d.set_item("reachable", (&reach, &all))?;
        // unreachable: null measures (the values are placeholders behind the mask)
        d.set_item(
            "worst_sigma_min",
            (self.column(py, |r| r.worst_sigma_min), &reach),
        )?;
        d.set_item(
            "min_relative_manipulability",
            (self.column(py, |r| r.min_relative_manipulability), &reach),
        )?;
        d.set_item("n_full", (self.column(py, |r| r.n_full as i32), &reach))?;
        d.set_item(
            "single_fault_tolerant",
            (self.column(py, |r| r.all_single_full), &reach),
        )?;
        if self.meta.limits {
            let v = self.column(py, |r| {
                r.n_full_limited.is_some() && r.all_single_full_limited.is_some()
            });
            d.set_item(
                "n_full_limited",
                (
                    self.column(py, |r| r.n_full_limited.unwrap_or(0) as i32),
                    &v,
                ),
            )?;
            d.set_item(
                "min_scale",
                (
                    self.column(py, |r| r.min_scale.unwrap_or(0.0)),
                    self.column(py, |r| r.min_scale.is_some()),
                ),
            )?;
            d.set_item(
                "single_fault_tolerant_limited",
                (
                    self.column(py, |r| r.all_single_full_limited.unwrap_or(false)),
                    &v,
                ),
            )?;
        }
        for (k, mm) in self.meta.modes.0.iter().enumerate() {
            let get = |r: &PoseResult| r.modes.get(k).copied().flatten().filter(|_| r.reachable);
            let valid = self.column(py, |r| get(r).is_some());
            d.set_item(
                format!("n_full_{}", mm.name),
                (
                    self.column(py, |r| get(r).map_or(0, |m| m.n_full as i32)),
                    &valid,
                ),
            )?;
            d.set_item(
                format!("tolerant_{}", mm.name),
                (
                    self.column(py, |r| get(r).is_some_and(|m| m.tolerant)),
                    &valid,
                ),
            )?;
        }
        if self.meta.wrench.is_some() {
            let get = |r: &PoseResult| r.wrench.filter(|_| r.reachable);
            let valid = self.column(py, |r| get(r).is_some());
            d.set_item(
                "wrench_feasible",
                (
                    self.column(py, |r| get(r).is_some_and(|w| w.feasible)),
                    &valid,
                ),
            )?;
            // null where no finite largest scale exists (unbounded, or no scale held)
            d.set_item(
                "wrench_scale",
                (
                    self.column(py, |r| get(r).and_then(|w| w.scale).unwrap_or(0.0)),
                    self.column(py, |r| get(r).is_some_and(|w| w.scale.is_some())),
                ),
            )?;
            for (k, mm) in self.meta.modes.0.iter().enumerate() {
                let m = |r: &PoseResult| get(r).and_then(|w| w.modes.get(k).copied().flatten());
                let valid = self.column(py, |r| m(r).is_some());
                d.set_item(
                    format!("n_full_wrench_{}", mm.name),
                    (
                        self.column(py, |r| m(r).map_or(0, |m| m.n_full as i32)),
                        &valid,
                    ),
                )?;
                d.set_item(
                    format!("tolerant_wrench_{}", mm.name),
                    (
                        self.column(py, |r| m(r).is_some_and(|m| m.tolerant)),
                        &valid,
                    ),
                )?;
            }
        }
        Ok(d)
    }

    /// Writes the rows as part `i` of `n` (the `shard=(i, n)` of the map) of the
    /// `--format dataset` directory `dir` (created if needed): `part-IIIII-of-NNNNN.parquet`
    /// and its statistics `_stats/part-IIIII-of-NNNNN.json`, each atomically (a temporary
    /// file renamed into place; written again, a part has the same bytes). The GIL is
    /// released.
    fn write_part(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        if self.meta.per_set {
            return Err(errors::input("write_part: not for per-set maps"));
        }
        py.detach(|| {
            std::fs::create_dir_all(&dir).map_err(|e| {
                errors::input(format!("dir: cannot create '{}' ({e})", dir.display()))
            })?;
            parafault_io::dataset::write_part_rows(
                &dir,
                self.meta.clone(),
                self.rows.grid(),
                self.range.clone(),
                self.rows.rows(),
            )
            .map(|_| ())
            .map_err(io_err)
        })
    }

    /// Writes the files of `parafault map --out DIR` into directory `dir` (same bytes for
    /// the same map): `map.csv`, `map.parquet`, `summary.json`, for a map made with
    /// `per_set=True` `sets.csv`, and the PNG plots (`sigma_min.png`, `recoverable.png`,
    /// `recoverable_<mode>.png`, the `--wrench` heatmaps, the N-D plots). Whole or not at
    /// all: staged in a temporary directory beside `dir`, which then replaces `dir`.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        py.detach(|| write_dir(&dir, |tmp| self.write_files(tmp).map_err(io_err)))
    }

    /// The rows as a pyarrow Table with the columns and types of map.parquet (x, y, phi,
    /// reachable, worst_sigma_min, min_relative_manipulability, n_full (int32),
    /// single_fault_tolerant; with limits n_full_limited, min_scale,
    /// single_fault_tolerant_limited), nulls where the CLI writes none.
    #[getter]
    fn table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pa = py.import("pyarrow")?;
        let cols = self.columns(py)?;
        let mut types: Vec<(String, &str, bool)> = [
            ("x", "float64", false),
            ("y", "float64", false),
            ("phi", "float64", false),
            ("z", "float64", false),
            ("roll", "float64", false),
            ("pitch", "float64", false),
            ("reachable", "bool_", false),
            ("worst_sigma_min", "float64", true),
            ("min_relative_manipulability", "float64", true),
            ("n_full", "int32", true),
            ("single_fault_tolerant", "bool_", true),
            ("n_full_limited", "int32", true),
            ("min_scale", "float64", true),
            ("single_fault_tolerant_limited", "bool_", true),
        ]
        .iter()
        .map(|(n, t, b)| (n.to_string(), *t, *b))
        .collect();
        for mm in &self.meta.modes.0 {
            types.push((format!("n_full_{}", mm.name), "int32", true));
            types.push((format!("tolerant_{}", mm.name), "bool_", true));
        }
        if self.meta.wrench.is_some() {
            types.push(("wrench_feasible".into(), "bool_", true));
            types.push(("wrench_scale".into(), "float64", true));
            for mm in &self.meta.modes.0 {
                types.push((format!("n_full_wrench_{}", mm.name), "int32", true));
                types.push((format!("tolerant_wrench_{}", mm.name), "bool_", true));
            }
        }
        let fields = pyo3::types::PyList::empty(py);
        let arrays = pyo3::types::PyList::empty(py);
        for (name, ty, nullable) in types {
            let name = name.as_str();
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
        format!("MapResult({} poses)", self.rows.len())
    }
}

/// The `grid=` argument of `Robot.map` for a model of dimension `m`: the text of
/// `--grid`, or a dict `{name: (min, max, n) or value}` (m, degrees) turned into that
/// text (floats in shortest round-trip form, so both give the same grid); returns the
/// pose grid and the fixed coordinates (m, rad).
pub fn grid_arg(m: usize, g: &Bound<'_, PyAny>) -> PyResult<(PoseGrid, Vec<f64>)> {
    let text: String = if let Ok(t) = g.extract::<String>() {
        t
    } else if let Ok(d) = g.cast::<PyDict>() {
        let mut items = Vec::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| errors::input("grid: keys are coordinate names"))?;
            if let Ok((lo, hi, n)) = v.extract::<(f64, f64, usize)>() {
                items.push(format!("{key}={lo:?}:{hi:?}:{n}"));
            } else if let Ok(x) = v.extract::<f64>() {
                items.push(format!("{key}={x:?}"));
            } else {
                return Err(errors::input(format!(
                    "grid: '{key}' must be (min, max, n) or a number"
                )));
            }
        }
        items.join(",")
    } else {
        return Err(errors::input(
            "grid: expected the text of --grid or a dict {name: (min, max, n) or value}",
        ));
    };
    let spec = GridSpec::parse(&text, m).map_err(|e| errors::input(format!("grid: {e}")))?;
    let grid = spec
        .grid(m)
        .map_err(|e| errors::input(format!("grid: {e}")))?;
    let mut fixed = vec![0.0; m];
    for &(k, v) in &spec.fixed {
        fixed[k] = v;
    }
    Ok((grid, fixed))
}

/// The `modes=` argument: a sequence of mode names or one comma-separated text (jam,
/// free, broken, each at most once).
pub fn modes_arg(modes: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<ModeFamily>> {
    let Some(m) = modes else {
        return Ok(Vec::new());
    };
    let names: Vec<String> = if let Ok(t) = m.extract::<String>() {
        t.split(',').map(|s| s.trim().to_string()).collect()
    } else {
        m.extract()
            .map_err(|_| errors::input("modes: expected a sequence of jam, free, broken"))?
    };
    let mut out = Vec::new();
    for n in names {
        let f = ModeFamily::parse(&n).map_err(|_| {
            errors::input(format!(
                "modes: '{n}' is not a failure mode of the survey (jam, free, broken)"
            ))
        })?;
        if out.contains(&f) {
            return Err(errors::input(format!("modes: '{n}' is given twice")));
        }
        out.push(f);
    }
    Ok(out)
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

/// Merges the statistics of the parts of the `--format dataset` directory `dir` (any
/// number of parts written in any order, by `MapResult.write_part` or
/// `parafault map --format dataset`), writes its `summary.json` atomically and returns
/// it as a dict. Raises `InputError` when the parts are not every part of one map.
#[pyfunction]
pub fn finish_dataset<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let text = py
        .detach(|| parafault_io::dataset::finish_dataset(&dir))
        .map_err(|e| match e {
            parafault_io::Error::Parts(m) => errors::input(format!("dataset parts: {m}")),
            other => io_err(other),
        })?;
    py.import("json")?.call_method1("loads", (text,))
}

/// `_check_map_size(poses, sets_per_pose, per_set=False, force=False)`: raises
/// `InputError` naming `force=True` when a map of `poses` poses with `sets_per_pose`
/// failure sets each passes the limits of `parafault map` without `--force` (10^8
/// poses, 8 GB of files: `parafault_io::size`). For `parafault.dask.map`, which checks
/// the whole grid on the driver before any task.
#[pyfunction]
#[pyo3(signature = (poses, sets_per_pose, per_set=false, force=false))]
pub fn _check_map_size(
    poses: usize,
    sets_per_pose: usize,
    per_set: bool,
    force: bool,
) -> PyResult<()> {
    if force {
        return Ok(());
    }
    parafault_io::size::check_size(poses, sets_per_pose, per_set)
        .map_err(|e| errors::input(e.message("grid", "force=True")))
}
