//! Inverse kinematics of one 6-UPS leg of `stewart-6ups`: the closed form of `ik.rs`
//! (through `Leg::inverse`) against Newton iterations from the home configuration
//! (`Leg::inverse_newton`), at a pose inside the documented workspace.
//!
//! Run: `cargo bench -p parafault --bench spatial_ik`.

use criterion::{criterion_group, criterion_main, Criterion};
use parafault::nalgebra::SVector;
use parafault::prelude::*;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let AnyManipulator::Spatial(r) = parafault::model::load("stewart-6ups")
        .expect("built-in")
        .manipulator
    else {
        return;
    };
    let pose = r.pose(&SVector::<f64, 6>::new(
        0.1,
        -0.05,
        1.1,
        5f64.to_radians(),
        -8f64.to_radians(),
        12f64.to_radians(),
    ));
    let leg = &r.legs()[0];
    let fixed = vec![None; leg.len()];
    let tol = r.tolerances;
    c.bench_function("ups leg ik closed form", |b| {
        b.iter(|| leg.inverse(0, black_box(&pose), 6, &fixed, None, &tol))
    });
    c.bench_function("ups leg ik newton", |b| {
        b.iter(|| leg.inverse_newton(0, black_box(&pose), 6, &fixed, None, &tol))
    });
    c.bench_function("stewart-6ups inverse_kinematics (6 legs)", |b| {
        b.iter(|| r.inverse_kinematics(black_box(&pose), &[], None))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
