//! The response object: what a run records, kept apart from plotting: its
//! trace rows ([`crate::simulation::trace`]) and its metrics.

use serde::Serialize;

use crate::simulation::controllers::ControllerId;
use crate::simulation::metrics::Metrics;
use crate::simulation::trace::{TraceColumns, TraceSample};

/// Everything one closed-loop run produced.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulationResponse {
    /// Scenario name.
    pub scenario: String,
    /// The controller.
    pub controller: ControllerId,
    /// Step, s.
    pub dt: f64,
    /// Horizon, s.
    pub t_end: f64,
    /// `eta_inf` of the funnel every controller is scored by (the scenario's
    /// [`crate::simulation::scenario::Scenario::scoring_funnel`]), m or rad.
    pub eta_inf: f64,
    /// Samples every `record_interval`.
    pub trace: Vec<TraceSample>,
    /// Samples at every step inside the detail window.
    pub detail: Vec<TraceSample>,
    /// Metrics from every integration step.
    pub metrics: Metrics,
    /// When the run stopped early (left its funnel, diverged, was
    /// cancelled), s; `None` for a run that reached `t_end`.
    pub stopped_at: Option<f64>,
    /// The columns of its trace ([`TraceColumns`]).
    pub columns: TraceColumns,
}
