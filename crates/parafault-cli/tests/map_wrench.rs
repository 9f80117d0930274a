//! `parafault map --wrench` (issue 14): the wrench columns equal `inspect --wrench` at
//! sampled poses, a model without effort bounds holds every wrench with no finite scale,
//! bad `--wrench` / `--wrench-fail` exits 2 with one line, shards with the wrench columns
//! merge into the single run, `--per-set` and `--format dataset` carry them.

mod common;

use std::path::Path;

use common::{bad, json, map_merge, parafault};
use serde_json::Value;

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `parafault map cable-4` on a 9 x 7 grid holding a 1 kg payload, with `extra`.
fn map_cable4(out: &Path, extra: &[&str]) -> std::process::Output {
    parafault()
        .args([
            "map",
            "cable-4",
            "--x",
            "-1:1:9",
            "--y",
            "-0.9:0.9:7",
            "--failures",
            "1",
            "--wrench",
            "0,9.81,0",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// The rows of map.csv as maps from column name to cell text.
fn rows(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = String::from_utf8(read(&dir.join("map.csv"))).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap()
}

#[test]
fn map_wrench_columns_equal_inspect_wrench_at_sampled_poses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = map_cable4(&out, &["--modes", "broken,jam"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "wrench_feasible.png",
        "tolerant_wrench_broken.png",
        "tolerant_wrench_jam.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let rows = rows(&out);
    assert_eq!(rows.len(), 63);
    let mut held = 0;
    for (p, r) in rows.iter().enumerate().step_by(4) {
        if r["reachable"] != "true" {
            assert_eq!(r["wrench_feasible"], "", "row {p}");
            continue;
        }
        let pose = format!("{},{},0", r["x"], r["y"]);
        let v = json(&[
            "inspect",
            "cable-4",
            "--pose",
            &pose,
            "--failures",
            "1",
            "--wrench",
            "0,9.81,0",
            "--json",
        ]);
        let s = &v["wrench_survey"];
        assert_eq!(r["wrench_feasible"], s["feasible"].to_string(), "row {p}");
        match s["scale"].as_f64() {
            Some(x) => assert_eq!(r["wrench_scale"].parse::<f64>().unwrap(), x, "row {p}"),
            None => assert_eq!(r["wrench_scale"], "", "row {p}"),
        }
        held += (r["wrench_feasible"] == "true") as usize;
        for mode in ["broken", "jam"] {
            let n = s["failures"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|f| f["mode"] == mode && f["feasible"] == true)
                .count();
            assert_eq!(
                r[&format!("n_full_wrench_{mode}")],
                n.to_string(),
                "row {p}"
            );
            assert_eq!(
                r[&format!("tolerant_wrench_{mode}")],
                s["tolerant"][mode].to_string(),
                "row {p}"
            );
        }
    }
    assert!(held > 0);
    // summary.json: the wrench, the counts and fractions over the reachable poses
    let s = summary(&out);
    assert_eq!(s["wrench"]["wrench"], serde_json::json!([0.0, 9.81, 0.0]));
    assert_eq!(s["wrench"]["singles"]["broken"], 4);
    assert_eq!(s["wrench"]["singles"]["jam"], 4);
    let feasible = rows
        .iter()
        .filter(|r| r["wrench_feasible"] == "true")
        .count();
    assert_eq!(s["wrench_feasible"], feasible);
    let reachable = s["reachable"].as_f64().unwrap();
    assert_eq!(
        s["wrench_feasible_fraction"].as_f64().unwrap(),
        feasible as f64 / reachable
    );
    let tol = rows
        .iter()
        .filter(|r| r["tolerant_wrench_jam"] == "true")
        .count();
    assert_eq!(s["tolerant_wrench_jam"], tol);
    assert_eq!(
        s["workspace"]["fraction_wrench_feasible"].as_f64().unwrap(),
        feasible as f64 / 63.0
    );
}

#[test]
fn map_wrench_fail_is_the_map_with_that_failure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = map_cable4(&out, &["--wrench-fail", "3.l=broken"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["wrench"]["failures"], serde_json::json!(["3.l=broken"]));
    for (p, r) in rows(&out).iter().enumerate().step_by(5) {
        if r["reachable"] != "true" {
            continue;
        }
        let pose = format!("{},{},0", r["x"], r["y"]);
        let v = json(&[
            "statics",
            "cable-4",
            "--pose",
            &pose,
            "--wrench",
            "0,9.81,0",
            "--fail",
            "3.l=broken",
            "--json",
        ]);
        assert_eq!(r["wrench_feasible"], v["feasible"].to_string(), "row {p}");
        match v["scale"].as_f64() {
            Some(x) => assert_eq!(r["wrench_scale"].parse::<f64>().unwrap(), x, "row {p}"),
            None => assert_eq!(r["wrench_scale"], "", "row {p}"),
        }
    }
}

#[test]
fn map_wrench_on_a_model_without_effort_bounds_is_feasible_everywhere_with_null_scale() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = parafault()
        .args([
            "map",
            "paper-fig2c",
            "--x",
            "-0.4:0.4:5",
            "--y",
            "-0.4:0.4:5",
            "--phi",
            "-30",
            "--wrench",
            "10,-5,1",
            "--modes",
            "free",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = rows(&out);
    let reachable: Vec<_> = rows.iter().filter(|r| r["reachable"] == "true").collect();
    assert!(!reachable.is_empty());
    for r in &reachable {
        assert_eq!(r["wrench_feasible"], "true");
        assert_eq!(r["wrench_scale"], "", "unbounded: no finite scale, null");
        assert_eq!(r["tolerant_wrench_free"], "true");
    }
    let s = summary(&out);
    assert_eq!(s["wrench_feasible_fraction"], 1.0);
    assert_eq!(s["fraction_tolerant_wrench_free"], 1.0);
}

#[test]
fn bad_map_wrench_exits_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = out.to_str().unwrap();
    let base = [
        "map", "cable-4", "--x", "-1:1:3", "--y", "-1:1:3", "--out", o,
    ];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    bad(&with(&["--wrench", "0,9.81"]), "--wrench");
    bad(&with(&["--wrench", "0,NaN,0"]), "--wrench");
    bad(&with(&["--wrench", "0,inf,0"]), "--wrench");
    bad(&with(&["--wrench", "0,x,0"]), "--wrench");
    bad(&with(&["--wrench-fail", "3.l=broken"]), "--wrench-fail");
    bad(
        &with(&[
            "--wrench",
            "0,1,0",
            "--wrench-fail",
            "3.l=broken",
            "--modes",
            "broken",
        ]),
        "--wrench-fail",
    );
    bad(
        &with(&["--wrench", "0,1,0", "--wrench-fail", "3.zz=broken"]),
        "--wrench-fail",
    );
    bad(
        &with(&["--wrench", "0,1,0", "--wrench-fail", "3.l=snap"]),
        "--wrench-fail",
    );
    bad(
        &with(&["--wrench", "0,1,0", "--wrench-fail", "3.alpha=free"]),
        "--wrench-fail",
    );
    bad(
        &[
            "map", "cable-8", "--x", "-1:1:3", "--y", "-1:1:3", "--wrench", "0,0,98.1", "--out", o,
        ],
        "--wrench",
    );
    assert!(!out.exists());
}

#[test]
fn map_wrench_shards_merged_equal_a_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = map_cable4(&whole, &["--modes", "broken"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut parts = Vec::new();
    for i in [2, 1, 3] {
        let p = dir.path().join(format!("part{i}"));
        let o = map_cable4(&p, &["--modes", "broken", "--shard", &format!("{i}/3")]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        parts.push(p);
    }
    let merged = dir.path().join("merged");
    let o = map_merge(&parts, &merged);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "map.csv",
        "map.parquet",
        "summary.json",
        "wrench_feasible.png",
        "tolerant_wrench_broken.png",
    ] {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }
    // a part without --wrench is not a part of the same map
    let plain = dir.path().join("plain");
    let o = parafault()
        .args([
            "map",
            "cable-4",
            "--x",
            "-1:1:9",
            "--y",
            "-0.9:0.9:7",
            "--failures",
            "1",
            "--modes",
            "broken",
            "--shard",
            "1/3",
            "--out",
        ])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = map_merge([&plain, &parts[0], &parts[2]], &dir.path().join("bad"));
    assert_eq!(o.status.code(), Some(2));
    // a damaged wrench cell is named
    let csv = parts[1].join("map.csv");
    let text = String::from_utf8(read(&csv)).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let col = lines[0]
        .split(',')
        .position(|c| c == "wrench_feasible")
        .unwrap();
    let k = lines
        .iter()
        .position(|l| l.split(',').nth(3) == Some("true"))
        .unwrap();
    let mut cells: Vec<&str> = lines[k].split(',').collect();
    cells[col] = "banana";
    lines[k] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let o = map_merge(&parts, &dir.path().join("bad2"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("wrench_feasible"), "{err}");
}

#[test]
fn map_wrench_with_per_set_works_and_keeps_the_sets() {
    let dir = tempfile::tempdir().unwrap();
    let (with, without) = (dir.path().join("w"), dir.path().join("n"));
    assert!(map_cable4(&with, &["--per-set"]).status.success());
    let o = parafault()
        .args([
            "map",
            "cable-4",
            "--x",
            "-1:1:9",
            "--y",
            "-0.9:0.9:7",
            "--failures",
            "1",
            "--per-set",
            "--out",
        ])
        .arg(&without)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(read(&with.join("sets.csv")) == read(&without.join("sets.csv")));
    // the rows without --wrench are the rows with it, less the two wrench cells
    let a = String::from_utf8(read(&with.join("map.csv"))).unwrap();
    let b = String::from_utf8(read(&without.join("map.csv"))).unwrap();
    for (la, lb) in a.lines().zip(b.lines()) {
        let cut: Vec<&str> = la.split(',').collect();
        assert_eq!(cut[..cut.len() - 2].join(","), lb);
    }
}

#[test]
fn map_wrench_dataset_parts_carry_the_columns_and_the_counts() {
    let dir = tempfile::tempdir().unwrap();
    let (files, data) = (dir.path().join("f"), dir.path().join("d"));
    assert!(map_cable4(&files, &["--modes", "broken"]).status.success());
    let o = map_cable4(
        &data,
        &["--modes", "broken", "--format", "dataset", "--parts", "3"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (summary(&files), summary(&data));
    for k in [
        "wrench",
        "wrench_feasible",
        "wrench_feasible_fraction",
        "tolerant_wrench_broken",
        "fraction_tolerant_wrench_broken",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
    assert_eq!(
        a["workspace"]["fraction_wrench_feasible"],
        b["workspace"]["fraction_wrench_feasible"]
    );
    // the parts hold the wrench columns of map.parquet: the same schema (the footer names)
    let part = read(&data.join("part-00002-of-00003.parquet"));
    for name in ["wrench_feasible", "wrench_scale", "n_full_wrench_broken"] {
        assert!(
            part.windows(name.len()).any(|w| w == name.as_bytes()),
            "{name}"
        );
    }
}

#[test]
fn map_wrench_on_an_nd_grid_writes_the_columns_but_no_heatmap() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = parafault()
        .args([
            "map",
            "cable-8",
            "--grid",
            "x=-0.5:0.5:3,y=0,z=1.4:1.6:3",
            "--failures",
            "1",
            "--wrench",
            "0,0,98.1,0,0,0",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = rows(&out);
    assert_eq!(rows.len(), 9);
    for r in &rows {
        assert!(r.contains_key("z") && r.contains_key("wrench_scale"));
        if r["reachable"] == "true" {
            let pose = format!("{},{},{},0,0,0", r["x"], r["y"], r["z"]);
            let v = json(&[
                "statics",
                "cable-8",
                "--pose",
                &pose,
                "--wrench",
                "0,0,98.1,0,0,0",
                "--json",
            ]);
            assert_eq!(r["wrench_feasible"], v["feasible"].to_string(), "{pose}");
        }
    }
    assert!(!out.join("wrench_feasible.png").exists());
    assert!(summary(&out)["wrench_feasible"].as_u64().is_some());
}

#[test]
fn map_wrench_dataset_shards_merged_equal_the_dataset_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut parts = Vec::new();
    for i in [2, 1] {
        let p = dir.path().join(format!("s{i}"));
        let o = map_cable4(
            &p,
            &[
                "--modes",
                "broken",
                "--format",
                "dataset",
                "--shard",
                &format!("{i}/2"),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        parts.push(p);
    }
    let merged = dir.path().join("merged");
    let o = map_merge(&parts, &merged);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = dir.path().join("whole");
    let o = map_cable4(
        &whole,
        &["--modes", "broken", "--format", "dataset", "--parts", "2"],
    );
    assert!(o.status.success());
    for f in [
        "part-00001-of-00002.parquet",
        "part-00002-of-00002.parquet",
        "summary.json",
    ] {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }
    assert!(summary(&merged)["wrench_feasible"].as_u64().unwrap() > 0);
}
