//! `--set KEY=VALUE`, `--t-end` and `--dt`: one way to change a run, the
//! same on every command that runs a scenario (and the same as Python's
//! `Scenario.with_overrides`): each is an override by key path, applied to
//! the file's values before they are checked
//! ([`mecanum_sim::Scenario::load_with_overrides`]), so the windows that
//! depend on the horizon follow it by one rule
//! (`mecanum_sim::simulation::scenario::horizon`).

use std::path::Path;

use mecanum_sim::Scenario;
use mecanum_sim::simulation::scenario::on_robot::robot_overrides;
use mecanum_sim::simulation::scenario::parse_value;

use crate::error::CliError;

/// The scenario changes of a command's line.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ScenarioChanges {
    /// Set a scenario value by key path, as a sweep file's overrides do
    /// (repeatable): `--set robot.mass=9.0 --set plant.model=rigid-body`. A
    /// relative path (`reference.table.file`) is relative to the current
    /// directory.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The horizon, s (`--set simulation.t_end=...`); the windows that no
    /// longer fit follow it.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// The RK4 step, s (`--set simulation.dt=...`).
    #[arg(long)]
    pub dt: Option<f64>,
}

impl ScenarioChanges {
    /// True if nothing is changed.
    pub fn is_empty(&self) -> bool {
        self.set.is_empty() && self.t_end.is_none() && self.dt.is_none()
    }

    /// The changes as `(key path, value)` overrides, in the order given,
    /// `--t-end` and `--dt` last; a key given twice is refused.
    pub fn overrides(&self) -> Result<Vec<(String, toml::Value)>, CliError> {
        let mut overrides: Vec<(String, toml::Value)> = Vec::new();
        for text in &self.set {
            let Some((key, value)) = text.split_once('=') else {
                return Err(CliError::Input(format!(
                    "--set {text:?}: give KEY=VALUE, e.g. --set robot.mass=9.0"
                )));
            };
            let value = parse_value(value.trim())
                .map_err(|e| CliError::Input(format!("--set {text:?}: {e}")))?;
            overrides.push((key.trim().to_string(), value));
        }
        for (flag, key, value) in [
            ("--t-end", "simulation.t_end", self.t_end),
            ("--dt", "simulation.dt", self.dt),
        ] {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0) {
                    return Err(CliError::Input(format!(
                        "{flag} {v}: must be a finite number > 0"
                    )));
                }
                overrides.push((key.to_string(), toml::Value::Float(v)));
            }
        }
        for (i, (key, _)) in overrides.iter().enumerate() {
            if overrides[..i].iter().any(|(k, _)| k == key) {
                return Err(CliError::Input(format!(
                    "`{key}` is set twice (by --set, --t-end or --dt); set it once"
                )));
            }
        }
        Ok(overrides)
    }

    /// Loads the scenario at `path` with the changes applied to its values
    /// before anything is checked, so `--t-end 40` runs a file whose own
    /// path ends at 40 s.
    pub fn load(&self, path: &Path) -> Result<Scenario, CliError> {
        Ok(Scenario::load_with_overrides(
            path,
            &self.overrides()?,
            "--set/--t-end/--dt",
        )?)
    }

    /// [`ScenarioChanges::load`] for a command that runs the scenario: a
    /// plant this build cannot step (MuJoCo without the `mujoco` feature)
    /// is refused before any work, with how to get it.
    pub fn load_to_run(&self, path: &Path) -> Result<Scenario, CliError> {
        let scenario = self.load(path)?;
        super::check_plant_available(&scenario, &path.display().to_string())?;
        Ok(scenario)
    }

    /// [`ScenarioChanges::load_to_run`] on the robot of the scenario file
    /// `robot` when given (`--robot`): its plant, true robot, friction and
    /// drives, the scenario's controllers and the model they assume kept
    /// ([`mecanum_sim::simulation::scenario::on_robot`]). A `--set` of a
    /// table the robot gives is refused (the robot's value would replace it).
    pub fn load_to_run_on(&self, path: &Path, robot: Option<&Path>) -> Result<Scenario, CliError> {
        let Some(robot_file) = robot else {
            return self.load_to_run(path);
        };
        let on = |m: String| CliError::Input(format!("--robot {}: {m}", robot_file.display()));
        let robot = Scenario::load(robot_file)?;
        let configuration = self.load(path)?;
        let mut overrides = self.overrides()?;
        let moved = robot_overrides(&configuration.robot, &robot).map_err(on)?;
        for (key, _) in &overrides {
            if let Some((table, _)) = moved
                .iter()
                .find(|(table, _)| key == table || key.starts_with(&format!("{table}.")))
            {
                return Err(on(format!(
                    "`{key}` is in [{table}], which the robot gives; change it in that file"
                )));
            }
        }
        overrides.extend(moved);
        let scenario = Scenario::load_with_overrides(path, &overrides, "--set/--robot")?;
        super::check_plant_available(&scenario, &path.display().to_string())?;
        Ok(scenario)
    }
}
