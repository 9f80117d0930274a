//! Spatial workspace maps (issue 12): the fast path of `map::spatial_kernel` equals the
//! library path (IK, eq. 7, 14-15, Jacobi SVD of every set) on random poses of both
//! spatial built-ins for K = 1, 2, 3, with twists that some sets recover and others not,
//! and at and near poses where a set (or a whole leg) becomes singular, found by bisection.

use parafault::leg::LegJacobian;
use parafault::linalg::Tolerances;
use parafault::manipulator::Manipulator;
use parafault::map::kernel::Outcome;
use parafault::map::spatial_kernel::{eval_sets, eval_tally, SpatialJacobian};
use parafault::map::SetTally;
use parafault::map::{failure_sets, Axis, Grid, MapOptions, PoseResult, SetResult, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::{DMatrix, SVector};
use parafault::recovery::Verdict;
use parafault::singularity::{failure_measure, failure_measures, FailureMeasure};

type V6 = SVector<f64, 6>;

fn robot(name: &str) -> Manipulator<6> {
    match model::load(name).unwrap().manipulator {
        AnyManipulator::Spatial(m) => m,
        AnyManipulator::Planar(_) => panic!("spatial model expected"),
    }
}

/// A small deterministic generator (xorshift), uniform in [-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn same_sets(a: &[SetResult], b: &[SetResult], what: &str) {
    same_sets_near(a, b, what, false);
}

/// `near`: at a near-singular pose, a set of rank 6 with `sigma_min < 1e-6` goes to the
/// SVD on both paths, but their Jacobians differ by rounding (the map's closed-form IK
/// against the library's frames): `V_perp` there is rounding noise of the size of the
/// tolerance (`eps |V| / sigma_min`), so its verdict is not compared (the numbers are).
fn same_sets_near(a: &[SetResult], b: &[SetResult], what: &str, near: bool) -> usize {
    assert_eq!(a.len(), b.len(), "{what}");
    let mut noise = 0;
    for (x, y) in a.iter().zip(b) {
        let noisy = near && y.rank == 6 && y.sigma_min < 1e-6;
        noise += noisy as usize;
        assert_eq!(
            (x.leg, x.joints, x.rank),
            (y.leg, y.joints, y.rank),
            "{what}: {x:?} vs {y:?}"
        );
        assert!(noisy || x.verdict == y.verdict, "{what}: {x:?} vs {y:?}");
        assert!(
            close(x.sigma_min, y.sigma_min, 1e-9),
            "{what}: {x:?} vs {y:?}"
        );
        assert!(
            close(x.relative_manipulability, y.relative_manipulability, 1e-9),
            "{what}: {x:?} vs {y:?}"
        );
    }
    noise
}

/// Sweeps over the single pose `c` (fast and general), K jammed joints at most.
fn sweeps<'a>(
    r: &'a Manipulator<6>,
    c: &V6,
    v: Option<V6>,
    k: usize,
) -> (Sweep<'a, 6>, Sweep<'a, 6>) {
    let grid = Grid {
        x: Axis::new(c[0], c[0], 1).unwrap(),
        y: Axis::new(c[1], c[1], 1).unwrap(),
    };
    let mk = |fast: bool| {
        let mut o = MapOptions::new(V6::zeros(), *c);
        o.twist = v;
        o.max_failures = k;
        o.fast = fast;
        Sweep::new(r, grid, o).unwrap()
    };
    (mk(true), mk(false))
}

/// Two map rows equal to the last bit.
fn same_row(a: &PoseResult, b: &PoseResult, what: &str) {
    assert_eq!(
        (a.reachable, a.n_full, a.all_single_full),
        (b.reachable, b.n_full, b.all_single_full),
        "{what}: {a:?} vs {b:?}"
    );
    assert_eq!(
        (
            a.worst_sigma_min.to_bits(),
            a.min_relative_manipulability.to_bits()
        ),
        (
            b.worst_sigma_min.to_bits(),
            b.min_relative_manipulability.to_bits()
        ),
        "{what}: {a:?} vs {b:?}"
    );
    assert_eq!(a, b, "{what}");
}

/// `eval_tally` equals `eval_sets` reduced as `Sweep::visit` reports the sets (the
/// closed-form ones in order, the ones it hands on after them): the same sets handed on,
/// the same aggregates to the last bit. Returns the number handed on.
fn tally_equals_sets(jac: &SpatialJacobian, v: &[f64; 6], sets: &[u16], tol: &Tolerances) -> usize {
    let (mut a, mut pa) = (SetTally::default(), Vec::new());
    let done_a = eval_sets(jac, v, sets, tol, 1e-6, &mut |o| match o {
        Outcome::Done(r) => a.add(&r),
        Outcome::NeedsSvd(m) => pa.push(m),
    });
    let (mut b, mut pb) = (SetTally::default(), Vec::new());
    let done_b = eval_tally(jac, v, sets, tol, 1e-6, &mut b, &mut |m| pb.push(m));
    assert_eq!(done_a, done_b, "{jac:?}");
    if done_a {
        assert_eq!(pa, pb, "{jac:?}");
        assert_eq!(
            (a.n_full, a.all_single_full),
            (b.n_full, b.all_single_full),
            "{jac:?}"
        );
        assert_eq!(a.worst_sigma_min.to_bits(), b.worst_sigma_min.to_bits());
        assert_eq!(
            a.min_relative_manipulability.to_bits(),
            b.min_relative_manipulability.to_bits()
        );
    } else {
        assert_eq!(
            b,
            SetTally::default(),
            "nothing added when the leg is handed on"
        );
    }
    pa.len()
}

/// Compares both paths at pose `c`; returns the fast path's sets (None if unreachable).
fn compare(
    r: &Manipulator<6>,
    c: &V6,
    v: Option<V6>,
    k: usize,
    what: &str,
) -> Option<Vec<SetResult>> {
    compare_near(r, c, v, k, what, false)
}

fn compare_near(
    r: &Manipulator<6>,
    c: &V6,
    v: Option<V6>,
    k: usize,
    what: &str,
    near: bool,
) -> Option<Vec<SetResult>> {
    let (fast, slow) = sweeps(r, c, v, k);
    assert!((0..r.legs().len()).all(|i| fast.is_fast(i) && !slow.is_fast(i)));
    let a = fast.evaluate_sets(0).unwrap();
    let b = slow.evaluate_sets(0).unwrap();
    assert_eq!(a.is_some(), b.is_some(), "{what}: reachability");
    // The map rows' path (per-leg tallies, no SetResult per set) equals the per-set one
    // to the last bit.
    let mut rows = [PoseResult::default()];
    fast.evaluate_into(0, &mut rows).unwrap();
    same_row(&rows[0], &fast.evaluate(0).unwrap(), what);
    if let (Some(a), Some(b)) = (&a, &b) {
        let noise = same_sets_near(a, b, what, near);
        let (pa, pb) = (fast.evaluate(0).unwrap(), slow.evaluate(0).unwrap());
        if noise == 0 {
            assert_eq!(
                (pa.n_full, pa.all_single_full),
                (pb.n_full, pb.all_single_full),
                "{what}"
            );
        }
        assert!(
            close(pa.worst_sigma_min, pb.worst_sigma_min, 1e-9),
            "{what}"
        );
    }
    a
}

/// The Jacobian of leg `leg` at pose coordinates `c` (library IK).
fn leg_jacobian(r: &Manipulator<6>, c: &V6, leg: usize) -> Option<DMatrix<f64>> {
    let config = r.inverse_kinematics(&r.pose(c), &[], None).ok()?;
    let j = &r.leg_jacobians(&config)[leg];
    Some(DMatrix::from_fn(6, j.ncols(), |a, b| j[(a, b)]))
}

/// A twist that the healthy joints of leg 0 make with joints 0 and 1 jammed (so the
/// sets {0}, {1}, {0, 1} of that leg are fully recoverable).
fn recoverable_twist(r: &Manipulator<6>, c: &V6, rng: &mut Rng) -> Option<V6> {
    let j = leg_jacobian(r, c, 0)?;
    let mut qd: Vec<f64> = (0..j.ncols()).map(|_| rng.next()).collect();
    qd[0] = 0.0;
    qd[1] = 0.0;
    let v = &j * parafault::nalgebra::DVector::from_vec(qd);
    Some(V6::from_fn(|a, _| v[a]))
}

fn random_pose(rng: &mut Rng, xy: f64, dz: f64, ang_deg: f64) -> V6 {
    let a = ang_deg.to_radians();
    V6::new(
        xy * rng.next(),
        xy * rng.next(),
        1.0 + dz * rng.next(),
        a * rng.next(),
        a * rng.next(),
        a * rng.next(),
    )
}

#[test]
fn spatial_fast_path_equals_the_library_on_random_poses() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (name, xy, dz, ang) in [
        ("stewart-6ups", 0.25, 0.25, 20.0),
        ("redundant-6pups", 0.12, 0.12, 12.0),
    ] {
        let r = robot(name);
        for k in [1, 2, 3] {
            let mut reachable = 0;
            let mut full = 0;
            let mut partial = 0;
            for n in 0..40 {
                let c = random_pose(&mut rng, xy, dz, ang);
                let v = match n % 3 {
                    0 => Some(V6::from_fn(|_, _| rng.next())),
                    1 => recoverable_twist(&r, &c, &mut rng),
                    _ => None,
                };
                if let Some(sets) = compare(&r, &c, v, k, &format!("{name} K = {k}, pose {c:?}")) {
                    reachable += 1;
                    full += sets.iter().filter(|s| s.verdict == Verdict::Full).count();
                    partial += sets
                        .iter()
                        .filter(|s| s.verdict == Verdict::Partial)
                        .count();
                }
            }
            assert!(reachable >= 30, "{name}: {reachable} reachable poses");
            // Every single jam of redundant-6pups keeps rank 6 (the model's design): all full.
            assert!(full > 0, "{name} K = {k}: no full verdict");
            assert!(
                partial > 0 || (name == "redundant-6pups" && k == 1),
                "{name} K = {k}: no partial verdict"
            );
        }
    }
}

#[test]
fn redundant_legs_have_nonzero_single_failure_measures_on_the_fast_path() {
    // The 7-joint legs are where sigma_min and the relative manipulability are not 0.
    let r = robot("redundant-6pups");
    let c = V6::new(0.03, -0.05, 1.02, 0.05, -0.03, 0.08);
    let sets = compare(
        &r,
        &c,
        Some(V6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2)),
        2,
        "6pups",
    )
    .unwrap();
    let singles: Vec<_> = sets.iter().filter(|s| s.size() == 1).collect();
    assert_eq!(singles.len(), 6 * 7);
    assert!(singles.iter().all(|s| s.rank == 6 && s.sigma_min > 0.01));
    assert!(singles
        .iter()
        .all(|s| s.relative_manipulability > 0.0 && s.relative_manipulability < 1.0));
}

/// Bisection on `t` in `[a, b]` (g(a), g(b) of opposite signs) of `g(t)`; stops early
/// (at the last point where `g` is defined) if the IK fails on the way.
fn bisect(mut a: f64, mut b: f64, g: &dyn Fn(f64) -> Option<f64>) -> Option<f64> {
    let ga = g(a)?;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m == a || m == b {
            break;
        }
        let Some(gm) = g(m) else {
            break;
        };
        if (gm > 0.0) == (ga > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    Some(a)
}

/// Poses along `c0 + t dir` where `det` (of some square part of a leg Jacobian) changes
/// sign, refined by bisection; each is checked to be singular by the library SVD
/// (`sigma_min < 1e-9 sigma_1` of the set), then both paths are compared at it and at
/// distances 1e-3 ... 1e-13 from it.
fn near_singular(
    r: &Manipulator<6>,
    name: &str,
    lines: &[(V6, V6)],
    leg: usize,
    jammed: &[usize],
    k: usize,
) -> usize {
    let det = |c: &V6| -> Option<f64> {
        let j = leg_jacobian(r, c, leg)?;
        let keep: Vec<usize> = (0..j.ncols()).filter(|q| !jammed.contains(q)).collect();
        Some(DMatrix::from_fn(6, 6, |a, b| j[(a, keep[b])]).determinant())
    };
    let mut found = 0;
    for (c0, dir) in lines {
        let at = |t: f64| c0 + dir * t;
        let ts: Vec<f64> = (0..=40).map(|i| i as f64 / 40.0).collect();
        for w in ts.windows(2) {
            let (Some(d0), Some(d1)) = (det(&at(w[0])), det(&at(w[1]))) else {
                continue;
            };
            if (d0 > 0.0) == (d1 > 0.0) {
                continue;
            }
            let Some(ts) = bisect(w[0], w[1], &|t| det(&at(t))) else {
                continue;
            };
            let c = at(ts);
            let Some(j) = leg_jacobian(r, &c, leg) else {
                continue;
            };
            let jj = parafault::nalgebra::OMatrix::<
                f64,
                parafault::nalgebra::Const<6>,
                parafault::nalgebra::Dyn,
            >::from_fn(j.ncols(), |a, b| j[(a, b)]);
            let m = failure_measure(&jj, jammed, None, &r.tolerances).unwrap();
            let s1 = j.norm();
            // A jump of the assembly branch also changes the sign: only true singularities
            // (below the fast path's switch, 1e-6).
            if m.sigma_min >= 1e-7 * s1 && m.rank == 6 {
                continue;
            }
            found += 1;
            let v = Some(V6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2));
            compare_near(r, &c, v, k, &format!("{name}: singular pose {c:?}"), true);
            for e in 3..=13 {
                for s in [-1.0, 1.0] {
                    let cc = at(ts + s * 10f64.powi(-e));
                    let what = format!("{name}: {s}e-{e} from {c:?}");
                    compare_near(r, &cc, v, k, &what, true);
                }
            }
        }
    }
    found
}

#[test]
fn spatial_fast_path_equals_the_library_at_and_near_singular_sets() {
    // redundant-6pups: the single jam of joint h of a leg is singular where the null
    // vector's entry h vanishes, i.e. det(J without column h) = 0; outside the documented
    // workspace along lines in x, z and roll.
    let r = robot("redundant-6pups");
    let home = V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let lines = [
        (home, V6::new(0.6, 0.0, 0.0, 0.0, 0.0, 0.0)),
        (home, V6::new(-0.6, 0.0, 0.0, 0.0, 0.0, 0.0)),
        (home, V6::new(0.0, 0.5, 0.0, 0.0, 0.0, 0.0)),
        (home, V6::new(0.0, -0.5, 0.0, 0.0, 0.0, 0.0)),
        (home, V6::new(0.0, 0.0, 0.0, 0.9, 0.0, 0.0)),
        (home, V6::new(0.0, 0.0, 0.0, 0.0, 0.9, 0.0)),
        (home, V6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.2)),
        (home, V6::new(0.3, 0.2, 0.4, 0.3, -0.4, 0.5)),
    ];
    let mut found = 0;
    for h in 0..7 {
        for k in [1, 2] {
            found += near_singular(&r, "redundant-6pups", &lines, 0, &[h], k);
        }
    }
    assert!(found >= 4, "only {found} singular poses found");
}

/// The kernel with the library path where it hands a set (or the leg) on, as `Sweep`
/// runs it, in `failure_sets` order.
fn kernel_sets(j: &LegJacobian<6>, v: &V6, k: usize, tol: &Tolerances) -> Vec<SetResult> {
    let jac = SpatialJacobian::from_fn(j.ncols(), |a, b| j[(a, b)]).unwrap();
    let sets = failure_sets(j.ncols(), k);
    let vv: [f64; 6] = std::array::from_fn(|a| v[a]);
    let mut out = Vec::new();
    let mut pending = Vec::new();
    let from = |m: &FailureMeasure| SetResult {
        leg: 0,
        joints: m.joints.iter().fold(0u16, |a, &q| a | (1 << q)),
        rank: m.rank as u8,
        sigma_min: m.sigma_min,
        relative_manipulability: m.relative_manipulability,
        verdict: m.verdict.unwrap(),
    };
    let done = eval_sets(&jac, &vv, &sets, tol, 1e-6, &mut |o| match o {
        Outcome::Done(r) => out.push(r),
        Outcome::NeedsSvd(mask) => pending.push(mask),
    });
    tally_equals_sets(&jac, &vv, &sets, tol);
    if !done {
        return failure_measures(j, k, Some(v), tol)
            .unwrap()
            .iter()
            .map(from)
            .collect();
    }
    for mask in pending {
        let joints: Vec<usize> = (0..j.ncols()).filter(|q| mask & (1 << q) != 0).collect();
        out.push(from(&failure_measure(j, &joints, Some(v), tol).unwrap()));
    }
    out.sort_by_key(|r| sets.iter().position(|&m| m == r.joints));
    out
}

#[test]
fn spatial_kernel_equals_the_svd_at_and_near_singular_matrices() {
    // Leg Jacobians of both built-ins at a regular pose, made singular for one set of
    // healthy columns (one healthy column replaced by a combination of the others, plus
    // eps times itself), for eps from 1e-1 down to 1e-15 and 0: the kernel must give the
    // library's numbers on both sides of its switch and at the singularity itself.
    let c = V6::new(0.04, -0.03, 1.02, 0.05, -0.04, 0.07);
    let v = V6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2);
    let mut handed_on = 0;
    let mut closed = 0;
    for name in ["stewart-6ups", "redundant-6pups"] {
        let r = robot(name);
        let tol = r.tolerances;
        let j0 = leg_jacobian(&r, &c, 1).unwrap();
        let l = j0.ncols();
        // The set whose healthy columns become singular: none (the leg itself) for the
        // 6-joint leg, each single jam of the 7-joint leg.
        let jammed_sets: Vec<Vec<usize>> = if l == 6 {
            vec![vec![]]
        } else {
            (0..l).map(|h| vec![h]).collect()
        };
        for jammed in jammed_sets {
            let healthy: Vec<usize> = (0..l).filter(|q| !jammed.contains(q)).collect();
            let target = healthy[healthy.len() / 2];
            for e in (1..=15).map(|e| 10f64.powi(-e)).chain([0.0]) {
                let mut j = j0.clone();
                for row in 0..6 {
                    let comb: f64 = healthy
                        .iter()
                        .filter(|&&q| q != target)
                        .enumerate()
                        .map(|(n, &q)| (0.3 + 0.1 * n as f64) * j0[(row, q)])
                        .sum();
                    j[(row, target)] = comb + e * j0[(row, target)];
                }
                let jj = LegJacobian::<6>::from_fn(l, |a, b| j[(a, b)]);
                for k in [1, 2, 3] {
                    for tw in [v, V6::from_fn(|a, _| j[(a, target)])] {
                        let a = kernel_sets(&jj, &tw, k, &tol);
                        let b: Vec<SetResult> = failure_measures(&jj, k, Some(&tw), &tol)
                            .unwrap()
                            .iter()
                            .map(|m| SetResult {
                                leg: 0,
                                joints: m.joints.iter().fold(0u16, |a, &q| a | (1 << q)),
                                rank: m.rank as u8,
                                sigma_min: m.sigma_min,
                                relative_manipulability: m.relative_manipulability,
                                verdict: m.verdict.unwrap(),
                            })
                            .collect();
                        same_sets(&a, &b, &format!("{name} {jammed:?} eps {e:e} K = {k}"));
                    }
                }
                let jac = SpatialJacobian::from_fn(l, |a, b| jj[(a, b)]).unwrap();
                let sets = failure_sets(l, 1);
                let vv: [f64; 6] = std::array::from_fn(|a| v[a]);
                eval_sets(&jac, &vv, &sets, &tol, 1e-6, &mut |o| match o {
                    Outcome::Done(_) => closed += 1,
                    Outcome::NeedsSvd(_) => handed_on += 1,
                });
            }
        }
    }
    // Both sides of the switch were exercised.
    assert!(
        closed > 100 && handed_on > 10,
        "{closed} closed form, {handed_on} to the SVD"
    );
}

/// The map of `name` over the grid of the golden file `bench/w2_numpy_*_n10.csv` (K = 3,
/// z = 1, twist of W2) equals the numpy baseline's to 1e-9, pose by pose.
fn equals_numpy_golden(name: &str, file: &str, half: f64) {
    let text =
        std::fs::read_to_string(format!("{}/../../bench/{file}", env!("CARGO_MANIFEST_DIR")))
            .unwrap();
    let r = robot(name);
    let grid = Grid {
        x: Axis::new(-half, half, 10).unwrap(),
        y: Axis::new(-half, half, 10).unwrap(),
    };
    let mut o = MapOptions::new(
        V6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2),
        V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    );
    o.max_failures = 3;
    let sweep = Sweep::new(&r, grid, o).unwrap();
    assert!((0..r.legs().len()).all(|i| sweep.is_fast(i)));
    let mut rows = 0;
    let mut reachable = 0;
    for (p, line) in text.lines().skip(1).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let (x, y) = grid.point(p);
        assert!(close(f[0].parse().unwrap(), x, 1e-12) && close(f[1].parse().unwrap(), y, 1e-12));
        let pr = sweep.evaluate(p).unwrap();
        assert_eq!(f[2] == "true", pr.reachable, "{name} pose {p}: {line}");
        if pr.reachable {
            reachable += 1;
            for (got, col) in [(pr.worst_sigma_min, 3), (pr.min_relative_manipulability, 4)] {
                let want: f64 = f[col].parse().unwrap();
                assert!(close(got, want, 1e-9), "{name} pose {p}: {line} vs {pr:?}");
            }
            assert_eq!(f[5].parse::<u32>().unwrap(), pr.n_full, "{name} pose {p}");
        }
        rows += 1;
    }
    assert_eq!(rows, 100);
    assert!(reachable >= 30, "{name}: {reachable} reachable poses");
}

#[test]
fn w2_maps_equal_the_numpy_golden_files() {
    equals_numpy_golden("stewart-6ups", "w2_numpy_stewart_n10.csv", 1.2);
    equals_numpy_golden("redundant-6pups", "w2_numpy_6pups_n10.csv", 0.6);
}

#[test]
fn six_joint_sets_with_an_ill_conditioned_gram_matrix_equal_the_svd() {
    // A stewart-6ups leg Jacobian whose inverse has rows 0 and 1 turned towards each
    // other (p1 -> p0 + t p1): the Gram matrix of the pairs and triples with joints 0 and 1
    // has a Hadamard ratio below GRAM_MIN_RATIO for small t (asserted), so those sets take
    // the re-orthogonalised Gram-Schmidt fallback, the others the closed form; every set
    // must equal the library's SVD path, for twists recovered by some sets and not.
    use parafault::map::spatial_kernel::GRAM_MIN_RATIO;
    let r = robot("stewart-6ups");
    let tol = r.tolerances;
    let c = V6::new(0.04, -0.03, 1.02, 0.05, -0.04, 0.07);
    let j0 = leg_jacobian(&r, &c, 2).unwrap();
    let p0 = j0.clone().try_inverse().unwrap();
    let mut below = 0;
    for t in [0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3] {
        let mut p = p0.clone();
        for col in 0..6 {
            p[(1, col)] = p0[(0, col)] + t * p0[(1, col)];
        }
        let j = p.clone().try_inverse().unwrap();
        let (r0, r1) = (p.row(0), p.row(1));
        let ratio = (r0.dot(&r0) * r1.dot(&r1) - r0.dot(&r1).powi(2)) / (r0.dot(&r0) * r1.dot(&r1));
        below += (ratio < GRAM_MIN_RATIO) as usize;
        let jj = LegJacobian::<6>::from_fn(6, |a, b| j[(a, b)]);
        let v = V6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2);
        // In the range of the columns 2..5 (recovered by the sets that jam 0 and 1 only).
        let in_range = V6::from_fn(|a, _| 0.3 * j[(a, 2)] - 0.7 * j[(a, 4)] + j[(a, 5)]);
        for k in [2, 3] {
            for tw in [v, in_range] {
                let a = kernel_sets(&jj, &tw, k, &tol);
                let b: Vec<SetResult> = failure_measures(&jj, k, Some(&tw), &tol)
                    .unwrap()
                    .iter()
                    .map(|m| SetResult {
                        leg: 0,
                        joints: m.joints.iter().fold(0u16, |a, &q| a | (1 << q)),
                        rank: m.rank as u8,
                        sigma_min: m.sigma_min,
                        relative_manipulability: m.relative_manipulability,
                        verdict: m.verdict.unwrap(),
                    })
                    .collect();
                same_sets(&a, &b, &format!("t {t:e} K = {k}"));
                let full = a.iter().filter(|s| s.verdict == Verdict::Full).count();
                if tw == in_range {
                    assert!(full > 0, "t {t:e} K = {k}: some set recovers");
                }
            }
        }
    }
    assert!(below >= 3, "{below} of 6 below the ratio");
}

#[test]
fn map_rows_from_leg_tallies_equal_the_per_set_path() {
    // `Sweep::evaluate_into` (spatial legs, a twist: the per-leg tallies of
    // `eval_tally`) against `Sweep::evaluate` (every SetResult through `visit`) pose by
    // pose, to the last bit: both built-ins, K = 1, 2, 3, grids reaching past the
    // workspace (unreachable poses), tilted platforms, the W2 twist, a zero twist (every
    // set recovered) and a twist in the range of some sets.
    for (name, half) in [("stewart-6ups", 1.0), ("redundant-6pups", 0.8)] {
        let r = robot(name);
        let mut rng = Rng(0x5851_f42d_4c95_7f2d);
        let center = V6::new(0.03, -0.02, 1.0, 0.04, -0.03, 0.05);
        let twists = [
            V6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2),
            V6::zeros(),
            recoverable_twist(&r, &center, &mut rng).unwrap(),
        ];
        let (mut reachable, mut unreachable, mut full) = (0, 0, 0);
        for k in [1, 2, 3] {
            for (t, v) in twists.iter().enumerate() {
                let (h, n) = if t == 2 { (0.03, 5) } else { (half, 9) };
                let grid = Grid {
                    x: Axis::new(center[0] - h, center[0] + h, n).unwrap(),
                    y: Axis::new(center[1] - h, center[1] + h, n).unwrap(),
                };
                let mut o = MapOptions::new(*v, center);
                o.max_failures = k;
                let sweep = Sweep::new(&r, grid, o).unwrap();
                assert!((0..r.legs().len()).all(|i| sweep.is_fast(i)));
                let mut rows = vec![PoseResult::default(); grid.len()];
                sweep.evaluate_into(0, &mut rows).unwrap();
                for (p, row) in rows.iter().enumerate() {
                    let what = format!("{name} K = {k} twist {t} pose {p}");
                    same_row(row, &sweep.evaluate(p).unwrap(), &what);
                    if row.reachable {
                        reachable += 1;
                        full += row.n_full;
                    } else {
                        unreachable += 1;
                    }
                }
                // A part of a grid, from an offset.
                let mut part = vec![PoseResult::default(); 7];
                sweep.evaluate_into(3, &mut part).unwrap();
                assert_eq!(part[..], rows[3..10], "{name} K = {k}");
            }
        }
        assert!(
            reachable > 100 && unreachable > 20 && full > 100,
            "{name}: {reachable} reachable, {unreachable} unreachable, {full} full"
        );
    }
}

#[test]
fn leg_tallies_equal_the_sets_near_the_verdict_threshold() {
    // Twists V = A x + eps r for each set (A its healthy columns, r random): as eps runs
    // through 1e-13 ... 1e-5 the set's V_perp crosses the verdict tolerance, so the
    // verdicts of eval_tally (singles and pairs of 6-joint legs in its own loops) and of
    // eval_sets must agree where they are close to it, on every leg of both built-ins.
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let mut n_full = 0;
    let mut n_sets = 0;
    for name in ["stewart-6ups", "redundant-6pups"] {
        let r = robot(name);
        let tol = r.tolerances;
        for c in [
            V6::new(0.04, -0.03, 1.02, 0.05, -0.04, 0.07),
            V6::new(-0.08, 0.05, 0.97, -0.1, 0.06, -0.12),
        ] {
            for leg in 0..r.legs().len() {
                let j = leg_jacobian(&r, &c, leg).unwrap();
                let l = j.ncols();
                let jac = SpatialJacobian::from_fn(l, |a, b| j[(a, b)]).unwrap();
                let sets = failure_sets(l, 3);
                for &mask in sets.iter().step_by(3) {
                    let x: Vec<f64> = (0..l)
                        .map(|q| {
                            if mask & (1 << q) != 0 {
                                0.0
                            } else {
                                rng.next()
                            }
                        })
                        .collect();
                    let rr: [f64; 6] = std::array::from_fn(|_| rng.next());
                    for e in 0..=32 {
                        let eps = 10f64.powf(-13.0 + e as f64 / 4.0);
                        let v: [f64; 6] = std::array::from_fn(|a| {
                            (0..l).map(|q| j[(a, q)] * x[q]).sum::<f64>() + eps * rr[a]
                        });
                        tally_equals_sets(&jac, &v, &sets, &tol);
                        let mut t = SetTally::default();
                        eval_tally(&jac, &v, &sets, &tol, 1e-6, &mut t, &mut |_| {});
                        n_full += t.n_full;
                        n_sets += sets.len() as u32;
                    }
                }
            }
        }
    }
    assert!(
        n_full > n_sets / 20 && n_full < n_sets / 2,
        "{n_full} of {n_sets} full"
    );
}
