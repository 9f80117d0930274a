//! Python values <-> engine values: vectors of a given length (sequence or numpy array),
//! leg and joint references by number (from 1) or name, numpy arrays out.
//!
//! Every error is an `InputError` naming the keyword argument, as the CLI's messages name
//! the flag.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use parafault::leg::Leg;
use parafault::reference::{self, RefError};
use pyo3::prelude::*;

use crate::errors::input;

/// A vector of finite `float`s from a sequence or a 1-D numpy array. `n = 0`: any length.
/// `what` describes the expected content (as the CLI's messages do).
pub fn vector(arg: &str, obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        a.as_array().iter().copied().collect()
    } else {
        obj.extract::<Vec<f64>>().map_err(|_| {
            input(format!(
                "{arg}: expected a sequence of numbers ({what}), got {}",
                type_name(obj)
            ))
        })?
    };
    if n != 0 && v.len() != n {
        return Err(input(format!(
            "{arg}: expected {n} numbers ({what}), got {}",
            v.len()
        )));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(input(format!(
            "{arg}: {x} is not a finite number (expected {what})"
        )));
    }
    Ok(v)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".into())
}

/// What a pose of task dimension `m` holds, for messages.
pub fn pose_what(m: usize, degrees: bool) -> &'static str {
    match (m == 3, degrees) {
        (true, false) => "px, py, phi in m, m, rad",
        (true, true) => "px, py, phi in m, m, degrees",
        (false, false) => "x, y, z, roll, pitch, yaw in m and rad",
        (false, true) => "x, y, z, roll, pitch, yaw in m and degrees",
    }
}

/// What a twist of task dimension `m` holds, for messages.
pub fn twist_what(m: usize) -> &'static str {
    if m == 3 {
        "vx, vy, wz in m/s, m/s, rad/s"
    } else {
        "vx, vy, vz, wx, wy, wz in m/s and rad/s"
    }
}

/// Task coordinates of a pose in radians: `degrees = true` converts the angles (the last
/// one planar, the last three spatial) exactly as the CLI's `--pose` does.
pub fn pose_coords(obj: &Bound<'_, PyAny>, m: usize, degrees: bool) -> PyResult<Vec<f64>> {
    let mut v = vector("pose", obj, m, pose_what(m, degrees))?;
    if degrees {
        let from = if m == 3 { 2 } else { 3 };
        for x in &mut v[from..] {
            *x = x.to_radians();
        }
    }
    Ok(v)
}

/// A leg given by number (from 1) or name: its index
/// ([`parafault::reference::parse_leg`]).
pub fn leg_index(arg: &str, legs: &[Leg], text: &str) -> PyResult<usize> {
    reference::parse_leg(legs, text).map_err(|e| input(format!("{arg}: {e}")))
}

/// A leg argument that is an `int` (from 1) or a `str` (number or name).
pub fn leg_arg(arg: &str, legs: &[Leg], obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    if let Ok(n) = obj.extract::<i64>() {
        return leg_index(arg, legs, &n.to_string());
    }
    let s: String = obj
        .extract()
        .map_err(|_| input(format!("{arg}: a leg is an int (from 1) or a leg name")))?;
    leg_index(arg, legs, &s)
}

/// A `"LEG.JOINT"` key (or `"JOINT"` with a default leg): (leg index, joint index), by
/// [`parafault::reference::parse_joint_ref`].
pub fn joint_key(
    arg: &str,
    legs: &[Leg],
    key: &str,
    default_leg: Option<usize>,
) -> PyResult<(usize, usize)> {
    match reference::parse_joint_ref(legs, key, default_leg) {
        Ok(r) => Ok((r.leg, r.joint)),
        Err(RefError::NoLeg { key }) => Err(input(format!(
            "{arg}: '{key}' names no leg: write \"LEG.JOINT\" (e.g. \"1.{key}\") or give leg="
        ))),
        Err(e) => Err(input(format!("{arg}: {e}"))),
    }
}

/// A 1-D `float64` array.
pub fn array1<'py>(py: Python<'py>, xs: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, xs)
}

/// A 2-D `float64` array of `rows x cols` from row-major data.
pub fn array2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: &[f64],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}
