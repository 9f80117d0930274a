//! Revolute groups that stand in for universal (U) and spherical (S) joints, and the
//! joint-parameter (gimbal) singularity of a spherical joint made of three revolutes,
//! kept apart from the leg singularities of sec. 3.2.
//!
//! A group is a run of two or more consecutive revolute joints of a leg whose axes meet
//! at one point: every joint after the first has origin zero, so all the axes pass
//! through the first one's origin (the model format's `type = "U"` and `"S"` give such
//! runs). Three revolutes reach every orientation, but their screws (eq. 3) become
//! dependent when the first and third axes line up (for orthogonal axes: the middle angle
//! at +-90 deg). A real spherical joint has no such configuration, so it is a
//! singularity of the joint parameters, not of the leg: [`joint_parameter_singularities`]
//! measures it per group, and [`ideal_jacobian6`] gives the leg Jacobian with every group
//! of three or more revolutes replaced by an ideal spherical joint (three rotations about
//! the base axes through its centre), whose rank tells the leg singularities proper.

use nalgebra::{DMatrix, Matrix6xX, Vector3};
use serde::Serialize;

use crate::joint::JointKind;
use crate::leg::Leg;
use crate::linalg::{singular_values, LinalgError, Tolerances};
use crate::screw::revolute_screw;

/// A run of consecutive revolute joints of a leg whose axes meet at one point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct RevoluteGroup {
    /// Index of the first joint of the run, from 0.
    pub first: usize,
    /// Number of joints: 2 (universal) or 3 or more (spherical).
    pub len: usize,
}

impl RevoluteGroup {
    /// Whether the group stands in for a spherical joint (three or more revolutes).
    pub fn is_spherical(&self) -> bool {
        self.len >= 3
    }

    /// Joint indices of the group.
    pub fn joints(&self) -> std::ops::Range<usize> {
        self.first..self.first + self.len
    }
}

/// The maximal runs of at least two consecutive revolute joints whose axes meet at one
/// point (every joint after the first with origin zero), in joint order.
pub fn revolute_groups(leg: &Leg) -> Vec<RevoluteGroup> {
    let mut out = Vec::new();
    let j = &leg.joints;
    let mut k = 0;
    while k < j.len() {
        if j[k].kind != JointKind::Revolute {
            k += 1;
            continue;
        }
        let mut end = k + 1;
        while end < j.len()
            && j[end].kind == JointKind::Revolute
            && j[end].origin == Vector3::zeros()
        {
            end += 1;
        }
        if end - k >= 2 {
            out.push(RevoluteGroup {
                first: k,
                len: end - k,
            });
        }
        k = end;
    }
    out
}

/// Joint-parameter singularity measure of one group at one configuration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointParameterSingularity {
    /// The group.
    pub group: RevoluteGroup,
    /// Names of its joints.
    pub joints: Vec<String>,
    /// Smallest singular value of the `3 x len` matrix of the group's unit axes in the
    /// base frame (the `min(len, 3)`-th): dimensionless, 1 for a U of orthogonal axes,
    /// `sqrt(1 - |sin s2|)` for an S of orthogonal axes (`s2` its middle angle), 0 at
    /// gimbal lock (first and third axes parallel).
    pub measure: f64,
    /// Whether `measure` is below the rank threshold of the tolerances (the group has
    /// lost a rotation: gimbal lock).
    pub singular: bool,
}

/// The joint-parameter singularity measure of every group of the leg at joint values
/// `q` (rad, m). A U group of two independent axes never locks (its measure stays at
/// its value at zero, 1 for orthogonal axes); an S group locks when the measure reaches 0.
///
/// # Errors
///
/// [`LinalgError`] when an SVD fails (non-finite joint values).
pub fn joint_parameter_singularities(
    leg: &Leg,
    q: &[f64],
    tol: &Tolerances,
) -> Result<Vec<JointParameterSingularity>, LinalgError> {
    let frames = leg.frames(q);
    revolute_groups(leg)
        .into_iter()
        .map(|g| {
            let axes = DMatrix::from_fn(3, g.len, |r, c| {
                let k = g.first + c;
                (frames.joints[k].rotation * leg.joints[k].axis.into_inner())[r]
            });
            let sv = singular_values(&axes)?;
            let measure = sv.get(g.len.min(3) - 1).copied().unwrap_or(0.0);
            Ok(JointParameterSingularity {
                group: g,
                joints: g.joints().map(|k| leg.joints[k].name.clone()).collect(),
                measure,
                singular: measure <= tol.rank_threshold(1.0),
            })
        })
        .collect()
}

/// The spatial leg Jacobian (`6 x l'`, screws at P in the base frame, eq. 3) with every
/// group of three or more revolutes replaced by an ideal spherical joint: three columns
/// `[e_k x (p - c); e_k]` for the base axes `e_k` through the group's centre `c`. Other
/// joints keep their columns, in order. Its rank is that of the leg with real spherical
/// joints: a drop is a leg singularity (sec. 3.2), not a joint-parameter one.
pub fn ideal_jacobian6(leg: &Leg, q: &[f64]) -> Matrix6xX<f64> {
    let frames = leg.frames(q);
    let j6 = leg.jacobian6_from(&frames);
    let p = frames.platform.translation.vector;
    let groups: Vec<RevoluteGroup> = revolute_groups(leg)
        .into_iter()
        .filter(RevoluteGroup::is_spherical)
        .collect();
    let mut cols: Vec<nalgebra::Vector6<f64>> = Vec::with_capacity(leg.len());
    let mut k = 0;
    while k < leg.len() {
        if let Some(g) = groups.iter().find(|g| g.first == k) {
            let c = frames.joints[k].translation.vector;
            for e in [Vector3::x(), Vector3::y(), Vector3::z()] {
                cols.push(revolute_screw(&e, &c, &p));
            }
            k += g.len;
        } else {
            cols.push(j6.column(k).into_owned());
            k += 1;
        }
    }
    Matrix6xX::from_columns(&cols)
}

/// Smallest of the `m` singular values of the leg with ideal spherical joints
/// ([`ideal_jacobian6`], task rows of dimension `M`): 0 at a leg singularity (sec. 3.2).
/// Units mix m and 1 as the Jacobian's columns do.
///
/// # Errors
///
/// [`LinalgError`] when an SVD fails (non-finite joint values).
pub fn leg_sigma_min<const M: usize>(leg: &Leg, q: &[f64]) -> Result<f64, LinalgError> {
    let j = crate::leg::select_rows::<M>(&ideal_jacobian6(leg, q));
    let d = DMatrix::from_column_slice(M, j.ncols(), j.as_slice());
    let sv = singular_values(&d)?;
    Ok(if j.ncols() < M {
        0.0
    } else {
        sv.get(M - 1).copied().unwrap_or(0.0)
    })
}
