//! `Robot.inspect`: sec. 3.2-3.3 at one pose through the façade's `Robot::inspect` (leg
//! singular values, rank, condition, V_perp; the stacked constraints N_i^T of note 4 and
//! the eq. 1 Jacobian; the measures of every failure set of up to k joints), handed back
//! as the object of `parafault inspect --json` (the report's serde serialisation), and
//! as the table of `parafault inspect` from `str()`.

use parafault::robot::{InspectionReport, WrenchSurvey};
use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;

use crate::robot::{to_py, Robot};

/// The reports of one inspection and the inputs that its table prints
/// ([`parafault_io::report::inspect`]).
pub struct InspectTable {
    /// The robot inspected.
    pub robot: Py<Robot>,
    /// Task coordinates of the pose (m, rad).
    pub pose: Vec<f64>,
    /// The required twist, if any (m/s, rad/s).
    pub twist: Option<Vec<f64>>,
    /// The largest failure set surveyed (joints).
    pub failures: usize,
    /// The report of `inspect`.
    pub report: InspectionReport,
    /// The statics survey of `wrench=`, if any.
    pub survey: Option<WrenchSurvey>,
}

/// The result of `Robot.inspect`: the object of `parafault inspect --json`; its keys
/// (`legs`, `manipulator`, `worst_single_failure_sigma_min`,
/// `min_single_failure_relative_manipulability`) are also attributes.
#[pyclass(frozen, module = "parafault")]
pub struct Inspection {
    data: Py<PyAny>,
    table: InspectTable,
}

impl Inspection {
    /// The Python object of a report.
    pub fn new(py: Python<'_>, table: InspectTable) -> PyResult<Self> {
        let data = to_py(py, &table.report)?;
        if let Some(s) = &table.survey {
            data.set_item("wrench_survey", to_py(py, s)?)?;
        }
        Ok(Inspection {
            data: data.unbind(),
            table,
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

    /// The table of `parafault inspect` for the same inputs (its standard output without
    /// the last newline).
    fn __str__(&self, py: Python<'_>) -> String {
        let t = &self.table;
        let text = parafault_io::report::inspect::table(
            &t.robot.bind(py).get().robot,
            &t.pose,
            t.twist.as_deref(),
            t.failures,
            &t.report,
            t.survey.as_ref(),
        );
        text.strip_suffix('\n').unwrap_or(&text).to_string()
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
