//! `mecanum sweep`: a Monte Carlo robustness sweep, resumable and shardable.

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use mecanum_plot::sweep_figures;
use mecanum_sim::RunSettings;
use mecanum_sim::studies::sweep::spec::build_scenario;
use mecanum_sim::studies::sweep::{
    RunOptions, Shard, Sweep, SweepOutcome, SweepResults, run_sweep,
};

use super::changes::ScenarioChanges;
use crate::error::CliError;
use mecanum_sim::files::output_plan::{Existing, OutputPlan};

/// Arguments of `mecanum sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Sweep file (TOML), e.g. scenarios/sweep-disturbed-1khz.toml.
    pub sweep: PathBuf,
    /// The base scenario, in place of the sweep file's `scenario`: the
    /// same overrides and draws on a scenario of one's own (the model
    /// `identify` wrote, say); relative to the current directory.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Changes to the base scenario, applied after the sweep file's
    /// overrides (a resumed or merged shard must be given the same).
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// The number of samples, in place of the file's `samples` (1 to
    /// 1,000,000); a resumed or merged shard must be given the same.
    #[arg(long)]
    pub samples: Option<u64>,
    /// Output directory; a sweep restarted on it resumes where it stopped.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Run only the K-th of N deterministic slices of the samples (e.g. 3/8).
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Start over in a directory that holds another sweep or other files.
    #[arg(long)]
    pub force: bool,
    /// Stop after this many runs (to test resuming); run again to finish.
    #[arg(long, hide = true)]
    pub stop_after: Option<u64>,
    /// Run samples even if one takes more than 1e8 steps.
    #[arg(long)]
    pub allow_long: bool,
    /// Write the result files and figures without printing the summary
    /// (the Python package's distributed sweep finishes its directory so).
    #[arg(long, hide = true)]
    pub quiet: bool,
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(CliError::Input)?,
        None => Shard::WHOLE,
    };
    super::check_threads(args.threads)?;
    if let Some(path) = &args.scenario {
        super::check_regular_file(path, "--scenario")?;
    }
    let mut sweep = Sweep::load_on(&args.sweep, args.scenario.as_deref())?
        .with_overrides(&args.changes.overrides()?)
        .map_err(|e| {
            CliError::Input(format!(
                "{} with --set/--t-end/--dt: {e}",
                args.sweep.display()
            ))
        })?;
    if let Some(samples) = args.samples {
        mecanum_sim::studies::sweep::spec::check_samples(samples)
            .map_err(|e| CliError::Input(format!("--samples {samples}: {e}")))?;
        sweep.samples = samples;
    }
    shard.check(sweep.samples).map_err(CliError::Input)?;
    sweep.max_steps = mecanum_sim::simulation::runner::settings::step_limit(args.allow_long);
    let base = build_scenario(&sweep.base).map_err(CliError::Input)?;
    super::check_plant_available(&base, &args.sweep.display().to_string())?;
    super::check_step_count(
        &format!(
            "{} (its base scenario with the overrides)",
            args.sweep.display()
        ),
        &RunSettings::from_scenario(&base),
        args.allow_long,
    )?;
    let mut plan = OutputPlan::new(&args.out);
    plan.input(&args.sweep);
    plan.scenario(&sweep.scenario_file, &base);
    plan_sweep_results(&mut plan)?;
    let _outputs = plan.take(args.force, Existing::Resume)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    let total = shard.range(sweep.samples).count() * sweep.controllers.len();
    let bar = ProgressBar::new(total as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}")
            .expect("static template"),
    );
    let progress = |done: u64, _total: u64| bar.set_position(done);
    let options = RunOptions {
        force: args.force,
        stop_after: args.stop_after,
        progress: Some(&progress),
    };
    let started = Instant::now();
    let outcome = pool
        .install(|| run_sweep(&sweep, shard, &args.out, &options))
        .map_err(|e| match e {
            // The directory holds another sweep or other files: refused before any run.
            mecanum_sim::studies::sweep::SweepError::Directory { .. } => {
                CliError::Input(e.to_string())
            }
            // I/O: a write failed (exit 1, at once).
            other => CliError::Failed(other.to_string()),
        })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    match outcome {
        SweepOutcome::Stopped { done, total } => Err(CliError::Failed(format!(
            "sweep stopped after {done} of {total} runs; run the same command again to resume"
        ))),
        SweepOutcome::Complete { results, ran } => {
            let title = format!(
                "{} (shard {shard}, {} samples)",
                sweep.file.display(),
                shard.range(sweep.samples).count()
            );
            if args.quiet {
                return draw_figures(&args.out, &title, &results);
            }
            print_results(&args.out, &title, &results)?;
            if ran == 0 {
                println!(
                    "\nall {} runs were already in the journal; results rewritten in {}",
                    results.rows.len(),
                    args.out.display()
                );
            } else {
                println!(
                    "\n{ran} runs in {wall:.1} s ({:.0} runs/min on {} threads); results in {}",
                    ran as f64 / wall * 60.0,
                    pool.current_num_threads(),
                    args.out.display()
                );
            }
            Ok(())
        }
    }
}

/// Names the files of a sweep's directory (`sweep` and `sweep-merge`).
pub fn plan_sweep_results(plan: &mut OutputPlan) -> Result<(), CliError> {
    use mecanum_sim::studies::sweep::run::{
        JOURNAL, MANIFEST, RUNS_CSV, RUNS_JSONL, SUMMARY_JSON, SUMMARY_MD,
    };
    for (name, what) in [
        (MANIFEST, "the sweep's manifest"),
        (JOURNAL, "the journal of finished runs"),
        (RUNS_JSONL, "the rows"),
        (RUNS_CSV, "the rows"),
        (SUMMARY_JSON, "the summary"),
        (SUMMARY_MD, "the summary"),
    ] {
        plan.file(name, what)?;
    }
    for figure in [
        mecanum_plot::names::SWEEP_ECDF,
        mecanum_plot::names::SWEEP_PARAMETERS,
    ] {
        plan.figure(figure, figure)?;
    }
    Ok(())
}

/// Draws the sweep figures into `out`.
fn draw_figures(out: &Path, title: &str, results: &SweepResults) -> Result<(), CliError> {
    let m = &results.manifest;
    sweep_figures(out, title, &results.rows, &m.controllers, &m.keys)
        .map(|_| ())
        .map_err(|e| CliError::Failed(e.to_string()))
}

/// Draws the sweep figures into `out` and prints the summary.
pub fn print_results(out: &Path, title: &str, results: &SweepResults) -> Result<(), CliError> {
    let m = &results.manifest;
    draw_figures(out, title, results)?;
    // A few columns; summary.md has every figure's quantiles, the
    // failures by reason and each failed run.
    let summaries = mecanum_sim::studies::sweep::summary::summarize(&results.rows, &m.controllers);
    print!(
        "{title}\n\n{}",
        mecanum_sim::studies::sweep::summary::brief_markdown(&summaries)
    );
    let failed = results.rows.iter().filter(|r| !r.succeeded()).count();
    println!(
        "\nEvery figure's quantiles{} are in {}",
        if failed > 0 {
            format!(", the {failed} failed runs by reason and one by one,")
        } else {
            String::new()
        },
        out.join(mecanum_sim::studies::sweep::run::SUMMARY_MD)
            .display()
    );
    Ok(())
}
