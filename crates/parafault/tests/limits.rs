//! Recovery under joint velocity limits (sec. 3.1.3): a case worked by hand, brute-force
//! checks of the optimum (every active set enumerated), and properties of both methods.

use parafault::joint::VelocityLimit;
use parafault::limits::{optimal, paper_iteration, recover_limited, within_limits, LimitedMethod};
use parafault::nalgebra::{DMatrix, DVector};
use parafault::prelude::*;
use parafault::recovery::{joint_rates, to_dmatrix};
use proptest::prelude::*;

fn prpr() -> Manipulator<3> {
    match parafault::model::load("paper-3prpr").unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!(),
    }
}

fn opts() -> RecoveryOptions {
    RecoveryOptions::default()
}

fn close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol,
            "{what}[{k}] = {g}, expected {w} ({got:?})"
        );
    }
}

/// Sec. 4.2 pose, leg 1, J = [[1,0,1,0],[0,2,0,0.25],[0,1,0,1]] (eq. 25), V = [1, 1, 0],
/// d jammed. Eq. 29: l_dot must become 1. With |l_dot| <= 0.8, by hand:
/// - paper: l held at 0.8; alpha and beta solve [2 0.25; 1 1] [a; b] = [1; 0] for vy, wz
///   (they cannot move vx): a = 1/1.75, b = -a; V = [0.8, 1, 0].
/// - optimum: alpha, l, beta form a square invertible J_H, so the only exact answer has
///   l_dot = 1 > 0.8; scaling the whole task by s needs s * 1 <= 0.8: s = 0.8, and the
///   joint rates are 0.8 * [0.571, 1, -0.571]; V = [0.8, 0.8, 0].
#[test]
fn sec_4_2_with_a_limit_on_l_worked_by_hand() {
    let r = prpr();
    let pose = r.pose(&Vector3::new(0.0, -1.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let j = r.leg_jacobian(&c, 0).unwrap();
    let v = Vector3::new(1.0, 1.0, 0.0);
    let q = joint_rates(&j, &v, &opts()).unwrap();
    let limits = [None, None, Some(VelocityLimit::symmetric(0.8)), None];
    let f = [JointFailure::jam(0)];
    let cmp = recover_limited(&j, &v, &q, &f, &limits, &opts()).unwrap();
    let a = 1.0 / 1.75;
    close(
        cmp.paper.q_dot.as_slice(),
        &[0.0, a, 0.8, -a],
        1e-12,
        "paper q_dot",
    );
    close(cmp.paper.v.as_slice(), &[0.8, 1.0, 0.0], 1e-12, "paper v");
    close(cmp.paper.dv.as_slice(), &[0.2, 0.0, 0.0], 1e-12, "paper dv");
    assert_eq!(cmp.paper.saturated, vec![2]);
    assert_eq!(cmp.paper.method, LimitedMethod::PaperIteration);
    assert_eq!(cmp.paper.verdict, Verdict::Partial);
    let o = &cmp.optimal;
    assert_eq!(o.method, LimitedMethod::Scaled);
    assert!((o.scale.unwrap() - 0.8).abs() < 1e-9);
    close(
        o.q_dot.as_slice(),
        &[0.0, 0.8 * a, 0.8, -0.8 * a],
        1e-9,
        "optimal q_dot",
    );
    close(o.v.as_slice(), &[0.8, 0.8, 0.0], 1e-9, "optimal v");
    assert_eq!(o.saturated, vec![2]);
    assert!(cmp.differ);
}

#[test]
fn loose_limits_give_the_unlimited_recovery() {
    // Table 1 case 1: d at 5 m/s, dq_corr = [0, 0.707, -3.305, -0.707]
    let r = prpr();
    let pose = r.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let j = r.leg_jacobian(&c, 0).unwrap();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let q = joint_rates(&j, &v, &opts()).unwrap();
    let f = [JointFailure {
        joint: 0,
        velocity: 5.0,
    }];
    let limits = [Some(VelocityLimit::symmetric(1.0)); 4]; // d's own limit is ignored: it failed
    let limits = [
        limits[0],
        Some(VelocityLimit::symmetric(10.0)),
        Some(VelocityLimit::symmetric(10.0)),
        Some(VelocityLimit::symmetric(10.0)),
    ];
    let unlimited = recover(&j, &v, &f, &opts()).unwrap();
    let cmp = recover_limited(&j, &v, &q, &f, &limits, &opts()).unwrap();
    for res in [&cmp.paper, &cmp.optimal] {
        close(
            res.q_dot.as_slice(),
            unlimited.q_dot_r.as_slice(),
            1e-9,
            "q_dot",
        );
        close(
            res.dq_corr.as_slice(),
            &[0.0, 0.707, -3.305, -0.707],
            1e-3,
            "dq_corr",
        );
        assert_eq!(res.verdict, Verdict::Full);
        assert!(res.saturated.is_empty());
    }
    assert_eq!(cmp.optimal.method, LimitedMethod::Exact);
    assert_eq!(cmp.optimal.scale, Some(1.0));
    assert!(!cmp.differ);
}

/// Every (lower, upper, free) pattern of the healthy variables; `None` for infinite bounds.
fn patterns(lo: &[f64], hi: &[f64]) -> Vec<Vec<i8>> {
    let mut out = vec![vec![]];
    for i in 0..lo.len() {
        let mut next = Vec::new();
        for p in &out {
            for s in [-1i8, 0, 1] {
                if (s == -1 && !lo[i].is_finite()) || (s == 1 && !hi[i].is_finite()) {
                    continue;
                }
                let mut q = p.clone();
                q.push(s);
                next.push(q);
            }
        }
        out = next;
    }
    out
}

/// The pattern's point: bound variables at their bound, free ones by `solve_free`.
fn pattern_point(
    a: &DMatrix<f64>,
    e: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
    p: &[i8],
) -> DVector<f64> {
    let n = lo.len();
    let mut x = DVector::zeros(n);
    let free: Vec<usize> = (0..n).filter(|&i| p[i] == 0).collect();
    let mut rhs = e.clone();
    for i in 0..n {
        if p[i] != 0 {
            x[i] = if p[i] < 0 { lo[i] } else { hi[i] };
            rhs -= a.column(i) * x[i];
        }
    }
    if !free.is_empty() {
        let af = DMatrix::from_fn(a.nrows(), free.len(), |r, c| a[(r, free[c])]);
        // minimum-norm least squares through nalgebra's own SVD
        let z = af.svd(true, true).solve(&rhs, 1e-12).unwrap();
        for (c, &i) in free.iter().enumerate() {
            x[i] = z[c];
        }
    }
    x
}

fn in_box(x: &DVector<f64>, lo: &[f64], hi: &[f64]) -> bool {
    x.iter()
        .enumerate()
        .all(|(i, v)| *v >= lo[i] - 1e-9 && *v <= hi[i] + 1e-9)
}

/// Brute force: the minimum-norm `x - c` with `A x = e`, `lo <= x <= hi`.
fn brute_min_norm(
    a: &DMatrix<f64>,
    e: &DVector<f64>,
    c: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Option<DVector<f64>> {
    // in y = x - c
    let ey = e - a * c;
    let loy: Vec<f64> = lo.iter().zip(c.iter()).map(|(l, c)| l - c).collect();
    let hiy: Vec<f64> = hi.iter().zip(c.iter()).map(|(h, c)| h - c).collect();
    let mut best: Option<DVector<f64>> = None;
    for p in patterns(&loy, &hiy) {
        let y = pattern_point(a, &ey, &loy, &hiy, &p);
        if in_box(&y, &loy, &hiy)
            && (a * &y - &ey).amax() < 1e-9
            && best.as_ref().is_none_or(|b| y.norm() < b.norm())
        {
            best = Some(y);
        }
    }
    best.map(|y| y + c)
}

/// Brute force: the smallest residual `|A x - e|` over the box.
fn brute_min_residual(a: &DMatrix<f64>, e: &DVector<f64>, lo: &[f64], hi: &[f64]) -> f64 {
    let mut best = f64::INFINITY;
    for p in patterns(lo, hi) {
        let x = pattern_point(a, e, lo, hi, &p);
        if in_box(&x, lo, hi) {
            best = best.min((a * &x - e).norm());
        }
    }
    best
}

#[derive(Debug)]
struct Case {
    j: LegJacobian<3>,
    v: Vector3<f64>,
    q: DVector<f64>,
    f: Vec<JointFailure>,
    limits: Vec<Option<VelocityLimit>>,
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        proptest::collection::vec(-1.5f64..1.5, 18),
        proptest::array::uniform3(-1.0f64..1.0),
        0usize..6,
        -1.0f64..1.0,
        proptest::collection::vec(0.05f64..1.5, 6),
    )
        .prop_map(|(cols, v, fj, fv, lim)| {
            let j = LegJacobian::<3>::from_column_slice(&cols);
            let v = Vector3::from(v);
            let q = joint_rates(&j, &v, &RecoveryOptions::default()).unwrap();
            let f = vec![JointFailure {
                joint: fj,
                velocity: if fv.abs() < 0.3 { 0.0 } else { fv },
            }];
            let limits = lim
                .iter()
                .map(|&m| Some(VelocityLimit::symmetric(m)))
                .collect();
            Case { j, v, q, f, limits }
        })
}

type Parts = (
    Vec<usize>,
    DMatrix<f64>,
    DVector<f64>,
    DVector<f64>,
    Vec<f64>,
    Vec<f64>,
);

fn healthy_parts(c: &Case) -> Parts {
    let jd = to_dmatrix(&c.j);
    let healthy: Vec<usize> = (0..6)
        .filter(|k| c.f.iter().all(|f| f.joint != *k))
        .collect();
    let ah = DMatrix::from_fn(3, healthy.len(), |r, i| jd[(r, healthy[i])]);
    let mut b = DVector::from_column_slice(c.v.as_slice());
    for f in &c.f {
        b -= jd.column(f.joint) * f.velocity;
    }
    let cq = DVector::from_fn(healthy.len(), |i, _| c.q[healthy[i]]);
    let lo = healthy.iter().map(|&k| c.limits[k].unwrap().min).collect();
    let hi = healthy.iter().map(|&k| c.limits[k].unwrap().max).collect();
    (healthy, ah, b, cq, lo, hi)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The optimum equals the brute-force optimum (every active set enumerated), at
    /// s = 1 when that is feasible, else at its scale; a slightly larger scale is
    /// infeasible by brute force; every limit is respected.
    #[test]
    fn optimum_matches_brute_force(c in case_strategy()) {
        let (healthy, ah, b, cq, lo, hi) = healthy_parts(&c);
        let o = optimal(&c.j, &c.v, &c.q, &c.f, &c.limits, &opts()).unwrap();
        prop_assert!(within_limits(&o.q_dot, &c.f, &c.limits, &Tolerances::default()));
        let t = &ah * (ah.clone().svd(true, true).solve(&b, 1e-12).unwrap());
        let s = o.scale.expect("limits contain 0: s = 0 is feasible");
        let x: DVector<f64> = DVector::from_fn(healthy.len(), |i, _| o.q_dot[healthy[i]]);
        // reaches s T
        prop_assert!((&ah * &x - &t * s).amax() < 1e-8, "s = {}", s);
        if s < 1.0 {
            let bigger = (s * (1.0 + 1e-6) + 1e-6).min(1.0);
            prop_assert!(brute_min_residual(&ah, &(&t * bigger), &lo, &hi) > 1e-12, "scale {} should be infeasible", bigger);
            prop_assert_eq!(o.method, LimitedMethod::Scaled);
        }
        let want = brute_min_norm(&ah, &(&t * s), &cq, &lo, &hi).expect("feasible by construction");
        prop_assert!((&x - &want).amax() < 1e-6, "optimum {:?} vs brute force {:?} (s = {})", x.as_slice(), want.as_slice(), s);
    }

    /// The paper's iteration respects the limits; where it reproduces V, the optimum does
    /// too, with a correction no larger.
    #[test]
    fn paper_iteration_properties(c in case_strategy()) {
        let cmp = recover_limited(&c.j, &c.v, &c.q, &c.f, &c.limits, &opts()).unwrap();
        prop_assert!(within_limits(&cmp.paper.q_dot, &c.f, &c.limits, &Tolerances::default()));
        prop_assert!(within_limits(&cmp.optimal.q_dot, &c.f, &c.limits, &Tolerances::default()));
        if cmp.paper.verdict == Verdict::Full {
            prop_assert_eq!(cmp.optimal.verdict, Verdict::Full);
            prop_assert_eq!(cmp.optimal.method, LimitedMethod::Exact);
            prop_assert!(cmp.optimal.dq_corr.norm() <= cmp.paper.dq_corr.norm() + 1e-9,
                "optimal |dq| {} > paper |dq| {}", cmp.optimal.dq_corr.norm(), cmp.paper.dq_corr.norm());
        }
        // the saturated joints of the paper's iteration sit at a limit
        for &k in &cmp.paper.saturated {
            let l = c.limits[k].unwrap();
            let x = cmp.paper.q_dot[k];
            prop_assert!(x == l.min || x == l.max);
        }
    }
}

#[test]
fn limits_that_exclude_zero_fall_back_to_box_least_squares() {
    // joint 2 must run between 0.5 and 1; s = 0 needs every healthy joint stopped... or a
    // null-space motion; with J_H square and invertible there is none.
    let j = LegJacobian::<3>::from_column_slice(&[
        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0,
    ]);
    let v = Vector3::new(0.2, -0.1, 0.0);
    let q = joint_rates(&j, &v, &opts()).unwrap();
    let f = [JointFailure::jam(3)];
    let limits = [None, Some(VelocityLimit { min: 0.5, max: 1.0 }), None, None];
    let o = optimal(&j, &v, &q, &f, &limits, &opts()).unwrap();
    assert_eq!(o.method, LimitedMethod::BoxLeastSquares);
    assert_eq!(o.scale, None);
    // by hand: columns 1-3 are the identity, so x = clamp(V): [0.2, 0.5, 0]
    close(o.q_dot.as_slice(), &[0.2, 0.5, 0.0, 0.0], 1e-12, "q_dot");
    close(o.dv.as_slice(), &[0.0, -0.6, 0.0], 1e-12, "dv");
    assert_eq!(o.saturated, vec![1]);
    let p = paper_iteration(&j, &v, &q, &f, &limits, &opts()).unwrap();
    close(
        p.q_dot.as_slice(),
        &[0.2, 0.5, 0.0, 0.0],
        1e-12,
        "paper q_dot",
    );
}

#[test]
fn no_healthy_joint_left() {
    let j = LegJacobian::<3>::from_column_slice(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    let v = Vector3::new(2.0, -3.0, 0.5);
    let q = joint_rates(&j, &v, &opts()).unwrap();
    let limits = [Some(VelocityLimit::symmetric(1.0)); 3];
    let cmp = recover_limited(&j, &v, &q, &[], &limits, &opts()).unwrap();
    close(
        cmp.paper.q_dot.as_slice(),
        &[1.0, -1.0, 0.5],
        1e-12,
        "paper",
    );
    assert_eq!(cmp.paper.saturated, vec![1, 0]); // |-3|/1 first, then 2/1
    assert!((cmp.optimal.scale.unwrap() - 1.0 / 3.0).abs() < 1e-9);
    close(
        cmp.optimal.q_dot.as_slice(),
        &[2.0 / 3.0, -1.0, 0.5 / 3.0],
        1e-9,
        "optimal",
    );
}

/// Table 1 case 1 (d at 5 m/s) with l held still: alpha and beta alone cannot move the
/// platform along T = V - J_d 5 = [-4, 2, 0.873] (that needs l), so the largest scale is
/// s = 0 and the platform keeps only the failed rail's motion [5, 0, 0]; the paper's
/// iteration still recovers part of V with alpha and beta (a different direction).
#[test]
fn blocked_direction_gives_scale_zero() {
    let r = prpr();
    let pose = r.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let j = r.leg_jacobian(&c, 0).unwrap();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let q = joint_rates(&j, &v, &opts()).unwrap();
    let f = [JointFailure {
        joint: 0,
        velocity: 5.0,
    }];
    let limits = [None, None, Some(VelocityLimit::symmetric(0.0)), None];
    let cmp = recover_limited(&j, &v, &q, &f, &limits, &opts()).unwrap();
    assert_eq!(cmp.optimal.scale, Some(0.0));
    close(
        cmp.optimal.v.as_slice(),
        &[5.0, 0.0, 0.0],
        1e-9,
        "optimal v",
    );
    assert!(cmp.paper.dv.norm() < cmp.optimal.dv.norm());
    assert_eq!(cmp.paper.q_dot[2], 0.0);
}

/// Without binding limits every failure set's optimum is exact exactly where the
/// unlimited verdict (V_perp = 0 for jams) is full; with a limit, sets are lost.
#[test]
fn limited_failures_agree_with_the_measures_when_limits_are_loose() {
    use parafault::limits::limited_failures;
    use parafault::singularity::failure_measures;
    let r = prpr();
    let pose = r.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let j = r.leg_jacobian(&c, 0).unwrap();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let loose = [Some(VelocityLimit::symmetric(100.0)); 4];
    let lf = limited_failures(&j, 2, &v, &loose, &opts()).unwrap();
    let fm = failure_measures(&j, 2, Some(&v), &Tolerances::default()).unwrap();
    assert_eq!(lf.len(), fm.len());
    for (a, b) in lf.iter().zip(&fm) {
        assert_eq!(a.joints, b.joints);
        assert_eq!(Some(a.verdict), b.verdict, "{:?}", a.joints);
        if a.verdict == Verdict::Full {
            assert_eq!(a.scale, Some(1.0));
        }
    }
    // |l_dot| <= 0.5: the recovery from a jammed alpha needs more (eq. 9 asks more of l)
    let tight = [None, None, Some(VelocityLimit::symmetric(0.5)), None];
    let lt = limited_failures(&j, 1, &v, &tight, &opts()).unwrap();
    let unlimited = recover(&j, &v, &[JointFailure::jam(1)], &opts()).unwrap();
    assert!(unlimited.q_dot_r[2].abs() > 0.5); // the premise of the case
    assert_eq!(lt[1].verdict, Verdict::Partial);
    assert!(lt[1].scale.unwrap() < 1.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The spatial code path (M = 6, a 6 x 8 leg, one joint jammed): the optimum respects
    /// the limits and reaches J_c q_dot_c + s T; the paper's iteration respects them too.
    #[test]
    fn spatial_limits(cols in proptest::collection::vec(-1.5f64..1.5, 48),
                      v in proptest::collection::vec(-1.0f64..1.0, 6),
                      lim in proptest::collection::vec(0.05f64..1.5, 8)) {
        let j = LegJacobian::<6>::from_column_slice(&cols);
        let v = parafault::nalgebra::Vector6::from_column_slice(&v);
        let q = joint_rates(&j, &v, &opts()).unwrap();
        let f = [JointFailure::jam(3)];
        let limits: Vec<Option<VelocityLimit>> = lim.iter().map(|&m| Some(VelocityLimit::symmetric(m))).collect();
        let cmp = recover_limited(&j, &v, &q, &f, &limits, &opts()).unwrap();
        let tol = Tolerances::default();
        prop_assert!(within_limits(&cmp.paper.q_dot, &f, &limits, &tol));
        prop_assert!(within_limits(&cmp.optimal.q_dot, &f, &limits, &tol));
        let s = cmp.optimal.scale.unwrap();
        let jd = to_dmatrix(&j);
        let healthy: Vec<usize> = (0..8).filter(|&k| k != 3).collect();
        let ah = DMatrix::from_fn(6, 7, |r, i| jd[(r, healthy[i])]);
        let b = DVector::from_column_slice(v.as_slice());
        let t = &ah * ah.clone().svd(true, true).solve(&b, 1e-12).unwrap();
        let x = DVector::from_fn(7, |i, _| cmp.optimal.q_dot[healthy[i]]);
        prop_assert!((&ah * &x - &t * s).amax() < 1e-8);
    }
}
