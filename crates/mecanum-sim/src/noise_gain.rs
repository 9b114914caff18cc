//! Where measurement noise goes: the small-signal gain from each
//! measurement channel to the wheel torques, per controller, and the term
//! of the control law that carries it.
//!
//! The operating point is the steady state on the reference: at
//! `t0 = simulation.steady_state_from` the robot is exactly on the
//! reference (`q = q_d`, `qdot = qdot_d`) and the controller is initialised
//! there ([`Controller::initialize`]). For a channel `c` (the measured `x`,
//! `y`, `theta`, `xdot`, `ydot`, `thetadot`) and a step `h` in it:
//!
//! ```text
//! direct gain        G_c = max_w | tau_w(s, y + h u_c) - tau_w(s, y) | / h
//! after one sample   S_c = max_w | tau_w(s'_c, y') - tau_w(s', y') | / h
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

use mecanum_control::{ControlEvaluation, Controller, Measurement, Reference};
use nalgebra::Vector3;

use crate::ControllerId;
use crate::controllers::WithController;
use crate::scenario::Scenario;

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
    let failed = |message: String| NoiseGainError {
        controller: id,
        message,
    };
    let controller = scenario
        .build_controller(id)
        .map_err(|(key, message)| failed(format!("{key}: {message}")))?;
    controller.dispatch(Gains { scenario }).map_err(failed)
}

/// [`noise_gains`] as work on the concrete controller.
struct Gains<'a> {
    scenario: &'a Scenario,
}

impl WithController for Gains<'_> {
    type Output = Result<Vec<ChannelGain>, String>;
    fn call<C: Controller>(self, controller: &C) -> Self::Output {
        let s = self.scenario;
        let model = s.robot_model();
        let t0 = s.simulation.steady_state_from;
        let period = s
            .sampling
            .as_ref()
            .map_or(s.simulation.dt, |sampling| sampling.period());
        let on_reference = |t: f64| {
            let r = s.reference.sample(t);
            (
                r,
                Measurement {
                    pose: r.pose,
                    velocity: r.velocity,
                },
            )
        };
        let (r0, y0) = on_reference(t0);
        let (r1, y1) = on_reference(t0 + period);
        let mut state = vec![0.0; controller.state_dimension()];
        controller
            .initialize(t0, &r0, &y0, &mut state)
            .map_err(|e| e.to_string())?;
        let evaluate = |t: f64, state: &[f64], r, y: &Measurement| {
            controller
                .evaluate(t, state, r, y)
                .map_err(|e| format!("at t = {t} s: {e}"))
        };
        // The torque of a command, and the largest wheel's change per unit.
        let torque = |theta: f64, taubar: &Vector3<f64>| model.wheel_torques(theta, taubar);
        let per_unit = |a: &Vector3<f64>, b: &Vector3<f64>, theta: f64, h: f64| {
            (torque(theta, a) - torque(theta, b)).amax() / h
        };
        let step = |state: &[f64], ev: &C::Evaluation, y: &Measurement| {
            let mut rates = vec![0.0; state.len()];
            controller.state_derivative(t0, state, ev, y, &ev.command(), &mut rates);
            state
                .iter()
                .zip(&rates)
                .map(|(x, d)| x + period * d)
                .collect::<Vec<f64>>()
        };
        let base = evaluate(t0, &state, &r0, &y0)?;
        let base_next = evaluate(t0 + period, &step(&state, &base, &y0), &r1, &y1)?;
        let theta0 = y0.pose.z;
        Channel::ALL
            .iter()
            .map(|&channel| {
                let h = channel.sigma(s).unwrap_or(DEFAULT_STEP);
                let y = channel.perturbed(&y0, h);
                let moved = evaluate(t0, &state, &r0, &y)?;
                let theta = y.pose.z;
                let direct =
                    (torque(theta, &moved.command()) - torque(theta0, &base.command())).amax() / h;
                let next = evaluate(t0 + period, &step(&state, &moved, &y), &r1, &y1)?;
                let after_one_sample =
                    per_unit(&next.command(), &base_next.command(), y1.pose.z, h);
                let terms = moved
                    .terms()
                    .iter()
                    .zip(base.terms().iter())
                    .map(|((name, a), (_, b))| (name, per_unit(&a, &b, theta0, h)))
                    .collect();
                Ok(ChannelGain {
                    channel,
                    step: h,
                    direct,
                    after_one_sample,
                    terms,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::shipped;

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
        assert_eq!(s[0].terms.len(), 1);
    }
}
