//! What a run records, alike in both strategies (`Recorder`): the metrics
//! of every plant step, the trace rows (to a [`TraceSink`] as they come, and
//! a bounded copy in the response), and what a stopped run hands back (with
//! the diverged state entry named).

use web_time::Instant;

use mecanum_control::real::Real;
use mecanum_control::{ControlError, Controller, PrescribedPerformance};

use super::error::{RunError, RunFailure};
use super::job::Job;
use super::settings::RunSettings;
use crate::simulation::metrics::MetricsAccumulator;
use crate::simulation::plant::Plant;
use crate::simulation::response::SimulationResponse;
use crate::simulation::step::StepSample;
use crate::simulation::trace::{TraceColumns, TraceSample};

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
    pub(crate) fn check_finite<V: Real, R: Real, C: Controller<R>>(
        &self,
        controller: &C,
        values: &[V],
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

/// Where the trace rows of a run go as they are recorded, e.g. a CSV file
/// written while the run goes on (`mecanum_sim::files::trace_csv::TraceWriter`), so that
/// memory does not grow with the horizon.
pub trait TraceSink {
    /// Takes one row; an error stops the run ([`RunError::Output`]).
    fn push(&mut self, sample: &TraceSample) -> std::io::Result<()>;
}

/// No sink: the rows stay in the response (up to `RunSettings::memory_rows`).
pub struct NoSink;

impl TraceSink for NoSink {
    fn push(&mut self, _: &TraceSample) -> std::io::Result<()> {
        Ok(())
    }
}

/// Everything a run records, alike in both strategies: the metrics of every
/// plant step, the trace rows (to the sink, and a copy of at most
/// `memory_rows` in the response, thinned by halves beyond that), the
/// detail window's rows.
pub(crate) struct Recorder<'a> {
    settings: &'a RunSettings,
    metrics: MetricsAccumulator,
    response: SimulationResponse,
    sink: &'a mut dyn TraceSink,
    stride: u64,
    /// Trace rows seen; the response keeps every `keep_every`-th.
    rows: u64,
    keep_every: u64,
    started: Instant,
}

impl<'a> Recorder<'a> {
    /// A fresh recording for a job.
    pub(crate) fn new(job: &Job<'a>, sink: &'a mut dyn TraceSink) -> Self {
        let s = job.settings;
        let stride = s.trace_stride();
        let metrics = MetricsAccumulator::new(
            s.dt,
            s.steady_state_from,
            s.settle_threshold,
            s.actuator.torque_limit,
        );
        // Capacity for the rows expected, but never more than the memory bound.
        let expected = (s.steps() / stride + 2).min(s.memory_rows as u64) as usize;
        let response = SimulationResponse {
            scenario: job.scenario.to_string(),
            controller: job.controller,
            dt: s.dt,
            t_end: s.t_end,
            eta_inf: s.scoring_funnel.eta_inf,
            trace: Vec::with_capacity(expected.min(1 << 20)),
            detail: Vec::new(),
            metrics: metrics.finish(0.0),
            stopped_at: None,
            columns: TraceColumns::default(),
        };
        Recorder {
            settings: s,
            metrics,
            response,
            sink,
            stride,
            rows: 0,
            keep_every: 1,
            started: Instant::now(),
        }
    }

    /// Scores one plant step (the metrics of every step).
    #[inline]
    pub(crate) fn score(&mut self, step: &StepSample<'_>) {
        self.metrics.push(step);
    }

    /// The scoring funnel of the run.
    pub(crate) fn scoring_funnel(&self) -> &PrescribedPerformance {
        &self.settings.scoring_funnel
    }

    /// Which records step `k` at time `t` goes to: a trace row every
    /// `stride` steps, and every step inside the detail window.
    pub(crate) fn at(&self, k: u64, t: f64) -> Recording {
        Recording {
            trace: k % self.stride == 0,
            detail: self
                .settings
                .detail_window
                .is_some_and(|[a, b]| t >= a && t <= b),
        }
    }

    /// Records the step's sample where `recording` says; a row the sink
    /// cannot take is [`RunError::Output`], a cancelled run
    /// [`RunError::Cancelled`].
    pub(crate) fn push(
        &mut self,
        recording: Recording,
        sample: TraceSample,
    ) -> Result<(), RunError> {
        if recording.trace {
            if super::cancel::requested() {
                return Err(RunError::Cancelled {
                    controller: self.response.controller,
                    t: sample.t,
                });
            }
            self.sink.push(&sample).map_err(|e| RunError::Output {
                controller: self.response.controller,
                t: sample.t,
                message: crate::simulation::input::io_cause(&e),
            })?;
            self.keep(sample);
        }
        if recording.detail {
            self.response.detail.push(sample);
        }
        Ok(())
    }

    /// Keeps every `keep_every`-th trace row in memory, halving the rows
    /// kept (and doubling `keep_every`) whenever they reach the bound.
    fn keep(&mut self, sample: TraceSample) {
        let limit = self.settings.memory_rows;
        if self.rows % self.keep_every == 0 && limit > 0 {
            if self.response.trace.len() >= limit {
                let mut i = 0;
                self.response.trace.retain(|_| {
                    i += 1;
                    (i - 1) % 2 == 0
                });
                self.keep_every *= 2;
            }
            if self.rows % self.keep_every == 0 {
                self.response.trace.push(sample);
            }
        }
        self.rows += 1;
    }

    /// The finished run.
    pub(crate) fn finish(mut self) -> SimulationResponse {
        self.response.metrics = self.metrics.finish(self.started.elapsed().as_secs_f64());
        self.response
    }

    /// A stopped run: the error and what was recorded until then. A run
    /// stopped because it left its funnel did not keep the prescribed one
    /// (its own funnel is never narrower).
    pub(crate) fn fail(self, error: RunError) -> Box<RunFailure> {
        let mut partial = self.finish();
        partial.stopped_at = Some(error.t());
        if let RunError::Control {
            source: ControlError::FunnelViolated { .. },
            ..
        } = error
        {
            partial.metrics.overall.prescribed_funnel_kept = false;
        }
        Box::new(RunFailure { error, partial })
    }
}

/// Which records one step goes to.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Recording {
    trace: bool,
    detail: bool,
}

impl Recording {
    /// True if the step is recorded anywhere.
    pub(crate) fn any(&self) -> bool {
        self.trace || self.detail
    }
}

/// Names joint-state entry `i` (`[plant | drive lag | controller]`) for errors.
fn state_description<R: Real, C: Controller<R>>(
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
