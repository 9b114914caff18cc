//! `mecanum reproduce`: the paper's Section 4 end to end.

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use mecanum_plot::{FigureSet, paper_figures};
use mecanum_sim::files::writers::{WriteError, write_atomic, write_json};
use mecanum_sim::simulation::runner::run_scenario_into;
use mecanum_sim::studies::claims::{
    Claim, ClaimCriteria, RunRecord, evaluate_claims, metrics_json,
};
use mecanum_sim::{ControllerId, RunSettings, Scenario, SimulationResponse, run_scenario_with};

use super::changes::ScenarioChanges;
use super::schedule::longest_first;
use crate::error::CliError;
use crate::report::{claims_document, metrics_document, step_study_markdown};
use mecanum_plot::names::{PAPER_DISTURBED, PAPER_NOMINAL};
use mecanum_sim::files::output_plan::{Existing, OutputPlan};

/// Arguments of `mecanum reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Changes to both scenarios (default: none; the files give dt = 1e-4 s
    /// and t_end = 100 s).
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// Step multipliers of a step-size study, e.g. 2,0.5 (the same runs at 2 dt
    /// and dt/2, reported in claims.md); none by default.
    #[arg(long, default_value = "", value_parser = parse_multipliers)]
    pub step_study: Multipliers,
    /// Scenario A file.
    #[arg(long)]
    pub nominal: Option<PathBuf>,
    /// Scenario B file.
    #[arg(long)]
    pub disturbed: Option<PathBuf>,
    /// Overwrite files in a non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// Run even if a run takes more than 1e8 steps.
    #[arg(long)]
    pub allow_long: bool,
    /// Run even if the trace files together take more than 2 GB.
    #[arg(long)]
    pub allow_large: bool,
}

/// Step multipliers of the step-size study.
#[derive(Clone, Debug)]
pub struct Multipliers(pub Vec<f64>);

/// Parses `2,0.5`; an empty string means none.
fn parse_multipliers(text: &str) -> Result<Multipliers, String> {
    text.split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>().map_err(|_| {
                format!("{t:?} is not a number; give multipliers like 2,0.5 or \"\" for none")
            })
        })
        .collect::<Result<Vec<f64>, String>>()
        .map(Multipliers)
}

/// One run: a scenario, one of its controllers and the settings.
struct Job<'a> {
    scenario: &'a Scenario,
    controller: ControllerId,
    settings: RunSettings,
}

fn progress(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>12} [{bar:30}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

type Outcome = Result<SimulationResponse, Box<mecanum_sim::RunFailure>>;

/// The relative cost of a run for [`longest_first`]: its steps times a
/// fixed part plus one per controller state (the adaptive controllers'
/// 252 states make their steps about 7 times STSMC's 9, as measured).
fn estimated_cost(job: &Job<'_>) -> f64 {
    use mecanum_control::Controller;
    let states = job
        .scenario
        .build_controller(job.controller)
        .map_or(0, |c| c.state_dimension());
    job.settings.t_end / job.settings.dt * (32 + states) as f64
}

/// `run` on every job, costliest first, under a progress bar named `what`;
/// the results in the jobs' order.
fn run_scheduled<R: Send>(
    jobs: &[Job<'_>],
    what: &str,
    run: impl Fn(&Job<'_>) -> R + Sync,
) -> Vec<R> {
    let bar = progress(jobs.len(), what);
    let out = longest_first(jobs, estimated_cost, run, || bar.inc(1));
    bar.finish();
    out
}

fn run_all(jobs: &[Job<'_>], what: &str) -> Vec<Outcome> {
    run_scheduled(jobs, what, |j| {
        run_scenario_with(j.scenario, j.controller, &j.settings)
    })
}

fn failed(e: WriteError) -> CliError {
    CliError::Failed(e.to_string())
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let started = Instant::now();
    let (paths, scenarios) = load_scenarios(&args)?;
    check_multipliers(&args.step_study)?;
    let jobs = paper_jobs(&scenarios)?;
    let study_jobs = step_study_jobs(&jobs, &args.step_study)?;
    for j in jobs.iter().chain(&study_jobs) {
        let what = format!(
            "{} with {} at dt = {}",
            j.scenario.name, j.controller, j.settings.dt
        );
        super::check_step_count(&what, &j.settings, args.allow_long)?;
    }
    super::check_trace_files(
        "the paper's runs",
        jobs.iter().map(|j| &j.settings),
        args.allow_large,
    )?;
    let _outputs =
        plan_outputs(&args, &paths, &scenarios, &jobs)?.take(args.force, Existing::Refuse)?;

    let mut failures = Vec::new();
    let responses = run_paper(&args, &jobs, &mut failures)?;
    let records: Vec<RunRecord> = responses.iter().map(RunRecord::of).collect();
    let study = step_study(&study_jobs, &mut failures);
    if mecanum_sim::simulation::runner::cancel::requested() {
        // Cancelled by the host (the Python package's Ctrl-C): no summary of
        // runs that did not finish; their traces are named .partial.
        return Err(CliError::Failed(
            "interrupted: the runs were cancelled, and no summary was written".into(),
        ));
    }

    for warning in crate::report::steady_state_warnings(&records) {
        eprintln!("warning: {warning}");
    }
    write_json(&args.out.join("metrics.json"), &metrics_json(&records)).map_err(failed)?;
    let metrics_table = metrics_document(&records);
    write_atomic(&args.out.join("metrics.md"), metrics_table.as_bytes()).map_err(failed)?;
    let ss = jobs[0].settings.steady_state_from;
    let claims = evaluate_claims(
        &records,
        &ClaimCriteria::for_scenarios(&scenarios[0], &scenarios[1], ss),
    );
    // The study's section only when there is a study.
    let study_table = (!study_jobs.is_empty()).then(|| step_study_markdown(&records, &study));
    let document = claims_document(&claims, study_table.as_deref(), &failures);
    write_atomic(&args.out.join("claims.md"), document.as_bytes()).map_err(failed)?;
    let figures = write_figures(&args, &scenarios, &responses, ss)?;

    print_summary(
        &args,
        &metrics_table,
        &claims,
        responses.len(),
        figures,
        started,
    );
    if failures.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(format!(
            "{} run(s) failed:\n  {}",
            failures.len(),
            failures.join("\n  ")
        )))
    }
}

/// Every file the command reads and writes.
fn plan_outputs(
    args: &Args,
    paths: &[PathBuf; 2],
    scenarios: &[Scenario; 2],
    jobs: &[Job<'_>],
) -> Result<OutputPlan, CliError> {
    let mut plan = OutputPlan::new(&args.out);
    for (path, s) in paths.iter().zip(scenarios) {
        plan.scenario(path, s);
    }
    for j in jobs {
        let name = &j.scenario.name;
        plan.trace(
            &mecanum_sim::files::run_trace::run_stem(name, j.controller),
            &format!("{name} with {}", j.controller),
        )?;
    }
    for figure in PAPER_NOMINAL.iter().chain(&PAPER_DISTURBED) {
        plan.figure(figure, figure)?;
    }
    plan.file("metrics.json", "the metrics")?;
    plan.file("metrics.md", "the metrics table")?;
    plan.file("claims.md", "the claims")?;
    Ok(plan)
}

/// Scenario A and B (their paths and the scenarios): the shipped files
/// unless `--nominal` / `--disturbed` are given.
fn load_scenarios(args: &Args) -> Result<([PathBuf; 2], [Scenario; 2]), CliError> {
    let nominal_path = args
        .nominal
        .clone()
        .unwrap_or_else(|| super::shipped_scenario("paper-nominal.toml"));
    let disturbed_path = args
        .disturbed
        .clone()
        .unwrap_or_else(|| super::shipped_scenario("paper-disturbed.toml"));
    let scenarios = [
        args.changes.load_to_run(&nominal_path)?,
        args.changes.load_to_run(&disturbed_path)?,
    ];
    Ok(([nominal_path, disturbed_path], scenarios))
}

fn check_multipliers(study: &Multipliers) -> Result<(), CliError> {
    for f in &study.0 {
        if !(f.is_finite() && *f > 0.0) {
            return Err(CliError::Input(format!(
                "--step-study {f}: multipliers must be > 0"
            )));
        }
    }
    Ok(())
}

/// Every controller of each scenario, in the scenario's order.
fn paper_jobs(scenarios: &[Scenario; 2]) -> Result<Vec<Job<'_>>, CliError> {
    let mut jobs = Vec::new();
    for s in scenarios {
        let settings = RunSettings::from_scenario(s);
        if s.controllers.is_empty() {
            return Err(CliError::Input(format!(
                "scenario {} configures no controller: add a [controllers.<name>] table ({})",
                s.name,
                ControllerId::choices()
            )));
        }
        for controller in s.controller_ids() {
            jobs.push(Job {
                scenario: s,
                controller,
                settings,
            });
        }
    }
    Ok(jobs)
}

/// The same runs at each multiple of the step, metrics only (checked before anything is written).
fn step_study_jobs<'a>(jobs: &[Job<'a>], study: &Multipliers) -> Result<Vec<Job<'a>>, CliError> {
    let mut study_jobs = Vec::new();
    for &factor in &study.0 {
        for j in jobs {
            let mut settings = j.settings;
            settings.dt *= factor;
            settings.record_interval = settings.t_end; // metrics only
            settings.detail_window = None;
            settings
                .check_steps()
                .map_err(|e| CliError::Input(format!("--step-study {factor}: {e}")))?;
            study_jobs.push(Job {
                scenario: j.scenario,
                controller: j.controller,
                settings,
            });
        }
    }
    Ok(study_jobs)
}

/// Runs the paper's jobs in parallel, each streaming its trace into the
/// output directory (complete, or partial with its reason); returns the
/// finished runs and notes the failures in `failures`.
fn run_paper(
    args: &Args,
    jobs: &[Job<'_>],
    failures: &mut Vec<String>,
) -> Result<Vec<SimulationResponse>, CliError> {
    let outcomes: Vec<Result<Result<SimulationResponse, String>, CliError>> =
        run_scheduled(jobs, "paper", |j| {
            let stem = mecanum_sim::files::run_trace::run_stem(&j.scenario.name, j.controller);
            let mut trace = mecanum_sim::files::run_trace::RunTrace::start(
                &args.out,
                &stem,
                j.scenario.trace_columns(j.controller),
                None,
            )?;
            let mut settings = j.settings;
            settings.memory_rows = super::run::MEMORY_ROWS;
            match run_scenario_into(j.scenario, j.controller, &settings, trace.sink()) {
                Ok(r) => {
                    trace.complete()?;
                    Ok(Ok(r))
                }
                Err(f) => {
                    let stem = trace.partial(&f)?;
                    Ok(Err(format!(
                        "{stem}: {} (trace up to then in {stem}.partial.csv)",
                        f.error
                    )))
                }
            }
        });
    let mut responses = Vec::new();
    for o in outcomes {
        match o? {
            Ok(r) => responses.push(r),
            Err(failure) => failures.push(failure),
        }
    }
    Ok(responses)
}

/// Runs the step-size study; failures are noted in `failures`.
fn step_study(study_jobs: &[Job<'_>], failures: &mut Vec<String>) -> Vec<RunRecord> {
    if study_jobs.is_empty() {
        return Vec::new();
    }
    run_all(study_jobs, "step study")
        .into_iter()
        .filter_map(|o| match o {
            Ok(r) => Some(RunRecord::of(&r)),
            Err(f) => {
                failures.push(format!(
                    "step study {}-{} at dt = {}: {}",
                    f.partial.scenario, f.partial.controller, f.partial.dt, f.error
                ));
                None
            }
        })
        .collect()
}

/// The paper's figures from the finished runs; returns how many were written.
fn write_figures(
    args: &Args,
    scenarios: &[Scenario; 2],
    responses: &[SimulationResponse],
    steady_state_from: f64,
) -> Result<usize, CliError> {
    let of = |s: &Scenario| responses.iter().filter(|r| r.scenario == s.name).collect();
    let set = FigureSet {
        nominal: of(&scenarios[0]),
        disturbed: of(&scenarios[1]),
    };
    let figures = paper_figures(&set, &args.out, steady_state_from)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    Ok(figures.len())
}

fn print_summary(
    args: &Args,
    metrics_table: &str,
    claims: &[Claim],
    traces: usize,
    figures: usize,
    started: Instant,
) {
    println!("\n{metrics_table}");
    println!("{}", mecanum_sim::studies::claims::claims_markdown(claims));
    println!(
        "wrote {traces} traces, {figures} figures, metrics.json, metrics.md and claims.md to {} in {:.1} s",
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
}
