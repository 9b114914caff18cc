//! The motion a model predicts from a log's torques, for the figure and
//! the errors of `identify`: the wheel-space plant (15), `M wdot = tau -
//! D(t) w` with `qdot = R J w`, or the rigid body of docs/model.md §3,
//! `M_q qddot = R J+^T (tau - D(t) J+ R^T qdot)`, integrated by RK4 over
//! each sample interval with that sample's torque held, and restarted from
//! the log's smoothed state at the start of every segment (a prediction
//! over a whole log would drift with any error of its first velocity; over
//! a segment it shows the model's own error).

use mecanum_control::kinematics::{rotate, rotate_back};
use mecanum_control::nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use mecanum_control::{MecanumKinematics, RobotParameters};
use serde::Serialize;

use crate::simulation::friction::ViscousFriction;
use crate::studies::identify::equations::{ChassisModel, Smoothed};

/// The predicted poses at each smoothed sample of a log.
pub fn predict(
    smoothed: &Smoothed,
    robot: &RobotParameters,
    friction: &ViscousFriction,
    model: ChassisModel,
    segment_samples: usize,
) -> Vec<Vector3<f64>> {
    if model == ChassisModel::WheelSpace {
        return predict_wheel_space(smoothed, robot, friction, segment_samples);
    }
    let kinematics = MecanumKinematics::new(robot);
    let jp = kinematics.pseudo_inverse;
    let r2 = robot.wheel_radius * robot.wheel_radius;
    let l = robot.lever();
    let inertia = Vector3::new(
        robot.mass + 4.0 * robot.wheel_inertia / r2,
        robot.mass + 4.0 * robot.wheel_inertia / r2,
        robot.yaw_inertia + 4.0 * robot.wheel_inertia * l * l / r2,
    );
    let acceleration = |t: f64, q: &Vector3<f64>, qdot: &Vector3<f64>, tau: &Vector4<f64>| {
        let w = jp * rotate_back(q[2], qdot);
        let d = friction.coefficients(t);
        let force = jp.transpose() * (tau - d.component_mul(&w));
        rotate(q[2], &force).component_div(&inertia)
    };
    let n = smoothed.t.len();
    let mut out = Vec::with_capacity(n);
    let (mut q, mut qdot) = (Vector3::zeros(), Vector3::zeros());
    for s in 0..n {
        if s % segment_samples.max(1) == 0 {
            q = smoothed.pose[s];
            qdot = smoothed.velocity[s];
        }
        out.push(q);
        if s + 1 == n {
            break;
        }
        let (t, h) = (smoothed.t[s], smoothed.t[s + 1] - smoothed.t[s]);
        let tau = smoothed.torque[s];
        let k1v = acceleration(t, &q, &qdot, &tau);
        let k1q = qdot;
        let (q2, v2) = (q + k1q * (h / 2.0), qdot + k1v * (h / 2.0));
        let k2v = acceleration(t + h / 2.0, &q2, &v2, &tau);
        let (q3, v3) = (q + v2 * (h / 2.0), qdot + k2v * (h / 2.0));
        let k3v = acceleration(t + h / 2.0, &q3, &v3, &tau);
        let (q4, v4) = (q + v3 * h, qdot + k3v * h);
        let k4v = acceleration(t + h, &q4, &v4, &tau);
        q += (k1q + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        qdot += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
    out
}

/// (15): the state `(q, w)`, started from the logged wheel speeds or, without
/// them, from `w = J+ R^T qdot`.
fn predict_wheel_space(
    smoothed: &Smoothed,
    robot: &RobotParameters,
    friction: &ViscousFriction,
    segment_samples: usize,
) -> Vec<Vector3<f64>> {
    let kinematics = MecanumKinematics::new(robot);
    let (j, jp) = (kinematics.jacobian, kinematics.pseudo_inverse);
    let lambda = Matrix3::from_diagonal(&Vector3::new(robot.mass, robot.mass, robot.yaw_inertia));
    let inertia: Matrix4<f64> =
        j.transpose() * lambda * j + Matrix4::identity() * robot.wheel_inertia;
    let inverse = inertia.try_inverse().unwrap_or_else(Matrix4::zeros);
    let wdot = |t: f64, w: &Vector4<f64>, tau: &Vector4<f64>| {
        inverse * (tau - friction.coefficients(t).component_mul(w))
    };
    let qdot = |q: &Vector3<f64>, w: &Vector4<f64>| rotate(q[2], &(j * w));
    let n = smoothed.t.len();
    let mut out = Vec::with_capacity(n);
    let (mut q, mut w) = (Vector3::zeros(), Vector4::zeros());
    for s in 0..n {
        if s % segment_samples.max(1) == 0 {
            q = smoothed.pose[s];
            w = match &smoothed.wheels {
                Some((speeds, _)) => speeds[s],
                None => jp * rotate_back(q[2], &smoothed.velocity[s]),
            };
        }
        out.push(q);
        if s + 1 == n {
            break;
        }
        let (t, h) = (smoothed.t[s], smoothed.t[s + 1] - smoothed.t[s]);
        let tau = smoothed.torque[s];
        let (k1w, k1q) = (wdot(t, &w, &tau), qdot(&q, &w));
        let (w2, q2) = (w + k1w * (h / 2.0), q + k1q * (h / 2.0));
        let (k2w, k2q) = (wdot(t + h / 2.0, &w2, &tau), qdot(&q2, &w2));
        let (w3, q3) = (w + k2w * (h / 2.0), q + k2q * (h / 2.0));
        let (k3w, k3q) = (wdot(t + h / 2.0, &w3, &tau), qdot(&q3, &w3));
        let (w4, q4) = (w + k3w * h, q + k3q * h);
        let (k4w, k4q) = (wdot(t + h, &w4, &tau), qdot(&q4, &w4));
        w += (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (h / 6.0);
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
    }
    out
}

/// A model's pose error against a log over the prediction segments, RMS per axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PredictionError {
    /// `x`, `y` (m) and `theta` (rad).
    pub rms: [f64; 3],
}

impl PredictionError {
    /// The error of `predicted` against the smoothed poses.
    pub fn of(smoothed: &Smoothed, predicted: &[Vector3<f64>]) -> PredictionError {
        let mut sums = [0.0; 3];
        for (p, m) in predicted.iter().zip(&smoothed.pose) {
            for a in 0..3 {
                sums[a] += (p[a] - m[a]).powi(2);
            }
        }
        let n = predicted.len().max(1) as f64;
        PredictionError {
            rms: sums.map(|s| (s / n).sqrt()),
        }
    }
}
