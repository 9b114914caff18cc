//! The scenario schema: [`Scenario`] and its tables, as the file writes
//! them, and what a run reads off them (the plant, the controllers, the
//! scoring funnel, the initial state).

use mecanum_control::error::Num;
use mecanum_control::{PrescribedPerformance, RobotModel, RobotParameters};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::controller_set::ControllerSet;
use crate::simulation::conditions::{MismatchSettings, SamplingSettings};
use crate::simulation::controllers::{AnyController, ControllerId, ControllerSpec, LocatedProblem};
use crate::simulation::disturbance::WheelDisturbance;
use crate::simulation::floor::DEFAULT_FLOOR_FRICTION;
use crate::simulation::friction::ViscousFriction;
use crate::simulation::mujoco::settings::MujocoSettings;
use crate::simulation::path_reference::PathReference;
use crate::simulation::plant::{Plant, PlantKind};
use crate::simulation::sensor::SensorSettings;
use mecanum_control::actuator::Actuator;

/// A complete simulation scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name used in output file names (`nominal`, `disturbed`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Step, horizon and recording.
    pub simulation: SimulationSettings,
    /// The robot (Table 1): the plant's and the controllers' nominal model.
    pub robot: RobotParameters,
    /// Which plant equations.
    pub plant: PlantSettings,
    /// `D(t)`.
    pub friction: ViscousFriction,
    /// `d(t)`; absent means none.
    #[serde(default)]
    pub disturbance: WheelDisturbance,
    /// Initial pose and velocity of the robot.
    pub initial: InitialState,
    /// The trajectory to track: `[reference.lemniscate]`, `.circle`,
    /// `.constant`, or a path of one's own, `.table` or `.waypoints`.
    pub reference: PathReference,
    /// The controllers this scenario configures, one table each.
    pub controllers: ControllerSet,
    /// The wheel drives: torque limit, saturation mode and lag.
    pub actuator: Actuator,
    /// Sampled-data mode; absent = continuous (the paper).
    #[serde(default)]
    pub sampling: Option<SamplingSettings>,
    /// Sensor noise, quantisation and delay (needs `[sampling]`).
    #[serde(default)]
    pub sensor: Option<SensorSettings>,
    /// Plant parameters relative to the controllers' nominal ones.
    #[serde(default)]
    pub mismatch: MismatchSettings,
}

/// Step, horizon and what is recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSettings {
    /// Horizon, s (project default 100; not printed in the paper).
    pub t_end: f64,
    /// Fixed RK4 step, s (project default 1e-4).
    pub dt: f64,
    /// Interval between trace rows, s (default 0.01): a multiple of `dt`.
    #[serde(default = "default_record_interval")]
    pub record_interval: f64,
    /// Start of the steady-state window for `ss_*` metrics, s (default 20).
    #[serde(default = "default_steady_state_from")]
    pub steady_state_from: f64,
    /// Error threshold of `settle_time`, m or rad (default 0.05).
    #[serde(default = "default_settle_threshold")]
    pub settle_threshold: f64,
    /// A window `[t0, t1]` (s) recorded at every step, for zoomed figures.
    #[serde(default)]
    pub detail_window: Option<[f64; 2]>,
}

fn default_record_interval() -> f64 {
    0.01
}
fn default_steady_state_from() -> f64 {
    20.0
}
fn default_settle_threshold() -> f64 {
    0.05
}
fn default_floor_friction() -> f64 {
    DEFAULT_FLOOR_FRICTION
}

/// Plant selection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSettings {
    /// `wheel-space`, `rigid-body`, `design` or `mujoco`.
    pub model: PlantKind,
    /// The floor's friction coefficient `mu` (0.8, rubber on a dry lab
    /// floor; 0.5 is a dusty or polished one): the contacts of the `mujoco`
    /// plant, and what every plant's grip figures are measured against
    /// (`peak_traction`, `grip_limited`; docs/metrics.md).
    #[serde(default = "default_floor_friction")]
    pub floor_friction: f64,
    /// `[plant.mujoco]`: how the MuJoCo plant's model is built (only with
    /// `model = "mujoco"`; absent, every default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mujoco: Option<MujocoSettings>,
}

/// Initial state of the robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// `(x0, y0, theta0)`, (m, m, rad).
    pub pose: [f64; 3],
    /// World velocity at t = 0 (default at rest).
    #[serde(default)]
    pub velocity: [f64; 3],
}

impl Scenario {
    /// The files the scenario reads besides its own (its pose table, if
    /// any), as loaded (a relative path made relative to the scenario's file).
    pub fn files_read(&self) -> Vec<&std::path::Path> {
        match &self.reference {
            PathReference::Table { table, .. } => vec![table.file.as_path()],
            _ => Vec::new(),
        }
    }

    /// The specification controller `id` runs with: the scenario's table,
    /// or the controller's defaults if the scenario has none
    /// ([`ControllerSpec::default_for`]).
    pub fn controller_spec(&self, id: ControllerId) -> Option<ControllerSpec> {
        self.controllers
            .get(id)
            .cloned()
            .or_else(|| ControllerSpec::default_for(id))
    }

    /// The columns of controller `id`'s trace: `rho` only if it has a funnel.
    pub fn trace_columns(&self, id: ControllerId) -> crate::simulation::trace::TraceColumns {
        let has_funnel = self
            .controller_spec(id)
            .is_some_and(|spec| spec.funnel().is_some());
        crate::simulation::trace::TraceColumns::for_funnel(has_funnel)
    }

    /// The robot model (plant and controllers' nominal model).
    pub fn robot_model(&self) -> RobotModel {
        RobotModel::new(self.robot).expect("validated")
    }

    /// The true robot's parameters: `[robot]` scaled by `[mismatch]`.
    pub fn plant_parameters(&self) -> RobotParameters {
        let m = &self.mismatch;
        let mut parameters = self.robot;
        parameters.mass *= m.mass;
        parameters.yaw_inertia *= m.yaw_inertia;
        parameters.wheel_inertia *= m.wheel_inertia;
        parameters
    }

    /// The plant: the nominal robot scaled by `[mismatch]`.
    pub fn plant(&self) -> Plant {
        let m = &self.mismatch;
        let mut friction = self.friction.clone();
        for i in 0..4 {
            friction.base[i] *= m.friction;
            friction.amplitude[i] *= m.friction;
        }
        Plant {
            kind: self.plant.model,
            model: RobotModel::new(self.plant_parameters()).expect("validated"),
            friction,
            disturbance: self.disturbance.clone(),
            floor_friction: self.plant.floor_friction,
            mujoco: self.plant.mujoco.unwrap_or_default(),
        }
    }

    /// The funnel used to score every controller (`bound_margin`, `max_abs_z`):
    /// that of the first controller (in [`ControllerId::ALL`] order) that has
    /// one, i.e. FXAFC-G's, or the paper's if none has.
    pub fn scoring_funnel(&self) -> PrescribedPerformance {
        self.controllers
            .iter()
            .find_map(ControllerSpec::funnel)
            .unwrap_or(PrescribedPerformance::PAPER)
    }

    /// Initial pose and velocity.
    pub fn initial_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            Vector3::from(self.initial.pose),
            Vector3::from(self.initial.velocity),
        )
    }

    /// The controllers this scenario configures, in [`ControllerId::ALL`] order.
    pub fn controller_ids(&self) -> Vec<ControllerId> {
        self.controllers.iter().map(ControllerSpec::id).collect()
    }

    /// Builds a controller; a problem is located by its full key path
    /// (`controllers.fxafc-g.observer.fxeso.k_d`).
    pub fn build_controller(&self, id: ControllerId) -> Result<AnyController, LocatedProblem> {
        let section = format!("{}.{id}", ControllerSet::KEY);
        let spec = self.controller_spec(id).ok_or_else(|| {
            (
                section.clone(),
                format!("the scenario has no [{section}] table, needed to run {id} (it has no defaults): add one"),
            )
        })?;
        let spec = &spec;
        let within = |(key, message): LocatedProblem| {
            let key = if key.is_empty() {
                section.clone()
            } else {
                format!("{section}.{key}")
            };
            (key, message)
        };
        let controller = spec.build(&self.robot_model()).map_err(within)?;
        if let Some(funnel) = spec.funnel() {
            self.check_funnel_at_start(&funnel).map_err(within)?;
        }
        Ok(controller)
    }

    /// Refuses a funnel that the initial error already leaves.
    fn check_funnel_at_start(&self, funnel: &PrescribedPerformance) -> Result<(), LocatedProblem> {
        use mecanum_control::Reference;
        let (pose, _) = self.initial_state();
        let r = self.reference.sample(0.0);
        for i in 0..3 {
            let e = pose[i] - r.pose[i];
            let eta = funnel.bound(0.0).0;
            if e.abs() >= eta {
                return Err((
                    "funnel.eta0".into(),
                    format!(
                        "the funnel is infeasible from the start on axis {}: |e(0)| = {} >= eta(0) = {} (by {}); raise eta0 above {}",
                        mecanum_control::error::AXIS_NAMES[i],
                        Num(e.abs()),
                        Num(eta),
                        Num(e.abs() - eta),
                        Num(e.abs())
                    ),
                ));
            }
        }
        Ok(())
    }
}
