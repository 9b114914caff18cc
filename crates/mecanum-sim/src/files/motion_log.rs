//! A robot's motion log for `identify`: the wheel torques it applied, the
//! poses it measured and, where it logged them, its wheel speeds, on one
//! time grid.
//!
//! Two formats are read, the ones `replay` reads:
//!
//! - a trace CSV (`mecanum run`, `compare`, `replay`, Python, the page, or
//!   a robot's own) with columns `t`, `tau1`..`tau4`, `x`, `y`, `theta` and,
//!   optionally, `w1`..`w4`;
//! - an MCAP robot log ([`crate::files::robot_log`]): the torque topic held
//!   at each pose message, and the wheel-speed topic (`wheel1`..`wheel4`,
//!   rad/s) where the log has it, at the pose messages' stamps.
//!
//! Every row must be finite and time must increase; what is wrong is named
//! with its row. Whether the log is long, even and rich enough is the
//! identification's to say ([`crate::studies::identify`]).

use std::path::Path;

use crate::files::trace_csv::TraceTable;

/// The wheel-speed topic of a trace's MCAP copy (`mecanum.WheelSpeeds`).
pub const WHEEL_SPEED_TOPIC: &str = "/mecanum/wheel_speed";

/// One log on one time grid.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionLog {
    /// The file it was read from.
    pub file: String,
    /// Sample times, s, increasing.
    pub times: Vec<f64>,
    /// The wheel torques applied at each sample (held from the last torque
    /// message at or before it), N m.
    pub torques: Vec<[f64; 4]>,
    /// The measured poses `(x, y, theta)`.
    pub poses: Vec<[f64; 3]>,
    /// The wheel speeds, rad/s, if the log has them.
    pub wheel_speeds: Option<Vec<[f64; 4]>>,
}

/// A log that cannot be read.
#[derive(Debug, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct MotionLogError {
    /// The file.
    pub file: String,
    /// What is wrong, with the row or message where it is.
    pub message: String,
}

impl MotionLog {
    /// The number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether the log has no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Reads a trace CSV or (by the `.mcap` extension, with the `mcap`
    /// feature) an MCAP robot log; the MCAP file is read up to `mcap_limit`
    /// bytes.
    pub fn read(path: &Path, mcap_limit: u64) -> Result<MotionLog, MotionLogError> {
        let is_mcap = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
        if is_mcap {
            read_mcap_log(path, mcap_limit)
        } else {
            read_csv_log(path)
        }
    }
}

const CSV_REQUIRED: [&str; 8] = ["t", "tau1", "tau2", "tau3", "tau4", "x", "y", "theta"];
const CSV_WHEELS: [&str; 4] = ["w1", "w2", "w3", "w4"];

fn read_csv_log(path: &Path) -> Result<MotionLog, MotionLogError> {
    let file = path.display().to_string();
    let table = TraceTable::read(path, &CSV_REQUIRED).map_err(|e| {
        let message = e
            .keyed_message()
            .replace("not a mecanum trace", "not a motion log");
        MotionLogError {
            file: file.clone(),
            message: if e.line == 0 {
                message
            } else {
                format!("line {}: {message}", e.line)
            },
        }
    })?;
    let column = |name: &str| table.column(name).expect("required column");
    let times = column("t").to_vec();
    let has_wheels = CSV_WHEELS.iter().all(|w| table.column(w).is_some());
    let mut torques = Vec::with_capacity(times.len());
    let mut poses = Vec::with_capacity(times.len());
    let mut wheels = has_wheels.then(|| Vec::with_capacity(times.len()));
    for i in 0..times.len() {
        let named = |names: &[&str]| -> Result<Vec<f64>, MotionLogError> {
            names
                .iter()
                .map(|&name| {
                    let v = column(name)[i];
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(MotionLogError {
                            file: file.clone(),
                            message: format!(
                                "line {} (t = {} s): column {name} is {v}, not a finite number; remove or repair the row",
                                i + 2,
                                times[i]
                            ),
                        })
                    }
                })
                .collect()
        };
        let tau = named(&CSV_REQUIRED[1..5])?;
        let q = named(&CSV_REQUIRED[5..8])?;
        torques.push([tau[0], tau[1], tau[2], tau[3]]);
        poses.push([q[0], q[1], q[2]]);
        if let Some(wheels) = wheels.as_mut() {
            let w = named(&CSV_WHEELS)?;
            wheels.push([w[0], w[1], w[2], w[3]]);
        }
    }
    Ok(MotionLog {
        file,
        times,
        torques,
        poses,
        wheel_speeds: wheels,
    })
}

#[cfg(feature = "mcap")]
fn read_mcap_log(path: &Path, limit: u64) -> Result<MotionLog, MotionLogError> {
    use crate::files::mcap_trace::{APPLIED_TORQUE_TOPIC, POSE_TOPIC, read_messages};
    use crate::files::robot_log::{LogTopics, read_mcap};
    let file = path.display().to_string();
    let error = |message: String| MotionLogError {
        file: file.clone(),
        message,
    };
    let topics = LogTopics {
        torque: APPLIED_TORQUE_TOPIC.to_string(),
        pose: POSE_TOPIC.to_string(),
        pose_required: true,
    };
    let log = read_mcap(path, &topics, limit).map_err(|e| error(e.to_string()))?;
    let mut times = Vec::with_capacity(log.poses.len());
    let mut torques = Vec::with_capacity(log.poses.len());
    let mut poses = Vec::with_capacity(log.poses.len());
    for pose in log.poses.iter().filter(|p| p.t <= log.end()) {
        let tau = log.torques.torque_at(pose.t);
        times.push(pose.t);
        torques.push([tau[0], tau[1], tau[2], tau[3]]);
        poses.push(pose.pose);
    }
    // The wheel speeds, at the pose messages' stamps (linear between theirs).
    let bytes = crate::simulation::input::read_limited_bytes(path, limit, "MCAP logs")
        .map_err(|e| error(e.message))?;
    let messages =
        read_messages(&bytes, &file, &[WHEEL_SPEED_TOPIC]).map_err(|e| error(e.to_string()))?;
    let mut stamped = Vec::with_capacity(messages.len());
    for (i, m) in messages.iter().enumerate() {
        let mut w = [0.0; 4];
        for (k, v) in w.iter_mut().enumerate() {
            let field = format!("wheel{}", k + 1);
            *v = m
                .fields
                .get(&field)
                .and_then(serde_json::Value::as_f64)
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    error(format!(
                        "message {i} of `{WHEEL_SPEED_TOPIC}` has no finite number `{field}`"
                    ))
                })?;
        }
        let t = (m.log_time.saturating_sub(log.origin_ns)) as f64 / 1e9;
        stamped.push((t, w));
    }
    stamped.sort_by(|a, b| a.0.total_cmp(&b.0));
    let wheel_speeds = if stamped.len() >= 2 {
        Some(times.iter().map(|&t| interpolate(&stamped, t)).collect())
    } else {
        None
    };
    Ok(MotionLog {
        file,
        times,
        torques,
        poses,
        wheel_speeds,
    })
}

#[cfg(feature = "mcap")]
fn interpolate(stamped: &[(f64, [f64; 4])], t: f64) -> [f64; 4] {
    let k = stamped.partition_point(|(s, _)| *s <= t);
    if k == 0 {
        return stamped[0].1;
    }
    if k == stamped.len() {
        return stamped[k - 1].1;
    }
    let ((t0, a), (t1, b)) = (stamped[k - 1], stamped[k]);
    let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    core::array::from_fn(|i| a[i] + s * (b[i] - a[i]))
}

#[cfg(not(feature = "mcap"))]
fn read_mcap_log(path: &Path, _limit: u64) -> Result<MotionLog, MotionLogError> {
    Err(MotionLogError {
        file: path.display().to_string(),
        message: "this build reads no MCAP logs (feature `mcap`); give a trace CSV".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("motion-log-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("log.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_trace_csv_reads_with_or_without_wheel_speeds() {
        let path = write(
            "plain",
            "t,x,y,theta,tau1,tau2,tau3,tau4\n0,0,0,0,1,2,3,4\n0.1,1,0,0,1,2,3,4\n",
        );
        let log = MotionLog::read(&path, 1 << 20).unwrap();
        assert_eq!(log.len(), 2);
        assert_eq!(log.torques[1], [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(log.poses[1], [1.0, 0.0, 0.0]);
        assert!(log.wheel_speeds.is_none());
        let path = write(
            "wheels",
            "t,x,y,theta,tau1,tau2,tau3,tau4,w1,w2,w3,w4\n0,0,0,0,1,2,3,4,5,6,7,8\n",
        );
        let log = MotionLog::read(&path, 1 << 20).unwrap();
        assert_eq!(log.wheel_speeds.unwrap()[0], [5.0, 6.0, 7.0, 8.0]);
    }

    #[test]
    fn a_nan_row_is_named_by_its_line_and_column() {
        let path = write(
            "nan",
            "t,x,y,theta,tau1,tau2,tau3,tau4\n0,0,0,0,1,2,3,4\n0.1,NaN,0,0,1,2,3,4\n",
        );
        let e = MotionLog::read(&path, 1 << 20).unwrap_err();
        assert!(e.message.contains("line 3"), "{e}");
        assert!(e.message.contains("column x is NaN"), "{e}");
    }

    #[test]
    fn time_going_backwards_and_missing_columns_are_refused() {
        let path = write(
            "back",
            "t,x,y,theta,tau1,tau2,tau3,tau4\n0,0,0,0,1,2,3,4\n0.2,0,0,0,1,2,3,4\n0.1,0,0,0,1,2,3,4\n",
        );
        let e = MotionLog::read(&path, 1 << 20).unwrap_err();
        assert!(e.to_string().contains("line 4"), "{e}");
        let path = write("columns", "t,x,y\n0,0,0\n");
        let e = MotionLog::read(&path, 1 << 20).unwrap_err();
        assert!(e.message.contains("not a motion log"), "{e}");
        assert!(e.message.contains("tau1"), "{e}");
    }
}
