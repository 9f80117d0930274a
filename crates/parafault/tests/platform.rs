//! Property tests (proptest) of the platform-level analysis (`parafault::platform`) over
//! random reachable poses of the planar built-ins (Fig. 1, 2(a), 2(b), 2(c)), random
//! twists and random failure sets of every mode (jam, vel, free, broken).
//!
//! - With no failure the analysis gives back `V` and the healthy joint rates of eq. 24.
//! - The achievable twist `V*` satisfies every surviving leg's constraint: the leg's
//!   commanded rates give `J_i q_dot_i = V*` to 1e-9, with the fixed joints at their rates.
//! - `V*` is never farther from `V` than any member of the intersection of the `A_i`:
//!   random members are drawn as `V* + null(A) y` and each is checked against every leg
//!   independently (a least-squares solve of `J_i,nf q = x - c_i` with nalgebra's SVD)
//!   before it is compared.
//! - On a leg whose non-fixed columns are independent, the commands equal the paper's
//!   `q_dot_f + dq_corr` (eq. 9, 30) of [`parafault::recovery::recover`] for the twist `V*`.

use parafault::failure::{Failure, FailureMode};
use parafault::nalgebra::{DMatrix, DVector, SymmetricEigen};
use parafault::platform::{analyse, JointRole, PlatformOptions, PlatformVerdict};
use parafault::prelude::*;
use parafault::recovery::{joint_rates, to_dmatrix};
use proptest::prelude::*;

const MODELS: [&str; 4] = ["paper-3rpr", "paper-3prpr", "paper-fig2b", "paper-fig2c"];

fn robot(name: &str) -> Manipulator<3> {
    match parafault::model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!("{name} is planar"),
    }
}

fn setup(model: usize, u: [f64; 3]) -> Option<(Manipulator<3>, Configuration)> {
    let robot = robot(MODELS[model]);
    let coords = Vector3::new(1.2 * u[0], 1.0 * u[1], (50.0 * u[2]).to_radians());
    let pose = robot.pose(&coords);
    let config = robot.inverse_kinematics(&pose, &[], None).ok()?;
    // Away from leg singularities, where every rank decision is clear.
    let clear = robot
        .leg_jacobians(&config)
        .iter()
        .all(|j| to_dmatrix(j).singular_values().min() > 0.05);
    clear.then_some((robot, config))
}

/// Null space of `a` (columns), from the eigenvectors of `a^T a`: independent of the
/// library's Jacobi SVD.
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

/// Failures from raw numbers: up to three joints anywhere, each with a mode chosen by
/// `kind` (0 jam, 1 vel, 2 free when the joint is active, else jam, 3 broken); never every
/// leg broken.
fn failures(robot: &Manipulator<3>, raw: &[(usize, usize, u8, f64)]) -> Vec<Failure> {
    let legs = robot.legs();
    let mut out: Vec<Failure> = Vec::new();
    for &(l, j, kind, v) in raw {
        let leg = l % legs.len();
        let joint = j % legs[leg].len();
        if out.iter().any(|f| f.leg == leg && f.joint == joint) {
            continue;
        }
        let active = legs[leg].joints[joint].actuation.is_active();
        let mode = match kind % 4 {
            0 => FailureMode::Jammed,
            1 => FailureMode::Velocity(v),
            2 if active => FailureMode::Free,
            2 => FailureMode::Jammed,
            _ => FailureMode::Broken,
        };
        out.push(Failure { leg, joint, mode });
    }
    let broken = |i: usize| {
        out.iter()
            .any(|f| f.leg == i && f.mode == FailureMode::Broken)
    };
    if (0..legs.len()).all(broken) {
        out.retain(|f| f.leg != 0 || f.mode != FailureMode::Broken);
    }
    out
}

fn cfg() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(64),
        max_global_rejects: 4096,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn unit3() -> impl Strategy<Value = [f64; 3]> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

fn twist() -> impl Strategy<Value = Vector3<f64>> {
    [-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64].prop_map(Vector3::from)
}

fn raw_failures() -> impl Strategy<Value = Vec<(usize, usize, u8, f64)>> {
    proptest::collection::vec((0..8usize, 0..8usize, any::<u8>(), -2.0..2.0f64), 1..4)
}

/// Distance to `V` in the metric of the task weights.
fn dist(x: &Vector3<f64>, v: &Vector3<f64>, w: &[f64]) -> f64 {
    (0..3)
        .map(|k| w[k] * (x[k] - v[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

proptest! {
    #![proptest_config(cfg())]

    /// No failure: V* = V, verdict full (every built-in is controlled at these clear poses
    /// unless at an actuation singularity), and every leg gets the eq. 24 rates J^+ V.
    #[test]
    fn no_failure_gives_back_v_and_eq_24(model in 0..4usize, u in unit3(), v in twist()) {
        let Some((robot, config)) = setup(model, u) else {
            return Err(TestCaseError::reject("unreachable or singular leg"))
        };
        let opts = PlatformOptions { task_weights: None, tolerances: robot.tolerances };
        let a = analyse(&robot, &config, &v, &[], &opts).unwrap();
        prop_assert!((a.reach.v - v).amax() <= 1e-12 * (1.0 + v.amax()));
        prop_assert!(a.reach.dv.amax() < 1e-12);
        if a.control.controlled {
            prop_assert_eq!(a.verdict, PlatformVerdict::Full);
        } else {
            prop_assert_eq!(a.verdict, PlatformVerdict::Uncontrolled);
        }
        let jacobians = robot.leg_jacobians(&config);
        prop_assert_eq!(a.legs.len(), jacobians.len());
        for (cmd, j) in a.legs.iter().zip(&jacobians) {
            let eq24 = joint_rates(j, &v, &RecoveryOptions::default()).unwrap();
            prop_assert!((&cmd.q_dot - &eq24).amax() <= 1e-9 * (1.0 + eq24.amax()),
                "leg {}: {} vs eq. 24 {}", cmd.leg, cmd.q_dot, eq24);
        }
    }

    /// V* satisfies every surviving leg: J_i q_dot_i = V* to 1e-9 (when consistent), the
    /// fixed joints at their rates, broken legs absent; and no member of the intersection of
    /// the A_i is closer to V (weighted or not).
    #[test]
    fn achievable_twist_is_allowed_and_closest(
        model in 0..4usize, u in unit3(), v in twist(), raw in raw_failures(),
        weighted in any::<bool>(), w in proptest::collection::vec(0.2..5.0f64, 3),
        ys in proptest::collection::vec([-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64], 8),
    ) {
        let Some((robot, config)) = setup(model, u) else {
            return Err(TestCaseError::reject("unreachable or singular leg"))
        };
        let fs = failures(&robot, &raw);
        let weights = if weighted { w.clone() } else { vec![1.0; 3] };
        let opts = PlatformOptions {
            task_weights: weighted.then(|| w.clone()),
            tolerances: robot.tolerances,
        };
        let a = analyse(&robot, &config, &v, &fs, &opts).unwrap();
        let jacobians = robot.leg_jacobians(&config);
        let surviving: Vec<usize> = (0..jacobians.len())
            .filter(|&i| !fs.iter().any(|f| f.leg == i && f.mode == FailureMode::Broken))
            .collect();
        prop_assert_eq!(a.legs.iter().map(|c| c.leg).collect::<Vec<_>>(), surviving.clone());
        prop_assume!(a.reach.consistent);
        let scale = 1.0 + v.amax() + 4.0;
        for cmd in &a.legs {
            let j = &jacobians[cmd.leg];
            prop_assert!((j * &cmd.q_dot - a.reach.v).amax() <= 1e-9 * scale,
                "leg {} does not give V*", cmd.leg);
            for f in fs.iter().filter(|f| f.leg == cmd.leg) {
                match f.mode {
                    FailureMode::Jammed => prop_assert_eq!(cmd.q_dot[f.joint], 0.0),
                    FailureMode::Velocity(x) => prop_assert_eq!(cmd.q_dot[f.joint], x),
                    _ => {}
                }
            }
        }
        // Members of the intersection: V* + null(A) y, each checked leg by leg.
        let n = null_space(&a.reach.rows);
        let d_star = dist(&a.reach.v, &v, &weights);
        for y in &ys {
            let yv = DVector::from_iterator(n.ncols(), y.iter().copied().take(n.ncols()));
            let x: Vector3<f64> = a.reach.v + Vector3::from_column_slice((&n * yv).as_slice());
            for &i in &surviving {
                let roles = a.roles[i].as_ref().unwrap();
                let j = &jacobians[i];
                let mut c = Vector3::zeros();
                let mut nf = Vec::new();
                for (k, r) in roles.iter().enumerate() {
                    match r {
                        JointRole::Fixed(rate) => c += j.column(k) * *rate,
                        _ => nf.push(k),
                    }
                }
                let jnf = DMatrix::from_fn(3, nf.len(), |r, col| j[(r, nf[col])]);
                let rhs = DVector::from_column_slice((x - c).as_slice());
                let q = if nf.is_empty() {
                    DVector::zeros(0)
                } else {
                    jnf.clone().svd(true, true).solve(&rhs, 1e-12).unwrap()
                };
                let res = if nf.is_empty() { rhs.amax() } else { (&jnf * q - &rhs).amax() };
                prop_assert!(res <= 1e-8 * (scale + x.amax()), "member not allowed by leg {}", i);
            }
            prop_assert!(d_star <= dist(&x, &v, &weights) + 1e-9 * scale,
                "V* at {} is farther than a member at {}", d_star, dist(&x, &v, &weights));
        }
    }

    /// On a failed leg with independent non-fixed columns the commands are the paper's
    /// q_dot_f + dq_corr (eq. 9, 30) for the twist V*.
    #[test]
    fn commands_are_the_paper_correction_for_v_star(
        model in 0..4usize, u in unit3(), v in twist(), raw in raw_failures(),
    ) {
        let Some((robot, config)) = setup(model, u) else {
            return Err(TestCaseError::reject("unreachable or singular leg"))
        };
        let fs: Vec<Failure> = failures(&robot, &raw)
            .into_iter()
            .filter(|f| matches!(f.mode, FailureMode::Jammed | FailureMode::Velocity(_)))
            .collect();
        prop_assume!(!fs.is_empty());
        let opts = PlatformOptions { task_weights: None, tolerances: robot.tolerances };
        let a = analyse(&robot, &config, &v, &fs, &opts).unwrap();
        prop_assume!(a.reach.consistent);
        let jacobians = robot.leg_jacobians(&config);
        for cmd in &a.legs {
            let leg_fails: Vec<JointFailure> = fs
                .iter()
                .filter(|f| f.leg == cmd.leg)
                .map(|f| JointFailure {
                    joint: f.joint,
                    velocity: f.mode.actual_velocity(0.0).unwrap(),
                })
                .collect();
            if leg_fails.is_empty() {
                continue;
            }
            let j = &jacobians[cmd.leg];
            let nonfixed = j.ncols() - leg_fails.len();
            if nonfixed == 0 {
                continue;
            }
            let jnf = DMatrix::from_fn(3, j.ncols(), |r, c| {
                if leg_fails.iter().any(|f| f.joint == c) { 0.0 } else { j[(r, c)] }
            });
            let independent = jnf.singular_values().iter().filter(|s| **s > 1e-6).count() == nonfixed;
            if !independent {
                continue;
            }
            let r = recover(j, &a.reach.v, &leg_fails, &RecoveryOptions::default()).unwrap();
            prop_assert!((&r.q_dot_r - &cmd.q_dot).amax() <= 1e-9 * (1.0 + cmd.q_dot.amax()),
                "leg {}: eq. 9 {} vs platform {}", cmd.leg, r.q_dot_r, cmd.q_dot);
        }
    }
}

/// Fig. 2(c) with leg 1's passive beta jammed mid-way along a circle (issue 10): the
/// paper controller re-plans every leg for the achievable twist, so the closure holds to
/// the integrator's accuracy and the platform's twist at every sample after the failure
/// is the achievable twist V* of the platform analysis at that state (for V_c).
#[test]
fn fig2c_beta_jam_simulation_follows_the_achievable_twist() {
    use parafault::platform::{analyse_roles, joint_roles};
    use parafault::sim::{simulate, Controller, FailureEvent, Path, SimOptions};
    let robot = robot("paper-fig2c");
    let centre = Vector3::new(0.0, 0.0, (-30.0f64).to_radians());
    let path = Path::circle(centre, 0.25, 2.0).unwrap();
    let beta = robot.legs()[0].joint_index("beta").unwrap();
    let events = [FailureEvent {
        time: 1.0,
        leg: 0,
        joint: beta,
        mode: FailureMode::Jammed,
    }];
    let run = |controller| {
        let opts = SimOptions {
            dt: 0.01,
            duration: 2.0,
            controller,
            ..SimOptions::default()
        };
        simulate(&robot, &path, &events, &opts, &mut |_, _| {}).unwrap()
    };
    let paper = run(Controller::Paper);
    let s = paper.summary();
    assert!(
        s.max_closure_error < 1e-6,
        "closure {}",
        s.max_closure_error
    );
    assert!(
        s.max_binding_residual < 1e-9,
        "binding {}",
        s.max_binding_residual
    );
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let failures = [Failure {
        leg: 0,
        joint: beta,
        mode: FailureMode::Jammed,
    }];
    let roles = joint_roles(robot.legs(), &failures, None).unwrap();
    let opts = PlatformOptions {
        task_weights: None,
        tolerances: robot.tolerances,
    };
    let (mut checked, mut partial) = (0, 0);
    for x in paper.samples.iter().filter(|x| x.t >= 1.0 - 1e-9) {
        let jacobians: Vec<_> = robot
            .legs()
            .iter()
            .zip(&x.q)
            .map(|(l, q)| l.jacobian::<3>(q.as_slice()))
            .collect();
        let a = analyse_roles(&jacobians, &roles, &x.commanded_twist, &opts).unwrap();
        partial += (a.verdict == PlatformVerdict::Partial) as usize;
        assert!(
            (a.reach.v - x.twist).amax() < 1e-6,
            "t = {}: twist {} vs V* {}",
            x.t,
            x.twist,
            a.reach.v
        );
        checked += 1;
    }
    assert!(
        checked > 50 && partial > checked / 2,
        "{partial} partial of {checked}"
    );
    // Without recovery the six actuators keep running for V_c while leg 1 cannot follow:
    // the redundantly actuated mechanism binds, and the run says so.
    let none = run(Controller::None).summary();
    assert!(none.max_binding_residual > 1e-3, "{none:?}");
    assert!(none.warnings.iter().any(|w| w.contains("binding residual")));
    assert!(none.warnings.iter().any(|w| w.contains("closure error")));
    // (The re-planned run does not drift less in position: V* is closest to V_c in the
    // unweighted metric, which trades position for orientation; see the README.)
}

/// `SimOptions::task_weights` steers the drift of a partial recovery (issue 10): on
/// Fig. 2(c) with leg 1's beta jammed, a heavy weight on wz keeps the orientation error
/// far below the unweighted re-plan's (the position takes the loss), the closure still
/// holds, and weights that are not three positive numbers are refused.
#[test]
fn sim_task_weights_put_orientation_first() {
    use parafault::sim::{simulate, Controller, FailureEvent, Path, SimError, SimOptions};
    let robot = robot("paper-fig2c");
    let centre = Vector3::new(0.0, 0.0, (-30.0f64).to_radians());
    let path = Path::circle(centre, 0.25, 2.0).unwrap();
    let beta = robot.legs()[0].joint_index("beta").unwrap();
    let events = [FailureEvent {
        time: 1.0,
        leg: 0,
        joint: beta,
        mode: FailureMode::Jammed,
    }];
    let run = |w: Option<Vec<f64>>| {
        let opts = SimOptions {
            dt: 0.01,
            duration: 2.0,
            controller: Controller::Paper,
            task_weights: w,
            ..SimOptions::default()
        };
        simulate(&robot, &path, &events, &opts, &mut |_, _| {})
    };
    let orientation_error = |t: &parafault::sim::Trajectory<3>| {
        t.samples
            .iter()
            .map(|x| (x.actual[2] - x.desired[2]).abs())
            .fold(0.0, f64::max)
    };
    let plain = run(None).unwrap();
    let heavy = run(Some(vec![1.0, 1.0, 1e4])).unwrap();
    let (e_plain, e_heavy) = (orientation_error(&plain), orientation_error(&heavy));
    assert!(
        e_plain > 1e-3,
        "the unweighted re-plan drifts in phi: {e_plain}"
    );
    assert!(e_heavy < 0.01 * e_plain, "{e_heavy} vs {e_plain}");
    let s = heavy.summary();
    assert!(
        s.max_closure_error < 1e-6,
        "closure {}",
        s.max_closure_error
    );
    for bad in [
        vec![1.0, 1.0],
        vec![1.0, 0.0, 1.0],
        vec![1.0, f64::NAN, 1.0],
    ] {
        assert!(matches!(
            run(Some(bad)),
            Err(SimError::BadTaskWeights { expected: 3, .. })
        ));
    }
}
