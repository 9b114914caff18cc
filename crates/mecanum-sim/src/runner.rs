//! The closed-loop runner. Two modes, one implementation of each controller:
//!
//! - **continuous** (the paper's): plant, drive and every controller state
//!   integrated jointly by RK4 at a fixed step, the controller evaluated at
//!   every stage;
//! - **sampled-data** ([`crate::sampled`]): the controller runs at a fixed rate
//!   with a zero-order hold, its states advanced by forward Euler, the plant
//!   integrated by RK4 substeps between samples.
//!
//! Both compute metrics from every plant step and record a decimated trace.

use std::time::Instant;

use mecanum_control::integrate::{Rk4, step_time};
use mecanum_control::{
    AnyReference, ControlError, ControlEvaluation, Controller, PrescribedPerformance, RobotModel,
};
use nalgebra::{Vector3, Vector4};

use crate::Plant;
use crate::actuator::Actuator;
use crate::closed_loop::{ClosedLoop, StageSample};
use crate::metrics::MetricsAccumulator;
use crate::response::{SimulationResponse, TraceSample};
use crate::scenario::{BuiltController, ControllerKind, Scenario};
use crate::sensor::SensorSettings;

/// Step, horizon and recording of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Step, s.
    pub dt: f64,
    /// Horizon, s.
    pub t_end: f64,
    /// Interval between trace rows, s.
    pub record_interval: f64,
    /// Start of the steady-state window, s.
    pub steady_state_from: f64,
    /// `settle_time` threshold.
    pub settle_threshold: f64,
    /// Window recorded at every step.
    pub detail_window: Option<[f64; 2]>,
    /// Torque limit, saturation mode and lag of the wheel drives.
    pub actuator: Actuator,
    /// The funnel every controller is scored against.
    pub scoring_funnel: PrescribedPerformance,
    /// Sampled-data mode: controller period and sensor; `None` = continuous.
    pub sampling: Option<Sampling>,
}

/// The sampled-data mode of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// Controller sample period `Ts`, s (a whole multiple of `dt`).
    pub period: f64,
    /// What the controller measures.
    pub sensor: SensorSettings,
}

impl Sampling {
    /// Plant substeps per controller sample, `round(Ts / dt)`.
    pub fn substeps(&self, dt: f64) -> u64 {
        ((self.period / dt).round() as u64).max(1)
    }
}

impl RunSettings {
    /// The settings a scenario file gives.
    pub fn from_scenario(s: &Scenario) -> Self {
        RunSettings {
            dt: s.simulation.dt,
            t_end: s.simulation.t_end,
            record_interval: s.simulation.record_interval,
            steady_state_from: s.simulation.steady_state_from,
            settle_threshold: s.simulation.settle_threshold,
            detail_window: s.simulation.detail_window,
            actuator: s.actuator(),
            scoring_funnel: s.scoring_funnel(),
            sampling: s.sampling.map(|sampling| Sampling {
                period: sampling.period(),
                sensor: s.sensor.unwrap_or_default(),
            }),
        }
    }

    /// Checks that the step fits: `dt <= t_end`, the horizon a whole number
    /// of steps and, in sampled mode, the sample period a whole number of
    /// steps and the horizon a whole number of periods. Returns what is wrong.
    pub fn check_steps(&self) -> Result<(), String> {
        use crate::scenario::is_multiple;
        if self.dt > self.t_end {
            return Err(format!(
                "step {} s is larger than the horizon {} s",
                self.dt, self.t_end
            ));
        }
        if !is_multiple(self.t_end, self.dt) {
            return Err(format!(
                "the horizon {} s is not a whole number of steps of {} s",
                self.t_end, self.dt
            ));
        }
        if let Some(sampling) = &self.sampling {
            if !is_multiple(sampling.period, self.dt) {
                return Err(format!(
                    "the controller sample period {} s is not a whole multiple of the step {} s",
                    sampling.period, self.dt
                ));
            }
            if !is_multiple(self.t_end, sampling.period) {
                return Err(format!(
                    "the horizon {} s is not a whole number of controller sample periods ({} s)",
                    self.t_end, sampling.period
                ));
            }
        }
        Ok(())
    }

    /// Number of steps, `round(t_end / dt)`.
    pub fn steps(&self) -> u64 {
        (self.t_end / self.dt).round() as u64
    }
}

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The controller failed (funnel left, non-finite input).
    #[error("{controller} stopped at t = {t:.6} s: {source}")]
    Control {
        /// Controller name.
        controller: String,
        /// Time of the failure, s.
        t: f64,
        /// The cause.
        source: ControlError,
    },
    /// The joint state became NaN or infinite.
    #[error("{controller} diverged at t = {t:.6} s: the {what} became non-finite")]
    Diverged {
        /// Controller name.
        controller: String,
        /// Time, s.
        t: f64,
        /// Which part of the state.
        what: String,
    },
}

/// A run that stopped early, with what it recorded until then.
#[derive(Clone, Debug)]
pub struct RunFailure {
    /// The cause.
    pub error: RunError,
    /// The trace and metrics up to the failure.
    pub partial: SimulationResponse,
}

/// Runs a scenario with one of its controllers.
pub fn run_scenario(
    scenario: &Scenario,
    kind: ControllerKind,
) -> Result<SimulationResponse, Box<RunFailure>> {
    run_scenario_with(scenario, kind, &RunSettings::from_scenario(scenario))
}

/// Runs a scenario with one of its controllers and explicit settings (e.g. another `dt`).
pub fn run_scenario_with(
    scenario: &Scenario,
    kind: ControllerKind,
    settings: &RunSettings,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let plant = scenario.plant();
    let reference = scenario.reference.build();
    let model = scenario.robot_model();
    let (pose, velocity) = scenario.initial_state();
    let job = Job {
        scenario: &scenario.name,
        controller: kind.name(),
        plant: &plant,
        reference: &reference,
        input_model: &model,
        pose,
        velocity,
        settings,
    };
    match scenario
        .build_controller(kind)
        .expect("scenario validated at load")
    {
        BuiltController::Fxafc(c) => simulate(&job, c.as_ref()),
        BuiltController::Stsmc(c) => simulate(&job, c.as_ref()),
    }
}

/// Everything a run needs besides the controller.
#[derive(Clone, Copy, Debug)]
pub struct Job<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Controller name.
    pub controller: &'a str,
    /// The plant.
    pub plant: &'a Plant,
    /// The reference.
    pub reference: &'a AnyReference,
    /// The controller's model, for (17).
    pub input_model: &'a RobotModel,
    /// Initial pose.
    pub pose: Vector3<f64>,
    /// Initial world velocity.
    pub velocity: Vector3<f64>,
    /// Step and recording.
    pub settings: &'a RunSettings,
}

/// Integrates the closed loop from t = 0 to `t_end`, in the mode the settings give.
pub fn simulate<C: Controller>(
    job: &Job<'_>,
    controller: &C,
) -> Result<SimulationResponse, Box<RunFailure>> {
    match &job.settings.sampling {
        Some(sampling) => crate::sampled::simulate_sampled(job, controller, sampling),
        None => simulate_continuous(job, controller),
    }
}

/// Continuous mode: plant, drive and controller states integrated jointly by RK4.
pub fn simulate_continuous<C: Controller>(
    job: &Job<'_>,
    controller: &C,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let started = Instant::now();
    let s = job.settings;
    let mut system = ClosedLoop::new(
        job.plant,
        controller,
        job.reference,
        job.input_model,
        s.actuator,
    );
    let n = system.dimension();
    let mut x = vec![0.0; n];
    let mut rk4 = Rk4::new(std::array::from_fn(|_| vec![0.0; n]));
    let steps = s.steps();
    let (stride, mut metrics, mut response) = start_recording(job);
    let fail =
        |error, response, metrics: &MetricsAccumulator| failure(error, response, metrics, started);
    let control_error = |t, source| job.control_error(t, source);
    if let Err(e) = system.initialize(0.0, &job.pose, &job.velocity, &mut x) {
        return Err(fail(control_error(0.0, e), response, &metrics));
    }
    for k in 0..=steps {
        let t = step_time(0.0, s.dt, k);
        let stage = match system.evaluate(t, &x, rk4.k1_mut(n)) {
            Ok(stage) => stage,
            Err(e) => return Err(fail(control_error(t, e), response, &metrics)),
        };
        let (bound, error) = score_step(
            &mut metrics,
            s,
            t,
            &stage.measurement.pose,
            &stage.reference.pose,
            &stage.torque,
            &stage.torque_command,
        );
        let recording = Recording::at(s, k, stride, t);
        if recording.any() {
            let sample = trace_sample(job.plant, &x, rk4.k1_mut(n), &stage, bound, error);
            recording.push(&mut response, sample);
        }
        if k == steps {
            break;
        }
        let t_next = step_time(0.0, s.dt, k + 1);
        if let Err(e) = rk4.step_given_k1_to(&mut system, t, s.dt, t_next, &mut x) {
            return Err(fail(control_error(t, e), response, &metrics));
        }
        let at = step_time(0.0, s.dt, k + 1);
        if let Err(e) = job.check_finite(controller, &x, 0, system.plant_dimension(), at) {
            return Err(fail(e, response, &metrics));
        }
    }
    response.metrics = metrics.finish(started.elapsed().as_secs_f64());
    Ok(response)
}

impl Job<'_> {
    /// A controller failure of this job at `t`.
    pub(crate) fn control_error(&self, t: f64, source: ControlError) -> RunError {
        RunError::Control {
            controller: self.controller.to_string(),
            t,
            source,
        }
    }

    /// A divergence at `t` if some entry of `values` is not finite; `values`
    /// starts at entry `offset` of the joint state `[plant | drive lag |
    /// controller]`, whose plant and drive part has `plant_dimension` entries.
    pub(crate) fn check_finite<C: Controller>(
        &self,
        controller: &C,
        values: &[f64],
        offset: usize,
        plant_dimension: usize,
        t: f64,
    ) -> Result<(), RunError> {
        match values.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(RunError::Diverged {
                controller: self.controller.to_string(),
                t,
                what: state_description(self.plant, controller, plant_dimension, offset + i),
            }),
        }
    }
}

/// Scores one step in `metrics` (true pose against the reference, the
/// scoring funnel, applied and commanded torques), alike in both modes;
/// returns the funnel bound and the error for the trace.
pub(crate) fn score_step(
    metrics: &mut MetricsAccumulator,
    s: &RunSettings,
    t: f64,
    pose: &Vector3<f64>,
    reference_pose: &Vector3<f64>,
    torque: &Vector4<f64>,
    torque_command: &Vector4<f64>,
) -> ([f64; 3], [f64; 3]) {
    let bound = [s.scoring_funnel.bound(t).0; 3];
    let error: [f64; 3] = (pose - reference_pose).into();
    metrics.push(
        t,
        &error,
        &bound,
        &(*torque).into(),
        &(*torque_command).into(),
        s.actuator.limit,
    );
    (bound, error)
}

/// Which records step `k` at time `t` goes to: a trace row every `stride`
/// steps, and every step inside the detail window.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Recording {
    trace: bool,
    detail: bool,
}

impl Recording {
    /// The records of step `k`.
    pub(crate) fn at(settings: &RunSettings, k: u64, stride: u64, t: f64) -> Self {
        Recording {
            trace: k % stride == 0,
            detail: settings
                .detail_window
                .is_some_and(|[a, b]| t >= a && t <= b),
        }
    }

    /// True if the step is recorded anywhere.
    pub(crate) fn any(&self) -> bool {
        self.trace || self.detail
    }

    /// Appends the step's sample where it belongs.
    pub(crate) fn push(&self, response: &mut SimulationResponse, sample: TraceSample) {
        if self.trace {
            response.trace.push(sample);
        }
        if self.detail {
            response.detail.push(sample);
        }
    }
}

/// The trace stride, a fresh metrics accumulator and an empty response for a job.
pub(crate) fn start_recording(job: &Job<'_>) -> (u64, MetricsAccumulator, SimulationResponse) {
    let s = job.settings;
    let stride = ((s.record_interval / s.dt).round() as u64).max(1);
    let metrics = MetricsAccumulator::new(s.dt, s.steady_state_from, s.settle_threshold);
    let response = SimulationResponse {
        scenario: job.scenario.to_string(),
        controller: job.controller.to_string(),
        dt: s.dt,
        t_end: s.t_end,
        trace: Vec::with_capacity((s.steps() / stride + 2) as usize),
        detail: Vec::new(),
        metrics: metrics.finish(0.0),
    };
    (stride, metrics, response)
}

/// A stopped run: the error and what was recorded until then.
pub(crate) fn failure(
    error: RunError,
    mut response: SimulationResponse,
    metrics: &MetricsAccumulator,
    started: Instant,
) -> Box<RunFailure> {
    response.metrics = metrics.finish(started.elapsed().as_secs_f64());
    Box::new(RunFailure {
        error,
        partial: response,
    })
}

/// Names joint-state entry `i` (`[plant | drive lag | controller]`) for errors.
fn state_description<C: Controller>(
    plant: &Plant,
    controller: &C,
    plant_dimension: usize,
    i: usize,
) -> String {
    if i < plant.dimension() {
        format!("plant state `{}`", plant.state_name(i))
    } else if i < plant_dimension {
        format!("drive torque lag of wheel {}", i - plant.dimension() + 1)
    } else {
        let (name, index) = controller.state_label(i - plant_dimension);
        let axis = ["x", "y", "theta"];
        if name.ends_with("axis)") {
            format!(
                "controller state {name} {}",
                axis.get(index).unwrap_or(&"?")
            )
        } else {
            format!("controller state {name} {index}")
        }
    }
}

/// One trace row from the true plant state `x` (its derivative `dx`) and a stage.
pub(crate) fn trace_sample<E: ControlEvaluation>(
    plant: &Plant,
    x: &[f64],
    dx: &[f64],
    stage: &StageSample<E>,
    bound: [f64; 3],
    error: [f64; 3],
) -> TraceSample {
    let n = plant.dimension();
    let acceleration = plant.world_acceleration(&x[..n], &dx[..n]);
    let lumped =
        plant.lumped_disturbance(stage.t, &stage.measurement, &acceleration, &stage.torque);
    TraceSample {
        t: stage.t,
        pose: stage.measurement.pose.into(),
        velocity: stage.measurement.velocity.into(),
        reference: stage.reference.pose.into(),
        error,
        bound,
        torque: stage.torque.into(),
        torque_command: stage.torque_command.into(),
        command: stage.evaluation.command().into(),
        applied_input: stage.applied_input.into(),
        disturbance_estimate: stage.evaluation.disturbance_estimate().into(),
        lumped_disturbance: lumped.into(),
        wheel_speeds: plant.wheel_speeds(&x[..n]).into(),
    }
}
