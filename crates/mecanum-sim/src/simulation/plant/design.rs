//! The design-model plant (18) itself, for checking the theory where the
//! controllers' assumptions hold exactly.

use mecanum_control::RobotModel;
use mecanum_control::kinematics::Heading;
use nalgebra::{Vector3, Vector4};

/// `d/dt (q, qdot)` with `qddot = F(theta) qdot + R J M^-1 (tau + d)`. Paper: Eq. (18).
#[inline]
pub fn design_derivative(
    model: &RobotModel,
    friction: &Vector4<f64>,
    heading: &Heading,
    state: &[f64],
    wheel_torque: &Vector4<f64>,
    dstate: &mut [f64],
) {
    let qdot = Vector3::new(state[3], state[4], state[5]);
    let qddot =
        model.drift_at(heading, friction, &qdot) + model.applied_input_at(heading, wheel_torque); // (18)
    dstate[..3].copy_from_slice(qdot.as_slice());
    dstate[3..6].copy_from_slice(qddot.as_slice());
}
