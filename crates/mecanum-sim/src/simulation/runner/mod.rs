//! The closed-loop runner: one entry point ([`simulate`]) and two stepping
//! strategies that share everything else (the job, the recording, the
//! scoring, the map from command to wheel torques in
//! [`crate::simulation::closed_loop::drive_command`]):
//!
//! - **continuous** ([`continuous`], the paper's setting): plant, drive and
//!   every controller state integrated jointly by RK4 at a fixed step, the
//!   controller evaluated at every stage;
//! - **sampled-data** ([`sampled`]): the controller runs at a fixed rate with
//!   a zero-order hold, its states advanced by forward Euler, the plant
//!   integrated by RK4 substeps between samples.
//!
//! On the MuJoCo plant a third, `contact` (with the `mujoco` feature),
//! steps MuJoCo where the others integrate, the controller sampled as in
//! sampled-data mode.
//!
//! All compute metrics from every plant step and record a decimated trace
//! ([`recording`]).

pub mod cancel;
#[cfg(feature = "mujoco")]
pub mod contact;
pub mod continuous;
mod error;
mod job;
pub mod recording;
pub mod sampled;
pub mod settings;

use mecanum_control::real::{Precision, Real};
use mecanum_control::{Configurable, Controller};

pub use error::{RunError, RunFailure};
pub use job::Job;
pub use recording::{NoSink, TraceSink};
pub use settings::{MAX_THREADS, RunSettings, Sampling, check_threads, trace_stride};

use recording::Recorder;

use crate::simulation::controllers::{ControllerId, WithController};
use crate::simulation::response::SimulationResponse;
use crate::simulation::scenario::Scenario;

/// Runs a scenario with one of its controllers.
pub fn run_scenario(
    scenario: &Scenario,
    id: ControllerId,
) -> Result<SimulationResponse, Box<RunFailure>> {
    run_scenario_with(scenario, id, &RunSettings::from_scenario(scenario))
}

/// Runs a scenario with one of its controllers and explicit settings (e.g. another `dt`).
pub fn run_scenario_with(
    scenario: &Scenario,
    id: ControllerId,
    settings: &RunSettings,
) -> Result<SimulationResponse, Box<RunFailure>> {
    run_scenario_into(scenario, id, settings, &mut NoSink)
}

/// [`run_scenario_with`], each trace row also handed to `sink` as it is recorded.
pub fn run_scenario_into(
    scenario: &Scenario,
    id: ControllerId,
    settings: &RunSettings,
    sink: &mut dyn TraceSink,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let plant = scenario.plant();
    let model = scenario.robot_model();
    let (pose, velocity) = scenario.initial_state();
    let job = Job {
        scenario: &scenario.name,
        controller: id,
        plant: &plant,
        reference: &scenario.reference,
        input_model: &model,
        pose,
        velocity,
        settings,
    };
    let controller = scenario
        .build_controller(id)
        .expect("scenario validated at load");
    let precision = scenario
        .controller_spec(id)
        .map_or(Precision::F64, |spec| spec.precision());
    let columns = scenario.trace_columns(id);
    let work = Simulation {
        job: &job,
        sink,
        precision,
    };
    with_columns(controller.dispatch(work), columns)
}

/// `outcome` with its response, finished or partial, naming its trace
/// `columns` ([`crate::simulation::trace::TraceColumns`]).
pub fn with_columns(
    outcome: Result<SimulationResponse, Box<RunFailure>>,
    columns: crate::simulation::trace::TraceColumns,
) -> Result<SimulationResponse, Box<RunFailure>> {
    match outcome {
        Ok(mut r) => {
            r.columns = columns;
            Ok(r)
        }
        Err(mut failure) => {
            failure.partial.columns = columns;
            Err(failure)
        }
    }
}

/// [`simulate_into`] as work on the concrete controller, in the precision
/// its table asks for.
struct Simulation<'a, 'b> {
    job: &'a Job<'b>,
    sink: &'a mut dyn TraceSink,
    precision: Precision,
}

impl WithController for Simulation<'_, '_> {
    type Output = Result<SimulationResponse, Box<RunFailure>>;
    fn call<C: Configurable>(self, controller: &C) -> Self::Output {
        match self.precision {
            Precision::F64 => simulate_into(self.job, controller, self.sink),
            Precision::F32 => match controller.single() {
                Some(single) => simulate_single_into(self.job, &single, self.sink),
                // A table without `precision` (a controller for f64 alone) asks for none.
                None => simulate_into(self.job, controller, self.sink),
            },
        }
    }
}

/// Integrates the closed loop from t = 0 to `t_end` with the strategy the
/// settings give: sampled-data if they have a sample period, else
/// continuous; on the MuJoCo plant, MuJoCo's steps (`contact`).
pub fn simulate<C: Controller>(
    job: &Job<'_>,
    controller: &C,
) -> Result<SimulationResponse, Box<RunFailure>> {
    simulate_into(job, controller, &mut NoSink)
}

/// [`simulate`], each trace row also handed to `sink` as it is recorded.
pub fn simulate_into<C: Controller>(
    job: &Job<'_>,
    controller: &C,
    sink: &mut dyn TraceSink,
) -> Result<SimulationResponse, Box<RunFailure>> {
    if job.plant.kind.is_analytic() && job.settings.sampling.is_none() {
        return continuous::simulate_continuous(job, controller, Recorder::new(job, sink));
    }
    simulate_sampled_into(job, controller, sink)
}

/// [`simulate_into`] with a controller computing in `f32`: sampled, as on a
/// microcontroller, at the scenario's `[sampling]` rate, or at every plant
/// step without one (a continuous run would integrate the controller's
/// state with the plant's, in `f64`).
pub fn simulate_single_into<C: Controller<f32>>(
    job: &Job<'_>,
    controller: &C,
    sink: &mut dyn TraceSink,
) -> Result<SimulationResponse, Box<RunFailure>> {
    simulate_sampled_into(job, controller, sink)
}

/// The sampled strategies, in the controller's precision `R`: MuJoCo's
/// steps on the MuJoCo plant (`contact`), else the sampled-data loop at
/// the `[sampling]` rate, or at every plant step without one.
fn simulate_sampled_into<R: Real, C: Controller<R>>(
    job: &Job<'_>,
    controller: &C,
    sink: &mut dyn TraceSink,
) -> Result<SimulationResponse, Box<RunFailure>> {
    let recorder = Recorder::new(job, sink);
    if !job.plant.kind.is_analytic() {
        #[cfg(feature = "mujoco")]
        return contact::simulate_contact(job, controller, recorder);
        #[cfg(not(feature = "mujoco"))]
        return Err(recorder.fail(RunError::Plant {
            controller: job.controller,
            t: 0.0,
            message: crate::simulation::mujoco::UNAVAILABLE.to_string(),
        }));
    }
    let every_step = settings::Sampling {
        period: job.settings.dt,
        sensor: crate::simulation::sensor::SensorSettings::default(),
    };
    let sampling = job.settings.sampling.as_ref().unwrap_or(&every_step);
    sampled::simulate_sampled(job, controller, sampling, recorder)
}
