//! A configuration run on another scenario's robot (`compare --robot`):
//! the controllers keep their tables and the model they were designed on
//! (`[robot]`), while the plant, the true robot, its friction and its drives
//! come from the other file.
//!
//! This is what trying a configuration on a robot means: the robot does not
//! change with the model a configuration assumes. A scenario's true robot
//! is its `[robot]` scaled by `[mismatch]`, so running a configuration
//! whose `[robot]` is `m_c` on a robot whose true mass is `m_r` sets
//! `mismatch.mass = m_r / m_c`, and so on for `Iz` and `I_M`. The
//! friction is the robot file's `[friction]` scaled by its own
//! `mismatch.friction`. `[mismatch]` scales masses, inertias and friction
//! only, so the two files must give the robot the same geometry
//! (`half_length`, `half_width`, `wheel_radius`).
//!
//! Taken from the robot file: `[plant]` (the model, the floor and
//! `[plant.mujoco]`), the true `[robot]`, `[friction]` and `[actuator]`
//! (the drives: torque limit, lag and the null-space friction they add).
//! Kept from the configuration's file: everything else, its task
//! (reference, disturbance, initial pose, horizon), its sampling and
//! sensor, its controllers and `[robot]`.

use mecanum_control::RobotParameters;

use super::schema::Scenario;

/// The overrides (key path, value) that put a scenario whose controllers
/// assume the robot `model` onto the robot of `robot` (the module docs say
/// which tables); or why they cannot: the two robots' geometry differs.
pub fn robot_overrides(
    model: &RobotParameters,
    robot: &Scenario,
) -> Result<Vec<(String, toml::Value)>, String> {
    let truth = robot.plant_parameters();
    for (key, of_model, of_robot) in [
        ("half_length", model.half_length, truth.half_length),
        ("half_width", model.half_width, truth.half_width),
        ("wheel_radius", model.wheel_radius, truth.wheel_radius),
    ] {
        if of_model != of_robot {
            return Err(format!(
                "the robot's {key} is {of_robot} m and the scenario's [robot] has {of_model} m: \
                 [mismatch] scales masses, inertias and friction only, so a configuration runs \
                 on a robot of its own geometry"
            ));
        }
    }
    let mismatch = toml::Table::from_iter([
        (
            "mass".to_string(),
            toml::Value::Float(truth.mass / model.mass),
        ),
        (
            "yaw_inertia".to_string(),
            toml::Value::Float(truth.yaw_inertia / model.yaw_inertia),
        ),
        (
            "wheel_inertia".to_string(),
            toml::Value::Float(truth.wheel_inertia / model.wheel_inertia),
        ),
        (
            "friction".to_string(),
            toml::Value::Float(robot.mismatch.friction),
        ),
    ]);
    Ok(vec![
        ("plant".to_string(), value(&robot.plant)?),
        ("friction".to_string(), value(&robot.friction)?),
        ("actuator".to_string(), value(&robot.actuator)?),
        ("mismatch".to_string(), toml::Value::Table(mismatch)),
    ])
}

/// A table as a TOML value.
fn value<T: serde::Serialize>(table: &T) -> Result<toml::Value, String> {
    toml::Value::try_from(table).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    fn shipped(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name)
    }

    /// `configuration` with `changes`, then put on the robot of `robot`.
    fn on(
        configuration: &str,
        changes: &[(&str, toml::Value)],
        robot: &str,
    ) -> Result<(Scenario, Scenario), String> {
        let changes: Vec<(String, toml::Value)> = changes
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        let given = Scenario::load_with_overrides(&shipped(configuration), &changes, "test")
            .map_err(|e| e.to_string())?;
        let robot = Scenario::load(&shipped(robot)).map_err(|e| e.to_string())?;
        let mut overrides = changes.clone();
        overrides.extend(robot_overrides(&given.robot, &robot)?);
        let moved = Scenario::load_with_overrides(&shipped(configuration), &overrides, "test")
            .map_err(|e| e.to_string())?;
        Ok((moved, robot))
    }

    #[test]
    fn the_configuration_keeps_its_model_and_runs_on_the_robots_plant() {
        // The controllers assume a 20 kg robot; the robot weighs 8 x 1.25 = 10 kg.
        let (moved, robot) = on(
            "deploy/nominal.toml",
            &[("robot.mass", toml::Value::Float(20.0))],
            "identify/robot.toml",
        )
        .unwrap();
        assert_eq!(moved.robot.mass, 20.0);
        assert_eq!(moved.mismatch.mass, 0.5);
        let (truth, run_on) = (robot.plant_parameters(), moved.plant_parameters());
        for (a, b) in [
            (run_on.mass, truth.mass),
            (run_on.yaw_inertia, truth.yaw_inertia),
            (run_on.wheel_inertia, truth.wheel_inertia),
        ] {
            assert!((a - b).abs() <= 1e-12 * b, "{a} against {b}");
        }
        assert_eq!(truth.mass, 10.0);
        // The friction the plant applies: the robot's, with its scale.
        let (p, q) = (moved.plant(), robot.plant());
        assert_eq!(p.friction.base, q.friction.base);
        assert_eq!(p.friction.amplitude, q.friction.amplitude);
        assert_eq!(moved.plant.model, robot.plant.model);
        // The task and the controllers are the configuration's.
        let given = Scenario::load(&shipped("deploy/nominal.toml")).unwrap();
        assert_eq!(moved.controllers, given.controllers);
        assert_eq!(moved.simulation.t_end, given.simulation.t_end);
        assert_ne!(moved.simulation.t_end, robot.simulation.t_end);
    }

    #[test]
    fn the_robots_drives_and_floor_come_with_it() {
        let (moved, robot) = on("deploy/nominal.toml", &[], "mujoco/nominal.toml").unwrap();
        assert_eq!(moved.plant, robot.plant);
        assert_eq!(moved.actuator, robot.actuator);
        assert_ne!(
            moved.actuator,
            Scenario::load(&shipped("deploy/nominal.toml"))
                .unwrap()
                .actuator,
            "the shipped MuJoCo drives add the null-space friction; deploy's do not"
        );
    }

    #[test]
    fn another_geometry_is_refused_by_name() {
        let e = on(
            "deploy/nominal.toml",
            &[("robot.wheel_radius", toml::Value::Float(0.06))],
            "identify/robot.toml",
        )
        .unwrap_err();
        assert!(e.contains("wheel_radius is 0.05 m"), "{e}");
        assert!(
            e.contains("same geometry") || e.contains("its own geometry"),
            "{e}"
        );
    }
}
