//! Regression tests for the output-directory and stdout defects of the adversarial pass
//! (issue 13, items 4 and 5): `--out` written whole or not at all, refused before anything
//! is touched when it cannot be, cleaned up after a signal, runs on one `--out` in turn;
//! write errors on stdout are not ignored.

use std::fs;
use std::path::Path;
use std::process::{Command as StdCommand, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::cargo::cargo_bin;
use assert_cmd::Command;

const SMALL: &[&str] = &[
    "map",
    "paper-3prpr",
    "--x",
    "-1:1:5",
    "--y",
    "-1:1:4",
    "--threads",
    "1",
];

fn map_into(dir: &Path, out: &str) -> assert_cmd::assert::Assert {
    Command::cargo_bin("parafault")
        .unwrap()
        .current_dir(dir)
        .args(SMALL)
        .args(["--out", out])
        .assert()
}

/// Names in `dir` that start with a dot (temporary and old directories; nothing else is
/// ever left beside an output).
fn hidden(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

#[test]
fn out_naming_a_regular_file_is_refused_and_the_file_untouched() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("results"), "my data").unwrap();
    let a = map_into(dir.path(), "results").code(2);
    assert!(stderr_of(&a).contains("--out"), "{}", stderr_of(&a));
    assert_eq!(
        fs::read_to_string(dir.path().join("results")).unwrap(),
        "my data"
    );
    assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
}

#[test]
fn out_dot_dotdot_and_root_are_refused_without_leftovers() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    fs::create_dir(&sub).unwrap();
    for out in [".", "..", "/", "a/.."] {
        let a = map_into(&sub, out).code(2);
        assert_eq!(stderr_of(&a).lines().count(), 1, "{out}: {}", stderr_of(&a));
        assert!(hidden(&sub).is_empty(), "{out}: {:?}", hidden(&sub));
        assert!(
            hidden(dir.path()).is_empty(),
            "{out}: {:?}",
            hidden(dir.path())
        );
    }
}

#[test]
fn out_symlinks_dangling_looping_or_not_are_refused_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::create_dir(d.join("real")).unwrap();
    fs::write(d.join("real/keep.txt"), "x").unwrap();
    std::os::unix::fs::symlink("real", d.join("link")).unwrap();
    std::os::unix::fs::symlink("missing", d.join("dangling")).unwrap();
    std::os::unix::fs::symlink("loop2", d.join("loop1")).unwrap();
    std::os::unix::fs::symlink("loop1", d.join("loop2")).unwrap();
    for out in ["link", "dangling", "loop1"] {
        let a = map_into(d, out).code(2);
        assert!(
            stderr_of(&a).contains("symbolic link"),
            "{out}: {}",
            stderr_of(&a)
        );
        assert!(fs::symlink_metadata(d.join(out))
            .unwrap()
            .file_type()
            .is_symlink());
    }
    assert_eq!(fs::read_to_string(d.join("real/keep.txt")).unwrap(), "x");
    assert!(hidden(d).is_empty(), "{:?}", hidden(d));
}

#[test]
fn replacing_an_existing_out_leaves_no_old_or_temporary_directory() {
    let dir = tempfile::tempdir().unwrap();
    map_into(dir.path(), "o").success();
    fs::write(dir.path().join("o/stale.txt"), "from before").unwrap();
    map_into(dir.path(), "o").success();
    assert!(!dir.path().join("o/stale.txt").exists());
    assert!(dir.path().join("o/map.csv").exists());
    assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
}

#[test]
fn stale_temporary_directories_of_dead_processes_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    // A process that has exited (and been reaped): its pid is free.
    let mut child = StdCommand::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    let stale = dir.path().join(format!(".o.tmp-{pid}-abcdef"));
    fs::create_dir(&stale).unwrap();
    fs::write(stale.join("map.csv"), "half").unwrap();
    let old = dir.path().join(format!(".o.old-{pid}"));
    fs::create_dir(&old).unwrap();
    map_into(dir.path(), "o").success();
    assert!(!stale.exists() && !old.exists(), "{:?}", hidden(dir.path()));
}

#[test]
fn two_runs_on_one_out_take_turns() {
    let dir = tempfile::tempdir().unwrap();
    let spawn = || {
        StdCommand::new(cargo_bin("parafault"))
            .current_dir(dir.path())
            .args(SMALL)
            .args(["--out", "o"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let runs: Vec<_> = (0..4).map(|_| spawn()).collect();
    for r in runs {
        let out = r.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(dir.path().join("o/map.csv").exists());
    assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
}

#[test]
fn sigterm_and_sigint_remove_the_temporary_directory_and_keep_the_old_output() {
    for signal in [libc::SIGTERM, libc::SIGINT] {
        let dir = tempfile::tempdir().unwrap();
        map_into(dir.path(), "o").success();
        let before = fs::read(dir.path().join("o/map.csv")).unwrap();
        // A slow run: every failure set solved within velocity limits on a large grid.
        let model =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/paper-3prpr-limited.toml");
        let mut child = StdCommand::new(cargo_bin("parafault"))
            .current_dir(dir.path())
            .arg("map")
            .arg(&model)
            .args(["--x", "-1:1:300", "--y", "-1:1:300", "--phi", "-30"])
            .args([
                "--twist",
                "1,2,0.873",
                "--limits",
                "--threads",
                "1",
                "--out",
                "o",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while hidden(dir.path()).is_empty() {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "no temporary directory"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(200));
        // SAFETY: signalling our own child process.
        unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "signal {signal}");
        assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
        assert_eq!(fs::read(dir.path().join("o/map.csv")).unwrap(), before);
    }
}

#[test]
fn a_full_disk_on_stdout_is_an_error_not_a_silent_empty_result() {
    let full = fs::File::options().write(true).open("/dev/full").unwrap();
    let out = StdCommand::new(cargo_bin("parafault"))
        .args(["inspect", "paper-3prpr", "--pose", "0,-1.5,-30", "--json"])
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot write to standard output"), "{err}");
}

#[test]
fn a_closed_pipe_on_stdout_still_exits_quietly() {
    let mut child = StdCommand::new(cargo_bin("parafault"))
        .args(["inspect", "stewart-6ups", "--pose", "0,0,1,0,0,0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty());
}
