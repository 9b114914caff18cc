//! One controller of a known type on a robot: the core's sampled
//! controller with its state in the handle's memory, its model and drives,
//! and the ABI's step (the crate docs' three steps).

use mecanum_control::actuator::{Actuator, DriveCommand};
use mecanum_control::sampled::SampledController;
use mecanum_control::{
    ControlError, ControlEvaluation, Controller, Measurement, PrescribedPerformance,
    ReferenceSample, RobotModel,
};
use nalgebra::{Vector3, Vector4};

/// A controller, its model and drives, and its state.
pub(crate) struct Deployed<C: Controller> {
    /// The core's sampled controller, its state in the handle's memory.
    pub sampled: SampledController<C, &'static mut [f64]>,
    /// The model of the input map (17).
    pub model: RobotModel,
    pub actuator: Actuator,
    /// The funnel (8) it is scored by (FXAFC-G, FXAFC-GS), for the output.
    pub funnel: Option<PrescribedPerformance>,
}

impl<C: Controller> Deployed<C> {
    /// One step at `t` (see the crate docs): the state advanced from the
    /// last sample over `period` with the torque the wheels received, then
    /// the core's sample. After an error, the next step starts over only
    /// after a reset.
    #[inline]
    pub fn step(
        &mut self,
        t: f64,
        period: f64,
        measurement: &Measurement,
        applied_torque: Option<&Vector4<f64>>,
        reference: &ReferenceSample,
    ) -> Result<DriveCommand, ControlError> {
        self.sampled.step(
            t,
            period,
            reference,
            measurement,
            applied_torque,
            &self.model,
            &self.actuator,
        )
    }

    /// Forgets the last sample: the next step initialises the state.
    pub fn reset(&mut self) {
        self.sampled.reset();
    }

    /// The output of the last step, if there was one.
    pub fn output(&self) -> Option<crate::MecanumOutput> {
        let last = self.sampled.last()?;
        let e = last.measurement.pose - last.reference.pose;
        let prescribed = self.funnel.map(|f| f.bound(last.t).0);
        let (has_funnel, eta, rho) = match (last.evaluation.funnel(), prescribed) {
            (Some(f), _) => (true, f.prescribed, f.actual),
            (None, Some(eta)) => (true, Vector3::repeat(eta), Vector3::repeat(eta)),
            (None, None) => (false, Vector3::zeros(), Vector3::zeros()),
        };
        Some(crate::MecanumOutput {
            time: last.t,
            command: last.evaluation.command().into(),
            torque_command: last.command.torque_command.into(),
            torque: last.command.saturated.into(),
            applied_input: last.command.applied_input.into(),
            disturbance_estimate: last.evaluation.disturbance_estimate().into(),
            error: e.into(),
            has_funnel,
            funnel_prescribed: eta.into(),
            funnel_actual: rho.into(),
        })
    }
}
