//! Per-controller summary of a sweep: success rate and quantiles.
//!
//! Success means the run reached the horizon with the tracking error inside
//! the FXAFC-G funnel throughout (every controller is scored against it).
//! Quantiles are over the successful runs only, with linear interpolation
//! between order statistics (Hyndman and Fan type 7); a settle time that never
//! came counts as infinite.

use serde::{Deserialize, Serialize};

use crate::simulation::controllers::ControllerId;
use crate::simulation::metric_columns::{METRIC_COLUMNS, MetricColumn, MetricId, Style, Summary};

use crate::files::table::Table;
use crate::studies::sweep::row::{RunStatus, SweepRow};
use crate::studies::verdict::Verdict;

/// Quantiles of one figure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// 5th percentile.
    pub p05: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Largest value.
    pub max: Option<f64>,
}

impl Quantiles {
    /// From values (infinite values allowed; None when empty).
    pub fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        let q = |p: f64| -> Option<f64> {
            let n = values.len();
            if n == 0 {
                return None;
            }
            let h = p * (n - 1) as f64;
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            let (a, b) = (values[lo], values[hi]);
            let v = if lo == hi || a == b {
                a
            } else {
                a + (h - lo as f64) * (b - a)
            };
            v.is_finite().then_some(v)
        };
        Quantiles {
            p05: q(0.05),
            p50: q(0.5),
            p95: q(0.95),
            max: q(1.0),
        }
    }
}

/// The summary of one controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// Controller name.
    pub controller: ControllerId,
    /// Runs.
    pub runs: usize,
    /// Successful runs: to the end inside the prescribed funnel.
    pub succeeded: usize,
    /// `succeeded / runs`.
    pub success_rate: f64,
    /// Runs that finished only because the controller widened its own
    /// funnel: the prescribed one was left (FXAFC-GS).
    pub widened: usize,
    /// Runs that finished (successful or widened) with the steady-state
    /// error within `eta_inf` on every axis.
    pub within_eta_inf: usize,
    /// Runs whose sample the drives can follow at all: a positive
    /// reference torque margin over the steady-state window.
    pub trackable: usize,
    /// Of those, the runs within `eta_inf` (as `within_eta_inf`).
    pub trackable_within_eta_inf: usize,
    /// Runs on draws that are feasible ([`crate::studies::verdict`]): where
    /// `check`'s sufficient condition shows the drives and the grip allow
    /// the funnel (0 in summaries of journals without verdicts).
    #[serde(default)]
    pub feasible: usize,
    /// Of those, the successful runs.
    #[serde(default)]
    pub feasible_succeeded: usize,
    /// Runs on draws where a necessary condition fails: no controller can
    /// keep the funnel there.
    #[serde(default)]
    pub infeasible: usize,
    /// Runs that left the funnel.
    pub funnel_violated: usize,
    /// Runs that diverged.
    pub diverged: usize,
    /// Samples that were not valid scenarios.
    pub invalid: usize,
    /// The quantiles of each figure whose column asks for them
    /// ([`MetricColumn::summary`]), by the column's name.
    #[serde(flatten)]
    pub quantiles: FigureQuantiles,
}

/// Quantiles per figure, in column order; in JSON a table keyed by the
/// columns' names.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FigureQuantiles(pub Vec<(MetricId, Quantiles)>);

impl FigureQuantiles {
    /// The quantiles of figure `id`, if summarised.
    pub fn get(&self, id: MetricId) -> Option<&Quantiles> {
        self.0.iter().find(|(m, _)| *m == id).map(|(_, q)| q)
    }
}

impl Serialize for FigureQuantiles {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(id, q)| (id.name(), q)))
    }
}

impl<'de> Deserialize<'de> for FigureQuantiles {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let by_name = std::collections::BTreeMap::<String, Quantiles>::deserialize(d)?;
        Ok(FigureQuantiles(
            METRIC_COLUMNS
                .iter()
                .filter_map(|c| by_name.get(c.name).map(|q| (c.id, *q)))
                .collect(),
        ))
    }
}

/// True if the run finished with the steady state within `eta_inf` on every axis.
fn within(r: &SweepRow) -> bool {
    r.metrics
        .as_ref()
        .and_then(|m| m.get(MetricId::SsMaxAbsOverEtaInf))
        .is_some_and(|v| v <= 1.0)
}

/// True if the drives can follow the run's reference over the steady-state window.
fn trackable(r: &SweepRow) -> bool {
    r.metrics
        .as_ref()
        .and_then(|m| m.get(MetricId::ReferenceTorqueMargin))
        .is_some_and(|v| v > 0.0)
}

impl ControllerSummary {
    /// `feasible_succeeded / feasible`: success over the draws where the
    /// drives and the grip allow it; None without a feasible draw.
    pub fn feasible_success_rate(&self) -> Option<f64> {
        (self.feasible > 0).then(|| self.feasible_succeeded as f64 / self.feasible as f64)
    }

    /// The cell `97.5% of 40` (`-` without a feasible draw).
    fn feasible_cell(&self) -> String {
        self.feasible_success_rate().map_or_else(
            || "-".into(),
            |rate| format!("{:.1}% of {}", 100.0 * rate, self.feasible),
        )
    }
}

/// Summaries per controller, in `controllers` order.
pub fn summarize(rows: &[SweepRow], controllers: &[ControllerId]) -> Vec<ControllerSummary> {
    controllers
        .iter()
        .map(|c| {
            let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.controller == *c).collect();
            let ok: Vec<&SweepRow> = mine.iter().copied().filter(|r| r.succeeded()).collect();
            let finished: Vec<&SweepRow> = mine
                .iter()
                .copied()
                .filter(|r| matches!(r.status, RunStatus::Ok | RunStatus::Widened))
                .collect();
            let count = |s: RunStatus| mine.iter().filter(|r| r.status == s).count();
            let quantiles = |c: &MetricColumn| -> Option<(MetricId, Quantiles)> {
                let values = match c.summary {
                    Summary::None => return None,
                    Summary::Succeeded { absent } => ok
                        .iter()
                        .filter_map(|r| r.metrics.as_ref())
                        .map(|m| m.get(c.id).unwrap_or(absent))
                        .collect(),
                    Summary::Finished => finished
                        .iter()
                        .filter_map(|r| r.metrics.as_ref().and_then(|m| m.get(c.id)))
                        .collect(),
                };
                Some((c.id, Quantiles::of(values)))
            };
            ControllerSummary {
                controller: *c,
                runs: mine.len(),
                succeeded: ok.len(),
                success_rate: if mine.is_empty() {
                    0.0
                } else {
                    ok.len() as f64 / mine.len() as f64
                },
                widened: count(RunStatus::Widened),
                within_eta_inf: finished.iter().filter(|r| within(r)).count(),
                trackable: mine.iter().filter(|r| trackable(r)).count(),
                trackable_within_eta_inf: finished
                    .iter()
                    .filter(|r| trackable(r) && within(r))
                    .count(),
                feasible: mine.iter().filter(|r| r.feasible()).count(),
                feasible_succeeded: ok.iter().filter(|r| r.feasible()).count(),
                infeasible: mine
                    .iter()
                    .filter(|r| r.feasibility == Some(Verdict::Infeasible))
                    .count(),
                funnel_violated: count(RunStatus::FunnelViolated),
                diverged: count(RunStatus::Diverged),
                invalid: count(RunStatus::Invalid),
                quantiles: FigureQuantiles(METRIC_COLUMNS.iter().filter_map(quantiles).collect()),
            }
        })
        .collect()
}

/// A quantile in the summary table: a time to 0.01 s (`never` if absent),
/// anything else in scientific notation with 2 decimals (`-` if absent).
fn quantile_cell(v: Option<f64>, style: Style) -> String {
    match (v, style) {
        (Some(v), Style::Time) => format!("{v:.2}"),
        (None, Style::Time) => "never".into(),
        (Some(v), Style::Percent(d)) => format!("{:.d$}%", 100.0 * v),
        (Some(v), _) => format!("{v:.2e}"),
        (None, _) => "-".into(),
    }
}

/// The few columns of a sweep's summary that fit a terminal: how each
/// controller's runs ended and the medians of its steady-state RMSE and
/// settle time over the successful runs (`summary.md` has every column).
/// A run of a controller without a funnel of its own (FXAFC, STSMC) counts
/// as a success when it stayed inside the paper's (FXAFC-G's) funnel, as
/// the header says.
pub fn brief_markdown(summaries: &[ControllerSummary]) -> String {
    let mut table = Table::new([
        "controller",
        "runs",
        "inside the paper's funnel",
        "inside, feasible draws",
        "widened",
        "funnel violated",
        "diverged",
        "invalid",
    ])
    .headers([
        format!("median {}", MetricId::SsRmse.column().header_with_unit()),
        format!(
            "median {}",
            MetricId::SettleTime.column().header_with_unit()
        ),
    ]);
    for s in summaries {
        let median = |id: MetricId| {
            s.quantiles
                .get(id)
                .map_or_else(|| "-".into(), |q| quantile_cell(q.p50, id.column().style))
        };
        table.row(vec![
            s.controller.to_string(),
            s.runs.to_string(),
            format!("{:.1}%", 100.0 * s.success_rate),
            s.feasible_cell(),
            s.widened.to_string(),
            s.funnel_violated.to_string(),
            s.diverged.to_string(),
            s.invalid.to_string(),
            median(MetricId::SsRmse),
            median(MetricId::SettleTime),
        ]);
    }
    table.markdown()
}

/// The summary as Markdown.
pub fn summary_markdown(
    title: &str,
    summaries: &[ControllerSummary],
    failures: &[&SweepRow],
) -> String {
    let mut out = format!("# {title}\n\n");
    out.push_str("Inside the paper's funnel (success) = reached the horizon with the error inside the paper's prescribed funnel eta (FXAFC-G's) throughout. FXAFC and STSMC have no funnel of their own: for them this is the paper's yardstick, not a promise of theirs. Widened = reached the horizon inside the controller's own funnel only by widening it (FXAFC-GS), so the prescribed funnel was left. Within eta_inf = finished (successful or widened) with the steady-state max |e| <= eta_inf on every axis, as a share of all runs, and of the trackable runs: those whose reference the drives can follow at all over the steady-state window (a positive reference torque margin; `mecanum check` explains it). Feasible draws = draws where `check`'s sufficient condition shows that the drives and the floor's grip allow the funnel (a witness motion inside it under the torque limit and friction); inside, feasible draws = the success rate over those, which separates the controller from the physics; infeasible draws = draws where a necessary condition fails (the drives cannot hold the reference's motion, or cannot move the robot fast enough to catch up inside the funnel), so no controller can succeed there. Quantiles of ss_rmse, settle time, torque and TV rate over the successful runs, of the widening over the finished runs (p05 / p50 / p95 / max).\n\n");
    let summarised: Vec<&MetricColumn> = METRIC_COLUMNS
        .iter()
        .filter(|c| c.summary != Summary::None)
        .collect();
    let mut header = String::from(
        "| controller | runs | inside the paper's funnel | inside, feasible draws | infeasible draws | widened | funnel violated | diverged | invalid | within eta_inf | trackable | within eta_inf, trackable |",
    );
    for c in &summarised {
        header.push_str(&format!(" {} |", c.header_with_unit()));
    }
    out.push_str(&header);
    out.push('\n');
    out.push_str(&"|---".repeat(12 + summarised.len()));
    out.push_str("|\n");
    for s in summaries {
        out.push_str(&format!(
            "| {} | {} | {:.1}% | {} | {} | {} | {} | {} | {} | {:.1}% | {} | {:.1}% |",
            s.controller,
            s.runs,
            100.0 * s.success_rate,
            s.feasible_cell(),
            s.infeasible,
            s.widened,
            s.funnel_violated,
            s.diverged,
            s.invalid,
            100.0 * s.within_eta_inf as f64 / s.runs.max(1) as f64,
            s.trackable,
            100.0 * s.trackable_within_eta_inf as f64 / s.trackable.max(1) as f64,
        ));
        for c in &summarised {
            let cells = match s.quantiles.get(c.id) {
                Some(q) => [q.p05, q.p50, q.p95, q.max]
                    .map(|v| quantile_cell(v, c.style))
                    .join(" / "),
                None => "-".into(),
            };
            out.push_str(&format!(" {cells} |"));
        }
        out.push('\n');
    }
    out.push_str(&failures_by_reason(failures));
    if !failures.is_empty() {
        out.push_str(
            "\n## Failed runs\n\n| sample | controller | status | reason |\n|---|---|---|---|\n",
        );
        for r in failures {
            out.push_str(&format!(
                "| {} | {} | {} | {} |\n",
                r.sample,
                r.controller,
                r.status.name(),
                r.reason.as_deref().unwrap_or("").replace('|', "\\|")
            ));
        }
    }
    out
}

/// The failed runs counted by controller, status and reason, with the
/// numbers of the reasons left out (`fxafc-g stopped at t = # s: tracking
/// error on axis y left ...`): what a terminal shows of a sweep's failures.
pub fn failures_by_reason(failures: &[&SweepRow]) -> String {
    if failures.is_empty() {
        return String::new();
    }
    let mut counts: std::collections::BTreeMap<(String, &str, String), usize> = Default::default();
    for r in failures {
        let reason = without_numbers(r.reason.as_deref().unwrap_or(""));
        *counts
            .entry((r.controller.to_string(), r.status.name(), reason))
            .or_default() += 1;
    }
    let mut out = String::from(
        "\n## Failures by reason\n\n| controller | status | reason (numbers left out) | runs |\n|---|---|---|---|\n",
    );
    for ((controller, status, reason), n) in counts {
        out.push_str(&format!(
            "| {controller} | {status} | {} | {n} |\n",
            reason.replace('|', "\\|")
        ));
    }
    out
}

/// `reason` with every number replaced by `#`.
fn without_numbers(reason: &str) -> String {
    let mut out = String::with_capacity(reason.len());
    let mut chars = reason.chars().peekable();
    let mut previous: Option<char> = None;
    while let Some(c) = chars.next() {
        let starts_number = c.is_ascii_digit()
            || (c == '-'
                && chars.peek().is_some_and(|d| d.is_ascii_digit())
                && !previous.is_some_and(|p| p.is_alphanumeric()));
        if starts_number && !previous.is_some_and(|p| p.is_alphabetic() || p == '_') {
            while let Some(&d) = chars.peek() {
                if d.is_ascii_digit() || d == '.' || d == 'e' || d == '-' || d == '+' {
                    chars.next();
                } else {
                    break;
                }
            }
            out.push('#');
            previous = Some('#');
        } else {
            out.push(c);
            previous = Some(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failures_are_counted_by_reason_without_their_numbers() {
        assert_eq!(
            without_numbers(
                "fxafc-g stopped at t = 4.216000 s: axis y (|z| = 1.002101 >= 1), min -5.2e-1"
            ),
            "fxafc-g stopped at t = # s: axis y (|z| = # >= #), min #"
        );
        let row = |sample, reason: &str| SweepRow {
            sample,
            controller: ControllerId::FxafcG,
            status: RunStatus::FunnelViolated,
            reason: Some(reason.into()),
            parameters: Default::default(),
            metrics: None,
            feasibility: None,
        };
        let rows = [
            row(1, "left at t = 4.1 s"),
            row(2, "left at t = 4.3 s"),
            row(3, "diverged"),
        ];
        let table = failures_by_reason(&rows.iter().collect::<Vec<_>>());
        assert!(
            table.contains("| fxafc-g | funnel-violated | left at t = # s | 2 |"),
            "{table}"
        );
        assert!(table.contains("| diverged | 1 |"), "{table}");
    }

    #[test]
    fn type_7_quantiles() {
        let q = Quantiles::of(vec![4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!(q.p50, Some(3.0));
        assert_eq!(q.max, Some(5.0));
        assert!((q.p05.unwrap() - 1.2).abs() < 1e-12);
        assert!((q.p95.unwrap() - 4.8).abs() < 1e-12);
        assert_eq!(Quantiles::of(vec![]).p50, None);
        assert_eq!(Quantiles::of(vec![1.0, f64::INFINITY]).max, None);
    }
}
