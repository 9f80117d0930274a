//! Wrench sets (issue 14: "a box or set of wrenches such as gravity plus a disturbance
//! box"): the vertex verdict against brute-force sampling of the box, the worst vertex,
//! the box scale against the vertex test, a zero box against the single wrench, bad boxes.

use parafault::manipulator::{Configuration, Manipulator};
use parafault::nalgebra::SVector;
use parafault::prelude::*;
use parafault::screw::{coords_from_pose, pose_from_coords};
use parafault::statics::{
    statics, wrench_set, StaticFailure, StaticMode, StaticsError, StaticsOptions, WrenchSet,
};

/// A small deterministic generator (xorshift), values in [-1, 1].
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Random reachable poses about the home pose (offsets `dx` per coordinate).
fn poses<const M: usize>(
    robot: &Robot,
    m: &Manipulator<M>,
    dx: &[f64; M],
    n: usize,
    rng: &mut Rng,
) -> Vec<Configuration> {
    let home = robot.home_configuration().unwrap().unwrap();
    let c0 = coords_from_pose::<M>(&home.pose);
    let mut out = Vec::new();
    for _ in 0..20 * n {
        let c = SVector::<f64, M>::from_fn(|k, _| c0[k] + dx[k] * rng.next());
        if let Ok(cfg) = m.inverse_kinematics(&pose_from_coords(&c), &[], None) {
            out.push(cfg);
        }
        if out.len() == n {
            break;
        }
    }
    assert_eq!(out.len(), n, "too few reachable poses");
    out
}

fn held<const M: usize>(
    m: &Manipulator<M>,
    c: &Configuration,
    w: &SVector<f64, M>,
    f: &[StaticFailure],
) -> bool {
    statics(m, c, w, f, &StaticsOptions::default())
        .unwrap()
        .feasible
}

/// Brute force: a box declared held has no infeasible sampled wrench inside; a box
/// declared not held has an infeasible worst vertex; the box scaled by `0.98 * box_scale`
/// is held at every vertex and by `1.02 * box_scale` is not.
fn check_box<const M: usize>(
    m: &Manipulator<M>,
    c: &Configuration,
    set: &WrenchSet<M>,
    f: &[StaticFailure],
    rng: &mut Rng,
    samples: usize,
) -> bool {
    let r = wrench_set(m, c, set, f, &StaticsOptions::default()).unwrap();
    assert_eq!(r.vertices, set.vertices().len());
    if r.feasible {
        for _ in 0..samples {
            let w = set.centre + SVector::<f64, M>::from_fn(|k, _| set.half_widths[k] * rng.next());
            assert!(held(m, c, &w, f), "box held, but {w:?} inside it is not");
        }
    } else {
        let wv = SVector::<f64, M>::from_column_slice(&r.worst_vertex.wrench);
        assert!(!r.worst_vertex.feasible);
        assert!(!held(m, c, &wv, f), "worst vertex {wv:?} is held");
    }
    assert_eq!(r.centre_feasible, held(m, c, &set.centre, f));
    if let Some(s) = r.box_scale {
        if s >= 1.0 + 1e-3 {
            assert!(r.feasible, "box scale {s} > 1 but the box is not held");
        }
        if s <= 1.0 - 1e-3 {
            assert!(!r.feasible, "box scale {s} < 1 but the box is held");
        }
        for (factor, expect) in [(0.98, true), (1.02, false)] {
            let grown =
                WrenchSet::new(set.centre, set.half_widths * (s * factor), Vec::new()).unwrap();
            if s * factor > 1e-9 {
                let g = wrench_set(m, c, &grown, f, &StaticsOptions::default()).unwrap();
                assert_eq!(g.feasible, expect, "box x {factor} of scale {s}");
            }
        }
    }
    r.feasible
}

#[test]
fn box_verdict_matches_brute_force_sampling_on_cable_4() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let mut rng = Rng(0xb0c5_ca4e);
    let (mut yes, mut no) = (0, 0);
    for c in poses(&robot, m, &[0.6, 0.6, 0.15], 12, &mut rng) {
        for b in [
            [2.0, 2.0, 0.2],
            [8.0, 8.0, 0.5],
            [2.0, 0.0, 0.0],
            [40.0, 40.0, 4.0],
        ] {
            let set = WrenchSet::new(
                SVector::<f64, 3>::new(0.0, 9.81, 0.0),
                SVector::<f64, 3>::from(b),
                Vec::new(),
            )
            .unwrap();
            if check_box(m, &c, &set, &[], &mut rng, 60) {
                yes += 1;
            } else {
                no += 1;
            }
        }
        // after a snapped cable too
        let set = WrenchSet::new(
            SVector::<f64, 3>::new(0.0, 9.81, 0.0),
            SVector::<f64, 3>::new(1.0, 1.0, 0.05),
            Vec::new(),
        )
        .unwrap();
        let snap = StaticFailure {
            leg: 0,
            joint: 1,
            mode: StaticMode::Broken,
        };
        check_box(m, &c, &set, &[snap], &mut rng, 30);
    }
    assert!(
        yes > 0 && no > 0,
        "held {yes}, not held {no}: both must occur"
    );
}

#[test]
fn box_verdict_matches_brute_force_sampling_on_cable_8() {
    let robot = Robot::load("cable-8").unwrap();
    let m = robot.as_spatial().unwrap();
    let mut rng = Rng(0xcab1_e008);
    let (mut yes, mut no) = (0, 0);
    for c in poses(&robot, m, &[0.3, 0.3, 0.2, 0.05, 0.05, 0.05], 4, &mut rng) {
        for scale in [1.0, 30.0] {
            let set = WrenchSet::new(
                SVector::<f64, 6>::new(0.0, 0.0, 100.0, 0.0, 0.0, 0.0),
                SVector::<f64, 6>::new(2.0, 2.0, 2.0, 0.2, 0.2, 0.2) * scale,
                Vec::new(),
            )
            .unwrap();
            if check_box(m, &c, &set, &[], &mut rng, 40) {
                yes += 1;
            } else {
                no += 1;
            }
        }
    }
    assert!(yes > 0, "no box held on cable-8 (held {yes}, not {no})");
}

#[test]
fn zero_box_equals_the_single_wrench() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let mut rng = Rng(0x2e50);
    for c in poses(&robot, m, &[0.6, 0.6, 0.15], 10, &mut rng) {
        let w = SVector::<f64, 3>::new(30.0 * rng.next(), 30.0 * rng.next(), 2.0 * rng.next());
        let set = WrenchSet::new(w, SVector::zeros(), Vec::new()).unwrap();
        assert_eq!(set.vertices().len(), 1);
        let r = wrench_set(m, &c, &set, &[], &StaticsOptions::default()).unwrap();
        let s = statics(m, &c, &w, &[], &StaticsOptions::default()).unwrap();
        assert_eq!(r.feasible, s.feasible);
        assert_eq!(r.worst_vertex.scale, s.scale);
        assert_eq!(r.worst_vertex.verdict, s.verdict);
        // A zero box neither grows nor shrinks: held for every s, or W is not held.
        assert_eq!(r.box_scale, None);
    }
}

#[test]
fn duplicate_vertices_are_skipped() {
    let w = SVector::<f64, 6>::zeros();
    let b = SVector::<f64, 6>::new(1.0, 0.0, 2.0, 0.0, 0.0, 0.0);
    let set = WrenchSet::new(w, b, Vec::new()).unwrap();
    let v = set.vertices();
    assert_eq!(v.len(), 4);
    for (i, a) in v.iter().enumerate() {
        for bb in &v[..i] {
            assert_ne!(a, bb);
        }
        assert_eq!(a[0].abs(), 1.0);
        assert_eq!(a[2].abs(), 2.0);
    }
    let full = WrenchSet::new(w, SVector::repeat(1.0), Vec::new()).unwrap();
    assert_eq!(full.vertices().len(), 64);
}

#[test]
fn bad_boxes_are_rejected() {
    let w = SVector::<f64, 3>::zeros();
    for b in [
        SVector::<f64, 3>::new(-1.0, 0.0, 0.0),
        SVector::<f64, 3>::new(f64::NAN, 0.0, 0.0),
        SVector::<f64, 3>::new(0.0, f64::INFINITY, 0.0),
    ] {
        assert!(matches!(
            WrenchSet::new(w, b, Vec::new()),
            Err(StaticsError::BadBox { .. })
        ));
    }
    let nan = SVector::<f64, 3>::new(f64::NAN, 0.0, 0.0);
    assert!(WrenchSet::new(nan, SVector::zeros(), Vec::new()).is_err());
}

/// A listed wrench joins the set: a set with one listed wrench that is not held is not
/// held, that wrench is the worst vertex, and the box scale is at most that ray's.
#[test]
fn a_listed_wrench_that_is_not_held_makes_the_set_not_held() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let c = robot.home_configuration().unwrap().unwrap();
    let w0 = SVector::<f64, 3>::new(0.0, 9.81, 0.0);
    let b = SVector::<f64, 3>::new(1.0, 1.0, 0.1);
    let far = SVector::<f64, 3>::new(0.0, -500.0, 0.0);
    assert!(!held(m, &c, &far, &[]));
    let boxed = WrenchSet::new(w0, b, Vec::new()).unwrap();
    let r0 = wrench_set(m, &c, &boxed, &[], &StaticsOptions::default()).unwrap();
    assert!(r0.feasible);
    let set = WrenchSet::new(w0, b, vec![far]).unwrap();
    assert_eq!(set.vertices().len(), 9);
    let r = wrench_set(m, &c, &set, &[], &StaticsOptions::default()).unwrap();
    assert!(!r.feasible);
    assert_eq!(r.worst_vertex.index, 8);
    assert_eq!(r.worst_vertex.wrench, far.as_slice().to_vec());
    let s = r.box_scale.unwrap();
    assert!((0.0..1.0).contains(&s), "scale {s}");
    assert!(s <= r0.box_scale.unwrap_or(f64::INFINITY));
}
