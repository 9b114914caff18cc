//! Mecanum kinematics (10)-(14) with the rotation convention corrected.
//!
//! ```text
//! R(theta) = [[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]]    body -> world
//! qdot     = R(theta) qdot_r                               (10), corrected
//! qdot_r   = J w                                           (11)
//! J  = r/4 [[-1, 1, -1, 1], [1, 1, 1, 1], [1/L, -1/L, -1/L, 1/L]]     (12)
//! J+ = 1/r [[-1, 1, L], [1, 1, -L], [-1, 1, -L], [1, 1, L]]           (13)
//! w  = J+ R(theta)^T qdot                                  (14) with (10)
//! ```
//!
//! Correction (docs/model.md §2): the paper prints (10) as `qdot_r = R(theta) qdot`,
//! which turns the velocity the wrong way once `theta != 0`; this crate uses
//! the physical convention `qdot = R(theta) qdot_r` everywhere.

use nalgebra::{Matrix3, Matrix3x4, Matrix4x3, Vector3, Vector4};

use crate::RobotParameters;
use crate::real::Real;

/// `R(theta)`, the rotation from the body frame to the world frame.
///
/// ```
/// use mecanum_control::kinematics::rotation;
/// use nalgebra::Vector3;
/// // At heading +90 deg, body x_r is world +y.
/// let v = rotation(core::f64::consts::FRAC_PI_2) * Vector3::new(1.0, 0.0, 0.0);
/// assert!((v.y - 1.0).abs() < 1e-15 && v.x.abs() < 1e-15);
/// ```
#[inline]
pub fn rotation(theta: f64) -> Matrix3<f64> {
    let (s, c) = libm::sincos(theta);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// A heading `theta` with its sine and cosine, computed once: the closed loop
/// rotates by the same heading several times per evaluation (measurement,
/// input map (17), applied input, plant), and `sincos` is the costly part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heading<R: Real = f64> {
    /// `theta`, rad.
    pub theta: R,
    /// `sin theta`.
    pub sin: R,
    /// `cos theta`.
    pub cos: R,
}

impl<R: Real> Heading<R> {
    /// The heading `theta`.
    #[inline]
    pub fn new(theta: R) -> Self {
        let (sin, cos) = theta.sincos();
        Heading { theta, sin, cos }
    }

    /// `R(theta) v` without building the matrix.
    #[inline]
    pub fn rotate(&self, v: &Vector3<R>) -> Vector3<R> {
        let (s, c) = (self.sin, self.cos);
        Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    }

    /// `R(theta)^T v`.
    #[inline]
    pub fn rotate_back(&self, v: &Vector3<R>) -> Vector3<R> {
        let (s, c) = (self.sin, self.cos);
        Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
    }
}

/// Rotates a planar vector `(x, y, theta)` by `theta`: `R(theta) v` without
/// building the matrix.
#[inline]
pub fn rotate(theta: f64, v: &Vector3<f64>) -> Vector3<f64> {
    Heading::new(theta).rotate(v)
}

/// `R(theta)^T v`.
#[inline]
pub fn rotate_back(theta: f64, v: &Vector3<f64>) -> Vector3<f64> {
    Heading::new(theta).rotate_back(v)
}

/// The wheel Jacobian `J` (12) and its right inverse `J+` (13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MecanumKinematics<R: Real = f64> {
    /// `J`, wheel speeds (rad/s) to body velocity `(xdot_r, ydot_r, thetadot)`. Paper: Eq. (12).
    pub jacobian: Matrix3x4<R>,
    /// `J+ = J^T (J J^T)^-1`, body velocity to wheel speeds. Paper: Eq. (13).
    pub pseudo_inverse: Matrix4x3<R>,
}

impl MecanumKinematics {
    /// Builds `J` and `J+` from the robot geometry.
    pub fn new(p: &RobotParameters) -> Self {
        let r = p.wheel_radius;
        let l = p.lever();
        let jacobian = Matrix3x4::new(
            -1.0,
            1.0,
            -1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0 / l,
            -1.0 / l,
            -1.0 / l,
            1.0 / l,
        ) * (r / 4.0);
        let pseudo_inverse =
            Matrix4x3::new(-1.0, 1.0, l, 1.0, 1.0, -l, -1.0, 1.0, -l, 1.0, 1.0, l) * (1.0 / r);
        MecanumKinematics {
            jacobian,
            pseudo_inverse,
        }
    }
}

impl<R: Real> MecanumKinematics<R> {
    /// The same matrices in another float type (rounded to nearest).
    pub fn cast<S: Real>(&self) -> MecanumKinematics<S> {
        MecanumKinematics {
            jacobian: self.jacobian.map(|v| S::of(v.to_f64())),
            pseudo_inverse: self.pseudo_inverse.map(|v| S::of(v.to_f64())),
        }
    }

    /// Body velocity from wheel speeds, `qdot_r = J w`. Paper: Eq. (11).
    #[inline]
    pub fn body_velocity(&self, wheel_speeds: &Vector4<R>) -> Vector3<R> {
        self.jacobian * wheel_speeds
    }

    /// Wheel speeds from body velocity, `w = J+ qdot_r`. Paper: Eq. (14).
    #[inline]
    pub fn wheel_speeds_from_body(&self, body_velocity: &Vector3<R>) -> Vector4<R> {
        self.pseudo_inverse * body_velocity
    }

    /// World velocity from wheel speeds, `qdot = R(theta) J w`.
    #[inline]
    pub fn world_velocity(&self, theta: R, wheel_speeds: &Vector4<R>) -> Vector3<R> {
        self.world_velocity_at(&Heading::new(theta), wheel_speeds)
    }

    /// [`MecanumKinematics::world_velocity`] at a precomputed heading.
    #[inline]
    pub fn world_velocity_at(&self, heading: &Heading<R>, wheel_speeds: &Vector4<R>) -> Vector3<R> {
        heading.rotate(&self.body_velocity(wheel_speeds))
    }

    /// Wheel speeds from world velocity, `w = J+ R(theta)^T qdot`. Paper: Eq. (14) with (10) corrected.
    #[inline]
    pub fn wheel_speeds_from_world(&self, theta: R, world_velocity: &Vector3<R>) -> Vector4<R> {
        self.wheel_speeds_from_world_at(&Heading::new(theta), world_velocity)
    }

    /// [`MecanumKinematics::wheel_speeds_from_world`] at a precomputed heading.
    #[inline]
    pub fn wheel_speeds_from_world_at(
        &self,
        heading: &Heading<R>,
        world_velocity: &Vector3<R>,
    ) -> Vector4<R> {
        self.wheel_speeds_from_body(&heading.rotate_back(world_velocity))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn kin() -> (MecanumKinematics, RobotParameters) {
        let p = RobotParameters::default();
        (MecanumKinematics::new(&p), p)
    }

    #[test]
    fn right_inverse_is_identity() {
        let (k, _) = kin();
        assert_relative_eq!(
            k.jacobian * k.pseudo_inverse,
            Matrix3::identity(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn pseudo_inverse_is_moore_penrose() {
        let (k, _) = kin();
        let j = k.jacobian;
        let jjt_inv = (j * j.transpose()).try_inverse().unwrap();
        assert_relative_eq!(k.pseudo_inverse, j.transpose() * jjt_inv, epsilon = 1e-12);
    }

    #[test]
    fn null_space_is_one_one_minus_one_minus_one() {
        let (k, _) = kin();
        let n = k.jacobian * Vector4::new(1.0, 1.0, -1.0, -1.0);
        assert_relative_eq!(n, Vector3::zeros(), epsilon = 1e-15);
        // J has full row rank 3, so the null space is exactly one-dimensional.
        let svd = (k.jacobian * k.jacobian.transpose()).symmetric_eigenvalues();
        assert!(svd.iter().all(|&s| s > 1e-6));
    }

    #[test]
    fn pseudo_inverse_gram_is_diagonal() {
        let (k, p) = kin();
        let l = p.lever();
        let r2 = p.wheel_radius * p.wheel_radius;
        let expected = Matrix3::from_diagonal(&Vector3::new(4.0, 4.0, 4.0 * l * l)) / r2;
        assert_relative_eq!(
            k.pseudo_inverse.transpose() * k.pseudo_inverse,
            expected,
            epsilon = 1e-10
        );
    }

    #[test]
    fn heading_ninety_degrees_body_x_is_world_plus_y() {
        let (k, _) = kin();
        let theta = core::f64::consts::FRAC_PI_2;
        let w = k.wheel_speeds_from_body(&Vector3::new(1.0, 0.0, 0.0));
        let v = k.world_velocity(theta, &w);
        assert_relative_eq!(v, Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-14);
        assert_relative_eq!(
            rotation(theta) * Vector3::new(1.0, 0.0, 0.0),
            v,
            epsilon = 1e-14
        );
    }

    proptest! {
        #![proptest_config(crate::test_seed::seeded())]

        #[test]
        fn world_wheel_round_trip(theta in -10.0..10.0f64, vx in -5.0..5.0f64, vy in -5.0..5.0f64, w in -3.0..3.0f64) {
            let (k, _) = kin();
            let q = Vector3::new(vx, vy, w);
            let back = k.world_velocity(theta, &k.wheel_speeds_from_world(theta, &q));
            prop_assert!((back - q).norm() < 1e-12);
            prop_assert!((rotate(theta, &q) - rotation(theta) * q).norm() < 1e-12);
            prop_assert!((rotate_back(theta, &q) - rotation(theta).transpose() * q).norm() < 1e-12);
        }
    }
}
