//! The Python package `parafault` (extension module `parafault._parafault`).
//!
//! A thin translation layer, Pinocchio / polars style: Python values in (sequences or
//! numpy arrays, dicts of failures), the engine computes, numpy `float64` arrays and
//! plain Python objects out. No mathematics lives here: every quantity comes from the
//! `parafault` library and keeps its equation number (eq. 3 leg Jacobians, eq. 4-16
//! recovery, sec. 3.2-3.3 measures).
//!
//! Conventions (those of the library and the CLI's JSON): twists at the platform point P
//! in the base frame, linear part first; SI units and radians (degrees only where a
//! keyword says so); legs and joints numbered from 1 wherever a person names them.
//!
//! Errors: `ModelError` (unknown model, bad model file), `InputError` (bad argument:
//! wrong length, NaN, unknown joint), `KinematicsError` (unreachable pose, out of range),
//! all subclasses of `ValueError`, with the CLI's messages. A Rust panic would surface as
//! `pyo3_runtime.PanicException`; none is reachable (it would be a bug).

use pyo3::prelude::*;

mod convert;
mod errors;
mod inspect;
mod map;
mod measures;
mod robot;
mod sim;

/// The extension module; the package `parafault` re-exports it.
#[pymodule]
fn _parafault(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // Resolve numpy's C API now: the numpy crate looks it up on first use and panics if
    // that import fails, e.g. when Ctrl-C lands in the middle of it inside a call
    // (regression test: test_example.py::test_ctrl_c_interrupts_map).
    py.import("numpy")?;
    let _ = numpy::PyArray1::<f64>::zeros(py, 0, false);
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("InputError", py.get_type::<errors::InputError>())?;
    m.add("KinematicsError", py.get_type::<errors::KinematicsError>())?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::Configuration>()?;
    m.add_class::<robot::Recovery>()?;
    m.add_class::<robot::LegRecovery>()?;
    m.add_class::<inspect::Inspection>()?;
    m.add_class::<map::MapResult>()?;
    m.add_class::<sim::Simulation>()?;
    m.add_function(wrap_pyfunction!(robot::load, m)?)?;
    m.add_function(wrap_pyfunction!(robot::models, m)?)?;
    m.add_function(wrap_pyfunction!(measures::failure_measures, m)?)?;
    m.add_function(wrap_pyfunction!(map::finish_dataset, m)?)?;
    m.add_function(wrap_pyfunction!(map::_check_map_size, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_POSES_UNFORCED", parafault_io::size::MAX_POSES_UNFORCED)?;
    Ok(())
}
