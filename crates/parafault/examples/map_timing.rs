//! Time of workload W1 (`paper-3prpr`, 1000 x 1000 poses, phi = -30 deg,
//! V = [1, 2, 0.873], 30 failure sets per pose) computed as `parafault map` computes it,
//! without writing files: batches of 8,192 poses per thread evaluated on a rayon pool
//! (`Sweep::par_evaluate_into`), then accumulated into the summary statistics in grid
//! order. The reference for the Python binding's `Robot.map` (README, "Python").
//!
//!     cargo run --release -p parafault --example map_timing [THREADS]
//!
//! Prints the median and minimum wall time over 3 runs.

use std::time::Instant;

use parafault::map::accum::MapStats;
use parafault::map::{Axis, Grid, MapOptions, PoseResult, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::Vector3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let threads: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(1);
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr")?.manipulator else {
        return Err("paper-3prpr is planar".into());
    };
    let grid = Grid {
        x: Axis::new(-1.5, 1.5, 1000)?,
        y: Axis::new(-1.2, 1.2, 1000)?,
    };
    let opts = MapOptions::new(
        Vector3::new(1.0, 2.0, 0.873),
        Vector3::new(0.0, 0.0, (-30.0f64).to_radians()),
    );
    let sweep = Sweep::new(&robot, grid, opts)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let batch = 8_192 * threads;
    let mut times = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        let mut stats = MapStats::new(&grid, sweep.sets_per_pose(), 800);
        let mut res = vec![PoseResult::default(); batch];
        let mut s = 0;
        while s < grid.len() {
            let k = batch.min(grid.len() - s);
            let part = &mut res[..k];
            pool.install(|| sweep.par_evaluate_into(s, part, 512))?;
            for (i, r) in part.iter().enumerate() {
                let (ix, iy) = grid.indices(s + i);
                stats.add(ix, iy, r);
            }
            s += k;
        }
        times.push(t.elapsed().as_secs_f64());
        assert_eq!(stats.poses, 1_000_000);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "Rust W1 sweep + statistics, {threads} thread(s): median {:.3} s, min {:.3} s",
        times[1], times[0]
    );
    Ok(())
}
