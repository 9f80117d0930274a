//! Allocation-light inverse kinematics and Jacobian of U-P-S legs (after held prismatic
//! rails, i.e. U-P-S and P-U-P-S) for workspace maps: the closed form of [`crate::ik`]
//! (same subproblems, same candidates, same order: nearest the home configuration first)
//! without building the library's frames, then the leg Jacobian of eq. 3 from the joint
//! axes (`[w x (p - c); w]` for a revolute joint with axis `w` through `c`, `[u; 0]` for a
//! prismatic one) into a [`SpatialJacobian`].
//!
//! Exactness: a candidate is used only when its forward kinematics reproduces the target
//! to [`Tolerances::ik_residual`] and every joint is in its range; where the first
//! candidate that reaches the pose does not (the library would polish it by Newton
//! steps), or no candidate does, the caller falls back to [`Leg::inverse`] (which also
//! decides unreachability). The leg is accepted at [`UpsLeg::detect`] only if the
//! Jacobian equals the library's ([`Leg::inverse`], [`Leg::jacobian`]) to 1e-9 at test
//! poses.

use nalgebra::{Rotation3, Unit, Vector3};

use crate::ik::{subproblem1, subproblem2, ups_layout};
use crate::joint::{Joint, JointKind};
use crate::leg::Leg;
use crate::linalg::Tolerances;
use crate::screw::{wrap_angle, Pose};

use super::spatial_kernel::SpatialJacobian;

/// A U-P-S leg (after held prismatic joints) with its pose-independent data.
#[derive(Clone, Debug)]
pub struct UpsLeg {
    /// Held prismatic axes in the base frame (columns `[u; 0]`).
    held: Vec<Vector3<f64>>,
    /// Held joints' values (their home values).
    held_q: Vec<f64>,
    /// Centre and rotation of the U joint's frame.
    c: Vector3<f64>,
    r0: Rotation3<f64>,
    /// Joint axes in their own frames: U (a1, a2), prismatic, S (s1, s2, s3).
    a1: Unit<Vector3<f64>>,
    a2: Unit<Vector3<f64>>,
    u: Vector3<f64>,
    s: [Unit<Vector3<f64>>; 3],
    /// A vector normal to s3 (for its angle).
    probe: Vector3<f64>,
    /// Platform point and rotation of the leg's end.
    b: Vector3<f64>,
    r_pl_inv: Rotation3<f64>,
    /// The six free joints (for ranges) and their home values (the seed).
    free: [Joint; 6],
    seed: [f64; 6],
}

fn rot(axis: &Unit<Vector3<f64>>, angle: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(axis, angle)
}

impl UpsLeg {
    /// Recognises a leg of the layout (leg `index`, from 0) and checks the result against
    /// the library at its home pose (forward kinematics of the home configuration) and a
    /// few poses around it; `None` otherwise.
    pub fn detect(leg: &Leg, index: usize, tol: &Tolerances) -> Option<Self> {
        let lay = ups_layout(leg)?;
        let j = &leg.joints;
        if j[..lay.u].iter().any(|jt| jt.kind != JointKind::Prismatic) || leg.len() > 7 {
            return None;
        }
        let home = leg.home();
        if !j[..lay.u]
            .iter()
            .zip(home.iter())
            .all(|(jt, &v)| jt.in_range(v, 1e-12))
        {
            return None; // a held joint out of its range: the library reports it
        }
        let frames = leg.frames(home.as_slice());
        let home_pose = frames.platform;
        let f_u = frames.joints[lay.u];
        let held = (0..lay.u)
            .map(|k| frames.joints[k].rotation * j[k].axis.into_inner())
            .collect();
        let s3 = j[lay.s + 2].axis;
        let probe = s3.cross(&Vector3::x());
        let probe = if probe.norm() < 0.5 {
            s3.cross(&Vector3::y())
        } else {
            probe
        };
        let k = UpsLeg {
            held,
            held_q: home.as_slice()[..lay.u].to_vec(),
            c: f_u.translation.vector,
            r0: f_u.rotation.to_rotation_matrix(),
            a1: j[lay.u].axis,
            a2: j[lay.u + 1].axis,
            u: j[lay.p].axis.into_inner(),
            s: [j[lay.s].axis, j[lay.s + 1].axis, s3],
            probe,
            b: leg.platform_point,
            r_pl_inv: leg.platform_rotation.inverse().to_rotation_matrix(),
            free: std::array::from_fn(|m| j[lay.u + m].clone()),
            seed: std::array::from_fn(|m| home[lay.u + m]),
        };
        // Against the library at the home pose and a few poses around it.
        let mut checked = 0;
        for (dx, dy, dz, r, p, y) in [
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            (0.05, -0.03, 0.02, 0.04, -0.06, 0.08),
            (-0.04, 0.06, -0.03, -0.07, 0.03, -0.05),
            (0.02, 0.01, 0.05, 0.1, 0.05, 0.12),
        ] {
            let mut pose = home_pose;
            pose.translation.vector += Vector3::new(dx, dy, dz);
            pose.rotation = nalgebra::UnitQuaternion::from_euler_angles(r, p, y) * pose.rotation;
            let fixed = vec![None; leg.len()];
            let Ok(q) = leg.inverse(index, &pose, 6, &fixed, None, tol) else {
                continue;
            };
            let jl = leg.jacobian::<6>(q.as_slice());
            let jk = k.jacobian(&pose, tol)?;
            for c in 0..leg.len() {
                for r in 0..6 {
                    let d = (jl[(r, c)] - jk.cols[c][r]).abs();
                    if d.is_nan() || d > 1e-9 {
                        return None;
                    }
                }
            }
            checked += 1;
        }
        (checked > 0).then_some(k)
    }

    /// The leg Jacobian (eq. 3, at P, base frame) at `target`, or `None` when the caller
    /// must ask the library ([`Leg::inverse`]): the nearest candidate of the closed form
    /// (in the library's order) misses the pose by more than the residual (the library
    /// would polish it), or no candidate reaches it within the joint ranges (the library
    /// then decides whether the pose is unreachable).
    pub fn jacobian(&self, target: &Pose, tol: &Tolerances) -> Option<SpatialJacobian> {
        let rt = target.rotation.to_rotation_matrix();
        let r_last = rt * self.r_pl_inv;
        let p = target.translation.vector;
        let bpt = p + rt * self.b;
        let d = self.r0.inverse() * (bpt - self.c);
        let len = d.norm();
        if len.is_nan() || len <= 1e-12 {
            return None;
        }
        let [s1, s2, s3] = &self.s;
        // Candidates (q1, q2, l, t1, t2, t3) in the library's order, with their distance.
        let mut cand = [([0.0f64; 6], f64::INFINITY); 8];
        let mut n = 0;
        for sign in [1.0, -1.0] {
            // A candidate outside the prismatic joint's range is never the one returned
            // (the library skips it after its forward kinematics): not generated.
            if !self.free[2].in_range(sign * len, 1e-12) {
                continue;
            }
            let t = d * (sign / len);
            for (q1, q2) in subproblem2(&self.a1, &self.a2, &self.u, &t, 1e-10) {
                let r_u = rot(&self.a1, q1) * rot(&self.a2, q2);
                let r_s = (self.r0 * r_u).inverse() * r_last;
                let target_s3 = r_s * s3.into_inner();
                for (t1, t2) in subproblem2(s1, s2, s3, &target_s3, 1e-10) {
                    let rest = (rot(s1, t1) * rot(s2, t2)).inverse() * r_s;
                    let Some(t3) = subproblem1(s3, &self.probe, &(rest * self.probe)) else {
                        continue;
                    };
                    if n < cand.len() {
                        let q = [
                            wrap_angle(q1),
                            wrap_angle(q2),
                            sign * len,
                            wrap_angle(t1),
                            wrap_angle(t2),
                            wrap_angle(t3),
                        ];
                        let dist: f64 = (0..6)
                            .map(|m| {
                                let dq = q[m] - self.seed[m];
                                if m == 2 {
                                    dq * dq
                                } else {
                                    wrap_angle(dq).powi(2)
                                }
                            })
                            .sum();
                        cand[n] = (q, dist);
                        n += 1;
                    }
                }
            }
        }
        // Stable order by distance (ties keep the order of generation, as sort_by does).
        let mut order: [usize; 8] = std::array::from_fn(|i| i);
        order[..n].sort_by(|&x, &y| cand[x].1.total_cmp(&cand[y].1));
        for &i in &order[..n] {
            let q = cand[i].0;
            // Axes and centres of the chain, and the forward kinematics of q.
            let r1 = self.r0 * rot(&self.a1, q[0]);
            let ru = r1 * rot(&self.a2, q[1]);
            let rs1 = ru * rot(s1, q[3]);
            let rs2 = rs1 * rot(s2, q[4]);
            let rs3 = rs2 * rot(s3, q[5]);
            let b_fk = self.c + ru * self.u * q[2];
            let r_fk = rs3 * self.r_pl_inv.inverse();
            let p_fk = b_fk - r_fk * self.b;
            let res = (p_fk - p).amax().max((r_fk.matrix() - rt.matrix()).amax());
            if res.is_nan() || res > tol.ik_residual {
                return None; // the library would polish this candidate
            }
            if !self
                .free
                .iter()
                .zip(&q)
                .all(|(jt, &v)| jt.in_range(v, 1e-12))
            {
                continue;
            }
            let rev = |w: Vector3<f64>, c: &Vector3<f64>| {
                let v = w.cross(&(p - c));
                [v.x, v.y, v.z, w.x, w.y, w.z]
            };
            let mut cols = [[0.0f64; 6]; 7];
            let mut k = 0;
            for (h, _) in self.held.iter().zip(&self.held_q) {
                cols[k] = [h.x, h.y, h.z, 0.0, 0.0, 0.0];
                k += 1;
            }
            let up = ru * self.u;
            for col in [
                rev(self.r0 * self.a1.into_inner(), &self.c),
                rev(r1 * self.a2.into_inner(), &self.c),
                [up.x, up.y, up.z, 0.0, 0.0, 0.0],
                rev(ru * s1.into_inner(), &b_fk),
                rev(rs1 * s2.into_inner(), &b_fk),
                rev(rs2 * s3.into_inner(), &b_fk),
            ] {
                cols[k] = col;
                k += 1;
            }
            return Some(SpatialJacobian { cols, l: k });
        }
        None
    }
}
