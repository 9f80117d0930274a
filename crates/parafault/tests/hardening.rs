//! Regression tests for the model-input defects of the adversarial pass (issue 13,
//! items 1, 3 and 7): a model input never hangs, never silently changes meaning and never
//! allocates without bound.

use parafault::model::{self, ModelError, MAX_JOINTS, MAX_LEGS, MAX_MODEL_BYTES};
use parafault::robot::Robot;

const PRPR: &str = include_str!("../models/paper-3prpr.toml");

fn jacobian_of(text: &str) -> Vec<f64> {
    let m = model::parse(text, "test.toml").expect("model parses");
    let robot = Robot::from_model(m);
    let config = robot
        .inverse_kinematics(&[1.0, 0.5, (-30.0f64).to_radians()], &[])
        .expect("reachable");
    let j = robot.leg_jacobian(&config, 0).expect("leg 1");
    j.iter().copied().collect()
}

#[test]
fn an_axis_of_huge_or_tiny_length_means_its_direction() {
    // Regression: axis = [1e200, 0.0] passed `check`, its norm overflowed, the axis
    // became zero and the Jacobian column [0, 0, 0], flipping `recover`'s verdict.
    let reference = jacobian_of(PRPR);
    let rail = r#"axis = [1.0, 0.0], actuation = "active", redundant = true"#;
    assert!(PRPR.contains(rail));
    for axis in ["[1e200, 0.0]", "[1e-200, 0.0]", "[1.7e308, 0.0]"] {
        let text = PRPR.replacen(
            rail,
            &format!(r#"axis = {axis}, actuation = "active", redundant = true"#),
            1,
        );
        let j = jacobian_of(&text);
        for (a, b) in j.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-12, "axis {axis}: {j:?} vs {reference:?}");
        }
    }
}

#[test]
fn a_zero_axis_is_still_refused() {
    let text = PRPR.replacen("axis = [1.0, 0.0]", "axis = [0.0, 0.0]", 1);
    let e = model::parse(&text, "t.toml").unwrap_err().to_string();
    assert!(e.contains("zero length"), "{e}");
}

#[test]
fn an_endless_or_huge_file_is_refused_at_once() {
    // Regression: `check /dev/urandom` never finished.
    let start = std::time::Instant::now();
    let e = model::load("/dev/urandom").unwrap_err();
    assert!(matches!(e, ModelError::Invalid { .. }), "{e}");
    assert!(e.to_string().contains("larger than"), "{e}");
    assert!(start.elapsed().as_secs() < 5);
    let e = model::load("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("larger than"), "{e}");
    // A file just over the limit.
    let dir = tempfile_dir();
    let path = dir.join("big.toml");
    let mut text = String::from(PRPR);
    while (text.len() as u64) <= MAX_MODEL_BYTES {
        text.push_str("# padding padding padding padding padding padding padding\n");
    }
    std::fs::write(&path, &text).unwrap();
    let e = model::load(path.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("larger than"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn binary_files_are_refused_as_not_text() {
    let dir = tempfile_dir();
    let path = dir.join("bin.toml");
    std::fs::write(&path, [0xffu8, 0xfe, 0x00, 0x80, 0x81]).unwrap();
    let e = model::load(path.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("not UTF-8"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn too_many_legs_or_joints_are_refused_before_building() {
    // Regression: 10^5 legs made `inspect` allocate 160 GB and abort.
    let leg_start = PRPR.find("[[legs]]").unwrap();
    let (head, legs) = PRPR.split_at(leg_start);
    let one_leg = &legs[..legs[8..].find("[[legs]]").unwrap() + 8];
    let mut text = head.to_string();
    for _ in 0..=MAX_LEGS {
        text.push_str(one_leg);
    }
    let e = model::parse(&text, "t.toml").unwrap_err().to_string();
    assert!(
        e.contains("key `legs`") && e.contains(&format!("at most {MAX_LEGS}")),
        "{e}"
    );

    let joint = r#"  { name = "beta", type = "revolute" },"#;
    let many: String = (0..=MAX_JOINTS)
        .map(|k| format!("  {{ name = \"j{k}\", type = \"revolute\" }},\n"))
        .collect();
    let text = PRPR.replacen(joint, &many, 1);
    let e = model::parse(&text, "t.toml").unwrap_err().to_string();
    assert!(
        e.contains("legs[1].joints") && e.contains(&format!("at most {MAX_JOINTS}")),
        "{e}"
    );
}

/// A fresh directory under the system temp dir (the library has no tempfile dependency).
fn tempfile_dir() -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "parafault-hardening-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn grid_pose_count_is_checked_not_wrapped() {
    use parafault::map::{Axis, Grid, MapError, MAX_POSES};
    let big = Axis::new(0.0, 1.0, 1 << 32).unwrap();
    let grid = Grid { x: big, y: big };
    assert!(matches!(
        grid.checked_len(),
        Err(MapError::TooManyPoses { .. })
    ));
    assert_eq!(
        grid.len(),
        usize::MAX,
        "len saturates instead of wrapping to 0"
    );
    let ok = Grid {
        x: Axis::new(0.0, 1.0, 1 << 20).unwrap(),
        y: Axis::new(0.0, 1.0, 1 << 20).unwrap(),
    };
    assert_eq!(ok.checked_len().unwrap() as u64, MAX_POSES);
    let over = Grid {
        x: Axis::new(0.0, 1.0, (1 << 20) + 1).unwrap(),
        ..ok
    };
    assert!(over.checked_len().is_err());
}
