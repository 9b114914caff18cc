//! The MuJoCo strategy: the controller sampled as in [`super::sampled`],
//! the plant stepped by MuJoCo instead of integrated (a contact model has no
//! derivative to hand to RK4).
//!
//! With `[sampling]`, it is the sampled-data loop of [`super::sampled`]
//! with MuJoCo between the samples. Without it (the paper's continuous
//! setting) the controller is evaluated at every step of `dt` with the
//! exact measurement and its state advanced by forward Euler over `dt`:
//! the sampled loop at `Ts = dt`, the closest a stepped plant allows.
//!
//! At every step of `dt`, in order: MuJoCo's state read into the plant's
//! view `(q, qdot, w)`; a sample if one is due; the wheel torques (with the
//! drive lag, advanced exactly over the step); scoring and recording as on
//! every plant; then MuJoCo advanced by `dt` with the torques, `D(t_k)` and
//! `d(t_k)` held.

use mecanum_control::real::Real;
use mecanum_control::{Controller, Reference};
use nalgebra::Vector4;

use super::error::{RunError, RunFailure};
use super::job::Job;
use super::recording::Recorder;
use super::sampled::{Held, SampledLoop};
use super::settings::Sampling;
use crate::simulation::closed_loop::StageSample;
use crate::simulation::mujoco::engine::{ContactPlant, VIEW};
use crate::simulation::response::SimulationResponse;
use crate::simulation::sensor::SensorSettings;
use crate::simulation::step::StepSample;

/// Runs the job on the MuJoCo plant.
pub(crate) fn simulate_contact<R: Real, C: Controller<R>>(
    job: &Job<'_>,
    controller: &C,
    mut recorder: Recorder<'_>,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let s = job.settings;
    let plant = job.plant;
    let plant_error = |t: f64, message: String| RunError::Plant {
        controller: job.controller,
        t,
        message,
    };
    let mut contact = match ContactPlant::new(plant, s.dt) {
        Ok(contact) => contact,
        Err(e) => return Err(recorder.fail(plant_error(0.0, e.to_string()))),
    };
    contact.reset(plant, &job.pose, &job.velocity);
    let sampling = s.sampling.unwrap_or(Sampling {
        period: s.dt,
        sensor: SensorSettings::default(),
    });
    let mut sampled = SampledLoop::new(controller, &sampling, s.dt, job.input_model);
    let substeps = sampled.substeps;
    let mut lag = vec![0.0; s.actuator.dimension()];
    let mut view = [0.0; VIEW];
    let mut rate = [0.0; VIEW];
    let steps = s.steps();
    let mut held: Option<Held<C, R>> = None;
    for k in 0..=steps {
        let t = s.time(k);
        contact.view(&mut view);
        if let Err(e) = job.check_finite(controller, &view, 0, VIEW, t) {
            return Err(recorder.fail(e));
        }
        if k % substeps == 0 {
            match sampled.sample(job, &view, k, t, k == steps) {
                Ok(sample) => held = Some(sample),
                Err(e) => return Err(recorder.fail(e)),
            }
        }
        let (evaluation, command) = held.expect("sampled at k = 0");
        let torque = s.actuator.wheel_torque(&lag, &command.saturated);
        let measurement = plant.measure(&view);
        let reference = job.reference.sample(t);
        let stage = StageSample::new(t, measurement, reference, evaluation, &command, torque);
        let step = StepSample::new(
            &stage,
            plant,
            &view,
            contact.grip(),
            recorder.scoring_funnel(),
        );
        recorder.score(&step);
        let recording = recorder.at(k, t);
        if recording.any() {
            contact.view_rate(&view, &mut rate);
            if let Err(e) = recorder.push(recording, step.trace_row(&rate)) {
                return Err(recorder.fail(e));
            }
        }
        if k == steps {
            break;
        }
        if let Err(e) = contact.step(&plant.signals(t), &torque) {
            return Err(recorder.fail(plant_error(t, e.to_string())));
        }
        advance_lag(&s.actuator, &mut lag, &command.saturated, s.dt);
    }
    Ok(recorder.finish())
}

/// The drive lag `T tau_w' = sat(tau_j) - tau_w` advanced exactly over `dt`
/// with `sat(tau_j)` held.
fn advance_lag(
    actuator: &mecanum_control::actuator::Actuator,
    lag: &mut [f64],
    saturated: &Vector4<f64>,
    dt: f64,
) {
    if lag.is_empty() {
        return;
    }
    let decay = (-dt / actuator.time_constant).exp();
    for (w, tau) in lag.iter_mut().enumerate() {
        *tau = saturated[w] + (*tau - saturated[w]) * decay;
    }
}
