//! `mecanum.tune`: the CLI's `tune`, the same code and files.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::reproduce::{execute, positive};

/// Runs `mecanum tune` on the tuning file at `path` into `out` (with the
/// CLI's options: `max_evaluations`, `t_end`, `dt`, `threads`, `force`) and
/// returns `tune.json` as a dict: every candidate, the start and the best.
/// A tuning restarted on the same `out` resumes from its journal. Ctrl-C
/// stops it; the candidates journaled so far resume.
///
/// With a Dask `client`, each candidate's samples run on its workers
/// (`chunk_size` samples a task, default 2) and up to `threads` candidates
/// (default 64) at a time; the search, its journal, its resume and its
/// results are the local ones, bit for bit.
#[pyfunction]
#[pyo3(signature = (path, out = "tune".to_string(), max_evaluations = None, t_end = None, dt = None, threads = None, force = false, client = None, chunk_size = None))]
#[allow(clippy::too_many_arguments)] // Python keyword arguments, one per CLI option
pub fn tune(
    py: Python<'_>,
    path: std::path::PathBuf,
    out: String,
    max_evaluations: Option<&Bound<'_, PyAny>>,
    t_end: Option<f64>,
    dt: Option<f64>,
    threads: Option<&Bound<'_, PyAny>>,
    force: bool,
    client: Option<Py<PyAny>>,
    chunk_size: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    use crate::arguments::optional_whole_number;
    crate::arguments::output_directory(&out, "out")?;
    // The CLI's `--max-evaluations` is a u64; a budget past 2^53 candidates
    // would outlast any machine, so the range stops there.
    let max_evaluations = optional_whole_number(max_evaluations, "max_evaluations", 1, 1 << 53)?;
    let chunk_size =
        optional_whole_number(chunk_size, "chunk_size", 1, 1 << 20)?.map(|n| n as usize);
    let threads = crate::arguments::threads(threads)?;
    let changes = mecanum_cli::commands::changes::ScenarioChanges {
        set: Vec::new(),
        t_end: positive(t_end, "t_end")?,
        dt: positive(dt, "dt")?,
    };
    let failure = std::sync::Arc::new(std::sync::Mutex::new(None::<PyErr>));
    // This call's own cancellation: a failing client stops this search,
    // never another thread's runs.
    let cancel = mecanum_cli::commands::tune::CancelFlag::default();
    let remote = match client {
        None => None,
        Some(client) => Some(remote_rows(
            &path,
            &changes,
            client,
            chunk_size,
            failure.clone(),
            cancel.clone(),
        )?),
    };
    let threads = match (&remote, threads) {
        (Some(_), None) => Some(64),
        (_, threads) => threads,
    };
    let args = mecanum_cli::commands::tune::Args {
        tuning: path,
        scenario: None,
        changes,
        out: out.clone().into(),
        max_evaluations,
        threads,
        force,
        stop_after_generations: None,
        remote,
        cancel: Some(cancel),
    };
    let outcome = execute(py, mecanum_cli::Command::Tune(args), "tune");
    if let Some(e) = failure.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(e);
    }
    outcome?;
    let record = std::fs::read_to_string(
        std::path::Path::new(&out).join(mecanum_sim::studies::tune::report::TUNE_JSON),
    )
    .map_err(|e| PyValueError::new_err(format!("cannot read {out}/tune.json: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&record)
        .map_err(|e| PyValueError::new_err(format!("{out}/tune.json: {e}")))?;
    crate::json::to_python(py, &value)
}

/// The candidates' rows computed by the Dask `client`'s workers
/// (`mecanum._distributed.tune_rows`, which runs [`tune_chunk`] tasks). A
/// Python error stops the search (as Ctrl-C does) and is kept in `failure`.
fn remote_rows(
    path: &std::path::Path,
    changes: &mecanum_cli::commands::changes::ScenarioChanges,
    client: Py<PyAny>,
    chunk_size: Option<usize>,
    failure: std::sync::Arc<std::sync::Mutex<Option<PyErr>>>,
    cancel: mecanum_cli::commands::tune::CancelFlag,
) -> PyResult<mecanum_cli::commands::tune::RemoteRows> {
    let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let (t_end, dt) = (changes.t_end, changes.dt);
    let rows = move |tuning: &mecanum_sim::studies::tune::Tuning,
                     values: &[f64]|
          -> Vec<mecanum_sim::studies::sweep::SweepRow> {
        let samples = tuning.samples;
        let got: PyResult<Vec<mecanum_sim::studies::sweep::SweepRow>> = Python::attach(|py| {
            let lines: Vec<String> = py
                .import("mecanum._distributed")?
                .call_method1(
                    "tune_rows",
                    (
                        client.bind(py),
                        &path,
                        values.to_vec(),
                        samples,
                        t_end,
                        dt,
                        chunk_size,
                        &tuning.fingerprint,
                    ),
                )?
                .extract()?;
            lines
                .iter()
                .map(|l| {
                    serde_json::from_str(l)
                        .map_err(|e| PyValueError::new_err(format!("not a row: {e}")))
                })
                .collect()
        });
        match got {
            Ok(rows) if rows.len() as u64 == samples => rows,
            Ok(rows) => {
                let e = PyValueError::new_err(format!(
                    "the client gave {} rows for {samples} samples",
                    rows.len()
                ));
                failure
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e);
                cancel.0.store(true, std::sync::atomic::Ordering::SeqCst);
                rows
            }
            Err(e) => {
                failure
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e);
                cancel.0.store(true, std::sync::atomic::Ordering::SeqCst);
                Vec::new()
            }
        }
    };
    Ok(mecanum_cli::commands::tune::RemoteRows(
        std::sync::Arc::new(rows),
    ))
}

/// Runs samples `samples` of the tuning file at `path` (with the horizon
/// and step `t_end`, `dt` if given) for the candidate `values` and returns
/// their rows as JSON lines: the task a Dask worker runs for
/// `mecanum.tune(..., client=...)`. The tuning the worker reads must have
/// the driver's `fingerprint` (its files, the sweep's and the scenarios'):
/// a file edited since the driver read it raises instead of running
/// another tuning's samples.
#[pyfunction]
#[pyo3(signature = (path, values, samples, t_end = None, dt = None, fingerprint = None))]
#[allow(clippy::too_many_arguments)] // a task's arguments, as Dask passes them
pub fn tune_chunk(
    py: Python<'_>,
    path: std::path::PathBuf,
    values: Vec<f64>,
    samples: Vec<u64>,
    t_end: Option<f64>,
    dt: Option<f64>,
    fingerprint: Option<String>,
) -> PyResult<Vec<String>> {
    let changes = mecanum_cli::commands::changes::ScenarioChanges {
        set: Vec::new(),
        t_end,
        dt,
    };
    let overrides = changes.overrides().map_err(crate::errors::cli_error)?;
    let tuning = mecanum_sim::studies::tune::Tuning::load(&path, &overrides)
        .map_err(|e| crate::errors::scenario_error(&e))?;
    crate::distributed::check_fingerprint(&path, &tuning.fingerprint, fingerprint.as_deref())?;
    if values.len() != tuning.parameters.len() {
        return Err(PyValueError::new_err(format!(
            "{} values for {} parameters",
            values.len(),
            tuning.parameters.len()
        )));
    }
    let sweep = mecanum_sim::studies::tune::search::candidate_sweep(&tuning, &values)
        .map_err(PyValueError::new_err)?;
    Ok(py.detach(|| {
        samples
            .iter()
            .map(|&i| {
                mecanum_sim::studies::tune::search::candidate_row(&tuning, &sweep, i).to_json_line()
            })
            .collect()
    }))
}
