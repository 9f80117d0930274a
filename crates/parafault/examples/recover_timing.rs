//! Time of one `recover` call in Rust as the Python binding's `Robot.recover` makes it
//! (the reference for the binding's per-call overhead, README "Python"): through the
//! façade, inverse kinematics at the pose, the platform-level analysis of the failure set
//! (sec. 2) and the recovery of sec. 3.1 on the failed leg; Table 1 case 1, leg 1 of the
//! 3-PRPR, rail joint d at 5 m/s.
//!
//!     cargo run --release -p parafault --example recover_timing [CALLS] [ROUNDS]
//!
//! Prints the median and the minimum over ROUNDS rounds (default 10) of CALLS calls
//! (default 2,000), in microseconds. `recover_timing 200 1` and `recover_timing 2200 1`
//! under `valgrind --tool=callgrind` give the instructions per call (bench/overhead.sh).

use std::hint::black_box;
use std::time::Instant;

use parafault::failure::{Failure, FailureMode, JointFailure};
use parafault::robot::{RecoverOptions, Robot};

fn main() {
    let robot = match Robot::load("paper-3prpr") {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let pose = [1.0, 0.5, (-30.0f64).to_radians()];
    let twist = [1.0, 2.0, 0.873];
    let all = [Failure {
        leg: 0,
        joint: 0,
        mode: FailureMode::Velocity(5.0),
    }];
    let fails = vec![(
        0usize,
        vec![JointFailure {
            joint: 0,
            velocity: 5.0,
        }],
    )];
    let opts = RecoverOptions::default();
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
            let config = robot.inverse_kinematics(black_box(&pose), &[]).ok();
            let r = config.and_then(|c| {
                let p = robot.platform(&c, black_box(&twist), &all, None).ok()?;
                let r = robot.recover(&c, black_box(&twist), &fails, &opts).ok()?;
                Some((p, r))
            });
            black_box(r);
        }
        rounds.push(t.elapsed().as_secs_f64() * 1e6 / calls as f64);
    }
    rounds.sort_by(f64::total_cmp);
    println!(
        "Rust recover (IK + platform analysis + sec. 3.1, as Robot.recover), Table 1 case 1: median {:.2} us, min {:.2} us per call",
        rounds[rounds.len() / 2],
        rounds[0]
    );
}
