//! The model's error against a robot's log: the replayed pose minus each
//! logged pose the replay passes ([`ModelError`], gathered by
//! [`PoseMatcher`]), which `replay` reports per axis with its figure.

use crate::files::replay_trace::ReplaySample;
use crate::files::robot_log::LoggedPose;

/// The model's pose minus the logged pose, at every logged pose the replay
/// passes (the replay's step nearest to it, within half a step).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelError {
    /// Times of the logged poses compared, s.
    pub times: Vec<f64>,
    /// `q_model - q_logged` per axis (m, m, rad).
    pub errors: Vec<[f64; 3]>,
}

impl ModelError {
    /// Root mean square per axis.
    pub fn rms(&self) -> [f64; 3] {
        let n = self.errors.len().max(1) as f64;
        std::array::from_fn(|i| (self.errors.iter().map(|e| e[i] * e[i]).sum::<f64>() / n).sqrt())
    }

    /// Largest magnitude per axis.
    pub fn max_abs(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.errors.iter().map(|e| e[i].abs()).fold(0.0, f64::max))
    }

    /// At the last pose compared.
    pub fn last(&self) -> [f64; 3] {
        self.errors.last().copied().unwrap_or([0.0; 3])
    }
}

/// Matches replay samples, in time order, to the logged poses.
pub struct PoseMatcher<'a> {
    poses: &'a [LoggedPose],
    next: usize,
    half_step: f64,
    /// What was matched so far.
    pub error: ModelError,
}

impl<'a> PoseMatcher<'a> {
    /// For a replay of step `dt`.
    pub fn new(poses: &'a [LoggedPose], dt: f64) -> Self {
        PoseMatcher {
            poses,
            next: 0,
            half_step: 0.5 * dt,
            error: ModelError::default(),
        }
    }

    /// Takes the replay's state at one step.
    pub fn observe(&mut self, sample: &ReplaySample) {
        while let Some(p) = self.poses.get(self.next) {
            if p.t < sample.t - self.half_step {
                self.next += 1; // before the replay's start, or between steps
                continue;
            }
            if p.t <= sample.t + self.half_step {
                self.error.times.push(p.t);
                self.error
                    .errors
                    .push(std::array::from_fn(|i| sample.values[i] - p.pose[i]));
                self.next += 1;
                continue;
            }
            break;
        }
    }
}
