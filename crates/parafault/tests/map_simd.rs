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
    eval_aggregates_batch, eval_aggregates_lanes, eval_aggregates_lanes_into, eval_sets_batch,
    solve_lanes, KernelPath, LegAggregates, LegLanes, SetPlan, LANES,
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

/// Columns whose single jams of joints 0 and 1 have nearly equal `sigma_min`: `c1` is the
/// mirror image of `c0` in the plane of `c2` and `c3` (then `[c1 c2 c3] = R [c0 c2 c3]`
/// with `R` a reflection: the same singular values), moved by `e` along `r`; `c3 = c2 +
/// s q` makes those two the smallest (near singular for small `s`); all scaled by `scale`.
fn mirrored(e: f64, s: f64, scale: f64) -> LegState {
    let (c0, c2, q, r) = (
        [0.9, -0.4, 1.3],
        [0.2, 1.1, -0.5],
        [0.7, 0.3, 0.8],
        [-0.3, 0.5, 0.6],
    );
    let c3: [f64; 3] = std::array::from_fn(|i| c2[i] + s * q[i]);
    let n = [
        c2[1] * c3[2] - c2[2] * c3[1],
        c2[2] * c3[0] - c2[0] * c3[2],
        c2[0] * c3[1] - c2[1] * c3[0],
    ];
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let k = 2.0 * dot(&n, &c0) / dot(&n, &n);
    let c1: [f64; 3] = std::array::from_fn(|i| c0[i] - k * n[i] + e * r[i]);
    let cols = [c0, c1, c2, c3].map(|c| c.map(|x| x * scale));
    LegState::from_columns(cols)
}

/// sigma_min of the single jams of joints 0 and 1 (masks 1 and 2) by the scalar kernel,
/// `None` for one handed to the SVD.
fn jams_01(s: &LegState, tol: &Tolerances, v: &Vector3<f64>) -> [Option<f64>; 2] {
    let (out, _) = outcomes_scalar(s, v, &[1, 2], tol, 1e-6);
    let mut r = [None; 2];
    for o in out {
        if let Outcome::Done(x) = o {
            r[usize::from(x.joints == 2)] = Some(x.sigma_min);
        }
    }
    r
}

#[test]
fn aggregates_where_two_single_jams_are_nearly_equal() {
    // The aggregate path iterates, per lane, only the cubic that can be the minimum and
    // prunes the others by a relative margin (1e-9): here the two smallest single jams
    // are equal up to e, so some lanes are within the margin (both iterated) and some
    // outside (pruned); the aggregates must equal those of the per-set outcomes.
    let (_, tol, v, sets) = w1();
    let (mut within, mut outside) = (0, 0);
    let es = [
        0.0, 1e-16, 3e-16, 1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 3e-10, 1e-9, 3e-9, 1e-8, 1e-6,
        1e-4, 1e-2,
    ];
    for s in [1e-3, 0.1, 1.0] {
        for scale in [1.0, 1e-5] {
            let states: Vec<LegState> = es.iter().map(|&e| mirrored(e, s, scale)).collect();
            for st in &states {
                if let [Some(a), Some(b)] = jams_01(st, &tol, &v) {
                    let gap = (a - b).abs() / a.min(b);
                    within += usize::from(gap <= 1e-9);
                    outside += usize::from(gap > 1e-9);
                }
            }
            for win in states.windows(LANES) {
                let st: [LegState; LANES] = win.try_into().unwrap();
                for path in [KernelPath::Avx2, KernelPath::Scalar] {
                    compare(path, &st, &v, &sets, &tol, 1e-6)
                        .unwrap_or_else(|e| panic!("s = {s}, scale = {scale}: {e}"));
                }
            }
        }
    }
    assert!(within >= 10, "{within} lanes within the margin");
    assert!(outside >= 10, "{outside} lanes outside the margin");
}

#[test]
fn aggregates_where_the_smallest_single_jam_is_at_a_switch() {
    // The smallest single jam at its SVD switch (its start `d / c` against
    // `svd_switch^2 t`, bisected in `s`) and at the rank switch (`sigma_min` against
    // `rank_atol`, bisected in the scale), with its near-equal twin and ordinary lanes
    // in the same batch: the candidate of the aggregate path may be untrusted there.
    let (_, tol, v, sets) = w1();
    let needs_svd = |st: &LegState| jams_01(st, &tol, &v)[0].is_none();
    let mut n_svd = 0;
    let mut bisect = |f: &dyn Fn(f64) -> LegState, mut lo: f64, mut hi: f64| {
        assert!(
            needs_svd(&f(lo)) && !needs_svd(&f(hi)),
            "no switch in [{lo}, {hi}]"
        );
        for _ in 0..200 {
            let m = (lo * hi).sqrt();
            if m <= lo || m >= hi {
                break;
            }
            if needs_svd(&f(m)) {
                lo = m;
            } else {
                hi = m;
            }
        }
        let ds = [
            0.0, 1e-16, -1e-16, 1e-15, -1e-14, 1e-12, -1e-10, 1e-9, -1e-8, 1e-6, 0.1, -0.5,
        ];
        let states: Vec<LegState> = ds.iter().map(|d| f(hi * (1.0 + d))).collect();
        for win in states.windows(LANES) {
            let st: [LegState; LANES] = win.try_into().unwrap();
            for path in [KernelPath::Avx2, KernelPath::Scalar] {
                let (s, _) = compare(path, &st, &v, &sets, &tol, 1e-6)
                    .unwrap_or_else(|e| panic!("at {hi}: {e}"));
                n_svd += s;
            }
        }
    };
    for e in [0.0, 1e-12, 1e-3] {
        bisect(&|s| mirrored(e, s, 1.0), 1e-9, 1e-2);
        bisect(&|scale| mirrored(e, 1e-2, scale), 1e-14, 1.0);
    }
    assert!(n_svd > 0, "no set at the switches was handed to the SVD");
}

/// Columns along the vertices of a regular tetrahedron (rotated by `angles`, scaled by
/// `scale`), column k moved by `e` along a fixed direction of its own: the four single
/// jams are congruent (equal `sigma_min`) up to `e`.
fn tetrahedron(e: f64, angles: (f64, f64, f64), scale: f64) -> LegState {
    let r = parafault::nalgebra::Rotation3::from_euler_angles(angles.0, angles.1, angles.2);
    let verts = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let moves = [
        [0.3, -0.7, 0.2],
        [-0.5, 0.1, 0.9],
        [0.8, 0.4, -0.3],
        [0.2, 0.6, 0.5],
    ];
    LegState::from_columns(std::array::from_fn(|k| {
        let c = r * Vector3::from(verts[k]) + e * Vector3::from(moves[k]);
        [c.x * scale, c.y * scale, c.z * scale]
    }))
}

#[test]
fn aggregates_where_all_four_single_jams_are_nearly_equal() {
    // All four single jams congruent up to e: within the pruning margin the aggregate
    // path iterates the three that are not the candidate in a second pass, one cubic per
    // lane and pass (up to three passes); lanes that need 3, 2, 1 or no further cubic
    // are mixed in one batch. The aggregates must equal those of the per-set outcomes.
    let (_, tol, v, sets) = w1();
    let es = [0.0, 1e-16, 1e-13, 1e-11, 3e-10, 1e-8, 1e-5, 1e-2];
    let (mut all_within, mut some_outside) = (0, 0);
    for angles in [(0.0, 0.0, 0.0), (0.3, -1.1, 2.0), (2.5, 0.7, -0.4)] {
        for scale in [1.0, 1e-4, 3e3] {
            let states: Vec<LegState> = es.iter().map(|&e| tetrahedron(e, angles, scale)).collect();
            for st in &states {
                let (out, _) = outcomes_scalar(st, &v, &[1, 2, 4, 8], &tol, 1e-6);
                let s: Vec<f64> = out
                    .iter()
                    .filter_map(|o| match o {
                        Outcome::Done(r) => Some(r.sigma_min),
                        Outcome::NeedsSvd(_) => None,
                    })
                    .collect();
                assert_eq!(
                    s.len(),
                    4,
                    "a tetrahedron's single jams are well conditioned"
                );
                let (lo, hi) = s
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
                all_within += usize::from((hi - lo) / lo <= 1e-9);
                some_outside += usize::from((hi - lo) / lo > 1e-9);
            }
            for win in states.windows(LANES) {
                let st: [LegState; LANES] = win.try_into().unwrap();
                for path in [KernelPath::Avx2, KernelPath::Scalar] {
                    compare(path, &st, &v, &sets, &tol, 1e-6)
                        .unwrap_or_else(|e| panic!("{angles:?}, scale = {scale}: {e}"));
                }
            }
        }
    }
    assert!(
        all_within >= 9,
        "{all_within} lanes with all four within the margin"
    );
    assert!(
        some_outside >= 9,
        "{some_outside} lanes with some outside the margin"
    );
}

/// `paper-3prpr` with leg length ranges on both sides of zero and a revolute range:
/// leg 1 `l` in [0.9, 2.1], leg 2 the prismatic axis reversed with `l` in [-2.3, -0.8]
/// (the negative branch), leg 3 `alpha` in [-1, 2] (the batch form does not cover it:
/// `solve` lane by lane).
fn ranged_robot() -> Manipulator<3> {
    let text = include_str!("../models/paper-3prpr.toml");
    let mut parts: Vec<String> = text.split("[[legs]]").map(str::to_string).collect();
    assert_eq!(parts.len(), 4);
    parts[1] = parts[1].replace("home = 1.0, min = 0.0", "home = 1.0, min = 0.9, max = 2.1");
    parts[2] = parts[2].replace(
        "axis = [-1.0, 0.0], actuation = \"active\", home = 1.0, min = 0.0",
        "axis = [1.0, 0.0], actuation = \"active\", home = -1.0, min = -2.3, max = -0.8",
    );
    parts[3] = parts[3].replace(
        "{ name = \"alpha\", type = \"revolute\" }",
        "{ name = \"alpha\", type = \"revolute\", min = -1.0, max = 2.0 }",
    );
    let text = parts.join("[[legs]]");
    match model::parse(&text, "ranged.toml").unwrap().manipulator {
        AnyManipulator::Planar(r) => r,
        _ => panic!("planar model expected"),
    }
}

/// The legs of [`ranged_robot`] and of `paper-3prpr` at phi = -30 deg.
fn lane_legs() -> Vec<PrprLeg> {
    let phi = (-30.0f64).to_radians();
    let mut legs: Vec<PrprLeg> = Vec::new();
    for r in [robot("paper-3prpr"), ranged_robot()] {
        for l in r.legs() {
            legs.push(PrprLeg::detect(l, phi).expect("a 3-PRPR leg"));
        }
    }
    legs
}

/// `solve_lanes` on both paths against `PrprLeg::solve` lane by lane: the same reached
/// lanes, and there the same columns bit for bit. Returns the number of reached lanes.
fn check_lanes(k: &PrprLeg, px: [f64; LANES], py: [f64; LANES]) -> Result<usize, String> {
    let mut reached = 0;
    for path in [KernelPath::Avx2, KernelPath::Scalar] {
        let mut out = LegLanes::ZERO;
        let bits = solve_lanes(path, k, &px, &py, &mut out);
        if bits >> LANES != 0 {
            return Err(format!("{path:?}: bits {bits:b} past the lanes"));
        }
        for l in 0..LANES {
            let got = bits >> l & 1 == 1;
            let want = k.solve(px[l], py[l]);
            if got != want.is_some() {
                return Err(format!(
                    "{path:?} lane {l} at ({:e}, {:e}): reached {got} vs {}",
                    px[l],
                    py[l],
                    want.is_some()
                ));
            }
            if let Some(s) = want {
                reached += 1;
                let (a, b) = (out.state(l).columns(), s.columns());
                let same = a
                    .iter()
                    .flatten()
                    .zip(b.iter().flatten())
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                if !same {
                    return Err(format!("{path:?} lane {l}: {a:?} vs {b:?}"));
                }
            }
        }
    }
    Ok(reached)
}

/// Where the leg's two revolute axes meet (`D = C`, length 0), from the columns at a
/// reachable pose (column 1 gives `C`, column 3 gives `D - P`), and a unit direction.
fn leg_center(k: &PrprLeg) -> (f64, f64) {
    for i in 0..400 {
        let (x, y) = (-2.0 + 0.01 * i as f64, 0.37 - 0.003 * i as f64);
        if let Some(s) = k.solve(x, y) {
            let c = s.columns();
            let (s1, s3) = (c[1][2], c[3][2]);
            let (cx, cy) = (x - c[1][1] / s1, y + c[1][0] / s1);
            let (dx, dy) = (x - c[3][1] / s3, y + c[3][0] / s3);
            return (cx - (dx - x), cy - (dy - y));
        }
    }
    panic!("no reachable pose found");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn batch_ik_equals_solve_on_random_poses(
        xy in prop::array::uniform4((-3.0f64..3.0, -3.0f64..3.0)),
        leg in 0usize..6,
    ) {
        let k = &lane_legs()[leg];
        let px = xy.map(|p| p.0);
        let py = xy.map(|p| p.1);
        check_lanes(k, px, py).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn batch_ik_equals_solve_at_length_limits_and_near_zero_length(
        angles in prop::array::uniform4(-3.2f64..3.2),
        which in prop::array::uniform4(0usize..4),
        ulps in prop::array::uniform4(-8i64..8),
        leg in 0usize..6,
    ) {
        // Lanes mixing reachable and unreachable poses: at the length limits 0.9, 2.1
        // and 0.8, 2.3 (the slack 1e-12 beyond them, a few ulps either side), at
        // MIN_LENGTH = 1e-12 and at length 0.
        let k = &lane_legs()[leg];
        let (x0, y0) = leg_center(k);
        let mut px = [0.0; LANES];
        let mut py = [0.0; LANES];
        for l in 0..LANES {
            // leg 4 (index 1 of the ranged robot) has |l| in [0.8, 2.3]
            let (lo, hi) = if leg == 4 { (0.8, 2.3) } else { (0.9, 2.1) };
            let r: f64 = [lo - 1e-12, hi + 1e-12, 1e-12, 0.0][which[l]];
            let r = f64::from_bits(r.to_bits().saturating_add_signed(ulps[l]));
            px[l] = x0 + r * angles[l].cos();
            py[l] = y0 + r * angles[l].sin();
        }
        check_lanes(k, px, py).map_err(TestCaseError::fail)?;
    }
}

#[test]
fn batch_ik_covers_reachable_unreachable_and_mixed_lanes() {
    // A fixed sweep through every leg's workspace boundary: some batches all reached,
    // some none, some mixed, on every leg (the ranged ones included).
    for (i, k) in lane_legs().iter().enumerate() {
        let (mut all, mut none, mut mixed) = (0, 0, 0);
        for b in 0..2000 {
            let t = b as f64 * 0.0031;
            // a point on a Lissajous curve over [-3, 3] x [-2.5, 2.5], the lanes 4 cm apart
            let (x, y) = (3.0 * (t * 1.7).sin(), 2.5 * (t * 2.3).cos());
            let px: [f64; LANES] = std::array::from_fn(|l| x + 0.04 * l as f64);
            let py: [f64; LANES] = std::array::from_fn(|l| y - 0.03 * l as f64);
            let n = check_lanes(k, px, py).unwrap() / 2;
            match n {
                0 => none += 1,
                LANES => all += 1,
                _ => mixed += 1,
            }
        }
        // paper-3prpr's legs (length >= 0, no maximum) reach every pose here; the
        // ranged ones do not.
        let ranged = i >= 3;
        assert!(
            all > 0 && (!ranged || (none > 0 && mixed > 0)),
            "leg {i}: {all} all, {none} none, {mixed} mixed"
        );
    }
}

#[test]
fn aggregates_of_lanes_equal_aggregates_of_states() {
    // eval_aggregates_lanes on what solve_lanes writes equals eval_aggregates_batch on
    // the leg states (the transposition it replaces) on both paths, at W1 poses.
    let (legs, tol, v, _) = w1();
    let plan = SetPlan::new(&failure_sets(4, 2));
    let mut n = 0;
    for b in 0..500 {
        let px: [f64; LANES] =
            std::array::from_fn(|l| -1.5 + 0.0061 * (b * LANES + l) as f64 % 3.0);
        let py: [f64; LANES] =
            std::array::from_fn(|l| -1.2 + 0.37 * ((b + l) as f64).sin().abs() * 2.4);
        for k in &legs {
            let mut cols = LegLanes::ZERO;
            if solve_lanes(KernelPath::detect(), k, &px, &py, &mut cols) != 0b1111 {
                continue;
            }
            let states: [LegState; LANES] = std::array::from_fn(|l| k.solve(px[l], py[l]).unwrap());
            assert_eq!(LegLanes::from_states(&states), cols);
            for path in [KernelPath::Avx2, KernelPath::Scalar] {
                let (mut s1, mut s2) = (Vec::new(), Vec::new());
                let a = eval_aggregates_lanes(path, &cols, &v, &plan, &tol, 1e-6, &mut |l, m| {
                    s1.push((l, m))
                });
                let b = eval_aggregates_batch(path, &states, &v, &plan, &tol, 1e-6, &mut |l, m| {
                    s2.push((l, m))
                });
                assert_eq!(a, b);
                assert_eq!(s1, s2);
            }
            n += 1;
        }
    }
    assert!(n > 300, "{n} batches");
}

#[test]
fn sweep_with_ranged_legs_equals_the_pose_by_pose_sweep() {
    // Sweep::evaluate_into (batch IK where the leg has no revolute range, solve lane by
    // lane for leg 3) equals Sweep::evaluate pose by pose, bit for bit, on a grid
    // crossing the length limits.
    let r = ranged_robot();
    let grid = Grid {
        x: Axis::new(-2.0, 2.0, 41).unwrap(),
        y: Axis::new(-1.6, 1.6, 29).unwrap(),
    };
    let phi = (-30.0f64).to_radians();
    let opts = MapOptions::new(Vector3::new(1.0, 2.0, 0.873), Vector3::new(0.0, 0.0, phi));
    let fast = Sweep::new(&r, grid, opts).unwrap();
    assert!((0..3).all(|i| fast.is_fast(i)));
    let mut out = vec![PoseResult::default(); grid.len() - 2];
    fast.evaluate_into(2, &mut out).unwrap();
    let mut reachable = 0;
    for (k, o) in out.iter().enumerate() {
        assert_eq!(*o, fast.evaluate(2 + k).unwrap(), "pose {}", 2 + k);
        reachable += usize::from(o.reachable);
    }
    assert!(
        reachable > 20 && reachable < out.len() - 20,
        "{reachable} reachable"
    );
}

#[test]
fn aggregates_added_into_an_accumulator_equal_f64_min_and_sums() {
    // eval_aggregates_lanes_into over the three W1 legs and random matrices (some lanes
    // with J rejected) from a start holding NaN, 0, +inf and finite values: n_full summed
    // and the minima as f64::min(acc, leg's) lane by lane, bit for bit, on both paths.
    let (legs, tol, v, _) = w1();
    let plan = SetPlan::new(&failure_sets(4, 2));
    let start = LegAggregates {
        ok_j: [true, false, true, false],
        worst_sigma_min: [f64::NAN, 0.0, f64::INFINITY, 2e-3],
        min_relative_manipulability: [0.5, f64::NAN, 1e-9, f64::INFINITY],
        n_full: [3, 0, 7, 1],
    };
    let mut rng = 0x2545f4914f6cdd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut rejected = 0;
    for b in 0..200 {
        let px: [f64; LANES] = std::array::from_fn(|_| 1.5 * next());
        let py: [f64; LANES] = std::array::from_fn(|_| 1.2 * next());
        let mut cols: Vec<LegLanes> = Vec::new();
        for k in &legs {
            let mut c = LegLanes::ZERO;
            solve_lanes(KernelPath::detect(), k, &px, &py, &mut c);
            cols.push(c);
        }
        // a random leg too, one lane rank deficient (J rejected)
        let mut st: [LegState; LANES] = std::array::from_fn(|_| {
            LegState::from_columns(std::array::from_fn(|_| {
                std::array::from_fn(|_| 2.0 * next())
            }))
        });
        let mut c = st[b % LANES].columns();
        c[2] = c[0];
        c[3] = c[1];
        st[b % LANES] = LegState::from_columns(c);
        cols.push(LegLanes::from_states(&st));
        for path in [KernelPath::Avx2, KernelPath::Scalar] {
            let mut acc = start;
            let mut want = start;
            for c in &cols {
                let (mut s1, mut s2) = (Vec::new(), Vec::new());
                let ok = eval_aggregates_lanes_into(
                    path,
                    c,
                    &v,
                    &plan,
                    &tol,
                    1e-6,
                    &mut acc,
                    &mut |l, m| s1.push((l, m)),
                );
                let a = eval_aggregates_lanes(path, c, &v, &plan, &tol, 1e-6, &mut |l, m| {
                    s2.push((l, m))
                });
                assert_eq!(ok, a.ok_j);
                assert_eq!(s1, s2);
                rejected += a.ok_j.iter().filter(|&&o| !o).count();
                for l in 0..LANES {
                    want.n_full[l] += a.n_full[l];
                    want.worst_sigma_min[l] = want.worst_sigma_min[l].min(a.worst_sigma_min[l]);
                    want.min_relative_manipulability[l] =
                        want.min_relative_manipulability[l].min(a.min_relative_manipulability[l]);
                }
            }
            assert_eq!(acc.ok_j, start.ok_j);
            assert_eq!(acc.n_full, want.n_full);
            let bits = |x: [f64; LANES]| x.map(f64::to_bits);
            assert_eq!(
                bits(acc.worst_sigma_min),
                bits(want.worst_sigma_min),
                "{path:?}"
            );
            assert_eq!(
                bits(acc.min_relative_manipulability),
                bits(want.min_relative_manipulability),
                "{path:?}"
            );
        }
    }
    assert!(rejected >= 200, "{rejected} lanes with J rejected");
}
