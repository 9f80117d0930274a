//! The bounded problems of the statics (effort or tension limits) handed to `clarabel`,
//! a maintained pure-Rust interior-point solver for conic programs:
//!
//! `min 1/2 x^T P x + q^T x  s.t.  A_eq x = b_eq,  A_in x <= b_in`
//!
//! (a QP for the minimum-norm efforts within limits, an LP for the largest holdable
//! scale). Tolerances: clarabel's defaults, stated in [`SOLVER_TOLERANCE`]; a solution
//! is accepted at status `Solved` or `AlmostSolved` (reduced accuracy, 1e-5). The
//! matrices are tiny (at most 6 + 12 rows, 12 columns) and dense here; clarabel takes
//! them as compressed sparse columns.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// clarabel's feasibility and duality-gap tolerances (absolute and relative, its
/// defaults): constraints hold to about this times the size of the data.
pub const SOLVER_TOLERANCE: f64 = 1e-8;

/// What the solver found.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Outcome {
    /// An optimal point.
    Solved(DVector<f64>),
    /// No point satisfies the constraints.
    Infeasible,
    /// The objective is unbounded below on the feasible set.
    Unbounded,
    /// The solver stopped without an answer (iteration cap, numerical trouble).
    Failed(String),
}

/// Dense matrix -> compressed sparse columns (only the upper triangle when `upper`).
fn csc(a: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (mut r, mut c, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let x = a[(i, j)];
            if x != 0.0 && (!upper || i <= j) {
                r.push(i);
                c.push(j);
                v.push(x);
            }
        }
    }
    CscMatrix::new_from_triplets(a.nrows(), a.ncols(), r, c, v)
}

/// Solves `min 1/2 x^T P x + q^T x` s.t. `a_eq x = b_eq`, `a_in x <= b_in` (`p`
/// symmetric positive semidefinite, n x n; rows of `a_eq` / `a_in` may be zero in
/// number).
pub(crate) fn solve(
    p: &DMatrix<f64>,
    q: &DVector<f64>,
    a_eq: &DMatrix<f64>,
    b_eq: &DVector<f64>,
    a_in: &DMatrix<f64>,
    b_in: &DVector<f64>,
) -> Outcome {
    let n = q.len();
    let (ke, ki) = (a_eq.nrows(), a_in.nrows());
    let mut a = DMatrix::zeros(ke + ki, n);
    a.rows_mut(0, ke).copy_from(a_eq);
    a.rows_mut(ke, ki).copy_from(a_in);
    let mut b = Vec::with_capacity(ke + ki);
    b.extend(b_eq.iter());
    b.extend(b_in.iter());
    let mut cones = Vec::new();
    if ke > 0 {
        cones.push(SupportedConeT::ZeroConeT(ke));
    }
    if ki > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(ki));
    }
    let settings = match DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_feas(SOLVER_TOLERANCE)
        .tol_gap_abs(SOLVER_TOLERANCE)
        .tol_gap_rel(SOLVER_TOLERANCE)
        .build()
    {
        Ok(s) => s,
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    let mut solver = match DefaultSolver::new(
        &csc(p, true),
        q.as_slice(),
        &csc(&a, false),
        &b,
        &cones,
        settings,
    ) {
        Ok(s) => s,
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved
            if sol.x.iter().all(|x| x.is_finite()) =>
        {
            Outcome::Solved(DVector::from_column_slice(&sol.x))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Outcome::Infeasible
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Outcome::Unbounded,
        s => Outcome::Failed(format!("{s:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lp_and_infeasible_lp() {
        // max x0 + x1 s.t. x0 + 2 x1 = 2, 0 <= x <= 1 -> x = (1, 0.5).
        let p = DMatrix::zeros(2, 2);
        let q = DVector::from_vec(vec![-1.0, -1.0]);
        let a_eq = DMatrix::from_row_slice(1, 2, &[1.0, 2.0]);
        let b_eq = DVector::from_vec(vec![2.0]);
        let a_in = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, -1.0]);
        let b_in = DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0]);
        match solve(&p, &q, &a_eq, &b_eq, &a_in, &b_in) {
            Outcome::Solved(x) => {
                assert!(
                    (x[0] - 1.0).abs() < 1e-6 && (x[1] - 0.5).abs() < 1e-6,
                    "{x}"
                );
            }
            o => panic!("{o:?}"),
        }
        let b_eq = DVector::from_vec(vec![5.0]);
        assert_eq!(
            solve(&p, &q, &a_eq, &b_eq, &a_in, &b_in),
            Outcome::Infeasible
        );
    }
}
