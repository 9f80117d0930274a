//! The fast fixed-size kernel of workspace maps, for planar legs of the 3-PRPR type
//! (sec. 4.2, eq. 22-23): a held prismatic joint (the rail `d`), then a revolute joint at
//! the rail point C, a prismatic joint through it and a revolute joint at B_i.
//!
//! Closed-form inverse kinematics: with the platform at (P, phi), B_i = P + R(phi) b_i and
//! the last revolute joint at D = B_i - R(phi - rho) e, the leg length is `l = |D - C|`
//! (its sign fixed by the joint's range) and the prismatic axis is `(D - C) / l`. The
//! Jacobian columns (eq. 23) are `[u_0; 0]`, `s_1 [-(P_y - C_y), P_x - C_x; 1]`,
//! `[(D - C) / l; 0]`, `s_3 [-(P_y - D_y), P_x - D_x; 1]`, no trigonometry needed.
//!
//! Per failure set with `h` jammed joints (velocities zero, eq. 27), for the `3 x 4` leg
//! Jacobian `J` with columns `c_k`:
//! - the verdict tests `V_perp = (I - J_f J_f^#) V` (eq. 14-15; for jams equal to `dV_r`
//!   of eq. 11) with `|x| <= zero_atol + zero_rtol |V|_inf`, as
//!   [`crate::singularity::failure_measures`] does;
//! - one jammed joint: `J_f` keeps three columns `A`; `prod sigma(A) = |det A|`, and by
//!   Cauchy-Binet `prod sigma(J) = sqrt(sum_h det(A_h)^2)`; `sigma_min^2` is the smallest
//!   root of `det(lambda I - A^T A) = lambda^3 - t lambda^2 + c lambda - det(A)^2`, with
//!   `t = sum |c_k|^2` and `c = sum |c_j x c_k|^2` (sums of squared 1x1 and 2x2 minors,
//!   accurate without forming `A^T A`), found by Halley steps from below, each cubic
//!   until its own step is below `1e-6 lambda` (at most 60 steps);
//!   `sigma_min = |det A| / sqrt(c - lambda (t - lambda))`; rank 3, so `V_perp = 0`;
//!   the four single failures of a leg are iterated together (Halley steps from
//!   `det^2 / c`, the first Newton step from 0), so that their divisions overlap;
//! - two jammed joints: `J_f` keeps `a, b`, rank 2 when `sigma_2 / sigma_1 >= |a x b| / T`
//!   (`T = |a|^2 + |b|^2`) is above the switch; `V_perp = n (n . V) / |n|^2` with
//!   `n = a x b`, compared with the tolerance without a division;
//! - three or four jammed joints: projection on the one column left, or none.
//!
//! Where a matrix may have `sigma_min < svd_switch sigma_1` the set (or, for `J` itself,
//! the leg) goes to the Jacobi SVD of [`crate::linalg`] through the library path.

// `!(x > t)` on purpose: a NaN from degenerate input takes the SVD path.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Const, Dyn, OMatrix};

use crate::joint::{JointKind, RANGE_SLACK};
use crate::leg::Leg;
use crate::linalg::Tolerances;
use crate::recovery::Verdict;
use crate::screw::wrap_angle;

use super::SetResult;

/// A leg whose two revolute axes are closer than this (m) has no defined direction.
pub(super) const MIN_LENGTH: f64 = 1e-12;

/// A planar leg of the 3-PRPR type, with everything that does not depend on the pose
/// precomputed for the grid's orientation `phi`.
#[derive(Clone, Debug)]
pub struct PrprLeg {
    /// Held prismatic joint axis (base frame, planar).
    pub(super) u0: [f64; 2],
    /// The rail point C (first revolute axis), base frame (m).
    pub(super) c: [f64; 2],
    /// Sign of the first revolute axis along z.
    pub(super) s1: f64,
    /// Sign of the last revolute axis along z.
    pub(super) s3: f64,
    /// Prismatic axis in the link frame (planar, unit).
    u2: [f64; 2],
    /// Sign of the leg length allowed by its range (+1 or -1).
    pub(super) l_sign: f64,
    /// Range of the leg length (m).
    pub(super) l_range: (f64, f64),
    /// Ranges of the two revolute joints, when they have one.
    pub(super) alpha_range: Option<(f64, f64)>,
    pub(super) beta_range: Option<(f64, f64)>,
    /// Platform angle over the link angle, `rho` (rad).
    rho: f64,
    /// Platform point b_i (platform frame) and the end offset e (last link frame).
    b: [f64; 2],
    e: [f64; 2],
    /// Grid orientation phi (rad) and `delta = R(phi) b - R(phi - rho) e`: D = P + delta.
    phi: f64,
    pub(super) delta: [f64; 2],
    /// The held joint is outside its own range: nothing is reachable.
    pub(super) held_out_of_range: bool,
}

/// The Jacobian columns of a leg at one pose (planar `[vx, vy, wz]`).
#[derive(Clone, Copy, Debug)]
pub struct LegState {
    pub(super) cols: [[f64; 3]; 4],
}

impl LegState {
    /// A leg state from its four Jacobian columns `cols[k] = [vx, vy, wz]` of joint `k`
    /// (eq. 23; base frame at P, per unit joint rate), for tests and benchmarks of the
    /// kernels with arbitrary, including rank-deficient, matrices.
    pub fn from_columns(cols: [[f64; 3]; 4]) -> Self {
        LegState { cols }
    }

    /// The four Jacobian columns (see [`LegState::from_columns`]).
    pub fn columns(&self) -> [[f64; 3]; 4] {
        self.cols
    }
}

fn rot(a: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn planar(v: &nalgebra::Vector3<f64>) -> Option<[f64; 2]> {
    (v.z.abs() <= 1e-15).then_some([v.x, v.y])
}

fn z_sign(v: &nalgebra::Vector3<f64>) -> Option<f64> {
    (v.x.abs() <= 1e-15 && v.y.abs() <= 1e-15 && (v.z.abs() - 1.0).abs() <= 1e-15)
        .then_some(v.z.signum())
}

impl PrprLeg {
    /// Recognises a leg of the 3-PRPR type and builds its kernel for the orientation
    /// `phi` (rad); `None` when the leg has another structure or the closed form does not
    /// reproduce [`Leg::forward`] and [`Leg::jacobian`] to 1e-9 at test configurations.
    pub fn detect(leg: &Leg, phi: f64) -> Option<Self> {
        let j = &leg.joints;
        if j.len() != 4
            || !(j[0].redundant && j[0].kind == JointKind::Prismatic)
            || j[1].redundant
            || j[1].kind != JointKind::Revolute
            || j[2].redundant
            || j[2].kind != JointKind::Prismatic
            || j[3].redundant
            || j[3].kind != JointKind::Revolute
        {
            return None;
        }
        if j[2].origin.norm() > 1e-15 || j[3].origin.norm() > 1e-15 {
            return None;
        }
        let home = leg.home();
        let f = leg.frames(home.as_slice());
        // Only the held prismatic joint comes before joint 1: its frame is not rotated.
        if f.joints[1].rotation.angle() > 1e-15 {
            return None;
        }
        let u0 = planar(&(f.joints[0].rotation * j[0].axis.into_inner()))?;
        let c3 = f.joints[1].translation.vector;
        let s1 = z_sign(&j[1].axis)?;
        let u2 = planar(&j[2].axis)?;
        let s3 = z_sign(&j[3].axis)?;
        let e = planar(&leg.end)?;
        let b = planar(&leg.platform_point)?;
        let (r, p, rho) = leg.platform_rotation.euler_angles();
        if r.abs() > 1e-15 || p.abs() > 1e-15 {
            return None;
        }
        let (lo, hi) = (
            j[2].min.unwrap_or(f64::NEG_INFINITY),
            j[2].max.unwrap_or(f64::INFINITY),
        );
        let l_sign = if lo >= 0.0 {
            1.0
        } else if hi <= 0.0 {
            -1.0
        } else {
            return None; // two branches: the library's choice depends on its seeds
        };
        let range = |k: usize| match (j[k].min, j[k].max) {
            (None, None) => None,
            (a, b) => Some((a.unwrap_or(f64::NEG_INFINITY), b.unwrap_or(f64::INFINITY))),
        };
        let mut k = PrprLeg {
            u0,
            c: [c3.x, c3.y],
            s1,
            s3,
            u2,
            l_sign,
            l_range: (lo, hi),
            alpha_range: range(1),
            beta_range: range(3),
            rho,
            b,
            e,
            phi: 0.0,
            delta: [0.0; 2],
            held_out_of_range: !j[0].in_range(home[0], RANGE_SLACK),
        };
        // Check the closed form against the library at a few configurations.
        for (a, l, bt) in [
            (0.3, 0.7, -0.4),
            (2.5, 1.9, 1.1),
            (-1.2, 0.45, 2.9),
            (-2.8, 3.3, -2.2),
        ] {
            let q = [home[0], a, l_sign * l, bt];
            let pose = leg.forward(&q);
            let t = pose.translation.vector;
            let yaw = pose.rotation.euler_angles().2;
            k.set_phi(yaw);
            let (qa, ql, qb) = k.ik(t.x, t.y)?;
            let same = |x: f64, y: f64| wrap_angle(x - y).abs() < 1e-9;
            if !(same(qa, a) && (ql - l_sign * l).abs() < 1e-9 && same(qb, bt)) {
                return None;
            }
            let jl = leg.jacobian::<3>(&q);
            let jk = k.jacobian::<3>(t.x, t.y);
            if (jl - jk).amax() > 1e-9 {
                return None;
            }
        }
        k.set_phi(phi);
        Some(k)
    }

    fn set_phi(&mut self, phi: f64) {
        self.phi = phi;
        let rb = rot(phi, self.b);
        let re = rot(phi - self.rho, self.e);
        self.delta = [rb[0] - re[0], rb[1] - re[1]];
    }

    /// Joint values (alpha, l, beta) at the platform position (px, py) (m) and the grid's phi.
    fn ik(&self, px: f64, py: f64) -> Option<(f64, f64, f64)> {
        let w = [
            px + self.delta[0] - self.c[0],
            py + self.delta[1] - self.c[1],
        ];
        let l = self.l_sign * w[0].hypot(w[1]);
        if l.abs() < MIN_LENGTH {
            return None;
        }
        let s1a = wrap_angle(w[1].atan2(w[0]) - (l * self.u2[1]).atan2(l * self.u2[0]));
        let alpha = wrap_angle(self.s1 * s1a);
        let beta = wrap_angle(self.s3 * (self.phi - self.rho - s1a));
        Some((alpha, l, beta))
    }

    /// Jacobian columns at the platform position (px, py), or `None` when a leg joint
    /// leaves its range (the pose is unreachable).
    #[inline(always)]
    pub fn solve(&self, px: f64, py: f64) -> Option<LegState> {
        if self.held_out_of_range {
            return None;
        }
        let dx = px + self.delta[0];
        let dy = py + self.delta[1];
        let w = [dx - self.c[0], dy - self.c[1]];
        let l = self.l_sign * (w[0] * w[0] + w[1] * w[1]).sqrt();
        if !(l.abs() >= MIN_LENGTH)
            || l < self.l_range.0 - RANGE_SLACK
            || l > self.l_range.1 + RANGE_SLACK
        {
            return None;
        }
        if self.alpha_range.is_some() || self.beta_range.is_some() {
            let (a, _, b) = self.ik(px, py)?;
            let inr = |r: Option<(f64, f64)>, v: f64| {
                r.is_none_or(|(lo, hi)| v >= lo - RANGE_SLACK && v <= hi + RANGE_SLACK)
            };
            if !(inr(self.alpha_range, a) && inr(self.beta_range, b)) {
                return None;
            }
        }
        Some(LegState {
            cols: [
                [self.u0[0], self.u0[1], 0.0],
                [
                    -self.s1 * (py - self.c[1]),
                    self.s1 * (px - self.c[0]),
                    self.s1,
                ],
                [w[0] / l, w[1] / l, 0.0],
                [-self.s3 * (py - dy), self.s3 * (px - dx), self.s3],
            ],
        })
    }

    /// The leg Jacobian (eq. 23) at (px, py) as the library's type (allocates; for the
    /// SVD path and checks). `M` must be 3; rows past 3 are zero.
    pub fn jacobian<const M: usize>(&self, px: f64, py: f64) -> OMatrix<f64, Const<M>, Dyn> {
        let dx = px + self.delta[0];
        let dy = py + self.delta[1];
        let w = [dx - self.c[0], dy - self.c[1]];
        let l = self.l_sign * w[0].hypot(w[1]);
        let cols = [
            [self.u0[0], self.u0[1], 0.0],
            [
                -self.s1 * (py - self.c[1]),
                self.s1 * (px - self.c[0]),
                self.s1,
            ],
            [w[0] / l, w[1] / l, 0.0],
            [-self.s3 * (py - dy), self.s3 * (px - dx), self.s3],
        ];
        OMatrix::<f64, Const<M>, Dyn>::from_fn_generic(Const::<M>, Dyn(4), |r, c| {
            if r < 3 {
                cols[c][r]
            } else {
                0.0
            }
        })
    }
}

/// The arithmetic the closed forms need, on one pose (`f64`) or on a batch of poses
/// (`[f64; N]`, lane by lane): one generic code for the scalar and the SIMD kernel, so
/// that both compute the same operations in the same order (bit-identical results).
pub(super) trait Lane: Copy {
    /// `self + o`.
    fn add(self, o: Self) -> Self;
    /// `self - o`.
    fn sub(self, o: Self) -> Self;
    /// `self * o`.
    fn mul(self, o: Self) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self - o
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self * o
    }
}

impl<const N: usize> Lane for [f64; N] {
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] + o[l])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] - o[l])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] * o[l])
    }
}

/// `a x b` (the order of operations every kernel shares).
#[inline(always)]
pub(super) fn cross<T: Lane>(a: &[T; 3], b: &[T; 3]) -> [T; 3] {
    [
        a[1].mul(b[2]).sub(a[2].mul(b[1])),
        a[2].mul(b[0]).sub(a[0].mul(b[2])),
        a[0].mul(b[1]).sub(a[1].mul(b[0])),
    ]
}

/// `a . b` (the order of operations every kernel shares).
#[inline(always)]
pub(super) fn dot<T: Lane>(a: &[T; 3], b: &[T; 3]) -> T {
    a[0].mul(b[0]).add(a[1].mul(b[1])).add(a[2].mul(b[2]))
}

#[inline(always)]
fn amax(a: &[f64; 3]) -> f64 {
    a[0].abs().max(a[1].abs()).max(a[2].abs())
}

/// The Gram quantities of the leg's 3 x 4 Jacobian `J = [c_0 .. c_3]` (`G = J J^T`) that
/// every closed form below reads: `|c_k|^2`, the pair cross products `c_j x c_k` in the
/// order of [`PAIR`] and their squared norms, the determinants of the 3 columns left
/// when joint h is dropped, `sum det^2 = det G` (Cauchy-Binet), `tr G` and `c_2(G)` (the
/// sum of the 2 x 2 principal minors).
pub(super) struct Invariants<T> {
    pub n2: [T; 4],
    pub x: [[T; 3]; 6],
    pub x2: [T; 6],
    pub det: [T; 4],
    pub sum_d2: T,
    pub tr_g: T,
    pub c2_g: T,
}

/// [`Invariants`] of the columns `c` (one pose or a batch of poses).
#[inline(always)]
pub(super) fn invariants<T: Lane>(c: &[[T; 3]; 4]) -> Invariants<T> {
    let n2 = [
        dot(&c[0], &c[0]),
        dot(&c[1], &c[1]),
        dot(&c[2], &c[2]),
        dot(&c[3], &c[3]),
    ];
    let x = [
        cross(&c[0], &c[1]),
        cross(&c[0], &c[2]),
        cross(&c[0], &c[3]),
        cross(&c[1], &c[2]),
        cross(&c[1], &c[3]),
        cross(&c[2], &c[3]),
    ];
    let x2: [T; 6] = std::array::from_fn(|i| dot(&x[i], &x[i]));
    // det of the 3 columns left when joint h is dropped.
    let det = [
        dot(&c[1], &x[5]),
        dot(&c[0], &x[5]),
        dot(&c[0], &x[4]),
        dot(&c[0], &x[3]),
    ];
    let (sum_d2, tr_g, c2_g) = gram_sums(&det, &n2, &x2);
    Invariants {
        n2,
        x,
        x2,
        det,
        sum_d2,
        tr_g,
        c2_g,
    }
}

/// `(det G, tr G, c_2(G))` of [`Invariants`] from the determinants `det`, the squared
/// column norms `n2` and the cross products' squared norms `x2`, summed in this order by
/// every kernel (so that the SIMD kernels' values are the scalar kernel's bit for bit).
#[inline(always)]
pub(super) fn gram_sums<T: Lane>(det: &[T; 4], n2: &[T; 4], x2: &[T; 6]) -> (T, T, T) {
    let sum_d2 = det[0]
        .mul(det[0])
        .add(det[1].mul(det[1]))
        .add(det[2].mul(det[2]))
        .add(det[3].mul(det[3]));
    let tr_g = n2[0].add(n2[1]).add(n2[2]).add(n2[3]);
    let c2_g = x2[0].add(x2[1]).add(x2[2]).add(x2[3]).add(x2[4]).add(x2[5]);
    (sum_d2, tr_g, c2_g)
}

/// `J` is well conditioned for the closed forms: `sigma_3(J)^2 >= det(G) / c2(G)` and
/// `sigma_1(J)^2 <= tr(G)`, so `det(G) > svd_switch^2 tr(G) c2(G)` bounds its condition
/// (no division needed), and `det(G) > rank_atol^2 c2(G)` keeps `sigma_3 > rank_atol`.
/// `sw2 = svd_switch^2`, `atol2 = rank_atol^2`. False for NaN.
#[inline(always)]
pub(super) fn j_well_conditioned(sum_d2: f64, tr_g: f64, c2_g: f64, sw2: f64, atol2: f64) -> bool {
    sum_d2 > sw2 * tr_g * c2_g && sum_d2 > atol2 * c2_g
}

/// Two columns `a`, `b` left (`xx = |a x b|^2`, `t = |a|^2 + |b|^2`): `sigma_1^2 <= t` and
/// `sigma_1 sigma_2 = |a x b|`, so `sigma_2 / sigma_1 >= |a x b| / t`: well conditioned
/// when `xx > svd_switch^2 t^2` (and `xx > rank_atol^2 t`). False for NaN.
#[inline(always)]
pub(super) fn pair_well_conditioned(xx: f64, t: f64, sw2: f64, atol2: f64) -> bool {
    (xx > sw2 * t * t) & (xx > atol2 * t)
}

/// Two columns left with normal `n = a x b` (`xx = |n|^2`, `nl = |n . V|`): `V_perp = n (n
/// . V) / |n|^2` (eq. 14-15), each `|V_perp,i| <= lim` tested without dividing
/// (`limx = lim xx`).
#[inline(always)]
pub(super) fn pair_full(n: [f64; 3], nl: f64, limx: f64) -> bool {
    (n[0].abs() * nl <= limx) & (n[1].abs() * nl <= limx) & (n[2].abs() * nl <= limx)
}

/// The verdict of a residual `dv = V_perp` (eq. 14-15): `full` when every component is
/// within `lim = zero_atol + zero_rtol |V|_inf`.
#[inline(always)]
pub(super) fn full_if(dv: &[f64; 3], lim: f64) -> Verdict {
    verdict(dv[0].abs() <= lim && dv[1].abs() <= lim && dv[2].abs() <= lim)
}

/// `full` or `partial`.
#[inline(always)]
pub(super) fn verdict(full: bool) -> Verdict {
    if full {
        Verdict::Full
    } else {
        Verdict::Partial
    }
}

/// Index of the pair (j, k), j < k < 4, in the order (01, 02, 03, 12, 13, 23).
pub(super) const PAIR: [[usize; 4]; 4] = [[9, 0, 1, 2], [0, 9, 3, 4], [1, 3, 9, 5], [2, 4, 5, 9]];
/// The pairs that do not contain joint h.
pub(super) const OTHER_PAIRS: [[usize; 3]; 4] = [[3, 4, 5], [1, 2, 5], [0, 2, 4], [0, 1, 3]];

/// What the kernel found for one failure set.
#[derive(Clone, Copy, Debug)]
pub enum Outcome {
    /// Computed in closed form (`leg` left 0 for the caller to fill in).
    Done(SetResult),
    /// The set is ill conditioned here: compute it on the SVD path.
    NeedsSvd(u16),
}

/// Evaluates the failure sets `sets` (bit masks of jammed joints) of one leg. Returns
/// false, having reported nothing, when `J` itself may be near rank loss (then its rank
/// and the relative manipulability need the SVD).
#[inline]
pub fn eval_sets(
    s: &LegState,
    v: &nalgebra::Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    f: &mut impl FnMut(Outcome),
) -> bool {
    let c = &s.cols;
    let v = [v[0], v[1], v[2]];
    let Invariants {
        n2,
        x,
        x2,
        det,
        sum_d2,
        tr_g,
        c2_g,
    } = invariants(c);
    let sw2 = svd_switch * svd_switch;
    let atol2 = tol.rank_atol * tol.rank_atol;
    if !j_well_conditioned(sum_d2, tr_g, c2_g, sw2, atol2) {
        return false;
    }
    // The verdict tests V_perp = (I - J_f J_f^#) V (eq. 14-15) at the scale |V|_inf.
    let lim = tol.zero_atol + tol.zero_rtol * amax(&v);
    let inv_prod_j = 1.0 / sum_d2.sqrt();
    // Single failures, the four lanes together (independent chains hide the latency
    // of the divisions): sigma_min^2 = smallest root of the cubic, Newton from below.
    let mut t1 = [0.0; 4];
    let mut c1 = [0.0; 4];
    let mut d1 = [0.0; 4];
    let mut lam = [0.0; 4];
    let mut ok1 = [true; 4];
    for h in 0..4 {
        let o = OTHER_PAIRS[h];
        t1[h] = tr_g - n2[h];
        c1[h] = x2[o[0]] + x2[o[1]] + x2[o[2]];
        d1[h] = det[h] * det[h];
        lam[h] = d1[h] / c1[h];
        ok1[h] = lam[h] > sw2 * t1[h];
    }
    // Each cubic stops at its own convergence (the first Halley step below 1e-6 of
    // lambda, at most 60 steps): its lambda does not depend on how many steps the other
    // three need, so that the batch kernel's aggregates may iterate only the cubic that
    // can be the leg's minimum (`kernel_simd`). A cubic whose start is ill conditioned
    // (`ok1` false) goes to the SVD whatever its iterate; it is not iterated.
    let mut converged = [false; 4];
    for _ in 0..60 {
        for h in 0..4 {
            // Every cubic steps, a frozen one keeps its lambda (selects, not branches:
            // the four chains stay paired in vector registers).
            let active = !converged[h] & ok1[h];
            let (t, cc, l) = (t1[h], c1[h], lam[h]);
            let p = ((l - t) * l + cc) * l - d1[h];
            let dp = (3.0 * l - 2.0 * t) * l + cc;
            let ddp = 6.0 * l - 2.0 * t;
            // Halley's step (cubic convergence): once it is 1e-6 of lambda, what is left
            // is of order 1e-18 of it.
            let step = 2.0 * p * dp / (2.0 * dp * dp - p * ddp);
            let nl = l - step;
            lam[h] = if active { nl } else { l };
            converged[h] |= active & (step.abs() <= 1e-6 * nl);
        }
        if converged.iter().zip(&ok1).all(|(c, o)| *c || !*o) {
            break;
        }
    }
    let mut sigma1 = [0.0; 4];
    for h in 0..4 {
        sigma1[h] = det[h].abs() / (c1[h] - lam[h] * (t1[h] - lam[h])).sqrt();
        ok1[h] &= converged[h] && sigma1[h] > tol.rank_atol;
    }
    for &mask in sets {
        if mask.count_ones() == 1 {
            let h = mask.trailing_zeros() as usize;
            f(if ok1[h] {
                Outcome::Done(SetResult {
                    leg: 0,
                    joints: mask,
                    rank: 3,
                    sigma_min: sigma1[h],
                    relative_manipulability: det[h].abs() * inv_prod_j,
                    verdict: Verdict::Full,
                })
            } else {
                Outcome::NeedsSvd(mask)
            });
            continue;
        }
        let jammed = mask.count_ones();
        let out = match jammed {
            2 => {
                let a = (!mask & 0xf).trailing_zeros() as usize;
                let bb = 3 - ((!mask & 0xf) << 12).leading_zeros() as usize;
                let pi = PAIR[a][bb];
                let t = n2[a] + n2[bb];
                let xx = x2[pi];
                if !pair_well_conditioned(xx, t, sw2, atol2) {
                    f(Outcome::NeedsSvd(mask));
                    continue;
                }
                let n = &x[pi];
                let nl = dot(n, &v).abs();
                SetResult {
                    leg: 0,
                    joints: mask,
                    rank: 2,
                    sigma_min: 0.0,
                    relative_manipulability: 0.0,
                    verdict: verdict(pair_full(*n, nl, lim * xx)),
                }
            }
            3 => {
                let a = (!mask & 0xf).trailing_zeros() as usize;
                if !(n2[a].sqrt() > tol.rank_atol) {
                    f(Outcome::NeedsSvd(mask));
                    continue;
                }
                let k = dot(&c[a], &v) / n2[a];
                let dv = [v[0] - c[a][0] * k, v[1] - c[a][1] * k, v[2] - c[a][2] * k];
                SetResult {
                    leg: 0,
                    joints: mask,
                    rank: 1,
                    sigma_min: 0.0,
                    relative_manipulability: 0.0,
                    verdict: full_if(&dv, lim),
                }
            }
            _ => SetResult {
                leg: 0,
                joints: mask,
                rank: 0,
                sigma_min: 0.0,
                relative_manipulability: 0.0,
                verdict: full_if(&v, lim),
            },
        };
        f(Outcome::Done(out));
    }
    true
}
