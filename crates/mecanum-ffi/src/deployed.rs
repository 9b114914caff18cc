//! One controller of a known type on a robot: the core's sampled
//! controller with its state in the handle's memory, its model and drives,
//! and the ABI's step (the crate docs' three steps), in the controller's
//! precision `R` whatever the precision `V` of the caller's values.

use mecanum_control::actuator::Actuator;
use mecanum_control::real::Real;
use mecanum_control::sampled::SampledController;
use mecanum_control::{
    ControlError, ControlEvaluation, Controller, Measurement, PrescribedPerformance,
    ReferenceSample, RobotModel,
};
use nalgebra::{SVector, Vector3, Vector4};

/// A controller, its model and drives, and its state, computing in `R`.
pub(crate) struct Deployed<C: Controller<R>, R: Real = f64> {
    /// The core's sampled controller, its state in the handle's memory.
    pub sampled: SampledController<C, &'static mut [R], R>,
    /// The model of the input map (17), in the controller's precision.
    pub model: RobotModel<R>,
    pub actuator: Actuator,
    /// The funnel (8) it is scored by (FXAFC-G, FXAFC-GS), for the output.
    pub funnel: Option<PrescribedPerformance>,
}

/// `v` in the precision `S`: exact from `f32` to `f64` (and the identity
/// from a type to itself), rounded to nearest from `f64` to `f32`, as a C
/// cast from `double` to `float` rounds.
fn convert<T: Real, S: Real, const N: usize>(v: &SVector<T, N>) -> SVector<S, N> {
    v.map(|x| S::of(x.to_f64()))
}

impl<R: Real, C: Controller<R>> Deployed<C, R> {
    /// One step at `t` (see the crate docs), from values in the caller's
    /// precision `V`: the state advanced from the last sample over
    /// `period` with the torque the wheels received, then the core's
    /// sample; the torques to send, saturated, in `V`. After an error, the
    /// next step starts over only after a reset.
    #[inline]
    pub fn step<V: Real>(
        &mut self,
        t: f64,
        period: f64,
        measurement: &Measurement<V>,
        applied_torque: Option<&Vector4<V>>,
        reference: &ReferenceSample<V>,
    ) -> Result<Vector4<V>, ControlError> {
        let applied = applied_torque.map(convert::<V, R, 4>);
        let command = self.sampled.step(
            t,
            period,
            &reference.cast(),
            &measurement.cast(),
            applied.as_ref(),
            &self.model,
            &self.actuator,
        )?;
        Ok(convert(&command.saturated))
    }

    /// Forgets the last sample: the next step initialises the state.
    pub fn reset(&mut self) {
        self.sampled.reset();
    }

    /// The output of the last step, if there was one, in `f64` (exact
    /// from an `f32` controller).
    pub fn output(&self) -> Option<crate::MecanumOutput> {
        let last = self.sampled.last()?;
        let wide3 = |v: &Vector3<R>| -> [f64; 3] { convert::<R, f64, 3>(v).into() };
        let wide4 = |v: &Vector4<R>| -> [f64; 4] { convert::<R, f64, 4>(v).into() };
        let e = last.measurement.pose - last.reference.pose;
        let prescribed = self.funnel.map(|f| f.bound(last.t).0);
        let (has_funnel, eta, rho) = match (last.evaluation.funnel(), prescribed) {
            (Some(f), _) => (true, wide3(&f.prescribed), wide3(&f.actual)),
            (None, Some(eta)) => (true, [eta; 3], [eta; 3]),
            (None, None) => (false, [0.0; 3], [0.0; 3]),
        };
        Some(crate::MecanumOutput {
            time: last.t,
            command: wide3(&last.evaluation.command()),
            torque_command: wide4(&last.command.torque_command),
            torque: wide4(&last.command.saturated),
            applied_input: wide3(&last.command.applied_input),
            disturbance_estimate: wide3(&last.evaluation.disturbance_estimate()),
            error: wide3(&e),
            has_funnel,
            funnel_prescribed: eta,
            funnel_actual: rho,
        })
    }
}
