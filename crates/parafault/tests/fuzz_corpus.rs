//! The cargo-fuzz targets' inputs on stable (issue 13): every file of the seed corpora in
//! `fuzz/corpus/{model_parse,pipeline}` goes through the same harness as the fuzz targets
//! (`fuzz/harness.rs`), then a bounded number of byte-level mutations of them do, so that
//! `cargo test` exercises what `cargo +nightly fuzz run` would start from. A panic or an
//! assertion in the harness fails the test.

include!("../../../fuzz/harness.rs");

use proptest::prelude::*;
use std::path::PathBuf;

fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| {
            let path = entry.expect("corpus entry").path();
            let bytes = std::fs::read(&path).expect("corpus file");
            (path.display().to_string(), bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn model_parse_seed_corpus() {
    let files = corpus("model_parse");
    assert!(files.len() >= 6, "the seed corpus lost its built-in models");
    for (name, bytes) in &files {
        eprintln!("model_parse {name}");
        model_parse(bytes);
    }
}

#[test]
fn pipeline_seed_corpus() {
    let files = corpus("pipeline");
    assert!(files.len() >= 6, "the seed corpus lost its cases");
    for (name, bytes) in &files {
        eprintln!("pipeline {name}");
        pipeline(bytes);
    }
}

/// The seed cases that reach `recover` must keep reaching it: a harness that silently
/// returns early on every seed would test nothing.
#[test]
fn pipeline_seeds_reach_recovery() {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/corpus/pipeline/paper-3prpr-case1"),
    )
    .expect("seed");
    let (header, body) = text.split_once('\n').expect("header line");
    assert_eq!(header, "1,0.5,-0.5236;1,2,0.873;1.1");
    let robot = Robot::from_model(parafault::model::parse(body, "seed").expect("model"));
    let config = robot
        .inverse_kinematics(&[1.0, 0.5, (-30.0f64).to_radians()], &[])
        .expect("ik");
    let report = robot
        .recover(
            &config,
            &[1.0, 2.0, 0.873],
            &[(0, vec![JointFailure::jam(0)])],
            &RecoverOptions::default(),
        )
        .expect("recover");
    assert_eq!(report.legs.len(), 1);
}

/// One mutation: overwrite, insert or delete bytes at a position.
#[derive(Clone, Debug)]
enum Edit {
    Set(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
}

fn apply(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let n = bytes.len().max(1);
        match e {
            Edit::Set(i, b) => {
                if !bytes.is_empty() {
                    let i = i % n;
                    bytes[i] = *b;
                }
            }
            Edit::Insert(i, b) => {
                let i = i % (bytes.len() + 1);
                bytes.splice(i..i, b.iter().copied());
            }
            Edit::Delete(i, len) => {
                let i = i % n;
                let end = (i + len).min(bytes.len());
                if i < end {
                    bytes.drain(i..end);
                }
            }
        }
    }
    bytes
}

fn edit() -> impl Strategy<Value = Edit> {
    // Tokens that move the parser and the kinematics to their edges.
    let tokens = prop::sample::select(vec![
        b"1e308".to_vec(),
        b"-0.0".to_vec(),
        b"nan".to_vec(),
        b"inf".to_vec(),
        b"[]".to_vec(),
        b"\n[[legs]]\n".to_vec(),
        b"active".to_vec(),
        b"\"".to_vec(),
        b"=".to_vec(),
        b"9".to_vec(),
    ]);
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), tokens).prop_map(|(i, t)| Edit::Insert(i, t)),
        (any::<usize>(), 1usize..16).prop_map(|(i, n)| Edit::Delete(i, n)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn model_parse_mutated_seeds(seed in 0usize..64, edits in prop::collection::vec(edit(), 1..6)) {
        let files = corpus("model_parse");
        let (_, bytes) = &files[seed % files.len()];
        model_parse(&apply(bytes.clone(), &edits));
    }

    #[test]
    fn pipeline_mutated_seeds(seed in 0usize..64, edits in prop::collection::vec(edit(), 1..6)) {
        let files = corpus("pipeline");
        let (_, bytes) = &files[seed % files.len()];
        pipeline(&apply(bytes.clone(), &edits));
    }
}
