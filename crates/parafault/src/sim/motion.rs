//! The platform's actual motion when every driven joint's velocity is given (note 4 of
//! `docs/paper-values.md`, eq. 3).
//!
//! Per leg `i`, split the joints into driven ones `D` (active joints at their command,
//! failed joints at their failure velocity) and free ones `P` (passive joints and active
//! joints that failed `free`). The leg allows the platform twist `V` when
//! `V - J_D q_dot_D` lies in the range of `J_P`; with `N_i` an orthonormal basis of the
//! left null space of `J_P`, `N_i^T V = N_i^T J_D q_dot_D`. Stacked over the legs,
//! `A V = b` (`K x M`). The platform takes the minimum-norm least-squares solution
//! `V = A^+ b`; the residual `|A V - b|` (m/s and rad/s mixed, the rows of `N_i^T` being
//! unit vectors) says how hard the legs fight each other (a rigid mechanism would bind),
//! and the null space of `A` holds the directions no joint controls. The free joints of
//! each leg then move at `q_dot_P = J_P^+ (V - J_D q_dot_D)`.

use nalgebra::{DMatrix, DVector};

use crate::leg::LegJacobian;
use crate::linalg::{kth_singular_value, left_null_space, pinv, LinalgError, Tolerances};
use crate::screw::Twist;

struct LegParts<const M: usize> {
    free: Vec<usize>,
    jp: DMatrix<f64>,
    driven_twist: Twist<M>,
}

/// Velocity of every joint of a leg: `Some(v)` for a driven joint, `None` for a free one.
pub type DrivenRates = Vec<Option<f64>>;

/// The platform's motion and every joint's velocity.
#[derive(Clone, Debug, PartialEq)]
pub struct PlatformMotion<const M: usize> {
    /// Platform twist at P in the base frame, `V = A^+ b` (m/s, rad/s).
    pub twist: Twist<M>,
    /// Velocity of every joint, per leg, in joint order (rad/s or m/s).
    pub joint_rates: Vec<DVector<f64>>,
    /// Binding residual `|A V - b|_2`: zero when all legs agree on `V`.
    pub residual: f64,
    /// Orthonormal basis of the twist directions no driven joint fixes (`M x k`, the
    /// null space of `A`); the platform takes zero velocity along them.
    pub uncontrolled: DMatrix<f64>,
    /// The `M`-th singular value of `A` (0 when `A` has fewer rows): how far the driven
    /// joints are from losing control of the platform (an actuation singularity).
    pub sigma_min: f64,
}

impl<const M: usize> PlatformMotion<M> {
    /// Number of uncontrolled twist directions.
    pub fn uncontrolled_count(&self) -> usize {
        self.uncontrolled.ncols()
    }
}

/// Solves the stacked constraints for the platform twist and the free joints' velocities.
///
/// `jacobians[i]` is leg `i`'s Jacobian (`M x l_i`, eq. 3) and `driven[i]` the velocity of
/// each of its joints (`None` = free). Returns an error only for non-finite input.
///
/// # Errors
///
/// [`LinalgError`] when an SVD fails (non-finite input).
pub fn platform_motion<const M: usize>(
    jacobians: &[LegJacobian<M>],
    driven: &[DrivenRates],
    tol: &Tolerances,
) -> Result<PlatformMotion<M>, LinalgError> {
    let mut parts: Vec<LegParts<M>> = Vec::with_capacity(jacobians.len());
    let mut rows: Vec<DMatrix<f64>> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    for (j, d) in jacobians.iter().zip(driven) {
        let free: Vec<usize> = (0..j.ncols())
            .filter(|&k| d.get(k).copied().flatten().is_none())
            .collect();
        let mut driven_twist = Twist::<M>::zeros();
        for k in 0..j.ncols() {
            if let Some(v) = d.get(k).copied().flatten() {
                driven_twist += j.column(k) * v;
            }
        }
        let jp = DMatrix::from_fn(M, free.len(), |r, c| j[(r, free[c])]);
        let n = left_null_space(&jp, tol)?;
        let nt = n.transpose();
        let b = &nt * DVector::from_column_slice(driven_twist.as_slice());
        rhs.extend(b.iter());
        rows.push(nt);
        parts.push(LegParts {
            free,
            jp,
            driven_twist,
        });
    }
    let k: usize = rows.iter().map(|r| r.nrows()).sum();
    let mut a = DMatrix::zeros(k, M);
    let mut r0 = 0;
    for r in &rows {
        a.rows_mut(r0, r.nrows()).copy_from(r);
        r0 += r.nrows();
    }
    let b = DVector::from_vec(rhs);
    let g = pinv(&a, tol)?;
    let v = &g.inverse * &b;
    let residual = (&a * &v - &b).norm();
    let sigma_min = kth_singular_value(&g.singular_values, M);
    let uncontrolled = left_null_space(&a.transpose(), tol)?;
    let twist = Twist::<M>::from_column_slice(v.as_slice());
    let mut joint_rates = Vec::with_capacity(parts.len());
    for (p, d) in parts.iter().zip(driven) {
        let mut q = DVector::from_iterator(d.len(), d.iter().map(|x| x.unwrap_or(0.0)));
        if !p.free.is_empty() {
            let rest = DVector::from_column_slice((twist - p.driven_twist).as_slice());
            let qp = pinv(&p.jp, tol)?.inverse * rest;
            for (c, &kk) in p.free.iter().enumerate() {
                q[kk] = qp[c];
            }
        }
        joint_rates.push(q);
    }
    Ok(PlatformMotion {
        twist,
        joint_rates,
        residual,
        uncontrolled,
        sigma_min,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3x4;

    fn leg(j: Matrix3x4<f64>) -> LegJacobian<3> {
        LegJacobian::<3>::from_column_slice_generic(
            nalgebra::Const::<3>,
            nalgebra::Dyn(4),
            j.as_slice(),
        )
    }

    #[test]
    fn serial_leg_with_all_joints_driven_gives_j_q_dot() {
        // Eq. 25 with every joint driven: V = J q_dot (no passive joint, N = I).
        let j = leg(Matrix3x4::new(
            1.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.25, 0.0, 1.0, 0.0, 1.0,
        ));
        let q = [0.5, 0.571, 0.5, -0.571];
        let m = platform_motion(
            std::slice::from_ref(&j),
            &[q.iter().map(|&x| Some(x)).collect()],
            &Tolerances::default(),
        )
        .unwrap();
        let expect = &j * DVector::from_column_slice(&q);
        assert!((m.twist - expect).amax() < 1e-12);
        assert!(m.residual < 1e-12);
        assert_eq!(m.uncontrolled_count(), 0);
    }

    #[test]
    fn all_free_leaves_every_direction_uncontrolled() {
        let j = leg(Matrix3x4::new(
            1.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.25, 0.0, 1.0, 0.0, 1.0,
        ));
        let m = platform_motion(&[j], &[vec![None; 4]], &Tolerances::default()).unwrap();
        assert_eq!(m.uncontrolled_count(), 3);
        assert!(m.twist.amax() < 1e-15);
    }
}
