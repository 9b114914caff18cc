//! A robot's own log for `replay`, read from MCAP: the wheel torques it
//! applied and, when it logged them, the poses it measured; and the
//! model's error against those poses.
//!
//! The torque topic's messages are JSON objects with numeric fields
//! `wheel1`..`wheel4` (N m); the pose topic's have `x`, `y`, `theta` (m,
//! rad, world frame) and may have `xdot`, `ydot`, `thetadot`. These are the
//! topics `mecanum run --mcap` writes ([`crate::files::mcap_trace`]), so a
//! simulated log replays as a robot's would. Messages are ordered by
//! their `log_time`.

use std::path::Path;

use crate::files::mcap_trace::{LogError, LoggedMessage, read_messages};
use crate::files::torque_log::{TorqueLog, TorqueLogError};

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
///
/// Times are the log's own from its first stamp: `t = (log_time -
/// first log_time) 1e-9` s, taken in integer nanoseconds, so stamps in
/// epoch time (1.7e18 ns) or near 2^64 keep their spacing, and a
/// time-varying friction `D(t)` runs from the log's start.
///
/// The two streams are aligned by their stamps: the replay starts at the
/// first logged pose at or after the first torque message (from that pose,
/// with the torque that holds then), so poses before it, which no known
/// torque drove, are left out, and poses after the last torque message
/// are not compared. [`RobotLog::notes`] says what was left out.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotLog {
    /// The torques, held between messages.
    pub torques: TorqueLog,
    /// The measured poses from the replay's start (empty if the log has no
    /// pose topic).
    pub poses: Vec<LoggedPose>,
    /// The first stamp of the log, ns: time 0 of [`RobotLog`]'s times.
    pub origin_ns: u64,
    /// What the alignment left out, one sentence each (none: nothing).
    pub notes: Vec<String>,
}

impl RobotLog {
    /// Where the replay starts, s: the first pose kept, or the first torque
    /// message without poses.
    pub fn start(&self) -> f64 {
        self.poses.first().map_or(self.torques.times[0], |p| p.t)
    }

    /// Where the replay ends, s: the last torque message.
    pub fn end(&self) -> f64 {
        *self.torques.times.last().expect("two rows")
    }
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
    let bytes =
        crate::simulation::input::read_limited_bytes(path, limit, "MCAP logs read by `replay`")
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
    torque.sort_by_key(|m| m.log_time);
    pose.sort_by_key(|m| m.log_time);
    let origin_ns = torque[0]
        .log_time
        .min(pose.first().map_or(u64::MAX, |m| m.log_time));
    // Divided, not multiplied by 1e-9: 300_000_000 ns is then 0.3 s exactly.
    let time = |m: &LoggedMessage| (m.log_time - origin_ns) as f64 / 1e9;
    let mut log = TorqueLog {
        times: Vec::with_capacity(torque.len()),
        torques: Vec::with_capacity(torque.len()),
    };
    for (i, m) in torque.iter().enumerate() {
        let t = time(m);
        if i > 0 && m.log_time == torque[i - 1].log_time {
            return Err(TorqueLogError::BadRow {
                file: file.clone(),
                line: i,
                message: format!(
                    "two messages of `{}` stamped {} ns (t = {t} s from the log's first stamp): time must increase",
                    topics.torque, m.log_time
                ),
            });
        }
        let mut values = [0.0; 4];
        for (w, v) in values.iter_mut().enumerate() {
            *v = number(m, &format!("wheel{}", w + 1), &file, i)?;
        }
        log.times.push(t);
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
            t: time(m),
            pose: p,
            velocity,
        });
    }
    let notes = align(&log, &mut poses, origin_ns, topics).map_err(read_error)?;
    Ok(RobotLog {
        torques: log,
        poses,
        origin_ns,
        notes,
    })
}

/// Keeps the poses from the first at or after the first torque message
/// ([`RobotLog`]'s alignment); what was left out, or why nothing overlaps.
fn align(
    log: &TorqueLog,
    poses: &mut Vec<LoggedPose>,
    origin_ns: u64,
    topics: &LogTopics,
) -> Result<Vec<String>, String> {
    let mut notes = Vec::new();
    if origin_ns > 0 {
        notes.push(format!(
            "times are the log's from its first stamp ({origin_ns} ns = t 0)"
        ));
    }
    if poses.is_empty() {
        return Ok(notes);
    }
    let (first, last) = (log.times[0], *log.times.last().expect("two rows"));
    let Some(kept) = poses.iter().position(|p| p.t >= first) else {
        return Err(format!(
            "every message of the pose topic `{}` comes before the first of the torque topic `{}` (t = {first} s): no logged pose was driven by a logged torque",
            topics.pose, topics.torque
        ));
    };
    if poses[kept].t >= last {
        return Err(format!(
            "the pose topic `{}` has no message before the last of the torque topic `{}` (t = {last} s): nothing to replay",
            topics.pose, topics.torque
        ));
    }
    if kept > 0 {
        notes.push(format!(
            "{kept} pose message(s) before the first torque message (t = {first} s) are left out: no logged torque drove them"
        ));
    }
    if poses[kept].t > first {
        notes.push(format!(
            "the torques start at t = {first} s and the poses at t = {} s: the replay starts at the first pose, with the torque that holds then",
            poses[kept].t
        ));
    }
    poses.drain(..kept);
    let after = poses.iter().filter(|p| p.t > last).count();
    if after > 0 {
        notes.push(format!(
            "{after} pose message(s) after the last torque message (t = {last} s) are not compared: the replay ends there"
        ));
    }
    Ok(notes)
}

/// The topics of an MCAP file, for error messages.
fn mcap_topics(bytes: &[u8]) -> Option<Vec<String>> {
    let summary = mcap::Summary::read(bytes).ok()??;
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    topics.dedup();
    Some(topics)
}
