//! `parafault simulate`: outputs, summary keys, exit codes, and output written whole or
//! not at all.

use std::path::Path;
use std::process::{Command as StdCommand, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use predicates::prelude::*;
use predicates::str::contains;
use serde_json::Value;

fn bin() -> Command {
    Command::cargo_bin("parafault").unwrap()
}

const KEYS: [&str; 7] = [
    "fail_time",
    "max_position_error",
    "rms_position_error",
    "max_orientation_error",
    "saturated_time",
    "max_binding_residual",
    "verdicts",
];

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn compare_writes_every_output_and_shows_drift_only_without_recovery() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    bin()
        .args([
            "simulate",
            "paper-3prpr",
            "--path",
            "circle:0,0,0.25,-60",
            "--duration",
            "1",
            "--dt",
            "0.05",
            "--fail",
            "1.l=jam@0.5",
            "--compare",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        .stdout(contains("none").and(contains("paper")));
    for f in [
        "timeseries.csv",
        "summary.json",
        "path.svg",
        "path.png",
        "errors.png",
        "joints.png",
    ] {
        let m = std::fs::metadata(out.join(f)).unwrap();
        assert!(m.len() > 100, "{f} is nearly empty");
    }
    let s = summary(&out);
    for c in ["none", "paper"] {
        for k in KEYS {
            assert!(s[c].get(k).is_some(), "{c}.{k} missing in {s}");
        }
        assert_eq!(s[c]["fail_time"], 0.5);
    }
    assert!(
        s.get("optimal").is_some(),
        "optimal has an entry (a result or why it is unavailable)"
    );
    let none = s["none"]["max_position_error"].as_f64().unwrap();
    let paper = s["paper"]["max_position_error"].as_f64().unwrap();
    assert!(none > 1e-2, "no recovery drifts: {none}");
    assert!(
        paper < 1e-4,
        "paper's recovery holds the path to integration accuracy: {paper}"
    );
    assert_eq!(s["paper"]["verdicts"][1]["verdict"], "full");
    // The time series: a header and one row per sample and controller.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t",
        "desired_px",
        "px",
        "qdot_1.l",
        "verdict",
        "saturated",
        "binding_residual",
    ] {
        assert!(header.contains(&col), "column {col} missing");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 3 * 21);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    // The jammed joint stands still in every row after the failure.
    let t = header.iter().position(|c| *c == "t").unwrap();
    let l = header.iter().position(|c| *c == "qdot_1.l").unwrap();
    for r in &rows {
        let cells: Vec<&str> = r.split(',').collect();
        if cells[t].parse::<f64>().unwrap() >= 0.5 {
            assert_eq!(cells[l].parse::<f64>().unwrap(), 0.0);
        }
    }
}

#[test]
fn single_run_puts_the_summary_at_the_top() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    bin()
        .args([
            "simulate",
            "paper-3prpr",
            "--path",
            "line:-0.3,-0.2,-60,0.3,0.2,-40",
            "--duration",
            "1",
            "--dt",
            "0.1",
            "--fail-at",
            "0.5",
            "--fail",
            "1.d=jam",
            "--recover",
            "none",
            "--gain",
            "2",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let s = summary(&out);
    for k in KEYS {
        assert!(s.get(k).is_some(), "{k} missing in {s}");
    }
    assert_eq!(s["controller"], "none");
    assert_eq!(s["gain"], 2.0);
}

#[test]
fn waypoint_file_path_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("wp.csv");
    std::fs::write(
        &csv,
        "t,px,py,phi_deg\n0,0,0,-60\n0.5,0.05,0.05,-55\n1,0.1,0,-60\n",
    )
    .unwrap();
    let out = tmp.path().join("run");
    bin()
        .args(["simulate", "paper-3prpr", "--path"])
        .arg(&csv)
        .args(["--dt", "0.1", "--out"])
        .arg(&out)
        .assert()
        .success();
    let s = summary(&out);
    assert_eq!(s["duration"], 1.0);
    assert!(s["fail_time"].is_null());
}

#[test]
fn bad_input_exits_2_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let base = |extra: &[&str]| {
        let mut c = bin();
        c.args(["simulate", "paper-3prpr", "--dt", "0.1", "--out"])
            .arg(&out)
            .args(extra);
        c
    };
    let cases: [(&[&str], &str); 7] = [
        (&["--path", "line:1,2", "--duration", "1"], "--path"),
        (&["--path", "spiral:1", "--duration", "1"], "--path"),
        (&["--path", "line:0,0,-60,0.1,0,-60"], "--duration"),
        (
            &[
                "--path",
                "line:0,0,-60,0.1,0,-60",
                "--duration",
                "1",
                "--fail",
                "1.l=stuck@0.5",
            ],
            "--fail",
        ),
        (
            &[
                "--path",
                "line:0,0,-60,0.1,0,-60",
                "--duration",
                "1",
                "--fail",
                "1.l=jam",
            ],
            "--fail-at",
        ),
        (
            &[
                "--path",
                "line:0,0,-60,0.1,0,-60",
                "--duration",
                "1",
                "--fail",
                "1.alpha=free@0.5",
            ],
            "--fail",
        ),
        (
            &[
                "--path",
                "line:0,0,-60,0.1,0,-60",
                "--duration",
                "1",
                "--recover",
                "best",
            ],
            "--recover",
        ),
    ];
    for (extra, flag) in cases {
        base(extra).assert().code(2).stderr(contains(flag));
    }
    assert!(!out.exists(), "no output on bad input");
}

#[test]
fn optimal_under_limits_scales_the_task_and_paper_iteration_holds_the_limit() {
    // The 3-PRPR with |l_dot| <= 0.3 m/s on every leg, rail d of leg 1 jammed half-way.
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/paper-3prpr.toml"
    ))
    .unwrap()
    .replace(
        "home = 1.0, min = 0.0 }",
        "home = 1.0, min = 0.0, velocity_limit = 0.3 }",
    );
    let model = tmp.path().join("limited.toml");
    std::fs::write(&model, text).unwrap();
    let out = tmp.path().join("run");
    bin()
        .arg("simulate")
        .arg(&model)
        .args([
            "--path",
            "circle:0,0,0.25,-60",
            "--duration",
            "2",
            "--dt",
            "0.05",
            "--fail",
            "1.d=jam@1",
            "--compare",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let s = summary(&out);
    for c in ["none", "paper", "optimal"] {
        for k in KEYS {
            assert!(s[c].get(k).is_some(), "{c}.{k} missing in {s}");
        }
        assert!(s[c]["saturated_time"].as_f64().unwrap() > 0.0, "{c}: {s}");
    }
    // The optimum scales the task somewhere (s < 1); the paper's iteration never scales.
    assert!(
        s["optimal"]["min_task_scale"].as_f64().unwrap() < 1.0,
        "{s}"
    );
    assert!(s["paper"]["min_task_scale"].is_null());
    // No commanded velocity of l passes its limit in any run.
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = ["qdot_1.l", "qdot_2.l", "qdot_3.l"]
        .iter()
        .map(|n| header.iter().position(|h| h == n).unwrap())
        .collect();
    for r in lines {
        let cells: Vec<&str> = r.split(',').collect();
        for &c in &cols {
            assert!(cells[c].parse::<f64>().unwrap().abs() <= 0.3 + 1e-9, "{r}");
        }
    }
}

/// Lists the directory's entries (names).
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn interrupted_run_leaves_the_previous_output_untouched() {
    // A previous output directory, then a run killed while it writes its files: the
    // target must still hold exactly the previous files (or, if the run was too quick to
    // be caught, the complete new set).
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("previous.txt"), "old").unwrap();
    let exe = assert_cmd::cargo::cargo_bin("parafault");
    let mut child = StdCommand::new(exe)
        .args([
            "simulate",
            "paper-3prpr",
            "--path",
            "circle:0,0,0.25,-60",
            "--duration",
            "1",
            "--dt",
            "0.05",
            "--fail",
            "1.l=jam@0.5",
            "--compare",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait for the staging directory to appear (the simulation is done, files are being
    // written), then kill the process.
    let start = Instant::now();
    let mut killed = false;
    while start.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if entries(tmp.path())
            .iter()
            .any(|n| n.starts_with(".run.tmp-"))
        {
            child.kill().unwrap();
            killed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let status = child.wait().unwrap();
    let now = entries(&out);
    if killed && !status.success() {
        assert_eq!(
            now,
            vec!["previous.txt".to_string()],
            "target changed: {now:?}"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("previous.txt")).unwrap(),
            "old"
        );
    } else {
        // Too fast to interrupt: then the new set must be complete.
        eprintln!("run finished before it could be interrupted");
        for f in [
            "timeseries.csv",
            "summary.json",
            "path.svg",
            "errors.png",
            "joints.png",
        ] {
            assert!(now.contains(&f.to_string()), "{f} missing: {now:?}");
        }
        assert!(!now.contains(&"previous.txt".to_string()));
    }
}

/// The time grid and the gain are checked by the library (`sim::simulate`); the command
/// maps its typed error to one line naming the flag, exit code 2, and writes nothing.
#[test]
fn bad_time_grid_and_gain_name_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let cases: [(&[&str], &str); 4] = [
        (&["--dt", "0"], "error: --dt: 0 s is not positive"),
        (&["--dt", "NaN"], "error: --dt: NaN s is not positive"),
        (
            &["--dt", "0.1", "--gain=-1"],
            "error: --gain: -1 must be finite and >= 0",
        ),
        (
            &["--dt", "1e-7"],
            "error: --dt: 10000000 steps is too many; use a larger time step",
        ),
    ];
    for (flags, msg) in cases {
        bin()
            .args([
                "simulate",
                "paper-3prpr",
                "--path",
                "line:0,0,-60,0.1,0,-60",
                "--duration",
                "1",
            ])
            .args(flags)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(format!("{msg}\n"));
        assert!(!out.exists(), "{flags:?} left an output directory");
    }
}

/// A run longer than the plots keep (20,000 samples per controller) still writes every
/// sample to timeseries.csv, and its summary.json (figures accumulated while streaming)
/// equals the one computed from the run kept whole in memory.
#[test]
fn long_run_streams_every_sample_and_summarises_them_all() {
    use parafault::robot::Robot;
    use parafault::sim::{simulate, Controller, FailureEvent, Path as SimPath, SimOptions};
    use parafault_io::simulate::SimulateSummary;

    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let (dt, duration) = (1e-4, 2.5);
    bin()
        .args([
            "simulate",
            "paper-3prpr",
            "--path",
            "line:-0.3,-0.2,-60,0.3,0.2,-40",
            "--duration",
            "2.5",
            "--dt",
            "0.0001",
            "--fail",
            "1.d=jam@1",
            "--recover",
            "paper",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 25_001,
        "header and t = 0, dt, ..., 2.5 s"
    );

    let model = Robot::load("paper-3prpr").unwrap();
    let robot = model.as_planar().unwrap();
    let path = SimPath::line(
        parafault::nalgebra::SVector::<f64, 3>::new(-0.3, -0.2, (-60f64).to_radians()),
        parafault::nalgebra::SVector::<f64, 3>::new(0.3, 0.2, (-40f64).to_radians()),
        duration,
    )
    .unwrap();
    let events = [FailureEvent {
        time: 1.0,
        leg: 0,
        joint: 0,
        mode: parafault::failure::FailureMode::Jammed,
    }];
    let opts = SimOptions {
        dt,
        duration,
        controller: Controller::Paper,
        ..SimOptions::default()
    };
    let t = simulate(robot, &path, &events, &opts, &mut |_, _| {}).unwrap();
    let expected = SimulateSummary::new(
        robot,
        "line:-0.3,-0.2,-60,0.3,0.2,-40",
        dt,
        opts.gain,
        false,
        duration,
        &events,
        &[(Controller::Paper, t)],
    )
    .to_value()
    .unwrap();
    assert_eq!(summary(&out), expected);
}
