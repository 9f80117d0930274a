//! Time of one `recover` call in Rust (inverse kinematics at the pose, then sec. 3.1 on
//! the failed leg), the reference for the Python binding's per-call overhead (README,
//! "Python"): Table 1 case 1, leg 1 of the 3-PRPR, rail joint d at 5 m/s.
//!
//!     cargo run --release -p parafault --example recover_timing [CALLS] [ROUNDS]
//!
//! Prints the median and the minimum over ROUNDS rounds (default 10) of CALLS calls
//! (default 2,000), in microseconds. `recover_timing 200 1` and `recover_timing 2200 1`
//! under `valgrind --tool=callgrind` give the instructions per call (bench/overhead.sh).

use std::hint::black_box;
use std::time::Instant;

use parafault::prelude::*;

fn main() {
    let model = match parafault::model::load("paper-3prpr") {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let AnyManipulator::Planar(robot) = &model.manipulator else {
        eprintln!("paper-3prpr is planar");
        std::process::exit(1);
    };
    let coords = Vector3::new(1.0, 0.5, (-30.0f64).to_radians());
    let v = Vector3::new(1.0, 2.0, 0.873);
    let fails = vec![(
        0usize,
        vec![JointFailure {
            joint: 0,
            velocity: 5.0,
        }],
    )];
    let opts = RecoveryOptions {
        tolerances: robot.tolerances,
        ..RecoveryOptions::default()
    };
    let arg = |k: usize, default: usize| {
        std::env::args()
            .nth(k)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let (calls, n_rounds) = (arg(1, 2_000).max(1), arg(2, 10).max(1));
    let mut rounds = Vec::new();
    for _ in 0..n_rounds {
        let t = Instant::now();
        for _ in 0..calls {
            let pose = robot.pose(black_box(&coords));
            let config = robot.inverse_kinematics(&pose, &[], None).ok();
            let r = config.and_then(|c| robot.recover(&c, black_box(&v), &fails, &opts).ok());
            black_box(r);
        }
        rounds.push(t.elapsed().as_secs_f64() * 1e6 / calls as f64);
    }
    rounds.sort_by(f64::total_cmp);
    println!(
        "Rust recover (IK + sec. 3.1), Table 1 case 1: median {:.2} us, min {:.2} us per call",
        rounds[rounds.len() / 2],
        rounds[0]
    );
}
