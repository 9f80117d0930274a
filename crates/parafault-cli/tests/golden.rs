//! Golden outputs: a fixed list of commands (each subcommand, planar and spatial, tables,
//! `--json`, map files, simulate files, exit-2 messages) compared byte for byte with the
//! outputs recorded in `tests/golden/` before the "one engine" refactor. A change that
//! alters any CLI output must re-record them on purpose:
//!
//!     PARAFAULT_BLESS=1 cargo test -p parafault-cli --test golden
//!
//! and the diff of `tests/golden/` is then part of the review.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;

/// One recorded case: a name (its folder under `tests/golden/`) and the commands it runs,
/// in order, in one scratch directory (written `{out}` in the arguments).
struct Case {
    name: &'static str,
    steps: &'static [&'static [&'static str]],
}

const P3: &str = "paper-3prpr";

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "models",
            steps: &[&["models"]],
        },
        Case {
            name: "check-3prpr",
            steps: &[&["check", P3]],
        },
        Case {
            name: "check-3rrr",
            steps: &[&["check", "3rrr"]],
        },
        Case {
            name: "check-6pups",
            steps: &[&["check", "redundant-6pups"]],
        },
        Case {
            name: "recover-case1",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2,0.873",
                "--leg",
                "1",
                "--fail",
                "d=5",
            ]],
        },
        Case {
            name: "recover-case1-json",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2,0.873",
                "--leg",
                "1",
                "--fail",
                "d=5",
                "--json",
            ]],
        },
        Case {
            name: "recover-case2",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2,0.873",
                "--leg",
                "1",
                "--fail",
                "alpha=0",
                "--fail",
                "beta=0",
            ]],
        },
        Case {
            name: "recover-case4-json",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,0,0.873",
                "--leg",
                "1",
                "--fail",
                "d=0.4",
                "--fail",
                "alpha=0",
                "--json",
            ]],
        },
        Case {
            name: "recover-multileg",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "0.2,0.1,-20",
                "--twist",
                "0.5,-0.3,0.2",
                "--fail",
                "1.d=jam",
                "--fail",
                "2.alpha=0.3",
            ]],
        },
        Case {
            name: "recover-multileg-json",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "0.2,0.1,-20",
                "--twist",
                "0.5,-0.3,0.2",
                "--fail",
                "1.d=jam",
                "--fail",
                "2.alpha=0.3",
                "--json",
            ]],
        },
        Case {
            name: "recover-weights-lambda-json",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2,0.873",
                "--leg",
                "1",
                "--fail",
                "d=5",
                "--weights",
                "1,2,3,4",
                "--lambda",
                "0.1,0,0,0.2",
                "--json",
            ]],
        },
        Case {
            name: "recover-limit",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "0,-1.5,-30",
                "--twist",
                "1,1,0",
                "--leg",
                "1",
                "--fail",
                "d=jam",
                "--limit",
                "l=0.8",
            ]],
        },
        Case {
            name: "recover-limit-json",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "0,-1.5,-30",
                "--twist",
                "1,1,0",
                "--leg",
                "1",
                "--fail",
                "d=jam",
                "--limit",
                "l=0.8",
                "--json",
            ]],
        },
        Case {
            name: "recover-3rpr-json",
            steps: &[&[
                "recover",
                "paper-3rpr",
                "--pose",
                "0.1,0.2,-25",
                "--twist",
                "0.3,0.1,0.2",
                "--fail",
                "1.l=jam",
                "--json",
            ]],
        },
        Case {
            name: "recover-6pups",
            steps: &[&[
                "recover",
                "redundant-6pups",
                "--pose",
                "0.02,-0.03,1,2,-3,5",
                "--twist",
                "0.1,0,0.05,0,0,0.2",
                "--fail",
                "1.l=jam",
            ]],
        },
        Case {
            name: "recover-6pups-json",
            steps: &[&[
                "recover",
                "redundant-6pups",
                "--pose",
                "0.02,-0.03,1,2,-3,5",
                "--twist",
                "0.1,0,0.05,0,0,0.2",
                "--fail",
                "1.l=jam",
                "--fail",
                "3.r=0.1",
                "--json",
            ]],
        },
        Case {
            name: "inspect-3prpr",
            steps: &[&[
                "inspect",
                P3,
                "--pose",
                "0,-1.5,-30",
                "--twist",
                "1,1,0",
                "--failures",
                "1",
            ]],
        },
        Case {
            name: "inspect-3prpr-json",
            steps: &[&[
                "inspect",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2,0.873",
                "--json",
            ]],
        },
        Case {
            name: "inspect-3rrr",
            steps: &[&["inspect", "3rrr", "--pose", "0.05,0.02,10"]],
        },
        Case {
            name: "inspect-stewart-json",
            steps: &[&[
                "inspect",
                "stewart-6ups",
                "--pose",
                "0.05,0,1,0,5,10",
                "--twist",
                "0.1,0,0.05,0,0,0.2",
                "--json",
            ]],
        },
        Case {
            name: "simulate-3prpr",
            steps: &[&[
                "simulate",
                P3,
                "--path",
                "circle:0,0,0.25,-60",
                "--duration",
                "2",
                "--dt",
                "0.05",
                "--fail",
                "1.l=jam@1",
                "--compare",
                "--out",
                "{out}/sim",
            ]],
        },
        Case {
            name: "simulate-3prpr-free",
            steps: &[&[
                "simulate",
                P3,
                "--path",
                "line:0,0,-30,0.2,0.1,-20",
                "--duration",
                "1",
                "--dt",
                "0.05",
                "--fail",
                "2.d=free@0.5",
                "--out",
                "{out}/sim",
            ]],
        },
        Case {
            name: "simulate-6pups",
            steps: &[&[
                "simulate",
                "redundant-6pups",
                "--path",
                "line:0,0,1,0,0,0,0.1,0.05,1.1,5,-5,10",
                "--duration",
                "1",
                "--dt",
                "0.05",
                "--fail",
                "1.l=jam@0.5",
                "--out",
                "{out}/sim",
            ]],
        },
        Case {
            name: "map-3prpr",
            steps: &[&[
                "map",
                P3,
                "--x",
                "-1.5:1.5:13",
                "--y",
                "-1.2:1.2:11",
                "--phi",
                "-30",
                "--twist",
                "1,2,0.873",
                "--per-set",
                "--out",
                "{out}/map",
                "--threads",
                "1",
            ]],
        },
        Case {
            name: "map-3prpr-limits",
            steps: &[&[
                "map",
                "docs/paper-3prpr-limited.toml",
                "--x",
                "-1:1:5",
                "--y",
                "-1:1:4",
                "--phi",
                "-30",
                "--twist",
                "1,2,0.873",
                "--limits",
                "--out",
                "{out}/map",
                "--threads",
                "2",
            ]],
        },
        Case {
            name: "map-3prpr-notwist",
            steps: &[&[
                "map",
                P3,
                "--x",
                "-1.5:1.5:9",
                "--y",
                "-1.2:1.2:7",
                "--out",
                "{out}/map",
            ]],
        },
        Case {
            name: "map-stewart",
            steps: &[&[
                "map",
                "stewart-6ups",
                "--x",
                "-0.2:0.2:5",
                "--y",
                "-0.2:0.2:4",
                "--fix",
                "z=1,roll=2",
                "--phi",
                "5",
                "--twist",
                "0.1,0,0.05,0,0,0.2",
                "--per-set",
                "--out",
                "{out}/map",
            ]],
        },
        Case {
            name: "map-shard2",
            steps: &[&[
                "map",
                P3,
                "--x",
                "-1.5:1.5:13",
                "--y",
                "-1.2:1.2:11",
                "--phi",
                "-30",
                "--twist",
                "1,2,0.873",
                "--per-set",
                "--shard",
                "2/3",
                "--out",
                "{out}/map",
            ]],
        },
        Case {
            name: "map-merge",
            steps: &[
                &[
                    "map",
                    P3,
                    "--x",
                    "-1.5:1.5:13",
                    "--y",
                    "-1.2:1.2:11",
                    "--phi",
                    "-30",
                    "--twist",
                    "1,2,0.873",
                    "--per-set",
                    "--shard",
                    "2/2",
                    "--out",
                    "{out}/p2",
                ],
                &[
                    "map",
                    P3,
                    "--x",
                    "-1.5:1.5:13",
                    "--y",
                    "-1.2:1.2:11",
                    "--phi",
                    "-30",
                    "--twist",
                    "1,2,0.873",
                    "--per-set",
                    "--shard",
                    "1/2",
                    "--out",
                    "{out}/p1",
                ],
                &["map-merge", "{out}/p2", "{out}/p1", "--out", "{out}/merged"],
            ],
        },
        Case {
            name: "err-merge-missing",
            steps: &[
                &[
                    "map",
                    P3,
                    "--x",
                    "-1.5:1.5:13",
                    "--y",
                    "-1.2:1.2:11",
                    "--shard",
                    "1/2",
                    "--out",
                    "{out}/p1",
                ],
                &["map-merge", "{out}/p1", "--out", "{out}/merged"],
            ],
        },
        Case {
            name: "map-cable4-wrench",
            steps: &[&[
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
                "--modes",
                "broken",
                "--out",
                "{out}/map",
                "--threads",
                "1",
            ]],
        },
        Case {
            name: "map-cable4-wrench-fail",
            steps: &[&[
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
                "--wrench-fail",
                "3.l=broken",
                "--out",
                "{out}/map",
            ]],
        },
        Case {
            name: "map-cable4-wrench-box",
            steps: &[&[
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
                "--wrench-box",
                "2,2,0.2",
                "--modes",
                "broken",
                "--out",
                "{out}/map",
                "--threads",
                "1",
            ]],
        },
        Case {
            name: "statics-cable4-wrench-box",
            steps: &[
                &[
                    "statics",
                    "cable-4",
                    "--pose",
                    "0.2,0.1,5",
                    "--wrench",
                    "0,9.81,0",
                    "--wrench-box",
                    "2,2,0.2",
                ],
                &[
                    "statics",
                    "cable-4",
                    "--pose",
                    "0.2,0.1,5",
                    "--wrench",
                    "0,9.81,0",
                    "--wrench-box",
                    "2,2,0.2",
                    "--json",
                ],
                &[
                    "inspect",
                    "cable-4",
                    "--pose",
                    "0.2,0.1,5",
                    "--wrench",
                    "0,9.81,0",
                    "--wrench-box",
                    "2,2,0.2",
                ],
            ],
        },
        Case {
            name: "err-statics-wrench-box",
            steps: &[&[
                "statics",
                "cable-4",
                "--pose",
                "0,0,0",
                "--wrench",
                "0,9.81,0",
                "--wrench-box",
                "2,-2,0.2",
            ]],
        },
        Case {
            name: "err-map-wrench",
            steps: &[&[
                "map",
                "cable-4",
                "--x",
                "-1:1:3",
                "--y",
                "-1:1:3",
                "--wrench",
                "0,9.81",
                "--out",
                "{out}/map",
            ]],
        },
        Case {
            name: "err-model",
            steps: &[&[
                "recover", "nope", "--pose", "0,0,0", "--twist", "1,0,0", "--leg", "1", "--fail",
                "d=0",
            ]],
        },
        Case {
            name: "err-twist",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2",
                "--leg",
                "1",
                "--fail",
                "d=5",
            ]],
        },
        Case {
            name: "err-unreachable",
            steps: &[&["inspect", "paper-3rpr", "--pose", "40,0,0"]],
        },
        Case {
            name: "err-fail-joint",
            steps: &[&[
                "recover",
                P3,
                "--pose",
                "1,0.5,-30",
                "--twist",
                "1,2,0.873",
                "--fail",
                "1.zz=0",
            ]],
        },
        Case {
            name: "err-grid",
            steps: &[&[
                "map",
                P3,
                "--x",
                "1:0:3",
                "--y",
                "0:1:2",
                "--out",
                "{out}/map",
            ]],
        },
        Case {
            name: "err-sim-dt",
            steps: &[&[
                "simulate",
                P3,
                "--path",
                "circle:0,0,0.25,-60",
                "--duration",
                "2",
                "--dt",
                "0",
                "--out",
                "{out}/sim",
            ]],
        },
    ]
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Everything a case produced: `stdout`, `stderr`, `code`, and every file of its output
/// directories (sorted relative paths).
fn run(case: &Case, scratch: &Path) -> Vec<(String, Vec<u8>)> {
    let (mut stdout, mut stderr, mut codes) = (Vec::new(), Vec::new(), String::new());
    for step in case.steps {
        let args: Vec<String> = step
            .iter()
            .map(|a| a.replace("{out}", &scratch.display().to_string()))
            .collect();
        let out = Command::cargo_bin("parafault")
            .unwrap()
            .current_dir(repo_root())
            .args(&args)
            .output()
            .unwrap();
        stdout.extend(normalize(&out.stdout, scratch));
        stderr.extend(normalize(&out.stderr, scratch));
        codes.push_str(&format!("{}\n", out.status.code().unwrap_or(-1)));
    }
    let mut files = vec![
        ("stdout".to_string(), stdout),
        ("stderr".to_string(), stderr),
        ("code".to_string(), codes.into_bytes()),
    ];
    let mut found = Vec::new();
    collect(scratch, scratch, &mut found);
    found.sort();
    for rel in found {
        let bytes = fs::read(scratch.join(&rel)).unwrap();
        if rel.ends_with(".png") {
            // Rasters are large: their length and a 64-bit FNV-1a hash of every byte
            // stand for them (any changed byte changes the hash).
            let digest = format!("{} bytes, fnv1a64 {:016x}\n", bytes.len(), fnv1a64(&bytes));
            files.push((format!("files/{rel}.digest"), digest.into_bytes()));
        } else {
            files.push((format!("files/{rel}"), bytes));
        }
    }
    files
}

/// Console text without what changes from run to run: the scratch directory's path
/// (written `{out}`) and the wall-clock figures of `map` ("0.216 s, 50303.1 ns per
/// evaluation" becomes "{time}").
fn normalize(bytes: &[u8], scratch: &Path) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes).replace(&scratch.display().to_string(), "{out}");
    let mut out = String::new();
    for line in text.split_inclusive('\n') {
        let marker = " ns per evaluation";
        match (line.find("each: "), line.find(marker)) {
            (Some(a), Some(b)) if a < b => {
                out.push_str(&line[..a + 6]);
                out.push_str("{time}");
                out.push_str(&line[b + marker.len()..]);
            }
            _ => out.push_str(line),
        }
    }
    out.into_bytes()
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn collect(root: &Path, dir: &Path, out: &mut Vec<String>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            collect(root, &p, out);
        } else {
            out.push(p.strip_prefix(root).unwrap().display().to_string());
        }
    }
}

#[test]
fn every_cli_output_is_unchanged() {
    let bless = std::env::var_os("PARAFAULT_BLESS").is_some();
    let mut failures = Vec::new();
    for case in cases() {
        let scratch = tempfile::tempdir().unwrap();
        let got = run(&case, scratch.path());
        let dir = golden_dir().join(case.name);
        if bless {
            let _ = fs::remove_dir_all(&dir);
            for (rel, bytes) in &got {
                let p = dir.join(rel);
                fs::create_dir_all(p.parent().unwrap()).unwrap();
                fs::write(p, bytes).unwrap();
            }
            continue;
        }
        let mut want = Vec::new();
        collect(&dir, &dir, &mut want);
        want.sort();
        let mut got_names: Vec<String> = got.iter().map(|(n, _)| n.clone()).collect();
        got_names.sort();
        if want != got_names {
            failures.push(format!(
                "{}: files {:?} recorded, {:?} now",
                case.name, want, got_names
            ));
            continue;
        }
        for (rel, bytes) in &got {
            let recorded = fs::read(dir.join(rel)).unwrap();
            if &recorded != bytes {
                failures.push(format!("{}: {} differs", case.name, rel));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "golden outputs changed:\n{}",
        failures.join("\n")
    );
}
