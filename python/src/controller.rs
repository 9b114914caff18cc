//! `mecanum.Controller`: a controller of a scenario, stepped from Python,
//! for a plant or hardware loop of one's own.

use mecanum_control::{
    ControlEvaluation, Controller as CoreController, Measurement, ReferenceSample,
};
use mecanum_control::{Reference, RobotModel};
use mecanum_sim::simulation::controllers::{AnyController, AnyEvaluation};
use nalgebra::{Vector3, Vector4};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::run::{controller_of, scenario_of};

/// One controller of a scenario (its gains, funnel, observer and the
/// scenario's robot model), to step from Python: `initialize`, then per
/// sample `evaluate` and `state_derivative` (or `step`, forward Euler).
///
/// `reference` is `[pose, velocity, acceleration]` (3, 3) and `measurement`
/// `[pose, velocity]` (2, 3), world frame (m, rad, s). The state is a numpy
/// array of `state_dimension` entries that the caller owns.
#[pyclass(module = "mecanum")]
pub struct Controller {
    inner: AnyController,
    id: mecanum_sim::ControllerId,
    model: RobotModel,
    reference: mecanum_sim::simulation::path_reference::PathReference,
    last: Option<AnyEvaluation>,
    last_measurement: Option<Measurement>,
    /// The derivative of `step`, reused so a step allocates nothing but its result.
    scratch: Vec<f64>,
}

fn vector3(values: &[f64], what: &str) -> PyResult<Vector3<f64>> {
    match values {
        [a, b, c] if values.iter().all(|v| v.is_finite()) => Ok(Vector3::new(*a, *b, *c)),
        [_, _, _] => Err(PyValueError::new_err(format!(
            "{what} must be finite, got {values:?}"
        ))),
        _ => Err(PyValueError::new_err(format!(
            "{what} must have 3 entries, got {}",
            values.len()
        ))),
    }
}

/// `value` as an (R, 3) float array (anything `numpy.asarray` takes), as
/// rows of vectors; a clear error for any other shape.
fn rows<const R: usize>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<[Vector3<f64>; R]> {
    let py = value.py();
    let array = py
        .import("numpy")?
        .call_method1("asarray", (value, "float64"))?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    if shape != [R, 3] {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape ({R}, 3), got {shape:?}"
        )));
    }
    let a: PyReadonlyArray2<'_, f64> = array.extract()?;
    let v = a.as_array();
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!("{what} must be finite")));
    }
    Ok(std::array::from_fn(|i| {
        Vector3::new(v[[i, 0]], v[[i, 1]], v[[i, 2]])
    }))
}

fn reference_of(a: &Bound<'_, PyAny>) -> PyResult<ReferenceSample> {
    let [pose, velocity, acceleration] =
        rows::<3>(a, "reference ([pose, velocity, acceleration])")?;
    Ok(ReferenceSample {
        pose,
        velocity,
        acceleration,
    })
}

fn measurement_of(a: &Bound<'_, PyAny>) -> PyResult<Measurement> {
    let [pose, velocity] = rows::<2>(a, "measurement ([pose, velocity])")?;
    Ok(Measurement { pose, velocity })
}

/// The input the wheels received, as the design model's command: the one
/// given, or the evaluation's own command (no saturation).
fn applied_or_command(
    ev: &AnyEvaluation,
    applied_input: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<Vector3<f64>> {
    match applied_input {
        Some(a) => vector3(a.as_slice()?, "applied_input"),
        None => Ok(ev.command()),
    }
}

fn control_error(e: mecanum_control::ControlError) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// `value` if it is a finite number, else `ValueError` naming `what`.
fn finite(value: f64, what: &str) -> PyResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be a finite number, got {value}"
        )))
    }
}

/// The longest step `Controller.step` takes, s: a sample period, not a horizon.
const MAX_STEP: f64 = 1.0;

/// `dt` if `0 < dt <= MAX_STEP`, else `ValueError`.
fn step_length(dt: f64) -> PyResult<f64> {
    if dt.is_finite() && dt > 0.0 && dt <= MAX_STEP {
        Ok(dt)
    } else {
        Err(PyValueError::new_err(format!(
            "dt must be > 0 and at most {MAX_STEP} s (a sample period), got {dt}"
        )))
    }
}

impl Controller {
    /// `evaluate` at `(t, state)`, kept for `state_derivative`.
    fn evaluate_at(
        &mut self,
        t: f64,
        state: &[f64],
        reference: &Bound<'_, PyAny>,
        measurement: &Bound<'_, PyAny>,
    ) -> PyResult<AnyEvaluation> {
        finite(t, "t")?;
        self.check_state(state.len())?;
        let (r, m) = (reference_of(reference)?, measurement_of(measurement)?);
        let ev = self
            .inner
            .evaluate(t, state, &r, &m)
            .map_err(control_error)?;
        self.last = Some(ev);
        self.last_measurement = Some(m);
        Ok(ev)
    }

    fn check_state(&self, n: usize) -> PyResult<()> {
        let required = self.inner.state_dimension();
        if n == required {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!(
                "state has {n} entries, {} needs {required}",
                self.id
            )))
        }
    }
}

#[pymethods]
impl Controller {
    /// The controller `name` (e.g. `"fxafc-g"`) of `scenario` (a
    /// `Scenario` or the path of a scenario file).
    #[new]
    fn new(name: &str, scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let scenario = scenario_of(scenario)?;
        let id = controller_of(&scenario, name)?;
        let inner = scenario
            .inner
            .build_controller(id)
            .expect("checked by controller_of");
        Ok(Controller {
            inner,
            id,
            model: scenario.inner.robot_model(),
            reference: scenario.inner.reference.clone(),
            last: None,
            last_measurement: None,
            scratch: Vec::new(),
        })
    }

    /// The controller's name.
    #[getter]
    fn name(&self) -> String {
        self.id.to_string()
    }

    /// Length of the state vector.
    #[getter]
    fn state_dimension(&self) -> usize {
        self.inner.state_dimension()
    }

    /// The scenario's reference at `t`: `[pose, velocity, acceleration]` (3, 3).
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let r = self.reference.sample(finite(t, "t")?);
        PyArray2::from_vec2(
            py,
            &[
                r.pose.iter().copied().collect::<Vec<_>>(),
                r.velocity.iter().copied().collect(),
                r.acceleration.iter().copied().collect(),
            ],
        )
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The initial state for a run starting at `t0` (fails if the start is
    /// outside the funnel).
    fn initialize<'py>(
        &self,
        py: Python<'py>,
        t0: f64,
        reference: &Bound<'_, PyAny>,
        measurement: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        finite(t0, "t0")?;
        let (r, m) = (reference_of(reference)?, measurement_of(measurement)?);
        let mut state = vec![0.0; self.inner.state_dimension()];
        self.inner
            .initialize(t0, &r, &m, &mut state)
            .map_err(control_error)?;
        Ok(state.into_pyarray(py))
    }

    /// The command `taubar` (3,) at `(t, state)`; the evaluation is kept for
    /// `state_derivative`.
    fn evaluate<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        state: PyReadonlyArray1<'_, f64>,
        reference: &Bound<'_, PyAny>,
        measurement: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let ev = self.evaluate_at(t, state.as_slice()?, reference, measurement)?;
        Ok(PyArray1::from_slice(py, ev.command().as_slice()))
    }

    /// The state's time derivative after `evaluate` at the same `(t, state)`,
    /// given the input the wheels received as the design model's command
    /// (`applied_input`; default: the command itself, i.e. no saturation).
    #[pyo3(signature = (t, state, applied_input = None))]
    fn state_derivative<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        state: PyReadonlyArray1<'_, f64>,
        applied_input: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        finite(t, "t")?;
        let state = state.as_slice()?;
        self.check_state(state.len())?;
        let (Some(ev), Some(m)) = (self.last, self.last_measurement) else {
            return Err(PyRuntimeError::new_err("call evaluate first"));
        };
        let applied = applied_or_command(&ev, applied_input)?;
        let mut dstate = vec![0.0; state.len()];
        self.inner
            .state_derivative(t, state, &ev, &m, &applied, &mut dstate);
        Ok(dstate.into_pyarray(py))
    }

    /// One sample: `evaluate`, then a forward-Euler step of `dt` of the state
    /// in place (as the sampled-data runner does). Returns the command.
    #[pyo3(signature = (dt, t, state, reference, measurement, applied_input = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        dt: f64,
        t: f64,
        mut state: PyReadwriteArray1<'_, f64>,
        reference: &Bound<'_, PyAny>,
        measurement: &Bound<'_, PyAny>,
        applied_input: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let dt = step_length(dt)?;
        let state = state.as_slice_mut()?;
        let ev = self.evaluate_at(t, state, reference, measurement)?;
        let m = self.last_measurement.expect("set by evaluate_at");
        let applied = applied_or_command(&ev, applied_input)?;
        self.scratch.resize(state.len(), 0.0);
        self.inner
            .state_derivative(t, state, &ev, &m, &applied, &mut self.scratch);
        // The state is written only if every new entry is finite.
        if let Some(i) = state
            .iter()
            .zip(&self.scratch)
            .position(|(x, dx)| !(x + dt * dx).is_finite())
        {
            return Err(PyRuntimeError::new_err(format!(
                "the step would make controller state {} non-finite; the state is unchanged",
                self.inner.state_entry(i)
            )));
        }
        for (x, dx) in state.iter_mut().zip(&self.scratch) {
            *x += dt * dx;
        }
        Ok(PyArray1::from_slice(py, ev.command().as_slice()))
    }

    /// The wheel torques of a command at `heading`, `tau = M J+ R^T taubar` (17), N m.
    fn wheel_torques<'py>(
        &self,
        py: Python<'py>,
        command: PyReadonlyArray1<'_, f64>,
        heading: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = vector3(command.as_slice()?, "command")?;
        let heading = finite(heading, "heading")?;
        Ok(PyArray1::from_slice(
            py,
            self.model.wheel_torques(heading, &c).as_slice(),
        ))
    }

    /// The design model's view of wheel torques at `heading`,
    /// `taubar_applied = R J M^-1 tau`: what `state_derivative` takes after
    /// the drives saturated.
    fn applied_input<'py>(
        &self,
        py: Python<'py>,
        torques: PyReadonlyArray1<'_, f64>,
        heading: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = torques.as_slice()?;
        let [a, b, c, d] = t else {
            return Err(PyValueError::new_err(format!(
                "torques must have 4 entries, got {}",
                t.len()
            )));
        };
        let tau = Vector4::new(*a, *b, *c, *d);
        let heading = finite(heading, "heading")?;
        Ok(PyArray1::from_slice(
            py,
            self.model.applied_input(heading, &tau).as_slice(),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller({:?}, state_dimension={})",
            self.id.to_string(),
            self.inner.state_dimension()
        )
    }
}
