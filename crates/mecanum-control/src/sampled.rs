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

use nalgebra::{Vector3, Vector4};

use crate::actuator::{Actuator, DriveCommand, drive_command};
use crate::controller::HeldController;
use crate::integrate::Euler;
use crate::kinematics::Heading;
use crate::real::Real;
use crate::{
    ControlError, ControlEvaluation, Controller, Measurement, ReferenceSample, RobotModel,
};

/// The latest sample, which [`SampledController::advance`] holds.
#[derive(Clone, Copy, Debug)]
pub struct Sample<E, R: Real = f64> {
    /// `t_j`, s.
    pub t: f64,
    /// The evaluation at `t_j`.
    pub evaluation: E,
    /// The measurement `y_j`.
    pub measurement: Measurement<R>,
    /// The reference `r_j`.
    pub reference: ReferenceSample<R>,
    /// The command on its way to the wheels.
    pub command: DriveCommand<R>,
}

/// A controller with its state in `S` (a `Vec<f64>`, or a slice of memory
/// the caller gives), sampled.
pub struct SampledController<C: Controller<R>, S, R: Real = f64> {
    controller: C,
    state: S,
    euler: Euler<S>,
    last: Option<Sample<C::Evaluation, R>>,
}

impl<R: Real, C: Controller<R>, S: AsMut<[R]> + AsRef<[R]>> SampledController<C, S, R> {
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
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        model: &RobotModel<R>,
        actuator: &Actuator,
    ) -> Result<(C::Evaluation, DriveCommand<R>), ControlError> {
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
    pub fn advance(&mut self, period: f64, applied_input: &Vector3<R>) {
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

    /// One step as a robot's loop makes it at `t` (the C ABI's step and the
    /// firmware's): the state advanced from the last sample over `period`
    /// with the torque the wheels received (`applied_torque`, mapped back
    /// at the heading the command was mapped at; `None`: the command as
    /// sent), then [`SampledController::sample`]. The first step, or the
    /// first after [`SampledController::reset`], only samples.
    #[inline]
    pub fn step(
        &mut self,
        t: f64,
        period: f64,
        reference: &ReferenceSample<R>,
        measurement: &Measurement<R>,
        applied_torque: Option<&Vector4<R>>,
        model: &RobotModel<R>,
        actuator: &Actuator,
    ) -> Result<DriveCommand<R>, ControlError> {
        measurement.check_finite()?;
        if let Some(last) = &self.last {
            let applied_input = match applied_torque {
                // What the wheels received, at the heading the command was mapped at.
                Some(tau) => model.applied_input_at(&Heading::new(last.measurement.pose.z), tau),
                None => last.command.applied_input,
            };
            self.advance(period, &applied_input);
            if !self.state.as_ref().iter().all(|v| v.is_finite()) {
                return Err(ControlError::NonFinite {
                    what: "controller state",
                });
            }
        }
        let (_, command) = self.sample(t, reference, measurement, model, actuator)?;
        Ok(command)
    }

    /// Forgets the past: the next sample initialises the state.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The latest sample, if there was one since the start or a reset.
    pub fn last(&self) -> Option<&Sample<C::Evaluation, R>> {
        self.last.as_ref()
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The state.
    pub fn state(&self) -> &[R] {
        self.state.as_ref()
    }
}
