//! `parafault map-merge`: joins the output directories of `map --shard I/N` into the files
//! a single run writes. The parts must be of one map (same model, grid, twist, failure
//! sets, tolerances) and together hold every part 1..N once; their rows are streamed in
//! order through the writers of `map`, so the result equals a single run's.

use std::io::{BufRead, Write};

use anyhow::{Context, Result};
use parafault::map::{Axis, Grid, ModeResult, PoseResult, Shard};
use serde_json::Value;

use crate::cli::MapMergeArgs;
use crate::commands::map::{add_modes_summary, finish_dir, Row, Writers, SETS_HEADER};
use crate::input::bad;
use crate::outln;

fn read_summary(dir: &std::path::Path) -> Result<Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        bad(format!(
            "{}: {e} (not the output of `parafault map`?)",
            path.display()
        ))
    })?;
    serde_json::from_str(&text).map_err(|e| bad(format!("{}: {e}", path.display())))
}

/// The `--modes` of a map's summary.json (empty without).
fn mode_names(v: &Value) -> Vec<String> {
    v["modes"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|m| m.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

/// What must agree between parts: the summary without the per-part fields (the
/// `--modes` counts and fractions among them).
fn identity(v: &Value) -> Value {
    let modes = mode_names(v);
    let mut v = v.clone();
    if let Some(o) = v.as_object_mut() {
        for m in &modes {
            o.remove(&format!("tolerant_{m}"));
            o.remove(&format!("fraction_tolerant_{m}"));
        }
        for k in [
            "shard",
            "poses",
            "pose_range",
            "reachable",
            "single_fault_tolerant",
            "fraction_single_fault_tolerant",
            "single_fault_tolerant_within_limits",
            "fraction_single_fault_tolerant_within_limits",
            "distributions",
        ] {
            o.remove(k);
        }
    }
    v
}

fn axis(v: &Value) -> Result<Axis> {
    let f = |k: &str| {
        v[k].as_f64()
            .ok_or_else(|| bad(format!("summary.json: grid axis lacks {k}")))
    };
    Axis::new(f("min")?, f("max")?, f("n")? as usize).map_err(|e| bad(format!("summary.json: {e}")))
}

/// One row of map.csv with `modes` pairs of `--modes` columns at the end
/// (`n_full_<mode>,tolerant_<mode>`).
fn parse_row(line: &str, file: &str, no: usize, modes: usize) -> Result<Row> {
    let all: Vec<&str> = line.split(',').collect();
    let msg = || bad(format!("{file}:{no}: not a map row: '{line}'"));
    let Some(base) = all.len().checked_sub(2 * modes) else {
        return Err(msg());
    };
    let (f, mode_cells) = all.split_at(base);
    if f.len() != 8 && f.len() != 11 {
        return Err(msg());
    }
    let mut mode_results: [Option<ModeResult>; 3] = Default::default();
    for (slot, pair) in mode_results.iter_mut().zip(mode_cells.chunks(2)) {
        *slot = match pair {
            ["", ""] => None,
            [n, t] => Some(ModeResult {
                n_full: n.parse().map_err(|_| msg())?,
                tolerant: match *t {
                    "true" => true,
                    "false" => false,
                    _ => return Err(msg()),
                },
            }),
            _ => return Err(msg()),
        };
    }
    let num = |s: &str| s.parse::<f64>().map_err(|_| msg());
    let reachable = match f[3] {
        "true" => true,
        "false" => false,
        _ => return Err(msg()),
    };
    let r = if reachable {
        PoseResult {
            reachable,
            worst_sigma_min: num(f[4])?,
            min_relative_manipulability: num(f[5])?,
            n_full: f[6].parse().map_err(|_| msg())?,
            all_single_full: f[7] == "true",
            n_full_limited: if f.len() > 8 && !f[8].is_empty() {
                Some(f[8].parse().map_err(|_| msg())?)
            } else {
                None
            },
            min_scale: if f.len() > 9 && !f[9].is_empty() {
                Some(num(f[9])?)
            } else {
                None
            },
            all_single_full_limited: if f.len() > 10 && !f[10].is_empty() {
                Some(f[10] == "true")
            } else {
                None
            },
            modes: mode_results,
        }
    } else {
        PoseResult::default()
    };
    Ok(Row {
        x: num(f[0])?,
        y: num(f[1])?,
        phi: num(f[2])?,
        r,
    })
}

/// Runs the command.
pub fn run(a: &MapMergeArgs) -> Result<()> {
    let mut parts = Vec::new();
    for d in &a.parts {
        let s = read_summary(d)?;
        let idx = s["shard"]["index"].as_u64().unwrap_or(0) as usize;
        let cnt = s["shard"]["count"].as_u64().unwrap_or(0) as usize;
        let shard = Shard::new(idx, cnt).map_err(|e| bad(format!("{}: {e}", d.display())))?;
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
    let grid = Grid {
        x: axis(&first["grid"]["x"])?,
        y: axis(&first["grid"]["y"])?,
    };
    let sets = first["sets_per_pose"].as_u64().unwrap_or(0) as usize;
    let model_name = first["model"].as_str().unwrap_or_default().to_string();
    let legs = parafault::model::load(&model_name)
        .map(|m| m.legs().to_vec())
        .unwrap_or_default();
    let mut meta = first.clone();
    meta["shard"] = serde_json::json!({"index": 1, "count": 1});
    let stats = crate::atomic::write_dir(&a.out, |dir| {
        let limits = first["limits"].as_bool().unwrap_or(false);
        let modes: Vec<(String, u32)> = mode_names(&first)
            .into_iter()
            .map(|m| {
                let singles = first[format!("singles_{m}")].as_u64().unwrap_or(0) as u32;
                (m, singles)
            })
            .collect();
        let n_modes = modes.len();
        let mut w = Writers::with_modes(dir, grid, sets, limits, modes)?;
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
                w.push(p, &parse_row(&line, &name, no + 2, n_modes)?)?;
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
        let mode_columns = std::mem::take(&mut w.modes);
        let stats = w.finish()?;
        if !mode_columns.is_empty() {
            // The fractions of summary.json recomputed over the whole grid.
            add_modes_summary(&mut meta, &mode_columns, stats.reachable);
        }
        if first["per_set"].as_bool().unwrap_or(false) {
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
        finish_dir(dir, &meta, 0..grid.len(), &stats, &legs, &grid, 1)?;
        for m in &mode_columns {
            crate::commands::map_plot::mode_heatmap(
                &dir.join(format!("recoverable_{}.png", m.name)),
                m,
                &grid,
                &legs,
                0,
            )?;
        }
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
