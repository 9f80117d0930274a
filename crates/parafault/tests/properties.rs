//! Property tests (proptest) of the identities of sec. 3.1 and of the kinematics, over
//! random reachable poses of the built-in planar models (paper-3prpr, paper-3rpr, 3rrr),
//! random twists and random failure sets (jams and wrong velocities, 1..=l-1 joints of
//! one leg).
//!
//! The checks use quantities computed independently of the library's SVD where it
//! matters: null spaces come from nalgebra's symmetric eigen-decomposition of J_f^T J_f,
//! and the Jacobian is compared with central finite differences of forward kinematics.

use parafault::nalgebra::{DMatrix, SymmetricEigen};
use parafault::prelude::*;
use parafault::recovery::{joint_rates, to_dmatrix};
use parafault::screw::{pose_error, select};
use proptest::prelude::*;
use std::f64::consts::PI;

const MODELS: [&str; 3] = ["paper-3prpr", "paper-3rpr", "3rrr"];

fn robot(name: &str) -> Manipulator<3> {
    match parafault::model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!("{name} is planar"),
    }
}

/// Task coordinates (m, m, rad) from unit numbers in [-1, 1]: a region of each model's
/// workspace where inverse kinematics succeeds at almost every pose.
fn coords(model: usize, u: [f64; 3]) -> Vector3<f64> {
    match model {
        // 3-PRPR and 3-RPR: the leg lengths are free (l >= 0), every pose is reachable.
        0 | 1 => Vector3::new(1.2 * u[0], 1.0 * u[1], (50.0 * u[2]).to_radians()),
        // 3-RRR: links 0.6 m, around the centred home pose.
        _ => Vector3::new(0.15 * u[0], 0.15 * u[1], (20.0 * u[2]).to_radians()),
    }
}

struct Setup {
    robot: Manipulator<3>,
    config: Configuration,
}

/// Solves the pose, or `None` when it is out of reach (the case is then rejected).
fn setup(model: usize, u: [f64; 3]) -> Option<Setup> {
    let robot = robot(MODELS[model]);
    let pose = robot.pose(&coords(model, u));
    let config = robot.inverse_kinematics(&pose, &[], None).ok()?;
    Some(Setup { robot, config })
}

/// Singular values of a small matrix (nalgebra's SVD, independent of the library's).
fn sigma_min(j: &LegJacobian<3>) -> f64 {
    to_dmatrix(j).singular_values().min()
}

/// Orthonormal basis of the null space of `a` (columns), from the eigenvectors of
/// `a^T a` whose eigenvalues vanish; independent of the library's Jacobi SVD.
fn null_space(a: &DMatrix<f64>) -> DMatrix<f64> {
    let ata = a.transpose() * a;
    let scale = ata.amax().max(1.0);
    let eig = SymmetricEigen::new(ata);
    let cols: Vec<_> = (0..eig.eigenvalues.len())
        .filter(|&k| eig.eigenvalues[k].abs() <= 1e-10 * scale)
        .map(|k| eig.eigenvectors.column(k).into_owned())
        .collect();
    if cols.is_empty() {
        DMatrix::zeros(a.ncols(), 0)
    } else {
        DMatrix::from_columns(&cols)
    }
}

/// Failure set from a raw mask and raw velocities: 1..=l-1 joints, each jammed or
/// running at a wrong velocity.
fn failure_set(l: usize, raw_mask: u32, vel: &[(bool, f64)]) -> Vec<JointFailure> {
    let span = (1u32 << l) - 2; // masks 1 ..= 2^l - 2: neither empty nor all joints
    let mask = 1 + raw_mask % span;
    (0..l)
        .filter(|k| mask & (1 << k) != 0)
        .map(|k| JointFailure {
            joint: k,
            velocity: if vel[k].0 { 0.0 } else { vel[k].1 },
        })
        .collect()
}

fn unit3() -> impl Strategy<Value = [f64; 3]> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

fn twist() -> impl Strategy<Value = Vector3<f64>> {
    [-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64].prop_map(Vector3::from)
}

fn velocities() -> impl Strategy<Value = Vec<(bool, f64)>> {
    proptest::collection::vec((any::<bool>(), -3.0..3.0f64), 4)
}

fn cfg() -> ProptestConfig {
    ProptestConfig {
        // PROPTEST_CASES=N runs more cases (the default keeps the suite fast).
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(64),
        max_global_rejects: 4096,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(cfg())]

    /// dq_corr = 0 at failed joints; J_f dq_corr = J (q_dot - q_dot_f) - dV_r;
    /// full <=> dV_r = 0 <=> V_r = V; jams: dV_r = V_perp.
    #[test]
    fn recovery_identities(
        model in 0..3usize, u in unit3(), leg in 0..3usize, v in twist(),
        raw_mask in any::<u32>(), vel in velocities(), weighted in any::<bool>(),
        w in proptest::collection::vec(0.2..5.0f64, 4),
    ) {
        let Some(s) = setup(model, u) else { return Err(TestCaseError::reject("unreachable")) };
        let j = s.robot.leg_jacobian(&s.config, leg).unwrap();
        let l = j.ncols();
        // Away from leg singularities, V = J q_dot holds and the identities are sharp.
        prop_assume!(sigma_min(&j) > 0.05);
        let fails = failure_set(l, raw_mask, &vel);
        let opts = RecoveryOptions {
            weights: weighted.then(|| w[..l].to_vec()),
            ..RecoveryOptions::default()
        };
        let r = recover(&j, &v, &fails, &opts).unwrap();
        let scale = 1.0 + v.amax() + r.q_dot_f.amax() * j.amax();
        let eps = 1e-9 * scale;

        prop_assert!((&j * &r.q_dot - v).amax() <= eps, "J q_dot != V");
        for f in &fails {
            prop_assert_eq!(r.dq_corr[f.joint], 0.0, "dq_corr at failed joint {}", f.joint);
            prop_assert_eq!(r.q_dot_f[f.joint], f.velocity);
            prop_assert!(r.j_f.column(f.joint).iter().all(|x| *x == 0.0));
        }
        let lhs = &r.j_f * &r.dq_corr;
        let rhs = &j * (&r.q_dot - &r.q_dot_f) - r.dv_r;
        prop_assert!((lhs - rhs).amax() <= eps, "J_f dq_corr != J (q_dot - q_dot_f) - dV_r");
        prop_assert!((v - r.v_r - r.dv_r).amax() <= eps, "dV_r != V - V_r");
        prop_assert!((&j * &r.q_dot_r - r.v_r).amax() <= eps, "V_r != J q_dot_r");

        let zero = |x: &Vector3<f64>| x.amax() <= eps;
        let full = r.verdict == Verdict::Full;
        prop_assert_eq!(full, r.recoverable.iter().all(|b| *b));
        prop_assert_eq!(full, zero(&r.dv_r), "verdict {:?}, dV_r = {}", r.verdict, r.dv_r);
        prop_assert_eq!(full, zero(&(r.v_r - v)));
        for (k, b) in r.recoverable.iter().enumerate() {
            prop_assert_eq!(*b, r.dv_r[k].abs() <= eps);
        }

        if fails.iter().all(|f| f.velocity == 0.0) {
            prop_assert!((r.dv_r - r.v_perp).amax() <= eps, "jam: dV_r {} != V_perp {}", r.dv_r, r.v_perp);
            // A jam is fully recovered exactly when J_f keeps rank m (V is generic).
            let sv_f = to_dmatrix(&r.j_f).singular_values();
            let clear = sv_f.iter().all(|s| *s > 1e-3 || *s < 1e-12);
            if clear {
                prop_assert_eq!(full, r.rank_f == 3);
            }
        }
    }

    /// Without weights dq_corr is orthogonal to null(J_f) (minimum norm); with weights W it
    /// is W^-1-orthogonal (minimises dq^T W^-1 dq, eq. 12).
    #[test]
    fn correction_is_minimal(
        model in 0..3usize, u in unit3(), leg in 0..3usize, v in twist(),
        raw_mask in any::<u32>(), vel in velocities(),
        w in proptest::collection::vec(0.2..5.0f64, 4),
    ) {
        let Some(s) = setup(model, u) else { return Err(TestCaseError::reject("unreachable")) };
        let j = s.robot.leg_jacobian(&s.config, leg).unwrap();
        let l = j.ncols();
        prop_assume!(sigma_min(&j) > 0.05);
        let fails = failure_set(l, raw_mask, &vel);
        let plain = recover(&j, &v, &fails, &RecoveryOptions::default()).unwrap();
        let jf = to_dmatrix(&plain.j_f);
        let n = null_space(&jf);
        let scale = 1.0 + plain.dq_corr.amax();
        prop_assert!((n.transpose() * &plain.dq_corr).amax() <= 1e-9 * scale,
            "dq_corr not orthogonal to null(J_f)");

        let opts = RecoveryOptions { weights: Some(w[..l].to_vec()), ..RecoveryOptions::default() };
        let wr = recover(&j, &v, &fails, &opts).unwrap();
        let winv_dq = DVector::from_iterator(l, (0..l).map(|k| wr.dq_corr[k] / w[k]));
        let scale = 1.0 + winv_dq.amax();
        prop_assert!((n.transpose() * &winv_dq).amax() <= 1e-9 * scale,
            "weighted dq_corr not W^-1-orthogonal to null(J_f)");
        // Weighted or not, J_f dq_corr is the orthogonal projection of the lost twist
        // J (q_dot - q_dot_f) onto range(J_f): the rest is orthogonal to every column.
        for r in [&plain, &wr] {
            let lost = &j * (&r.q_dot - &r.q_dot_f);
            let rest = lost - &r.j_f * &r.dq_corr;
            prop_assert!((r.j_f.transpose() * rest).amax() <= 1e-9 * (1.0 + lost.amax()),
                "J (q_dot - q_dot_f) - J_f dq_corr not orthogonal to range(J_f)");
        }
        for f in &fails {
            prop_assert_eq!(wr.dq_corr[f.joint], 0.0);
        }
    }

    /// Eq. 24: J q_dot = V for any lambda when J has full row rank; lambda = 0 gives the
    /// minimum norm.
    #[test]
    fn eq_24_null_space_term(
        model in 0..3usize, u in unit3(), leg in 0..3usize, v in twist(),
        lambda in proptest::collection::vec(-3.0..3.0f64, 4),
    ) {
        let Some(s) = setup(model, u) else { return Err(TestCaseError::reject("unreachable")) };
        let j = s.robot.leg_jacobian(&s.config, leg).unwrap();
        let l = j.ncols();
        prop_assume!(sigma_min(&j) > 0.05);
        let q0 = joint_rates(&j, &v, &RecoveryOptions::default()).unwrap();
        let opts = RecoveryOptions { lambda: Some(lambda[..l].to_vec()), ..RecoveryOptions::default() };
        let ql = joint_rates(&j, &v, &opts).unwrap();
        let eps = 1e-9 * (1.0 + v.amax() + ql.amax());
        prop_assert!((&j * &q0 - v).amax() <= eps);
        prop_assert!((&j * &ql - v).amax() <= eps, "J q_dot(lambda) != V");
        prop_assert!(q0.norm() <= ql.norm() + 1e-12, "lambda = 0 is not the minimum norm");
        // The difference lies in null(J) and q0 is orthogonal to it.
        let n = null_space(&to_dmatrix(&j));
        prop_assert!((n.transpose() * &q0).amax() <= eps);
        if n.ncols() == 0 {
            prop_assert!((&ql - &q0).amax() <= eps, "no null space, lambda must do nothing");
        } else {
            let proj = &n * (n.transpose() * DVector::from_column_slice(&lambda[..l]));
            prop_assert!((&ql - &q0 - proj).amax() <= eps, "q_dot(lambda) - q_dot(0) != P_null lambda");
        }
    }

    /// The leg Jacobian (eq. 3) equals central finite differences of forward kinematics:
    /// column k is the twist at P, linear part dp/dq_k, angular part from dR R^T.
    #[test]
    fn jacobian_matches_finite_differences(
        model in 0..3usize, leg in 0..3usize,
        q in proptest::collection::vec(-PI..PI, 4),
        len in 0.2..3.0f64,
    ) {
        let r = robot(MODELS[model]);
        let lg = &r.legs()[leg];
        let mut q: Vec<f64> = q[..lg.len()].to_vec();
        for (k, jt) in lg.joints.iter().enumerate() {
            if jt.kind == parafault::joint::JointKind::Prismatic && jt.min == Some(0.0) {
                q[k] = len; // a leg length in its range
            }
        }
        let j6 = lg.jacobian6_from(&lg.frames(&q));
        let j3 = lg.jacobian::<3>(&q);
        let h = 1e-6;
        for k in 0..lg.len() {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[k] += h;
            qm[k] -= h;
            let (fp, fm) = (lg.forward(&qp), lg.forward(&qm));
            let dp = (fp.translation.vector - fm.translation.vector) / (2.0 * h);
            let dr = (fp.rotation * fm.rotation.inverse()).scaled_axis() / (2.0 * h);
            let fd = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
            prop_assert!((fd - j6.column(k)).amax() < 1e-6,
                "column {} of leg {}: screw {} vs finite differences {}", k, leg + 1, j6.column(k), fd);
            prop_assert!((select::<3>(&fd) - j3.column(k)).amax() < 1e-6);
            // Planar: no motion out of the plane.
            prop_assert!(fd[2].abs() < 1e-9 && fd[3].abs() < 1e-9 && fd[4].abs() < 1e-9);
        }
    }

    /// IK then FK returns the pose, through every leg; the ranges hold (3-PRPR and 3-RPR
    /// l >= 0, 3-RRR elbows in [0, pi]) and revolute angles are in (-pi, pi].
    #[test]
    fn inverse_then_forward(model in 0..3usize, u in unit3()) {
        let Some(s) = setup(model, u) else { return Err(TestCaseError::reject("unreachable")) };
        for (i, (lg, q)) in s.robot.legs().iter().zip(&s.config.q).enumerate() {
            let e = pose_error(&s.config.pose, &lg.forward(q.as_slice()));
            prop_assert!(e.amax() < 1e-10, "leg {}: FK(IK(pose)) off by {}", i + 1, e.amax());
            for (jt, x) in lg.joints.iter().zip(q.iter()) {
                prop_assert!(x.is_finite());
                prop_assert!(jt.in_range(*x, 1e-12), "{} = {} out of range", jt.name, x);
                if jt.kind == parafault::joint::JointKind::Revolute {
                    prop_assert!(*x > -PI && *x <= PI, "{} = {} not wrapped", jt.name, x);
                }
            }
            match MODELS[model] {
                "paper-3prpr" => prop_assert!(q[2] >= 0.0, "l = {}", q[2]),
                "paper-3rpr" => prop_assert!(q[1] >= 0.0, "l = {}", q[1]),
                _ => prop_assert!((0.0..=PI).contains(&q[1]), "elbow = {}", q[1]),
            }
        }
    }

    /// Redundant joint values given through `JointValue` are kept exactly, and the other
    /// joints still reach the pose.
    #[test]
    fn redundant_joint_values_are_kept(
        u in unit3(), d in proptest::collection::vec(-0.5..0.5f64, 3),
    ) {
        let r = robot("paper-3prpr");
        let pose = r.pose(&coords(0, u));
        let fixed: Vec<JointValue> = (0..3).map(|leg| JointValue { leg, joint: 0, value: d[leg] }).collect();
        let c = r.inverse_kinematics(&pose, &fixed, None).unwrap();
        for (i, (lg, q)) in r.legs().iter().zip(&c.q).enumerate() {
            prop_assert_eq!(q[0], d[i], "rail joint of leg {}", i + 1);
            prop_assert!(pose_error(&pose, &lg.forward(q.as_slice())).amax() < 1e-10);
            prop_assert!(q[2] >= 0.0);
        }
        // Without values the rails sit at their home value 0.
        let home = r.inverse_kinematics(&pose, &[], None).unwrap();
        prop_assert!(home.q.iter().all(|q| q[0] == 0.0));
    }

    /// FK then IK gives the joint values back (per leg, modulo 2 pi): a pose reached with
    /// every joint in its range is found, on the branch the ranges choose.
    #[test]
    fn forward_then_inverse(
        model in 0..3usize, leg in 0..3usize,
        q in proptest::collection::vec(-3.0..3.0f64, 4),
        len in 0.3..3.0f64, elbow in 0.1..3.0f64, d in -0.5..0.5f64,
    ) {
        let r = robot(MODELS[model]);
        let lg = &r.legs()[leg];
        let mut q: Vec<f64> = q[..lg.len()].to_vec();
        match MODELS[model] {
            "paper-3prpr" => { q[0] = d; q[2] = len; }
            "paper-3rpr" => q[1] = len,
            _ => q[1] = elbow,
        }
        let pose = lg.forward(&q);
        let mut fixed = vec![None; lg.len()];
        if MODELS[model] == "paper-3prpr" {
            fixed[0] = Some(d);
        }
        let back = lg.inverse(leg, &pose, 3, &fixed, None, &r.tolerances).unwrap();
        for (k, (a, b)) in back.iter().zip(&q).enumerate() {
            let diff = match lg.joints[k].kind {
                parafault::joint::JointKind::Revolute => parafault::screw::wrap_angle(a - b),
                parafault::joint::JointKind::Prismatic => a - b,
            };
            prop_assert!(diff.abs() < 1e-8, "joint {} of leg {}: {} vs {}", k + 1, leg + 1, a, b);
        }
    }
}

/// Regression (bug: finite but huge failure velocities overflowed to NaN and the CLI
/// printed `null` in the JSON): an overflowing result is an error, not NaN.
#[test]
fn overflowing_failure_velocity_is_an_error_not_nan() {
    let r = robot("paper-3prpr");
    let pose = r.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let j = r.leg_jacobian(&c, 0).unwrap();
    let v = Vector3::new(1.0, 2.0, 0.873);
    let huge = [JointFailure {
        joint: 2,
        velocity: 1.7e308,
    }];
    let e = recover(&j, &v, &huge, &RecoveryOptions::default()).unwrap_err();
    assert!(
        matches!(e, parafault::recovery::RecoveryError::Overflow { .. }),
        "{e:?}"
    );
    // Large but representable velocities still give finite numbers.
    let big = [JointFailure {
        joint: 2,
        velocity: 1e6,
    }];
    let ok = recover(&j, &v, &big, &RecoveryOptions::default()).unwrap();
    assert!(ok
        .dv_r
        .iter()
        .chain(ok.dq_corr.iter())
        .all(|x| x.is_finite()));
}

/// A random `rows x cols` matrix of rank at most `rank` with some zero columns (like the
/// reduced Jacobians of eq. 7).
fn low_rank(rows: usize, cols: usize, rank: usize, x: &[f64], zero: &[bool]) -> DMatrix<f64> {
    let a = DMatrix::from_fn(rows, rank, |r, c| x[r * 4 + c]);
    let b = DMatrix::from_fn(rank, cols, |r, c| x[16 + r * 4 + c]);
    let mut m = a * b;
    for (c, z) in zero.iter().take(cols).enumerate() {
        if *z {
            m.column_mut(c).fill(0.0);
        }
    }
    m
}

proptest! {
    #![proptest_config(cfg())]

    /// Sec. 3.2 and eq. 12: the SVD pseudo-inverse and the weighted inverse
    /// W^1/2 (A W^1/2)^+ satisfy the (weighted) Penrose conditions also when A loses rank:
    /// A G A = A, G A G = G, A G symmetric (the orthogonal projector onto range(A)) and
    /// W^-1 G A symmetric (G b minimises x^T W^-1 x); the rank is that of A.
    #[test]
    fn generalized_inverses_at_any_rank(
        rank in 0..=3usize, cols in 2..=6usize,
        x in proptest::collection::vec(-2.0..2.0f64, 32),
        zero in proptest::collection::vec(any::<bool>(), 6),
        w in proptest::collection::vec(0.1..10.0f64, 6),
    ) {
        use parafault::linalg::{pinv, weighted_pinv, Tolerances};
        let a = low_rank(3, cols, rank, &x, &zero);
        let sv = a.clone().singular_values();
        // Keep away from the rank threshold itself: every singular value is clearly
        // zero or clearly not.
        prop_assume!(sv.iter().all(|s| *s < 1e-12 || *s > 1e-3));
        let true_rank = sv.iter().filter(|s| **s > 1e-6).count();
        let tol = Tolerances::default();
        let wd_inv = DMatrix::from_diagonal(&DVector::from_iterator(cols, w[..cols].iter().map(|v| 1.0 / v)));
        for (g, weighted) in [
            (pinv(&a, &tol).unwrap(), false),
            (weighted_pinv(&a, &w[..cols], &tol).unwrap(), true),
        ] {
            prop_assert_eq!(g.rank, true_rank);
            let gi = &g.inverse;
            let e = 1e-9 * (1.0 + a.amax() * gi.amax()).powi(2);
            prop_assert!((&a * gi * &a - &a).amax() <= e, "A G A != A");
            prop_assert!((gi * &a * gi - gi).amax() <= e * (1.0 + gi.amax()), "G A G != G");
            let p = &a * gi;
            prop_assert!((&p - p.transpose()).amax() <= e, "A G not symmetric");
            let q = if weighted { &wd_inv * gi * &a } else { gi * &a };
            prop_assert!((&q - q.transpose()).amax() <= e, "(W^-1) G A not symmetric");
            // Zero columns of A give zero rows of G (eq. 7's failed joints drop out).
            for (c, z) in zero.iter().take(cols).enumerate() {
                if *z {
                    prop_assert!(gi.row(c).iter().all(|v| *v == 0.0));
                }
            }
        }
    }
}

/// The rank threshold of sec. 3.2: sigma_k counts when sigma_k > max(rank_atol,
/// rank_rtol sigma_1), here with singular values on either side of it.
#[test]
fn rank_threshold_is_max_of_atol_and_rtol_sigma_1() {
    use parafault::linalg::{pinv, Tolerances};
    let tol = Tolerances::default();
    let rot = parafault::nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
    let rot2 = parafault::nalgebra::Rotation3::from_euler_angles(-1.2, 0.4, 0.2).into_inner();
    let with = |s: [f64; 3]| {
        let d = parafault::nalgebra::Matrix3::from_diagonal(&Vector3::from(s));
        let m = rot * d * rot2.transpose();
        DMatrix::from_column_slice(3, 3, m.as_slice())
    };
    // sigma_1 = 1: threshold 1e-9.
    assert_eq!(pinv(&with([1.0, 2e-9, 0.5e-9]), &tol).unwrap().rank, 2);
    assert_eq!(pinv(&with([1.0, 0.5, 0.0]), &tol).unwrap().rank, 2);
    // sigma_1 = 1e-4: the absolute floor 1e-12 decides.
    assert_eq!(pinv(&with([1e-4, 2e-12, 0.5e-12]), &tol).unwrap().rank, 2);
    // A looser tolerance drops more.
    let loose = Tolerances {
        rank_rtol: 1e-3,
        ..tol
    };
    assert_eq!(pinv(&with([1.0, 2e-3, 0.5e-3]), &loose).unwrap().rank, 2);
    assert_eq!(pinv(&with([1.0, 2e-3, 0.5e-3]), &tol).unwrap().rank, 3);
}
