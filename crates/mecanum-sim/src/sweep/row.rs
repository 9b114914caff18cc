//! One result row per (sample, controller), in JSON lines and CSV.
//!
//! Rows carry no wall time, so a resumed or sharded sweep gives the same
//! rows, byte for byte, as an uninterrupted one. JSON numbers are written in
//! the shortest form that reads back to the same `f64` (serde_json with
//! `float_roundtrip`); non-finite values are written as `null`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::Metrics;
use crate::controllers::ControllerId;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    /// Ran to the end inside the funnel.
    Ok,
    /// Ran to the end inside the controller's own funnel, but only because
    /// it widened that funnel (FXAFC-GS): the prescribed funnel was left.
    Widened,
    /// The tracking error reached the FXAFC-G funnel (stopped, or scored outside it).
    FunnelViolated,
    /// A state or command became non-finite.
    Diverged,
    /// The sampled values do not make a valid scenario.
    Invalid,
}

impl RunStatus {
    /// `ok`, `widened`, `funnel-violated`, `diverged`, `invalid`.
    pub fn name(&self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Widened => "widened",
            RunStatus::FunnelViolated => "funnel-violated",
            RunStatus::Diverged => "diverged",
            RunStatus::Invalid => "invalid",
        }
    }
}

/// The metrics of a row (None where not finite or not defined).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RowMetrics {
    /// Overall RMSE.
    pub rmse: Option<f64>,
    /// Overall steady-state RMSE.
    pub ss_rmse: Option<f64>,
    /// Steady-state RMSE of x, y, theta.
    pub ss_rmse_axes: [Option<f64>; 3],
    /// Overall settle time (None: never).
    pub settle_time: Option<f64>,
    /// `min_t min_i (eta - |e_i|)`.
    pub bound_margin: Option<f64>,
    /// `max |e| / eta`.
    pub max_abs_z: Option<f64>,
    /// `max_i (steady-state max |e_i|) / eta_inf`: at most 1 if the steady
    /// state stayed within the funnel's final width on every axis.
    #[serde(default)]
    pub ss_max_abs_over_eta_inf: Option<f64>,
    /// `max_i max_t rho_i / eta_i`: how far the controller widened its own
    /// funnel (1 = never; FXAFC-GS only).
    #[serde(default)]
    pub max_widening_ratio: Option<f64>,
    /// `max_i` time with `rho_i > eta_i`, s.
    #[serde(default)]
    pub time_widened: Option<f64>,
    /// The sample's torque margin of following the reference exactly over
    /// the steady-state window, N m: negative if no controller can track
    /// there ([`crate::feasibility::reference_torque_margin`]).
    #[serde(default)]
    pub reference_torque_margin: Option<f64>,
    /// Largest applied wheel torque, N m.
    pub max_abs_tau: Option<f64>,
    /// Largest commanded wheel torque, N m.
    pub max_abs_tau_cmd: Option<f64>,
    /// Share of steps with a wheel saturated.
    pub sat_fraction: Option<f64>,
    /// Torque variation rate, N m/s.
    pub chattering_tv_rate: Option<f64>,
    /// `sum tau^2 dt`.
    pub energy: Option<f64>,
    /// Steps integrated.
    pub steps: u64,
    /// Time the run stopped, if it stopped early, s.
    pub stopped_at: Option<f64>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl RowMetrics {
    /// The CSV columns of a row, name and value, in order: the one list of
    /// them (the header is the names of any row's columns). Integers and
    /// absent values are written as `steps` and an empty cell.
    pub fn columns(&self) -> [(&'static str, Cell); 19] {
        let [x, y, theta] = self.ss_rmse_axes;
        [
            ("rmse", Cell::Number(self.rmse)),
            ("ss_rmse", Cell::Number(self.ss_rmse)),
            ("ss_rmse_x", Cell::Number(x)),
            ("ss_rmse_y", Cell::Number(y)),
            ("ss_rmse_theta", Cell::Number(theta)),
            ("settle_time", Cell::Number(self.settle_time)),
            ("bound_margin", Cell::Number(self.bound_margin)),
            ("max_abs_z", Cell::Number(self.max_abs_z)),
            (
                "ss_max_abs_over_eta_inf",
                Cell::Number(self.ss_max_abs_over_eta_inf),
            ),
            ("max_widening_ratio", Cell::Number(self.max_widening_ratio)),
            ("time_widened", Cell::Number(self.time_widened)),
            (
                "reference_torque_margin",
                Cell::Number(self.reference_torque_margin),
            ),
            ("max_abs_tau", Cell::Number(self.max_abs_tau)),
            ("max_abs_tau_cmd", Cell::Number(self.max_abs_tau_cmd)),
            ("sat_fraction", Cell::Number(self.sat_fraction)),
            ("chattering_tv_rate", Cell::Number(self.chattering_tv_rate)),
            ("energy", Cell::Number(self.energy)),
            ("steps", Cell::Count(self.steps)),
            ("stopped_at", Cell::Number(self.stopped_at)),
        ]
    }

    /// From a run's metrics; `eta_inf` is the final width of the scoring funnel.
    pub fn from_metrics(m: &Metrics, stopped_at: Option<f64>, eta_inf: f64) -> Self {
        RowMetrics {
            rmse: finite(m.overall.rmse),
            ss_rmse: finite(m.overall.ss_rmse),
            ss_rmse_axes: std::array::from_fn(|i| finite(m.axes[i].ss_rmse)),
            settle_time: m.overall.settle_time,
            bound_margin: finite(
                m.axes
                    .iter()
                    .map(|a| a.bound_margin)
                    .fold(f64::INFINITY, f64::min),
            ),
            max_abs_z: finite(m.axes.iter().map(|a| a.max_abs_z).fold(0.0, f64::max)),
            ss_max_abs_over_eta_inf: finite(
                m.axes.iter().map(|a| a.ss_max_abs).fold(0.0, f64::max) / eta_inf,
            ),
            max_widening_ratio: finite(
                m.axes
                    .iter()
                    .map(|a| a.widening.max_ratio)
                    .fold(1.0, f64::max),
            ),
            time_widened: finite(
                m.axes
                    .iter()
                    .map(|a| a.widening.time_widened)
                    .fold(0.0, f64::max),
            ),
            reference_torque_margin: None,
            max_abs_tau: finite(m.torque.max_abs_tau),
            max_abs_tau_cmd: finite(m.torque.max_abs_tau_cmd),
            sat_fraction: finite(m.torque.sat_fraction),
            chattering_tv_rate: finite(m.torque.chattering_tv_rate),
            energy: finite(m.torque.energy),
            steps: m.steps,
            stopped_at,
        }
    }
}

/// One CSV cell of [`RowMetrics::columns`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// A figure, absent where not finite or not defined.
    Number(Option<f64>),
    /// A count.
    Count(u64),
}

impl Cell {
    /// `1.5e0` style for numbers, plain digits for counts, empty if absent.
    fn text(self) -> String {
        match self {
            Cell::Number(v) => v.map(|v| format!("{v:e}")).unwrap_or_default(),
            Cell::Count(n) => n.to_string(),
        }
    }
}

/// One (sample, controller) result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Sample index (0-based).
    pub sample: u64,
    /// The controller.
    pub controller: ControllerId,
    /// How the run ended.
    pub status: RunStatus,
    /// Why it failed, if it did.
    pub reason: Option<String>,
    /// The sampled parameter values by key.
    pub parameters: BTreeMap<String, f64>,
    /// Metrics (up to the failure); None if the sample was invalid.
    pub metrics: Option<RowMetrics>,
}

impl SweepRow {
    /// True if the run succeeded: no divergence, funnel never violated.
    pub fn succeeded(&self) -> bool {
        self.status == RunStatus::Ok
    }

    /// One JSON line (no trailing newline).
    pub fn to_json_line(&self) -> String {
        serde_json::to_string(self).expect("rows serialise")
    }
}

/// Sorts rows by sample, then by the position of their controller in `controllers`.
pub fn sort_rows(rows: &mut [SweepRow], controllers: &[ControllerId]) {
    let position = |c: ControllerId| {
        controllers
            .iter()
            .position(|n| *n == c)
            .unwrap_or(usize::MAX)
    };
    rows.sort_by(|a, b| {
        (a.sample, position(a.controller)).cmp(&(b.sample, position(b.controller)))
    });
}

/// All rows as JSON lines.
pub fn rows_jsonl(rows: &[SweepRow]) -> String {
    let mut out = String::new();
    for r in rows {
        out.push_str(&r.to_json_line());
        out.push('\n');
    }
    out
}

/// All rows as CSV, one column per swept key (in `keys` order) and per metric.
pub fn rows_csv(rows: &[SweepRow], keys: &[String]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = ["sample", "controller", "status", "reason"]
        .map(String::from)
        .to_vec();
    header.extend(keys.iter().cloned());
    let metric_names = RowMetrics::from_metrics(&Metrics::default(), None, 1.0).columns();
    header.extend(metric_names.iter().map(|(name, _)| name.to_string()));
    w.write_record(&header).expect("in memory");
    for r in rows {
        let mut record = vec![
            r.sample.to_string(),
            r.controller.to_string(),
            r.status.name().to_string(),
            r.reason.clone().unwrap_or_default(),
        ];
        record.extend(
            keys.iter()
                .map(|k| Cell::Number(r.parameters.get(k).copied()).text()),
        );
        match &r.metrics {
            Some(m) => record.extend(m.columns().iter().map(|(_, cell)| cell.text())),
            None => record.extend(std::iter::repeat_n(String::new(), metric_names.len())),
        }
        w.write_record(&record).expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("utf-8")
}
