//! `mecanum run`: one scenario, one controller.

use std::path::PathBuf;

use mecanum_sim::files::writers::write_json;
use mecanum_sim::simulation::runner::run_scenario_into;
use mecanum_sim::studies::claims::{RunRecord, metrics_json};
use mecanum_sim::{ControllerId, RunSettings};

use super::changes::ScenarioChanges;
use crate::error::CliError;
use crate::report::{metrics_markdown, steady_state_warnings};
use mecanum_sim::files::output_plan::{Existing, OutputPlan};
use mecanum_sim::files::run_trace::RunTrace;
use mecanum_sim::files::table::Detail;

/// Arguments of `mecanum run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML), e.g. scenarios/paper-nominal.toml.
    pub scenario: PathBuf,
    /// Changes to the scenario.
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// Controller to run.
    #[arg(long, default_value = "fxafc-g", value_parser = controller_parser())]
    pub controller: ControllerId,
    /// Output directory.
    #[arg(long, default_value = "run")]
    pub out: PathBuf,
    /// Overwrite files in a non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// Run even if the run takes more than 1e8 steps.
    #[arg(long)]
    pub allow_long: bool,
    /// Run even if the trace file takes more than 2 GB.
    #[arg(long)]
    pub allow_large: bool,
    /// The trace as MCAP too.
    #[command(flatten)]
    pub mcap: super::McapOption,
}

/// Trace rows a command keeps in memory per run (for figures); the trace
/// file gets every row.
pub const MEMORY_ROWS: usize = 100_000;

/// Parses a controller name for clap: one of [`ControllerId::NAMES`], which
/// `--help` and the usage error (exit 2) list.
pub fn controller_parser() -> impl clap::builder::TypedValueParser<Value = ControllerId> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(ControllerId::NAMES)
        .map(|name| name.parse().expect("a name of ControllerId::NAMES"))
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let kind = args.controller;
    let scenario = args.changes.load_to_run(&args.scenario)?;
    if let Err((key, message)) = scenario.build_controller(kind) {
        return Err(CliError::Input(format!(
            "{}: `{key}`: {message}",
            args.scenario.display()
        )));
    }
    let mut settings = RunSettings::from_scenario(&scenario);
    super::check_step_count(
        &args.scenario.display().to_string(),
        &settings,
        args.allow_long,
    )?;
    super::check_trace_files(
        &args.scenario.display().to_string(),
        [&settings],
        args.allow_large,
    )?;
    // Every row streams to the file; the response keeps a bounded copy.
    settings.memory_rows = MEMORY_ROWS;
    let stem = mecanum_sim::files::run_trace::run_stem(&scenario.name, kind);
    let mut plan = OutputPlan::new(&args.out);
    plan.scenario(&args.scenario, &scenario);
    let what = format!("{} with {kind}", scenario.name);
    plan.trace(&stem, &what)?;
    if args.mcap.mcap {
        plan.trace_mcap(&stem, &what)?;
    }
    for figure in mecanum_plot::names::run_figures(&stem) {
        plan.figure(&figure, &figure)?;
    }
    plan.file("metrics.json", "the metrics")?;
    let _outputs = plan.take(args.force, Existing::Refuse)?;
    let failed = |e: mecanum_sim::files::writers::WriteError| CliError::Failed(e.to_string());
    let header = args
        .mcap
        .mcap
        .then(|| mecanum_sim::files::run_trace::trace_header(&scenario, kind, &settings));
    let mut trace = RunTrace::start(
        &args.out,
        &stem,
        scenario.trace_columns(kind),
        header.as_ref(),
    )?;
    match run_scenario_into(&scenario, kind, &settings, trace.sink()) {
        Ok(r) => {
            trace.complete()?;
            let figures = mecanum_plot::run_figures(
                &r,
                &args.out,
                settings.steady_state_from,
                settings.actuator.torque_limit,
                &scenario.reference.waypoints(),
            )
            .map_err(|e| CliError::Failed(e.to_string()))?;
            let record = RunRecord::of(&r);
            write_json(
                &args.out.join("metrics.json"),
                &metrics_json(std::slice::from_ref(&record)),
            )
            .map_err(failed)?;
            for warning in steady_state_warnings([&record]) {
                eprintln!("warning: {warning}");
            }
            print!("{}", metrics_markdown(&[record], Detail::Headline));
            println!(
                "wrote the trace{}, metrics.json and {} figures to {}",
                if args.mcap.mcap {
                    " (CSV and MCAP)"
                } else {
                    ""
                },
                figures.len(),
                args.out.display()
            );
            Ok(())
        }
        Err(f) => {
            let stem = trace.partial(&f)?;
            Err(CliError::Failed(format!(
                "{}; the trace up to then is in {stem}.partial.csv",
                f.error
            )))
        }
    }
}
