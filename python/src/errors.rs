//! The package's exceptions, and the conversion of the simulator's errors.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;

create_exception!(
    mecanum,
    ScenarioError,
    PyValueError,
    "A scenario (file, text or override) that is not valid: the message is the CLI's, `file:line:col: `key`: what is wrong`."
);
create_exception!(
    mecanum,
    RunFailed,
    PyRuntimeError,
    "A run that stopped (funnel left, divergence): `.reason` says why, `.response` holds the run up to then."
);

create_exception!(
    mecanum,
    SteadyStateWarning,
    PyUserWarning,
    "A run whose steady-state window opened before it settled: its steady-state figures (`ss_rmse` and the others) measure the transient. Lengthen `simulation.t_end`, or set `simulation.steady_state_from` past the settle time."
);

/// Warns (as `SteadyStateWarning`) when the run of `metrics` opened its
/// steady-state window before it settled; the warning is the CLI's.
pub fn warn_of_steady_state(py: Python<'_>, metrics: &mecanum_sim::Metrics) -> PyResult<()> {
    if let Some(warning) = metrics.overall.steady_state_warning() {
        let message = std::ffi::CString::new(warning).unwrap_or_default();
        let category = py.get_type::<SteadyStateWarning>();
        PyErr::warn(py, category.as_any(), &message, 1)?;
    }
    Ok(())
}

/// A scenario error with the CLI's message.
pub fn scenario_error(e: &mecanum_sim::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// A CLI error: bad input is a [`ScenarioError`], a failed run a
/// `RuntimeError`. The command's switches are named as the keyword
/// arguments that set them (`allow_long=True` for `--allow-long`).
pub fn cli_error(e: mecanum_cli::CliError) -> PyErr {
    match e {
        mecanum_cli::CliError::Input(message) => ScenarioError::new_err(keyword_words(&message)),
        mecanum_cli::CliError::Scenario(e) => scenario_error(&e),
        mecanum_cli::CliError::Failed(message) => PyRuntimeError::new_err(keyword_words(&message)),
    }
}

/// `message` with the CLI's switches written as keyword arguments.
fn keyword_words(message: &str) -> String {
    [
        ("--allow-long", "allow_long=True"),
        ("--allow-large", "allow_large=True"),
        ("--force", "force=True"),
    ]
    .iter()
    .fold(message.to_string(), |m, (flag, keyword)| {
        m.replace(flag, keyword)
    })
}
