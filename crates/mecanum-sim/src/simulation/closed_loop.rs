//! The closed loop as one ODE: plant state and controller state side by side.
//!
//! One evaluation follows the data flow of ARCHITECTURE.md:
//! reference -> measurement -> controller -> input map (17) -> saturation ->
//! drive (saturation, optional lag) -> plant -> (integrator). The observer is
//! fed the applied input `taubar_applied = R J M^-1 tau_sat` computed with the
//! controller's model from the saturated command.
//!
//! Joint state layout: `[plant | drive lag (0 or 4) | controller]`.

use mecanum_control::integrate::OdeSystem;
use mecanum_control::kinematics::Heading;
use mecanum_control::{
    ControlError, ControlEvaluation, Controller, Measurement, Reference, ReferenceSample,
    RobotModel,
};
use nalgebra::{Vector3, Vector4};

pub use mecanum_control::actuator::{DriveCommand, drive_command};

use crate::simulation::path_reference::PathReference;
use crate::simulation::plant::{Plant, PlantSignals};
use crate::simulation::time_cache::TimeCache;
use mecanum_control::actuator::Actuator;

/// Plant, controller and reference wired together.
///
/// It remembers the reference and the plant's `D(t)`, `d(t)` at the last two
/// times it was evaluated at (see [`TimeCache`]).
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoop<'a, C> {
    /// The plant (the truth).
    pub plant: &'a Plant,
    /// The controller.
    pub controller: &'a C,
    /// The reference.
    pub reference: &'a PathReference,
    /// The controller's model of the robot, for the input map (17).
    pub input_model: &'a RobotModel,
    /// Saturation and lag of the wheel drives.
    pub actuator: Actuator,
    references: TimeCache<ReferenceSample>,
    signals: TimeCache<PlantSignals>,
}

/// Everything one evaluation of the closed loop computed.
#[derive(Clone, Copy, Debug)]
pub struct StageSample<E> {
    /// Time, s.
    pub t: f64,
    /// What the controller measured.
    pub measurement: Measurement,
    /// The reference sample.
    pub reference: ReferenceSample,
    /// The controller's evaluation.
    pub evaluation: E,
    /// `tau = M J+ R^T taubar`, before saturation.
    pub torque_command: Vector4<f64>,
    /// The torque at the wheels: `sat(tau)`, or the lag state with a lagging drive.
    pub torque: Vector4<f64>,
    /// `taubar_applied`.
    pub applied_input: Vector3<f64>,
}

impl<E> StageSample<E> {
    /// The sample of one evaluation: what the controller saw and commanded,
    /// and the torque that reached the wheels.
    #[inline(always)]
    pub fn new(
        t: f64,
        measurement: Measurement,
        reference: ReferenceSample,
        evaluation: E,
        command: &DriveCommand,
        torque: Vector4<f64>,
    ) -> Self {
        StageSample {
            t,
            measurement,
            reference,
            evaluation,
            torque_command: command.torque_command,
            torque,
            applied_input: command.applied_input,
        }
    }
}

impl<'a, C: Controller> ClosedLoop<'a, C> {
    /// Wires a plant, a controller and a reference; the controller's model
    /// `input_model` maps its command to wheel torques (17).
    pub fn new(
        plant: &'a Plant,
        controller: &'a C,
        reference: &'a PathReference,
        input_model: &'a RobotModel,
        actuator: Actuator,
    ) -> Self {
        ClosedLoop {
            plant,
            controller,
            reference,
            input_model,
            actuator,
            references: TimeCache::default(),
            signals: TimeCache::default(),
        }
    }

    /// `D(t)` and `d(t)` at `t` (from the cache when the loop was just
    /// evaluated there).
    #[inline]
    pub fn signals_at(&mut self, t: f64) -> PlantSignals {
        let plant = self.plant;
        self.signals.get(t, |t| plant.signals(t))
    }

    /// Length of the joint state.
    pub fn dimension(&self) -> usize {
        self.plant_dimension() + self.controller.state_dimension()
    }

    /// Length of the plant and drive part of the joint state.
    pub fn plant_dimension(&self) -> usize {
        self.plant.dimension() + self.actuator.dimension()
    }

    /// Writes the joint initial state.
    pub fn initialize(
        &self,
        t0: f64,
        pose: &Vector3<f64>,
        velocity: &Vector3<f64>,
        x: &mut [f64],
    ) -> Result<(), ControlError> {
        let (xp, xc) = x.split_at_mut(self.plant_dimension());
        let (xp, lag) = xp.split_at_mut(self.plant.dimension());
        self.plant.initial_state(pose, velocity, xp);
        lag.fill(0.0);
        let m = self.plant.measure(xp);
        self.controller
            .initialize(t0, &self.reference.sample(t0), &m, xc)
    }

    /// Evaluates the loop at `(t, x)`, writing the joint derivative into `dx`.
    #[inline]
    pub fn evaluate(
        &mut self,
        t: f64,
        x: &[f64],
        dx: &mut [f64],
    ) -> Result<StageSample<C::Evaluation>, ControlError> {
        let n = self.plant.dimension();
        let (xp, xc) = x.split_at(self.plant_dimension());
        let (dxp, dxc) = dx.split_at_mut(self.plant_dimension());
        let (xp, lag) = xp.split_at(n);
        let (dxp, dlag) = dxp.split_at_mut(n);
        let source = self.reference;
        let reference = self.references.get(t, |t| source.sample(t));
        // One sincos for every rotation at this heading (the measured one is the true one).
        let heading = Heading::new(xp[2]);
        let measurement = self.plant.measure_at(&heading, xp);
        let evaluation = self.controller.evaluate(t, xc, &reference, &measurement)?;
        let command = drive_command(
            self.input_model,
            &heading,
            &evaluation.command(),
            &measurement.velocity,
            &self.actuator,
        )?;
        let torque = self.actuator.wheel_torque(lag, &command.saturated);
        let plant = self.plant;
        let signals = self.signals.get(t, |t| plant.signals(t));
        self.plant
            .derivative_with(&signals, &heading, xp, &torque, dxp);
        self.actuator.lag_derivative(lag, &command.saturated, dlag);
        self.controller.state_derivative(
            t,
            xc,
            &evaluation,
            &measurement,
            &command.applied_input,
            dxc,
        );
        Ok(StageSample::new(
            t,
            measurement,
            reference,
            evaluation,
            &command,
            torque,
        ))
    }
}

impl<C: Controller> OdeSystem for ClosedLoop<'_, C> {
    type Error = ControlError;

    #[inline]
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ControlError> {
        self.evaluate(t, x, dx).map(|_| ())
    }
}
