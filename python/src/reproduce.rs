//! `mecanum.reproduce`: the CLI's `reproduce`, the same code and files.

use clap::Parser;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::cli_error;

/// Runs `mecanum reproduce` with these options (the CLI's flags: `dt`,
/// `t_end`, `force`, `step_study`, `nominal`, `disturbed`) and
/// writes its files into `out`. Returns `out`.
#[pyfunction]
#[pyo3(signature = (out = "results".to_string(), dt = None, t_end = None, force = false, step_study = None, nominal = None, disturbed = None))]
pub fn reproduce(
    py: Python<'_>,
    out: String,
    dt: Option<f64>,
    t_end: Option<f64>,
    force: bool,
    step_study: Option<String>,
    nominal: Option<String>,
    disturbed: Option<String>,
) -> PyResult<String> {
    let mut args = vec![
        "mecanum".to_string(),
        "reproduce".into(),
        "--out".into(),
        out.clone(),
    ];
    let mut flag = |name: &str, value: Option<String>| {
        if let Some(v) = value {
            args.push(format!("--{name}"));
            args.push(v);
        }
    };
    flag("dt", dt.map(|v| v.to_string()));
    flag("t-end", t_end.map(|v| v.to_string()));
    flag("step-study", step_study);
    flag("nominal", nominal);
    flag("disturbed", disturbed);
    if force {
        args.push("--force".into());
    }
    let cli = mecanum_cli::Cli::try_parse_from(&args)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.detach(|| mecanum_cli::execute(cli.command))
        .map_err(cli_error)?;
    Ok(out)
}
