//! `mecanum show`: a scenario as it runs, every value written out: the
//! files it extends merged, `--set`, `--t-end` and `--dt` applied, and the
//! windows moved by the horizon rule. The output is a scenario file of its
//! own (it reads back the same).

use std::path::PathBuf;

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
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let scenario = args.changes.load(&args.scenario)?;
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
