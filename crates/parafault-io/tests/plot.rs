//! The plot module: the bounded sample set of the simulate plots keeps every stride-th
//! sample, the first sample at or after each failure and the last one; the plots of a run
//! and of a map are written (PNG files, and an SVG); a plot that cannot be written is a
//! typed error naming the file.
#![cfg(feature = "plot")]

mod common;
use common::Stats;
use parafault::map::accum::MapStats;
use parafault::map::{Axis, Grid, GridSpec, MapOptions, Sweep};
use parafault::nalgebra::SVector;
use parafault::robot::Robot;
use parafault::sim::{failure_mode, simulate, Controller, FailureEvent, Path, SimOptions};
use parafault_io::map::{metadata, RASTER_CELLS};
use parafault_io::plot::simulate::{plot_stride, simulate_plots, PlotSamples, MAX_PLOT_SAMPLES};
use parafault_io::plot::PlotError;

const PNG: &[u8] = b"\x89PNG\r\n\x1a\n";

fn run() -> (
    Robot,
    Path<3>,
    Vec<FailureEvent>,
    Vec<(Controller, parafault::sim::Trajectory<3>)>,
) {
    let robot = Robot::load("paper-3prpr").unwrap();
    let m = robot.as_planar().unwrap();
    let a = SVector::<f64, 3>::new(0.0, 0.0, (-60f64).to_radians());
    let b = SVector::<f64, 3>::new(0.1, 0.05, (-55f64).to_radians());
    let path = Path::line(a, b, 1.0).unwrap();
    let events = vec![FailureEvent {
        time: 0.505,
        leg: 0,
        joint: 0,
        mode: failure_mode("jam").unwrap(),
    }];
    let opts = SimOptions {
        dt: 0.01,
        ..SimOptions::default()
    };
    let t = simulate(m, &path, &events, &opts, &mut |_, _| {}).unwrap();
    let runs = vec![(Controller::Paper, t)];
    (robot, path, events, runs)
}

#[test]
fn plot_samples_keep_the_stride_the_failure_and_the_last_sample() {
    assert_eq!(plot_stride(1), 1);
    assert_eq!(plot_stride(MAX_PLOT_SAMPLES), 1);
    assert_eq!(plot_stride(MAX_PLOT_SAMPLES + 1), 2);
    let (_, _, events, runs) = run();
    let all = &runs[0].1.samples;
    assert_eq!(all.len(), 101, "t = 0, 0.01, ..., 1");
    let mut p = PlotSamples::new(7, 0.01, &events);
    for s in all {
        p.offer(s.clone());
    }
    let kept = p.into_trajectory(Controller::Paper, &events);
    let times: Vec<f64> = kept.samples.iter().map(|s| s.t).collect();
    // every 7th sample, the first at or after t = 0.505 (index 51) and the last (100)
    let mut want: Vec<usize> = (0..101).step_by(7).collect();
    want.push(51);
    want.push(100);
    want.sort();
    want.dedup();
    let want_t: Vec<f64> = want.iter().map(|&k| all[k].t).collect();
    assert_eq!(times, want_t);
    assert_eq!(kept.events, events);
    // stride 1 keeps every sample
    let mut one = PlotSamples::new(1, 0.01, &events);
    for s in all {
        one.offer(s.clone());
    }
    assert_eq!(
        one.into_trajectory(Controller::Paper, &events).samples,
        *all
    );
}

#[test]
fn simulate_plots_are_written_and_errors_name_the_file() {
    let (robot, path, _, runs) = run();
    let m = robot.as_planar().unwrap();
    let dir = tempfile::tempdir().unwrap();
    simulate_plots(dir.path(), m, &path, &runs).unwrap();
    for f in ["path.png", "errors.png", "joints.png"] {
        let bytes = std::fs::read(dir.path().join(f)).unwrap();
        assert!(bytes.starts_with(PNG), "{f} is not a PNG");
    }
    let svg = std::fs::read_to_string(dir.path().join("path.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("paper-3prpr"));
    assert!(matches!(
        simulate_plots(dir.path(), m, &path, &[]),
        Err(PlotError::NoRuns)
    ));
    // into a directory that does not exist: a typed error naming the file
    let missing = dir.path().join("missing").join("errors.png");
    let e = parafault_io::plot::simulate::errors_png(&missing, m, &runs).unwrap_err();
    assert!(
        matches!(&e, PlotError::Draw { path, .. } if *path == missing),
        "{e:?}"
    );
    assert!(e.to_string().contains("errors.png"), "{e}");
}

#[test]
fn map_plots_draw_the_heatmaps_and_the_nd_plots() {
    let robot = Robot::load("paper-3prpr").unwrap();
    let m = robot.as_planar().unwrap();
    let spec = GridSpec::parse("x=-1.5:1.5:5,y=-1.2:1.2:4,phi=-40:20:3", 3).unwrap();
    let grid = spec.grid(3).unwrap();
    let twist = SVector::<f64, 3>::new(1.0, 2.0, 0.873);
    let sweep = Sweep::new(m, grid.clone(), MapOptions::new(twist, SVector::zeros())).unwrap();
    let plane: Grid = *sweep.grid();
    let mut s = Stats(
        MapStats::with_axes(&grid, &plane, sweep.sets_per_pose(), RASTER_CELLS),
        grid.clone(),
    );
    s.0.keep_panels(&grid);
    parafault_io::map::run(&sweep, 0..grid.len(), 1, &mut s, &mut |_| Ok(())).unwrap();
    let meta = metadata(m, &sweep, parafault::map::Shard::new(1, 1).unwrap(), false);
    let dir = tempfile::tempdir().unwrap();
    let draw = |threads| {
        parafault_io::plot::map::map_plots(
            dir.path(),
            &meta,
            0..grid.len(),
            &s.0,
            &[],
            None,
            &plane,
            &grid,
            threads,
        )
    };
    draw(1).unwrap();
    let files = [
        "sigma_min.png",
        "recoverable.png",
        "fault_tolerant_by_axis.png",
        "heatmaps_by_phi.png",
    ];
    let one: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(dir.path().join(f)).unwrap())
        .collect();
    for (f, b) in files.iter().zip(&one) {
        assert!(b.starts_with(PNG), "{f}");
    }
    // drawn on two threads: the same bytes
    draw(2).unwrap();
    for (f, b) in files.iter().zip(&one) {
        assert_eq!(&std::fs::read(dir.path().join(f)).unwrap(), b, "{f}");
    }
    // a heatmap that cannot be written names its file
    let nowhere = dir.path().join("missing");
    let e = parafault_io::plot::map::heatmaps(
        &nowhere,
        &s.0,
        &Grid {
            x: Axis::new(-1.5, 1.5, 5).unwrap(),
            y: Axis::new(-1.2, 1.2, 4).unwrap(),
        },
        &meta.base_points,
        meta.sets_per_pose,
        1,
        "context",
    )
    .unwrap_err();
    match e {
        PlotError::Draw { path, .. } => assert_eq!(path, nowhere.join("sigma_min.png")),
        other => panic!("not a Draw error: {other:?}"),
    }
}
