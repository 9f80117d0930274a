//! Manipulator kinematics against the paper's closed forms: the 3-RPR Jacobian of
//! eq. 18-20, the 3-PRPR leg Jacobian of eq. 23, the control analysis of note 4 for the
//! kinematically redundant 3-PRPR, and reachability errors.

use parafault::leg::KinematicsError;
use parafault::model::parse;
use parafault::prelude::*;
use proptest::prelude::*;

fn robot(name: &str) -> Manipulator<3> {
    match parafault::model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!("{name} is planar"),
    }
}

fn solve(r: &Manipulator<3>, px: f64, py: f64, phi_deg: f64) -> Configuration {
    let pose = r.pose(&Vector3::new(px, py, phi_deg.to_radians()));
    r.inverse_kinematics(&pose, &[], None).unwrap()
}

/// Eq. 19-20 from the pose alone: B_i = p + R(phi) b_i', alpha_i the direction of the
/// vector from B_i to A_i (the active prismatic axis), v_i its moment about P.
fn eq_19(r: &Manipulator<3>, px: f64, py: f64, phi: f64) -> [[f64; 3]; 3] {
    let mut rows = [[0.0; 3]; 3];
    for (i, leg) in r.legs().iter().enumerate() {
        let (s, c) = phi.sin_cos();
        let bp = leg.platform_point;
        let (bx, by) = (px + c * bp.x - s * bp.y, py + s * bp.x + c * bp.y);
        let (dx, dy) = (leg.base.x - bx, leg.base.y - by);
        let len = dx.hypot(dy);
        let (ca, sa) = (dx / len, dy / len);
        let v = -ca * (by - py) + sa * (bx - px); // eq. 20
        rows[i] = [ca, sa, v];
    }
    rows
}

#[test]
fn three_rpr_jacobian_is_eq_19_20() {
    let r = robot("paper-3rpr");
    for &(px, py, phi_deg) in &[
        (0.0, 0.0, 0.0),
        (1.0, 0.5, -30.0),
        (0.0, -1.5, -30.0),
        (-0.7, 0.3, 45.0),
        (0.4, -0.9, 120.0),
    ] {
        let c = solve(&r, px, py, phi_deg);
        let ctl = r.control(&c).unwrap();
        let want = eq_19(&r, px, py, phi_deg.to_radians());
        let det = parafault::nalgebra::Matrix3::from_fn(|i, k| want[i][k]).determinant();
        // At p = 0, phi = 0 the three leg lines meet in one point (0, 0.042): an
        // actuation singularity, where the control analysis must say so.
        let singular = (px, py, phi_deg) == (0.0, 0.0, 0.0);
        assert_eq!(det.abs() < 1e-9, singular, "det eq. 19 = {det}");
        assert_eq!(ctl.controlled, !singular, "3-RPR at {px}, {py}, {phi_deg}");
        assert_eq!(ctl.rank, if singular { 2 } else { 3 });
        let j = ctl.jacobian.expect("the 3-RPR has an eq. 1 Jacobian");
        assert_eq!(j.shape(), (3, 3));
        for (i, row) in want.iter().enumerate() {
            for (k, w) in row.iter().enumerate() {
                assert!(
                    (j[(i, k)] - w).abs() < 1e-9,
                    "J[{i}][{k}] = {} vs eq. 19-20 {w} at ({px}, {py}, {phi_deg} deg)",
                    j[(i, k)]
                );
            }
            // The direction cosines are those of the solved joint alpha_i (eq. 22 conventions).
            let alpha = c.q[i][0];
            assert!((alpha.cos() - row[0]).abs() < 1e-9 && (alpha.sin() - row[1]).abs() < 1e-9);
        }
        // Sign convention of eq. 18: l_dot = -J V, checked on the leg Jacobians: the
        // twist each leg produces with l_dot = -J V (and its passive joints solved) is V.
        let v = Vector3::new(0.3, -0.2, 0.5);
        let l_dot = -&j * parafault::nalgebra::DVector::from_column_slice(v.as_slice());
        for (i, lj) in r.leg_jacobians(&c).iter().enumerate() {
            let q_dot =
                parafault::recovery::joint_rates(lj, &v, &RecoveryOptions::default()).unwrap();
            assert!((q_dot[1] - l_dot[i]).abs() < 1e-9, "leg {} l_dot", i + 1);
        }
    }
}

#[test]
fn three_prpr_has_no_eq_1_jacobian_but_is_controlled() {
    let r = robot("paper-3prpr");
    for &(px, py, phi) in &[(0.0, -1.5, -30.0), (1.0, 0.5, -30.0), (0.2, 0.1, 10.0)] {
        let c = solve(&r, px, py, phi);
        let ctl = r.control(&c).unwrap();
        assert!(
            ctl.jacobian.is_none(),
            "kinematic redundancy: no square eq. 1 Jacobian"
        );
        assert_eq!(ctl.rank, 3);
        assert!(ctl.controlled);
        // Six active joints (d_i and l_i of each leg), one constraint row per leg.
        assert_eq!(ctl.active.len(), 6);
        assert_eq!(ctl.constraints.shape(), (3, 3));
    }
}

#[test]
fn three_rrr_is_controlled_with_a_jacobian() {
    let r = robot("3rrr");
    let c = solve(&r, 0.05, -0.05, 5.0);
    let ctl = r.control(&c).unwrap();
    assert!(ctl.controlled);
    assert_eq!(ctl.jacobian.map(|j| j.shape()), Some((3, 3)));
}

/// Eq. 23 with the solved joint values and r_{Bi/P} = 0.25 m.
fn eq_23(q: &[f64], r: f64) -> [[f64; 4]; 3] {
    let (a, l, b) = (q[1], q[2], q[3]);
    let (sa, ca) = a.sin_cos();
    let (sab, cab) = (a + b).sin_cos();
    [
        [1.0, l * sa + r * sab, -ca, r * sab],
        [0.0, -l * ca - r * cab, -sa, -r * cab],
        [0.0, 1.0, 0.0, 1.0],
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn eq_23_equals_the_screw_jacobian(
        px in -1.2..1.2f64, py in -1.0..1.0f64, phi in -60.0..60.0f64,
        d in proptest::collection::vec(-0.5..0.5f64, 3),
    ) {
        let r = robot("paper-3prpr");
        let pose = r.pose(&Vector3::new(px, py, phi.to_radians()));
        let fixed: Vec<JointValue> = (0..3).map(|leg| JointValue { leg, joint: 0, value: d[leg] }).collect();
        let c = r.inverse_kinematics(&pose, &fixed, None).unwrap();
        for (i, j) in r.leg_jacobians(&c).iter().enumerate() {
            let want = eq_23(c.q[i].as_slice(), 0.25);
            for (row, w) in want.iter().enumerate() {
                for (k, x) in w.iter().enumerate() {
                    prop_assert!((j[(row, k)] - x).abs() < 1e-9,
                        "leg {} J[{}][{}] = {} vs eq. 23 {}", i + 1, row, k, j[(row, k)], x);
                }
            }
            // Eq. 22 holds for the solved values.
            let q = &c.q[i];
            let th = r.legs()[i].platform_point.y.atan2(r.legs()[i].platform_point.x);
            let a = r.legs()[i].base;
            let ex = a.x + q[0] - q[2] * q[1].cos() - 0.25 * (q[1] + q[3]).cos();
            let ey = a.y - q[2] * q[1].sin() - 0.25 * (q[1] + q[3]).sin();
            prop_assert!((ex - px).abs() < 1e-9 && (ey - py).abs() < 1e-9);
            let dphi = parafault::screw::wrap_angle(q[1] + q[3] - th - phi.to_radians());
            prop_assert!(dphi.abs() < 1e-9);
        }
    }
}

#[test]
fn unreachable_pose_is_an_error_naming_the_leg() {
    let r = robot("3rrr");
    // Leg 1 and 3 reach p = (-0.55, 0); leg 2's B_2 is 1.26 m from A_2 (links 1.2 m).
    let pose = r.pose(&Vector3::new(-0.55, 0.0, 0.0));
    let e = r.inverse_kinematics(&pose, &[], None).unwrap_err();
    match &e {
        KinematicsError::Unreachable { leg, residual } => {
            assert_eq!(*leg, 1, "leg index from 0");
            assert!(residual.is_finite() && *residual > 1e-3);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    assert!(e.to_string().contains("leg 2"), "{e}");
    let far = r.pose(&Vector3::new(5.0, 0.0, 0.0));
    assert!(matches!(
        r.inverse_kinematics(&far, &[], None),
        Err(KinematicsError::Unreachable { leg: 0, .. })
    ));
}

#[test]
fn out_of_range_pose_is_an_error_naming_leg_and_joint() {
    // The 3-RPR with leg 2's stroke limited to [0.5, 2] m.
    let text = parafault::model::builtin("paper-3rpr").unwrap();
    let mut parts: Vec<&str> = text.split("[[legs]]").collect();
    let leg2 = parts[2].replace("min = 0.0", "min = 0.5, max = 2.0");
    parts[2] = &leg2;
    let model = parse(&parts.join("[[legs]]"), "limited.toml").unwrap();
    let AnyManipulator::Planar(r) = &model.manipulator else {
        unreachable!()
    };
    // At p = (-1, 0.5), phi = 0, B_2 is 3.35 m from A_2.
    let pose = r.pose(&Vector3::new(-1.0, 0.5, 0.0));
    let e = r.inverse_kinematics(&pose, &[], None).unwrap_err();
    match &e {
        KinematicsError::OutOfRange {
            leg,
            joint,
            value,
            max,
            ..
        } => {
            assert_eq!((*leg, joint.as_str()), (1, "l"));
            assert!(*value > *max && value.is_finite());
        }
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("leg 2") && msg.contains("joint l"), "{msg}");
    // Within the stroke the same model solves.
    assert!(r
        .inverse_kinematics(&r.pose(&Vector3::new(0.5, -0.3, 0.0)), &[], None)
        .is_ok());
}

#[test]
fn non_finite_pose_is_an_error_not_nan() {
    let r = robot("paper-3prpr");
    for bad in [f64::NAN, f64::INFINITY] {
        let pose = r.pose(&Vector3::new(bad, 0.0, 0.0));
        assert!(matches!(
            r.inverse_kinematics(&pose, &[], None),
            Err(KinematicsError::NonFinite { .. })
        ));
    }
    let pose = r.pose(&Vector3::new(0.0, 0.0, 0.0));
    let nan_rail = [JointValue {
        leg: 1,
        joint: 0,
        value: f64::NAN,
    }];
    assert!(r.inverse_kinematics(&pose, &nan_rail, None).is_err());
}
