//! The SIMD batch kernel (`map::kernel_simd`, AVX2 across 4 poses) equals the scalar
//! kernel (`map::kernel::eval_sets`) per pose and per set: the same outcomes in the same
//! order (the same sets handed to the SVD, the same per-pose `J` switch), ranks and
//! verdicts equal, `sigma_min` and the relative manipulability within 1e-12 (relative),
//! on random W1 poses, random matrices, rank-deficient matrices and poses at and near
//! (1e-13 .. 1e-2) singular single failures found by bisection. On a CPU without AVX2 +
//! FMA both sides run the scalar kernel (the `avx2_is_detected_here` test says so).

use parafault::linalg::Tolerances;
use parafault::manipulator::Manipulator;
use parafault::map::kernel::{eval_sets, LegState, Outcome, PrprLeg};
use parafault::map::kernel_simd::{
    eval_aggregates_batch, eval_sets_batch, KernelPath, LegAggregates, SetPlan, LANES,
};
use parafault::map::{failure_sets, Axis, Grid, MapOptions, PoseResult, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

fn robot(name: &str) -> Manipulator<3> {
    match model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(r) => r,
        _ => panic!("planar model expected"),
    }
}

fn outcomes_scalar(
    s: &LegState,
    v: &Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    sw: f64,
) -> (Vec<Outcome>, bool) {
    let mut out = Vec::new();
    let done = eval_sets(s, v, sets, tol, sw, &mut |o| out.push(o));
    (out, done)
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

/// Compares the batch kernel on `path` with the scalar kernel pose by pose; returns the
/// number of sets the scalar kernel hands to the SVD and of poses whose J it rejects.
fn compare(
    path: KernelPath,
    states: &[LegState; LANES],
    v: &Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    sw: f64,
) -> Result<(usize, usize), String> {
    let mut got: Vec<Vec<Outcome>> = vec![Vec::new(); LANES];
    let done = eval_sets_batch(path, states, v, sets, tol, sw, &mut |l, o| got[l].push(o));
    let (mut n_svd, mut n_rejected) = (0, 0);
    for l in 0..LANES {
        let (want, want_done) = outcomes_scalar(&states[l], v, sets, tol, sw);
        let what = format!("{path:?} lane {l}, columns {:?}", states[l].columns());
        if done[l] != want_done {
            return Err(format!("{what}: done {} vs {}", done[l], want_done));
        }
        n_rejected += usize::from(!want_done);
        if got[l].len() != want.len() {
            return Err(format!(
                "{what}: {} vs {} outcomes",
                got[l].len(),
                want.len()
            ));
        }
        for (a, b) in got[l].iter().zip(&want) {
            match (a, b) {
                (Outcome::NeedsSvd(x), Outcome::NeedsSvd(y)) if x == y => n_svd += 1,
                (Outcome::Done(x), Outcome::Done(y)) => {
                    if (x.joints, x.rank, x.verdict) != (y.joints, y.rank, y.verdict)
                        || !close(x.sigma_min, y.sigma_min)
                        || !close(x.relative_manipulability, y.relative_manipulability)
                    {
                        return Err(format!("{what}: {x:?} vs {y:?}"));
                    }
                }
                _ => return Err(format!("{what}: {a:?} vs {b:?}")),
            }
        }
    }
    compare_aggregates(path, states, v, sets, tol, sw, &got, done)?;
    Ok((n_svd, n_rejected))
}

/// The per-pose aggregates of `eval_aggregates_batch` equal, bit for bit, those of the
/// per-set outcomes `got` of `eval_sets_batch` (smallest single-jam sigma_min and relative
/// manipulability, count of full sets, the same `J` switch), and its SVD callbacks are the
/// `NeedsSvd` outcomes, per lane in the same order.
#[allow(clippy::too_many_arguments)]
fn compare_aggregates(
    path: KernelPath,
    states: &[LegState; LANES],
    v: &Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    sw: f64,
    got: &[Vec<Outcome>],
    done: [bool; LANES],
) -> Result<(), String> {
    let mut svd: Vec<Vec<u16>> = vec![Vec::new(); LANES];
    let plan = SetPlan::new(sets);
    let a = eval_aggregates_batch(path, states, v, &plan, tol, sw, &mut |l, m| svd[l].push(m));
    let mut want = LegAggregates {
        ok_j: done,
        worst_sigma_min: [f64::INFINITY; LANES],
        min_relative_manipulability: [f64::INFINITY; LANES],
        n_full: [0; LANES],
    };
    for l in 0..LANES {
        let mut want_svd = Vec::new();
        for o in &got[l] {
            match o {
                Outcome::Done(r) => {
                    want.n_full[l] += u32::from(r.verdict == parafault::recovery::Verdict::Full);
                    if r.joints.is_power_of_two() {
                        want.worst_sigma_min[l] = want.worst_sigma_min[l].min(r.sigma_min);
                        want.min_relative_manipulability[l] =
                            want.min_relative_manipulability[l].min(r.relative_manipulability);
                    }
                }
                Outcome::NeedsSvd(m) => want_svd.push(*m),
            }
        }
        if svd[l] != want_svd {
            return Err(format!(
                "{path:?} lane {l}: SVD sets {:?} vs {want_svd:?}",
                svd[l]
            ));
        }
    }
    let bits = |x: &LegAggregates| {
        (
            x.ok_j,
            x.worst_sigma_min.map(f64::to_bits),
            x.min_relative_manipulability.map(f64::to_bits),
            x.n_full,
        )
    };
    if bits(&a) != bits(&want) {
        return Err(format!("{path:?}: aggregates {a:?} vs {want:?}"));
    }
    Ok(())
}

fn w1() -> (Vec<PrprLeg>, Tolerances, Vector3<f64>, Vec<u16>) {
    let r = robot("paper-3prpr");
    let phi = (-30.0f64).to_radians();
    let legs = r
        .legs()
        .iter()
        .map(|l| PrprLeg::detect(l, phi).unwrap())
        .collect();
    (
        legs,
        r.tolerances,
        Vector3::new(1.0, 2.0, 0.873),
        failure_sets(4, 4),
    )
}

#[test]
fn avx2_is_detected_here() {
    // Documents which path the comparisons below exercised on this machine.
    let avx2 = KernelPath::avx2_available();
    eprintln!(
        "AVX2 + FMA available: {avx2}; maps use {:?}",
        KernelPath::detect()
    );
    if std::env::var("PARAFAULT_SIMD").is_err() {
        assert_eq!(KernelPath::detect() == KernelPath::Avx2, avx2);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn batch_equals_scalar_on_random_w1_poses(
        xy in prop::array::uniform4((-1.6f64..1.6, -1.3f64..1.3)),
        leg in 0usize..3,
        twist in prop::array::uniform3(-2.0f64..2.0),
    ) {
        let (legs, tol, _, sets) = w1();
        let v = Vector3::from(twist);
        let states: Vec<LegState> = xy.iter().filter_map(|&(x, y)| legs[leg].solve(x, y)).collect();
        prop_assume!(states.len() == LANES);
        let states: [LegState; LANES] = states.try_into().unwrap();
        for path in [KernelPath::Avx2, KernelPath::Scalar] {
            compare(path, &states, &v, &sets, &tol, 1e-6).map_err(TestCaseError::fail)?;
        }
    }

    #[test]
    fn batch_equals_scalar_on_random_and_rank_deficient_matrices(
        cols in prop::array::uniform4(prop::array::uniform4(prop::array::uniform3(-3.0f64..3.0))),
        kinds in prop::array::uniform4(0u8..6),
        eps in prop::array::uniform4(-30i32..0),
        twist in prop::array::uniform3(-2.0f64..2.0),
    ) {
        // Per lane: a random J, or one made (nearly) rank deficient in the ways the
        // switches see: two parallel columns, a zero column, a column in the span of two
        // others, all columns in a plane, a twist in the range of a pair.
        let (_, tol, _, sets) = w1();
        let mut v = Vector3::from(twist);
        let states: [LegState; LANES] = std::array::from_fn(|l| {
            let mut c = cols[l];
            let e = 10f64.powi(eps[l] / 2);
            match kinds[l] {
                1 => c[2] = [c[0][0] * 2.0 + e, c[0][1] * 2.0, c[0][2] * 2.0],
                2 => c[1] = [e, 0.0, 0.0],
                3 => c[3] = std::array::from_fn(|r| c[0][r] - 0.5 * c[1][r] + e * c[2][r]),
                4 => {
                    for k in &mut c {
                        k[2] *= e;
                    }
                }
                _ => {}
            }
            LegState::from_columns(c)
        });
        if kinds[0] == 5 {
            let c = states[0].columns();
            v = Vector3::from(std::array::from_fn(|r| 0.3 * c[0][r] - 1.7 * c[1][r]));
        }
        for path in [KernelPath::Avx2, KernelPath::Scalar] {
            compare(path, &states, &v, &sets, &tol, 1e-6).map_err(TestCaseError::fail)?;
        }
    }
}

/// Signed determinant of the leg Jacobian without column `h` at (x, y).
fn minor(k: &PrprLeg, x: f64, y: f64, h: usize) -> f64 {
    let c = k.solve(x, y).unwrap().columns();
    let cols: Vec<usize> = (0..4).filter(|&j| j != h).collect();
    Matrix3::from_fn(|r, j| c[cols[j]][r]).determinant()
}

#[test]
fn batch_equals_scalar_at_and_near_singular_poses() {
    // Poses where a single-failure J_f is singular (a sign change of its 3x3 determinant
    // along x, bisected to the last bit), then lanes at distances 0, 1e-13 .. 1e-2 from
    // them, mixed with ordinary poses in the same batch.
    let (legs, tol, v, sets) = w1();
    let (mut found, mut n_svd) = (0, 0);
    for (leg, k) in legs.iter().enumerate() {
        for h in 0..4 {
            for yi in 0..5 {
                let y = -1.0 + 0.5 * yi as f64;
                let xs: Vec<f64> = (0..=60).map(|i| -1.5 + 0.05 * i as f64).collect();
                for w in xs.windows(2) {
                    let (mut a, mut b) = (w[0], w[1]);
                    if k.solve(a, y).is_none() || k.solve(b, y).is_none() {
                        continue;
                    }
                    let (fa, fb) = (minor(k, a, y, h), minor(k, b, y, h));
                    if fa == 0.0 || fa.signum() == fb.signum() {
                        continue;
                    }
                    for _ in 0..200 {
                        let m = 0.5 * (a + b);
                        if m == a || m == b {
                            break;
                        }
                        if minor(k, m, y, h).signum() == fa.signum() {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    let ds = [
                        0.0, 1e-13, -1e-12, 1e-9, -1e-7, 1e-6, -1e-5, 1e-3, 1e-2, 0.3,
                    ];
                    for win in ds.windows(LANES) {
                        let states: Vec<LegState> =
                            win.iter().filter_map(|d| k.solve(a + d, y)).collect();
                        let Ok(states) = <[LegState; LANES]>::try_from(states) else {
                            continue;
                        };
                        let (s, _) = compare(KernelPath::Avx2, &states, &v, &sets, &tol, 1e-6)
                            .unwrap_or_else(|e| panic!("leg {leg} joint {h}, y = {y}: {e}"));
                        n_svd += s;
                        found += 1;
                    }
                }
            }
        }
    }
    assert!(found >= 16, "only {found} near-singular batches found");
    assert!(n_svd > 0, "no set near a singularity was handed to the SVD");
}

#[test]
fn sweep_with_the_batch_kernel_equals_the_scalar_sweep_and_the_library() {
    // The W1 map on a 37 x 23 grid (not a multiple of the batch; starts 0, 1, 3, so
    // batches straddle rows) through Sweep::evaluate_into (batches of 4 poses where the
    // CPU has AVX2) and Sweep::evaluate (pose by pose, scalar), and the general path.
    let r = robot("paper-3prpr");
    let grid = Grid {
        x: Axis::new(-2.0, 2.0, 37).unwrap(),
        y: Axis::new(-1.6, 1.6, 23).unwrap(),
    };
    let phi = (-30.0f64).to_radians();
    let mut opts = MapOptions::new(Vector3::new(1.0, 2.0, 0.873), Vector3::new(0.0, 0.0, phi));
    let fast = Sweep::new(&r, grid, opts.clone()).unwrap();
    opts.fast = false;
    let slow = Sweep::new(&r, grid, opts).unwrap();
    for start in [0, 1, 3] {
        let mut out = vec![PoseResult::default(); grid.len() - start];
        fast.evaluate_into(start, &mut out).unwrap();
        let mut reachable = 0;
        for (k, o) in out.iter().enumerate() {
            let p = start + k;
            assert_eq!(*o, fast.evaluate(p).unwrap(), "pose {p}");
            reachable += usize::from(o.reachable);
            // The library's Newton IK is compared on W1's range (the existing map tests).
            let (x, y) = grid.point(p);
            if x.abs() > 1.5 || y.abs() > 1.2 {
                continue;
            }
            let g = slow.evaluate(p).unwrap();
            assert_eq!(
                (o.reachable, o.n_full, o.all_single_full),
                (g.reachable, g.n_full, g.all_single_full),
                "pose {p}"
            );
            assert!(
                (o.worst_sigma_min - g.worst_sigma_min).abs() <= 1e-9,
                "pose {p}"
            );
        }
        assert!(reachable > 100, "{reachable} reachable");
    }
}
