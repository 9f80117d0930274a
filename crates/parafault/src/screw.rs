//! Twists and joint screws (eq. 3), planar (m = 3) and spatial (m = 6), and platform poses.
//!
//! All kinematics is done in space (SE(3)); a task of dimension `M` selects the twist
//! components it controls. Twists are taken at the platform point P and written in the
//! base frame, linear part first: spatial `[vx, vy, vz, wx, wy, wz]`, planar
//! `[vx, vy, wz]` (components 0, 1 and 5 of the spatial twist). Units: m/s and rad/s.

use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

/// A platform twist `V` at P in the base frame, `M` = 3 (planar) or 6 (spatial).
pub type Twist<const M: usize> = SVector<f64, M>;

/// Indices of the spatial twist `[v; w]` that a task of dimension `m` keeps, or `None`
/// for a dimension parafault does not model (only 3 and 6 exist).
pub fn task_components(m: usize) -> Option<&'static [usize]> {
    match m {
        3 => Some(&[0, 1, 5]),
        6 => Some(&[0, 1, 2, 3, 4, 5]),
        _ => None,
    }
}

/// Keeps the `M` task components of a spatial twist. `M` must be 3 or 6 (checked when a
/// manipulator is built); any other `M` keeps the first `M` components.
pub fn select<const M: usize>(s: &Vector6<f64>) -> Twist<M> {
    match task_components(M) {
        Some(c) => Twist::<M>::from_fn(|r, _| s[c[r]]),
        None => Twist::<M>::from_fn(|r, _| s[r.min(5)]),
    }
}

/// Writes a task twist back into the spatial twist `[v; w]`, other components zero.
pub fn embed<const M: usize>(v: &Twist<M>) -> Vector6<f64> {
    let mut s = Vector6::zeros();
    if let Some(c) = task_components(M) {
        for (r, &k) in c.iter().enumerate() {
            s[k] = v[r];
        }
    }
    s
}

/// Unit screw of a revolute joint with unit axis `w` through point `c`, taken at the
/// reference point `p` (all in the base frame): `[w x (p - c); w]` (m, dimensionless).
pub fn revolute_screw(w: &Vector3<f64>, c: &Vector3<f64>, p: &Vector3<f64>) -> Vector6<f64> {
    let v = w.cross(&(p - c));
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// Unit screw of a prismatic joint with unit axis `u` (base frame): `[u; 0]`.
pub fn prismatic_screw(u: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(u.x, u.y, u.z, 0.0, 0.0, 0.0)
}

/// Moves the reference point of a spatial twist from `from` to `to`: `v_to = v + w x (to - from)`.
pub fn change_reference_point(
    s: &Vector6<f64>,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
) -> Vector6<f64> {
    let w = Vector3::new(s[3], s[4], s[5]);
    let v = Vector3::new(s[0], s[1], s[2]) + w.cross(&(to - from));
    Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// Pose of the platform frame Gamma (origin P) in the base frame Psi: position `p` (m)
/// and orientation (eq. 17 in the plane).
pub type Pose = Isometry3<f64>;

/// The pose of task coordinates `c`: planar `[px, py, phi]` (m, m, rad); spatial
/// `[px, py, pz, roll, pitch, yaw]` (m and rad, fixed-axis X-Y-Z: `R = Rz(yaw) Ry(pitch) Rx(roll)`).
pub fn pose_from_coords<const M: usize>(c: &SVector<f64, M>) -> Pose {
    match M {
        3 => Isometry3::from_parts(
            Translation3::new(c[0], c[1], 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, c[2]),
        ),
        _ => {
            let g = |k: usize| c.get(k).copied().unwrap_or(0.0);
            Isometry3::from_parts(
                Translation3::new(g(0), g(1), g(2)),
                UnitQuaternion::from_euler_angles(g(3), g(4), g(5)),
            )
        }
    }
}

/// Task coordinates of a pose, the inverse of [`pose_from_coords`] (angles in (-pi, pi]).
pub fn coords_from_pose<const M: usize>(pose: &Pose) -> SVector<f64, M> {
    let t = pose.translation.vector;
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    let all = [t.x, t.y, t.z, roll, pitch, yaw];
    match M {
        3 => SVector::<f64, M>::from_fn(|r, _| [t.x, t.y, yaw][r.min(2)]),
        _ => SVector::<f64, M>::from_fn(|r, _| all[r.min(5)]),
    }
}

/// Pose error `[p* - p; theta]` with `exp([theta]x) R = R*` (base frame, m and rad):
/// the spatial twist that, applied at P for unit time, moves `pose` to `target` to first order.
pub fn pose_error(target: &Pose, pose: &Pose) -> Vector6<f64> {
    let dp = target.translation.vector - pose.translation.vector;
    let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Wraps an angle (rad) to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    // `a % two_pi` is a libm call (fmod); for |a| < 2 pi it returns `a` exactly, so the
    // common case skips it with the same result.
    let mut x = if a.abs() < two_pi { a } else { a % two_pi };
    if x <= -std::f64::consts::PI {
        x += two_pi;
    } else if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_is_half_open() {
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!(wrap_angle(-2.0 * PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn planar_selection_round_trips() {
        let v = Twist::<3>::new(1.0, 2.0, 3.0);
        let s = embed(&v);
        assert_eq!(s, Vector6::new(1.0, 2.0, 0.0, 0.0, 0.0, 3.0));
        assert_eq!(select::<3>(&s), v);
    }

    #[test]
    fn coords_round_trip() {
        let c = SVector::<f64, 6>::new(0.1, -0.2, 0.3, 0.2, -0.4, 1.0);
        let back = coords_from_pose::<6>(&pose_from_coords(&c));
        assert!((back - c).amax() < 1e-12);
        let p = SVector::<f64, 3>::new(1.0, 0.5, -0.5);
        assert!((coords_from_pose::<3>(&pose_from_coords(&p)) - p).amax() < 1e-12);
    }
}
