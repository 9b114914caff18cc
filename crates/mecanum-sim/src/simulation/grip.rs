//! Grip: how much of the floor's friction each wheel uses.
//!
//! A Mecanum wheel touches the floor through a roller that spins freely
//! about its own axis, at 45 degrees to the axle, so the floor pushes it
//! only along that axis (across it, the roller rolls). The component along
//! the wheel's rolling direction is what turns the wheel; the torque
//! balance of wheel `i` about its axle gives it, and the force itself is
//! `sqrt 2` times larger (its other component, along the axle, is as large):
//!
//! ```text
//! r f_i = tau_i + d_i - D_i w_i - I_M wdot_i,     |F_i| = sqrt(2) |f_i|
//! ```
//!
//! Against the most the floor can give, `mu N_i`, with the static load
//! `N_i = m g / 4` (the plants given by equations have no height for the
//! centre of mass, so no load moves between the wheels when the robot
//! accelerates), the **traction ratio** is
//!
//! ```text
//! kappa_i = |F_i| / (mu N_i)
//! ```
//!
//! On those plants the wheels roll ideally by construction, and `kappa_i`
//! is what the motion *asks* of the floor: above 1, a real robot's wheel
//! would slip. On the MuJoCo plant it is *measured*: the contact forces of
//! wheel `i`'s rollers, tangential against `mu` times normal, with each
//! roller's own normal load. There a contact cannot pass 1 (the solver keeps
//! every force inside its friction cone): a wheel at the limit slides
//! instead, and its slip speed says how fast.

use mecanum_control::kinematics::{Heading, MecanumKinematics};
use nalgebra::{Vector3, Vector4};

use crate::simulation::floor::GRAVITY;
use crate::simulation::plant::{Plant, PlantKind, PlantSignals};

/// A traction ratio at or above which a wheel counts as at the floor's
/// limit. Just below 1, because on MuJoCo a sliding contact sits on its
/// friction cone up to the solver's tolerance and never above it.
pub const AT_THE_LIMIT: f64 = 0.99;

/// The grip of the four wheels at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelGrip {
    /// `kappa_i = |F_i| / (mu N_i)` per wheel: the floor force the wheel
    /// transmits (asks for, on the plants given by equations) against the
    /// most friction gives.
    pub traction_ratio: [f64; 4],
    /// How fast each wheel's contact slides on the floor, m/s (the fastest
    /// of its rollers touching it); `None` on the plants that roll ideally.
    pub slip_speed: Option<[f64; 4]>,
}

impl WheelGrip {
    /// The largest traction ratio of the four wheels.
    pub fn peak_traction_ratio(&self) -> f64 {
        self.traction_ratio.iter().copied().fold(0.0, f64::max)
    }

    /// The grip that a plant given by equations (not `mujoco`) asks of its
    /// floor in state `state` with derivative `dstate`, under the wheel
    /// torques `torque` (after saturation and lag) and the signals `D(t)`,
    /// `d(t)` at that time.
    pub fn implied(
        plant: &Plant,
        signals: &PlantSignals,
        state: &[f64],
        dstate: &[f64],
        torque: &Vector4<f64>,
    ) -> WheelGrip {
        WheelGrip::of_wheels(
            plant,
            signals,
            &plant.wheel_speeds(state),
            &wheel_accelerations(plant, state, dstate),
            torque,
        )
    }

    /// The grip of wheels turning at `w` with accelerations `wdot` under
    /// `torque` and `signals` (on ideal rollers): the floor force
    /// `sqrt(2) |tau + d - D w - I_M wdot| / r` against `mu m g / 4`.
    pub fn of_wheels(
        plant: &Plant,
        signals: &PlantSignals,
        w: &Vector4<f64>,
        wdot: &Vector4<f64>,
        torque: &Vector4<f64>,
    ) -> WheelGrip {
        let p = &plant.model.parameters;
        let rolling = (torque + signals.disturbance
            - signals.friction.component_mul(w)
            - wdot * p.wheel_inertia)
            / p.wheel_radius;
        WheelGrip::of_rolling_forces(plant, &rolling)
    }

    /// The grip of ideal rollers whose rolling-direction forces are `f`
    /// (N): `sqrt(2) |f_i|` against `mu m g / 4`.
    fn of_rolling_forces(plant: &Plant, f: &Vector4<f64>) -> WheelGrip {
        let p = &plant.model.parameters;
        let limit = plant.floor_friction * p.mass * GRAVITY / 4.0;
        WheelGrip {
            traction_ratio: std::array::from_fn(|i| std::f64::consts::SQRT_2 * f[i].abs() / limit),
            slip_speed: None,
        }
    }
}

/// The least floor forces that move the robot `plant` (rigid, its wheels
/// rolling ideally) at heading `theta` with world acceleration `qddot`:
/// the chassis needs the wrench `W = R(theta)^T (m xddot, m yddot, Iz
/// thetaddot)` in its own frame, the wheels' rolling forces `f` give
/// `W = r J+^T f`, and of the many `f` that do (four wheels, three
/// directions) the least in the least-squares sense is `f = J^T W / r`.
/// Returns `f` (N, along each wheel's rolling direction) and the grip it
/// asks of the floor.
///
/// Any torque pattern that makes this motion asks at least these forces
/// of the floor in that sense; the one that asks exactly these is
/// `tau = r f + I_M wdot + D w - d`. The design model's own pattern (17)
/// differs from it by torques in the wheels' null space (`J tau = 0`),
/// which move nothing but make the wheels push against each other through
/// the floor when the friction differs between wheels.
pub fn least_for_motion(
    plant: &Plant,
    theta: f64,
    qddot: &Vector3<f64>,
) -> (Vector4<f64>, WheelGrip) {
    let p = &plant.model.parameters;
    let world = Vector3::new(p.mass * qddot.x, p.mass * qddot.y, p.yaw_inertia * qddot.z);
    let wrench = Heading::new(theta).rotate_back(&world);
    let f = plant.model.kinematics.jacobian.transpose() * wrench / p.wheel_radius;
    (f, WheelGrip::of_rolling_forces(plant, &f))
}

/// The wheels' angular accelerations `wdot`, rad/s^2, of a state and its
/// derivative: the derivative itself on `wheel-space`, otherwise
/// [`world_wheel_accelerations`] of the world velocity and acceleration.
pub fn wheel_accelerations(plant: &Plant, state: &[f64], dstate: &[f64]) -> Vector4<f64> {
    match plant.kind {
        PlantKind::WheelSpace => Vector4::new(dstate[3], dstate[4], dstate[5], dstate[6]),
        PlantKind::RigidBody | PlantKind::Design | PlantKind::Mujoco => world_wheel_accelerations(
            &plant.model.kinematics,
            state[2],
            &Vector3::new(state[3], state[4], state[5]),
            &Vector3::new(dstate[3], dstate[4], dstate[5]),
        ),
    }
}

/// The rate of `w = J+ R(theta)^T qdot` for a robot at heading `theta`
/// with world velocity `qdot` and acceleration `qddot`:
/// `wdot = J+ (R^T qddot + thetadot (v_y, -v_x, 0))` with `v = R^T qdot`.
pub fn world_wheel_accelerations(
    kinematics: &MecanumKinematics,
    theta: f64,
    qdot: &Vector3<f64>,
    qddot: &Vector3<f64>,
) -> Vector4<f64> {
    let heading = Heading::new(theta);
    let v = heading.rotate_back(qdot);
    let a = heading.rotate_back(qddot);
    let turning = Vector3::new(v.y, -v.x, 0.0) * qdot.z;
    kinematics.wheel_speeds_from_body(&(a + turning))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::floor::DEFAULT_FLOOR_FRICTION;
    use mecanum_control::{RobotModel, RobotParameters};

    fn plant(kind: PlantKind) -> Plant {
        Plant::ideal(kind, RobotModel::new(RobotParameters::default()).unwrap())
    }

    /// Straight ahead from rest under one torque on every wheel: the wheels'
    /// torque goes into the chassis (`m/4` each) and their own spin, and the
    /// floor force is `sqrt 2` times the chassis's share.
    #[test]
    fn a_straight_start_asks_the_floor_for_the_chassis_share() {
        for kind in PlantKind::ANALYTIC {
            let plant = plant(kind);
            let p = plant.model.parameters;
            let tau = 1.0;
            let torque = Vector4::new(tau, tau, tau, tau);
            let mut state = vec![0.0; plant.dimension()];
            let mut dstate = vec![0.0; plant.dimension()];
            plant.initial_state(&Vector3::zeros(), &Vector3::zeros(), &mut state);
            plant.derivative(0.0, &state, &torque, &mut dstate);
            let grip = WheelGrip::implied(&plant, &plant.signals(0.0), &state, &dstate, &torque);
            // a = 4 tau / (r (m + 4 I_M / r^2)); the floor's share per wheel m a / 4.
            let r = p.wheel_radius;
            let a = 4.0 * tau / (r * (p.mass + 4.0 * p.wheel_inertia / (r * r)));
            let expected = std::f64::consts::SQRT_2 * p.mass * a
                / 4.0
                / (DEFAULT_FLOOR_FRICTION * p.mass * GRAVITY / 4.0);
            for ratio in grip.traction_ratio {
                assert!(
                    (ratio - expected).abs() < 1e-9 * expected,
                    "{kind:?}: {ratio} != {expected}"
                );
            }
            assert!(grip.slip_speed.is_none());
        }
    }

    /// Where the wheels agree (equal torques, no friction), the rigid
    /// body's wheel balance and the least floor forces are the same.
    #[test]
    fn the_least_floor_forces_of_a_straight_start_are_its_wheel_balance() {
        let plant = plant(PlantKind::RigidBody);
        let torque = Vector4::new(1.0, 1.0, 1.0, 1.0);
        let state = [0.0; 6];
        let mut dstate = [0.0; 6];
        plant.derivative(0.0, &state, &torque, &mut dstate);
        let implied = WheelGrip::implied(&plant, &plant.signals(0.0), &state, &dstate, &torque);
        let qddot = Vector3::new(dstate[3], dstate[4], dstate[5]);
        let (_, least) = least_for_motion(&plant, 0.0, &qddot);
        for i in 0..4 {
            assert!(
                (implied.traction_ratio[i] - least.traction_ratio[i]).abs() < 1e-12,
                "{implied:?} {least:?}"
            );
        }
    }

    /// Turning on the spot at a steady rate: nothing accelerates, so the
    /// floor carries only what friction takes (none here): no force at all,
    /// however fast the robot turns (the centripetal pull of the chassis
    /// is zero at its own centre).
    #[test]
    fn a_steady_spin_asks_nothing() {
        let plant = plant(PlantKind::RigidBody);
        let mut state = vec![0.0; 6];
        state[5] = 2.0;
        let mut dstate = vec![0.0; 6];
        plant.derivative(0.0, &state, &Vector4::zeros(), &mut dstate);
        let grip = WheelGrip::implied(
            &plant,
            &plant.signals(0.0),
            &state,
            &dstate,
            &Vector4::zeros(),
        );
        assert!(grip.peak_traction_ratio() < 1e-12, "{grip:?}");
    }

    #[test]
    fn the_wheel_accelerations_of_a_turning_robot_match_the_rate_of_its_wheel_speeds() {
        let plant = plant(PlantKind::RigidBody);
        let torque = Vector4::new(2.0, -1.0, 0.5, 3.0);
        let state = [0.1, -0.2, 0.7, 0.3, -0.4, 0.9];
        let mut dstate = [0.0; 6];
        plant.derivative(0.0, &state, &torque, &mut dstate);
        let h = 1e-6;
        let ahead: Vec<f64> = state.iter().zip(&dstate).map(|(x, d)| x + h * d).collect();
        let behind: Vec<f64> = state.iter().zip(&dstate).map(|(x, d)| x - h * d).collect();
        let numeric = (plant.wheel_speeds(&ahead) - plant.wheel_speeds(&behind)) / (2.0 * h);
        let exact = wheel_accelerations(&plant, &state, &dstate);
        assert!(
            (numeric - exact).norm() < 1e-6 * exact.norm(),
            "{numeric} {exact}"
        );
    }
}
