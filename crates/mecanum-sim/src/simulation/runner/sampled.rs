//! The sampled-data strategy: the controller as it runs on a microcontroller.
//!
//! At every sample `t_j = j Ts`:
//!
//! 1. the sensor turns the true state into the measurement `y_j`
//!    ([`crate::simulation::sensor`]: noise, quantisation, delay, differenced velocity);
//! 2. the controller evaluates its output at `(t_j, x_c(t_j), r(t_j), y_j)`;
//! 3. the command is mapped to wheel torques by (17) at the measured heading
//!    and saturated; this `sat(tau_j)` is held until `t_{j+1}` (zero-order hold);
//! 4. the controller's state is advanced by forward Euler with the applied
//!    input `R J M^-1 sat(tau_j)`:
//!    `x_c(t_{j+1}) = x_c(t_j) + Ts f_c(t_j, x_c(t_j), y_j, sat(tau_j))`;
//! 5. the plant (and the drive lag, if any) is integrated from `t_j` to
//!    `t_{j+1}` by `Ts / dt` RK4 substeps with the held torque.
//!
//! Metrics are taken at every plant substep from the true pose, so the two
//! modes are scored alike. The controllers are the same objects as in
//! continuous mode: only who integrates their state changes.
//!
//! A controller may compute in `f32` (`precision = "f32"`): its state, its
//! law and the input map (17) are then in `f32`, the measurement and the
//! reference rounded to `f32` at each sample, the torques it sends exact in
//! the plant's `f64` (docs/model.md §16).

use mecanum_control::controller::WideEvaluation;
use mecanum_control::integrate::{OdeSystem, Rk4};
use mecanum_control::real::Real;
use mecanum_control::sampled::SampledController;
use mecanum_control::{Controller, Reference, RobotModel};

use super::error::{RunError, RunFailure};
use super::job::Job;
use super::recording::Recorder;
use super::settings::Sampling;
use crate::simulation::closed_loop::{DriveCommand, StageSample};
use crate::simulation::driven_plant::DrivenPlant;
use crate::simulation::grip::WheelGrip;
use crate::simulation::response::SimulationResponse;
use crate::simulation::sensor::Sensor;
use crate::simulation::step::StepSample;

/// The controller's side of a sampled-data loop: the core's sampled
/// controller (its state, forward Euler over the sampling period) and the
/// sensor it reads.
pub(super) struct SampledLoop<'a, C: Controller<R>, R: Real = f64> {
    pub(super) controller: SampledController<&'a C, Vec<R>, R>,
    pub(super) sensor: Sensor,
    /// Plant steps per sample: `Ts = substeps dt`.
    pub(super) substeps: u64,
    /// The controller's model of (17), in its precision.
    model: RobotModel<R>,
}

/// What a sample gives the plant's side of the loop: the evaluation (seen
/// in `f64`) and the command.
pub(super) type Held<C, R> = (
    WideEvaluation<<C as Controller<R>>::Evaluation, R>,
    DriveCommand,
);

impl<'a, R: Real, C: Controller<R>> SampledLoop<'a, C, R> {
    /// `controller` from a zero state, read through `sampling`'s sensor, on
    /// plant steps of `dt`, mapping its commands through `input_model` (17).
    pub(super) fn new(
        controller: &'a C,
        sampling: &Sampling,
        dt: f64,
        input_model: &RobotModel,
    ) -> Self {
        let nc = controller.state_dimension();
        SampledLoop {
            controller: SampledController::new(
                controller,
                vec![R::zero(); nc],
                vec![R::zero(); nc],
            ),
            sensor: Sensor::new(sampling.sensor, sampling.period),
            substeps: sampling.substeps(dt),
            model: input_model.cast(),
        }
    }

    /// One sample at step `k` (time `t`) with the plant in state `xp`: the
    /// sensor's measurement, the controller's evaluation and command (17)
    /// at the measured heading, and, unless `last`, the controller state
    /// advanced over `Ts` by forward Euler with both held.
    pub(super) fn sample(
        &mut self,
        job: &Job<'_>,
        xp: &[f64],
        k: u64,
        t: f64,
        last: bool,
    ) -> Result<Held<C, R>, RunError> {
        let s = job.settings;
        let measured = self.sensor.sample(&job.plant.measure(xp)).cast();
        let reference = job.reference.sample(t).cast();
        // (17) at the measured heading: the controller knows no other.
        let (evaluation, command) = self
            .controller
            .sample(t, &reference, &measured, &self.model, &s.actuator)
            .map_err(|e| job.control_error(t, e))?;
        if !last {
            self.controller
                .advance(s.controller_period(), &command.applied_input);
            let np = xp.len();
            let next = s.time(k + self.substeps);
            job.check_finite(
                *self.controller.controller(),
                self.controller.state(),
                np,
                np,
                next,
            )?;
        }
        Ok((WideEvaluation::new(evaluation), command.cast()))
    }
}

/// Runs the job in sampled-data mode.
pub(crate) fn simulate_sampled<R: Real, C: Controller<R>>(
    job: &Job<'_>,
    controller: &C,
    sampling: &Sampling,
    mut recorder: Recorder<'_>,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let s = job.settings;
    let plant = job.plant;
    let np = plant.dimension() + s.actuator.dimension();
    let mut xp = vec![0.0; np];
    plant.initial_state(&job.pose, &job.velocity, &mut xp[..plant.dimension()]);
    let mut rk4 = Rk4::new(std::array::from_fn(|_| vec![0.0; np]));
    let mut drive = DrivenPlant::new(plant, s.actuator);
    let steps = s.steps();
    let mut sampled = SampledLoop::new(controller, sampling, s.dt, job.input_model);
    let substeps = sampled.substeps;
    // The latest sample, held between samples.
    let mut held = None;
    for k in 0..=steps {
        let t = s.time(k);
        if k % substeps == 0 {
            let (evaluation, command) = match sampled.sample(job, &xp, k, t, k == steps) {
                Ok(sample) => sample,
                Err(e) => return Err(recorder.fail(e)),
            };
            drive.hold(command.saturated);
            held = Some((evaluation, command));
        }
        let (evaluation, command): Held<C, R> = held.expect("sampled at k = 0");
        let lag = &xp[plant.dimension()..];
        let torque = s.actuator.wheel_torque(lag, drive.held());
        let measurement = plant.measure(&xp);
        let reference = job.reference.sample(t);
        let stage = StageSample::new(t, measurement, reference, evaluation, &command, torque);
        let k1 = rk4.k1_mut(np);
        let Ok(()) = drive.derivative(t, &xp, k1);
        let n = plant.dimension();
        let grip = WheelGrip::implied(plant, &drive.signals_at(t), &xp[..n], &k1[..n], &torque);
        let step = StepSample::new(&stage, plant, &xp[..n], grip, recorder.scoring_funnel());
        recorder.score(&step);
        let recording = recorder.at(k, t);
        if recording.any() {
            let sample = step.trace_row(rk4.k1_mut(np));
            if let Err(e) = recorder.push(recording, sample) {
                return Err(recorder.fail(e));
            }
        }
        if k == steps {
            break;
        }
        let t_next = s.time(k + 1);
        let Ok(()) = rk4.step_given_k1_to(&mut drive, t, s.dt, t_next, &mut xp);
        if let Err(e) = job.check_finite(controller, &xp, 0, np, t_next) {
            return Err(recorder.fail(e));
        }
    }
    Ok(recorder.finish())
}
