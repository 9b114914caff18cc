//! The rigid-body plant: the exact ideal-rolling model in the world frame.

use mecanum_control::RobotModel;
use mecanum_control::kinematics::Heading;
use nalgebra::{Vector3, Vector4};

/// `d/dt (q, qdot)` with `M_q qddot = R J+^T (tau + d - D J+ R^T qdot)` and the
/// constant `M_q = diag(m + 4 I_M/r^2, m + 4 I_M/r^2, Iz + 4 I_M L^2/r^2)` (docs/model.md §3).
#[inline]
pub fn rigid_body_derivative(
    model: &RobotModel,
    friction: &Vector4<f64>,
    heading: &Heading,
    state: &[f64],
    wheel_torque: &Vector4<f64>,
    dstate: &mut [f64],
) {
    let qdot = Vector3::new(state[3], state[4], state[5]);
    let w = model.kinematics.pseudo_inverse * heading.rotate_back(&qdot);
    let net = wheel_torque - friction.component_mul(&w);
    let force = heading.rotate(&(model.kinematics.pseudo_inverse.transpose() * net));
    let qddot = force.component_div(&model.world_inertia);
    dstate[..3].copy_from_slice(qdot.as_slice());
    dstate[3..6].copy_from_slice(qddot.as_slice());
}
