//! The wrench-feasible workspace (`map --wrench`, issue 14): the wrench columns of a map
//! are the numbers of the statics survey of `inspect --wrench` ([`Robot::wrench_survey`])
//! and of `statics` with the named failures, at every sampled pose.

use parafault::map::{Axis, Grid, MapOptions, MapWrench, Sweep};
use parafault::nalgebra::Vector3;
use parafault::platform::ModeFamily;
use parafault::robot::Robot;
use parafault::statics::{StaticFailure, StaticMode, StaticsOptions};

fn grid() -> Grid {
    Grid {
        x: Axis::new(-1.0, 1.0, 9).unwrap(),
        y: Axis::new(-0.9, 0.9, 7).unwrap(),
    }
}

fn options(w: [f64; 3], failures: Vec<StaticFailure>, modes: Vec<ModeFamily>) -> MapOptions<3> {
    let mut o = MapOptions::new(Vector3::zeros(), Vector3::zeros());
    o.twist = None;
    o.max_failures = 1;
    o.modes = modes;
    o.wrench = Some(MapWrench {
        wrench: Vector3::from(w),
        failures,
        wrench_box: None,
    });
    o
}

#[test]
fn map_wrench_columns_equal_the_inspect_wrench_survey_at_every_pose() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let modes = vec![ModeFamily::Broken, ModeFamily::Free, ModeFamily::Jam];
    let w = [0.0, 9.81, 0.0];
    let sweep = Sweep::new(m, grid(), options(w, vec![], modes.clone())).unwrap();
    let (mut reachable, mut held, mut partly) = (0, 0, 0);
    for p in 0..grid().len() {
        let r = sweep.evaluate(p).unwrap();
        let (x, y) = grid().point(p);
        let Ok(config) = robot.inverse_kinematics(&[x, y, 0.0], &[]) else {
            assert!(!r.reachable || r.wrench.is_none(), "pose {p}");
            continue;
        };
        assert!(r.reachable, "pose {p}: the library reaches it");
        reachable += 1;
        let s = robot
            .wrench_survey(&config, &w, &StaticsOptions::default())
            .unwrap();
        let got = r.wrench.expect("a wrench result at a reachable pose");
        assert_eq!(got.feasible, s.feasible, "pose {p}");
        assert_eq!(
            got.scale, s.scale,
            "pose {p}: the same solver, the same bits"
        );
        held += got.feasible as usize;
        for (k, mode) in modes.iter().enumerate() {
            let entries: Vec<_> = s
                .failures
                .iter()
                .filter(|f| f.mode == mode.as_str())
                .collect();
            let n = entries.iter().filter(|f| f.feasible).count() as u32;
            let mr = got.modes[k].expect("one result per mode");
            assert_eq!(mr.n_full, n, "pose {p} mode {}", mode.as_str());
            assert_eq!(mr.tolerant, s.tolerant[mode.as_str()], "pose {p}");
            partly += (n > 0 && (n as usize) < entries.len()) as usize;
        }
    }
    // the sample is not trivial: reachable poses, W held at some and not at others, and
    // modes survived in part
    assert!(reachable > 40, "{reachable}");
    assert!(held > 0 && held < reachable, "{held} of {reachable}");
    assert!(partly > 0);
}

#[test]
fn map_wrench_fail_columns_equal_statics_with_that_failure() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let snapped = StaticFailure {
        leg: 2,
        joint: 1,
        mode: StaticMode::Broken,
    };
    // the cable joint of a cable leg is its length `l` (joint 1 of alpha, l, beta)
    assert_eq!(m.legs()[2].joints[1].name, "l");
    let w = [0.0, 9.81, 0.0];
    let sweep = Sweep::new(m, grid(), options(w, vec![snapped], vec![])).unwrap();
    let mut differs = 0;
    for p in 0..grid().len() {
        let r = sweep.evaluate(p).unwrap();
        let (x, y) = grid().point(p);
        let Ok(config) = robot.inverse_kinematics(&[x, y, 0.0], &[]) else {
            continue;
        };
        let s = robot
            .statics(&config, &w, &[snapped], &StaticsOptions::default())
            .unwrap();
        let intact = robot
            .statics(&config, &w, &[], &StaticsOptions::default())
            .unwrap();
        let got = r.wrench.unwrap();
        assert_eq!((got.feasible, got.scale), (s.feasible, s.scale), "pose {p}");
        assert!(got.modes.iter().all(|m| m.is_none()));
        differs += (s.feasible != intact.feasible) as usize;
    }
    assert!(differs > 0, "the snapped cable changes the map somewhere");
}

#[test]
fn map_wrench_without_effort_bounds_holds_every_wrench_with_no_finite_scale() {
    let robot = Robot::load("paper-fig2c").unwrap();
    let m = robot.as_planar().unwrap();
    let g = Grid {
        x: Axis::new(-0.3, 0.3, 4).unwrap(),
        y: Axis::new(-0.3, 0.3, 4).unwrap(),
    };
    let mut o = options([10.0, -5.0, 1.0], vec![], vec![ModeFamily::Free]);
    o.fixed = Vector3::new(0.0, 0.0, (-30.0f64).to_radians());
    let sweep = Sweep::new(m, g, o).unwrap();
    let mut n = 0;
    for p in 0..g.len() {
        let r = sweep.evaluate(p).unwrap();
        if !r.reachable {
            continue;
        }
        n += 1;
        let w = r.wrench.unwrap();
        assert!(w.feasible, "pose {p}");
        assert_eq!(w.scale, None, "no bound limits the scale");
        assert!(
            w.modes[0].unwrap().tolerant,
            "a freed actuator of Fig. 2(c)"
        );
    }
    assert!(n > 0);
}

#[test]
fn bad_map_wrench_options_are_refused() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let nan = options([0.0, f64::NAN, 0.0], vec![], vec![]);
    assert!(Sweep::new(m, grid(), nan).is_err());
    let snapped = StaticFailure {
        leg: 0,
        joint: 1,
        mode: StaticMode::Broken,
    };
    let with_modes = options([0.0, 1.0, 0.0], vec![snapped], vec![ModeFamily::Broken]);
    assert!(Sweep::new(m, grid(), with_modes).is_err());
    let passive_free = StaticFailure {
        leg: 0,
        joint: 0,
        mode: StaticMode::Free,
    };
    assert!(Sweep::new(
        m,
        grid(),
        options([0.0, 1.0, 0.0], vec![passive_free], vec![])
    )
    .is_err());
    let twice = options([0.0, 1.0, 0.0], vec![snapped, snapped], vec![]);
    assert!(Sweep::new(m, grid(), twice).is_err());
    let no_leg = StaticFailure {
        leg: 9,
        joint: 0,
        mode: StaticMode::Jam,
    };
    assert!(Sweep::new(m, grid(), options([0.0, 1.0, 0.0], vec![no_leg], vec![])).is_err());
}
