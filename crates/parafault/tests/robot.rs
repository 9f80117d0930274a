//! The dimension-erased façade (`parafault::robot`): it gives the same numbers as the
//! const-generic core it dispatches to, for planar and spatial models, and reports wrong
//! lengths as errors instead of panicking.

use parafault::nalgebra::{Vector3, Vector6};
use parafault::prelude::*;
use parafault::recovery::recover;

const TOL: f64 = 1e-12;

#[test]
fn planar_recover_matches_the_core() {
    let robot = Robot::load("paper-3prpr").unwrap();
    assert_eq!(robot.dimension(), 3);
    let pose = [1.0, 0.5, (-30.0f64).to_radians()];
    let config = robot.inverse_kinematics(&pose, &[]).unwrap();
    let fails = [(
        0,
        vec![JointFailure {
            joint: 0,
            velocity: 5.0,
        }],
    )];
    let v = [1.0, 2.0, 0.873];
    let r = robot
        .recover(&config, &v, &fails, &RecoverOptions::default())
        .unwrap();

    let core = robot.as_planar().unwrap();
    let j = core.leg_jacobian(&config, 0).unwrap();
    let expected = recover(
        &j,
        &Vector3::from_column_slice(&v),
        &fails[0].1,
        &RecoveryOptions {
            tolerances: core.tolerances,
            ..RecoveryOptions::default()
        },
    )
    .unwrap();
    let leg = &r.legs[0];
    assert_eq!(leg.leg, 1, "legs are numbered from 1 in reports");
    assert_eq!(leg.verdict, expected.verdict);
    for (a, b) in leg.q_dot_r.iter().zip(expected.q_dot_r.iter()) {
        assert!((a - b).abs() < TOL);
    }
    for (a, b) in leg.v_f.iter().zip(expected.v_f.iter()) {
        assert!((a - b).abs() < TOL);
    }
    let jf = robot.leg_jacobian(&config, 0).unwrap();
    assert_eq!(jf.shape(), (3, 4));
    for (r, row) in leg.jacobian.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            assert_eq!(*x, jf[(r, c)]);
        }
    }
    // A planar leg has no U/S group: the key is left out of the JSON.
    let json = serde_json::to_value(leg).unwrap();
    assert!(json.get("joint_parameter_singularity").is_none());
    assert!(json.get("limited").is_none());
    assert_eq!(json["verdict"], "full");
}

#[test]
fn spatial_inspect_matches_the_core() {
    let robot = Robot::load("stewart-6ups").unwrap();
    assert_eq!(robot.dimension(), 6);
    let pose = [0.05, 0.0, 1.0, 0.0, 5f64.to_radians(), 10f64.to_radians()];
    let config = robot.inverse_kinematics(&pose, &[]).unwrap();
    let twist = [0.1, 0.0, 0.05, 0.0, 0.0, 0.2];
    let rep = robot.inspect(&config, Some(&twist), 1).unwrap();
    let core = robot.as_spatial().unwrap();
    let p = parafault::singularity::inspect(
        core,
        &config,
        Some(&Vector6::from_column_slice(&twist)),
        1,
    )
    .unwrap();
    assert_eq!(rep.legs.len(), p.legs.len());
    for (a, b) in rep.legs.iter().zip(&p.legs) {
        assert_eq!(a.leg, b.leg + 1);
        assert_eq!(a.rank, b.singularity.rank);
        assert_eq!(a.singular_values, b.singularity.singular_values);
        assert_eq!(a.failures.len(), b.failures.len());
        // U/S legs carry their joint-parameter singularity.
        assert!(a.joint_parameter_singularity.is_some());
    }
    assert_eq!(rep.manipulator.rank, p.control.rank);
    assert_eq!(rep.manipulator.allows_twist, p.allows_twist);
}

#[test]
fn wrong_lengths_are_errors() {
    let robot = Robot::load("paper-3prpr").unwrap();
    assert!(matches!(
        robot.inverse_kinematics(&[0.0; 6], &[]),
        Err(RobotError::WrongLength {
            what: "pose",
            expected: 3,
            got: 6
        })
    ));
    let config = robot.inverse_kinematics(&[1.0, 0.5, -0.5], &[]).unwrap();
    assert!(matches!(
        robot.inspect(&config, Some(&[1.0]), 1),
        Err(RobotError::WrongLength { what: "twist", .. })
    ));
    assert!(matches!(
        robot.leg_jacobian(&config, 7),
        Err(RobotError::NoSuchLeg { leg: 7, legs: 3 })
    ));
    assert!(Robot::load("no-such-model").is_err());
}

#[test]
fn home_pose_round_trips() {
    let robot = Robot::load("stewart-6ups").unwrap();
    let home = robot.home_pose().expect("stewart-6ups has a home pose");
    assert_eq!(home.len(), 6);
    assert!((home[2] - 1.0).abs() < TOL);
    let a = robot.inverse_kinematics(&home, &[]).unwrap();
    let b = robot.home_configuration().unwrap().unwrap();
    assert_eq!(a.q.len(), 6);
    for (x, y) in a.q.iter().zip(&b.q) {
        assert!((x - y).norm() < 1e-9);
    }
}
