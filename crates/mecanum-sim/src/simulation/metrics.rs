//! Metrics computed from every integration step `t_k = k dt` (not from the
//! decimated trace), accumulated in one pass with bounded memory.

use serde::{Deserialize, Serialize};

use crate::simulation::grip::{AT_THE_LIMIT, WheelGrip};
use crate::simulation::step::StepSample;

/// Metrics of one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AxisMetrics {
    /// RMS error over the whole run.
    pub rmse: f64,
    /// RMS error over `t >= steady_state_from`.
    pub ss_rmse: f64,
    /// Largest `|e|` over `t >= steady_state_from`.
    pub ss_max_abs: f64,
    /// First time after which `|e| < threshold` for the rest of the run (None if never).
    pub settle_time: Option<f64>,
    /// `min_t (eta(t) - |e(t)|)` with the FXAFC-G funnel (negative = violated).
    pub bound_margin: f64,
    /// `max_t |e| / eta`.
    pub max_abs_z: f64,
    /// How far and how long the controller widened its funnel (FXAFC-GS).
    pub widening: WideningMetrics,
}

/// How a controller that can widen its funnel (FXAFC-GS) used that, on one
/// axis: its enforced funnel `rho(t)` against its prescribed `eta(t)`. A
/// controller that cannot widen has ratio 1, time 0 and no return.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WideningMetrics {
    /// `max_t rho / eta` (1 = never widened).
    pub max_ratio: f64,
    /// Time with `rho > eta`, s.
    pub time_widened: f64,
    /// The time the funnel last came back to the prescribed one (None if it
    /// never widened, or had not come back by the end).
    pub returned_at: Option<f64>,
    /// True if the funnel was still widened at the end of the run.
    pub widened_at_end: bool,
}

impl Default for WideningMetrics {
    fn default() -> Self {
        WideningMetrics {
            max_ratio: 1.0,
            time_widened: 0.0,
            returned_at: None,
            widened_at_end: false,
        }
    }
}

/// Metrics over the three axes together.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OverallMetrics {
    /// `sqrt(mean(e1^2 + e2^2 + e3^2))`.
    pub rmse: f64,
    /// The same over `t >= steady_state_from`.
    pub ss_rmse: f64,
    /// Settle time of all three axes together.
    pub settle_time: Option<f64>,
    /// True if `|e_i| < eta_i` held at every step on every axis, with the
    /// scoring (prescribed) funnel: false for a run that left it, and for
    /// one that finished only because its own funnel widened.
    pub prescribed_funnel_kept: bool,
    /// The start of the steady-state window, s: the `steady_state_from`
    /// the steady-state figures were measured from.
    #[serde(default)]
    pub steady_state_from: f64,
    /// True if the steady-state window opened before the run settled
    /// (`settle_time > steady_state_from`, or it never settled): the
    /// steady-state figures then measure the transient, and tables mark
    /// them ([`OverallMetrics::steady_state_warning`]).
    #[serde(default)]
    pub steady_state_in_transient: bool,
}

impl OverallMetrics {
    /// Why the steady-state figures measure the transient, when they do
    /// (`steady_state_in_transient`): a warning for the CLI, Python and
    /// the tables' footnote. `None` for a run that settled first.
    pub fn steady_state_warning(&self) -> Option<String> {
        if !self.steady_state_in_transient {
            return None;
        }
        let settled = match self.settle_time {
            Some(t) => format!(", before the run settled at {t:.2} s,"),
            None => ", and the run never settled,".into(),
        };
        Some(format!(
            "the steady-state window opens at {:.2} s{settled} so the steady-state figures (ss_rmse and the others marked *) measure the transient; lengthen simulation.t_end or set simulation.steady_state_from past the settle time",
            self.steady_state_from
        ))
    }
}

/// Torque metrics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TorqueMetrics {
    /// Largest applied `|tau_i|`, N m.
    pub max_abs_tau: f64,
    /// Largest commanded `|tau_i|` before saturation, N m.
    pub max_abs_tau_cmd: f64,
    /// Share of steps with any wheel saturated.
    pub sat_fraction: f64,
    /// The same share over the steady-state window `t_k >= steady_state_from`
    /// (0 in a run that never reached it).
    #[serde(default)]
    pub ss_sat_fraction: f64,
    /// `sum_wheels sum_{t_k >= t_ss} |tau(t_{k+1}) - tau(t_k)|` / window length, N m/s.
    pub chattering_tv_rate: f64,
    /// `sum_wheels sum_k tau^2 dt`, N^2 m^2 s.
    pub energy: f64,
}

/// Grip: how much of the floor's friction the wheels used
/// ([`crate::simulation::grip`]). On the plants given by equations the
/// ratios are what the motion asks of the floor; on MuJoCo they are
/// measured from the contacts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GripMetrics {
    /// `max_t max_i |F_i| / (mu N_i)`: above 1, more than the floor gives.
    pub peak_traction_ratio: f64,
    /// Share of steps with a wheel at or above the floor's limit
    /// ([`crate::simulation::grip::AT_THE_LIMIT`]).
    pub grip_limited_fraction: f64,
    /// The fastest a wheel's contact slid on the floor, m/s (MuJoCo only).
    pub peak_slip_speed: Option<f64>,
}

/// All metrics of one run: one entry of `metrics.json` (with the run's labels
/// of [`crate::studies::claims::RunRecord`]), serialised by serde alone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Per axis `x, y, theta`; in JSON a table `{"x": ..., "y": ..., "theta": ...}`.
    #[serde(with = "per_axis")]
    pub axes: [AxisMetrics; 3],
    /// Over all axes.
    pub overall: OverallMetrics,
    /// Torques.
    pub torque: TorqueMetrics,
    /// Grip (absent from a `metrics.json` written before it was measured).
    #[serde(default)]
    pub grip: GripMetrics,
    /// Steps integrated (not in `metrics.json`, whose keys predate it; the
    /// sweep rows carry it).
    #[serde(skip)]
    pub steps: u64,
    /// Wall time of the run, s.
    pub wall_time_s: f64,
    /// Steps per second of wall time.
    pub steps_per_s: f64,
}

/// `[T; 3]` as `{"x": .., "y": .., "theta": ..}`.
mod per_axis {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct PerAxis<T> {
        x: T,
        y: T,
        theta: T,
    }

    pub fn serialize<T: Serialize + Copy, S: Serializer>(
        axes: &[T; 3],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        PerAxis {
            x: axes[0],
            y: axes[1],
            theta: axes[2],
        }
        .serialize(s)
    }

    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<[T; 3], D::Error> {
        let PerAxis { x, y, theta } = PerAxis::deserialize(d)?;
        Ok([x, y, theta])
    }
}

/// One-pass accumulator of [`Metrics`].
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    torque_limit: f64,
    steady_state_from: f64,
    threshold: f64,
    dt: f64,
    samples: u64,
    ss_samples: u64,
    sum_sq: [f64; 3],
    ss_sum_sq: [f64; 3],
    ss_max: [f64; 3],
    violated: [bool; 3],
    first_time: Option<f64>,
    next_after_violation: [Option<f64>; 3],
    pending: [bool; 3],
    bound_margin: [f64; 3],
    max_z: [f64; 3],
    max_tau: f64,
    max_tau_cmd: f64,
    saturated: u64,
    ss_saturated: u64,
    tv: f64,
    previous_torque: Option<[f64; 4]>,
    energy: f64,
    last_t: f64,
    widening: [WideningMetrics; 3],
    peak_traction: f64,
    grip_limited: u64,
    peak_slip: Option<f64>,
}

impl MetricsAccumulator {
    /// A fresh accumulator for steps of `dt`: the steady state from
    /// `steady_state_from`, the settle `threshold` (m or rad), and the wheel
    /// `torque_limit` (N m) above which a commanded torque counts as saturated.
    pub fn new(dt: f64, steady_state_from: f64, threshold: f64, torque_limit: f64) -> Self {
        MetricsAccumulator {
            torque_limit,
            steady_state_from,
            threshold,
            dt,
            samples: 0,
            ss_samples: 0,
            sum_sq: [0.0; 3],
            ss_sum_sq: [0.0; 3],
            ss_max: [0.0; 3],
            violated: [false; 3],
            first_time: None,
            next_after_violation: [None; 3],
            pending: [false; 3],
            bound_margin: [f64::INFINITY; 3],
            max_z: [0.0; 3],
            max_tau: 0.0,
            max_tau_cmd: 0.0,
            saturated: 0,
            ss_saturated: 0,
            tv: 0.0,
            previous_torque: None,
            energy: 0.0,
            last_t: 0.0,
            widening: [WideningMetrics::default(); 3],
            peak_traction: 0.0,
            grip_limited: 0,
            peak_slip: None,
        }
    }

    /// Adds one plant step: its error against the scoring funnel, its
    /// torques, and the widening of the controller's own funnel, if any.
    pub fn push(&mut self, step: &StepSample<'_>) {
        self.push_tracking(
            step.t,
            &step.error,
            &step.bound,
            &step.torque,
            &step.torque_command,
        );
        if let Some(f) = step.funnel {
            self.push_widening(step.t, &f.prescribed.into(), &f.actual.into());
        }
        self.push_grip(&step.grip);
    }

    /// The wheels' grip at a step.
    fn push_grip(&mut self, grip: &WheelGrip) {
        let peak = grip.peak_traction_ratio();
        self.peak_traction = self.peak_traction.max(peak);
        if peak >= AT_THE_LIMIT {
            self.grip_limited += 1;
        }
        if let Some(slip) = grip.slip_speed {
            let fastest = slip.iter().copied().fold(0.0, f64::max);
            self.peak_slip = Some(self.peak_slip.map_or(fastest, |s| s.max(fastest)));
        }
    }

    /// The widening at `t` of a controller that can widen its funnel: its
    /// prescribed funnel and the one it enforced, per axis.
    fn push_widening(&mut self, t: f64, prescribed: &[f64; 3], actual: &[f64; 3]) {
        for i in 0..3 {
            let w = &mut self.widening[i];
            w.max_ratio = w.max_ratio.max(actual[i] / prescribed[i]);
            if actual[i] > prescribed[i] {
                w.time_widened += self.dt;
                w.widened_at_end = true;
                w.returned_at = None;
            } else if w.widened_at_end {
                w.widened_at_end = false;
                w.returned_at = Some(t);
            }
        }
    }

    /// The error and torque figures of the step at `t`.
    fn push_tracking(
        &mut self,
        t: f64,
        error: &[f64; 3],
        bound: &[f64; 3],
        torque: &[f64; 4],
        torque_command: &[f64; 4],
    ) {
        self.first_time.get_or_insert(t);
        let in_ss = t >= self.steady_state_from;
        self.samples += 1;
        if in_ss {
            self.ss_samples += 1;
        }
        for i in 0..3 {
            let e = error[i];
            self.sum_sq[i] += e * e;
            if in_ss {
                self.ss_sum_sq[i] += e * e;
                self.ss_max[i] = self.ss_max[i].max(e.abs());
            }
            if self.pending[i] {
                self.next_after_violation[i] = Some(t);
                self.pending[i] = false;
            }
            if !(e.abs() < self.threshold) {
                self.violated[i] = true;
                self.next_after_violation[i] = None;
                self.pending[i] = true;
            }
            self.bound_margin[i] = self.bound_margin[i].min(bound[i] - e.abs());
            self.max_z[i] = self.max_z[i].max(e.abs() / bound[i]);
        }
        let mut any_saturated = false;
        for w in 0..4 {
            self.max_tau = self.max_tau.max(torque[w].abs());
            self.max_tau_cmd = self.max_tau_cmd.max(torque_command[w].abs());
            any_saturated |= torque_command[w].abs() > self.torque_limit;
        }
        if any_saturated {
            self.saturated += 1;
            if in_ss {
                self.ss_saturated += 1;
            }
        }
        if let Some(prev) = self.previous_torque {
            if self.last_t >= self.steady_state_from {
                for w in 0..4 {
                    self.tv += (torque[w] - prev[w]).abs();
                }
            }
            // Rectangle rule: the torque at t_k held over [t_k, t_k+1).
            for w in 0..4 {
                self.energy += prev[w] * prev[w] * self.dt;
            }
        }
        self.previous_torque = Some(*torque);
        self.last_t = t;
    }

    /// The metrics; `wall_time_s` measured by the caller.
    pub fn finish(&self, wall_time_s: f64) -> Metrics {
        let n = self.samples.max(1) as f64;
        let nss = self.ss_samples.max(1) as f64;
        let start = self.first_time.unwrap_or(0.0);
        let settle = |i: usize| -> Option<f64> {
            if self.violated[i] {
                self.next_after_violation[i]
            } else {
                Some(start)
            }
        };
        let axes = std::array::from_fn(|i| AxisMetrics {
            rmse: (self.sum_sq[i] / n).sqrt(),
            ss_rmse: (self.ss_sum_sq[i] / nss).sqrt(),
            ss_max_abs: self.ss_max[i],
            settle_time: settle(i),
            bound_margin: self.bound_margin[i],
            max_abs_z: self.max_z[i],
            widening: self.widening[i],
        });
        let overall_settle = (0..3)
            .map(settle)
            .try_fold(start, |acc, s| s.map(|s| acc.max(s)));
        let window = (self.last_t - self.steady_state_from).max(self.dt);
        let steps = self.samples.saturating_sub(1);
        Metrics {
            axes,
            overall: OverallMetrics {
                rmse: (self.sum_sq.iter().sum::<f64>() / n).sqrt(),
                ss_rmse: (self.ss_sum_sq.iter().sum::<f64>() / nss).sqrt(),
                settle_time: overall_settle,
                prescribed_funnel_kept: self.bound_margin.iter().all(|m| *m > 0.0),
                steady_state_from: self.steady_state_from,
                steady_state_in_transient: self.samples > 0
                    && overall_settle.is_none_or(|settle| settle > self.steady_state_from),
            },
            torque: TorqueMetrics {
                max_abs_tau: self.max_tau,
                max_abs_tau_cmd: self.max_tau_cmd,
                sat_fraction: self.saturated as f64 / n,
                ss_sat_fraction: if self.ss_samples > 0 {
                    self.ss_saturated as f64 / self.ss_samples as f64
                } else {
                    0.0
                },
                chattering_tv_rate: self.tv / window,
                energy: self.energy,
            },
            grip: GripMetrics {
                peak_traction_ratio: self.peak_traction,
                grip_limited_fraction: self.grip_limited as f64 / n,
                peak_slip_speed: self.peak_slip,
            },
            steps,
            wall_time_s,
            steps_per_s: if wall_time_s > 0.0 {
                steps as f64 / wall_time_s
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_signal() {
        // e = 1 until t = 2, then 0.01; torque alternates +-1 after t >= 3.
        let dt = 0.5;
        let mut acc = MetricsAccumulator::new(dt, 3.0, 0.05, 1.5);
        for k in 0..=10 {
            let t = k as f64 * dt;
            let e = if t < 2.0 { 1.0 } else { 0.01 };
            let tau = if k % 2 == 0 { 1.0 } else { -1.0 };
            acc.push_tracking(
                t,
                &[e, 0.0, -e],
                &[2.0; 3],
                &[tau, 0.0, 0.0, 0.0],
                &[2.0 * tau, 0.0, 0.0, 0.0],
            );
        }
        let m = acc.finish(1.0);
        assert_eq!(m.axes[0].settle_time, Some(2.0));
        assert_eq!(m.axes[1].settle_time, Some(0.0));
        assert_eq!(m.overall.settle_time, Some(2.0));
        assert!((m.axes[0].ss_max_abs - 0.01).abs() < 1e-15);
        assert!((m.axes[0].rmse - ((4.0 + 7.0 * 1e-4) / 11.0f64).sqrt()).abs() < 1e-12);
        assert!((m.axes[0].bound_margin - 1.0).abs() < 1e-15);
        assert!((m.axes[0].max_abs_z - 0.5).abs() < 1e-15);
        // Steps from t = 3.0 .. 4.5 onwards each change by 2: 4 changes over a 2 s window.
        assert!((m.torque.chattering_tv_rate - 8.0 / 2.0).abs() < 1e-12);
        assert_eq!(m.torque.sat_fraction, 1.0);
        assert_eq!(m.torque.ss_sat_fraction, 1.0);
        assert!((m.torque.energy - 10.0 * dt).abs() < 1e-12);
        assert_eq!(m.steps, 10);
        // Settled at 2 s, steady state from 3 s: a real steady state.
        assert_eq!(m.overall.steady_state_from, 3.0);
        assert!(!m.overall.steady_state_in_transient);
        assert_eq!(m.overall.steady_state_warning(), None);
    }

    #[test]
    fn a_steady_state_window_that_opens_before_settling_is_flagged() {
        // e = 1 until t = 2: the window from 1 s opens in the transient.
        let mut acc = MetricsAccumulator::new(0.5, 1.0, 0.05, 12.0);
        for k in 0..=10 {
            let t = k as f64 * 0.5;
            let e = if t < 2.0 { 1.0 } else { 0.01 };
            acc.push_tracking(t, &[e, 0.0, 0.0], &[2.0; 3], &[0.0; 4], &[0.0; 4]);
        }
        let m = acc.finish(1.0);
        assert!(m.overall.steady_state_in_transient);
        let warning = m.overall.steady_state_warning().unwrap();
        assert!(
            warning.contains("opens at 1.00 s, before the run settled at 2.00 s, so"),
            "{warning}"
        );
    }

    #[test]
    fn widening_is_measured_against_the_prescribed_funnel() {
        let mut acc = MetricsAccumulator::new(0.5, 0.0, 0.05, 12.0);
        let actual = |k: usize| if (2..5).contains(&k) { 3.0 } else { 2.0 };
        for k in 0..8 {
            let t = k as f64 * 0.5;
            acc.push_tracking(t, &[2.5, 0.0, 0.0], &[2.0; 3], &[0.0; 4], &[0.0; 4]);
            acc.push_widening(t, &[2.0; 3], &[actual(k), 2.0, 2.0]);
        }
        let m = acc.finish(1.0);
        let w = m.axes[0].widening;
        assert_eq!(w.max_ratio, 1.5);
        assert_eq!(w.time_widened, 1.5);
        assert_eq!(w.returned_at, Some(2.5));
        assert!(!w.widened_at_end);
        assert_eq!(m.axes[1].widening, WideningMetrics::default());
        // |e| = 2.5 > eta = 2 on x: the prescribed funnel was not kept.
        assert!(!m.overall.prescribed_funnel_kept);
    }

    #[test]
    fn grip_counts_the_steps_at_the_floors_limit() {
        let mut acc = MetricsAccumulator::new(1.0, 0.0, 0.05, 12.0);
        let ratios = [0.2, 1.3, 0.995, 0.5];
        for (k, ratio) in ratios.iter().enumerate() {
            acc.push_grip(&WheelGrip {
                traction_ratio: [0.1, *ratio, 0.0, 0.0],
                slip_speed: None,
            });
            acc.push_tracking(k as f64, &[0.0; 3], &[1.0; 3], &[0.0; 4], &[0.0; 4]);
        }
        let m = acc.finish(1.0).grip;
        assert_eq!(m.peak_traction_ratio, 1.3);
        assert_eq!(m.grip_limited_fraction, 0.5);
        assert_eq!(m.peak_slip_speed, None);
        acc.push_grip(&WheelGrip {
            traction_ratio: [0.0; 4],
            slip_speed: Some([0.0, 0.02, 0.01, 0.0]),
        });
        assert_eq!(acc.finish(1.0).grip.peak_slip_speed, Some(0.02));
    }

    #[test]
    fn never_settles() {
        let mut acc = MetricsAccumulator::new(1.0, 0.0, 0.05, 12.0);
        for k in 0..5 {
            acc.push_tracking(k as f64, &[1.0, 0.0, 0.0], &[2.0; 3], &[0.0; 4], &[0.0; 4]);
        }
        assert_eq!(acc.finish(1.0).axes[0].settle_time, None);
        assert_eq!(acc.finish(1.0).overall.settle_time, None);
        assert!(acc.finish(1.0).overall.steady_state_in_transient);
        assert!(
            acc.finish(1.0)
                .overall
                .steady_state_warning()
                .unwrap()
                .contains("never settled")
        );
    }
}
