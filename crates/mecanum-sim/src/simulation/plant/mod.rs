//! Plant models of docs/model.md §3, selectable per scenario.
//!
//! | kind | state | equations |
//! |---|---|---|
//! | `wheel-space` (default, the paper's) | `(x, y, theta, w1..w4)` | `M wdot = tau_sat + d - D w`, `qdot = R J w` (15) |
//! | `rigid-body` (exact ideal rolling) | `(q, qdot)` | `M_q qddot = R J+^T (tau_sat + d - D J+ R^T qdot)` |
//! | `design` | `(q, qdot)` | `qddot = F(theta) qdot + taubar_applied + dbar` (18) |
//! | `mujoco` (contact physics) | `(q, qdot, w1..w4)` as read from MuJoCo | none: MuJoCo steps it ([`crate::simulation::mujoco`]) |
//!
//! Every derivative of the analytic kinds is a pure function of `(t, state, torque)` that allocates nothing.
//! The two world-frame models coincide when `M` is derived from `J`; the
//! wheel-space model differs when the robot turns because (15) writes
//! Newton's law in the rotating body frame without the `omega x (m v)` term,
//! and it has a wheel null-space mode `[1, 1, -1, -1]` the rigid body lacks.

mod design;
mod rigid_body;
mod wheel_space;

use mecanum_control::kinematics::{Heading, rotate};
use mecanum_control::{Measurement, RobotModel};
use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::simulation::disturbance::WheelDisturbance;
use crate::simulation::floor::DEFAULT_FLOOR_FRICTION;
use crate::simulation::friction::ViscousFriction;
use crate::simulation::mujoco::settings::MujocoSettings;

pub use design::design_derivative;
pub use rigid_body::rigid_body_derivative;
pub use wheel_space::wheel_space_derivative;

/// Which plant model to integrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    /// `(x, y, theta, w1..w4)`, (15) in wheel space. The paper's simulation plant.
    #[default]
    WheelSpace,
    /// `(q, qdot)`, the exact ideal-rolling rigid body.
    RigidBody,
    /// `(q, qdot)`, the design model (18) itself.
    Design,
    /// `(q, qdot, w)` read from MuJoCo's contact physics: rollers on a floor
    /// with friction (docs/mujoco.md). Needs the `mujoco` cargo feature to run.
    Mujoco,
}

impl PlantKind {
    /// The name used in scenario files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            PlantKind::WheelSpace => "wheel-space",
            PlantKind::RigidBody => "rigid-body",
            PlantKind::Design => "design",
            PlantKind::Mujoco => "mujoco",
        }
    }

    /// Every plant model.
    pub const ALL: [PlantKind; 4] = [
        PlantKind::WheelSpace,
        PlantKind::RigidBody,
        PlantKind::Design,
        PlantKind::Mujoco,
    ];

    /// The plants given by equations: every kind but `mujoco`, the ones
    /// with a derivative to integrate (and that every build has).
    pub const ANALYTIC: [PlantKind; 3] = [
        PlantKind::WheelSpace,
        PlantKind::RigidBody,
        PlantKind::Design,
    ];

    /// Whether the plant is given by equations (not by MuJoCo).
    pub fn is_analytic(&self) -> bool {
        *self != PlantKind::Mujoco
    }

    /// Parses a name as written in scenario files.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// `D(t)` and `d(t)` at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantSignals {
    /// Friction coefficients `D_i(t)`, N m s/rad.
    pub friction: Vector4<f64>,
    /// Wheel disturbance `d_i(t)`, N m.
    pub disturbance: Vector4<f64>,
}

/// A plant: a model kind, the true robot, its friction and its disturbance.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Which equations.
    pub kind: PlantKind,
    /// The true robot.
    pub model: RobotModel,
    /// `D(t)`.
    pub friction: ViscousFriction,
    /// `d(t)`.
    pub disturbance: WheelDisturbance,
    /// The floor's friction coefficient `mu`: MuJoCo's contacts on the
    /// `mujoco` kind, and what every kind's grip is measured against
    /// ([`crate::simulation::grip`]).
    pub floor_friction: f64,
    /// How the `mujoco` kind builds and steps its model (read by no other kind).
    pub mujoco: MujocoSettings,
}

impl Plant {
    /// The robot `model` as a plant of `kind` with neither friction nor
    /// disturbance, the default floor and the default MuJoCo settings: what open-loop checks
    /// start from (`Plant { mujoco: ..., ..Plant::ideal(kind, model) }`).
    pub fn ideal(kind: PlantKind, model: RobotModel) -> Self {
        Plant {
            kind,
            model,
            friction: ViscousFriction::constant([0.0; 4]),
            disturbance: WheelDisturbance::none(),
            floor_friction: DEFAULT_FLOOR_FRICTION,
            mujoco: MujocoSettings::default(),
        }
    }

    /// Length of the state vector: 7 for `wheel-space`, 10 for `mujoco`, 6 otherwise.
    pub fn dimension(&self) -> usize {
        match self.kind {
            PlantKind::WheelSpace => 7,
            PlantKind::RigidBody | PlantKind::Design => 6,
            PlantKind::Mujoco => 10,
        }
    }

    /// Writes the state for pose `q0` and world velocity `qdot0`.
    pub fn initial_state(&self, pose: &Vector3<f64>, velocity: &Vector3<f64>, state: &mut [f64]) {
        state[..3].copy_from_slice(pose.as_slice());
        match self.kind {
            PlantKind::WheelSpace => {
                let w = self
                    .model
                    .kinematics
                    .wheel_speeds_from_world(pose.z, velocity);
                state[3..7].copy_from_slice(w.as_slice());
            }
            PlantKind::RigidBody | PlantKind::Design => {
                state[3..6].copy_from_slice(velocity.as_slice())
            }
            PlantKind::Mujoco => {
                state[3..6].copy_from_slice(velocity.as_slice());
                let w = self
                    .model
                    .kinematics
                    .wheel_speeds_from_world(pose.z, velocity);
                state[6..10].copy_from_slice(w.as_slice());
            }
        }
    }

    /// The name of state entry `index` (`x`, `theta`, `w2`, `ydot`, ...).
    pub fn state_name(&self, index: usize) -> &'static str {
        const WHEEL: [&str; 7] = ["x", "y", "theta", "w1", "w2", "w3", "w4"];
        const WORLD: [&str; 6] = ["x", "y", "theta", "xdot", "ydot", "thetadot"];
        const CONTACT: [&str; 10] = [
            "x", "y", "theta", "xdot", "ydot", "thetadot", "w1", "w2", "w3", "w4",
        ];
        let names: &[&str] = match self.kind {
            PlantKind::WheelSpace => &WHEEL,
            PlantKind::RigidBody | PlantKind::Design => &WORLD,
            PlantKind::Mujoco => &CONTACT,
        };
        names.get(index).copied().unwrap_or("drive torque lag")
    }

    /// Pose and world velocity (exact).
    #[inline]
    pub fn measure(&self, state: &[f64]) -> Measurement {
        self.measure_at(&Heading::new(state[2]), state)
    }

    /// [`Plant::measure`] with the heading `state[2]` already evaluated.
    #[inline]
    pub fn measure_at(&self, heading: &Heading, state: &[f64]) -> Measurement {
        let pose = Vector3::new(state[0], state[1], state[2]);
        let velocity = match self.kind {
            PlantKind::WheelSpace => {
                let w = Vector4::new(state[3], state[4], state[5], state[6]);
                self.model.kinematics.world_velocity_at(heading, &w)
            }
            PlantKind::RigidBody | PlantKind::Design | PlantKind::Mujoco => {
                Vector3::new(state[3], state[4], state[5])
            }
        };
        Measurement { pose, velocity }
    }

    /// Wheel speeds `w` (rad/s): the state itself (the wheels' own on
    /// `mujoco`, which can slip), or `J+ R^T qdot`.
    pub fn wheel_speeds(&self, state: &[f64]) -> Vector4<f64> {
        match self.kind {
            PlantKind::WheelSpace => Vector4::new(state[3], state[4], state[5], state[6]),
            PlantKind::Mujoco => Vector4::new(state[6], state[7], state[8], state[9]),
            PlantKind::RigidBody | PlantKind::Design => {
                let m = self.measure(state);
                self.model
                    .kinematics
                    .wheel_speeds_from_world(m.pose.z, &m.velocity)
            }
        }
    }

    /// The state derivative for the wheel torques `torque` (already saturated).
    #[inline]
    pub fn derivative(&self, t: f64, state: &[f64], torque: &Vector4<f64>, dstate: &mut [f64]) {
        self.derivative_with(
            &self.signals(t),
            &Heading::new(state[2]),
            state,
            torque,
            dstate,
        )
    }

    /// The time-dependent inputs of the plant at `t`: `D(t)` and `d(t)`.
    #[inline]
    pub fn signals(&self, t: f64) -> PlantSignals {
        PlantSignals {
            friction: self.friction.coefficients(t),
            disturbance: self.disturbance.value(t),
        }
    }

    /// The state derivative with `D(t)`, `d(t)` and the heading `state[2]` already evaluated.
    #[inline]
    pub fn derivative_with(
        &self,
        signals: &PlantSignals,
        heading: &Heading,
        state: &[f64],
        torque: &Vector4<f64>,
        dstate: &mut [f64],
    ) {
        let friction = signals.friction;
        let wheel_torque = torque + signals.disturbance;
        match self.kind {
            PlantKind::WheelSpace => wheel_space_derivative(
                &self.model,
                &friction,
                heading,
                state,
                &wheel_torque,
                dstate,
            ),
            PlantKind::RigidBody => rigid_body_derivative(
                &self.model,
                &friction,
                heading,
                state,
                &wheel_torque,
                dstate,
            ),
            PlantKind::Design => design_derivative(
                &self.model,
                &friction,
                heading,
                state,
                &wheel_torque,
                dstate,
            ),
            // MuJoCo has no derivative to give: the runner steps MuJoCo
            // instead. What stands here is the rigid-body plant's (the
            // limit of the contact model with round, rigid wheels), the
            // wheels rolling ideally, so that nothing reading a derivative
            // of this kind reads garbage.
            PlantKind::Mujoco => {
                rigid_body_derivative(
                    &self.model,
                    &friction,
                    heading,
                    &state[..6],
                    &wheel_torque,
                    &mut dstate[..6],
                );
                let body = heading.rotate_back(&Vector3::new(dstate[3], dstate[4], dstate[5]));
                let wdot = self.model.kinematics.wheel_speeds_from_body(&body);
                dstate[6..10].copy_from_slice(wdot.as_slice());
            }
        }
    }

    /// The world acceleration `qddot` from a state and its derivative.
    #[inline]
    pub fn world_acceleration(&self, state: &[f64], dstate: &[f64]) -> Vector3<f64> {
        match self.kind {
            PlantKind::WheelSpace => {
                // qddot = d/dt (R J w) = thetadot R' J w + R J wdot
                let theta = state[2];
                let w = Vector4::new(state[3], state[4], state[5], state[6]);
                let wdot = Vector4::new(dstate[3], dstate[4], dstate[5], dstate[6]);
                let body = self.model.kinematics.body_velocity(&w);
                let (s, c) = libm::sincos(theta);
                let thetadot = body.z;
                let turning =
                    Vector3::new(-s * body.x - c * body.y, c * body.x - s * body.y, 0.0) * thetadot;
                turning + rotate(theta, &self.model.kinematics.body_velocity(&wdot))
            }
            PlantKind::RigidBody | PlantKind::Design | PlantKind::Mujoco => {
                Vector3::new(dstate[3], dstate[4], dstate[5])
            }
        }
    }

    /// Kinetic energy, J: `w^T M w / 2` (wheel space), `qdot^T M_q qdot / 2`,
    /// or on `mujoco` the chassis's and the wheels' spin apart
    /// (`(m |v|^2 + Iz thetadot^2 + I_M |w|^2) / 2`, the rollers left out).
    pub fn kinetic_energy(&self, state: &[f64]) -> f64 {
        match self.kind {
            PlantKind::Mujoco => {
                let p = &self.model.parameters;
                let w = self.wheel_speeds(state);
                0.5 * (p.mass * (state[3] * state[3] + state[4] * state[4])
                    + p.yaw_inertia * state[5] * state[5]
                    + p.wheel_inertia * w.norm_squared())
            }
            PlantKind::WheelSpace => {
                let w = self.wheel_speeds(state);
                0.5 * w.dot(&(self.model.inertia * w))
            }
            PlantKind::RigidBody | PlantKind::Design => {
                let v = Vector3::new(state[3], state[4], state[5]);
                0.5 * v.dot(&self.model.world_inertia.component_mul(&v))
            }
        }
    }

    /// The lumped disturbance of the design model that the observers estimate:
    /// `qddot - F(theta) qdot - taubar_applied`, with the true `D(t)`.
    pub fn lumped_disturbance(
        &self,
        t: f64,
        measurement: &Measurement,
        acceleration: &Vector3<f64>,
        torque: &Vector4<f64>,
    ) -> Vector3<f64> {
        let theta = measurement.pose.z;
        let drift = self
            .model
            .drift(theta, &self.friction.coefficients(t), &measurement.velocity);
        acceleration - drift - self.model.applied_input(theta, torque)
    }
}

#[cfg(test)]
mod tests;
