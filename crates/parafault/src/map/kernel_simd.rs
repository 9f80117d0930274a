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
//! the single failures, stops updating a pose as soon as the scalar kernel would have
//! left its loop for that pose (a per-pose mask), so the iteration counts are the
//! scalar ones too. Every lane decides the SVD switch (`svd_switch`, the healthy `J`)
//! exactly as the scalar kernel does: a lane whose `J` may be near rank loss reports
//! nothing and returns false, a set that may be ill conditioned comes back as
//! [`Outcome::NeedsSvd`] for the caller's library path.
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
    Invariants, LegState, Outcome, OTHER_PAIRS, PAIR,
};
use super::SetResult;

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
    /// other architectures).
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

/// The batch kernel: portable code over arrays of lanes, vectorised by the compiler in
/// the `#[target_feature]` function that inlines it.
#[inline(always)]
fn batch_body(
    states: &[LegState; LANES],
    v: &nalgebra::Vector3<f64>,
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    f: &mut impl FnMut(usize, Outcome),
) -> [bool; LANES] {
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
        return ok_j;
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
    let mut lam: [Lanes; 4] = std::array::from_fn(|h| lanes(|l| d1[h][l] / c1[h][l]));
    let ok1_start: [[bool; LANES]; 4] =
        std::array::from_fn(|h| std::array::from_fn(|l| lam[h][l] > sw2 * t1[h][l]));
    let mut converged = [[false; LANES]; 4];
    // A pose leaves the loop where the scalar kernel would: its lam then stays as is.
    let mut active = ok_j;
    for _ in 0..60 {
        for h in 0..4 {
            let (t, cc, dd) = (&t1[h], &c1[h], &d1[h]);
            let lh = lam[h];
            let step = lanes(|l| {
                let lv = lh[l];
                let p = ((lv - t[l]) * lv + cc[l]) * lv - dd[l];
                let dp = (3.0 * lv - 2.0 * t[l]) * lv + cc[l];
                let ddp = 6.0 * lv - 2.0 * t[l];
                2.0 * p * dp / (2.0 * dp * dp - p * ddp)
            });
            // Branch-free per-pose freeze (blends, not jumps).
            let nl = lanes(|l| lh[l] - step[l]);
            let ch = converged[h];
            lam[h] = lanes(|l| if active[l] { nl[l] } else { lh[l] });
            converged[h] = std::array::from_fn(|l| {
                if active[l] {
                    step[l].abs() <= 1e-6 * nl[l]
                } else {
                    ch[l]
                }
            });
        }
        let mut any = false;
        for l in 0..LANES {
            let done = (converged[0][l] | !ok1_start[0][l])
                & (converged[1][l] | !ok1_start[1][l])
                & (converged[2][l] | !ok1_start[2][l])
                & (converged[3][l] | !ok1_start[3][l]);
            active[l] &= !done;
            any |= active[l];
        }
        if !any {
            break;
        }
    }
    let sigma1: [Lanes; 4] = std::array::from_fn(|h| {
        lanes(|l| det[h][l].abs() / (c1[h][l] - lam[h][l] * (t1[h][l] - lam[h][l])).sqrt())
    });
    let ok1: [[bool; LANES]; 4] = std::array::from_fn(|h| {
        std::array::from_fn(|l| ok1_start[h][l] && converged[h][l] && sigma1[h][l] > tol.rank_atol)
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
    for &mask in sets {
        let jammed = mask.count_ones();
        match jammed {
            1 => {
                let h = mask.trailing_zeros() as usize;
                let rel = lanes(|l| det[h][l].abs() * inv_prod_j[l]);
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
