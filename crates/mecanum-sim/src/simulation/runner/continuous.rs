//! The continuous strategy (the paper's setting): plant, drive lag and
//! controller states integrated jointly by RK4 at a fixed step. The loop is
//! evaluated once at `t_k`; that evaluation is RK4's `k1` and also the sample
//! scored for the metrics and recorded in the trace.

use mecanum_control::Controller;
use mecanum_control::integrate::Rk4;

use super::error::RunFailure;
use super::job::Job;
use super::recording::Recorder;
use crate::simulation::closed_loop::ClosedLoop;
use crate::simulation::grip::WheelGrip;
use crate::simulation::response::SimulationResponse;
use crate::simulation::step::StepSample;

/// Continuous mode: plant, drive and controller states integrated jointly by RK4.
pub(crate) fn simulate_continuous<C: Controller>(
    job: &Job<'_>,
    controller: &C,
    mut recorder: Recorder<'_>,
) -> Result<SimulationResponse, Box<RunFailure>> {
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
    let control_error = |t, source| job.control_error(t, source);
    if let Err(e) = system.initialize(0.0, &job.pose, &job.velocity, &mut x) {
        return Err(recorder.fail(control_error(0.0, e)));
    }
    for k in 0..=steps {
        let t = s.time(k);
        let stage = match system.evaluate(t, &x, rk4.k1_mut(n)) {
            Ok(stage) => stage,
            Err(e) => return Err(recorder.fail(control_error(t, e))),
        };
        let np = job.plant.dimension();
        let grip = WheelGrip::implied(
            job.plant,
            &system.signals_at(t),
            &x[..np],
            &rk4.k1_mut(n)[..np],
            &stage.torque,
        );
        let step = StepSample::new(&stage, job.plant, &x[..np], grip, recorder.scoring_funnel());
        recorder.score(&step);
        let recording = recorder.at(k, t);
        if recording.any() {
            let sample = step.trace_row(rk4.k1_mut(n));
            if let Err(e) = recorder.push(recording, sample) {
                return Err(recorder.fail(e));
            }
        }
        if k == steps {
            break;
        }
        let t_next = s.time(k + 1);
        if let Err(e) = rk4.step_given_k1_to(&mut system, t, s.dt, t_next, &mut x) {
            return Err(recorder.fail(control_error(t, e)));
        }
        if let Err(e) = job.check_finite(controller, &x, 0, system.plant_dimension(), t_next) {
            return Err(recorder.fail(e));
        }
    }
    Ok(recorder.finish())
}
