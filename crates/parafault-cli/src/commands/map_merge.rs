//! `parafault map-merge`: joins the output directories of `map --shard I/N` into the files
//! a single run writes. The parts must be of one map (same model, grid, twist, failure
//! sets, tolerances) and together hold every part 1..N once; their rows are streamed in
//! order through the writers of `map`, so the result equals a single run's.

use std::io::{BufRead, Write};

use anyhow::{Context, Result};
use parafault::map::Shard;
use parafault_io::map::{parse_row, read_meta, MapMeta, ShardMeta, Writers, SETS_HEADER};

use crate::cli::MapMergeArgs;
use crate::commands::map::finish_dir;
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

/// Runs the command.
pub fn run(a: &MapMergeArgs) -> Result<()> {
    let mut parts = Vec::new();
    for d in &a.parts {
        let s = read_meta(d).map_err(|e| bad(e.to_string()))?;
        let shard = Shard::new(s.shard.index, s.shard.count)
            .map_err(|e| bad(format!("{}: {e}", d.display())))?;
        parts.push((shard, d.clone(), s));
    }
    parts.sort_by_key(|p| p.0.index);
    let first = identity(&parts[0].2);
    let count = parts[0].0.count;
    for (k, (sh, d, s)) in parts.iter().enumerate() {
        if identity(s) != first || sh.count != count {
            return Err(bad(format!(
                "{}: not a part of the same map as {}",
                d.display(),
                parts[0].1.display()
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
        return Err(bad(format!(
            "{} parts given, the map has {count}",
            parts.len()
        )));
    }
    let grid = first
        .grid()
        .map_err(|e| bad(format!("summary.json: {e}")))?;
    let sets = first.sets_per_pose;
    let legs = parafault::model::load(&first.model)
        .map(|m| m.legs().to_vec())
        .unwrap_or_default();
    let meta = first.clone();
    let stats = crate::atomic::write_dir(&a.out, |dir| {
        let limits = first.limits;
        let mut w = Writers::new(dir, grid, sets, limits, &first.modes)?;
        let n_modes = first.modes.0.len();
        let mut p = 0usize;
        for (sh, d, _) in &parts {
            let range = sh.range(grid.len());
            let path = d.join("map.csv");
            let name = path.display().to_string();
            let file = std::fs::File::open(&path).map_err(|e| bad(format!("{name}: {e}")))?;
            let mut lines = std::io::BufReader::new(file).lines();
            lines.next().transpose().with_context(|| name.clone())?;
            for (no, line) in lines.enumerate() {
                let line = line.with_context(|| name.clone())?;
                let row = parse_row(&line, n_modes)
                    .ok_or_else(|| bad(format!("{name}:{}: not a map row: '{line}'", no + 2)))?;
                w.push(p, &row)?;
                p += 1;
            }
            if p != range.end {
                return Err(bad(format!(
                    "{name}: holds {} rows, part {} should end at row {}",
                    p - range.start.min(p),
                    sh.index,
                    range.end
                )));
            }
        }
        // The `--modes` tallies (and so their fractions) recounted over the whole grid.
        let modes = std::mem::take(&mut w.modes);
        let stats = w.finish()?;
        if first.per_set {
            // Pose indices in sets.csv are global: the parts concatenate.
            let mut out = std::io::BufWriter::new(
                std::fs::File::create(dir.join("sets.csv")).context("cannot create sets.csv")?,
            );
            writeln!(out, "{SETS_HEADER}")?;
            for (_, d, _) in &parts {
                let path = d.join("sets.csv");
                let file = std::fs::File::open(&path)
                    .map_err(|e| bad(format!("{}: {e}", path.display())))?;
                for line in std::io::BufReader::new(file).lines().skip(1) {
                    writeln!(out, "{}", line.with_context(|| path.display().to_string())?)?;
                }
            }
            out.flush().context("sets.csv")?;
        }
        finish_dir(dir, &meta, 0..grid.len(), &stats, &modes, &legs, &grid, 1)?;
        Ok(stats)
    })?;
    outln!(
        "{} poses from {} parts -> {}",
        stats.poses,
        count,
        a.out.display()
    );
    Ok(())
}
