//! `Robot.inspect`: sec. 3.2-3.3 at one pose through the façade's `Robot::inspect` (leg
//! singular values, rank, condition, V_perp; the stacked constraints N_i^T of note 4 and
//! the eq. 1 Jacobian; the measures of every failure set of up to k joints), handed back
//! as the object of `parafault inspect --json` (the report's serde serialisation).

use parafault::robot::{InspectionReport, WrenchSurvey};
use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;

use crate::robot::to_py;

/// The result of `Robot.inspect`: the object of `parafault inspect --json`; its keys
/// (`legs`, `manipulator`, `worst_single_failure_sigma_min`,
/// `min_single_failure_relative_manipulability`) are also attributes.
#[pyclass(frozen, module = "parafault")]
pub struct Inspection {
    data: Py<PyAny>,
}

impl Inspection {
    /// The Python object of a report.
    pub fn new(
        py: Python<'_>,
        report: &InspectionReport,
        survey: Option<&WrenchSurvey>,
    ) -> PyResult<Self> {
        let data = to_py(py, report)?;
        if let Some(s) = survey {
            data.set_item("wrench_survey", to_py(py, s)?)?;
        }
        Ok(Inspection {
            data: data.unbind(),
        })
    }
}

#[pymethods]
impl Inspection {
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.data
            .bind(py)
            .get_item(name)
            .map_err(|_| PyAttributeError::new_err(format!("Inspection has no attribute '{name}'")))
    }

    /// A deep copy of the object of `parafault inspect --json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("copy")?
            .call_method1("deepcopy", (self.data.bind(py),))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = self.data.bind(py);
        let legs = d.get_item("legs")?.len()?;
        let w = d.get_item("worst_single_failure_sigma_min")?;
        Ok(format!(
            "Inspection(legs={legs}, worst_single_failure_sigma_min={w})"
        ))
    }
}
