//! A controller as it runs on a robot: sampled at `t_j`, its command held
//! until the next sample, its state advanced by forward Euler
//! (`docs/model.md` §10, "sampled-data control").
//!
//! At each sample [`SampledController::sample`]:
//!
//! 1. initialises the state at the first sample (or after a reset);
//! 2. evaluates the command `taubar_j` at `(t_j, x_c, r_j, y_j)`;
//! 3. maps it to wheel torques by (17) at the measured heading and saturates
//!    them ([`crate::actuator::drive_command`]).
//!
//! and [`SampledController::advance`] moves the state over the period that
//! follows, with the sample's evaluation and measurement held and the
//! input the wheels received mapped back to the design model:
//!
//! ```text
//! x_c(t_{j+1}) = x_c(t_j) + Ts f_c(t_j, x_c(t_j), y_j, taubar_applied_j)
//! ```
//!
//! The simulator's sampled-data runner calls `advance` right after each
//! sample; the C ABI (`mecanum-ffi`) calls it at the start of the next step,
//! when the torque the wheels received is known. The arithmetic is the same,
//! so the two give the same bits.

use nalgebra::Vector3;

use crate::actuator::{Actuator, DriveCommand, drive_command};
use crate::controller::HeldController;
use crate::integrate::Euler;
use crate::kinematics::Heading;
use crate::{
    ControlError, ControlEvaluation, Controller, Measurement, ReferenceSample, RobotModel,
};

/// The latest sample, which [`SampledController::advance`] holds.
#[derive(Clone, Copy, Debug)]
pub struct Sample<E> {
    /// `t_j`, s.
    pub t: f64,
    /// The evaluation at `t_j`.
    pub evaluation: E,
    /// The measurement `y_j`.
    pub measurement: Measurement,
    /// The reference `r_j`.
    pub reference: ReferenceSample,
    /// The command on its way to the wheels.
    pub command: DriveCommand,
}

/// A controller with its state in `S` (a `Vec<f64>`, or a slice of memory
/// the caller gives), sampled.
pub struct SampledController<C: Controller, S> {
    controller: C,
    state: S,
    euler: Euler<S>,
    last: Option<Sample<C::Evaluation>>,
}

impl<C: Controller, S: AsMut<[f64]> + AsRef<[f64]>> SampledController<C, S> {
    /// `controller` with its state in `state` and Euler's scratch in
    /// `scratch`, each at least [`Controller::state_dimension`] long.
    pub fn new(controller: C, state: S, scratch: S) -> Self {
        SampledController {
            controller,
            state,
            euler: Euler::new(scratch),
            last: None,
        }
    }

    /// One sample at `t`: the state initialised if this is the first, the
    /// command evaluated and sent through `model`'s (17) at the measured
    /// heading and `actuator`'s saturation.
    #[inline]
    pub fn sample(
        &mut self,
        t: f64,
        reference: &ReferenceSample,
        measurement: &Measurement,
        model: &RobotModel,
        actuator: &Actuator,
    ) -> Result<(C::Evaluation, DriveCommand), ControlError> {
        if self.last.is_none() {
            self.controller
                .initialize(t, reference, measurement, self.state.as_mut())?;
        }
        let evaluation =
            self.controller
                .evaluate(t, self.state.as_ref(), reference, measurement)?;
        let heading = Heading::new(measurement.pose.z);
        let command = drive_command(
            model,
            &heading,
            &evaluation.command(),
            &measurement.velocity,
            actuator,
        )?;
        self.last = Some(Sample {
            t,
            evaluation,
            measurement: *measurement,
            reference: *reference,
            command,
        });
        Ok((evaluation, command))
    }

    /// Advances the state over `period` from the last sample, with its
    /// evaluation held and `applied_input` (`taubar_applied`) as the input
    /// the wheels received. Nothing happens before the first sample.
    #[inline]
    pub fn advance(&mut self, period: f64, applied_input: &Vector3<f64>) {
        let Some(last) = &self.last else {
            return;
        };
        let mut state_equation = HeldController {
            controller: &self.controller,
            evaluation: &last.evaluation,
            measurement: &last.measurement,
            applied_input,
        };
        let Ok(()) = self
            .euler
            .step(&mut state_equation, last.t, period, self.state.as_mut());
    }

    /// Forgets the past: the next sample initialises the state.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The latest sample, if there was one since the start or a reset.
    pub fn last(&self) -> Option<&Sample<C::Evaluation>> {
        self.last.as_ref()
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The state.
    pub fn state(&self) -> &[f64] {
        self.state.as_ref()
    }
}
