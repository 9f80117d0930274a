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
