//! `parafault map`: the fault-tolerance map of a workspace slice (README, `parafault map`). Poses are
//! computed in batches on a rayon pool and streamed, in grid order, to `map.csv`,
//! `map.parquet` (row groups of fixed size), fixed-bin histograms and a fixed-size
//! raster, so memory stays flat as the grid grows; the directory is written whole or not
//! at all.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use parafault::manipulator::Manipulator;
use parafault::map::accum::{Histogram, MapStats};
use parafault::map::{Axis, Grid, MapOptions, PoseResult, Shard, Sweep};
use parafault::nalgebra::SVector;
use parquet::data_type::{BoolType, DoubleType, Int32Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use serde_json::{json, Value};

use crate::cli::MapArgs;
use crate::input::{self, bad};
use crate::outln;
use crate::progress::Progress;

/// Cells per axis of the heatmap raster (memory: 2 x 800 x 800 x 4 bytes at most).
pub const RASTER_CELLS: usize = 800;
/// Rows per parquet row group (and per CSV flush).
const ROW_GROUP: usize = 65_536;
/// Poses per batch and thread.
const BATCH_PER_THREAD: usize = 8_192;
/// Upper bound of `--threads`: far above any core count this tool meets, low enough that a
/// typo (`--threads 100000`) is an error rather than an attempt to start that many threads.
const MAX_THREADS: usize = 1024;
/// Without `--force`, maps of more poses than this are refused (a 10,000 x 10,000 grid).
pub const MAX_POSES_UNFORCED: usize = 100_000_000;
/// Without `--force`, maps whose estimated output passes this many bytes are refused.
pub const MAX_BYTES_UNFORCED: u64 = 8_000_000_000;
/// Estimated bytes per pose of map.csv + map.parquet + the heatmaps' share (measured: 108 +
/// 57 bytes on paper-3prpr with `--limits`, rounded up).
const BYTES_PER_POSE: u64 = 200;
/// Estimated bytes per row of sets.csv (measured: 42 planar, ~50 spatial, rounded up).
const BYTES_PER_SET_ROW: u64 = 64;

/// Runs the command.
pub fn run(a: &MapArgs) -> Result<()> {
    input::load_robot(&a.model)?.visit(Run(a))
}

/// The command as code generic over the task dimension, dispatched by the façade.
struct Run<'a>(&'a MapArgs);

impl parafault::robot::ManipulatorVisitor for Run<'_> {
    type Output = Result<()>;
    fn visit<const M: usize>(self, robot: &Manipulator<M>) -> Result<()> {
        run_m(robot, self.0)
    }
}

/// `MIN:MAX:N` of flag `flag`.
pub fn axis(flag: &str, text: &str) -> Result<Axis> {
    let parts: Vec<&str> = text.split(':').collect();
    let msg = || {
        bad(format!(
            "{flag}: expected MIN:MAX:N (m, m, number of points), got '{text}'"
        ))
    };
    if parts.len() != 3 {
        return Err(msg());
    }
    let min: f64 = parts[0].trim().parse().map_err(|_| msg())?;
    let max: f64 = parts[1].trim().parse().map_err(|_| msg())?;
    let n: usize = parts[2].trim().parse().map_err(|_| msg())?;
    Axis::new(min, max, n).map_err(|e| bad(format!("{flag}: {e}")))
}

/// `I/N` of `--shard`.
pub fn shard(text: &str) -> Result<Shard> {
    let msg = || {
        bad(format!(
            "--shard: expected I/N with 1 <= I <= N, got '{text}'"
        ))
    };
    let (i, n) = text.split_once('/').ok_or_else(msg)?;
    let i: usize = i.trim().parse().map_err(|_| msg())?;
    let n: usize = n.trim().parse().map_err(|_| msg())?;
    Shard::new(i, n).map_err(|_| msg())
}

/// The fixed task coordinates: planar `[0, 0, phi]`; spatial `[0, 0, z, roll, pitch, yaw]`.
fn fixed_coords<const M: usize>(a: &MapArgs) -> Result<SVector<f64, M>> {
    let phi = input::number("--phi", &a.phi, "degrees")?.to_radians();
    let mut c = SVector::<f64, M>::zeros();
    c[M - 1] = phi;
    match (&a.fix, M) {
        (None, _) => {}
        (Some(_), 3) => {
            return Err(bad(
                "--fix: only spatial models have other pose coordinates (planar: use --phi)",
            ))
        }
        (Some(text), _) => {
            for item in text.split(',') {
                let (k, v) = item
                    .split_once('=')
                    .ok_or_else(|| bad(format!("--fix: expected NAME=VALUE, got '{item}'")))?;
                let (idx, what) = match k.trim() {
                    "z" => (2, "m"),
                    "roll" => (3, "degrees"),
                    "pitch" => (4, "degrees"),
                    other => {
                        return Err(bad(format!(
                            "--fix: unknown coordinate '{other}' (z, roll or pitch; yaw is --phi)"
                        )))
                    }
                };
                let x = input::number("--fix", v, what)?;
                c[idx] = if idx == 2 { x } else { x.to_radians() };
            }
        }
    }
    Ok(c)
}

/// Everything that identifies a map (shards of one map agree on it).
pub fn metadata<const M: usize>(
    robot: &Manipulator<M>,
    sweep: &Sweep<M>,
    shard: Shard,
    per_set: bool,
) -> Value {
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
        "limits": sweep.options().limits,
        "per_set": per_set,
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

/// The summary.json of a map with metadata `meta` and statistics `s`.
pub fn summary(meta: &Value, first: usize, end: usize, s: &MapStats) -> Value {
    let mut v = meta.clone();
    v["poses"] = json!(s.poses);
    v["pose_range"] = json!([first, end]);
    v["reachable"] = json!(s.reachable);
    v["single_fault_tolerant"] = json!(s.single_fault_tolerant);
    v["fraction_single_fault_tolerant"] = json!(s.fault_tolerant_fraction());
    v["single_fault_tolerant_within_limits"] = json!(meta["limits"]
        .as_bool()
        .unwrap_or(false)
        .then_some(s.single_fault_tolerant_limited));
    v["fraction_single_fault_tolerant_within_limits"] =
        json!(if meta["limits"].as_bool().unwrap_or(false) {
            (s.reachable > 0).then(|| s.single_fault_tolerant_limited as f64 / s.reachable as f64)
        } else {
            None
        });
    v["distributions"] = json!({
        "worst_sigma_min": hist_json(&s.sigma_min),
        "min_relative_manipulability": hist_json(&s.relative_manipulability),
        "n_full": hist_json(&s.n_full),
    });
    if meta["limits"].as_bool().unwrap_or(false) {
        v["distributions"]["n_full_limited"] = hist_json(&s.n_full_limited);
        v["distributions"]["min_scale"] = hist_json(&s.min_scale);
    }
    v
}

/// One output row, as written and as read back by `map-merge`.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Grid point (m, m) and orientation (rad).
    pub x: f64,
    /// See `x`.
    pub y: f64,
    /// See `x`.
    pub phi: f64,
    /// The measures.
    pub r: PoseResult,
}

/// The CSV text of rows: per row and independent of the others, so the workers of the
/// pool run it on their own chunks and the writer only appends the bytes in grid order.
pub struct RowText {
    num: zmij::Buffer,
    /// y and phi change once per grid row or never: their text is kept.
    y_text: (f64, String),
    phi_text: (f64, String),
    limits: bool,
    modes: usize,
}

impl RowText {
    /// A formatter for rows with (`limits`) or without the `--limits` columns that also
    /// writes `modes` pairs of `--modes` columns
    /// (`n_full_<mode>,tolerant_<mode>`) at the end of each line.
    pub fn with_modes(limits: bool, modes: usize) -> Self {
        RowText {
            num: zmij::Buffer::new(),
            y_text: (f64::NAN, String::new()),
            phi_text: (f64::NAN, String::new()),
            limits,
            modes,
        }
    }

    /// Appends the CSV line of `row` (with its newline) to `l`.
    pub fn format(&mut self, row: &Row, l: &mut Vec<u8>) {
        let r = &row.r;
        // Shortest round-trip decimal text of each float (zmij; parses back exactly).
        if self.y_text.0.to_bits() != row.y.to_bits() {
            self.y_text = (row.y, self.num.format(row.y).to_string());
        }
        if self.phi_text.0.to_bits() != row.phi.to_bits() {
            self.phi_text = (row.phi, self.num.format(row.phi).to_string());
        }
        l.extend_from_slice(self.num.format(row.x).as_bytes());
        l.push(b',');
        l.extend_from_slice(self.y_text.1.as_bytes());
        l.push(b',');
        l.extend_from_slice(self.phi_text.1.as_bytes());
        if r.reachable {
            l.extend_from_slice(b",true,");
            l.extend_from_slice(self.num.format(r.worst_sigma_min).as_bytes());
            l.push(b',');
            l.extend_from_slice(self.num.format(r.min_relative_manipulability).as_bytes());
            l.push(b',');
            l.extend_from_slice(itoa::Buffer::new().format(r.n_full).as_bytes());
            l.extend_from_slice(if r.all_single_full {
                b",true"
            } else {
                b",false"
            });
            if self.limits {
                l.push(b',');
                if let Some(n) = r.n_full_limited {
                    l.extend_from_slice(itoa::Buffer::new().format(n).as_bytes());
                }
                l.push(b',');
                if let Some(x) = r.min_scale {
                    l.extend_from_slice(self.num.format(x).as_bytes());
                }
                l.push(b',');
                if let Some(b) = r.all_single_full_limited {
                    l.extend_from_slice(if b { b"true" } else { b"false" });
                }
            }
            for m in r.modes.iter().take(self.modes) {
                l.push(b',');
                if let Some(m) = m {
                    l.extend_from_slice(itoa::Buffer::new().format(m.n_full).as_bytes());
                    l.extend_from_slice(if m.tolerant { b",true" } else { b",false" });
                } else {
                    l.push(b',');
                }
            }
            l.push(b'\n');
        } else {
            l.extend_from_slice(if self.limits {
                b",false,,,,,,,"
            } else {
                b",false,,,,"
            });
            for _ in 0..self.modes {
                l.extend_from_slice(b",,");
            }
            l.push(b'\n');
        }
    }
}

/// The streaming writers of map.csv, map.parquet and the statistics.
pub struct Writers {
    csv: BufWriter<File>,
    line: Vec<u8>,
    text: RowText,
    pq: SerializedFileWriter<BufWriter<File>>,
    cols: Columns,
    /// Statistics and rasters.
    pub stats: MapStats,
    grid: Grid,
    limits: bool,
    /// Per `--modes` mode: its name, the poses where it is tolerated, and the count
    /// `n_full_<mode>` of every pose in grid order (`u32::MAX`: unreachable) for its
    /// heatmap.
    pub modes: Vec<ModeColumn>,
}

/// The platform-level columns of one `--modes` mode.
#[derive(Clone, Debug, Default)]
pub struct ModeColumn {
    /// `jam`, `free` or `broken`.
    pub name: String,
    /// Reachable poses where every single failure of the mode is full.
    pub tolerant: u64,
    /// Largest `n_full_<mode>` possible (the number of single failures of the mode).
    pub singles: u32,
    /// `n_full_<mode>` per pose of the shard, in order (`u32::MAX`: unreachable).
    pub counts: Vec<u32>,
}

#[derive(Default)]
struct Columns {
    x: Vec<f64>,
    y: Vec<f64>,
    phi: Vec<f64>,
    reachable: Vec<bool>,
    sigma: Vec<f64>,
    rel: Vec<f64>,
    n_full: Vec<i32>,
    sft: Vec<bool>,
    def: Vec<i16>,
    n_lim: Vec<i32>,
    sft_lim: Vec<bool>,
    def_lim: Vec<i16>,
    scale: Vec<f64>,
    def_scale: Vec<i16>,
    mode_n: Vec<Vec<i32>>,
    mode_t: Vec<Vec<bool>>,
}

const CSV_HEADER: &str =
    "x,y,phi,reachable,worst_sigma_min,min_relative_manipulability,n_full,single_fault_tolerant";

const SCHEMA: &str = "message map {
  REQUIRED DOUBLE x;
  REQUIRED DOUBLE y;
  REQUIRED DOUBLE phi;
  REQUIRED BOOLEAN reachable;
  OPTIONAL DOUBLE worst_sigma_min;
  OPTIONAL DOUBLE min_relative_manipulability;
  OPTIONAL INT32 n_full;
  OPTIONAL BOOLEAN single_fault_tolerant;
}";

/// The columns `--limits` adds.
pub const LIMIT_COLUMNS: &str = ",n_full_limited,min_scale,single_fault_tolerant_limited";

const LIMIT_SCHEMA: &str = "
  OPTIONAL INT32 n_full_limited;
  OPTIONAL DOUBLE min_scale;
  OPTIONAL BOOLEAN single_fault_tolerant_limited;
}";

impl Writers {
    /// Creates the files in `dir`, with the `--modes` columns of `modes` (name, single
    /// failures; empty without `--modes`).
    pub fn with_modes(
        dir: &Path,
        grid: Grid,
        sets: usize,
        limits: bool,
        modes: Vec<(String, u32)>,
    ) -> Result<Self> {
        let mut csv = BufWriter::with_capacity(
            1 << 20,
            File::create(dir.join("map.csv")).context("cannot create map.csv")?,
        );
        let mode_header: String = modes
            .iter()
            .map(|(m, _)| format!(",n_full_{m},tolerant_{m}"))
            .collect();
        writeln!(
            csv,
            "{CSV_HEADER}{}{mode_header}",
            if limits { LIMIT_COLUMNS } else { "" }
        )?;
        let mut text = if limits {
            SCHEMA.trim_end_matches('}').to_string() + LIMIT_SCHEMA
        } else {
            SCHEMA.to_string()
        };
        if !modes.is_empty() {
            text = text.trim_end_matches('}').to_string();
            for (m, _) in &modes {
                text.push_str(&format!(
                    "  OPTIONAL INT32 n_full_{m};\n  OPTIONAL BOOLEAN tolerant_{m};\n"
                ));
            }
            text.push('}');
        }
        let schema =
            Arc::new(parquet::schema::parser::parse_message_type(&text).context("parquet schema")?);
        // Plain encoding: the measures rarely repeat, a dictionary only costs time.
        let props = Arc::new(
            WriterProperties::builder()
                .set_dictionary_enabled(false)
                .build(),
        );
        let file = BufWriter::with_capacity(
            1 << 20,
            File::create(dir.join("map.parquet")).context("cannot create map.parquet")?,
        );
        let pq = SerializedFileWriter::new(file, schema, props).context("map.parquet")?;
        let n_modes = modes.len();
        Ok(Writers {
            csv,
            line: Vec::with_capacity(256),
            text: RowText::with_modes(limits, n_modes),
            pq,
            cols: Columns {
                mode_n: vec![Vec::new(); n_modes],
                mode_t: vec![Vec::new(); n_modes],
                ..Columns::default()
            },
            stats: MapStats::new(&grid, sets, RASTER_CELLS),
            grid,
            limits,
            modes: modes
                .into_iter()
                .map(|(name, singles)| ModeColumn {
                    name,
                    singles,
                    ..ModeColumn::default()
                })
                .collect(),
        })
    }

    /// Appends the row of pose index `p`.
    pub fn push(&mut self, p: usize, row: &Row) -> Result<()> {
        self.line.clear();
        self.text.format(row, &mut self.line);
        self.csv.write_all(&self.line)?;
        self.record(p, row)
    }

    /// Appends `text`, the CSV lines (by [`RowText`]) of `rows`, the rows of pose
    /// indices `start ..`.
    pub fn push_formatted(&mut self, start: usize, rows: &[Row], text: &[u8]) -> Result<()> {
        self.csv.write_all(text)?;
        for (k, row) in rows.iter().enumerate() {
            self.record(start + k, row)?;
        }
        Ok(())
    }

    /// The statistics and the parquet columns of one row.
    fn record(&mut self, p: usize, row: &Row) -> Result<()> {
        let (ix, iy) = self.grid.indices(p);
        self.stats.add(ix, iy, &row.r);
        let r = &row.r;
        let c = &mut self.cols;
        c.x.push(row.x);
        c.y.push(row.y);
        c.phi.push(row.phi);
        c.reachable.push(r.reachable);
        c.def.push(r.reachable as i16);
        if r.reachable {
            c.sigma.push(r.worst_sigma_min);
            c.rel.push(r.min_relative_manipulability);
            c.n_full.push(r.n_full as i32);
            c.sft.push(r.all_single_full);
        }
        if self.limits {
            c.def_lim.push(r.n_full_limited.is_some() as i16);
            if let (Some(n), Some(b)) = (r.n_full_limited, r.all_single_full_limited) {
                c.n_lim.push(n as i32);
                c.sft_lim.push(b);
            }
            c.def_scale.push(r.min_scale.is_some() as i16);
            if let Some(x) = r.min_scale {
                c.scale.push(x);
            }
        }
        for (k, mc) in self.modes.iter_mut().enumerate() {
            match r.modes.get(k).copied().flatten().filter(|_| r.reachable) {
                Some(m) => {
                    c.mode_n[k].push(m.n_full as i32);
                    c.mode_t[k].push(m.tolerant);
                    mc.tolerant += m.tolerant as u64;
                    mc.counts.push(m.n_full);
                }
                None => mc.counts.push(u32::MAX),
            }
        }
        if c.x.len() >= ROW_GROUP {
            self.flush_group()?;
        }
        Ok(())
    }

    fn flush_group(&mut self) -> Result<()> {
        let c = std::mem::take(&mut self.cols);
        if c.x.is_empty() {
            self.cols = c;
            return Ok(());
        }
        let mut rg = self.pq.next_row_group()?;
        let mut k = 0;
        let base = if self.limits { 11 } else { 8 };
        while let Some(mut col) = rg.next_column()? {
            if k >= base {
                let m = (k - base) / 2;
                if (k - base) % 2 == 0 {
                    col.typed::<Int32Type>()
                        .write_batch(&c.mode_n[m], Some(&c.def), None)?;
                } else {
                    col.typed::<BoolType>()
                        .write_batch(&c.mode_t[m], Some(&c.def), None)?;
                }
                col.close()?;
                k += 1;
                continue;
            }
            match k {
                0 => col.typed::<DoubleType>().write_batch(&c.x, None, None)?,
                1 => col.typed::<DoubleType>().write_batch(&c.y, None, None)?,
                2 => col.typed::<DoubleType>().write_batch(&c.phi, None, None)?,
                3 => col
                    .typed::<BoolType>()
                    .write_batch(&c.reachable, None, None)?,
                4 => col
                    .typed::<DoubleType>()
                    .write_batch(&c.sigma, Some(&c.def), None)?,
                5 => col
                    .typed::<DoubleType>()
                    .write_batch(&c.rel, Some(&c.def), None)?,
                6 => col
                    .typed::<Int32Type>()
                    .write_batch(&c.n_full, Some(&c.def), None)?,
                7 => col
                    .typed::<BoolType>()
                    .write_batch(&c.sft, Some(&c.def), None)?,
                8 => col
                    .typed::<Int32Type>()
                    .write_batch(&c.n_lim, Some(&c.def_lim), None)?,
                9 => col
                    .typed::<DoubleType>()
                    .write_batch(&c.scale, Some(&c.def_scale), None)?,
                _ => col
                    .typed::<BoolType>()
                    .write_batch(&c.sft_lim, Some(&c.def_lim), None)?,
            };
            col.close()?;
            k += 1;
        }
        rg.close()?;
        let mut c = c;
        for v in [&mut c.x, &mut c.y, &mut c.phi, &mut c.sigma, &mut c.rel] {
            v.clear();
        }
        c.reachable.clear();
        c.n_full.clear();
        c.sft.clear();
        c.def.clear();
        c.n_lim.clear();
        c.sft_lim.clear();
        c.def_lim.clear();
        c.scale.clear();
        c.def_scale.clear();
        for v in &mut c.mode_n {
            v.clear();
        }
        for v in &mut c.mode_t {
            v.clear();
        }
        self.cols = c;
        Ok(())
    }

    /// Flushes and closes the files; returns the statistics.
    pub fn finish(mut self) -> Result<MapStats> {
        self.flush_group()?;
        self.csv.flush().context("map.csv")?;
        self.pq.close().context("map.parquet")?;
        Ok(self.stats)
    }
}

/// Writes summary.json and the heatmaps next to the finished rows (the heatmaps on two
/// threads when `threads` is at least 2).
pub fn finish_dir(
    dir: &Path,
    meta: &Value,
    range: std::ops::Range<usize>,
    stats: &MapStats,
    legs: &[parafault::leg::Leg],
    grid: &Grid,
    threads: usize,
) -> Result<()> {
    let s = summary(meta, range.start, range.end, stats);
    let text = serde_json::to_string_pretty(&s)? + "\n";
    std::fs::write(dir.join("summary.json"), text).context("cannot write summary.json")?;
    let sets = meta["sets_per_pose"].as_u64().unwrap_or(0) as usize;
    crate::commands::map_plot::heatmaps(dir, stats, grid, legs, sets, threads)
}

/// Refuses, unless `force`, a map of more than [`MAX_POSES_UNFORCED`] poses or an estimated
/// output of more than [`MAX_BYTES_UNFORCED`] bytes (checked arithmetic throughout: a
/// product that overflows counts as too large).
fn check_size(poses: usize, sets_per_pose: usize, per_set: bool, force: bool) -> Result<()> {
    let per_pose = if per_set {
        (sets_per_pose as u64)
            .checked_mul(BYTES_PER_SET_ROW)
            .and_then(|b| b.checked_add(BYTES_PER_POSE))
    } else {
        Some(BYTES_PER_POSE)
    };
    let bytes = per_pose.and_then(|b| b.checked_mul(poses as u64));
    if force {
        return Ok(());
    }
    if poses > MAX_POSES_UNFORCED {
        return Err(bad(format!(
            "--x, --y: {poses} poses is more than {MAX_POSES_UNFORCED} without --force"
        )));
    }
    match bytes {
        Some(b) if b <= MAX_BYTES_UNFORCED => Ok(()),
        _ => Err(bad(format!(
            "--x, --y: the output would take about {} GB{}, more than {} GB without --force",
            bytes.map_or("> 10^10".to_string(), |b| format!("{:.1}", b as f64 / 1e9)),
            if per_set {
                " (most of it sets.csv of --per-set)"
            } else {
                ""
            },
            MAX_BYTES_UNFORCED / 1_000_000_000
        ))),
    }
}

fn run_m<const M: usize>(robot: &Manipulator<M>, a: &MapArgs) -> Result<()> {
    let grid = Grid {
        x: axis("--x", &a.x)?,
        y: axis("--y", &a.y)?,
    };
    let twist = match &a.twist {
        Some(t) => Some(SVector::<f64, M>::from_column_slice(&input::twist(
            "--twist", t, M,
        )?)),
        None if a.limits => {
            return Err(bad(
                "--limits needs --twist: the recovery within limits scales a required twist",
            ))
        }
        None => None,
    };
    if a.failures == 0 {
        return Err(bad("--failures: must be at least 1"));
    }
    let mut opts = MapOptions::new(
        twist.unwrap_or_else(parafault::screw::Twist::<M>::zeros),
        fixed_coords::<M>(a)?,
    );
    opts.twist = twist;
    opts.max_failures = a.failures;
    opts.limits = a.limits;
    if let Some(m) = &a.modes {
        opts.modes = crate::commands::platform::modes(m)?;
    }
    let mode_names: Vec<(String, u32)> = opts
        .modes
        .iter()
        .map(|&m| {
            (
                m.as_str().to_string(),
                parafault::platform::mode_failure_sets(robot.legs(), m, 1).len() as u32,
            )
        })
        .collect();
    let shard = a
        .shard
        .as_deref()
        .map(shard)
        .transpose()?
        .unwrap_or_else(Shard::whole);
    let threads = match a.threads {
        Some(0) => return Err(bad("--threads: must be at least 1")),
        Some(t) if t > MAX_THREADS => {
            return Err(bad(format!(
                "--threads: {t} is more than the {MAX_THREADS} this tool starts"
            )))
        }
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    grid.checked_len()
        .map_err(|e| bad(format!("--x, --y: {e}")))?;
    let sweep = Sweep::new(robot, grid, opts).map_err(|e| bad(e.to_string()))?;
    let meta = metadata(robot, &sweep, shard, a.per_set);
    let range = shard.range(grid.len());
    check_size(range.len(), sweep.sets_per_pose(), a.per_set, a.force)?;
    let start = std::time::Instant::now();
    let stats = crate::atomic::write_dir(&a.out, |dir| {
        let mut w = Writers::with_modes(
            dir,
            grid,
            sweep.sets_per_pose(),
            a.limits,
            mode_names.clone(),
        )?;
        let mut sw = if a.per_set {
            Some(SetsWriter::new(dir, robot.legs())?)
        } else {
            None
        };
        compute(&sweep, range.clone(), threads, &mut w, sw.as_mut())?;
        if let Some(sw) = sw {
            sw.finish()?;
        }
        let modes = std::mem::take(&mut w.modes);
        let stats = w.finish()?;
        let mut meta = meta.clone();
        if !modes.is_empty() {
            add_modes_summary(&mut meta, &modes, stats.reachable);
        }
        finish_dir(
            dir,
            &meta,
            range.clone(),
            &stats,
            robot.legs(),
            &grid,
            threads,
        )?;
        for m in &modes {
            crate::commands::map_plot::mode_heatmap(
                &dir.join(format!("recoverable_{}.png", m.name)),
                m,
                &grid,
                robot.legs(),
                range.start,
            )?;
        }
        Ok(stats)
    })?;
    let secs = start.elapsed().as_secs_f64();
    let evals = stats.poses as f64 * sweep.sets_per_pose() as f64;
    outln!(
        "{} poses ({} reachable, {} fault tolerant to any single failure), {} failure sets each: {:.3} s, {:.1} ns per evaluation, {} threads -> {}",
        stats.poses,
        stats.reachable,
        stats.single_fault_tolerant,
        sweep.sets_per_pose(),
        secs,
        secs * 1e9 / evals.max(1.0),
        threads,
        a.out.display()
    );
    Ok(())
}

/// The `--modes` entries of summary.json: `modes` (the list), and per mode
/// `tolerant_<mode>` (reachable poses where every single failure of the mode leaves the
/// platform controlled with the twist reachable) and `fraction_tolerant_<mode>` (of the
/// reachable poses), `singles_<mode>` (single failures per pose).
pub fn add_modes_summary(meta: &mut Value, modes: &[ModeColumn], reachable: u64) {
    meta["modes"] = json!(modes.iter().map(|m| m.name.clone()).collect::<Vec<_>>());
    for m in modes {
        meta[format!("tolerant_{}", m.name)] = json!(m.tolerant);
        meta[format!("fraction_tolerant_{}", m.name)] =
            json!((reachable > 0).then(|| m.tolerant as f64 / reachable as f64));
        meta[format!("singles_{}", m.name)] = json!(m.singles);
    }
}

/// The header of `sets.csv`.
pub const SETS_HEADER: &str = "pose,leg,jammed,rank,sigma_min,relative_manipulability,verdict";

/// `sets.csv` (`--per-set`): one row per pose, leg and failure set, in grid order.
pub struct SetsWriter {
    out: BufWriter<File>,
    names: Vec<Vec<String>>,
    num: zmij::Buffer,
    line: String,
}

impl SetsWriter {
    /// Creates `sets.csv` in `dir`; `legs` give the joint names.
    pub fn new(dir: &Path, legs: &[parafault::leg::Leg]) -> Result<Self> {
        let mut out = BufWriter::with_capacity(
            1 << 20,
            File::create(dir.join("sets.csv")).context("cannot create sets.csv")?,
        );
        writeln!(out, "{SETS_HEADER}")?;
        Ok(SetsWriter {
            out,
            names: legs
                .iter()
                .map(|l| l.joints.iter().map(|j| j.name.clone()).collect())
                .collect(),
            num: zmij::Buffer::new(),
            line: String::with_capacity(128),
        })
    }

    /// Writes the sets of pose `p` (nothing for an unreachable pose).
    pub fn write<const M: usize>(&mut self, sweep: &Sweep<M>, p: usize) -> Result<()> {
        let Some(sets) = sweep.evaluate_sets(p).map_err(anyhow::Error::new)? else {
            return Ok(());
        };
        for r in sets {
            let l = &mut self.line;
            l.clear();
            l.push_str(itoa::Buffer::new().format(p));
            l.push(',');
            l.push_str(itoa::Buffer::new().format(r.leg + 1));
            l.push(',');
            let names = &self.names[r.leg];
            let mut first = true;
            for (k, n) in names.iter().enumerate() {
                if r.joints & (1 << k) != 0 {
                    if !first {
                        l.push('+');
                    }
                    l.push_str(n);
                    first = false;
                }
            }
            l.push(',');
            l.push_str(itoa::Buffer::new().format(r.rank));
            l.push(',');
            l.push_str(self.num.format(r.sigma_min));
            l.push(',');
            l.push_str(self.num.format(r.relative_manipulability));
            l.push(',');
            l.push_str(r.verdict.as_str());
            l.push('\n');
            self.out.write_all(l.as_bytes())?;
        }
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<()> {
        self.out.flush().context("sets.csv")
    }
}

/// Poses per chunk: a worker computes a chunk and formats its CSV text.
const CHUNK: usize = 512;

/// A batch of rows and, per chunk of [`CHUNK`] rows, their CSV text.
#[derive(Default)]
struct Batch {
    start: usize,
    rows: Vec<Row>,
    text: Vec<Vec<u8>>,
}

impl Batch {
    /// Sizes the batch for poses `start .. start + n`, keeping the buffers.
    fn reset(&mut self, start: usize, n: usize) {
        self.start = start;
        self.rows.resize(
            n,
            Row {
                x: 0.0,
                y: 0.0,
                phi: 0.0,
                r: PoseResult::default(),
            },
        );
        self.text.resize_with(n.div_ceil(CHUNK), Vec::new);
    }

    /// Hands the rows and text to the writers, in grid order.
    fn write<const M: usize>(
        &self,
        sweep: &Sweep<M>,
        w: &mut Writers,
        mut sets: Option<&mut SetsWriter>,
    ) -> Result<()> {
        for (c, (rows, text)) in self.rows.chunks(CHUNK).zip(&self.text).enumerate() {
            let s = self.start + c * CHUNK;
            w.push_formatted(s, rows, text)?;
            if let Some(sw) = sets.as_deref_mut() {
                for p in s..s + rows.len() {
                    sw.write(sweep, p)?;
                }
            }
        }
        Ok(())
    }
}

/// Computes the chunk of poses `start .. start + rows.len()` (at most [`CHUNK`]) into
/// `rows` and their CSV lines into `text`.
fn fill_chunk<const M: usize>(
    sweep: &Sweep<M>,
    start: usize,
    rows: &mut [Row],
    text: &mut Vec<u8>,
    limits: bool,
) -> Result<(), parafault::map::MapError> {
    let mut res = [PoseResult::default(); CHUNK];
    let res = &mut res[..rows.len()];
    sweep.evaluate_into(start, res)?;
    let phi = sweep.options().fixed[M - 1];
    let mut fmt = RowText::with_modes(limits, sweep.options().modes.len());
    text.clear();
    for (k, (row, r)) in rows.iter_mut().zip(res.iter()).enumerate() {
        let (x, y) = sweep.grid().point(start + k);
        *row = Row { x, y, phi, r: *r };
        fmt.format(row, text);
    }
    Ok(())
}

/// Computes poses `range` on `threads` threads and streams them to `w` in order.
fn compute<const M: usize>(
    sweep: &Sweep<M>,
    range: std::ops::Range<usize>,
    threads: usize,
    w: &mut Writers,
    mut sets: Option<&mut SetsWriter>,
) -> Result<()> {
    let mut progress = Progress::new(range.len() as u64, "map");
    let batch = BATCH_PER_THREAD * threads;
    let limits = sweep.options().limits;
    if threads == 1 {
        let mut b = Batch::default();
        let mut s = range.start;
        while s < range.end {
            let n = batch.min(range.end - s);
            b.reset(s, n);
            for (c, (rows, text)) in b.rows.chunks_mut(CHUNK).zip(&mut b.text).enumerate() {
                fill_chunk(sweep, s + c * CHUNK, rows, text, limits).map_err(anyhow::Error::new)?;
            }
            b.write(sweep, w, sets.as_deref_mut())?;
            progress.inc(n as u64);
            s += n;
        }
        progress.finish();
        return Ok(());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("--threads: cannot start the threads")?;
    // The pool computes and formats batch k + 1 while one thread appends batch k to the
    // files and statistics (in grid order); a rendezvous channel: two batches in memory.
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(0);
        let (back_tx, back_rx) = std::sync::mpsc::channel::<Batch>();
        let writer = scope.spawn(move || -> Result<()> {
            for b in rx {
                b.write(sweep, w, sets.as_deref_mut())?;
                let _ = back_tx.send(b);
            }
            Ok(())
        });
        let mut s = range.start;
        let mut result = Ok(());
        while s < range.end {
            let n = batch.min(range.end - s);
            let mut b = back_rx.try_recv().unwrap_or_default();
            b.reset(s, n);
            let filled = pool.install(|| {
                use rayon::prelude::*;
                b.rows
                    .par_chunks_mut(CHUNK)
                    .zip(b.text.par_iter_mut())
                    .enumerate()
                    .try_for_each(|(c, (rows, text))| {
                        fill_chunk(sweep, s + c * CHUNK, rows, text, limits)
                    })
            });
            if let Err(e) = filled {
                result = Err(anyhow::Error::new(e));
                break;
            }
            if tx.send(b).is_err() {
                break; // the writer stopped on an error, reported below
            }
            progress.inc(n as u64);
            s += n;
        }
        drop(tx);
        let written = writer
            .join()
            .map_err(|_| anyhow::anyhow!("the writer thread panicked"))?;
        progress.finish();
        result.and(written)
    })
}
