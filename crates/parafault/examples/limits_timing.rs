//! Rough timing of the per-leg computations of sec. 3.1.3 and 3.2 (not a benchmark harness: one
//! loop, wall clock, release build):
//!
//!     cargo run --release -p parafault --example limits_timing
//!
//! Cases: the sec. 4.2 leg of the 3-PRPR (eq. 25), d jammed, V = [1, 1, 0]; with
//! |l_dot| <= 0.8 (scaled optimum) and with loose limits (exact optimum); and
//! `failure_measures` with K = 2 (10 failure sets) with a twist.

use std::hint::black_box;
use std::time::Instant;

use parafault::joint::VelocityLimit;
use parafault::limits::{optimal, paper_iteration};
use parafault::prelude::*;
use parafault::recovery::joint_rates;
use parafault::singularity::failure_measures;

fn time(label: &str, n: u32, mut f: impl FnMut()) {
    let t = Instant::now();
    for _ in 0..n {
        f();
    }
    let per = t.elapsed().as_secs_f64() / f64::from(n);
    println!("{label:<45} {:>10.2} us", per * 1e6);
}

fn main() {
    let j = LegJacobian::<3>::from_row_slice(&[
        1.0, 0.0, 1.0, 0.0, //
        0.0, 2.0, 0.0, 0.25, //
        0.0, 1.0, 0.0, 1.0,
    ]);
    let v = Vector3::new(1.0, 1.0, 0.0);
    let opts = RecoveryOptions::default();
    let q = joint_rates(&j, &v, &opts).expect("regular leg");
    let f = [JointFailure::jam(0)];
    let tight = [None, None, Some(VelocityLimit::symmetric(0.8)), None];
    let loose = [
        None,
        Some(VelocityLimit::symmetric(5.0)),
        Some(VelocityLimit::symmetric(5.0)),
        None,
    ];
    let n = 20_000;
    time("paper_iteration, |l_dot| <= 0.8", n, || {
        black_box(paper_iteration(&j, &v, &q, &f, &tight, &opts).ok());
    });
    time("optimal, |l_dot| <= 0.8 (scaled)", n, || {
        black_box(optimal(&j, &v, &q, &f, &tight, &opts).ok());
    });
    time("optimal, loose limits (exact)", n, || {
        black_box(optimal(&j, &v, &q, &f, &loose, &opts).ok());
    });
    time("failure_measures, K = 2, with twist", n, || {
        black_box(failure_measures(&j, 2, Some(&v), &opts.tolerances).ok());
    });
}
