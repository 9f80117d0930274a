//! Singularities (sec. 3.2-3.3) and the fault-tolerance measures: identities that hold for
//! every leg, SVD cross-checks against nalgebra's own SVD, and legs at and near their
//! singular configurations (3-RRR elbow stretched and folded, 3-RPR with l = 0).

use parafault::prelude::*;
use parafault::recovery::to_dmatrix;
use parafault::singularity::{
    failure_measure, failure_measures, failure_sets, inspect, leg_singularity,
};
use proptest::prelude::*;

fn planar(name: &str) -> Manipulator<3> {
    match parafault::model::load(name).unwrap().manipulator {
        AnyManipulator::Planar(m) => m,
        AnyManipulator::Spatial(_) => unreachable!("{name} is planar"),
    }
}

fn tol() -> Tolerances {
    Tolerances::default()
}

/// nalgebra's SVD, an implementation independent of parafault's Jacobi SVD.
fn nalgebra_sv(a: &parafault::nalgebra::DMatrix<f64>) -> Vec<f64> {
    let mut s: Vec<f64> = a
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    s.sort_by(|x, y| y.total_cmp(x));
    s
}

fn jacobian_from(cols: &[f64], l: usize) -> LegJacobian<3> {
    LegJacobian::<3>::from_column_slice(cols.get(..3 * l).unwrap())
}

fn leg_strategy(l: usize) -> impl Strategy<Value = LegJacobian<3>> {
    proptest::collection::vec(-2.0f64..2.0, 3 * l).prop_map(move |c| jacobian_from(&c, l))
}

#[test]
fn no_failure_gives_r_equal_one() {
    let r = planar("paper-3prpr");
    let pose = r.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    for j in r.leg_jacobians(&c) {
        let m = failure_measure(&j, &[], None, &tol()).unwrap();
        assert!((m.relative_manipulability - 1.0).abs() < 1e-12);
        assert_eq!(m.rank, 3);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Cauchy-Binet: each 3-column minor of J appears in n - m of the n single-failure
    /// Gram determinants, so the mean of r^2 over single failures is (n - m) / n.
    #[test]
    fn mean_r_squared_over_single_failures(l in 4usize..8, seed in proptest::collection::vec(-2.0f64..2.0, 21)) {
        let j = jacobian_from(&seed, l);
        let sv = nalgebra_sv(&to_dmatrix(&j));
        prop_assume!(sv[2] > 1e-3);
        let ms = failure_measures(&j, 1, None, &tol()).unwrap();
        prop_assert_eq!(ms.len(), l);
        let mean: f64 = ms.iter().map(|m| m.relative_manipulability.powi(2)).sum::<f64>() / l as f64;
        let want = (l - 3) as f64 / l as f64;
        prop_assert!((mean - want).abs() < 1e-9, "mean r^2 = {}, want {}", mean, want);
    }

    /// sigma_min and r agree with nalgebra's SVD and with det(J_f J_f^T) for every set.
    #[test]
    fn measures_match_an_independent_svd(j in leg_strategy(5)) {
        let full = to_dmatrix(&j);
        let det_full = (&full * full.transpose()).determinant();
        prop_assume!(det_full > 1e-6);
        for m in failure_measures(&j, 3, None, &tol()).unwrap() {
            let mut jf = full.clone();
            for &h in &m.joints {
                jf.column_mut(h).fill(0.0);
            }
            let sv = nalgebra_sv(&jf);
            prop_assert!((m.sigma_min - sv[2]).abs() < 1e-9, "{:?}: {} vs {}", m.joints, m.sigma_min, sv[2]);
            let det_f = (&jf * jf.transpose()).determinant().max(0.0);
            let r = (det_f / det_full).sqrt();
            prop_assert!((m.relative_manipulability - r).abs() < 1e-6, "{:?}: r {} vs {}", m.joints, m.relative_manipulability, r);
            if m.joints.len() >= 3 {
                prop_assert_eq!(m.sigma_min, 0.0);
                prop_assert_eq!(m.rank, 5 - m.joints.len());
            }
        }
    }

    /// With a twist, the verdict of a failure set equals that of sec. 3.1 for the same jams,
    /// and |V_perp| equals |dV_r| (jams: dV_r = V_perp).
    #[test]
    fn verdict_matches_recovery_of_jams(j in leg_strategy(4), v in proptest::array::uniform3(-2.0f64..2.0)) {
        let v = Vector3::from(v);
        for m in failure_measures(&j, 2, Some(&v), &tol()).unwrap() {
            let jams: Vec<JointFailure> = m.joints.iter().map(|&h| JointFailure::jam(h)).collect();
            let r = recover(&j, &v, &jams, &RecoveryOptions::default()).unwrap();
            prop_assert!((m.v_perp_norm.unwrap() - r.dv_r.norm()).abs() < 1e-9);
            // Away from the tolerance boundary the two decisions coincide.
            if r.dv_r.amax() > 1e-6 || r.dv_r.amax() < 1e-12 {
                prop_assert_eq!(m.verdict.unwrap(), r.verdict);
            }
        }
    }
}

#[test]
fn failure_sets_cover_every_combination_once() {
    let s = failure_sets(6, 2);
    assert_eq!(s.len(), 6 + 15);
    let mut seen = std::collections::HashSet::new();
    for set in &s {
        assert!(set.windows(2).all(|w| w[0] < w[1]));
        assert!(seen.insert(set.clone()));
    }
}

/// Leg 1 of the 3-RRR with its elbow at `elbow` rad; theta1 = 0.3, theta3 = 0.2.
fn rrr_leg(elbow: f64) -> (Leg, LegJacobian<3>) {
    let r = planar("3rrr");
    let leg = r.legs()[0].clone();
    let j = leg.jacobian::<3>(&[0.3, elbow, 0.2]);
    (leg, j)
}

#[test]
fn rrr_stretched_and_folded_are_singular() {
    for elbow in [0.0, std::f64::consts::PI] {
        let (leg, j) = rrr_leg(elbow);
        let points = leg.points(&[0.3, elbow, 0.2]);
        // the joint axes A, E, B are on one line: moving along it is impossible
        let a = points[0];
        let b = points[2];
        let u = (b - a).normalize();
        let along = Vector3::new(u.x, u.y, 0.0);
        let s = leg_singularity(&j, Some(&along), &tol()).unwrap();
        assert!(s.singular, "elbow {elbow}: {:?}", s.singular_values);
        assert_eq!(s.rank, 2);
        assert!(s.condition.is_infinite());
        assert_eq!(s.allows_twist, Some(false));
        assert!(s.v_perp.unwrap().norm() > 0.5);
        // a rotation about the elbow is in the range of the stretched leg
        let e = points[1];
        let p = leg.forward(&[0.3, elbow, 0.2]).translation.vector;
        let rot_e = Vector3::new(-(p.y - e.y), p.x - e.x, 1.0);
        let s = leg_singularity(&j, Some(&rot_e), &tol()).unwrap();
        assert_eq!(s.allows_twist, Some(true), "{:?}", s.v_perp);
        // a singular leg has no manipulability to lose: r is reported as 0
        let ms = failure_measures(&j, 1, Some(&rot_e), &tol()).unwrap();
        assert!(ms
            .iter()
            .all(|m| m.relative_manipulability == 0.0 && m.sigma_min == 0.0));
        // jamming the elbow joint keeps rotations about A and B: a rotation about E is
        // not one of them unless... it is a combination of the two (collinear points):
        // rotation about E = a rot_A + b rot_B with a + b = 1, so full recovery.
        assert_eq!(ms[1].verdict, Some(Verdict::Full));
        // jamming theta1 keeps rotations about E and B: full recovery as well
        assert_eq!(ms[0].verdict, Some(Verdict::Full));
        // a translation along the leg stays impossible whatever fails
        let ms = failure_measures(&j, 2, Some(&along), &tol()).unwrap();
        assert!(ms.iter().all(|m| m.verdict == Some(Verdict::Partial)));
    }
}

#[test]
fn rrr_near_singularity_is_regular_but_ill_conditioned() {
    let (_, j) = rrr_leg(1e-7);
    let s = leg_singularity(&j, None, &tol()).unwrap();
    assert!(!s.singular);
    assert_eq!(s.rank, 3);
    assert!(s.condition > 1e6 && s.condition.is_finite());
    // sigma_min of the leg matches an independent SVD where it is tiny
    let sv = nalgebra_sv(&to_dmatrix(&j));
    assert!((s.singular_values[2] - sv[2]).abs() < 1e-12);
    // the elbow's own failure leaves two axes: rank 2, sigma_min 0, whatever the elbow angle
    let m = failure_measure(&j, &[1], None, &tol()).unwrap();
    assert_eq!(m.rank, 2);
    assert_eq!(m.sigma_min, 0.0);
}

#[test]
fn rpr_with_zero_length_is_singular() {
    let r = planar("paper-3rpr");
    let leg = &r.legs()[0];
    // l = 0: A and B coincide, both revolute columns are the same screw
    let j = leg.jacobian::<3>(&[0.4, 0.0, -0.1]);
    let s = leg_singularity(&j, None, &tol()).unwrap();
    assert!(s.singular);
    assert_eq!(s.rank, 2);
    // verdicts at l = 0: the columns are [rot about A, prismatic axis, rot about A]
    let rot_a = j.column(0).into_owned();
    let along = j.column(1).into_owned();
    // a rotation about A = B stays possible with l jammed (alpha or beta provide it)
    let ms = failure_measures(&j, 1, Some(&rot_a), &tol()).unwrap();
    assert!(
        ms.iter().all(|m| m.verdict == Some(Verdict::Full)),
        "{ms:?}"
    );
    // motion along the leg needs l: jamming l loses it, jamming alpha does not
    let ms = failure_measures(&j, 1, Some(&along), &tol()).unwrap();
    assert_eq!(ms[0].verdict, Some(Verdict::Full));
    assert_eq!(ms[1].verdict, Some(Verdict::Partial));
    assert_eq!(ms[1].rank, 1);
    // |V_perp| is the distance of `along` from the line spanned by rot_a
    let want = (along - rot_a * (along.dot(&rot_a) / rot_a.norm_squared())).norm();
    assert!((ms[1].v_perp_norm.unwrap() - want).abs() < 1e-12);
    assert!(want > 0.1);
    // and the verdict agrees with sec. 3.1 for the same jam at the singular leg
    let q = parafault::recovery::joint_rates(&j, &along, &RecoveryOptions::default()).unwrap();
    let rec = parafault::recovery::recover_from_rates(
        &j,
        &along,
        &q,
        &[JointFailure::jam(1)],
        &RecoveryOptions::default(),
    )
    .unwrap();
    assert_eq!(rec.verdict, Verdict::Partial);
    // a twist outside the range of the singular leg is refused by the leg itself
    let lateral = Vector3::new(-along[1], along[0], 0.0);
    let s = leg_singularity(&j, Some(&lateral), &tol()).unwrap();
    assert_eq!(s.allows_twist, Some(false));

    let j = leg.jacobian::<3>(&[0.4, 1e-3, -0.1]);
    let s = leg_singularity(&j, Some(&lateral), &tol()).unwrap();
    assert!(!s.singular);
    assert!(s.condition > 100.0);
    // near the singularity the leg is regular: it allows the lateral twist (at a cost)
    assert_eq!(s.allows_twist, Some(true));
}

#[test]
fn rpr_is_controlled_with_the_jacobian_of_eq_1() {
    let r = planar("paper-3rpr");
    let pose = r.pose(&Vector3::new(0.1, -0.2, 0.3));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let v = Vector3::new(0.3, -0.7, 0.5);
    let p = inspect(&r, &c, Some(&v), 2).unwrap();
    assert!(p.control.controlled);
    assert_eq!(p.control.rank, 3);
    assert_eq!(p.allows_twist, Some(true));
    let jac = p
        .control
        .jacobian
        .clone()
        .expect("3-RPR has the Jacobian of eq. 1");
    // q_dot_a = -J V against each leg's own joint rates (square, regular legs: J^-1 V)
    let qa = &jac * parafault::nalgebra::DVector::from_column_slice(v.as_slice());
    for (i, leg) in p.legs.iter().enumerate() {
        let vd = parafault::nalgebra::DVector::from_column_slice(v.as_slice());
        let rates = to_dmatrix(&leg.jacobian).try_inverse().unwrap() * vd;
        assert!(
            (qa[i] + rates[1]).abs() < 1e-9,
            "leg {i}: {} vs {}",
            qa[i],
            rates[1]
        );
        assert_eq!(leg.failures.len(), 3 + 3);
    }
    // worst over single failures: an RPR leg with any joint locked has 2 columns: 0
    assert_eq!(p.worst_single_failure_sigma_min, 0.0);
    assert_eq!(p.min_single_failure_relative_manipulability, 0.0);
}

#[test]
fn prpr_is_controlled_without_an_eq_1_jacobian() {
    let r = planar("paper-3prpr");
    let pose = r.pose(&Vector3::new(1.0, 0.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let p = inspect(&r, &c, None, 2).unwrap();
    assert!(p.control.controlled);
    assert!(p.control.jacobian.is_none());
    assert_eq!(p.allows_twist, None);
    let singles: Vec<f64> = p
        .legs
        .iter()
        .flat_map(|l| l.failures.iter().filter(|m| m.joints.len() == 1))
        .map(|m| m.sigma_min)
        .collect();
    assert_eq!(singles.len(), 12);
    let min = singles.iter().cloned().fold(f64::INFINITY, f64::min);
    assert_eq!(p.worst_single_failure_sigma_min, min);
    assert!(min > 0.0);
    // the sec. 4.2 pose: leg 1 with d jammed keeps its full rank (l is collinear with d)
    let pose = r.pose(&Vector3::new(0.0, -1.5, (-30.0f64).to_radians()));
    let c = r.inverse_kinematics(&pose, &[], None).unwrap();
    let v = Vector3::new(1.0, 1.0, 0.0);
    let p = inspect(&r, &c, Some(&v), 2).unwrap();
    let d = &p.legs[0].failures[0];
    assert_eq!(d.joints, vec![0]);
    assert_eq!(d.rank, 3);
    assert_eq!(d.verdict, Some(Verdict::Full));
    // alpha and beta both jammed: only the two collinear prismatic joints remain
    let ab = p.legs[0]
        .failures
        .iter()
        .find(|m| m.joints == [1, 3])
        .unwrap();
    assert_eq!(ab.rank, 1);
    assert_eq!(ab.verdict, Some(Verdict::Partial));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The spatial code path (M = 6): mean r^2 over single failures of a 6 x 8 leg is
    /// 2 / 8, and sigma_min matches nalgebra's SVD.
    #[test]
    fn spatial_measures(cols in proptest::collection::vec(-2.0f64..2.0, 48)) {
        let j = LegJacobian::<6>::from_column_slice(&cols);
        let full = to_dmatrix(&j);
        let sv = nalgebra_sv(&full);
        prop_assume!(sv[5] > 1e-3);
        let ms = failure_measures(&j, 2, None, &tol()).unwrap();
        prop_assert_eq!(ms.len(), 8 + 28);
        let mean: f64 = ms[..8].iter().map(|m| m.relative_manipulability.powi(2)).sum::<f64>() / 8.0;
        prop_assert!((mean - 0.25).abs() < 1e-9, "{}", mean);
        for m in &ms {
            let mut jf = full.clone();
            for &h in &m.joints {
                jf.column_mut(h).fill(0.0);
            }
            let s = nalgebra_sv(&jf);
            prop_assert!((m.sigma_min - s[5]).abs() < 1e-9);
        }
    }
}
