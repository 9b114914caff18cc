//! What the theory says about a scenario's gains, for `mecanum check`:
//! observer poles, the Lyapunov matrices and fixed-time bound of Lemma 5,
//! the settling-time bound of Lemma 1 / (47), and the funnel at t = 0.
//!
//! Where the paper leaves a quantity open, the choice is stated here and
//! printed by `check`:
//!
//! - Lemma 1 / (47): `T <= 1 / (alpha phi (1 - p)) + 1 / (beta phi (q - 1))`
//!   with `alpha = min{2 sigma_i a_i, 2 a_j - 1, gamma_f}`,
//!   `beta = 9^(1-q) min{2^q sigma_i b_i, 2^q b_j, kappa_f (2 lambda_f)^(q-1) / q}`
//!   (proof of Theorem 1), `q` from `2q - 1`. The paper fixes neither `p`
//!   nor `phi` (any `0 < p, phi < 1`): the defaults are 1/2. `sigma_i` (21)
//!   depends on the state; `sigma_i = 1 / ((1 - z^2) eta) >= 1 / eta0` for
//!   all t, so `check` uses `1 / eta0` (1 without a funnel).
//! - Lemma 5: `T_b <= lambda_max(O1)^theta / (gamma1 theta) + 1 / (gamma2 s w^s)`,
//!   `theta = 1 - mu1`, `s = nu1 - 1`, `gamma_k = lambda_min(Q_k) / lambda_max(O_k)`.
//!   The paper writes the first Lyapunov equation as `O1 P1 + P1 O1^T = -Q1`,
//!   whose left side is not symmetric for a symmetric `O1`; `check` solves
//!   the standard form `P^T O + O P = -Q` for both (as the paper writes the
//!   second). `varpi` is not defined in the paper: `check` takes
//!   `varpi = lambda_min(O2)` and reports whether `s <= lambda_min(O2)` holds.

use nalgebra::{Matrix2, Matrix3, Vector3};

/// The eigenvalues of `[[-g1, 1], [-g2, 0]]`: roots of `s^2 + g1 s + g2`, as (re, im) pairs.
pub fn companion_poles(g1: f64, g2: f64) -> [(f64, f64); 2] {
    let disc = g1 * g1 - 4.0 * g2;
    if disc >= 0.0 {
        let r = disc.sqrt();
        [(-0.5 * (g1 + r), 0.0), (-0.5 * (g1 - r), 0.0)]
    } else {
        let i = 0.5 * (-disc).sqrt();
        [(-0.5 * g1, i), (-0.5 * g1, -i)]
    }
}

/// Solves `P^T O + O P = -Q` for a symmetric `O` (2 x 2); None if singular.
pub fn lyapunov(p: &Matrix2<f64>, q: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    let (p11, p12, p21, p22) = (p[(0, 0)], p[(0, 1)], p[(1, 0)], p[(1, 1)]);
    // Unknowns (o11, o12, o22); rows: entries (1,1), (1,2), (2,2).
    let a = Matrix3::new(
        2.0 * p11,
        2.0 * p21,
        0.0,
        p12,
        p11 + p22,
        p21,
        0.0,
        2.0 * p12,
        2.0 * p22,
    );
    let b = -Vector3::new(q[(0, 0)], 0.5 * (q[(0, 1)] + q[(1, 0)]), q[(1, 1)]);
    let x = a.lu().solve(&b)?;
    Some(Matrix2::new(x[0], x[1], x[1], x[2]))
}

/// Smallest and largest eigenvalue of a symmetric 2 x 2 matrix.
pub fn symmetric_extremes(m: &Matrix2<f64>) -> (f64, f64) {
    let e = m.symmetric_eigenvalues();
    (e.min(), e.max())
}

/// The fixed-time bound of Lemma 5 and its ingredients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverBound {
    /// `O1` from `P1^T O1 + O1 P1 = -Q1`.
    pub omega1: Matrix2<f64>,
    /// `O2` likewise.
    pub omega2: Matrix2<f64>,
    /// `gamma1 = lambda_min(Q1) / lambda_max(O1)`.
    pub gamma1: f64,
    /// `gamma2`.
    pub gamma2: f64,
    /// `theta = 1 - mu1`.
    pub theta: f64,
    /// `s = nu1 - 1`.
    pub varsigma: f64,
    /// `varpi` used.
    pub varpi: f64,
    /// Whether `s <= lambda_min(O2)` (a condition of Lemma 5).
    pub condition_holds: bool,
    /// The bound `T_b`, s.
    pub settling_time: f64,
}

/// Lemma 5 for FXESO gains `(k4, kd, h4, hd, mu1, nu1)`, weights `q1`, `q2`,
/// and `varpi` (None: `lambda_min(O2)`). None if a Lyapunov equation is
/// singular, or its solution or the bound is not finite (weights or gains
/// far out of range).
pub fn observer_bound(
    gains: [f64; 4],
    mu1: f64,
    nu1: f64,
    q1: &Matrix2<f64>,
    q2: &Matrix2<f64>,
    varpi: Option<f64>,
) -> Option<ObserverBound> {
    let [k4, kd, h4, hd] = gains;
    let p1 = Matrix2::new(-k4, 1.0, -kd, 0.0);
    let p2 = Matrix2::new(-h4, 1.0, -hd, 0.0);
    let omega1 = lyapunov(&p1, q1)?;
    let omega2 = lyapunov(&p2, q2)?;
    let (_, o1_max) = symmetric_extremes(&omega1);
    let (o2_min, o2_max) = symmetric_extremes(&omega2);
    let gamma1 = symmetric_extremes(q1).0 / o1_max;
    let gamma2 = symmetric_extremes(q2).0 / o2_max;
    let theta = 1.0 - mu1;
    let varsigma = nu1 - 1.0;
    let varpi = varpi.unwrap_or(o2_min);
    let settling_time =
        o1_max.powf(theta) / (gamma1 * theta) + 1.0 / (gamma2 * varsigma * varpi.powf(varsigma));
    // Weights or gains so large or small that the solution overflows give no bound.
    let parts = [gamma1, gamma2, varpi, o2_min, settling_time];
    if !(parts.iter().all(|v| v.is_finite())
        && omega1.iter().chain(omega2.iter()).all(|v| v.is_finite()))
    {
        return None;
    }
    Some(ObserverBound {
        omega1,
        omega2,
        gamma1,
        gamma2,
        theta,
        varsigma,
        varpi,
        condition_holds: varsigma <= o2_min,
        settling_time,
    })
}

/// Lemma 1 / (47): `1 / (alpha phi (1 - p)) + 1 / (beta phi (q - 1))`.
pub fn fixed_time_bound(alpha: f64, beta: f64, p: f64, q: f64, phi: f64) -> f64 {
    1.0 / (alpha * phi * (1.0 - p)) + 1.0 / (beta * phi * (q - 1.0))
}

/// `alpha` and `beta` of the proof of Theorem 1 for one controller.
///
/// `sigma` is the lower bound of (21) per position axis; `q` is the `q` of `2q - 1`.
pub fn lyapunov_rates(
    a_position: [f64; 3],
    b_position: [f64; 3],
    a_velocity: [f64; 3],
    b_velocity: [f64; 3],
    gamma_f: f64,
    kappa_f: f64,
    lambda_f: f64,
    sigma: [f64; 3],
    q: f64,
) -> (f64, f64) {
    let two_q = 2f64.powf(q);
    let mut alpha = gamma_f;
    let mut omega = kappa_f * (2.0 * lambda_f).powf(q - 1.0) / q;
    for i in 0..3 {
        alpha = alpha
            .min(2.0 * sigma[i] * a_position[i])
            .min(2.0 * a_velocity[i] - 1.0);
        omega = omega
            .min(two_q * sigma[i] * b_position[i])
            .min(two_q * b_velocity[i]);
    }
    (alpha, 9f64.powf(1.0 - q) * omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_solution_satisfies_the_equation_and_is_positive_definite() {
        for (g1, g2) in [(10.0, 150.0), (20.0, 100.0), (1.0, 0.1)] {
            let p = Matrix2::new(-g1, 1.0, -g2, 0.0);
            let q = Matrix2::identity();
            let o = lyapunov(&p, &q).unwrap();
            let residual = p.transpose() * o + o * p + q;
            assert!(residual.norm() < 1e-12, "{residual}");
            assert!(symmetric_extremes(&o).0 > 0.0);
            // Poles of the companion matrix are its eigenvalues.
            for (re, im) in companion_poles(g1, g2) {
                assert!(re < 0.0);
                let s = nalgebra::Complex::new(re, im);
                assert!((s * s + s * g1 + g2).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn paper_bounds_are_finite_and_positive() {
        let b = observer_bound(
            [10.0, 150.0, 10.0, 150.0],
            0.8,
            1.2,
            &Matrix2::identity(),
            &Matrix2::identity(),
            None,
        )
        .unwrap();
        assert!(b.settling_time.is_finite() && b.settling_time > 0.0);
        let (alpha, beta) = lyapunov_rates(
            [2.0; 3],
            [2.0; 3],
            [100.0; 3],
            [100.0; 3],
            0.1,
            0.1,
            100.0,
            [0.01; 3],
            4.0 / 3.0,
        );
        assert!((alpha - 0.04).abs() < 1e-12);
        // beta = 9^(-1/3) 2^(4/3) 0.01 * 2
        assert!((beta - 9f64.powf(-1.0 / 3.0) * 2f64.powf(4.0 / 3.0) * 0.02).abs() < 1e-12);
        let t = fixed_time_bound(alpha, beta, 0.5, 4.0 / 3.0, 0.5);
        assert!((t - (100.0 + 1.0 / (beta * 0.5 / 3.0))).abs() < 1e-9);
    }
}
