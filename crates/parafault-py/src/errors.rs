//! The package's exceptions and the mapping of library errors onto them.
//!
//! All three subclass `ValueError` (each is bad input of some kind, the CLI's exit code
//! 2); their messages are the library's `Display` texts, the ones the CLI prints.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

create_exception!(
    parafault,
    ModelError,
    PyValueError,
    "A model name that is no built-in and no readable file, or a model file that does not validate (the message names the key)."
);
create_exception!(
    parafault,
    InputError,
    PyValueError,
    "A bad argument: wrong length, NaN or infinite value, a leg or joint that does not exist, a bad grid or option."
);
create_exception!(
    parafault,
    KinematicsError,
    PyValueError,
    "A pose out of reach of a leg, or reachable only with a joint outside its range."
);

/// `InputError` with this message.
pub fn input(msg: impl Into<String>) -> PyErr {
    InputError::new_err(msg.into())
}

/// `ModelError` from the library's model error.
pub fn model(e: parafault::model::ModelError) -> PyErr {
    ModelError::new_err(e.to_string())
}

/// Any other library error on user input (recovery, singularity analysis): `InputError`.
pub fn other(e: impl std::fmt::Display) -> PyErr {
    InputError::new_err(e.to_string())
}

/// `KinematicsError` from an inverse-kinematics error, the message prefixed with the
/// argument that held the pose; a wrong-length or non-finite input is an `InputError`.
pub fn kinematics_at(arg: &str, e: parafault::leg::KinematicsError) -> PyErr {
    use parafault::leg::KinematicsError as K;
    let msg = format!("{arg}: {e}");
    match e {
        K::WrongLength { .. } | K::NonFinite { .. } => InputError::new_err(msg),
        _ => KinematicsError::new_err(msg),
    }
}
