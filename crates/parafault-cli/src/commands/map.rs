//! `parafault map`: the fault-tolerance map of a workspace slice (README, `parafault map`). Poses are
//! computed in batches on a rayon pool and streamed, in grid order, to `map.csv`,
//! `map.parquet` (row groups of fixed size), fixed-bin histograms and a fixed-size
//! raster, so memory stays flat as the grid grows; the directory is written whole or not
//! at all.

use anyhow::Result;
use parafault::manipulator::Manipulator;
use parafault::map::{Axis, Grid, GridSpec, MapOptions, MapWrench, PoseGrid, Shard, Sweep};
use parafault::nalgebra::SVector;
use parafault_io::map::{metadata, MapFiles, SetsWriter, Writers};

use crate::cli::MapArgs;
use crate::input::{self, bad};
use crate::outln;
use crate::progress::Progress;

/// Upper bound of `--threads`: far above any core count this tool meets, low enough that a
/// typo (`--threads 100000`) is an error rather than an attempt to start that many threads.
const MAX_THREADS: usize = 1024;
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
    let phi = input::number("--phi", a.phi.as_deref().unwrap_or("0"), "degrees")?.to_radians();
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

/// Refuses, unless `force`, a map past the limits of [`parafault_io::size`].
fn check_size(
    flag: &str,
    poses: usize,
    sets_per_pose: usize,
    per_set: bool,
    force: bool,
) -> Result<()> {
    if force {
        return Ok(());
    }
    parafault_io::size::check_size(poses, sets_per_pose, per_set)
        .map_err(|e| bad(e.message(flag, "--force")))
}

/// The pose grid and fixed coordinates of `--grid`, or of the shorthand
/// `--x --y --phi --fix`, and the flag to name in messages about the grid's size.
fn pose_grid<const M: usize>(a: &MapArgs) -> Result<(PoseGrid, SVector<f64, M>, &'static str)> {
    let Some(text) = &a.grid else {
        let (Some(x), Some(y)) = (&a.x, &a.y) else {
            return Err(bad(
                "--x, --y: both are needed (or --grid NAME=MIN:MAX:N,...)",
            ));
        };
        let grid = Grid {
            x: axis("--x", x)?,
            y: axis("--y", y)?,
        };
        grid.checked_len()
            .map_err(|e| bad(format!("--x, --y: {e}")))?;
        return Ok((grid.into(), fixed_coords::<M>(a)?, "--x, --y"));
    };
    if a.x.is_some() || a.y.is_some() || a.phi.is_some() || a.fix.is_some() {
        return Err(bad(
            "--grid: give every coordinate in --grid, not also --x, --y, --phi or --fix",
        ));
    }
    let spec = GridSpec::parse(text, M).map_err(|e| bad(format!("--grid: {e}")))?;
    let grid = spec.grid(M).map_err(|e| bad(format!("--grid: {e}")))?;
    let mut fixed = SVector::<f64, M>::zeros();
    for &(k, v) in &spec.fixed {
        fixed[k] = v;
    }
    Ok((grid, fixed, "--grid"))
}

fn run_m<const M: usize>(robot: &Manipulator<M>, a: &MapArgs) -> Result<()> {
    let (grid, fixed, grid_flag) = pose_grid::<M>(a)?;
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
        fixed,
    );
    opts.twist = twist;
    opts.max_failures = a.failures;
    opts.limits = a.limits;
    if let Some(m) = &a.modes {
        opts.modes = crate::commands::platform::modes(m)?;
    }
    opts.wrench = wrench::<M>(robot, a)?;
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
    let sweep = Sweep::new(robot, grid.clone(), opts).map_err(|e| bad(e.to_string()))?;
    let meta = metadata(robot, &sweep, shard, a.per_set);
    let range = shard.range(grid.len());
    check_size(
        grid_flag,
        range.len(),
        sweep.sets_per_pose(),
        a.per_set,
        a.force,
    )?;
    let plane = *sweep.grid();
    match a.format.as_str() {
        "files" => {
            if a.parts.is_some() {
                return Err(bad("--parts: only with --format dataset"));
            }
        }
        "dataset" => return run_dataset(robot, a, &sweep, shard, threads),
        other => return Err(bad(format!("--format: '{other}' is not files or dataset"))),
    }
    let start = std::time::Instant::now();
    let mut held = None;
    let stats = crate::atomic::write_dir(&a.out, |dir| {
        let w = Writers::new(
            dir,
            grid.clone(),
            sweep.sets_per_pose(),
            a.limits,
            &meta.modes,
            meta.wrench.as_ref(),
        )?;
        let sets = if a.per_set {
            Some(SetsWriter::new(dir, robot.legs())?)
        } else {
            None
        };
        let mut files = MapFiles { rows: w, sets };
        let mut progress = Progress::new(range.len() as u64, "map");
        parafault_io::map::run(&sweep, range.clone(), threads, &mut files, &mut |n| {
            progress.inc(n);
            Ok(())
        })?;
        progress.finish();
        let MapFiles { rows: mut w, sets } = files;
        if let Some(sw) = sets {
            sw.finish()?;
        }
        let modes = std::mem::take(&mut w.modes);
        let wrench = w.wrench.take();
        let stats = w.finish()?;
        parafault_io::map::finish_dir(
            dir,
            &meta,
            range.clone(),
            &stats,
            &modes,
            wrench.as_ref(),
            (&plane, sweep.pose_grid()),
            threads,
        )?;
        if let Some(wc) = &wrench {
            held = Some(wc.feasible);
        }
        Ok(stats)
    })?;
    let secs = start.elapsed().as_secs_f64();
    let evals = stats.poses as f64 * sweep.sets_per_pose() as f64;
    let held = held.map_or(String::new(), |n| format!(", W held at {n}"));
    outln!(
        "{} poses ({} reachable, {} fault tolerant to any single failure{held}), {} failure sets each: {:.3} s, {:.1} ns per evaluation, {} threads -> {}",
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

/// The `--wrench` and `--wrench-fail` flags, validated (`None` without `--wrench`).
fn wrench<const M: usize>(robot: &Manipulator<M>, a: &MapArgs) -> Result<Option<MapWrench<M>>> {
    let Some(text) = &a.wrench else {
        if !a.wrench_fail.is_empty() {
            return Err(bad("--wrench-fail: only with --wrench"));
        }
        return Ok(None);
    };
    let what = if M == 3 {
        "FX,FY,MZ in N, N, N m"
    } else {
        "FX,FY,FZ,NX,NY,NZ in N and N m"
    };
    let w = input::numbers("--wrench", text, M, what)?;
    let failures =
        crate::commands::statics::failures_of("--wrench-fail", robot.legs(), &a.wrench_fail)?;
    if !failures.is_empty() && a.modes.is_some() {
        return Err(bad(
            "--wrench-fail: not with --modes (the single failures of --modes are those of the intact manipulator)",
        ));
    }
    let wrench_box = match &a.wrench_box {
        Some(t) => Some(SVector::<f64, M>::from_column_slice(&input::wrench_box(
            t, M,
        )?)),
        None => None,
    };
    Ok(Some(MapWrench {
        wrench: SVector::<f64, M>::from_column_slice(&w),
        failures,
        wrench_box,
    }))
}

/// Poses per part of `--format dataset` without `--parts`.
const POSES_PER_PART: usize = 1_000_000;

/// `--format dataset`: the parts of the map (or of its `--shard`: then that one part of
/// `--shard I/N`) in `--out`, each computed on every thread, then the merged summary.json.
fn run_dataset<const M: usize>(
    robot: &Manipulator<M>,
    a: &MapArgs,
    sweep: &Sweep<M>,
    shard: Shard,
    threads: usize,
) -> Result<()> {
    if a.per_set || a.limits {
        return Err(bad(
            "--format dataset: without --per-set and --limits (use --format files)",
        ));
    }
    let poses = sweep.pose_grid().len();
    let count = match (a.parts, a.shard.is_some()) {
        (Some(_), true) => return Err(bad("--parts: not with --shard (the shard is the part)")),
        (Some(0), _) => return Err(bad("--parts: must be at least 1")),
        (Some(n), _) if n > poses => {
            return Err(bad(format!("--parts: {n} is more than the {poses} poses")))
        }
        (Some(n), _) => n,
        (None, _) => poses.div_ceil(POSES_PER_PART).max(1),
    };
    let start = std::time::Instant::now();
    let shards: Vec<Shard> = if a.shard.is_some() {
        vec![shard]
    } else {
        (1..=count)
            .map(|i| Shard::new(i, count))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(format!("--parts: {e}")))?
    };
    let text = crate::atomic::write_dir(&a.out, |dir| {
        let mut progress = Progress::new(shards.len() as u64, "parts");
        for s in &shards {
            parafault_io::dataset::write_part(dir, robot, sweep, *s, threads)?;
            progress.inc(1);
        }
        progress.finish();
        if a.shard.is_some() {
            return Ok(String::new());
        }
        Ok(parafault_io::dataset::finish_dataset(dir)?)
    })?;
    let secs = start.elapsed().as_secs_f64();
    if text.is_empty() {
        outln!(
            "part {} of {} ({:.3} s) -> {}",
            shard.index,
            shard.count,
            secs,
            a.out.display()
        );
    } else {
        let v: serde_json::Value = serde_json::from_str(&text)?;
        outln!(
            "{} poses ({} reachable, {} fault tolerant to any single failure) in {} parts: {:.3} s -> {}",
            v["poses"],
            v["reachable"],
            v["single_fault_tolerant"],
            shards.len(),
            secs,
            a.out.display()
        );
    }
    Ok(())
}
