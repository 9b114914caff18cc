//! `mecanum tune`: gain tuning over a sweep's samples with CMA-ES,
//! resumable, bounded by evaluations and wall time.

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use mecanum_sim::studies::tune::report::{BEST_TOML, TUNE_JSON, TUNE_MD, write_results};
use mecanum_sim::studies::tune::search::{JOURNAL, MANIFEST};
use mecanum_sim::studies::tune::{TuneError, TuneOptions, TuneOutcome, Tuning, run_tuning};

use super::changes::ScenarioChanges;
use crate::error::CliError;
use mecanum_sim::files::output_plan::{Existing, OutputPlan};

/// Arguments of `mecanum tune`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Tuning file (TOML), e.g. scenarios/deploy/tune-stsmc.toml.
    pub tuning: PathBuf,
    /// The base scenario, in place of the sweep file's `scenario`: the
    /// same overrides and draws on a scenario of one's own (the model
    /// `identify` wrote, say); relative to the current directory.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Changes to the sweep's base scenario, applied after the sweep file's
    /// overrides (a resumed tuning must be given the same).
    #[command(flatten)]
    pub changes: ScenarioChanges,
    /// Output directory; a tuning restarted on it resumes where it stopped.
    #[arg(long, default_value = "tune")]
    pub out: PathBuf,
    /// Evaluate at most this many candidates (in place of the file's
    /// `max_evaluations`); a search resumed with a larger budget goes on.
    #[arg(long)]
    pub max_evaluations: Option<u64>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Start over in a directory that holds another tuning or other files.
    #[arg(long)]
    pub force: bool,
    /// Stop after this many generations (to test resuming); run again to finish.
    #[arg(long, hide = true)]
    pub stop_after_generations: Option<u64>,
    /// Where the candidates' samples run, if not on this machine's threads
    /// (the Python package's Dask client; not a command-line option).
    #[arg(skip)]
    pub remote: Option<RemoteRows>,
    /// This tuning's own cancellation (set by `remote` when it fails; not a
    /// command-line option): it stops this search, not the process's runs.
    #[arg(skip)]
    pub cancel: Option<CancelFlag>,
}

/// A search's own cancellation ([`mecanum_sim::studies::tune::TuneOptions::cancel`]).
#[derive(Clone, Debug, Default)]
pub struct CancelFlag(pub std::sync::Arc<std::sync::atomic::AtomicBool>);

/// A candidate's rows computed elsewhere ([`mecanum_sim::studies::tune::search::CandidateRows`]).
#[derive(Clone)]
pub struct RemoteRows(pub std::sync::Arc<mecanum_sim::studies::tune::search::CandidateRows>);

impl std::fmt::Debug for RemoteRows {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RemoteRows")
    }
}

/// Runs the command.
pub fn execute(args: Args) -> Result<(), CliError> {
    super::check_threads(args.threads)?;
    if let Some(path) = &args.scenario {
        super::check_regular_file(path, "--scenario")?;
    }
    let mut tuning = Tuning::load_on(
        &args.tuning,
        args.scenario.as_deref(),
        &args.changes.overrides()?,
    )?;
    match args.max_evaluations {
        Some(0) => {
            return Err(CliError::Input(
                "--max-evaluations must be at least 1".into(),
            ));
        }
        Some(n) => tuning.max_evaluations = n,
        None => {}
    }
    mecanum_sim::studies::tune::spec::check_population(tuning.population, tuning.max_evaluations)
        .map_err(|m| {
        CliError::Input(format!(
            "{}: {m} (the budget as --max-evaluations sets it)",
            args.tuning.display()
        ))
    })?;
    let mut plan = OutputPlan::new(&args.out);
    plan.input(&args.tuning);
    plan.input(&tuning.sweep.file);
    let base = mecanum_sim::studies::sweep::spec::build_scenario(&tuning.sweep.base)
        .map_err(CliError::Input)?;
    super::check_plant_available(&base, &args.tuning.display().to_string())?;
    super::check_step_count(
        &format!(
            "{} (its sweep's base scenario with the overrides)",
            args.tuning.display()
        ),
        &mecanum_sim::RunSettings::from_scenario(&base),
        false,
    )?;
    plan.scenario(&tuning.sweep.scenario_file, &base);
    for (name, what) in [
        (MANIFEST, "the tuning's manifest"),
        (JOURNAL, "the journal of evaluated candidates"),
        (BEST_TOML, "the best candidate's scenario"),
        (TUNE_JSON, "every candidate"),
        (TUNE_MD, "the summary"),
    ] {
        plan.file(name, what)?;
    }
    plan.figure(mecanum_plot::names::TUNE_CONVERGENCE, "of the search")?;
    let _outputs = plan.take(args.force, Existing::Resume)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
    let bar = ProgressBar::new(tuning.max_evaluations).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} candidates, {per_sec}, eta {eta}")
            .expect("static template"),
    );
    let progress = |done: u64, _total: u64| bar.set_position(done);
    let options = TuneOptions {
        force: args.force,
        stop_after_generations: args.stop_after_generations,
        progress: Some(&progress),
        rows: args.remote.as_ref().map(|r| &*r.0),
        cancel: args.cancel.as_ref().map(|c| &*c.0),
    };
    let started = Instant::now();
    let outcome = pool
        .install(|| run_tuning(&tuning, &args.out, &options))
        .map_err(|e| match e {
            TuneError::Directory { .. } | TuneError::Optimiser(_) => CliError::Input(e.to_string()),
            other => CliError::Failed(other.to_string()),
        })?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    match outcome {
        TuneOutcome::Stopped { evaluations } => Err(CliError::Failed(format!(
            "tuning stopped after {evaluations} candidates; run the same command again to resume"
        ))),
        TuneOutcome::Complete { results, simulated } => {
            let written = write_results(&args.out, &tuning, &results)
                .map_err(|e| CliError::Failed(e.to_string()))?;
            mecanum_plot::tune_figure(&args.out, &tuning, &results)
                .map_err(|e| CliError::Failed(e.to_string()))?;
            print!("{}", written.summary);
            println!(
                "\n{simulated} candidates simulated in {wall:.1} s on {} threads ({} more answered from the journal or repeated)",
                pool.current_num_threads(),
                results.evaluations.len() as u64 - simulated.min(results.evaluations.len() as u64),
            );
            match written.no_best {
                None => {
                    println!(
                        "the best scenario is {}",
                        args.out.join(BEST_TOML).display()
                    );
                    Ok(())
                }
                Some(why) => Err(CliError::Failed(why)),
            }
        }
    }
}
