//! The wheel-space plant: (15) integrated in wheel space, pose from `qdot = R J w`.

use mecanum_control::RobotModel;
use mecanum_control::kinematics::Heading;
use nalgebra::Vector4;

/// `d/dt (x, y, theta, w)`: `qdot = R(theta) J w`, `wdot = M^-1 (tau + d - D w)`.
/// Paper: Eq. (15). `wheel_torque` is `tau_sat + d(t)`, `friction` is `diag(D(t))`.
#[inline]
pub fn wheel_space_derivative(
    model: &RobotModel,
    friction: &Vector4<f64>,
    heading: &Heading,
    state: &[f64],
    wheel_torque: &Vector4<f64>,
    dstate: &mut [f64],
) {
    let w = Vector4::new(state[3], state[4], state[5], state[6]);
    let qdot = heading.rotate(&model.kinematics.body_velocity(&w));
    let wdot = model.inertia_inverse * (wheel_torque - friction.component_mul(&w)); // (15)
    dstate[..3].copy_from_slice(qdot.as_slice());
    dstate[3..7].copy_from_slice(wdot.as_slice());
}
