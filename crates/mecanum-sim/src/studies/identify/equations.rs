//! The equations of motion as rows linear in the parameters, one set per
//! smoothed sample of a log (docs/model.md §15).
//!
//! With wheel speeds, the wheels' balance (15), written with
//! `M = m J^T P_xy J + Iz J^T P_theta J + I_M I4`:
//!
//! ```text
//! m (J^T P_xy J wdot)_i + Iz (J^T P_theta J wdot)_i + I_M wdot_i + D_i(t) w_i = tau_i
//! ```
//!
//! From poses alone, the chassis' balance in the body frame, with the
//! constant `M_q = diag(m + 4 I_M/r^2, m + 4 I_M/r^2, Iz + 4 I_M L^2/r^2)`:
//!
//! ```text
//! M_q R^T qddot + J+^T D(t) J+ R^T qdot = J+^T tau
//! ```
//!
//! `D_i(t) = base_i + amplitude_i sin(frequency_i t + phase_i)` is linear
//! in `base_i` and `amplitude_i`. Every signal goes through the same
//! smoothing kernel and its derivatives, the torques included.

use mecanum_control::kinematics::rotate_back;
use mecanum_control::nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use mecanum_control::{MecanumKinematics, RobotParameters};
use serde::Serialize;

use crate::files::motion_log::MotionLog;
use crate::simulation::friction::ViscousFriction;
use crate::simulation::plant::PlantKind;
use crate::studies::identify::parameter::COUNT;
use crate::studies::identify::smoother::Smoother;

/// Which balance the rows write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Balance {
    /// The four wheels' (15), from logged wheel speeds: separates `m`, `Iz`
    /// and `I_M` where the log excites the null-space mode.
    Wheels,
    /// The chassis' three, from poses alone: fixes the effective inertias.
    Chassis,
}

impl Balance {
    /// The equation groups, each weighted by its own residual: `x`, `y`,
    /// `theta` for the chassis, the four wheels.
    pub fn groups(self) -> &'static [&'static str] {
        match self {
            Balance::Wheels => &["wheel 1", "wheel 2", "wheel 3", "wheel 4"],
            Balance::Chassis => &["x", "y", "theta"],
        }
    }

    /// The unit of a group's residual.
    pub fn unit(self, group: usize) -> &'static str {
        match (self, group) {
            (Balance::Chassis, 0 | 1) => "N",
            _ => "N m",
        }
    }
}

/// Which model the chassis' balance is written in: the base scenario's plant's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChassisModel {
    /// (15) projected on the chassis, `J+^T M = M_q J`: the body-frame
    /// derivative of the body velocity, `d/dt (R^T qdot) = J wdot`.
    WheelSpace,
    /// The rigid body, Newton's law in the world frame: `R^T qddot`, which
    /// differs from the one above by `thetadot (v_y, -v_x, 0)`.
    RigidBody,
}

impl ChassisModel {
    /// The model of a plant: (15) for `wheel-space` and for MuJoCo, whose
    /// wheels roll on free rollers and so have the null-space mode (15) has
    /// (fitted to MuJoCo's poses, the rigid body, which has none, gave a
    /// negative mass); the rigid body for `rigid-body` and `design`.
    pub fn of(plant: PlantKind) -> ChassisModel {
        match plant {
            PlantKind::WheelSpace | PlantKind::Mujoco => ChassisModel::WheelSpace,
            PlantKind::RigidBody | PlantKind::Design => ChassisModel::RigidBody,
        }
    }
}

/// One equation: `a . theta = b`, in group `group`, from sample `sample`
/// (counted over the logs in order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// The regressor, one entry per [`crate::studies::identify::parameter::Parameter`].
    pub a: [f64; COUNT],
    /// The torque side.
    pub b: f64,
    /// The equation group.
    pub group: usize,
    /// The sample it comes from.
    pub sample: usize,
}

/// Smoothed wheel speeds and their derivatives.
pub type WheelSignals = (Vec<Vector4<f64>>, Vec<Vector4<f64>>);

/// The smoothed signals of one log at its centred samples.
pub struct Smoothed {
    /// Times, s.
    pub t: Vec<f64>,
    /// Poses, velocities and accelerations (world frame).
    pub pose: Vec<Vector3<f64>>,
    /// `qdot`.
    pub velocity: Vec<Vector3<f64>>,
    /// `qddot`.
    pub acceleration: Vec<Vector3<f64>>,
    /// Torques.
    pub torque: Vec<Vector4<f64>>,
    /// Wheel speeds and accelerations, if logged.
    pub wheels: Option<WheelSignals>,
}

/// `theta` without jumps of `2 pi`: a log that wraps its heading into
/// `(-pi, pi]` is differentiated across the wrap.
pub fn unwrapped(theta: &[f64]) -> Vec<f64> {
    let tau = core::f64::consts::TAU;
    let mut out = Vec::with_capacity(theta.len());
    let mut offset = 0.0;
    for (i, &th) in theta.iter().enumerate() {
        if i > 0 {
            let jump = th - theta[i - 1];
            offset -= tau * (jump / tau).round();
        }
        out.push(th + offset);
    }
    out
}

/// Smooths and differentiates a log with `filter`.
pub fn smooth(log: &MotionLog, filter: &Smoother) -> Smoothed {
    let k = filter.half_width;
    let column = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..log.len()).map(f).collect() };
    let x = column(&|i| log.poses[i][0]);
    let y = column(&|i| log.poses[i][1]);
    let theta = unwrapped(&column(&|i| log.poses[i][2]));
    let n = log.len().saturating_sub(2 * k);
    let triple = |d: usize| -> Vec<Vector3<f64>> {
        let (a, b, c) = (
            filter.apply(&x, d),
            filter.apply(&y, d),
            filter.apply(&theta, d),
        );
        (0..n).map(|i| Vector3::new(a[i], b[i], c[i])).collect()
    };
    let quad = |signal: &dyn Fn(usize, usize) -> f64, d: usize| -> Vec<Vector4<f64>> {
        let columns: Vec<_> = (0..4)
            .map(|w| filter.apply(&column(&|i| signal(i, w)), d))
            .collect();
        (0..n)
            .map(|i| Vector4::new(columns[0][i], columns[1][i], columns[2][i], columns[3][i]))
            .collect()
    };
    let wheels = log.wheel_speeds.as_ref().map(|speeds| {
        let signal = |i: usize, w: usize| speeds[i][w];
        (quad(&signal, 0), quad(&signal, 1))
    });
    Smoothed {
        t: log.times[k..k + n].to_vec(),
        pose: triple(0),
        velocity: triple(1),
        acceleration: triple(2),
        // A logged torque is held from its sample to the next (zero-order
        // hold), so the torque acting around sample i, over (t_i - h/2,
        // t_i + h/2), is the mean of rows i - 1 and i.
        torque: quad(
            &|i, w| 0.5 * (log.torques[i.saturating_sub(1)][w] + log.torques[i][w]),
            0,
        ),
        wheels,
    }
}

/// The rows of one smoothed log, its samples numbered from `first_sample`.
pub fn rows(
    smoothed: &Smoothed,
    balance: Balance,
    robot: &RobotParameters,
    friction: &ViscousFriction,
    chassis: ChassisModel,
    first_sample: usize,
    out: &mut Vec<Row>,
) {
    let kinematics = MecanumKinematics::new(robot);
    let (j, jp) = (kinematics.jacobian, kinematics.pseudo_inverse);
    let r2 = robot.wheel_radius * robot.wheel_radius;
    let l = robot.lever();
    let (k_translation, k_rotation) = (4.0 / r2, 4.0 * l * l / r2);
    let p_xy = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
    let p_theta = Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 1.0));
    let mass_map: Matrix4<f64> = j.transpose() * p_xy * j;
    let yaw_map: Matrix4<f64> = j.transpose() * p_theta * j;
    let varying = |t: f64, i: usize| libm::sin(friction.frequency[i] * t + friction.phase[i]);
    for s in 0..smoothed.t.len() {
        let t = smoothed.t[s];
        let tau = smoothed.torque[s];
        let sample = first_sample + s;
        match (balance, &smoothed.wheels) {
            (Balance::Wheels, Some((speeds, accelerations))) => {
                let (w, wdot) = (speeds[s], accelerations[s]);
                let (mass_part, yaw_part) = (mass_map * wdot, yaw_map * wdot);
                for i in 0..4 {
                    let mut a = [0.0; COUNT];
                    a[0] = mass_part[i];
                    a[1] = yaw_part[i];
                    a[2] = wdot[i];
                    a[3 + i] = w[i];
                    a[7 + i] = w[i] * varying(t, i);
                    out.push(Row {
                        a,
                        b: tau[i],
                        group: i,
                        sample,
                    });
                }
            }
            _ => {
                let theta = smoothed.pose[s][2];
                let body_velocity = rotate_back(theta, &smoothed.velocity[s]);
                let mut body_acceleration = rotate_back(theta, &smoothed.acceleration[s]);
                if chassis == ChassisModel::WheelSpace {
                    let turn = body_velocity[2];
                    body_acceleration[0] += turn * body_velocity[1];
                    body_acceleration[1] -= turn * body_velocity[0];
                }
                let w = jp * body_velocity;
                let force = jp.transpose() * tau;
                for axis in 0..3 {
                    let mut a = [0.0; COUNT];
                    let u = body_acceleration[axis];
                    if axis < 2 {
                        a[0] = u;
                        a[2] = k_translation * u;
                    } else {
                        a[1] = u;
                        a[2] = k_rotation * u;
                    }
                    for i in 0..4 {
                        a[3 + i] = jp[(i, axis)] * w[i];
                        a[7 + i] = jp[(i, axis)] * w[i] * varying(t, i);
                    }
                    out.push(Row {
                        a,
                        b: force[axis],
                        group: axis,
                        sample,
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrapped_heading_unwraps() {
        let pi = core::f64::consts::PI;
        let th = [pi - 0.1, pi - 0.05, -pi + 0.0, -pi + 0.05];
        let u = unwrapped(&th);
        assert!((u[2] - (pi)).abs() < 1e-12);
        assert!((u[3] - (pi + 0.05)).abs() < 1e-12);
    }
}
