//! Fixtures shared by the divan benchmarks (`cargo bench`) and `mecanum bench`:
//! the paper's controllers, plants and closed loops in a state taken from a
//! real run, so every benchmark times the same work.

use mecanum_control::integrate::Rk4;
use mecanum_control::{
    Configurable, Controller, Measurement, Reference, ReferenceSample, RobotModel,
};
use nalgebra::Vector4;

use crate::simulation::closed_loop::ClosedLoop;
use crate::simulation::controllers::{AnyController, ControllerId, WithController};
use crate::simulation::path_reference::PathReference;
use crate::simulation::plant::{Plant, PlantKind};
use crate::simulation::scenario::Scenario;
use mecanum_control::actuator::Actuator;

/// The path of a file shipped in the repository's `scenarios/` folder. The
/// fixtures read the shipped files at run time (not embedded in the build),
/// so editing a scenario rebuilds nothing; they need the source tree this
/// crate was built from.
pub fn shipped_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

/// The text of a shipped scenario file (`paper-nominal.toml`, `beyond/...`).
pub fn shipped_text(name: &str) -> String {
    let path = shipped_path(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read the shipped scenario {} ({e}): the fixtures need the source tree",
            path.display()
        )
    })
}

/// A shipped scenario file, loaded and validated as `run` loads it.
pub fn shipped(name: &str) -> Scenario {
    Scenario::load(&shipped_path(name))
        .unwrap_or_else(|e| panic!("shipped scenario {name} is invalid: {e}"))
}

/// The paper's scenario A (`scenarios/paper-nominal.toml`).
pub fn paper_nominal() -> Scenario {
    shipped("paper-nominal.toml")
}

/// The paper's scenario B (`scenarios/paper-disturbed.toml`).
pub fn paper_disturbed() -> Scenario {
    shipped("paper-disturbed.toml")
}

/// Writes the throughput sweep into `dir` and loads it: `samples` samples
/// of scenario B x the three controllers, 30 s at dt = 1e-3, mass mismatch
/// uniform in [0.9, 1.1] (the sweep throughput figure of `mecanum bench`).
pub fn throughput_sweep(
    dir: &std::path::Path,
    samples: u64,
) -> std::io::Result<crate::studies::sweep::Sweep> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("base.toml"), shipped_text("paper-disturbed.toml"))?;
    let text = format!(
        r#"scenario = "base.toml"
controllers = ["fxafc-g", "fxafc", "stsmc"]
samples = {samples}
seed = 1
[overrides]
"simulation.t_end" = 30.0
"simulation.dt" = 1e-3
"simulation.detail_window" = [20.0, 20.01]
[[parameter]]
key = "mismatch.mass"
distribution = "uniform"
low = 0.9
high = 1.1
"#
    );
    std::fs::write(dir.join("sweep.toml"), text)?;
    crate::studies::sweep::Sweep::load(&dir.join("sweep.toml"))
        .map_err(|e| std::io::Error::other(e.to_string()))
}

/// Scenario B with FXAFC-GS beside the paper's three controllers
/// (`scenarios/beyond/wheel-space-disturbed.toml`): the scenario of the
/// step fixtures, which configures every controller of the registry.
pub fn beyond_disturbed() -> Scenario {
    shipped("beyond/wheel-space-disturbed.toml")
}

/// One controller of scenario B, with the joint state of a run at `t = 2 s`
/// (weights and observer states away from their initial zeros).
pub struct LoopFixture {
    /// The scenario.
    pub scenario: Scenario,
    /// The plant.
    pub plant: Plant,
    /// The reference.
    pub reference: PathReference,
    /// The controllers' model.
    pub model: RobotModel,
    /// The controller.
    pub controller: AnyController,
    /// Joint state `[plant | controller]` at `t`.
    pub state: Vec<f64>,
    /// Scratch of the same length.
    pub scratch: Vec<f64>,
    /// Time of `state`, s.
    pub t: f64,
}

impl LoopFixture {
    /// The fixture for one controller (any of [`ControllerId::ALL`], from
    /// [`beyond_disturbed`]), advanced to `t = 2 s` at `dt = 1e-3`.
    pub fn new(id: ControllerId) -> Self {
        let scenario = beyond_disturbed();
        let plant = scenario.plant();
        let reference = scenario.reference.clone();
        let model = scenario.robot_model();
        let controller = scenario.build_controller(id).expect("valid");
        let mut fixture = LoopFixture {
            scenario,
            plant,
            reference,
            model,
            controller,
            state: Vec::new(),
            scratch: Vec::new(),
            t: 0.0,
        };
        let dt = 1e-3;
        let (pose, velocity) = fixture.scenario.initial_state();
        let mut system = fixture.closed_loop(&fixture.controller);
        let n = system.dimension();
        let mut x = vec![0.0; n];
        system
            .initialize(0.0, &pose, &velocity, &mut x)
            .expect("feasible");
        let mut rk4 = Rk4::new(std::array::from_fn(|_| vec![0.0; n]));
        for k in 0..2000 {
            rk4.step(&mut system, k as f64 * dt, dt, &mut x)
                .expect("runs");
        }
        fixture.scratch = vec![0.0; n];
        fixture.state = x;
        fixture.t = 2.0;
        fixture
    }

    fn closed_loop<'a, C: Controller>(&'a self, controller: &'a C) -> ClosedLoop<'a, C> {
        ClosedLoop::new(
            &self.plant,
            controller,
            &self.reference,
            &self.model,
            Actuator::ideal(self.scenario.actuator.torque_limit),
        )
    }

    /// The measurement and reference the controller sees at the fixture's state.
    pub fn inputs(&self) -> (Measurement, ReferenceSample) {
        (
            self.plant.measure(&self.state),
            self.reference.sample(self.t),
        )
    }

    /// One controller step: `evaluate` and `state_derivative` at the fixture's
    /// state (what a sampled-data controller does per sample). Returns the command.
    #[inline(never)]
    pub fn controller_step(&mut self) -> [f64; 3] {
        let (measurement, reference) = self.inputs();
        let n = self.plant.dimension();
        let step = ControllerStep {
            t: self.t,
            model: &self.model,
            state: &self.state[n..],
            scratch: &mut self.scratch[n..],
            measurement,
            reference,
        };
        // Through the concrete controller type, as a run calls it.
        self.controller.dispatch(step)
    }

    /// One closed-loop RK4 step of `dt` from the fixture's state (the state is
    /// restored from `start` first, so repeated calls time the same step).
    #[inline(never)]
    pub fn closed_loop_rk4_step(&mut self, rk4: &mut Rk4<Vec<f64>>, start: &[f64], dt: f64) -> f64 {
        self.scratch.copy_from_slice(start);
        let t = self.t;
        let mut x = std::mem::take(&mut self.scratch);
        self.controller.dispatch(Rk4Step {
            fixture: self,
            rk4,
            t,
            dt,
            x: &mut x,
        });
        let out = x[0];
        self.scratch = x;
        out
    }

    /// Scratch buffers for [`LoopFixture::closed_loop_rk4_step`].
    pub fn rk4(&self) -> Rk4<Vec<f64>> {
        Rk4::new(std::array::from_fn(|_| vec![0.0; self.state.len()]))
    }
}

/// [`LoopFixture::controller_step`] on the concrete controller.
struct ControllerStep<'a> {
    t: f64,
    model: &'a RobotModel,
    state: &'a [f64],
    scratch: &'a mut [f64],
    measurement: Measurement,
    reference: ReferenceSample,
}

impl WithController for ControllerStep<'_> {
    type Output = [f64; 3];
    #[inline(always)]
    fn call<C: Configurable>(self, c: &C) -> [f64; 3] {
        let (t, m) = (self.t, &self.measurement);
        let ev = c
            .evaluate(t, self.state, &self.reference, m)
            .expect("inside the funnel");
        let command = mecanum_control::ControlEvaluation::command(&ev);
        let torque = self.model.wheel_torques(m.pose.z, &command);
        let applied = self.model.applied_input(m.pose.z, &torque);
        c.state_derivative(t, self.state, &ev, m, &applied, self.scratch);
        command.into()
    }
}

/// [`LoopFixture::closed_loop_rk4_step`] on the concrete controller.
struct Rk4Step<'a> {
    fixture: &'a LoopFixture,
    rk4: &'a mut Rk4<Vec<f64>>,
    t: f64,
    dt: f64,
    x: &'a mut [f64],
}

impl WithController for Rk4Step<'_> {
    type Output = ();
    #[inline(always)]
    fn call<C: Configurable>(self, c: &C) {
        let mut system = self.fixture.closed_loop(c);
        self.rk4
            .step(&mut system, self.t, self.dt, self.x)
            .expect("runs");
    }
}

/// A plant of scenario B in the state of a 2 s FXAFC-G run, for derivative timing.
pub struct PlantFixture {
    /// The plant.
    pub plant: Plant,
    /// Its state.
    pub state: Vec<f64>,
    /// Output buffer.
    pub derivative: Vec<f64>,
    /// A torque inside the limit.
    pub torque: Vector4<f64>,
}

impl PlantFixture {
    /// The fixture for one plant model.
    pub fn new(kind: PlantKind) -> Self {
        let mut scenario = paper_disturbed();
        scenario.plant.model = kind;
        let plant = scenario.plant();
        let mut state = vec![0.0; plant.dimension()];
        plant.initial_state(
            &nalgebra::Vector3::new(0.3, -0.2, 0.4),
            &nalgebra::Vector3::new(0.5, 0.1, 0.2),
            &mut state,
        );
        PlantFixture {
            derivative: vec![0.0; plant.dimension()],
            plant,
            state,
            torque: Vector4::new(3.0, -2.0, 1.5, 4.0),
        }
    }

    /// One derivative evaluation at `t`.
    #[inline(never)]
    pub fn derivative(&mut self, t: f64) -> f64 {
        self.plant
            .derivative(t, &self.state, &self.torque, &mut self.derivative);
        self.derivative[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fuzz test, the no-allocation test and `mecanum bench` cover the
    /// controllers this scenario configures: it must configure every one.
    #[test]
    fn the_fixture_scenario_configures_every_controller() {
        let configured = beyond_disturbed().controller_ids();
        let missing: Vec<_> = ControllerId::ALL
            .into_iter()
            .filter(|id| !configured.contains(id))
            .map(|id| format!("[controllers.{id}]"))
            .collect();
        assert!(
            missing.is_empty(),
            "scenarios/beyond/wheel-space-disturbed.toml lacks {}: every controller of the registry needs a table there (the fixtures of the fuzz, no-allocation and bench tests)",
            missing.join(", ")
        );
    }
}
