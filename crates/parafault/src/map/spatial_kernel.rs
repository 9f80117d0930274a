//! The fast fixed-size path of workspace maps for spatial legs (`M = 6`) of 6 or 7
//! joints (every U-P-S and P-U-P-S leg, and any other leg of 6 or 7 joints): the failure
//! sets of a leg share one factorization of its Jacobian per pose, then each set is a
//! small projection (sec. 3.1-3.2, eq. 7, 14-15).
//!
//! Per leg and pose, for the `6 x l` leg Jacobian `J` (eq. 3) with columns `c_k`:
//! - `J^T = Q R` by classical Gram-Schmidt with re-orthogonalisation (`Q` is `l x 6` with
//!   orthonormal columns, `R` upper triangular), so that `P = J^+ = Q R^-T` (eq. 10, rows
//!   `p_k`) with the accuracy of a QR factorization (no Gram matrix is formed), and for
//!   `l = 7` the unit null vector `z` of `J` (`J z = 0`, orthogonal to the columns of `Q`);
//! - `J` is well conditioned when `|J|_F^2 |P|_F^2 < 1 / s^2` (`sigma_1 <= |J|_F`,
//!   `sigma_6 >= 1 / |P|_F`), `s = max(svd_switch, rank_rtol)`; otherwise the whole leg
//!   goes to the Jacobi SVD of the library path ([`crate::singularity::failure_measures`]).
//!
//! Per failure set `F` of `h` jammed joints (velocities zero, eq. 27), `A = J_f` the
//! `n = l - h` healthy columns:
//! - `l = 6`: `J` is square and invertible, and `range(A)` is the orthogonal complement of
//!   the rows `F` of `J^-1 = P`: for `y = A x`, `p_j . y = x_j = 0` for `j` in `F`. So
//!   `V_perp = (I - A A^#) V` (eq. 14-15) is the projection of `V` on `span {p_j, j in F}`:
//!   for pairs and triples from the normal equations on the Gram matrix `P P^T` (formed
//!   once per leg) by a 2 x 2 / 3 x 3 `L D L^T`, where its Hadamard ratio is at least
//!   [`GRAM_MIN_RATIO`], otherwise (and for more vectors) by Gram-Schmidt twice;
//!   `rank A = n` because `sigma_n(A) >= sigma_6(J)`, and
//!   `sigma_min = 0` and the relative manipulability is 0 (fewer than 6 columns);
//! - `l = 7`: with a pivot `k` in `F` (`z_k != 0`), the square `B_k = J` without column
//!   `k` has `B_k^-1` with rows `p_j - (z_j / z_k) p_k` (`j != k`; from `x = P y + t z`
//!   with `x_k = 0`), so `|B_k^-1|_F^2 = |P|_F^2 + |p_k|^2 / z_k^2` (using `P^T z = 0`),
//!   and `A` is `B_k` with the columns `F \ {k}` removed: `V_perp` is the projection on
//!   those rows of `B_k^-1`, the pivot being the `k` in `F` with the smallest
//!   `|B_k^-1|_F`; `sigma_n(A) >= sigma_6(B_k) >= 1 / |B_k^-1|_F`;
//! - `l = 7`, one jammed joint `k` (`A = B_k`, square): the relative manipulability
//!   `|det B_k| / sqrt(det J J^T) = |z_k|` (Cauchy-Binet: `(det B_k)_k` is a null vector of
//!   `J`), `V_perp = 0` (rank 6), and `sigma_min = sigma_6(B_k) = 1 / sqrt(lambda_max)`
//!   of `B_k^-1 B_k^-T`, whose eigenvalues are those of `(P - z w^T)^T (P - z w^T) =
//!   H + w w^T` (`w = p_k / z_k`, `H = P^T P = R^-1 R^-T`): one eigendecomposition
//!   `H = U diag(d) U^T` per leg (Householder tridiagonalisation and implicit QL), then per
//!   set the largest root of the secular equation
//!   `1 = sum_i u_i^2 / (lambda - d_i)`, `u = U^T w`, by Newton steps from a lower bound
//!   (monotone: the function is increasing and concave right of `max d`). The largest
//!   eigenvalue is computed to a relative accuracy of rounding, so `sigma_min` is too.
//!
//! Exactness rule (that of [`super::kernel`]): a set whose healthy columns may have
//! `sigma_min < s sigma_1` (bounded as above, or for single jams of 7-joint legs with the
//! computed `sigma_6`) goes to the SVD of [`crate::linalg`] through the library path; so do
//! sets where an iteration does not converge. Everywhere else rank, `sigma_min`, relative
//! manipulability and verdict equal the SVD path's (tests in `tests/spatial_map.rs`).

// `!(x > t)` on purpose: a NaN from degenerate input takes the SVD path.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![allow(clippy::needless_range_loop)] // index loops over fixed-size matrices read best

use crate::linalg::Tolerances;
use crate::recovery::Verdict;

use super::kernel::Outcome;
use super::{SetResult, SetTally};

/// Largest number of joints of a leg on this path.
pub const MAX_JOINTS: usize = 7;
/// Smallest number of joints of a leg on this path.
pub const MIN_JOINTS: usize = 6;

/// Jacobian columns of one leg at one pose: `cols[k]` is the screw of joint `k` (eq. 3,
/// `[v; w]` at P in the base frame, m/s and rad/s per unit joint rate); `l` of them used.
/// The default has no column (`l` 0, every entry 0), to be filled in place.
#[derive(Clone, Copy, Debug, Default)]
pub struct SpatialJacobian {
    /// Columns, `cols[k][r]` = row `r` of column `k`.
    pub cols: [[f64; 6]; MAX_JOINTS],
    /// Number of joints (6 or 7).
    pub l: usize,
}

impl SpatialJacobian {
    /// The columns of a `6 x l` matrix given by entry (`None` when `l` is not 6 or 7).
    pub fn from_fn(l: usize, entry: impl Fn(usize, usize) -> f64) -> Option<Self> {
        if !(MIN_JOINTS..=MAX_JOINTS).contains(&l) {
            return None;
        }
        let mut cols = [[0.0; 6]; MAX_JOINTS];
        for (k, c) in cols.iter_mut().enumerate().take(l) {
            for (r, x) in c.iter_mut().enumerate() {
                *x = entry(r, k);
            }
        }
        Some(SpatialJacobian { cols, l })
    }

    /// The same `M x l` leg Jacobian as a library matrix (eq. 3; rows past 6 zero), for
    /// the general path of the sets this kernel hands on.
    pub fn to_leg_jacobian<const M: usize>(&self) -> crate::leg::LegJacobian<M> {
        crate::leg::LegJacobian::<M>::from_fn(self.l, |r, c| {
            self.cols[c].get(r).copied().unwrap_or(0.0)
        })
    }
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 6 x 6 matrix.
type Eigen6 = ([f64; 6], [[f64; 6]; 6]);

#[inline(always)]
fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    // Two partial sums (even and odd entries): independent chains that the compiler
    // keeps in the two lanes of one SSE2 register.
    let (mut s0, mut s1) = (0.0, 0.0);
    let mut i = 0;
    while i + 1 < N {
        s0 += a[i] * b[i];
        s1 += a[i + 1] * b[i + 1];
        i += 2;
    }
    if i < N {
        s0 += a[i] * b[i];
    }
    s0 + s1
}

/// Number of jammed joints of a set of a leg of at most 7 joints (`count_ones` is a
/// dozen instructions on the x86-64 baseline, which has no `popcnt`).
const SET_SIZE: [u8; 128] = {
    let mut t = [0u8; 128];
    let mut m = 0;
    while m < 128 {
        t[m] = (m as u32).count_ones() as u8;
        m += 1;
    }
    t
};

/// Orthonormalises `v[..n]` in place (classical Gram-Schmidt, twice); false when a vector
/// is (numerically) dependent on the ones before it.
#[inline]
fn orthonormalise(v: &mut [[f64; 6]; 6], n: usize) -> bool {
    for i in 0..n {
        let before = dot(&v[i], &v[i]).sqrt();
        for _ in 0..2 {
            for m in 0..i {
                let c = dot(&v[m], &v[i]);
                for r in 0..6 {
                    v[i][r] -= c * v[m][r];
                }
            }
        }
        let nn = dot(&v[i], &v[i]).sqrt();
        if !(nn > 1e-8 * before) {
            return false;
        }
        for r in 0..6 {
            v[i][r] /= nn;
        }
    }
    true
}

/// Smallest `det(G) / (G_00 G_11 G_22)` (Hadamard ratio, in (0, 1]) of the Gram matrix
/// `G` of 2 or 3 basis vectors for which the closed form solves the normal equations:
/// then `lambda_min(N) >= det(N) / lambda_max(N)^2 >= GRAM_MIN_RATIO / 9` for the Gram
/// matrix `N` of the normalised vectors, `cond(N) <= 27 / GRAM_MIN_RATIO = 2.7e4`, and the
/// projection is accurate to ~`cond(N) eps |V| = 6e-12 |V|`, far below the verdict
/// tolerance (`zero_rtol = 1e-9`). Below it (two vectors within 1.8 deg, say), the
/// re-orthogonalised Gram-Schmidt path takes over.
pub const GRAM_MIN_RATIO: f64 = 1e-3;

/// The coefficients `c` of `V_perp = sum_a c_a b_a`, the projection of `v` on the span of
/// `N` = 2 or 3 vectors `b_a`, from the normal equations `G c = r` (`G_ac = b_a . b_c`,
/// upper triangle used; `r_a = b_a . v`) by `L D L^T`; `None` when
/// `det G < GRAM_MIN_RATIO prod G_aa` (or a pivot is not positive).
#[inline(always)]
fn gram_solve<const N: usize>(g: &[[f64; N]; N], r: &[f64; N]) -> Option<[f64; N]> {
    let d0 = g[0][0];
    let l10 = g[0][1] / d0;
    let d1 = g[1][1] - l10 * g[0][1];
    let mut c = [0.0f64; N];
    if N == 2 {
        if !(d0 > 0.0 && d1 > 0.0 && d0 * d1 >= GRAM_MIN_RATIO * g[0][0] * g[1][1]) {
            return None;
        }
        let y1 = r[1] - l10 * r[0];
        c[1] = y1 / d1;
        c[0] = r[0] / d0 - l10 * c[1];
    } else {
        let l20 = g[0][2] / d0;
        let e12 = g[1][2] - l20 * g[0][1];
        let l21 = e12 / d1;
        let d2 = g[2][2] - l20 * g[0][2] - l21 * e12;
        if !(d0 > 0.0
            && d1 > 0.0
            && d2 > 0.0
            && d0 * d1 * d2 >= GRAM_MIN_RATIO * g[0][0] * g[1][1] * g[2][2])
        {
            return None;
        }
        let y1 = r[1] - l10 * r[0];
        let y2 = r[2] - l20 * r[0] - l21 * y1;
        c[2] = y2 / d2;
        c[1] = y1 / d1 - l21 * c[2];
        c[0] = r[0] / d0 - l10 * c[1] - l20 * c[2];
    }
    c.iter().all(|x| x.is_finite()).then_some(c)
}

/// [`gram_solve`] for the vectors `b[..n]` (`n` = 2 or 3): `V_perp` into `dv`; false,
/// with `dv` unspecified, when the Gram matrix is ill conditioned (or `n` is not 2 or 3).
fn gram_projection(b: &[[f64; 6]; 6], n: usize, v: &[f64; 6], dv: &mut [f64; 6]) -> bool {
    match n {
        2 => {
            let g = [
                [dot(&b[0], &b[0]), dot(&b[0], &b[1])],
                [0.0, dot(&b[1], &b[1])],
            ];
            let Some(c) = gram_solve::<2>(&g, &[dot(&b[0], v), dot(&b[1], v)]) else {
                return false;
            };
            for i in 0..6 {
                dv[i] = c[0] * b[0][i] + c[1] * b[1][i];
            }
            true
        }
        3 => {
            let g = [
                [dot(&b[0], &b[0]), dot(&b[0], &b[1]), dot(&b[0], &b[2])],
                [0.0, dot(&b[1], &b[1]), dot(&b[1], &b[2])],
                [0.0, 0.0, dot(&b[2], &b[2])],
            ];
            let r = [dot(&b[0], v), dot(&b[1], v), dot(&b[2], v)];
            let Some(c) = gram_solve::<3>(&g, &r) else {
                return false;
            };
            for i in 0..6 {
                dv[i] = c[0] * b[0][i] + c[1] * b[1][i] + c[2] * b[2][i];
            }
            true
        }
        _ => false,
    }
}

/// Eigendecomposition of a symmetric 6 x 6 matrix: Householder reduction to tridiagonal
/// form, then implicit QL with Wilkinson shifts (Golub & Van Loan 8.3; EISPACK tred2 /
/// tql2): returns the eigenvalues and the eigenvectors as columns (`u[k][i]` = entry k of
/// vector i), `None` when an eigenvalue takes more than 30 iterations. Backward stable
/// like the cyclic Jacobi method it replaced ([`sym_eigen_jacobi`], kept as the tests'
/// reference), with about a fifth of its operations on the 6 x 6 matrices here.
fn sym_eigen(mut a: [[f64; 6]; 6]) -> Option<([f64; 6], [[f64; 6]; 6])> {
    const N: usize = 6;
    let mut d = [0.0f64; N];
    let mut e = [0.0f64; N];
    // Householder: on exit `a` holds the accumulated orthogonal transformation.
    for i in (1..N).rev() {
        let l = i - 1;
        let mut h = 0.0;
        if l > 0 {
            let scale: f64 = (0..=l).map(|k| a[i][k].abs()).sum();
            if scale == 0.0 {
                e[i] = a[i][l];
            } else {
                for k in 0..=l {
                    a[i][k] /= scale;
                    h += a[i][k] * a[i][k];
                }
                let f = a[i][l];
                let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
                e[i] = scale * g;
                h -= f * g;
                a[i][l] = f - g;
                let mut f = 0.0;
                for j in 0..=l {
                    a[j][i] = a[i][j] / h;
                    let mut g = 0.0;
                    for k in 0..=j {
                        g += a[j][k] * a[i][k];
                    }
                    for k in j + 1..=l {
                        g += a[k][j] * a[i][k];
                    }
                    e[j] = g / h;
                    f += e[j] * a[i][j];
                }
                let hh = f / (h + h);
                for j in 0..=l {
                    let f = a[i][j];
                    let g = e[j] - hh * f;
                    e[j] = g;
                    for k in 0..=j {
                        a[j][k] -= f * e[k] + g * a[i][k];
                    }
                }
            }
        } else {
            e[i] = a[i][l];
        }
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    for i in 0..N {
        if d[i] != 0.0 {
            for j in 0..i {
                let mut g = 0.0;
                for k in 0..i {
                    g += a[i][k] * a[k][j];
                }
                for k in 0..i {
                    a[k][j] -= g * a[k][i];
                }
            }
        }
        d[i] = a[i][i];
        a[i][i] = 1.0;
        for j in 0..i {
            a[j][i] = 0.0;
            a[i][j] = 0.0;
        }
    }
    // Implicit QL on the tridiagonal (d, e), rotations accumulated into `a`.
    for i in 1..N {
        e[i - 1] = e[i];
    }
    e[N - 1] = 0.0;
    for l in 0..N {
        let mut iter = 0;
        loop {
            let mut m = l;
            while m < N - 1 {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            iter += 1;
            if iter > 30 {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            // sqrt rather than hypot (a libm call): the entries here are far from
            // overflow (H has condition below 1e12 on this path).
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
            let mut underflow = false;
            let mut i = m;
            while i > l {
                i -= 1;
                let f = s * e[i];
                let b = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                for row in a.iter_mut() {
                    let f = row[i + 1];
                    row[i + 1] = s * row[i] + c * f;
                    row[i] = c * row[i] - s * f;
                }
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    if d.iter().chain(a.iter().flatten()).all(|x| x.is_finite()) {
        Some((d, a))
    } else {
        None
    }
}

/// Eigendecomposition of a symmetric 6 x 6 matrix by cyclic Jacobi rotations (the
/// method [`sym_eigen`] replaced; the tests' reference): returns the eigenvalues and the
/// eigenvectors as columns, `None` when 30 sweeps do not converge.
#[cfg(test)]
fn sym_eigen_jacobi(mut a: [[f64; 6]; 6]) -> Option<([f64; 6], [[f64; 6]; 6])> {
    let mut u = [[0.0; 6]; 6];
    for (i, row) in u.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..30 {
        let mut rotated = false;
        for p in 0..6 {
            for q in p + 1..6 {
                let apq = a[p][q];
                if !(apq.abs() > f64::EPSILON * (a[p][p] * a[q][q]).abs().sqrt()) {
                    continue;
                }
                rotated = true;
                let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..6 {
                    let (x, y) = (a[k][p], a[k][q]);
                    a[k][p] = c * x - s * y;
                    a[k][q] = s * x + c * y;
                }
                for k in 0..6 {
                    let (x, y) = (a[p][k], a[q][k]);
                    a[p][k] = c * x - s * y;
                    a[q][k] = s * x + c * y;
                }
                for row in u.iter_mut() {
                    let (x, y) = (row[p], row[q]);
                    row[p] = c * x - s * y;
                    row[q] = s * x + c * y;
                }
            }
        }
        if !rotated {
            let d = [a[0][0], a[1][1], a[2][2], a[3][3], a[4][4], a[5][5]];
            return Some((d, u));
        }
    }
    None
}

/// Largest eigenvalue of `diag(d) + u u^T`: the largest root of `1 = sum u_i^2 /
/// (lambda - d_i)`, by Newton steps from below (`None` if they do not converge).
fn secular_max(d: &[f64; 6], u: &[f64; 6]) -> Option<f64> {
    let u2: [f64; 6] = std::array::from_fn(|i| u[i] * u[i]);
    let nu2: f64 = u2.iter().sum();
    let mut imax = 0;
    for i in 1..6 {
        if d[i] > d[imax] {
            imax = i;
        }
    }
    let dmax = d[imax];
    if !(nu2 > 0.0) {
        return Some(dmax);
    }
    // Two Rayleigh quotients (of e_imax and of u) are lower bounds of the root.
    let rq_u = (0..6).map(|i| d[i] * u2[i]).sum::<f64>() / nu2 + nu2;
    let mut lam = (dmax + u2[imax]).max(rq_u);
    if !(lam > dmax) && (0..6).any(|i| u2[i] != 0.0 && d[i] == dmax) {
        // u_i^2 (d_i = dmax) below half an ulp of dmax and the Rayleigh quotient not above
        // dmax: the root is above dmax (f -> -inf there), so the next float is at most
        // one ulp right of it (then returned). (The loop below would stop at g = 0.)
        lam = dmax.next_up();
    }
    let upper = dmax + nu2;
    for _ in 0..100 {
        let mut f = 1.0;
        let mut df = 0.0;
        for i in 0..6 {
            let g = lam - d[i];
            if u2[i] == 0.0 {
                continue;
            }
            if !(g > 0.0) {
                return None;
            }
            // One division per term (the Newton step needs u_i^2 / g and u_i^2 / g^2).
            let ig = 1.0 / g;
            let r = u2[i] * ig;
            f -= r;
            df += r * ig;
        }
        if !(f < 0.0) {
            // At (or, by rounding, right of) the root: f is increasing.
            return Some(lam);
        }
        let step = -f / df;
        lam += step;
        if !(lam <= upper * (1.0 + 1e-12)) {
            return None;
        }
        if step <= 4.0 * f64::EPSILON * lam {
            return Some(lam);
        }
    }
    None
}

/// `H = X X^T` for an upper triangular `X` (`H = P^T P` for `X = R^-1`).
#[inline(always)]
fn h_matrix(x: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
    let mut hm = [[0.0f64; 6]; 6];
    for a in 0..6 {
        for b in a..6 {
            let mut s = 0.0;
            for m in b..6 {
                s += x[a][m] * x[b][m];
            }
            hm[a][b] = s;
            hm[b][a] = s;
        }
    }
    hm
}

/// The factorization of one leg's Jacobian at one pose that its failure sets share (see
/// the module docs): `P = J^+` from `J^T = Q R`, the bounds, and for `l = 7` the null
/// vector and `|B_k^-1|_F^2`.
#[derive(Default)]
struct Factor {
    /// Number of joints (6 or 7).
    l: usize,
    /// `max(svd_switch, rank_rtol)^2`.
    sw2: f64,
    /// `rank_atol^2`.
    atol2: f64,
    /// `|J|_F^2`.
    jf2: f64,
    /// `X = R^-1` (upper triangular; `H = P^T P = X X^T`).
    x: [[f64; 6]; 6],
    /// Rows `p_k` of `P = J^+ = Q R^-T` (`k < l`).
    p: [[f64; 6]; MAX_JOINTS],
    /// `|p_k|^2`.
    pk2: [f64; MAX_JOINTS],
    /// `l = 6`: `P V` (entries `p_k . V`).
    pv: [f64; 6],
    /// `l = 7`: the unit null vector of `J`.
    z: [f64; 8],
    /// `l = 7`: `|B_k^-1|_F^2 = |P|_F^2 + |p_k|^2 / z_k^2`.
    inv2: [f64; MAX_JOINTS],
    /// An entry of `V_perp` at most this (in absolute value) is zero (the verdict's
    /// tolerance, `zero_atol + zero_rtol |V|_inf`).
    lim: f64,
}

/// What the sets of a leg compute once, on the first set that needs it.
#[derive(Default)]
struct Lazy {
    /// `l = 7`: `H = P^T P` where the bounds of [`LegFactor`] computed it.
    h: Option<[[f64; 6]; 6]>,
    /// `l = 7`, single jams: the eigendecomposition of `H = P^T P`.
    eig: Option<Option<Eigen6>>,
    /// `l = 6`, pairs and triples: the Gram matrix `P P^T` of the rows of `J^-1`.
    gp: Option<[[f64; 6]; 6]>,
}

/// The [`Factor`] of the leg with Jacobian `jac` for the twist `v`; `None` when `J`
/// itself may be near rank loss (or `l` is not 6 or 7).
#[inline(always)]
fn factor(
    jac: &SpatialJacobian,
    v: &[f64; 6],
    tol: &Tolerances,
    svd_switch: f64,
) -> Option<Factor> {
    let mut f = Factor::default();
    factor_into(jac, v, tol, svd_switch, &mut f).then_some(f)
}

/// [`factor`] written into `out` (no copy of it on the way); false, with `out`
/// unspecified, where [`factor`] is `None`.
#[inline(always)]
fn factor_into(
    jac: &SpatialJacobian,
    v: &[f64; 6],
    tol: &Tolerances,
    svd_switch: f64,
    out: &mut Factor,
) -> bool {
    let l = jac.l;
    if !(MIN_JOINTS..=MAX_JOINTS).contains(&l) {
        return false;
    }
    let Factor {
        l: out_l,
        sw2: out_sw2,
        atol2: out_atol2,
        jf2: out_jf2,
        x,
        p,
        pk2,
        pv,
        z,
        inv2,
        lim: out_lim,
    } = out;
    let c = &jac.cols;
    let sw = svd_switch.max(tol.rank_rtol);
    let sw2 = sw * sw;
    let atol2 = tol.rank_atol * tol.rank_atol;
    // Rows of J as l-vectors (padded with zeros to 7).
    // Padded to 8 entries (zeros): the loops over a row then vectorise in pairs.
    let mut q = [[0.0f64; 8]; 6];
    let mut jf2 = 0.0;
    for k in 0..l {
        for r in 0..6 {
            q[r][k] = c[k][r];
            jf2 += c[k][r] * c[k][r];
        }
    }
    *x = [[0.0f64; 6]; 6];
    *p = [[0.0f64; 6]; MAX_JOINTS];
    // J^T = Q R, classical Gram-Schmidt twice.
    let mut rr = [[0.0f64; 6]; 6];
    for i in 0..6 {
        for _ in 0..2 {
            for m in 0..i {
                let s = dot(&q[m], &q[i]);
                rr[m][i] += s;
                for k in 0..8 {
                    q[i][k] -= s * q[m][k];
                }
            }
        }
        let nn = dot(&q[i], &q[i]).sqrt();
        if !(nn > 0.0) || !nn.is_finite() {
            return false;
        }
        rr[i][i] = nn;
        let inv_nn = 1.0 / nn;
        for k in 0..8 {
            q[i][k] *= inv_nn;
        }
    }
    // X = R^-1 (upper triangular).
    for i in (0..6).rev() {
        x[i][i] = 1.0 / rr[i][i];
        for j in i + 1..6 {
            let mut s = 0.0;
            for m in i + 1..=j {
                s += rr[i][m] * x[m][j];
            }
            x[i][j] = -s / rr[i][i];
        }
    }
    // P = J^+ = Q R^-T: P[k][r] = sum_m Q[k][m] X[r][m] (rows p_k, k < l).
    for k in 0..l {
        for r in 0..6 {
            let mut s = 0.0;
            for m in r..6 {
                s += q[m][k] * x[r][m];
            }
            p[k][r] = s;
        }
    }
    *pk2 = [0.0f64; MAX_JOINTS];
    let mut pf2 = 0.0;
    for k in 0..l {
        pk2[k] = dot(&p[k], &p[k]);
        pf2 += pk2[k];
    }
    // sigma_1(J) <= |J|_F and sigma_6(J) >= 1 / |P|_F.
    if !(jf2 * pf2 * sw2 < 1.0 && pf2 * atol2 < 1.0) {
        return false;
    }
    // The null vector of J (l = 7): the coordinate direction least covered by Q,
    // orthogonalised twice against it.
    *z = [0.0f64; 8];
    *inv2 = [pf2; MAX_JOINTS];
    if l == 7 {
        let mut best = 0;
        let mut best_cover = f64::INFINITY;
        for k in 0..7 {
            let cover: f64 = (0..6).map(|m| q[m][k] * q[m][k]).sum();
            if cover < best_cover {
                best_cover = cover;
                best = k;
            }
        }
        z[best] = 1.0;
        for _ in 0..2 {
            for m in 0..6 {
                let s = dot(&q[m], z);
                for k in 0..8 {
                    z[k] -= s * q[m][k];
                }
            }
        }
        let nz = dot(z, z).sqrt();
        if !(nz > 0.1) {
            return false;
        }
        for zk in z.iter_mut() {
            *zk /= nz;
        }
        for k in 0..7 {
            inv2[k] = pf2 + pk2[k] / (z[k] * z[k]);
        }
    }
    let lim = tol.zero_atol + tol.zero_rtol * v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    *pv = [0.0f64; 6];
    if l == 6 {
        *pv = std::array::from_fn(|a| dot(&p[a], v));
    }
    *out_l = l;
    *out_sw2 = sw2;
    *out_atol2 = atol2;
    *out_jf2 = jf2;
    *out_lim = lim;
    true
}

impl Factor {
    /// Full when every entry of `V_perp` is zero to the tolerance.
    #[inline(always)]
    fn full_if(&self, dv: &[f64; 6]) -> Verdict {
        if dv.iter().all(|x| x.abs() <= self.lim) {
            Verdict::Full
        } else {
            Verdict::Partial
        }
    }

    /// `l = 6`: the Gram matrix `P P^T` (computed on the first call; its diagonal is
    /// `pk2`, the same dot products).
    #[inline]
    fn gram<'a>(&self, lazy: &'a mut Lazy) -> &'a [[f64; 6]; 6] {
        let (p, pk2) = (&self.p, &self.pk2);
        lazy.gp.get_or_insert_with(|| {
            let mut g = [[0.0f64; 6]; 6];
            for a in 0..6 {
                g[a][a] = pk2[a];
                for b in a + 1..6 {
                    g[a][b] = dot(&p[a], &p[b]);
                    g[b][a] = g[a][b];
                }
            }
            g
        })
    }

    /// `l = 7`: `sigma_min` of the single jam of joint `k` (`1 / sqrt(lambda_max(H + w
    /// w^T))`, `w = p_k / z_k`, from the eigendecomposition of `H` computed on the first
    /// call), `None` when the set needs the SVD (`sigma_min` may be below `s sigma_1` or
    /// `rank_atol`, or an iteration did not converge).
    #[inline(always)]
    fn single7(&self, k: usize, tol: &Tolerances, lazy: &mut Lazy) -> Option<f64> {
        let (p, x, z) = (&self.p, &self.x, &self.z);
        let h = &lazy.h;
        let e = lazy
            .eig
            .get_or_insert_with(|| sym_eigen(h.unwrap_or_else(|| h_matrix(x))));
        let sigma = e.as_ref().and_then(|(d, u)| {
            let zk = z[k];
            if !(zk.abs() > 0.0) {
                return None;
            }
            let w: [f64; 6] = std::array::from_fn(|r| p[k][r] / zk);
            let uw: [f64; 6] = std::array::from_fn(|i| (0..6).map(|r| u[r][i] * w[r]).sum());
            secular_max(d, &uw).map(|lam| 1.0 / lam.sqrt())
        });
        match sigma {
            // sigma_1(B_k) <= |J|_F.
            Some(s) if s * s > self.sw2 * self.jf2 && s > tol.rank_atol => Some(s),
            _ => None,
        }
    }

    /// The outcome of the set `mask` (bit `k` = joint `k` jammed) for the twist `v`
    /// (inlined into the loops over sets: a call per set, with its `SetResult` returned
    /// through memory, cost ~3% of the 7-joint legs' instructions).
    #[inline(always)]
    fn set_outcome(&self, mask: u16, v: &[f64; 6], tol: &Tolerances, lazy: &mut Lazy) -> Outcome {
        let l = self.l;
        let (p, z) = (&self.p, &self.z);
        let h = match SET_SIZE.get(mask as usize) {
            Some(&h) => h as usize,
            None => mask.count_ones() as usize,
        };
        let n = l.saturating_sub(h);
        if mask >> l != 0 || h == 0 {
            return Outcome::NeedsSvd(mask);
        }
        if n == 0 {
            return Outcome::Done(SetResult {
                leg: 0,
                joints: mask,
                rank: 0,
                sigma_min: 0.0,
                relative_manipulability: 0.0,
                verdict: self.full_if(v),
            });
        }
        if l == 7 && h == 1 {
            let k = mask.trailing_zeros() as usize;
            return match self.single7(k, tol, lazy) {
                Some(s) => Outcome::Done(SetResult {
                    leg: 0,
                    joints: mask,
                    rank: 6,
                    sigma_min: s,
                    relative_manipulability: z[k].abs(),
                    verdict: Verdict::Full,
                }),
                None => Outcome::NeedsSvd(mask),
            };
        }
        // l = 6, pairs and triples: the closed form on the Gram matrix of rows F of J^-1
        // (from `gp`, computed once per leg) where it is well conditioned.
        if l == 6 && (h == 2 || h == 3) {
            let (g6, pv) = (self.gram(lazy), &self.pv);
            let j0 = mask.trailing_zeros() as usize;
            let m1 = mask & (mask - 1);
            let j1 = m1.trailing_zeros() as usize;
            let j2 = (m1 & (m1 - 1)).trailing_zeros() as usize;
            let mut dv = [0.0f64; 6];
            let solved = if h == 2 {
                gram_solve::<2>(
                    &[[g6[j0][j0], g6[j0][j1]], [0.0, g6[j1][j1]]],
                    &[pv[j0], pv[j1]],
                )
                .map(|c| {
                    for i in 0..6 {
                        dv[i] = c[0] * p[j0][i] + c[1] * p[j1][i];
                    }
                })
            } else {
                gram_solve::<3>(
                    &[
                        [g6[j0][j0], g6[j0][j1], g6[j0][j2]],
                        [0.0, g6[j1][j1], g6[j1][j2]],
                        [0.0, 0.0, g6[j2][j2]],
                    ],
                    &[pv[j0], pv[j1], pv[j2]],
                )
                .map(|c| {
                    for i in 0..6 {
                        dv[i] = c[0] * p[j0][i] + c[1] * p[j1][i] + c[2] * p[j2][i];
                    }
                })
            };
            if solved.is_some() {
                return Outcome::Done(SetResult {
                    leg: 0,
                    joints: mask,
                    rank: n as u8,
                    sigma_min: 0.0,
                    relative_manipulability: 0.0,
                    verdict: self.full_if(&dv),
                });
            }
        }
        // Complement of range(A): rows F of J^-1 (l = 6), or rows F \ {k} of B_k^-1.
        let mut basis = [[0.0f64; 6]; 6];
        let mut nb = 0;
        if l == 6 {
            for j in 0..6 {
                if mask & (1 << j) != 0 {
                    basis[nb] = p[j];
                    nb += 1;
                }
            }
        } else {
            let inv2 = &self.inv2;
            let mut k = 7;
            for j in 0..7 {
                if mask & (1 << j) != 0 && (k == 7 || inv2[j] < inv2[k]) {
                    k = j;
                }
            }
            if !(k < 7 && self.jf2 * inv2[k] * self.sw2 < 1.0 && inv2[k] * self.atol2 < 1.0) {
                return Outcome::NeedsSvd(mask);
            }
            let zk = z[k];
            for j in 0..7 {
                if j != k && mask & (1 << j) != 0 {
                    let r = z[j] / zk;
                    basis[nb] = std::array::from_fn(|i| p[j][i] - r * p[k][i]);
                    nb += 1;
                }
            }
        }
        if nb == 1 {
            // One vector b: V_perp = b (b . V) / |b|^2, tested without dividing.
            let b = &basis[0];
            let bb = dot(b, b);
            let bv = dot(b, v).abs();
            if !(bb > 0.0) {
                return Outcome::NeedsSvd(mask);
            }
            let full = b.iter().all(|x| x.abs() * bv <= self.lim * bb);
            return Outcome::Done(SetResult {
                leg: 0,
                joints: mask,
                rank: n as u8,
                sigma_min: 0.0,
                relative_manipulability: 0.0,
                verdict: if full {
                    Verdict::Full
                } else {
                    Verdict::Partial
                },
            });
        }
        let mut dv = [0.0f64; 6];
        // Two or three vectors: the closed form on their Gram matrix where it is well
        // conditioned, re-orthogonalised Gram-Schmidt otherwise.
        if !gram_projection(&basis, nb, v, &mut dv) {
            if !orthonormalise(&mut basis, nb) {
                return Outcome::NeedsSvd(mask);
            }
            dv = [0.0; 6];
            for b in &basis[..nb] {
                let s = dot(b, v);
                for i in 0..6 {
                    dv[i] += s * b[i];
                }
            }
        }
        Outcome::Done(SetResult {
            leg: 0,
            joints: mask,
            rank: n as u8,
            sigma_min: 0.0,
            relative_manipulability: 0.0,
            verdict: self.full_if(&dv),
        })
    }
}

/// Evaluates the failure sets `sets` (bit masks of jammed joints) of one leg with
/// Jacobian `jac` (6 or 7 joints) for the twist `v` (at P, base frame). Returns false,
/// having reported nothing, when `J` itself may be near rank loss (the whole leg then
/// needs the SVD); otherwise every set is reported, as [`Outcome::NeedsSvd`] where it is
/// ill conditioned.
pub fn eval_sets(
    jac: &SpatialJacobian,
    v: &[f64; 6],
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    f: &mut impl FnMut(Outcome),
) -> bool {
    let Some(fa) = factor(jac, v, tol, svd_switch) else {
        return false;
    };
    let mut lazy = Lazy::default();
    for &mask in sets {
        f(fa.set_outcome(mask, v, tol, &mut lazy));
    }
    true
}

/// One set on the path of [`eval_sets`], added to `tally` (or handed to `pending`); out
/// of line (the sets that [`LegFactor::tally`] does not do in its own loops).
#[inline(never)]
fn general_set(
    fa: &Factor,
    mask: u16,
    v: &[f64; 6],
    tol: &Tolerances,
    lazy: &mut Lazy,
    tally: &mut SetTally,
    pending: &mut dyn FnMut(u16),
) {
    match fa.set_outcome(mask, v, tol, lazy) {
        Outcome::Done(r) => tally.add(&r),
        Outcome::NeedsSvd(m) => pending(m),
    }
}

/// Relative margin of the bounds of [`LegFactor`]: a single jam of a 7-joint leg is
/// left out of the minimum of `sigma_min` only when its `lambda` is below the largest
/// lower bound by more than this (rounding moves the bounds and the computed values by
/// ~1e-13 relative), and taken as well conditioned only when its upper bound is below the
/// switch by more than this.
pub const BOUND_MARGIN: f64 = 1e-6;

/// One leg's factorization at one pose (`J^T = Q R`, `P = J^+`, see the module docs) with what its
/// sets compute once, and, for 7-joint legs, bounds of `lambda_k = 1 / sigma_min^2` of
/// each single jam `k` (the largest eigenvalue of `H + w w^T`, `w = p_k / z_k`):
/// - below by the Rayleigh quotient of `w`: `lambda_k >= p_k^T H p_k / |p_k|^2 + |w|^2`
///   (`p_k^T H p_k = |X^T p_k|^2`, `X = R^-1`);
/// - above by Weyl: `lambda_k <= lambda_max(H) + |w|^2`, with `lambda_max(H) <=
///   min(|H|_F, trace(H^4)^(1/4))` (`trace(H^4) = |H^2|_F^2`).
///
/// Bounds are kept only for jams whose upper bound shows them well conditioned (they are
/// surely computed by the secular equation, not handed on). The per-pose aggregate is
/// the smallest `sigma_min` over the single jams of every leg, i.e. the largest `lambda`:
/// a jam whose upper bound is below the largest lower bound of the pose (the `floor` of
/// [`LegFactor::tally`], by more than [`BOUND_MARGIN`]) is not the minimum, and as its
/// upper bound also shows it well conditioned (so that
/// [`eval_sets`] computes it, rank 6, verdict full, relative manipulability `|z_k|`) it is
/// counted with those values without its `sigma_min`: the eigendecomposition of `H` is
/// computed only for the legs that have a jam that can be the minimum, the secular
/// equation only for those jams. The aggregates are those of [`eval_sets`] to the last
/// bit (the minimum of the computed values is the same value).
///
/// A `LegFactor` is made once and refilled at each pose ([`LegFactor::factor`]): the
/// scratch of its sets (rows of `B_k^-1`, the pairs' Gram steps) is not reset.
pub struct LegFactor {
    fa: Factor,
    lazy: Lazy,
    /// Lower bounds of `lambda_k` (`l = 7`, where the upper bound shows the jam well
    /// conditioned; 0 otherwise).
    lam_lo: [f64; MAX_JOINTS],
    /// Upper bounds of `lambda_k` (`l = 7`, where they show the jam well conditioned;
    /// `+inf` otherwise).
    lam_hi: [f64; MAX_JOINTS],
    /// `l = 7`: rows of `B_k^-1` by `7 k + j`, written on first use at a pose.
    rows: [RowB; 49],
    /// `l = 6`: the pairs' steps of [`gram_solve`] by `6 a + b` (see
    /// [`LegFactor::tally6`]), written on the first pair or triple at a pose.
    pairs: Pairs6,
}

/// The steps of [`gram_solve`] on rows `a < b` of the Gram matrix of a 6-joint leg that
/// its pairs and triples share (index `6 a + b`), and `pv_a / g_aa` per row.
struct Pairs6 {
    l: [f64; 36],
    d1: [f64; 36],
    y1: [f64; 36],
    c1: [f64; 36],
    dd: [f64; 36],
    rg: [f64; 36],
    pvg: [f64; 6],
}

impl Default for LegFactor {
    fn default() -> Self {
        LegFactor {
            fa: Factor::default(),
            lazy: Lazy::default(),
            lam_lo: [0.0; MAX_JOINTS],
            lam_hi: [f64::INFINITY; MAX_JOINTS],
            rows: [RowB::default(); 49],
            pairs: Pairs6 {
                l: [0.0; 36],
                d1: [0.0; 36],
                y1: [0.0; 36],
                c1: [0.0; 36],
                dd: [0.0; 36],
                rg: [0.0; 36],
                pvg: [0.0; 6],
            },
        }
    }
}

/// A cached vector of a set of a 7-joint leg: the row `b = p_j - (z_j / z_k) p_k` of
/// `B_k^-1`, `|b|^2` and `b . V` (the same operations as [`Factor::set_outcome`]).
#[derive(Clone, Copy, Default)]
struct RowB {
    b: [f64; 6],
    bb: f64,
    bv: f64,
}

/// The bit mask of the single jams among `sets`.
pub fn single_jams(sets: &[u16]) -> u16 {
    sets.iter()
        .filter(|m| m.is_power_of_two())
        .fold(0, |a, &m| a | m)
}

impl LegFactor {
    /// The factorization of the leg with Jacobian `jac` (6 or 7 joints) for the twist `v`
    /// (at P, base frame), with the bounds of the single jams `singles` (bit mask);
    /// `None` when `J` itself may be near rank loss (the whole leg then needs the SVD).
    pub fn new(
        jac: &SpatialJacobian,
        v: &[f64; 6],
        tol: &Tolerances,
        svd_switch: f64,
        singles: u16,
    ) -> Option<LegFactor> {
        let mut lf = LegFactor::default();
        lf.factor(jac, v, tol, svd_switch, singles).then_some(lf)
    }

    /// [`LegFactor::new`] in place (for the next pose); false, with nothing to tally,
    /// where it is `None`.
    pub fn factor(
        &mut self,
        jac: &SpatialJacobian,
        v: &[f64; 6],
        tol: &Tolerances,
        svd_switch: f64,
        singles: u16,
    ) -> bool {
        self.lazy.h = None;
        self.lazy.eig = None;
        self.lazy.gp = None;
        if !factor_into(jac, v, tol, svd_switch, &mut self.fa) {
            return false;
        }
        self.lam_lo = [0.0; MAX_JOINTS];
        self.lam_hi = [f64::INFINITY; MAX_JOINTS];
        if self.fa.l == 7 && singles & 0x7f != 0 {
            self.bounds(singles);
        }
        true
    }

    /// The bounds of `lambda_k` for the single jams `singles` of a 7-joint leg.
    fn bounds(&mut self, singles: u16) {
        let fa = &self.fa;
        let (x, p, z, pk2) = (&fa.x, &fa.p, &fa.z, &fa.pk2);
        let hm = h_matrix(x);
        let (mut f2, mut s2) = (0.0f64, 0.0f64);
        for a in 0..6 {
            for b in a..6 {
                let s = dot(&hm[a], &hm[b]);
                let (h, s) = if a == b {
                    (hm[a][a] * hm[a][a], s * s)
                } else {
                    (2.0 * hm[a][b] * hm[a][b], 2.0 * s * s)
                };
                f2 += h;
                s2 += s;
            }
        }
        let hu = f2.sqrt().min(s2.sqrt().sqrt());
        for k in 0..7 {
            if singles & (1 << k) == 0 {
                continue;
            }
            let pk = &p[k];
            // X^T p_k (X upper triangular).
            let mut xp = [0.0f64; 6];
            for m in 0..6 {
                let mut s = 0.0;
                for a in 0..=m {
                    s += x[a][m] * pk[a];
                }
                xp[m] = s;
            }
            let ww = pk2[k] / (z[k] * z[k]);
            let hi = hu + ww;
            // Only a jam that is surely computed (well conditioned by its upper bound)
            // sets the floor: the jams left out are then above a value in the tally.
            let keep = 1.0 - BOUND_MARGIN;
            if hi * fa.sw2 * fa.jf2 < keep && hi * fa.atol2 < keep {
                self.lam_lo[k] = dot(&xp, &xp) / pk2[k] + ww;
                self.lam_hi[k] = hi;
            }
        }
        // The eigendecomposition, when a jam needs it, starts from the same H.
        self.lazy.h = Some(hm);
    }

    /// The largest lower bound of `lambda` over the single jams `singles` of this leg (0
    /// when there is none, or for a 6-joint leg): the `floor` of [`LegFactor::tally`] is
    /// the largest of these over the legs of a pose.
    pub fn floor(&self, singles: u16) -> f64 {
        let mut f = 0.0f64;
        for k in 0..MAX_JOINTS {
            if singles & (1 << k) != 0 && self.lam_lo[k] > f {
                f = self.lam_lo[k];
            }
        }
        f
    }

    /// The sets `sets` (bit masks of jammed joints) of this leg for the twist `v` (the
    /// one given to [`LegFactor::new`]) reduced into `tally` in the order of `sets`, the
    /// sets that need the SVD to `pending` (in the order of `sets`), as [`eval_tally`].
    /// `floor`: a lower bound of the largest `lambda = 1 / sigma_min^2` over the single
    /// jams whose minimum `tally` is to hold, at most the largest computed one (the
    /// largest [`LegFactor::floor`] of the legs of the pose, or 0): single jams of a
    /// 7-joint leg whose upper bound is below it are added with `sigma_min = +inf` (they
    /// are not the minimum).
    pub fn tally(
        &mut self,
        v: &[f64; 6],
        sets: &[u16],
        tol: &Tolerances,
        floor: f64,
        tally: &mut SetTally,
        pending: &mut impl FnMut(u16),
    ) {
        if self.fa.l == 7 {
            self.tally7(v, sets, tol, floor, tally, pending);
        } else {
            self.tally6(v, sets, tol, tally, pending);
        }
    }

    /// [`LegFactor::tally`] for a 7-joint leg: single jams from the bounds or the secular
    /// equation, pairs (one row of `B_k^-1`) and triples (two rows, the closed form on
    /// their Gram matrix) in this loop with the rows cached, the same operations as
    /// [`Factor::set_outcome`]; the other sets (and ill-conditioned triples) on its path.
    #[inline(always)]
    fn tally7(
        &mut self,
        v: &[f64; 6],
        sets: &[u16],
        tol: &Tolerances,
        floor: f64,
        tally: &mut SetTally,
        pending: &mut impl FnMut(u16),
    ) {
        let LegFactor {
            fa,
            lazy,
            lam_hi,
            rows,
            ..
        } = self;
        let (p, z, inv2, lim) = (&fa.p, &fa.z, &fa.inv2, fa.lim);
        // The pivot test of set_outcome, per joint.
        let ok: [bool; 7] =
            std::array::from_fn(|k| fa.jf2 * inv2[k] * fa.sw2 < 1.0 && inv2[k] * fa.atol2 < 1.0);
        let keep = 1.0 - BOUND_MARGIN;
        // lam_hi is finite only where it shows the jam well conditioned.
        let skip: [bool; 7] = std::array::from_fn(|k| lam_hi[k] < floor * keep);
        // Rows of B_k^-1 by (k, j), computed on first use.
        let mut have = 0u64;
        let mut row = |k: usize, j: usize| -> RowB {
            let i = 7 * k + j;
            if have & (1 << i) == 0 {
                let r = z[j] / z[k];
                let b: [f64; 6] = std::array::from_fn(|i| p[j][i] - r * p[k][i]);
                rows[i] = RowB {
                    b,
                    bb: dot(&b, &b),
                    bv: dot(&b, v),
                };
                have |= 1 << i;
            }
            rows[i]
        };
        for &mask in sets {
            if mask == 0 || mask >> 7 != 0 {
                general_set(fa, mask, v, tol, lazy, tally, pending);
                continue;
            }
            let j0 = mask.trailing_zeros() as usize;
            let m1 = mask & (mask - 1);
            if m1 == 0 {
                // A single jam: rank 6, verdict full, relative manipulability |z_k|.
                let k = j0 % 7;
                if skip[k] {
                    tally.add_single(true, f64::INFINITY, z[k].abs());
                    continue;
                }
                match fa.single7(k, tol, lazy) {
                    Some(s) => tally.add_single(true, s, z[k].abs()),
                    None => pending(mask),
                }
                continue;
            }
            let j1 = (m1.trailing_zeros() as usize) % 7;
            let m2 = m1 & (m1 - 1);
            if m2 == 0 {
                // A pair: the pivot is the joint of smaller |B_k^-1|_F (the first on a
                // tie), V_perp the projection on the one row of the other.
                let (k, j) = if inv2[j1] < inv2[j0] {
                    (j1, j0)
                } else {
                    (j0, j1)
                };
                if !ok[k] {
                    pending(mask);
                    continue;
                }
                let rb = row(k, j);
                let (bb, bv) = (rb.bb, rb.bv.abs());
                if !(bb > 0.0) {
                    pending(mask);
                    continue;
                }
                let full = rb.b.iter().all(|x| x.abs() * bv <= lim * bb);
                tally.add_multiple(full);
                continue;
            }
            if m2 & (m2 - 1) != 0 {
                general_set(fa, mask, v, tol, lazy, tally, pending); // four jams or more
                continue;
            }
            let j2 = (m2.trailing_zeros() as usize) % 7;
            let mut k = j0;
            if inv2[j1] < inv2[k] {
                k = j1;
            }
            if inv2[j2] < inv2[k] {
                k = j2;
            }
            if !ok[k] {
                pending(mask);
                continue;
            }
            let (a, b) = match k {
                _ if k == j0 => (j1, j2),
                _ if k == j1 => (j0, j2),
                _ => (j0, j1),
            };
            let (ra, rb) = (row(k, a), row(k, b));
            let g01 = dot(&ra.b, &rb.b);
            match gram_solve::<2>(&[[ra.bb, g01], [0.0, rb.bb]], &[ra.bv, rb.bv]) {
                Some(c) => {
                    let full = (0..6).all(|i| (c[0] * ra.b[i] + c[1] * rb.b[i]).abs() <= lim);
                    tally.add_multiple(full);
                }
                // Ill conditioned: the Gram-Schmidt path of set_outcome.
                None => general_set(fa, mask, v, tol, lazy, tally, pending),
            }
        }
    }

    /// [`LegFactor::tally`] for a 6-joint leg: single jams, pairs and triples in this
    /// loop (the one-vector projection and the closed forms of [`gram_solve`] on rows of
    /// the Gram matrix `P P^T`, the same operations in the same order, with what pairs
    /// and triples share computed once per pair of rows); the other sets and the
    /// ill-conditioned ones on the path of [`Factor::set_outcome`].
    #[inline(always)]
    fn tally6(
        &mut self,
        v: &[f64; 6],
        sets: &[u16],
        tol: &Tolerances,
        tally: &mut SetTally,
        pending: &mut impl FnMut(u16),
    ) {
        let LegFactor {
            fa, lazy, pairs, ..
        } = self;
        let (p, pk2, pv, lim) = (&fa.p, &fa.pk2, &fa.pv, fa.lim);
        // Per pair a < b of rows (index 6 a + b), the first steps of gram_solve on rows
        // a, b (and of gram_solve::<3> on a, b, c): l = g_ab / g_aa, d1 = g_bb - l g_ab,
        // y1 = pv_b - l pv_a, c1 = y1 / d1, the products d_a d1 and R g_aa g_bb of the
        // conditioning test; per row pv_a / g_aa.
        let Pairs6 {
            l: gl,
            d1: gd1,
            y1: gy1,
            c1: gc1,
            dd: gdd,
            rg: grg,
            pvg,
        } = pairs;
        let mut have_gram = false;
        for &mask in sets {
            if mask == 0 || mask >> 6 != 0 {
                general_set(fa, mask, v, tol, lazy, tally, pending);
                continue;
            }
            let j0 = mask.trailing_zeros() as usize % 6;
            let m1 = mask & (mask - 1);
            if m1 == 0 {
                // A single jam j0: the one-vector projection of set_outcome, with |b|^2
                // and b . V from the factorization (the same dot products).
                let b = &p[j0];
                let bb = pk2[j0];
                let bv = pv[j0].abs();
                if !(bb > 0.0) {
                    pending(mask);
                    continue;
                }
                let full = b.iter().all(|x| x.abs() * bv <= lim * bb);
                tally.add_single(full, 0.0, 0.0);
                continue;
            }
            let m2 = m1 & (m1 - 1);
            if m2 & m2.wrapping_sub(1) != 0 {
                general_set(fa, mask, v, tol, lazy, tally, pending); // four jams or more
                continue;
            }
            if !have_gram {
                let g6 = fa.gram(lazy);
                for a in 0..6 {
                    pvg[a] = pv[a] / pk2[a];
                    for b in a + 1..6 {
                        let i = 6 * a + b;
                        let (d0, g01, g11) = (g6[a][a], g6[a][b], g6[b][b]);
                        let l10 = g01 / d0;
                        let d1 = g11 - l10 * g01;
                        let y1 = pv[b] - l10 * pv[a];
                        gl[i] = l10;
                        gd1[i] = d1;
                        gy1[i] = y1;
                        gc1[i] = y1 / d1;
                        gdd[i] = d0 * d1;
                        grg[i] = GRAM_MIN_RATIO * d0 * g11;
                    }
                }
                have_gram = true;
            }
            let Some(g6) = &lazy.gp else {
                general_set(fa, mask, v, tol, lazy, tally, pending);
                continue;
            };
            let j1 = (m1.trailing_zeros() as usize) % 6;
            let i01 = 6 * j0 + j1;
            let (d0, d1) = (g6[j0][j0], gd1[i01]);
            if m2 == 0 {
                // A pair j0 < j1: gram_solve::<2> on rows j0, j1.
                if !(d0 > 0.0 && d1 > 0.0 && gdd[i01] >= grg[i01]) {
                    general_set(fa, mask, v, tol, lazy, tally, pending); // ill conditioned
                    continue;
                }
                let c1 = gc1[i01];
                let c0 = pvg[j0] - gl[i01] * c1;
                if !(c0.is_finite() && c1.is_finite()) {
                    general_set(fa, mask, v, tol, lazy, tally, pending);
                    continue;
                }
                let full = (0..6).all(|i| (c0 * p[j0][i] + c1 * p[j1][i]).abs() <= lim);
                tally.add_multiple(full);
                continue;
            }
            // A triple j0 < j1 < j2: gram_solve::<3> on rows j0, j1, j2.
            let j2 = (m2.trailing_zeros() as usize) % 6;
            let i02 = 6 * j0 + j2;
            let (l10, l20) = (gl[i01], gl[i02]);
            let e12 = g6[j1][j2] - l20 * g6[j0][j1];
            let l21 = e12 / d1;
            // g22 - l20 g02 - l21 e12, with g22 - l20 g02 the d1 of the pair (j0, j2).
            let d2 = gd1[i02] - l21 * e12;
            if !(d0 > 0.0 && d1 > 0.0 && d2 > 0.0 && gdd[i01] * d2 >= grg[i01] * g6[j2][j2]) {
                general_set(fa, mask, v, tol, lazy, tally, pending); // ill conditioned
                continue;
            }
            let y1 = gy1[i01];
            let y2 = gy1[i02] - l21 * y1;
            let c2 = y2 / d2;
            let c1 = y1 / d1 - l21 * c2;
            let c0 = pvg[j0] - l10 * c1 - l20 * c2;
            if !(c0.is_finite() && c1.is_finite() && c2.is_finite()) {
                general_set(fa, mask, v, tol, lazy, tally, pending);
                continue;
            }
            let full = (0..6).all(|i| (c0 * p[j0][i] + c1 * p[j1][i] + c2 * p[j2][i]).abs() <= lim);
            tally.add_multiple(full);
        }
    }
}

/// [`eval_sets`] reduced into `tally` (the sets in the order of `sets`) instead of
/// reported one by one; the sets that need the SVD go to `pending` (in the order of
/// `sets`), for the caller to add after the leg's other sets as [`super::Sweep::visit`]
/// reports them. Returns false, having added nothing, when the whole leg needs the SVD.
///
/// The same aggregates as [`eval_sets`], to the last bit (the same operations on the
/// same values, see [`LegFactor`]): [`LegFactor::new`], then [`LegFactor::tally`] with
/// the leg's own floor.
pub fn eval_tally(
    jac: &SpatialJacobian,
    v: &[f64; 6],
    sets: &[u16],
    tol: &Tolerances,
    svd_switch: f64,
    tally: &mut SetTally,
    pending: &mut impl FnMut(u16),
) -> bool {
    let singles = single_jams(sets);
    let Some(mut lf) = LegFactor::new(jac, v, tol, svd_switch, singles) else {
        return false;
    };
    let floor = lf.floor(singles);
    lf.tally(v, sets, tol, floor, tally, pending);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `diag(d) + u u^T`.
    fn diag_plus_outer(d: &[f64; 6], u: &[f64; 6]) -> [[f64; 6]; 6] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| u[i] * u[j] + if i == j { d[i] } else { 0.0 })
        })
    }

    #[test]
    fn secular_root_is_the_largest_eigenvalue() {
        // diag(d) + u u^T with a known largest eigenvalue, checked against Jacobi.
        let d = [0.5, 2.0, 1.0, 0.1, 3.0, 0.7];
        let u = [0.3, -0.2, 0.9, 0.05, 0.4, -1.1];
        let a = diag_plus_outer(&d, &u);
        let (e, _) = sym_eigen(a).unwrap();
        let want = e.iter().cloned().fold(f64::MIN, f64::max);
        let got = secular_max(&d, &u).unwrap();
        assert!((got - want).abs() <= 1e-13 * want, "{got} vs {want}");
    }

    #[test]
    fn secular_root_where_u_is_orthogonal_to_the_top_eigenvector_to_rounding() {
        // u_imax^2 below half an ulp of dmax and a Rayleigh quotient below dmax: the start
        // is dmax itself (the loop used to stop there and hand the set on); the root
        // returned is the largest eigenvalue (Jacobi) to rounding.
        let d = [0.5, 2.0, 1.0, 0.1, 3.0, 0.7];
        let u = [0.1, 0.1, 0.1, 0.1, 1e-9, 0.1];
        let a = diag_plus_outer(&d, &u);
        let (e, _) = sym_eigen_jacobi(a).unwrap();
        let want = e.iter().cloned().fold(f64::MIN, f64::max);
        let got = secular_max(&d, &u).unwrap();
        assert!(
            got > 3.0 && (got - want).abs() <= 4.0 * f64::EPSILON * want,
            "{got} vs {want}"
        );
    }

    #[test]
    fn single_jam_bounds_bracket_lambda_and_the_pose_floor_keeps_the_minimum() {
        // redundant-6pups over its W2 region (and tilted): per single jam the bounds of
        // LegFactor bracket lambda = 1 / sigma_min^2 of the secular equation; per pose the
        // legs tallied with the pose's floor give the aggregates of eval_sets over all
        // legs to the last bit, while most legs skip the eigendecomposition.
        use crate::model::{self, AnyManipulator};
        let AnyManipulator::Spatial(r) = model::load("redundant-6pups").unwrap().manipulator else {
            panic!("spatial model expected")
        };
        let tol = r.tolerances;
        let v = [0.1, 0.0, 0.05, 0.0, 0.0, 0.2];
        let (mut legs, mut no_eigen, mut skipped, mut poses) = (0, 0, 0, 0);
        for n in 0..200 {
            let (x, y) = (
                -0.1 + 0.2 * (n % 14) as f64 / 13.0,
                -0.1 + 0.2 * (n / 14) as f64 / 13.0,
            );
            let ang = if n % 3 == 0 {
                0.0
            } else {
                0.05 * ((n % 7) as f64 - 3.0)
            };
            let c = nalgebra::SVector::<f64, 6>::new(x, y, 1.0 + 0.01 * ang, ang, -ang, 0.5 * ang);
            let Ok(cfg) = r.inverse_kinematics(&r.pose(&c), &[], None) else {
                continue;
            };
            poses += 1;
            let jacs: Vec<SpatialJacobian> = r
                .leg_jacobians(&cfg)
                .iter()
                .map(|j| SpatialJacobian::from_fn(j.ncols(), |a, b| j[(a, b)]).unwrap())
                .collect();
            for k in [1, 2] {
                let sets = crate::map::failure_sets(7, k);
                let singles = single_jams(&sets);
                let mut lfs: Vec<LegFactor> = jacs
                    .iter()
                    .map(|j| LegFactor::new(j, &v, &tol, 1e-6, singles).unwrap())
                    .collect();
                let floor = lfs.iter().map(|f| f.floor(singles)).fold(0.0, f64::max);
                let (mut a, mut b) = (SetTally::default(), SetTally::default());
                for (j, lf) in jacs.iter().zip(lfs.iter_mut()) {
                    assert!(eval_sets(j, &v, &sets, &tol, 1e-6, &mut |o| match o {
                        Outcome::Done(r) => {
                            if r.joints.is_power_of_two() {
                                let k = r.joints.trailing_zeros() as usize;
                                let lam = 1.0 / (r.sigma_min * r.sigma_min);
                                assert!(
                                    lf.lam_lo[k] <= lam * (1.0 + 1e-12),
                                    "{lam} {:?}",
                                    lf.lam_lo
                                );
                                assert!(
                                    lf.lam_hi[k] >= lam * (1.0 - 1e-12),
                                    "{lam} {:?}",
                                    lf.lam_hi
                                );
                            }
                            a.add(&r)
                        }
                        Outcome::NeedsSvd(m) => panic!("set {m:#b} handed on"),
                    }));
                    lf.tally(&v, &sets, &tol, floor, &mut b, &mut |m| {
                        panic!("{m:#b} handed on")
                    });
                    legs += 1;
                    no_eigen += lf.lazy.eig.is_none() as usize;
                    skipped += (lf
                        .lam_hi
                        .iter()
                        .filter(|&&h| h < floor * (1.0 - BOUND_MARGIN)))
                    .count();
                }
                assert_eq!((a.n_full, a.all_single_full), (b.n_full, b.all_single_full));
                assert_eq!(
                    a.worst_sigma_min.to_bits(),
                    b.worst_sigma_min.to_bits(),
                    "pose {c:?}"
                );
                assert_eq!(
                    a.min_relative_manipulability.to_bits(),
                    b.min_relative_manipulability.to_bits()
                );
            }
        }
        assert!(poses > 150, "{poses} poses");
        assert!(
            no_eigen * 2 > legs && skipped * 2 > 7 * legs,
            "{no_eigen} {skipped} of {legs} legs"
        );
    }

    /// A small deterministic generator (xorshift), uniform in [-1, 1).
    fn rng(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    #[test]
    fn tridiagonal_eigen_equals_jacobi() {
        // Random symmetric matrices, SPD ones of condition up to 1e12 (as H = (J J^T)^-1),
        // diagonal and with repeated eigenvalues: same eigenvalues as the Jacobi method to
        // a few eps of the norm, eigenvectors orthonormal and A u = d u.
        let mut st = 0x9e3779b97f4a7c15u64;
        let mut cases: Vec<[[f64; 6]; 6]> = Vec::new();
        for c in 0..300 {
            let b: [[f64; 6]; 6] = std::array::from_fn(|_| std::array::from_fn(|_| rng(&mut st)));
            let scale: [f64; 6] =
                std::array::from_fn(|i| 10f64.powf(-((c % 7) as f64) * i as f64 / 3.0));
            let mut a = [[0.0; 6]; 6];
            for i in 0..6 {
                for j in 0..6 {
                    a[i][j] = if c % 3 == 0 {
                        b[i][j] + b[j][i]
                    } else {
                        (0..6)
                            .map(|k| b[i][k] * scale[k] * b[j][k] * scale[k])
                            .sum()
                    };
                }
            }
            cases.push(a);
        }
        let mut diag = [[0.0; 6]; 6];
        for i in 0..6 {
            diag[i][i] = [3.0, -1.0, 2.0, 2.0, 0.0, 5.0][i];
        }
        cases.push(diag);
        let mut rep = [[1.0; 6]; 6]; // rank one: eigenvalue 0 five times
        rep[0][0] = 1.0;
        cases.push(rep);
        for a in &cases {
            let (d, u) = sym_eigen(*a).unwrap();
            let (dj, _) = sym_eigen_jacobi(*a).unwrap();
            let norm = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let (mut x, mut y) = (d, dj);
            x.sort_by(f64::total_cmp);
            y.sort_by(f64::total_cmp);
            for i in 0..6 {
                assert!(
                    (x[i] - y[i]).abs() <= 1e-14 * norm.max(1e-300),
                    "{x:?} vs {y:?}"
                );
                for r in 0..6 {
                    let au: f64 = (0..6).map(|k| a[r][k] * u[k][i]).sum();
                    assert!(
                        (au - d[i] * u[r][i]).abs() <= 1e-14 * norm,
                        "vector {i}, row {r}"
                    );
                }
                for j in 0..6 {
                    let uu: f64 = (0..6).map(|k| u[k][i] * u[k][j]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((uu - want).abs() <= 1e-14, "u{i} . u{j} = {uu}");
                }
            }
        }
    }

    #[test]
    fn gram_closed_form_equals_gram_schmidt_and_hands_on_when_ill_conditioned() {
        // Pairs and triples of random vectors, and the same with the last one turned
        // towards the first (the difference scaled by 1 down to 1e-5): where the Hadamard
        // ratio is at least GRAM_MIN_RATIO the closed form gives the projection of the
        // re-orthogonalised Gram-Schmidt path to 1e-11 |V|; below it, it hands on.
        let mut st = 0x1234_5678_9abc_def1u64;
        let (mut solved, mut handed_on) = (0, 0);
        for c in 0..400 {
            let n = 2 + c % 2;
            let mut b = [[0.0f64; 6]; 6];
            for v in b.iter_mut().take(n) {
                *v = std::array::from_fn(|_| rng(&mut st));
            }
            let t = 10f64.powf(-((c % 20) as f64) / 4.0);
            for i in 0..6 {
                b[n - 1][i] = b[0][i] + t * b[n - 1][i];
            }
            let v: [f64; 6] = std::array::from_fn(|_| rng(&mut st));
            let mut dv = [0.0; 6];
            let ok = gram_projection(&b, n, &v, &mut dv);
            let g: Vec<Vec<f64>> = (0..n)
                .map(|a| (0..n).map(|c| dot(&b[a], &b[c])).collect())
                .collect();
            let det = if n == 2 {
                g[0][0] * g[1][1] - g[0][1] * g[0][1]
            } else {
                g[0][0] * (g[1][1] * g[2][2] - g[1][2] * g[1][2])
                    - g[0][1] * (g[0][1] * g[2][2] - g[1][2] * g[0][2])
                    + g[0][2] * (g[0][1] * g[1][2] - g[1][1] * g[0][2])
            };
            let ratio = det / (0..n).map(|a| g[a][a]).product::<f64>();
            // Within rounding of the threshold either answer is right.
            if (ratio - GRAM_MIN_RATIO).abs() > 1e-9 {
                assert_eq!(ok, ratio >= GRAM_MIN_RATIO, "ratio {ratio:e}");
            }
            if !ok {
                handed_on += 1;
                continue;
            }
            solved += 1;
            let mut q = b;
            assert!(orthonormalise(&mut q, n));
            let mut want = [0.0; 6];
            for w in &q[..n] {
                let s = dot(w, &v);
                for i in 0..6 {
                    want[i] += s * w[i];
                }
            }
            let vn = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..6 {
                assert!((dv[i] - want[i]).abs() <= 1e-11 * vn, "{dv:?} vs {want:?}");
            }
        }
        assert!(
            solved > 100 && handed_on > 100,
            "{solved} solved, {handed_on} handed on"
        );
    }

    #[test]
    fn eigenvectors_diagonalise() {
        let mut a = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                a[i][j] = 1.0 / (1.0 + i as f64 + j as f64) + if i == j { 0.3 } else { 0.0 };
            }
        }
        let (d, u) = sym_eigen(a).unwrap();
        for i in 0..6 {
            for r in 0..6 {
                let au: f64 = (0..6).map(|k| a[r][k] * u[k][i]).sum();
                assert!((au - d[i] * u[r][i]).abs() < 1e-13, "vector {i}, row {r}");
            }
        }
    }
}
