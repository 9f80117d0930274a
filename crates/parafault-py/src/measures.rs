//! `parafault.failure_measures(J, k, twist=None)`: the per-failure-set measures of
//! `inspect` (sec. 3.2-3.3: rank of J_f eq. 7, sigma_min, relative manipulability
//! r = sqrt(det(J_f J_f^T) / det(J J^T)), with a twist the verdict and |V_perp| of eq. 14)
//! on any user Jacobian, one that no model file describes.

use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use parafault::leg::LegJacobian;
use parafault::linalg::Tolerances;
use parafault::nalgebra::SVector;
use parafault::singularity::{failure_measures as measures_m, FailureMeasure};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors;

/// Largest task dimension accepted: a twist has at most 6 components.
const MAX_ROWS: usize = 6;

fn run<const M: usize>(
    data: &[f64],
    cols: usize,
    k: usize,
    twist: Option<&[f64]>,
    tol: &Tolerances,
) -> Result<Vec<FailureMeasure>, parafault::singularity::SingularityError> {
    // data is row-major m x n
    let j = LegJacobian::<M>::from_fn(cols, |r, c| data[r * cols + c]);
    let v = twist.map(SVector::<f64, M>::from_column_slice);
    measures_m(&j, k, v.as_ref(), tol)
}

/// Number of failure sets of 1 up to `k` joints among `n`: sum of C(n, i), checked.
fn set_count(n: usize, k: usize) -> Option<usize> {
    let mut total: usize = 0;
    let mut c: usize = 1; // C(n, 0)
    for i in 1..=k.min(n) {
        // C(n, i) = C(n, i - 1) * (n - i + 1) / i, exact at every step
        c = c.checked_mul(n - i + 1)? / i;
        total = total.checked_add(c)?;
    }
    Some(total)
}

/// The measures of every failure set of 1 up to `k` locked joints of the `m x n`
/// Jacobian `J` (m <= 6 rows; columns are joints), in the order of `inspect`: single
/// joints first, then pairs in lexicographic order, ... Returns a list of dicts
/// `{"joints" (from 1), "rank", "sigma_min", "relative_manipulability", "verdict",
/// "v_perp_norm"}` (the last two None without `twist`). The GIL is released while the
/// sets are evaluated.
#[pyfunction]
#[pyo3(signature = (jacobian, k, twist=None))]
pub fn failure_measures<'py>(
    py: Python<'py>,
    jacobian: &Bound<'py, PyAny>,
    k: usize,
    twist: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let bad = || errors::input("jacobian: expected a 2-D array of numbers (m x n, m <= 6)");
    // any array-like (nested lists, int arrays): numpy.asarray(jacobian, dtype=float64)
    let arr = py
        .import("numpy")?
        .call_method1("asarray", (jacobian, "float64"))
        .map_err(|_| bad())?;
    let a: PyReadonlyArray2<'py, f64> = arr.extract().map_err(|_| bad())?;
    let (m, n) = (a.shape()[0], a.shape()[1]);
    if m == 0 || m > MAX_ROWS || n == 0 {
        return Err(errors::input(format!(
            "jacobian: shape ({m}, {n}): expected 1 to {MAX_ROWS} rows (twist components) and at least one column (joint)"
        )));
    }
    let data: Vec<f64> = a.as_array().iter().copied().collect(); // row-major (logical order)
    if data.iter().any(|x| !x.is_finite()) {
        return Err(errors::input("jacobian: has a NaN or infinite entry"));
    }
    const MAX_SETS: usize = 10_000_000;
    match set_count(n, k) {
        Some(c) if c <= MAX_SETS => {}
        _ => {
            return Err(errors::input(format!(
                "k: {k} gives more than {MAX_SETS} failure sets of {n} joints; lower k"
            )))
        }
    }
    let v = twist
        .map(|t| convert::vector("twist", t, m, "one component per Jacobian row"))
        .transpose()?;
    let tol = Tolerances::default();
    let res = py.detach(|| {
        let t = v.as_deref();
        match m {
            1 => run::<1>(&data, n, k, t, &tol),
            2 => run::<2>(&data, n, k, t, &tol),
            3 => run::<3>(&data, n, k, t, &tol),
            4 => run::<4>(&data, n, k, t, &tol),
            5 => run::<5>(&data, n, k, t, &tol),
            _ => run::<6>(&data, n, k, t, &tol),
        }
    });
    let res = res.map_err(errors::other)?;
    let out = PyList::empty(py);
    for f in &res {
        out.append(measure_dict(py, f)?)?;
    }
    Ok(out)
}

/// One failure set as the dict of `inspect --json` (joints from 1).
pub fn measure_dict<'py>(py: Python<'py>, f: &FailureMeasure) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let joints: Vec<usize> = f.joints.iter().map(|j| j + 1).collect();
    d.set_item("joints", joints)?;
    d.set_item("rank", f.rank)?;
    d.set_item("sigma_min", f.sigma_min)?;
    d.set_item("relative_manipulability", f.relative_manipulability)?;
    d.set_item("verdict", f.verdict.map(|v| v.as_str()))?;
    d.set_item("v_perp_norm", f.v_perp_norm)?;
    Ok(d)
}
