//! A run's trace as an MCAP file, the log format of ROS 2 (`ros2 bag`),
//! Foxglove and PlotJuggler, and robot logs in MCAP read back for `replay`.
//! The topics are JSON, which Foxglove and PlotJuggler plot; `ros2 bag
//! play` republishes only ROS 2 (CDR) messages.
//!
//! Every trace row becomes one message on each topic below, stamped with
//! the simulation time (`log_time = publish_time = round(t 1e9)` ns).
//! Messages are JSON (`message_encoding = "json"`) with a JSON Schema
//! (`encoding = "jsonschema"`), so the tools open the file without ROS
//! message definitions. Chunks are zstd-compressed.
//!
//! | topic | schema | fields (trace columns) |
//! |---|---|---|
//! | `/mecanum/pose` | `mecanum.PoseVelocity` | `x`, `y`, `theta` (m, rad); `xdot`, `ydot`, `thetadot` (world frame) |
//! | `/mecanum/reference` | `mecanum.Pose` | `x`, `y`, `theta` of `q_d` (`x_ref`..) |
//! | `/mecanum/error` | `mecanum.Pose` | `e = q - q_d` (`e1`..`e3`) |
//! | `/mecanum/funnel` | `mecanum.Funnel` | `prescribed` (`eta`), `enforced` (`rho`; `eta` for controllers without a funnel of their own), each `x`, `y`, `theta` |
//! | `/mecanum/wheel_torque/commanded` | `mecanum.WheelTorques` | `wheel1`..`wheel4`: `tau` before saturation (`tau_cmd1`..), N m |
//! | `/mecanum/wheel_torque/applied` | `mecanum.WheelTorques` | `sat(tau)` at the wheels (`tau1`..) |
//! | `/mecanum/command` | `mecanum.Command` | `taubar` and `taubar_applied`, each `x`, `y`, `theta` |
//! | `/mecanum/estimates` | `mecanum.Estimates` | `disturbance` (the observer's `dhat`) and `true_disturbance` (`dtrue`), each `x`, `y`, `theta` |
//! | `/mecanum/wheel_speed` | `mecanum.WheelSpeeds` | `wheel1`..`wheel4`, rad/s |
//! | `/mecanum/traction` | `mecanum.WheelTraction` | `wheel1`..`wheel4`: the traction ratio, floor force against `mu` times the load (`traction1`..) |
//!
//! A metadata record `mecanum` names the scenario, the controller and the
//! step. Numbers are written in the shortest form that reads back as the
//! same `f64`, as in the CSV.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use crate::files::writers::{StreamFile, WriteError};
use crate::simulation::trace::TraceSample;

/// The topics of a trace file, in the order they are written.
pub const TOPICS: [&str; 10] = [
    POSE_TOPIC,
    "/mecanum/reference",
    "/mecanum/error",
    "/mecanum/funnel",
    "/mecanum/wheel_torque/commanded",
    APPLIED_TORQUE_TOPIC,
    "/mecanum/command",
    "/mecanum/estimates",
    "/mecanum/wheel_speed",
    "/mecanum/traction",
];

/// The pose topic, `mecanum.PoseVelocity` (fields `x`, `y`, `theta`).
pub const POSE_TOPIC: &str = "/mecanum/pose";
/// The torque at the wheels, `mecanum.WheelTorques` (fields `wheel1`..`wheel4`).
pub const APPLIED_TORQUE_TOPIC: &str = "/mecanum/wheel_torque/applied";

const AXES: [&str; 3] = ["x", "y", "theta"];
const WHEELS: [&str; 4] = ["wheel1", "wheel2", "wheel3", "wheel4"];

#[derive(Serialize)]
struct Axes {
    x: f64,
    y: f64,
    theta: f64,
}

impl Axes {
    fn of(v: [f64; 3]) -> Axes {
        Axes {
            x: v[0],
            y: v[1],
            theta: v[2],
        }
    }
}

#[derive(Serialize)]
struct PoseVelocity {
    x: f64,
    y: f64,
    theta: f64,
    xdot: f64,
    ydot: f64,
    thetadot: f64,
}

#[derive(Serialize)]
struct Wheels {
    wheel1: f64,
    wheel2: f64,
    wheel3: f64,
    wheel4: f64,
}

impl Wheels {
    fn of(v: [f64; 4]) -> Wheels {
        Wheels {
            wheel1: v[0],
            wheel2: v[1],
            wheel3: v[2],
            wheel4: v[3],
        }
    }
}

#[derive(Serialize)]
struct Funnel {
    prescribed: Axes,
    enforced: Axes,
}

#[derive(Serialize)]
struct Command {
    taubar: Axes,
    taubar_applied: Axes,
}

#[derive(Serialize)]
struct Estimates {
    disturbance: Axes,
    true_disturbance: Axes,
}

/// A JSON Schema of an object of number fields, or of objects of them.
fn schema(title: &str, fields: &[(&str, Option<&[&str]>)]) -> Vec<u8> {
    let number = serde_json::json!({"type": "number"});
    let properties: serde_json::Map<String, serde_json::Value> = fields
        .iter()
        .map(|(name, inner)| {
            let value = match inner {
                None => number.clone(),
                Some(inner) => serde_json::json!({
                    "type": "object",
                    "properties": inner.iter().map(|f| (f.to_string(), number.clone())).collect::<serde_json::Map<_, _>>(),
                    "required": inner,
                }),
            };
            (name.to_string(), value)
        })
        .collect();
    let required: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
    serde_json::to_vec(&serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": properties,
        "required": required,
    }))
    .expect("a schema serialises")
}

/// What the file says about its run (its metadata record `mecanum`).
#[derive(Clone, Debug)]
pub struct TraceHeader {
    /// The scenario's name.
    pub scenario: String,
    /// The controller.
    pub controller: String,
    /// The plant step, s.
    pub dt: f64,
}

/// A trace written as MCAP row by row while its run goes on, to
/// `path.tmp` (a [`StreamFile`]), renamed by [`McapTraceWriter::finish`].
pub struct McapTraceWriter {
    writer: mcap::Writer<StreamFile>,
    channels: [u16; 10],
    sequence: u32,
    path: std::path::PathBuf,
    buffer: Vec<u8>,
}

fn mcap_error(path: &Path, e: mcap::McapError) -> WriteError {
    WriteError {
        path: path.to_path_buf(),
        source: match e {
            mcap::McapError::Io(e) => e,
            other => std::io::Error::other(other.to_string()),
        },
    }
}

impl McapTraceWriter {
    /// Starts `path.tmp` with the schemas, channels and metadata.
    pub fn create(path: &Path, header: &TraceHeader) -> Result<McapTraceWriter, WriteError> {
        let err = |e| mcap_error(path, e);
        let file = StreamFile::create(path)?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("mecanum ", env!("CARGO_PKG_VERSION")))
            .create(file)
            .map_err(err)?;
        let axes = Some(&AXES[..]);
        let pose_velocity = schema(
            "mecanum.PoseVelocity",
            &[
                ("x", None),
                ("y", None),
                ("theta", None),
                ("xdot", None),
                ("ydot", None),
                ("thetadot", None),
            ],
        );
        let pose = schema("mecanum.Pose", &AXES.map(|a| (a, None)));
        let wheels: Vec<(&str, Option<&[&str]>)> = WHEELS.iter().map(|w| (*w, None)).collect();
        let torques = schema("mecanum.WheelTorques", &wheels);
        let speeds = schema("mecanum.WheelSpeeds", &wheels);
        let traction = schema("mecanum.WheelTraction", &wheels);
        let funnel = schema(
            "mecanum.Funnel",
            &[("prescribed", axes), ("enforced", axes)],
        );
        let command = schema(
            "mecanum.Command",
            &[("taubar", axes), ("taubar_applied", axes)],
        );
        let estimates = schema(
            "mecanum.Estimates",
            &[("disturbance", axes), ("true_disturbance", axes)],
        );
        let schemas: [(&str, &[u8]); 10] = [
            ("mecanum.PoseVelocity", &pose_velocity),
            ("mecanum.Pose", &pose),
            ("mecanum.Pose", &pose),
            ("mecanum.Funnel", &funnel),
            ("mecanum.WheelTorques", &torques),
            ("mecanum.WheelTorques", &torques),
            ("mecanum.Command", &command),
            ("mecanum.Estimates", &estimates),
            ("mecanum.WheelSpeeds", &speeds),
            ("mecanum.WheelTraction", &traction),
        ];
        let mut channels = [0u16; 10];
        for (i, (name, data)) in schemas.iter().enumerate() {
            let schema_id = writer.add_schema(name, "jsonschema", data).map_err(err)?;
            channels[i] = writer
                .add_channel(schema_id, TOPICS[i], "json", &BTreeMap::new())
                .map_err(err)?;
        }
        let metadata = BTreeMap::from([
            ("scenario".to_string(), header.scenario.clone()),
            ("controller".to_string(), header.controller.clone()),
            ("dt".to_string(), header.dt.to_string()),
            (
                "time".to_string(),
                "simulation time, ns from t = 0".to_string(),
            ),
        ]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "mecanum".to_string(),
                metadata,
            })
            .map_err(err)?;
        Ok(McapTraceWriter {
            writer,
            channels,
            sequence: 0,
            path: path.to_path_buf(),
            buffer: Vec::with_capacity(512),
        })
    }

    fn message<T: Serialize>(&mut self, topic: usize, time: u64, value: &T) -> std::io::Result<()> {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, value).map_err(std::io::Error::other)?;
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        self.writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|e| mcap_error(&self.path, e).source)
    }

    /// Writes the summary, flushes to disk and renames the file to `to`.
    pub fn finish(mut self, to: &Path) -> Result<(), WriteError> {
        self.writer.finish().map_err(|e| mcap_error(to, e))?;
        self.writer.into_inner().finish(to)
    }
}

/// `t` in nanoseconds, the MCAP time stamp.
pub fn nanoseconds(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

impl crate::simulation::runner::TraceSink for McapTraceWriter {
    fn push(&mut self, s: &TraceSample) -> std::io::Result<()> {
        let time = nanoseconds(s.t);
        self.message(
            0,
            time,
            &PoseVelocity {
                x: s.pose[0],
                y: s.pose[1],
                theta: s.pose[2],
                xdot: s.velocity[0],
                ydot: s.velocity[1],
                thetadot: s.velocity[2],
            },
        )?;
        self.message(1, time, &Axes::of(s.reference))?;
        self.message(2, time, &Axes::of(s.error))?;
        self.message(
            3,
            time,
            &Funnel {
                prescribed: Axes::of(s.bound),
                enforced: Axes::of(s.funnel),
            },
        )?;
        self.message(4, time, &Wheels::of(s.torque_command))?;
        self.message(5, time, &Wheels::of(s.torque))?;
        self.message(
            6,
            time,
            &Command {
                taubar: Axes::of(s.command),
                taubar_applied: Axes::of(s.applied_input),
            },
        )?;
        self.message(
            7,
            time,
            &Estimates {
                disturbance: Axes::of(s.disturbance_estimate),
                true_disturbance: Axes::of(s.lumped_disturbance),
            },
        )?;
        self.message(8, time, &Wheels::of(s.wheel_speeds))?;
        self.message(9, time, &Wheels::of(s.traction_ratio))?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }
}

/// One message of a robot's MCAP log: its topic, time (s) and JSON fields.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedMessage {
    /// The channel's topic.
    pub topic: String,
    /// `log_time`, s.
    pub t: f64,
    /// `log_time` as stamped, ns (exact, for times taken relative to a first stamp).
    pub log_time: u64,
    /// The message, parsed.
    pub fields: serde_json::Value,
}

/// Why an MCAP log cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// Not a readable MCAP file.
    #[error("{file}: not a readable MCAP file: {message}")]
    Format {
        /// The file.
        file: String,
        /// What the reader said.
        message: String,
    },
    /// A message of a topic asked for is not JSON.
    #[error(
        "{file}: message {index} of topic `{topic}` is not JSON (encoding `{encoding}`): only JSON-encoded channels are read"
    )]
    NotJson {
        /// The file.
        file: String,
        /// The topic.
        topic: String,
        /// Its message encoding.
        encoding: String,
        /// The message's index on its topic (from 0).
        index: usize,
    },
    /// More than a reader holds: decompressed chunks or messages past the bounds.
    #[error("{file}: {message}")]
    TooLarge {
        /// The file.
        file: String,
        /// Which bound, and by how much.
        message: String,
    },
}

/// How much of a log [`read_messages`] reads at most: a small file of
/// highly compressed chunks cannot make it hold more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogLimits {
    /// Decompressed chunk bytes in all, from the chunks' headers, checked
    /// before any chunk is decompressed.
    pub decompressed_bytes: u64,
    /// Messages kept of the topics asked for.
    pub messages: usize,
}

impl LogLimits {
    /// 1 GiB decompressed and 4 million messages (over an hour of a 1 kHz log).
    pub const DEFAULT: LogLimits = LogLimits {
        decompressed_bytes: 1 << 30,
        messages: 4_000_000,
    };
}

/// The messages of `topics` in the MCAP file `bytes` (named `file` in
/// errors), in the file's order; other topics are skipped unread. At most
/// [`LogLimits::DEFAULT`] is read.
pub fn read_messages(
    bytes: &[u8],
    file: &str,
    topics: &[&str],
) -> Result<Vec<LoggedMessage>, LogError> {
    read_messages_within(bytes, file, topics, LogLimits::DEFAULT)
}

/// [`read_messages`] within `limits`.
pub fn read_messages_within(
    bytes: &[u8],
    file: &str,
    topics: &[&str],
    limits: LogLimits,
) -> Result<Vec<LoggedMessage>, LogError> {
    let format = |e: mcap::McapError| LogError::Format {
        file: file.to_string(),
        message: e.to_string(),
    };
    let too_large = |message: String| LogError::TooLarge {
        file: file.to_string(),
        message,
    };
    // The chunks' sizes, from their headers, before any is decompressed.
    let mut decompressed: u64 = 0;
    for record in mcap::read::LinearReader::new(bytes).map_err(format)? {
        if let mcap::records::Record::Chunk { header, .. } = record.map_err(format)? {
            decompressed = decompressed.saturating_add(header.uncompressed_size);
        }
    }
    if decompressed > limits.decompressed_bytes {
        return Err(too_large(format!(
            "its chunks decompress to {decompressed} bytes; logs are read up to {} decompressed bytes (split the log)",
            limits.decompressed_bytes
        )));
    }
    let mut counts = vec![0usize; topics.len()];
    let mut out = Vec::new();
    for message in mcap::MessageStream::new(bytes).map_err(format)? {
        let message = message.map_err(format)?;
        let Some(which) = topics.iter().position(|t| *t == message.channel.topic) else {
            continue;
        };
        if out.len() == limits.messages {
            return Err(too_large(format!(
                "it has more than {} messages on the topics read ({}); split the log",
                limits.messages,
                topics.join(", ")
            )));
        }
        let index = counts[which];
        counts[which] += 1;
        let fields = (message.channel.message_encoding == "json")
            .then(|| serde_json::from_slice(Cow::as_ref(&message.data)).ok())
            .flatten()
            .ok_or_else(|| LogError::NotJson {
                file: file.to_string(),
                topic: message.channel.topic.clone(),
                encoding: message.channel.message_encoding.clone(),
                index,
            })?;
        out.push(LoggedMessage {
            topic: message.channel.topic.clone(),
            t: message.log_time as f64 * 1e-9,
            log_time: message.log_time,
            fields,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::runner::TraceSink;

    /// Issue 34, case 13: a log past the bounds is refused before its
    /// messages are held: the decompressed size from the chunks' headers,
    /// and the count of messages.
    #[test]
    fn a_log_past_the_bounds_is_refused_before_it_is_held() {
        let dir = std::env::temp_dir().join(format!("mecanum-mcap-bounds-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mcap");
        let header = TraceHeader {
            scenario: "s".into(),
            controller: "stsmc".into(),
            dt: 1e-3,
        };
        let mut w = McapTraceWriter::create(&path, &header).unwrap();
        for k in 0..200 {
            let sample = TraceSample {
                t: k as f64 * 0.01,
                ..TraceSample::default()
            };
            w.push(&sample).unwrap();
        }
        w.finish(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let topics = [APPLIED_TORQUE_TOPIC, POSE_TOPIC];
        let all = read_messages(&bytes, "t.mcap", &topics).unwrap();
        assert_eq!(all.len(), 400);
        let few = LogLimits {
            messages: 399,
            ..LogLimits::DEFAULT
        };
        let e = read_messages_within(&bytes, "t.mcap", &topics, few).unwrap_err();
        assert!(e.to_string().contains("more than 399 messages"), "{e}");
        let small = LogLimits {
            decompressed_bytes: 1000,
            ..LogLimits::DEFAULT
        };
        let e = read_messages_within(&bytes, "t.mcap", &topics, small).unwrap_err();
        assert!(e.to_string().contains("decompress to"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_trace_reads_back_message_for_message() {
        let dir = std::env::temp_dir().join(format!("mecanum-mcap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.mcap");
        let header = TraceHeader {
            scenario: "s".into(),
            controller: "stsmc".into(),
            dt: 1e-3,
        };
        let mut w = McapTraceWriter::create(&path, &header).unwrap();
        for k in 0..50 {
            let t = k as f64 * 0.01;
            let sample = TraceSample {
                t,
                pose: [t, -t, 0.1 * t],
                torque: [1.0 / 3.0, -2.0, t, 12.0],
                ..TraceSample::default()
            };
            w.push(&sample).unwrap();
        }
        w.finish(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let all = read_messages(&bytes, "t.mcap", &TOPICS).unwrap();
        assert_eq!(all.len(), 50 * TOPICS.len());
        let torques = read_messages(&bytes, "t.mcap", &[APPLIED_TORQUE_TOPIC]).unwrap();
        assert_eq!(torques.len(), 50);
        assert_eq!(torques[7].fields["wheel1"].as_f64(), Some(1.0 / 3.0));
        assert_eq!(torques[7].t, 0.07);
        assert!(read_messages(b"not mcap", "x.mcap", &TOPICS).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
