//! A reference through time-stamped poses: one cubic spline per axis, so
//! that `q_d`, `qdot_d` and `qddot_d` are continuous, as the backstepping
//! controllers need (their virtual control (24) uses `qdot_d`, STSMC uses
//! `qddot_d`).
//!
//! On each interval `[t_k, t_k+1]` of length `h_k`, an axis is the cubic
//! `p(t) = a + b s + c s^2 + d s^3`, `s = t - t_k`, with the second
//! derivatives `m_k` at the knots solving the tridiagonal system
//!
//! ```text
//! h_{k-1} m_{k-1} + 2 (h_{k-1} + h_k) m_k + h_k m_{k+1}
//!     = 6 ((y_{k+1} - y_k) / h_k - (y_k - y_{k-1}) / h_{k-1})
//! ```
//!
//! closed by the boundary condition: *at rest* (clamped, `p' = 0` at both
//! ends, the default: the robot starts and stops) or *natural* (`p'' = 0`).
//! Before the first knot and after the last, the reference holds the end pose
//! still (a scenario's horizon must lie within the knots).

use mecanum_control::{Reference, ReferenceSample};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The end conditions of the spline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// Clamped: zero velocity at the first and the last knot.
    #[default]
    Rest,
    /// Zero acceleration at the first and the last knot.
    Natural,
}

/// One pose of a path: `(t, [x, y, theta])` (s, m, m, rad).
pub type Knot = (f64, [f64; 3]);

/// The fewest knots a path may have.
pub const MIN_KNOTS: usize = 4;

/// One axis: knot values and second derivatives.
#[derive(Clone, Debug, PartialEq)]
struct Axis {
    y: Vec<f64>,
    m: Vec<f64>,
}

/// A pose path through knots `(t_k, x_k, y_k, theta_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SplinePath {
    t: Vec<f64>,
    axes: [Axis; 3],
}

/// Why knots do not make a path: the 0-based knot and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct KnotError {
    /// The offending knot, if one is to blame.
    pub knot: Option<usize>,
    /// The offending column of that knot (`t`, `x`, `y`, `theta`), if one is to blame.
    pub column: Option<&'static str>,
    /// What is wrong.
    pub message: String,
}

impl SplinePath {
    /// The path through `knots` = `(t, [x, y, theta])`: at least
    /// [`MIN_KNOTS`], finite, times strictly increasing.
    pub fn new(knots: &[Knot], boundary: Boundary) -> Result<SplinePath, KnotError> {
        if knots.len() < MIN_KNOTS {
            return Err(KnotError {
                knot: None,
                column: None,
                message: format!(
                    "a path needs at least {MIN_KNOTS} poses for a cubic spline, got {}",
                    knots.len()
                ),
            });
        }
        for (k, (t, pose)) in knots.iter().enumerate() {
            let values = [*t, pose[0], pose[1], pose[2]];
            if let Some(c) = values.iter().position(|v| !v.is_finite()) {
                let column = ["t", "x", "y", "theta"][c];
                return Err(KnotError {
                    knot: Some(k),
                    column: Some(column),
                    message: format!(
                        "`{column}` = {} is not a finite number; t, x, y and theta must be finite",
                        values[c]
                    ),
                });
            }
            if k > 0 && !(*t > knots[k - 1].0) {
                return Err(KnotError {
                    knot: Some(k),
                    column: Some("t"),
                    message: format!(
                        "time {t} does not increase (previous pose at {})",
                        knots[k - 1].0
                    ),
                });
            }
        }
        let t: Vec<f64> = knots.iter().map(|k| k.0).collect();
        let axes = std::array::from_fn(|i| {
            let y: Vec<f64> = knots.iter().map(|k| k.1[i]).collect();
            let m = second_derivatives(&t, &y, boundary);
            Axis { y, m }
        });
        Ok(SplinePath { t, axes })
    }

    /// The first and last knot times, s.
    pub fn span(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }

    /// Number of knots.
    pub fn knots(&self) -> usize {
        self.t.len()
    }
}

/// The knots' second derivatives `m` of one axis (Thomas algorithm).
fn second_derivatives(t: &[f64], y: &[f64], boundary: Boundary) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    // Rows a_k m_{k-1} + b_k m_k + c_k m_{k+1} = r_k.
    let (mut a, mut b, mut c, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 1..n - 1 {
        a[k] = h[k - 1];
        b[k] = 2.0 * (h[k - 1] + h[k]);
        c[k] = h[k];
        r[k] = 6.0 * (slope[k] - slope[k - 1]);
    }
    match boundary {
        // p'(t_0) = 0: 2 h_0 m_0 + h_0 m_1 = 6 slope_0; likewise at the end.
        Boundary::Rest => {
            b[0] = 2.0 * h[0];
            c[0] = h[0];
            r[0] = 6.0 * slope[0];
            a[n - 1] = h[n - 2];
            b[n - 1] = 2.0 * h[n - 2];
            r[n - 1] = -6.0 * slope[n - 2];
        }
        Boundary::Natural => {
            b[0] = 1.0;
            b[n - 1] = 1.0;
        }
    }
    for k in 1..n {
        let w = a[k] / b[k - 1];
        b[k] -= w * c[k - 1];
        r[k] -= w * r[k - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = r[n - 1] / b[n - 1];
    for k in (0..n - 1).rev() {
        m[k] = (r[k] - c[k] * m[k + 1]) / b[k];
    }
    m
}

impl Reference for SplinePath {
    fn sample(&self, t: f64) -> ReferenceSample {
        let (t0, t1) = self.span();
        let mut pose = Vector3::zeros();
        let mut velocity = Vector3::zeros();
        let mut acceleration = Vector3::zeros();
        if t <= t0 || t >= t1 {
            // Outside the knots the end pose is held still.
            let end = if t <= t0 { 0 } else { self.t.len() - 1 };
            for (i, axis) in self.axes.iter().enumerate() {
                pose[i] = axis.y[end];
            }
            return ReferenceSample {
                pose,
                velocity,
                acceleration,
            };
        }
        let k = self
            .t
            .partition_point(|&tk| tk <= t)
            .saturating_sub(1)
            .min(self.t.len() - 2);
        for (i, axis) in self.axes.iter().enumerate() {
            let (p, v, a) = axis.eval(&self.t, k, t);
            pose[i] = p;
            velocity[i] = v;
            acceleration[i] = a;
        }
        ReferenceSample {
            pose,
            velocity,
            acceleration,
        }
    }
}

impl Axis {
    /// Value, first and second derivative at `t` on interval `k`.
    fn eval(&self, knots: &[f64], k: usize, t: f64) -> (f64, f64, f64) {
        let h = knots[k + 1] - knots[k];
        let (u, w) = ((knots[k + 1] - t) / h, (t - knots[k]) / h);
        let (m0, m1) = (self.m[k], self.m[k + 1]);
        let (y0, y1) = (self.y[k], self.y[k + 1]);
        let p = m0 * u * u * u * h * h / 6.0
            + m1 * w * w * w * h * h / 6.0
            + (y0 - m0 * h * h / 6.0) * u
            + (y1 - m1 * h * h / 6.0) * w;
        let v = -m0 * u * u * h / 2.0 + m1 * w * w * h / 2.0 + (y1 - y0) / h - (m1 - m0) * h / 6.0;
        let a = m0 * u + m1 * w;
        (p, v, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Knots of an analytic path, `x = sin t`, `y = t^2 / 10`, `theta = cos 0.5 t`.
    fn analytic(t: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
        (
            [t.sin(), t * t / 10.0, (0.5 * t).cos()],
            [t.cos(), t / 5.0, -0.5 * (0.5 * t).sin()],
            [-t.sin(), 0.2, -0.25 * (0.5 * t).cos()],
        )
    }

    #[test]
    fn derivatives_converge_to_an_analytic_path() {
        // With knots every h, a natural spline's value error falls as h^4,
        // its first derivative as h^3, its second as h^2 away from the ends.
        let errors = |h: f64| {
            let knots: Vec<(f64, [f64; 3])> = (0..=((10.0 / h) as usize))
                .map(|k| (k as f64 * h, analytic(k as f64 * h).0))
                .collect();
            let path = SplinePath::new(&knots, Boundary::Natural).unwrap();
            let mut worst = [0.0f64; 3];
            for j in 0..400 {
                let t = 3.0 + j as f64 * 0.01; // inside, away from the ends
                let s = path.sample(t);
                let (p, v, a) = analytic(t);
                for i in 0..3 {
                    worst[0] = worst[0].max((s.pose[i] - p[i]).abs());
                    worst[1] = worst[1].max((s.velocity[i] - v[i]).abs());
                    worst[2] = worst[2].max((s.acceleration[i] - a[i]).abs());
                }
            }
            worst
        };
        let (coarse, fine) = (errors(0.2), errors(0.1));
        assert!(
            fine[0] < 1e-4 && fine[1] < 1e-3 && fine[2] < 2e-2,
            "{fine:?}"
        );
        assert!(
            coarse[0] / fine[0] > 10.0,
            "value order: {coarse:?} vs {fine:?}"
        );
        assert!(
            coarse[1] / fine[1] > 5.0,
            "velocity order: {coarse:?} vs {fine:?}"
        );
        assert!(
            coarse[2] / fine[2] > 3.0,
            "acceleration order: {coarse:?} vs {fine:?}"
        );
    }

    #[test]
    fn the_spline_is_continuous_and_passes_through_its_knots() {
        let knots = [
            (0.0, [0.0, 0.0, 0.0]),
            (1.0, [1.0, 0.5, 0.2]),
            (2.5, [1.5, 2.0, 0.1]),
            (4.0, [3.0, 2.0, -0.3]),
            (5.0, [3.5, 1.0, 0.0]),
        ];
        for boundary in [Boundary::Rest, Boundary::Natural] {
            let path = SplinePath::new(&knots, boundary).unwrap();
            for (t, pose) in knots {
                let s = path.sample(t);
                for i in 0..3 {
                    assert!((s.pose[i] - pose[i]).abs() < 1e-12, "{boundary:?} {t}");
                }
            }
            for &(tk, _) in &knots[1..knots.len() - 1] {
                let (l, r) = (path.sample(tk - 1e-9), path.sample(tk + 1e-9));
                for i in 0..3 {
                    assert!((l.velocity[i] - r.velocity[i]).abs() < 1e-6);
                    assert!((l.acceleration[i] - r.acceleration[i]).abs() < 1e-6);
                }
            }
        }
        // At rest: zero velocity at both ends.
        let path = SplinePath::new(&knots, Boundary::Rest).unwrap();
        for t in [1e-12, 5.0 - 1e-12] {
            assert!(path.sample(t).velocity.norm() < 1e-9, "{t}");
        }
    }

    #[test]
    fn bad_knots_are_refused_naming_the_knot() {
        let ok = (0.0, [0.0; 3]);
        assert!(SplinePath::new(&[ok, (1.0, [0.0; 3]), (2.0, [0.0; 3])], Boundary::Rest).is_err());
        let e = SplinePath::new(
            &[ok, (1.0, [0.0; 3]), (1.0, [0.0; 3]), (2.0, [0.0; 3])],
            Boundary::Rest,
        )
        .unwrap_err();
        assert_eq!(e.knot, Some(2));
        let e = SplinePath::new(
            &[
                ok,
                (1.0, [f64::NAN, 0.0, 0.0]),
                (2.0, [0.0; 3]),
                (3.0, [0.0; 3]),
            ],
            Boundary::Rest,
        )
        .unwrap_err();
        assert_eq!(e.knot, Some(1));
    }
}
