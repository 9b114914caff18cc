//! `mecanum.identify`: the CLI's `identify`, the same code and files.

use std::collections::BTreeMap;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::reproduce::{execute, positive};

/// Bounds by parameter name: `(low, high)`, an end `None` for none.
type Bounds = BTreeMap<String, (Option<f64>, Option<f64>)>;

/// Runs `mecanum identify` on the logs at `logs` (trace CSVs or MCAP robot
/// logs) against the base scenario at `scenario`, writes its files into
/// `out` (`identified.toml`, `identify.json`, `identify.md`, the figure
/// `identify-motion`), and returns `identify.json` as a dict: every
/// parameter with its 95 % interval, the effective inertias, the residuals,
/// each log's excitation and the predicted motion's errors.
///
/// `fix` holds parameters (`{"wheel_inertia": None}` at the base scenario's
/// value, `{"mass": 9.5}` at a value); `bound` bounds fitted ones
/// (`{"mass": (6.0, 12.0)}`, an end `None` for none); `prior` combines
/// the log with what is known of a parameter (`{"yaw_inertia": (0.1,
/// 0.02)}`: a Gaussian of mean 0.1 and 95 % half-width 0.02); `friction` is
/// `"constant"` or `"varying"`, `balance` `"wheels"` or `"chassis"`,
/// `window` the smoothing window (s), `refine=False` skips the output-error
/// refinement. The names are the CLI's: `mass`, `yaw_inertia`,
/// `wheel_inertia`, `friction1`..`friction4`, `friction_amplitude1`..`4`.
#[pyfunction]
#[pyo3(signature = (logs, scenario, out = "identify".to_string(), fix = None, bound = None, prior = None, friction = "constant".to_string(), window = None, balance = None, refine = true, force = false))]
#[allow(clippy::too_many_arguments)] // Python keyword arguments, one per CLI option
pub fn identify(
    py: Python<'_>,
    logs: Vec<std::path::PathBuf>,
    scenario: std::path::PathBuf,
    out: String,
    fix: Option<BTreeMap<String, Option<f64>>>,
    bound: Option<Bounds>,
    prior: Option<BTreeMap<String, (f64, f64)>>,
    friction: String,
    window: Option<f64>,
    balance: Option<String>,
    refine: bool,
    force: bool,
) -> PyResult<Py<PyAny>> {
    crate::arguments::output_directory(&out, "out")?;
    if logs.is_empty() {
        return Err(PyValueError::new_err("logs: give at least one log"));
    }
    let fix = fix
        .unwrap_or_default()
        .into_iter()
        .map(|(name, value)| match value {
            Some(v) => format!("{name}={v}"),
            None => name,
        })
        .collect();
    let end = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    let bound = bound
        .unwrap_or_default()
        .into_iter()
        .map(|(name, (low, high))| format!("{name}={}..{}", end(low), end(high)))
        .collect();
    let prior = prior
        .unwrap_or_default()
        .into_iter()
        .map(|(name, (mean, half_width))| format!("{name}={mean}+-{half_width}"))
        .collect();
    let args = mecanum_cli::commands::identify::Args {
        logs,
        scenario,
        out: out.clone().into(),
        fix,
        bound,
        prior,
        friction,
        window: positive(window, "window")?,
        balance,
        no_refine: !refine,
        force,
    };
    execute(py, mecanum_cli::Command::Identify(args), "identify")?;
    let record = std::fs::read_to_string(std::path::Path::new(&out).join("identify.json"))
        .map_err(|e| PyValueError::new_err(format!("cannot read {out}/identify.json: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&record)
        .map_err(|e| PyValueError::new_err(format!("{out}/identify.json: {e}")))?;
    crate::json::to_python(py, &value)
}
