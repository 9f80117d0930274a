//! The tables of `parafault_io::report` rendered straight from the library's results:
//! Table 1 case 1 of the paper (leg 1 of the 3-PRPR, d actuated at 5 m/s instead of
//! 0.914) with its published values, and the inspection and statics tables of the same
//! pose with the numbers of their reports.

use parafault::failure::{Failure, FailureMode, JointFailure};
use parafault::robot::{RecoverOptions, Robot};
use parafault_io::report::{self, cells};

/// {row label: cells} of a table (the label is the first 22 characters).
fn cells_of(text: &str) -> std::collections::HashMap<String, Vec<String>> {
    text.lines()
        .filter(|l| l.len() > cells::LABEL)
        .map(|l| {
            (
                l[..cells::LABEL].trim().to_string(),
                l[cells::LABEL..]
                    .split_whitespace()
                    .map(String::from)
                    .collect(),
            )
        })
        .collect()
}

fn pose() -> Vec<f64> {
    vec![1.0, 0.5, (-30f64).to_radians()]
}

#[test]
fn recover_table_is_table_1_case_1() {
    let robot = Robot::load("paper-3prpr").unwrap();
    let config = robot.inverse_kinematics(&pose(), &[]).unwrap();
    let v = [1.0, 2.0, 0.873];
    let failures = [Failure {
        leg: 0,
        joint: 0,
        mode: FailureMode::Velocity(5.0),
    }];
    let grouped = vec![(
        0,
        vec![JointFailure {
            joint: 0,
            velocity: 5.0,
        }],
    )];
    let r = robot
        .recover(&config, &v, &grouped, &RecoverOptions::default())
        .unwrap();
    let p = robot.platform(&config, &v, &failures, None).unwrap();
    let text = report::recover::table(&robot, &pose(), &v, &failures, None, &r, &p);
    assert!(text.starts_with(
        "paper-3prpr: pose p = (1.000, 0.500) m, phi = -30.000 deg, twist V = [1.000, 2.000, 0.873] (m/s, m/s, rad/s)\n"
    ));
    assert!(text.ends_with('\n'));
    let c = cells_of(&text);
    let row = |k: &str| c[k].iter().map(String::as_str).collect::<Vec<_>>();
    assert_eq!(row("joint"), ["d", "alpha", "l", "beta"]);
    assert_eq!(row("failed: q_dot_ch"), ["5.000", "-", "-", "-"]);
    // the paper's Table 1, case 1
    assert_eq!(row("V_f (eq. 4)"), ["5.086", "2.000", "0.873"]);
    assert_eq!(
        row("dq_corr (eq. 9/13)"),
        ["0.000", "0.707", "-3.305", "-0.707"]
    );
    assert_eq!(row("dV_r (eq. 11)"), ["0.000", "0.000", "0.000"]);
    assert!(text.contains("\nverdict: full recovery (rank J_f = 3; from dV_r = 0)\n"));
    assert!(text.contains("\nplatform (every leg together; failures: 1.d=vel:5)\n"));
    // one failed leg: no line of the worst verdict over several legs
    assert!(!text.contains("platform verdict:"));
}

#[test]
fn inspect_table_prints_every_leg_and_the_measures_of_its_report() {
    let robot = Robot::load("paper-3prpr").unwrap();
    let config = robot.inverse_kinematics(&pose(), &[]).unwrap();
    let p = robot.inspect_modes(&config, None, 1, &[]).unwrap();
    let text = report::inspect::table(&robot, &pose(), None, 1, &p, None);
    assert!(text.starts_with(
        "paper-3prpr: pose [1.000 m, 0.500 m, -30.000 deg], failure sets of up to 1 joint\n"
    ));
    for l in &p.legs {
        let head = format!("\nleg {} (PrPr): rank {} of 3", l.leg, l.rank);
        assert!(text.contains(&head), "{head}");
    }
    assert!(text.contains(&format!(
        "worst single failure: sigma_min = {}",
        cells::num(p.worst_single_failure_sigma_min)
    )));
}

#[test]
fn statics_table_prints_the_efforts_of_its_report() {
    let robot = Robot::load("paper-3rpr").unwrap();
    let pose = [0.0, 0.0, (-30f64).to_radians()];
    let config = robot.inverse_kinematics(&pose, &[]).unwrap();
    let w = [10.0, -5.0, 1.0];
    let r = robot
        .statics_set(&config, &w, None, &[], &Default::default())
        .unwrap();
    let text = report::statics::table(&robot, &pose, &w, &[], &r);
    let c = cells_of(&text);
    let efforts: Vec<String> = r.efforts.iter().map(|x| cells::num(*x)).collect();
    assert_eq!(c["efforts"], efforts);
    assert_eq!(c["W"], ["10.000", "-5.000", "1.000"]);
    assert!(text.ends_with("\nverdict: full (W held, dW = 0)\n"));
}
