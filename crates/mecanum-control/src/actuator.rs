//! The wheel drives between the controller's torque command and the plant:
//! saturation (per wheel, as in the paper, or direction-preserving) and an
//! optional first-order torque lag.
//!
//! With a lag of time constant `T > 0` the torque reaching the wheels is a
//! state `tau_w` of the closed loop,
//!
//! ```text
//! T tau_w' = sat(tau_cmd) - tau_w,
//! ```
//!
//! so the drive adds four states; with `T = 0` it adds none and
//! `tau_w = sat(tau_cmd)`. The controller's observer is always fed the
//! saturated command (what the controller knows it asked for), never the
//! lagged torque it cannot measure.
//!
//! [`drive_command`] is the command's one way to the wheels: the input map
//! (17) at a heading, the saturation, and back to the design model for the
//! observer. The simulator's two stepping strategies and the C ABI
//! (`mecanum-ffi`) all go through it.

use nalgebra::{Vector3, Vector4};

use crate::ControlError;
use crate::RobotModel;
use crate::kinematics::Heading;
use crate::math::saturate;
use crate::real::Real;

/// How the wheel torque limit is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[repr(C)]
pub enum SaturationMode {
    /// `sat(tau_i) = sign(tau_i) min(|tau_i|, tau_max)`, each wheel on its own (the paper).
    #[default]
    PerWheel,
    /// `tau tau_max / max_i |tau_i|` when any wheel exceeds the limit: the
    /// whole vector is scaled, so its direction (the body wrench it asks for) is kept.
    DirectionPreserving,
}

impl SaturationMode {
    /// `per-wheel` or `direction-preserving`.
    pub fn name(&self) -> &'static str {
        match self {
            SaturationMode::PerWheel => "per-wheel",
            SaturationMode::DirectionPreserving => "direction-preserving",
        }
    }
}

/// Torque limit, saturation mode and lag of the four wheel drives: the
/// `[actuator]` table of a scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Actuator {
    /// Per-wheel torque limit `tau_max`, N m (12 in the paper).
    pub torque_limit: f64,
    /// How the limit is applied: `per-wheel` (default, the paper) or `direction-preserving`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub saturation: SaturationMode,
    /// Time constant `T` of the first-order lag, s (default 0 = no lag, the paper).
    #[cfg_attr(feature = "serde", serde(default))]
    pub time_constant: f64,
    /// The drives' estimate `Dhat` of each wheel's viscous friction, N m
    /// s/rad, whose part in the wheels' null space they add to every
    /// command ([`null_space_friction_torque`]); absent (the paper's
    /// drives) adds nothing. Torque in the null space moves nothing on a
    /// robot whose wheels roll, so no controller's law supplies it; where
    /// the wheels' friction differs, the floor must, and a real wheel slips
    /// (docs/model.md §14).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub null_space_friction: Option<[f64; 4]>,
}

impl Actuator {
    /// The paper's drive: per-wheel saturation at `limit`, no lag.
    pub fn ideal(torque_limit: f64) -> Self {
        Actuator {
            torque_limit,
            saturation: SaturationMode::PerWheel,
            time_constant: 0.0,
            null_space_friction: None,
        }
    }

    /// Number of states the drive adds to the closed loop (4 with a lag, else 0).
    pub fn dimension(&self) -> usize {
        if self.has_lag() { 4 } else { 0 }
    }

    /// True if the torque reaching the wheels lags the command.
    pub fn has_lag(&self) -> bool {
        self.time_constant > 0.0
    }

    /// The saturated command `sat(tau_cmd)`.
    #[inline]
    pub fn saturate<R: Real>(&self, command: &Vector4<R>) -> Vector4<R> {
        let limit = R::of(self.torque_limit);
        match self.saturation {
            SaturationMode::PerWheel => command.map(|v| saturate(v, limit)),
            SaturationMode::DirectionPreserving => {
                // The largest |tau_i| (nalgebra's `amax` needs a signed field).
                let largest = command.iter().fold(R::zero(), |m, v| m.max(v.fabs()));
                if largest > limit {
                    command * (limit / largest)
                } else {
                    *command
                }
            }
        }
    }

    /// The saturated command, or an error if the command is not finite (the
    /// controller's output cannot be sent to the drives).
    #[inline]
    pub fn saturate_command<R: Real>(
        &self,
        command: &Vector4<R>,
    ) -> Result<Vector4<R>, ControlError> {
        let saturated = self.saturate(command);
        if saturated.iter().all(|v| v.is_finite()) {
            Ok(saturated)
        } else {
            Err(ControlError::NonFinite {
                what: "wheel torque command",
            })
        }
    }

    /// The torque at the wheels: the lag state if there is one, else the saturated command.
    #[inline]
    pub fn wheel_torque(&self, lag_state: &[f64], saturated: &Vector4<f64>) -> Vector4<f64> {
        if self.has_lag() {
            Vector4::from_column_slice(&lag_state[..4])
        } else {
            *saturated
        }
    }

    /// Writes `tau_w' = (sat(tau_cmd) - tau_w) / T` (nothing without a lag).
    #[inline]
    pub fn lag_derivative(&self, lag_state: &[f64], saturated: &Vector4<f64>, dlag: &mut [f64]) {
        if self.has_lag() {
            for w in 0..4 {
                dlag[w] = (saturated[w] - lag_state[w]) / self.time_constant;
            }
        }
    }
}

/// The controller's command on its way to the wheels, before any lag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveCommand<R: Real = f64> {
    /// `tau = M J+ R^T taubar`, before saturation (17).
    pub torque_command: Vector4<R>,
    /// `sat(tau)`, what the drives are asked for.
    pub saturated: Vector4<R>,
    /// `taubar_applied = R J M^-1 sat(tau)`, what the observer is fed.
    pub applied_input: Vector3<R>,
}

impl<R: Real> DriveCommand<R> {
    /// The same command in another float type (rounded to nearest; exact from `f32` to `f64`).
    pub fn cast<S: Real>(&self) -> DriveCommand<S> {
        let c = |v: R| S::of(v.to_f64());
        DriveCommand {
            torque_command: self.torque_command.map(c),
            saturated: self.saturated.map(c),
            applied_input: self.applied_input.map(c),
        }
    }
}

/// The null-space part of the friction torque `Dhat w` at the wheel speeds
/// `w = J+ R(theta)^T qdot` that a measured world velocity `qdot` implies:
///
/// ```text
/// tau_N = (I - J+ J) Dhat J+ R^T qdot
/// ```
///
/// (`J+ J` is the orthogonal projection onto the speeds the wheels can
/// roll at, so `J tau_N = 0`: the chassis feels none of it, and the design
/// model's input `R J M^-1 tau_N` is zero too, because `M` maps the null
/// space onto itself). With equal `Dhat_i` it is zero.
#[inline]
pub fn null_space_friction_torque<R: Real>(
    input_model: &RobotModel<R>,
    heading: &Heading<R>,
    velocity: &Vector3<R>,
    friction: &[f64; 4],
) -> Vector4<R> {
    let k = &input_model.kinematics;
    let w = k.wheel_speeds_from_world_at(heading, velocity);
    let torque = Vector4::from(friction.map(R::of)).component_mul(&w);
    torque - k.pseudo_inverse * (k.jacobian * torque)
}

/// Maps a command through the controller's model (17) at `heading` and the
/// drives' saturation, and back to the design model for the observer: the
/// one place where a command turns into torque (both strategies of the
/// simulator's runner, and the C ABI's step). With
/// [`Actuator::null_space_friction`] the drives add
/// [`null_space_friction_torque`] at the measured velocity `velocity`
/// before the saturation. Fails if the command is not finite.
// Always inlined: it runs at every RK4 stage, and a call returning the
// struct costs a copy (measured with callgrind: +1.4 % instructions per run).
#[inline(always)]
pub fn drive_command<R: Real>(
    input_model: &RobotModel<R>,
    heading: &Heading<R>,
    command: &Vector3<R>,
    velocity: &Vector3<R>,
    actuator: &Actuator,
) -> Result<DriveCommand<R>, ControlError> {
    let mut torque_command = input_model.wheel_torques_at(heading, command); // (17)
    if let Some(friction) = &actuator.null_space_friction {
        torque_command += null_space_friction_torque(input_model, heading, velocity, friction);
    }
    let saturated = actuator.saturate_command(&torque_command)?;
    let applied_input = input_model.applied_input_at(heading, &saturated);
    Ok(DriveCommand {
        torque_command,
        saturated,
        applied_input,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_preserving_keeps_direction_and_limit() {
        let a = Actuator {
            torque_limit: 12.0,
            saturation: SaturationMode::DirectionPreserving,
            time_constant: 0.0,
            null_space_friction: None,
        };
        let cmd = Vector4::new(30.0_f64, -6.0, 15.0, -48.0);
        let tau = a.saturate(&cmd);
        assert!((tau.amax() - 12.0).abs() < 1e-12, "{tau}");
        // Parallel to the command, same sense.
        let cos = tau.dot(&cmd) / (tau.norm() * cmd.norm());
        assert!((cos - 1.0).abs() < 1e-14, "{cos}");
        // Per-wheel saturation changes the direction of the same command.
        let per_wheel = Actuator::ideal(12.0).saturate(&cmd);
        let cos_pw = per_wheel.dot(&cmd) / (per_wheel.norm() * cmd.norm());
        assert!(cos_pw < 0.99, "{cos_pw}");
        // Inside the limit the command passes unchanged.
        let small = Vector4::new(1.0, -2.0, 3.0, -11.9);
        assert_eq!(a.saturate(&small), small);
    }

    /// The drives' null-space friction torque moves nothing: `J tau_N = 0`,
    /// the design model's input is the same with and without it, and with
    /// the same friction on every wheel it is zero.
    #[test]
    fn the_null_space_friction_torque_moves_nothing() {
        let model = RobotModel::new(crate::RobotParameters::default()).unwrap();
        let heading = Heading::new(0.7);
        let velocity = Vector3::new(0.4, -0.3, 0.2);
        let friction = [0.3, 0.4, 0.35, 0.45];
        let tau = null_space_friction_torque(&model, &heading, &velocity, &friction);
        assert!(tau.norm() > 1e-2, "{tau}");
        assert!((model.kinematics.jacobian * tau).norm() < 1e-12 * tau.norm());
        let equal = null_space_friction_torque(&model, &heading, &velocity, &[0.4; 4]);
        assert!(equal.norm() < 1e-12, "{equal}");
        let command = Vector3::new(0.1, -0.2, 0.05);
        let plain = drive_command(
            &model,
            &heading,
            &command,
            &velocity,
            &Actuator::ideal(12.0),
        )
        .unwrap();
        let drives = Actuator {
            null_space_friction: Some(friction),
            ..Actuator::ideal(12.0)
        };
        let with = drive_command(&model, &heading, &command, &velocity, &drives).unwrap();
        assert!((with.torque_command - plain.torque_command - tau).norm() < 1e-12);
        assert!((with.applied_input - plain.applied_input).norm() < 1e-12);
    }

    #[test]
    fn lag_relaxes_towards_the_command() {
        let a = Actuator {
            torque_limit: 12.0,
            saturation: SaturationMode::PerWheel,
            time_constant: 0.02,
            null_space_friction: None,
        };
        assert_eq!(a.dimension(), 4);
        let mut d = [0.0; 4];
        a.lag_derivative(
            &[0.0, 1.0, 2.0, 3.0],
            &Vector4::new(20.0, 1.0, 0.0, 3.0),
            &mut d,
        );
        assert_eq!(d, [20.0 / 0.02, 0.0, -2.0 / 0.02, 0.0]);
        assert_eq!(Actuator::ideal(12.0).dimension(), 0);
    }
}
