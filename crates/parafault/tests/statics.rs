//! Statics identities (issue 14): virtual work, `-J^-T W` without redundancy, the
//! dimension of the internal-force space, Fig. 2(c) against Fig. 1 with a freed
//! actuator, the duals of eq. 5 and 9, effort limits through the conic solver.

use parafault::manipulator::{Configuration, Manipulator};
use parafault::nalgebra::{DMatrix, DVector, SVector};
use parafault::prelude::*;
use parafault::statics::{
    statics, StaticFailure, StaticMode, Statics, StaticsOptions, WrenchVerdict,
};

/// Fig. 2(c), built in since issue 10.
const FIG2C: &str = "paper-fig2c";

/// A small deterministic generator (xorshift), values in [-1, 1].
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn vec<const M: usize>(&mut self, scale: f64) -> SVector<f64, M> {
        SVector::<f64, M>::from_fn(|_, _| scale * self.next())
    }
}

fn home<const M: usize>(robot: &Robot) -> Configuration {
    robot.home_configuration().unwrap().unwrap()
}

fn run<const M: usize>(
    m: &Manipulator<M>,
    c: &Configuration,
    w: &SVector<f64, M>,
    f: &[StaticFailure],
) -> Statics {
    statics(m, c, w, f, &StaticsOptions::default()).unwrap()
}

fn fail(leg: usize, joint: usize, mode: StaticMode) -> StaticFailure {
    StaticFailure { leg, joint, mode }
}

/// W* . V == sum_i tau_i . q_dot_i for random admissible motions (every leg closes:
/// J_i q_dot_i = V, with a random self-motion where the leg has one).
fn check_virtual_work<const M: usize>(
    m: &Manipulator<M>,
    c: &Configuration,
    s: &Statics,
    rng: &mut Rng,
) {
    let tol = Tolerances::default();
    for _ in 0..5 {
        let v = DVector::from_column_slice(rng.vec::<M>(1.0).as_slice());
        let mut power = 0.0;
        for (i, tau) in s.joint_efforts.iter().enumerate() {
            let j = parafault::recovery::to_dmatrix(&m.leg_jacobian(c, i).unwrap());
            let g = parafault::linalg::pinv(&j, &tol).unwrap().inverse;
            let z = DMatrix::<f64>::identity(j.ncols(), j.ncols()) - &g * &j;
            let r = DVector::from_fn(j.ncols(), |_, _| rng.next());
            let q_dot = &g * &v + z * r;
            assert!((&j * &q_dot - &v).amax() < 1e-9, "not admissible");
            power += tau.dot(&q_dot);
        }
        let wv = s.wrench.dot(&v);
        assert!(
            (wv - power).abs() < 1e-9 * (1.0 + wv.abs()),
            "virtual work: W.V = {wv}, tau.q_dot = {power}"
        );
    }
}

#[test]
fn virtual_work_holds_for_every_admissible_motion() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for name in ["paper-3rpr", "paper-3prpr", FIG2C, "3rrr"] {
        let robot = Robot::load(name).unwrap();
        let m = robot.as_planar().unwrap();
        let c = home::<3>(&robot);
        let fails: Vec<Vec<StaticFailure>> = vec![
            vec![],
            vec![fail(0, 1, StaticMode::Free)],
            vec![fail(1, 1, StaticMode::Effort(3.0))],
            vec![fail(2, 0, StaticMode::Broken)],
        ];
        for f in &fails {
            if f.iter().any(|x| {
                !m.legs()[x.leg].joints[x.joint].actuation.is_active()
                    && !matches!(x.mode, StaticMode::Broken)
            }) {
                continue;
            }
            for _ in 0..4 {
                let w = rng.vec::<3>(10.0);
                let s = run(m, &c, &w, f);
                check_virtual_work(m, &c, &s, &mut rng);
            }
        }
    }
    for name in ["stewart-6ups", "redundant-6pups"] {
        let robot = Robot::load(name).unwrap();
        let m = robot.as_spatial().unwrap();
        let c = home::<6>(&robot);
        for _ in 0..4 {
            let w = rng.vec::<6>(10.0);
            let s = run(m, &c, &w, &[]);
            check_virtual_work(m, &c, &s, &mut rng);
            let l = m.legs()[0].joint_index("l").unwrap();
            let s = run(m, &c, &w, &[fail(0, l, StaticMode::Free)]);
            check_virtual_work(m, &c, &s, &mut rng);
        }
    }
}

#[test]
fn passive_and_free_joints_carry_no_effort() {
    let robot = Robot::load(FIG2C).unwrap();
    let m = robot.as_planar().unwrap();
    let c = home::<3>(&robot);
    let s = run(
        m,
        &c,
        &SVector::<f64, 3>::new(3.0, -2.0, 0.5),
        &[fail(1, 0, StaticMode::Free)],
    );
    for (i, tau) in s.joint_efforts.iter().enumerate() {
        for (k, j) in m.legs()[i].joints.iter().enumerate() {
            if !j.actuation.is_active() || (i, k) == (1, 0) {
                assert!(tau[k].abs() < 1e-9, "leg {i} joint {k}: {}", tau[k]);
            }
        }
    }
    // Actuator efforts are the joint efforts of the active joints.
    for (a, e) in s.actuators.iter().zip(s.efforts.iter()) {
        assert!((s.joint_efforts[a.leg][a.joint] - e).abs() < 1e-12);
    }
}

#[test]
fn non_redundant_efforts_are_minus_j_inverse_transpose_w() {
    let mut rng = Rng(12345);
    let check = |s: &Statics, jac: &DMatrix<f64>, w: &DVector<f64>| {
        let jt_inv = jac.transpose().try_inverse().unwrap();
        let expected = -(jt_inv * w);
        assert!(
            (&s.efforts - &expected).amax() < 1e-9 * (1.0 + expected.amax()),
            "{} vs {}",
            s.efforts,
            expected
        );
        assert_eq!(s.verdict, WrenchVerdict::Full);
        assert_eq!(s.internal_forces.ncols(), 0);
        // The wrench map is -J^T and maps the efforts back onto W.
        let h = s.wrench_map.as_ref().unwrap();
        assert!((h * &s.efforts - w).amax() < 1e-9 * (1.0 + w.amax()));
    };
    for name in ["paper-3rpr", "3rrr"] {
        let robot = Robot::load(name).unwrap();
        let m = robot.as_planar().unwrap();
        for pose in [
            [0.0, 0.0, -std::f64::consts::FRAC_PI_6],
            [0.2, -0.1, -0.3],
            [-0.15, 0.25, 0.2],
        ] {
            let Ok(c) = robot.inverse_kinematics(&pose, &[]) else {
                continue;
            };
            let jac = m.control(&c).unwrap().jacobian.unwrap();
            let w = rng.vec::<3>(10.0);
            let s = run(m, &c, &w, &[]);
            check(&s, &jac, &DVector::from_column_slice(w.as_slice()));
        }
    }
    let robot = Robot::load("stewart-6ups").unwrap();
    let m = robot.as_spatial().unwrap();
    let c = home::<6>(&robot);
    let jac = m.control(&c).unwrap().jacobian.unwrap();
    let w = rng.vec::<6>(10.0);
    let s = run(m, &c, &w, &[]);
    check(&s, &jac, &DVector::from_column_slice(w.as_slice()));
}

#[test]
fn internal_force_space_has_dimension_rows_minus_m() {
    for (name, rows) in [
        ("paper-3rpr", 3),
        ("paper-3prpr", 3),
        (FIG2C, 6),
        ("3rrr", 3),
        ("stewart-6ups", 6),
    ] {
        let robot = Robot::load(name).unwrap();
        // A regular pose (phi = 0 is an actuation singularity of the 3-PRPR at home).
        let (s, m) = match (robot.as_planar(), robot.as_spatial()) {
            (Some(p), _) => {
                let c = robot
                    .inverse_kinematics(&[0.1, 0.05, (-30.0f64).to_radians()], &[])
                    .unwrap();
                (run(p, &c, &SVector::zeros(), &[]), 3)
            }
            (_, Some(sp)) => (run(sp, &home::<6>(&robot), &SVector::zeros(), &[]), 6),
            _ => unreachable!(),
        };
        assert_eq!(s.constraint_rows, rows, "{name}");
        assert_eq!(s.internal_forces.ncols(), rows - m, "{name}");
        // Internal forces leave the platform wrench zero: the wrench map sends them to 0.
        if let Some(h) = &s.wrench_map {
            assert!((h * &s.internal_forces).amax() < 1e-9, "{name}");
        }
    }
}

#[test]
fn a_freed_actuator_of_fig2c_keeps_every_wrench_but_not_of_fig1() {
    let mut rng = Rng(777);
    let fig2c = Robot::load(FIG2C).unwrap();
    let m2 = fig2c.as_planar().unwrap();
    let fig1 = Robot::load("paper-3rpr").unwrap();
    let m1 = fig1.as_planar().unwrap();
    for pose in [
        [0.0, 0.0, -std::f64::consts::FRAC_PI_6],
        [0.3, -0.2, -0.4],
        [-0.2, 0.3, 0.1],
    ] {
        let c2 = fig2c.inverse_kinematics(&pose, &[]).unwrap();
        let c1 = fig1.inverse_kinematics(&pose, &[]).unwrap();
        let n_act = m2.legs().len() * 2;
        for k in 0..n_act {
            let (leg, joint) = (k / 2, k % 2);
            let f = [fail(leg, joint, StaticMode::Free)];
            for _ in 0..5 {
                let w = rng.vec::<3>(10.0);
                let s = run(m2, &c2, &w, &f);
                assert_eq!(s.verdict, WrenchVerdict::Full, "fig2c {pose:?} free {k}");
                assert!(s.dwrench.amax() < 1e-9);
                assert!(s.efforts[k].abs() < 1e-9);
                assert_eq!(s.constraint_rows, 5);
                assert_eq!(s.internal_forces.ncols(), 2);
            }
        }
        // Fig. 1: a freed l_i leaves 2 rows; a generic W is lost in part.
        for leg in 0..3 {
            let w = rng.vec::<3>(10.0);
            let s = run(m1, &c1, &w, &[fail(leg, 1, StaticMode::Free)]);
            assert_eq!(
                s.verdict,
                WrenchVerdict::Partial,
                "fig1 {pose:?} free leg {leg}"
            );
            assert!(s.recoverable.iter().any(|r| !r));
            assert_eq!(s.constraint_rows, 2);
        }
    }
}

#[test]
fn duals_of_eq5_and_eq9_recover_the_same_wrench() {
    let mut rng = Rng(4242);
    for name in ["paper-3rpr", FIG2C] {
        let robot = Robot::load(name).unwrap();
        let m = robot.as_planar().unwrap();
        let c = home::<3>(&robot);
        for f in [
            vec![fail(0, 1, StaticMode::Free)],
            vec![fail(2, 1, StaticMode::Effort(-4.0))],
            vec![fail(1, 0, StaticMode::Broken)],
        ] {
            let w = rng.vec::<3>(10.0);
            let s = run(m, &c, &w, &f);
            let h = s.wrench_map.clone().unwrap();
            let lost = s.lost_wrench.clone().unwrap();
            let corr = s.dtau_corr.clone().unwrap();
            let wv = DVector::from_column_slice(w.as_slice());
            // W_f = H tau_h - dW_f; W_r = W_f + H dtau_corr == the wrench held.
            let w_r = &h * &s.healthy_efforts - &lost + &h * &corr;
            assert!(
                (&w_r - &s.wrench).amax() < 1e-9 * (1.0 + wv.amax()),
                "{name} {f:?}: {w_r} vs {}",
                s.wrench
            );
            // Failed actuators get no correction.
            for (k, a) in s.actuators.iter().enumerate() {
                if a.state != parafault::statics::ActuatorState::Healthy {
                    assert_eq!(corr[k], 0.0);
                }
            }
        }
    }
}

#[test]
fn stuck_effort_nothing_balances_is_infeasible_and_a_freed_rail_costs_the_prpr_leg() {
    let robot = Robot::load("paper-3prpr").unwrap();
    let m = robot.as_planar().unwrap();
    let c = home::<3>(&robot);
    let w = SVector::<f64, 3>::new(1.0, 2.0, 0.3);
    // Rail d_1 free: leg 1 carries nothing.
    let s = run(m, &c, &w, &[fail(0, 0, StaticMode::Free)]);
    assert_eq!(s.constraint_rows, 2);
    assert!(s.leg_wrenches[0].amax() < 1e-12);
    assert_eq!(s.verdict, WrenchVerdict::Partial);
    // ... and its l_1 stuck at 5 N pushes a self-motion nothing holds.
    let s = run(
        m,
        &c,
        &w,
        &[
            fail(0, 0, StaticMode::Free),
            fail(0, 2, StaticMode::Effort(5.0)),
        ],
    );
    assert_eq!(s.verdict, WrenchVerdict::Infeasible);
    assert!(!s.feasible);
    assert!(s.efforts.iter().all(|x| x.is_finite()));
}

#[test]
fn effort_limits_bound_the_efforts_and_give_the_largest_scale() {
    let robot = Robot::load(FIG2C).unwrap();
    let m = robot.as_planar().unwrap();
    let c = home::<3>(&robot);
    let w = SVector::<f64, 3>::new(40.0, -25.0, 6.0);
    let free = run(m, &c, &w, &[]);
    let peak = free.efforts.amax();
    // Limits at half the unbounded peak: W may still be held (redundancy), never beyond.
    let lim = 0.5 * peak;
    let mut opts = StaticsOptions::default();
    for i in 0..3 {
        for j in 0..2 {
            opts.limits
                .push((i, j, parafault::joint::EffortLimit::symmetric(lim)));
        }
    }
    let s = statics(m, &c, &w, &[], &opts).unwrap();
    let tol = 1e-6 * lim;
    assert!(
        s.efforts.iter().all(|e| e.abs() <= lim + tol),
        "{}",
        s.efforts
    );
    let scale = s.scale.unwrap();
    assert_eq!(s.feasible, scale >= 1.0 - 1e-6);
    assert!(!s.at_limits.is_empty());
    // Held at the scale, within the limits: the wrench held is s W when not feasible.
    if !s.feasible {
        let sw = w * scale;
        assert!((&s.wrench - DVector::from_column_slice(sw.as_slice())).amax() < 1e-6 * peak);
    }
    // Tiny limits: scale well below 1, not feasible; generous ones: feasible, scale > 1.
    let mut tight = opts.clone();
    for l in &mut tight.limits {
        l.2 = parafault::joint::EffortLimit::symmetric(0.01 * peak);
    }
    let s = statics(m, &c, &w, &[], &tight).unwrap();
    assert!(!s.feasible);
    assert!(s.scale.unwrap() < 0.1);
    let mut loose = opts.clone();
    for l in &mut loose.limits {
        l.2 = parafault::joint::EffortLimit::symmetric(10.0 * peak);
    }
    let s = statics(m, &c, &w, &[], &loose).unwrap();
    assert!(s.feasible);
    assert!(s.scale.unwrap() > 1.0);
    assert!(
        (&s.efforts - &free.efforts).amax() < 1e-5 * peak,
        "QP optimum = unbounded minimum norm"
    );
}

#[test]
fn bad_inputs_are_errors() {
    let robot = Robot::load("paper-3rpr").unwrap();
    let m = robot.as_planar().unwrap();
    let c = home::<3>(&robot);
    let w = SVector::<f64, 3>::new(1.0, 0.0, 0.0);
    let o = StaticsOptions::default();
    assert!(statics(m, &c, &w, &[fail(0, 0, StaticMode::Free)], &o).is_err());
    assert!(statics(m, &c, &w, &[fail(5, 0, StaticMode::Jam)], &o).is_err());
    assert!(statics(m, &c, &w, &[fail(0, 9, StaticMode::Jam)], &o).is_err());
    assert!(statics(
        m,
        &c,
        &w,
        &[fail(0, 1, StaticMode::Jam), fail(0, 1, StaticMode::Free)],
        &o
    )
    .is_err());
    let bad_w = StaticsOptions {
        weights: Some(vec![1.0, -1.0, 1.0]),
        ..o.clone()
    };
    assert!(statics(m, &c, &w, &[], &bad_w).is_err());
    let nan = SVector::<f64, 3>::new(f64::NAN, 0.0, 0.0);
    assert!(statics(m, &c, &nan, &[], &o).is_err());
}

/// The cable-4 model: wrench feasibility within the tension box [0.001, 60] N (an LP and
/// a QP through clarabel) against brute force: the wrenches the box gives are the convex
/// hull of the images of its 16 vertices, tested along every facet normal `h_i x h_j`
/// of that zonotope. The wrench map is built here from the geometry (cable i pulls B_i
/// towards A_i), not taken from the library.
#[test]
fn cable_wrench_feasibility_matches_vertex_enumeration() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let (lo, hi) = (0.001, 60.0);
    let mut rng = Rng(0x2545F4914F6CDD1D);
    let (mut n_in, mut n_out) = (0, 0);
    for case in 0..300 {
        let pose = [0.5 * rng.next(), 0.5 * rng.next(), 0.25 * rng.next()];
        let c = robot.inverse_kinematics(&pose, &[]).unwrap();
        let w = SVector::<f64, 3>::new(60.0 * rng.next(), 60.0 * rng.next(), 8.0 * rng.next());
        // Wrench map from the geometry.
        let (cph, sph) = (pose[2].cos(), pose[2].sin());
        let h = DMatrix::from_fn(3, 4, |r, k| {
            let leg = &m.legs()[k];
            let b = leg.platform_point;
            let rb = [cph * b.x - sph * b.y, sph * b.x + cph * b.y];
            let bw = [pose[0] + rb[0], pose[1] + rb[1]];
            let d = [leg.base.x - bw[0], leg.base.y - bw[1]];
            let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
            let u = [d[0] / n, d[1] / n];
            [u[0], u[1], rb[0] * u[1] - rb[1] * u[0]][r]
        });
        let verts: Vec<DVector<f64>> = (0..16u32)
            .map(|bits| {
                let t = DVector::from_fn(4, |k, _| if bits >> k & 1 == 1 { hi } else { lo });
                &h * t
            })
            .collect();
        let wv = DVector::from_column_slice(w.as_slice());
        let mut margin = f64::INFINITY;
        for i in 0..4 {
            for j in i + 1..4 {
                let n = h.column(i).cross(&h.column(j));
                let len = n.norm();
                if len < 1e-9 {
                    continue;
                }
                for sgn in [1.0, -1.0] {
                    let nn = &n * (sgn / len);
                    let support = verts.iter().map(|p| p.dot(&nn)).fold(f64::MIN, f64::max);
                    margin = margin.min(support - wv.dot(&nn));
                }
            }
        }
        let s = run(m, &c, &w, &[]);
        assert!(s.efforts.iter().all(|x| x.is_finite()), "case {case}: NaN");
        assert!(s.wrench.iter().all(|x| x.is_finite()), "case {case}: NaN");
        let cm = s.capacity_margin.unwrap();
        assert!(
            (cm - margin).abs() < 1e-9 * (1.0 + margin.abs()),
            "case {case}: capacity margin {cm} vs {margin}"
        );
        assert_eq!(s.wrench_closure, Some(true), "case {case}");
        if margin > 1e-6 {
            n_in += 1;
            assert!(
                s.feasible,
                "case {case}: feasible by enumeration (margin {margin})"
            );
            for t in s.efforts.iter() {
                assert!(
                    *t >= lo - 1e-6 && *t <= hi + 1e-6,
                    "case {case}: tension {t}"
                );
            }
            assert!(
                (&h * &s.efforts - &wv).amax() < 1e-6,
                "case {case}: H t != W"
            );
            assert!(s.scale.unwrap() >= 1.0 - 1e-6);
        } else if margin < -1e-6 {
            n_out += 1;
            assert!(
                !s.feasible,
                "case {case}: infeasible by enumeration (margin {margin})"
            );
            if let Some(sc) = s.scale {
                assert!(sc < 1.0 + 1e-6, "case {case}: scale {sc}");
            }
        }
    }
    assert!(
        n_in > 30 && n_out > 30,
        "both kinds sampled: {n_in} in, {n_out} out"
    );
}

#[test]
fn a_snapped_cable_loses_wrench_closure() {
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let c = home::<3>(&robot);
    let w = SVector::<f64, 3>::new(0.0, 9.81, 0.0);
    for leg in 0..4 {
        let s = run(m, &c, &w, &[fail(leg, 1, StaticMode::Broken)]);
        assert_eq!(s.wrench_closure, Some(false), "cable {leg} snapped");
        assert_eq!(s.internal_forces.ncols(), 0);
        assert!(s.efforts[leg] == 0.0);
    }
    let s = run(m, &c, &w, &[]);
    assert_eq!(s.wrench_closure, Some(true));
    assert!(s.feasible);
    assert!(s.capacity_margin.unwrap() > 0.0);
}

/// The spatial cable-8 model (8 cables, 6 freedoms, tensions in [5, 500] N): wrench
/// feasibility against brute force. The wrench map H (6 x 8: column i = [u_i; R b_i x
/// u_i], u_i the unit vector from B_i to A_i) is built here from the model's geometry;
/// the tensions with H t = W are t_p + N z (t_p = H^+ W, N a basis of null(H), z in R^2),
/// and the tension box is a polygon in z: W is holdable iff some vertex of the 16
/// half-planes' arrangement lies in all of them. A wrench counts as clearly feasible when
/// it is so for the box shrunk by 1e-3 N, clearly infeasible when not even for the box
/// grown by 1e-3 N; the library's LP must agree on both kinds.
#[test]
fn cable8_wrench_feasibility_matches_vertex_enumeration() {
    use parafault::nalgebra::{Rotation3, SymmetricEigen, Vector3};
    let robot = Robot::load("cable-8").unwrap();
    let m = robot.as_spatial().unwrap();
    assert_eq!(m.legs().len(), 8);
    let (lo, hi) = (5.0, 500.0);
    // Is there z with lo + d <= t_p + N z <= hi - d (d: shrink, < 0 grows the box)?
    let holdable = |tp: &DVector<f64>, n: &DMatrix<f64>, d: f64| -> bool {
        // rows a_k . z <= b_k
        let mut rows = Vec::new();
        for k in 0..8 {
            let a = [n[(k, 0)], n[(k, 1)]];
            rows.push((a, hi - d - tp[k]));
            rows.push(([-a[0], -a[1]], tp[k] - lo - d));
        }
        for i in 0..rows.len() {
            for j in i + 1..rows.len() {
                let (a, b) = (rows[i].0, rows[j].0);
                let det = a[0] * b[1] - a[1] * b[0];
                if det.abs() < 1e-12 {
                    continue;
                }
                let z = [
                    (rows[i].1 * b[1] - a[1] * rows[j].1) / det,
                    (a[0] * rows[j].1 - rows[i].1 * b[0]) / det,
                ];
                if rows
                    .iter()
                    .all(|(r, c)| r[0] * z[0] + r[1] * z[1] <= c + 1e-9)
                {
                    return true;
                }
            }
        }
        false
    };
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let (mut n_in, mut n_out) = (0, 0);
    for case in 0..200 {
        let pose = [
            0.5 * rng.next(),
            0.4 * rng.next(),
            1.5 + 0.5 * rng.next(),
            0.2 * rng.next(),
            0.2 * rng.next(),
            0.2 * rng.next(),
        ];
        let c = robot.inverse_kinematics(&pose, &[]).unwrap();
        // force scale 400 N or 1500 N in turn (moments a tenth, N m): both kinds occur
        let f = if case % 2 == 0 { 400.0 } else { 1500.0 };
        let w = SVector::<f64, 6>::new(
            f * rng.next(),
            f * rng.next(),
            f * rng.next(),
            0.1 * f * rng.next(),
            0.1 * f * rng.next(),
            0.1 * f * rng.next(),
        );
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), pose[5])
            * Rotation3::from_axis_angle(&Vector3::y_axis(), pose[4])
            * Rotation3::from_axis_angle(&Vector3::x_axis(), pose[3]);
        let p = Vector3::new(pose[0], pose[1], pose[2]);
        let h = DMatrix::from_fn(6, 8, |r, k| {
            let leg = &m.legs()[k];
            let rb = rot * leg.platform_point;
            let u = (leg.base - (p + rb)).normalize();
            let mom = rb.cross(&u);
            [u.x, u.y, u.z, mom.x, mom.y, mom.z][r]
        });
        let wv = DVector::from_column_slice(w.as_slice());
        let eig = SymmetricEigen::new(h.transpose() * &h);
        let mut order: Vec<usize> = (0..8).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        assert!(
            eig.eigenvalues[order[2]] > 1e-6,
            "case {case}: H has rank 6"
        );
        let n = DMatrix::from_fn(8, 2, |r, k| eig.eigenvectors[(r, order[k])]);
        let tp = h.clone().pseudo_inverse(1e-12).unwrap() * &wv;
        assert!((&h * &tp - &wv).amax() < 1e-6, "case {case}: H t_p = W");
        let s = run(m, &c, &w, &[]);
        assert!(s.efforts.iter().all(|x| x.is_finite()), "case {case}: NaN");
        assert!(s.wrench.iter().all(|x| x.is_finite()), "case {case}: NaN");
        let wm = s.wrench_map.as_ref().unwrap();
        assert!((wm - &h).amax() < 1e-9, "case {case}: wrench map");
        if holdable(&tp, &n, 1e-3) {
            n_in += 1;
            assert!(s.feasible, "case {case}: feasible by enumeration");
            for t in s.efforts.iter() {
                assert!(
                    *t >= lo - 1e-6 && *t <= hi + 1e-6,
                    "case {case}: tension {t}"
                );
            }
            assert!(
                (&h * &s.efforts - &wv).amax() < 1e-6,
                "case {case}: H t != W"
            );
        } else if !holdable(&tp, &n, -1e-3) {
            n_out += 1;
            assert!(!s.feasible, "case {case}: infeasible by enumeration");
        }
    }
    assert!(
        n_in >= 20 && n_out >= 20,
        "both kinds sampled: {n_in} in, {n_out} out"
    );
}

#[test]
fn cable8_home_has_wrench_closure_a_two_dimensional_pretension_space_and_holds_a_payload() {
    let robot = Robot::load("cable-8").unwrap();
    let m = robot.as_spatial().unwrap();
    let c = home::<6>(&robot);
    // a 10 kg payload: W = -L = (0, 0, 98.1) N
    let w = SVector::<f64, 6>::new(0.0, 0.0, 98.1, 0.0, 0.0, 0.0);
    let s = run(m, &c, &w, &[]);
    assert_eq!(s.wrench_closure, Some(true));
    assert_eq!(s.internal_forces.ncols(), 2);
    assert!(s.feasible);
    assert!(s.capacity_margin.unwrap() > 0.0);
    // 8 - 6 = 2 redundant cables: a snapped cable leaves 7, one internal-force direction.
    for leg in 0..8 {
        let s = run(m, &c, &w, &[fail(leg, 2, StaticMode::Broken)]);
        assert_eq!(s.efforts[leg], 0.0, "cable {leg} snapped carries nothing");
        assert_eq!(s.internal_forces.ncols(), 1, "cable {leg} snapped");
        assert!(s.wrench_closure.is_some());
        assert!(s.efforts.iter().all(|x| x.is_finite()));
    }
}

/// `Robot::wrench_survey` (`inspect --wrench`): every actuator free and jammed, every leg
/// broken; each entry is the statics of that single failure, a freed actuator of Fig. 2(c)
/// still holds a general W (verdict full, issue 14) and of Fig. 1 it does not.
#[test]
fn wrench_survey_of_single_failures() {
    let w = [3.0, -2.0, 0.5];
    let pose = [0.3, -0.2, (-30.0f64).to_radians()];
    let o = StaticsOptions::default();
    let robot = Robot::load("paper-fig2c").unwrap();
    let c = robot.inverse_kinematics(&pose, &[]).unwrap();
    let s = robot.wrench_survey(&c, &w, &o).unwrap();
    let count = |m: &str| s.failures.iter().filter(|e| e.mode == m).count();
    assert_eq!((count("free"), count("jam"), count("broken")), (6, 6, 3));
    let intact = robot.statics(&c, &w, &[], &o).unwrap();
    assert_eq!(
        (s.verdict, s.feasible, s.scale),
        (intact.verdict, intact.feasible, intact.scale)
    );
    for e in &s.failures {
        let leg = e.leg - 1;
        let joint = robot.legs()[leg].joint_index(&e.joint).unwrap();
        let mode = StaticMode::parse(e.mode).unwrap();
        let r = robot
            .statics(&c, &w, &[fail(leg, joint, mode)], &o)
            .unwrap();
        assert_eq!(
            (r.verdict, r.feasible, r.scale),
            (e.verdict, e.feasible, e.scale)
        );
        if e.mode == "free" {
            assert_eq!(e.verdict, WrenchVerdict::Full, "{e:?}");
        }
    }
    for (mode, tol) in &s.tolerant {
        let all = s
            .failures
            .iter()
            .filter(|e| e.mode == *mode)
            .all(|e| e.feasible);
        assert_eq!(*tol, all, "{mode}");
    }
    let fig1 = Robot::load("paper-3rpr").unwrap();
    let c1 = fig1.inverse_kinematics(&pose, &[]).unwrap();
    let s1 = fig1.wrench_survey(&c1, &w, &o).unwrap();
    assert_eq!(s1.failures.iter().filter(|e| e.mode == "free").count(), 3);
    assert!(s1
        .failures
        .iter()
        .filter(|e| e.mode == "free")
        .all(|e| e.verdict != WrenchVerdict::Full));
}

/// A jammed winch locks its cable's length, but the cable can still only pull: whatever
/// load the locked cable carries is a tension (>= 0), on cable-4 and cable-8 for random
/// wrenches, and the largest scale held is the one of an LP in which that cable's
/// tension is free above 0 (never more than with the cable allowed to push).
#[test]
fn a_jammed_cable_still_only_pulls() {
    let mut rng = Rng(0x5eed_cab1e);
    let robot = Robot::load("cable-4").unwrap();
    let m = robot.as_planar().unwrap();
    let c = home::<3>(&robot);
    let mut checked = 0;
    for _ in 0..40 {
        let w = rng.vec::<3>(20.0);
        for leg in 0..4 {
            let s = run(m, &c, &w, &[fail(leg, 1, StaticMode::Jam)]);
            if s.scale.is_some() || s.feasible {
                assert!(
                    s.efforts[leg] >= -1e-6,
                    "cable {leg} jammed pushes: tension {} for W = {w:?}",
                    s.efforts[leg]
                );
                checked += 1;
            }
        }
    }
    assert!(
        checked > 40,
        "only {checked} cases reached the bounded solution"
    );
    let robot = Robot::load("cable-8").unwrap();
    let m = robot.as_spatial().unwrap();
    let c = home::<6>(&robot);
    for _ in 0..20 {
        let w = rng.vec::<6>(100.0);
        for leg in 0..8 {
            let s = run(m, &c, &w, &[fail(leg, 2, StaticMode::Jam)]);
            if s.scale.is_some() || s.feasible {
                assert!(
                    s.efforts[leg] >= -1e-6,
                    "cable {leg} of cable-8 jammed pushes: tension {}",
                    s.efforts[leg]
                );
            }
        }
    }
}
