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

/// The exception of a façade error: `ModelError` for the model, `KinematicsError` for an
/// unreachable pose, `RuntimeError` for a solver that did not converge (not the user's
/// input), `InputError` for everything else.
pub fn robot(e: parafault::robot::RobotError) -> PyErr {
    robot_msg(e, None)
}

/// Like [`robot`], the message prefixed with the argument that held the pose.
pub fn robot_at(arg: &str, e: parafault::robot::RobotError) -> PyErr {
    robot_msg(e, Some(arg))
}

fn robot_msg(e: parafault::robot::RobotError, arg: Option<&str>) -> PyErr {
    use parafault::leg::KinematicsError as K;
    use parafault::limits::LimitsError;
    use parafault::robot::RobotError as R;
    let msg = match arg {
        Some(a) => format!("{a}: {e}"),
        None => e.to_string(),
    };
    match &e {
        R::Model(_) => ModelError::new_err(msg),
        R::Kinematics(K::WrongLength { .. } | K::NonFinite { .. }) => InputError::new_err(msg),
        R::Kinematics(_) => KinematicsError::new_err(msg),
        R::Limits {
            leg,
            source: LimitsError::NotConverged { .. },
        } => pyo3::exceptions::PyRuntimeError::new_err(format!(
            "recovery within limits on leg {}: {e}",
            leg + 1
        )),
        R::Limits { .. } => InputError::new_err(format!("limits: {msg}")),
        _ => InputError::new_err(msg),
    }
}
