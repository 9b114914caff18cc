//! Output-error refinement: the parameters that make the model's simulated
//! poses match the logged ones, started from the least-squares fit.
//!
//! Each log is cut into segments ([`super::prediction`]); the model is
//! started from the smoothed state at each segment's start and driven by
//! the logged torques, and the residuals are its poses minus the logged
//! ones (`theta` times the lever `L`, so that every residual is a length).
//! The simulation carries what the equation error cannot: on the
//! wheel-space plant, the wheels' null-space speed, through which unequal
//! friction pushes the chassis, and which poses alone never show.
//!
//! Levenberg-Marquardt with a forward-difference Jacobian, on the free
//! parameters scaled by their least-squares values. Written here rather
//! than taken from `argmin`: argmin has no Levenberg-Marquardt (its
//! Gauss-Newton has no damping) and its nalgebra backend stops at nalgebra
//! 0.34, the workspace being on 0.35; the method is forty lines on
//! nalgebra's SVD. The covariance is the sandwich over segments, whose
//! residuals are correlated within and independent across.

use mecanum_control::RobotParameters;
use mecanum_control::nalgebra::{DMatrix, DVector};

use crate::simulation::friction::ViscousFriction;
use crate::studies::identify::equations::{ChassisModel, Smoothed};
use crate::studies::identify::parameter::COUNT;
use crate::studies::identify::prediction::predict;

/// The most iterations.
pub const MAX_ITERATIONS: usize = 30;

/// What the refinement found.
#[derive(Clone, Debug, PartialEq)]
pub struct Refined {
    /// Every parameter, the fixed ones at their values.
    pub theta: [f64; COUNT],
    /// The covariance of the free parameters.
    pub covariance: DMatrix<f64>,
    /// The pose residual, RMS, before and after (m; `theta` as `L theta`).
    pub rms: [f64; 2],
    /// Iterations taken.
    pub iterations: usize,
}

/// The model a parameter vector describes.
pub fn model_of(
    theta: &[f64; COUNT],
    robot: &RobotParameters,
    friction: &ViscousFriction,
) -> (RobotParameters, ViscousFriction) {
    (
        RobotParameters {
            mass: theta[0],
            yaw_inertia: theta[1],
            wheel_inertia: theta[2],
            ..*robot
        },
        ViscousFriction {
            base: core::array::from_fn(|i| theta[3 + i]),
            amplitude: core::array::from_fn(|i| theta[7 + i]),
            ..friction.clone()
        },
    )
}

struct Problem<'a> {
    logs: &'a [(&'a Smoothed, usize)],
    robot: &'a RobotParameters,
    friction: &'a ViscousFriction,
    model: ChassisModel,
    free: &'a [usize],
    start: [f64; COUNT],
    /// Each free parameter's unit step: its starting value, or 1.
    scale: Vec<f64>,
}

impl Problem<'_> {
    fn theta(&self, x: &DVector<f64>) -> [f64; COUNT] {
        let mut theta = self.start;
        for (j, &p) in self.free.iter().enumerate() {
            theta[p] = self.start[p] + self.scale[j] * x[j];
        }
        theta
    }

    /// The residuals and, per entry, its segment.
    fn residuals(&self, x: &DVector<f64>) -> (DVector<f64>, Vec<usize>) {
        let (robot, friction) = model_of(&self.theta(x), self.robot, self.friction);
        let lever = self.robot.lever();
        let mut out = Vec::new();
        let mut segments = Vec::new();
        let mut segment_base = 0;
        for (smoothed, segment_samples) in self.logs {
            let predicted = predict(smoothed, &robot, &friction, self.model, *segment_samples);
            for (s, (p, m)) in predicted.iter().zip(&smoothed.pose).enumerate() {
                let seg = segment_base + s / segment_samples.max(&1);
                let scale = [1.0, 1.0, lever];
                for a in 0..3 {
                    let r = (p[a] - m[a]) * scale[a];
                    out.push(if r.is_finite() { r } else { 1e3 });
                    segments.push(seg);
                }
            }
            segment_base += predicted.len() / segment_samples.max(&1) + 1;
        }
        (DVector::from_vec(out), segments)
    }
}

/// Refines the `free` parameters of `start` against the logged (smoothed)
/// poses. `logs` gives each log's smoothed signals and its segment length
/// in samples.
pub fn refine(
    logs: &[(&Smoothed, usize)],
    robot: &RobotParameters,
    friction: &ViscousFriction,
    model: ChassisModel,
    free: &[usize],
    start: &[f64; COUNT],
) -> Refined {
    let problem = Problem {
        logs,
        robot,
        friction,
        model,
        free,
        start: *start,
        scale: free
            .iter()
            .map(|&p| {
                if start[p].abs() > 1e-9 {
                    start[p].abs()
                } else {
                    1.0
                }
            })
            .collect(),
    };
    let n = free.len();
    let mut x = DVector::<f64>::zeros(n);
    let (mut r, segments) = problem.residuals(&x);
    let rms = |r: &DVector<f64>| (r.norm_squared() / r.len().max(1) as f64).sqrt();
    let first = rms(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let jacobian = |x: &DVector<f64>, r: &DVector<f64>| {
        let mut j = DMatrix::<f64>::zeros(r.len(), n);
        for k in 0..n {
            let h = 1e-6;
            let mut xh = x.clone();
            xh[k] += h;
            let (rh, _) = problem.residuals(&xh);
            j.set_column(k, &((rh - r) / h));
        }
        j
    };
    let mut j = jacobian(&x, &r);
    while iterations < MAX_ITERATIONS && n > 0 {
        iterations += 1;
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Ok(step) = a.svd(true, true).solve(&(-&g), 1e-14) else {
                break;
            };
            let trial = &x + &step;
            let (rt, _) = problem.residuals(&trial);
            if rt.norm_squared() < r.norm_squared() {
                let change = step.amax();
                x = trial;
                r = rt;
                lambda = (lambda / 3.0).max(1e-9);
                improved = change > 1e-9;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
        j = jacobian(&x, &r);
    }
    // The sandwich covariance over segments, in the parameters' own units.
    let jtj = j.transpose() * &j;
    let inverse = jtj
        .clone()
        .svd(true, true)
        .pseudo_inverse(1e-14 * jtj.amax().max(1e-300))
        .unwrap_or_else(|_| DMatrix::zeros(n, n));
    let mut meat = DMatrix::<f64>::zeros(n, n);
    let mut score = DVector::<f64>::zeros(n);
    let mut current = segments.first().copied().unwrap_or(0);
    for (i, &seg) in segments.iter().enumerate() {
        if seg != current {
            meat += &score * score.transpose();
            score.fill(0.0);
            current = seg;
        }
        score += j.row(i).transpose() * r[i];
    }
    meat += &score * score.transpose();
    let scaled = &inverse * meat * &inverse;
    let units = DVector::from_vec(problem.scale.clone());
    let covariance = DMatrix::from_fn(n, n, |a, b| scaled[(a, b)] * units[a] * units[b]);
    Refined {
        theta: problem.theta(&x),
        covariance,
        rms: [first, rms(&r)],
        iterations,
    }
}
