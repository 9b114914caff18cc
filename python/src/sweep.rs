//! `mecanum.sweep`: a Monte Carlo sweep file run in memory, in parallel,
//! with the GIL released; the rows and summary of the CLI's `sweep`.

use std::path::PathBuf;

use mecanum_sim::studies::sweep::row::sort_rows;
use mecanum_sim::studies::sweep::sample::{draw, run_sample};
use mecanum_sim::studies::sweep::summary::summarize;
use mecanum_sim::studies::sweep::{Sweep, SweepRow};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::errors::scenario_error;
use crate::run::InterruptCheck;

/// Runs the sweep file at `path` on `threads` worker threads (default: one
/// per core) and returns `{"rows": [...], "summary": [...]}`: one dict per
/// (sample, controller), as a line of the CLI's `runs.jsonl`, and one per
/// controller, as `summary.json`. Nothing is written.
#[pyfunction]
#[pyo3(signature = (path, threads = None))]
pub fn sweep(
    py: Python<'_>,
    path: PathBuf,
    threads: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let threads = crate::arguments::threads(threads)?;
    let spec = Sweep::load(&path).map_err(|e| scenario_error(&e))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start the worker threads: {e}")))?;
    let jobs: Vec<(u64, mecanum_sim::ControllerId)> = (0..spec.samples)
        .flat_map(|i| spec.controllers.iter().map(move |c| (i, *c)))
        .collect();
    let (rows, check) = py.detach(|| {
        let mut check = InterruptCheck::new();
        let mut rows: Vec<SweepRow> = Vec::with_capacity(jobs.len());
        // A few runs per worker at a time, checking for Ctrl-C in between.
        let chunk = pool.current_num_threads() * 2;
        for part in jobs.chunks(chunk) {
            let done: Vec<SweepRow> = pool.install(|| {
                part.par_iter()
                    .map(|&(i, kind)| run_sample(&spec, &draw(&spec, i), kind))
                    .collect()
            });
            rows.extend(done);
            if check.poll().is_err() {
                break;
            }
        }
        (rows, check)
    });
    if let Some(e) = check.interrupted {
        return Err(e);
    }
    let mut rows = rows;
    sort_rows(&mut rows, &spec.controllers);
    let summary = summarize(&rows, &spec.controllers);
    let out = PyDict::new(py);
    out.set_item(
        "rows",
        crate::json::to_python(py, &serde_json::to_value(&rows).expect("rows serialise"))?,
    )?;
    out.set_item(
        "summary",
        crate::json::to_python(
            py,
            &serde_json::to_value(&summary).expect("summary serialises"),
        )?,
    )?;
    Ok(out.into_any().unbind())
}
