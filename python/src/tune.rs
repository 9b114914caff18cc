//! `mecanum.tune`: the CLI's `tune`, the same code and files.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::reproduce::{execute, positive};

/// Runs `mecanum tune` on the tuning file at `path` into `out` (with the
/// CLI's options: `max_evaluations`, `t_end`, `dt`, `threads`, `force`) and
/// returns `tune.json` as a dict: every candidate, the start and the best.
/// A tuning restarted on the same `out` resumes from its journal. Ctrl-C
/// stops it; the candidates journaled so far resume.
#[pyfunction]
#[pyo3(signature = (path, out = "tune".to_string(), max_evaluations = None, t_end = None, dt = None, threads = None, force = false))]
#[allow(clippy::too_many_arguments)] // Python keyword arguments, one per CLI option
pub fn tune(
    py: Python<'_>,
    path: std::path::PathBuf,
    out: String,
    max_evaluations: Option<u64>,
    t_end: Option<f64>,
    dt: Option<f64>,
    threads: Option<usize>,
    force: bool,
) -> PyResult<Py<PyAny>> {
    if max_evaluations == Some(0) {
        return Err(PyValueError::new_err("max_evaluations must be at least 1"));
    }
    let args = mecanum_cli::commands::tune::Args {
        tuning: path,
        changes: mecanum_cli::commands::changes::ScenarioChanges {
            set: Vec::new(),
            t_end: positive(t_end, "t_end")?,
            dt: positive(dt, "dt")?,
        },
        out: out.clone().into(),
        max_evaluations,
        threads,
        force,
        stop_after_generations: None,
    };
    execute(py, mecanum_cli::Command::Tune(args), "tune")?;
    let record = std::fs::read_to_string(
        std::path::Path::new(&out).join(mecanum_sim::tune::report::TUNE_JSON),
    )
    .map_err(|e| PyValueError::new_err(format!("cannot read {out}/tune.json: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&record)
        .map_err(|e| PyValueError::new_err(format!("{out}/tune.json: {e}")))?;
    crate::json::to_python(py, &value)
}
