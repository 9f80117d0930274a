//! Trajectory simulation with failures (sec. 3.3 over time): tracking without failure,
//! full and partial recovery, integrator order.

use parafault::failure::FailureMode;
use parafault::failure::JointFailure;
use parafault::manipulator::Manipulator;
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::{DVector, SVector};
use parafault::recovery::{joint_rates, recover_from_rates, RecoveryOptions, Verdict};
use parafault::screw::pose_error;
use parafault::sim::{simulate, Controller, FailureEvent, Path, SimOptions, Trajectory};

fn prpr() -> Manipulator<3> {
    match model::load("paper-3prpr").unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!(),
    }
}

/// A line away from the actuation singularity of the 3-PRPR at phi = 0 (where the three
/// leg lines meet near P): the smallest singular value of the stacked constraints stays
/// above 0.2 along it, with or without the failures below.
fn line() -> Path<3> {
    Path::line(
        SVector::<f64, 3>::new(-0.3, -0.2, (-60f64).to_radians()),
        SVector::<f64, 3>::new(0.3, 0.2, (-40f64).to_radians()),
        2.0,
    )
    .unwrap()
}

fn run(
    robot: &Manipulator<3>,
    path: &Path<3>,
    events: &[FailureEvent],
    controller: Controller,
    dt: f64,
    gain: f64,
) -> Trajectory<3> {
    let opts = SimOptions {
        dt,
        duration: path.duration(),
        gain,
        controller,
        ..SimOptions::default()
    };
    simulate(robot, path, events, &opts, &mut |_, _| {}).unwrap()
}

fn jam_rail(t: f64) -> Vec<FailureEvent> {
    vec![FailureEvent {
        time: t,
        leg: 0,
        joint: 0,
        mode: FailureMode::Jammed,
    }]
}

#[test]
fn without_failure_the_platform_follows_the_path() {
    let r = prpr();
    let tr = run(&r, &line(), &[], Controller::None, 0.05, 0.0);
    let s = tr.summary();
    assert_eq!(tr.samples.len(), 41);
    assert!(s.max_position_error < 1e-6, "{s:?}");
    assert!(s.max_orientation_error < 1e-6, "{s:?}");
    assert!(s.max_binding_residual < 1e-9);
    assert!(s.max_closure_error < 1e-6, "{s:?}");
    assert!(s.fail_time.is_none());
    assert_eq!(s.verdicts.len(), 1);
    assert_eq!(s.verdicts[0].verdict, "none");
    // The end point is the line's end.
    let last = tr.samples.last().unwrap();
    assert!((last.actual - SVector::<f64, 3>::new(0.3, 0.2, (-40f64).to_radians())).amax() < 1e-6);
}

#[test]
fn fully_recoverable_jam_gives_no_drift_with_recovery_and_drift_without() {
    let r = prpr();
    let events = jam_rail(1.0);
    let none = run(&r, &line(), &events, Controller::None, 0.05, 0.0).summary();
    let paper = run(&r, &line(), &events, Controller::Paper, 0.05, 0.0).summary();
    // The paper's verdict for the rail jam on this path: full recovery.
    assert!(paper.verdicts.iter().any(|v| v.verdict == "full"));
    assert!(paper.verdicts.iter().all(|v| v.verdict != "partial"));
    assert!(paper.max_position_error < 1e-6, "{paper:?}");
    assert!(paper.max_orientation_error < 1e-6, "{paper:?}");
    assert!(none.max_position_error > 1e-2, "{none:?}");
    assert!(
        none.min_sigma > Some(0.2) && paper.min_sigma > Some(0.2),
        "{none:?}"
    );
    assert_eq!(none.fail_time, Some(1.0));
}

#[test]
fn jam_keeps_the_joint_still() {
    let r = prpr();
    let tr = run(&r, &line(), &jam_rail(1.0), Controller::Paper, 0.05, 0.0);
    let at = |t: f64| tr.samples.iter().find(|s| (s.t - t).abs() < 1e-9).unwrap();
    let d_fail = at(1.0).q[0][0];
    assert!(at(1.5).q[0][0] == d_fail && tr.samples.last().unwrap().q[0][0] == d_fail);
    assert!(at(1.0).q_dot[0][0] == 0.0);
    assert!(
        at(0.5).q_dot[0][0].abs() > 1e-3,
        "the rail moved before the jam"
    );
}

#[test]
fn feedback_gain_pulls_the_drift_back() {
    let r = prpr();
    let events = jam_rail(1.0);
    let open = run(&r, &line(), &events, Controller::None, 0.05, 0.0).summary();
    let closed = run(&r, &line(), &events, Controller::None, 0.05, 5.0).summary();
    assert!(
        closed.final_position_error < 0.5 * open.final_position_error,
        "{open:?} {closed:?}"
    );
}

/// A single all-active PRPR leg: a serial arm, where the platform twist is exactly
/// `J q_dot` of the leg, so the lost motion after recovery is exactly `dV_r`.
fn serial_prpr() -> Manipulator<3> {
    let text = r#"
name = "serial-prpr"
description = "leg 1 of the 3-PRPR with every joint active (test)"
dimension = 3
[[legs]]
name = "1"
base = [-2.0, -1.5]
platform_polar = { r = 0.25, theta_deg = -150.0 }
platform_angle_deg = 150.0
joints = [
  { name = "d", type = "prismatic", axis = [1.0, 0.0], actuation = "active", redundant = true },
  { name = "alpha", type = "revolute", actuation = "active", home = 3.0 },
  { name = "l", type = "prismatic", axis = [-1.0, 0.0], actuation = "active", home = 1.0, min = 0.0 },
  { name = "beta", type = "revolute", actuation = "active" },
]
"#;
    match model::parse(text, "serial-prpr.toml").unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!(),
    }
}

#[test]
fn partial_case_drifts_along_dv_r_at_the_failure() {
    // Table 1 case 2 on leg 1: alpha and beta jammed, the angular velocity is lost.
    let r = serial_prpr();
    let start = SVector::<f64, 3>::new(1.0, 0.5, (-30f64).to_radians());
    let v = SVector::<f64, 3>::new(1.0, 2.0, 0.873);
    let dt = 1e-3;
    let path = Path::line(start, start + v * 0.01, 1.0).unwrap();
    let events: Vec<FailureEvent> = [1, 3]
        .iter()
        .map(|&joint| FailureEvent {
            time: 0.5,
            leg: 0,
            joint,
            mode: FailureMode::Jammed,
        })
        .collect();
    let tr = run(&r, &path, &events, Controller::Paper, dt, 0.0);
    let k = tr
        .samples
        .iter()
        .position(|s| (s.t - 0.5).abs() < 1e-9)
        .unwrap();
    let s = &tr.samples[k];
    assert_eq!(s.verdict, Some(Verdict::Partial));
    // dV_r of sec. 3.1 at the failure state, from the leg alone.
    let j = r.legs()[0].jacobian::<3>(s.q[0].as_slice());
    let opts = RecoveryOptions::default();
    let plan = joint_rates(&j, &s.commanded_twist, &opts).unwrap();
    let fails = [JointFailure::jam(1), JointFailure::jam(3)];
    let lr = recover_from_rates(&j, &s.commanded_twist, &plan, &fails, &opts).unwrap();
    let lost = s.commanded_twist - s.twist;
    assert!(lr.dv_r.norm() > 1e-3);
    assert!(
        (lost - lr.dv_r).amax() < 1e-9,
        "lost {lost} vs dV_r {}",
        lr.dv_r
    );
    // Only the angular velocity is lost (the paper's partial case 2).
    assert!(lost[0].abs() < 1e-9 && lost[1].abs() < 1e-9 && lost[2].abs() > 1e-3);
    // And the pose error grows along it over the next step.
    let next = &tr.samples[k + 1];
    let e = pose_error(&r.pose(&next.desired), &r.pose(&next.actual));
    let de = SVector::<f64, 3>::new(e[0], e[1], e[5]) - {
        let e0 = pose_error(&r.pose(&s.desired), &r.pose(&s.actual));
        SVector::<f64, 3>::new(e0[0], e0[1], e0[5])
    };
    let expect = lr.dv_r * dt;
    assert!(
        (de - expect).amax() < 0.05 * expect.amax(),
        "{de} vs {expect}"
    );
}

#[test]
fn partial_case_on_the_parallel_manipulator_loses_dv_r_along_the_failed_leg_constraint() {
    // Both active joints of leg 1 jammed: leg 1 can only swing (alpha, beta passive); the
    // lost twist seen through leg 1's constraint row N_1^T equals N_1^T dV_r, and the other
    // legs get exactly what they are asked for: since issue 10 the achievable twist V* of
    // the platform-level analysis, not V_c (every leg re-planned for V*).
    let r = prpr();
    let events: Vec<FailureEvent> = [0, 2]
        .iter()
        .map(|&joint| FailureEvent {
            time: 1.0,
            leg: 0,
            joint,
            mode: FailureMode::Jammed,
        })
        .collect();
    let tr = run(&r, &line(), &events, Controller::Paper, 0.05, 0.0);
    let s = tr
        .samples
        .iter()
        .find(|s| (s.t - 1.0).abs() < 1e-9)
        .unwrap();
    assert_eq!(s.verdict, Some(Verdict::Partial));
    let opts = RecoveryOptions::default();
    let tol = r.tolerances;
    let lost = s.commanded_twist - s.twist;
    assert!(lost.norm() > 1e-3);
    for (i, leg) in r.legs().iter().enumerate() {
        let j = leg.jacobian::<3>(s.q[i].as_slice());
        let jp = parafault::nalgebra::DMatrix::from_fn(3, 2, |row, c| j[(row, [1, 3][c])]);
        let n = parafault::linalg::left_null_space(&jp, &tol).unwrap();
        let seen = n.transpose() * DVector::from_column_slice(lost.as_slice());
        if i == 0 {
            let plan = joint_rates(&j, &s.commanded_twist, &opts).unwrap();
            let fails = [JointFailure::jam(0), JointFailure::jam(2)];
            let lr = recover_from_rates(&j, &s.commanded_twist, &plan, &fails, &opts).unwrap();
            let want = n.transpose() * DVector::from_column_slice(lr.dv_r.as_slice());
            assert!(want.amax() > 1e-3);
            assert!((&seen - &want).amax() < 1e-9, "{seen} vs {want}");
        } else {
            let asked = s.target_twist - s.twist;
            let seen = n.transpose() * DVector::from_column_slice(asked.as_slice());
            assert!(seen.amax() < 1e-9, "leg {} sees {seen}", i + 1);
        }
    }
    // The platform moves with V*, and the legs do not bind.
    assert!((s.target_twist - s.twist).amax() < 1e-9);
    assert!(s.residual < 1e-9, "residual {}", s.residual);
    assert!(s.closure_error < 1e-6, "closure {}", s.closure_error);
}

#[test]
fn halving_dt_shrinks_the_error_as_rk4() {
    // Jam without recovery: the platform's motion depends on the state, so the end point
    // carries the integration error. Reference: dt / 8.
    let r = prpr();
    let events = jam_rail(1.0);
    let end = |dt: f64| {
        let tr = run(&r, &line(), &events, Controller::None, dt, 0.0);
        tr.samples.last().unwrap().actual
    };
    let reference = end(0.1 / 8.0);
    let e1 = (end(0.1) - reference).amax();
    let e2 = (end(0.05) - reference).amax();
    let ratio = e1 / e2;
    assert!(e1 > 0.0 && e2 > 0.0);
    assert!(
        ratio > 10.0 && ratio < 25.0,
        "e(0.1) = {e1:e}, e(0.05) = {e2:e}, ratio {ratio}"
    );
}

#[test]
fn free_active_joint_leaves_an_uncontrolled_direction() {
    // Rail d of leg 1 turned passive: leg 1 has three passive joints spanning the plane
    // and imposes no constraint; legs 2 and 3 fix two directions only.
    let r = prpr();
    let events = vec![FailureEvent {
        time: 1.0,
        leg: 0,
        joint: 0,
        mode: FailureMode::Free,
    }];
    let tr = run(&r, &line(), &events, Controller::Paper, 0.05, 0.0);
    let before = tr
        .samples
        .iter()
        .find(|s| (s.t - 0.5).abs() < 1e-9)
        .unwrap();
    let after = tr
        .samples
        .iter()
        .find(|s| (s.t - 1.0).abs() < 1e-9)
        .unwrap();
    assert_eq!(before.uncontrolled, 0);
    assert_eq!(after.uncontrolled, 1);
    assert_eq!(after.verdict, Some(Verdict::Partial));
    let s = tr.summary();
    assert!((s.uncontrolled_time - 1.0).abs() < 1e-9, "{s:?}");
    // The free direction is a unit twist that legs 2 and 3 do not constrain (their rows
    // N_i^T vanish on it): only leg 1 held it, through its rail d.
    let u = s.first_uncontrolled.clone().unwrap();
    let (t, dirs) = (u.time, u.directions);
    assert!((t - 1.0).abs() < 1e-9 && dirs.len() == 1);
    let d = SVector::<f64, 3>::from_column_slice(&dirs[0]);
    assert!((d.norm() - 1.0).abs() < 1e-12);
    for (i, leg) in r.legs().iter().enumerate().skip(1) {
        let j = leg.jacobian::<3>(after.q[i].as_slice());
        let jp = parafault::nalgebra::DMatrix::from_fn(3, 2, |row, c| j[(row, [1, 3][c])]);
        let n = parafault::linalg::left_null_space(&jp, &r.tolerances).unwrap();
        let seen = n.transpose() * DVector::from_column_slice(d.as_slice());
        assert!(
            seen.amax() < 1e-9,
            "legs 2 and 3 do not constrain it: {seen}"
        );
    }
}

#[test]
fn jammed_passive_joint_makes_the_legs_bind_unless_recovered() {
    // alpha of leg 1 jammed: leg 1 now gives two constraints, five in all for three twist
    // components. Uncorrected commands disagree (binding residual); the sec. 3.1
    // correction on leg 1 makes them consistent again.
    let r = prpr();
    let events = vec![FailureEvent {
        time: 1.0,
        leg: 0,
        joint: 1,
        mode: FailureMode::Jammed,
    }];
    let none = run(&r, &line(), &events, Controller::None, 0.05, 0.0).summary();
    let paper = run(&r, &line(), &events, Controller::Paper, 0.05, 0.0).summary();
    assert!(none.max_binding_residual > 1e-2, "{none:?}");
    assert!(paper.max_binding_residual < 1e-9, "{paper:?}");
    assert!(paper.max_position_error < 1e-6, "{paper:?}");
}

/// A spatial serial arm as a one-leg "manipulator": three prismatic joints along X, Y, Z
/// then three revolute joints about X, Y, Z at the platform point. Every joint active.
fn spatial_arm() -> Manipulator<6> {
    let text = r#"
name = "cartesian-wrist"
description = "PPP + RRR serial arm, all joints active (test)"
dimension = 6
[[legs]]
name = "1"
base = [0.0, 0.0, 0.0]
platform = [0.0, 0.0, 0.0]
joints = [
  { name = "x", type = "prismatic", axis = [1.0, 0.0, 0.0], actuation = "active" },
  { name = "y", type = "prismatic", axis = [0.0, 1.0, 0.0], actuation = "active" },
  { name = "z", type = "prismatic", axis = [0.0, 0.0, 1.0], actuation = "active" },
  { name = "rx", type = "revolute", axis = [1.0, 0.0, 0.0], actuation = "active" },
  { name = "ry", type = "revolute", axis = [0.0, 1.0, 0.0], actuation = "active" },
  { name = "rz", type = "revolute", axis = [0.0, 0.0, 1.0], actuation = "active" },
]
"#;
    match model::parse(text, "cartesian-wrist.toml")
        .unwrap()
        .manipulator
    {
        AnyManipulator::Spatial(m) => m,
        AnyManipulator::Planar(_) => unreachable!(),
    }
}

#[test]
fn spatial_path_is_followed_and_rotations_integrate_to_fourth_order() {
    let r = spatial_arm();
    let deg = |x: f64| x.to_radians();
    let path = Path::line(
        SVector::<f64, 6>::new(0.1, 0.2, 0.3, deg(10.0), deg(-20.0), deg(30.0)),
        SVector::<f64, 6>::new(0.4, -0.1, 0.5, deg(-30.0), deg(25.0), deg(-40.0)),
        1.0,
    )
    .unwrap();
    let opts = |dt: f64, controller| SimOptions {
        dt,
        duration: 1.0,
        controller,
        ..SimOptions::default()
    };
    // No failure: on the path (the twist is the coordinates' rate mapped by eq. of the
    // fixed-axis angles), to integration accuracy.
    let free_run = |dt: f64| {
        let tr = simulate(&r, &path, &[], &opts(dt, Controller::None), &mut |_, _| {}).unwrap();
        tr.summary()
    };
    let (coarse, fine) = (free_run(0.05), free_run(0.025));
    assert!(
        coarse.max_position_error < 1e-5 && coarse.max_orientation_error < 1e-5,
        "{coarse:?}"
    );
    let ratio = coarse.max_orientation_error / fine.max_orientation_error;
    assert!(
        ratio > 10.0,
        "orientation error ratio {ratio}: {coarse:?} {fine:?}"
    );
    // rz jammed half-way, no recovery: the platform turns about the other two axes only,
    // the motion depends on the state, and halving dt divides the end error by ~16.
    let events = [FailureEvent {
        time: 0.5,
        leg: 0,
        joint: 5,
        mode: FailureMode::Jammed,
    }];
    let end = |dt: f64| {
        let t = simulate(
            &r,
            &path,
            &events,
            &opts(dt, Controller::None),
            &mut |_, _| {},
        )
        .unwrap();
        let last = t.samples.last().unwrap();
        (r.pose(&last.actual), last.closure_error)
    };
    let (reference, _) = end(0.1 / 8.0);
    let err = |dt: f64| {
        let (p, closure) = end(dt);
        assert!(closure < 1e-3, "closure {closure}");
        pose_error(&reference, &p).amax()
    };
    let (e1, e2) = (err(0.1), err(0.05));
    assert!(e1 > 1e-12, "the jam changes the motion: {e1}");
    let ratio = e1 / e2;
    assert!(
        ratio > 10.0 && ratio < 25.0,
        "e(0.1) = {e1:e}, e(0.05) = {e2:e}, ratio {ratio}"
    );
}

/// The 3-PRPR with the prismatic joints `l` limited to `max` m/s.
fn prpr_with_l_limit(max: f64) -> Manipulator<3> {
    let text = include_str!("../../../models/paper-3prpr.toml").replace(
        r#"home = 1.0, min = 0.0 }"#,
        &format!("home = 1.0, min = 0.0, velocity_limit = {max} }}"),
    );
    assert_eq!(text.matches("velocity_limit").count(), 3);
    match model::parse(&text, "limited.toml").unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!(),
    }
}

#[test]
fn active_joints_saturate_at_their_velocity_limit() {
    // Rail d of leg 1 jammed: the correction asks more of l than its limit allows.
    let limit = 0.3;
    let r = prpr_with_l_limit(limit);
    let path = Path::circle(
        SVector::<f64, 3>::new(0.0, 0.0, (-60f64).to_radians()),
        0.25,
        2.0,
    )
    .unwrap();
    let free = run(&prpr(), &path, &jam_rail(1.0), Controller::Paper, 0.05, 0.0);
    let needed = free
        .samples
        .iter()
        .map(|s| s.q_dot[0][2].abs())
        .fold(0.0, f64::max);
    assert!(needed > limit, "the unlimited recovery needs {needed} m/s");
    let tr = run(&r, &path, &jam_rail(1.0), Controller::Paper, 0.05, 0.0);
    for s in &tr.samples {
        for leg in &s.q_dot {
            assert!(
                leg[2].abs() <= limit + 1e-12,
                "l at {} m/s at t = {}",
                leg[2],
                s.t
            );
        }
    }
    let s = tr.summary();
    assert!(s.saturated_time > 0.0, "{s:?}");
    assert!(tr.samples.iter().any(|x| x.saturated.contains(&(0, 2))));
    assert!(
        s.max_position_error > 1e-4,
        "a limited l cannot hold the path: {s:?}"
    );
}

#[test]
fn optimal_recovery_matches_the_paper_without_limits_and_respects_them_with() {
    let path = Path::circle(
        SVector::<f64, 3>::new(0.0, 0.0, (-60f64).to_radians()),
        0.25,
        2.0,
    )
    .unwrap();
    // No limits: the optimum is the minimum-norm correction, the paper's eq. 9.
    let r = prpr();
    let paper = run(&r, &path, &jam_rail(1.0), Controller::Paper, 0.05, 0.0);
    let best = run(&r, &path, &jam_rail(1.0), Controller::Optimal, 0.05, 0.0);
    for (a, b) in paper.samples.iter().zip(&best.samples) {
        assert!((a.actual - b.actual).amax() < 1e-9, "t = {}", a.t);
        for (qa, qb) in a.q_dot.iter().zip(&b.q_dot) {
            assert!((qa - qb).amax() < 1e-7, "t = {}: {qa} vs {qb}", a.t);
        }
    }
    assert!(best.summary().max_position_error < 1e-6);
    // |l_dot| <= 0.3: the optimum stays within the limit and scales the task.
    let limited = prpr_with_l_limit(0.3);
    let tr = run(
        &limited,
        &path,
        &jam_rail(1.0),
        Controller::Optimal,
        0.05,
        0.0,
    );
    assert!(tr
        .samples
        .iter()
        .all(|s| s.q_dot.iter().all(|q| q[2].abs() <= 0.3 + 1e-9)));
    let s = tr.summary();
    assert!(s.min_task_scale.is_some_and(|x| x < 1.0), "{s:?}");
    assert!(s.saturated_time > 0.0);
}

#[test]
fn spatial_redundant_platform_recovers_a_jammed_leg_and_the_stewart_platform_cannot() {
    let load = |name: &str| match model::load(name).unwrap().manipulator {
        AnyManipulator::Spatial(m) => m,
        AnyManipulator::Planar(_) => unreachable!(),
    };
    let deg = |x: f64| x.to_radians();
    let path = Path::line(
        SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
        SVector::<f64, 6>::new(0.1, 0.05, 1.1, deg(5.0), deg(-5.0), deg(10.0)),
        1.0,
    )
    .unwrap();
    let go = |robot: &Manipulator<6>, controller| {
        // Leg 1's l, its main actuator, jammed half-way.
        let events = [FailureEvent {
            time: 0.5,
            leg: 0,
            joint: robot.legs()[0].joint_index("l").unwrap(),
            mode: FailureMode::Jammed,
        }];
        let opts = SimOptions {
            dt: 0.05,
            duration: 1.0,
            controller,
            ..SimOptions::default()
        };
        simulate(robot, &path, &events, &opts, &mut |_, _| {})
            .unwrap()
            .summary()
    };
    let redundant = load("redundant-6pups");
    let (none, paper) = (
        go(&redundant, Controller::None),
        go(&redundant, Controller::Paper),
    );
    assert!(none.max_position_error > 1e-3, "{none:?}");
    assert!(
        paper.max_position_error < 1e-6 && paper.max_orientation_error < 1e-6,
        "{paper:?}"
    );
    assert!(paper.verdicts.iter().all(|v| v.verdict != "partial"));
    let stewart = load("stewart-6ups");
    let (none, paper) = (
        go(&stewart, Controller::None),
        go(&stewart, Controller::Paper),
    );
    assert!(paper.verdicts.iter().any(|v| v.verdict == "partial"));
    // No joint left on leg 1 to correct with: the twist along leg 1's line is lost either
    // way. Without recovery the other legs run for V_c and the platform takes the twist
    // all six constraints allow; with the paper controller (issue 10) every leg is
    // re-planned for the achievable twist V* closest to V_c, so the two runs differ but
    // both lose motion and neither tears the platform apart.
    assert!(none.max_position_error > 1e-4, "{none:?}");
    assert!(paper.max_position_error > 1e-4, "{paper:?}");
    assert!(paper.max_closure_error < 1e-6, "{paper:?}");
}

/// `simulate_with` streams exactly the samples `simulate` keeps, in time order, and its
/// figures (accumulated as the samples pass) equal `Trajectory::summary` bit for bit, for
/// every controller, with a failure, saturation-free and saturated runs alike.
#[test]
fn streamed_run_gives_the_samples_and_summary_of_the_stored_run() {
    use parafault::sim::simulate_with;
    let r = prpr();
    for c in [Controller::None, Controller::Paper, Controller::Optimal] {
        let opts = SimOptions {
            dt: 0.02,
            duration: 2.0,
            gain: 2.0,
            controller: c,
            ..SimOptions::default()
        };
        let events = jam_rail(0.7);
        let stored = simulate(&r, &line(), &events, &opts, &mut |_, _| {}).unwrap();
        let mut streamed = Vec::new();
        let figures = simulate_with(&r, &line(), &events, &opts, &mut |_, _| {}, &mut |s| {
            streamed.push(s);
            Ok(())
        })
        .unwrap();
        assert_eq!(streamed.len(), 101, "{c:?}: t = 0, 0.02, ..., 2");
        assert_eq!(streamed, stored.samples, "{c:?}");
        assert_eq!(figures, stored.summary(), "{c:?}");
        assert_eq!(figures.fail_time, Some(0.7));
        assert!(!figures.verdicts.is_empty());
    }
}

/// A sink that fails stops the run with `SimError::Sink` at that sample's time.
#[test]
fn failing_sample_sink_stops_the_run() {
    use parafault::sim::{simulate_with, SimError};
    let r = prpr();
    let opts = SimOptions {
        dt: 0.1,
        duration: 2.0,
        ..SimOptions::default()
    };
    let mut n = 0;
    let e = simulate_with(&r, &line(), &[], &opts, &mut |_, _| {}, &mut |_| {
        n += 1;
        if n == 4 {
            Err("disk full".into())
        } else {
            Ok(())
        }
    })
    .unwrap_err();
    match e {
        SimError::Sink { t, reason } => {
            assert!((t - 0.3).abs() < 1e-12, "{t}");
            assert_eq!(reason, "disk full");
        }
        other => panic!("expected a sink error, got {other:?}"),
    }
    assert_eq!(n, 4, "no sample is offered after the sink failed");
}
