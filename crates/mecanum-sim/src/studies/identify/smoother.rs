//! A smoothing differentiator that keeps the equations of motion: every
//! signal is convolved with one smooth kernel `g`, its derivatives with the
//! kernel's derivatives.
//!
//! Filtering `x` with `g` on `[-T, T]`, `x_f(t) = int g(s) x(t + s) ds`,
//! and integrating by parts,
//!
//! ```text
//! int g(s) x'(t + s) ds  = -int g'(s)  x(t + s) ds
//! int g(s) x''(t + s) ds =  int g''(s) x(t + s) ds      (g(+-T) = g'(+-T) = 0)
//! ```
//!
//! so the filtered derivative *is* the derivative of the filtered signal:
//! a linear equation `M wdot + D w = tau` holds between the filtered
//! signals exactly, whatever the window, and the window trades only noise
//! against the motion's bandwidth, not bias. (A Savitzky-Golay filter's
//! slope is not the derivative of its smoothed signal: with a wide window
//! on a fast motion the two sides of the equation see different filters,
//! and the fit is biased.) The kernel is the squared Hann window, `g(s) =
//! ((1 + cos(pi s / T)) / 2)^2`, which vanishes with its first two
//! derivatives at both ends, so the identities hold for the sums too; the sums are the
//! trapezoid rule on the samples, normalised so that the smoothed value of
//! a constant is that constant. The `k` samples at each end have no centred
//! window and are not used.

use nalgebra::DVector;

/// The fewest samples in a window.
pub const MIN_WINDOW: usize = 7;

/// A centred squared-Hann-kernel filter of `2 half_width + 1` samples spaced `step` s.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoother {
    /// `k`: samples on each side of the centre.
    pub half_width: usize,
    /// The sample spacing, s.
    pub step: f64,
    /// Weights of the smoothed value, the first and the second derivative,
    /// each `2k + 1` long.
    weights: [Vec<f64>; 3],
}

impl Smoother {
    /// The filter of `2 half_width + 1` samples (at least [`MIN_WINDOW`]).
    pub fn new(half_width: usize, step: f64) -> Self {
        let k = half_width.max(MIN_WINDOW / 2);
        let span = k as f64 * step; // T
        let pi = core::f64::consts::PI;
        let offsets: Vec<f64> = (0..=2 * k).map(|j| (j as f64 - k as f64) * step).collect();
        // g = ((1 + cos u) / 2)^2, u = pi s / T: g, g' and g'' all vanish
        // at the window's ends, so the trapezoid rule (plain sums) is
        // accurate to far beyond the samples' spacing.
        let u = |s: f64| pi * s / span;
        let g: Vec<f64> = offsets
            .iter()
            .map(|&s| (0.5 * (1.0 + u(s).cos())).powi(2))
            .collect();
        let total: f64 = g.iter().sum::<f64>() * step;
        let norm = step / total;
        let smooth = g.iter().map(|v| v * norm).collect();
        // -g'(s) and g''(s), with the same step and normalisation.
        let slope = offsets
            .iter()
            .map(|&s| pi / (2.0 * span) * (1.0 + u(s).cos()) * u(s).sin() * norm)
            .collect();
        let mut curvature: Vec<f64> = offsets
            .iter()
            .map(|&s| -pi * pi / (2.0 * span * span) * (u(s).cos() + (2.0 * u(s)).cos()) * norm)
            .collect();
        // The second derivative's weights sum to zero to the last bit, so a
        // pose far from the origin reads no acceleration.
        let mean = curvature.iter().sum::<f64>() / curvature.len() as f64;
        for c in &mut curvature {
            *c -= mean;
        }
        Smoother {
            half_width: k,
            step,
            weights: [smooth, slope, curvature],
        }
    }

    /// The window's length in samples.
    pub fn samples(&self) -> usize {
        2 * self.half_width + 1
    }

    /// The window's span, s.
    pub fn span(&self) -> f64 {
        (self.samples() - 1) as f64 * self.step
    }

    /// The filtered `derivative`-th derivative (0, 1 or 2) of `signal` at
    /// sample `centre` (`half_width <= centre < len - half_width`).
    #[inline]
    pub fn at(&self, signal: &[f64], centre: usize, derivative: usize) -> f64 {
        let start = centre - self.half_width;
        self.weights[derivative]
            .iter()
            .zip(&signal[start..start + self.samples()])
            .map(|(c, y)| c * y)
            .sum()
    }

    /// How much white noise of unit variance on the signal puts on its
    /// filtered `derivative`-th derivative: the variance `sum c_j^2`.
    pub fn noise_gain(&self, derivative: usize) -> f64 {
        self.weights[derivative].iter().map(|c| c * c).sum()
    }

    /// [`Smoother::at`] at every centred sample: `signal.len() - 2k` values.
    pub fn apply(&self, signal: &[f64], derivative: usize) -> DVector<f64> {
        let k = self.half_width;
        let n = signal.len().saturating_sub(2 * k);
        DVector::from_fn(n, |i, _| self.at(signal, i + k, derivative))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filtered_derivative_is_the_derivative_of_the_filtered_signal() {
        // x = sin(3 t): filtered, then differentiated by central differences,
        // against the filtered derivative.
        let h = 0.001;
        let x: Vec<f64> = (0..4000).map(|i| (3.0 * i as f64 * h).sin()).collect();
        let f = Smoother::new(300, h);
        let i = 2000;
        let numeric = (f.at(&x, i + 1, 0) - f.at(&x, i - 1, 0)) / (2.0 * h);
        assert!(
            (f.at(&x, i, 1) - numeric).abs() < 1e-5,
            "{} vs {numeric}",
            f.at(&x, i, 1)
        );
        let numeric2 = (f.at(&x, i + 1, 0) - 2.0 * f.at(&x, i, 0) + f.at(&x, i - 1, 0)) / (h * h);
        assert!(
            (f.at(&x, i, 2) - numeric2).abs() < 1e-4 * numeric2.abs(),
            "{} vs {numeric2}",
            f.at(&x, i, 2)
        );
        // A constant passes; a line's slope is exact and it has no
        // curvature, however far from the origin.
        let line: Vec<f64> = (0..1000).map(|i| 1e3 + 0.5 * i as f64 * h).collect();
        let f = Smoother::new(50, h);
        assert!((f.at(&line, 500, 0) - line[500]).abs() < 1e-9);
        assert!((f.at(&line, 500, 1) - 0.5).abs() < 1e-6);
        assert!(f.at(&line, 500, 2).abs() < 1e-6, "{}", f.at(&line, 500, 2));
    }

    #[test]
    fn noise_falls_with_the_window() {
        let y: Vec<f64> = (0..400)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let narrow = Smoother::new(3, 0.001).at(&y, 200, 1).abs();
        let wide = Smoother::new(30, 0.001).at(&y, 200, 1).abs();
        assert!(wide < narrow / 10.0, "{wide} vs {narrow}");
    }
}
