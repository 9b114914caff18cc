//! `mecanum.reproduce`: the CLI's `reproduce`, the same code and files.

use clap::Parser;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::errors::cli_error;

/// Runs `mecanum reproduce` with these options (the CLI's flags: `dt`,
/// `t_end`, `force`, `step_study`, `nominal`, `disturbed`) and
/// writes its files into `out`. Returns `out`. Ctrl-C stops it within about
/// 0.1 s plus one trace row of each run: the traces so far are named
/// `.partial`, and no metrics, claims or figures are written.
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
    // The command runs on a thread of its own; this one checks for Ctrl-C
    // every 0.1 s and, on it, cancels the runs (they stop at their next
    // trace row, their traces named .partial, no summary written).
    let (outcome, interrupted) = py.detach(|| {
        let worker = std::thread::spawn(move || mecanum_cli::execute(cli.command));
        let mut interrupted = None;
        while !worker.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(100));
            if interrupted.is_none() {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    mecanum_sim::runner::cancel::request();
                    interrupted = Some(e);
                }
            }
        }
        let outcome = worker.join();
        mecanum_sim::runner::cancel::clear();
        (outcome, interrupted)
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    match outcome {
        Ok(result) => result.map_err(cli_error)?,
        Err(_) => {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(
                "reproduce panicked",
            ));
        }
    }
    Ok(out)
}
