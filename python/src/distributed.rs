//! The two halves of a sweep run on a Dask cluster (`mecanum.sweep(path,
//! client=...)`, in `mecanum/_distributed.py`): the driver's
//! [`SweepJournal`], the CLI's journal of the output directory, which it
//! appends each row to as the row comes back; and the workers'
//! [`sweep_chunk`], which runs some (sample, controller) runs of the sweep
//! file with the GIL released and returns their rows. The rows are the
//! CLI's bit for bit: a sample's draws depend on its index only.

use std::path::{Path, PathBuf};

use mecanum_sim::files::writers::{DirectoryLock, lock_output_directory};
use mecanum_sim::studies::sweep::run::SweepJournal as Journal;
use mecanum_sim::studies::sweep::sample::{draw, run_sample};
use mecanum_sim::studies::sweep::spec::build_scenario;
use mecanum_sim::studies::sweep::{Shard, Sweep, SweepRow};
use mecanum_sim::{ControllerId, ScenarioError as SimScenarioError};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::errors::scenario_error;

/// Reads and checks a sweep file as the CLI's `sweep` does before it runs
/// anything (the file, its base scenario with the overrides, the steps).
fn load_sweep(path: &Path) -> PyResult<Sweep> {
    let sweep = Sweep::load(path).map_err(|e| scenario_error(&e))?;
    let whole = |message: String| {
        scenario_error(&SimScenarioError::whole_file(
            &path.display().to_string(),
            message,
        ))
    };
    let base = build_scenario(&sweep.base).map_err(whole)?;
    let settings = mecanum_sim::RunSettings::from_scenario(&base);
    settings
        .check_step_count(mecanum_sim::simulation::runner::settings::MAX_STEPS)
        .map_err(|m| whole(format!("its base scenario with the overrides: {m}")))?;
    Ok(sweep)
}

/// A sweep's output directory opened by a driver whose runs go elsewhere:
/// locked (as the CLI locks it) until [`SweepJournal::close`], its manifest
/// written or checked, its journal open.
#[pyclass(module = "mecanum._mecanum", unsendable)]
pub struct SweepJournal {
    sweep: Sweep,
    journal: Option<Journal>,
    _lock: Option<DirectoryLock>,
}

#[pymethods]
impl SweepJournal {
    /// Opens `out` for the sweep file at `path`; `force` starts over in a
    /// directory that holds another sweep or other files. A bad sweep file
    /// raises `ScenarioError`; a directory in use or holding something else,
    /// `ValueError`.
    #[new]
    #[pyo3(signature = (path, out, force = false))]
    fn new(path: PathBuf, out: PathBuf, force: bool) -> PyResult<Self> {
        let sweep = load_sweep(&path)?;
        let lock = lock_output_directory(&out).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let journal = Journal::open(&sweep, Shard::WHOLE, &out, force)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(SweepJournal {
            sweep,
            journal: Some(journal),
            _lock: Some(lock),
        })
    }

    /// The runs the journal does not hold: `[(sample, controller), ...]`.
    fn pending(&self) -> PyResult<Vec<(u64, String)>> {
        let journal = self.open()?;
        Ok(journal
            .pending(&self.sweep)
            .into_iter()
            .map(|(i, c)| (i, self.sweep.controllers[c].name().to_string()))
            .collect())
    }

    /// The sweep's fingerprint (its file, its scenarios and the files they
    /// read), which every task checks before it runs.
    fn fingerprint(&self) -> String {
        self.sweep.fingerprint.clone()
    }

    /// The runs of the sweep.
    fn total(&self) -> PyResult<u64> {
        Ok(self.open()?.total())
    }

    /// The runs journaled.
    fn done(&self) -> PyResult<u64> {
        Ok(self.open()?.done())
    }

    /// Journals rows (JSON lines of [`sweep_chunk`]); returns how many were
    /// new (a row already journaled, from a task run twice, is not written
    /// again).
    fn record(&mut self, rows: Vec<String>) -> PyResult<usize> {
        let journal = self
            .journal
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the sweep journal is closed"))?;
        let mut new = 0;
        for line in rows {
            let row: SweepRow = serde_json::from_str(&line)
                .map_err(|e| PyValueError::new_err(format!("not a sweep row: {e}")))?;
            if journal
                .record(row)
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
            {
                new += 1;
            }
        }
        Ok(new)
    }

    /// Closes the journal and releases the directory.
    fn close(&mut self) {
        self.journal = None;
        self._lock = None;
    }
}

impl SweepJournal {
    fn open(&self) -> PyResult<&Journal> {
        self.journal
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("the sweep journal is closed"))
    }
}

/// Raises unless a worker's `found` fingerprint is the driver's `expected`:
/// an input edited since the driver read it is never run.
pub fn check_fingerprint(path: &Path, found: &str, expected: Option<&str>) -> PyResult<()> {
    match expected {
        Some(expected) if expected != found => Err(PyRuntimeError::new_err(format!(
            "{} changed since the driver read it (fingerprint {found}, the driver's {expected}): a worker runs only what the driver read; restore the file, or start again",
            path.display()
        ))),
        _ => Ok(()),
    }
}

/// Runs `jobs` (`[(sample, controller), ...]`) of the sweep file at `path`,
/// one after another with the GIL released, and returns their rows as JSON
/// lines (a line of the CLI's `runs.jsonl` each). The task a Dask worker
/// runs. The sweep the worker reads must have the driver's `fingerprint`:
/// a file edited since the driver read it raises instead of running.
#[pyfunction]
#[pyo3(signature = (path, jobs, fingerprint = None))]
pub fn sweep_chunk(
    py: Python<'_>,
    path: PathBuf,
    jobs: Vec<(u64, String)>,
    fingerprint: Option<String>,
) -> PyResult<Vec<String>> {
    let sweep = cached_sweep(&path)?;
    check_fingerprint(&path, &sweep.fingerprint, fingerprint.as_deref())?;
    let jobs: Vec<(u64, ControllerId)> = jobs
        .into_iter()
        .map(|(i, name)| {
            let id: ControllerId = name
                .parse()
                .map_err(|e| PyValueError::new_err(format!("{e}")))?;
            if !sweep.controllers.contains(&id) || i >= sweep.samples {
                return Err(PyValueError::new_err(format!(
                    "({i}, {name}) is not a run of {}",
                    path.display()
                )));
            }
            Ok((i, id))
        })
        .collect::<PyResult<_>>()?;
    Ok(py.detach(|| {
        jobs.iter()
            .map(|&(i, id)| run_sample(&sweep, &draw(&sweep, i), id).to_json_line())
            .collect()
    }))
}

/// The sweep file at `path`, loaded once per worker process while its
/// text and its base scenario's stay the same (loading checks every
/// parameter at its centre, which costs about as much as a short run).
fn cached_sweep(path: &Path) -> PyResult<std::sync::Arc<Sweep>> {
    use std::sync::{Arc, Mutex};
    /// The path, its text, the base scenario's text, the sweep.
    type Entry = (PathBuf, String, String, Arc<Sweep>);
    static CACHE: Mutex<Option<Entry>> = Mutex::new(None);
    let read = |file: &std::path::Path| std::fs::read_to_string(file).unwrap_or_default();
    let text = read(path);
    let mut cache = CACHE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some((p, t, base, sweep)) = cache.as_ref() {
        if p.as_path() == path && *t == text && *base == read(&sweep.scenario_file) {
            return Ok(Arc::clone(sweep));
        }
    }
    let sweep = Arc::new(Sweep::load(path).map_err(|e| scenario_error(&e))?);
    let base = read(&sweep.scenario_file);
    *cache = Some((path.to_path_buf(), text, base, Arc::clone(&sweep)));
    Ok(sweep)
}

/// Writes the CLI's result files (`runs.jsonl`, `runs.csv`, `summary.json`,
/// `summary.md`, the figures) of a sweep whose journal holds every run: the
/// CLI's `sweep` on the directory, which resumes, finds nothing to run and
/// writes them from the journal.
#[pyfunction]
pub fn sweep_finish(py: Python<'_>, path: PathBuf, out: PathBuf) -> PyResult<()> {
    let args = mecanum_cli::commands::sweep::Args {
        sweep: path,
        scenario: None,
        changes: Default::default(),
        samples: None,
        out,
        shard: None,
        threads: Some(1),
        force: false,
        stop_after: None,
        allow_long: false,
        quiet: true,
    };
    crate::reproduce::execute(py, mecanum_cli::Command::Sweep(args), "sweep")
}
