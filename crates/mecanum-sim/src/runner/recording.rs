//! What a run records, alike in both strategies: the metrics of every plant
//! step (`score_step`), the trace rows (`Recording`, `trace_sample`), and
//! what a stopped run hands back (`failure`, with the diverged state entry
//! named).

use std::time::Instant;

use mecanum_control::{ControlError, ControlEvaluation, Controller};
use nalgebra::{Vector3, Vector4};

use super::settings::RunSettings;
use super::{Job, RunError, RunFailure};
use crate::Plant;
use crate::closed_loop::StageSample;
use crate::metrics::MetricsAccumulator;
use crate::response::{SimulationResponse, TraceSample};

impl Job<'_> {
    /// A controller failure of this job at `t`.
    pub(crate) fn control_error(&self, t: f64, source: ControlError) -> RunError {
        RunError::Control {
            controller: self.controller,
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
                controller: self.controller,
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
        s.actuator.torque_limit,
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
        controller: job.controller,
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
        format!(
            "controller state {}",
            controller.state_entry(i - plant_dimension)
        )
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
