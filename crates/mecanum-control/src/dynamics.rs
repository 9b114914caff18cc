//! Mecanum dynamics (15)-(19): the wheel-space inertia `M`, the design model
//! `qddot = F(theta) qdot + taubar + dbar` and the input map (17).
//!
//! ```text
//! M wdot + D(t) w = tau_sat + d(t)                               (15)
//! M   = J^T diag(m, m, Iz) J + I_M I4
//! M_q = diag(m, m, Iz) + I_M J+^T J+ = diag(m + 4 I_M/r^2, m + 4 I_M/r^2, Iz + 4 I_M L^2/r^2)
//! tau = M J+ R(theta)^T taubar                                   (17), corrected
//! F(theta) = -R(theta) J M^-1 D J+ R(theta)^T                    (18), corrected
//! taubar_applied = R(theta) J M^-1 tau_sat,   dbar = R(theta) J M^-1 d
//! ```
//!
//! Correction (docs/model.md §3): the paper prints `M` with wheels 3 and 4
//! swapped relative to its own `J`; this crate derives `M` from `J` (the
//! printed matrix is kept as [`RobotModel::printed_inertia`] for comparison).
//! With `M` derived from `J`, `J M^-1 = M_q^-1 J+^T` holds exactly.

use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector3, Vector4};

use crate::kinematics::{Heading, MecanumKinematics};
use crate::real::Real;
use crate::{ParameterError, RobotParameters};

/// The robot's dynamic model: parameters, kinematics and the derived inertias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotModel<R: Real = f64> {
    /// The physical parameters (Table 1).
    pub parameters: RobotParameters,
    /// `J` and `J+`.
    pub kinematics: MecanumKinematics<R>,
    /// `M = J^T diag(m, m, Iz) J + I_M I4`, kg m^2. Paper: Eq. (15), erratum applied.
    pub inertia: Matrix4<R>,
    /// `M^-1`.
    pub inertia_inverse: Matrix4<R>,
    /// Diagonal of the constant world-frame inertia `M_q` (kg, kg, kg m^2).
    pub world_inertia: Vector3<R>,
    /// `J M^-1`, used by the design model and the inverse input map.
    pub jacobian_inertia_inverse: Matrix3x4<R>,
    /// `M J+`, used by the input map (17).
    pub inertia_pseudo_inverse: Matrix4x3<R>,
}

impl RobotModel {
    /// Builds the model; fails if a parameter is not finite and positive.
    pub fn new(parameters: RobotParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        let kinematics = MecanumKinematics::new(&parameters);
        let p = &parameters;
        let body = Matrix3::from_diagonal(&Vector3::new(p.mass, p.mass, p.yaw_inertia));
        let j = kinematics.jacobian;
        let inertia = j.transpose() * body * j + Matrix4::identity() * p.wheel_inertia;
        // M is symmetric positive definite (I_M > 0), so the inverse exists.
        let inertia_inverse = inertia.cholesky().map(|c| c.inverse()).ok_or_else(|| {
            // I_M > 0 makes M positive definite in exact arithmetic;
            // in floating point it can vanish against the body terms.
            let l = p.lever();
            let (name, value) = if p.mass * l * l >= p.yaw_inertia {
                ("mass", p.mass)
            } else {
                ("yaw_inertia", p.yaw_inertia)
            };
            ParameterError::IllConditioned {
                name,
                value,
                wheel_inertia: p.wheel_inertia,
            }
        })?;
        let r2 = p.wheel_radius * p.wheel_radius;
        let l = p.lever();
        let world_inertia = Vector3::new(
            p.mass + 4.0 * p.wheel_inertia / r2,
            p.mass + 4.0 * p.wheel_inertia / r2,
            p.yaw_inertia + 4.0 * p.wheel_inertia * l * l / r2,
        );
        let model = RobotModel {
            parameters,
            kinematics,
            inertia,
            inertia_inverse,
            world_inertia,
            jacobian_inertia_inverse: j * inertia_inverse,
            inertia_pseudo_inverse: inertia * kinematics.pseudo_inverse,
        };
        // Positive values far outside physical ranges (e.g. 1e-320 m) can
        // still overflow or underflow the matrices: refuse them here.
        let finite = model
            .inertia
            .iter()
            .chain(model.inertia_inverse.iter())
            .chain(model.world_inertia.iter())
            .chain(model.jacobian_inertia_inverse.iter())
            .chain(model.inertia_pseudo_inverse.iter())
            .chain(model.kinematics.jacobian.iter())
            .chain(model.kinematics.pseudo_inverse.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(ParameterError::Degenerate {
                what: "these robot parameters give a non-finite inertia or kinematics matrix (values far outside physical ranges)",
            });
        }
        Ok(model)
    }

    /// The paper's printed `M` (with `A = Iz r^2 / (16 L^2)`, `B = m r^2 / 8`),
    /// kept only to document the erratum; it numbers wheels 3 and 4 the other way.
    pub fn printed_inertia(&self) -> Matrix4<f64> {
        let p = &self.parameters;
        let r2 = p.wheel_radius * p.wheel_radius;
        let l = p.lever();
        let a = p.yaw_inertia * r2 / (16.0 * l * l);
        let b = p.mass * r2 / 8.0;
        let d = a + b + p.wheel_inertia;
        Matrix4::new(
            d,
            -a,
            a,
            b - a, //
            -a,
            d,
            b - a,
            a, //
            a,
            b - a,
            d,
            -a, //
            b - a,
            a,
            -a,
            d,
        )
    }
}

impl<R: Real> RobotModel<R> {
    /// The same model in another float type (every matrix rounded to
    /// nearest): the model a controller in `f32` computes with.
    pub fn cast<S: Real>(&self) -> RobotModel<S> {
        let c = |v: &R| S::of(v.to_f64());
        RobotModel {
            parameters: self.parameters,
            kinematics: self.kinematics.cast(),
            inertia: self.inertia.map(|v| c(&v)),
            inertia_inverse: self.inertia_inverse.map(|v| c(&v)),
            world_inertia: self.world_inertia.map(|v| c(&v)),
            jacobian_inertia_inverse: self.jacobian_inertia_inverse.map(|v| c(&v)),
            inertia_pseudo_inverse: self.inertia_pseudo_inverse.map(|v| c(&v)),
        }
    }

    /// Wheel torques from the 3-D command, `tau = M J+ R(theta)^T taubar`.
    /// Paper: Eq. (17), with `R` read as `R^T` (docs/model.md §2).
    #[inline]
    pub fn wheel_torques(&self, theta: R, taubar: &Vector3<R>) -> Vector4<R> {
        self.wheel_torques_at(&Heading::new(theta), taubar)
    }

    /// [`RobotModel::wheel_torques`] at a precomputed heading. Paper: Eq. (17).
    #[inline]
    pub fn wheel_torques_at(&self, heading: &Heading<R>, taubar: &Vector3<R>) -> Vector4<R> {
        self.inertia_pseudo_inverse * heading.rotate_back(taubar) // (17)
    }

    /// The input the wheels actually received, seen through the design model:
    /// `taubar_applied = R(theta) J M^-1 tau_sat`. Inverse of (17) on its range.
    #[inline]
    pub fn applied_input(&self, theta: R, wheel_torques: &Vector4<R>) -> Vector3<R> {
        self.applied_input_at(&Heading::new(theta), wheel_torques)
    }

    /// [`RobotModel::applied_input`] at a precomputed heading.
    #[inline]
    pub fn applied_input_at(&self, heading: &Heading<R>, wheel_torques: &Vector4<R>) -> Vector3<R> {
        heading.rotate(&(self.jacobian_inertia_inverse * wheel_torques))
    }

    /// The drift `F(theta) qdot = -R J M^-1 D J+ R^T qdot` of the design model
    /// for the viscous coefficients `friction = diag(D)`. Paper: Eq. (18).
    #[inline]
    pub fn drift(
        &self,
        theta: R,
        friction: &Vector4<R>,
        world_velocity: &Vector3<R>,
    ) -> Vector3<R> {
        self.drift_at(&Heading::new(theta), friction, world_velocity)
    }

    /// [`RobotModel::drift`] at a precomputed heading. Paper: Eq. (18).
    #[inline]
    pub fn drift_at(
        &self,
        heading: &Heading<R>,
        friction: &Vector4<R>,
        world_velocity: &Vector3<R>,
    ) -> Vector3<R> {
        let w = self
            .kinematics
            .wheel_speeds_from_world_at(heading, world_velocity);
        let friction_torque = friction.component_mul(&w);
        -heading.rotate(&(self.jacobian_inertia_inverse * friction_torque)) // (18)
    }
}

impl RobotModel {
    /// `F(theta)` as a matrix. Paper: Eq. (18).
    pub fn drift_matrix(&self, theta: f64, friction: &Vector4<f64>) -> Matrix3<f64> {
        let r = crate::kinematics::rotation(theta);
        -r * self.jacobian_inertia_inverse
            * Matrix4::from_diagonal(friction)
            * self.kinematics.pseudo_inverse
            * r.transpose()
    }

    /// The wheel disturbance seen through the design model, `dbar = R J M^-1 d`
    /// (sign of (15), docs/model.md §3).
    #[inline]
    pub fn design_disturbance(&self, theta: f64, wheel_disturbance: &Vector4<f64>) -> Vector3<f64> {
        self.applied_input(theta, wheel_disturbance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rotation;
    use approx::assert_relative_eq;

    fn model() -> RobotModel {
        RobotModel::new(RobotParameters::default()).unwrap()
    }

    #[test]
    fn inertia_is_symmetric_positive_definite_and_closed_form() {
        let m = model();
        let p = m.parameters;
        assert_relative_eq!(m.inertia, m.inertia.transpose(), epsilon = 1e-15);
        let eig = m.inertia.symmetric_eigenvalues();
        assert!(eig.iter().all(|&e| e > 0.0), "{eig}");
        // Closed form derived from J (wheel order of (12)):
        let r2 = p.wheel_radius * p.wheel_radius;
        let l = p.lever();
        let a = p.yaw_inertia * r2 / (16.0 * l * l);
        let b = p.mass * r2 / 8.0;
        let d = a + b + p.wheel_inertia;
        let expected = Matrix4::new(
            d,
            -a,
            b - a,
            a, //
            -a,
            d,
            a,
            b - a, //
            b - a,
            a,
            d,
            -a, //
            a,
            b - a,
            -a,
            d,
        );
        assert_relative_eq!(m.inertia, expected, epsilon = 1e-15);
        assert_relative_eq!(
            m.inertia * m.inertia_inverse,
            Matrix4::identity(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn printed_inertia_is_the_derived_one_with_wheels_three_and_four_swapped() {
        let m = model();
        let mut swap = Matrix4::<f64>::zeros();
        for (i, j) in [(0, 0), (1, 1), (2, 3), (3, 2)] {
            swap[(i, j)] = 1.0;
        }
        assert_relative_eq!(
            swap * m.printed_inertia() * swap,
            m.inertia,
            epsilon = 1e-15
        );
        assert!((m.printed_inertia() - m.inertia).abs().max() > 1e-4);
    }

    #[test]
    fn world_inertia_matches_definition() {
        let m = model();
        let p = m.parameters;
        let j = m.kinematics.pseudo_inverse;
        let mq = Matrix3::from_diagonal(&Vector3::new(p.mass, p.mass, p.yaw_inertia))
            + j.transpose() * j * p.wheel_inertia;
        assert_relative_eq!(
            mq,
            Matrix3::from_diagonal(&m.world_inertia),
            epsilon = 1e-10
        );
        assert_relative_eq!(
            m.world_inertia,
            Vector3::new(328.0, 328.0, 0.1 + 4.0 * 0.2 * 0.36 / 0.0025),
            epsilon = 1e-10
        );
    }

    #[test]
    fn design_model_coincides_with_rigid_body_model() {
        // J M^-1 = M_q^-1 J+^T exactly when M is derived from J.
        let m = model();
        let mq_inv = Matrix3::from_diagonal(&m.world_inertia.map(|v| 1.0 / v));
        assert_relative_eq!(
            m.jacobian_inertia_inverse,
            mq_inv * m.kinematics.pseudo_inverse.transpose(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn input_map_round_trips() {
        let m = model();
        for theta in [-2.0, 0.0, 0.4, 3.0] {
            let taubar = Vector3::new(0.3, -1.2, 0.7);
            let tau = m.wheel_torques(theta, &taubar);
            assert_relative_eq!(m.applied_input(theta, &tau), taubar, epsilon = 1e-12);
        }
    }

    #[test]
    fn drift_matches_matrix_form() {
        let m = model();
        let d = Vector4::new(0.3, 0.4, 0.35, 0.45);
        let qdot = Vector3::new(0.2, -0.5, 0.3);
        for theta in [0.0, 1.0, -2.5] {
            assert_relative_eq!(
                m.drift(theta, &d, &qdot),
                m.drift_matrix(theta, &d) * qdot,
                epsilon = 1e-14
            );
            let r = rotation(theta);
            let f = -r
                * m.jacobian_inertia_inverse
                * Matrix4::from_diagonal(&d)
                * m.kinematics.pseudo_inverse
                * r.transpose();
            assert_relative_eq!(m.drift_matrix(theta, &d), f, epsilon = 1e-14);
        }
    }
}
