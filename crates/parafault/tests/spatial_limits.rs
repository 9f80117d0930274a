//! Joint velocity limits (sec. 3.1.3) on spatial models: limits given to U and S
//! entries apply to each of their revolute joints, and the limited recoveries keep every
//! healthy joint of a 6-PUPS leg within its limit with six-component twists.

use parafault::joint::VelocityLimit;
use parafault::limits::{recover_limited, within_limits, LimitedMethod};
use parafault::nalgebra::SVector;
use parafault::prelude::*;
use parafault::recovery::joint_rates;

fn redundant() -> Manipulator<6> {
    match parafault::model::load("redundant-6pups")
        .unwrap()
        .manipulator
    {
        AnyManipulator::Spatial(m) => m,
        AnyManipulator::Planar(_) => unreachable!(),
    }
}

#[test]
fn u_and_s_velocity_limits_apply_to_each_joint() {
    let text = parafault::model::builtin("redundant-6pups")
        .unwrap()
        .replacen(
            r#"{ type = "U","#,
            r#"{ type = "U", velocity_limit = 0.5,"#,
            1,
        )
        .replacen(
            r#"{ type = "S","#,
            r#"{ type = "S", velocity_limit = [-0.2, 0.3],"#,
            1,
        );
    let m = parafault::model::parse(&text, "limits.toml").unwrap();
    let leg = &m.legs()[0];
    for k in [1, 2] {
        assert_eq!(
            leg.joints[k].velocity_limit,
            Some(VelocityLimit::symmetric(0.5))
        );
    }
    for k in [4, 5, 6] {
        assert_eq!(
            leg.joints[k].velocity_limit,
            Some(VelocityLimit {
                min: -0.2,
                max: 0.3
            })
        );
    }
}

#[test]
fn limited_recovery_of_a_6pups_leg_stays_within_limits() {
    let r = redundant();
    let c = SVector::<f64, 6>::new(0.05, 0.02, 1.05, 0.07, -0.05, 0.1);
    let cfg = r.inverse_kinematics(&r.pose(&c), &[], None).unwrap();
    let j = r.leg_jacobian(&cfg, 0).unwrap();
    let v = Vector6::new(0.1, 0.0, 0.05, 0.0, 0.0, 0.2);
    let opts = RecoveryOptions::default();
    let q_dot = joint_rates(&j, &v, &opts).unwrap();
    let failures = [JointFailure::jam(3)]; // the leg length l
                                           // Generous limits: the unlimited answer, exact.
    let wide = vec![Some(VelocityLimit::symmetric(10.0)); 7];
    let res = recover_limited(&j, &v, &q_dot, &failures, &wide, &opts).unwrap();
    let free = recover(&j, &v, &failures, &opts).unwrap();
    assert_eq!(res.optimal.method, LimitedMethod::Exact);
    assert!((&res.paper.q_dot - &free.q_dot_r).amax() < 1e-9);
    // A tight rail: both answers keep every healthy joint within its limit, the failed
    // joint at its failed velocity, and the twist they report is J q_dot.
    let mut tight = wide.clone();
    tight[0] = Some(VelocityLimit::symmetric(0.05));
    let res = recover_limited(&j, &v, &q_dot, &failures, &tight, &opts).unwrap();
    for lim in [&res.paper, &res.optimal] {
        assert!(within_limits(
            &lim.q_dot,
            &failures,
            &tight,
            &opts.tolerances
        ));
        assert_eq!(lim.q_dot[3], 0.0);
        assert!((&j * &lim.q_dot - lim.v).amax() < 1e-9);
        assert!((v - lim.v - lim.dv).amax() < 1e-12);
    }
    // The rail (joint 0) is the one held at its limit.
    assert_eq!(res.paper.saturated, [0]);
    assert_eq!(res.paper.q_dot[0].abs(), 0.05);
}
