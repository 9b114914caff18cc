//! The continuous strategy (the paper's setting): plant, drive lag and
//! controller states integrated jointly by RK4 at a fixed step. The loop is
//! evaluated once at `t_k`; that evaluation is RK4's `k1` and also the sample
//! scored for the metrics and recorded in the trace.

use std::time::Instant;

use mecanum_control::Controller;
use mecanum_control::integrate::Rk4;

use super::recording::{Recording, failure, score_step, start_recording, trace_sample};
use super::{Job, RunFailure};
use crate::closed_loop::ClosedLoop;
use crate::metrics::MetricsAccumulator;
use crate::response::SimulationResponse;

/// Continuous mode: plant, drive and controller states integrated jointly by RK4.
pub fn simulate_continuous<C: Controller>(
    job: &Job<'_>,
    controller: &C,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let started = Instant::now();
    let s = job.settings;
    let mut system = ClosedLoop::new(
        job.plant,
        controller,
        job.reference,
        job.input_model,
        s.actuator,
    );
    let n = system.dimension();
    let mut x = vec![0.0; n];
    let mut rk4 = Rk4::new(std::array::from_fn(|_| vec![0.0; n]));
    let steps = s.steps();
    let (stride, mut metrics, mut response) = start_recording(job);
    let fail =
        |error, response, metrics: &MetricsAccumulator| failure(error, response, metrics, started);
    let control_error = |t, source| job.control_error(t, source);
    if let Err(e) = system.initialize(0.0, &job.pose, &job.velocity, &mut x) {
        return Err(fail(control_error(0.0, e), response, &metrics));
    }
    for k in 0..=steps {
        let t = s.time(k);
        let stage = match system.evaluate(t, &x, rk4.k1_mut(n)) {
            Ok(stage) => stage,
            Err(e) => return Err(fail(control_error(t, e), response, &metrics)),
        };
        let (bound, error) = score_step(
            &mut metrics,
            s,
            t,
            &stage.measurement.pose,
            &stage.reference.pose,
            &stage.torque,
            &stage.torque_command,
        );
        let recording = Recording::at(s, k, stride, t);
        if recording.any() {
            let sample = trace_sample(job.plant, &x, rk4.k1_mut(n), &stage, bound, error);
            recording.push(&mut response, sample);
        }
        if k == steps {
            break;
        }
        let t_next = s.time(k + 1);
        if let Err(e) = rk4.step_given_k1_to(&mut system, t, s.dt, t_next, &mut x) {
            return Err(fail(control_error(t, e), response, &metrics));
        }
        if let Err(e) = job.check_finite(controller, &x, 0, system.plant_dimension(), t_next) {
            return Err(fail(e, response, &metrics));
        }
    }
    response.metrics = metrics.finish(started.elapsed().as_secs_f64());
    Ok(response)
}
