//! The W2 spatial map without the files (bench/README.md, "Workload W2"), for CPU time and
//! for instruction counts under `valgrind --tool=callgrind`: `Sweep::evaluate_into` (IK,
//! Jacobians, every failure set of up to `K` jammed joints, the per-pose aggregates) over
//! an `N x N` grid at z = 1, roll = pitch = yaw = 0, twist `[0.1, 0, 0.05, 0, 0, 0.2]`,
//! one thread, `REPS` passes:
//!
//!     cargo build --workspace --release --example w2_map
//!     target/release/examples/w2_map stewart-6ups|redundant-6pups K N REPS
//!
//! The x-y region is that of the W2 commands (+-0.2 m for stewart-6ups, +-0.1 m for
//! redundant-6pups). Prints the time per evaluation (one failure set of one leg at one
//! pose) and a checksum of the aggregates (identical before and after a change that keeps
//! the results). Instructions per evaluation: the difference of the callgrind totals of
//! two runs with different `REPS`, divided by the difference of their evaluations.

use std::time::Instant;

use parafault::map::{Axis, Grid, MapOptions, PoseResult, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::SVector;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().ok_or("usage: w2_map MODEL K N REPS")?;
    let k: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(2);
    let n: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(100);
    let reps: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(1);
    let half = if name == "redundant-6pups" { 0.1 } else { 0.2 };
    let AnyManipulator::Spatial(robot) = model::load(&name)?.manipulator else {
        return Err("a spatial model expected".into());
    };
    let grid = Grid {
        x: Axis::new(-half, half, n)?,
        y: Axis::new(-half, half, n)?,
    };
    let twist = SVector::<f64, 6>::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2);
    let fixed = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let mut opts = MapOptions::new(twist, fixed);
    opts.max_failures = k;
    let sweep = Sweep::new(&robot, grid, opts)?;
    let mut out = vec![PoseResult::default(); grid.len()];
    let t0 = Instant::now();
    for _ in 0..reps {
        sweep.evaluate_into(0, &mut out)?;
    }
    let dt = t0.elapsed().as_secs_f64();
    let evals = (reps * grid.len() * sweep.sets_per_pose()) as f64;
    let n_full: u64 = out.iter().map(|r| u64::from(r.n_full)).sum();
    let reach = out.iter().filter(|r| r.reachable).count();
    let single = out.iter().filter(|r| r.all_single_full).count();
    let worst: f64 = out.iter().map(|r| r.worst_sigma_min).sum();
    let rel: f64 = out.iter().map(|r| r.min_relative_manipulability).sum();
    println!(
        "{name} K={k} {n}x{n} x {reps}: {dt:.3} s, {:.1} ns/eval ({} sets/pose); checksum \
         {reach} reachable, {n_full} full, {single} single-tolerant, sum worst sigma_min \
         {worst:.15e}, sum min rel {rel:.15e}",
        dt / evals * 1e9,
        sweep.sets_per_pose()
    );
    Ok(())
}
