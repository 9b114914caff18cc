//! Real-robot conditions of a scenario: the `[sampling]` and `[mismatch]`
//! tables (the `[sensor]` table is in [`crate::simulation::sensor`], the `[actuator]`
//! table is [`mecanum_control::actuator::Actuator`]). All are
//! off by default: a scenario without them is the paper's ideal
//! continuous-time simulation.

use mecanum_control::error::Num;
use serde::{Deserialize, Serialize};

/// `[sampling]`: the controller runs at a fixed rate (sampled-data mode).
///
/// At every sample `t_j = j Ts` (`Ts = 1 / rate`) the controller reads the
/// sensor, computes its command, which is held (zero-order hold) until the
/// next sample, and advances its own states by forward Euler,
/// `x_c(t_{j+1}) = x_c(t_j) + Ts f_c(t_j, x_c(t_j), y_j, u_j)`. The plant is
/// integrated between samples by RK4 with the scenario's `simulation.dt` as
/// substep, so `Ts` must be a whole multiple of `dt`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSettings {
    /// Controller rate, Hz.
    pub rate: f64,
}

impl SamplingSettings {
    /// The sample period `Ts = 1 / rate`, s.
    pub fn period(&self) -> f64 {
        1.0 / self.rate
    }
}

/// `[mismatch]`: the plant's parameters relative to what the controllers
/// assume. The plant uses `scale x nominal`; every controller (its input map
/// (17), its observer input, STSMC's model and `D0`) keeps the nominal values
/// of `[robot]` and `[controllers.stsmc]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MismatchSettings {
    /// Scale of `m`.
    #[serde(default = "one")]
    pub mass: f64,
    /// Scale of `Iz`.
    #[serde(default = "one")]
    pub yaw_inertia: f64,
    /// Scale of `I_M`.
    #[serde(default = "one")]
    pub wheel_inertia: f64,
    /// Scale of the friction `D(t)` (base and amplitude).
    #[serde(default = "one")]
    pub friction: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for MismatchSettings {
    fn default() -> Self {
        MismatchSettings {
            mass: 1.0,
            yaw_inertia: 1.0,
            wheel_inertia: 1.0,
            friction: 1.0,
        }
    }
}

impl MismatchSettings {
    /// Checks the scales; returns the offending key (inside `[mismatch]`) and a message.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, v) in [
            ("mass", self.mass),
            ("yaw_inertia", self.yaw_inertia),
            ("wheel_inertia", self.wheel_inertia),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((
                    key,
                    format!("scale must be a finite number > 0, got {}", Num(v)),
                ));
            }
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err((
                "friction",
                format!(
                    "scale must be a finite number >= 0, got {}",
                    Num(self.friction)
                ),
            ));
        }
        Ok(())
    }
}
