//! Benchmarks of workload W1 (bench/README.md): `paper-3prpr`, phi = -30 deg, V = [1, 2, 0.873],
//! all failure sets of 1 and 2 joints (30 per pose).
//!
//! - `kernel`: the fast kernel alone (Jacobian columns precomputed for 10,000 poses,
//!   then every failure set of every leg), per pose;
//! - `sweep_pose`: the whole per-pose evaluation (closed-form IK, Jacobians, kernel,
//!   aggregation) over a 100 x 100 grid, one thread and all threads (rayon).
//!
//! Run: `cargo bench -p parafault --bench map`. Divide by 30 for ns per evaluation.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use parafault::map::kernel::{eval_sets, LegState, Outcome, PrprLeg};
use parafault::map::kernel_simd::{eval_sets_batch, KernelPath, LANES};
use parafault::map::{failure_sets, Axis, Grid, MapOptions, PoseResult, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::Vector3;

fn bench(c: &mut Criterion) {
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr").unwrap().manipulator else {
        panic!("planar model expected")
    };
    let phi = (-30.0f64).to_radians();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let grid = Grid {
        x: Axis::new(-1.5, 1.5, 100).unwrap(),
        y: Axis::new(-1.2, 1.2, 100).unwrap(),
    };
    let legs: Vec<PrprLeg> = robot
        .legs()
        .iter()
        .map(|l| PrprLeg::detect(l, phi).unwrap())
        .collect();
    let states: Vec<_> = (0..grid.len())
        .flat_map(|p| {
            let (x, y) = grid.point(p);
            legs.iter().map(move |k| k.solve(x, y).unwrap())
        })
        .collect();
    let sets = failure_sets(4, 2);
    let tol = robot.tolerances;

    let mut g = c.benchmark_group("w1");
    g.throughput(Throughput::Elements(grid.len() as u64 * 30));
    g.bench_function("kernel_10k_poses", |b| {
        b.iter(|| {
            let mut n_full = 0u32;
            let mut worst = f64::INFINITY;
            for s in &states {
                eval_sets(s, &v, &sets, &tol, 1e-6, &mut |o| {
                    if let Outcome::Done(r) = o {
                        n_full += (r.verdict == parafault::recovery::Verdict::Full) as u32;
                        worst = worst.min(r.sigma_min);
                    }
                });
            }
            std::hint::black_box((n_full, worst))
        })
    });
    // The same through the batch kernel (4 poses per call, AVX2 when the CPU has it
    // unless PARAFAULT_SIMD=off; bench/README.md, "SIMD across poses").
    let path = KernelPath::detect();
    let n_legs = legs.len();
    let by_leg: Vec<Vec<LegState>> = (0..n_legs)
        .map(|k| states.iter().skip(k).step_by(n_legs).copied().collect())
        .collect();
    g.bench_function(format!("kernel_10k_poses_batch_{path:?}"), |b| {
        b.iter(|| {
            let mut n_full = 0u32;
            let mut worst = f64::INFINITY;
            for leg in &by_leg {
                for c in leg.chunks_exact(LANES) {
                    let c: &[LegState; LANES] = c.try_into().unwrap();
                    eval_sets_batch(path, c, &v, &sets, &tol, 1e-6, &mut |_, o| {
                        if let Outcome::Done(r) = o {
                            n_full += (r.verdict == parafault::recovery::Verdict::Full) as u32;
                            worst = worst.min(r.sigma_min);
                        }
                    });
                }
            }
            std::hint::black_box((n_full, worst))
        })
    });
    let opts = MapOptions::new(v, Vector3::new(0.0, 0.0, phi));
    let sweep = Sweep::new(&robot, grid, opts).unwrap();
    let mut out = vec![PoseResult::default(); grid.len()];
    g.bench_function("sweep_10k_poses_1_thread", |b| {
        b.iter(|| {
            sweep.evaluate_into(0, &mut out).unwrap();
            std::hint::black_box(out[17])
        })
    });
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    g.bench_function(format!("sweep_10k_poses_{threads}_threads"), |b| {
        b.iter(|| {
            // The chunking of parafault_io::map::run, without the files.
            use rayon::prelude::*;
            out.par_chunks_mut(512)
                .enumerate()
                .try_for_each(|(c, part)| sweep.evaluate_into(c * 512, part))
                .unwrap();
            std::hint::black_box(out[17])
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
