//! Wrench sets (issue 14, "a box or set of wrenches such as gravity plus a disturbance
//! box"): is every wrench of a set held within the effort or tension bounds, and how far
//! may the set grow about its centre?
//!
//! # The set
//!
//! A [`WrenchSet`] is a centre `W0` (N, N m; at P, base frame, the wrench the legs exert
//! on the platform) plus a box of disturbances `|d_k| <= b_k` per component (`b_k >= 0`)
//! and optionally an explicit list of further wrenches: the set is the convex hull of the
//! box vertices `W0 + sum_k (+-b_k) e_k` and the listed wrenches.
//!
//! # Why the vertices suffice (convexity)
//!
//! With the failures in force, the wrenches the actuators can hold are
//!
//! `A = { E x : g_fix x = T, lo <= g_h x <= hi, jammed cables g x <= 0 }`
//!
//! (`E`, `g` of the module [`super`]; without failures and for a non-redundant design
//! `A = { H e : e_min <= e <= e_max }`, the image of the effort or tension box under the
//! wrench map `H = -J^T` of eq. 1, a zonotope for cables; without bounds an affine
//! subspace). `A` is the linear image of a convex polyhedron, hence convex: if every
//! vertex of the set is in `A`, so is every convex combination of them, i.e. the whole
//! box (the efforts of a convex combination of wrenches are the same combination of the
//! vertex efforts, within the same bounds). So a box is held iff its vertices are: `2^m`
//! of them (8 planar, 64 spatial; `2^k` with `k` the components of non-zero `b_k`,
//! duplicates skipped), each decided by the QP of [`super::statics`].
//!
//! # The scale
//!
//! The largest `s >= 0` with `W0 + s (S - W0)` held (the set grown or shrunk about its
//! centre) is `min_j s_j`, `s_j = max { s : W0 + s d_j in A }` with `d_j = p_j - W0` for
//! each vertex or listed wrench `p_j`: by convexity `{ s : W0 + s d_j in A }` is an
//! interval containing 0 when `W0` is held, and the grown set is held iff all its
//! vertices are. Each `s_j` is an LP solved by clarabel (no bisection; accuracy
//! [`super::SOLVER_TOLERANCE`]). It is `None` when every ray is held for all `s`
//! (unbounded) or when `W0` itself is not held ([`WrenchSetResult::centre_feasible`]).

use nalgebra::{DVector, SVector};

use super::{statics_rays, Ray, StaticFailure, StaticsError, StaticsOptions, WrenchVerdict};
use crate::manipulator::{Configuration, Manipulator};

/// A set of required platform wrenches: a centre, a box about it and listed wrenches.
#[derive(Clone, Debug, PartialEq)]
pub struct WrenchSet<const M: usize> {
    /// Centre `W0` (N, N m; at P, base frame), e.g. minus the payload's weight.
    pub centre: SVector<f64, M>,
    /// Box half-widths `b_k >= 0` per component (N, N m): disturbances `|d_k| <= b_k`.
    pub half_widths: SVector<f64, M>,
    /// Further wrenches of the set (absolute, not relative to the centre).
    pub extra: Vec<SVector<f64, M>>,
}

impl<const M: usize> WrenchSet<M> {
    /// The set `W0 + box(b)`, checked: finite, `b_k >= 0`.
    ///
    /// # Errors
    ///
    /// [`StaticsError::NonFinite`] for a NaN or infinite value, [`StaticsError::BadBox`]
    /// for a negative half-width.
    pub fn new(
        centre: SVector<f64, M>,
        half_widths: SVector<f64, M>,
        extra: Vec<SVector<f64, M>>,
    ) -> Result<Self, StaticsError> {
        if centre.iter().any(|x| !x.is_finite()) {
            return Err(StaticsError::NonFinite { what: "wrench" });
        }
        if extra.iter().flat_map(|w| w.iter()).any(|x| !x.is_finite()) {
            return Err(StaticsError::NonFinite {
                what: "a listed wrench",
            });
        }
        if let Some(k) = half_widths
            .iter()
            .position(|b| !(b.is_finite() && *b >= 0.0))
        {
            return Err(StaticsError::BadBox {
                component: k,
                value: half_widths[k],
            });
        }
        Ok(WrenchSet {
            centre,
            half_widths,
            extra,
        })
    }

    /// The offsets `d_j = p_j - W0` of the distinct box vertices (components with
    /// `b_k = 0` add no vertex; vertex order: bit `k` of the index set = `+b_k`, first
    /// vertex all `-b_k`) followed by the listed wrenches.
    pub fn offsets(&self) -> Vec<SVector<f64, M>> {
        let free: Vec<usize> = (0..M).filter(|&k| self.half_widths[k] > 0.0).collect();
        let mut out = Vec::with_capacity((1usize << free.len()) + self.extra.len());
        for bits in 0..(1usize << free.len()) {
            let mut d = SVector::<f64, M>::zeros();
            for (n, &k) in free.iter().enumerate() {
                let b = self.half_widths[k];
                d[k] = if bits >> n & 1 == 1 { b } else { -b };
            }
            out.push(d);
        }
        out.extend(self.extra.iter().map(|w| w - self.centre));
        out
    }

    /// The vertices `W0 + d_j` of [`WrenchSet::offsets`].
    pub fn vertices(&self) -> Vec<SVector<f64, M>> {
        self.offsets().iter().map(|d| self.centre + d).collect()
    }
}

/// One vertex of a wrench set and its statics.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexResult {
    /// Index into [`WrenchSet::vertices`].
    pub index: usize,
    /// The vertex wrench (N, N m).
    pub wrench: Vec<f64>,
    /// Verdict without bounds ([`super::Statics::verdict`]).
    pub verdict: WrenchVerdict,
    /// Held within the bounds ([`super::Statics::feasible`]).
    pub feasible: bool,
    /// Largest scale of the vertex wrench held ([`super::Statics::scale`]).
    pub scale: Option<f64>,
}

/// The verdict for a whole wrench set.
#[derive(Clone, Debug, PartialEq)]
pub struct WrenchSetResult {
    /// Every vertex held within the bounds: the whole set is (module docs).
    pub feasible: bool,
    /// The centre `W0` held within the bounds.
    pub centre_feasible: bool,
    /// Number of vertices evaluated (distinct box vertices plus listed wrenches).
    pub vertices: usize,
    /// The first vertex not held, or (all held) the one of smallest scale (a `None`
    /// scale, unbounded, counts as infinite; ties: the first).
    pub worst_vertex: VertexResult,
    /// Largest `s >= 0` with `W0 + s (S - W0)` held (module docs); `None` when every
    /// `s` is held or `W0` is not.
    pub box_scale: Option<f64>,
}

/// The statics of the wrench set `set` at `config` with `failures` and `options` (as
/// [`super::statics`]): each vertex's QP, then one LP per vertex ray for the scale.
///
/// # Errors
///
/// [`StaticsError`] as [`super::statics`].
pub fn wrench_set<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    set: &WrenchSet<M>,
    failures: &[StaticFailure],
    options: &StaticsOptions,
) -> Result<WrenchSetResult, StaticsError> {
    let offsets = set.offsets();
    let mut worst: Option<VertexResult> = None;
    let mut feasible = true;
    for (index, d) in offsets.iter().enumerate() {
        let v = set.centre + d;
        let s = super::statics_with(m, config, &v, failures, options, false)?;
        let r = VertexResult {
            index,
            wrench: v.as_slice().to_vec(),
            verdict: s.verdict,
            feasible: s.feasible,
            scale: s.scale,
        };
        let worse = match &worst {
            None => true,
            Some(w) if !w.feasible => false,
            Some(_) if !r.feasible => true,
            Some(w) => r.scale.unwrap_or(f64::INFINITY) < w.scale.unwrap_or(f64::INFINITY),
        };
        feasible &= r.feasible;
        if worse {
            worst = Some(r);
        }
    }
    let rays: Vec<DVector<f64>> = offsets
        .iter()
        .map(|d| DVector::from_column_slice(d.as_slice()))
        .collect();
    let (centre, rays) = statics_rays(m, config, &set.centre, failures, options, false, &rays)?;
    let mut box_scale = None;
    if centre.feasible {
        for r in rays {
            if let Ray::Scale(s) = r {
                box_scale = Some(box_scale.map_or(s, |b: f64| b.min(s)));
            }
        }
    }
    let worst_vertex = worst.unwrap_or_else(|| VertexResult {
        index: 0,
        wrench: set.centre.as_slice().to_vec(),
        verdict: centre.verdict,
        feasible: centre.feasible,
        scale: centre.scale,
    });
    Ok(WrenchSetResult {
        feasible,
        centre_feasible: centre.feasible,
        vertices: offsets.len(),
        worst_vertex,
        box_scale,
    })
}
