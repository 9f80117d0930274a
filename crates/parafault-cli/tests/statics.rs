//! `parafault statics` (issue 14): the JSON contract, identities on its numbers
//! (the wrench map maps the efforts onto the wrench held, bounds respected), the table,
//! and bad input with exit code 2.

mod common;

use common::{bad, json as run, nums};

/// Fig. 2(c), built in since issue 10.
const FIG2C: &str = "paper-fig2c";

#[test]
fn json_has_the_keys_of_the_issue_and_consistent_numbers() {
    let d = run(&[
        "statics", FIG2C, "--pose", "0,0,-30", "--wrench", "10,-5,1", "--fail", "1.l=free",
        "--json",
    ]);
    for k in [
        "verdict",
        "feasible",
        "efforts",
        "wrench",
        "dwrench",
        "recoverable",
        "scale",
        "wrench_map",
    ] {
        assert!(d.get(k).is_some(), "missing {k}");
    }
    assert_eq!(d["verdict"], "full");
    assert_eq!(d["feasible"], true);
    assert!(d["scale"].is_null());
    let e = nums(&d["efforts"]);
    assert_eq!(e.len(), 6);
    assert!(e[1].abs() < 1e-9, "the freed actuator carries nothing");
    let h: Vec<Vec<f64>> = d["wrench_map"]
        .as_array()
        .unwrap()
        .iter()
        .map(nums)
        .collect();
    assert_eq!(h.len(), 3);
    let w = nums(&d["wrench"]);
    for (r, hr) in h.iter().enumerate() {
        let he: f64 = hr.iter().zip(&e).map(|(a, b)| a * b).sum();
        assert!((he - w[r]).abs() < 1e-9, "H e = W held, row {r}");
    }
    for (x, y) in w.iter().zip([10.0, -5.0, 1.0]) {
        assert!((x - y).abs() < 1e-9, "held {x}, required {y}");
    }
    assert!(nums(&d["dwrench"]).iter().all(|x| x.abs() < 1e-9));
}

#[test]
fn effort_limits_give_a_scale_and_bounded_efforts() {
    let d = run(&[
        "statics",
        "paper-3rpr",
        "--pose",
        "0,0,-30",
        "--wrench",
        "10,-5,1",
        "--effort-limit",
        "1.l=2",
        "--effort-limit",
        "2.l=-3:3",
        "--effort-limit",
        "3.l=3",
        "--json",
    ]);
    assert_eq!(d["verdict"], "full");
    assert_eq!(d["feasible"], false);
    let s = d["scale"].as_f64().unwrap();
    assert!(s > 0.0 && s < 1.0, "{s}");
    let e = nums(&d["efforts"]);
    let lims = [2.0, 3.0, 3.0];
    for (x, l) in e.iter().zip(lims) {
        assert!(x.abs() <= l * (1.0 + 1e-6), "{x} beyond {l}");
    }
    assert!(!d["at_limits"].as_array().unwrap().is_empty());
    let w = nums(&d["wrench"]);
    for (x, y) in w.iter().zip([10.0, -5.0, 1.0]) {
        assert!((x - s * y).abs() < 1e-6 * 10.0);
    }
}

#[test]
fn failures_of_every_mode() {
    // Fig. 1: a freed actuator loses part of W; a jam keeps all of it.
    let d = run(&[
        "statics",
        "paper-3rpr",
        "--pose",
        "0,0,-30",
        "--wrench",
        "10,-5,1",
        "--fail",
        "2.l=free",
        "--json",
    ]);
    assert_eq!(d["verdict"], "partial");
    assert!(d["recoverable"]
        .as_array()
        .unwrap()
        .iter()
        .any(|b| b == false));
    let d = run(&[
        "statics",
        "paper-3rpr",
        "--pose",
        "0,0,-30",
        "--wrench",
        "10,-5,1",
        "--fail",
        "2.l=jam",
        "--json",
    ]);
    assert_eq!(d["verdict"], "full");
    let d = run(&[
        "statics",
        FIG2C,
        "--pose",
        "0,0,-30",
        "--wrench",
        "10,-5,1",
        "--fail",
        "3.alpha=broken",
        "--json",
    ]);
    assert_eq!(d["verdict"], "full");
    assert_eq!(d["constraint_rows"], 4);
    let d = run(&[
        "statics",
        "paper-3rpr",
        "--pose",
        "0,0,-30",
        "--wrench",
        "10,-5,1",
        "--fail",
        "1.l=effort:2.5",
        "--json",
    ]);
    assert!((nums(&d["efforts"])[0] - 2.5).abs() < 1e-9);
}

#[test]
fn table_is_laid_out_like_recover() {
    let out = common::parafault()
        .args([
            "statics", FIG2C, "--pose", "0,0,-30", "--wrench", "10,-5,1", "--fail", "1.l=free",
        ])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let t = String::from_utf8(out).unwrap();
    for needle in [
        "actuator efforts",
        "dtau_corr (eq. 9 dual)",
        "wrench map H = -J^T",
        "dW_f (eq. 5 dual)",
        "W held",
        "internal-force space: dimension 2",
        "verdict: full",
    ] {
        assert!(t.contains(needle), "missing {needle}:\n{t}");
    }
}

#[test]
fn bad_input_exits_2_naming_the_flag() {
    let base = ["statics", "paper-3rpr", "--pose", "0,0,-30"];
    let with = |extra: &[&'static str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    bad(&with(&["--wrench", "1,2"]), "--wrench");
    bad(&with(&["--wrench", "1,2,x"]), "--wrench");
    bad(
        &with(&["--wrench", "1,2,3", "--fail", "1.l=vel:2"]),
        "--fail",
    );
    bad(
        &with(&["--wrench", "1,2,3", "--fail", "1.alpha=free"]),
        "passive",
    );
    bad(
        &with(&["--wrench", "1,2,3", "--fail", "9.l=free"]),
        "--fail",
    );
    bad(
        &with(&[
            "--wrench", "1,2,3", "--fail", "1.l=jam", "--fail", "1.l=free",
        ]),
        "twice",
    );
    bad(
        &with(&["--wrench", "1,2,3", "--effort-limit", "1.l=3:1"]),
        "--effort-limit",
    );
    bad(
        &with(&["--wrench", "1,2,3", "--effort-limit", "1.beta=3"]),
        "passive",
    );
    bad(
        &with(&["--wrench", "1,2,3", "--weights", "1,2"]),
        "--weights",
    );
    bad(
        &with(&["--wrench", "1,2,3", "--weights", "1,0,2"]),
        "--weights",
    );
}

#[test]
fn inspect_wrench_adds_the_single_failure_survey() {
    let base = [
        "inspect",
        FIG2C,
        "--pose",
        "0.3,-0.2,-30",
        "--failures",
        "1",
        "--wrench",
        "3,-2,0.5",
    ];
    let v = run(&[&base[..], &["--json"]].concat());
    let s = &v["wrench_survey"];
    assert_eq!(nums(&s["wrench"]), [3.0, -2.0, 0.5]);
    let entries = s["failures"].as_array().unwrap();
    let of = |m: &str| entries.iter().filter(|e| e["mode"] == m).count();
    assert_eq!((of("free"), of("jam"), of("broken")), (6, 6, 3));
    // each entry is the `statics` of that single failure
    for e in entries {
        let flag = format!(
            "{}.{}={}",
            e["leg"].as_u64().unwrap(),
            e["joint"].as_str().unwrap(),
            e["mode"].as_str().unwrap()
        );
        let r = run(&[
            "statics",
            FIG2C,
            "--pose",
            "0.3,-0.2,-30",
            "--wrench",
            "3,-2,0.5",
            "--fail",
            &flag,
            "--json",
        ]);
        for k in ["verdict", "feasible", "scale", "capacity_margin"] {
            assert_eq!(e[k], r[k], "{flag}: {k}");
        }
        if e["mode"] == "free" {
            assert_eq!(e["verdict"], "full", "{flag}");
        }
    }
    for m in ["free", "jam", "broken"] {
        let all = entries
            .iter()
            .filter(|e| e["mode"] == m)
            .all(|e| e["feasible"] == true);
        assert_eq!(s["tolerant"][m], all, "{m}");
    }
    // without --wrench the key is absent; the table gains the section
    let plain = run(&[
        "inspect",
        FIG2C,
        "--pose",
        "0.3,-0.2,-30",
        "--failures",
        "1",
        "--json",
    ]);
    assert!(plain.get("wrench_survey").is_none());
    let out = common::parafault().args(base).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("W held after every single failure"), "{text}");
    bad(&[&base[..6], &["--wrench", "1,2"]].concat(), "--wrench");
}

#[test]
fn bad_wrench_box_exits_2_naming_the_flag() {
    let base = [
        "statics", "cable-4", "--pose", "0,0,0", "--wrench", "0,9.81,0",
    ];
    for b in ["2,-2,0.2", "2,NaN,0.2", "2,2", "2,2,x"] {
        bad(&[&base[..], &["--wrench-box", b]].concat(), "--wrench-box");
        bad(
            &[
                "inspect",
                "cable-4",
                "--pose",
                "0,0,0",
                "--wrench",
                "0,9.81,0",
                "--wrench-box",
                b,
            ],
            "--wrench-box",
        );
    }
}

/// `map --wrench W --wrench-box B`: the `wrench_feasible` column is `statics --wrench W
/// --wrench-box B`'s `wrench_set.feasible` at the map's poses, and `wrench_scale` its
/// `box_scale`.
#[test]
fn map_wrench_box_column_equals_statics() {
    let dir = std::env::temp_dir().join(format!("pf-wbox-{}", std::process::id()));
    let out = dir.to_str().unwrap().to_string();
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_parafault"))
        .args([
            "map",
            "cable-4",
            "--x",
            "-0.8:0.8:5",
            "--y",
            "-0.8:0.8:5",
            "--failures",
            "1",
            "--wrench",
            "0,9.81,0",
            "--wrench-box",
            "4,4,0.4",
            "--out",
            &out,
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("map.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (cx, cy, cf, cs) = (
        col("x"),
        col("y"),
        col("wrench_feasible"),
        col("wrench_scale"),
    );
    let (mut yes, mut no) = (0, 0);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f[cf].is_empty() {
            continue;
        }
        let pose = format!("{},{},0", f[cx], f[cy]);
        let r = run(&[
            "statics",
            "cable-4",
            "--pose",
            &pose,
            "--wrench",
            "0,9.81,0",
            "--wrench-box",
            "4,4,0.4",
            "--json",
        ]);
        let ws = &r["wrench_set"];
        let feasible = ws["feasible"].as_bool().unwrap();
        assert_eq!(
            f[cf] == "true" || f[cf] == "1",
            feasible,
            "pose {pose}: {line}"
        );
        match ws["box_scale"].as_f64() {
            Some(s) => {
                let m: f64 = f[cs].parse().unwrap();
                assert!(
                    (m - s).abs() <= 1e-6 * s.max(1.0),
                    "pose {pose}: {m} vs {s}"
                );
            }
            None => assert!(f[cs].is_empty(), "pose {pose}: {line}"),
        }
        if feasible {
            yes += 1;
        } else {
            no += 1;
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        yes > 0 && no > 0,
        "held {yes}, not held {no}: both must occur"
    );
}
