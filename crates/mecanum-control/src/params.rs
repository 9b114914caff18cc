//! Robot parameters of Table 1.

use crate::error::{ParameterError, require_positive};

/// Physical parameters of the four-Mecanum-wheel robot.
///
/// Paper: Table 1 ("Robot parameters"). `Default` gives the paper's values.
///
/// ```
/// use mecanum_control::RobotParameters;
/// let p = RobotParameters::default();
/// assert_eq!(p.half_length + p.half_width, 0.6);
/// assert!(p.validate().is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
// `repr(C)`: the C ABI (`mecanum-ffi`) passes this type as it is.
#[repr(C)]
pub struct RobotParameters {
    /// `L1`: distance from the centre to a wheel centre along `x_r`, m (0.35).
    pub half_length: f64,
    /// `L2`: distance from the centre to a wheel centre along `y_r`, m (0.25).
    pub half_width: f64,
    /// `r`: wheel radius, m (0.05).
    pub wheel_radius: f64,
    /// `Iz`: yaw moment of inertia of the robot, kg m^2 (0.1).
    pub yaw_inertia: f64,
    /// `I_M`: moment of inertia of one wheel about its axle, kg m^2 (0.2).
    pub wheel_inertia: f64,
    /// `m`: robot mass, kg (8).
    pub mass: f64,
}

impl Default for RobotParameters {
    fn default() -> Self {
        RobotParameters {
            half_length: 0.35,
            half_width: 0.25,
            wheel_radius: 0.05,
            yaw_inertia: 0.1,
            wheel_inertia: 0.2,
            mass: 8.0,
        }
    }
}

impl RobotParameters {
    /// `L = L1 + L2`, m.
    #[inline]
    pub fn lever(&self) -> f64 {
        self.half_length + self.half_width
    }

    /// Rejects non-positive or non-finite values.
    pub fn validate(&self) -> Result<(), ParameterError> {
        require_positive("half_length", self.half_length)?;
        require_positive("half_width", self.half_width)?;
        require_positive("wheel_radius", self.wheel_radius)?;
        require_positive("yaw_inertia", self.yaw_inertia)?;
        require_positive("wheel_inertia", self.wheel_inertia)?;
        require_positive("mass", self.mass)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_values() {
        let mut p = RobotParameters {
            mass: 0.0,
            ..RobotParameters::default()
        };
        assert_eq!(
            p.validate(),
            Err(ParameterError::NotPositive {
                name: "mass",
                value: 0.0
            })
        );
        p.mass = f64::NAN;
        assert_eq!(
            p.validate(),
            Err(ParameterError::NotFinite { name: "mass" })
        );
        let p = RobotParameters {
            wheel_radius: -0.05,
            ..RobotParameters::default()
        };
        assert!(p.validate().is_err());
    }
}
