//! A computed-torque PD law on the design model (18), the template of
//! ARCHITECTURE.md's "How to add a controller" (copied into a scratch tree
//! by `scripts/check-recipes`, never built into the project):
//!
//! ```text
//! taubar = qddot_d - k_d (qdot - qdot_d) - k_p (q - q_d)
//! ```
//!
//! ignoring the drift and the disturbance: a baseline with no state.

use nalgebra::Vector3;

use crate::controller::{Configurable, ControlEvaluation, Controller, Measurement};
use crate::error::{LocatedParameterError, require_positive};
use crate::{ControlError, ParameterError, ReferenceSample, RobotModel};

/// The gains of the PD law: `[controllers.pd]`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct PdParameters {
    /// `k_p`: position gain, 1/s^2 (25).
    pub k_p: f64,
    /// `k_d`: velocity gain, 1/s (10).
    pub k_d: f64,
}

impl PdParameters {
    /// Checks `k_p > 0`, `k_d > 0`.
    pub fn validate(&self) -> Result<(), ParameterError> {
        require_positive("k_p", self.k_p)?;
        require_positive("k_d", self.k_d)
    }
}

/// The PD controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pd {
    gains: PdParameters,
}

/// The PD command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdEvaluation(Vector3<f64>);

impl ControlEvaluation for PdEvaluation {
    fn command(&self) -> Vector3<f64> {
        self.0
    }
    fn disturbance_estimate(&self) -> Vector3<f64> {
        Vector3::zeros()
    }
}

impl Configurable for Pd {
    type Parameters = PdParameters;
    // Written for f64 alone: no `precision = "f32"` twin (see `Fxafc` for one).
    type Single = crate::controller::NoSingle;

    fn from_parameters(
        p: &PdParameters,
        _model: &RobotModel,
    ) -> Result<Self, LocatedParameterError> {
        p.validate()?;
        Ok(Pd { gains: *p })
    }
}

impl Controller for Pd {
    type Evaluation = PdEvaluation;

    fn state_dimension(&self) -> usize {
        0
    }

    fn initialize(
        &self,
        _: f64,
        _: &ReferenceSample,
        m: &Measurement,
        _: &mut [f64],
    ) -> Result<(), ControlError> {
        m.check_finite()
    }

    fn evaluate(
        &self,
        _: f64,
        _: &[f64],
        r: &ReferenceSample,
        m: &Measurement,
    ) -> Result<PdEvaluation, ControlError> {
        m.check_finite()?;
        let g = &self.gains;
        Ok(PdEvaluation(
            r.acceleration - g.k_d * (m.velocity - r.velocity) - g.k_p * (m.pose - r.pose),
        ))
    }

    fn state_derivative(
        &self,
        _: f64,
        _: &[f64],
        _: &PdEvaluation,
        _: &Measurement,
        _: &Vector3<f64>,
        _: &mut [f64],
    ) {
    }
}
