//! One controller of a known type on a robot: its state in memory it is
//! given, and the sampled-data step (the crate docs' three steps).

use mecanum_control::actuator::{Actuator, DriveCommand, drive_command};
use mecanum_control::controller::HeldController;
use mecanum_control::integrate::Euler;
use mecanum_control::kinematics::Heading;
use mecanum_control::{
    ControlError, ControlEvaluation, Controller, Measurement, PrescribedPerformance,
    ReferenceSample, RobotModel,
};
use nalgebra::{Vector3, Vector4};

/// The latest sample: what the next step's state update holds.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sample<E> {
    /// `t_j`, s.
    pub t: f64,
    /// The controller's evaluation at `t_j`.
    pub evaluation: E,
    /// What it measured.
    pub measurement: Measurement,
    /// The reference it tracked.
    pub reference: ReferenceSample,
    /// Its command on the way to the wheels.
    pub command: DriveCommand,
}

/// A controller, its model and drives, and its state.
pub(crate) struct Deployed<C: Controller> {
    pub controller: C,
    /// The model of the input map (17).
    pub model: RobotModel,
    pub actuator: Actuator,
    /// The funnel (8) it is scored by (FXAFC-G, FXAFC-GS), for the output.
    pub funnel: Option<PrescribedPerformance>,
    /// The state, `state_dimension` entries.
    pub state: &'static mut [f64],
    /// Forward Euler's scratch derivative, as long as the state.
    pub euler: Euler<&'static mut [f64]>,
    pub last: Option<Sample<C::Evaluation>>,
}

impl<C: Controller> Deployed<C> {
    /// One step at `t` (see the crate docs). On error the state is left
    /// as the failed update made it and the next step starts over only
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
        measurement.check_finite()?;
        match &self.last {
            None => self
                .controller
                .initialize(t, reference, measurement, self.state)?,
            Some(last) => {
                let applied_input = match applied_torque {
                    // What the wheels received, at the heading the command was mapped at.
                    Some(tau) => self
                        .model
                        .applied_input_at(&Heading::new(last.measurement.pose.z), tau),
                    None => last.command.applied_input,
                };
                let mut state_equation = HeldController {
                    controller: &self.controller,
                    evaluation: &last.evaluation,
                    measurement: &last.measurement,
                    applied_input: &applied_input,
                };
                let Ok(()) = self
                    .euler
                    .step(&mut state_equation, last.t, period, self.state);
                if !self.state.iter().all(|v| v.is_finite()) {
                    return Err(ControlError::NonFinite {
                        what: "controller state",
                    });
                }
            }
        }
        let evaluation = self
            .controller
            .evaluate(t, self.state, reference, measurement)?;
        // (17) at the measured heading, then the drives' limit.
        let heading = Heading::new(measurement.pose.z);
        let command = drive_command(&self.model, &heading, &evaluation.command(), &self.actuator)?;
        self.last = Some(Sample {
            t,
            evaluation,
            measurement: *measurement,
            reference: *reference,
            command,
        });
        Ok(command)
    }

    /// Forgets the last sample: the next step initialises the state.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The output of the last step, if there was one.
    pub fn output(&self) -> Option<crate::MecanumOutput> {
        let last = self.last.as_ref()?;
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
