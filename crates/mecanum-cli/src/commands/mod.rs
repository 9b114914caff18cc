//! One file per subcommand.

pub mod ablate;
pub mod animate;
pub mod bench;
pub mod changes;
pub mod check;
pub mod compare;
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

use mecanum_sim::mcap_trace::{McapTraceWriter, TraceHeader};
use mecanum_sim::runner::settings::MAX_STEPS;
use mecanum_sim::runner::settings::{MAX_TRACE_BYTES, TRACE_FILE_ROW_BYTES};
use mecanum_sim::writers::{
    DirectoryError, DirectoryLock, TraceWriter, WriteError, lock_output_directory, write_atomic,
};

use crate::error::CliError;

/// Locks an output directory (creating it), as [`crate::outputs::OutputPlan::take`] does first.
pub fn lock_output(dir: &Path) -> Result<DirectoryLock, CliError> {
    lock_output_directory(dir).map_err(|e| match e {
        DirectoryError::Io { .. } => CliError::Failed(e.to_string()),
        _ => CliError::Input(e.to_string()),
    })
}

/// The largest worker-thread count accepted: more threads than this only
/// queue on the cores.
pub use mecanum_sim::runner::MAX_THREADS;

/// Checks a `--threads` value ([`mecanum_sim::runner::check_threads`]).
pub fn check_threads(threads: Option<usize>) -> Result<(), CliError> {
    mecanum_sim::runner::check_threads(threads)
        .map_err(|e| CliError::Input(format!("--threads {}: {e}", threads.unwrap_or_default())))
}

/// Refuses an input that is not a regular file once links are followed (a
/// directory, `/dev/zero`, a pipe): before it is read, not after a
/// gigabyte of it.
pub fn check_regular_file(path: &std::path::Path, flag: &str) -> Result<(), CliError> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(_) => Err(CliError::Input(format!(
            "{flag} {}: not a regular file (a directory, a device or a pipe); give a log file",
            path.display()
        ))),
        Err(e) => Err(CliError::Input(format!(
            "{flag} {}: cannot read: {e}",
            path.display()
        ))),
    }
}

/// The step limit a command applies: [`MAX_STEPS`] unless `--allow-long`.
pub fn step_limit(allow_long: bool) -> u64 {
    if allow_long { u64::MAX } else { MAX_STEPS }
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
    mecanum_sim::runner::settings::check_step_count(span, dt, step_limit(allow_long))
        .map_err(|m| CliError::Input(format!("{what}: {m}")))
}

/// Refuses runs whose trace files together would take more than
/// [`MAX_TRACE_BYTES`] (exit 2) unless `--allow-large`, before anything is written.
pub fn check_trace_files<'a>(
    what: &str,
    runs: impl IntoIterator<Item = &'a mecanum_sim::RunSettings>,
    allow_large: bool,
) -> Result<(), CliError> {
    let rows: f64 = runs.into_iter().map(|s| s.trace_rows() as f64).sum();
    let limit = if allow_large {
        u64::MAX
    } else {
        MAX_TRACE_BYTES
    };
    mecanum_sim::runner::settings::check_trace_size(
        rows,
        rows * TRACE_FILE_ROW_BYTES as f64,
        "of trace files",
        limit,
        "--allow-large",
    )
    .map_err(|m| CliError::Input(format!("{what}: {m}")))
}

/// The file stem of the trace of `controller` on scenario `scenario`,
/// `<scenario>-<controller>` (`nominal-fxafc-g.csv`).
pub fn run_stem(scenario: &str, controller: mecanum_sim::ControllerId) -> String {
    format!("{scenario}-{controller}")
}

/// What an MCAP trace's metadata says about its run.
pub fn trace_header(
    scenario: &mecanum_sim::Scenario,
    controller: mecanum_sim::ControllerId,
    settings: &mecanum_sim::RunSettings,
) -> TraceHeader {
    TraceHeader {
        scenario: scenario.name.clone(),
        controller: controller.to_string(),
        dt: settings.dt,
    }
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

/// The trace of one run, streamed to `<stem>.csv.tmp` while it runs and
/// renamed to `<stem>.csv` when it finishes, or to `<stem>.partial.csv`
/// (with the reason in `<stem>.partial.reason.txt`) when it stops. Either
/// way the other name's stale file from an earlier run is removed, so a
/// directory never holds a complete and a partial trace of one run. With
/// `--mcap` the same rows also stream to `<stem>.mcap` (or
/// `<stem>.partial.mcap`), [`mecanum_sim::mcap_trace`].
pub struct RunTrace {
    dir: PathBuf,
    stem: String,
    sinks: TraceSinks,
}

/// The files one run's rows go to.
pub struct TraceSinks {
    csv: TraceWriter,
    mcap: Option<McapTraceWriter>,
}

impl mecanum_sim::runner::TraceSink for TraceSinks {
    fn push(&mut self, sample: &mecanum_sim::response::TraceSample) -> std::io::Result<()> {
        self.csv.push(sample)?;
        match &mut self.mcap {
            Some(mcap) => mcap.push(sample),
            None => Ok(()),
        }
    }
}

/// `--mcap`: also write each trace as MCAP, for Foxglove and PlotJuggler.
#[derive(clap::Args, Debug, Clone, Copy, Default)]
pub struct McapOption {
    /// Also write each trace as `<scenario>-<controller>.mcap` (JSON-schema
    /// topics, simulation time stamps; opens in Foxglove and PlotJuggler).
    #[arg(long)]
    pub mcap: bool,
}

impl RunTrace {
    /// Starts the trace of `stem` in `dir`, with the columns of `columns`
    /// ([`mecanum_sim::Scenario::trace_columns`]).
    /// The MCAP file too when `mcap` names the run.
    pub fn start(
        dir: &Path,
        stem: &str,
        columns: mecanum_sim::response::TraceColumns,
        mcap: Option<&TraceHeader>,
    ) -> Result<RunTrace, CliError> {
        let csv = TraceWriter::create(&dir.join(format!("{stem}.csv")), columns).map_err(failed)?;
        let mcap = mcap
            .map(|header| McapTraceWriter::create(&dir.join(format!("{stem}.mcap")), header))
            .transpose()
            .map_err(failed)?;
        Ok(RunTrace {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            sinks: TraceSinks { csv, mcap },
        })
    }

    /// The sink the run writes its rows to.
    pub fn sink(&mut self) -> &mut TraceSinks {
        &mut self.sinks
    }

    /// Names the trace complete.
    pub fn complete(self) -> Result<(), CliError> {
        let stem = &self.stem;
        self.sinks
            .csv
            .finish(&self.dir.join(format!("{stem}.csv")))
            .map_err(failed)?;
        if let Some(mcap) = self.sinks.mcap {
            mcap.finish(&self.dir.join(format!("{stem}.mcap")))
                .map_err(failed)?;
        }
        remove_stale(
            &self.dir,
            &[
                format!("{stem}.partial.csv"),
                format!("{stem}.partial.mcap"),
                format!("{stem}.partial.reason.txt"),
            ],
        )
    }

    /// Names the trace partial and writes why the run stopped; returns the stem.
    ///
    /// A run stopped because its trace could not be written (a full disk)
    /// keeps nothing: the temporary file is removed and the error names
    /// the trace being written.
    pub fn partial(self, failure: &mecanum_sim::RunFailure) -> Result<String, CliError> {
        let stem = self.stem.clone();
        if let mecanum_sim::RunError::Output { message, .. } = &failure.error {
            let path = self.dir.join(format!("{stem}.csv"));
            drop(self.sinks);
            return Err(CliError::Failed(format!(
                "cannot write {}: {message}; nothing of this run is kept",
                path.display()
            )));
        }
        self.sinks
            .csv
            .finish(&self.dir.join(format!("{stem}.partial.csv")))
            .map_err(failed)?;
        if let Some(mcap) = self.sinks.mcap {
            mcap.finish(&self.dir.join(format!("{stem}.partial.mcap")))
                .map_err(failed)?;
        }
        write_atomic(
            &self.dir.join(format!("{stem}.partial.reason.txt")),
            format!("{}\n", failure.error).as_bytes(),
        )
        .map_err(failed)?;
        remove_stale(&self.dir, &[format!("{stem}.csv"), format!("{stem}.mcap")])?;
        Ok(stem)
    }
}

fn failed(e: WriteError) -> CliError {
    CliError::Failed(e.to_string())
}

/// Removes result files of an earlier run that the new one replaces.
fn remove_stale(dir: &Path, names: &[String]) -> Result<(), CliError> {
    for name in names {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(CliError::Failed(format!(
                    "cannot remove the stale {}: {e}",
                    path.display()
                )));
            }
        }
    }
    Ok(())
}
