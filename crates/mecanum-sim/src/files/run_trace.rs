//! One run's trace files: `<scenario>-<controller>.csv` (and `.mcap` with
//! `--mcap`), streamed while the run goes and named complete or partial
//! when it ends ([`RunTrace`]), the stem every command names them by
//! ([`run_stem`]) and what an MCAP trace says about its run
//! ([`trace_header`]).

use std::path::{Path, PathBuf};

use crate::files::mcap_trace::{McapTraceWriter, TraceHeader};
use crate::files::output_plan::OutputError;
use crate::files::trace_csv::TraceWriter;
use crate::files::writers::{WriteError, write_atomic};
use crate::simulation::controllers::ControllerId;
use crate::simulation::runner::recording::TraceSink;
use crate::simulation::runner::settings::RunSettings;
use crate::simulation::runner::{RunError, RunFailure};
use crate::simulation::scenario::Scenario;
use crate::simulation::trace::{TraceColumns, TraceSample};

/// The file stem of the trace of `controller` on scenario `scenario`,
/// `<scenario>-<controller>` (`nominal-fxafc-g.csv`).
pub fn run_stem(scenario: &str, controller: ControllerId) -> String {
    format!("{scenario}-{controller}")
}

/// What an MCAP trace's metadata says about its run.
pub fn trace_header(
    scenario: &Scenario,
    controller: ControllerId,
    settings: &RunSettings,
) -> TraceHeader {
    TraceHeader {
        scenario: scenario.name.clone(),
        controller: controller.to_string(),
        dt: settings.dt,
    }
}

/// The trace of one run, streamed to `<stem>.csv.tmp` while it runs and
/// renamed to `<stem>.csv` when it finishes, or to `<stem>.partial.csv`
/// (with the reason in `<stem>.partial.reason.txt`) when it stops. Either
/// way the other name's stale file from an earlier run is removed, so a
/// directory never holds a complete and a partial trace of one run. With
/// `--mcap` the same rows also stream to `<stem>.mcap` (or
/// `<stem>.partial.mcap`), [`crate::files::mcap_trace`].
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

impl TraceSink for TraceSinks {
    fn push(&mut self, sample: &TraceSample) -> std::io::Result<()> {
        self.csv.push(sample)?;
        match &mut self.mcap {
            Some(mcap) => mcap.push(sample),
            None => Ok(()),
        }
    }
}

impl RunTrace {
    /// Starts the trace of `stem` in `dir`, with the columns of `columns`
    /// ([`Scenario::trace_columns`]).
    /// The MCAP file too when `mcap` names the run.
    pub fn start(
        dir: &Path,
        stem: &str,
        columns: TraceColumns,
        mcap: Option<&TraceHeader>,
    ) -> Result<RunTrace, OutputError> {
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
    pub fn complete(self) -> Result<(), OutputError> {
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
    pub fn partial(self, failure: &RunFailure) -> Result<String, OutputError> {
        let stem = self.stem.clone();
        if let RunError::Output { message, .. } = &failure.error {
            let path = self.dir.join(format!("{stem}.csv"));
            drop(self.sinks);
            return Err(OutputError::Failed(format!(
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

fn failed(e: WriteError) -> OutputError {
    OutputError::Failed(e.to_string())
}

/// Removes result files of an earlier run that the new one replaces.
fn remove_stale(dir: &Path, names: &[String]) -> Result<(), OutputError> {
    for name in names {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(OutputError::Failed(format!(
                    "cannot remove the stale {}: {e}",
                    path.display()
                )));
            }
        }
    }
    Ok(())
}
