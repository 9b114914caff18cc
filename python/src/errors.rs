//! The package's exceptions, and the conversion of the simulator's errors.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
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
