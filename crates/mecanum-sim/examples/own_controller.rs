//! A controller of your own, run by the simulator next to the paper's FXAFC-G
//! on the same plant, reference and metrics.
//!
//! The controller is a computed-torque PD law on the design model (18),
//! `taubar = qddot_d - kd (qdot - qdot_d) - kp (q - q_d)`, ignoring the drift
//! and the disturbance: a baseline with no state. Implementing
//! `mecanum_control::Controller` is all it takes.
//!
//! `cargo run --release -p mecanum-sim --example own_controller`

use mecanum_control::nalgebra::Vector3;
use mecanum_control::{ControlError, ControlEvaluation, Controller, Measurement, ReferenceSample};
use mecanum_sim::simulation::runner::{Job, simulate};
use mecanum_sim::{ControllerId, RunSettings, Scenario, run_scenario_with};

/// A PD law with feedforward: no state.
struct Pd {
    kp: f64,
    kd: f64,
}

#[derive(Clone, Copy)]
struct PdEvaluation(Vector3<f64>);

impl ControlEvaluation for PdEvaluation {
    fn command(&self) -> Vector3<f64> {
        self.0
    }
    fn disturbance_estimate(&self) -> Vector3<f64> {
        Vector3::zeros()
    }
}

impl Controller for Pd {
    type Evaluation = PdEvaluation;
    fn state_dimension(&self) -> usize {
        0
    }
    fn initialize(
        &self,
        _: f64,
        _: &ReferenceSample,
        m: &Measurement,
        _: &mut [f64],
    ) -> Result<(), ControlError> {
        m.check_finite()
    }
    fn evaluate(
        &self,
        _: f64,
        _: &[f64],
        r: &ReferenceSample,
        m: &Measurement,
    ) -> Result<PdEvaluation, ControlError> {
        m.check_finite()?;
        Ok(PdEvaluation(
            r.acceleration - self.kd * (m.velocity - r.velocity) - self.kp * (m.pose - r.pose),
        ))
    }
    fn state_derivative(
        &self,
        _: f64,
        _: &[f64],
        _: &PdEvaluation,
        _: &Measurement,
        _: &Vector3<f64>,
        _: &mut [f64],
    ) {
    }
}

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-disturbed.toml"
    );
    let scenario = Scenario::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    let settings = RunSettings {
        dt: 1e-3,
        t_end: 30.0,
        detail_window: None,
        ..RunSettings::from_scenario(&scenario)
    };
    // The paper's controller, as configured in the file.
    let paper = run_scenario_with(&scenario, ControllerId::FxafcG, &settings).expect("runs");
    // Yours: the same plant, reference, drives and scoring, through a Job.
    let (plant, model) = (scenario.plant(), scenario.robot_model());
    let (pose, velocity) = scenario.initial_state();
    let job = Job {
        scenario: &scenario.name,
        controller: ControllerId::Custom("pd"),
        plant: &plant,
        reference: &scenario.reference,
        input_model: &model,
        pose,
        velocity,
        settings: &settings,
    };
    let mine = simulate(&job, &Pd { kp: 25.0, kd: 10.0 });
    println!("| controller | ss_rmse | settle (s) | max abs tau_cmd (N m) |\n|---|---|---|---|");
    for r in [Ok(paper), mine] {
        match r {
            Ok(r) => println!(
                "| {} | {:.3e} | {} | {:.1} |",
                r.controller,
                r.metrics.overall.ss_rmse,
                mecanum_sim::simulation::metric_columns::Style::Time
                    .format(r.metrics.overall.settle_time),
                r.metrics.torque.max_abs_tau_cmd
            ),
            Err(f) => println!("| {} | failed: {} | | |", f.partial.controller, f.error),
        }
    }
}
