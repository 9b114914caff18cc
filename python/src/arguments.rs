//! Keyword arguments checked as the CLI checks its options: a whole number
//! in its range, or an output directory that names something, each error a
//! `ValueError` that names the argument and what it may be (never a bare
//! `OverflowError` from the conversion).

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};

/// `value` as a whole number in `low..=high`, or an error naming `name`
/// and the range.
pub fn whole_number(value: &Bound<'_, PyAny>, name: &str, low: u64, high: u64) -> PyResult<u64> {
    if !value.is_instance_of::<PyInt>() || value.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a whole number from {low} to {high}, got {}",
            value.get_type().name()?
        )));
    }
    let out_of_range = || {
        PyValueError::new_err(format!(
            "{name} must be a whole number from {low} to {high}, got {}",
            value.repr().map_or_else(|_| "?".into(), |r| r.to_string())
        ))
    };
    // i128 holds every u64 and every negative i64; a larger int is out of range.
    let v: i128 = value.extract().map_err(|_| out_of_range())?;
    if v < i128::from(low) || v > i128::from(high) {
        return Err(out_of_range());
    }
    Ok(v as u64)
}

/// [`whole_number`] of an optional argument.
pub fn optional_whole_number(
    value: Option<&Bound<'_, PyAny>>,
    name: &str,
    low: u64,
    high: u64,
) -> PyResult<Option<u64>> {
    value
        .filter(|v| !v.is_none())
        .map(|v| whole_number(v, name, low, high))
        .transpose()
}

/// `threads`: 1 to the simulator's limit of worker threads.
pub fn threads(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let max = mecanum_sim::simulation::runner::settings::MAX_THREADS as u64;
    Ok(optional_whole_number(value, "threads", 1, max)?.map(|n| n as usize))
}

/// An output directory argument: a non-empty path.
pub fn output_directory(out: &str, name: &str) -> PyResult<()> {
    if out.trim().is_empty() {
        return Err(PyValueError::new_err(format!(
            "{name} must name the output directory, got {out:?}"
        )));
    }
    Ok(())
}
