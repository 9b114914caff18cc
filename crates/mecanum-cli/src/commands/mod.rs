//! One file per subcommand.

pub mod ablate;
pub mod animate;
pub mod bench;
pub mod changes;
pub mod check;
pub mod compare;
pub mod excite;
pub mod fmu;
pub mod identify;
pub mod noise_report;
pub mod replay;
pub mod reproduce;
pub mod run;
pub mod schedule;
pub mod show;
pub mod sweep;
pub mod sweep_merge;
pub mod tune;
pub mod web;

use std::path::{Path, PathBuf};

use mecanum_sim::Scenario;
use mecanum_sim::simulation::runner::settings::TRACE_FILE_ROW_BYTES;

use crate::error::CliError;

/// The largest worker-thread count accepted: more threads than this only
/// queue on the cores.
pub use mecanum_sim::simulation::runner::MAX_THREADS;

/// Refuses, before any work, a scenario whose plant this build cannot
/// step (MuJoCo without the `mujoco` feature), saying how to get it;
/// `what` names the file in the message.
pub fn check_plant_available(scenario: &Scenario, what: &str) -> Result<(), CliError> {
    if scenario.plant.model.is_analytic() {
        return Ok(());
    }
    mecanum_sim::simulation::mujoco::availability()
        .map_err(|how| CliError::Input(format!("{what}: plant.model = \"mujoco\": {how}")))
}

/// Checks a `--threads` value ([`mecanum_sim::simulation::runner::check_threads`]).
pub fn check_threads(threads: Option<usize>) -> Result<(), CliError> {
    mecanum_sim::simulation::runner::check_threads(threads)
        .map_err(|e| CliError::Input(format!("--threads {}: {e}", threads.unwrap_or_default())))
}

/// Refuses an input that is not a regular file once links are followed (a
/// directory, `/dev/zero`, a pipe): before it is read, not after a
/// gigabyte of it.
pub fn check_regular_file(path: &std::path::Path, flag: &str) -> Result<(), CliError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(_) => Err(CliError::Input(format!(
            "{flag} {}: not a regular file (a directory, a device or a pipe)",
            path.display()
        ))),
        Err(e) => Err(CliError::Input(format!(
            "{flag} {}: cannot read: {e}",
            path.display()
        ))),
    }
}

/// Refuses a run over the step limit (exit 2), before anything is written.
pub fn check_step_count(
    what: &str,
    settings: &mecanum_sim::RunSettings,
    allow_long: bool,
) -> Result<(), CliError> {
    check_span(what, settings.t_end, settings.dt, allow_long)
}

/// [`check_step_count`] for `span` seconds at steps of `dt`.
pub fn check_span(what: &str, span: f64, dt: f64, allow_long: bool) -> Result<(), CliError> {
    mecanum_sim::simulation::runner::settings::check_step_count(
        span,
        dt,
        mecanum_sim::simulation::runner::settings::step_limit(allow_long),
    )
    .map_err(|m| CliError::Input(format!("{what}: {m}")))
}

/// Refuses runs whose trace files together would take more than
/// [`mecanum_sim::simulation::runner::settings::MAX_TRACE_BYTES`] (exit 2) unless `--allow-large`, before anything is written.
pub fn check_trace_files<'a>(
    what: &str,
    runs: impl IntoIterator<Item = &'a mecanum_sim::RunSettings>,
    allow_large: bool,
) -> Result<(), CliError> {
    let rows: f64 = runs.into_iter().map(|s| s.trace_rows() as f64).sum();
    mecanum_sim::simulation::runner::settings::check_trace_size(
        rows,
        rows * TRACE_FILE_ROW_BYTES as f64,
        "of trace files",
        mecanum_sim::simulation::runner::settings::trace_byte_limit(allow_large),
        "--allow-large",
    )
    .map_err(|m| CliError::Input(format!("{what}: {m}")))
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

/// `--mcap`: also write each trace as MCAP, for Foxglove and PlotJuggler.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct McapOption {
    /// Also write each trace as `<scenario>-<controller>.mcap` (JSON-schema
    /// topics, simulation time stamps; opens in Foxglove and PlotJuggler).
    #[arg(long)]
    pub mcap: bool,
}
