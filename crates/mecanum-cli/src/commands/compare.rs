//! `mecanum compare`: any controllers on any scenarios, in parallel, with
//! one metrics table and overlay figures per scenario.

use std::path::PathBuf;

use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use mecanum_sim::files::writers::{write_atomic, write_json};
use mecanum_sim::simulation::runner::run_scenario_into;
use mecanum_sim::studies::claims::RunRecord;
use mecanum_sim::{ControllerId, RunSettings, Scenario, SimulationResponse};
use rayon::prelude::*;
use serde_json::json;

use super::changes::ScenarioChanges;
use super::run::controller_parser;
use crate::error::CliError;
use crate::report::{CompareRow, compare_markdown, steady_state_warnings};
use mecanum_sim::files::output_plan::{Existing, OutputPlan};
use mecanum_sim::files::run_trace::RunTrace;
use mecanum_sim::files::table::Detail;

/// Arguments of `mecanum compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario files (TOML), e.g. scenarios/beyond/rigid-body-nominal.toml.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Controllers to run, comma-separated (default: every controller each
    /// scenario configures).
    #[arg(long, value_delimiter = ',', value_parser = controller_parser())]
    pub controllers: Vec<ControllerId>,
    /// Run every scenario on the robot of this scenario file: its plant,
    /// its true robot (`[robot]` scaled by `[mismatch]`), `[friction]` and
    /// drives (`[actuator]`). Each scenario keeps its controllers, the model
    /// they assume (`[robot]`) and its task: a configuration tried on a robot.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Changes to every scenario.
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// Output directory (compare.md, compare.json, traces, figures).
    #[arg(long, default_value = "compare")]
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Overwrite files in a non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// Run even if a run takes more than 1e8 steps.
    #[arg(long)]
    pub allow_long: bool,
    /// Run even if the trace files together take more than 2 GB.
    #[arg(long)]
    pub allow_large: bool,
    /// The traces as MCAP too.
    #[command(flatten)]
    pub mcap: super::McapOption,
}

/// One run to do.
struct Job {
    scenario: usize,
    controller: ControllerId,
}

/// The scenarios as given, with `--dt` and `--set` applied; every named
/// controller checked against every scenario.
fn load_scenarios(args: &Args) -> Result<Vec<Scenario>, CliError> {
    for (i, id) in args.controllers.iter().enumerate() {
        if args.controllers[..i].contains(id) {
            return Err(CliError::Input(format!(
                "--controllers names {id} twice; name each controller once"
            )));
        }
    }
    let mut scenarios = Vec::new();
    for path in &args.scenarios {
        let what = path.display().to_string();
        let scenario = args.changes.load_to_run_on(path, args.robot.as_deref())?;
        super::check_step_count(
            &what,
            &RunSettings::from_scenario(&scenario),
            args.allow_long,
        )?;
        for id in &args.controllers {
            if let Err((key, message)) = scenario.build_controller(*id) {
                return Err(CliError::Input(format!(
                    "{what} cannot run {id}: `{key}`: {message}"
                )));
            }
        }
        if scenarios.iter().any(|s: &Scenario| s.name == scenario.name) {
            return Err(CliError::Input(format!(
                "{what}: another scenario given is also named {:?}; their result files would collide",
                scenario.name
            )));
        }
        scenarios.push(scenario);
    }
    Ok(scenarios)
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    super::check_threads(args.threads)?;
    let scenarios = load_scenarios(&args)?;
    let jobs: Vec<Job> = scenarios
        .iter()
        .enumerate()
        .flat_map(|(k, s)| {
            let ids = if args.controllers.is_empty() {
                s.controller_ids()
            } else {
                args.controllers.clone()
            };
            ids.into_iter().map(move |controller| Job {
                scenario: k,
                controller,
            })
        })
        .collect();
    let settings: Vec<RunSettings> = scenarios.iter().map(RunSettings::from_scenario).collect();
    // What `check` would warn about, before the runs.
    for s in &scenarios {
        let lines = match mecanum_sim::studies::feasibility::feasibility(s, &s.scoring_funnel()) {
            Ok(f) => super::check::feasibility_warnings(&f),
            Err(not_shown) => vec![not_shown.to_string()],
        };
        for line in lines {
            eprintln!("warning: {}: {line} (see `mecanum check`)", s.name);
        }
    }
    super::check_trace_files(
        "the runs",
        jobs.iter().map(|j| &settings[j.scenario]),
        args.allow_large,
    )?;
    let _outputs = plan_outputs(&args, &scenarios, &jobs)?.take(args.force, Existing::Refuse)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start the worker threads: {e}")))?;
    let bar = ProgressBar::new(jobs.len() as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, eta {eta}")
            .expect("static template"),
    );
    let outcomes: Vec<Result<(SimulationResponse, Option<String>), CliError>> =
        pool.install(|| {
            jobs.par_iter()
                .progress_with(bar)
                .map(|j| run_one(&args, &scenarios[j.scenario], j.controller))
                .collect()
        });
    let mut runs = Vec::new();
    for o in outcomes {
        runs.push(o?);
    }
    let figures = write_figures(&args, &scenarios, &runs)?;
    let rows: Vec<CompareRow> = runs
        .iter()
        .map(|(r, failure)| CompareRow {
            record: RunRecord::of(r),
            failure: failure.clone(),
        })
        .collect();
    write_results(&args, &rows, &compare_markdown(&rows, Detail::Full))?;
    // A run that stopped has `stopped_at` set, and no warning.
    for warning in steady_state_warnings(rows.iter().map(|r| &r.record)) {
        eprintln!("warning: {warning}");
    }
    print!("{}", compare_markdown(&rows, Detail::Headline));
    println!(
        "wrote compare.md, compare.json, {} traces and {} figures to {}",
        runs.len(),
        figures,
        args.out.display()
    );
    let failed: Vec<&str> = runs.iter().filter_map(|(_, f)| f.as_deref()).collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "{} of {} runs stopped early (their rows say where; the tables and figures show them up to then)",
            failed.len(),
            runs.len()
        )))
    }
}

/// Every file the command reads and writes.
fn plan_outputs(args: &Args, scenarios: &[Scenario], jobs: &[Job]) -> Result<OutputPlan, CliError> {
    let mut plan = OutputPlan::new(&args.out);
    if let Some(robot) = &args.robot {
        plan.input(robot);
    }
    for (path, s) in args.scenarios.iter().zip(scenarios) {
        plan.scenario(path, s);
        for figure in mecanum_plot::names::compare_figures(&s.name) {
            plan.figure(&figure, &format!("{figure} of scenario {}", s.name))?;
        }
    }
    for j in jobs {
        let name = &scenarios[j.scenario].name;
        let stem = mecanum_sim::files::run_trace::run_stem(name, j.controller);
        let what = format!("{name} with {}", j.controller);
        plan.trace(&stem, &what)?;
        if args.mcap.mcap {
            plan.trace_mcap(&stem, &what)?;
        }
    }
    plan.file("compare.json", "the metrics")?;
    plan.file("compare.md", "the comparison table")?;
    Ok(plan)
}

/// One run, its trace streamed to `<scenario>-<controller>.csv` (or
/// `.partial.csv`); a run that stops gives its partial response and why.
fn run_one(
    args: &Args,
    scenario: &Scenario,
    controller: ControllerId,
) -> Result<(SimulationResponse, Option<String>), CliError> {
    let stem = mecanum_sim::files::run_trace::run_stem(&scenario.name, controller);
    let settings = RunSettings {
        memory_rows: super::run::MEMORY_ROWS,
        ..RunSettings::from_scenario(scenario)
    };
    let header = args
        .mcap
        .mcap
        .then(|| mecanum_sim::files::run_trace::trace_header(scenario, controller, &settings));
    let mut trace = RunTrace::start(
        &args.out,
        &stem,
        scenario.trace_columns(controller),
        header.as_ref(),
    )?;
    match run_scenario_into(scenario, controller, &settings, trace.sink()) {
        Ok(r) => {
            trace.complete()?;
            Ok((r, None))
        }
        Err(f) => {
            trace.partial(&f)?;
            let failure = f.error.to_string();
            Ok((f.partial, Some(failure)))
        }
    }
}

/// The overlay figures of each scenario; returns how many were written.
fn write_figures(
    args: &Args,
    scenarios: &[Scenario],
    runs: &[(SimulationResponse, Option<String>)],
) -> Result<usize, CliError> {
    let mut written = 0;
    for s in scenarios {
        let of_scenario: Vec<&SimulationResponse> = runs
            .iter()
            .map(|(r, _)| r)
            .filter(|r| r.scenario == s.name)
            .collect();
        if of_scenario.is_empty() {
            continue;
        }
        written += mecanum_plot::compare_figures(
            &s.name,
            &of_scenario,
            &args.out,
            s.actuator.torque_limit,
        )
        .map_err(|e| CliError::Failed(e.to_string()))?
        .len();
    }
    Ok(written)
}

/// `compare.json` (every run's labels and metrics, and why it stopped if it
/// did) and `compare.md` (with the table `table` of the rows).
fn write_results(args: &Args, rows: &[CompareRow], table: &str) -> Result<(), CliError> {
    let failed = |e: mecanum_sim::files::writers::WriteError| CliError::Failed(e.to_string());
    let entries: Vec<_> = rows
        .iter()
        .map(|row| {
            let mut entry = serde_json::to_value(&row.record).expect("metrics serialise");
            entry["completed"] = json!(row.failure.is_none());
            entry["failure"] = json!(row.failure);
            entry
        })
        .collect();
    write_json(&args.out.join("compare.json"), &json!({ "runs": entries })).map_err(failed)?;
    let given: Vec<String> = std::env::args().skip(1).collect();
    let document = format!(
        "# Controller comparison\n\nGenerated by `mecanum {}`. Every figure from every integration step; `eta` is the prescribed (scoring) funnel, `rho` the funnel a controller enforced (FXAFC-GS widens it while the drive saturates).\n\n{}",
        given.join(" "),
        table
    );
    write_atomic(&args.out.join("compare.md"), document.as_bytes()).map_err(failed)
}
