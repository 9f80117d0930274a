//! [`super::eval_aggregates_batch`] on AVX2, written with `std::arch` intrinsics: one
//! `ymm` register per quantity (4 poses, one `f64` lane each), so that every step of the
//! portable per-set kernel ([`super::eval_sets_batch`]) is one vector instruction here.
//! The portable form over `[f64; 4]` arrays, which this replaces for the aggregates, was
//! compiled into 128-bit halves with about 40% of its instructions moving data (the
//! transposition of the 4 [`LegState`](super::super::kernel::LegState)s, spills of arrays
//! that did not fit in registers; 2,230 instructions per call of 40 evaluations under
//! callgrind). The columns come in lane layout ([`LegLanes`]), as [`solve`], the batch
//! inverse kinematics, writes them: no transposition.
//!
//! Bit for bit the per-set kernel's numbers: the same operations in the same order
//! (the Gram quantities through the kernels' shared `cross` and `dot`, generic over
//! [`Lane`], implemented here for [`V`], and the sums of `invariants` written in the
//! same order), no fused multiply-add (`_mm256_mul_pd` then `_mm256_add_pd`), ordered
//! compares (false for NaN, as Rust's `>` and `<=`), `min` with the accumulator as the
//! second operand (what `f64::min(acc, x)` gives for every value the kernel can
//! produce: no NaN and no signed zero reaches a `min`, see [`aggregates`]).
//!
//! Frames and units as in [`super::super::kernel`].

// `!(x > t)` on purpose: a NaN from degenerate input takes the SVD path.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::arch::x86_64::{
    __m128i, __m256d, _mm256_add_pd, _mm256_and_pd, _mm256_andnot_pd, _mm256_blendv_pd,
    _mm256_cmp_pd, _mm256_cvttpd_epi32, _mm256_div_pd, _mm256_load_pd, _mm256_loadu_pd,
    _mm256_min_pd, _mm256_movemask_pd, _mm256_mul_pd, _mm256_or_pd, _mm256_set1_pd,
    _mm256_setzero_pd, _mm256_sqrt_pd, _mm256_store_pd, _mm256_storeu_pd, _mm256_sub_pd,
    _mm_storeu_si128, _CMP_EQ_OQ, _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ, _CMP_UNORD_Q,
};

use crate::linalg::Tolerances;
use crate::recovery::Verdict;

use crate::joint::RANGE_SLACK;

use super::super::kernel::{
    cross, dot, full_if, gram_sums, pair_well_conditioned, Lane, PrprLeg, MIN_LENGTH, OTHER_PAIRS,
    PAIR,
};
use super::{LegAggregates, LegLanes, SetPlan, LANES, PRUNE_MARGIN};

// SAFETY (every `unsafe` block of this module): the intrinsics need AVX; every function
// here but `aggregates` is private and `#[inline(always)]`, reached only from
// `aggregates`, a `#[target_feature(enable = "avx2,fma")]` function its caller runs only
// after run-time detection of both features. The aligned loads and stores of a
// [`LegLanes`] address its `[f64; 4]` lanes, 32-byte aligned (`repr(C, align(32))`, every
// lane 32 bytes); the other loads and stores read or write one `[f64; 4]`.

/// Four `f64` lanes (one per pose of the batch) in one AVX register; a mask is a `V`
/// whose lanes are all ones (true) or zero (false).
#[derive(Clone, Copy)]
struct V(__m256d);

impl Lane for V {
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V(unsafe { _mm256_add_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V(unsafe { _mm256_sub_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        V(unsafe { _mm256_mul_pd(self.0, o.0) })
    }
}

#[inline(always)]
fn splat(x: f64) -> V {
    V(unsafe { _mm256_set1_pd(x) })
}

#[inline(always)]
fn zero() -> V {
    V(unsafe { _mm256_setzero_pd() })
}

#[inline(always)]
fn div(a: V, b: V) -> V {
    V(unsafe { _mm256_div_pd(a.0, b.0) })
}

#[inline(always)]
fn sqrt(a: V) -> V {
    V(unsafe { _mm256_sqrt_pd(a.0) })
}

/// `|a|` per lane (the sign bit cleared, as `f64::abs`).
#[inline(always)]
fn abs(a: V) -> V {
    V(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), a.0) })
}

/// Lanes where `a > b` (false for NaN).
#[inline(always)]
fn gt(a: V, b: V) -> V {
    V(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(a.0, b.0) })
}

/// Lanes where `a < b` (false for NaN).
#[inline(always)]
fn lt(a: V, b: V) -> V {
    V(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(a.0, b.0) })
}

/// Lanes where `a <= b` (false for NaN).
#[inline(always)]
fn le(a: V, b: V) -> V {
    V(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(a.0, b.0) })
}

/// All lanes set.
#[inline(always)]
fn ones() -> V {
    let z = zero();
    eq(z, z)
}

/// `acc[l] = f64::min(acc[l], x[l])` per lane: `min(x, acc)` is `acc` where either is
/// NaN; where `acc` is NaN (and `x` is not) `f64::min` gives `x`.
#[inline(always)]
fn add_min(acc: &mut [f64; LANES], x: V) {
    let a = load(acc);
    let m = blend(unordered(a, a), x, min(x, a));
    unsafe { _mm256_storeu_pd(acc.as_mut_ptr(), m.0) };
}

/// Lanes where `a` or `b` is NaN.
#[inline(always)]
fn unordered(a: V, b: V) -> V {
    V(unsafe { _mm256_cmp_pd::<_CMP_UNORD_Q>(a.0, b.0) })
}

/// Lanes where `a == b` (false for NaN).
#[inline(always)]
fn eq(a: V, b: V) -> V {
    V(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(a.0, b.0) })
}

#[inline(always)]
fn and(a: V, b: V) -> V {
    V(unsafe { _mm256_and_pd(a.0, b.0) })
}

#[inline(always)]
fn or(a: V, b: V) -> V {
    V(unsafe { _mm256_or_pd(a.0, b.0) })
}

/// `a & !b`.
#[inline(always)]
fn and_not(a: V, b: V) -> V {
    V(unsafe { _mm256_andnot_pd(b.0, a.0) })
}

/// Per lane `a` where the mask `m` is set, else `b`.
#[inline(always)]
fn blend(m: V, a: V, b: V) -> V {
    V(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
}

/// `min(x, acc)` per lane, `acc` where `x` is NaN (as `f64::min(acc, x)`).
#[inline(always)]
fn min(x: V, acc: V) -> V {
    V(unsafe { _mm256_min_pd(x.0, acc.0) })
}

/// The lanes of a mask as bits (bit `l` for lane `l`).
#[inline(always)]
fn bits(m: V) -> u32 {
    (unsafe { _mm256_movemask_pd(m.0) }) as u32
}

#[inline(always)]
fn store(a: V) -> [f64; LANES] {
    let mut out = [0.0; LANES];
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), a.0) };
    out
}

/// Exact small non-negative integers (below 2^31) as `u32`s (truncating conversion).
#[inline(always)]
fn counts(a: V) -> [u32; LANES] {
    let mut out = [0u32; LANES];
    unsafe { _mm_storeu_si128(out.as_mut_ptr().cast::<__m128i>(), _mm256_cvttpd_epi32(a.0)) };
    out
}

/// One lane array as a register.
#[inline(always)]
fn load(a: &[f64; LANES]) -> V {
    V(unsafe { _mm256_loadu_pd(a.as_ptr()) })
}

/// Lanes where `a >= b` (false for NaN).
#[inline(always)]
fn ge(a: V, b: V) -> V {
    V(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(a.0, b.0) })
}

/// The Jacobian columns of the 4 poses as lanes: `c[k][r]`, row `r` of column `k`
/// (12 aligned loads).
#[inline(always)]
fn columns(cols: &LegLanes) -> [[V; 3]; 4] {
    std::array::from_fn(|k| {
        std::array::from_fn(|r| V(unsafe { _mm256_load_pd(cols.c[k][r].as_ptr()) }))
    })
}

/// [`super::solve_lanes`] on AVX2: [`PrprLeg::solve`] for the 4 poses `(px[l], py[l])` in
/// vector registers, the same operations in the same order (`D = P + delta`, `w = D - C`,
/// `l = l_sign sqrt(w . w)` with the correctly rounded `vsqrtpd`, the columns of eq. 23
/// with `vdivpd`), the range checks of `solve` as a lane mask (ordered compares: a NaN
/// length is not reached). Written into `out` (every lane); returns the reached lanes'
/// bits. The caller has checked that the leg has no revolute joint range.
#[target_feature(enable = "avx2,fma")]
pub(super) fn solve(k: &PrprLeg, px: &[f64; LANES], py: &[f64; LANES], out: &mut LegLanes) -> u32 {
    solve_body(k, px, py, out)
}

/// [`super::solve_lanes_all`] on AVX2: [`solve`] leg after leg (a leg with a revolute
/// joint range takes [`PrprLeg::solve`] lane by lane, as in [`super::solve_lanes`]).
#[target_feature(enable = "avx2,fma")]
pub(super) fn solve_all(
    legs: &[&PrprLeg],
    px: &[f64; LANES],
    py: &[f64; LANES],
    out: &mut [LegLanes],
) -> bool {
    for (k, o) in legs.iter().zip(out) {
        let reached = if k.alpha_range.is_none() && k.beta_range.is_none() {
            solve_body(k, px, py, o)
        } else {
            super::solve_lanes(super::KernelPath::Scalar, k, px, py, o)
        };
        if reached != super::ALL_LANES {
            return false;
        }
    }
    true
}

/// The body of [`solve`].
#[inline(always)]
fn solve_body(k: &PrprLeg, px: &[f64; LANES], py: &[f64; LANES], out: &mut LegLanes) -> u32 {
    let (px, py) = (load(px), load(py));
    let dx = px.add(splat(k.delta[0]));
    let dy = py.add(splat(k.delta[1]));
    let w = [dx.sub(splat(k.c[0])), dy.sub(splat(k.c[1]))];
    let l = splat(k.l_sign).mul(sqrt(w[0].mul(w[0]).add(w[1].mul(w[1]))));
    // solve: unreachable if !(|l| >= MIN_LENGTH) || l < lo - slack || l > hi + slack
    let reach = and_not(
        and_not(
            ge(abs(l), splat(MIN_LENGTH)),
            lt(l, splat(k.l_range.0 - RANGE_SLACK)),
        ),
        gt(l, splat(k.l_range.1 + RANGE_SLACK)),
    );
    let cols = [
        [splat(k.u0[0]), splat(k.u0[1]), zero()],
        [
            splat(-k.s1).mul(py.sub(splat(k.c[1]))),
            splat(k.s1).mul(px.sub(splat(k.c[0]))),
            splat(k.s1),
        ],
        [div(w[0], l), div(w[1], l), zero()],
        [
            splat(-k.s3).mul(py.sub(dy)),
            splat(k.s3).mul(px.sub(dx)),
            splat(k.s3),
        ],
    ];
    for (o, c) in out.c.iter_mut().zip(&cols) {
        for (o, c) in o.iter_mut().zip(c) {
            // SAFETY: the aligned store needs 32-byte alignment: `LegLanes` is
            // `align(32)` and each entry is 4 f64 (32 bytes) at a multiple of 32.
            unsafe { _mm256_store_pd(o.as_mut_ptr(), c.0) };
        }
    }
    if k.held_out_of_range {
        0
    } else {
        bits(reach)
    }
}

/// The per-set kernel's Halley step for `lambda^3 - t lambda^2 + c lambda - d` at `lv`.
#[inline(always)]
fn halley_step(t: V, cc: V, dd: V, lv: V) -> V {
    let p = lv.sub(t).mul(lv).add(cc).mul(lv).sub(dd);
    let dp = splat(3.0).mul(lv).sub(splat(2.0).mul(t)).mul(lv).add(cc);
    let ddp = splat(6.0).mul(lv).sub(splat(2.0).mul(t));
    div(
        splat(2.0).mul(p).mul(dp),
        splat(2.0).mul(dp).mul(dp).sub(p.mul(ddp)),
    )
}

/// The per-set kernel's Halley iteration of `H` cubics where `active` is set, each
/// (cubic, lane) to its own convergence (`|step| <= 1e-6 lambda`, at most 60 steps; see
/// [`super::super::kernel::eval_sets`]). Returns the converged masks.
#[inline(always)]
fn halley<const H: usize>(
    t: &[V; H],
    cc: &[V; H],
    dd: &[V; H],
    lam: &mut [V; H],
    mut active: [V; H],
) -> [V; H] {
    let mut converged = [zero(); H];
    for _ in 0..60 {
        if bits(active.iter().fold(zero(), |a, &m| or(a, m))) == 0 {
            break;
        }
        for h in 0..H {
            let lh = lam[h];
            let step = halley_step(t[h], cc[h], dd[h], lh);
            let nl = lh.sub(step);
            let act = active[h];
            lam[h] = blend(act, nl, lh);
            let now = and(le(abs(step), splat(1e-6).mul(nl)), act);
            converged[h] = or(converged[h], now);
            active[h] = and_not(act, now);
        }
    }
    converged
}

/// Per lane `q[h]` of the cubic h whose mask `sel[h]` is set (`q[0]` where none is).
#[inline(always)]
fn gather(sel: &[V; 4], q: &[V; 4]) -> V {
    let mut r = q[0];
    for h in 1..4 {
        r = blend(sel[h], q[h], r);
    }
    r
}

/// `sigma_min = |det A| / sqrt(c - lambda (t - lambda))`.
#[inline(always)]
fn sigma_of(det: V, cc: V, t: V, lam: V) -> V {
    div(abs(det), sqrt(cc.sub(lam.mul(t.sub(lam)))))
}

/// [`super::eval_aggregates_batch`] on AVX2: what the portable per-set batch kernel
/// computes for the aggregates of a map row, in vector registers.
///
/// The single jams: per lane only the cubic that can be the leg's smallest `sigma_min`
/// is iterated; a cubic shown not to be the minimum (pruned) counts as trusted with
/// `sigma_min = +inf`. The candidate is the cubic with the smallest start `d / c` among
/// those with a well-conditioned start; it is iterated alone (one vector for the four
/// lanes, the same steps as on the per-set path: each cubic stops at its own
/// convergence, so its `lambda` is the per-set path's bit for bit), giving `sigma*`.
/// Another cubic h is pruned when `d_h > sigma*^2 c_h (1 + PRUNE_MARGIN)`, and only when
/// the candidate is itself trusted (converged, `sigma* > rank_atol`). Why that is exact:
/// - its `sigma1` would not be below `sigma*`: for any iterate `0 <= lambda <= t`,
///   `c - lambda (t - lambda) <= c` and every rounded operation is monotone, so the
///   per-set path's `sigma1_h = |det_h| / sqrt(c_h - lambda (t_h - lambda))` is at least
///   `fl(|det_h| / fl(sqrt(c_h)))`, which is `sqrt(d_h / c_h)` within 3 roundings, above
///   `sigma*` by the test and its margin; the converged iterate is the smallest root,
///   below `t_h / 3`. So `min` over the trusted cubics is the candidate's or another
///   unpruned one's, and `sigma1_h > sigma* > rank_atol`: the per-set path trusts h;
/// - the per-set path's `converged` flag of h is true: its start is well conditioned
///   (`lambda_0 = d / c > svd_switch^2 t`), `A^T A` is symmetric positive definite so
///   the cubic's roots are real and positive, and the start lies within a factor 3
///   below the smallest root (`lambda_2 lambda_3 >= c / 3`); from there Halley's steps
///   increase to the root, cubically (linearly with ratio 1/3 at a double root, still
///   below `1e-6 lambda` within ~15 steps), far inside the 60 steps. (A cubic whose
///   start is not finite fails the start test or the pruning test.)
///
/// The cubics that are neither the candidate nor pruned (another single jam with a
/// nearly equal `sigma_min`, or an untrusted candidate) are iterated as on the per-set
/// path afterwards, only when some lane has one: one cubic per lane and pass, gathered
/// into one vector (a lane's cubic takes the same steps alone as beside others).
///
/// The `min`s: a trusted single jam has `sigma_min > rank_atol >= 0` (or `+inf` when
/// pruned), so neither NaN nor a signed zero reaches them; the relative manipulability
/// `|det| / sqrt(sum det^2)` is not NaN for finite columns, and a NaN would be skipped
/// as `f64::min` skips it.
#[target_feature(enable = "avx2,fma")]
pub(super) fn aggregates(
    cols: &LegLanes,
    v: &nalgebra::Vector3<f64>,
    plan: &SetPlan,
    tol: &Tolerances,
    svd_switch: f64,
    acc: &mut LegAggregates,
    svd: &mut impl FnMut(usize, u16),
) -> [bool; LANES] {
    let inf = splat(f64::INFINITY);
    let c = columns(cols);
    let (sw2, atol2) = (svd_switch * svd_switch, tol.rank_atol * tol.rank_atol);
    let (sw2v, atol2v) = (splat(sw2), splat(atol2));
    let vs = [v[0], v[1], v[2]];
    let vv = vs.map(splat);
    let lim = tol.zero_atol + tol.zero_rtol * vs[0].abs().max(vs[1].abs()).max(vs[2].abs());
    let limv = splat(lim);
    let rank_atol = splat(tol.rank_atol);

    // The Gram quantities of `invariants` (the same operations: `cross`, `dot` and the
    // same sums), written out so that each cross product is used as soon as it is made
    // (its pair test, its determinants) and then dead: fewer values live at once, fewer
    // spills.
    let n2: [V; 4] = std::array::from_fn(|k| dot(&c[k], &c[k]));
    // The counts: `full` sums `n` (the number of sets of a kind) where a kind's set is
    // full, as f64 lanes (exact integers), without the `J` switch `okj`, applied once at
    // the end (`okj` is the same for every set of a lane); `well` the lanes where every
    // pair and single column of the plan is well conditioned (else the lane hands some
    // set to the SVD).
    let mut full = zero();
    let mut well_all = if plan.other { zero() } else { ones() };
    let mut x2 = [zero(); 6];
    // Two columns left (`pair_well_conditioned`, `pair_full` of the per-set kernel).
    // Macros, not closures: a closure called six times is not inlined (and then not
    // compiled for AVX2).
    macro_rules! pair {
        ($pi:expr, $a:expr, $b:expr) => {{
            let (pi, a, b): (usize, usize, usize) = ($pi, $a, $b);
            let nv = cross(&c[a], &c[b]);
            let xx = dot(&nv, &nv);
            x2[pi] = xx;
            let n = plan.pair_left[pi];
            if n != 0.0 {
                let t = n2[a].add(n2[b]);
                let nl = abs(nv[0].mul(vv[0]).add(nv[1].mul(vv[1])).add(nv[2].mul(vv[2])));
                let well = and(gt(xx, sw2v.mul(t).mul(t)), gt(xx, atol2v.mul(t)));
                let limx = limv.mul(xx);
                let is_full = and(
                    and(le(abs(nv[0]).mul(nl), limx), le(abs(nv[1]).mul(nl), limx)),
                    le(abs(nv[2]).mul(nl), limx),
                );
                full = full.add(and(and(well, is_full), splat(n)));
                well_all = and(well_all, well);
            }
            nv
        }};
    }
    pair!(0, 0, 1);
    pair!(1, 0, 2);
    pair!(2, 0, 3);
    // det of the 3 columns left when joint h is dropped (`invariants`).
    let x3 = pair!(3, 1, 2);
    let det3 = dot(&c[0], &x3);
    let x4 = pair!(4, 1, 3);
    let det2 = dot(&c[0], &x4);
    let x5 = pair!(5, 2, 3);
    let det = [dot(&c[1], &x5), dot(&c[0], &x5), det2, det3];
    // One column left: the projection on it.
    macro_rules! one {
        ($a:expr) => {{
            let a: usize = $a;
            let n = plan.one_left[a];
            if n != 0.0 {
                let ca = &c[a];
                let well = gt(sqrt(n2[a]), rank_atol);
                let k = div(
                    ca[0].mul(vv[0]).add(ca[1].mul(vv[1])).add(ca[2].mul(vv[2])),
                    n2[a],
                );
                let dv: [V; 3] = std::array::from_fn(|r| vv[r].sub(ca[r].mul(k)));
                let is_full = and(
                    and(le(abs(dv[0]), limv), le(abs(dv[1]), limv)),
                    le(abs(dv[2]), limv),
                );
                full = full.add(and(and(well, is_full), splat(n)));
                well_all = and(well_all, well);
            }
        }};
    }
    one!(0);
    one!(1);
    one!(2);
    one!(3);
    let (sum_d2, tr_g, c2_g) = gram_sums(&det, &n2, &x2);
    // The scalar kernel's test of J (`j_well_conditioned`), per pose.
    let okj = and(
        gt(sum_d2, sw2v.mul(tr_g).mul(c2_g)),
        gt(sum_d2, atol2v.mul(c2_g)),
    );
    let okj_bits = bits(okj);
    if okj_bits == 0 {
        // nothing added: n_full + 0, min(acc, +inf) = acc
        return [false; LANES];
    }
    // The lanes that hand some set to the SVD.
    let mut bad = and_not(okj, well_all);

    // Single jams: the cubics' coefficients and starts, as in the per-set kernel.
    let t1: [V; 4] = std::array::from_fn(|h| tr_g.sub(n2[h]));
    let c1: [V; 4] = std::array::from_fn(|h| {
        let o = OTHER_PAIRS[h];
        x2[o[0]].add(x2[o[1]]).add(x2[o[2]])
    });
    let d1: [V; 4] = std::array::from_fn(|h| det[h].mul(det[h]));
    let lam0: [V; 4] = std::array::from_fn(|h| div(d1[h], c1[h]));
    let start: [V; 4] = std::array::from_fn(|h| and(gt(lam0[h], sw2v.mul(t1[h])), okj));
    // The candidate: smallest start among the trusted starts, the first one on ties.
    let key: [V; 4] = std::array::from_fn(|h| blend(start[h], lam0[h], inf));
    let (mut best, mut idx) = (key[0], zero());
    let (mut tc, mut cc, mut dc, mut detc) = (t1[0], c1[0], d1[0], det[0]);
    for h in 1..4 {
        let m = lt(key[h], best);
        best = blend(m, key[h], best);
        idx = blend(m, splat(h as f64), idx);
        tc = blend(m, t1[h], tc);
        cc = blend(m, c1[h], cc);
        dc = blend(m, d1[h], dc);
        detc = blend(m, det[h], detc);
    }
    let has = lt(best, inf);
    let mut lc = [best];
    let conv = halley(&[tc], &[cc], &[dc], &mut lc, [has]);
    let sc = sigma_of(detc, cc, tc, lc[0]);
    let okc = and(and(has, conv[0]), gt(sc, rank_atol));
    let thr = sc.mul(sc).mul(splat(1.0 + PRUNE_MARGIN));
    let is_cand: [V; 4] = std::array::from_fn(|h| and(eq(idx, splat(h as f64)), has));
    let pruned: [V; 4] = std::array::from_fn(|h| {
        let m = and(and_not(okc, is_cand[h]), start[h]);
        and(and(m, lt(lam0[h], inf)), gt(d1[h], thr.mul(c1[h])))
    });
    let need: [V; 4] = std::array::from_fn(|h| and_not(and_not(start[h], is_cand[h]), pruned[h]));
    let mut sigma1: [V; 4] = std::array::from_fn(|h| blend(is_cand[h], sc, inf));
    let mut ok1: [V; 4] = std::array::from_fn(|h| or(and(is_cand[h], okc), pruned[h]));
    // Rare: the cubics that may be the minimum too, iterated as on the per-set path, one
    // per lane and pass (each lane's lowest h left, gathered into one vector by blends;
    // at most three passes): a lane with a near-equal twin does not make the other
    // lanes' cubics step.
    let mut left = need;
    loop {
        let mut taken = zero();
        let mut sel = [zero(); 4];
        for h in 0..4 {
            sel[h] = and_not(left[h], taken);
            taken = or(taken, sel[h]);
        }
        if bits(taken) == 0 {
            break;
        }
        let (tg, cg, dg) = (gather(&sel, &t1), gather(&sel, &c1), gather(&sel, &d1));
        let mut lg = [gather(&sel, &lam0)];
        let converged = halley(&[tg], &[cg], &[dg], &mut lg, [taken]);
        let s = sigma_of(gather(&sel, &det), cg, tg, lg[0]);
        let ok = and(converged[0], gt(s, rank_atol));
        for h in 0..4 {
            sigma1[h] = blend(sel[h], s, sigma1[h]);
            ok1[h] = or(ok1[h], and(sel[h], ok));
            left[h] = and_not(left[h], sel[h]);
        }
    }

    // The single jams' aggregates (a trusted single jam is full; `ok1` implies `okj`).
    let mut worst = inf;
    let mut min_rel = inf;
    let inv_prod_j = div(splat(1.0), sqrt(sum_d2));
    for h in 0..4 {
        let n = plan.one_jam[h];
        if n != 0.0 {
            let ok = ok1[h];
            worst = min(blend(ok, sigma1[h], inf), worst);
            let rel = abs(det[h]).mul(inv_prod_j);
            min_rel = min(blend(ok, rel, inf), min_rel);
            full = full.add(and(ok, splat(n)));
            bad = or(bad, and_not(okj, ok));
        }
    }
    let rank0_full = if full_if(&vs, lim) == Verdict::Full {
        plan.rank0
    } else {
        0.0
    };
    let full = and(okj, full.add(splat(rank0_full)));
    // Exact integers below 2^53: the conversion is exact.
    let n_full = counts(full);
    for (a, n) in acc.n_full.iter_mut().zip(n_full) {
        *a += n;
    }
    add_min(&mut acc.worst_sigma_min, blend(okj, worst, inf));
    add_min(
        &mut acc.min_relative_manipulability,
        blend(okj, min_rel, inf),
    );
    let ok_j: [bool; LANES] = std::array::from_fn(|l| okj_bits >> l & 1 != 0);
    // Rare: the sets some lane hands to the SVD, in the order of the sets (as the
    // per-set kernel reports them).
    if bits(bad) != 0 {
        let ok1: [u32; 4] = ok1.map(bits);
        let (n2, x2) = (n2.map(store), x2.map(store));
        for &mask in plan.sets() {
            let free = !mask & 0xf;
            for l in (0..LANES).filter(|&l| ok_j[l]) {
                let needs = mask > 0xf
                    || match mask.count_ones() {
                        1 => ok1[mask.trailing_zeros() as usize] >> l & 1 == 0,
                        2 => {
                            let a = free.trailing_zeros() as usize;
                            let b = 15 - free.leading_zeros() as usize;
                            let t = n2[a][l] + n2[b][l];
                            !pair_well_conditioned(x2[PAIR[a][b]][l], t, sw2, atol2)
                        }
                        3 => !(n2[free.trailing_zeros() as usize][l].sqrt() > tol.rank_atol),
                        _ => false,
                    };
                if needs {
                    svd(l, mask);
                }
            }
        }
    }
    ok_j
}
