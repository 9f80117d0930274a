//! Integration error of `parafault::sim` against the time step.
//!
//! `cargo run --release -p parafault --example sim_convergence`
//!
//! The 3-PRPR follows a circle (radius 0.25 m, phi = -60 deg, 2 s) with the prismatic
//! joint l of leg 1 jammed at t = 1 s and no recovery, open loop: the platform's motion
//! then depends on the state, so the end pose carries the integrator's error. The error
//! is measured against a run with dt = 1/1600 s (max-norm over px, py, phi).

use parafault::failure::FailureMode;
use parafault::model::{self, AnyManipulator};
use parafault::nalgebra::SVector;
use parafault::sim::{simulate, Controller, FailureEvent, Path, SimOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let AnyManipulator::Planar(robot) = model::load("paper-3prpr")?.manipulator else {
        return Err("paper-3prpr is planar".into());
    };
    let path = Path::circle(
        SVector::<f64, 3>::new(0.0, 0.0, (-60f64).to_radians()),
        0.25,
        2.0,
    )?;
    let events = [FailureEvent {
        time: 1.0,
        leg: 0,
        joint: 2,
        mode: FailureMode::Jammed,
    }];
    let end = |dt: f64| -> Result<SVector<f64, 3>, Box<dyn std::error::Error>> {
        let opts = SimOptions {
            dt,
            duration: 2.0,
            gain: 0.0,
            controller: Controller::None,
            ..SimOptions::default()
        };
        let t = simulate(&robot, &path, &events, &opts, &mut |_, _| {})?;
        Ok(t.samples.last().ok_or("no samples")?.actual)
    };
    let reference = end(1.0 / 1600.0)?;
    println!("{:>10} {:>14} {:>8}", "dt [s]", "end error", "ratio");
    let mut prev: Option<f64> = None;
    for n in [10, 20, 40, 80, 160] {
        let dt = 1.0 / n as f64;
        let e = (end(dt)? - reference).amax();
        let ratio = prev.map_or(String::new(), |p| format!("{:.1}", p / e));
        println!("{dt:>10.5} {e:>14.3e} {ratio:>8}");
        prev = Some(e);
    }
    Ok(())
}
