//! `parafault map --format dataset`: a directory of Parquet parts, one per shard `I/N`
//! of the pose index range (`part-IIIII-of-NNNNN.parquet`, the columns of `map.parquet`),
//! the statistics of each part's rows in `_stats/part-IIIII-of-NNNNN.json` (a directory
//! that dataset readers skip, as every name starting with `_`), and the `summary.json`
//! of the whole map merged from them. The parts read as one table
//! (`polars.scan_parquet("DIR/*.parquet")`,
//! `pyarrow.dataset.dataset(DIR, format="parquet", exclude_invalid_files=True)`, which
//! skips summary.json), in grid order when sorted by name.
//!
//! Each part is written atomically (a temporary file in the directory, then a rename),
//! and its bytes depend only on the map and the shard: a part computed again (a task
//! retried on another machine) replaces itself with the same bytes. The statistics merge
//! exactly ([`MapStats::merge`]: integer counts, exact sums), so the parts combine in any
//! order into the statistics of a single `parafault map` run, to the last bit of the
//! histogram means.
//!
//! `map-merge` of dataset directories ([`copy_part`]) trusts neither the parts'
//! statistics nor their rows: every row of every Parquet part is read back, checked as a
//! `map.csv` row is ([`crate::merge::read_row`]), written again and counted anew.

use std::path::{Path, PathBuf};

use parafault::manipulator::Manipulator;
use parafault::map::accum::MapStats;
use parafault::map::{Shard, Sweep};
use serde::{Deserialize, Serialize};

use crate::map::{
    columns_full, has_zrp, parquet_schema, summary, summary_text, MapMeta, ModeColumn, Row,
    RowText, ShardMeta, WrenchColumns, Writers,
};
use crate::{Error, Result};
use parafault::map::PoseGrid;

/// The statistics of one part, as `part-*.stats.json` holds them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartSummary {
    /// The metadata of the map, with the part's shard.
    pub meta: MapMeta,
    /// Pose indices `[start, end)` of the part's rows.
    pub range: [usize; 2],
    /// [`MapStats::encode`] of the part's rows (exact: floats by their bits).
    pub stats: Vec<u64>,
    /// Per `--modes` mode: `(name, tolerant poses, single failures per pose)`.
    pub modes: Vec<ModeTally>,
    /// With `--wrench`: poses where `W` is held, and per `--modes` mode `(name, poses
    /// where `W` is held after every single failure, single failures per pose)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench: Option<(u64, Vec<ModeTally>)>,
}

/// The tally of one `--modes` mode in a part: `(name, tolerant poses, single failures
/// per pose)`.
pub type ModeTally = (String, u64, u32);

/// File name of part `index` of `count` (from 1): `part-00001-of-00004.parquet`.
pub fn part_name(index: usize, count: usize) -> String {
    format!("part-{index:05}-of-{count:05}.parquet")
}

/// Writes `bytes`-producing `fill` to `path` atomically: into a temporary file of the same
/// directory, then renamed over `path`.
fn atomic(path: &Path, fill: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}.tmp-"))
        .tempfile_in(dir)
        .map_err(Error::file(format!(
            "cannot create a file in {}",
            dir.display()
        )))?;
    let tmp_path: PathBuf = tmp.path().to_path_buf();
    fill(&tmp_path)?;
    tmp.persist(path).map_err(|e| Error::File {
        what: format!("cannot rename onto {}", path.display()),
        source: e.error,
    })?;
    Ok(())
}

/// Computes part `shard` of `sweep` on `threads` threads and writes it into `dir` (which
/// must exist): `part-*.parquet` and `_stats/part-*.json`, each atomically. Returns its
/// statistics.
///
/// # Errors
///
/// A pose that cannot be evaluated, a file that cannot be written.
pub fn write_part<const M: usize>(
    dir: &Path,
    robot: &Manipulator<M>,
    sweep: &Sweep<M>,
    shard: Shard,
    threads: usize,
) -> Result<PartSummary> {
    let meta = crate::map::metadata(robot, sweep, shard, false);
    let range = shard.range(sweep.pose_grid().len());
    write_part_with(dir, meta, sweep.pose_grid(), range, |w, range| {
        crate::map::run(sweep, range, threads, w, &mut |_| Ok(()))
    })
}

/// [`write_part`] of rows already computed: `rows` are the poses `range` of the map with
/// metadata `meta` (its shard the part's) over `grid`.
///
/// # Errors
///
/// A file that cannot be written.
pub fn write_part_rows(
    dir: &Path,
    meta: MapMeta,
    grid: &PoseGrid,
    range: std::ops::Range<usize>,
    rows: impl IntoIterator<Item = Row>,
) -> Result<PartSummary> {
    write_part_with(dir, meta, grid, range, |w, range| {
        for (k, row) in rows.into_iter().enumerate() {
            w.push(range.start + k, &row)?;
        }
        Ok(())
    })
}

fn write_part_with(
    dir: &Path,
    meta: MapMeta,
    grid: &PoseGrid,
    range: std::ops::Range<usize>,
    fill: impl FnOnce(&mut Writers, std::ops::Range<usize>) -> Result<()>,
) -> Result<PartSummary> {
    let name = part_name(meta.shard.index, meta.shard.count);
    let mut stats = None;
    atomic(&dir.join(&name), |tmp| {
        let mut w = Writers::parquet_only(
            tmp,
            grid.clone(),
            meta.sets_per_pose,
            meta.limits,
            &meta.modes,
            meta.wrench.as_ref(),
        )?;
        fill(&mut w, range.clone())?;
        let modes = std::mem::take(&mut w.modes);
        let wrench = w.wrench.take();
        stats = Some((w.finish()?, modes, wrench));
        Ok(())
    })?;
    let (stats, modes, wrench) = stats.ok_or(Error::WriterPanicked)?;
    let tally = |m: &[ModeColumn]| {
        m.iter()
            .map(|m| (m.name.clone(), m.tolerant, m.singles))
            .collect::<Vec<_>>()
    };
    let part = PartSummary {
        meta,
        range: [range.start, range.end],
        stats: stats.encode(),
        modes: tally(&modes),
        wrench: wrench.map(|w| (w.feasible, tally(&w.modes))),
    };
    let text = serde_json::to_string(&part)?;
    let stats_dir = dir.join(STATS_DIR);
    std::fs::create_dir_all(&stats_dir).map_err(Error::file(stats_dir.display().to_string()))?;
    atomic(&stats_dir.join(name.replace(".parquet", ".json")), |tmp| {
        std::fs::write(tmp, &text).map_err(Error::file("part statistics"))
    })?;
    Ok(part)
}

/// Largest `_stats/part-*.json` read (256 MB).
pub const MAX_STATS_BYTES: u64 = 1 << 28;

/// The directory of the parts' statistics inside a dataset.
pub const STATS_DIR: &str = "_stats";

/// Reads every `_stats/part-*.json` of dataset `dir`.
///
/// # Errors
///
/// A file that cannot be read or parsed.
pub fn read_parts(dir: &Path) -> Result<Vec<PartSummary>> {
    let mut out = Vec::new();
    let dir = &dir.join(STATS_DIR);
    let entries = std::fs::read_dir(dir).map_err(Error::file(dir.display().to_string()))?;
    for e in entries {
        let e = e.map_err(Error::file(dir.display().to_string()))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("part-") && name.ends_with(".json") {
            // a part's statistics are kilobytes (megabytes for axes of 10^5 points):
            // a larger file is not one, and is not read into memory
            let len = e.metadata().map(|m| m.len()).unwrap_or(0);
            if len > MAX_STATS_BYTES {
                return Err(Error::Parts(format!(
                    "{}: {len} bytes, more than the {MAX_STATS_BYTES} of a part's statistics",
                    e.path().display()
                )));
            }
            let text = std::fs::read_to_string(e.path())
                .map_err(Error::file(e.path().display().to_string()))?;
            out.push(
                serde_json::from_str(&text).map_err(|source| Error::Summary {
                    path: e.path().display().to_string(),
                    source,
                })?,
            );
        }
    }
    Ok(out)
}

/// The metadata of the whole map and its merged statistics, `--modes` tallies and
/// `--wrench` tallies (`None` without `--wrench`; the per-pose values of the heatmaps are
/// not in the parts' statistics) from `parts` given in any order: sorted by shard,
/// checked to be the parts `1..=N` of one map (same metadata but for the shard,
/// contiguous ranges covering every pose).
///
/// # Errors
///
/// [`Error::Parts`] naming what does not fit, parts with and without wrench tallies
/// among them.
#[allow(clippy::type_complexity)]
pub fn merge_parts(
    mut parts: Vec<PartSummary>,
) -> Result<(MapMeta, MapStats, Vec<ModeColumn>, Option<WrenchColumns>)> {
    parts.sort_by_key(|p| p.meta.shard.index);
    let bad = |m: String| Error::Parts(m);
    let first = parts.first().ok_or_else(|| bad("no part".into()))?;
    let whole = |m: &MapMeta| MapMeta {
        shard: ShardMeta { count: 1, index: 1 },
        ..m.clone()
    };
    let meta = whole(&first.meta);
    let count = first.meta.shard.count;
    if parts.len() != count {
        return Err(bad(format!("{} parts, the map has {count}", parts.len())));
    }
    let poses = meta
        .pose_grid()
        .map_err(|e| bad(format!("grid: {e}")))?
        .checked_len()
        .map_err(|e| bad(format!("grid: {e}")))?;
    let mut stats: Option<MapStats> = None;
    let mut modes: Vec<ModeColumn> = Vec::new();
    let mut wrench: Option<WrenchColumns> = None;
    let mut next = 0;
    for (k, p) in parts.iter().enumerate() {
        if whole(&p.meta) != meta || p.meta.shard.count != count {
            return Err(bad(format!(
                "part {} is not a part of the same map",
                p.meta.shard.index
            )));
        }
        if p.meta.shard.index != k + 1 || p.range[0] != next {
            return Err(bad(format!("part {} is missing or given twice", k + 1)));
        }
        let want = Shard {
            index: k + 1,
            count,
        }
        .range(poses);
        if p.range != [want.start, want.end] {
            return Err(bad(format!(
                "part {}: poses {:?}, the part {}/{count} of {poses} poses is {want:?}",
                k + 1,
                p.range,
                k + 1
            )));
        }
        next = p.range[1];
        let s = MapStats::decode(&p.stats)
            .ok_or_else(|| bad(format!("part {}: statistics do not decode", k + 1)))?;
        match stats.as_mut() {
            None => stats = Some(s),
            Some(t) => t.merge(&s),
        }
        if modes.is_empty() {
            modes = p
                .modes
                .iter()
                .map(|(name, _, singles)| ModeColumn {
                    name: name.clone(),
                    singles: *singles,
                    ..ModeColumn::default()
                })
                .collect();
        }
        for (m, (_, t, _)) in modes.iter_mut().zip(&p.modes) {
            m.tolerant += t;
        }
        match (&p.wrench, meta.wrench.is_some()) {
            (Some((feasible, wm)), true) => {
                let w = wrench.get_or_insert_with(|| WrenchColumns {
                    modes: wm
                        .iter()
                        .map(|(name, _, singles)| ModeColumn {
                            name: name.clone(),
                            singles: *singles,
                            ..ModeColumn::default()
                        })
                        .collect(),
                    ..WrenchColumns::default()
                });
                w.feasible += feasible;
                for (m, (_, t, _)) in w.modes.iter_mut().zip(wm) {
                    m.tolerant += t;
                }
            }
            (None, false) => {}
            _ => {
                return Err(bad(format!(
                    "part {}: its wrench statistics do not fit the map's --wrench",
                    k + 1
                )))
            }
        }
    }
    let stats = stats.ok_or_else(|| bad("no part".into()))?;
    Ok((meta, stats, modes, wrench))
}

/// The text of the merged `summary.json` of `parts` (any order), as [`merge_parts`].
///
/// # Errors
///
/// As [`merge_parts`].
pub fn merged_summary(parts: Vec<PartSummary>) -> Result<String> {
    let (meta, stats, modes, wrench) = merge_parts(parts)?;
    let poses = stats.poses as usize;
    summary_text(&summary(&meta, 0, poses, &stats, &modes, wrench.as_ref()))
}

/// Writes `summary.json` of the parts in `dir`, merged; returns its text.
///
/// # Errors
///
/// As [`read_parts`] and [`merge_parts`], a file that cannot be written.
pub fn finish_dataset(dir: &Path) -> Result<String> {
    let text = merged_summary(read_parts(dir)?)?;
    atomic(&dir.join("summary.json"), |tmp| {
        std::fs::write(tmp, &text).map_err(Error::file("summary.json"))
    })?;
    Ok(text)
}

/// Reads the rows of the Parquet part `path`, the poses `range` of `grid` of the map
/// `meta`, and hands each to `each` with its pose index, checked: the columns (names,
/// types, nullability) those [`Writers::parquet_only`] writes, `range.len()` rows (read
/// from the footer before any row), nulls exactly where the map writes them (every
/// measure of an unreachable pose, none of a reachable one), and each row as
/// [`crate::merge::read_row`] checks a `map.csv` row (every coordinate bit for bit that of
/// its pose, each value in its domain).
///
/// # Errors
///
/// [`Error::Parts`] naming the file and the row (from 1) of what does not fit.
pub fn read_part_rows(
    path: &Path,
    meta: &MapMeta,
    grid: &PoseGrid,
    range: std::ops::Range<usize>,
    each: &mut dyn FnMut(usize, &Row) -> Result<()>,
) -> Result<()> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let name = path.display().to_string();
    let bad = |m: String| Error::Parts(format!("{name}: {m}"));
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let reader = SerializedFileReader::new(file)
        .map_err(|e| bad(format!("not a Parquet part of a map ({e})")))?;
    let zrp = has_zrp(grid);
    let cols = columns_full(meta.limits, &meta.modes, zrp, meta.wrench.is_some());
    let want = parquet::schema::parser::parse_message_type(&parquet_schema(&cols))?;
    let have = reader.metadata().file_metadata().schema_descr();
    let leaf = |t: &parquet::schema::types::Type| {
        (
            t.name().to_string(),
            t.is_primitive().then(|| t.get_physical_type()),
            t.get_basic_info().repetition(),
        )
    };
    let same = have.num_columns() == want.get_fields().len()
        && have
            .columns()
            .iter()
            .zip(want.get_fields())
            .all(|(c, w)| leaf(c.self_type()) == leaf(w));
    if !same {
        return Err(bad("not the columns of this map's parts".into()));
    }
    let rows = reader.metadata().file_metadata().num_rows();
    if usize::try_from(rows).ok() != Some(range.len()) {
        return Err(bad(format!(
            "{rows} rows, part {}/{} has {}",
            meta.shard.index,
            meta.shard.count,
            range.len()
        )));
    }
    let mut text = RowText::with_zrp(meta.limits, meta.modes.0.len(), zrp)
        .with_wrench(meta.wrench.as_ref().map(|_| meta.modes.0.len()));
    let mut line = Vec::with_capacity(256);
    let iter = reader
        .get_row_iter(None)
        .map_err(|e| bad(format!("cannot read the rows ({e})")))?;
    let mut p = range.start;
    for (k, rec) in iter.enumerate() {
        let at = |m: String| bad(format!("row {}: {m}", k + 1));
        let rec = rec.map_err(|e| at(format!("cannot read ({e})")))?;
        if p >= range.end {
            return Err(at("more rows than the footer says".into()));
        }
        let f: Vec<&Field> = rec.get_column_iter().map(|(_, f)| f).collect();
        if f.len() != cols.len() {
            return Err(at(format!(
                "{} columns, the map has {}",
                f.len(),
                cols.len()
            )));
        }
        let mut row = Row {
            x: 0.0,
            y: 0.0,
            phi: 0.0,
            zrp: [0.0; 3],
            r: parafault::map::PoseResult::default(),
        };
        // first the nulls and types, then the values through the checks of map.csv
        let mut wrench_feasible_set = false;
        let reachable = matches!(
            cols.iter()
                .zip(&f)
                .find(|(c, _)| c.data == crate::map::ColumnData::Reachable),
            Some((_, Field::Bool(true)))
        );
        for (c, v) in cols.iter().zip(&f) {
            use crate::map::ColumnData as D;
            let what = |m: &str| at(format!("{}: {m}", c.name));
            let optional = !matches!(c.data, D::X | D::Y | D::Phi | D::Zrp(_) | D::Reachable);
            if optional && !reachable && !matches!(v, Field::Null) {
                return Err(what("a value in an unreachable row"));
            }
            let count = |v: &Field| match v {
                Field::Int(n) => {
                    u32::try_from(*n).map_err(|_| what(&format!("{n} is not a count")))
                }
                _ => Err(what("not an int32")),
            };
            let double = |v: &Field| match v {
                Field::Double(x) => Ok(*x),
                _ => Err(what("not a double")),
            };
            let boolean = |v: &Field| match v {
                Field::Bool(b) => Ok(*b),
                _ => Err(what("not a boolean")),
            };
            let r = &mut row.r;
            match (c.data, v) {
                (D::NFullLimited | D::MinScale | D::SingleFaultTolerantLimited, Field::Null) => {}
                (D::ModeNFull(_) | D::ModeTolerant(_), Field::Null) => {}
                // --wrench: null where a reachable pose has no wrench result or scale
                (
                    D::WrenchFeasible
                    | D::WrenchScale
                    | D::WrenchModeNFull(_)
                    | D::WrenchModeTolerant(_),
                    Field::Null,
                ) => {}
                (_, Field::Null) if optional && !reachable => {}
                (_, Field::Null) => return Err(what("null in a reachable row")),
                (D::X, v) => row.x = double(v)?,
                (D::Y, v) => row.y = double(v)?,
                (D::Phi, v) => row.phi = double(v)?,
                (D::Zrp(i), v) => row.zrp[i.min(2)] = double(v)?,
                (D::Reachable, v) => r.reachable = boolean(v)?,
                (D::WorstSigmaMin, v) => r.worst_sigma_min = double(v)?,
                (D::MinRelativeManipulability, v) => r.min_relative_manipulability = double(v)?,
                (D::NFull, v) => r.n_full = count(v)?,
                (D::SingleFaultTolerant, v) => r.all_single_full = boolean(v)?,
                (D::NFullLimited, v) => r.n_full_limited = Some(count(v)?),
                (D::MinScale, v) => r.min_scale = Some(double(v)?),
                (D::SingleFaultTolerantLimited, v) => r.all_single_full_limited = Some(boolean(v)?),
                (D::ModeNFull(i), v) => {
                    let m = r.modes.get_mut(i).ok_or_else(|| what("no such mode"))?;
                    m.get_or_insert_with(Default::default).n_full = count(v)?;
                }
                (D::ModeTolerant(i), v) => {
                    let m = r.modes.get_mut(i).ok_or_else(|| what("no such mode"))?;
                    m.get_or_insert_with(Default::default).tolerant = boolean(v)?;
                }
                (D::WrenchFeasible, v) => {
                    r.wrench.get_or_insert_with(Default::default).feasible = boolean(v)?;
                    wrench_feasible_set = true;
                }
                (D::WrenchScale, v) => {
                    r.wrench.get_or_insert_with(Default::default).scale = Some(double(v)?);
                }
                (D::WrenchModeNFull(i), v) => {
                    let w = r.wrench.get_or_insert_with(Default::default);
                    let m = w.modes.get_mut(i).ok_or_else(|| what("no such mode"))?;
                    m.get_or_insert_with(Default::default).n_full = count(v)?;
                }
                (D::WrenchModeTolerant(i), v) => {
                    let w = r.wrench.get_or_insert_with(Default::default);
                    let m = w.modes.get_mut(i).ok_or_else(|| what("no such mode"))?;
                    m.get_or_insert_with(Default::default).tolerant = boolean(v)?;
                }
            }
        }
        // a wrench result has its wrench_feasible cell (the others may be null)
        if row.r.wrench.is_some() && !wrench_feasible_set {
            return Err(at(
                "wrench_feasible: null where the other wrench columns are not".into(),
            ));
        }
        // a mode's two columns are null together
        for (i, pair) in cols
            .iter()
            .zip(&f)
            .filter(|(c, _)| {
                matches!(
                    c.data,
                    crate::map::ColumnData::ModeNFull(_) | crate::map::ColumnData::ModeTolerant(_)
                )
            })
            .collect::<Vec<_>>()
            .chunks(2)
            .enumerate()
        {
            if let [(_, a), (_, b)] = pair {
                if matches!(a, Field::Null) != matches!(b, Field::Null) {
                    return Err(at(format!(
                        "mode {}: one of its two columns is null",
                        i + 1
                    )));
                }
            }
        }
        line.clear();
        text.format(&row, &mut line);
        let l = std::str::from_utf8(&line).unwrap_or_default().trim_end();
        let row = crate::merge::read_row(l, meta, grid, p).map_err(at)?;
        each(p, &row)?;
        p += 1;
    }
    if p != range.end {
        return Err(bad(format!(
            "{} rows, the footer says {}",
            p - range.start,
            range.len()
        )));
    }
    Ok(())
}

/// Writes part `meta.shard` of the map `meta` over `grid` into dataset directory `dir`
/// (part and statistics, atomically, as [`write_part`] does) from the rows of the Parquet
/// part `src`, each checked by [`read_part_rows`]; the statistics are counted from the
/// rows, not read from the source. The part has the bytes of the part a single run
/// writes.
///
/// # Errors
///
/// As [`read_part_rows`]; a file that cannot be written.
pub fn copy_part(dir: &Path, src: &Path, meta: MapMeta, grid: &PoseGrid) -> Result<PartSummary> {
    let poses = grid.len();
    let shard = Shard::new(meta.shard.index, meta.shard.count)
        .map_err(|e| Error::Parts(format!("{}: {e}", src.display())))?;
    let range = shard.range(poses);
    let m = meta.clone();
    write_part_with(dir, meta, grid, range, |w, range| {
        read_part_rows(src, &m, grid, range, &mut |p, row| w.push(p, row))
    })
}
