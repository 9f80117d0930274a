//! `parafault recover` and `check` on spatial models: six-component poses and twists,
//! the planar JSON keys with six-component twists, bad input, and the paper's 3-PRPR
//! written as a spatial model giving the planar answers.

mod common;

use common::{bad, nums as floats, parafault};
use parafault::model::AnyManipulator;
use parafault::nalgebra::SVector;
use serde_json::Value;

fn models(file: &str) -> String {
    format!("{}/../../models/{file}", env!("CARGO_MANIFEST_DIR"))
}

fn json(args: &[&str]) -> Value {
    common::json(&[args, &["--json"]].concat())
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{what}: {a:?} vs {b:?}");
    }
}

const PLANAR_KEYS: [&str; 16] = [
    "leg",
    "q",
    "jacobian",
    "q_dot",
    "q_dot_f",
    "v_f",
    "dv_f",
    "v_perp",
    "verdict",
    "recoverable",
    "dq_corr",
    "q_dot_r",
    "v_r",
    "dv_r",
    "dv_f_held",
    "rank_f",
];

const POSE: &str = "0.05,0.02,1.05,4,-3,6";
const TWIST: &str = "0.1,0,0.05,0,0,0.2";

#[test]
fn stewart_json_has_the_planar_keys_with_six_components() {
    let o = json(&[
        "recover",
        "stewart-6ups",
        "--pose",
        POSE,
        "--twist",
        TWIST,
        "--leg",
        "1",
        "--fail",
        "l=jam",
    ]);
    for k in PLANAR_KEYS {
        assert!(o.get(k).is_some(), "missing key {k}");
    }
    assert_eq!(o["leg"], 1);
    assert_eq!(o["verdict"], "partial");
    assert_eq!(o["rank_f"], 5);
    for k in ["v_f", "dv_f", "v_perp", "v_r", "dv_r", "dv_f_held"] {
        assert_eq!(floats(&o[k]).len(), 6, "{k}");
    }
    assert_eq!(o["recoverable"].as_array().unwrap().len(), 6);
    let jac: Vec<Vec<f64>> = o["jacobian"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    assert_eq!(jac.len(), 6);
    assert!(jac.iter().all(|r| r.len() == 6));
    // The keys keep their meaning: V_r = V - dV_r, V_f = J q_dot_f, dq_corr zero at l,
    // and for a jam dV_r = V_perp.
    let v = [0.1, 0.0, 0.05, 0.0, 0.0, 0.2];
    let v_r = floats(&o["v_r"]);
    let dv_r = floats(&o["dv_r"]);
    let want: Vec<f64> = v.iter().zip(&dv_r).map(|(a, b)| a - b).collect();
    close(&v_r, &want, 1e-12, "V_r = V - dV_r");
    let q_dot_f = floats(&o["q_dot_f"]);
    let jq: Vec<f64> = jac
        .iter()
        .map(|r| r.iter().zip(&q_dot_f).map(|(a, b)| a * b).sum())
        .collect();
    close(&jq, &floats(&o["v_f"]), 1e-12, "V_f = J q_dot_f");
    assert_eq!(floats(&o["dq_corr"])[2], 0.0);
    close(
        &dv_r,
        &floats(&o["v_perp"]),
        1e-12,
        "dV_r = V_perp for a jam",
    );
    // q is the library's inverse kinematics at the pose given in degrees.
    let model = parafault::model::load("stewart-6ups").unwrap();
    let AnyManipulator::Spatial(r) = &model.manipulator else {
        unreachable!()
    };
    let c = SVector::<f64, 6>::new(
        0.05,
        0.02,
        1.05,
        4f64.to_radians(),
        -3f64.to_radians(),
        6f64.to_radians(),
    );
    let cfg = r.inverse_kinematics(&r.pose(&c), &[], None).unwrap();
    close(&floats(&o["q"]), cfg.q[0].as_slice(), 1e-12, "q");
    // The U/S joint-parameter singularity, apart from the leg's.
    let g = &o["joint_parameter_singularity"];
    let groups = g["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 2);
    assert_eq!(groups[1]["joints"], serde_json::json!(["s1", "s2", "s3"]));
    assert!(groups[1]["measure"].as_f64().unwrap() > 0.5);
    assert_eq!(groups[1]["singular"], false);
    assert!(g["leg_sigma_min"].as_f64().unwrap() > 0.1);
}

#[test]
fn redundant_6pups_recovers_single_jams_by_name() {
    for joint in ["r", "u1", "u2", "l", "s1", "s2", "s3"] {
        let o = json(&[
            "recover",
            "redundant-6pups",
            "--pose",
            POSE,
            "--twist",
            TWIST,
            "--leg",
            "4",
            "--fail",
            &format!("{joint}=jam"),
        ]);
        assert_eq!(o["verdict"], "full", "jam of {joint}");
        assert!(floats(&o["dv_r"]).iter().all(|x| x.abs() < 1e-9));
    }
    // Several legs at once, and a rail held elsewhere.
    let o = json(&[
        "recover",
        "redundant-6pups",
        "--pose",
        POSE,
        "--twist",
        TWIST,
        "--joint",
        "2.r=0.1",
        "--fail",
        "1.l=jam",
        "--fail",
        "2.s2=0.3",
    ]);
    assert_eq!(o["verdict"], "full");
    let legs = o["legs"].as_array().unwrap();
    assert_eq!(legs.len(), 2);
    assert_eq!(floats(&legs[1]["q"])[0], 0.1);
}

#[test]
fn spatial_text_table() {
    let out = parafault()
        .args([
            "recover",
            "redundant-6pups",
            "--pose",
            POSE,
            "--twist",
            TWIST,
            "--leg",
            "1",
            "--fail",
            "l=jam",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    for want in [
        "roll/pitch/yaw = (4.000, -3.000, 6.000) deg",
        "leg 1 (PrrPrrr)",
        "rows vx, vy, vz, wx, wy, wz",
        "joint-parameter singularity",
        "u1/u2 1.000",
        "verdict: full recovery (rank J_f = 6",
    ] {
        assert!(s.contains(want), "missing '{want}' in\n{s}");
    }
}

#[test]
fn spatial_bad_input_exits_2_naming_the_flag() {
    let base = ["recover", "stewart-6ups"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        base.iter().chain(extra).copied().collect()
    };
    bad(
        &with(&["--pose", "0,0,1", "--twist", TWIST, "--fail", "1.l=jam"]),
        "--pose: expected 6",
    );
    bad(
        &with(&["--pose", POSE, "--twist", "1,2,3", "--fail", "1.l=jam"]),
        "--twist: expected 6",
    );
    bad(
        &with(&["--pose", POSE, "--twist", TWIST, "--fail", "1.s4=jam"]),
        "no joint 's4'",
    );
    bad(
        &with(&[
            "--pose",
            "0,0,5,0,0,0",
            "--twist",
            TWIST,
            "--fail",
            "1.l=jam",
        ]),
        "--pose",
    );
    bad(
        &with(&[
            "--pose", POSE, "--twist", TWIST, "--joint", "1.l=1", "--fail", "1.l=jam",
        ]),
        "--joint",
    );
}

#[test]
fn check_reports_spatial_models_and_their_singularities() {
    let out = parafault()
        .args(["check", "stewart-6ups"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    for want in [
        "spatial manipulator, task dimension 6, 6 legs",
        "u1/u2 1.000, s1/s2/s3 1.000",
        "model OK",
    ] {
        assert!(s.contains(want), "missing '{want}' in\n{s}");
    }
    let out = parafault().arg("models").output().unwrap();
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("stewart-6ups") && s.contains("redundant-6pups"));
}

#[test]
fn u_joint_in_a_planar_file_is_bad_input_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "name = \"p\"\ndimension = 3\n[[legs]]\nbase = [0.0, 0.0]\nplatform = [0.0, 0.0]\njoints = [{ type = \"U\" }]\n",
    )
    .unwrap();
    bad(&["check", path.to_str().unwrap()], "legs[1].joints[1].type");
}

#[test]
fn the_3prpr_in_space_gives_the_planar_answers() {
    let cases: [(&str, &str, &[&str]); 4] = [
        ("1,0.5,-30", "1,2,0.873", &["d=5"]),
        ("1,0.5,-30", "1,2,0.873", &["alpha=0", "beta=0"]),
        ("1,0.5,-30", "1,0,0.873", &["l=0"]),
        ("1,0.5,-30", "1,0,0.873", &["d=0.4", "alpha=0"]),
    ];
    let in_space = models("paper-3prpr-in-space.toml");
    for (pose, twist, fails) in cases {
        let p: Vec<&str> = pose.split(',').collect();
        let t: Vec<&str> = twist.split(',').collect();
        let pose6 = format!("{},{},0,0,0,{}", p[0], p[1], p[2]);
        let twist6 = format!("{},{},0,0,0,{}", t[0], t[1], t[2]);
        let mut a3 = vec![
            "recover",
            "paper-3prpr",
            "--pose",
            pose,
            "--twist",
            twist,
            "--leg",
            "1",
        ];
        let mut a6 = vec![
            "recover", &in_space, "--pose", &pose6, "--twist", &twist6, "--leg", "1",
        ];
        for f in fails {
            a3.extend(["--fail", f]);
            a6.extend(["--fail", f]);
        }
        let o3 = json(&a3);
        let o6 = json(&a6);
        assert!(o6.get("joint_parameter_singularity").is_none());
        assert_eq!(o3["verdict"], o6["verdict"], "{fails:?}");
        assert_eq!(o3["rank_f"], o6["rank_f"]);
        for k in ["q", "q_dot", "q_dot_f", "dq_corr", "q_dot_r"] {
            close(&floats(&o3[k]), &floats(&o6[k]), 1e-9, k);
        }
        for k in ["v_f", "dv_f", "v_perp", "v_r", "dv_r", "dv_f_held"] {
            let a = floats(&o3[k]);
            let b = floats(&o6[k]);
            close(&[a[0], a[1], 0.0, 0.0, 0.0, a[2]], &b, 1e-9, k);
        }
    }
}

#[test]
fn spatial_recover_with_joint_limits() {
    let o = json(&[
        "recover",
        "redundant-6pups",
        "--pose",
        POSE,
        "--twist",
        TWIST,
        "--leg",
        "1",
        "--fail",
        "l=jam",
        "--limit",
        "r=0.05",
    ]);
    let lim = &o["limited"];
    for m in ["paper", "optimal"] {
        let q = floats(&lim[m]["q_dot"]);
        assert_eq!(q.len(), 7, "{m}");
        assert!(q[0].abs() <= 0.05 + 1e-9, "{m}: rail {}", q[0]);
        assert_eq!(q[3], 0.0, "{m}: the jammed l");
        assert_eq!(floats(&lim[m]["v"]).len(), 6);
        assert_eq!(floats(&lim[m]["dv"]).len(), 6);
    }
    assert_eq!(lim["paper"]["saturated"], serde_json::json!([1]));
    assert_eq!(lim["paper"]["method"], "paper-iteration");
}

#[test]
fn spatial_inspect_json() {
    let out = parafault()
        .args([
            "inspect",
            "stewart-6ups",
            "--pose",
            POSE,
            "--twist",
            TWIST,
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let o: Value = serde_json::from_slice(&out.stdout).unwrap();
    let legs = o["legs"].as_array().unwrap();
    assert_eq!(legs.len(), 6);
    for l in legs {
        assert_eq!(floats(&l["singular_values"]).len(), 6);
        assert_eq!(l["rank"], 6);
        assert_eq!(floats(&l["v_perp"]).len(), 6);
        let g = &l["joint_parameter_singularity"]["groups"];
        assert_eq!(g.as_array().unwrap().len(), 2);
    }
    // Eq. 1 for the 6-UPS: 6 x 6, controlled.
    let m = &o["manipulator"];
    assert_eq!(m["controlled"], true);
    assert_eq!(m["jacobian"].as_array().unwrap().len(), 6);
    // Without redundancy one failed joint leaves rank 5: sigma_min 0.
    assert_eq!(o["worst_single_failure_sigma_min"].as_f64(), Some(0.0));
    // With the rails every single failure keeps rank 6.
    let out = parafault()
        .args(["inspect", "redundant-6pups", "--pose", POSE, "--json"])
        .output()
        .unwrap();
    let o: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(o["worst_single_failure_sigma_min"].as_f64().unwrap() > 0.08);
}
