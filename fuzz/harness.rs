// The fuzz harness, shared by the cargo-fuzz targets (`fuzz/fuzz_targets/*.rs`, nightly)
// and the stable corpus test (`crates/parafault/tests/fuzz_corpus.rs`, run by
// `cargo test`): the same inputs go through the same code on both toolchains.
//
// Each function must never panic, whatever the bytes: bad input is an `Err`, and what
// comes back `Ok` is checked for the invariants the CLI relies on (finite numbers, one-line
// error messages). A panic or a failed `assert!` is the bug the fuzzer looks for.

use parafault::failure::JointFailure;
use parafault::robot::{RecoverOptions, Robot};

/// Model files larger than this are not fuzzed further (the loader refuses them anyway).
const MAX_INPUT: usize = 64 * 1024;

/// The model parser alone: any text parses to a model or to a one-line error.
pub fn model_parse(data: &[u8]) {
    if data.len() > MAX_INPUT {
        return;
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parafault::model::parse(text, "fuzz.toml") {
        Ok(model) => {
            assert!(!model.legs().is_empty(), "a model without legs was accepted");
            assert!(model.dimension() == 3 || model.dimension() == 6);
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.is_empty(), "empty error message");
        }
    }
}

/// The pipeline of `recover`: parse -> inverse kinematics -> Jacobians -> measures ->
/// recovery. The input is a header line `x,y,phi[,...];v1,v2,..;LEG.JOINT` (pose in task
/// coordinates, m and rad; twist; the jammed joint, from 1), a newline, then the model's
/// TOML text.
pub fn pipeline(data: &[u8]) {
    if data.len() > MAX_INPUT {
        return;
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (header, body) = text.split_once('\n').unwrap_or((text, ""));
    let Ok(model) = parafault::model::parse(body, "fuzz.toml") else {
        return;
    };
    let robot = Robot::from_model(model);
    let mut parts = header.split(';');
    let pose = numbers(parts.next().unwrap_or(""));
    let twist = numbers(parts.next().unwrap_or(""));
    let fail = parts.next().unwrap_or("1.1");
    let pose = if pose.len() == robot.dimension() {
        pose
    } else {
        match robot.home_pose() {
            Some(p) => p,
            None => return,
        }
    };
    let Ok(config) = robot.inverse_kinematics(&pose, &[]) else {
        return;
    };
    for (i, q) in config.q.iter().enumerate() {
        assert!(q.iter().all(|x| x.is_finite()), "non-finite joint value");
        if let Ok(j) = robot.leg_jacobian(&config, i) {
            assert!(j.iter().all(|x| x.is_finite()), "non-finite Jacobian entry");
        }
    }
    let twist = if twist.len() == robot.dimension() {
        twist
    } else {
        vec![0.1; robot.dimension()]
    };
    if let Ok(report) = robot.inspect(&config, Some(&twist), 1) {
        let json = serde_json::to_string(&report);
        assert!(json.is_ok(), "inspection report does not serialise");
    }
    let (leg, joint) = fail.split_once('.').unwrap_or(("1", fail));
    let (Ok(leg), Ok(joint)) = (leg.trim().parse::<usize>(), joint.trim().parse::<usize>())
    else {
        return;
    };
    let (Some(leg), Some(joint)) = (leg.checked_sub(1), joint.checked_sub(1)) else {
        return;
    };
    let failures = vec![(leg, vec![JointFailure::jam(joint)])];
    match robot.recover(&config, &twist, &failures, &RecoverOptions::default()) {
        Ok(report) => {
            for l in &report.legs {
                assert!(
                    l.dv_r.iter().chain(&l.v_r).chain(&l.dq_corr).all(|x| x.is_finite()),
                    "non-finite recovery with a finite twist"
                );
            }
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
}

/// Comma-separated finite numbers; anything else gives an empty list.
fn numbers(text: &str) -> Vec<f64> {
    let v: Option<Vec<f64>> = text
        .split(',')
        .map(|t| t.trim().parse::<f64>().ok().filter(|x| x.is_finite() && x.abs() < 1e6))
        .collect();
    v.unwrap_or_default()
}
