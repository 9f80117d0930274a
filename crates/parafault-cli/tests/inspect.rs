//! `parafault inspect`: JSON keys, values checked against identities and hand-worked
//! numbers (eq. 25 at the sec. 4.2 pose), singular legs, and bad input.

mod common;

use common::json as run;
use serde_json::Value;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn json_has_the_keys_of_the_issue() {
    let d = run(&[
        "inspect",
        "paper-3prpr",
        "--pose",
        "1,0.5,-30",
        "--twist",
        "1,2,0.873",
        "--json",
    ]);
    for k in [
        "legs",
        "manipulator",
        "worst_single_failure_sigma_min",
        "min_single_failure_relative_manipulability",
    ] {
        assert!(d.get(k).is_some(), "missing {k}");
    }
    let leg = &d["legs"][0];
    for k in [
        "q",
        "jacobian",
        "singular_values",
        "rank",
        "condition",
        "singular",
        "v_perp",
        "failures",
    ] {
        assert!(leg.get(k).is_some(), "missing legs[0].{k}");
    }
    let fail = &leg["failures"][0];
    for k in [
        "joints",
        "rank",
        "sigma_min",
        "relative_manipulability",
        "verdict",
        "v_perp_norm",
    ] {
        assert!(fail.get(k).is_some(), "missing failures[0].{k}");
    }
    for k in [
        "constraints",
        "singular_values",
        "rank",
        "controlled",
        "jacobian",
        "allows_twist",
    ] {
        assert!(d["manipulator"].get(k).is_some(), "missing manipulator.{k}");
    }
    // default K = 2 on 4-joint legs: 4 singles then 6 pairs, joints numbered from 1
    let fs = leg["failures"].as_array().unwrap();
    assert_eq!(fs.len(), 10);
    assert_eq!(fs[0]["joints"], serde_json::json!([1]));
    assert_eq!(fs[4]["joints"], serde_json::json!([1, 2]));
    assert_eq!(fs[9]["joints"], serde_json::json!([3, 4]));
    // mean r^2 over single failures of a 3 x 4 leg of full rank = (4 - 3) / 4
    let mean: f64 = fs[..4]
        .iter()
        .map(|m| f(&m["relative_manipulability"]).powi(2))
        .sum::<f64>()
        / 4.0;
    assert!((mean - 0.25).abs() < 1e-9, "{mean}");
    // worst single failure is the minimum over all legs' singles
    let min = d["legs"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|l| {
            l["failures"].as_array().unwrap()[..4]
                .iter()
                .map(|m| f(&m["sigma_min"]))
                .collect::<Vec<_>>()
        })
        .fold(f64::INFINITY, f64::min);
    assert_eq!(f(&d["worst_single_failure_sigma_min"]), min);
    assert_eq!(d["manipulator"]["controlled"], Value::Bool(true));
    assert_eq!(d["manipulator"]["jacobian"], Value::Null); // redundant legs
    assert_eq!(d["manipulator"]["allows_twist"], Value::Bool(true));
}

#[test]
fn sec_4_2_pose_leg_1_singular_values_of_eq_25() {
    // J1 = [[1,0,1,0],[0,2,0,0.25],[0,1,0,1]]: J J^T = [[2,0,0],[0,4.0625,2.25],[0,2.25,2]]
    let d = run(&[
        "inspect",
        "paper-3prpr",
        "--pose",
        "0,-1.5,-30",
        "--failures",
        "1",
        "--json",
    ]);
    let sv: Vec<f64> = d["legs"][0]["singular_values"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    // eigenvalues of [[4.0625, 2.25], [2.25, 2]] and 2
    let (a, b, c) = (4.0625f64, 2.25f64, 2.0f64);
    let m = 0.5 * (a + c);
    let r = (0.25 * (a - c).powi(2) + b * b).sqrt();
    let mut want = [(m + r).sqrt(), 2f64.sqrt(), (m - r).sqrt()];
    want.sort_by(|x, y| y.total_cmp(x));
    for (g, w) in sv.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{sv:?} vs {want:?}");
    }
    // d jammed: l is collinear with d, rank stays 3
    assert_eq!(d["legs"][0]["failures"][0]["rank"], 3);
}

#[test]
fn rpr_has_the_jacobian_of_eq_1_and_without_twist_nulls() {
    let d = run(&[
        "inspect",
        "paper-3rpr",
        "--pose",
        "0.1,-0.2,10",
        "--failures",
        "0",
        "--json",
    ]);
    let j = d["manipulator"]["jacobian"].as_array().unwrap();
    assert_eq!(j.len(), 3);
    // eq. 19: each row's first two entries are a unit direction (cos alpha_i, sin alpha_i)
    for row in j {
        let n = f(&row[0]).hypot(f(&row[1]));
        assert!((n - 1.0).abs() < 1e-9, "{row:?}");
    }
    assert_eq!(d["legs"][0]["v_perp"], Value::Null);
    assert_eq!(d["manipulator"]["allows_twist"], Value::Null);
    assert!(d["legs"][0]["failures"].as_array().unwrap().is_empty());
    assert_eq!(d["worst_single_failure_sigma_min"], Value::Null);
}

#[test]
fn table_output_names_the_measures() {
    let out = common::parafault()
        .args(["inspect", "3rrr", "--pose", "0,0,0", "--twist", "0.1,0,0"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let s = String::from_utf8(out).unwrap();
    assert!(
        s.contains("sigma_min") && s.contains("worst single failure"),
        "{s}"
    );
    assert!(s.contains("the active joints control the platform"), "{s}");
}

#[test]
fn bad_input_exits_2_naming_the_flag() {
    for (args, flag) in [
        (vec!["inspect", "paper-3prpr", "--pose", "1,0.5"], "--pose"),
        (
            vec![
                "inspect",
                "paper-3prpr",
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,x,0",
            ],
            "--twist",
        ),
        (
            vec![
                "inspect",
                "paper-3prpr",
                "--pose",
                "1,0.5,-30",
                "--failures",
                "9",
            ],
            "--failures",
        ),
        (vec!["inspect", "3rrr", "--pose", "40,0,0"], "--pose"),
    ] {
        let a = common::parafault().args(&args).assert().code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(err.contains(flag), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
