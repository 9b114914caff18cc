//! `mecanum.Response`: a run's trace as numpy arrays and its metrics as a
//! dict (the same keys and values as one entry of the CLI's `metrics.json`).

use mecanum_sim::files::table::Detail;
use mecanum_sim::simulation::metric_columns::METRIC_COLUMNS;
use mecanum_sim::simulation::trace::TraceColumns;
use mecanum_sim::studies::claims::RunRecord;
use mecanum_sim::{SimulationResponse, TraceSample};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One run: every trace row (`record_interval` apart) as arrays, and the
/// metrics computed from every integration step.
#[pyclass(module = "mecanum", frozen)]
pub struct Response {
    pub inner: SimulationResponse,
    /// The scenario's wheel torque limit, N m.
    pub torque_limit: f64,
}

impl Response {
    fn rows<'py, const K: usize>(
        &self,
        py: Python<'py>,
        f: impl Fn(&TraceSample) -> [f64; K],
    ) -> Bound<'py, PyArray2<f64>> {
        let trace = &self.inner.trace;
        let data: Vec<f64> = trace.iter().flat_map(&f).collect();
        Array2::from_shape_vec((trace.len(), K), data)
            .expect("K values per row")
            .into_pyarray(py)
    }
}

#[pymethods]
impl Response {
    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.inner.scenario.clone()
    }
    /// The controller's name.
    #[getter]
    fn controller(&self) -> String {
        self.inner.controller.to_string()
    }
    /// RK4 step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }
    /// Horizon, s.
    #[getter]
    fn t_end(&self) -> f64 {
        self.inner.t_end
    }
    /// The scenario's wheel torque limit, N m.
    #[getter]
    fn torque_limit(&self) -> f64 {
        self.torque_limit
    }
    /// Times of the rows, s: shape (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.inner.trace.iter().map(|s| s.t)).into_pyarray(py)
    }
    /// Pose `(x, y, theta)`: (N, 3).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.pose)
    }
    /// World velocity: (N, 3).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.velocity)
    }
    /// Reference pose: (N, 3).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.reference)
    }
    /// Tracking error `pose - reference`: (N, 3).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.error)
    }
    /// The prescribed (scoring) funnel `eta(t)`: (N, 3).
    #[getter]
    fn prescribed_funnel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.bound)
    }
    /// The funnel the controller enforced, `rho(t)`: (N, 3), or None for a
    /// controller without one (FXAFC, STSMC, a Python controller).
    #[getter]
    fn funnel<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        (self.inner.columns == TraceColumns::WithOwnFunnel).then(|| self.rows(py, |s| s.funnel))
    }
    /// Applied wheel torques, N m: (N, 4).
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.torque)
    }
    /// Commanded wheel torques before saturation, N m: (N, 4).
    #[getter]
    fn torque_command<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.torque_command)
    }
    /// The 3-D command `taubar`: (N, 3).
    #[getter]
    fn command<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.command)
    }
    /// The observer's disturbance estimate: (N, 3).
    #[getter]
    fn disturbance_estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.disturbance_estimate)
    }
    /// Wheel speeds, rad/s: (N, 4).
    #[getter]
    fn wheel_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.rows(py, |s| s.wheel_speeds)
    }
    /// The metrics: the same keys and values as the run's entry of the
    /// CLI's `metrics.json` (`wall_time_s` and `steps_per_s` are this run's).
    #[getter]
    fn metrics(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let value =
            serde_json::to_value(RunRecord::of(&self.inner)).expect("metrics serialise to JSON");
        crate::json::to_python(py, &value)
    }
    /// The figures of the run by name (`ss_rmse`, `chattering_tv_rate`, ...;
    /// `mecanum.METRICS` lists them with their units): the columns of
    /// every result table, `None` where not defined.
    fn figures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let record = RunRecord::of(&self.inner);
        let score = record.score();
        let dict = PyDict::new(py);
        for c in &METRIC_COLUMNS {
            dict.set_item(c.name, (c.value)(&score))?;
        }
        Ok(dict)
    }
    /// Every trace column by its CSV name (`t`, `x`, ..., `w4`, and
    /// `rho1`-`rho3` for a controller with a funnel) as 1-D arrays, the
    /// columns of the CLI's trace CSV: e.g. `pandas.DataFrame(r.to_dict())`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let trace = &self.inner.trace;
        let rows: Vec<[f64; TraceSample::WIDTH]> = trace.iter().map(|s| s.values()).collect();
        let dict = PyDict::new(py);
        for (k, name) in TraceSample::columns(self.inner.columns).iter().enumerate() {
            let column = Array1::from_iter(rows.iter().map(|r| r[k]));
            dict.set_item(*name, column.into_pyarray(py))?;
        }
        Ok(dict)
    }
    /// Plots the run with matplotlib (the `plot` extra): errors with the
    /// funnel, torques with the limit, over the first `window` seconds
    /// (None: all); saved to `path` if given. Returns the figure.
    #[pyo3(signature = (path = None, window = Some(10.0)))]
    fn plot(
        slf: &Bound<'_, Self>,
        path: Option<std::path::PathBuf>,
        window: Option<f64>,
    ) -> PyResult<Py<PyAny>> {
        let py = slf.py();
        let kwargs = PyDict::new(py);
        kwargs.set_item("path", path)?;
        kwargs.set_item("window", window)?;
        Ok(py
            .import("mecanum._plot")?
            .getattr("plot_response")?
            .call((slf,), Some(&kwargs))?
            .unbind())
    }
    fn __len__(&self) -> usize {
        self.inner.trace.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Response(scenario={:?}, controller={:?}, rows={}, t_end={}, ss_rmse={:.3e})",
            self.inner.scenario,
            self.inner.controller.to_string(),
            self.inner.trace.len(),
            self.inner.t_end,
            self.inner.metrics.overall.ss_rmse
        )
    }
}

/// A Markdown table of several responses: the headline figures, or every
/// figure with `full=True` (the CLI's `metrics.md` columns).
#[pyfunction]
#[pyo3(signature = (responses, full = false))]
pub fn metrics_table(responses: Vec<PyRef<'_, Response>>, full: bool) -> String {
    let records: Vec<RunRecord> = responses.iter().map(|r| RunRecord::of(&r.inner)).collect();
    let detail = if full { Detail::Full } else { Detail::Headline };
    mecanum_cli::report::metrics_markdown(&records, detail)
}

/// The figures of every result table: `(name, header, unit, meaning)` for
/// each, in column order (`mecanum.METRICS`).
pub fn metric_list() -> Vec<(&'static str, &'static str, &'static str, &'static str)> {
    METRIC_COLUMNS
        .iter()
        .map(|c| (c.name, c.header, c.unit.symbol(), c.meaning))
        .collect()
}
