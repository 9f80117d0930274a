//! Issue 10 at the command line: every failure mode in `recover`, `inspect --modes`,
//! `map --modes` and `simulate`, the platform section's keys and values (checked against
//! hand-derived facts: rank 2 for a freed 3-RPR actuator, 5 constraint rows of rank 3 for a
//! freed Fig. 2(c) actuator, V* satisfies every leg), the errors of the vocabulary, and
//! the singularity warnings of `check`.

mod common;

use assert_cmd::Command;
use common::{bad, json, nums};
use serde_json::Value;

fn cmd(args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("parafault").unwrap().args(args).assert()
}

fn recover(model: &str, fails: &[&str]) -> Value {
    let mut a = vec![
        "recover",
        model,
        "--pose",
        "0.3,-0.2,-30",
        "--twist",
        "1,2,0.873",
        "--json",
    ];
    for f in fails {
        a.push("--fail");
        a.push(f);
    }
    json(&a)
}

#[test]
fn recover_platform_section_has_the_keys_of_the_issue() {
    let d = recover("paper-3prpr", &["1.d=jam"]);
    // Existing per-leg keys stay at the top level (one failed leg).
    for k in ["leg", "v_perp", "dv_r", "verdict", "q_dot_r"] {
        assert!(d.get(k).is_some(), "missing {k}");
    }
    let p = &d["platform"];
    for k in [
        "verdict",
        "controlled",
        "constraint_rank",
        "uncontrolled_directions",
        "v",
        "dv",
        "recoverable",
        "legs",
    ] {
        assert!(p.get(k).is_some(), "missing platform.{k}");
    }
    // A jammed rail of the 3-PRPR is fully recovered (J_nf is the 3-RPR leg, rank 3).
    assert_eq!(p["verdict"], "full");
    assert_eq!(nums(&p["v"]), vec![1.0, 2.0, 0.873]);
    assert_eq!(p["legs"].as_array().unwrap().len(), 3);
    assert_eq!(p["legs"][0]["leg"], 1);
    assert_eq!(p["legs"][0]["q_dot"][0].as_f64().unwrap(), 0.0);
}

#[test]
fn recover_free_actuator_of_the_3rpr_leaves_one_uncontrolled_direction() {
    let d = recover("paper-3rpr", &["1.l=free"]);
    let p = &d["platform"];
    assert_eq!(p["verdict"], "uncontrolled");
    assert_eq!(p["controlled"], false);
    assert_eq!(p["constraint_rank"], 2);
    let dirs = p["uncontrolled_directions"].as_array().unwrap();
    assert_eq!(dirs.len(), 1);
    let u = nums(&dirs[0]);
    assert!((u.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    // No jam or vel failure: no per-leg table.
    assert_eq!(d["legs"].as_array().unwrap().len(), 0);
}

#[test]
fn recover_fig2c_free_actuators_keep_control_and_a_beta_jam_is_partial() {
    for f in ["1.alpha=free", "2.l=free", "3.alpha=free"] {
        let p = recover("paper-fig2c", &[f])["platform"].clone();
        assert_eq!(p["verdict"], "full", "{f}");
        assert_eq!(p["constraint_rows"], 5);
        assert_eq!(p["constraint_rank"], 3);
    }
    let d = recover("paper-fig2c", &["1.beta=jam"]);
    let p = &d["platform"];
    assert_eq!(p["verdict"], "partial");
    // V* = V - dV and the failed leg's commands give V* (beta held at 0).
    let (v, dv) = (nums(&p["v"]), nums(&p["dv"]));
    for (k, want) in [1.0, 2.0, 0.873].iter().enumerate() {
        assert!((v[k] + dv[k] - want).abs() < 1e-12);
    }
    let q = nums(&p["legs"][0]["q_dot"]);
    assert_eq!(q[2], 0.0);
    let j = &d["jacobian"];
    for r in 0..3 {
        let row = nums(&j[r]);
        let jq: f64 = row.iter().zip(&q).map(|(a, b)| a * b).sum();
        assert!((jq - v[r]).abs() < 1e-9, "row {r}: {jq} vs {}", v[r]);
    }
    // A heavy orientation weight keeps the angular error smaller.
    let w = json(&[
        "recover",
        "paper-fig2c",
        "--pose",
        "0.3,-0.2,-30",
        "--twist",
        "1,2,0.873",
        "--fail",
        "1.beta=jam",
        "--weights-task",
        "1,1,100",
        "--json",
    ]);
    let dvw = nums(&w["platform"]["dv"]);
    assert!(dvw[2].abs() < dv[2].abs());
}

#[test]
fn recover_broken_leg_of_fig2b_keeps_control_and_table_shows_the_section() {
    let p = recover("paper-fig2b", &["4.alpha=broken"])["platform"].clone();
    assert_eq!(p["verdict"], "full");
    assert_eq!(p["lost_legs"], serde_json::json!([4]));
    assert_eq!(p["legs"].as_array().unwrap().len(), 3);
    let out = cmd(&[
        "recover",
        "paper-fig2b",
        "--pose",
        "0.3,-0.2,-30",
        "--twist",
        "1,2,0.873",
        "--fail",
        "4.alpha=broken",
        "--fail",
        "1.d=0.5",
    ])
    .success()
    .get_output()
    .stdout
    .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("lost legs: 4"), "{text}");
    assert!(text.contains("platform-level verdict:"), "{text}");
}

#[test]
fn failure_vocabulary_errors_name_the_flag() {
    let base = [
        "recover",
        "paper-3rpr",
        "--pose",
        "0.3,-0.2,-30",
        "--twist",
        "1,2,0.873",
    ];
    fn with<'a>(base: &[&'a str], f: &'a str) -> Vec<&'a str> {
        let mut a = base.to_vec();
        a.push("--fail");
        a.push(f);
        a
    }
    bad(
        &with(&base, "1.l=loose"),
        "--fail: 'loose' is not a number or a failure mode",
    );
    bad(
        &with(&base, "1.beta=free"),
        "--fail: joint 'beta' of leg 1 is passive already",
    );
    bad(
        &with(&base, "1.l=scale:2"),
        "--fail: '1.l=scale:2': scale:K needs a commanded velocity",
    );
    let mut all = base.to_vec();
    for f in ["1.l=broken", "2.l=broken", "3.alpha=broken"] {
        all.push("--fail");
        all.push(f);
    }
    bad(&all, "--fail: the failures break all 3 legs");
    // The old JOINT=VEL keeps working.
    assert_eq!(
        recover("paper-3rpr", &["1.l=0.5"])["platform"]["verdict"],
        recover("paper-3rpr", &["1.l=vel:0.5"])["platform"]["verdict"]
    );
}

#[test]
fn inspect_modes_gives_platform_verdicts_and_tolerance_per_mode() {
    let d = json(&[
        "inspect",
        "paper-3prpr",
        "--pose",
        "1,0.5,-30",
        "--failures",
        "1",
        "--modes",
        "jam,free,broken",
        "--json",
    ]);
    let t = &d["tolerant"];
    // 2(a): every single jam is recoverable for every twist here, a freed actuator or a
    // lost leg leaves the platform uncontrolled (one constraint per leg, three legs).
    assert_eq!(t["jam"], true);
    assert_eq!(t["free"], false);
    assert_eq!(t["broken"], false);
    let leg1 = d["legs"][0]["failures"].as_array().unwrap();
    assert!(leg1.iter().any(|e| e["mode"] == "jam"));
    let rail = leg1
        .iter()
        .find(|e| e["mode"] == "free" && e["joints"] == serde_json::json!([1]))
        .unwrap();
    assert_eq!(rail["platform_verdict"], "uncontrolled");
    assert_eq!(rail["constraint_rank"], 2);
    let lost = d["leg_failures"].as_array().unwrap();
    assert_eq!(lost.len(), 3);
    assert!(lost.iter().all(|e| e["platform_verdict"] == "uncontrolled"));
    // Default: jam only, and the fig. 2(b) and 2(c) designs tolerate free and broken.
    for model in ["paper-fig2b", "paper-fig2c"] {
        let d = json(&[
            "inspect",
            model,
            "--pose",
            "0.3,-0.2,-30",
            "--modes",
            "free,broken",
            "--json",
        ]);
        assert_eq!(d["tolerant"]["free"], true, "{model}");
        assert_eq!(d["tolerant"]["broken"], true, "{model}");
    }
    let d = json(&["inspect", "paper-3rpr", "--pose", "0,0,-30", "--json"]);
    assert_eq!(
        d["tolerant"]
            .as_object()
            .unwrap()
            .keys()
            .collect::<Vec<_>>(),
        vec!["jam"]
    );
    bad(
        &[
            "inspect",
            "paper-3rpr",
            "--pose",
            "0,0,-30",
            "--modes",
            "jam,vel",
        ],
        "--modes: 'vel' is not a failure mode of the survey",
    );
}

#[test]
fn map_modes_columns_agree_with_inspect() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    cmd(&[
        "map",
        "paper-fig2c",
        "--x",
        "-0.5:0.5:3",
        "--y",
        "-0.4:0.4:2",
        "--phi",
        "-30",
        "--twist",
        "1,2,0.873",
        "--modes",
        "jam,free,broken",
        "--out",
        out.to_str().unwrap(),
    ])
    .success();
    let csv = std::fs::read_to_string(out.join("map.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "n_full_jam",
        "tolerant_jam",
        "n_full_free",
        "tolerant_free",
        "n_full_broken",
        "tolerant_broken",
    ] {
        assert!(header.contains(&c), "missing column {c}");
    }
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let pose = format!("{},{},-30", f[0], f[1]);
        let d = json(&[
            "inspect",
            "paper-fig2c",
            "--pose",
            &pose,
            "--twist",
            "1,2,0.873",
            "--failures",
            "1",
            "--modes",
            "jam,free,broken",
            "--json",
        ]);
        for m in ["jam", "free", "broken"] {
            assert_eq!(
                f[col(&format!("tolerant_{m}"))],
                d["tolerant"][m].as_bool().unwrap().to_string(),
                "{pose} {m}"
            );
        }
        // 2(c): every freed actuator and every lost leg full, every jam partial.
        assert_eq!(f[col("n_full_free")], "6");
        assert_eq!(f[col("n_full_broken")], "3");
        assert_eq!(f[col("n_full_jam")], "0");
    }
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["fraction_tolerant_free"], 1.0);
    assert_eq!(s["fraction_tolerant_jam"], 0.0);
    for m in ["jam", "free", "broken"] {
        assert!(out.join(format!("recoverable_{m}.png")).exists());
    }
}

#[test]
fn simulate_free_and_broken_events() {
    let dir = tempfile::tempdir().unwrap();
    // Fig. 2(b) losing leg 1 mid-way: the other three legs keep the platform on its path.
    let out = dir.path().join("b");
    cmd(&[
        "simulate",
        "paper-fig2b",
        "--path",
        "circle:0,0,0.25,-30",
        "--duration",
        "1",
        "--dt",
        "0.01",
        "--fail",
        "1.alpha=broken@0.5",
        "--out",
        out.to_str().unwrap(),
    ])
    .success();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["max_position_error"].as_f64().unwrap() < 1e-6, "{s}");
    assert!(s.get("warnings").is_none(), "{s}");
    // 3-RPR with a freed actuator: the platform becomes uncontrolled, and the run says so.
    let out = dir.path().join("f");
    let a = cmd(&[
        "simulate",
        "paper-3rpr",
        "--path",
        "circle:0,0,0.25,-30",
        "--duration",
        "1",
        "--dt",
        "0.01",
        "--fail",
        "2.l=free@0.5",
        "--out",
        out.to_str().unwrap(),
    ])
    .success();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("uncontrolled"), "{err}");
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let w = s["warnings"].as_array().unwrap();
    assert!(w
        .iter()
        .any(|x| x.as_str().unwrap().contains("uncontrolled")));
}

#[test]
fn check_warns_about_a_singular_home_pose() {
    let out = cmd(&["check", "paper-3prpr"])
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("warning: the home pose is an actuation singularity"),
        "{text}"
    );
    assert!(!text.contains("\nmodel OK\n"));
    let out = cmd(&["check", "paper-fig2b"])
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(!text.contains("warning"), "{text}");
    assert!(text.trim_end().ends_with("model OK"));
}

#[test]
fn simulate_weights_task_is_checked_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w");
    let base = [
        "simulate",
        "paper-fig2c",
        "--path",
        "circle:0,0,0.25,-30",
        "--duration",
        "1",
        "--dt",
        "0.02",
        "--fail",
        "1.beta=jam@0.5",
        "--out",
        out.to_str().unwrap(),
    ];
    let mut a = base.to_vec();
    a.extend(["--weights-task", "1,1,100"]);
    cmd(&a).success();
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["max_closure_error"].as_f64().unwrap() < 1e-6, "{s}");
    for w in ["1,1", "1,0,1"] {
        let mut a = base.to_vec();
        a.extend(["--weights-task", w]);
        bad(&a, "--weights-task");
    }
}
