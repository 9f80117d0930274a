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

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::ik::ups_layout;
#[cfg(doc)]
use crate::ik::{subproblem1, subproblem2};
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
    /// `R_pl^-1 s3` and `R_pl^-1 probe` (`R_pl` the leg's platform rotation).
    s3_last: Vector3<f64>,
    probe_last: Vector3<f64>,
    /// Platform point and rotation of the leg's end.
    b: Vector3<f64>,
    r_pl_inv: Rotation3<f64>,
    /// The six free joints (for ranges) and their home values (the seed).
    free: [Joint; 6],
    seed: [f64; 6],
    /// Every free revolute joint unbounded and at 0 in the seed: only the nearest
    /// candidate can be returned (see [`UpsLeg::jacobian_at`]).
    nearest_only: bool,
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
            s3_last: leg.platform_rotation.inverse() * s3.into_inner(),
            probe_last: leg.platform_rotation.inverse() * probe,
            b: leg.platform_point,
            r_pl_inv: leg.platform_rotation.inverse().to_rotation_matrix(),
            free: std::array::from_fn(|m| j[lay.u + m].clone()),
            seed: std::array::from_fn(|m| home[lay.u + m]),
            nearest_only: (0..6).filter(|&m| m != 2).all(|m| {
                let jt = &j[lay.u + m];
                jt.min.is_none() && jt.max.is_none() && home[lay.u + m] == 0.0
            }),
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
        let rt = *target.rotation.to_rotation_matrix().matrix();
        self.jacobian_at(&rt, &target.translation.vector, tol)
    }

    /// The joint values (wrapped angles, as the library's) of a candidate and its
    /// distance to the seed, summed as the library sums it.
    fn distance(&self, c: &Candidate) -> ([f64; 6], f64) {
        let t = &c.turns;
        let q = [
            wrap_angle(t[0].angle()),
            wrap_angle(t[1].angle()),
            c.len,
            wrap_angle(t[2].angle()),
            wrap_angle(t[3].angle()),
            wrap_angle(t[4].angle()),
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
        (q, dist)
    }

    /// [`UpsLeg::jacobian`] at the platform pose given by its rotation matrix `rt` (base
    /// frame) and the position `p` of P (m): the caller converts a pose once for all
    /// legs. The angles are those of the library (the same `atan2` of the same
    /// subproblems, so the same candidates in the same order); the rotations are built
    /// from the cosines and sines the subproblems give (Rodrigues), without `sin`/`cos`.
    pub fn jacobian_at(
        &self,
        rt: &Matrix3<f64>,
        p: &Vector3<f64>,
        tol: &Tolerances,
    ) -> Option<SpatialJacobian> {
        let mut j = SpatialJacobian::default();
        self.jacobian_into(rt, p, tol, &mut j).then_some(j)
    }

    /// [`UpsLeg::jacobian_at`] into `out` (no copy of the Jacobian on the way): true
    /// when found, false (with `out` unspecified) when the caller must ask the library.
    pub fn jacobian_into(
        &self,
        rt: &Matrix3<f64>,
        p: &Vector3<f64>,
        tol: &Tolerances,
        out: &mut SpatialJacobian,
    ) -> bool {
        let Some(t) = self.target(rt, p) else {
            return false;
        };
        if self.nearest_only {
            if let Some(found) = self.nearest(&t, tol, out) {
                return found;
            }
            // Undecided (bounds too close, or not finite): every candidate below.
        }
        self.search_all(&t, tol, out)
    }

    /// The target of this leg at the platform pose (`rt`, `p`) in the frames the
    /// subproblems work in; `None` when the leg vector is not finite or of zero length.
    fn target<'a>(&self, rt: &'a Matrix3<f64>, p: &'a Vector3<f64>) -> Option<Target<'a>> {
        let bpt = p + rt * self.b;
        let r0 = self.r0.matrix();
        let d = r0.transpose() * (bpt - self.c);
        let len = d.norm();
        if len.is_nan() || len <= 1e-12 {
            return None;
        }
        // r_s = (R0 R_U)^T R_last is needed only applied to s3 and to the probe:
        // R_U^T (R0^T R_last s3), vector turns instead of matrix products.
        Some(Target {
            rt,
            p,
            d,
            len,
            w3: r0.tr_mul(&(rt * self.s3_last)),
            wp: r0.tr_mul(&(rt * self.probe_last)),
        })
    }

    /// [`UpsLeg::jacobian_at`] by the library's rule on every candidate: generated in
    /// its order, sorted by their distance to the seed (stable), the first in every
    /// joint range.
    fn search_all(&self, t: &Target, tol: &Tolerances, out: &mut SpatialJacobian) -> bool {
        let (rt, p, d, len, w3, wp) = (t.rt, t.p, &t.d, t.len, &t.w3, &t.wp);
        let [s1, s2, s3] = &self.s;
        // Candidates in the library's order (their angles computed lazily).
        let mut cand = [Candidate::default(); 8];
        let mut n = 0;
        for sign in [1.0, -1.0] {
            // A candidate outside the prismatic joint's range is never the one returned
            // (the library skips it after its forward kinematics): not generated.
            if !self.free[2].in_range(sign * len, 1e-12) {
                continue;
            }
            let t = d * (sign / len);
            let (us, nu) = subproblem2_cs(&self.a1, &self.a2, &self.u, &t, 1e-10);
            for &(q1, q2) in &us[..nu] {
                let target_s3 = q2.turn_back(&self.a2, &q1.turn_back(&self.a1, w3));
                let probe_s = q2.turn_back(&self.a2, &q1.turn_back(&self.a1, wp));
                let (ss, ns) = subproblem2_cs(s1, s2, s3, &target_s3, 1e-10);
                for &(t1, t2) in &ss[..ns] {
                    let rest_probe = t2.turn_back(s2, &t1.turn_back(s1, &probe_s));
                    let Some(t3) = subproblem1_cs(s3, &self.probe, &rest_probe) else {
                        continue;
                    };
                    if n < cand.len() {
                        cand[n] = Candidate {
                            len: sign * len,
                            turns: [q1, q2, t1, t2, t3],
                        };
                        n += 1;
                    }
                }
            }
        }
        // The library sorts the candidates by distance to the seed (stable) and returns
        // the first in every joint range; with unbounded revolutes and zero seeds
        // (`nearest_only`) that is the one of least distance, found from lower bounds
        // without the angles of the far branches.
        let mut order: [usize; 8] = std::array::from_fn(|i| i);
        let mut m = n;
        let mut nearest_q = None;
        if self.nearest_only && n > 0 {
            let mut lb = [f64::INFINITY; 8];
            for i in 0..n {
                lb[i] = cand[i].distance_lower_bound(&self.seed);
            }
            let mut best = 0;
            for i in 1..n {
                if lb[i] < lb[best] {
                    best = i;
                }
            }
            let (mut best_q, mut best_d) = self.distance(&cand[best]);
            for i in 0..n {
                // lb is a lower bound up to rounding (1e-9 of margin): a candidate above
                // it cannot be nearer, nor tie.
                if i == best || lb[i] * (1.0 - 1e-9) > best_d {
                    continue;
                }
                let (qi, di) = self.distance(&cand[i]);
                if di < best_d || (di == best_d && i < best) {
                    best = i;
                    best_d = di;
                    best_q = qi;
                }
            }
            order[0] = best;
            nearest_q = Some(best_q);
            m = 1;
        } else {
            let mut dist = [f64::INFINITY; 8];
            for i in 0..n {
                dist[i] = self.distance(&cand[i]).1;
            }
            // Stable order by distance (ties keep the order of generation, as sort_by does).
            order[..n].sort_by(|&x, &y| dist[x].total_cmp(&dist[y]));
        }
        for &i in &order[..m] {
            let q = match nearest_q {
                Some(q) => q,
                None => self.distance(&cand[i]).0,
            };
            match self.chain(&cand[i].turns, &q, rt, p, tol, out) {
                Ok(()) => return true,
                Err(Miss::Residual) => return false, // the library would polish it
                // not expected (unbounded revolutes): the library decides
                Err(Miss::Range) if self.nearest_only => return false,
                Err(Miss::Range) => continue,
            }
        }
        false
    }

    /// [`UpsLeg::jacobian_at`] where only the nearest candidate can be returned
    /// (`nearest_only`), by branch and bound on the bounds of [`turn_bounds`]: the
    /// branches of the subproblems (sign of the prismatic value, U solution, S solution)
    /// are expanded nearest first, and a branch whose lower bound of the distance to the
    /// seed exceeds the upper bound of a candidate found (by a relative margin of 1e-9,
    /// far above rounding) is not expanded: every candidate under it is strictly farther.
    /// When the candidate of least upper bound is then strictly nearer than every other
    /// (its upper bound below their lower bounds, by the same margin) it is the one the
    /// library returns (no angle, no `atan2`, is computed); its forward kinematics and
    /// Jacobian are [`UpsLeg::chain`]'s, as on [`UpsLeg::search_all`]. `None` when that
    /// does not decide (bounds too close or not finite): the caller then runs
    /// [`UpsLeg::search_all`].
    fn nearest(&self, t: &Target, tol: &Tolerances, out: &mut SpatialJacobian) -> Option<bool> {
        let (rt, p, d, len, w3, wp) = (t.rt, t.p, &t.d, t.len, &t.w3, &t.wp);
        const LO: f64 = 1.0 - 1e-9;
        const HI: f64 = 1.0 + 1e-9;
        let [s1, s2, s3] = &self.s;
        // U branches in the library's order: (prismatic value, U turns, bounds).
        let mut u_nodes = [(0.0f64, Turn::default(), Turn::default(), 0.0f64, 0.0f64); 4];
        let mut nu = 0;
        for sign in [1.0, -1.0] {
            if !self.free[2].in_range(sign * len, 1e-12) {
                continue;
            }
            let t = d * (sign / len);
            let (us, n) = subproblem2_cs(&self.a1, &self.a2, &self.u, &t, 1e-10);
            let dl = sign * len - self.seed[2];
            for &(q1, q2) in &us[..n] {
                let (l1, u1) = turn_bounds(&q1);
                let (l2, u2) = turn_bounds(&q2);
                u_nodes[nu] = (sign * len, q1, q2, l1 + l2 + dl * dl, u1 + u2 + dl * dl);
                nu += 1;
            }
        }
        // Candidates found: (turns, prismatic value, lower and upper bound).
        let mut cand = [([Turn::default(); 5], 0.0f64, 0.0f64, 0.0f64); 8];
        let mut n = 0;
        let mut best_ub = f64::INFINITY;
        let mut done = [false; 4];
        for _ in 0..nu {
            // The U branch of least lower bound not yet taken (the first on ties).
            let mut ui = usize::MAX;
            for i in 0..nu {
                let lb = u_nodes[i].3;
                if lb.is_nan() || u_nodes[i].4.is_nan() {
                    return None;
                }
                if !done[i] && (ui == usize::MAX || lb < u_nodes[ui].3) {
                    ui = i;
                }
            }
            done[ui] = true;
            let (plen, q1, q2, lb_u, ubu) = u_nodes[ui];
            if lb_u * LO > best_ub * HI {
                continue;
            }
            let target_s3 = q2.turn_back(&self.a2, &q1.turn_back(&self.a1, w3));
            let probe_s = q2.turn_back(&self.a2, &q1.turn_back(&self.a1, wp));
            let (ss, ns) = subproblem2_cs(s1, s2, s3, &target_s3, 1e-10);
            let mut sb = [(0.0f64, 0.0f64); 2];
            for (b, (t1, t2)) in sb.iter_mut().zip(&ss[..ns]) {
                let (l1, u1) = turn_bounds(t1);
                let (l2, u2) = turn_bounds(t2);
                *b = (lb_u + l1 + l2, ubu + u1 + u2);
                if b.0.is_nan() || b.1.is_nan() {
                    return None;
                }
            }
            let first = if ns == 2 && sb[1].0 < sb[0].0 { 1 } else { 0 };
            for si in [first, 1 - first].into_iter().take(ns) {
                let (t1, t2) = ss[si];
                let (lb_s, ub_s) = sb[si];
                if lb_s * LO > best_ub * HI {
                    continue;
                }
                let rest_probe = t2.turn_back(s2, &t1.turn_back(s1, &probe_s));
                let Some(t3) = subproblem1_cs(s3, &self.probe, &rest_probe) else {
                    continue;
                };
                let (l3, u3) = turn_bounds(&t3);
                let (lb, ub) = (lb_s + l3, ub_s + u3);
                if lb.is_nan() || ub.is_nan() {
                    return None;
                }
                // At most 2 x 2 x 2 candidates: the array cannot overflow.
                if let Some(slot) = cand.get_mut(n) {
                    *slot = ([q1, q2, t1, t2, t3], plen, lb, ub);
                    n += 1;
                }
                best_ub = best_ub.min(ub);
            }
        }
        if n == 0 {
            return Some(false); // no candidate: the library decides (unreachable)
        }
        let mut b = 0;
        for i in 1..n {
            if cand[i].3 < cand[b].3 {
                b = i;
            }
        }
        let ub_b = cand[b].3 * HI;
        if !(0..n).all(|i| i == b || cand[i].2 * LO > ub_b) {
            return None;
        }
        let (turns, plen, _, _) = &cand[b];
        // The revolutes are unbounded (`nearest_only`): their values matter for no range.
        let q = [0.0, 0.0, *plen, 0.0, 0.0, 0.0];
        // Residual: the library would polish it; range: not expected, the library decides.
        Some(self.chain(turns, &q, rt, p, tol, out).is_ok())
    }

    /// The forward kinematics of the candidate with turns `turns` and joint values `q`
    /// (the revolutes' only for their ranges) checked against the target (`rt`, `p`) to
    /// [`Tolerances::ik_residual`], then every joint's range, then the leg Jacobian
    /// (eq. 3, at P, base frame) from the chain's axes and centres into `out` (its unused
    /// columns zero).
    fn chain(
        &self,
        turns: &[Turn; 5],
        q: &[f64; 6],
        rt: &Matrix3<f64>,
        p: &Vector3<f64>,
        tol: &Tolerances,
        out: &mut SpatialJacobian,
    ) -> Result<(), Miss> {
        let r0 = self.r0.matrix();
        let [s1, s2, s3] = &self.s;
        // Axes and centres of the chain, and the forward kinematics of q.
        let r1 = r0 * turns[0].rotation(&self.a1);
        let ru = r1 * turns[1].rotation(&self.a2);
        let rs1 = ru * turns[2].rotation(s1);
        let rs2 = rs1 * turns[3].rotation(s2);
        let rs3 = rs2 * turns[4].rotation(s3);
        let b_fk = self.c + ru * self.u * q[2];
        let r_fk = rs3 * self.r_pl_inv.matrix().transpose();
        let p_fk = b_fk - r_fk * self.b;
        let res = (p_fk - p).amax().max((r_fk - rt).amax());
        if res.is_nan() || res > tol.ik_residual {
            return Err(Miss::Residual);
        }
        if !self
            .free
            .iter()
            .zip(q)
            .all(|(jt, &v)| jt.in_range(v, 1e-12))
        {
            return Err(Miss::Range);
        }
        let rev = |w: Vector3<f64>, c: &Vector3<f64>| {
            let v = w.cross(&(p - c));
            [v.x, v.y, v.z, w.x, w.y, w.z]
        };
        let cols = &mut out.cols;
        let mut k = 0;
        for (h, _) in self.held.iter().zip(&self.held_q) {
            cols[k] = [h.x, h.y, h.z, 0.0, 0.0, 0.0];
            k += 1;
        }
        let up = ru * self.u;
        for col in [
            rev(r0 * self.a1.into_inner(), &self.c),
            rev(r1 * self.a2.into_inner(), &self.c),
            [up.x, up.y, up.z, 0.0, 0.0, 0.0],
            rev(ru * s1.into_inner(), &b_fk),
            rev(rs1 * s2.into_inner(), &b_fk),
            rev(rs2 * s3.into_inner(), &b_fk),
        ] {
            cols[k] = col;
            k += 1;
        }
        for c in cols.iter_mut().skip(k) {
            *c = [0.0; 6];
        }
        out.l = k;
        Ok(())
    }
}

/// Why a candidate is not returned by [`UpsLeg::chain`].
#[derive(Clone, Copy, Debug)]
enum Miss {
    /// Its forward kinematics misses the target by more than the residual.
    Residual,
    /// A joint value is out of its range.
    Range,
}

/// One leg's target at one platform pose, in the frames the subproblems work in
/// ([`UpsLeg::target`]).
struct Target<'a> {
    /// Rotation of the platform (base frame).
    rt: &'a Matrix3<f64>,
    /// Position of P (m, base frame).
    p: &'a Vector3<f64>,
    /// The leg vector from the U joint's centre to B_i, in the U joint's base frame (m).
    d: Vector3<f64>,
    /// Its norm (m).
    len: f64,
    /// The last S axis in the U joint's base frame.
    w3: Vector3<f64>,
    /// The probe of the target in the U joint's base frame.
    wp: Vector3<f64>,
}

/// Lower and upper bounds of `theta^2` for the angle `theta = atan2(sin, cos)` in
/// `(-pi, pi]` of a turn (rad^2), up to rounding: where `cos >= 0`, `|sin| <= |theta| <=
/// |sin| min(pi / 2, 1 / cos)` (`sin x >= 2 x / pi` on `[0, pi / 2]`, and `tan x >= x`);
/// where `cos < 0`, `pi - (pi / 2) |sin| <= |theta| <= pi - |sin|`. The lower bound is
/// that of [`Candidate::distance_lower_bound`].
#[inline]
fn turn_bounds(t: &Turn) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let s = t.sin.abs();
    let (lo, hi) = if t.cos >= 0.0 {
        (s, s * FRAC_PI_2.min(1.0 / t.cos.abs()))
    } else {
        (PI - FRAC_PI_2 * s, PI - s)
    };
    (lo * lo, hi * hi)
}

/// A turn about a unit axis: `(x, y)` the arguments of its angle `atan2(y, x)` (rad, as
/// the library computes it), `cos`, `sin` their quotients by their norm.
#[derive(Clone, Copy, Debug)]
struct Turn {
    x: f64,
    y: f64,
    cos: f64,
    sin: f64,
}

impl Default for Turn {
    fn default() -> Self {
        Turn {
            x: 1.0,
            y: 0.0,
            cos: 1.0,
            sin: 0.0,
        }
    }
}

impl Turn {
    /// The angle, `atan2(y, x)` as in [`subproblem1`] (so equal to the library's).
    #[inline]
    fn angle(&self) -> f64 {
        self.y.atan2(self.x)
    }

    /// `Rot(w, -angle) v = cos v - sin (w x v) + (1 - cos) (w . v) w`.
    #[inline]
    fn turn_back(&self, w: &Unit<Vector3<f64>>, v: &Vector3<f64>) -> Vector3<f64> {
        v * self.cos - w.cross(v) * self.sin + w.into_inner() * ((1.0 - self.cos) * w.dot(v))
    }

    /// `Rot(w, angle) = cos I + sin [w]x + (1 - cos) w w^T` (Rodrigues), no `sin`/`cos`.
    #[inline]
    fn rotation(&self, w: &Unit<Vector3<f64>>) -> Matrix3<f64> {
        let (c, s) = (self.cos, self.sin);
        let t = 1.0 - c;
        let (x, y, z) = (w.x, w.y, w.z);
        Matrix3::new(
            c + t * x * x,
            t * x * y - s * z,
            t * x * z + s * y,
            t * x * y + s * z,
            c + t * y * y,
            t * y * z - s * x,
            t * x * z - s * y,
            t * y * z + s * x,
            c + t * z * z,
        )
    }
}

/// One candidate of the closed form: the prismatic joint's value (m) and the five turns
/// (U angles, S angles).
#[derive(Clone, Copy, Debug, Default)]
struct Candidate {
    len: f64,
    turns: [Turn; 5],
}

impl Candidate {
    /// A lower bound of the distance to a seed whose revolute values are 0 (up to
    /// rounding): `|theta| >= |sin theta|` where `cos >= 0`, `|theta| >= pi - (pi / 2)
    /// |sin theta|` (>= pi / 2) where `cos < 0`.
    fn distance_lower_bound(&self, seed: &[f64; 6]) -> f64 {
        let lb = |t: &Turn| {
            let s = t.sin.abs();
            let b = if t.cos >= 0.0 {
                s
            } else {
                std::f64::consts::PI - std::f64::consts::FRAC_PI_2 * s
            };
            b * b
        };
        let dl = self.len - seed[2];
        lb(&self.turns[0])
            + lb(&self.turns[1])
            + dl * dl
            + self.turns[2..].iter().map(lb).sum::<f64>()
    }
}

/// [`subproblem1`] as a [`Turn`]: the same projections, test and `atan2`; the cosine and
/// sine are its arguments over their norm (`|pp| |qq|`).
#[inline]
fn subproblem1_cs(w: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> Option<Turn> {
    let pp = p - w * w.dot(p);
    let qq = q - w * w.dot(q);
    let scale = p.norm().max(q.norm()).max(1e-300);
    if pp.norm() <= 1e-12 * scale || qq.norm() <= 1e-12 * scale {
        return None;
    }
    let y = w.dot(&pp.cross(&qq));
    let x = pp.dot(&qq);
    let r = (x * x + y * y).sqrt();
    Some(Turn {
        x,
        y,
        cos: x / r,
        sin: y / r,
    })
}

/// [`subproblem2`] on the stack, as [`Turn`]s: up to two solutions `(theta1, theta2)` of
/// `Rot(w1, theta1) Rot(w2, theta2) p = q`, in the library's order.
#[inline]
fn subproblem2_cs(
    w1: &Vector3<f64>,
    w2: &Vector3<f64>,
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    slack: f64,
) -> ([(Turn, Turn); 2], usize) {
    let mut out = [(Turn::default(), Turn::default()); 2];
    let k = w1.dot(w2);
    let cross = w1.cross(w2);
    let den = 1.0 - k * k;
    if den <= 1e-12 {
        return (out, 0);
    }
    let alpha = (w1.dot(q) - k * w2.dot(p)) / den;
    let beta = (w2.dot(p) - k * w1.dot(q)) / den;
    let g2 = (p.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * k)
        / cross.norm_squared();
    if g2 < -slack {
        return (out, 0);
    }
    let g = g2.max(0.0).sqrt();
    let n = if g == 0.0 { 1 } else { 2 };
    for (slot, s) in out.iter_mut().zip([1.0, -1.0]).take(n) {
        let c = w1 * alpha + w2 * beta + cross * (s * g);
        // theta2 turns p onto c about w2; theta1 turns c onto q about w1. A point on an
        // axis turns by any angle: take 0.
        let t2 = subproblem1_cs(w2, p, &c).unwrap_or_default();
        let t1 = subproblem1_cs(w1, &c, q).unwrap_or_default();
        *slot = (t1, t2);
    }
    (out, n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{self, AnyManipulator};
    use crate::screw::pose_from_coords;
    use nalgebra::SVector;

    /// A small deterministic generator (xorshift), uniform in [-1, 1).
    fn rng(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    #[test]
    fn branch_and_bound_returns_the_candidate_of_the_full_search_bit_for_bit() {
        // Random poses of both spatial built-ins, from near home to large rotations (where
        // the bounds may not separate the candidates and the full search decides): the
        // Jacobian of `jacobian_at` is that of `search_all` (every candidate's distance by
        // atan2, the library's order) to the last bit, or both hand the pose on.
        let mut st = 0x2545_f491_4f6c_dd1du64;
        for (name, xy, dz) in [("stewart-6ups", 0.4, 0.3), ("redundant-6pups", 0.2, 0.15)] {
            let AnyManipulator::Spatial(robot) = model::load(name).unwrap().manipulator else {
                panic!("spatial model expected");
            };
            let tol = &robot.tolerances;
            let legs: Vec<UpsLeg> = robot
                .legs()
                .iter()
                .enumerate()
                .map(|(i, l)| UpsLeg::detect(l, i, tol).unwrap())
                .collect();
            assert!(legs.iter().all(|l| l.nearest_only), "{name}");
            let (mut decided, mut undecided, mut some) = (0, 0, 0);
            for c in 0..600 {
                let ang = [5.0f64, 30.0, 90.0, 175.0][c % 4].to_radians();
                let x = SVector::<f64, 6>::new(
                    xy * rng(&mut st),
                    xy * rng(&mut st),
                    1.0 + dz * rng(&mut st),
                    ang * rng(&mut st),
                    ang * rng(&mut st),
                    ang * rng(&mut st),
                );
                let pose = pose_from_coords(&x);
                let rt = *pose.rotation.to_rotation_matrix().matrix();
                let p = pose.translation.vector;
                for k in &legs {
                    let t = k.target(&rt, &p).expect("a leg of non-zero length");
                    let fast = k.jacobian_at(&rt, &p, tol);
                    let mut j = SpatialJacobian::default();
                    let full = k.search_all(&t, tol, &mut j).then_some(j);
                    let mut out = SpatialJacobian::default();
                    match k.nearest(&t, tol, &mut out) {
                        Some(_) => decided += 1,
                        None => undecided += 1,
                    }
                    match (fast, full) {
                        (None, None) => {}
                        (Some(a), Some(b)) => {
                            some += 1;
                            assert_eq!(a.l, b.l);
                            for (ca, cb) in a.cols.iter().zip(&b.cols) {
                                for (u, v) in ca.iter().zip(cb) {
                                    assert_eq!(u.to_bits(), v.to_bits(), "{name} {x:?}");
                                }
                            }
                        }
                        (a, b) => panic!("{name} {x:?}: {a:?} vs {b:?}"),
                    }
                }
            }
            // Both outcomes taken: most poses decided by the bounds, some by the full search.
            assert!(
                decided > 1500 && undecided > 10,
                "{name}: {decided} / {undecided}"
            );
            assert!(some > 1000, "{name}: {some} Jacobians");
        }
    }
}
