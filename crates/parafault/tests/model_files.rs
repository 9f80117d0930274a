//! Model files (TOML): every validation error of the model format gives one message that
//! names the file, the key and the fix; no input makes the reader panic; the built-in
//! models are the files under `models/`.

use parafault::model::{builtin, builtin_names, load, parse, ModelError};
use parafault::prelude::*;
use proptest::prelude::*;

const FILE: &str = "my-model.toml";

/// A valid planar 3-joint leg model; the tests break one thing at a time.
const GOOD: &str = r#"name = "t"
dimension = 3
[[legs]]
base = [0.0, 0.0]
platform = [0.1, 0.0]
joints = [
  { name = "a", type = "revolute" },
  { name = "l", type = "prismatic", axis = [1.0, 0.0], actuation = "active", home = 1.0 },
  { name = "b", type = "revolute" },
]
"#;

fn broken(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "test bug: '{from}' not in GOOD");
    GOOD.replacen(from, to, 1)
}

/// Parses `text`, expects an error, and checks it is one line naming the file and
/// containing every one of `needles` (the key and the words of the fix).
fn error_of(text: &str, needles: &[&str]) -> ModelError {
    let e = match parse(text, FILE) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "one line: {msg}");
    assert!(msg.starts_with(FILE), "names the file: {msg}");
    for n in needles {
        assert!(msg.contains(n), "'{n}' missing from: {msg}");
    }
    e
}

#[test]
fn good_model_parses() {
    let m = parse(GOOD, FILE).unwrap();
    assert_eq!(m.legs().len(), 1);
    assert_eq!(m.legs()[0].len(), 3);
    assert_eq!(m.source, FILE);
}

#[test]
fn unknown_key() {
    // At the top, in a leg and in a joint: the message lists the keys that exist.
    error_of(
        &broken("dimension = 3", "dimension = 3\ncolour = 1"),
        &["colour", "expected one of", "dimension", ":3:"],
    );
    error_of(
        &broken(
            "platform = [0.1, 0.0]",
            "platform = [0.1, 0.0]\nplatfrom_angle_deg = 1.0",
        ),
        &["platfrom_angle_deg", "platform_angle_deg", ":6:"],
    );
    error_of(
        &broken(
            r#"{ name = "b", type"#,
            r#"{ name = "b", axs = [1.0, 0.0], type"#,
        ),
        &["axs", "axis", ":9:"],
    );
}

/// Regression (bug: a missing field said only "missing field `x`", with no fix): the
/// message now says to add it.
#[test]
fn missing_field_says_add_it() {
    error_of(
        &broken("name = \"t\"\n", ""),
        &["missing field `name`", "add"],
    );
    error_of(&broken("dimension = 3\n", ""), &["`dimension`", "add"]);
    error_of(
        &broken("base = [0.0, 0.0]\n", ""),
        &["`base`", "add", ":3:"],
    );
    error_of(
        &broken(r#"{ name = "b", type = "revolute" }"#, r#"{ name = "b" }"#),
        &["`type`", "add", ":9:"],
    );
    error_of(
        &broken(
            r#"{ name = "b", type = "revolute" }"#,
            r#"{ type = "revolute" }"#,
        ),
        &["`name`", "add"],
    );
    // The platform point has two spellings: the message gives both.
    error_of(
        &broken("platform = [0.1, 0.0]\n", ""),
        &["legs[1].platform", "platform_polar"],
    );
}

#[test]
fn joint_name_used_twice() {
    let e = error_of(
        &broken(r#"name = "b""#, r#"name = "a""#),
        &["legs[1].joints[3].name", "'a'", "used twice", "own name"],
    );
    assert!(matches!(e, ModelError::Invalid { .. }));
    // The same name on two different legs is fine.
    let two = format!("{GOOD}{}", &GOOD[GOOD.find("[[legs]]").unwrap()..]);
    assert_eq!(parse(&two, FILE).unwrap().legs().len(), 2);
}

#[test]
fn non_finite_numbers() {
    for (from, to, key) in [
        ("base = [0.0, 0.0]", "base = [nan, 0.0]", "legs[1].base"),
        (
            "platform = [0.1, 0.0]",
            "platform = [0.1, inf]",
            "legs[1].platform",
        ),
        ("home = 1.0", "home = -inf", "legs[1].joints[2].home"),
        (
            "axis = [1.0, 0.0]",
            "axis = [1.0, nan]",
            "legs[1].joints[2].axis",
        ),
        (
            "home = 1.0",
            "home = 1.0, min = nan",
            "legs[1].joints[2].min",
        ),
        (
            "home = 1.0",
            "home = 1.0, velocity_limit = inf",
            "legs[1].joints[2].velocity_limit",
        ),
        (
            "dimension = 3",
            "dimension = 3\nhome_pose = [0.0, nan, 0.0]",
            "home_pose",
        ),
    ] {
        error_of(
            &broken(from, to),
            &[key, "not a finite number", "finite value"],
        );
    }
    error_of(
        &broken(
            "platform = [0.1, 0.0]",
            "platform_polar = { r = nan, theta_deg = 0.0 }",
        ),
        &["legs[1].platform_polar.r", "finite"],
    );
}

#[test]
fn leg_with_no_joints() {
    let no_list = &GOOD[..GOOD.find("joints").unwrap()];
    let empty = format!("{no_list}joints = []\n");
    for text in [no_list.to_string(), empty] {
        error_of(&text, &["legs[1].joints", "at least one joint", "add"]);
    }
    error_of(
        "name = \"x\"\ndimension = 3\nlegs = []\n",
        &["`legs`", "at least one [[legs]]"],
    );
}

#[test]
fn axis_of_zero_length() {
    error_of(
        &broken("axis = [1.0, 0.0]", "axis = [0.0, 0.0]"),
        &["legs[1].joints[2].axis", "zero length"],
    );
}

#[test]
fn wrong_vector_length() {
    error_of(
        &broken("base = [0.0, 0.0]", "base = [0.0, 0.0, 0.0]"),
        &["legs[1].base", "needs 2 numbers", "planar", "got 3"],
    );
    error_of(
        &broken("axis = [1.0, 0.0]", "axis = [1.0]"),
        &["legs[1].joints[2].axis", "needs 2 numbers", "got 1"],
    );
    error_of(
        &broken("dimension = 3", "dimension = 3\nhome_pose = [0.0, 0.0]"),
        &["home_pose", "needs 3", "got 2"],
    );
}

#[test]
fn bad_dimension() {
    error_of(
        &broken("dimension = 3", "dimension = 4"),
        &["`dimension`", "4", "use 3 (planar) or 6 (spatial)"],
    );
    error_of(&broken("dimension = 3", "dimension = -1"), &["-1", ":2:"]);
    error_of(
        &broken("dimension = 3", "dimension = \"planar\""),
        &["planar", ":2:"],
    );
}

#[test]
fn other_checks_name_the_key() {
    error_of(
        &broken("home = 1.0", "home = 1.0, min = 2.0, max = 1.0"),
        &["legs[1].joints[2].min", "above max"],
    );
    error_of(
        &broken("home = 1.0", "home = 1.0, velocity_limit = [1.0, 2.0]"),
        &["legs[1].joints[2].velocity_limit", "min <= 0 <= max"],
    );
    error_of(
        &broken(
            r#"{ name = "a", type = "revolute" }"#,
            r#"{ name = "a", type = "revolute", axis = [0.0, 1.0] }"#,
        ),
        &["legs[1].joints[1].axis", "remove `axis`"],
    );
    error_of(
        &broken(r#"actuation = "active""#, r#"actuation = "on""#),
        &["`on`", "active", "passive", "lockable"],
    );
    error_of(
        &broken(r#"type = "prismatic""#, r#"type = "spherical""#),
        &["`spherical`", "revolute", "prismatic"],
    );
}

/// Regression (bug: velocity_limit of the wrong type): the message named the reader's
/// internal type (`untagged enum LimitFile`) instead of the key and its two forms.
#[test]
fn velocity_limit_of_wrong_type_names_the_key() {
    let e = error_of(
        &broken("home = 1.0", "home = 1.0, velocity_limit = \"fast\""),
        &["velocity_limit", "[min, max]"],
    );
    assert!(!e.to_string().contains("LimitFile"), "{e}");
}

#[test]
fn syntax_errors_give_file_and_line() {
    error_of("name = \n", &[":1:"]);
    error_of("name = \"x\"\ndimension = 3\n[[legs]\n", &[":3:"]);
    error_of("", &["missing field `name`"]);
}

#[test]
fn missing_file_names_the_file_and_the_builtins() {
    let e = load("/no/such/model.toml").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("/no/such/model.toml") && msg.contains("paper-3prpr"),
        "{msg}"
    );
}

#[test]
fn builtin_models_parse_and_are_the_files_on_disk() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    on_disk.sort();
    let mut names: Vec<String> = builtin_names().iter().map(|s| s.to_string()).collect();
    names.sort();
    assert_eq!(on_disk, names, "every models/*.toml is a built-in and back");
    for name in builtin_names() {
        let path = dir.join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(Some(text.as_str()), builtin(name), "{name}: embedded text");
        let from_file = load(path.to_str().unwrap()).unwrap();
        let built_in = load(name).unwrap();
        assert_eq!(from_file.legs(), built_in.legs(), "{name}: legs and joints");
        assert_eq!(from_file.name(), name);
        assert_eq!(from_file.home_pose, built_in.home_pose);
        assert_eq!(built_in.source, format!("builtin:{name}"));
        // The home pose, where given, is reached.
        if let (Some(pose), AnyManipulator::Planar(m)) =
            (&built_in.home_pose, &built_in.manipulator)
        {
            m.inverse_kinematics(pose, &[], None).unwrap();
        }
    }
}

#[test]
fn builtin_models_have_the_documented_joints() {
    let names = |m: &str| -> Vec<Vec<String>> {
        load(m)
            .unwrap()
            .legs()
            .iter()
            .map(|l| l.joints.iter().map(|j| j.name.clone()).collect())
            .collect()
    };
    assert!(names("paper-3prpr")
        .iter()
        .all(|l| l == &["d", "alpha", "l", "beta"]));
    assert!(names("paper-3rpr")
        .iter()
        .all(|l| l == &["alpha", "l", "beta"]));
    assert!(names("3rrr")
        .iter()
        .all(|l| l == &["theta1", "theta2", "theta3"]));
    let m = load("paper-3prpr").unwrap();
    for l in m.legs() {
        assert_eq!(l.layout(), "PrPr");
        assert!(l.joints[0].redundant && l.joints[0].home == 0.0);
        assert_eq!(l.joints[2].min, Some(0.0));
    }
    assert!(load("paper-3rpr")
        .unwrap()
        .legs()
        .iter()
        .all(|l| l.layout() == "rPr"));
    assert!(load("3rrr")
        .unwrap()
        .legs()
        .iter()
        .all(|l| l.layout() == "Rrr"
            && l.joints[1].min == Some(0.0)
            && l.joints[1].max == Some(std::f64::consts::PI)));
}

/// Pieces of TOML, so that random text often gets past the syntax layer.
fn toml_piece() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("\n".to_string()),
        Just("[[legs]]\n".to_string()),
        Just("[[legs.joints]]\n".to_string()),
        Just("joints = [".to_string()),
        Just("]".to_string()),
        Just("{ ".to_string()),
        Just(" }".to_string()),
        Just(", ".to_string()),
        Just("name = \"a\"".to_string()),
        Just("type = \"R\"".to_string()),
        Just("type = \"P\"".to_string()),
        Just("dimension = 3\n".to_string()),
        Just("dimension = 6\n".to_string()),
        Just("base = [0.0, 0.0]".to_string()),
        Just("base = [0.0, 0.0, 0.0]".to_string()),
        Just("platform = [1e308, -0.0]".to_string()),
        Just("axis = [0.0, 1e-300]".to_string()),
        Just("axis = [0.0, 0.0, 1.0]".to_string()),
        Just("home = nan".to_string()),
        Just("min = inf".to_string()),
        Just("velocity_limit = [-1.0, 1.0]".to_string()),
        Just("home_pose = [0.0, 0.0, 0.0]".to_string()),
        Just("platform_polar = { r = 0.25, theta_deg = 90.0 }".to_string()),
        Just("platform_rotation_deg = [0.0, 90.0, 0.0]".to_string()),
        Just("é€\u{0}\u{feff}".to_string()),
        "[ -~]{0,12}",
        any::<f64>().prop_map(|x| format!("home = {x:?}")),
    ]
}

fn fuzz_cfg() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Whatever came out of `parse`, use it the way the CLI does; nothing may panic.
fn exercise(text: &str) {
    let Ok(m) = parse(text, FILE) else { return };
    match &m.manipulator {
        AnyManipulator::Planar(r) => {
            let pose = m.home_pose.unwrap_or_else(|| r.pose(&Vector3::zeros()));
            if let Ok(c) = r.inverse_kinematics(&pose, &[], None) {
                let _ = r.leg_jacobians(&c);
                let _ = r.control(&c);
            }
        }
        AnyManipulator::Spatial(r) => {
            let pose = m.home_pose.unwrap_or_else(|| r.pose(&Vector6::zeros()));
            if let Ok(c) = r.inverse_kinematics(&pose, &[], None) {
                let _ = r.leg_jacobians(&c);
                let _ = r.control(&c);
            }
        }
    }
}

proptest! {
    #![proptest_config(fuzz_cfg())]

    /// Arbitrary text never makes the reader panic.
    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        exercise(&text);
    }

    /// Text built from TOML pieces never makes the reader panic.
    #[test]
    fn random_toml_never_panics(pieces in proptest::collection::vec(toml_piece(), 0..40)) {
        exercise(&format!("name = \"f\"\n{}", pieces.concat()));
    }

    /// Mutations of the built-in models (a slice removed, text inserted, a character
    /// replaced) never make the reader panic.
    #[test]
    fn mutated_builtins_never_panic(
        which in 0..3usize, at in any::<prop::sample::Index>(), len in 0..40usize,
        insert in toml_piece(), mode in 0..3u8,
    ) {
        let name = builtin_names()[which];
        let text = builtin(name).unwrap();
        let chars: Vec<char> = text.chars().collect();
        let i = at.index(chars.len());
        let mut out: Vec<char> = chars[..i].to_vec();
        match mode {
            0 => out.extend(&chars[(i + len).min(chars.len())..]),
            1 => { out.extend(insert.chars()); out.extend(&chars[i..]); }
            _ => { out.extend(insert.chars()); out.extend(&chars[(i + 1).min(chars.len())..]); }
        }
        exercise(&out.into_iter().collect::<String>());
    }
}

/// The built-in models live inside the crate (`crates/parafault/models/`, so that `cargo
/// package` includes them); the repository's `models/` holds the user-facing copies. The
/// two folders hold the same files, byte for byte, and every built-in is one of them.
#[test]
fn builtin_models_equal_the_repository_copies() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let mut files: Vec<String> = std::fs::read_dir(&root)
        .expect("the repository's models/ folder")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    let mut names: Vec<String> = builtin_names()
        .iter()
        .map(|n| format!("{n}.toml"))
        .collect();
    names.sort();
    assert_eq!(
        files, names,
        "models/ and the built-ins list different files"
    );
    for name in builtin_names() {
        let user = std::fs::read_to_string(root.join(format!("{name}.toml")))
            .expect("a user-facing model file");
        assert_eq!(
            builtin(name),
            Some(user.as_str()),
            "models/{name}.toml differs from crates/parafault/models/{name}.toml"
        );
    }
}
