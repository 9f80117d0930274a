//! `parafault map --grid`: N-D grids over any pose coordinates. The shorthand
//! `--x --y --phi --fix` and the same grid as `--grid` write identical files; an N-D map
//! is the x-y maps of its slices, row for row (first axis fastest); bad grids exit 2 with
//! one line naming `--grid`.

use std::path::Path;
use std::process::Command;

use assert_cmd::prelude::*;

fn map(model: &str, out: &Path, args: &[&str]) -> std::process::Output {
    let mut c = Command::cargo_bin("parafault").unwrap();
    c.args(["map", model, "--threads", "1", "--out"])
        .arg(out)
        .args(args);
    c.output().unwrap()
}

fn ok(o: std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_shorthand_and_grid_write_identical_files() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    ok(map(
        "redundant-6pups",
        &a,
        &[
            "--x",
            "-0.1:0.1:3",
            "--y",
            "-0.1:0.1:2",
            "--phi",
            "5",
            "--fix",
            "z=1.05,roll=3",
        ],
    ));
    ok(map(
        "redundant-6pups",
        &b,
        &["--grid", "x=-0.1:0.1:3,y=-0.1:0.1:2,z=1.05,roll=3,yaw=5"],
    ));
    assert!(!a.join("fault_tolerant_by_axis.png").exists());
    for f in ["map.csv", "summary.json"] {
        assert_eq!(text(&a.join(f)), text(&b.join(f)), "{f}");
    }
    assert_eq!(
        std::fs::read(a.join("map.parquet")).unwrap(),
        std::fs::read(b.join("map.parquet")).unwrap()
    );
}

#[test]
fn an_nd_map_is_its_x_y_slices_first_axis_fastest() {
    let d = tempfile::tempdir().unwrap();
    let nd = d.path().join("nd");
    ok(map(
        "redundant-6pups",
        &nd,
        &[
            "--grid",
            "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,pitch=-8:8:2",
            "--twist",
            "0.1,0,0.05,0,0,0.2",
        ],
    ));
    assert!(nd.join("fault_tolerant_by_axis.png").exists());
    let rows = text(&nd.join("map.csv"));
    let mut lines = rows.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("x,y,phi,z,roll,pitch,reachable,"),
        "{header}"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 3 * 2 * 2 * 2);
    let mut k = 0;
    for pitch in [-8.0f64, 8.0] {
        for z in ["0.9", "1.1"] {
            let slice = d.path().join(format!("s{k}"));
            ok(map(
                "redundant-6pups",
                &slice,
                &[
                    "--x",
                    "-0.1:0.1:3",
                    "--y",
                    "-0.05:0.05:2",
                    "--fix",
                    &format!("z={z},pitch={pitch}"),
                    "--twist",
                    "0.1,0,0.05,0,0,0.2",
                ],
            ));
            let s = text(&slice.join("map.csv"));
            for (i, line) in s.lines().skip(1).enumerate() {
                let f: Vec<&str> = line.split(',').collect();
                let g: Vec<&str> = rows[k * 6 + i].split(',').collect();
                // x, y, phi (yaw) then the measures; the N-D row adds z, roll, pitch
                assert_eq!(&g[..3], &f[..3]);
                assert_eq!(g[3].parse::<f64>().unwrap(), z.parse::<f64>().unwrap());
                assert_eq!(g[4], "0.0");
                assert_eq!(g[5].parse::<f64>().unwrap(), pitch.to_radians());
                assert_eq!(&g[6..], &f[3..], "row {}", k * 6 + i);
            }
            k += 1;
        }
    }
    let s: serde_json::Value = serde_json::from_str(&text(&nd.join("summary.json"))).unwrap();
    let m = &s["workspace"]["marginals"];
    assert_eq!(m.as_array().unwrap().len(), 4);
    assert_eq!(m[3]["coordinate"], "pitch");
    let poses: u64 = m[2]["reachable"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(poses, s["reachable"].as_u64().unwrap());
}

#[test]
fn a_planar_grid_over_phi_equals_its_phi_slices() {
    let d = tempfile::tempdir().unwrap();
    let nd = d.path().join("nd");
    ok(map(
        "paper-3prpr",
        &nd,
        &[
            "--grid",
            "x=-1.5:1.5:5,y=-1.2:1.2:4,phi=-30:30:3",
            "--twist",
            "1,2,0.873",
        ],
    ));
    let rows = text(&nd.join("map.csv"));
    let rows: Vec<&str> = rows.lines().skip(1).collect();
    for (k, phi) in ["-30", "0", "30"].iter().enumerate() {
        let slice = d.path().join(format!("p{k}"));
        ok(map(
            "paper-3prpr",
            &slice,
            &[
                "--x",
                "-1.5:1.5:5",
                "--y",
                "-1.2:1.2:4",
                &format!("--phi={phi}"),
                "--twist",
                "1,2,0.873",
            ],
        ));
        let s = text(&slice.join("map.csv"));
        let want: Vec<&str> = s.lines().skip(1).collect();
        // the fast kernel (fixed phi) and the general path (phi varies) agree on the
        // verdicts and counts; the measures to rounding
        for (i, (w, g)) in want.iter().zip(&rows[k * 20..(k + 1) * 20]).enumerate() {
            let (w, g): (Vec<&str>, Vec<&str>) = (w.split(',').collect(), g.split(',').collect());
            assert_eq!(
                (w[0], w[1], w[3], w[6], w[7]),
                (g[0], g[1], g[3], g[6], g[7]),
                "{i}"
            );
            assert_eq!(
                w[2].parse::<f64>().unwrap(),
                g[2].parse::<f64>().unwrap(),
                "phi {i}"
            );
            for c in [4, 5] {
                if !w[c].is_empty() {
                    let (a, b): (f64, f64) = (w[c].parse().unwrap(), g[c].parse().unwrap());
                    assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "{i}: {a} {b}");
                }
            }
        }
    }
}

#[test]
fn bad_grids_exit_2_with_one_line_naming_grid() {
    let d = tempfile::tempdir().unwrap();
    for g in [
        "x=0:0.1:0",
        "x=0.1:0:3",
        "w=0:1:2",
        "x=0:0.1:2,x=0.05",
        "x=-1:1:10000,y=-1:1:10000,z=0.9:1.1:3",
        "z=1.0",
    ] {
        let o = map("redundant-6pups", &d.path().join("o"), &["--grid", g]);
        assert_eq!(o.status.code(), Some(2), "{g}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{g}: {err}");
        assert!(err.contains("--grid"), "{g}: {err}");
        assert!(!d.path().join("o").exists());
    }
}

const G3: &str = "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.9:1.1:2,pitch=-8:8:3";
const TWIST: &str = "0.1,0,0.05,0,0,0.2";

fn merge(parts: &[std::path::PathBuf], out: &Path) -> std::process::Output {
    Command::cargo_bin("parafault")
        .unwrap()
        .arg("map-merge")
        .args(parts)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Every file of directory `d` (recursively), by path relative to it.
fn files(d: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap() {
            let e = e.unwrap().path();
            if e.is_dir() {
                stack.push(e);
            } else {
                let rel = e.strip_prefix(d).unwrap().display().to_string();
                out.push((rel, std::fs::read(&e).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Width and height of a PNG (its IHDR chunk).
fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    let be = |k: usize| u32::from_be_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
    (be(16), be(20))
}

#[test]
fn shards_of_a_3_axis_grid_merged_in_shuffled_order_equal_a_single_run() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    ok(map(
        "redundant-6pups",
        &whole,
        &["--grid", G3, "--twist", TWIST],
    ));
    let mut parts = Vec::new();
    for i in [2, 3, 1] {
        let p = d.path().join(format!("p{i}"));
        ok(map(
            "redundant-6pups",
            &p,
            &["--grid", G3, "--twist", TWIST, "--shard", &format!("{i}/3")],
        ));
        parts.push(p);
    }
    let merged = d.path().join("merged");
    ok(merge(&parts, &merged));
    let (a, b) = (files(&whole), files(&merged));
    let names: Vec<&str> = a.iter().map(|f| f.0.as_str()).collect();
    assert!(names.contains(&"heatmaps_by_pitch.png"), "{names:?}");
    assert!(names.contains(&"fault_tolerant_by_axis.png"), "{names:?}");
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0, y.0);
        assert!(x.1 == y.1, "{} differs", x.0);
    }
    // a row whose z is not that of its pose is refused, naming the column
    let csv = parts[0].join("map.csv");
    let t = text(&csv);
    let mut lines: Vec<String> = t.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(String::from).collect();
    cells[3] = "0.95".into();
    lines[1] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let o = merge(&parts, &d.path().join("bad"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("map.csv:2: z: 0.95"), "{err}");
    assert!(!d.path().join("bad").exists());
}

#[test]
fn dataset_directories_merge_into_the_dataset_of_a_single_run() {
    let d = tempfile::tempdir().unwrap();
    let single = d.path().join("single");
    ok(map(
        "redundant-6pups",
        &single,
        &[
            "--grid", G3, "--twist", TWIST, "--format", "dataset", "--parts", "4",
        ],
    ));
    let mut parts = Vec::new();
    for i in [3, 1, 4, 2] {
        let p = d.path().join(format!("d{i}"));
        ok(map(
            "redundant-6pups",
            &p,
            &[
                "--grid",
                G3,
                "--twist",
                TWIST,
                "--format",
                "dataset",
                "--shard",
                &format!("{i}/4"),
            ],
        ));
        parts.push(p);
    }
    let merged = d.path().join("merged");
    ok(merge(&parts, &merged));
    assert_eq!(files(&single), files(&merged));
    // the whole dataset merges into itself
    let again = d.path().join("again");
    ok(merge(std::slice::from_ref(&single), &again));
    assert_eq!(files(&single), files(&again));

    let bad = |parts: &[std::path::PathBuf], want: &str| {
        let out = d.path().join("bad");
        let o = merge(parts, &out);
        assert_eq!(o.status.code(), Some(2), "{want}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{want}: {err}");
        assert!(!out.exists());
    };
    bad(&parts[..3], "part 2 of 4 is missing or given twice");
    bad(&parts[1..2], "1 part given, the map has 4");
    bad(
        &[parts[0].clone(), single.clone()],
        "part 4 of 4 is missing or given twice",
    );
    // a part whose rows are another grid's (the same sizes, z shifted): refused by row
    let other = d.path().join("other");
    ok(map(
        "redundant-6pups",
        &other,
        &[
            "--grid",
            "x=-0.1:0.1:3,y=-0.05:0.05:2,z=0.8:1.1:2,pitch=-8:8:3",
            "--twist",
            TWIST,
            "--format",
            "dataset",
            "--parts",
            "4",
        ],
    ));
    let name = "part-00003-of-00004.parquet";
    std::fs::copy(other.join(name), parts[0].join(name)).unwrap();
    bad(&parts, &format!("{name}: row 7: z: 0.8 is not 0.9"));
    // a part that is not Parquet
    std::fs::write(parts[0].join(name), b"not parquet").unwrap();
    bad(&parts, "not a Parquet part of a map");
    // a statistics file too large to be one is not read (a sparse file: no disk used)
    let huge = parts[1].join("_stats").join("part-00009-of-00009.json");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len((1 << 28) + 1)
        .unwrap();
    bad(
        &parts[1..],
        "more than the 268435456 of a part's statistics",
    );
    std::fs::remove_file(&huge).unwrap();
    // a map directory with dataset directories
    let files_map = d.path().join("files");
    ok(map(
        "redundant-6pups",
        &files_map,
        &["--grid", G3, "--twist", TWIST],
    ));
    bad(&[parts[1].clone(), files_map], "not both");
}

#[test]
fn small_multiples_show_at_most_twelve_values_of_the_slowest_axis() {
    let d = tempfile::tempdir().unwrap();
    // 15 values of phi: 12 panels, 4 columns of 3 rows
    let a = d.path().join("a");
    ok(map(
        "paper-fig2b",
        &a,
        &[
            "--grid",
            "x=-1.5:1.5:6,y=-1.5:1.5:5,phi=-90:90:15",
            "--failures",
            "1",
        ],
    ));
    assert_eq!(
        png_size(&a.join("heatmaps_by_phi.png")),
        (4 * 300 + 90, 3 * 280 + 60)
    );
    // 2 values of the slowest axis (pitch, not z): 2 panels in one row
    let b = d.path().join("b");
    ok(map(
        "redundant-6pups",
        &b,
        &[
            "--grid",
            "x=-0.1:0.1:3,y=-0.05:0.05:2,pitch=-8:8:2,z=0.9:1.1:3",
        ],
    ));
    assert!(!b.join("heatmaps_by_pitch.png").exists());
    assert_eq!(
        png_size(&b.join("heatmaps_by_z.png")),
        (3 * 300 + 90, 280 + 60)
    );
    // an x-y grid, or one that holds y fixed: none
    let c = d.path().join("c");
    ok(map(
        "redundant-6pups",
        &c,
        &["--grid", "x=-0.1:0.1:3,z=0.9:1.1:2,yaw=-5:5:2"],
    ));
    assert!(std::fs::read_dir(&c).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .starts_with("heatmaps_by")));
}
