//! `mecanum.run`: one scenario with one controller, the scenario's own or a
//! Python callable, in the Rust loop, with the GIL released.

use std::cell::RefCell;
use std::io;
use std::time::{Duration, Instant};

use mecanum_control::{ControlError, ControlEvaluation, Controller as CoreController};
use mecanum_control::{Measurement, ReferenceSample, RobotModel};
use mecanum_sim::simulation::runner::{
    Job, RunSettings, Sampling, TraceSink, run_scenario_into, simulate_into, with_columns,
};
use mecanum_sim::simulation::sensor::SensorSettings;
use mecanum_sim::simulation::trace::TraceColumns;
use mecanum_sim::{ControllerId, RunFailure, SimulationResponse, TraceSample};
use nalgebra::{Vector3, Vector4};
use numpy::{PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::{RunFailed, ScenarioError};
use crate::response::Response;
use crate::scenario::{Scenario, load_scenario};

/// Checks for Ctrl-C about every 0.1 s of wall time while a run goes on;
/// a pending `KeyboardInterrupt` stops the run (nothing is written).
pub struct InterruptCheck {
    last: Instant,
    /// The interrupt, once seen.
    pub interrupted: Option<PyErr>,
}

impl InterruptCheck {
    pub fn new() -> Self {
        InterruptCheck {
            last: Instant::now(),
            interrupted: None,
        }
    }

    /// Checks now if 0.1 s have passed; an error if Python has a signal pending.
    pub fn poll(&mut self) -> Result<(), ()> {
        if self.last.elapsed() < Duration::from_millis(100) {
            return Ok(());
        }
        self.last = Instant::now();
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => Ok(()),
            Err(e) => {
                self.interrupted = Some(e);
                Err(())
            }
        }
    }
}

impl TraceSink for InterruptCheck {
    fn push(&mut self, _: &TraceSample) -> io::Result<()> {
        self.poll()
            .map_err(|()| io::Error::other("interrupted (Ctrl-C)"))
    }
}

/// A scenario given as a `Scenario` or as a path to its file.
pub fn scenario_of(scenario: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = scenario.cast::<Scenario>() {
        return Ok(s.get().clone());
    }
    match scenario.extract::<std::path::PathBuf>() {
        Ok(path) => load_scenario(path, None),
        Err(_) => Err(ScenarioError::new_err(format!(
            "give a mecanum.Scenario or the path of a scenario file, got {}",
            scenario.get_type().name()?
        ))),
    }
}

/// A controller name the scenario can run.
pub fn controller_of(scenario: &Scenario, name: &str) -> PyResult<ControllerId> {
    let id: ControllerId = name.parse().map_err(
        |e: mecanum_sim::simulation::controllers::UnknownController| {
            PyValueError::new_err(e.to_string())
        },
    )?;
    scenario
        .inner
        .build_controller(id)
        .map_err(|(key, message)| {
            ScenarioError::new_err(format!(
                "scenario {:?} cannot run {id}: `{key}`: {message}",
                scenario.inner.name
            ))
        })?;
    Ok(id)
}

/// The run settings of the CLI's `run`, keeping every trace row in memory.
fn settings_of(scenario: &mecanum_sim::Scenario) -> RunSettings {
    let settings = RunSettings::from_scenario(scenario);
    RunSettings {
        memory_rows: (settings.steps() / settings.trace_stride() + 2) as usize,
        ..settings
    }
}

/// `RunFailed` carrying the partial response and the reason.
fn run_failed(py: Python<'_>, failure: RunFailure, limit: f64) -> PyErr {
    let reason = failure.error.to_string();
    let err = RunFailed::new_err(reason.clone());
    let value = err.value(py);
    let response = Response {
        inner: failure.partial,
        torque_limit: limit,
    };
    let _ = value.setattr("reason", reason);
    if let Ok(r) = Py::new(py, response) {
        let _ = value.setattr("response", r);
    }
    err
}

/// Runs a scenario with one controller.
///
/// `controller` is the name of a controller the scenario configures
/// (default: its first), or a callable `f(t, measurement, reference)` called
/// at every sample with `measurement` = `[pose, velocity]` (2, 3) and
/// `reference` = `[pose, velocity, acceleration]` (3, 3), returning the 3-D
/// command `taubar` (m/s^2, rad/s^2) or 4 wheel torques (N m). A callable is
/// run in sampled-data mode: at the scenario's `[sampling]` rate, or once
/// per step `dt`.
///
/// Returns a `Response`: the run's time series as numpy arrays (`t`,
/// `pose`, `error`, `torque`, `funnel`, ...), its `metrics` as the CLI's
/// `metrics.json` entry, and `plot()`. A run that stops early (funnel left,
/// divergence) raises `RunFailed`, whose `.response` holds the run up to
/// then. A run whose steady-state window opened before it settled warns
/// with `SteadyStateWarning`: its `ss_rmse` measures the transient.
///
/// A run of more than 1e8 steps is refused (as the CLI refuses it) unless
/// `allow_long=True`, and one whose trace rows take more than 2 GB of
/// memory unless `allow_large=True`.
#[pyfunction]
#[pyo3(signature = (scenario, controller = None, allow_long = false, allow_large = false))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    controller: Option<&Bound<'_, PyAny>>,
    allow_long: bool,
    allow_large: bool,
) -> PyResult<Response> {
    let scenario = scenario_of(scenario)?;
    check_size(&scenario.inner, allow_long, allow_large)?;
    let _nested = NestedRun::enter()?;
    let limit = scenario.inner.actuator.torque_limit;
    let name: Option<String> = match controller {
        None => None,
        Some(c) if c.is_callable() => return run_callable(py, &scenario, c),
        Some(c) => Some(c.extract().map_err(|_| {
            PyValueError::new_err("controller must be a controller name or a callable")
        })?),
    };
    let id = match name {
        Some(name) => controller_of(&scenario, &name)?,
        None => *scenario
            .inner
            .controller_ids()
            .first()
            .ok_or_else(|| ScenarioError::new_err("the scenario configures no controller"))?,
    };
    let settings = settings_of(&scenario.inner);
    let inner = &scenario.inner;
    let (outcome, check) = py.detach(|| {
        let mut check = InterruptCheck::new();
        let outcome = run_scenario_into(inner, id, &settings, &mut check);
        (outcome, check)
    });
    if let Some(e) = check.interrupted {
        return Err(e);
    }
    response_of(py, outcome, limit)
}

/// The deepest that runs may nest: a Python controller that calls
/// `mecanum.run` runs a run inside a run, each holding a closed loop on the
/// stack.
const MAX_NESTED_RUNS: usize = 16;

thread_local! {
    static NESTED_RUNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// One level of run nesting, held for the run; `RecursionError` past
/// [`MAX_NESTED_RUNS`] instead of a stack overflow.
struct NestedRun;

impl NestedRun {
    fn enter() -> PyResult<NestedRun> {
        NESTED_RUNS.with(|n| {
            if n.get() >= MAX_NESTED_RUNS {
                Err(pyo3::exceptions::PyRecursionError::new_err(format!(
                    "mecanum.run nested more than {MAX_NESTED_RUNS} deep (a controller that calls mecanum.run)"
                )))
            } else {
                n.set(n.get() + 1);
                Ok(NestedRun)
            }
        })
    }
}

impl Drop for NestedRun {
    fn drop(&mut self) {
        NESTED_RUNS.with(|n| n.set(n.get() - 1));
    }
}

/// The CLI's step guard ([`mecanum_sim::simulation::runner::settings::MAX_STEPS`]), in Python's words.
/// The CLI's guards for a run kept in memory: at most 1e8 steps unless
/// `allow_long`, at most 2 GB of trace rows unless `allow_large`.
fn check_size(
    scenario: &mecanum_sim::Scenario,
    allow_long: bool,
    allow_large: bool,
) -> PyResult<()> {
    use mecanum_sim::simulation::runner::settings::{
        TRACE_MEMORY_ROW_BYTES, check_trace_size, step_limit, trace_byte_limit,
    };
    let settings = RunSettings::from_scenario(scenario);
    settings
        .check_step_count(step_limit(allow_long))
        .map_err(|e| PyValueError::new_err(e.replace("--allow-long", "allow_long=True")))?;
    let rows = settings.trace_rows() as f64;
    check_trace_size(
        rows,
        rows * TRACE_MEMORY_ROW_BYTES as f64,
        "of memory",
        trace_byte_limit(allow_large),
        "allow_large=True",
    )
    .map_err(PyValueError::new_err)
}

/// A finished run as a `Response`, a stopped one as `RunFailed`.
fn response_of(
    py: Python<'_>,
    outcome: Result<SimulationResponse, Box<RunFailure>>,
    limit: f64,
) -> PyResult<Response> {
    match outcome {
        Ok(inner) => {
            crate::errors::warn_of_steady_state(py, &inner.metrics)?;
            Ok(Response {
                inner,
                torque_limit: limit,
            })
        }
        Err(f) => Err(run_failed(py, *f, limit)),
    }
}

/// A Python callable as a controller: stateless, evaluated once per sample.
struct PythonController {
    callable: Py<PyAny>,
    model: RobotModel,
    error: RefCell<Option<PyErr>>,
}

/// What the callable returned, as the design model's command.
#[derive(Clone, Copy, Debug)]
struct PythonEvaluation {
    command: Vector3<f64>,
}

impl ControlEvaluation for PythonEvaluation {
    fn command(&self) -> Vector3<f64> {
        self.command
    }
    fn disturbance_estimate(&self) -> Vector3<f64> {
        Vector3::zeros()
    }
}

impl PythonController {
    /// Calls the callable; its exception, or a result of the wrong shape, is kept.
    fn call(&self, t: f64, reference: &ReferenceSample, m: &Measurement) -> PyResult<Vector3<f64>> {
        Python::attach(|py| {
            let measurement = PyArray2::from_vec2(
                py,
                &[
                    m.pose.iter().copied().collect::<Vec<_>>(),
                    m.velocity.iter().copied().collect(),
                ],
            )?;
            let r = PyArray2::from_vec2(
                py,
                &[
                    reference.pose.iter().copied().collect::<Vec<_>>(),
                    reference.velocity.iter().copied().collect(),
                    reference.acceleration.iter().copied().collect(),
                ],
            )?;
            let out = self.callable.bind(py).call1((t, measurement, r))?;
            // Any array-like numpy takes: a strided view reads like a copy.
            let values: Vec<f64> = match out.extract::<PyReadonlyArray1<'_, f64>>() {
                Ok(a) => a.as_array().iter().copied().collect(),
                Err(_) => out.extract().map_err(|_| {
                    PyValueError::new_err(format!(
                        "the controller returned {}; return 3 values (taubar) or 4 (wheel torques)",
                        out.get_type()
                            .name()
                            .map(|n| n.to_string())
                            .unwrap_or_default()
                    ))
                })?,
            };
            match values.len() {
                3 => Ok(Vector3::new(values[0], values[1], values[2])),
                4 => Ok(self.model.applied_input(
                    m.pose.z,
                    &Vector4::new(values[0], values[1], values[2], values[3]),
                )),
                n => Err(PyValueError::new_err(format!(
                    "the controller returned {n} values; return 3 (taubar) or 4 (wheel torques)"
                ))),
            }
        })
    }
}

impl CoreController for PythonController {
    type Evaluation = PythonEvaluation;

    fn state_dimension(&self) -> usize {
        0
    }

    fn initialize(
        &self,
        _: f64,
        _: &ReferenceSample,
        _: &Measurement,
        _: &mut [f64],
    ) -> Result<(), ControlError> {
        Ok(())
    }

    fn evaluate(
        &self,
        t: f64,
        _: &[f64],
        reference: &ReferenceSample,
        measurement: &Measurement,
    ) -> Result<PythonEvaluation, ControlError> {
        match self.call(t, reference, measurement) {
            Ok(command) if command.iter().all(|c| c.is_finite()) => {
                Ok(PythonEvaluation { command })
            }
            Ok(_) => Err(ControlError::NonFinite {
                what: "the Python controller's output",
            }),
            Err(e) => {
                *self.error.borrow_mut() = Some(e);
                Err(ControlError::Failed {
                    what: "the Python controller",
                })
            }
        }
    }

    fn state_derivative(
        &self,
        _: f64,
        _: &[f64],
        _: &PythonEvaluation,
        _: &Measurement,
        _: &Vector3<f64>,
        _: &mut [f64],
    ) {
    }
}

/// Runs `callable` as the controller (sampled-data mode).
fn run_callable(
    py: Python<'_>,
    scenario: &Scenario,
    callable: &Bound<'_, PyAny>,
) -> PyResult<Response> {
    let s = &scenario.inner;
    let limit = s.actuator.torque_limit;
    let mut settings = settings_of(s);
    if settings.sampling.is_none() {
        settings.sampling = Some(Sampling {
            period: settings.dt,
            sensor: SensorSettings::default(),
        });
    }
    let controller = PythonController {
        callable: callable.clone().unbind(),
        model: s.robot_model(),
        error: RefCell::new(None),
    };
    let plant = s.plant();
    let model = s.robot_model();
    let (pose, velocity) = s.initial_state();
    let (outcome, check, controller): (Result<SimulationResponse, Box<RunFailure>>, _, _) = py
        .detach(move || {
            let job = Job {
                scenario: &s.name,
                controller: ControllerId::Custom("python"),
                plant: &plant,
                reference: &s.reference,
                input_model: &model,
                pose,
                velocity,
                settings: &settings,
            };
            let mut check = InterruptCheck::new();
            let outcome = simulate_into(&job, &controller, &mut check);
            (outcome, check, controller)
        });
    if let Some(e) = check.interrupted {
        return Err(e);
    }
    if let Some(e) = controller.error.into_inner() {
        return Err(e);
    }
    // A Python controller has no funnel of its own.
    let outcome = with_columns(outcome, TraceColumns::WithoutOwnFunnel);
    response_of(py, outcome, limit)
}
