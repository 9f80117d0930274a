//! Spatial manipulators (m = 6): the U/S model shorthand, leg Jacobians against finite
//! differences of forward kinematics, the closed-form UPS inverse kinematics against
//! Newton's, the 6-UPS Jacobian of eq. 1 against its closed form, the joint-parameter
//! singularity, the redundant 6-PUPS's single-jam recoverability over its documented
//! workspace, the sec. 3.1 identities for m = 6 (proptest), and the paper's 3-PRPR
//! embedded in space.

use parafault::leg::KinematicsError;
use parafault::model::ModelError;
use parafault::nalgebra::{DMatrix, SVector, Vector3};
use parafault::prelude::*;
use parafault::recovery::{joint_rates, to_dmatrix};
use parafault::screw::{embed, pose_error};
use parafault::spherical::{
    ideal_jacobian6, joint_parameter_singularities, leg_sigma_min, revolute_groups,
};
use proptest::prelude::*;
use proptest::strategy::ValueTree;

fn spatial(name: &str) -> Manipulator<6> {
    match parafault::model::load(name).unwrap().manipulator {
        AnyManipulator::Spatial(m) => m,
        AnyManipulator::Planar(_) => panic!("{name} is planar"),
    }
}

fn planar(name: &str) -> Manipulator<3> {
    match parafault::model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => panic!("{name} is spatial"),
    }
}

fn coords(x: f64, y: f64, z: f64, r: f64, p: f64, w: f64) -> SVector<f64, 6> {
    SVector::<f64, 6>::new(x, y, z, r.to_radians(), p.to_radians(), w.to_radians())
}

/// The 3^6 grid over a box: centre `c`, half-widths `t` (m) and `a` (deg).
fn grid(c: [f64; 3], t: f64, a: f64) -> Vec<SVector<f64, 6>> {
    let mut out = Vec::new();
    for k in 0..729usize {
        let d = |i: u32| ((k / 3usize.pow(i)) % 3) as f64 - 1.0;
        out.push(coords(
            c[0] + t * d(0),
            c[1] + t * d(1),
            c[2] + t * d(2),
            a * d(3),
            a * d(4),
            a * d(5),
        ));
    }
    out
}

const IN_SPACE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../models/paper-3prpr-in-space.toml"
);

// ---------------------------------------------------------------- model format

const UPS_LEG: &str = r#"
name = "t"
dimension = 6
[[legs]]
base = [1.0, 0.0, 0.0]
platform = [0.5, 0.0, 0.0]
joints = [
  { type = "U" },
  { name = "l", type = "P", axis = [-0.4, 0.0, 1.0], actuation = "active" },
  { type = "S", axes = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], origin = [0.0, 0.0, 0.0] },
]
"#;

#[test]
fn u_and_s_expand_into_named_revolute_joints() {
    let m = parafault::model::parse(UPS_LEG, "t.toml").unwrap();
    let leg = &m.legs()[0];
    let names: Vec<&str> = leg.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["u1", "u2", "l", "s1", "s2", "s3"]);
    assert_eq!(leg.layout(), "rrPrrr");
    // Default U axes x, y; S axes as given; all passive, home 0.
    assert_eq!(leg.joints[0].axis.into_inner(), Vector3::x());
    assert_eq!(leg.joints[1].axis.into_inner(), Vector3::y());
    assert_eq!(leg.joints[3].axis.into_inner(), Vector3::z());
    assert_eq!(leg.joints[5].axis.into_inner(), Vector3::y());
    for k in [0, 1, 3, 4, 5] {
        assert!(!leg.joints[k].actuation.is_active());
        assert_eq!(leg.joints[k].home, 0.0);
    }
    let groups = revolute_groups(leg);
    assert_eq!(groups.len(), 2);
    assert_eq!((groups[0].first, groups[0].len), (0, 2));
    assert_eq!((groups[1].first, groups[1].len), (3, 3));
    assert!(groups[1].is_spherical() && !groups[0].is_spherical());
}

#[test]
fn named_u_and_s_entries_prefix_their_joints() {
    let text = UPS_LEG
        .replace(
            r#"{ type = "U" }"#,
            r#"{ type = "universal", name = "base" }"#,
        )
        .replace(r#"{ type = "S","#, r#"{ type = "spherical", name = "top","#);
    let m = parafault::model::parse(&text, "t.toml").unwrap();
    let names: Vec<&str> = m.legs()[0].joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["base1", "base2", "l", "top1", "top2", "top3"]);
}

fn invalid(text: &str) -> (String, String) {
    match parafault::model::parse(text, "t.toml") {
        Err(ModelError::Invalid { file, key, message }) => {
            assert_eq!(file, "t.toml");
            (key, message)
        }
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn u_and_s_errors_name_the_key() {
    // Two unnamed U entries in a leg: the second one's names clash.
    let two_u = UPS_LEG.replace(r#"{ type = "U" },"#, r#"{ type = "U" }, { type = "U" },"#);
    let (key, msg) = invalid(&two_u);
    assert_eq!(key, "legs[1].joints[2].name");
    assert!(msg.contains("'u1'") && msg.contains("own `name`"), "{msg}");
    // Wrong number of axes.
    let (key, msg) = invalid(&UPS_LEG.replace(
        r#"{ type = "U" }"#,
        r#"{ type = "U", axes = [[1.0, 0.0, 0.0]] }"#,
    ));
    assert_eq!(key, "legs[1].joints[1].axes");
    assert!(msg.contains("needs 2 axes"), "{msg}");
    // Dependent axes.
    let (key, msg) = invalid(&UPS_LEG.replace(
        r#"[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]"#,
        r#"[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0]]"#,
    ));
    assert_eq!(key, "legs[1].joints[3].axes");
    assert!(msg.contains("linearly independent"), "{msg}");
    // A zero axis, 2-vector axis, an active S, a home value, `axis` instead of `axes`.
    let (key, _) = invalid(&UPS_LEG.replace("[0.0, 1.0, 0.0]]", "[0.0, 0.0, 0.0]]"));
    assert_eq!(key, "legs[1].joints[3].axes[3]");
    let (key, _) = invalid(&UPS_LEG.replace("[0.0, 1.0, 0.0]]", "[0.0, 1.0]]"));
    assert_eq!(key, "legs[1].joints[3].axes[3]");
    let (key, _) = invalid(&UPS_LEG.replace(
        r#"{ type = "U" }"#,
        r#"{ type = "U", actuation = "active" }"#,
    ));
    assert_eq!(key, "legs[1].joints[1].actuation");
    let (key, _) = invalid(&UPS_LEG.replace(r#"{ type = "U" }"#, r#"{ type = "U", home = 0.1 }"#));
    assert_eq!(key, "legs[1].joints[1].home");
    let (key, _) = invalid(&UPS_LEG.replace(
        r#"{ type = "U" }"#,
        r#"{ type = "U", axis = [1.0, 0.0, 0.0] }"#,
    ));
    assert_eq!(key, "legs[1].joints[1].axis");
    let (key, _) = invalid(&UPS_LEG.replace(
        r#"{ name = "l", type = "P","#,
        r#"{ name = "l", type = "P", axes = [[1.0, 0.0, 0.0]],"#,
    ));
    assert_eq!(key, "legs[1].joints[2].axes");
    // A U joint in a planar model.
    let planar_u = r#"
name = "p"
dimension = 3
[[legs]]
base = [0.0, 0.0]
platform = [0.0, 0.0]
joints = [{ type = "U" }]
"#;
    let (key, msg) = invalid(planar_u);
    assert_eq!(key, "legs[1].joints[1].type");
    assert!(msg.contains("dimension = 6"), "{msg}");
    // An R or P joint still needs a name.
    let (key, _) = invalid(&UPS_LEG.replace(r#"name = "l", "#, ""));
    assert_eq!(key, "legs[1].joints[2].name");
}

#[test]
fn builtin_spatial_models_reach_their_home_pose() {
    for name in ["stewart-6ups", "redundant-6pups"] {
        let model = parafault::model::load(name).unwrap();
        assert_eq!(model.dimension(), 6);
        let AnyManipulator::Spatial(r) = &model.manipulator else {
            unreachable!()
        };
        let home = model.home_pose.unwrap();
        let c = r.inverse_kinematics(&home, &[], None).unwrap();
        for (leg, q) in r.legs().iter().zip(&c.q) {
            // Every U and S angle is 0 at the home pose (the models are written so).
            for g in revolute_groups(leg) {
                for k in g.joints() {
                    assert!(
                        q[k].abs() < 1e-9,
                        "{name}: {} = {}",
                        leg.joints[k].name,
                        q[k]
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------- kinematics

/// Central differences of forward kinematics: column k is the twist at P (base frame)
/// of a unit rate of joint k.
fn fd_jacobian(leg: &Leg, q: &[f64]) -> DMatrix<f64> {
    let h = 1e-6;
    DMatrix::from_fn(6, leg.len(), |r, k| {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[k] += h;
        qm[k] -= h;
        pose_error(&leg.forward(&qp), &leg.forward(&qm))[r] / (2.0 * h)
    })
}

const GENERAL_LEG: &str = r#"
name = "g"
dimension = 6
[[legs]]
base = [0.1, -0.2, 0.3]
platform = [0.2, 0.1, -0.05]
end = [0.0, 0.1, 0.2]
platform_rotation_deg = [10.0, -20.0, 30.0]
joints = [
  { name = "a", type = "R", axis = [0.2, 0.3, 1.0] },
  { name = "b", type = "P", axis = [1.0, -0.5, 0.2], origin = [0.1, 0.0, 0.2] },
  { name = "c", type = "R", axis = [0.0, 1.0, 0.4], origin = [0.3, 0.1, 0.0] },
  { type = "U", axes = [[1.0, 0.2, 0.0], [0.0, 1.0, 0.5]], origin = [0.0, 0.0, 0.4] },
  { type = "S", origin = [0.2, 0.0, 0.1] },
]
"#;

#[test]
fn leg_jacobians_match_finite_differences_of_forward_kinematics() {
    let general = parafault::model::parse(GENERAL_LEG, "g.toml").unwrap();
    let mut legs: Vec<Leg> = general.legs().to_vec();
    legs.extend(spatial("stewart-6ups").legs().iter().cloned());
    legs.extend(spatial("redundant-6pups").legs().iter().cloned());
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    for leg in &legs {
        for _ in 0..20 {
            let q: Vec<f64> = (0..leg.len())
                .map(|_| (-1.0f64..1.0).new_tree(&mut runner).unwrap().current())
                .collect();
            let j = leg.jacobian::<6>(&q);
            let fd = fd_jacobian(leg, &q);
            let err = (to_dmatrix(&j) - &fd).amax();
            assert!(
                err < 1e-7,
                "leg {}: |J - FD| = {err:e}\n{j}\n{fd}",
                leg.name
            );
        }
    }
}

#[test]
fn closed_form_ups_ik_agrees_with_newton_and_forward_kinematics() {
    for name in ["stewart-6ups", "redundant-6pups"] {
        let r = spatial(name);
        for leg in r.legs() {
            assert!(
                parafault::ik::ups_layout(leg).is_some(),
                "{name} leg {}",
                leg.name
            );
        }
        for c in grid([0.0, 0.0, 1.0], 0.1, 10.0).iter().step_by(13) {
            let pose = r.pose(c);
            let cfg = r.inverse_kinematics(&pose, &[], None).unwrap();
            for (i, leg) in r.legs().iter().enumerate() {
                let q = &cfg.q[i];
                let e = pose_error(&pose, &leg.forward(q.as_slice())).amax();
                assert!(e < 1e-12, "{name} leg {}: FK residual {e:e}", i + 1);
                let fixed = vec![None; leg.len()];
                let qn = leg
                    .inverse_newton(i, &pose, 6, &fixed, None, &r.tolerances)
                    .unwrap();
                assert!(
                    (q - &qn).amax() < 1e-9,
                    "{name} leg {}: closed form {q} vs Newton {qn}",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn rail_held_at_a_given_value_is_respected_by_the_closed_form() {
    let r = spatial("redundant-6pups");
    let pose = r.pose(&coords(0.05, -0.02, 1.02, 3.0, -2.0, 4.0));
    let fixed = [JointValue {
        leg: 2,
        joint: 0,
        value: 0.1,
    }];
    let cfg = r.inverse_kinematics(&pose, &fixed, None).unwrap();
    assert_eq!(cfg.q[2][0], 0.1);
    let e = pose_error(&pose, &r.legs()[2].forward(cfg.q[2].as_slice())).amax();
    assert!(e < 1e-12);
}

#[test]
fn unreachable_spatial_pose_is_an_error_with_its_residual() {
    let r = spatial("stewart-6ups");
    // 5 m up: the legs' range [0.6, 1.8] m cannot reach, nor can Newton.
    let pose = r.pose(&coords(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    match r.inverse_kinematics(&pose, &[], None) {
        Err(KinematicsError::OutOfRange { joint, value, .. }) => {
            assert_eq!(joint, "l");
            assert!(value > 1.8);
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    // A general leg asked for a pose out of its reach: residual reported, no answer.
    let general = parafault::model::parse(GENERAL_LEG, "g.toml").unwrap();
    let leg = &general.legs()[0];
    let far = r.pose(&coords(50.0, 0.0, 0.0, 0.0, 0.0, 0.0));
    let tol = Tolerances::default();
    match leg.inverse(0, &far, 6, &[None; 9], None, &tol) {
        Err(KinematicsError::Unreachable { residual, .. })
        | Err(KinematicsError::NotConverged { residual, .. }) => {
            assert!(residual > 1.0, "residual {residual}")
        }
        other => panic!("expected Unreachable or NotConverged, got {other:?}"),
    }
}

#[test]
fn stewart_jacobian_rows_are_the_leg_lines() {
    // Eq. 1 for the 6-UPS: l_dot_i = u_i . v + ((R b_i) x u_i) . w, so with
    // q_dot = -J V every row of J is -[u_i^T, ((R b_i) x u_i)^T].
    let r = spatial("stewart-6ups");
    for c in grid([0.0, 0.0, 1.0], 0.2, 15.0).iter().step_by(7) {
        let pose = r.pose(c);
        let cfg = r.inverse_kinematics(&pose, &[], None).unwrap();
        let control = r.control(&cfg).unwrap();
        assert!(control.controlled);
        let j = control.jacobian.expect("6-UPS has the Jacobian of eq. 1");
        assert_eq!(j.shape(), (6, 6));
        for (i, leg) in r.legs().iter().enumerate() {
            let rb = pose.rotation * leg.platform_point;
            let b = pose.translation.vector + rb;
            let u = (b - leg.base).normalize();
            let m = rb.cross(&u);
            let want = [-u.x, -u.y, -u.z, -m.x, -m.y, -m.z];
            for (k, w) in want.iter().enumerate() {
                assert!(
                    (j[(i, k)] - w).abs() < 1e-9,
                    "row {} at {c:?}: {} vs {w}",
                    i + 1,
                    j[(i, k)]
                );
            }
            // The active joint is the leg length: l = |B_i - A_i|.
            assert!((cfg.q[i][2] - (b - leg.base).norm()).abs() < 1e-12);
        }
    }
}

// ---------------------------------------------------------------- singularities

#[test]
fn spherical_gimbal_lock_is_a_joint_parameter_singularity_not_a_leg_one() {
    let r = spatial("stewart-6ups");
    let leg = &r.legs()[0];
    let tol = r.tolerances;
    // s2 = 90 deg: s3's axis (z turned about y by 90 deg) lines up with s1's (x).
    let q = [0.1, -0.2, 1.2, 0.3, std::f64::consts::FRAC_PI_2, -0.4];
    let groups = joint_parameter_singularities(leg, &q, &tol).unwrap();
    let s = groups.iter().find(|g| g.group.is_spherical()).unwrap();
    assert_eq!(s.joints, ["s1", "s2", "s3"]);
    assert!(s.measure < 1e-9 && s.singular, "{s:?}");
    let u = groups.iter().find(|g| !g.group.is_spherical()).unwrap();
    assert!((u.measure - 1.0).abs() < 1e-12 && !u.singular);
    // The revolute parametrisation loses rank; the leg with an ideal spherical joint does not.
    let raw = parafault::linalg::singular_values(&to_dmatrix(&leg.jacobian::<6>(&q))).unwrap();
    assert!(raw[5] < 1e-9, "{raw}");
    assert!(leg_sigma_min::<6>(leg, &q).unwrap() > 0.1);
    assert_eq!(ideal_jacobian6(leg, &q).ncols(), 6);
    // sqrt(1 - |sin s2|) for orthogonal axes.
    let q2 = [0.1, -0.2, 1.2, 0.3, 0.5, -0.4];
    let g2 = joint_parameter_singularities(leg, &q2, &tol).unwrap();
    assert!((g2[1].measure - (1.0 - 0.5f64.sin()).sqrt()).abs() < 1e-12);
}

#[test]
fn gimbal_singularity_is_far_from_the_documented_workspaces() {
    for (name, t, a) in [("stewart-6ups", 0.2, 15.0), ("redundant-6pups", 0.1, 10.0)] {
        let r = spatial(name);
        let mut worst_s = f64::INFINITY;
        let mut worst_leg = f64::INFINITY;
        for c in grid([0.0, 0.0, 1.0], t, a).iter().step_by(5) {
            let cfg = r.inverse_kinematics(&r.pose(c), &[], None).unwrap();
            for (leg, q) in r.legs().iter().zip(&cfg.q) {
                for g in joint_parameter_singularities(leg, q.as_slice(), &r.tolerances).unwrap() {
                    worst_s = worst_s.min(g.measure);
                }
                worst_leg = worst_leg.min(leg_sigma_min::<6>(leg, q.as_slice()).unwrap());
            }
        }
        // 0.5 = sqrt(1 - sin 48.6 deg): the middle S angle stays below about 49 deg.
        assert!(worst_s > 0.5, "{name}: joint-parameter measure {worst_s}");
        assert!(worst_leg > 0.3, "{name}: leg sigma_min {worst_leg}");
    }
}

// ---------------------------------------------------------------- recovery

#[test]
fn redundant_6pups_recovers_every_single_jam_over_its_workspace() {
    let r = spatial("redundant-6pups");
    let v = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let opts = RecoveryOptions::default();
    let mut worst = f64::INFINITY;
    for c in grid([0.0, 0.0, 1.0], 0.1, 10.0) {
        let cfg = r.inverse_kinematics(&r.pose(&c), &[], None).unwrap();
        for (i, j) in r.leg_jacobians(&cfg).iter().enumerate() {
            for h in 0..j.ncols() {
                let rec = recover(j, &v, &[JointFailure::jam(h)], &opts).unwrap();
                assert_eq!(
                    rec.verdict,
                    Verdict::Full,
                    "leg {} joint {} at {c:?}",
                    i + 1,
                    h + 1
                );
                assert_eq!(rec.rank_f, 6);
                let mut jf = to_dmatrix(&rec.j_f);
                jf = jf.remove_column(h);
                let sv = parafault::linalg::singular_values(&jf).unwrap();
                worst = worst.min(sv[5]);
            }
        }
    }
    assert!(
        worst >= 0.08,
        "smallest sigma_6(J_f) over the grid: {worst}"
    );
}

#[test]
fn stewart_jam_of_a_leg_is_partial_and_loses_the_leg_line() {
    // Without redundancy a jammed leg length forbids the platform twists that change it:
    // the lost part dV_r is along the leg's line screw (rows of J), and V_perp = dV_r.
    let r = spatial("stewart-6ups");
    let cfg = r
        .inverse_kinematics(
            &r.pose(&coords(0.05, 0.02, 1.05, 4.0, -3.0, 6.0)),
            &[],
            None,
        )
        .unwrap();
    let j = r.leg_jacobian(&cfg, 0).unwrap();
    let v = Vector6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2);
    let rec = recover(&j, &v, &[JointFailure::jam(2)], &RecoveryOptions::default()).unwrap();
    assert_eq!(rec.verdict, Verdict::Partial);
    assert!((rec.dv_r - rec.v_perp).amax() < 1e-12);
    assert_eq!(rec.rank_f, 5);
}

/// (model, pose in [-1, 1]^6 scaled to the workspace, leg, failures (joint, velocity), twist).
type LegCase = (String, [f64; 6], usize, Vec<(usize, f64)>, [f64; 6]);

fn leg_case() -> impl Strategy<Value = LegCase> {
    let pose = prop::array::uniform6(-1.0f64..1.0);
    let twist = prop::array::uniform6(-1.0f64..1.0);
    (
        prop::sample::select(vec!["stewart-6ups", "redundant-6pups"]),
        pose,
        0usize..6,
        prop::collection::vec((0usize..7, prop_oneof![Just(0.0), -2.0f64..2.0]), 1..4),
        twist,
    )
        .prop_map(|(n, p, l, f, v)| (n.to_string(), p, l, f, v))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The identities of sec. 3.1 for m = 6, on both spatial built-ins at poses of
    /// their workspace, for 1-3 failed joints (jammed or at a wrong velocity).
    #[test]
    fn recovery_identities_hold_for_m_6((name, p, leg, fails, v) in leg_case()) {
        let r = spatial(&name);
        let c = coords(0.1 * p[0], 0.1 * p[1], 1.0 + 0.1 * p[2], 10.0 * p[3], 10.0 * p[4], 10.0 * p[5]);
        let cfg = r.inverse_kinematics(&r.pose(&c), &[], None).unwrap();
        let j = r.leg_jacobian(&cfg, leg).unwrap();
        let l = j.ncols();
        let mut failures: Vec<JointFailure> = Vec::new();
        for (k, vel) in fails {
            let k = k % l;
            if failures.iter().all(|f| f.joint != k) {
                failures.push(JointFailure { joint: k, velocity: vel });
            }
        }
        let v = Vector6::from(v);
        let opts = RecoveryOptions::default();
        let rec = recover(&j, &v, &failures, &opts).unwrap();
        let tol = 1e-9;
        // dq_corr is zero at the failed joints.
        for f in &failures {
            prop_assert_eq!(rec.dq_corr[f.joint], 0.0);
        }
        // V = J q_dot (the leg is regular over the workspace), and
        // J_f dq_corr = J (q_dot - q_dot_f) - dV_r.
        prop_assert!((&j * &rec.q_dot - v).amax() < tol);
        let lhs = &rec.j_f * &rec.dq_corr;
        let rhs = &j * (&rec.q_dot - &rec.q_dot_f) - rec.dv_r;
        prop_assert!((lhs - rhs).amax() < tol);
        // full <=> dV_r = 0 <=> V_r = V.
        let zero = rec.dv_r.amax() < tol;
        prop_assert_eq!(rec.verdict == Verdict::Full, zero);
        prop_assert_eq!((rec.v_r - v).amax() < tol, zero);
        // Jams: dV_r = V_perp (eq. 14-15 agree with eq. 11).
        if failures.iter().all(|f| f.velocity == 0.0) {
            prop_assert!((rec.dv_r - rec.v_perp).amax() < tol);
        }
        // dq_corr lies in the row space of J_f: orthogonal to null(J_f).
        let jf = to_dmatrix(&rec.j_f);
        let g = parafault::linalg::pinv(&jf, &opts.tolerances).unwrap();
        let null_proj = DMatrix::identity(l, l) - &g.inverse * &jf;
        prop_assert!((null_proj * &rec.dq_corr).amax() < tol);
        // One jam on the redundant legs is always recoverable over the workspace.
        if name == "redundant-6pups" && failures.len() == 1 && failures[0].velocity == 0.0 {
            prop_assert_eq!(rec.verdict, Verdict::Full);
        }
    }
}

// ---------------------------------------------------------------- the plane in space

/// Twist components of the plane inside the spatial twist.
const IN_PLANE: [usize; 3] = [0, 1, 5];

#[test]
fn planar_3prpr_embedded_in_space_gives_the_planar_recovery() {
    let flat = planar("paper-3prpr");
    let model = parafault::model::load(IN_SPACE).unwrap();
    let AnyManipulator::Spatial(space) = &model.manipulator else {
        panic!("the embedded model is spatial")
    };
    let opts = RecoveryOptions::default();
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut cases = 0;
    for (px, py, phi) in [
        (1.0, 0.5, -30.0),
        (0.0, -1.5, -30.0),
        (0.3, 0.2, 20.0),
        (-0.5, 0.4, 45.0),
    ] {
        let p3 = flat.pose(&Vector3::new(px, py, f64::to_radians(phi)));
        let p6 = space.pose(&coords(px, py, 0.0, 0.0, 0.0, phi));
        let c3 = flat.inverse_kinematics(&p3, &[], None).unwrap();
        let c6 = space.inverse_kinematics(&p6, &[], None).unwrap();
        for leg in 0..3 {
            assert!(
                (&c3.q[leg] - &c6.q[leg]).amax() < 1e-9,
                "q of leg {}",
                leg + 1
            );
            let j3 = flat.leg_jacobian(&c3, leg).unwrap();
            let j6 = space.leg_jacobian(&c6, leg).unwrap();
            // The spatial leg Jacobian is the planar one in rows vx, vy, wz, zero elsewhere.
            for c in 0..4 {
                for r in 0..6 {
                    let want = IN_PLANE
                        .iter()
                        .position(|&k| k == r)
                        .map_or(0.0, |i| j3[(i, c)]);
                    assert!((j6[(r, c)] - want).abs() < 1e-12);
                }
            }
            for _ in 0..10 {
                let mut draw = |lo: f64, hi: f64| (lo..hi).new_tree(&mut runner).unwrap().current();
                let v3 = Vector3::new(draw(-2.0, 2.0), draw(-2.0, 2.0), draw(-1.0, 1.0));
                let h = (draw(0.0, 4.0) as usize).min(3);
                let g = (h + 1 + (draw(0.0, 3.0) as usize).min(2)) % 4;
                let mut failures = vec![JointFailure {
                    joint: h,
                    velocity: draw(-1.0, 1.0),
                }];
                if draw(0.0, 1.0) < 0.5 {
                    failures.push(JointFailure::jam(g));
                }
                let r3 = recover(&j3, &v3, &failures, &opts).unwrap();
                let r6 = recover(&j6, &embed(&v3), &failures, &opts).unwrap();
                assert_eq!(r3.verdict, r6.verdict);
                assert_eq!(r3.rank_f, r6.rank_f);
                for (a, b) in [
                    (&r3.q_dot, &r6.q_dot),
                    (&r3.q_dot_f, &r6.q_dot_f),
                    (&r3.dq_corr, &r6.dq_corr),
                    (&r3.q_dot_r, &r6.q_dot_r),
                ] {
                    assert!((a - b).amax() < 1e-9, "{a} vs {b}");
                }
                for (a, b) in [
                    (r3.v_f, r6.v_f),
                    (r3.dv_f, r6.dv_f),
                    (r3.v_perp, r6.v_perp),
                    (r3.v_r, r6.v_r),
                    (r3.dv_r, r6.dv_r),
                    (r3.dv_f_held, r6.dv_f_held),
                ] {
                    assert!((embed(&a) - b).amax() < 1e-9, "{a} vs {b}");
                }
                let flags: Vec<bool> = IN_PLANE.iter().map(|&k| r6.recoverable[k]).collect();
                assert_eq!(flags, r3.recoverable);
                assert!([2, 3, 4].iter().all(|&k| r6.recoverable[k]));
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 120);
    // And the paper's Table 1, case 1, through the spatial model.
    let p6 = space.pose(&coords(1.0, 0.5, 0.0, 0.0, 0.0, -30.0));
    let c6 = space.inverse_kinematics(&p6, &[], None).unwrap();
    let j6 = space.leg_jacobian(&c6, 0).unwrap();
    let v = Vector6::new(1.0, 2.0, 0.0, 0.0, 0.0, 0.873);
    let r = recover(
        &j6,
        &v,
        &[JointFailure {
            joint: 0,
            velocity: 5.0,
        }],
        &opts,
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::Full);
    for (g, w) in r.dq_corr.iter().zip([0.0, 0.707, -3.305, -0.707]) {
        assert!((g - w).abs() < 1e-3, "{}", r.dq_corr);
    }
    // Out-of-plane twists are not allowed by the planar legs: each leg's V_perp keeps them.
    let out = Vector6::new(0.0, 0.0, 1.0, 0.5, -0.5, 0.0);
    let q_dot = joint_rates(&j6, &out, &opts).unwrap();
    assert!(q_dot.amax() < 1e-12);
    let vp = parafault::recovery::v_perp(&j6, &out, &opts).unwrap();
    assert!((vp - out).amax() < 1e-12);
    // At the manipulator level the out-of-plane motion is constrained: rank 6 with the
    // active joints only fixing the in-plane part (the rails make the legs redundant).
    let control = space.control(&c6).unwrap();
    assert!(control.controlled);
}

const GENERAL_6R: &str = r#"
name = "g6"
dimension = 6
[[legs]]
base = [0.0, 0.0, 0.2]
platform = [0.1, 0.0, 0.05]
end = [0.0, 0.0, 0.15]
joints = [
  { name = "a", type = "R", axis = [0.0, 0.0, 1.0] },
  { name = "b", type = "R", axis = [0.0, 1.0, 0.0], origin = [0.0, 0.0, 0.3] },
  { name = "c", type = "P", axis = [1.0, 0.0, 0.2], origin = [0.4, 0.0, 0.0], home = 0.3 },
  { name = "d", type = "R", axis = [1.0, 0.0, 0.0], origin = [0.1, 0.1, 0.0] },
  { name = "e", type = "R", axis = [0.0, 1.0, 0.0], origin = [0.0, 0.0, 0.1] },
  { name = "f", type = "R", axis = [0.0, 0.0, 1.0], origin = [0.05, 0.0, 0.0] },
]
"#;

#[test]
fn newton_solves_a_general_spatial_leg_and_reports_no_garbage() {
    let m = parafault::model::parse(GENERAL_6R, "g6.toml").unwrap();
    let leg = &m.legs()[0];
    assert!(parafault::ik::ups_layout(leg).is_none());
    let tol = Tolerances::default();
    let fixed = [None; 6];
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    for _ in 0..25 {
        let q: Vec<f64> = leg
            .joints
            .iter()
            .map(|j| j.home + (-0.4f64..0.4).new_tree(&mut runner).unwrap().current())
            .collect();
        let target = leg.forward(&q);
        let got = leg.inverse(0, &target, 6, &fixed, None, &tol).unwrap();
        let e = pose_error(&target, &leg.forward(got.as_slice())).amax();
        assert!(e <= tol.ik_residual, "residual {e:e}");
    }
    // One Newton step is not enough from home: NotConverged with the residual, no answer.
    let q: Vec<f64> = vec![0.3, -0.3, 0.5, 0.3, -0.2, 0.4];
    let target = leg.forward(&q);
    let short = Tolerances {
        ik_max_iterations: 1,
        ..Tolerances::default()
    };
    match leg.inverse_newton(0, &target, 6, &fixed, None, &short) {
        Err(KinematicsError::NotConverged {
            leg: 0,
            iterations: 1,
            residual,
        }) => assert!(residual > short.ik_residual),
        other => panic!("expected NotConverged, got {other:?}"),
    }
}
