//! `parafault map-merge`: joins the output directories of `map --shard I/N` (x-y or N-D
//! `--grid` maps) into the files a single run writes, or the directories of
//! `map --format dataset` (each with one or more parts) into the dataset a single
//! `--format dataset --parts N` run writes. The parts must be of one map (same model, grid, twist, failure
//! sets, tolerances) and together hold every part 1..N once; their rows are streamed in
//! order through the writers of `map`, so the result equals a single run's. Nothing of a
//! part is trusted ([`parafault_io::merge`]): the sizes in its `summary.json` are checked
//! before anything is allocated, every row of `map.csv` against the grid point of its
//! place and the domain of each column, every row of `sets.csv` against the reachable
//! poses of `map.csv`; the heatmaps draw the base points the summary records, not those of
//! a model looked up by name. A bad part is exit 2 with one line naming the file and line.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use parafault::map::Shard;
use parafault_io::dataset::{copy_part, part_name, read_parts, STATS_DIR};
use parafault_io::map::{
    columns_full, csv_header, has_zrp, read_meta, MapMeta, ShardMeta, Writers, SETS_HEADER,
};
use parafault_io::merge::{checked_grid, read_row, read_set_row};

use crate::cli::MapMergeArgs;
use crate::input::bad;
use crate::outln;

/// What must agree between parts: the metadata without the shard (set to the whole map,
/// `1/1`, as the merged summary has it); the `--modes` and their single failures among it
/// (their per-part counts and fractions are not metadata).
fn identity(m: &MapMeta) -> MapMeta {
    MapMeta {
        shard: ShardMeta { count: 1, index: 1 },
        ..m.clone()
    }
}

/// Longest line of a part's `map.csv` or `sets.csv` (a map row is under 300 bytes).
const MAX_LINE: usize = 4096;

/// The lines of one file of a part, as text, numbered from 1 for the messages: a line that
/// is not UTF-8, longer than [`MAX_LINE`] or cut off before its newline is bad input.
struct Lines {
    r: BufReader<File>,
    name: String,
    no: usize,
    buf: Vec<u8>,
}

impl Lines {
    fn open(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let file = File::open(path).map_err(|e| bad(format!("{name}: {e}")))?;
        Ok(Lines {
            r: BufReader::new(file),
            name,
            no: 0,
            buf: Vec::new(),
        })
    }

    /// Reads the next line ([`Lines::line`]); `false` at the end of the file.
    fn advance(&mut self) -> Result<bool> {
        self.buf.clear();
        let n = (&mut self.r)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut self.buf)
            .with_context(|| format!("cannot read {}", self.name))?;
        if n == 0 {
            return Ok(false);
        }
        self.no += 1;
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        } else if n > MAX_LINE {
            return Err(self.bad(format!("a line longer than {MAX_LINE} bytes")));
        } else {
            return Err(self.bad("the last line is cut off (no newline): a truncated file"));
        }
        if std::str::from_utf8(&self.buf).is_err() {
            return Err(self.bad("not text (a binary file?)"));
        }
        Ok(true)
    }

    /// The line last read, without its newline (checked UTF-8 by [`Lines::advance`]).
    fn line(&self) -> &str {
        std::str::from_utf8(&self.buf).unwrap_or_default()
    }

    /// Bad input at the current line.
    fn bad(&self, what: impl std::fmt::Display) -> anyhow::Error {
        bad(format!("{}:{}: {what}", self.name, self.no))
    }
}

/// Sorts `parts` by shard and checks that they are the parts 1..N of one map, each once;
/// returns the metadata of the whole map (shard 1/1).
fn check_parts(parts: &mut [(Shard, PathBuf, MapMeta)]) -> Result<MapMeta> {
    parts.sort_by_key(|p| p.0.index);
    let Some(head) = parts.first() else {
        return Err(bad("map-merge: no parts given"));
    };
    let first = identity(&head.2);
    let count = head.0.count;
    for (k, (sh, d, s)) in parts.iter().enumerate() {
        if identity(s) != first || sh.count != count {
            return Err(bad(format!(
                "{}: not a part of the same map as {}",
                d.display(),
                head.1.display()
            )));
        }
        if sh.index != k + 1 {
            return Err(bad(format!(
                "part {} of {count} is missing or given twice",
                k + 1
            )));
        }
    }
    if parts.len() != count {
        let n = parts.len();
        return Err(bad(format!(
            "{n} {} given, the map has {count}",
            if n == 1 { "part" } else { "parts" }
        )));
    }
    Ok(first)
}

/// Runs the command.
pub fn run(a: &MapMergeArgs) -> Result<()> {
    let datasets = a
        .parts
        .iter()
        .filter(|d| d.join(STATS_DIR).is_dir())
        .count();
    if datasets > 0 {
        if datasets < a.parts.len() {
            return Err(bad(
                "map-merge: give map directories or --format dataset directories, not both",
            ));
        }
        return run_dataset(a);
    }
    let mut parts = Vec::new();
    for d in &a.parts {
        let s = read_meta(d).map_err(|e| bad(e.to_string()))?;
        // Sizes first: nothing is allocated from a summary before it is checked.
        checked_grid(&s).map_err(|e| bad(format!("{}: {e}", d.join("summary.json").display())))?;
        let shard = Shard::new(s.shard.index, s.shard.count)
            .map_err(|e| bad(format!("{}: {e}", d.display())))?;
        parts.push((shard, d.clone(), s));
    }
    let first = check_parts(&mut parts)?;
    let count = first_count(&parts);
    let grid = checked_grid(&first).map_err(|e| bad(format!("summary.json: {e}")))?;
    let plane = first
        .grid()
        .map_err(|e| bad(format!("summary.json: grid: {e}")))?;
    let sets = first.sets_per_pose;
    let legs = first.base_points.len();
    let header = csv_header(&columns_full(
        first.limits,
        &first.modes,
        has_zrp(&grid),
        first.wrench.is_some(),
    ));
    let meta = first.clone();
    let stats = crate::atomic::write_dir(&a.out, |dir| {
        let mut w = Writers::new(
            dir,
            grid.clone(),
            sets,
            first.limits,
            &first.modes,
            first.wrench.as_ref(),
        )?;
        let mut sets_out = if first.per_set {
            let mut out = BufWriter::new(
                File::create(dir.join("sets.csv")).context("cannot create sets.csv")?,
            );
            writeln!(out, "{SETS_HEADER}").context("sets.csv")?;
            Some(out)
        } else {
            None
        };
        for (sh, d, _) in &parts {
            let range = sh.range(grid.len());
            let mut rows = Lines::open(&d.join("map.csv"))?;
            if !rows.advance()? || rows.line() != header {
                return Err(rows.bad("not the header of this map's map.csv"));
            }
            let mut set_rows = match first.per_set {
                true => {
                    let mut l = Lines::open(&d.join("sets.csv"))?;
                    if !l.advance()? || l.line() != SETS_HEADER {
                        return Err(l.bad("not the header of a sets.csv"));
                    }
                    Some(l)
                }
                false => None,
            };
            for p in range.clone() {
                if !rows.advance()? {
                    return Err(rows.bad(format!(
                        "the file ends after {} of the {} rows of part {}",
                        p - range.start,
                        range.len(),
                        sh.index
                    )));
                }
                let row = read_row(rows.line(), &first, &grid, p).map_err(|e| rows.bad(e))?;
                w.push(p, &row)?;
                // The sets of a reachable pose: `sets_per_pose` rows of that pose.
                if let (Some(l), Some(out), true) =
                    (set_rows.as_mut(), sets_out.as_mut(), row.r.reachable)
                {
                    for _ in 0..sets {
                        if !l.advance()? {
                            return Err(l.bad(format!(
                                "the file ends before the {sets} failure sets of pose {p}"
                            )));
                        }
                        let pose = read_set_row(l.line(), legs).map_err(|e| l.bad(e))?;
                        if pose != p {
                            return Err(l.bad(format!(
                                "pose {pose} where map.csv has the sets of reachable pose {p}"
                            )));
                        }
                        writeln!(out, "{}", l.line()).context("sets.csv")?;
                    }
                }
            }
            if rows.advance()? {
                return Err(rows.bad(format!(
                    "more rows than the {} of part {}",
                    range.len(),
                    sh.index
                )));
            }
            if let Some(l) = set_rows.as_mut() {
                if l.advance()? {
                    return Err(
                        l.bad("a row past the failure sets of the reachable poses of map.csv")
                    );
                }
            }
        }
        if let Some(mut out) = sets_out {
            out.flush().context("sets.csv")?;
        }
        // The `--modes` tallies (and so their fractions) recounted over the whole grid.
        let modes = std::mem::take(&mut w.modes);
        let wrench = w.wrench.take();
        let stats = w.finish()?;
        parafault_io::map::finish_dir(
            dir,
            &meta,
            0..grid.len(),
            &stats,
            &modes,
            wrench.as_ref(),
            (&plane, &grid),
            1,
        )?;
        Ok(stats)
    })?;
    outln!(
        "{} poses from {} {} -> {}",
        stats.poses,
        count,
        if count == 1 { "part" } else { "parts" },
        a.out.display()
    );
    Ok(())
}

/// The number of parts of checked `parts`.
fn first_count(parts: &[(Shard, PathBuf, MapMeta)]) -> usize {
    parts.first().map_or(0, |p| p.0.count)
}

/// `map-merge` of `--format dataset` directories: every part of every directory (its
/// `_stats/part-*.json` says which part of which map it is; sizes checked before anything
/// is allocated), the parts 1..N of one map each once, each Parquet part read row by row,
/// checked, written again and counted anew into `--out`, then the merged summary.json:
/// the directory a single `--format dataset --parts N` run writes, byte for byte.
fn run_dataset(a: &MapMergeArgs) -> Result<()> {
    let mut parts = Vec::new();
    for d in &a.parts {
        let found = read_parts(d).map_err(|e| bad(e.to_string()))?;
        if found.is_empty() {
            return Err(bad(format!("{}: no part in {STATS_DIR}", d.display())));
        }
        for p in found {
            checked_grid(&p.meta).map_err(|e| {
                bad(format!(
                    "{}: part {}: {e}",
                    d.join(STATS_DIR).display(),
                    p.meta.shard.index
                ))
            })?;
            let shard = Shard::new(p.meta.shard.index, p.meta.shard.count)
                .map_err(|e| bad(format!("{}: {e}", d.display())))?;
            parts.push((shard, d.clone(), p.meta));
        }
    }
    let first = check_parts(&mut parts)?;
    let count = first_count(&parts);
    let grid = checked_grid(&first).map_err(|e| bad(format!("summary.json: {e}")))?;
    let text = crate::atomic::write_dir(&a.out, |dir| {
        for (sh, d, meta) in &parts {
            let src = d.join(part_name(sh.index, sh.count));
            copy_part(dir, &src, meta.clone(), &grid).map_err(|e| match e {
                parafault_io::Error::Parts(m) => bad(m),
                other => anyhow::Error::new(other),
            })?;
        }
        Ok(parafault_io::dataset::finish_dataset(dir)?)
    })?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    outln!(
        "{} poses from {count} dataset {} -> {}",
        v["poses"],
        if count == 1 { "part" } else { "parts" },
        a.out.display()
    );
    Ok(())
}
