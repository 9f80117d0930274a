//! The command line (assert_cmd): the paper's numbers through `parafault recover --json`,
//! the JSON and text layouts, the options, and every bad input of the CLI contract
//! (exit code 2, exactly one line on stderr, no panic or backtrace).

use assert_cmd::Command;
use serde_json::Value;

const PRINT: f64 = 1e-3; // the paper prints three decimals
const TABLE_1: [&str; 4] = ["--pose", "1,0.5,-30", "--leg", "1"];

fn cmd() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_parafault"));
    c.env("RUST_BACKTRACE", "1"); // a panic would show a backtrace
    c
}

fn run_ok(args: &[&str]) -> String {
    let out = cmd().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "parafault {args:?} failed: {stderr}");
    assert!(stderr.is_empty(), "stderr not empty: {stderr}");
    String::from_utf8(out.stdout).unwrap()
}

fn json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    let text = run_ok(&a);
    assert_eq!(
        text.trim_end().lines().count(),
        1,
        "one JSON object: {text}"
    );
    serde_json::from_str(&text).unwrap()
}

fn recover(twist: &str, fails: &[&str]) -> Value {
    let mut a = vec!["recover", "paper-3prpr"];
    a.extend(TABLE_1);
    a.extend(["--twist", twist]);
    for f in fails {
        a.extend(["--fail", f]);
    }
    json(&a)
}

fn nums(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("key {key} missing in {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn close(v: &Value, key: &str, want: &[f64], tol: f64) {
    let got = nums(v, key);
    assert_eq!(got.len(), want.len(), "{key}: {got:?}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= tol, "{key} = {got:?}, expected {want:?}");
    }
}

fn matrix(v: &Value, key: &str) -> Vec<Vec<f64>> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn mat_vec(m: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    m.iter()
        .map(|r| r.iter().zip(x).map(|(a, b)| a * b).sum())
        .collect()
}

const KEYS: [&str; 16] = [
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

fn has_contract_keys(v: &Value) {
    let obj = v.as_object().unwrap();
    for k in KEYS {
        assert!(obj.contains_key(k), "key {k} missing: {v}");
    }
    // Issue 10 adds the platform-level section under one key, `platform`.
    let extra = obj.contains_key("platform") as usize;
    assert_eq!(obj.len(), KEYS.len() + extra, "no other keys: {v}");
}

#[test]
fn section_4_2_eq_25_to_32() {
    let v = json(&[
        "recover",
        "paper-3prpr",
        "--pose",
        "0,-1.5,-30",
        "--twist",
        "1,1,0",
        "--leg",
        "1",
        "--fail",
        "d=jam",
    ]);
    has_contract_keys(&v);
    assert_eq!(v["leg"], 1);
    let q = nums(&v, "q");
    let pi = std::f64::consts::PI;
    // Note 5: compare angles modulo 2 pi (the paper's -180 and 0 are eq. 22's 180, -360).
    let m2pi = |x: f64| (x.rem_euclid(2.0 * pi) + 1e-9) % (2.0 * pi) - 1e-9;
    assert!(q[0].abs() < 1e-9 && (m2pi(q[1]) - pi).abs() < 1e-9);
    assert!(
        (q[2] - 1.75).abs() < 1e-9 && m2pi(q[3]).abs() < 1e-9,
        "q = {q:?}"
    );
    let j = matrix(&v, "jacobian");
    let want = [
        [1.0, 0.0, 1.0, 0.0],
        [0.0, 2.0, 0.0, 0.25],
        [0.0, 1.0, 0.0, 1.0],
    ];
    for (r, w) in j.iter().zip(want) {
        for (a, b) in r.iter().zip(w) {
            assert!((a - b).abs() < 1e-9, "eq. 25: {j:?}");
        }
    }
    close(&v, "q_dot", &[0.5, 0.571, 0.5, -0.571], PRINT); // eq. 26
    close(&v, "q_dot_f", &[0.0, 0.571, 0.5, -0.571], PRINT); // eq. 27
    close(&v, "v_f", &[0.5, 1.0, 0.0], PRINT); // eq. 28
    close(&v, "v_perp", &[0.0, 0.0, 0.0], 1e-9);
    close(&v, "dq_corr", &[0.0, 0.0, 0.5, 0.0], PRINT); // eq. 29
    close(&v, "q_dot_r", &[0.0, 0.571, 1.0, -0.571], PRINT); // eq. 30
    close(&v, "v_r", &[1.0, 1.0, 0.0], 1e-9); // eq. 31
    close(&v, "dv_f_held", &[0.5, 0.0, 0.0], PRINT); // eq. 32
    close(&v, "dv_f", &[0.5, 0.0, 0.0], PRINT);
    assert_eq!(v["verdict"], "full");
    assert_eq!(v["rank_f"], 3);
}

#[test]
fn table_1_case_1() {
    let v = recover("1,2,0.873", &["d=5"]);
    has_contract_keys(&v);
    let deg = |x: f64| x.to_radians();
    close(&v, "q", &[0.0, deg(-143.973), 3.400, deg(-36.027)], PRINT);
    close(&v, "q_dot", &[0.914, 0.409, 1.118, 0.464], PRINT);
    close(&v, "v_perp", &[0.0, 0.0, 0.0], 1e-9);
    close(&v, "v_f", &[5.086, 2.000, 0.873], PRINT);
    close(&v, "dq_corr", &[0.0, 0.707, -3.305, -0.707], PRINT);
    close(&v, "dv_r", &[0.0, 0.0, 0.0], 1e-9);
    assert_eq!(v["verdict"], "full");
    assert_eq!(v["recoverable"], serde_json::json!([true, true, true]));
}

#[test]
fn table_1_case_2() {
    let v = recover("1,2,0.873", &["alpha=0", "beta=jam"]);
    close(&v, "v_perp", &[0.0, 0.0, 0.873], PRINT);
    close(&v, "v_f", &[1.818, 0.657, 0.0], PRINT);
    close(&v, "dq_corr", &[-2.664, 0.0, 2.282, 0.0], PRINT);
    close(&v, "dv_r", &[0.0, 0.0, 0.873], PRINT);
    // Note 3: eq. 5 and eq. 16 differ when J_f loses rank.
    close(&v, "dv_f", &[-0.818, 1.343, 0.873], PRINT);
    close(&v, "dv_f_held", &[-0.818, 1.343, 0.0], PRINT);
    assert_eq!(v["verdict"], "partial");
    assert_eq!(v["recoverable"], serde_json::json!([true, true, false]));
    assert_eq!(v["rank_f"], 2);
}

#[test]
fn table_1_case_3() {
    let v = recover("1,0,0.873", &["l=0"]);
    close(&v, "q_dot", &[0.455, -0.146, 0.313, 1.019], PRINT);
    close(&v, "v_perp", &[0.0, 0.0, 0.0], 1e-9);
    close(&v, "v_f", &[0.747, -0.184, 0.873], PRINT);
    close(&v, "dq_corr", &[0.387, 0.067, 0.0, -0.067], PRINT);
    close(&v, "dv_r", &[0.0, 0.0, 0.0], 1e-9);
    assert_eq!(v["verdict"], "full");
}

#[test]
fn table_1_case_4_as_printed_rail_at_0_4() {
    let v = recover("1,0,0.873", &["d=0.4", "alpha=0"]);
    close(&v, "v_perp", &[0.432, -0.594, 0.148], PRINT);
    close(&v, "v_f", &[0.653, 0.439, 1.019], PRINT);
    close(&v, "dq_corr", &[0.0, 0.0, 0.059, -0.249], PRINT);
    close(&v, "dv_r", &[0.299, -0.411, 0.103], PRINT);
    assert_eq!(v["verdict"], "partial");
    assert_eq!(v["recoverable"], serde_json::json!([false, false, false]));
}

#[test]
fn table_1_case_4_true_jam() {
    let v = recover("1,0,0.873", &["d=0", "alpha=0"]);
    close(&v, "v_f", &[0.2529, 0.4388, 1.0193], 1e-4);
    close(&v, "dq_corr", &[0.0, 0.0, 0.3894, -0.2948], 1e-4);
    close(&v, "dv_r", &[0.4321, -0.5941, 0.1485], 1e-4);
    close(&v, "v_perp", &nums(&v, "dv_r"), 1e-9); // a jam: dV_r = V_perp
    assert_eq!(v["verdict"], "partial");
}

#[test]
fn note_1_wrong_velocity_is_partial_though_v_perp_is_zero() {
    let v = recover("1,2,0", &["alpha=0.5", "beta=jam"]);
    close(&v, "v_perp", &[0.0, 0.0, 0.0], 1e-9);
    close(&v, "dv_r", &[0.0, 0.0, -0.5], 1e-9);
    assert_eq!(v["verdict"], "partial");
}

#[test]
fn failures_on_several_legs() {
    let v = json(&[
        "recover",
        "paper-3prpr",
        "--pose",
        "1,0.5,-30",
        "--twist",
        "1,2,0.873",
        "--fail",
        "1.d=5",
        "--fail",
        "2.alpha=jam",
        "--fail",
        "2.beta=0",
    ]);
    let obj = v.as_object().unwrap();
    assert_eq!(
        obj.len(),
        3,
        "only verdict, legs and (issue 10) platform: {v}"
    );
    assert!(obj.contains_key("platform"));
    let legs = v["legs"].as_array().unwrap();
    assert_eq!(legs.len(), 2);
    for l in legs {
        has_contract_keys(l);
    }
    assert_eq!(legs[0]["leg"], 1);
    assert_eq!(legs[1]["leg"], 2);
    // Leg 1 is Table 1's case 1 whatever happens on leg 2.
    close(&legs[0], "dq_corr", &[0.0, 0.707, -3.305, -0.707], PRINT);
    assert_eq!(legs[0]["verdict"], "full");
    assert_eq!(legs[1]["verdict"], "partial");
    assert_eq!(v["verdict"], "partial");
    // --leg gives the default leg of unprefixed failures.
    let w = json(&[
        "recover",
        "paper-3prpr",
        "--pose",
        "1,0.5,-30",
        "--twist",
        "1,2,0.873",
        "--leg",
        "1",
        "--fail",
        "d=5",
        "--fail",
        "3.l=0",
    ]);
    assert_eq!(w["verdict"], "full");
    assert_eq!(w["legs"][1]["leg"], 3);
}

fn cells(line: &str) -> Vec<String> {
    line.split_whitespace().map(String::from).collect()
}

#[test]
fn text_output_is_laid_out_like_table_1() {
    let mut a = vec!["recover", "paper-3prpr"];
    a.extend(TABLE_1);
    a.extend(["--twist", "1,2,0.873", "--fail", "d=5"]);
    let text = run_ok(&a);
    let line = |label: &str| {
        text.lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no line '{label}' in:\n{text}"))
            .to_string()
    };
    assert_eq!(cells(&line("joint")), ["joint", "d", "alpha", "l", "beta"]);
    let row = |label: &str| -> Vec<String> {
        let l = line(label);
        cells(&l[label.len()..])
    };
    assert_eq!(
        row("q (m, deg)"),
        ["0.000", "-143.973d", "3.400", "-36.027d"]
    );
    assert_eq!(row("q_dot (eq. 24)"), ["0.914", "0.409", "1.118", "0.464"]);
    assert_eq!(row("failed: q_dot_ch"), ["5.000", "-", "-", "-"]);
    assert_eq!(
        row("dq_corr (eq. 9/13)"),
        ["0.000", "0.707", "-3.305", "-0.707"]
    );
    assert_eq!(row("V_f (eq. 4)"), ["5.086", "2.000", "0.873"]);
    assert_eq!(row("V_perp (eq. 14)"), ["0.000", "0.000", "0.000"]);
    assert_eq!(row("dV_r (eq. 11)"), ["0.000", "0.000", "0.000"]);
    assert_eq!(row("recovered"), ["yes", "yes", "yes"]);
    assert!(line("verdict:").starts_with("verdict: full recovery"));
    assert!(text.starts_with("paper-3prpr: pose p = (1.000, 0.500) m, phi = -30.000 deg"));

    let mut b = vec!["recover", "paper-3prpr"];
    b.extend(TABLE_1);
    b.extend([
        "--twist",
        "1,2,0.873",
        "--fail",
        "alpha=jam",
        "--fail",
        "beta=0",
    ]);
    let text = run_ok(&b);
    assert!(
        text.contains("verdict: partial recovery (rank J_f = 2"),
        "{text}"
    );
    assert!(text.lines().any(|l| l.starts_with("failed: q_dot_ch")
        && cells(l).ends_with(&["-".into(), "jam".into(), "-".into(), "jam".into()])));
}

#[test]
fn models_and_check() {
    let text = run_ok(&["models"]);
    // A header line, one line per model, the note on leg codes.
    let names: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('('))
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "paper-3prpr",
            "paper-3rpr",
            "paper-fig2b",
            "paper-fig2c",
            "3rrr",
            "cable-4",
            "cable-8",
            "stewart-6ups",
            "redundant-6pups",
            "paper-3prpr-in-space",
        ]
    );
    // The planar built-ins first, then the spatial ones.
    let rows: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('('))
        .collect();
    assert!(rows.iter().take(6).all(|l| l.contains("planar")));
    assert!(rows.iter().skip(6).all(|l| l.contains("spatial")));
    for m in ["paper-3prpr", "paper-3rpr", "3rrr"] {
        let text = run_ok(&["check", m]);
        // paper-3prpr's home pose (0, 0, 0) is an actuation singularity: `check` says so
        // since issue 10.
        let last = text.trim_end().lines().last().unwrap_or("");
        assert!(last.starts_with("model OK"), "{text}");
        assert_eq!(
            m == "paper-3prpr",
            text.contains("actuation singularity"),
            "{text}"
        );
        assert!(text.contains("home pose reached by every leg"));
        assert_eq!(text.lines().filter(|l| l.starts_with("leg ")).count(), 3);
    }
    let text = run_ok(&["check", "paper-3prpr"]);
    for j in ["d", "alpha", "l", "beta"] {
        assert!(
            text.lines()
                .any(|l| cells(l).get(1).map(String::as_str) == Some(j)),
            "{j}"
        );
    }
    assert!(
        text.contains("active*"),
        "the rail joint is marked redundant"
    );
    assert!(text.contains("[0.000 m, inf]"), "l >= 0");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/3rrr.toml");
    let text = run_ok(&["check", path]);
    assert!(
        text.contains("[0.00 deg, 180.00 deg]"),
        "elbow range: {text}"
    );
}

#[test]
fn weights_change_the_solution_not_the_twist() {
    let base = recover("1,2,0.873", &["d=5"]);
    let with = |w: &str| {
        let mut a = vec!["recover", "paper-3prpr"];
        a.extend(TABLE_1);
        a.extend(["--twist", "1,2,0.873", "--fail", "d=5", "--weights", w]);
        json(&a)
    };
    let unit = with("1,1,1,1");
    close(&unit, "dq_corr", &nums(&base, "dq_corr"), 1e-12);
    close(&unit, "q_dot", &nums(&base, "q_dot"), 1e-12);
    let w = with("1,10,1,10");
    let j = matrix(&w, "jacobian");
    // Still J q_dot = V, a different q_dot, the same verdict, the same V_r.
    let jq = mat_vec(&j, &nums(&w, "q_dot"));
    for (a, b) in jq.iter().zip([1.0, 2.0, 0.873]) {
        assert!((a - b).abs() < 1e-9);
    }
    let diff: f64 = nums(&w, "q_dot")
        .iter()
        .zip(nums(&base, "q_dot"))
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(diff > 1e-3, "weights had no effect");
    // Eq. 12: the weighted solution minimises q_dot^T W^-1 q_dot, the plain one |q_dot|.
    let weights = [1.0, 10.0, 1.0, 10.0];
    let wnorm = |v: &Value| -> f64 {
        nums(v, "q_dot")
            .iter()
            .zip(weights)
            .map(|(q, w)| q * q / w)
            .sum()
    };
    let norm = |v: &Value| -> f64 { nums(v, "q_dot").iter().map(|q| q * q).sum() };
    assert!(wnorm(&w) < wnorm(&base) - 1e-6);
    assert!(norm(&base) < norm(&w) - 1e-6);
    assert_eq!(w["verdict"], "full");
    close(&w, "v_r", &[1.0, 2.0, 0.873], 1e-9);
}

#[test]
fn lambda_moves_q_dot_in_the_null_space() {
    let base = recover("1,2,0.873", &["d=5"]);
    let mut a = vec!["recover", "paper-3prpr"];
    a.extend(TABLE_1);
    a.extend([
        "--twist",
        "1,2,0.873",
        "--fail",
        "d=5",
        "--lambda",
        "0,0,0,0",
    ]);
    close(&json(&a), "q_dot", &nums(&base, "q_dot"), 1e-12);
    *a.last_mut().unwrap() = "1,-1,0.5,2";
    let v = json(&a);
    let q = nums(&v, "q_dot");
    let q0 = nums(&base, "q_dot");
    assert!(
        q.iter().zip(&q0).any(|(a, b)| (a - b).abs() > 1e-3),
        "lambda had no effect"
    );
    let jq = mat_vec(&matrix(&v, "jacobian"), &q);
    for (x, y) in jq.iter().zip([1.0, 2.0, 0.873]) {
        assert!((x - y).abs() < 1e-9, "J q_dot(lambda) = V");
    }
    let n2 = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>();
    assert!(n2(&q) > n2(&q0), "lambda = 0 is the minimum norm");
    assert_eq!(v["verdict"], "full");
}

#[test]
fn joint_flag_holds_the_rail() {
    let base = recover("1,2,0.873", &["d=5"]);
    let mut a = vec!["recover", "paper-3prpr"];
    a.extend(TABLE_1);
    a.extend([
        "--twist",
        "1,2,0.873",
        "--fail",
        "d=5",
        "--joint",
        "1.d=0.3",
    ]);
    let v = json(&a);
    let (q, q0) = (nums(&v, "q"), nums(&base, "q"));
    assert_eq!(q[0], 0.3);
    assert!(
        (q[2] - q0[2]).abs() > 1e-3,
        "l changes with the rail: {q:?} vs {q0:?}"
    );
    assert!(matrix(&v, "jacobian") != matrix(&base, "jacobian"));
    // The rail of another leg does not touch leg 1; negative values as typed.
    *a.last_mut().unwrap() = "2.d=-0.3";
    let w = json(&a);
    assert_eq!(nums(&w, "q"), q0);
    a.push("--joint");
    a.push("1.1=0.3");
    assert_eq!(nums(&json(&a), "q"), q);
}

#[test]
fn negative_values_as_people_type_them() {
    let v = json(&[
        "recover",
        "paper-3prpr",
        "--pose",
        "-0.5,-0.2,-10",
        "--twist",
        "-1,2,0",
        "--leg",
        "1",
        "--fail",
        "1=-0.3",
    ]);
    assert_eq!(nums(&v, "q_dot_f")[0], -0.3);
}

/// Runs a bad input: exit code 2, exactly one line on stderr, no panic, nothing on stdout.
fn bad(args: &[&str], needle: &str) {
    let out = cmd().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "{args:?}: one line, got:\n{stderr}"
    );
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{stderr}"
    );
    assert!(
        stderr.contains(needle),
        "{args:?}: '{needle}' not in {stderr}"
    );
    assert!(
        out.stdout.is_empty(),
        "{args:?}: stdout {:?}",
        String::from_utf8_lossy(&out.stdout)
    );
}

fn rec(extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "recover",
        "paper-3prpr",
        "--pose",
        "1,0.5,-30",
        "--twist",
        "1,2,0.873",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn bad_rec(extra: &[&str], needle: &str) {
    let a = rec(extra);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    bad(&a, needle);
}

#[test]
fn bad_inputs_exit_2_with_one_line() {
    let fail = ["--leg", "1", "--fail", "d=5"];
    // Unknown model, broken path.
    bad(
        &[
            "recover",
            "nope",
            "--pose",
            "1,0.5,-30",
            "--twist",
            "1,2,0.873",
            "--leg",
            "1",
            "--fail",
            "1=0",
        ],
        "nope",
    );
    bad(
        &[
            "recover",
            "/no/such/file.toml",
            "--pose",
            "0,0,0",
            "--twist",
            "1,0,0",
            "--leg",
            "1",
            "--fail",
            "1=0",
        ],
        "/no/such/file.toml",
    );
    bad(&["check", "nope"], "built-in models");
    // Malformed numbers, NaN, inf, wrong counts.
    for (flag, value, needle) in [
        ("--pose", "1,x,-30", "--pose"),
        ("--pose", "1,nan,-30", "not a finite number"),
        ("--pose", "1,inf,-30", "not a finite number"),
        ("--pose", "1,0.5", "expected 3"),
        ("--pose", "1,0.5,-30,4", "expected 3"),
        ("--twist", "1,2", "--twist: expected 3"),
        ("--twist", "1,,2", "--twist"),
        ("--twist", "1,2,NaN", "--twist"),
        ("--twist", "1e999,0,0", "--twist"),
    ] {
        let mut a = vec![
            "recover",
            "paper-3prpr",
            "--pose",
            "1,0.5,-30",
            "--twist",
            "1,2,0.873",
        ];
        let k = a.iter().position(|x| *x == flag).unwrap();
        a[k + 1] = value;
        a.extend(fail);
        bad(&a, needle);
    }
    bad_rec(
        &["--leg", "1", "--fail", "d=abc"],
        "--fail: 'abc' is not a number",
    );
    bad_rec(&["--leg", "1", "--fail", "d=nan"], "--fail");
    bad_rec(&["--leg", "1", "--fail", "d=inf"], "--fail");
    bad_rec(&["--leg", "1", "--fail", "d"], "JOINT=VALUE");
    // Joints and legs that do not exist, unknown names, duplicates.
    bad_rec(
        &["--leg", "4", "--fail", "d=5"],
        "--leg: leg 4 does not exist",
    );
    bad_rec(
        &["--leg", "0", "--fail", "d=5"],
        "--leg: leg 0 does not exist",
    );
    bad_rec(&["--fail", "4.d=5"], "leg 4 does not exist");
    bad_rec(
        &["--leg", "1", "--fail", "5=1"],
        "joint 5 does not exist on leg 1",
    );
    bad_rec(&["--leg", "1", "--fail", "0=1"], "joint 0 does not exist");
    bad_rec(
        &["--leg", "1", "--fail", "gamma=1"],
        "no joint 'gamma' on leg 1",
    );
    bad_rec(&["--fail", "d=5"], "names no leg");
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--fail", "1=3"],
        "given twice",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--fail", "1.d=3"],
        "given twice",
    );
    // Redundant-joint values.
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--joint", "1.alpha=0.3"],
        "not redundant",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--joint", "1.d=abc"],
        "--joint",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--joint", "d=0.3"],
        "--joint",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--joint", "9.d=0.3"],
        "leg 9 does not exist",
    );
    // Weights and lambda.
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--weights", "1,0,1,1"],
        "--weights: 0 is not positive",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--weights", "1,-2,1,1"],
        "--weights: -2 is not positive",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--weights", "1,1,1"],
        "--weights: leg 1 has 4 joints, got 3",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--weights", "1,1,1,nan"],
        "--weights",
    );
    bad_rec(
        &["--leg", "1", "--fail", "d=5", "--lambda", "1,1"],
        "--lambda: leg 1 has 4 joints",
    );
    // Regression (bug: overflowing results printed as JSON `null`): an error instead.
    bad_rec(
        &["--leg", "1", "--fail", "l=1.7e308", "--json"],
        "overflows",
    );
    // Unreachable pose.
    bad(
        &[
            "recover", "3rrr", "--pose", "5,0,0", "--twist", "1,0,0", "--leg", "1", "--fail", "1=0",
        ],
        "--pose: pose is out of reach of leg 1",
    );
    bad(
        &[
            "recover",
            "3rrr",
            "--pose",
            "-0.55,0,0",
            "--twist",
            "1,0,0",
            "--leg",
            "1",
            "--fail",
            "1=0",
        ],
        "leg 2",
    );
}

/// Regression (bug: clap's own errors were several lines): a flag clap rejects, a
/// missing argument or an unknown subcommand is one line with exit code 2 as well.
#[test]
fn clap_errors_are_one_line() {
    bad_rec(&["--leg", "-1", "--fail", "d=5"], "--leg");
    bad_rec(&["--leg", "abc", "--fail", "d=5"], "--leg");
    bad_rec(&["--leg", "1"], "--fail");
    bad_rec(&["--leg", "1", "--fail", "d=5", "--bogus"], "--bogus");
    bad(&["recover", "paper-3prpr"], "--pose");
    bad(&["frobnicate"], "frobnicate");
    // Help and version still print normally.
    let help = run_ok(&["recover", "--help"]);
    assert!(help.contains("--fail"));
    assert!(run_ok(&["--version"]).starts_with("parafault"));
}

#[test]
fn bad_model_files_exit_2_naming_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let syntax = write("syntax.toml", "name = \"x\"\ndimension = 3\n[[legs]\n");
    bad(&["check", &syntax], "syntax.toml:3:");
    let unknown = write("unknown.toml", "name = \"x\"\ndimension = 3\ncolour = 2\n");
    bad(&["check", &unknown], "colour");
    let text = parafault::model::builtin("paper-3rpr").unwrap().replacen(
        "axis = [-1.0, 0.0]",
        "axis = [0.0, 0.0]",
        1,
    );
    let zero = write("zero.toml", &text);
    bad(&["check", &zero], "legs[1].joints[2].axis");
    bad(
        &[
            "recover", &zero, "--pose", "0,0,0", "--twist", "1,0,0", "--leg", "1", "--fail", "1=0",
        ],
        "zero length",
    );
    let nan = write(
        "nan.toml",
        &parafault::model::builtin("3rrr")
            .unwrap()
            .replacen("home = -0.3721", "home = nan", 1),
    );
    bad(&["check", &nan], "legs[1].joints[1].home");
    // Regression (bug: an unreachable home pose was reported as "home_pose: ..." without
    // the file): the message names file, key and fix.
    let far = write(
        "far.toml",
        &parafault::model::builtin("3rrr").unwrap().replacen(
            "home_pose = [0.0, 0.0, 0.0]",
            "home_pose = [3.0, 0.0, 0.0]",
            1,
        ),
    );
    let out = cmd().args(["check", &far]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("far.toml: key `home_pose`: pose is out of reach of leg 1")
            && stderr.contains("give a pose"),
        "{stderr}"
    );
    let dir_path = dir.path().to_str().unwrap().to_string();
    bad(&["check", &dir_path], &dir_path);
}

#[test]
fn closed_stdout_does_not_panic() {
    // `parafault recover ... | head -1`, through a shell as a person types it.
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' recover paper-3prpr --pose 1,0.5,-30 --twist 1,2,0.873 --leg 1 --fail d=5 | head -1",
            env!("CARGO_BIN_EXE_parafault")
        ))
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.is_empty(), "{stderr}");
    // And with stdout closed before the first line is written.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_parafault"))
        .args(["check", "paper-3prpr"])
        .env("RUST_BACKTRACE", "1")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(out.status.code(), Some(101), "{stderr}");
}

/// Pieces people (and scripts) put in flag values.
fn flag_value() -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    prop_oneof![
        "[-0-9.,=a-z]{0,12}",
        "\\PC{0,8}",
        Just("1,0.5,-30".to_string()),
        Just("1,2,0.873".to_string()),
        Just("d=5".to_string()),
        Just("1.d=0.3".to_string()),
        Just("2.alpha=jam".to_string()),
        Just("9.9=9".to_string()),
        Just("1e308,1e308,1e308".to_string()),
        Just("=".to_string()),
        Just(".=".to_string()),
        Just("1..d=1".to_string()),
        Just("-0,-0,-0".to_string()),
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(48),
        failure_persistence: None,
        ..proptest::prelude::ProptestConfig::default()
    })]

    /// Whatever the flag values, `recover` exits 0 with output, or 2 with one line on
    /// stderr; never a panic.
    #[test]
    fn random_flag_values_never_panic(
        model in proptest::sample::select(vec!["paper-3prpr", "paper-3rpr", "3rrr"]),
        pose in flag_value(), twist in flag_value(), fail in flag_value(),
        leg in proptest::option::of("[-0-9a-z]{0,3}"),
        extra in proptest::option::of((proptest::sample::select(vec!["--joint", "--weights", "--lambda"]), flag_value())),
        as_json in proptest::bool::ANY,
    ) {
        let mut c = cmd();
        c.args(["recover", model, "--pose", &pose, "--twist", &twist, "--fail", &fail]);
        if let Some(l) = &leg {
            c.args(["--leg", l]);
        }
        if let Some((flag, value)) = &extra {
            c.args([*flag, value.as_str()]);
        }
        if as_json {
            c.arg("--json");
        }
        let out = c.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        proptest::prop_assert!(!stderr.contains("panicked"), "{}", stderr);
        match out.status.code() {
            Some(0) => {
                proptest::prop_assert!(!out.stdout.is_empty());
                if as_json {
                    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
                    proptest::prop_assert!(!v.to_string().contains("null"), "{}", v);
                }
            }
            Some(2) => proptest::prop_assert_eq!(stderr.lines().count(), 1, "{}", stderr),
            other => proptest::prop_assert!(false, "exit {:?}: {}", other, stderr),
        }
    }
}

/// At an actuation singularity `recover` warns on stderr, but only once every flag is
/// read: a bad flag there is still exit 2 with one line (found by
/// `random_flag_values_never_panic`).
#[test]
fn warning_at_a_singular_pose_waits_for_the_flags() {
    let args = [
        "recover",
        "paper-3prpr",
        "--pose",
        "0,0,0",
        "--twist",
        "1,2,0.873",
        "--fail",
        "1.d=5",
    ];
    let out = cmd().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("uncontrolled at this pose"), "{stderr}");
    let out = cmd().args(args).args(["--weights", ""]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--weights"), "{stderr}");
}
