//! Helpers shared by the CLI integration tests (each `tests/*.rs` is its own crate and
//! uses the part it needs, hence the `dead_code` allowance).
#![allow(dead_code)]

use assert_cmd::Command;
use serde_json::Value;

/// The `parafault` binary built for these tests.
pub fn parafault() -> Command {
    Command::cargo_bin("parafault").expect("the parafault binary is built for the tests")
}

/// Runs `parafault ARGS` (the caller passes `--json`), asserts success and parses stdout.
pub fn json(args: &[&str]) -> Value {
    let out = parafault().args(args).output().expect("parafault runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON value")
}

/// A JSON array of numbers.
pub fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

/// `parafault ARGS` is bad input: exit code 2 and one line on stderr containing `needle`
/// (the flag or model key it names).
pub fn bad(args: &[&str], needle: &str) {
    let out = parafault().args(args).output().expect("parafault runs");
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
}

/// Runs `parafault map-merge PARTS... --out OUT` and returns its output.
pub fn map_merge<P: AsRef<std::ffi::OsStr>>(
    parts: impl IntoIterator<Item = P>,
    out: &std::path::Path,
) -> std::process::Output {
    parafault()
        .arg("map-merge")
        .args(parts)
        .arg("--out")
        .arg(out)
        .output()
        .expect("parafault runs")
}
