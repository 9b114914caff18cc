//! `mecanum run`: one scenario, one controller.

use std::path::PathBuf;

use mecanum_sim::claims::RunRecord;
use mecanum_sim::writers::{write_json, write_trace_csv};
use mecanum_sim::{ControllerKind, Scenario, run_scenario};

use crate::error::CliError;
use crate::report::{metrics_json, metrics_markdown};

/// Arguments of `mecanum run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML), e.g. scenarios/paper-nominal.toml.
    pub scenario: PathBuf,
    /// Controller: fxafc-g, fxafc or stsmc.
    #[arg(long, default_value = "fxafc-g")]
    pub controller: String,
    /// Output directory.
    #[arg(long, default_value = "run")]
    pub out: PathBuf,
    /// Overwrite files in a non-empty output directory.
    #[arg(long)]
    pub force: bool,
}

/// Parses a controller name.
pub fn controller_kind(name: &str) -> Result<ControllerKind, CliError> {
    ControllerKind::from_name(name).ok_or_else(|| {
        CliError::Input(format!(
            "--controller {name:?}: unknown controller; choose fxafc-g, fxafc or stsmc"
        ))
    })
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let kind = controller_kind(&args.controller)?;
    let scenario = Scenario::load(&args.scenario)?;
    if let Err(e) = scenario.build_controller(kind) {
        let (key, message) = e.located;
        return Err(CliError::Input(format!(
            "{}: `{key}`: {message}",
            args.scenario.display()
        )));
    }
    super::prepare_output(&args.out, args.force)?;
    let stem = format!("{}-{}", scenario.name, kind.name());
    let failed = |e: mecanum_sim::writers::WriteError| CliError::Failed(e.to_string());
    match run_scenario(&scenario, kind) {
        Ok(r) => {
            write_trace_csv(&args.out.join(format!("{stem}.csv")), &r.trace).map_err(failed)?;
            let record = RunRecord {
                controller: r.controller.clone(),
                scenario: r.scenario.clone(),
                dt: r.dt,
                t_end: r.t_end,
                metrics: r.metrics,
            };
            write_json(
                &args.out.join("metrics.json"),
                &metrics_json(std::slice::from_ref(&record)),
            )
            .map_err(failed)?;
            print!("{}", metrics_markdown(&[record]));
            Ok(())
        }
        Err(f) => {
            let stem = super::write_partial(&args.out, &f)?;
            Err(CliError::Failed(format!(
                "{}; the trace up to then is in {stem}.partial.csv",
                f.error
            )))
        }
    }
}
