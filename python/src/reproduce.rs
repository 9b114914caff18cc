//! `mecanum.reproduce`: the CLI's `reproduce`, the same code and files.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::cli_error;

/// A float argument that must be finite and > 0.
pub fn positive(value: Option<f64>, name: &str) -> PyResult<Option<f64>> {
    match value {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(PyValueError::new_err(format!(
            "{name} must be a finite number > 0, got {v}"
        ))),
        other => Ok(other),
    }
}

/// Runs `mecanum reproduce` with these options (those of the CLI: `dt`,
/// `t_end`, `force`, `step_study` as a list of step multipliers such as
/// `[2, 0.5]`, `nominal`, `disturbed`, `allow_long`, `allow_large`) and writes its files
/// into `out`. Returns `out`. The arguments are checked here and handed to
/// the command as values (not as command-line text). Ctrl-C stops it
/// within about 0.1 s plus one trace row of each run: the traces so far are
/// named `.partial`, and no metrics, claims or figures are written.
#[pyfunction]
#[pyo3(signature = (out = "results".to_string(), dt = None, t_end = None, force = false, step_study = None, nominal = None, disturbed = None, allow_long = false, allow_large = false))]
#[allow(clippy::too_many_arguments)] // Python keyword arguments, one per CLI option
pub fn reproduce(
    py: Python<'_>,
    out: String,
    dt: Option<f64>,
    t_end: Option<f64>,
    force: bool,
    step_study: Option<Vec<f64>>,
    nominal: Option<std::path::PathBuf>,
    disturbed: Option<std::path::PathBuf>,
    allow_long: bool,
    allow_large: bool,
) -> PyResult<String> {
    crate::arguments::output_directory(&out, "out")?;
    let step_study = step_study.unwrap_or_default();
    if let Some(m) = step_study.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
        return Err(PyValueError::new_err(format!(
            "step_study multipliers must be finite numbers > 0, got {m}"
        )));
    }
    let args = mecanum_cli::commands::reproduce::Args {
        out: out.clone().into(),
        changes: mecanum_cli::commands::changes::ScenarioChanges {
            set: Vec::new(),
            dt: positive(dt, "dt")?,
            t_end: positive(t_end, "t_end")?,
        },
        step_study: mecanum_cli::commands::reproduce::Multipliers(step_study),
        nominal,
        disturbed,
        force,
        allow_long,
        allow_large,
    };
    execute(py, mecanum_cli::Command::Reproduce(args), "reproduce")?;
    Ok(out)
}

/// Runs a CLI command on a thread of its own while this one checks for
/// Ctrl-C every 0.1 s; on it, the runs are cancelled (they stop at their
/// next trace row: `reproduce`'s traces are named .partial and no summary
/// is written, `tune` journals no candidate after it) and the interrupt is
/// raised. `what` names the command if it panicked.
pub fn execute(py: Python<'_>, command: mecanum_cli::Command, what: &str) -> PyResult<()> {
    let (outcome, interrupted) = py.detach(|| {
        let worker = std::thread::spawn(move || mecanum_cli::execute(command));
        let mut interrupted = None;
        while !worker.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(100));
            if interrupted.is_none() {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    mecanum_sim::simulation::runner::cancel::request();
                    interrupted = Some(e);
                }
            }
        }
        let outcome = worker.join();
        mecanum_sim::simulation::runner::cancel::clear();
        (outcome, interrupted)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    match outcome {
        Ok(result) => result.map_err(cli_error),
        Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
            "{what} panicked"
        ))),
    }
}
