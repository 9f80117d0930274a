//! Time of workload W1 (`paper-3prpr`, 1000 x 1000 poses, phi = -30 deg,
//! V = [1, 2, 0.873], 30 failure sets per pose) computed as `parafault map` computes it,
//! without writing files: the one map pipeline (`parafault_io::map::run`, batches of 8,192
//! poses per thread on a rayon pool) feeding a sink that only accumulates the summary
//! statistics in grid order (per grid point and the per-axis marginals, as the CLI's
//! writers and the Python binding's `Robot.map` do; README, "Python").
//!
//!     cargo run --release -p parafault-io --example map_timing [THREADS] [N] [ROUNDS]
//!
//! Prints the median and minimum wall time over ROUNDS runs (default 3) of the N x N grid
//! (default 1000: W1). Under `valgrind --tool=callgrind` at two sizes (bench/overhead.sh)
//! the difference gives the instructions per pose.

use std::time::Instant;

use parafault::map::accum::MapStats;
use parafault::map::{Axis, Grid, MapOptions, PoseGrid, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::Vector3;
use parafault_io::map::{MapSink, Row};

/// Accumulates the statistics only (no CSV text, no files), as the CLI's writers do:
/// per x-y grid point and per-axis marginals (`MapStats::add_pose`).
struct Stats {
    stats: MapStats,
    grid: PoseGrid,
}

impl MapSink<3> for Stats {
    fn append(
        &mut self,
        _: &Sweep<3>,
        start: usize,
        rows: &[Row],
        _: &[u8],
    ) -> parafault_io::Result<()> {
        // as the CLI's writers: the statistics of the run of consecutive poses
        let mut at = self.grid.cursor(start);
        self.stats
            .add_run(&self.grid, &mut at, rows.iter().map(|row| &row.r));
        Ok(())
    }

    fn wants_text(&self) -> bool {
        false
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let threads: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(1);
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr")?.manipulator else {
        return Err("paper-3prpr is planar".into());
    };
    let arg = |k: usize, default: usize| {
        std::env::args()
            .nth(k)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let (n, rounds) = (arg(2, 1000).max(1), arg(3, 3).max(1));
    let grid = Grid {
        x: Axis::new(-1.5, 1.5, n)?,
        y: Axis::new(-1.2, 1.2, n)?,
    };
    let opts = MapOptions::new(
        Vector3::new(1.0, 2.0, 0.873),
        Vector3::new(0.0, 0.0, (-30.0f64).to_radians()),
    );
    let sweep = Sweep::new(&robot, grid, opts)?;
    let mut times = Vec::new();
    for _ in 0..rounds {
        let t = Instant::now();
        let pose_grid = PoseGrid::from(grid);
        let mut sink = Stats {
            stats: MapStats::with_axes(
                &pose_grid,
                &grid,
                sweep.sets_per_pose(),
                parafault_io::map::RASTER_CELLS,
            ),
            grid: pose_grid,
        };
        parafault_io::map::run(&sweep, 0..grid.len(), threads, &mut sink, &mut |_| Ok(()))?;
        times.push(t.elapsed().as_secs_f64());
        assert_eq!(sink.stats.poses, (n * n) as u64);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "Rust W1 sweep + statistics, {n} x {n}, {threads} thread(s): median {:.3} s, min {:.3} s",
        times[times.len() / 2],
        times[0]
    );
    Ok(())
}
