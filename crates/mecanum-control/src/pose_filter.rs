//! A complementary pose filter: what a controller uses in place of the
//! measured pose, so that pose noise does not reach the control law at
//! once.
//!
//! The measured velocity `v_m` is integrated and the measured pose `q_m`
//! corrects it at the filter's bandwidth `L` (rad/s):
//!
//! ```text
//! qhat' = v_m + L (q_m - qhat),    qhat(0) = q_m(0)
//! ```
//!
//! With `velocity = "observer"` the filter integrates the observer's
//! estimate `xhat` (33) in place of `v_m`: velocity noise then reaches the
//! pose through the observer's filtering as well, not sample by sample.
//!
//! so `qhat = L/(s + L) q_m + 1/(s + L) v_m`: pose noise is low-passed at
//! `L`, velocity noise integrated with a gain of at most `1/L`. With exact
//! measurements (`v_m = q'`) the error `q - qhat` obeys `eps' = -L eps`
//! from `eps(0) = 0`, so it stays 0 in continuous time; a sampled
//! controller's Euler step leaves a bias of about `|qddot| T / (2 L)`.
//! Its cost is that it trusts the velocity: a bias of the velocity sensor
//! becomes a pose offset of `bias / L`.
//!
//! Why the pose: at the steady state FXAFC-G's control law amplifies pose
//! noise by the funnel's `1/eta` twice over (the transform (20)-(21), the
//! virtual control (24) through the velocity loop and the command filter
//! (30)): about 2e5 N m of wheel torque per metre at `eta_inf = 0.01`, so
//! that 10 micrometres of noise move the torques by 2 N m every sample
//! (`mecanum check` reports it). The filter takes the pose out of the
//! direct path; what remains reaches the law through `L T` per sample.

use nalgebra::Vector3;

use crate::LawVelocity;
use crate::controller::Measurement;
use crate::error::{LocatedParameterError, require_positive};
use crate::real::Real;

/// `[controllers.<name>.pose_filter]`: the complementary pose filter.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct PoseFilter {
    /// `L`, rad/s: the pose's correction rate (the filter's bandwidth).
    /// Below the sampling rate by a wide margin (`L T << 1`).
    pub bandwidth: f64,
    /// Which velocity the filter integrates: the measured one (default) or
    /// the observer's estimate `xhat`.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "LawVelocity::is_measured")
    )]
    pub velocity: LawVelocity,
}

impl PoseFilter {
    /// Checks the bandwidth (finite, > 0), as the `pose_filter` table.
    pub fn validate(&self) -> Result<(), LocatedParameterError> {
        require_positive("bandwidth", self.bandwidth).map_err(|e| e.within("pose_filter"))
    }

    /// The measurement the law sees: the filter's pose `qhat` (the three
    /// entries of `state`), the measured velocity.
    #[inline]
    pub fn measurement<R: Real>(state: &[R], measured: &Measurement<R>) -> Measurement<R> {
        Measurement {
            pose: Vector3::new(state[0], state[1], state[2]),
            velocity: measured.velocity,
        }
    }

    /// `qhat'` into `rates` (three entries) from `qhat` (`state`);
    /// `observer_velocity` is the observer's `xhat`.
    #[inline]
    pub fn derivative<R: Real>(
        &self,
        state: &[R],
        observer_velocity: &[R],
        measured: &Measurement<R>,
        rates: &mut [R],
    ) {
        let bandwidth = R::of(self.bandwidth);
        for i in 0..3 {
            let velocity = match self.velocity {
                LawVelocity::Measured => measured.velocity[i],
                LawVelocity::Observer => observer_velocity[i],
            };
            rates[i] = velocity + bandwidth * (measured.pose[i] - state[i]);
        }
    }

    /// `qhat(0) = q_m(0)` into `state` (three entries).
    pub fn initialize<R: Real>(measured: &Measurement<R>, state: &mut [R]) {
        for i in 0..3 {
            state[i] = measured.pose[i];
        }
    }
}
