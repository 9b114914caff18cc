//! One file per subcommand.

pub mod ablate;
pub mod bench;
pub mod check;
pub mod replay;
pub mod reproduce;
pub mod run;
pub mod sweep;
pub mod sweep_merge;

use std::path::{Path, PathBuf};

use crate::error::CliError;

/// Prepares an output directory: refuses a non-empty one unless `force`.
pub fn prepare_output(dir: &Path, force: bool) -> Result<(), CliError> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| CliError::Input(format!("cannot read {}: {e}", dir.display())))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(CliError::Input(format!(
                "output directory {} exists and is not empty; pass --force to overwrite its files",
                dir.display()
            )));
        }
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Failed(format!("cannot create {}: {e}", dir.display())))?;
    Ok(())
}

/// Finds a file shipped in the repository's `scenarios/` folder, from the
/// current directory or from the source tree this binary was built from.
pub fn shipped_scenario(name: &str) -> PathBuf {
    let local = Path::new("scenarios").join(name);
    if local.exists() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

/// Writes a failed run's trace as `<scenario>-<controller>.partial.csv` and its
/// reason as `.partial.reason.txt`; returns the stem.
pub fn write_partial(dir: &Path, failure: &mecanum_sim::RunFailure) -> Result<String, CliError> {
    let failed = |e: mecanum_sim::writers::WriteError| CliError::Failed(e.to_string());
    let stem = format!(
        "{}-{}",
        failure.partial.scenario, failure.partial.controller
    );
    mecanum_sim::writers::write_trace_csv(
        &dir.join(format!("{stem}.partial.csv")),
        &failure.partial.trace,
    )
    .map_err(failed)?;
    mecanum_sim::writers::write_atomic(
        &dir.join(format!("{stem}.partial.reason.txt")),
        format!("{}\n", failure.error).as_bytes(),
    )
    .map_err(failed)?;
    Ok(stem)
}
