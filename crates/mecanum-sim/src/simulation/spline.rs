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
//!
//! A cubic spline can overshoot between knots: through `y = 0, 0, 1, 1` it
//! dips below 0 and rises above 1. `interpolation = "pchip"` chooses the
//! shape-preserving piecewise cubic Hermite interpolant instead (Fritsch and
//! Carlson, *Monotone piecewise cubic interpolation*, SIAM J. Numer. Anal.
//! 17 (1980); the slopes of SciPy's `PchipInterpolator`): on each interval
//!
//! ```text
//! p(t) = h00(s) y_k + h10(s) h_k d_k + h01(s) y_k+1 + h11(s) h_k d_k+1,  s = (t - t_k) / h_k
//! ```
//!
//! with the Hermite basis `h00 = 2s^3 - 3s^2 + 1`, `h10 = s^3 - 2s^2 + s`,
//! `h01 = -2s^3 + 3s^2`, `h11 = s^3 - s^2` and slopes `d_k` that are 0 where
//! the data turn (`delta_k-1 delta_k <= 0`, `delta_k = (y_k+1 - y_k) / h_k`)
//! and otherwise the weighted harmonic mean
//! `(w1 + w2) / (w1 / delta_k-1 + w2 / delta_k)`, `w1 = 2 h_k + h_k-1`,
//! `w2 = h_k + 2 h_k-1`. It never leaves the range of two neighbouring
//! knots, so flat stretches stay flat; the price is that `qddot_d` is only
//! piecewise continuous (it jumps at the knots), which STSMC's feedforward
//! of `qddot_d` sees as steps. At rest its end slopes are 0; `natural`
//! takes SciPy's three-point end slopes.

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

/// How a path is drawn between its knots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// A cubic spline: `q_d`, `qdot_d`, `qddot_d` continuous; may overshoot.
    #[default]
    Cubic,
    /// Shape-preserving piecewise cubic Hermite: no overshoot, `qddot_d`
    /// jumps at the knots.
    Pchip,
}

/// One pose of a path: `(t, [x, y, theta])` (s, m, m, rad).
pub type Knot = (f64, [f64; 3]);

/// The fewest knots a path may have.
pub const MIN_KNOTS: usize = 4;

/// One axis: knot values and what shapes the curve between them.
#[derive(Clone, Debug, PartialEq)]
struct Axis {
    y: Vec<f64>,
    curve: Curve,
}

/// The curve of one axis between its knots.
#[derive(Clone, Debug, PartialEq)]
enum Curve {
    /// A cubic spline by its second derivatives at the knots.
    Cubic { m: Vec<f64> },
    /// A Hermite cubic by its first derivatives at the knots.
    Hermite { d: Vec<f64> },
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
    pub fn new(
        knots: &[Knot],
        boundary: Boundary,
        interpolation: Interpolation,
    ) -> Result<SplinePath, KnotError> {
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
            let curve = match interpolation {
                Interpolation::Cubic => Curve::Cubic {
                    m: second_derivatives(&t, &y, boundary),
                },
                Interpolation::Pchip => Curve::Hermite {
                    d: pchip_slopes(&t, &y, boundary),
                },
            };
            Axis { y, curve }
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

    /// The poses `[x, y, theta]` the path passes through, in time order.
    pub fn knot_poses(&self) -> Vec<[f64; 3]> {
        (0..self.t.len())
            .map(|k| std::array::from_fn(|i| self.axes[i].y[k]))
            .collect()
    }
}

/// The shape-preserving slopes `d` of one axis at its knots (Fritsch and
/// Carlson; the module's documentation has the formulas).
fn pchip_slopes(t: &[f64], y: &[f64], boundary: Boundary) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        let (a, b) = (delta[k - 1], delta[k]);
        if a * b > 0.0 {
            let (w1, w2) = (2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]);
            d[k] = (w1 + w2) / (w1 / a + w2 / b);
        }
    }
    if boundary == Boundary::Natural {
        d[0] = pchip_end(h[0], h[1], delta[0], delta[1]);
        d[n - 1] = pchip_end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    }
    d
}

/// The three-point end slope of a PCHIP, kept shape-preserving: 0 if its
/// sign differs from the end interval's, at most 3 times that interval's
/// slope where the data turn next to the end.
fn pchip_end(h0: f64, h1: f64, delta0: f64, delta1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * delta0 - h0 * delta1) / (h0 + h1);
    if d.signum() != delta0.signum() || delta0 == 0.0 {
        0.0
    } else if delta0.signum() != delta1.signum() && d.abs() > 3.0 * delta0.abs() {
        3.0 * delta0
    } else {
        d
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
        let (y0, y1) = (self.y[k], self.y[k + 1]);
        let m = match &self.curve {
            Curve::Cubic { m } => m,
            Curve::Hermite { d } => {
                return hermite(h, (t - knots[k]) / h, (y0, y1), (d[k], d[k + 1]));
            }
        };
        let (u, w) = ((knots[k + 1] - t) / h, (t - knots[k]) / h);
        let (m0, m1) = (m[k], m[k + 1]);
        let p = m0 * u * u * u * h * h / 6.0
            + m1 * w * w * w * h * h / 6.0
            + (y0 - m0 * h * h / 6.0) * u
            + (y1 - m1 * h * h / 6.0) * w;
        let v = -m0 * u * u * h / 2.0 + m1 * w * w * h / 2.0 + (y1 - y0) / h - (m1 - m0) * h / 6.0;
        let a = m0 * u + m1 * w;
        (p, v, a)
    }
}

/// Value, first and second derivative of the cubic Hermite of an interval
/// of length `h` at `s` in `[0, 1]`, with end values `y` and slopes `d`.
fn hermite(h: f64, s: f64, (y0, y1): (f64, f64), (d0, d1): (f64, f64)) -> (f64, f64, f64) {
    let (s2, s3) = (s * s, s * s * s);
    let p = (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * h * d0
        + (-2.0 * s3 + 3.0 * s2) * y1
        + (s3 - s2) * h * d1;
    let v = (6.0 * s2 - 6.0 * s) / h * y0
        + (3.0 * s2 - 4.0 * s + 1.0) * d0
        + (-6.0 * s2 + 6.0 * s) / h * y1
        + (3.0 * s2 - 2.0 * s) * d1;
    let a = (12.0 * s - 6.0) / (h * h) * y0
        + (6.0 * s - 4.0) / h * d0
        + (-12.0 * s + 6.0) / (h * h) * y1
        + (6.0 * s - 2.0) / h * d1;
    (p, v, a)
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
            let path = SplinePath::new(&knots, Boundary::Natural, Interpolation::Cubic).unwrap();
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
            let path = SplinePath::new(&knots, boundary, Interpolation::Cubic).unwrap();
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
        let path = SplinePath::new(&knots, Boundary::Rest, Interpolation::Cubic).unwrap();
        for t in [1e-12, 5.0 - 1e-12] {
            assert!(path.sample(t).velocity.norm() < 1e-9, "{t}");
        }
    }

    #[test]
    fn bad_knots_are_refused_naming_the_knot() {
        let ok = (0.0, [0.0; 3]);
        assert!(
            SplinePath::new(
                &[ok, (1.0, [0.0; 3]), (2.0, [0.0; 3])],
                Boundary::Rest,
                Interpolation::Cubic
            )
            .is_err()
        );
        let e = SplinePath::new(
            &[ok, (1.0, [0.0; 3]), (1.0, [0.0; 3]), (2.0, [0.0; 3])],
            Boundary::Rest,
            Interpolation::Cubic,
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
            Interpolation::Cubic,
        )
        .unwrap_err();
        assert_eq!(e.knot, Some(1));
    }

    /// Issue 22: a waypoint path at y = 0, 0, 1, 1, 0, 0 dipped to y < 0
    /// between two points at y = 0 with the cubic spline.
    fn step_knots() -> Vec<Knot> {
        [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]
            .iter()
            .enumerate()
            .map(|(k, &y)| (2.0 * k as f64, [k as f64, y, 0.5 * k as f64]))
            .collect()
    }

    #[test]
    fn pchip_never_leaves_the_range_of_neighbouring_knots_where_the_cubic_overshoots() {
        let knots = step_knots();
        for boundary in [Boundary::Rest, Boundary::Natural] {
            let cubic = SplinePath::new(&knots, boundary, Interpolation::Cubic).unwrap();
            let pchip = SplinePath::new(&knots, boundary, Interpolation::Pchip).unwrap();
            let mut cubic_overshoot = 0.0f64;
            for j in 0..=1000 {
                let t = 10.0 * j as f64 / 1000.0;
                let k = ((t / 2.0).floor() as usize).min(knots.len() - 2);
                let (lo, hi) = (
                    knots[k].1[1].min(knots[k + 1].1[1]),
                    knots[k].1[1].max(knots[k + 1].1[1]),
                );
                let y = pchip.sample(t).pose[1];
                assert!(
                    y >= lo - 1e-15 && y <= hi + 1e-15,
                    "{boundary:?}: y({t}) = {y} outside [{lo}, {hi}]"
                );
                let c = cubic.sample(t).pose[1];
                cubic_overshoot = cubic_overshoot.max(lo - c).max(c - hi);
            }
            // The cubic spline does overshoot (so the test means something).
            assert!(cubic_overshoot > 0.01, "{boundary:?}: {cubic_overshoot}");
        }
    }

    #[test]
    fn pchip_passes_through_its_knots_with_continuous_slope_and_consistent_derivatives() {
        let knots = step_knots();
        let path = SplinePath::new(&knots, Boundary::Natural, Interpolation::Pchip).unwrap();
        for (t, pose) in &knots {
            let s = path.sample(*t + 1e-12);
            for i in 0..3 {
                assert!((s.pose[i] - pose[i]).abs() < 1e-9, "knot {t} axis {i}");
            }
        }
        let eps = 1e-6;
        for j in 1..200 {
            let t = 10.0 * j as f64 / 200.0 + 1e-3;
            let (a, b, c) = (path.sample(t - eps), path.sample(t), path.sample(t + eps));
            for i in 0..3 {
                let v = (c.pose[i] - a.pose[i]) / (2.0 * eps);
                assert!(
                    (v - b.velocity[i]).abs() < 1e-5,
                    "t {t} axis {i}: {v} vs {}",
                    b.velocity[i]
                );
                let acc = (c.velocity[i] - a.velocity[i]) / (2.0 * eps);
                assert!((acc - b.acceleration[i]).abs() < 1e-4, "t {t} axis {i}");
            }
        }
        // The slope is continuous across a knot (the acceleration may jump).
        for (t, _) in &knots[1..knots.len() - 1] {
            let (before, after) = (path.sample(t - 1e-9), path.sample(t + 1e-9));
            assert!((before.velocity - after.velocity).norm() < 1e-6, "at {t}");
        }
        // At rest, the ends do not move.
        let rest = SplinePath::new(&knots, Boundary::Rest, Interpolation::Pchip).unwrap();
        assert!(rest.sample(1e-9).velocity.norm() < 1e-6);
    }
}
