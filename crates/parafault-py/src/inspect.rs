//! `Robot.inspect`: sec. 3.2-3.3 at one pose through `parafault::singularity::inspect`
//! (leg singular values, rank, condition, V_perp; the stacked constraints N_i^T of note 4
//! and the eq. 1 Jacobian; the measures of every failure set of up to k joints), handed
//! back as the object of `parafault inspect --json`.

use parafault::manipulator::{Configuration as Config, Manipulator};
use parafault::nalgebra::{Dim, Matrix, RawStorage, SVector};
use parafault::singularity::inspect;
use parafault::spherical::{joint_parameter_singularities, leg_sigma_min};
use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors;
use crate::measures::measure_dict;

/// The result of `Robot.inspect`: the object of `parafault inspect --json`; its keys
/// (`legs`, `manipulator`, `worst_single_failure_sigma_min`,
/// `min_single_failure_relative_manipulability`) are also attributes.
#[pyclass(frozen, module = "parafault")]
pub struct Inspection {
    data: Py<PyDict>,
}

/// A finite number, None for infinity (a singular leg's condition number, a worst case
/// over no failure set), as the CLI's JSON has it.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// The inspection dict at a solved configuration.
pub fn inspect_m<'py, const M: usize>(
    py: Python<'py>,
    robot: &Manipulator<M>,
    config: &Config,
    twist: Option<&[f64]>,
    k: usize,
) -> PyResult<Inspection> {
    let max_l = robot.legs().iter().map(|l| l.len()).max().unwrap_or(0);
    if k > max_l {
        return Err(errors::input(format!(
            "failures: {k} is more joints than a leg has (at most {max_l})"
        )));
    }
    let v = twist.map(SVector::<f64, M>::from_column_slice);
    let p = inspect(robot, config, v.as_ref(), k).map_err(errors::other)?;
    let legs = PyList::empty(py);
    for l in &p.legs {
        let d = PyDict::new(py);
        d.set_item("leg", l.leg + 1)?;
        d.set_item("q", config.q[l.leg].as_slice().to_vec())?;
        d.set_item("jacobian", rows(&l.jacobian))?;
        d.set_item("singular_values", l.singularity.singular_values.clone())?;
        d.set_item("rank", l.singularity.rank)?;
        d.set_item("condition", finite(l.singularity.condition))?;
        d.set_item("singular", l.singularity.singular)?;
        d.set_item(
            "v_perp",
            l.singularity.v_perp.as_ref().map(|v| v.as_slice().to_vec()),
        )?;
        let fs = PyList::empty(py);
        for f in &l.failures {
            fs.append(measure_dict(py, f)?)?;
        }
        d.set_item("failures", fs)?;
        // spatial legs with U/S groups: the joint-parameter singularity (issue 4)
        let leg = &robot.legs()[l.leg];
        let q = config.q[l.leg].as_slice();
        let groups =
            joint_parameter_singularities(leg, q, &robot.tolerances).map_err(errors::other)?;
        if !groups.is_empty() {
            let g = PyDict::new(py);
            let gs = PyList::empty(py);
            for x in &groups {
                let e = PyDict::new(py);
                e.set_item("joints", x.joints.clone())?;
                e.set_item("measure", x.measure)?;
                e.set_item("singular", x.singular)?;
                gs.append(e)?;
            }
            g.set_item("groups", gs)?;
            g.set_item(
                "leg_sigma_min",
                leg_sigma_min::<M>(leg, q).map_err(errors::other)?,
            )?;
            d.set_item("joint_parameter_singularity", g)?;
        }
        legs.append(d)?;
    }
    let c = &p.control;
    let man = PyDict::new(py);
    man.set_item("constraints", rows(&c.constraints))?;
    man.set_item("singular_values", c.singular_values.as_slice().to_vec())?;
    man.set_item("rank", c.rank)?;
    man.set_item("controlled", c.controlled)?;
    man.set_item("jacobian", c.jacobian.as_ref().map(rows))?;
    man.set_item("allows_twist", p.allows_twist)?;
    let d = PyDict::new(py);
    d.set_item("legs", legs)?;
    d.set_item("manipulator", man)?;
    d.set_item(
        "worst_single_failure_sigma_min",
        finite(p.worst_single_failure_sigma_min),
    )?;
    d.set_item(
        "min_single_failure_relative_manipulability",
        finite(p.min_single_failure_relative_manipulability),
    )?;
    Ok(Inspection { data: d.unbind() })
}

#[pymethods]
impl Inspection {
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.data.bind(py).get_item(name)?.ok_or_else(|| {
            PyAttributeError::new_err(format!("Inspection has no attribute '{name}'"))
        })
    }

    /// A deep copy of the object of `parafault inspect --json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("copy")?
            .call_method1("deepcopy", (self.data.bind(py),))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = self.data.bind(py);
        let legs = d
            .get_item("legs")?
            .map(|l| l.len())
            .transpose()?
            .unwrap_or(0);
        let w = d.get_item("worst_single_failure_sigma_min")?;
        Ok(format!(
            "Inspection(legs={legs}, worst_single_failure_sigma_min={})",
            w.map(|x| x.to_string()).unwrap_or_default()
        ))
    }
}
