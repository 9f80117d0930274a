//! Closed-form inverse kinematics of UPS legs (Gough-Stewart platforms), and of PUPS
//! legs with the rail held at its given or home value.
//!
//! A leg qualifies when its joints are: any number of held (redundant) joints, then a
//! universal group `R R` (second origin zero: the axes meet at the U centre C), a
//! prismatic joint at zero origin, a spherical group `R R R` at zero origins (centre at
//! the end of the prismatic joint), and `end = 0`, so that the S centre is the platform
//! point `B_i = p + R b_i`. Then, in the frame of the U joint (rotation `R0`, origin C):
//!
//! * `Rot(a1, q1) Rot(a2, q2) u l = R0^T (B_i - C)`: `l = +-|B_i - C|` and the two U
//!   angles from the Paden-Kahan subproblem 2 (two solutions);
//! * `Rot(s1, t1) Rot(s2, t2) Rot(s3, t3) = (R0 R_U)^T R R_pl^-1` (`R_pl` the leg's
//!   `platform_rotation`): subproblem 2 on the axis `s3` (two solutions), then
//!   subproblem 1 for `t3`.
//!
//! The up to 8 solutions are checked by forward kinematics (polished by Newton steps if
//! the residual is above `Tolerances::ik_residual`) and the one inside every joint range
//! that is nearest the seed (home configuration by default) is returned, the assembly
//! branch that [`Leg::inverse`]'s Newton iterations from the same seed find. Legs of any
//! other layout are solved by Newton iterations (eq. 3 Jacobian) in [`Leg::inverse`].

use nalgebra::{DVector, Rotation3, Unit, UnitQuaternion, Vector3};

use crate::joint::JointKind;
use crate::leg::{KinematicsError, Leg};
use crate::linalg::Tolerances;
use crate::screw::{pose_error, wrap_angle, Pose};

/// Joint indices of a leg that has the closed form: (first U joint, P joint, first S joint).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UpsLayout {
    /// Index of the first of the two U revolutes; every joint before it is redundant.
    pub u: usize,
    /// Index of the prismatic joint (`u + 2`).
    pub p: usize,
    /// Index of the first of the three S revolutes (`u + 3`).
    pub s: usize,
}

/// Whether the leg has the UPS layout (after held joints) that [`closed_form`] solves.
pub fn ups_layout(leg: &Leg) -> Option<UpsLayout> {
    let n = leg.len();
    if n < 6 {
        return None;
    }
    let u = n - 6;
    let j = &leg.joints;
    let kinds_ok = j[u..]
        .iter()
        .enumerate()
        .all(|(k, jt)| (jt.kind == JointKind::Prismatic) == (k == 2));
    let offsets_ok = j[u + 1..].iter().all(|jt| jt.origin == Vector3::zeros());
    let held_ok = j[..u].iter().all(|jt| jt.redundant);
    let free_ok = j[u..].iter().all(|jt| !jt.redundant);
    (kinds_ok && offsets_ok && held_ok && free_ok && leg.end == Vector3::zeros()).then_some(
        UpsLayout {
            u,
            p: u + 2,
            s: u + 3,
        },
    )
}

/// Subproblem 1: the angle (rad) about the unit axis `w` that turns `p` onto `q` (both
/// projected onto the plane normal to `w`); `None` when a projection vanishes.
pub fn subproblem1(w: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Option<f64> {
    let pp = p - w * w.dot(p);
    let qq = q - w * w.dot(q);
    let scale = p.norm().max(q.norm()).max(1e-300);
    if pp.norm() <= 1e-12 * scale || qq.norm() <= 1e-12 * scale {
        return None;
    }
    Some(w.dot(&pp.cross(&qq)).atan2(pp.dot(&qq)))
}

/// Subproblem 2: every `(theta1, theta2)` with `Rot(w1, theta1) Rot(w2, theta2) p = q`
/// for unit axes `w1`, `w2` through the origin (not parallel). `|p| = |q|` is assumed;
/// no solution when the circles do not meet (`gamma^2 < -slack`).
pub fn subproblem2(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    slack: f64,
) -> Vec<(f64, f64)> {
    let k = w1.dot(w2);
    let cross = w1.cross(w2);
    let den = 1.0 - k * k;
    if den <= 1e-12 {
        return Vec::new();
    }
    let alpha = (w1.dot(q) - k * w2.dot(p)) / den;
    let beta = (w2.dot(p) - k * w1.dot(q)) / den;
    let g2 = (p.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * k)
        / cross.norm_squared();
    if g2 < -slack {
        return Vec::new();
    }
    let g = g2.max(0.0).sqrt();
    let signs: &[f64] = if g == 0.0 { &[1.0] } else { &[1.0, -1.0] };
    let mut out = Vec::with_capacity(2);
    for s in signs {
        let c = w1 * alpha + w2 * beta + cross * (s * g);
        // theta2 turns p onto c about w2; theta1 turns c onto q about w1. A point on an
        // axis turns by any angle: take 0.
        let t2 = subproblem1(w2, p, &c).unwrap_or(0.0);
        let t1 = subproblem1(w1, &c, q).unwrap_or(0.0);
        out.push((t1, t2));
    }
    out
}

fn rot(axis: &Unit<Vector3<f64>>, angle: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(axis, angle)
}

/// Closed-form inverse kinematics of a UPS leg (see the module docs).
///
/// `q0` holds the held joints' values and the seed of the others (rad, m); `target` is
/// the platform pose. Returns `None` when the leg does not have the layout or no branch
/// reaches the pose (the caller then runs Newton iterations, which report the residual),
/// `Some(Err(OutOfRange))` when every branch that reaches it leaves a joint range.
pub fn closed_form(
    leg: &Leg,
    leg_index: usize,
    target: &Pose,
    q0: &[f64],
    tol: &Tolerances,
) -> Option<Result<DVector<f64>, KinematicsError>> {
    let lay = ups_layout(leg)?;
    if q0.len() != leg.len() {
        return None;
    }
    // Frame of the first U joint: the held joints at their values, then its origin.
    let frames = leg.frames(q0);
    let f_u = frames.joints[lay.u];
    let c = f_u.translation.vector;
    let r0 = f_u.rotation;
    let r_last: UnitQuaternion<f64> = target.rotation * leg.platform_rotation.inverse();
    let b = target.translation.vector + target.rotation * leg.platform_point;
    let d = r0.inverse() * (b - c);
    let len = d.norm();
    if len <= 1e-12 {
        return None;
    }
    let j = &leg.joints;
    let (a1, a2) = (j[lay.u].axis, j[lay.u + 1].axis);
    let u = j[lay.p].axis.into_inner();
    let (s1, s2, s3) = (j[lay.s].axis, j[lay.s + 1].axis, j[lay.s + 2].axis);
    let slack = 1e-10;
    let mut candidates: Vec<Vec<f64>> = Vec::new();
    for sign in [1.0, -1.0] {
        let t = d * (sign / len);
        for (q1, q2) in subproblem2(&a1, &a2, &u, &t, slack) {
            let r_u = rot(&a1, q1) * rot(&a2, q2);
            let r_s = (r0.to_rotation_matrix() * r_u).inverse() * r_last.to_rotation_matrix();
            let target_s3 = r_s * s3.into_inner();
            for (t1, t2) in subproblem2(&s1, &s2, &s3, &target_s3, slack) {
                let rest = (rot(&s1, t1) * rot(&s2, t2)).inverse() * r_s;
                // Any vector normal to s3 shows the angle about s3.
                let probe = s3.cross(&Vector3::x());
                let probe = if probe.norm() < 0.5 {
                    s3.cross(&Vector3::y())
                } else {
                    probe
                };
                let Some(t3) = subproblem1(&s3, &probe, &(rest * probe)) else {
                    continue;
                };
                let mut q = q0.to_vec();
                q[lay.u] = q1;
                q[lay.u + 1] = q2;
                q[lay.p] = sign * len;
                q[lay.s] = t1;
                q[lay.s + 1] = t2;
                q[lay.s + 2] = t3;
                candidates.push(q);
            }
        }
    }
    let comps = [0, 1, 2, 3, 4, 5];
    let free: Vec<usize> = (lay.u..leg.len()).collect();
    let distance = |q: &[f64]| -> f64 {
        free.iter()
            .map(|&k| {
                let dq = q[k] - q0[k];
                match leg.joints[k].kind {
                    JointKind::Revolute => wrap_angle(dq).powi(2),
                    JointKind::Prismatic => dq * dq,
                }
            })
            .sum()
    };
    for q in &mut candidates {
        for (k, jt) in leg.joints.iter().enumerate() {
            if jt.kind == JointKind::Revolute {
                q[k] = wrap_angle(q[k]);
            }
        }
    }
    let mut keyed: Vec<(f64, Vec<f64>)> =
        candidates.into_iter().map(|q| (distance(&q), q)).collect();
    keyed.sort_by(|x, y| x.0.total_cmp(&y.0));
    // Nearest branch first; each is checked by forward kinematics (and polished by Newton
    // steps should rounding leave it above the tolerance) before its ranges.
    let mut reached_any = false;
    let mut first_violation = None;
    for (_, mut q) in keyed {
        let mut r = pose_error(target, &leg.forward(&q)).amax();
        if r > tol.ik_residual {
            r = leg.polish(&mut q, target, &comps, &free, tol).0;
            for (k, jt) in leg.joints.iter().enumerate() {
                if jt.kind == JointKind::Revolute {
                    q[k] = wrap_angle(q[k]);
                }
            }
        }
        if r > tol.ik_residual || !r.is_finite() {
            continue;
        }
        reached_any = true;
        match leg.range_violation(leg_index, &q) {
            None => return Some(Ok(DVector::from_vec(q))),
            Some(e) => {
                first_violation.get_or_insert(e);
            }
        }
    }
    if !reached_any {
        return None;
    }
    first_violation.map(Err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subproblem2_recovers_known_angles() {
        let w1 = Vector3::x();
        let w2 = Unit::new_normalize(Vector3::new(0.3, 1.0, 0.2)).into_inner();
        let p = Vector3::new(0.2, -0.4, 1.0);
        let (t1, t2) = (0.7, -1.1);
        let q = Rotation3::from_axis_angle(&Unit::new_unchecked(w1), t1)
            * (Rotation3::from_axis_angle(&Unit::new_unchecked(w2), t2) * p);
        let sols = subproblem2(&w1, &w2, &p, &q, 1e-10);
        assert_eq!(sols.len(), 2);
        for (a, b) in &sols {
            let back = Rotation3::from_axis_angle(&Unit::new_unchecked(w1), *a)
                * (Rotation3::from_axis_angle(&Unit::new_unchecked(w2), *b) * p);
            assert!((back - q).norm() < 1e-12);
        }
        assert!(sols
            .iter()
            .any(|(a, b)| (a - t1).abs() < 1e-12 && (b - t2).abs() < 1e-12));
    }

    #[test]
    fn subproblem2_no_solution_off_the_cone() {
        // Axes about 3 deg apart: turning z about them reaches only directions within
        // about 6 deg of z, so x is out of reach.
        let w1 = Vector3::z();
        let w2 = Unit::new_normalize(Vector3::new(0.05, 0.0, 1.0)).into_inner();
        let p = Vector3::z();
        let q = Vector3::x();
        assert!(subproblem2(&w1, &w2, &p, &q, 1e-10).is_empty());
    }
}
