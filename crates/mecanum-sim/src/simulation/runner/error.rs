//! Why a run stopped early, and what it recorded until then.

use mecanum_control::ControlError;

use crate::simulation::controllers::ControllerId;
use crate::simulation::response::SimulationResponse;

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The controller failed (funnel left, non-finite input).
    #[error("{controller} stopped at t = {t:.6} s: {source}")]
    Control {
        /// The controller.
        controller: ControllerId,
        /// Time of the failure, s.
        t: f64,
        /// The cause.
        source: ControlError,
    },
    /// A trace row could not be written (disk full, file removed).
    #[error("{controller} stopped at t = {t:.6} s: cannot write the trace: {message}")]
    Output {
        /// The controller.
        controller: ControllerId,
        /// Time of the row, s.
        t: f64,
        /// The cause.
        message: String,
    },
    /// The joint state became NaN or infinite.
    #[error("{controller} diverged at t = {t:.6} s: the {what} became non-finite")]
    Diverged {
        /// The controller.
        controller: ControllerId,
        /// Time, s.
        t: f64,
        /// Which part of the state.
        what: String,
    },
    /// The plant could not be built or stepped (the MuJoCo plant: a build
    /// without it, a model MuJoCo refused, an unstable step).
    #[error("{controller} stopped at t = {t:.6} s: {message}")]
    Plant {
        /// The controller.
        controller: ControllerId,
        /// Time, s.
        t: f64,
        /// What went wrong and what to do.
        message: String,
    },
    /// The run was cancelled ([`super::cancel::request`]).
    #[error("{controller} stopped at t = {t:.6} s: cancelled (Ctrl-C)")]
    Cancelled {
        /// The controller.
        controller: ControllerId,
        /// Time, s.
        t: f64,
    },
}

impl RunError {
    /// The time the run stopped, s.
    pub fn t(&self) -> f64 {
        match self {
            RunError::Control { t, .. }
            | RunError::Output { t, .. }
            | RunError::Diverged { t, .. }
            | RunError::Plant { t, .. }
            | RunError::Cancelled { t, .. } => *t,
        }
    }
}

/// A run that stopped early, with what it recorded until then.
#[derive(Clone, Debug)]
pub struct RunFailure {
    /// The cause.
    pub error: RunError,
    /// The trace and metrics up to the failure.
    pub partial: SimulationResponse,
}
