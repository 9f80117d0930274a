//! `parafault recover --limits / --limit`: the sec. 4.2 case worked by hand (see the
//! library's tests/limits.rs), the JSON keys, and bad input.

mod common;

use common::{json, nums as vals};
use serde_json::Value;

const SEC_4_2: [&str; 10] = [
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
];

#[test]
fn limit_on_l_paper_iteration_and_optimum_differ() {
    // eq. 29 needs l_dot = 1; with |l_dot| <= 0.8 the iteration gives V = [0.8, 1, 0],
    // the optimum scales the task to s = 0.8: V = [0.8, 0.8, 0].
    let mut args = SEC_4_2.to_vec();
    args.extend(["--limit", "l=0.8", "--json"]);
    let d = json(&args);
    // the existing keys are still there
    assert_eq!(d["verdict"], "full");
    assert!(d.get("dq_corr").is_some());
    let lim = &d["limited"];
    for m in ["paper", "optimal"] {
        for k in ["q_dot", "v", "dv", "saturated", "scale", "method"] {
            assert!(lim[m].get(k).is_some(), "missing limited.{m}.{k}");
        }
        assert_eq!(lim[m]["saturated"], serde_json::json!([3]));
    }
    let pv = vals(&lim["paper"]["v"]);
    let ov = vals(&lim["optimal"]["v"]);
    for (g, w) in pv.iter().zip([0.8, 1.0, 0.0]) {
        assert!((g - w).abs() < 1e-9, "paper v {pv:?}");
    }
    for (g, w) in ov.iter().zip([0.8, 0.8, 0.0]) {
        assert!((g - w).abs() < 1e-9, "optimal v {ov:?}");
    }
    assert_eq!(lim["paper"]["method"], "paper-iteration");
    assert_eq!(lim["paper"]["scale"], Value::Null);
    assert_eq!(lim["optimal"]["method"], "scaled");
    assert!((lim["optimal"]["scale"].as_f64().unwrap() - 0.8).abs() < 1e-9);
    assert_eq!(lim["differ"], Value::Bool(true));
}

#[test]
fn loose_limit_reproduces_v_and_min_max_form() {
    let mut args = SEC_4_2.to_vec();
    args.extend(["--limit", "1.l=-2:2", "--limit", "alpha=5", "--json"]);
    let d = json(&args);
    let lim = &d["limited"];
    assert_eq!(lim["optimal"]["method"], "exact");
    assert_eq!(lim["optimal"]["scale"], 1.0);
    assert_eq!(lim["paper"]["verdict"], "full");
    assert_eq!(lim["differ"], Value::Bool(false));
    let q = vals(&lim["optimal"]["q_dot"]);
    let r = vals(&d["q_dot_r"]);
    for (a, b) in q.iter().zip(&r) {
        assert!((a - b).abs() < 1e-9);
    }
}

#[test]
fn table_shows_both_methods() {
    let mut args = SEC_4_2.to_vec();
    args.extend(["--limit", "l=0.8"]);
    let out = common::parafault()
        .args(&args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let s = String::from_utf8(out).unwrap();
    assert!(
        s.contains("q_dot paper iteration") && s.contains("q_dot optimum"),
        "{s}"
    );
    assert!(s.contains("scale s = 0.8"), "{s}");
    assert!(s.contains("the two differ"), "{s}");
}

#[test]
fn bad_limits_exit_2_naming_the_flag() {
    for (extra, flag) in [
        (vec!["--limits"], "--limit"), // the paper's model has no limits
        (vec!["--limit", "l=fast"], "--limit"),
        (vec!["--limit", "l=-1"], "--limit"),
        (vec!["--limit", "l=0.2:1"], "--limit"),
        (vec!["--limit", "zeta=1"], "--limit"),
        (vec!["--limit", "4.l=1"], "--limit"),
    ] {
        let mut args = SEC_4_2.to_vec();
        args.extend(extra.iter());
        let a = common::parafault().args(&args).assert().code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(err.contains(flag), "{extra:?}: {err}");
    }
}

mod random_limits {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Any limit values (tiny, huge, zero, one-sided) give exit 0 with limits
        /// respected, or exit 2 with one line: never a panic.
        #[test]
        fn never_panics_and_respects_limits(
            lo in prop_oneof![Just(0.0), -1e6f64..0.0, Just(-1e-300)],
            hi in prop_oneof![Just(0.0), 0.0f64..1e6, Just(1e300)],
            joint in 2usize..5,
            fail in prop_oneof![Just("jam".to_string()), (-10.0f64..10.0).prop_map(|x| x.to_string())],
        ) {
            let spec = format!("{joint}={lo}:{hi}");
            let failspec = format!("d={fail}");
            let args = [
                "recover", "paper-3prpr", "--pose", "1,0.5,-30", "--twist", "1,2,0.873",
                "--leg", "1", "--fail", failspec.as_str(), "--limit", spec.as_str(), "--json",
            ];
            let out = common::parafault().args(args).output().unwrap();
            let code = out.status.code();
            prop_assert!(code == Some(0) || code == Some(2), "{args:?}: {code:?}");
            if code == Some(0) {
                let d: Value = serde_json::from_slice(&out.stdout).unwrap();
                for m in ["paper", "optimal"] {
                    let q = d["limited"][m]["q_dot"][joint - 1].as_f64().unwrap();
                    let slack = 1e-9 + 1e-9 * lo.abs().max(hi.abs()).min(1e300);
                    prop_assert!(q >= lo - slack && q <= hi + slack, "{m}: {q} outside [{lo}, {hi}]");
                }
            } else {
                prop_assert_eq!(String::from_utf8_lossy(&out.stderr).trim().lines().count(), 1);
            }
        }
    }
}
