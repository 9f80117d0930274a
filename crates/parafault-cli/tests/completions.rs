//! `parafault completions` and `parafault man` (issue 13, first hour): generated from the
//! clap definitions, so they must name every subcommand and flag `--help` knows.

use std::time::Duration;

use assert_cmd::Command;

const SUBCOMMANDS: [&str; 7] = [
    "models",
    "check",
    "recover",
    "inspect",
    "simulate",
    "map",
    "map-merge",
];

fn parafault() -> Command {
    let mut c = Command::cargo_bin("parafault").unwrap();
    c.timeout(Duration::from_secs(60));
    c
}

fn stdout(args: &[&str]) -> String {
    let out = parafault().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn completion_scripts_name_every_subcommand_and_flag() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let script = stdout(&["completions", shell]);
        for sub in SUBCOMMANDS {
            assert!(script.contains(sub), "{shell}: no {sub}");
        }
        for flag in ["twist", "fail", "weights", "shard", "per-set"] {
            assert!(script.contains(flag), "{shell}: no --{flag}");
        }
    }
}

#[test]
fn an_unknown_shell_exits_2() {
    let out = parafault().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tcsh"));
}

#[test]
fn man_page_on_stdout_is_roff_for_parafault_1() {
    // roff writes every hyphen as `\-`.
    let page = stdout(&["man"]).replace("\\-", "-");
    assert!(page.contains(".TH parafault 1"), "{page}");
    for sub in SUBCOMMANDS {
        assert!(page.contains(sub), "no {sub}");
    }
}

#[test]
fn man_out_writes_one_page_per_subcommand_and_leaves_other_files() {
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("ls.1");
    std::fs::write(&other, "not ours").unwrap();
    let out = dir.path().display().to_string();
    stdout(&["man", "--out", &out]);
    let page = std::fs::read_to_string(dir.path().join("parafault-recover.1"))
        .unwrap()
        .replace("\\-", "-");
    assert!(page.contains(".TH parafault-recover 1"), "{page}");
    assert!(page.contains("twist"));
    for sub in SUBCOMMANDS {
        assert!(
            dir.path().join(format!("parafault-{sub}.1")).is_file(),
            "{sub}"
        );
    }
    assert!(dir.path().join("parafault.1").is_file());
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "not ours");
    // Nothing else was left behind (no temporary files).
    let n = std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(
        n,
        1 + 1 + SUBCOMMANDS.len() + 2,
        "completions.1 and man.1 included"
    );
}

#[test]
fn help_shows_examples() {
    let help = stdout(&["--help"]);
    assert!(help.contains("Examples:"));
    assert!(help.contains("parafault recover paper-3prpr"));
}

#[test]
fn too_many_threads_exits_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    let o = parafault()
        .args([
            "map",
            "paper-3rpr",
            "--x",
            "0:1:2",
            "--y",
            "0:1:2",
            "--threads",
            "5000",
            "--out",
            &out,
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--threads"), "{err}");
    assert!(!dir.path().join("o").exists());
}
