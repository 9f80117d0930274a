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
//! retried on another machine) replaces itself with the same bytes. The merge of the
//! statistics sorts the parts by shard first, so they combine in any order with the same
//! result; the counts, histograms and marginals are those of a single run, the sums
//! behind the histogram means are added part by part (their last bits may differ from a
//! single `parafault map` run, which adds pose by pose).

use std::path::{Path, PathBuf};

use parafault::manipulator::Manipulator;
use parafault::map::accum::MapStats;
use parafault::map::{Shard, Sweep};
use serde::{Deserialize, Serialize};

use crate::map::{
    summary_text, summary_with, MapMeta, ModeColumn, Row, ShardMeta, WrenchColumns, Writers,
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
    rows: &[Row],
) -> Result<PartSummary> {
    write_part_with(dir, meta, grid, range, |w, range| {
        for (k, row) in rows.iter().enumerate() {
            w.push(range.start + k, row)?;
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
        let mut w = Writers::parquet_only_with(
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

/// The metadata of the whole map and its merged statistics and `--modes` tallies from
/// `parts` given in any order: sorted by shard, checked to be the parts `1..=N` of one
/// map (same metadata but for the shard, contiguous ranges covering every pose).
///
/// # Errors
///
/// [`Error::Parts`] naming what does not fit.
pub fn merge_parts(parts: Vec<PartSummary>) -> Result<(MapMeta, MapStats, Vec<ModeColumn>)> {
    merge_parts_with(parts).map(|(meta, stats, modes, _)| (meta, stats, modes))
}

/// [`merge_parts`], and the `--wrench` tallies summed over the parts (`None` without
/// `--wrench`; the per-pose values of the heatmaps are not in the parts' statistics).
///
/// # Errors
///
/// As [`merge_parts`]; parts with and without wrench tallies.
#[allow(clippy::type_complexity)]
pub fn merge_parts_with(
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
    let (meta, stats, modes, wrench) = merge_parts_with(parts)?;
    let poses = stats.poses as usize;
    summary_text(&summary_with(
        &meta,
        0,
        poses,
        &stats,
        &modes,
        wrench.as_ref(),
    ))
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
