//! Workspace maps: the fast kernel equals the library path (IK, eq. 7, 9-11,
//! Jacobi SVD) on sampled and near-singular poses, and the W1 map equals the numpy
//! baseline's golden file `bench/w1_numpy_n100.csv` to 1e-9.

use parafault::manipulator::Manipulator;
use parafault::map::kernel::PrprLeg;
use parafault::map::{failure_sets, Axis, Grid, MapOptions, SetResult, Sweep};
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::{DMatrix, Vector3};
use parafault::recovery::Verdict;
use parafault::singularity::{failure_measure, inspect};

fn robot(name: &str) -> Manipulator<3> {
    match model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => panic!("planar model expected"),
    }
}

fn w1_options(fast: bool) -> MapOptions<3> {
    let mut o = MapOptions::new(
        Vector3::new(1.0, 2.0, 0.873),
        Vector3::new(0.0, 0.0, (-30.0f64).to_radians()),
    );
    o.fast = fast;
    o
}

fn w1_grid(n: usize) -> Grid {
    Grid {
        x: Axis::new(-1.5, 1.5, n).unwrap(),
        y: Axis::new(-1.2, 1.2, n).unwrap(),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn same_sets(a: &[SetResult], b: &[SetResult], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(
            (x.leg, x.joints, x.rank, x.verdict),
            (y.leg, y.joints, y.rank, y.verdict),
            "{what}: {x:?} vs {y:?}"
        );
        assert!(
            close(x.sigma_min, y.sigma_min, 1e-9),
            "{what}: {x:?} vs {y:?}"
        );
        assert!(
            close(x.relative_manipulability, y.relative_manipulability, 1e-9),
            "{what}: {x:?} vs {y:?}"
        );
    }
}

#[test]
fn the_paper_3prpr_runs_on_the_fast_kernel_and_others_do_not() {
    let r = robot("paper-3prpr");
    let s = Sweep::new(&r, w1_grid(3), w1_options(true)).unwrap();
    assert!((0..3).all(|i| s.is_fast(i)));
    assert_eq!(s.sets_per_pose(), 30);
    let r = robot("paper-3rpr");
    let s = Sweep::new(&r, w1_grid(3), w1_options(true)).unwrap();
    assert!((0..3).all(|i| !s.is_fast(i)));
}

#[test]
fn failure_sets_are_singles_then_pairs_in_combination_order() {
    let s = failure_sets(4, 2);
    assert_eq!(
        s,
        vec![0b0001, 0b0010, 0b0100, 0b1000, 0b0011, 0b0101, 0b1001, 0b0110, 0b1010, 0b1100]
    );
    assert_eq!(failure_sets(4, 4).len(), 15);
    assert_eq!(failure_sets(3, 9).len(), 7);
}

#[test]
fn fast_kernel_equals_the_library_path_on_a_grid() {
    let r = robot("paper-3prpr");
    let grid = Grid {
        x: Axis::new(-2.5, 2.5, 23).unwrap(),
        y: Axis::new(-2.0, 2.0, 19).unwrap(),
    };
    for k in [1, 2, 3, 4] {
        let mut of = w1_options(true);
        let mut og = w1_options(false);
        of.max_failures = k;
        og.max_failures = k;
        let fast = Sweep::new(&r, grid, of).unwrap();
        let slow = Sweep::new(&r, grid, og).unwrap();
        let mut reachable = 0;
        for p in (0..grid.len()).step_by(if k > 2 { 7 } else { 1 }) {
            let a = fast.evaluate_sets(p).unwrap();
            let b = slow.evaluate_sets(p).unwrap();
            assert_eq!(a.is_some(), b.is_some(), "reachability at pose {p}");
            if let (Some(a), Some(b)) = (a, b) {
                reachable += 1;
                same_sets(&a, &b, &format!("K = {k}, pose {p}"));
                let (pa, pb) = (fast.evaluate(p).unwrap(), slow.evaluate(p).unwrap());
                assert_eq!(
                    (pa.n_full, pa.all_single_full),
                    (pb.n_full, pb.all_single_full)
                );
            }
        }
        assert!(reachable > 20);
    }
}

#[test]
fn map_values_equal_per_pose_inspect() {
    // Independent of the map module: Newton IK, then singularity::inspect (the library
    // behind `parafault inspect`) at each pose.
    let r = robot("paper-3prpr");
    let grid = w1_grid(9);
    let sweep = Sweep::new(&r, grid, w1_options(true)).unwrap();
    let v = Vector3::new(1.0, 2.0, 0.873);
    for p in 0..grid.len() {
        let (x, y) = grid.point(p);
        let pose = r.pose(&Vector3::new(x, y, (-30.0f64).to_radians()));
        let config = r.inverse_kinematics(&pose, &[], None).unwrap();
        let ins = inspect(&r, &config, Some(&v), 2).unwrap();
        let sets = sweep.evaluate_sets(p).unwrap().unwrap();
        let reference: Vec<_> = ins
            .legs
            .iter()
            .flat_map(|l| l.failures.iter().map(move |m| (l.leg, m)))
            .collect();
        assert_eq!(sets.len(), reference.len());
        let mut n_full = 0;
        for (s, (leg, m)) in sets.iter().zip(&reference) {
            let mask = m.joints.iter().fold(0u16, |a, &k| a | (1 << k));
            assert_eq!((s.leg, s.joints, s.rank as usize), (*leg, mask, m.rank));
            assert_eq!(Some(s.verdict), m.verdict, "pose {p}: {s:?} vs {m:?}");
            assert!(close(s.sigma_min, m.sigma_min, 1e-9), "{s:?} vs {m:?}");
            assert!(close(
                s.relative_manipulability,
                m.relative_manipulability,
                1e-9
            ));
            n_full += (s.verdict == Verdict::Full) as u32;
        }
        let pr = sweep.evaluate(p).unwrap();
        assert!(close(
            pr.worst_sigma_min,
            ins.worst_single_failure_sigma_min,
            1e-9
        ));
        assert!(close(
            pr.min_relative_manipulability,
            ins.min_single_failure_relative_manipulability,
            1e-9
        ));
        assert_eq!(pr.n_full, n_full);
    }
}

/// Signed determinant of leg `leg`'s Jacobian without column `h` at (x, y).
fn minor(k: &PrprLeg, x: f64, y: f64, h: usize) -> f64 {
    let j = k.jacobian::<3>(x, y);
    let cols: Vec<usize> = (0..4).filter(|&c| c != h).collect();
    DMatrix::from_fn(3, 3, |r, c| j[(r, cols[c])]).determinant()
}

#[test]
fn near_singular_poses_agree_with_the_svd_path() {
    // Find poses where a single-failure J_f is singular (a sign change of its 3x3
    // determinant along x), then compare both paths there and at distances 1e-12 .. 1e-2.
    let r = robot("paper-3prpr");
    let phi = (-30.0f64).to_radians();
    let mut found = 0;
    for leg in 0..3 {
        let k = PrprLeg::detect(&r.legs()[leg], phi).unwrap();
        for h in 0..4 {
            for yi in 0..5 {
                let y = -1.0 + 0.5 * yi as f64;
                let xs: Vec<f64> = (0..=60).map(|i| -1.5 + 0.05 * i as f64).collect();
                for w in xs.windows(2) {
                    let (mut a, mut b) = (w[0], w[1]);
                    let (fa, fb) = (minor(&k, a, y, h), minor(&k, b, y, h));
                    if fa == 0.0 || fa.signum() == fb.signum() {
                        continue;
                    }
                    for _ in 0..200 {
                        let m = 0.5 * (a + b);
                        if m == a || m == b {
                            break;
                        }
                        if minor(&k, m, y, h).signum() == fa.signum() {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    for d in [0.0, 1e-12, 1e-9, 1e-7, 1e-6, 1e-5, 1e-3, 1e-2] {
                        let x = a + d;
                        let grid = Grid {
                            x: Axis::new(x, x, 1).unwrap(),
                            y: Axis::new(y, y, 1).unwrap(),
                        };
                        let fast = Sweep::new(&r, grid, w1_options(true)).unwrap();
                        let slow = Sweep::new(&r, grid, w1_options(false)).unwrap();
                        let (Some(sa), Some(sb)) = (
                            fast.evaluate_sets(0).unwrap(),
                            slow.evaluate_sets(0).unwrap(),
                        ) else {
                            continue;
                        };
                        let what = format!("leg {leg} joint {h} at x = {x}, y = {y}");
                        // Against failure_measure() on the kernel's own J: all equal.
                        let v = Vector3::new(1.0, 2.0, 0.873);
                        for s in &sa {
                            let kl = PrprLeg::detect(&r.legs()[s.leg], phi).unwrap();
                            let j = kl.jacobian::<3>(x, y);
                            let joints: Vec<usize> =
                                (0..4).filter(|c| s.joints & (1 << c) != 0).collect();
                            let m = failure_measure(&j, &joints, Some(&v), &r.tolerances).unwrap();
                            assert_eq!(
                                (m.verdict, m.rank),
                                (Some(s.verdict), s.rank as usize),
                                "{what}: {s:?}"
                            );
                            assert!(close(m.sigma_min, s.sigma_min, 1e-9), "{what}: {s:?}");
                            assert!(
                                close(m.relative_manipulability, s.relative_manipulability, 1e-9),
                                "{what}: {s:?}"
                            );
                        }
                        // Against the IK path (Newton J, 1e-12 away): equal, except the verdict
                        // where sigma_min < 1e-6 sigma_1: there V_perp is computed through a pinv
                        // with condition 1e6 or more and its zero test turns on round-off.
                        assert_eq!(sa.len(), sb.len());
                        for (a, b) in sa.iter().zip(&sb) {
                            assert_eq!(
                                (a.leg, a.joints, a.rank),
                                (b.leg, b.joints, b.rank),
                                "{what}"
                            );
                            assert!(close(a.sigma_min, b.sigma_min, 1e-9), "{what}: {a:?} {b:?}");
                            assert!(
                                close(a.relative_manipulability, b.relative_manipulability, 1e-9),
                                "{what}"
                            );
                            if a.size() > 1 || a.sigma_min > 1e-6 {
                                assert_eq!(a.verdict, b.verdict, "{what}: {a:?} {b:?}");
                            }
                        }
                        found += 1;
                    }
                }
            }
        }
    }
    assert!(found >= 16, "only {found} near-singular poses found");
}

#[test]
fn w1_map_equals_the_numpy_golden_file() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench/w1_numpy_n100.csv"
    ))
    .unwrap();
    let r = robot("paper-3prpr");
    let grid = w1_grid(100);
    let sweep = Sweep::new(&r, grid, w1_options(true)).unwrap();
    let mut rows = 0;
    for (p, line) in text.lines().skip(1).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let (x, y) = grid.point(p);
        assert!(close(f[0].parse().unwrap(), x, 1e-12) && close(f[1].parse().unwrap(), y, 1e-12));
        assert!(close(f[2].parse().unwrap(), (-30.0f64).to_radians(), 1e-12));
        let pr = sweep.evaluate(p).unwrap();
        assert_eq!(f[3] == "true", pr.reachable, "pose {p}");
        if pr.reachable {
            assert!(
                close(f[4].parse().unwrap(), pr.worst_sigma_min, 1e-9),
                "pose {p}: {line} vs {pr:?}"
            );
            assert!(
                close(f[5].parse().unwrap(), pr.min_relative_manipulability, 1e-9),
                "pose {p}: {line} vs {pr:?}"
            );
            assert_eq!(f[6].parse::<u32>().unwrap(), pr.n_full, "pose {p}");
        }
        rows += 1;
    }
    assert_eq!(rows, 10_000);
}

#[test]
fn limited_counts_equal_the_library_per_pose() {
    use parafault::limits::limited_failures;
    use parafault::recovery::RecoveryOptions;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/paper-3prpr.toml"
    ))
    .unwrap()
    .replace(
        "home = 1.0, min = 0.0 }",
        "home = 1.0, min = 0.0, velocity_limit = 1.5 }",
    );
    let AnyManipulator::Planar(r) = model::parse(&text, "limited.toml").unwrap().manipulator else {
        panic!("planar model expected")
    };
    let grid = w1_grid(4);
    let mut o = w1_options(true);
    o.limits = true;
    let sweep = Sweep::new(&r, grid, o).unwrap();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let mut some_limited = false;
    for p in 0..grid.len() {
        let (x, y) = grid.point(p);
        let config = r
            .inverse_kinematics(
                &r.pose(&Vector3::new(x, y, (-30.0f64).to_radians())),
                &[],
                None,
            )
            .unwrap();
        let mut n = 0;
        for (i, leg) in r.legs().iter().enumerate() {
            let j = r.leg_jacobian(&config, i).unwrap();
            let lim: Vec<_> = leg.joints.iter().map(|jt| jt.velocity_limit).collect();
            let sets = limited_failures(&j, 2, &v, &lim, &RecoveryOptions::default()).unwrap();
            n += sets.iter().filter(|s| s.verdict == Verdict::Full).count() as u32;
        }
        let pr = sweep.evaluate(p).unwrap();
        assert_eq!(pr.n_full_limited, Some(n), "pose {p}");
        assert!(pr.min_scale.is_some_and(|s| s > 0.0 && s <= 1.0 + 1e-12));
        some_limited |= n < pr.n_full;
    }
    assert!(
        some_limited,
        "the limit of 1.5 m/s on l should bind somewhere"
    );
}

#[test]
fn without_a_twist_full_means_rank_m_for_every_twist() {
    // `map` without --twist: a set is fully recoverable for every twist exactly when J_f
    // keeps rank 3. Reference: the ranks of singularity::inspect (no twist) at each pose,
    // on a grid that crosses the singular column near x = -0.12 m.
    let r = robot("paper-3prpr");
    let grid = Grid {
        x: Axis::new(-0.2, 0.0, 11).unwrap(),
        y: Axis::new(-1.0, 1.0, 5).unwrap(),
    };
    let mut o = w1_options(true);
    o.twist = None;
    let sweep = Sweep::new(&r, grid, o.clone()).unwrap();
    for p in 0..grid.len() {
        let (x, y) = grid.point(p);
        let pose = r.pose(&Vector3::new(x, y, (-30.0f64).to_radians()));
        let config = r.inverse_kinematics(&pose, &[], None).unwrap();
        let ins = inspect(&r, &config, None, 2).unwrap();
        let mut n_full = 0;
        for l in &ins.legs {
            for m in &l.failures {
                n_full += (m.rank == 3) as u32;
            }
        }
        assert_eq!(
            sweep.evaluate(p).unwrap().n_full,
            n_full,
            "pose {p} ({x}, {y})"
        );
    }
    // Pairs of jams always leave rank 2 in a 4-joint leg: at most the 12 singles count.
    assert!(sweep.evaluate(0).unwrap().n_full <= 12);
    // The recovery within limits needs a twist to scale.
    o.limits = true;
    assert!(Sweep::new(&r, grid, o).is_err());
}
