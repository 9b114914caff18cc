//! Weighted least squares on the rows of [`crate::studies::identify::equations`],
//! with a covariance that allows for residuals correlated over time.
//!
//! Each equation group is weighted by the inverse square of its own
//! residual (two passes). The normal equations are solved after scaling
//! every column to unit diagonal, by SVD: a direction whose singular value
//! is below `1e-9` of the largest is one the log does not determine, and
//! the parameters in it are returned as such rather than as a small
//! variance. The residuals of neighbouring samples are correlated (the
//! filter's window, and the model's own errors), so the covariance is the
//! sandwich `N^-1 S N^-1` with `S` summed over blocks of consecutive
//! samples (batch means), not `sigma^2 N^-1`.

use nalgebra::{DMatrix, DVector};

use crate::studies::identify::equations::Row;
use crate::studies::identify::parameter::COUNT;

/// The smallest singular value, relative to the largest, of a determined
/// direction (after column scaling).
pub const RANK_TOLERANCE: f64 = 1e-9;

/// A weighted fit.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedFit {
    /// Every parameter, the fixed ones at their values.
    pub theta: [f64; COUNT],
    /// The covariance of the free parameters (zero for the fixed ones).
    pub covariance: DMatrix<f64>,
    /// The free parameters in a direction the log does not determine.
    pub undetermined: Vec<usize>,
    /// Each group's residual, RMS.
    pub residual_rms: Vec<f64>,
    /// Each group's torque side, RMS.
    pub torque_rms: Vec<f64>,
    /// `sum w r^2 / sum w b^2`: the share of the weighted torque side the
    /// model leaves unexplained.
    pub unexplained: f64,
    /// The scaled normal matrix's smallest over largest singular value.
    pub conditioning: f64,
}

/// Fits the `free` parameters (indices), the others held at `fixed`; blocks
/// of `block` consecutive samples give the covariance.
pub fn fit(
    rows: &[Row],
    groups: usize,
    free: &[usize],
    fixed: &[f64; COUNT],
    block: usize,
) -> WeightedFit {
    let torque_rms = group_rms(rows, groups, |row| row.b);
    let first: Vec<f64> = torque_rms.iter().map(|&s| weight_of(s)).collect();
    let (theta, _) = solve(rows, free, fixed, &first);
    let residual = |theta: &[f64; COUNT], row: &Row| {
        row.b - row.a.iter().zip(theta).map(|(a, t)| a * t).sum::<f64>()
    };
    let residual_rms = group_rms(rows, groups, |row| residual(&theta, row));
    let weights: Vec<f64> = residual_rms.iter().map(|&s| weight_of(s)).collect();
    let (theta, solution) = solve(rows, free, fixed, &weights);
    let residual_rms = group_rms(rows, groups, |row| residual(&theta, row));
    // The sandwich covariance over blocks of samples.
    let f = free.len();
    let mut meat = DMatrix::<f64>::zeros(f, f);
    let mut score = DVector::<f64>::zeros(f);
    let mut current = rows.first().map_or(0, |r| r.sample / block.max(1));
    let (mut explained, mut total) = (0.0, 0.0);
    for row in rows {
        let b = row.sample / block.max(1);
        if b != current {
            meat += &score * score.transpose();
            score.fill(0.0);
            current = b;
        }
        let w = weights[row.group];
        let r = residual(&theta, row);
        explained += w * r * r;
        total += w * row.b * row.b;
        for (j, &p) in free.iter().enumerate() {
            score[j] += w * row.a[p] * r;
        }
    }
    meat += &score * score.transpose();
    let covariance = &solution.inverse * meat * &solution.inverse;
    WeightedFit {
        theta,
        covariance,
        undetermined: solution.undetermined.iter().map(|&j| free[j]).collect(),
        residual_rms,
        torque_rms,
        unexplained: if total > 0.0 { explained / total } else { 0.0 },
        conditioning: solution.conditioning,
    }
}

fn weight_of(rms: f64) -> f64 {
    if rms > 0.0 && rms.is_finite() {
        1.0 / (rms * rms)
    } else {
        1.0
    }
}

fn group_rms(rows: &[Row], groups: usize, value: impl Fn(&Row) -> f64) -> Vec<f64> {
    let mut sums = vec![(0.0, 0usize); groups];
    for row in rows {
        let v = value(row);
        sums[row.group].0 += v * v;
        sums[row.group].1 += 1;
    }
    sums.into_iter()
        .map(|(s, n)| if n > 0 { (s / n as f64).sqrt() } else { 0.0 })
        .collect()
}

struct Solution {
    /// The pseudo-inverse of the weighted normal matrix, unscaled.
    inverse: DMatrix<f64>,
    /// Free columns (positions in `free`) in an undetermined direction.
    undetermined: Vec<usize>,
    conditioning: f64,
}

fn solve(
    rows: &[Row],
    free: &[usize],
    fixed: &[f64; COUNT],
    weights: &[f64],
) -> ([f64; COUNT], Solution) {
    let f = free.len();
    let mut normal = DMatrix::<f64>::zeros(f, f);
    let mut right = DVector::<f64>::zeros(f);
    let mut a = vec![0.0; f];
    for row in rows {
        let w = weights[row.group];
        let mut b = row.b;
        for (p, &t) in fixed.iter().enumerate() {
            if !free.contains(&p) {
                b -= row.a[p] * t;
            }
        }
        for (j, &p) in free.iter().enumerate() {
            a[j] = row.a[p];
        }
        for j in 0..f {
            if a[j] == 0.0 {
                continue;
            }
            right[j] += w * a[j] * b;
            for k in j..f {
                normal[(j, k)] += w * a[j] * a[k];
            }
        }
    }
    for j in 0..f {
        for k in 0..j {
            normal[(j, k)] = normal[(k, j)];
        }
    }
    let scale = DVector::from_fn(f, |j, _| {
        let d = normal[(j, j)];
        if d > 0.0 { 1.0 / d.sqrt() } else { 0.0 }
    });
    let scaled = DMatrix::from_fn(f, f, |j, k| normal[(j, k)] * scale[j] * scale[k]);
    let svd = scaled.svd(true, true);
    let (u, v_t) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
    let largest = svd.singular_values.max();
    let mut pseudo = DMatrix::<f64>::zeros(f, f);
    let mut undetermined = Vec::new();
    let mut smallest = f64::INFINITY;
    for (i, &s) in svd.singular_values.iter().enumerate() {
        let relative = if largest > 0.0 { s / largest } else { 0.0 };
        if relative > RANK_TOLERANCE {
            smallest = smallest.min(relative);
            pseudo += v_t.row(i).transpose() * u.column(i).transpose() / s;
        } else {
            for j in 0..f {
                if v_t[(i, j)].abs() > 0.1 && !undetermined.contains(&j) {
                    undetermined.push(j);
                }
            }
        }
    }
    for j in 0..f {
        if scale[j] == 0.0 && !undetermined.contains(&j) {
            undetermined.push(j);
        }
    }
    undetermined.sort_unstable();
    let inverse = DMatrix::from_fn(f, f, |j, k| pseudo[(j, k)] * scale[j] * scale[k]);
    let solution = &inverse * right;
    let mut theta = *fixed;
    for (j, &p) in free.iter().enumerate() {
        theta[p] = solution[j];
    }
    (
        theta,
        Solution {
            inverse,
            undetermined,
            conditioning: if smallest.is_finite() { smallest } else { 0.0 },
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows_of(truth: [f64; 2], collinear: bool) -> Vec<Row> {
        (0..2000)
            .map(|i| {
                let t = i as f64 * 0.01;
                let mut a = [0.0; COUNT];
                a[0] = t.sin();
                a[1] = if collinear { 2.0 * t.sin() } else { t.cos() };
                let noise = 1e-3 * ((i * 7919) % 13) as f64 - 6e-3;
                Row {
                    a,
                    b: truth[0] * a[0] + truth[1] * a[1] + noise,
                    group: 0,
                    sample: i,
                }
            })
            .collect()
    }

    #[test]
    fn recovers_the_truth_within_its_interval() {
        let rows = rows_of([2.0, -0.5], false);
        let fit = fit(&rows, 1, &[0, 1], &[0.0; COUNT], 50);
        for (p, truth) in [(0, 2.0), (1, -0.5)] {
            let half = 1.96 * fit.covariance[(p, p)].sqrt();
            assert!(
                (fit.theta[p] - truth).abs() < half.max(1e-12) * 3.0,
                "{:?}",
                fit.theta
            );
            assert!(half < 1e-2);
        }
        assert!(fit.undetermined.is_empty());
    }

    #[test]
    fn collinear_columns_are_undetermined_not_small() {
        let rows = rows_of([2.0, -0.5], true);
        let fit = fit(&rows, 1, &[0, 1], &[0.0; COUNT], 50);
        assert_eq!(fit.undetermined, vec![0, 1]);
        // Holding one fixed determines the other.
        let mut fixed = [0.0; COUNT];
        fixed[1] = -0.5;
        let fit = super::fit(&rows, 1, &[0], &fixed, 50);
        assert!(fit.undetermined.is_empty());
        assert!((fit.theta[0] - 2.0).abs() < 1e-2);
    }
}
