//! A robot's own log for `replay`, read from MCAP: the wheel torques it
//! applied and, when it logged them, the poses it measured; and the
//! model's error against those poses.
//!
//! The torque topic's messages are JSON objects with numeric fields
//! `wheel1`..`wheel4` (N m); the pose topic's have `x`, `y`, `theta` (m,
//! rad, world frame) and may have `xdot`, `ydot`, `thetadot`. These are the
//! topics `mecanum run --mcap` writes ([`crate::mcap_trace`]), so a
//! simulated log replays as a robot's would. Messages are ordered by
//! their `log_time`.

use std::path::Path;

use crate::mcap_trace::{LogError, LoggedMessage, read_messages};
use crate::replay::{ReplaySample, TorqueLog, TorqueLogError};

/// A measured pose of the log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoggedPose {
    /// Time, s.
    pub t: f64,
    /// `(x, y, theta)`.
    pub pose: [f64; 3],
    /// `(xdot, ydot, thetadot)`, if logged.
    pub velocity: Option<[f64; 3]>,
}

/// What `replay` reads from a robot's log.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotLog {
    /// The torques, held between messages.
    pub torques: TorqueLog,
    /// The measured poses (empty if the log has no pose topic).
    pub poses: Vec<LoggedPose>,
}

/// Which topics to read.
#[derive(Clone, Debug, PartialEq)]
pub struct LogTopics {
    /// The torque topic (required).
    pub torque: String,
    /// The pose topic; `required` makes its absence an error.
    pub pose: String,
    /// Whether the pose topic must be there.
    pub pose_required: bool,
}

fn number(m: &LoggedMessage, field: &str, file: &str, index: usize) -> Result<f64, TorqueLogError> {
    m.fields
        .get(field)
        .and_then(serde_json::Value::as_f64)
        .filter(|v| v.is_finite())
        .ok_or_else(|| TorqueLogError::BadRow {
            file: file.to_string(),
            line: index,
            message: format!(
                "message {index} of `{}` (t = {} s) has no finite number `{field}`: {}",
                m.topic,
                m.t,
                truncated(&m.fields.to_string())
            ),
        })
}

fn truncated(text: &str) -> String {
    match text.char_indices().nth(120) {
        Some((i, _)) => format!("{}...", &text[..i]),
        None => text.to_string(),
    }
}

/// Reads the torque and pose topics of the MCAP file at `path` (at most
/// `limit` bytes).
pub fn read_mcap(path: &Path, topics: &LogTopics, limit: u64) -> Result<RobotLog, TorqueLogError> {
    let file = path.display().to_string();
    let read_error = |message: String| TorqueLogError::Read {
        file: file.clone(),
        message,
    };
    // The reader's message without its own "cannot read the file: ", which
    // `TorqueLogError::Read` says already.
    let bytes = crate::input::read_limited_bytes(path, limit, "MCAP logs read by `replay`")
        .map_err(|e| {
            let message = e
                .message
                .strip_prefix("cannot read the file: ")
                .unwrap_or(&e.message);
            read_error(message.to_string())
        })?;
    let messages =
        read_messages(&bytes, &file, &[&topics.torque, &topics.pose]).map_err(|e| match e {
            LogError::Format { message, .. } => {
                read_error(format!("not a readable MCAP file: {message}"))
            }
            e => read_error(e.to_string()),
        })?;
    let mut torque: Vec<&LoggedMessage> = messages
        .iter()
        .filter(|m| m.topic == topics.torque)
        .collect();
    let mut pose: Vec<&LoggedMessage> =
        messages.iter().filter(|m| m.topic == topics.pose).collect();
    if torque.is_empty() {
        let all = mcap_topics(&bytes).unwrap_or_default();
        return Err(read_error(format!(
            "no message on the torque topic `{}` (the file's topics: {}); name it with --torque-topic",
            topics.torque,
            if all.is_empty() {
                "none".to_string()
            } else {
                all.join(", ")
            }
        )));
    }
    if pose.is_empty() && topics.pose_required {
        let all = mcap_topics(&bytes).unwrap_or_default();
        return Err(read_error(format!(
            "no message on the pose topic `{}` (the file's topics: {})",
            topics.pose,
            all.join(", ")
        )));
    }
    torque.sort_by(|a, b| a.t.total_cmp(&b.t));
    pose.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut log = TorqueLog {
        times: Vec::with_capacity(torque.len()),
        torques: Vec::with_capacity(torque.len()),
    };
    for (i, m) in torque.iter().enumerate() {
        if log.times.last().is_some_and(|&last| m.t <= last) {
            return Err(TorqueLogError::BadRow {
                file: file.clone(),
                line: i,
                message: format!(
                    "two messages of `{}` at t = {} s: time must increase",
                    topics.torque, m.t
                ),
            });
        }
        let mut values = [0.0; 4];
        for (w, v) in values.iter_mut().enumerate() {
            *v = number(m, &format!("wheel{}", w + 1), &file, i)?;
        }
        log.times.push(m.t);
        log.torques.push(values);
    }
    if log.times.len() < 2 {
        return Err(TorqueLogError::TooShort {
            file,
            rows: log.times.len(),
        });
    }
    let mut poses = Vec::with_capacity(pose.len());
    for (i, m) in pose.iter().enumerate() {
        let p = [
            number(m, "x", &file, i)?,
            number(m, "y", &file, i)?,
            number(m, "theta", &file, i)?,
        ];
        let velocity = ["xdot", "ydot", "thetadot"]
            .iter()
            .map(|f| m.fields.get(*f).and_then(serde_json::Value::as_f64))
            .collect::<Option<Vec<f64>>>()
            .filter(|v| v.iter().all(|x| x.is_finite()))
            .map(|v| [v[0], v[1], v[2]]);
        poses.push(LoggedPose {
            t: m.t,
            pose: p,
            velocity,
        });
    }
    Ok(RobotLog {
        torques: log,
        poses,
    })
}

/// The topics of an MCAP file, for error messages.
fn mcap_topics(bytes: &[u8]) -> Option<Vec<String>> {
    let summary = mcap::Summary::read(bytes).ok()??;
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    topics.dedup();
    Some(topics)
}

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
