//! The MuJoCo plant checked as a plant: under constant wheel torques it
//! moves as the rigid-body plant (the same robot with round, rigid wheels
//! rolling ideally) does, within the gap its rollers and soft contact
//! explain (docs/mujoco.md, "The plant checked as a plant").
#![cfg(feature = "mujoco")]

use mecanum_control::{RobotModel, RobotParameters};
use mecanum_sim::simulation::mujoco::engine::open_loop;
use mecanum_sim::simulation::mujoco::settings::MujocoSettings;
use mecanum_sim::{Plant, PlantKind};
use nalgebra::Vector4;

fn plant(mujoco: MujocoSettings) -> Plant {
    let model = RobotModel::new(RobotParameters::default()).unwrap();
    Plant {
        mujoco,
        ..Plant::ideal(PlantKind::Mujoco, model)
    }
}

/// The three torque patterns (1 N m per wheel) and the one axis each moves
/// (`x`, `y` or `theta`) under `J+^T tau` (13).
const PATTERNS: [(&str, [f64; 4], usize); 3] = [
    ("sideways", [-1.0, 1.0, -1.0, 1.0], 0),
    ("forward", [1.0, 1.0, 1.0, 1.0], 1),
    ("turning", [1.0, -1.0, -1.0, 1.0], 2),
];

/// The rigid-body plant's displacement along `axis` after `t` s from rest
/// without friction: `a t^2 / 2` with `a = (J+^T tau) / M_q` constant.
fn rigid_displacement(tau: &Vector4<f64>, axis: usize, t: f64) -> f64 {
    let model = RobotModel::new(RobotParameters::default()).unwrap();
    let force = model.kinematics.pseudo_inverse.transpose() * tau;
    0.5 * force[axis] / model.world_inertia[axis] * t * t
}

/// Each pattern moves the robot along its axis within 5 % of the rigid
/// body (16 rollers, the default; the gap is the rollers' smaller effective radius and
/// soft contact), and along the other two by less than 1 % of that.
#[test]
fn constant_torques_move_the_robot_as_the_rigid_body() {
    for (name, tau, axis) in PATTERNS {
        let tau = Vector4::from(tau);
        let state = open_loop(&plant(MujocoSettings::default()), &tau, 1e-3, 2.0).unwrap();
        let expected = rigid_displacement(&tau, axis, 2.0);
        let gap = state[axis] / expected - 1.0;
        assert!(
            gap.abs() < 0.05,
            "{name}: {} against {expected} ({gap:+.3})",
            state[axis]
        );
        for other in (0..3).filter(|a| *a != axis) {
            assert!(
                state[other].abs() < 0.01 * expected.abs(),
                "{name}: axis {other} moved {}",
                state[other]
            );
        }
    }
}

/// Halving MuJoCo's step changes the displacement by under 1 %; 16 rollers
/// bring it closer to the rigid body than 8.
#[test]
fn the_result_converges_in_the_step_and_the_roller_count() {
    let (name, tau, axis) = PATTERNS[0];
    let tau = Vector4::from(tau);
    let at = |rollers, dt| {
        let settings = MujocoSettings {
            rollers,
            ..MujocoSettings::default()
        };
        open_loop(&plant(settings), &tau, dt, 2.0).unwrap()[axis]
    };
    let expected = rigid_displacement(&tau, axis, 2.0);
    let (coarse, fine) = (at(8, 1e-3), at(8, 5e-4));
    assert!(
        (coarse / fine - 1.0).abs() < 0.01,
        "{name}: {coarse} at 1 ms, {fine} at 0.5 ms"
    );
    let sixteen = at(16, 1e-3);
    assert!(
        (sixteen / expected - 1.0).abs() < (coarse / expected - 1.0).abs(),
        "{name}: 16 rollers {sixteen}, 8 rollers {coarse}, rigid {expected}"
    );
}
