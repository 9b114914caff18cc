//! A candidate's objective over its samples' rows.
//!
//! With `P` the failure penalty, `n_f` the number of samples whose status
//! is not `ok` (ran to the end inside the prescribed funnel), `S_k` the
//! statistic of figure `k` over the `ok` samples and `c` the constraints,
//! each term is capped at `P`,
//!
//! ```text
//! t_k = min(w_k S_k / u_k, P)        c_j = min(P max(0, S_j / max_j - 1), P)
//! J_finished = sum_k t_k + sum_j c_j             <= B = P (K + C)
//! J = (B + P) n_f + J_finished
//! ```
//!
//! so a failed sample always costs more than all the finished samples'
//! figures can (`B + P > B >= J_finished`): of two candidates, the one
//! with fewer failed samples has the lower objective, and the figures
//! decide between candidates with as many. `J` is finite whatever the
//! figures (a statistic that is not a number, or has no `ok` sample to
//! take it over, counts as `P`). A candidate is feasible when every sample
//! is `ok` and every constraint holds.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::simulation::metric_columns::MetricId;
use crate::studies::sweep::summary::Quantiles;
use crate::studies::sweep::{RunStatus, SweepRow};
use crate::studies::tune::spec::{Objective, Statistic};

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
    /// The same over the samples whose draw is feasible
    /// ([`crate::studies::verdict`]), where the drives and the grip allow
    /// success: the controller's share apart from the physics. None
    /// without a feasible draw (and in journals written before verdicts).
    #[serde(default)]
    pub ok_share_of_feasible: Option<f64>,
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
    /// `B = P (K + C)`: the most the finished samples' figures add up to.
    pub fn finished_bound(&self) -> f64 {
        self.failure_penalty * (self.terms.len() + self.constraints.len()) as f64
    }

    /// `B + P`: what each failed sample adds, more than the figures can.
    pub fn failed_sample_cost(&self) -> f64 {
        self.finished_bound() + self.failure_penalty
    }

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
        // A term or excess past P, or not a number, counts as P.
        let capped = |v: f64| if v.is_nan() { p } else { v.min(p) };
        let mut objective = 0.0;
        let mut figures = Vec::new();
        for t in &self.terms {
            let value = of(t.metric, t.statistic);
            objective += match value {
                // A weight of zero leaves the figure out, even an infinite one.
                _ if t.weight == 0.0 => 0.0,
                Some(v) => capped(t.weight * v / t.unit),
                None => p,
            };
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
            objective += capped(p * excess);
            figures.push(Figure {
                metric: c.metric.column().name.to_string(),
                statistic: c.statistic.name().to_string(),
                value,
                max: Some(c.max),
            });
        }
        objective += self.failed_sample_cost() * (rows.len() - ok.len()) as f64;
        let mut statuses = BTreeMap::new();
        for r in rows {
            *statuses.entry(r.status.name().to_string()).or_insert(0) += 1;
        }
        let feasible_draws = rows.iter().filter(|r| r.feasible()).count();
        let ok_share_of_feasible = (feasible_draws > 0)
            .then(|| ok.iter().filter(|r| r.feasible()).count() as f64 / feasible_draws as f64);
        Score {
            objective,
            ok_share,
            ok_share_of_feasible,
            feasible: met && ok.len() == rows.len(),
            figures,
            statuses,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::controllers::ControllerId;
    use crate::studies::sweep::RowMetrics;
    use crate::studies::tune::spec::{Constraint, MAX_FAILURE_PENALTY, Term};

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
            feasibility: None,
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
        // One failed sample, B + P = 3 P, then 2 * 200/100 + min(P (0.2/0.1 - 1), P)
        assert!(
            (s.objective - (30.0 + 4.0 + 10.0)).abs() < 1e-12,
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
        // The one sample failed: B + P = 3 P, P for the term and P for the constraint.
        assert_eq!(none_ok.objective, 50.0);
        assert!(!none_ok.feasible);
    }

    #[test]
    fn a_failed_sample_costs_more_than_any_finished_candidate_and_scores_stay_finite() {
        let mut o = objective();
        o.failure_penalty = MAX_FAILURE_PENALTY;
        o.terms[0].unit = 1e-300;
        o.terms[0].weight = 1e300;
        let worst_finished = o.score(&[row(RunStatus::Ok, f64::MAX, f64::INFINITY)]);
        let one_failed = o.score(&[
            row(RunStatus::Ok, 0.0, 0.0),
            row(RunStatus::Ok, 0.0, 0.0),
            row(RunStatus::Ok, 0.0, 0.0),
            row(RunStatus::Diverged, 0.0, 0.0),
        ]);
        assert!(worst_finished.objective.is_finite(), "{worst_finished:?}");
        assert!(one_failed.objective.is_finite(), "{one_failed:?}");
        assert!(worst_finished.objective <= o.finished_bound());
        assert!(one_failed.objective > worst_finished.objective);
        // One failed sample more costs more than any difference in the figures.
        let two_failed_best_figures = o.score(&[
            row(RunStatus::Ok, 0.0, 0.0),
            row(RunStatus::Ok, 0.0, 0.0),
            row(RunStatus::Diverged, 0.0, 0.0),
            row(RunStatus::Diverged, 0.0, 0.0),
        ]);
        let one_failed_worst_figures = o.score(&[
            row(RunStatus::Ok, f64::MAX, 1e9),
            row(RunStatus::Ok, f64::MAX, 1e9),
            row(RunStatus::Ok, f64::MAX, 1e9),
            row(RunStatus::Diverged, 0.0, 0.0),
        ]);
        assert!(two_failed_best_figures.objective > one_failed_worst_figures.objective);
        // NaN figures count as P; a weight of zero leaves an infinite figure out.
        let mut o = objective();
        let nan = o.score(&[row(RunStatus::Ok, f64::NAN, 0.0)]);
        assert_eq!(nan.objective, 10.0);
        o.terms[0].weight = 0.0;
        assert_eq!(
            o.score(&[row(RunStatus::Ok, f64::INFINITY, 0.0)]).objective,
            0.0
        );
    }
}
