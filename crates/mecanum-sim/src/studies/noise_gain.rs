//! Where measurement noise goes: the small-signal gain from each
//! measurement channel to the wheel torques, per controller, and the term
//! of the control law that carries it.
//!
//! The operating point is the steady state on the reference: at
//! `t0 = simulation.steady_state_from` the robot is exactly on the
//! reference (`q = q_d`, `qdot = qdot_d`) and the controller is initialised
//! there ([`mecanum_control::Controller::initialize`]). For a channel `c` (the measured `x`,
//! `y`, `theta`, `xdot`, `ydot`, `thetadot`) and a step `h` in it:
//!
//! ```text
//! direct gain        G_c = max_w | tau_w(s, y + h u_c) - tau_w(s, y) | / h
//! after one sample   S_c = max_w | tau_w(s'_c, y') - tau_w(s', y') | / h
//! after k samples    the same with the states k samples on ([`impulse`])
//! ```
//!
//! where `tau = M J+ R^T taubar` is the input map (17), `s` the controller's
//! state, `s' = s + T f(s, y)` and `s'_c = s + T f(s, y + h u_c)` its state
//! one sample `T` later (forward Euler, as in sampled-data mode; `T` is the
//! `[sampling]` period, or `simulation.dt` without one) and `y'` the exact
//! measurement then. `G_c` is what a noise sample does at once; `S_c` what
//! it leaves behind in the controller's states (observer, command filter,
//! adaptation) one sample later.
//!
//! `h` is the scenario's noise sigma for the channel (`[sensor]`), or
//! [`DEFAULT_STEP`] without one: fractional powers with an infinite slope
//! at zero (the fixed-time observer's) make the gain depend on the step,
//! so it is taken at the noise level. Each term of the law
//! ([`ControlEvaluation::terms`]) gets its own direct gain, so the report
//! says which one carries the noise.

use mecanum_control::{Configurable, ControlEvaluation, Measurement, Reference};
use nalgebra::Vector3;

use crate::simulation::controllers::ControllerId;
use crate::simulation::controllers::WithController;
use crate::simulation::scenario::Scenario;

/// The step of a channel without sensor noise (m, rad, m/s or rad/s).
pub const DEFAULT_STEP: f64 = 1e-5;

/// A measurement channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// The measured pose on axis 0 (x), 1 (y) or 2 (theta).
    Pose(usize),
    /// The measured velocity on axis 0, 1 or 2.
    Velocity(usize),
}

impl Channel {
    /// The six channels: pose x, y, theta, then velocity x, y, theta.
    pub const ALL: [Channel; 6] = [
        Channel::Pose(0),
        Channel::Pose(1),
        Channel::Pose(2),
        Channel::Velocity(0),
        Channel::Velocity(1),
        Channel::Velocity(2),
    ];

    /// `x`, `y`, `theta`, `xdot`, `ydot`, `thetadot`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Pose(i) => ["x", "y", "theta"][i],
            Channel::Velocity(i) => ["xdot", "ydot", "thetadot"][i],
        }
    }

    /// The unit of the channel: `m`, `rad`, `m/s`, `rad/s`.
    pub fn unit(self) -> &'static str {
        match self {
            Channel::Pose(i) => ["m", "m", "rad"][i],
            Channel::Velocity(i) => ["m/s", "m/s", "rad/s"][i],
        }
    }

    /// The scenario's noise sigma for this channel, if it has one.
    fn sigma(self, scenario: &Scenario) -> Option<f64> {
        let sensor = scenario.sensor.as_ref()?;
        let sigma = match self {
            Channel::Pose(i) => sensor.pose_noise[i],
            Channel::Velocity(i) => sensor.velocity_noise[i],
        };
        (sigma > 0.0).then_some(sigma)
    }

    /// `measurement` with `h` added to this channel.
    fn perturbed(self, measurement: &Measurement, h: f64) -> Measurement {
        let mut m = *measurement;
        match self {
            Channel::Pose(i) => m.pose[i] += h,
            Channel::Velocity(i) => m.velocity[i] += h,
        }
        m
    }
}

/// The gains of one channel, in N m of wheel torque per unit of the
/// channel (N m/m, N m/rad, N m/(m/s), N m/(rad/s)).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelGain {
    /// The channel.
    pub channel: Channel,
    /// The step `h` the gain was taken with.
    pub step: f64,
    /// `G_c`: at once, the controller's state held.
    pub direct: f64,
    /// `S_c`: one sample later, through the controller's states.
    pub after_one_sample: f64,
    /// The direct gain of each term of the law, in order.
    pub terms: Vec<(&'static str, f64)>,
}

impl ChannelGain {
    /// The term with the largest direct gain, if the law is split.
    pub fn largest_term(&self) -> Option<(&'static str, f64)> {
        self.terms
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// Why the gains could not be taken.
#[derive(Debug, thiserror::Error)]
#[error("noise gains of {controller}: {message}")]
pub struct NoiseGainError {
    /// The controller.
    pub controller: ControllerId,
    /// The cause.
    pub message: String,
}

/// The six channels' gains of controller `id` in `scenario` (module docs).
pub fn noise_gains(
    scenario: &Scenario,
    id: ControllerId,
) -> Result<Vec<ChannelGain>, NoiseGainError> {
    Channel::ALL
        .iter()
        .map(|&channel| {
            let response = impulse(scenario, id, channel, 2)?;
            Ok(ChannelGain {
                channel,
                step: response.step,
                direct: response.gains[0].1,
                after_one_sample: response.gains[1].1,
                terms: response.terms,
            })
        })
        .collect()
}

/// The torque's response to one noise sample: the measurement of
/// `channel` off by `step` at `t0` only, the gain per unit at each sample
/// after it.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpulseResponse {
    /// The channel.
    pub channel: Channel,
    /// The step `h`.
    pub step: f64,
    /// `(t - t0, max_w |tau_w - tau_w,unperturbed| / h)` at each sample,
    /// from the one with the perturbed measurement (`t - t0 = 0`).
    pub gains: Vec<(f64, f64)>,
    /// The direct gain of each term of the law at `t0`.
    pub terms: Vec<(&'static str, f64)>,
}

/// The torque's response to one noise sample of `channel` over `samples`
/// samples (at least 1): the controller runs on the exact measurement of
/// the reference, once with the sample perturbed and once without, its
/// states advanced by forward Euler at the sampling period (the plant is
/// not simulated: the robot stays on the reference).
pub fn impulse(
    scenario: &Scenario,
    id: ControllerId,
    channel: Channel,
    samples: usize,
) -> Result<ImpulseResponse, NoiseGainError> {
    let failed = |message: String| NoiseGainError {
        controller: id,
        message,
    };
    let controller = scenario
        .build_controller(id)
        .map_err(|(key, message)| failed(format!("{key}: {message}")))?;
    controller
        .dispatch(Impulse {
            scenario,
            channel,
            samples: samples.max(1),
        })
        .map_err(failed)
}

/// [`impulse`] as work on the concrete controller.
struct Impulse<'a> {
    scenario: &'a Scenario,
    channel: Channel,
    samples: usize,
}

impl WithController for Impulse<'_> {
    type Output = Result<ImpulseResponse, String>;
    fn call<C: Configurable>(self, controller: &C) -> Self::Output {
        let s = self.scenario;
        let model = s.robot_model();
        let t0 = s.simulation.steady_state_from;
        let period = s
            .sampling
            .as_ref()
            .map_or(s.simulation.dt, |sampling| sampling.period());
        let on_reference = |t: f64| {
            let r = s.reference.sample(t);
            let y = Measurement {
                pose: r.pose,
                velocity: r.velocity,
            };
            (r, y)
        };
        let (r0, y0) = on_reference(t0);
        let mut state = vec![0.0; controller.state_dimension()];
        controller
            .initialize(t0, &r0, &y0, &mut state)
            .map_err(|e| e.to_string())?;
        let h = self.channel.sigma(s).unwrap_or(DEFAULT_STEP);
        let torque = |theta: f64, taubar: &Vector3<f64>| model.wheel_torques(theta, taubar);
        let (mut base, mut moved) = (state.clone(), state);
        let mut rates = vec![0.0; base.len()];
        let mut gains = Vec::with_capacity(self.samples);
        let mut terms = Vec::new();
        for k in 0..self.samples {
            let t = t0 + k as f64 * period;
            let (r, y) = on_reference(t);
            let y_moved = if k == 0 {
                self.channel.perturbed(&y, h)
            } else {
                y
            };
            let evaluate = |state: &[f64], y: &Measurement| {
                controller
                    .evaluate(t, state, &r, y)
                    .map_err(|e| format!("at t = {t} s: {e}"))
            };
            let (a, b) = (evaluate(&moved, &y_moved)?, evaluate(&base, &y)?);
            let change = torque(y_moved.pose.z, &a.command()) - torque(y.pose.z, &b.command());
            gains.push((t - t0, change.amax() / h));
            if k == 0 {
                terms = a
                    .terms()
                    .iter()
                    .zip(b.terms().iter())
                    .map(|((name, x), (_, z))| (name, (torque(y.pose.z, &(x - z))).amax() / h))
                    .collect();
            }
            for (state, ev, y) in [(&mut moved, &a, &y_moved), (&mut base, &b, &y)] {
                controller.state_derivative(t, state, ev, y, &ev.command(), &mut rates);
                for (x, d) in state.iter_mut().zip(&rates) {
                    *x += period * d;
                }
            }
        }
        Ok(ImpulseResponse {
            channel: self.channel,
            step: h,
            gains,
            terms,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::bench::shipped;

    #[test]
    fn the_paper_controllers_gains_are_finite_and_fxafc_g_amplifies_pose_noise_most() {
        let scenario = shipped("paper-disturbed-1khz.toml");
        let gains = |id| noise_gains(&scenario, id).unwrap();
        let (g, s) = (gains(ControllerId::FxafcG), gains(ControllerId::Stsmc));
        for c in g.iter().chain(&s) {
            assert!(
                c.direct.is_finite() && c.after_one_sample.is_finite(),
                "{c:?}"
            );
        }
        // FXAFC-G's direct gain from pose noise is far above STSMC's: the
        // funnel's 1/eta and the command filter's 1/psi multiply it.
        assert!(
            g[0].direct > 10.0 * s[0].direct,
            "{} vs {}",
            g[0].direct,
            s[0].direct
        );
        // The terms add up to the direct gain at most (a triangle inequality).
        let sum: f64 = g[0].terms.iter().map(|t| t.1).sum();
        assert!(sum >= 0.999 * g[0].direct, "{sum} < {}", g[0].direct);
        assert_eq!(g[0].terms.len(), 5);
        assert_eq!(s[0].terms.len(), 5);
    }
}
