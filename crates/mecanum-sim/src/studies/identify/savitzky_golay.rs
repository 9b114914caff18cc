//! A Savitzky-Golay smoother and differentiator on an even time grid.
//!
//! At each sample a cubic is fitted by least squares to the `2k + 1`
//! samples around it; its value, slope and curvature at the centre are the
//! smoothed signal and its first two derivatives. Each is a fixed weighted
//! sum of the window (`c_d . y / h^d`), so the same filter applied to every
//! signal of a linear equation keeps the equation: the torques are smoothed
//! with the weights that smooth the velocities. The `k` samples at each end
//! have no centred window and are not used.

use nalgebra::{DMatrix, DVector};

/// The polynomial's degree: a cubic, exact for the second derivative of
/// any quadratic and unbiased for the first of a cubic.
pub const DEGREE: usize = 3;

/// The fewest samples in a window: `2 DEGREE + 1`.
pub const MIN_WINDOW: usize = 2 * DEGREE + 1;

/// A centred Savitzky-Golay filter of `2 half_width + 1` samples spaced `step` s.
#[derive(Clone, Debug, PartialEq)]
pub struct SavitzkyGolay {
    /// `k`: samples on each side of the centre.
    pub half_width: usize,
    /// The sample spacing, s.
    pub step: f64,
    /// Weights of the smoothed value, the first and the second derivative,
    /// each `2k + 1` long, the derivatives' already divided by `step^d`.
    weights: [Vec<f64>; 3],
}

impl SavitzkyGolay {
    /// The filter of `2 half_width + 1` samples (at least [`MIN_WINDOW`]).
    pub fn new(half_width: usize, step: f64) -> Self {
        let k = half_width.max(DEGREE);
        let n = 2 * k + 1;
        // Vandermonde matrix in sample units, V[j][p] = (j - k)^p.
        let v = DMatrix::from_fn(n, DEGREE + 1, |j, p| (j as f64 - k as f64).powi(p as i32));
        let gram = v.transpose() * &v;
        let inverse = gram
            .try_inverse()
            .expect("a Vandermonde Gram matrix is invertible");
        // Row p of (V^T V)^-1 V^T gives the polynomial's coefficient a_p.
        let projection = inverse * v.transpose();
        let row = |p: usize, scale: f64| -> Vec<f64> {
            (0..n).map(|j| projection[(p, j)] * scale).collect()
        };
        let weights = [row(0, 1.0), row(1, 1.0 / step), row(2, 2.0 / (step * step))];
        SavitzkyGolay {
            half_width: k,
            step,
            weights,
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

    /// The `derivative`-th derivative (0, 1 or 2) of `signal` at sample
    /// `centre` (`half_width <= centre < len - half_width`).
    #[inline]
    pub fn at(&self, signal: &[f64], centre: usize, derivative: usize) -> f64 {
        let start = centre - self.half_width;
        self.weights[derivative]
            .iter()
            .zip(&signal[start..start + self.samples()])
            .map(|(c, y)| c * y)
            .sum()
    }

    /// [`SavitzkyGolay::at`] at every centred sample: `signal.len() - 2k` values.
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
    fn a_cubic_is_smoothed_and_differentiated_exactly() {
        let h = 0.01;
        let y: Vec<f64> = (0..200)
            .map(|i| {
                let t = i as f64 * h;
                1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t
            })
            .collect();
        let sg = SavitzkyGolay::new(10, h);
        let t = 50.0 * h;
        assert!((sg.at(&y, 50, 0) - (1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t)).abs() < 1e-9);
        assert!((sg.at(&y, 50, 1) - (2.0 - 6.0 * t + 1.5 * t * t)).abs() < 1e-8);
        assert!((sg.at(&y, 50, 2) - (-6.0 + 3.0 * t)).abs() < 1e-6);
    }

    #[test]
    fn noise_falls_with_the_window() {
        // Alternating +-1 noise: the wider window passes less of it.
        let y: Vec<f64> = (0..400)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let narrow = SavitzkyGolay::new(3, 0.001).at(&y, 200, 1).abs();
        let wide = SavitzkyGolay::new(30, 0.001).at(&y, 200, 1).abs();
        assert!(wide < narrow / 10.0, "{wide} vs {narrow}");
    }
}
