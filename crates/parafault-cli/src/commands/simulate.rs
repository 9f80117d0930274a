//! `parafault simulate`: a task path followed over time with joint failures (sec. 3.3 run
//! over time). Writes `--out DIR` whole or not at all: `timeseries.csv`, `summary.json`,
//! `path.svg`, `errors.png`, `joints.png`.

use anyhow::{Context, Result};
use parafault::manipulator::Manipulator;
use parafault::nalgebra::SVector;
use parafault::sim::path::Spline;
use parafault::sim::{
    check, failure_mode, simulate_with, Controller, FailureEvent, Path, SimError, SimOptions,
    StepProblem, Summary, Trajectory,
};

use parafault_io::plot::simulate::{plot_stride, simulate_plots, PlotSamples};
use parafault_io::simulate::{SimulateSummary, TimeseriesWriter};

use crate::cli::SimulateArgs;
use crate::input::{self, bad};
use crate::progress::Progress;

/// Largest number of steps of one run (guards against a typo in `--dt`).
const MAX_STEPS: usize = 5_000_000;

/// Largest estimated `timeseries.csv` without `--force` (bytes).
const MAX_BYTES_UNFORCED: u64 = 2_000_000_000;
/// Estimated bytes per cell of `timeseries.csv` (measured: 828 bytes a row of 44 cells on
/// paper-3prpr with `--compare`, rounded up). The rows are streamed to the file as the run
/// goes; memory holds at most
/// [`MAX_PLOT_SAMPLES`](parafault_io::plot::simulate::MAX_PLOT_SAMPLES) samples per controller for the plots.
const BYTES_PER_CELL: u64 = 20;

/// Refuses, unless `force`, a run whose `timeseries.csv` (`steps` samples per controller,
/// `controllers` controllers, `cells` columns) is estimated past [`MAX_BYTES_UNFORCED`]:
/// checked arithmetic, an overflow counts as too large.
fn check_size(steps: u64, controllers: u64, cells: u64, force: bool) -> Result<()> {
    let bytes = steps
        .checked_mul(controllers)
        .and_then(|r| r.checked_mul(cells))
        .and_then(|c| c.checked_mul(BYTES_PER_CELL));
    match bytes {
        _ if force => Ok(()),
        Some(b) if b <= MAX_BYTES_UNFORCED => Ok(()),
        _ => Err(bad(format!(
            "--dt, --duration: timeseries.csv would take about {} GB of disk, more than {} GB without --force",
            bytes.map_or("> 10^10".to_string(), |b| format!("{:.1}", b as f64 / 1e9)),
            MAX_BYTES_UNFORCED / 1_000_000_000
        ))),
    }
}

/// Runs the command.
pub fn run(a: &SimulateArgs) -> Result<()> {
    input::load_robot(&a.model)?.visit(Run(a))
}

/// The command as code generic over the task dimension, dispatched by the façade.
struct Run<'a>(&'a SimulateArgs);

impl parafault::robot::ManipulatorVisitor for Run<'_> {
    type Output = Result<()>;
    fn visit<const M: usize>(self, robot: &Manipulator<M>) -> Result<()> {
        run_m(robot, self.0)
    }
}

fn controller(text: &str) -> Result<Controller> {
    match text.trim().to_ascii_lowercase().as_str() {
        "none" => Ok(Controller::None),
        "paper" => Ok(Controller::Paper),
        "optimal" => Ok(Controller::Optimal),
        _ => Err(bad(format!(
            "--recover: '{text}' is not a controller (none, paper or optimal)"
        ))),
    }
}

/// Converts task coordinates typed on the command line (angles in degrees) to radians.
fn to_radians<const M: usize>(v: &[f64]) -> SVector<f64, M> {
    let from = if M == 3 { 2 } else { 3 };
    SVector::<f64, M>::from_fn(|r, _| if r >= from { v[r].to_radians() } else { v[r] })
}

fn parse_path<const M: usize>(spec: &str, duration: Option<f64>) -> Result<Path<M>> {
    let need_duration =
        || duration.ok_or_else(|| bad("--duration: needed with a line: or circle: path (seconds)"));
    let path_err = |e: parafault::sim::PathError| bad(format!("--path: {e}"));
    if let Some(rest) = spec.strip_prefix("line:") {
        let what = if M == 3 {
            "X0,Y0,PHI0,X1,Y1,PHI1 in m and degrees"
        } else {
            "X0,Y0,Z0,ROLL0,PITCH0,YAW0,X1,...,YAW1 in m and degrees"
        };
        let v = input::numbers("--path", rest, 2 * M, what)?;
        let start = to_radians::<M>(&v[..M]);
        let end = to_radians::<M>(&v[M..]);
        return Path::line(start, end, need_duration()?).map_err(path_err);
    }
    if let Some(rest) = spec.strip_prefix("circle:") {
        let (what, n) = if M == 3 {
            ("CX,CY,R,PHI in m and degrees", 4)
        } else {
            ("CX,CY,CZ,R,ROLL,PITCH,YAW in m and degrees", 7)
        };
        let v = input::numbers("--path", rest, n, what)?;
        let lin = if M == 3 { 2 } else { 3 };
        let mut c = vec![0.0; M];
        c[..lin].copy_from_slice(&v[..lin]);
        c[lin..].copy_from_slice(&v[lin + 1..]);
        return Path::circle(to_radians::<M>(&c), v[lin], need_duration()?).map_err(path_err);
    }
    let text = std::fs::read_to_string(spec).map_err(|e| {
        bad(format!(
            "--path: '{spec}' is not line:..., circle:... or a readable CSV file ({e})"
        ))
    })?;
    let mut times = Vec::new();
    let mut values = Vec::new();
    let header = if M == 3 {
        "t,px,py,phi_deg"
    } else {
        "t,px,py,pz,roll_deg,pitch_deg,yaw_deg"
    };
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let first = l.split(',').next().unwrap_or("").trim();
        if times.is_empty() && values.is_empty() && first.parse::<f64>().is_err() {
            continue; // header line
        }
        let v = input::numbers(&format!("--path {spec} line {}", n + 1), l, M + 1, header)?;
        times.push(v[0]);
        values.push(to_radians::<M>(&v[1..]));
    }
    let spline = Spline::new(times, values).map_err(|e| bad(format!("--path {spec}: {e}")))?;
    Ok(Path::Waypoints(spline))
}

fn parse_events<const M: usize>(
    robot: &Manipulator<M>,
    a: &SimulateArgs,
) -> Result<Vec<FailureEvent>> {
    if a.fails.is_empty() && a.fail_at.is_some() {
        return Err(bad(
            "--fail-at: give the failed joints with --fail LEG.JOINT=MODE",
        ));
    }
    let mut out = Vec::new();
    for f in &a.fails {
        let (leg, joint, value) = input::joint_ref("--fail", robot.legs(), f, None, false)?;
        let (mode_text, time) = match value.rsplit_once('@') {
            Some((m, t)) => (m, input::number("--fail", t.trim(), "failure time in s")?),
            None => match a.fail_at {
                Some(t) => (value, t),
                None => {
                    return Err(bad(format!(
                        "--fail: '{f}' has no time: write LEG.JOINT=MODE@T or give --fail-at T"
                    )))
                }
            },
        };
        let unit = robot.legs()[leg].joints[joint].kind.velocity_unit();
        let mode = failure_mode(mode_text).ok_or_else(|| {
            bad(format!(
                "--fail: '{mode_text}' is not a failure mode (jam, vel:V or V in {unit}, scale:K, free, broken)"
            ))
        })?;
        out.push(FailureEvent {
            time,
            leg,
            joint,
            mode,
        });
    }
    if let Some(e) = out.iter().find(|e| e.time < 0.0) {
        return Err(bad(format!(
            "--fail: failure time {} s is before the start (t = 0)",
            e.time
        )));
    }
    Ok(out)
}

fn sim_error(e: SimError) -> anyhow::Error {
    match e {
        SimError::Path(p) => bad(format!("--path: {p}")),
        SimError::BadEvent { .. } => bad(format!("--fail: {e}")),
        SimError::BadStep {
            dt,
            duration,
            gain,
            problem,
        } => match problem {
            StepProblem::Dt => bad(format!("--dt: {dt} s is not positive")),
            StepProblem::Duration => bad(format!("--duration: {duration} s is not positive")),
            StepProblem::Gain => bad(format!("--gain: {gain} must be finite and >= 0")),
            StepProblem::TooManySteps { steps } => bad(format!(
                "--dt: {steps} steps is too many; use a larger time step"
            )),
            _ => bad(format!("--dt/--duration/--gain: {e}")),
        },
        SimError::BadTaskWeights { .. } => bad(format!("--weights-task: {e}")),
        SimError::Start(k) => bad(format!("--path: the start pose is not reachable: {k}")),
        other => anyhow::Error::new(other).context("simulation failed"),
    }
}

fn run_m<const M: usize>(robot: &Manipulator<M>, a: &SimulateArgs) -> Result<()> {
    let path = parse_path::<M>(&a.path, a.duration)?;
    let duration = match a.duration {
        Some(d) => d,
        None => path.duration(),
    };
    // dt, duration, gain and the step count are checked by `sim::simulate`
    // (`SimError::BadStep`, mapped to the flags in `sim_error`); a step longer than the
    // run is this command's own rule.
    if a.dt > duration {
        return Err(bad(format!(
            "--dt: {} s is longer than the run ({duration} s)",
            a.dt
        )));
    }
    let chosen = controller(&a.recover)?;
    let events = parse_events(robot, a)?;
    let fixed = input::fixed_joints(robot.legs(), &a.joints)?;
    let controllers: Vec<Controller> = if a.compare {
        vec![Controller::None, Controller::Paper, Controller::Optimal]
    } else {
        vec![chosen]
    };
    let task_weights = crate::commands::platform::task_weights(&a.weights_task, M)?;
    // The size guard: samples t = 0, dt, ..., duration per controller, and the columns of
    // `TimeseriesWriter` (controller, t, desired and actual pose, two errors, twist, q and
    // qdot of every joint, seven status columns).
    // A bad dt or duration, or more than MAX_STEPS steps, is left to `simulate`'s own
    // messages.
    let steps = (duration / a.dt).ceil();
    let steps = if steps.is_finite() && steps >= 0.0 {
        steps
    } else {
        0.0
    };
    if a.dt > 0.0 && duration > 0.0 && steps <= MAX_STEPS as f64 {
        let joints: usize = robot.legs().iter().map(|l| l.joints.len()).sum();
        let cells = (2 + 3 * M + 2 + 2 * joints + 7) as u64;
        check_size(steps as u64 + 1, controllers.len() as u64, cells, a.force)?;
    }
    let opts_of = |c: Controller| SimOptions {
        dt: a.dt,
        duration,
        gain: a.gain,
        controller: c,
        fixed: fixed.clone(),
        recovery: robot.recovery_options(),
        max_steps: MAX_STEPS,
        task_weights: task_weights.clone(),
    };
    // bad input is refused before the output directory is touched
    check(robot, &path, &events, &opts_of(controllers[0])).map_err(sim_error)?;
    let stride = plot_stride(steps as usize + 1);
    // the length of the bar is known at the first step (steps per controller)
    let mut progress = Progress::new(0, "simulate");
    let runs = controllers.len() as u64;
    let result = crate::atomic::write_dir(&a.out, |dir| {
        let mut csv = TimeseriesWriter::create(&dir.join("timeseries.csv"), robot)?;
        let mut figures: Vec<(Controller, Summary)> = Vec::new();
        let mut kept: Vec<(Controller, Trajectory<M>)> = Vec::new();
        for &c in &controllers {
            let mut on_step = |done: usize, all: usize| {
                if done == 1 {
                    progress.set_len((all as u64).saturating_mul(runs));
                }
                progress.inc(1)
            };
            let mut plot = PlotSamples::new(stride, a.dt, &events);
            let mut write_error = None;
            let run = simulate_with(robot, &path, &events, &opts_of(c), &mut on_step, &mut |s| {
                csv.push(c, &s).map_err(|e| {
                    let text = e.to_string();
                    write_error = Some(e);
                    text
                })?;
                plot.offer(s);
                Ok(())
            });
            match run {
                Ok(f) => figures.push((c, f)),
                Err(e) => {
                    progress.finish();
                    return Err(match write_error {
                        Some(w) => anyhow::Error::new(w),
                        None => sim_error(e),
                    });
                }
            }
            kept.push((c, plot.into_trajectory(c, &events)));
        }
        progress.finish();
        csv.finish()?;
        let summary = SimulateSummary::from_summaries(
            robot,
            &a.path,
            a.dt,
            a.gain,
            a.compare,
            duration,
            &events,
            figures.clone(),
        )
        .to_value()?;
        let text = serde_json::to_string_pretty(&summary)?;
        std::fs::write(dir.join("summary.json"), text + "\n")
            .context("cannot write summary.json")?;
        simulate_plots(dir, robot, &path, &kept)?;
        Ok(figures)
    });
    let figures = result?;
    for (c, f) in &figures {
        for w in &f.warnings {
            eprintln!("warning: controller {}: {w}", c.as_str());
        }
    }
    crate::output::print(&parafault_io::report::simulate::table(
        robot.name(),
        robot.description(),
        &figures,
    ));
    crate::outln!(
        "wrote {} (timeseries.csv, summary.json, path.svg, path.png, errors.png, joints.png)",
        a.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use parafault::sim::simulate;

    #[test]
    fn writer_failing_midway_leaves_no_output_dir() {
        let model = parafault::robot::Robot::load("paper-3prpr").unwrap();
        let robot = model.as_planar().expect("planar model expected");
        let path = parse_path::<3>("line:0,0,-60,0.1,0,-60", Some(1.0)).unwrap();
        let opts = SimOptions {
            dt: 0.1,
            duration: 1.0,
            ..SimOptions::default()
        };
        let t = simulate(robot, &path, &[], &opts, &mut |_, _| {}).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let r: Result<()> = crate::atomic::write_dir(&out, |dir| {
            let mut csv = TimeseriesWriter::create(&dir.join("timeseries.csv"), robot)?;
            for s in &t.samples {
                csv.push(Controller::Paper, s)?;
            }
            csv.finish()?;
            assert!(dir.join("timeseries.csv").exists());
            anyhow::bail!("interrupted after the first file")
        });
        assert!(r.is_err());
        assert!(!out.exists(), "a half-written output directory was left");
        let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert!(left.is_empty(), "the staging directory was not removed");
    }
}
