//! Drawing sample `i` and running it: the result depends only on
//! `(sweep seed, i)`, never on the thread, the shard or the order of runs.
//!
//! Sample `i` draws from stream `i` of a ChaCha8 generator seeded with the
//! sweep seed: first a 63-bit seed for the scenario's sensor noise (used when
//! the scenario has a `[sensor]` table), then one number per parameter in the
//! file's order (a uniform `u` in `[0, 1)` for the uniform families, a
//! standard normal `z` for the normal one).

use std::collections::BTreeMap;

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::simulation::controllers::ControllerId;
use crate::simulation::metric_columns::RunScore;
use crate::simulation::runner::{RunError, RunSettings, run_scenario_with};
use crate::simulation::scenario::Scenario;
use crate::simulation::scenario::key_path::set_number;
use crate::studies::feasibility::reference_torque_margin;
use crate::studies::sweep::row::{RowMetrics, RunStatus, SweepRow};
use crate::studies::sweep::spec::{Distribution, Sweep, build_scenario};
use crate::studies::verdict::judge_once;
use mecanum_control::ControlError;

/// The drawn values of one sample.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleDraw {
    /// Sample index.
    pub index: u64,
    /// Seed of the sensor noise.
    pub noise_seed: u64,
    /// One value per parameter, in the sweep's order.
    pub values: Vec<f64>,
}

/// Draws sample `index`.
pub fn draw(sweep: &Sweep, index: u64) -> SampleDraw {
    let mut rng = ChaCha8Rng::seed_from_u64(sweep.seed);
    rng.set_stream(index);
    let noise_seed = rng.next_u64() >> 1;
    let values = sweep
        .parameters
        .iter()
        .map(|p| match p.distribution {
            Distribution::Normal { .. } => p.distribution.value(0.0, rng.sample(StandardNormal)),
            _ => p.distribution.value(rng.random::<f64>(), 0.0),
        })
        .collect();
    SampleDraw {
        index,
        noise_seed,
        values,
    }
}

/// The scenario of a draw, or why it is not a valid scenario.
pub fn realize(sweep: &Sweep, draw: &SampleDraw) -> Result<Scenario, String> {
    let mut table = sweep.base.clone();
    for (p, v) in sweep.parameters.iter().zip(&draw.values) {
        set_number(&p.path, &mut table, *v)?;
    }
    if let Some(toml::Value::Table(sensor)) = table.get_mut("sensor") {
        sensor.insert("seed".into(), toml::Value::Integer(draw.noise_seed as i64));
    }
    build_scenario(&table)
}

/// Runs one controller on one sample and records the outcome, whatever it is.
pub fn run_sample(sweep: &Sweep, draw: &SampleDraw, kind: ControllerId) -> SweepRow {
    let parameters: BTreeMap<String, f64> = sweep
        .parameters
        .iter()
        .zip(&draw.values)
        .map(|(p, v)| (p.key.clone(), *v))
        .collect();
    let row = |status, reason: Option<String>, metrics: Option<RowMetrics>| SweepRow {
        sample: draw.index,
        controller: kind,
        status,
        reason,
        parameters: parameters.clone(),
        metrics,
        feasibility: None,
    };
    let scenario = match realize(sweep, draw) {
        Ok(s) => s,
        Err(message) => return row(RunStatus::Invalid, Some(message), None),
    };
    let settings = RunSettings {
        // Sweeps keep metrics only: no trace in memory, whatever the horizon.
        memory_rows: 0,
        ..RunSettings::from_scenario(&scenario)
    };
    if let Err(message) = settings.check_step_count(sweep.max_steps) {
        return row(RunStatus::Invalid, Some(message), None);
    }
    let reference_margin = Some(reference_torque_margin(
        &scenario,
        settings.steady_state_from.min(settings.t_end),
        settings.t_end,
    ));
    let figures = |metrics: &crate::simulation::metrics::Metrics, stopped_at| {
        RowMetrics::of(&RunScore {
            metrics,
            stopped_at,
            eta_inf: settings.scoring_funnel.eta_inf,
            reference_torque_margin: reference_margin,
        })
    };
    let verdict = judge_once(&scenario, settings.steady_state_from).verdict;
    let ran = match run_scenario_with(&scenario, kind, &settings) {
        Ok(r) => {
            let metrics = figures(&r.metrics, None);
            let (status, reason) = RunStatus::of_finished(&metrics);
            row(status, reason, Some(metrics))
        }
        Err(f) => row(
            stopped_status(&f.error),
            Some(f.error.to_string()),
            Some(figures(&f.partial.metrics, f.partial.stopped_at)),
        ),
    };
    SweepRow {
        feasibility: Some(verdict),
        ..ran
    }
}

/// How a run that stopped early ended (when: its partial response's
/// `stopped_at`).
fn stopped_status(error: &RunError) -> RunStatus {
    match error {
        RunError::Control {
            source: ControlError::FunnelViolated { .. },
            ..
        } => RunStatus::FunnelViolated,
        // An unstable MuJoCo step is the plant's divergence.
        RunError::Control { .. } | RunError::Diverged { .. } | RunError::Plant { .. } => {
            RunStatus::Diverged
        }
        // Sweeps keep no trace, so nothing is written during a run.
        RunError::Output { .. } | RunError::Cancelled { .. } => RunStatus::Diverged,
    }
}
