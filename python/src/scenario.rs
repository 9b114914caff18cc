//! `mecanum.Scenario`: a validated scenario, from a file, from text, or
//! another scenario with values replaced by key path.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{ScenarioError, scenario_error};

/// A validated scenario: the robot, plant, reference, drives, conditions and
/// the controllers it configures (the TOML file's tables).
#[pyclass(module = "mecanum", frozen)]
#[derive(Clone)]
pub struct Scenario {
    pub inner: mecanum_sim::Scenario,
}

/// The deepest nesting of lists and dicts an override value may have (a
/// scenario's deepest is 3): deeper, or a list that contains itself, is an
/// error, not a stack overflow.
const MAX_DEPTH: usize = 32;

/// A Python value as a TOML value (for overrides): bool, int, float, str,
/// and lists, tuples or dicts of them, nested at most [`MAX_DEPTH`] deep.
fn to_toml(value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    to_toml_at(value, 0)
}

fn to_toml_at(value: &Bound<'_, PyAny>, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(ScenarioError::new_err(format!(
            "an override value is nested more than {MAX_DEPTH} lists or dicts deep (or contains itself)"
        )));
    }
    let to_toml = |v: &Bound<'_, PyAny>| to_toml_at(v, depth + 1);
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        // A scenario's integers are TOML's, 64-bit signed.
        return value.extract().map(toml::Value::Integer).map_err(|_| {
            ScenarioError::new_err(format!(
                "{} is outside the whole numbers a scenario holds (-2^63 to 2^63 - 1)",
                value.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))
        });
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in dict.iter() {
            table.insert(k.extract()?, to_toml(&v)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = value.extract()?;
        return Ok(toml::Value::Array(
            items.iter().map(to_toml).collect::<PyResult<_>>()?,
        ));
    }
    // numpy scalars and arrays, and anything else with a float or list form.
    if let Ok(f) = value.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if value.hasattr("tolist")? {
        return to_toml_at(&value.call_method0("tolist")?, depth + 1);
    }
    Err(ScenarioError::new_err(format!(
        "an override value must be a number, string, bool or a list of them, got {}",
        value.get_type().name()?
    )))
}

#[pymethods]
impl Scenario {
    /// Parses and validates scenario TOML text; `name` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        mecanum_sim::Scenario::from_toml(text, name)
            .map(|inner| Scenario { inner })
            .map_err(|e| scenario_error(&e))
    }

    /// The scenario with values replaced by key path, as a sweep file's
    /// `[overrides]`: `{"robot.mass": 9.0, "simulation.dt": 1e-3}`.
    fn with_overrides(&self, overrides: &Bound<'_, PyDict>) -> PyResult<Self> {
        let pairs = override_pairs(overrides)?;
        self.inner
            .with_overrides(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))
            .map(|inner| Scenario { inner })
            .map_err(|e| ScenarioError::new_err(e.to_string()))
    }

    /// The scenario as TOML text (it reads back to the same scenario).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(|e| ScenarioError::new_err(e.to_string()))
    }

    /// The scenario's name (used in result file names).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The controllers it configures: names for `run(..., controller=...)`.
    #[getter]
    fn controllers(&self) -> Vec<String> {
        self.inner
            .controller_ids()
            .iter()
            .map(|c| c.to_string())
            .collect()
    }

    /// RK4 step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.simulation.dt
    }

    /// Horizon, s.
    #[getter]
    fn t_end(&self) -> f64 {
        self.inner.simulation.t_end
    }

    /// Wheel torque limit, N m.
    #[getter]
    fn torque_limit(&self) -> f64 {
        self.inner.actuator.torque_limit
    }

    /// The plant model: `wheel-space`, `rigid-body` or `design`.
    #[getter]
    fn plant(&self) -> &'static str {
        self.inner.plant.model.name()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, plant={:?}, dt={}, t_end={}, controllers={:?})",
            self.inner.name,
            self.inner.plant.model.name(),
            self.inner.simulation.dt,
            self.inner.simulation.t_end,
            self.controllers()
        )
    }
}

/// Reads and validates a scenario file (TOML); errors name the file, line,
/// column and key. `overrides` (key path to value, as
/// `Scenario.with_overrides` takes) are applied to the file's values before
/// they are checked, so `{"simulation.t_end": 40.0}` reads a file whose own
/// path ends at 40 s.
#[pyfunction]
#[pyo3(signature = (path, overrides = None))]
pub fn load_scenario(path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Scenario> {
    let pairs = match overrides {
        Some(overrides) => override_pairs(overrides)?,
        None => Vec::new(),
    };
    mecanum_sim::Scenario::load_with_overrides(&path, &pairs, "overrides")
        .map(|inner| Scenario { inner })
        .map_err(|e| scenario_error(&e))
}

/// A dict of overrides as `(key path, TOML value)` pairs.
fn override_pairs(overrides: &Bound<'_, PyDict>) -> PyResult<Vec<(String, toml::Value)>> {
    let mut pairs = Vec::new();
    for (k, v) in overrides.iter() {
        let key = k.extract::<String>().map_err(|_| {
            ScenarioError::new_err("an override's key must be a string, like \"sensor.seed\"")
        })?;
        let value = to_toml(&v).map_err(|e| {
            ScenarioError::new_err(format!("override {key:?}: {}", e.value(k.py())))
        })?;
        pairs.push((key, value));
    }
    Ok(pairs)
}
