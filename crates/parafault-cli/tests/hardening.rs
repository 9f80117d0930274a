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

// ---- map-merge trusts nothing of its parts (issue 13, item 6) ----

/// `map` of a small paper-3prpr grid in `parts` shards (`--per-set`) into `dir/p1..`;
/// `model` is a built-in name or a file.
fn map_parts(dir: &std::path::Path, model: &str, parts: usize, extra: &[&str]) -> Vec<String> {
    (1..=parts)
        .map(|i| {
            let out = dir.join(format!("p{i}")).display().to_string();
            let shard = format!("{i}/{parts}");
            let mut args = vec![
                "map",
                model,
                "--x",
                "-1:1:7",
                "--y",
                "-0.8:0.8:5",
                "--phi",
                "-30",
                "--twist",
                "1,2,0.873",
                "--shard",
                &shard,
                "--out",
                &out,
            ];
            args.extend_from_slice(extra);
            let o = parafault().args(&args).output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            out
        })
        .collect()
}

/// Runs `map-merge` of `parts` into a fresh directory and expects exit 2 with one line
/// naming `file` (and `line`, when given) within 30 s, nothing written.
fn merge_refused(
    dir: &std::path::Path,
    parts: &[String],
    file: &str,
    line: Option<usize>,
) -> String {
    let out = dir.join("merged");
    let mut args: Vec<&str> = vec!["map-merge"];
    args.extend(parts.iter().map(String::as_str));
    let o = out.display().to_string();
    args.extend(["--out", &o]);
    let start = Instant::now();
    let err = one_line_exit_2(&args);
    assert!(start.elapsed() < Duration::from_secs(30));
    assert!(err.contains(file), "{err}");
    if let Some(l) = line {
        assert!(err.contains(&format!("{file}:{l}:")), "{err}");
    }
    assert!(!out.exists());
    err
}

/// Replaces, in `path`, line `no` (from 1) by `f(line)`.
fn edit_line(path: &std::path::Path, no: usize, f: impl Fn(&str) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| if k + 1 == no { f(l) } else { l.to_string() })
        .collect();
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// Replaces cell `col` (from 0) of a CSV line.
fn cell(line: &str, col: usize, v: &str) -> String {
    let mut c: Vec<&str> = line.split(',').collect();
    c[col] = v;
    c.join(",")
}

/// A copy of part 1 of `parts` in `dir/name`, for one damage.
fn damaged_copy(dir: &std::path::Path, parts: &[String], name: &str) -> Vec<String> {
    let to = dir.join(name);
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(&parts[0]).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
    let mut v = vec![to.display().to_string()];
    v.extend_from_slice(&parts[1..]);
    v
}

/// The line (from 1) of the first reachable row of a map.csv.
fn first_reachable(path: &std::path::Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .position(|l| l.split(',').nth(3) == Some("true"))
        .expect("a reachable row")
        + 1
}

#[test]
fn map_merge_refuses_rows_that_are_not_the_grid_of_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let parts = map_parts(dir.path(), "paper-3prpr", 2, &[]);
    let csv = |p: &[String]| std::path::Path::new(&p[0]).join("map.csv");
    // x edited, phi edited
    let p = damaged_copy(dir.path(), &parts, "x");
    edit_line(&csv(&p), 3, |l| cell(l, 0, "0.25"));
    let err = merge_refused(dir.path(), &p, "map.csv", Some(3));
    assert!(err.contains("grid point"), "{err}");
    let p = damaged_copy(dir.path(), &parts, "phi");
    edit_line(&csv(&p), 4, |l| cell(l, 2, "0"));
    let err = merge_refused(dir.path(), &p, "map.csv", Some(4));
    assert!(err.contains("phi"), "{err}");
    // rows reversed
    let p = damaged_copy(dir.path(), &parts, "reversed");
    let text = std::fs::read_to_string(csv(&p)).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1..].reverse();
    std::fs::write(csv(&p), lines.join("\n") + "\n").unwrap();
    merge_refused(dir.path(), &p, "map.csv", Some(2));
    // a row missing, a row given twice
    let p = damaged_copy(dir.path(), &parts, "missing");
    let text = std::fs::read_to_string(csv(&p)).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(5);
    std::fs::write(csv(&p), lines.join("\n") + "\n").unwrap();
    merge_refused(dir.path(), &p, "map.csv", Some(6));
    let p = damaged_copy(dir.path(), &parts, "twice");
    let text = std::fs::read_to_string(csv(&p)).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.insert(5, lines[4]);
    std::fs::write(csv(&p), lines.join("\n") + "\n").unwrap();
    merge_refused(dir.path(), &p, "map.csv", Some(6));
    // the last row dropped: the file ends early
    let p = damaged_copy(dir.path(), &parts, "short");
    let text = std::fs::read_to_string(csv(&p)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(csv(&p), lines[..lines.len() - 1].join("\n") + "\n").unwrap();
    let err = merge_refused(dir.path(), &p, "map.csv", None);
    assert!(err.contains("ends after"), "{err}");
    // the undamaged parts still merge
    let out = dir.path().join("ok").display().to_string();
    let o = parafault()
        .args(["map-merge", &parts[0], &parts[1], "--out", &out])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn map_merge_refuses_values_outside_their_domain_and_never_hangs_on_inf() {
    let dir = tempfile::tempdir().unwrap();
    let parts = map_parts(dir.path(), "paper-3prpr", 2, &[]);
    let csv = |p: &[String]| std::path::Path::new(&p[0]).join("map.csv");
    let line = first_reachable(&csv(&parts));
    // (column, value, what the message names)
    let cases = [
        (4, "-0.5", "worst_sigma_min"),
        (4, "inf", "worst_sigma_min"),
        (4, "NaN", "worst_sigma_min"),
        (5, "-inf", "min_relative_manipulability"),
        (5, "NaN", "min_relative_manipulability"),
        (6, "999", "n_full"),
        (6, "-1", "n_full"),
        (7, "banana", "all_single_full"),
        (3, "banana", "reachable"),
        (0, "inf", "x"),
        (0, "NaN", "x"),
        (1, "NaN", "y"),
        (2, "inf", "phi"),
    ];
    for (k, (col, v, what)) in cases.iter().enumerate() {
        let p = damaged_copy(dir.path(), &parts, &format!("c{k}"));
        edit_line(&csv(&p), line, |l| cell(l, *col, v));
        let err = merge_refused(dir.path(), &p, "map.csv", Some(line));
        assert!(err.contains(what), "{col}={v}: {err}");
    }
}

#[test]
fn map_merge_refuses_a_truncated_or_garbage_sets_csv() {
    let dir = tempfile::tempdir().unwrap();
    let parts = map_parts(dir.path(), "paper-3prpr", 2, &["--per-set"]);
    let sets = |p: &[String]| std::path::Path::new(&p[0]).join("sets.csv");
    let text = std::fs::read_to_string(sets(&parts)).unwrap();
    assert!(text.lines().count() > 10);
    // cut in the middle of a line, cut at a line end, a garbage line, a value out of range,
    // rows of another pose
    let p = damaged_copy(dir.path(), &parts, "cut");
    std::fs::write(sets(&p), &text[..text.len() / 2 + 3]).unwrap();
    merge_refused(dir.path(), &p, "sets.csv", None);
    let p = damaged_copy(dir.path(), &parts, "lines");
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(sets(&p), lines[..lines.len() - 3].join("\n") + "\n").unwrap();
    let err = merge_refused(dir.path(), &p, "sets.csv", None);
    assert!(err.contains("ends before"), "{err}");
    for (k, (col, v, what)) in [
        (0, "zzz", "pose"),
        (1, "9", "leg"),
        (4, "-1", "sigma_min"),
        (4, "NaN", "sigma_min"),
        (6, "banana", "verdict"),
        (0, "34", "pose 34 where"),
    ]
    .iter()
    .enumerate()
    {
        let p = damaged_copy(dir.path(), &parts, &format!("s{k}"));
        edit_line(&sets(&p), 3, |l| cell(l, *col, v));
        let err = merge_refused(dir.path(), &p, "sets.csv", Some(3));
        assert!(err.contains(what), "{col}={v}: {err}");
    }
    let p = damaged_copy(dir.path(), &parts, "garbage");
    std::fs::write(sets(&p), format!("{}\nhello world\n", lines[0])).unwrap();
    merge_refused(dir.path(), &p, "sets.csv", Some(2));
}

#[test]
fn map_merge_of_a_binary_map_csv_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let parts = map_parts(dir.path(), "paper-3prpr", 2, &[]);
    let csv = |p: &[String]| std::path::Path::new(&p[0]).join("map.csv");
    // invalid UTF-8 in a row, and a file of bytes without a newline
    let p = damaged_copy(dir.path(), &parts, "utf8");
    let mut bytes = std::fs::read(csv(&p)).unwrap();
    let at = bytes.iter().position(|&b| b == b'\n').unwrap() + 2;
    bytes[at] = 0xff;
    std::fs::write(csv(&p), &bytes).unwrap();
    let err = merge_refused(dir.path(), &p, "map.csv", Some(2));
    assert!(err.contains("not text"), "{err}");
    let p = damaged_copy(dir.path(), &parts, "bytes");
    let noise: Vec<u8> = (0..100_000u32)
        .map(|i| (i * 7919 % 251) as u8 | 1)
        .collect();
    std::fs::write(csv(&p), noise).unwrap();
    merge_refused(dir.path(), &p, "map.csv", Some(1));
}

#[test]
fn map_merge_refuses_absurd_sizes_in_the_summary_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let parts = map_parts(dir.path(), "paper-3prpr", 2, &[]);
    let summary = |p: &[String]| std::path::Path::new(&p[0]).join("summary.json");
    let text = std::fs::read_to_string(summary(&parts)).unwrap();
    let sets: serde_json::Value = serde_json::from_str(&text).unwrap();
    let sets = sets["sets_per_pose"].to_string();
    let nx = "\"n\": 7";
    assert!(text.contains(nx));
    for (k, (from, to, what)) in [
        (
            format!("\"sets_per_pose\": {sets}"),
            "\"sets_per_pose\": 1000000000000000".to_string(),
            "sets_per_pose",
        ),
        (
            format!("\"sets_per_pose\": {sets}"),
            "\"sets_per_pose\": 18446744073709551615".to_string(),
            "sets_per_pose",
        ),
        (
            format!("\"sets_per_pose\": {sets}"),
            "\"sets_per_pose\": 1e15".to_string(),
            "summary.json",
        ),
        (
            nx.to_string(),
            "\"n\": 18446744073709551615".to_string(),
            "grid",
        ),
        (nx.to_string(), "\"n\": -1".to_string(), "summary.json"),
    ]
    .iter()
    .enumerate()
    {
        let p = damaged_copy(dir.path(), &parts, &format!("m{k}"));
        assert!(text.contains(from.as_str()));
        std::fs::write(summary(&p), text.replacen(from.as_str(), to, 1)).unwrap();
        let err = merge_refused(dir.path(), &p, "summary.json", None);
        assert!(err.contains(what), "{to}: {err}");
    }
}

#[test]
fn merged_heatmaps_of_a_model_file_equal_the_single_run() {
    // A model file reusing a built-in's name with other base points: map-merge must draw
    // the file's points (recorded in the parts), not the built-in's.
    let dir = tempfile::tempdir().unwrap();
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/paper-3prpr.toml");
    let text = std::fs::read_to_string(root).unwrap();
    assert!(text.contains("base = [0.0, 1.5]"));
    let model = dir.path().join("moved.toml");
    std::fs::write(
        &model,
        text.replacen("base = [0.0, 1.5]", "base = [0.3, 1.9]", 1),
    )
    .unwrap();
    let model = model.display().to_string();
    std::fs::create_dir(dir.path().join("whole")).unwrap();
    let whole = &map_parts(&dir.path().join("whole"), &model, 1, &["--modes", "jam"])[0];
    let parts = map_parts(dir.path(), &model, 3, &["--modes", "jam"]);
    let merged = dir.path().join("merged");
    let o = parafault()
        .arg("map-merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = std::path::Path::new(whole);
    for f in [
        "map.csv",
        "summary.json",
        "sigma_min.png",
        "recoverable.png",
        "recoverable_jam.png",
    ] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn simulate_past_the_output_size_guard_needs_force_and_writes_nothing() {
    // 5e6 steps (the step cap) of three controllers: about 13 GB of timeseries.csv (streamed,
    // so bounded in memory, but the disk), refused at once.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    let start = Instant::now();
    let err = one_line_exit_2(&[
        "simulate",
        "paper-3prpr",
        "--path",
        "circle:0,0,0.25,-60",
        "--duration",
        "5000",
        "--dt",
        "0.001",
        "--fail",
        "1.l=jam@0.5",
        "--compare",
        "--out",
        &out,
    ]);
    assert!(err.contains("GB") && err.contains("--force"), "{err}");
    assert!(start.elapsed() < Duration::from_secs(30));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_huge_twist_is_refused_instead_of_printing_inf_next_to_full_recovery() {
    for cmd in [
        vec![
            "recover",
            "paper-3prpr",
            "--pose",
            "0,0,-30",
            "--fail",
            "1.l=jam",
        ],
        vec!["inspect", "paper-3prpr", "--pose", "0,0,-30"],
    ] {
        let mut args = cmd.clone();
        args.extend(["--twist", "1e308,0,0"]);
        let err = one_line_exit_2(&args);
        assert!(err.contains("--twist") && err.contains("overflow"), "{err}");
    }
    // the largest accepted twist prints finite columns of ordinary width
    let out = parafault()
        .args([
            "recover",
            "paper-3prpr",
            "--pose",
            "0,0,-30",
            "--fail",
            "1.l=jam",
            "--twist",
            "1e6,0,0",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("inf") && !text.contains("NaN"), "{text}");
    assert!(text.lines().all(|l| l.len() < 200), "{text}");
    assert!(text.contains("1000000.000"), "{text}");
}

#[test]
fn inspect_text_names_a_singular_condition_as_json_does() {
    // paper-3rpr with B_1 on A_1 (l_1 = 0): the two revolute columns of leg 1 coincide,
    // rank 2, condition number infinite (JSON null).
    let pose = format!("{},-1.375,0", -2.0 + 0.25 * 30f64.to_radians().cos());
    let run = |json: bool| {
        let mut args = vec!["inspect", "paper-3rpr", "--pose", pose.as_str()];
        if json {
            args.push("--json");
        }
        let o = parafault().args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let text = run(false);
    assert!(
        text.contains("leg 1 (rPr): rank 2 of 3, condition none (singular), SINGULAR"),
        "{text}"
    );
    assert!(!text.contains("condition inf"), "{text}");
    let json: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
    let legs = json["legs"].as_array().expect("legs");
    assert!(legs[0]["condition"].is_null(), "{json}");
}

#[test]
fn map_and_inspect_agree_on_reachability_far_from_the_base() {
    let dir = tempfile::tempdir().unwrap();
    for x in ["1000", "10000", "100000"] {
        let out = dir.path().join(format!("m{x}"));
        let o = out.display().to_string();
        let ax = format!("{x}:{x}:1");
        let m = parafault()
            .args([
                "map",
                "paper-3prpr",
                "--x",
                &ax,
                "--y",
                "0:0:1",
                "--phi",
                "-30",
                "--out",
                &o,
            ])
            .output()
            .unwrap();
        assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
        let csv = std::fs::read_to_string(out.join("map.csv")).unwrap();
        let reachable = csv.lines().nth(1).unwrap().split(',').nth(3) == Some("true");
        let pose = format!("{x},0,-30");
        let i = parafault()
            .args(["inspect", "paper-3prpr", "--pose", &pose])
            .output()
            .unwrap();
        assert_eq!(
            i.status.success(),
            reachable,
            "x = {x}: map says reachable = {reachable}, inspect: {}",
            String::from_utf8_lossy(&i.stderr)
        );
    }
}

#[test]
fn check_warns_on_degrees_in_a_radian_field_and_prints_the_home_pose_in_both_units() {
    let dir = tempfile::tempdir().unwrap();
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/paper-3prpr.toml");
    let text = std::fs::read_to_string(root).unwrap();
    let model = dir.path().join("slip.toml");
    std::fs::write(
        &model,
        text.replacen(
            "home_pose = [0.0, 0.0, 0.0]",
            "home_pose = [0.0, 0.0, -30.0]",
            1,
        ),
    )
    .unwrap();
    let out = parafault().arg("check").arg(&model).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("warning: `home_pose[3]` = -30 rad is outside [-2 pi, 2 pi]"),
        "{stdout}"
    );
    // -30 rad wraps to -30 + 10 pi = 1.416 rad = 81.13 deg
    assert!(
        stdout.contains("home pose: 0.000 m, 0.000 m, 81.127 deg = [0, 0, 1.41592"),
        "{stdout}"
    );
    assert!(!stdout.contains("model OK\n"), "{stdout}");
    // planar points have no z; the built-in has no unit warning
    let out = parafault().args(["check", "paper-3prpr"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("A = [-2.0000, -1.5000] m (base frame), B = [-0.2165, -0.1250] m"),
        "{stdout}"
    );
    assert!(stdout.contains("leg codes such as PrPr"), "{stdout}");
    assert!(!stdout.contains("rad is outside"), "{stdout}");
    assert!(stdout.contains("model OK, with 1 warning\n"), "{stdout}");
}

#[test]
fn models_columns_are_aligned_and_leg_codes_explained() {
    let out = parafault().arg("models").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('(')).collect();
    let col = |l: &str| {
        l.find(" description")
            .or_else(|| l.find("planar").or(l.find("spatial")))
    };
    let kinds: Vec<usize> = rows
        .iter()
        .map(|l| {
            l.find("planar")
                .or(l.find("spatial"))
                .or(l.find("kind"))
                .unwrap()
        })
        .collect();
    assert!(kinds.windows(2).all(|w| w[0] == w[1]), "{text}");
    assert!(col(rows[0]).is_some());
    assert!(text.contains("upper case active"), "{text}");
}
