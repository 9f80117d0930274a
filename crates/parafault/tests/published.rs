//! The paper's worked numbers (`docs/paper-values.md`): eq. 25-32 and
//! Table 1 cases 1-4, with both readings of the case-4 erratum.

use parafault::prelude::*;
use parafault::recovery::joint_rates;

const PRINT: f64 = 1e-3; // the paper prints three decimals

fn robot() -> Manipulator<3> {
    match parafault::model::load("paper-3prpr").unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!("paper-3prpr is planar"),
    }
}

fn leg1_at(px: f64, py: f64, phi_deg: f64) -> (DVector<f64>, LegJacobian<3>) {
    let r = robot();
    let pose = r.pose(&Vector3::new(px, py, phi_deg.to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    (c.q[0].clone(), r.leg_jacobian(&c, 0).unwrap())
}

fn close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol,
            "{what}[{k}] = {g}, expected {w} (got {got:?})"
        );
    }
}

fn jam(joints: &[usize]) -> Vec<JointFailure> {
    joints.iter().map(|&j| JointFailure::jam(j)).collect()
}

fn run(j: &LegJacobian<3>, v: [f64; 3], f: &[JointFailure]) -> LegRecovery<3> {
    recover(j, &Vector3::from(v), f, &RecoveryOptions::default()).unwrap()
}

#[test]
fn section_4_2_joint_values_and_eq_25() {
    let (q, j) = leg1_at(0.0, -1.5, -30.0);
    // Note 5: the paper's alpha_1 = -180, beta_1 = 0 are eq. 22's 180, -360: compare mod 2 pi.
    let wrapped: Vec<f64> = q
        .iter()
        .map(|&x| parafault::screw::wrap_angle(x - 1e-12) + 1e-12)
        .collect();
    close(&wrapped, &[0.0, std::f64::consts::PI, 1.75, 0.0], 1e-9, "q");
    let want = [
        [1.0, 0.0, 1.0, 0.0],
        [0.0, 2.0, 0.0, 0.25],
        [0.0, 1.0, 0.0, 1.0],
    ];
    for (r, row) in want.iter().enumerate() {
        close(
            &j.row(r).iter().copied().collect::<Vec<_>>(),
            row,
            1e-9,
            "J1 (eq. 25)",
        );
    }
}

#[test]
fn section_4_2_eq_26_to_32() {
    let (_, j) = leg1_at(0.0, -1.5, -30.0);
    let r = run(&j, [1.0, 1.0, 0.0], &jam(&[0]));
    close(
        r.q_dot.as_slice(),
        &[0.5, 0.571, 0.5, -0.571],
        PRINT,
        "q_dot (eq. 26)",
    );
    close(
        r.q_dot_f.as_slice(),
        &[0.0, 0.571, 0.5, -0.571],
        PRINT,
        "q_dot_f (eq. 27)",
    );
    close(r.v_f.as_slice(), &[0.5, 1.0, 0.0], PRINT, "V_f (eq. 28)");
    close(r.v_perp.as_slice(), &[0.0, 0.0, 0.0], 1e-9, "V_perp");
    close(
        r.dq_corr.as_slice(),
        &[0.0, 0.0, 0.5, 0.0],
        PRINT,
        "dq_corr (eq. 29)",
    );
    close(
        r.q_dot_r.as_slice(),
        &[0.0, 0.571, 1.0, -0.571],
        PRINT,
        "q_dot_r (eq. 30)",
    );
    close(r.v_r.as_slice(), &[1.0, 1.0, 0.0], 1e-9, "V_r (eq. 31)");
    close(
        r.dv_f_held.as_slice(),
        &[0.5, 0.0, 0.0],
        PRINT,
        "dV_f (eq. 32)",
    );
    close(r.dv_f.as_slice(), &[0.5, 0.0, 0.0], PRINT, "dV_f (eq. 5)");
    assert_eq!(r.verdict, Verdict::Full);
}

#[test]
fn table_1_pose_joint_values_and_jacobian() {
    let (q, j) = leg1_at(1.0, 0.5, -30.0);
    let deg = |x: f64| x.to_radians();
    close(
        q.as_slice(),
        &[0.0, deg(-143.973), 3.400, deg(-36.027)],
        PRINT,
        "q",
    );
    let want = [
        [1.0, -2.0, 0.809, 0.0],
        [0.0, 3.0, 0.588, 0.25],
        [0.0, 1.0, 0.0, 1.0],
    ];
    for (r, row) in want.iter().enumerate() {
        close(
            &j.row(r).iter().copied().collect::<Vec<_>>(),
            row,
            PRINT,
            "J1 (Table 1)",
        );
    }
    let opts = RecoveryOptions::default();
    let a = joint_rates(&j, &Vector3::new(1.0, 2.0, 0.873), &opts).unwrap();
    close(
        a.as_slice(),
        &[0.914, 0.409, 1.118, 0.464],
        PRINT,
        "q_dot, V = [1, 2, 0.873]",
    );
    let b = joint_rates(&j, &Vector3::new(1.0, 0.0, 0.873), &opts).unwrap();
    close(
        b.as_slice(),
        &[0.455, -0.146, 0.313, 1.019],
        PRINT,
        "q_dot, V = [1, 0, 0.873]",
    );
}

#[test]
fn table_1_case_1_full() {
    let (_, j) = leg1_at(1.0, 0.5, -30.0);
    let f = [JointFailure {
        joint: 0,
        velocity: 5.0,
    }];
    let r = run(&j, [1.0, 2.0, 0.873], &f);
    close(r.v_perp.as_slice(), &[0.0, 0.0, 0.0], 1e-9, "V_perp");
    close(r.v_f.as_slice(), &[5.086, 2.0, 0.873], PRINT, "V_f");
    close(
        r.dq_corr.as_slice(),
        &[0.0, 0.707, -3.305, -0.707],
        PRINT,
        "dq_corr",
    );
    close(r.dv_r.as_slice(), &[0.0, 0.0, 0.0], 1e-9, "dV_r");
    assert_eq!(r.verdict, Verdict::Full);
}

#[test]
fn table_1_case_2_partial() {
    let (_, j) = leg1_at(1.0, 0.5, -30.0);
    let r = run(&j, [1.0, 2.0, 0.873], &jam(&[1, 3]));
    close(r.v_perp.as_slice(), &[0.0, 0.0, 0.873], PRINT, "V_perp");
    close(r.v_f.as_slice(), &[1.818, 0.657, 0.0], PRINT, "V_f");
    close(
        r.dq_corr.as_slice(),
        &[-2.664, 0.0, 2.282, 0.0],
        PRINT,
        "dq_corr",
    );
    close(r.dv_r.as_slice(), &[0.0, 0.0, 0.873], PRINT, "dV_r");
    // Note 3: eq. 5 and eq. 16 differ when J_f loses rank.
    close(
        r.dv_f.as_slice(),
        &[-0.818, 1.343, 0.873],
        PRINT,
        "dV_f (eq. 5)",
    );
    close(
        r.dv_f_held.as_slice(),
        &[-0.818, 1.343, 0.0],
        PRINT,
        "eq. 16",
    );
    assert_eq!(r.verdict, Verdict::Partial);
    assert_eq!(r.recoverable, vec![true, true, false]);
    assert_eq!(r.rank_f, 2);
}

#[test]
fn table_1_case_3_full() {
    let (_, j) = leg1_at(1.0, 0.5, -30.0);
    let r = run(&j, [1.0, 0.0, 0.873], &jam(&[2]));
    close(r.v_perp.as_slice(), &[0.0, 0.0, 0.0], 1e-9, "V_perp");
    close(r.v_f.as_slice(), &[0.747, -0.184, 0.873], PRINT, "V_f");
    close(
        r.dq_corr.as_slice(),
        &[0.387, 0.067, 0.0, -0.067],
        PRINT,
        "dq_corr",
    );
    close(r.dv_r.as_slice(), &[0.0, 0.0, 0.0], 1e-9, "dV_r");
    assert_eq!(r.verdict, Verdict::Full);
}

#[test]
fn table_1_case_4_as_printed_rail_at_0_4() {
    // The erratum: every printed number but V_perp follows from d_c1 = 0.4 m/s.
    let (_, j) = leg1_at(1.0, 0.5, -30.0);
    let f = [
        JointFailure {
            joint: 0,
            velocity: 0.4,
        },
        JointFailure::jam(1),
    ];
    let r = run(&j, [1.0, 0.0, 0.873], &f);
    close(
        r.v_perp.as_slice(),
        &[0.432, -0.594, 0.148],
        PRINT,
        "V_perp",
    );
    close(r.v_f.as_slice(), &[0.653, 0.439, 1.019], PRINT, "V_f");
    close(
        r.dq_corr.as_slice(),
        &[0.0, 0.0, 0.059, -0.249],
        PRINT,
        "dq_corr",
    );
    close(r.dv_r.as_slice(), &[0.299, -0.411, 0.103], PRINT, "dV_r");
    // recomputed to four decimals in docs/paper-values.md
    close(
        r.v_f.as_slice(),
        &[0.6529, 0.4388, 1.0193],
        1e-4,
        "V_f (4 dp)",
    );
    close(
        r.dq_corr.as_slice(),
        &[0.0, 0.0, 0.0592, -0.2491],
        1e-4,
        "dq_corr (4 dp)",
    );
    close(
        r.dv_r.as_slice(),
        &[0.2992, -0.4113, 0.1028],
        1e-4,
        "dV_r (4 dp)",
    );
    assert_eq!(r.verdict, Verdict::Partial);
    assert_eq!(r.recoverable, vec![false, false, false]);
}

#[test]
fn table_1_case_4_true_jam() {
    // With d_c1 = 0 the lost motion is orthogonal to range(J_f): dV_r = V_perp.
    let (_, j) = leg1_at(1.0, 0.5, -30.0);
    let r = run(&j, [1.0, 0.0, 0.873], &jam(&[0, 1]));
    close(r.v_f.as_slice(), &[0.2529, 0.4388, 1.0193], 1e-4, "V_f");
    close(
        r.dq_corr.as_slice(),
        &[0.0, 0.0, 0.3894, -0.2948],
        1e-4,
        "dq_corr",
    );
    close(r.dv_r.as_slice(), &[0.4321, -0.5941, 0.1485], 1e-4, "dV_r");
    close(
        r.v_perp.as_slice(),
        r.dv_r.as_slice(),
        1e-9,
        "V_perp = dV_r for a jam",
    );
    assert_eq!(r.verdict, Verdict::Partial);
}

#[test]
fn note_1_wrong_velocity_needs_dv_r_not_v_perp() {
    // Table 1 pose, V = [1, 2, 0], alpha runs at 0.5 rad/s, beta jammed.
    let (_, j) = leg1_at(1.0, 0.5, -30.0);
    let f = [
        JointFailure {
            joint: 1,
            velocity: 0.5,
        },
        JointFailure::jam(3),
    ];
    let r = run(&j, [1.0, 2.0, 0.0], &f);
    close(r.v_perp.as_slice(), &[0.0, 0.0, 0.0], 1e-9, "V_perp");
    close(r.dv_r.as_slice(), &[0.0, 0.0, -0.5], 1e-9, "dV_r");
    assert_eq!(r.verdict, Verdict::Partial);
}
