//! A candidate's objective over its samples' rows.
//!
//! With `P` the failure penalty, `s` the share of samples whose status is
//! `ok` (ran to the end inside the prescribed funnel), `S_k` the statistic of
//! figure `k` over the `ok` samples and `c` the constraints,
//!
//! ```text
//! J = P (1 - s) + sum_k w_k S_k / u_k + P sum_c max(0, S_c / max_c - 1)
//! ```
//!
//! A statistic with no `ok` sample to take it over counts as `P`. A
//! candidate is feasible when every sample is `ok` and every constraint holds.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::metric_columns::MetricId;
use crate::sweep::summary::Quantiles;
use crate::sweep::{RunStatus, SweepRow};
use crate::tune::spec::{Objective, Statistic};

/// One figure of a score.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// The metric's name.
    pub metric: String,
    /// `mean`, `p50`, `p95` or `max`.
    pub statistic: String,
    /// Its value over the `ok` samples (None: no `ok` sample).
    pub value: Option<f64>,
    /// A constraint's bound (None for a minimised term).
    pub max: Option<f64>,
}

/// A candidate's score.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// `J`, the value minimised.
    pub objective: f64,
    /// Share of samples with status `ok`.
    pub ok_share: f64,
    /// Every sample `ok` and every constraint met.
    pub feasible: bool,
    /// The minimised terms' figures, then the constraints'.
    pub figures: Vec<Figure>,
    /// How many samples ended with each status.
    pub statuses: BTreeMap<String, u64>,
}

/// A statistic of `values` (None if empty).
fn statistic(statistic: Statistic, values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    match statistic {
        Statistic::Mean => Some(values.iter().sum::<f64>() / values.len() as f64),
        Statistic::P50 => Quantiles::of(values).p50,
        Statistic::P95 => Quantiles::of(values).p95,
        Statistic::Max => Quantiles::of(values).max,
    }
}

impl Objective {
    /// The score of one candidate's rows (one per sample).
    pub fn score(&self, rows: &[SweepRow]) -> Score {
        let ok: Vec<&SweepRow> = rows.iter().filter(|r| r.status == RunStatus::Ok).collect();
        let ok_share = ok.len() as f64 / rows.len().max(1) as f64;
        let of = |metric: MetricId, stat: Statistic| {
            let values = ok
                .iter()
                .filter_map(|r| r.metrics.as_ref()?.get(metric))
                .collect();
            statistic(stat, values)
        };
        let p = self.failure_penalty;
        let mut objective = p * (1.0 - ok_share);
        let mut figures = Vec::new();
        for t in &self.terms {
            let value = of(t.metric, t.statistic);
            objective += value.map_or(p, |v| t.weight * v / t.unit);
            figures.push(Figure {
                metric: t.metric.column().name.to_string(),
                statistic: t.statistic.name().to_string(),
                value,
                max: None,
            });
        }
        let mut met = true;
        for c in &self.constraints {
            let value = of(c.metric, c.statistic);
            let excess = value.map_or(1.0, |v| (v / c.max - 1.0).max(0.0));
            met &= value.is_some_and(|v| v <= c.max);
            objective += p * excess;
            figures.push(Figure {
                metric: c.metric.column().name.to_string(),
                statistic: c.statistic.name().to_string(),
                value,
                max: Some(c.max),
            });
        }
        let mut statuses = BTreeMap::new();
        for r in rows {
            *statuses.entry(r.status.name().to_string()).or_insert(0) += 1;
        }
        Score {
            objective,
            ok_share,
            feasible: met && ok.len() == rows.len(),
            figures,
            statuses,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::ControllerId;
    use crate::sweep::RowMetrics;
    use crate::tune::spec::{Constraint, Term};

    fn row(status: RunStatus, tv: f64, sat: f64) -> SweepRow {
        let mut metrics = RowMetrics::default();
        metrics.set(MetricId::ChatteringTvRate, Some(tv));
        metrics.set(MetricId::SsSatFraction, Some(sat));
        SweepRow {
            sample: 0,
            controller: ControllerId::Stsmc,
            status,
            reason: None,
            parameters: BTreeMap::new(),
            metrics: Some(metrics),
        }
    }

    fn objective() -> Objective {
        Objective {
            failure_penalty: 10.0,
            terms: vec![Term {
                metric: MetricId::ChatteringTvRate,
                statistic: Statistic::Mean,
                unit: 100.0,
                weight: 2.0,
            }],
            constraints: vec![Constraint {
                metric: MetricId::SsSatFraction,
                statistic: Statistic::Max,
                max: 0.1,
            }],
        }
    }

    #[test]
    fn the_objective_adds_failures_terms_and_constraint_excess() {
        let rows = [
            row(RunStatus::Ok, 100.0, 0.0),
            row(RunStatus::Ok, 300.0, 0.2),
            row(RunStatus::FunnelViolated, 1e9, 1.0),
            row(RunStatus::Ok, 200.0, 0.05),
        ];
        let s = objective().score(&rows);
        // P (1 - 3/4) + 2 * 200/100 + P (0.2/0.1 - 1)
        assert!(
            (s.objective - (2.5 + 4.0 + 10.0)).abs() < 1e-12,
            "{}",
            s.objective
        );
        assert_eq!(s.ok_share, 0.75);
        assert!(!s.feasible);
        assert_eq!(s.statuses["funnel-violated"], 1);
        assert_eq!(s.figures[0].value, Some(200.0));
        assert_eq!(s.figures[1].max, Some(0.1));
    }

    #[test]
    fn a_candidate_with_every_sample_ok_and_its_constraints_met_is_feasible() {
        let rows = [
            row(RunStatus::Ok, 100.0, 0.0),
            row(RunStatus::Ok, 300.0, 0.1),
        ];
        let s = objective().score(&rows);
        assert!(s.feasible);
        assert!((s.objective - 4.0).abs() < 1e-12);
        let none_ok = objective().score(&[row(RunStatus::Diverged, 0.0, 0.0)]);
        // Every sample failed: P, plus P for the term and P for the constraint.
        assert_eq!(none_ok.objective, 30.0);
        assert!(!none_ok.feasible);
    }
}
