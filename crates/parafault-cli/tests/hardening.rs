//! Regression tests for the CLI defects of the adversarial pass (issue 13): each test is
//! named after what it guards.

use std::time::{Duration, Instant};

use assert_cmd::Command;

fn parafault() -> Command {
    let mut c = Command::cargo_bin("parafault").unwrap();
    c.timeout(Duration::from_secs(60));
    c
}

fn one_line_exit_2(args: &[&str]) -> String {
    let out = parafault().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    err
}

#[test]
fn a_grid_whose_span_overflows_exits_2_instead_of_hanging() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    for n in ["2", "3"] {
        let x = format!("-1e308:1e308:{n}");
        let start = Instant::now();
        let err = one_line_exit_2(&[
            "map",
            "paper-3prpr",
            "--x",
            &x,
            "--y",
            "0:0:1",
            "--out",
            &out,
        ]);
        assert!(err.contains("--x"), "{err}");
        assert!(start.elapsed() < Duration::from_secs(30));
    }
    assert!(!dir.path().join("o").exists());
}

#[test]
fn check_of_an_endless_device_exits_2_at_once() {
    let start = Instant::now();
    let err = one_line_exit_2(&["check", "/dev/urandom"]);
    assert!(err.contains("larger than"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(30));
}

#[test]
fn a_joint_given_twice_is_refused() {
    let err = one_line_exit_2(&[
        "inspect",
        "paper-3prpr",
        "--pose",
        "0,0,-30",
        "--joint",
        "1.d=0.1",
        "--joint",
        "1.d=0.2",
    ]);
    assert!(err.contains("given twice"), "{err}");
}

#[test]
fn simulate_without_a_leg_does_not_point_to_a_missing_leg_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    let err = one_line_exit_2(&[
        "simulate",
        "paper-3prpr",
        "--path",
        "circle:0,0,0.25,-60",
        "--duration",
        "1",
        "--dt",
        "0.1",
        "--fail",
        "l=jam",
        "--out",
        &out,
    ]);
    assert!(
        err.contains("names no leg") && err.contains("1.l=jam"),
        "{err}"
    );
    assert!(!err.contains("--leg"), "{err}");
}

#[test]
fn a_grid_whose_pose_count_overflows_exits_2_instead_of_reporting_0_poses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    let start = Instant::now();
    let err = one_line_exit_2(&[
        "map",
        "paper-3prpr",
        "--x",
        "0:1:4294967296",
        "--y",
        "0:1:4294967296",
        "--out",
        &out,
    ]);
    assert!(err.contains("--x, --y"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(30));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_grid_past_the_size_guard_needs_force_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    // 4 x 10^8 poses: refused by the pose count (the library's hard limit is 2^40).
    let err = one_line_exit_2(&[
        "map",
        "paper-3prpr",
        "--x",
        "0:1:20000",
        "--y",
        "0:1:20000",
        "--out",
        &out,
    ]);
    assert!(err.contains("--force"), "{err}");
    // 2.5e7 poses are under the pose guard, but sets.csv would take ~53 GB.
    let err = one_line_exit_2(&[
        "map",
        "paper-3prpr",
        "--x",
        "0:1:5000",
        "--y",
        "0:1:5000",
        "--per-set",
        "--out",
        &out,
    ]);
    assert!(err.contains("GB") && err.contains("--per-set"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
