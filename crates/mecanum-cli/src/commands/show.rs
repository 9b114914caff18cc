//! `mecanum show`: a scenario as it runs, every value written out: the
//! files it extends merged, `--set`, `--t-end` and `--dt` applied, and the
//! windows moved by the horizon rule. The output is a scenario file of its
//! own (it reads back the same). With `--mjcf FILE`, the MuJoCo model of
//! the scenario's robot is written too (any build: generating it needs no
//! MuJoCo), to open in MuJoCo's viewer (`python -m mujoco.viewer --mjcf FILE`).

use std::path::{Path, PathBuf};

use mecanum_sim::files::output_plan::{Inputs, check_output_file};
use mecanum_sim::files::writers::write_atomic;
use mecanum_sim::simulation::mujoco::mjcf::mjcf;

use super::changes::ScenarioChanges;
use crate::error::CliError;

/// Arguments of `mecanum show`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Changes to the scenario, as `run` applies them.
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// Also write the MuJoCo model (MJCF) of the scenario's robot to this
    /// file: its `[plant.mujoco]` settings, or their defaults if the plant
    /// is another.
    #[arg(long, value_name = "FILE")]
    pub mjcf: Option<PathBuf>,
    /// Replace the `--mjcf` file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let scenario = args.changes.load(&args.scenario)?;
    if let Some(out) = &args.mjcf {
        let mut given = vec![args.scenario.clone()];
        given.extend(scenario.files_read().into_iter().map(Path::to_path_buf));
        check_output_file(
            out,
            "the MuJoCo model",
            &Inputs::resolve(&given),
            args.force,
        )?;
        let settings = scenario.plant.mujoco.unwrap_or_default();
        let model = mjcf(
            &scenario.plant_parameters(),
            scenario.plant.floor_friction,
            &settings,
            settings.timestep(scenario.simulation.dt),
        )
        .map_err(|e| CliError::Input(format!("{}: plant.mujoco: {e}", args.scenario.display())))?;
        write_atomic(out, model.as_bytes()).map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("wrote the MuJoCo model to {}", out.display());
    }
    let text = toml::to_string(&scenario)
        .map_err(|e| CliError::Failed(format!("cannot write the scenario as TOML: {e}")))?;
    println!(
        "# {} as it runs: every value, the files it extends merged{}.\n",
        args.scenario.display(),
        if args.changes.is_empty() {
            ""
        } else {
            " and the changes applied"
        }
    );
    print!("{text}");
    Ok(())
}
