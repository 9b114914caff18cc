//! The MuJoCo plant checked as a plant, and what it costs: the tables of
//! docs/mujoco.md, printed.
//!
//! ```text
//! export MUJOCO_DYNAMIC_LINK_DIR=$(bash scripts/mujoco-lib)
//! cargo run --release -p mecanum-sim --features mujoco --example mujoco_plant
//! ```
//!
//! 1. Open loop: constant torques (1 N m per wheel, 5 s from rest, no
//!    friction) in the three patterns of `J+^T` (13), against the rigid-body
//!    plant's closed form `a t^2 / 2`, for several roller counts, steps and
//!    floor stiffnesses.
//! 2. Cost: MuJoCo steps per second on one core, and the wall time of a
//!    30 s closed-loop run of `scenarios/mujoco/nominal.toml` (FXAFC-G,
//!    sampled at 1 kHz, dt = 1 ms).

use std::path::Path;
use std::time::Instant;

use mecanum_control::{RobotModel, RobotParameters};
use mecanum_sim::simulation::mujoco::engine::open_loop;
use mecanum_sim::simulation::mujoco::settings::MujocoSettings;
use mecanum_sim::{ControllerId, Plant, PlantKind, RunSettings, Scenario, run_scenario_with};
use nalgebra::Vector4;

const PATTERNS: [(&str, [f64; 4], usize); 3] = [
    ("sideways (x)", [-1.0, 1.0, -1.0, 1.0], 0),
    ("forward (y)", [1.0, 1.0, 1.0, 1.0], 1),
    ("turning (theta)", [1.0, -1.0, -1.0, 1.0], 2),
];
const T_END: f64 = 5.0;

fn main() {
    let model = RobotModel::new(RobotParameters::default()).unwrap();
    let cases: [(&str, MujocoSettings, f64); 6] = [
        ("8 rollers, 1 ms (default)", MujocoSettings::default(), 1e-3),
        ("8 rollers, 0.5 ms", MujocoSettings::default(), 5e-4),
        ("8 rollers, 0.25 ms", MujocoSettings::default(), 2.5e-4),
        (
            "16 rollers, 1 ms",
            MujocoSettings {
                rollers: 16,
                ..Default::default()
            },
            1e-3,
        ),
        (
            "32 rollers, 1 ms",
            MujocoSettings {
                rollers: 32,
                ..Default::default()
            },
            1e-3,
        ),
        (
            "8 rollers, 1 ms, floor 0.002 s",
            MujocoSettings {
                contact_time_constant: 0.002,
                ..Default::default()
            },
            1e-3,
        ),
    ];
    println!(
        "Open loop, 1 N m per wheel for {T_END} s from rest, no friction: displacement along the pattern's axis"
    );
    println!();
    print!("| case |");
    for (name, _, _) in PATTERNS {
        print!(" {name} |");
    }
    println!(" MuJoCo steps/s |");
    println!("|---|---|---|---|---|");
    print!("| rigid-body plant |");
    for (_, tau, axis) in PATTERNS {
        let force = model.kinematics.pseudo_inverse.transpose() * Vector4::from(tau);
        print!(
            " {:.4} |",
            0.5 * force[axis] / model.world_inertia[axis] * T_END * T_END
        );
    }
    println!(" - |");
    for (name, settings, dt) in cases {
        print!("| {name} |");
        let began = Instant::now();
        let mut steps = 0.0;
        for (_, tau, axis) in PATTERNS {
            let tau = Vector4::from(tau);
            let force = model.kinematics.pseudo_inverse.transpose() * tau;
            let rigid = 0.5 * force[axis] / model.world_inertia[axis] * T_END * T_END;
            let plant = Plant {
                mujoco: settings,
                ..Plant::ideal(PlantKind::Mujoco, model)
            };
            let state = open_loop(&plant, &tau, dt, T_END).expect("steps");
            print!(
                " {:.4} ({:+.1} %) |",
                state[axis],
                100.0 * (state[axis] / rigid - 1.0)
            );
            steps += T_END / dt;
        }
        println!(" {:.0} |", steps / began.elapsed().as_secs_f64());
    }
    println!();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/mujoco/nominal.toml");
    let scenario = Scenario::load(&path).expect("the shipped scenario loads");
    let mut settings = RunSettings::from_scenario(&scenario);
    settings.t_end = 30.0;
    for id in [ControllerId::FxafcG, ControllerId::Stsmc] {
        let began = Instant::now();
        let outcome = run_scenario_with(&scenario, id, &settings);
        let wall = began.elapsed().as_secs_f64();
        let reached = match &outcome {
            Ok(_) => settings.t_end,
            Err(f) => f.error.t(),
        };
        println!(
            "closed loop, scenarios/mujoco/nominal.toml, {id}, 30 s at dt = 1 ms: {wall:.2} s wall on one core (reached t = {reached:.3} s)"
        );
    }
}
