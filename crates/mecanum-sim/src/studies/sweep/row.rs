//! One result row per (sample, controller), in JSON lines and CSV.
//!
//! Rows carry no wall time, so a resumed or sharded sweep gives the same
//! rows, byte for byte, as an uninterrupted one. JSON numbers are written in
//! the shortest form that reads back to the same `f64` (serde_json with
//! `float_roundtrip`); non-finite values are written as `null`.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::simulation::controllers::ControllerId;
use crate::simulation::metric_columns::{METRIC_COLUMNS, METRIC_NAMES, MetricId, RunScore, Style};
use crate::simulation::metrics::Metrics;
use crate::studies::verdict::Verdict;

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
    /// How a run that reached the horizon ended: inside the prescribed funnel
    /// (`ok`), inside its own only by widening it, or outside the prescribed one.
    pub fn of_finished(metrics: &RowMetrics) -> (RunStatus, Option<String>) {
        let margin = metrics
            .get(MetricId::BoundMargin)
            .unwrap_or(f64::NEG_INFINITY);
        let widening = metrics.get(MetricId::MaxWideningRatio).unwrap_or(1.0);
        if margin > 0.0 {
            (RunStatus::Ok, None)
        } else if widening > 1.0 {
            (
                RunStatus::Widened,
                Some(format!(
                    "finished inside its own funnel only by widening it (up to {widening:.3}x): the prescribed funnel was left (min eta - |e| = {margin:.3e})"
                )),
            )
        } else {
            (
                RunStatus::FunnelViolated,
                Some(format!(
                    "the error left the FXAFC-G funnel (min eta - |e| = {margin:.3e})"
                )),
            )
        }
    }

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

/// The figures of a row, one per [`METRIC_COLUMNS`] entry (None where not
/// finite or not defined). In JSON a table keyed by the columns' names, in
/// their order; a name missing from an older journal reads as None, so a
/// figure added to the columns needs no migration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowMetrics([Option<f64>; METRIC_COLUMNS.len()]);

impl RowMetrics {
    /// From a run's score.
    pub fn of(score: &RunScore) -> Self {
        RowMetrics(METRIC_COLUMNS.map(|c| (c.value)(score)))
    }

    /// From a run's metrics; `eta_inf` is the final width of the scoring
    /// funnel (no reference torque margin: [`RowMetrics::set`] it).
    pub fn from_metrics(m: &Metrics, stopped_at: Option<f64>, eta_inf: f64) -> Self {
        RowMetrics::of(&RunScore {
            metrics: m,
            stopped_at,
            eta_inf,
            reference_torque_margin: None,
        })
    }

    /// The value of one figure.
    pub fn get(&self, id: MetricId) -> Option<f64> {
        self.0[id as usize]
    }

    /// Sets one figure.
    pub fn set(&mut self, id: MetricId, value: Option<f64>) {
        self.0[id as usize] = value;
    }

    /// The CSV cells of a row, in column order: `1.5e0` style, plain
    /// digits for counts, empty where absent.
    fn csv_cells(&self) -> impl Iterator<Item = String> + '_ {
        METRIC_COLUMNS
            .iter()
            .zip(self.0)
            .map(|(c, v)| csv_cell(v, c.style == Style::Count))
    }
}

/// A CSV cell: `1.5e0` style, plain digits for a count, empty if absent.
fn csv_cell(v: Option<f64>, count: bool) -> String {
    match v {
        Some(v) if count => format!("{v}"),
        Some(v) => format!("{v:e}"),
        None => String::new(),
    }
}

impl Serialize for RowMetrics {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(METRIC_COLUMNS.len()))?;
        for (c, v) in METRIC_COLUMNS.iter().zip(self.0) {
            match v {
                // Counts as JSON integers.
                Some(v) if c.style == Style::Count => map.serialize_entry(c.name, &(v as u64))?,
                v => map.serialize_entry(c.name, &v)?,
            }
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for RowMetrics {
    /// A table of figures by name; names not in [`METRIC_COLUMNS`] are
    /// refused, absent ones are None. The array `ss_rmse_axes` of journals
    /// written before the columns had one name each reads as `ss_rmse_x`,
    /// `ss_rmse_y`, `ss_rmse_theta`.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Entry {
            Value(Option<f64>),
            Axes([Option<f64>; 3]),
        }
        let by_name = BTreeMap::<String, Entry>::deserialize(d)?;
        let mut row = RowMetrics([None; METRIC_COLUMNS.len()]);
        for (name, entry) in by_name {
            match (name.as_str(), entry) {
                ("ss_rmse_axes", Entry::Axes([x, y, theta])) => {
                    row.set(MetricId::SsRmseX, x);
                    row.set(MetricId::SsRmseY, y);
                    row.set(MetricId::SsRmseTheta, theta);
                }
                (_, Entry::Value(v)) => {
                    let column = METRIC_COLUMNS
                        .iter()
                        .find(|c| c.name == name)
                        .ok_or_else(|| serde::de::Error::unknown_field(&name, &METRIC_NAMES))?;
                    row.set(column.id, v);
                }
                (_, Entry::Axes(_)) => {
                    return Err(serde::de::Error::custom(format!(
                        "`{name}` must be a number or null"
                    )));
                }
            }
        }
        Ok(row)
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
    /// Whether the draw lets any controller keep the funnel
    /// ([`crate::studies::verdict`]); None for an invalid sample, and in
    /// rows of journals written before verdicts were given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feasibility: Option<Verdict>,
}

impl SweepRow {
    /// True if the run succeeded: no divergence, funnel never violated.
    pub fn succeeded(&self) -> bool {
        self.status == RunStatus::Ok
    }

    /// True if its draw is feasible ([`Verdict::Feasible`]).
    pub fn feasible(&self) -> bool {
        self.feasibility == Some(Verdict::Feasible)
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
    let mut header: Vec<String> = ["sample", "controller", "status", "reason", "feasibility"]
        .map(String::from)
        .to_vec();
    header.extend(keys.iter().cloned());
    header.extend(METRIC_COLUMNS.iter().map(|c| c.name.to_string()));
    w.write_record(&header).expect("in memory");
    for r in rows {
        let mut record = vec![
            r.sample.to_string(),
            r.controller.to_string(),
            r.status.name().to_string(),
            r.reason.clone().unwrap_or_default(),
            r.feasibility.map_or("", |v| v.name()).to_string(),
        ];
        record.extend(
            keys.iter()
                .map(|k| csv_cell(r.parameters.get(k).copied(), false)),
        );
        match &r.metrics {
            Some(m) => record.extend(m.csv_cells()),
            None => record.extend(std::iter::repeat_n(String::new(), METRIC_COLUMNS.len())),
        }
        w.write_record(&record).expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("utf-8")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figures() -> RowMetrics {
        let mut m = Metrics::default();
        m.overall.ss_rmse = 1.5e-3;
        m.axes[1].ss_rmse = 2e-3;
        m.steps = 30_000;
        RowMetrics::from_metrics(&m, Some(4.25), 0.01)
    }

    #[test]
    fn a_row_reads_back_the_same_with_counts_as_integers() {
        let row = figures();
        let json = serde_json::to_string(&row).unwrap();
        assert!(json.contains("\"steps\":30000,"), "{json}");
        assert!(json.starts_with("{\"rmse\":"), "{json}");
        assert_eq!(serde_json::from_str::<RowMetrics>(&json).unwrap(), row);
    }

    /// A journal written before a figure had a column resumes: the figure
    /// is None, and the old `ss_rmse_axes` array reads as its three columns.
    #[test]
    fn an_older_journal_row_reads_with_absent_figures_as_none() {
        let old = r#"{"rmse":0.5,"ss_rmse_axes":[1e-3,2e-3,null],"steps":10}"#;
        let row: RowMetrics = serde_json::from_str(old).unwrap();
        assert_eq!(row.get(MetricId::Rmse), Some(0.5));
        assert_eq!(row.get(MetricId::SsRmseY), Some(2e-3));
        assert_eq!(row.get(MetricId::SsRmseTheta), None);
        assert_eq!(row.get(MetricId::ChatteringTvRate), None);
        assert_eq!(row.get(MetricId::Steps), Some(10.0));
        let unknown = serde_json::from_str::<RowMetrics>(r#"{"rmse_typo":1.0}"#).unwrap_err();
        assert!(unknown.to_string().contains("rmse_typo"), "{unknown}");
    }

    #[test]
    fn csv_cells_follow_the_columns() {
        let cells: Vec<String> = figures().csv_cells().collect();
        assert_eq!(cells.len(), METRIC_COLUMNS.len());
        assert_eq!(cells[MetricId::Steps as usize], "30000");
        assert_eq!(cells[MetricId::StoppedAt as usize], "4.25e0");
        assert_eq!(cells[MetricId::ReferenceTorqueMargin as usize], "");
    }
}
