//! The checks `parafault map-merge` runs on the parts it joins (issue 13): the sizes in a
//! part's `summary.json` before anything is allocated from them, every `map.csv` row
//! against the grid point the summary puts at its place and against the domain of each
//! column, and every `sets.csv` row against the map rows of its part.
//!
//! The values are those of [`parafault::map::PoseResult`] (eq. 14-15 verdicts, sec. 4
//! measures: `sigma_min` of the jammed Jacobian `J_f` and the relative manipulability are
//! finite and non-negative, counts are at most the failure sets per pose) at grid points
//! in the base frame (m) with the orientation in rad. A message names the column and the
//! value; the caller adds the file and the line.

use parafault::map::{ModeResult, PoseGrid, PoseResult, WrenchResult};

use crate::map::{has_zrp, MapMeta, Row};

/// Most failure sets per pose a map can have: [`parafault::model::MAX_LEGS`] legs of at
/// most 16 joints (failure sets are 16-bit masks), each with at most `2^16 - 1` non-empty
/// sets.
pub const MAX_SETS_PER_POSE: usize = parafault::model::MAX_LEGS * 0xFFFF;

/// Most `--modes` columns of a map (`jam`, `free`, `broken`).
pub const MAX_MODES: usize = 3;

/// The pose grid of the map `m` describes (x-y or N-D), once its sizes are checked: the
/// grid itself (finite axes over distinct coordinates of the model, at most
/// [`parafault::map::MAX_POSES`] poses), at most [`MAX_SETS_PER_POSE`]
/// failure sets per pose, between 1 and [`parafault::model::MAX_LEGS`] base points (finite),
/// at most [`MAX_MODES`] modes, a finite orientation, twist and fixed coordinates, and a
/// shard count of at most the number of poses.
///
/// # Errors
///
/// A message naming the key of `summary.json` that is out of range.
pub fn checked_grid(m: &MapMeta) -> Result<PoseGrid, String> {
    m.grid().map_err(|e| format!("grid: {e}"))?;
    if m.grid.axes.as_ref().is_some_and(|a| a.len() > 6) {
        return Err("grid: more than 6 axes".into());
    }
    let grid = m.pose_grid().map_err(|e| format!("grid: {e}"))?;
    let poses = grid.checked_len().map_err(|e| format!("grid: {e}"))?;
    if m.sets_per_pose == 0 || m.sets_per_pose > MAX_SETS_PER_POSE {
        return Err(format!(
            "sets_per_pose: {} is not between 1 and {MAX_SETS_PER_POSE}",
            m.sets_per_pose
        ));
    }
    if m.max_failures == 0 || m.max_failures > 16 {
        return Err(format!(
            "max_failures: {} is not between 1 and 16",
            m.max_failures
        ));
    }
    if m.base_points.is_empty() || m.base_points.len() > parafault::model::MAX_LEGS {
        return Err(format!(
            "base_points: {} points, not between 1 and {}",
            m.base_points.len(),
            parafault::model::MAX_LEGS
        ));
    }
    if m.base_points.iter().flatten().any(|v| !v.is_finite()) {
        return Err("base_points: a non-finite coordinate".into());
    }
    if m.modes.0.len() > MAX_MODES {
        return Err(format!(
            "modes: {} modes, at most {MAX_MODES}",
            m.modes.0.len()
        ));
    }
    if !m.phi_rad.is_finite() {
        return Err("phi_rad: not finite".into());
    }
    if m.fixed_coordinates.len() > 6 || m.fixed_coordinates.iter().any(|v| !v.is_finite()) {
        return Err("fixed_coordinates: more than 6 or not finite".into());
    }
    if let Some(t) = &m.twist {
        if t.len() > 6 || t.iter().any(|v| !v.is_finite()) {
            return Err("twist: more than 6 components or not finite".into());
        }
    }
    if let Some(w) = &m.wrench {
        if w.wrench.len() > 6 || w.wrench.iter().any(|v| !v.is_finite()) {
            return Err("wrench.wrench: more than 6 components or not finite".into());
        }
        let names: Vec<&str> = m.modes.0.iter().map(|x| x.name.as_str()).collect();
        if w.singles.len() != names.len() || names.iter().any(|n| !w.singles.contains_key(*n)) {
            return Err("wrench.singles: not one entry per mode of modes".into());
        }
    }
    if m.shard.count == 0 || m.shard.count > poses || m.shard.index > m.shard.count {
        return Err(format!(
            "shard: {}/{} is not a part of {poses} poses",
            m.shard.index, m.shard.count
        ));
    }
    Ok(grid)
}

/// `true` or `false`, nothing else (`banana` is not false).
fn boolean(col: &str, s: &str) -> Result<bool, String> {
    match s {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(format!("{col}: '{s}' is not true or false")),
    }
}

/// A finite, non-negative number.
fn measure(col: &str, s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(v) => Err(format!("{col}: {v} is not a finite non-negative value")),
        Err(_) => Err(format!("{col}: '{s}' is not a number")),
    }
}

/// A count of at most `max`.
fn count(col: &str, s: &str, max: usize) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(v) if v as usize <= max => Ok(v),
        Ok(v) => Err(format!("{col}: {v} is more than the {max} possible")),
        Err(_) => Err(format!("{col}: '{s}' is not a count")),
    }
}

/// A finite coordinate.
fn coordinate(col: &str, s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{col}: {v} is not finite")),
        Err(_) => Err(format!("{col}: '{s}' is not a number")),
    }
}

/// The row of `map.csv` line `line` of the map `m` at pose index `p` of `grid`, checked:
/// the number of columns (8, 11 with `--limits`, 2 more per `--modes` mode, 3 more
/// `z, roll, pitch` for a spatial N-D grid; with `--wrench` 2 more and again 2 per mode),
/// every pose coordinate bit for bit that of
/// pose `p` (the files hold the shortest round-trip decimals), each value in its domain (booleans `true`/`false`, measures
/// finite and non-negative, `n_full` at most `sets_per_pose`, a mode's count at most its
/// single failures) and an unreachable row's measure cells empty.
///
/// # Errors
///
/// A message naming the column and what is wrong with it.
pub fn read_row(line: &str, m: &MapMeta, grid: &PoseGrid, p: usize) -> Result<Row, String> {
    let all: Vec<&str> = line.split(',').collect();
    let base = if m.limits { 11 } else { 8 };
    let zrp = has_zrp(grid);
    // --wrench: wrench_feasible, wrench_scale and a pair per mode at the end (index in
    // the cells without z, roll, pitch)
    let wrench_at = base + 2 * m.modes.0.len();
    let want = wrench_at
        + if zrp { 3 } else { 0 }
        + m.wrench.as_ref().map_or(0, |_| 2 + 2 * m.modes.0.len());
    if all.len() != want {
        return Err(format!("{} columns, the map has {want}", all.len()));
    }
    // the z, roll, pitch cells of a spatial N-D row apart, the others as an x-y row's
    let (cells, zrp_cells): (Vec<&str>, &[&str]) = if zrp {
        ([&all[..3], &all[6..]].concat(), &all[3..6])
    } else {
        (all.clone(), &[])
    };
    let mut c = m.fixed_coordinates.clone();
    if c.len() < 3 {
        c.resize(3, 0.0);
    }
    grid.fill(p, &mut c);
    let (x, y, phi) = (c[0], c[1], *c.last().unwrap_or(&m.phi_rad));
    let rx = coordinate("x", cells[0])?;
    let ry = coordinate("y", cells[1])?;
    let rphi = coordinate("phi", cells[2])?;
    if rx.to_bits() != x.to_bits() || ry.to_bits() != y.to_bits() {
        let (ix, iy) = grid.plane_indices(p);
        return Err(format!(
            "x, y = {rx}, {ry} is not grid point ({ix}, {iy}) = {x}, {y} of the summary's grid"
        ));
    }
    if rphi.to_bits() != phi.to_bits() {
        return Err(if grid.varies(c.len() - 1) {
            format!("phi: {rphi} is not {phi}, the orientation of pose {p} of the grid")
        } else {
            format!("phi: {rphi} is not the map's phi_rad {phi}")
        });
    }
    let mut zrp_v = [0.0; 3];
    for (k, (name, cell)) in ["z", "roll", "pitch"].iter().zip(zrp_cells).enumerate() {
        let v = coordinate(name, cell)?;
        let want = c.get(2 + k).copied().unwrap_or(0.0);
        if v.to_bits() != want.to_bits() {
            return Err(format!(
                "{name}: {v} is not {want}, that of pose {p} of the grid"
            ));
        }
        zrp_v[k] = v;
    }
    let reachable = boolean("reachable", cells[3])?;
    if !reachable {
        if let Some(c) = cells[4..].iter().find(|c| !c.is_empty()) {
            return Err(format!("an unreachable row holds the value '{c}'"));
        }
        return Ok(Row {
            x,
            y,
            phi,
            zrp: zrp_v,
            r: PoseResult::default(),
        });
    }
    let sets = m.sets_per_pose;
    let opt = |k: usize| cells.get(k).filter(|c| !c.is_empty()).copied();
    let mut r = PoseResult {
        reachable,
        worst_sigma_min: measure("worst_sigma_min", cells[4])?,
        min_relative_manipulability: measure("min_relative_manipulability", cells[5])?,
        n_full: count("n_full", cells[6], sets)?,
        all_single_full: boolean("all_single_full", cells[7])?,
        ..PoseResult::default()
    };
    if m.limits {
        r.n_full_limited = opt(8)
            .map(|c| count("n_full_limited", c, sets))
            .transpose()?;
        r.min_scale = opt(9).map(|c| measure("min_scale", c)).transpose()?;
        r.all_single_full_limited = opt(10)
            .map(|c| boolean("all_single_full_limited", c))
            .transpose()?;
        if r.n_full_limited.is_some() != r.all_single_full_limited.is_some() {
            return Err(
                "n_full_limited and all_single_full_limited: one is empty, the other not".into(),
            );
        }
    }
    for (k, mode) in m.modes.0.iter().enumerate() {
        let (n, t) = (cells[base + 2 * k], cells[base + 2 * k + 1]);
        r.modes[k] = match (n, t) {
            ("", "") => None,
            _ => Some(ModeResult {
                n_full: count(&format!("n_full_{}", mode.name), n, mode.singles as usize)?,
                tolerant: boolean(&format!("tolerant_{}", mode.name), t)?,
            }),
        };
    }
    if let Some(w) = &m.wrench {
        r.wrench = match (cells[wrench_at], cells[wrench_at + 1]) {
            ("", "") => None,
            (f, _) => {
                let mut out = WrenchResult {
                    feasible: boolean("wrench_feasible", f)?,
                    scale: opt(wrench_at + 1)
                        .map(|c| measure("wrench_scale", c))
                        .transpose()?,
                    ..WrenchResult::default()
                };
                for (k, mode) in m.modes.0.iter().enumerate() {
                    let at = wrench_at + 2 + 2 * k;
                    let name = &mode.name;
                    out.modes[k] = match (cells[at], cells[at + 1]) {
                        ("", "") => None,
                        (n, t) => Some(ModeResult {
                            n_full: count(
                                &format!("n_full_wrench_{name}"),
                                n,
                                w.singles_of(name) as usize,
                            )?,
                            tolerant: boolean(&format!("tolerant_wrench_{name}"), t)?,
                        }),
                    };
                }
                Some(out)
            }
        };
    }
    Ok(Row {
        x,
        y,
        phi,
        zrp: zrp_v,
        r,
    })
}

/// The pose index of `sets.csv` line `line` of a map with `legs` legs, checked: 7 columns
/// (`pose,leg,jammed,rank,sigma_min,relative_manipulability,verdict`), a leg from 1 to
/// `legs`, joint names, a rank of at most 6, finite non-negative measures and the verdict
/// `full` or `partial`.
///
/// # Errors
///
/// A message naming the column and what is wrong with it.
pub fn read_set_row(line: &str, legs: usize) -> Result<usize, String> {
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != 7 {
        return Err(format!("{} columns, sets.csv has 7", cells.len()));
    }
    let pose: usize = cells[0]
        .parse()
        .map_err(|_| format!("pose: '{}' is not a pose index", cells[0]))?;
    match cells[1].parse::<usize>() {
        Ok(l) if (1..=legs).contains(&l) => {}
        _ => return Err(format!("leg: '{}' is not a leg from 1 to {legs}", cells[1])),
    }
    if cells[2].is_empty() || cells[2].split('+').any(str::is_empty) {
        return Err(format!("jammed: '{}' is not a list of joints", cells[2]));
    }
    count("rank", cells[3], 6)?;
    measure("sigma_min", cells[4])?;
    measure("relative_manipulability", cells[5])?;
    if !matches!(cells[6], "full" | "partial") {
        return Err(format!("verdict: '{}' is not full or partial", cells[6]));
    }
    Ok(pose)
}
