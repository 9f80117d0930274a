//! `parafault map` and `map-merge`: the files, shards merged equal a single
//! run, the map rows equal the library's per-pose results, bad input exits 2, an
//! interrupted run leaves no half-written output.

use std::path::Path;
use std::process::Command;

use assert_cmd::prelude::*;

fn bin() -> Command {
    Command::cargo_bin("parafault").unwrap()
}

fn map(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut c = bin();
    c.args([
        "map",
        "paper-3prpr",
        "--x",
        "-1.5:1.5:23",
        "--y",
        "-1.2:1.2:17",
        "--phi",
        "-30",
        "--twist",
        "1,2,0.873",
        "--out",
    ])
    .arg(out)
    .args(extra);
    c.output().unwrap()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn map_writes_every_file_and_rows_in_grid_order() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w1");
    let o = map(&out, &["--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "map.csv",
        "map.parquet",
        "summary.json",
        "sigma_min.png",
        "recoverable.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = String::from_utf8(read(&out.join("map.csv"))).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "x,y,phi,reachable,worst_sigma_min,min_relative_manipulability,n_full,single_fault_tolerant");
    assert_eq!(lines.len(), 1 + 23 * 17);
    // x fastest: the second row is the second x at the first y.
    let r1: Vec<&str> = lines[2].split(',').collect();
    assert_eq!(r1[0].parse::<f64>().unwrap(), 3.0 / 22.0 - 1.5);
    assert_eq!(r1[1].parse::<f64>().unwrap(), -1.2);
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    let pq = read(&out.join("map.parquet"));
    assert_eq!(&pq[..4], b"PAR1");
    assert_eq!(&pq[pq.len() - 4..], b"PAR1");
    let s: serde_json::Value = serde_json::from_slice(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(s["poses"], 23 * 17);
    assert_eq!(s["sets_per_pose"], 30);
    let frac = s["fraction_single_fault_tolerant"].as_f64().unwrap();
    let sft = lines[1..].iter().filter(|l| l.ends_with(",true")).count() as f64;
    let reach = lines[1..].iter().filter(|l| l.contains(",true,")).count() as f64;
    assert!(reach > 0.0);
    assert!((frac - sft / reach).abs() < 1e-12);
    let n: u64 = s["distributions"]["n_full"]["counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .sum();
    assert_eq!(n as f64, reach);
}

#[test]
fn one_thread_and_two_threads_write_identical_files() {
    // 190 x 180 poses: more than one batch of the two-thread run (2 x 16,384 poses) and
    // many chunks of 512, so the order of the chunks' CSV text is exercised.
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, threads: &str| {
        let out = dir.path().join(name);
        let o = bin()
            .args([
                "map",
                "paper-3prpr",
                "--x",
                "-1.5:1.5:190",
                "--y",
                "-1.2:1.2:180",
            ])
            .args([
                "--phi",
                "-30",
                "--twist",
                "1,2,0.873",
                "--threads",
                threads,
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (one, two) = (run("t1", "1"), run("t2", "2"));
    let csv = read(&one.join("map.csv"));
    assert_eq!(csv.iter().filter(|&&b| b == b'\n').count(), 1 + 190 * 180);
    for f in [
        "map.csv",
        "map.parquet",
        "summary.json",
        "sigma_min.png",
        "recoverable.png",
    ] {
        assert!(read(&one.join(f)) == read(&two.join(f)), "{f} differs");
    }
}

#[test]
fn shards_merged_equal_a_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    assert!(map(&whole, &["--threads", "1"]).status.success());
    let mut parts = Vec::new();
    for i in [3, 1, 2] {
        let p = dir.path().join(format!("part{i}"));
        let o = map(&p, &["--shard", &format!("{i}/3"), "--threads", "2"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        parts.push(p);
    }
    let merged = dir.path().join("merged");
    let o = bin()
        .arg("map-merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "map.csv",
        "map.parquet",
        "summary.json",
        "sigma_min.png",
        "recoverable.png",
    ] {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }
    // A missing part is refused, and nothing is written.
    let o = bin()
        .arg("map-merge")
        .args(&parts[..2])
        .arg("--out")
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.path().join("bad").exists());
}

#[test]
fn map_rows_equal_the_library_per_pose() {
    use parafault::map::{Axis, Grid, MapOptions, Sweep};
    use parafault::model::{self, AnyManipulator};
    use parafault::nalgebra::Vector3;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    assert!(map(&out, &[]).status.success());
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr").unwrap().manipulator else {
        panic!("planar model expected")
    };
    let grid = Grid {
        x: Axis::new(-1.5, 1.5, 23).unwrap(),
        y: Axis::new(-1.2, 1.2, 17).unwrap(),
    };
    let mut o = MapOptions::new(
        Vector3::new(1.0, 2.0, 0.873),
        Vector3::new(0.0, 0.0, (-30.0f64).to_radians()),
    );
    o.fast = false; // the library path: Newton IK, recover_from_rates(), Jacobi SVD
    let sweep = Sweep::new(&robot, grid, o).unwrap();
    let csv = String::from_utf8(read(&out.join("map.csv"))).unwrap();
    let mut checked = 0;
    for (p, line) in csv.lines().skip(1).enumerate().step_by(5) {
        let f: Vec<&str> = line.split(',').collect();
        let r = sweep.evaluate(p).unwrap();
        assert_eq!(f[3] == "true", r.reachable);
        if r.reachable {
            let close =
                |s: &str, v: f64| (s.parse::<f64>().unwrap() - v).abs() <= 1e-9 * (1.0 + v.abs());
            assert!(
                close(f[4], r.worst_sigma_min) && close(f[5], r.min_relative_manipulability),
                "{line} vs {r:?}"
            );
            assert_eq!(f[6].parse::<u32>().unwrap(), r.n_full);
            assert_eq!(f[7] == "true", r.all_single_full);
            checked += 1;
        }
    }
    assert!(checked > 50);
}

#[test]
fn bad_input_exits_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    for (args, flag) in [
        (vec!["--shard", "4/3"], "--shard"),
        (vec!["--shard", "0/3"], "--shard"),
        (vec!["--fix", "z=1"], "--fix"),
        (vec!["--threads", "0"], "--threads"),
        (vec!["--failures", "0"], "--failures"),
    ] {
        let o = map(&out, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(flag) && err.lines().count() == 1,
            "{args:?}: {err}"
        );
    }
    let o = bin()
        .args([
            "map",
            "paper-3prpr",
            "--x",
            "1:0:5",
            "--y",
            "0:1:2",
            "--twist",
            "1,0,0",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--x"));
    assert!(!out.exists());
}

#[test]
fn an_interrupted_run_leaves_no_half_written_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big");
    let mut child = bin()
        .args([
            "map",
            "paper-3prpr",
            "--x",
            "-1.5:1.5:3000",
            "--y",
            "-1.2:1.2:3000",
            "--phi",
            "-30",
        ])
        .args(["--twist", "1,2,0.873", "--threads", "1", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before it was interrupted"
    );
    child.kill().unwrap();
    let _ = child.wait();
    assert!(
        !out.exists(),
        "the output directory appeared before the run finished"
    );
    // What was staged sits in a hidden temporary directory, never under the name asked for.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(name.starts_with(".big.tmp-"), "unexpected {name}");
    }
}

#[test]
fn limits_add_their_columns_and_merge_too() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/paper-3prpr.toml"
    ))
    .unwrap()
    .replace(
        "home = 1.0, min = 0.0 }",
        "home = 1.0, min = 0.0, velocity_limit = 1.5 }",
    );
    let model = dir.path().join("limited.toml");
    std::fs::write(&model, text).unwrap();
    let run = |out: &Path, extra: &[&str]| {
        let o = bin()
            .arg("map")
            .arg(&model)
            .args([
                "--x",
                "-1.5:1.5:5",
                "--y",
                "-1.2:1.2:4",
                "--phi",
                "-30",
                "--twist",
                "1,2,0.873",
                "--limits",
                "--out",
            ])
            .arg(out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let whole = dir.path().join("whole");
    run(&whole, &[]);
    let csv = String::from_utf8(read(&whole.join("map.csv"))).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",n_full_limited,min_scale,single_fault_tolerant_limited"));
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == 11));
    let s: serde_json::Value = serde_json::from_slice(&read(&whole.join("summary.json"))).unwrap();
    assert!(s["fraction_single_fault_tolerant_within_limits"].is_number());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run(&a, &["--shard", "1/2"]);
    run(&b, &["--shard", "2/2"]);
    let merged = dir.path().join("merged");
    assert!(bin()
        .arg("map-merge")
        .args([&b, &a])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap()
        .status
        .success());
    for f in ["map.csv", "map.parquet", "summary.json"] {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }
}

#[test]
fn per_set_rows_equal_inspect_and_merge() {
    use parafault::model::{self, AnyManipulator};
    use parafault::nalgebra::Vector3;
    use parafault::singularity::inspect;
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    assert!(map(&whole, &["--per-set"]).status.success());
    let csv = String::from_utf8(read(&whole.join("sets.csv"))).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(
        csv.lines().next().unwrap(),
        "pose,leg,jammed,rank,sigma_min,relative_manipulability,verdict"
    );
    assert_eq!(rows.len(), 23 * 17 * 30);
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr").unwrap().manipulator else {
        panic!("planar model expected")
    };
    let v = Vector3::new(1.0, 2.0, 0.873);
    for p in [0usize, 100, 250, 390] {
        let (x, y) = (
            -1.5 + 3.0 * (p % 23) as f64 / 22.0,
            -1.2 + 2.4 * (p / 23) as f64 / 16.0,
        );
        let config = robot
            .inverse_kinematics(
                &robot.pose(&Vector3::new(x, y, (-30.0f64).to_radians())),
                &[],
                None,
            )
            .unwrap();
        let ins = inspect(&robot, &config, Some(&v), 2).unwrap();
        let mine: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == p.to_string()).collect();
        let reference: Vec<_> = ins
            .legs
            .iter()
            .flat_map(|l| l.failures.iter().map(move |m| (l.leg, m)))
            .collect();
        assert_eq!(mine.len(), reference.len());
        for (r, (leg, m)) in mine.iter().zip(&reference) {
            let names: Vec<&str> = m
                .joints
                .iter()
                .map(|&k| robot.legs()[*leg].joints[k].name.as_str())
                .collect();
            assert_eq!(
                (r[1], r[2]),
                ((leg + 1).to_string().as_str(), names.join("+").as_str())
            );
            assert_eq!(r[3].parse::<usize>().unwrap(), m.rank);
            assert!(
                (r[4].parse::<f64>().unwrap() - m.sigma_min).abs() <= 1e-9 * (1.0 + m.sigma_min)
            );
            assert!((r[5].parse::<f64>().unwrap() - m.relative_manipulability).abs() <= 1e-9);
            assert_eq!(Some(r[6]), m.verdict.map(|v| v.as_str()));
        }
    }
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(map(&a, &["--per-set", "--shard", "1/2"]).status.success());
    assert!(map(&b, &["--per-set", "--shard", "2/2"]).status.success());
    let merged = dir.path().join("merged");
    assert!(bin()
        .arg("map-merge")
        .args([&a, &b])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap()
        .status
        .success());
    for f in ["sets.csv", "map.csv", "summary.json"] {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }
}

#[test]
fn without_twist_the_map_counts_full_rank_sets_and_limits_need_a_twist() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = bin()
        .args([
            "map",
            "paper-3prpr",
            "--x",
            "-1:1:5",
            "--y",
            "-1:1:4",
            "--phi",
            "-30",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&out.join("summary.json"))).unwrap();
    assert!(summary["twist"].is_null());
    let csv = String::from_utf8(read(&out.join("map.csv"))).unwrap();
    // Away from singular poses every single jam of the 3-PRPR keeps rank 3, no pair does.
    for line in csv.lines().skip(1) {
        let n_full: u32 = line.split(',').nth(6).unwrap().parse().unwrap();
        assert_eq!(n_full, 12, "{line}");
    }
    let o = bin()
        .args([
            "map",
            "paper-3prpr",
            "--x",
            "-1:1:5",
            "--y",
            "-1:1:4",
            "--limits",
            "--out",
        ])
        .arg(dir.path().join("n"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--limits needs --twist"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1);
}

/// `map --modes` shards merge into the files of a single run (issue 10): the columns
/// n_full_<mode>/tolerant_<mode> of every row, the recomputed tolerant_<mode> and
/// fraction_tolerant_<mode> of summary.json and the recoverable_<mode>.png heatmaps.
#[test]
fn shards_with_modes_merged_equal_a_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let modes = ["--modes", "jam,free,broken"];
    let whole = dir.path().join("whole");
    let mut a = modes.to_vec();
    a.extend(["--threads", "1"]);
    let o = map(&whole, &a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut parts = Vec::new();
    for i in [2, 1] {
        let p = dir.path().join(format!("part{i}"));
        let shard = format!("{i}/2");
        let mut a = modes.to_vec();
        a.extend(["--shard", &shard, "--threads", "2"]);
        let o = map(&p, &a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        parts.push(p);
    }
    // The parts' own fractions differ from the whole's (else the test proves nothing).
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_slice(&read(&d.join("summary.json"))).unwrap()
    };
    let w = summary(&whole);
    assert!(w["tolerant_jam"].as_u64().unwrap() > 0, "{w}");
    assert_ne!(summary(&parts[0])["tolerant_jam"], w["tolerant_jam"]);
    let merged = dir.path().join("merged");
    let o = bin()
        .arg("map-merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut files = vec![
        "map.csv".to_string(),
        "map.parquet".into(),
        "summary.json".into(),
        "sigma_min.png".into(),
        "recoverable.png".into(),
    ];
    for m in ["jam", "free", "broken"] {
        files.push(format!("recoverable_{m}.png"));
    }
    for f in &files {
        assert!(read(&whole.join(f)) == read(&merged.join(f)), "{f} differs");
    }
    // A part without --modes is not a part of the same map.
    let plain = dir.path().join("plain");
    assert!(map(&plain, &["--shard", "2/2"]).status.success());
    let o = bin()
        .arg("map-merge")
        .args([&parts[1], &plain])
        .arg("--out")
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
