//! The Python package `mecanum` (module `mecanum._mecanum`): the scenario
//! files, the runner, the controllers and the sweeps of `mecanum-sim`, and
//! the CLI's `reproduce` and `tune`, with numpy arrays in and out. The Python layer
//! (`python/mecanum/__init__.py`) adds plotting and documentation.
//!
//! Runs and sweeps release the GIL; Ctrl-C is checked about every 0.1 s of
//! wall time and stops a run without writing anything.

mod arguments;
mod controller;
mod distributed;
mod errors;
mod identify;
mod json;
mod reproduce;
mod response;
mod run;
mod scenario;
mod sweep;
mod tune;

use pyo3::prelude::*;

/// The compiled part of the `mecanum` package.
#[pymodule]
fn _mecanum(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("RunFailed", py.get_type::<errors::RunFailed>())?;
    m.add(
        "SteadyStateWarning",
        py.get_type::<errors::SteadyStateWarning>(),
    )?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<response::Response>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(scenario::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_class::<distributed::SweepJournal>()?;
    m.add_function(wrap_pyfunction!(distributed::sweep_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(distributed::sweep_finish, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(response::metrics_table, m)?)?;
    m.add("CONTROLLERS", mecanum_sim::ControllerId::NAMES.to_vec())?;
    // The wheels' colours (tau1..tau4) of the Rust figures: none is a controller's.
    m.add(
        "WHEEL_COLORS",
        (0..4)
            .map(mecanum_plot::figures::wheel_hex)
            .collect::<Vec<_>>(),
    )?;
    // Each controller's colour in the Rust figures, for matplotlib.
    let colors = pyo3::types::PyDict::new(m.py());
    for id in mecanum_sim::ControllerId::ALL {
        colors.set_item(id.name(), mecanum_plot::figures::controller_hex(id))?;
    }
    m.add("CONTROLLER_COLORS", colors)?;
    m.add("METRICS", response::metric_list())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
