//! The W1 kernel alone (bench/README.md, "SIMD across poses"), for wall time and for
//! instruction counts under `valgrind --tool=callgrind`: the Jacobian columns of the
//! three legs of `paper-3prpr` at the 100 x 100 poses of the W1 grid (phi = -30 deg)
//! precomputed, then every failure set of 1 and 2 joints of every leg (30 evaluations
//! per pose, V = [1, 2, 0.873]) evaluated `REPS` times, on the scalar kernel
//! (`map::kernel::eval_sets`, pose by pose) or the AVX2 batch kernel
//! (`map::kernel_simd::eval_sets_batch`, 4 poses at once, one outcome per set) or the
//! AVX2 per-pose aggregates (`map::kernel_simd::eval_aggregates_lanes`, `avx2-agg`: what
//! `parafault map` runs, on the columns in lane layout precomputed as well).
//!
//!     cargo run --release -p parafault --example w1_kernel -- scalar|avx2|avx2-agg REPS
//!
//! Prints the wall time per evaluation over the `REPS` passes and a checksum (number of
//! fully recovered sets and the smallest sigma_min, identical on both paths). Instructions
//! per evaluation: the difference of the callgrind totals of two runs with different
//! `REPS`, divided by the difference of their evaluations (this removes the setup).

use std::time::Instant;

use parafault::map::kernel::{eval_sets, LegState, Outcome, PrprLeg};
use parafault::map::kernel_simd::{
    eval_aggregates_lanes, eval_sets_batch, KernelPath, LegLanes, SetPlan, LANES,
};
use parafault::map::{failure_sets, Axis, Grid};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::Vector3;
use parafault::recovery::Verdict;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mode = args.next();
    let aggregates = mode.as_deref().is_some_and(|m| m.ends_with("-agg"));
    let path = match mode.as_deref() {
        Some("scalar") => KernelPath::Scalar,
        Some("avx2" | "avx2-agg") if KernelPath::avx2_available() => KernelPath::Avx2,
        Some("avx2" | "avx2-agg") => return Err("this CPU has no AVX2 + FMA".into()),
        _ => return Err("usage: w1_kernel scalar|avx2|avx2-agg REPS".into()),
    };
    let reps: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(100);
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr")?.manipulator else {
        return Err("paper-3prpr is planar".into());
    };
    let phi = (-30.0f64).to_radians();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let grid = Grid {
        x: Axis::new(-1.5, 1.5, 100)?,
        y: Axis::new(-1.2, 1.2, 100)?,
    };
    let legs = robot
        .legs()
        .iter()
        .map(|l| PrprLeg::detect(l, phi).ok_or("not a 3-PRPR leg"))
        .collect::<Result<Vec<_>, _>>()?;
    // states[leg][pose]
    let mut states: Vec<Vec<LegState>> = vec![Vec::new(); legs.len()];
    for p in 0..grid.len() {
        let (x, y) = grid.point(p);
        for (k, s) in legs.iter().zip(&mut states) {
            s.push(k.solve(x, y).ok_or("unreachable W1 pose")?);
        }
    }
    // The same columns in lane layout, as `parafault map` computes them (batch IK).
    let lanes: Vec<Vec<LegLanes>> = states
        .iter()
        .map(|leg| {
            leg.chunks_exact(LANES)
                .map(|c| c.try_into().map(LegLanes::from_states))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    let sets = failure_sets(4, 2);
    let plan = SetPlan::new(&sets);
    let tol = robot.tolerances;
    let mut n_full = 0u64;
    let mut worst = f64::INFINITY;
    let mut n_svd = 0u64;
    let t0 = Instant::now();
    for _ in 0..reps {
        for (leg, leg_lanes) in states.iter().zip(&lanes) {
            match path {
                KernelPath::Scalar => {
                    for s in leg {
                        eval_sets(s, &v, &sets, &tol, 1e-6, &mut |o| match o {
                            Outcome::Done(r) => {
                                n_full += u64::from(r.verdict == Verdict::Full);
                                if r.size() == 1 {
                                    worst = worst.min(r.sigma_min);
                                }
                            }
                            Outcome::NeedsSvd(_) => n_svd += 1,
                        });
                    }
                }
                KernelPath::Avx2 => {
                    let chunks = leg.chunks_exact(LANES);
                    if !chunks.remainder().is_empty() {
                        return Err("the grid is not a multiple of the batch".into());
                    }
                    for (c, cl) in chunks.zip(leg_lanes) {
                        let c: &[LegState; LANES] = c.try_into()?;
                        if aggregates {
                            let a = eval_aggregates_lanes(
                                path,
                                cl,
                                &v,
                                &plan,
                                &tol,
                                1e-6,
                                &mut |_, _| n_svd += 1,
                            );
                            for l in 0..LANES {
                                n_full += u64::from(a.n_full[l]);
                                worst = worst.min(a.worst_sigma_min[l]);
                            }
                            continue;
                        }
                        eval_sets_batch(path, c, &v, &sets, &tol, 1e-6, &mut |_, o| match o {
                            Outcome::Done(r) => {
                                n_full += u64::from(r.verdict == Verdict::Full);
                                if r.size() == 1 {
                                    worst = worst.min(r.sigma_min);
                                }
                            }
                            Outcome::NeedsSvd(_) => n_svd += 1,
                        });
                    }
                }
            }
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    let evals = (reps * grid.len() * sets.len() * legs.len()) as f64;
    println!(
        "{}: {reps} x {} poses x {} sets: {:.3} s, {:.2} ns/eval; checksum {n_full} full, \
         {n_svd} to the SVD, worst sigma_min {worst:.17e}",
        mode.as_deref().unwrap_or_default(),
        grid.len(),
        sets.len() * legs.len(),
        dt,
        dt / evals * 1e9
    );
    Ok(())
}
