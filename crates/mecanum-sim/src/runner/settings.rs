//! Step, horizon, recording and mode of one run.

use mecanum_control::PrescribedPerformance;
use mecanum_control::integrate::step_time;

use crate::actuator::Actuator;
use crate::scenario::{Scenario, is_multiple};
use crate::sensor::SensorSettings;

/// Step, horizon and recording of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Step, s.
    pub dt: f64,
    /// Horizon, s.
    pub t_end: f64,
    /// Interval between trace rows, s.
    pub record_interval: f64,
    /// Start of the steady-state window, s.
    pub steady_state_from: f64,
    /// `settle_time` threshold.
    pub settle_threshold: f64,
    /// Window recorded at every step.
    pub detail_window: Option<[f64; 2]>,
    /// Torque limit, saturation mode and lag of the wheel drives.
    pub actuator: Actuator,
    /// The funnel every controller is scored against.
    pub scoring_funnel: PrescribedPerformance,
    /// Sampled-data mode: controller period and sensor; `None` = continuous.
    pub sampling: Option<Sampling>,
}

/// The sampled-data mode of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// Controller sample period `Ts`, s (a whole multiple of `dt`).
    pub period: f64,
    /// What the controller measures.
    pub sensor: SensorSettings,
}

impl Sampling {
    /// Plant substeps per controller sample, `round(Ts / dt)`.
    pub fn substeps(&self, dt: f64) -> u64 {
        ((self.period / dt).round() as u64).max(1)
    }
}

impl RunSettings {
    /// The settings a scenario file gives.
    pub fn from_scenario(s: &Scenario) -> Self {
        RunSettings {
            dt: s.simulation.dt,
            t_end: s.simulation.t_end,
            record_interval: s.simulation.record_interval,
            steady_state_from: s.simulation.steady_state_from,
            settle_threshold: s.simulation.settle_threshold,
            detail_window: s.simulation.detail_window,
            actuator: s.actuator,
            scoring_funnel: s.scoring_funnel(),
            sampling: s.sampling.map(|sampling| Sampling {
                period: sampling.period(),
                sensor: s.sensor.unwrap_or_default(),
            }),
        }
    }

    /// Checks that the step fits: `dt <= t_end`, the horizon a whole number
    /// of steps and, in sampled mode, the sample period a whole number of
    /// steps and the horizon a whole number of periods. Returns what is wrong.
    pub fn check_steps(&self) -> Result<(), String> {
        if self.dt > self.t_end {
            return Err(format!(
                "step {} s is larger than the horizon {} s",
                self.dt, self.t_end
            ));
        }
        if !is_multiple(self.t_end, self.dt) {
            return Err(format!(
                "the horizon {} s is not a whole number of steps of {} s",
                self.t_end, self.dt
            ));
        }
        if let Some(sampling) = &self.sampling {
            if !is_multiple(sampling.period, self.dt) {
                return Err(format!(
                    "the controller sample period {} s is not a whole multiple of the step {} s",
                    sampling.period, self.dt
                ));
            }
            if !is_multiple(self.t_end, sampling.period) {
                return Err(format!(
                    "the horizon {} s is not a whole number of controller sample periods ({} s)",
                    self.t_end, sampling.period
                ));
            }
        }
        Ok(())
    }

    /// Number of steps, `round(t_end / dt)`.
    pub fn steps(&self) -> u64 {
        (self.t_end / self.dt).round() as u64
    }

    /// The time of step `k`, `t_k = k dt` (computed, never accumulated).
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        step_time(0.0, self.dt, k)
    }
}
