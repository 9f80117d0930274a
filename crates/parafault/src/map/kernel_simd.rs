//! SIMD across poses for the planar kernel of [`super::kernel`]: the failure sets of one
//! leg at [`LANES`] poses at once, structure of arrays (one `f64` lane per pose), compiled
//! for AVX2 (4 lanes of `f64` per register) inside a `#[target_feature]` function and
//! chosen at run time ([`KernelPath::detect`]); the scalar [`super::kernel::eval_sets`],
//! pose by pose, everywhere else (other CPUs, other architectures, `PARAFAULT_SIMD=off`).
//!
//! Same formulas as the scalar kernel (eq. 14-15, 22-23, 27; see [`super::kernel`]), in
//! the same order of operations per lane: Rust never contracts `a * b + c` into a fused
//! multiply-add, so enabling `fma` changes no result, and the lanes give the scalar
//! kernel's numbers bit for bit. The one place where lanes interact, the Halley loop of
//! the single failures, stops updating a cubic of a pose as soon as its own step is
//! converged, as the scalar kernel does (a per-cubic, per-pose mask), so the iteration
//! counts are the scalar ones too. Every lane decides the SVD switch (`svd_switch`, the healthy `J`)
//! exactly as the scalar kernel does: a lane whose `J` may be near rank loss reports
//! nothing and returns false, a set that may be ill conditioned comes back as
//! [`Outcome::NeedsSvd`] for the caller's library path.
//!
//! Maps take [`solve_lanes_all`] (the legs' inverse kinematics for the batch, the
//! Jacobian columns written straight in lane layout, [`LegLanes`]) and then per leg
//! [`eval_aggregates_lanes_into`] ([`eval_aggregates_batch`] of `LegState`s for other
//! callers): the same numbers reduced per pose to what a map row needs ([`LegAggregates`]: vector `min`s and counts over the sets, counted by kind
//! once per sweep in a [`SetPlan`]), a callback only for the sets that need the SVD; of
//! the four single-jam cubics per pose it iterates only the one that can be the minimum
//! (the others are pruned by a lower bound, see `avx2::aggregates`). On AVX2 it is
//! written with `std::arch` intrinsics (one `ymm` register per quantity, module
//! `avx2`); [`eval_sets_batch`] (tests, per-set output) is portable code over `[f64; 4]`
//! arrays that the compiler vectorises, and gives one [`Outcome`] per (pose, set).
//!
//! Units and frames as in [`super::kernel`]: planar twists `[vx, vy, wz]` (m/s, rad/s)
//! at P in the base frame, Jacobian columns per unit joint rate.

// `!(x > t)` on purpose: a NaN from degenerate input takes the SVD path.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::sync::OnceLock;

use crate::linalg::Tolerances;
use crate::recovery::Verdict;

use super::kernel::{
    eval_sets, full_if, invariants, j_well_conditioned, pair_full, pair_well_conditioned, verdict,
    Invariants, LegState, Outcome, PrprLeg, OTHER_PAIRS, PAIR,
};
use super::SetResult;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// The two columns left by each pair of jams, in the order of [`PAIR`].
const PAIR_COLS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// Poses per batch (4 lanes of `f64`: one AVX2 register).
pub const LANES: usize = 4;

/// Which implementation [`eval_sets_batch`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelPath {
    /// [`super::kernel::eval_sets`], one pose after the other.
    Scalar,
    /// The batch kernel compiled with AVX2 + FMA (x86-64 CPUs that have both).
    Avx2,
}

impl KernelPath {
    /// Whether this CPU can run [`KernelPath::Avx2`] (run-time detection; false on
    /// other architectures). Inlined: a load and a test of the standard library's cache
    /// of the detected features.
    #[inline]
    pub fn avx2_available() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// The path maps use: [`KernelPath::Avx2`] when the CPU has it, unless the
    /// environment variable `PARAFAULT_SIMD` is `off` (or `0`, `scalar`), which forces
    /// [`KernelPath::Scalar`]. Read once per process.
    pub fn detect() -> Self {
        static PATH: OnceLock<KernelPath> = OnceLock::new();
        *PATH.get_or_init(|| {
            let off = std::env::var("PARAFAULT_SIMD")
                .map(|v| matches!(v.trim(), "off" | "0" | "scalar"))
                .unwrap_or(false);
            if !off && Self::avx2_available() {
                KernelPath::Avx2
            } else {
                KernelPath::Scalar
            }
        })
    }
}

/// [`super::kernel::eval_sets`] for one leg at [`LANES`] poses: `states[l]` is the leg at
/// pose `l`; `f(l, outcome)` receives the outcomes of pose `l` in the order the scalar
/// kernel gives them for that pose. Returns, per pose, what the scalar kernel returns
/// (false, having reported nothing for that pose, when its `J` may be near rank loss).
/// `path` [`KernelPath::Avx2`] on a CPU without AVX2 + FMA runs the scalar path.
#[inline]
pub fn eval_sets_batch(
    path: KernelPath,
    states: &[LegState; LANES],
    v: &nalgebra::Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    f: &mut impl FnMut(usize, Outcome),
) -> [bool; LANES] {
    #[cfg(target_arch = "x86_64")]
    if path == KernelPath::Avx2 && KernelPath::avx2_available() {
        // SAFETY: `batch_avx2` only needs the CPU features of its `target_feature`
        // attribute, detected at run time on the line above.
        return unsafe { batch_avx2(states, v, sets, tol, svd_switch, f) };
    }
    let _ = path;
    std::array::from_fn(|l| eval_sets(&states[l], v, sets, tol, svd_switch, &mut |o| f(l, o)))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn batch_avx2(
    states: &[LegState; LANES],
    v: &nalgebra::Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    f: &mut impl FnMut(usize, Outcome),
) -> [bool; LANES] {
    batch_body(states, v, sets, tol, svd_switch, f)
}

type Lanes = [f64; LANES];

#[inline(always)]
fn lanes(g: impl Fn(usize) -> f64) -> Lanes {
    std::array::from_fn(g)
}

/// Everything the set loop picks from, for all lanes (computed once per leg and batch).
struct Prepared {
    /// The scalar kernel's test of `J`, per pose (false: that lane reports nothing).
    ok_j: [bool; LANES],
    /// The twist `[vx, vy, wz]`.
    v: [f64; 3],
    /// The zero limit of the verdicts (`zero_atol + zero_rtol |V|_inf`).
    lim: f64,
    /// Single jam of joint h: sigma_min (eq. 22-23) and whether it is trusted.
    sigma1: [Lanes; 4],
    ok1: [[bool; LANES]; 4],
    /// Single jam of joint h: relative manipulability `|det J_f| / prod |J|` (eq. 27).
    rel1: [Lanes; 4],
    /// Pair of columns left (order of [`PAIR`]): well conditioned, and full.
    pair_well: [[bool; LANES]; 6],
    pair_is_full: [[bool; LANES]; 6],
    /// Single column `a` left: well conditioned, and full.
    one_well: [[bool; LANES]; 4],
    one_full: [[bool; LANES]; 4],
}

/// A lane mask: all ones for true, zero for false.
#[inline(always)]
fn mask(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

/// Per lane `a` where `m` is set, else `b` (a blend, not a jump).
#[inline(always)]
fn blend(m: &[u64; LANES], a: &Lanes, b: &Lanes) -> Lanes {
    lanes(|l| f64::from_bits((a[l].to_bits() & m[l]) | (b[l].to_bits() & !m[l])))
}

/// Whether any lane of any of the masks is set (one or-reduction).
#[inline(always)]
fn any<const H: usize>(m: &[[u64; LANES]; H]) -> bool {
    m.iter().flatten().fold(0, |a, &x| a | x) != 0
}

/// The scalar kernel's Halley step for the cubic `lambda^3 - t lambda^2 + c lambda - d`
/// at `lambda = lv` (the same operations in the same order, per lane).
#[inline(always)]
fn halley_step(t: &Lanes, cc: &Lanes, dd: &Lanes, lv: &Lanes) -> Lanes {
    lanes(|l| {
        let lv = lv[l];
        let p = ((lv - t[l]) * lv + cc[l]) * lv - dd[l];
        let dp = (3.0 * lv - 2.0 * t[l]) * lv + cc[l];
        let ddp = 6.0 * lv - 2.0 * t[l];
        2.0 * p * dp / (2.0 * dp * dp - p * ddp)
    })
}

/// The scalar kernel's Halley iteration of the single-jam cubics (`H` of them per lane,
/// coefficients `t`, `c`, `d`, iterates `lam` updated in place) where `active` is set:
/// each (cubic, lane) stops at its own convergence (`|step| <= 1e-6 lambda`, at most 60
/// steps), as in [`super::kernel::eval_sets`], so that its result does not depend on
/// which other cubics or lanes are iterated with it. Returns the converged masks.
#[inline(always)]
fn halley<const H: usize>(
    t: &[Lanes; H],
    cc: &[Lanes; H],
    dd: &[Lanes; H],
    lam: &mut [Lanes; H],
    mut active: [[u64; LANES]; H],
) -> [[u64; LANES]; H] {
    let mut converged = [[0u64; LANES]; H];
    for _ in 0..60 {
        if !any(&active) {
            break;
        }
        for h in 0..H {
            let lh = lam[h];
            let step = halley_step(&t[h], &cc[h], &dd[h], &lh);
            let nl = lanes(|l| lh[l] - step[l]);
            let act = active[h];
            lam[h] = blend(&act, &nl, &lh);
            let now: [u64; LANES] =
                std::array::from_fn(|l| mask(step[l].abs() <= 1e-6 * nl[l]) & act[l]);
            converged[h] = std::array::from_fn(|l| converged[h][l] | now[l]);
            active[h] = std::array::from_fn(|l| act[l] & !now[l]);
        }
    }
    converged
}

/// `sigma_min = |det A| / sqrt(c - lambda (t - lambda))` (see [`super::kernel`]).
#[inline(always)]
fn sigma_of(det: &Lanes, cc: &Lanes, t: &Lanes, lam: &Lanes) -> Lanes {
    lanes(|l| det[l].abs() / (cc[l] - lam[l] * (t[l] - lam[l])).sqrt())
}

/// Relative margin of the pruning test of the AVX2 aggregates (`avx2::aggregates`; covers the few roundings
/// between the test and the values it bounds, each `2^-53` relative).
const PRUNE_MARGIN: f64 = 1e-9;

/// The batch kernel up to the set loop: portable code over arrays of lanes, vectorised
/// by the compiler in the `#[target_feature]` function that inlines it. `None` when no
/// lane has a well-conditioned `J`.
#[inline(always)]
fn prepare(
    states: &[LegState; LANES],
    v: &nalgebra::Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
) -> Option<Prepared> {
    let v = [v[0], v[1], v[2]];
    // c[k][r][l]: row r of column k at pose l.
    let c: [[Lanes; 3]; 4] =
        std::array::from_fn(|k| std::array::from_fn(|r| lanes(|l| states[l].cols[k][r])));
    let Invariants {
        n2,
        x,
        x2,
        det,
        sum_d2,
        tr_g,
        c2_g,
    } = invariants(&c);
    let sw2 = svd_switch * svd_switch;
    let atol2 = tol.rank_atol * tol.rank_atol;
    // The scalar kernel's test of J (see there), per pose.
    let ok_j: [bool; LANES] =
        std::array::from_fn(|l| j_well_conditioned(sum_d2[l], tr_g[l], c2_g[l], sw2, atol2));
    if !ok_j.iter().any(|&o| o) {
        return None;
    }
    let amax_v = v[0].abs().max(v[1].abs()).max(v[2].abs());
    let lim = tol.zero_atol + tol.zero_rtol * amax_v;
    let inv_prod_j = lanes(|l| 1.0 / sum_d2[l].sqrt());
    // Single failures: the scalar kernel's Halley iteration, h and poses together.
    let t1: [Lanes; 4] = std::array::from_fn(|h| lanes(|l| tr_g[l] - n2[h][l]));
    let c1: [Lanes; 4] = std::array::from_fn(|h| {
        let o = OTHER_PAIRS[h];
        lanes(|l| x2[o[0]][l] + x2[o[1]][l] + x2[o[2]][l])
    });
    let d1: [Lanes; 4] = std::array::from_fn(|h| lanes(|l| det[h][l] * det[h][l]));
    let lam0: [Lanes; 4] = std::array::from_fn(|h| lanes(|l| d1[h][l] / c1[h][l]));
    // Lane masks as u64 (all ones or zero), so that the freeze blends, the convergence
    // test and the done test are vector compares, ands and one or-reduction (`bool`
    // arrays made the compiler pack and unpack bytes lane by lane).
    let okj_m: [u64; LANES] = std::array::from_fn(|l| mask(ok_j[l]));
    let ok1_start: [[u64; LANES]; 4] = std::array::from_fn(|h| {
        std::array::from_fn(|l| mask(lam0[h][l] > sw2 * t1[h][l]) & okj_m[l])
    });
    let rank_atol = tol.rank_atol;
    // Every cubic of every lane, each to its own convergence (see `halley`).
    let mut lam = lam0;
    let converged = halley(&t1, &c1, &d1, &mut lam, ok1_start);
    let sigma1 = std::array::from_fn(|h| sigma_of(&det[h], &c1[h], &t1[h], &lam[h]));
    let ok1 = std::array::from_fn(|h| {
        std::array::from_fn(|l| {
            ok1_start[h][l] != 0 && converged[h][l] != 0 && sigma1[h][l] > rank_atol
        })
    });
    // Every pair and every single column left, for all lanes at once with constant
    // indices (vectorised), before the loop over the requested sets picks from them:
    // the scalar kernel's conditioning tests and verdicts (see there).
    // Only the sizes that `sets` holds (W1, K = 2: no single column is left).
    let (has_pairs, has_triples) = sets.iter().fold((false, false), |(p, t), m| {
        (p | (m.count_ones() == 2), t | (m.count_ones() == 3))
    });
    let mut pair_well = [[false; LANES]; 6];
    let mut pair_is_full = [[false; LANES]; 6];
    for (pi, &(a, bb)) in PAIR_COLS.iter().enumerate().filter(|_| has_pairs) {
        let n = &x[pi];
        let xx = x2[pi];
        let t = lanes(|l| n2[a][l] + n2[bb][l]);
        let nl = lanes(|l| (n[0][l] * v[0] + n[1][l] * v[1] + n[2][l] * v[2]).abs());
        pair_well[pi] = std::array::from_fn(|l| pair_well_conditioned(xx[l], t[l], sw2, atol2));
        let limx = lanes(|l| lim * xx[l]);
        pair_is_full[pi] =
            std::array::from_fn(|l| pair_full([n[0][l], n[1][l], n[2][l]], nl[l], limx[l]));
    }
    let mut one_well = [[false; LANES]; 4];
    let mut one_full = [[false; LANES]; 4];
    for a in (0..4).filter(|_| has_triples) {
        let ca = &c[a];
        one_well[a] = std::array::from_fn(|l| n2[a][l].sqrt() > tol.rank_atol);
        let k = lanes(|l| (ca[0][l] * v[0] + ca[1][l] * v[1] + ca[2][l] * v[2]) / n2[a][l]);
        let dv: [Lanes; 3] = std::array::from_fn(|r| lanes(|l| v[r] - ca[r][l] * k[l]));
        one_full[a] =
            std::array::from_fn(|l| full_if(&[dv[0][l], dv[1][l], dv[2][l]], lim) == Verdict::Full);
    }
    let rel1: [Lanes; 4] = std::array::from_fn(|h| lanes(|l| det[h][l].abs() * inv_prod_j[l]));
    Some(Prepared {
        ok_j,
        v,
        lim,
        sigma1,
        ok1,
        rel1,
        pair_well,
        pair_is_full,
        one_well,
        one_full,
    })
}

/// The batch kernel with one outcome per (pose, set) through `f`.
#[inline(always)]
fn batch_body(
    states: &[LegState; LANES],
    v: &nalgebra::Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    f: &mut impl FnMut(usize, Outcome),
) -> [bool; LANES] {
    let Some(Prepared {
        ok_j,
        v,
        lim,
        sigma1,
        ok1,
        rel1,
        pair_well,
        pair_is_full,
        one_well,
        one_full,
        ..
    }) = prepare(states, v, sets, tol, svd_switch)
    else {
        return [false; LANES];
    };
    for &mask in sets {
        let jammed = mask.count_ones();
        match jammed {
            1 => {
                let h = mask.trailing_zeros() as usize;
                let rel = rel1[h];
                for l in 0..LANES {
                    if !ok_j[l] {
                        continue;
                    }
                    f(
                        l,
                        if ok1[h][l] {
                            Outcome::Done(SetResult {
                                leg: 0,
                                joints: mask,
                                rank: 3,
                                sigma_min: sigma1[h][l],
                                relative_manipulability: rel[l],
                                verdict: Verdict::Full,
                            })
                        } else {
                            Outcome::NeedsSvd(mask)
                        },
                    );
                }
            }
            2 => {
                let a = (!mask & 0xf).trailing_zeros() as usize;
                let bb = 3 - ((!mask & 0xf) << 12).leading_zeros() as usize;
                let pi = PAIR[a][bb];
                for l in 0..LANES {
                    if !ok_j[l] {
                        continue;
                    }
                    f(
                        l,
                        if pair_well[pi][l] {
                            Outcome::Done(SetResult {
                                leg: 0,
                                joints: mask,
                                rank: 2,
                                sigma_min: 0.0,
                                relative_manipulability: 0.0,
                                verdict: verdict(pair_is_full[pi][l]),
                            })
                        } else {
                            Outcome::NeedsSvd(mask)
                        },
                    );
                }
            }
            3 => {
                let a = (!mask & 0xf).trailing_zeros() as usize;
                for l in 0..LANES {
                    if !ok_j[l] {
                        continue;
                    }
                    f(
                        l,
                        if one_well[a][l] {
                            Outcome::Done(SetResult {
                                leg: 0,
                                joints: mask,
                                rank: 1,
                                sigma_min: 0.0,
                                relative_manipulability: 0.0,
                                verdict: verdict(one_full[a][l]),
                            })
                        } else {
                            Outcome::NeedsSvd(mask)
                        },
                    );
                }
            }
            _ => {
                for (l, _) in ok_j.iter().enumerate().filter(|(_, &o)| o) {
                    f(
                        l,
                        Outcome::Done(SetResult {
                            leg: 0,
                            joints: mask,
                            rank: 0,
                            sigma_min: 0.0,
                            relative_manipulability: 0.0,
                            verdict: full_if(&v, lim),
                        }),
                    );
                }
            }
        }
    }
    ok_j
}

/// The Jacobian columns of one leg at [`LANES`] poses in lane layout (structure of
/// arrays): `c[k][r][l]` is row `r` (`[vx, vy, wz]`, base frame at P) of the column of
/// joint `k` (eq. 23, per unit joint rate) at pose `l`, the layout the AVX2 kernel
/// computes in (one register per entry). [`solve_lanes`] writes it straight from the
/// inverse kinematics; [`LegLanes::from_states`] transposes [`LegState`]s into it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct LegLanes {
    pub(super) c: [[Lanes; 3]; 4],
}

impl LegLanes {
    /// Every entry zero.
    pub const ZERO: LegLanes = LegLanes {
        c: [[[0.0; LANES]; 3]; 4],
    };

    /// The columns of `states[l]` in lane `l`.
    pub fn from_states(states: &[LegState; LANES]) -> Self {
        LegLanes {
            c: std::array::from_fn(|k| std::array::from_fn(|r| lanes(|l| states[l].cols[k][r]))),
        }
    }

    /// The leg state of lane `l` (`l < LANES`; lane 0 past it).
    pub fn state(&self, l: usize) -> LegState {
        let l = if l < LANES { l } else { 0 };
        LegState::from_columns(std::array::from_fn(|k| {
            std::array::from_fn(|r| self.c[k][r][l])
        }))
    }
}

/// [`PrprLeg::solve`] at the [`LANES`] platform positions `(px[l], py[l])` (m, base
/// frame; the leg's grid orientation): the Jacobian columns written into `out` in lane
/// layout, and as the result the bits of the lanes where the leg reaches the pose (bit
/// `l` for lane `l`; `solve` gives `Some` exactly there). Reached lanes hold `solve`'s
/// columns bit for bit; the other lanes hold unspecified values.
///
/// On [`KernelPath::Avx2`] (when the CPU has it) the closed form of `solve` in vector
/// registers: the same operations in the same order, with the correctly rounded vector
/// square root and division (so the same bits), the range checks as a lane mask. A leg
/// with revolute joint ranges (their test needs the angles: `atan2`), and every leg on
/// [`KernelPath::Scalar`], takes `solve` lane by lane.
#[inline]
pub fn solve_lanes(
    path: KernelPath,
    leg: &PrprLeg,
    px: &[f64; LANES],
    py: &[f64; LANES],
    out: &mut LegLanes,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if path == KernelPath::Avx2
        && leg.alpha_range.is_none()
        && leg.beta_range.is_none()
        && KernelPath::avx2_available()
    {
        // SAFETY: `avx2::solve` only needs the CPU features of its `target_feature`
        // attribute, detected at run time on the line above.
        return unsafe { avx2::solve(leg, px, py, out) };
    }
    let _ = path;
    let mut reached = 0;
    for l in 0..LANES {
        if let Some(s) = leg.solve(px[l], py[l]) {
            reached |= 1 << l;
            for (k, col) in s.cols.iter().enumerate() {
                for (r, &x) in col.iter().enumerate() {
                    out.c[k][r][l] = x;
                }
            }
        }
    }
    reached
}

/// [`solve_lanes`] of every leg of `legs` into `out` (`out[i]` for `legs[i]`, at most
/// `out.len()` legs) at the same [`LANES`] poses, with one dispatch for all of them:
/// true when every leg reaches every pose (else the contents of `out` are unspecified,
/// and the legs after the first that misses a pose are not solved).
#[inline(always)]
pub fn solve_lanes_all(
    path: KernelPath,
    legs: &[&PrprLeg],
    px: &[f64; LANES],
    py: &[f64; LANES],
    out: &mut [LegLanes],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if path == KernelPath::Avx2 && KernelPath::avx2_available() {
        // SAFETY: `avx2::solve_all` only needs the CPU features of its `target_feature`
        // attribute, detected at run time on the line above.
        return unsafe { avx2::solve_all(legs, px, py, out) };
    }
    legs.iter()
        .zip(out)
        .all(|(k, o)| solve_lanes(path, k, px, py, o) == ALL_LANES)
}

/// The bits of every lane (what [`solve_lanes`] returns when all poses are reached).
pub const ALL_LANES: u32 = (1 << LANES) - 1;

/// What a map row takes from the failure sets of one leg, per pose of a batch
/// ([`eval_aggregates_batch`]): the [`super::PoseResult`] fields over the sets the kernel
/// computed in closed form. The sets handed to the SVD (through the callback) are not in
/// these figures; the caller adds them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegAggregates {
    /// Per pose: what [`eval_sets_batch`] returns (false: that pose's `J` may be near rank
    /// loss; nothing below counts for it and no set of it was handed on).
    pub ok_j: [bool; LANES],
    /// Per pose: the smallest `sigma_min` (eq. 22-23) of the single jams computed here
    /// (`+inf` when none).
    pub worst_sigma_min: Lanes,
    /// Per pose: the smallest relative manipulability (eq. 27) of the single jams computed
    /// here (`+inf` when none).
    pub min_relative_manipulability: Lanes,
    /// Per pose: how many of the sets computed here are fully recovered. A single jam
    /// computed here always is (rank 3: `J_f` spans the task space), so the map row's
    /// "every single failure full" depends only on the sets handed to the SVD.
    pub n_full: [u32; LANES],
}

impl LegAggregates {
    /// No pose counted: every `J` untrusted, `+inf` minima, no set full (the value before
    /// any set is added, and the kernel's answer when no lane's `J` is trusted).
    pub(super) const NONE: LegAggregates = LegAggregates {
        ok_j: [false; LANES],
        worst_sigma_min: [f64::INFINITY; LANES],
        min_relative_manipulability: [f64::INFINITY; LANES],
        n_full: [0; LANES],
    };
}

/// [`eval_sets_batch`] reduced to per-pose aggregates: the same sets, the same tests and
/// numbers (`plan` holds the sets), but instead of one [`Outcome`] per (pose, set), vector `min`s and mask counts
/// per pose ([`LegAggregates`]); `svd(l, mask)` is called only for the sets of pose `l`
/// that need the SVD path, in the order of `sets` (what `eval_sets_batch` reports as
/// [`Outcome::NeedsSvd`]). Masks of joints past the fourth go to `svd` too. The aggregates
/// equal those of the outcomes of [`eval_sets_batch`] bit for bit (`min` and counts do not
/// depend on the order). [`eval_aggregates_lanes`] of the states in lane layout.
#[inline]
pub fn eval_aggregates_batch(
    path: KernelPath,
    states: &[LegState; LANES],
    v: &nalgebra::Vector3<f64>,
    plan: &SetPlan,
    tol: &Tolerances,
    svd_switch: f64,
    svd: &mut impl FnMut(usize, u16),
) -> LegAggregates {
    let cols = LegLanes::from_states(states);
    eval_aggregates_lanes(path, &cols, v, plan, tol, svd_switch, svd)
}

/// [`eval_aggregates_batch`] of the leg columns in lane layout (as [`solve_lanes`]
/// writes them): lane `l` is pose `l`.
#[inline]
pub fn eval_aggregates_lanes(
    path: KernelPath,
    cols: &LegLanes,
    v: &nalgebra::Vector3<f64>,
    plan: &SetPlan,
    tol: &Tolerances,
    svd_switch: f64,
    svd: &mut impl FnMut(usize, u16),
) -> LegAggregates {
    let mut a = LegAggregates::NONE;
    a.ok_j = eval_aggregates_lanes_into(path, cols, v, plan, tol, svd_switch, &mut a, svd);
    a
}

/// [`eval_aggregates_lanes`] added into `acc` (the legs of a pose reduced in registers,
/// as [`super::SetTally`] adds a leg's sets): per lane `l` where the leg's `J` is
/// trusted, `acc.n_full[l]` grows by the leg's count and `acc.worst_sigma_min[l]`,
/// `acc.min_relative_manipulability[l]` become `f64::min(acc, leg's)`, bit for bit (a
/// lane whose `J` is not trusted adds 0 and `+inf`). Returns the leg's `ok_j`
/// (`acc.ok_j` is left as it was).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn eval_aggregates_lanes_into(
    path: KernelPath,
    cols: &LegLanes,
    v: &nalgebra::Vector3<f64>,
    plan: &SetPlan,
    tol: &Tolerances,
    svd_switch: f64,
    acc: &mut LegAggregates,
    svd: &mut impl FnMut(usize, u16),
) -> [bool; LANES] {
    #[cfg(target_arch = "x86_64")]
    if path == KernelPath::Avx2 && KernelPath::avx2_available() {
        // SAFETY: `avx2::aggregates` only needs the CPU features of its `target_feature`
        // attribute, detected at run time on the line above.
        return unsafe { avx2::aggregates(cols, v, plan, tol, svd_switch, acc, svd) };
    }
    let _ = path;
    let mut ok_j = [false; LANES];
    for (l, ok) in ok_j.iter_mut().enumerate() {
        let state = cols.state(l);
        let (mut worst, mut min_rel, mut n_full) = (f64::INFINITY, f64::INFINITY, 0u32);
        *ok = eval_sets(&state, v, plan.sets(), tol, svd_switch, &mut |o| match o {
            Outcome::Done(r) => {
                n_full += u32::from(r.verdict == Verdict::Full);
                if r.joints.is_power_of_two() {
                    worst = worst.min(r.sigma_min);
                    min_rel = min_rel.min(r.relative_manipulability);
                }
            }
            Outcome::NeedsSvd(mask) => svd(l, mask),
        });
        acc.n_full[l] += n_full;
        acc.worst_sigma_min[l] = acc.worst_sigma_min[l].min(worst);
        acc.min_relative_manipulability[l] = acc.min_relative_manipulability[l].min(min_rel);
    }
    ok_j
}

/// The failure sets of one leg (bit masks of jammed joints, the same at every pose) and
/// how often each kind occurs, counted once per sweep for [`eval_aggregates_batch`]:
/// single jam of joint h, pair of columns left (order 01, 02, 03, 12, 13, 23), single column left,
/// all four jammed (or none); `other`: masks past the fourth joint (the SVD path's).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SetPlan {
    sets: Vec<u16>,
    // Counts as f64 (exact integers), the form the AVX2 kernel adds them in.
    one_jam: [f64; 4],
    pair_left: [f64; 6],
    one_left: [f64; 4],
    rank0: f64,
    other: bool,
}

impl SetPlan {
    /// The plan of `sets` (e.g. [`super::failure_sets`]`(4, k)`).
    pub fn new(sets: &[u16]) -> Self {
        let mut c = SetPlan {
            sets: sets.to_vec(),
            ..SetPlan::default()
        };
        for &mask in sets {
            if mask > 0xf {
                c.other = true;
                continue;
            }
            let free = !mask & 0xf;
            match mask.count_ones() {
                1 => c.one_jam[mask.trailing_zeros() as usize] += 1.0,
                2 => {
                    let a = free.trailing_zeros() as usize;
                    let b = 15 - free.leading_zeros() as usize;
                    c.pair_left[PAIR[a][b]] += 1.0;
                }
                3 => c.one_left[free.trailing_zeros() as usize] += 1.0,
                _ => c.rank0 += 1.0,
            }
        }
        c
    }

    /// The sets, in the order given.
    pub fn sets(&self) -> &[u16] {
        &self.sets
    }
}
