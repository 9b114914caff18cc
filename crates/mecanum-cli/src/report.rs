//! Result tables in Markdown: metrics.md, claims.md, the step-size study and
//! the ablation table (`metrics.json` is serde's, [`mecanum_sim::studies::claims::metrics_json`]).

use mecanum_sim::Metrics;
use mecanum_sim::files::table::{Detail, Table, metric_cells};
use mecanum_sim::studies::claims::{Claim, RunRecord, claims_markdown};
use mecanum_sim::studies::sweep::{RowMetrics, RunStatus};

/// How a run ended, as sweeps label it: `completed` inside the prescribed
/// funnel, `widened: ...` or `funnel-violated: ...` if it reached the horizon
/// only outside it, `stopped: ...` if it stopped early.
fn outcome(record: &RunRecord, failure: Option<&str>) -> String {
    if let Some(f) = failure {
        return format!("stopped: {f}");
    }
    let figures = RowMetrics::of(&record.score());
    match RunStatus::of_finished(&figures) {
        (RunStatus::Ok, _) => "completed".into(),
        (status, reason) => format!("{}: {}", status.name(), reason.unwrap_or_default()),
    }
}

fn opt(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.3}"))
        .unwrap_or_else(|| "never".into())
}

/// The tables' footnote for the steady-state figures marked `*`
/// (a window that opened before the run settled), or nothing when no run
/// of `shown` (the records whose steady-state figures the table shows) has one.
fn steady_state_footnote<'a>(shown: impl IntoIterator<Item = &'a RunRecord>) -> String {
    if shown
        .into_iter()
        .any(|r| r.metrics.overall.steady_state_in_transient)
    {
        "\n(*) measured in the transient: the steady-state window opened before the run settled. Lengthen `simulation.t_end`, or set `simulation.steady_state_from` past the settle time.\n".into()
    } else {
        String::new()
    }
}

/// One warning line per run whose steady-state window opened before it
/// settled ([`mecanum_sim::simulation::metrics::OverallMetrics::steady_state_warning`]),
/// for the commands to print on stderr.
pub fn steady_state_warnings<'a>(runs: impl IntoIterator<Item = &'a RunRecord>) -> Vec<String> {
    runs.into_iter()
        .filter(|r| r.stopped_at.is_none())
        .filter_map(|r| {
            r.metrics
                .overall
                .steady_state_warning()
                .map(|w| format!("{} with {}: {w}", r.scenario, r.controller))
        })
        .collect()
}

/// The metrics of every run as a Markdown table: the metric columns of
/// `detail` and the wall time.
pub fn metrics_markdown(runs: &[RunRecord], detail: Detail) -> String {
    let columns = detail.columns();
    let mut table = Table::new(["scenario", "controller"])
        .metric_headers(&columns)
        .headers(["wall (s)"]);
    for r in runs {
        let mut cells = vec![r.scenario.clone(), r.controller.to_string()];
        cells.extend(metric_cells(&columns, &r.score(), false));
        cells.push(format!("{:.2}", r.metrics.wall_time_s));
        table.row(cells);
    }
    table.markdown() + &steady_state_footnote(runs)
}

/// `metrics.md`: the headline table, then every figure.
pub fn metrics_document(runs: &[RunRecord]) -> String {
    format!(
        "{}
## Every figure

{}",
        metrics_markdown(runs, Detail::Headline),
        metrics_markdown(runs, Detail::Full)
    )
}

/// The step-size study: the same runs at other steps, with the relative
/// change of the deciding figures against the default step.
pub fn step_study_markdown(base: &[RunRecord], others: &[RunRecord]) -> String {
    let mut out = String::from(
        "| scenario | controller | dt (s) | ss_rmse | settle (s) | TV rate (N m/s) | change of ss_rmse vs default dt | change of TV rate |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut all: Vec<&RunRecord> = base.iter().chain(others.iter()).collect();
    all.sort_by(|a, b| {
        (&a.scenario, a.controller.name(), a.dt.to_bits()).cmp(&(
            &b.scenario,
            b.controller.name(),
            b.dt.to_bits(),
        ))
    });
    for r in all {
        let reference = base
            .iter()
            .find(|b| b.scenario == r.scenario && b.controller == r.controller);
        let rel = |f: fn(&Metrics) -> f64| match reference {
            Some(b) if b.dt != r.dt => format!(
                "{:+.2}%",
                100.0 * (f(&r.metrics) - f(&b.metrics)) / f(&b.metrics)
            ),
            _ => "(default)".into(),
        };
        out.push_str(&format!(
            "| {} | {} | {:e} | {:.4e} | {} | {:.4} | {} | {} |\n",
            r.scenario,
            r.controller,
            r.dt,
            r.metrics.overall.ss_rmse,
            opt(r.metrics.overall.settle_time),
            r.metrics.torque.chattering_tv_rate,
            rel(|m| m.overall.ss_rmse),
            rel(|m| m.torque.chattering_tv_rate),
        ));
    }
    out
}

/// claims.md: the claims table, the step study and the departures.
pub fn claims_document(claims: &[Claim], step_study: Option<&str>, failures: &[String]) -> String {
    let held = claims.iter().filter(|c| c.holds).count();
    let mut out = format!(
        "# Claims of the paper, measured\n\nGenerated by `mecanum reproduce`. {held} of {} claims hold by the stated criteria.\nEvery figure comes from every integration step of the runs in `metrics.json`.\n\n",
        claims.len()
    );
    out.push_str(&claims_markdown(claims));
    if !failures.is_empty() {
        out.push_str("\n## Runs that failed\n\n");
        for f in failures {
            out.push_str(&format!("- {f}\n"));
        }
    }
    if let Some(table) = step_study {
        out.push_str("\n## Step-size study\n\nThe same runs at other fixed RK4 steps; small changes mean the figures above are converged.\n\n");
        out.push_str(table);
    }
    out
}

/// One row of the ablation table.
pub struct AblationRow {
    /// Variant name.
    pub name: &'static str,
    /// The controller it runs.
    pub controller: mecanum_sim::ControllerId,
    /// What it changes.
    pub change: String,
    /// Its record (metrics up to the failure, if it failed).
    pub record: RunRecord,
    /// Why it stopped, if it did.
    pub failure: Option<String>,
}

/// The ablation table: the metric columns of `detail`, each variant's
/// ss_rmse and TV rate relative to the baseline's, and the outcome.
pub fn ablation_markdown(rows: &[AblationRow], detail: Detail) -> String {
    let columns = detail.columns();
    let mut table = Table::new(["variant", "change"])
        .metric_headers(&columns)
        .headers(["ss_rmse / baseline", "TV / baseline", "outcome"]);
    let base = rows.first().map(|r| r.record.metrics);
    for r in rows {
        let m = &r.record.metrics;
        let stopped = r.failure.is_some();
        // A run that stopped early has no (or a truncated) steady-state window.
        let ratio = |f: fn(&Metrics) -> f64| match base {
            Some(b) if !stopped && f(&b) > 0.0 => format!("{:.3}", f(m) / f(&b)),
            _ => "-".into(),
        };
        let mut cells = vec![r.name.to_string(), r.change.clone()];
        cells.extend(metric_cells(&columns, &r.record.score(), stopped));
        cells.push(ratio(|m| m.overall.ss_rmse));
        cells.push(ratio(|m| m.torque.chattering_tv_rate));
        cells.push(outcome(&r.record, r.failure.as_deref()));
        table.row(cells);
    }
    let shown = rows
        .iter()
        .filter(|r| r.failure.is_none())
        .map(|r| &r.record);
    table.markdown() + &steady_state_footnote(shown)
}

/// One row of `mecanum compare`'s table: a run's record and why it stopped, if it did.
pub struct CompareRow {
    /// Labels and metrics (up to the stop, for a run that stopped).
    pub record: mecanum_sim::studies::claims::RunRecord,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
}

/// When the last widened axis came back to the prescribed funnel.
fn back_to_eta(m: &Metrics) -> String {
    if m.axes.iter().any(|a| a.widening.widened_at_end) {
        return "not by the end".to_string();
    }
    m.axes
        .iter()
        .filter_map(|a| a.widening.returned_at)
        .fold(None, |acc: Option<f64>, t| {
            Some(acc.map_or(t, |a| a.max(t)))
        })
        .map_or("-".into(), |t| format!("{t:.3}"))
}

/// The comparison table: the outcome, whether the prescribed funnel was
/// kept and when a widened funnel came back, then the metric columns of `detail`.
pub fn compare_markdown(rows: &[CompareRow], detail: Detail) -> String {
    let columns = detail.columns();
    let mut table = Table::new([
        "scenario",
        "controller",
        "dt (s)",
        "outcome",
        "inside the paper's funnel",
        "back to eta at (s)",
    ])
    .metric_headers(&columns);
    for row in rows {
        let r = &row.record;
        let m = &r.metrics;
        let kept = if m.overall.prescribed_funnel_kept {
            "yes"
        } else {
            "**no**"
        };
        let mut cells = vec![
            r.scenario.clone(),
            r.controller.to_string(),
            r.dt.to_string(),
            outcome(r, row.failure.as_deref()),
            kept.to_string(),
            back_to_eta(m),
        ];
        cells.extend(metric_cells(&columns, &r.score(), row.failure.is_some()));
        table.row(cells);
    }
    let shown = rows
        .iter()
        .filter(|r| r.failure.is_none())
        .map(|r| &r.record);
    table.markdown() + &steady_state_footnote(shown)
}

#[cfg(test)]
mod tests {
    use mecanum_sim::ControllerId;
    use mecanum_sim::simulation::metric_columns::METRIC_COLUMNS;

    use super::*;

    fn record() -> RunRecord {
        RunRecord {
            controller: ControllerId::FxafcG,
            scenario: "s".into(),
            dt: 1e-3,
            t_end: 1.0,
            metrics: Metrics::default(),
            eta_inf: 0.01,
            stopped_at: None,
        }
    }

    /// A figure given a column appears in every file table, with its unit.
    #[test]
    fn every_metric_column_is_in_every_full_table() {
        let tables = [
            metrics_markdown(&[record()], Detail::Full),
            compare_markdown(
                &[CompareRow {
                    record: record(),
                    failure: None,
                }],
                Detail::Full,
            ),
            ablation_markdown(
                &[AblationRow {
                    name: "baseline",
                    controller: ControllerId::FxafcG,
                    change: "none".into(),
                    record: record(),
                    failure: Some("stopped | early".into()),
                }],
                Detail::Full,
            ),
        ];
        for table in &tables {
            let header = table.lines().next().unwrap();
            for c in &METRIC_COLUMNS {
                assert!(
                    header.contains(&format!("| {} |", c.header_with_unit())),
                    "{} not in {header}",
                    c.name
                );
            }
        }
        // A stopped run's steady-state figures are not shown; its reason is escaped.
        assert!(tables[2].contains("stopped \\| early"), "{}", tables[2]);
    }

    #[test]
    fn a_steady_state_measured_in_the_transient_is_marked_with_a_footnote_and_a_warning() {
        assert!(!metrics_markdown(&[record()], Detail::Headline).contains("(*)"));
        assert!(steady_state_warnings(&[record()]).is_empty());
        let mut transient = record();
        transient.metrics.overall.steady_state_in_transient = true;
        transient.metrics.overall.steady_state_from = 4.0;
        transient.metrics.overall.settle_time = Some(6.2);
        let table = metrics_markdown(&[transient.clone()], Detail::Headline);
        assert!(
            table.contains("0.000e0*") || table.contains("*|") || table.contains("* |"),
            "{table}"
        );
        assert!(table.contains("(*) measured in the transient"), "{table}");
        let warnings = steady_state_warnings(&[transient]);
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].starts_with("s with fxafc-g: the steady-state window opens at 4.00 s, before the run settled at 6.20 s,"),
            "{warnings:?}"
        );
    }

    /// Case 18 of the third reliability round: an ablation row of FXAFC-GS
    /// that finished only by widening was labelled "completed".
    #[test]
    fn a_run_that_finished_only_by_widening_is_labelled_as_sweeps_do() {
        let mut r = record();
        for a in &mut r.metrics.axes {
            a.bound_margin = 1e-3;
        }
        assert_eq!(outcome(&r, None), "completed");
        r.metrics.axes[1].bound_margin = -4.417;
        r.metrics.axes[1].widening.max_ratio = 1.81;
        assert!(
            outcome(&r, None).starts_with("widened: "),
            "{}",
            outcome(&r, None)
        );
        r.metrics.axes[1].widening.max_ratio = 1.0;
        assert!(outcome(&r, None).starts_with("funnel-violated: "));
        assert!(outcome(&r, Some("diverged")).starts_with("stopped: diverged"));
    }
}
