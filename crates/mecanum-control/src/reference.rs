//! Reference trajectories: the paper's lemniscate (48), a circle, a constant pose.

use nalgebra::Vector3;

/// A reference sample: desired pose and its exact first and second time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSample<R: crate::real::Real = f64> {
    /// `q_d = (x_d, y_d, theta_d)`, (m, m, rad).
    pub pose: Vector3<R>,
    /// `qdot_d`, (m/s, m/s, rad/s).
    pub velocity: Vector3<R>,
    /// `qddot_d`, (m/s^2, m/s^2, rad/s^2).
    pub acceleration: Vector3<R>,
}

impl<R: crate::real::Real> ReferenceSample<R> {
    /// The same sample in another float type (rounded to nearest): a
    /// reference computed in `f64` for a controller in `f32`.
    pub fn cast<S: crate::real::Real>(&self) -> ReferenceSample<S> {
        let cast = |v: &Vector3<R>| v.map(|x| S::of(x.to_f64()));
        ReferenceSample {
            pose: cast(&self.pose),
            velocity: cast(&self.velocity),
            acceleration: cast(&self.acceleration),
        }
    }
}

/// A trajectory to track, sampled at any time.
pub trait Reference {
    /// The pose, velocity and acceleration at time `t` (s).
    fn sample(&self, t: f64) -> ReferenceSample;
}

/// One sinusoidal coordinate `a cos(w t)` or `a sin(w t)` with its derivatives.
#[inline]
fn harmonic(amplitude: f64, omega: f64, t: f64, cosine: bool) -> (f64, f64, f64) {
    let (s, c) = libm::sincos(omega * t);
    if cosine {
        (
            amplitude * c,
            -amplitude * omega * s,
            -amplitude * omega * omega * c,
        )
    } else {
        (
            amplitude * s,
            amplitude * omega * c,
            -amplitude * omega * omega * s,
        )
    }
}

/// The paper's figure-eight: `x_d = A_x cos(w_x t)`, `y_d = A_y sin(w_y t)`,
/// `theta_d = A_theta sin(w_theta t)`. Paper: Eq. (48) (defaults 5, 0.1; 2.5, 0.2; 2, 0.1).
///
/// ```
/// use mecanum_control::{Lemniscate, Reference};
/// let s = Lemniscate::default().sample(0.0);
/// assert_eq!(s.pose.x, 5.0);
/// assert!((s.velocity.y - 0.5).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Lemniscate {
    /// `A_x`, m (5).
    pub x_amplitude: f64,
    /// `w_x`, rad/s (0.1).
    pub x_frequency: f64,
    /// `A_y`, m (2.5).
    pub y_amplitude: f64,
    /// `w_y`, rad/s (0.2).
    pub y_frequency: f64,
    /// `A_theta`, rad (2).
    pub theta_amplitude: f64,
    /// `w_theta`, rad/s (0.1).
    pub theta_frequency: f64,
}

impl Default for Lemniscate {
    fn default() -> Self {
        Lemniscate {
            x_amplitude: 5.0,
            x_frequency: 0.1,
            y_amplitude: 2.5,
            y_frequency: 0.2,
            theta_amplitude: 2.0,
            theta_frequency: 0.1,
        }
    }
}

impl Reference for Lemniscate {
    fn sample(&self, t: f64) -> ReferenceSample {
        let x = harmonic(self.x_amplitude, self.x_frequency, t, true); // (48)
        let y = harmonic(self.y_amplitude, self.y_frequency, t, false);
        let th = harmonic(self.theta_amplitude, self.theta_frequency, t, false);
        ReferenceSample {
            pose: Vector3::new(x.0, y.0, th.0),
            velocity: Vector3::new(x.1, y.1, th.1),
            acceleration: Vector3::new(x.2, y.2, th.2),
        }
    }
}

/// A circle `centre + radius (cos(w t), sin(w t))` with heading
/// `theta_d = theta_0 + yaw_rate t`. Not from the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct Circle {
    /// Centre `(x, y)`, m.
    pub centre: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// Angular rate along the circle, rad/s.
    pub angular_rate: f64,
    /// Initial heading `theta_0`, rad (default 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub initial_heading: f64,
    /// Constant heading rate, rad/s (default 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub yaw_rate: f64,
}

impl Reference for Circle {
    fn sample(&self, t: f64) -> ReferenceSample {
        let x = harmonic(self.radius, self.angular_rate, t, true);
        let y = harmonic(self.radius, self.angular_rate, t, false);
        ReferenceSample {
            pose: Vector3::new(
                self.centre[0] + x.0,
                self.centre[1] + y.0,
                self.initial_heading + self.yaw_rate * t,
            ),
            velocity: Vector3::new(x.1, y.1, self.yaw_rate),
            acceleration: Vector3::new(x.2, y.2, 0.0),
        }
    }
}

/// A constant pose (regulation). Not from the paper.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ConstantPose {
    /// The pose to hold `(x, y, theta)`, (m, m, rad).
    pub pose: [f64; 3],
}

impl Reference for ConstantPose {
    fn sample(&self, _t: f64) -> ReferenceSample {
        ReferenceSample {
            pose: Vector3::from(self.pose),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
        }
    }
}

/// Any of the built-in references, for configuration from a file.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, rename_all = "snake_case")
)]
pub enum AnyReference {
    /// [`Lemniscate`].
    Lemniscate(Lemniscate),
    /// [`Circle`].
    Circle(Circle),
    /// [`ConstantPose`].
    Constant(ConstantPose),
}

impl Reference for AnyReference {
    #[inline]
    fn sample(&self, t: f64) -> ReferenceSample {
        match self {
            AnyReference::Lemniscate(r) => r.sample(t),
            AnyReference::Circle(r) => r.sample(t),
            AnyReference::Constant(r) => r.sample(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(r: &impl Reference) {
        let h = 1e-4;
        for k in 0..50 {
            let t = k as f64 * 1.37;
            let a = r.sample(t - h);
            let b = r.sample(t + h);
            let s = r.sample(t);
            let v = (b.pose - a.pose) / (2.0 * h);
            let acc = (b.velocity - a.velocity) / (2.0 * h);
            assert!((v - s.velocity).norm() < 1e-7, "velocity at {t}");
            assert!((acc - s.acceleration).norm() < 1e-7, "acceleration at {t}");
        }
    }

    #[test]
    fn lemniscate_derivatives_match_finite_differences() {
        check_derivatives(&Lemniscate::default());
        let s = Lemniscate::default().sample(0.0);
        assert_eq!(s.pose, Vector3::new(5.0, 0.0, 0.0));
    }

    #[test]
    fn circle_derivatives_match_finite_differences() {
        check_derivatives(&Circle {
            centre: [1.0, -2.0],
            radius: 1.5,
            angular_rate: 0.4,
            initial_heading: 0.3,
            yaw_rate: 0.2,
        });
    }

    #[test]
    fn constant_pose_is_still() {
        let r = ConstantPose {
            pose: [1.0, 2.0, 3.0],
        };
        check_derivatives(&r);
        assert_eq!(r.sample(7.0).pose, Vector3::new(1.0, 2.0, 3.0));
    }
}
