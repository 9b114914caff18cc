//! A run whose state becomes non-finite stops at once and names the time, the
//! controller, the state entry (axis) and the cause, keeping the trace so far.

use mecanum_control::{Controller, Measurement, ReferenceSample, Stsmc};
use mecanum_sim::simulation::runner::{Job, simulate};
use mecanum_sim::studies::bench::paper_nominal;
use mecanum_sim::{AnyController, ControllerId, RunError, RunSettings};
use nalgebra::Vector3;

/// STSMC whose y-axis disturbance estimate is poisoned from t = 0.5 s.
struct Poisoned(Stsmc);

impl Controller for Poisoned {
    type Evaluation = <Stsmc as Controller>::Evaluation;
    fn state_dimension(&self) -> usize {
        self.0.state_dimension()
    }
    fn state_entry(&self, index: usize) -> mecanum_control::StateEntry {
        self.0.state_entry(index)
    }
    fn initialize(
        &self,
        t0: f64,
        r: &ReferenceSample,
        m: &Measurement,
        s: &mut [f64],
    ) -> Result<(), mecanum_control::ControlError> {
        self.0.initialize(t0, r, m, s)
    }
    fn evaluate(
        &self,
        t: f64,
        s: &[f64],
        r: &ReferenceSample,
        m: &Measurement,
    ) -> Result<Self::Evaluation, mecanum_control::ControlError> {
        self.0.evaluate(t, s, r, m)
    }
    fn state_derivative(
        &self,
        t: f64,
        s: &[f64],
        ev: &Self::Evaluation,
        m: &Measurement,
        u: &Vector3<f64>,
        d: &mut [f64],
    ) {
        self.0.state_derivative(t, s, ev, m, u, d);
        if t >= 0.5 {
            d[7] = f64::NAN; // dhat, axis y
        }
    }
}

#[test]
fn non_finite_state_stops_the_run_and_names_the_entry() {
    let scenario = paper_nominal();
    let AnyController::Stsmc(stsmc) = scenario.build_controller(ControllerId::Stsmc).unwrap()
    else {
        unreachable!()
    };
    let controller = Poisoned(*stsmc);
    let settings = RunSettings {
        dt: 1e-3,
        t_end: 2.0,
        record_interval: 0.01,
        steady_state_from: 1.0,
        detail_window: None,
        ..RunSettings::from_scenario(&scenario)
    };
    let plant = scenario.plant();
    let reference = scenario.reference.clone();
    let model = scenario.robot_model();
    let (pose, velocity) = scenario.initial_state();
    let job = Job {
        scenario: "nominal",
        controller: ControllerId::Custom("stsmc-poisoned"),
        plant: &plant,
        reference: &reference,
        input_model: &model,
        pose,
        velocity,
        settings: &settings,
    };
    for sampled in [false, true] {
        let settings = RunSettings {
            sampling: sampled.then_some(mecanum_sim::simulation::runner::Sampling {
                period: 1e-3,
                sensor: Default::default(),
            }),
            ..settings
        };
        let job = Job {
            settings: &settings,
            ..job
        };
        let failure = simulate(&job, &controller).unwrap_err();
        let RunError::Diverged {
            controller,
            t,
            what,
        } = &failure.error
        else {
            panic!("{:?}", failure.error)
        };
        assert_eq!(controller.name(), "stsmc-poisoned");
        assert!((0.5..=0.502).contains(t), "t = {t}");
        assert_eq!(what, "controller state dhat (observer disturbance, axis) y");
        let message = failure.error.to_string();
        assert!(
            message.contains("stsmc-poisoned diverged at t = 0.50"),
            "{message}"
        );
        assert!(message.contains("became non-finite"), "{message}");
        // The partial trace ends where the run stopped and is finite.
        let last = failure.partial.trace.last().unwrap();
        assert!((0.49..=0.5).contains(&last.t), "{}", last.t);
        assert!(
            failure
                .partial
                .trace
                .iter()
                .all(|r| r.pose.iter().all(|v| v.is_finite()))
        );
    }
}
