//! Open-loop replay: drive a plant with a logged torque time series
//! (zero-order hold between rows) and record its state. This is how a user
//! checks the model against logs from a real robot.
//!
//! Each RK4 step `[t_k, t_k + dt)` is integrated with the torque of the row
//! that holds at its start, `t_i <= t_k` (a zero-order hold over the step,
//! as the sampled-data runner does): RK4's last stage is not given the next
//! row's torque. The log is read row by row ([`LogRows`]), so memory does not
//! depend on its length; [`scan`] checks a whole file and finds its span
//! before a run, [`replay_rows`] integrates while reading.

use std::io::Read;
use std::path::Path;

use mecanum_control::integrate::{OdeSystem, Rk4, step_time};
use nalgebra::{Vector3, Vector4};

use crate::Plant;
use crate::scenario::quoted;

/// A torque log: rows `(t, tau1..tau4)` with strictly increasing, finite time.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueLog {
    /// Row times, s.
    pub times: Vec<f64>,
    /// Wheel torques per row, N m.
    pub torques: Vec<[f64; 4]>,
}

/// A bad torque file.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum TorqueLogError {
    /// The file cannot be read.
    #[error("cannot read {file}: {message}")]
    Read {
        /// File.
        file: String,
        /// Cause.
        message: String,
    },
    /// A required column is missing from the header.
    #[error(
        "{file}: header has no `{column}` column; required columns are t,tau1,tau2,tau3,tau4 (found: {found})"
    )]
    MissingColumn {
        /// File.
        file: String,
        /// The missing column.
        column: String,
        /// The header found.
        found: String,
    },
    /// A cell is not a finite number, or time does not increase.
    #[error("{file}: line {line}: {message}")]
    BadRow {
        /// File.
        file: String,
        /// 1-based line number in the file.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The plant state became NaN or infinite.
    #[error("the replay diverged at t = {t:.6} s: the plant state `{what}` became non-finite")]
    Diverged {
        /// Time of the first non-finite state, s.
        t: f64,
        /// Which state entry.
        what: String,
    },
    /// Fewer than two rows.
    #[error("{file}: needs at least two data rows to define a time span, found {rows}")]
    TooShort {
        /// File.
        file: String,
        /// Rows found.
        rows: usize,
    },
}

/// One row of a torque log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRow {
    /// Time, s.
    pub t: f64,
    /// Wheel torques, N m.
    pub torque: [f64; 4],
}

/// The rows of a torque CSV, read one at a time and checked: the header has
/// `t,tau1,tau2,tau3,tau4` (any order, extra columns ignored), every value is
/// a finite number, time increases strictly. Lines starting with `#` are
/// comments.
pub struct LogRows<R: Read> {
    file: String,
    reader: csv::Reader<R>,
    index: [usize; 5],
    record: csv::StringRecord,
    last: Option<f64>,
}

const COLUMNS: [&str; 5] = ["t", "tau1", "tau2", "tau3", "tau4"];

impl LogRows<crate::input::BoundedLines<std::fs::File>> {
    /// Opens a file, read through [`crate::input::BoundedLines`] (bounded
    /// memory whatever the file is: `/dev/zero` is refused).
    pub fn open(path: &Path) -> Result<Self, TorqueLogError> {
        let file = path.display().to_string();
        let read_error = |message: String| TorqueLogError::Read {
            file: file.clone(),
            message,
        };
        if path.is_dir() {
            return Err(read_error("is a directory, not a file".into()));
        }
        let f = std::fs::File::open(path).map_err(|e| read_error(e.to_string()))?;
        LogRows::new(crate::input::BoundedLines::new(f), &file)
    }
}

impl<R: Read> LogRows<R> {
    /// Reads the header from `source`; `file` names it in errors.
    pub fn new(source: R, file: &str) -> Result<Self, TorqueLogError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(source);
        let headers = reader
            .headers()
            .map_err(|e| TorqueLogError::Read {
                file: file.to_string(),
                message: e.to_string(),
            })?
            .clone();
        if let Some(name) = crate::input::repeated_column(headers.iter()) {
            return Err(TorqueLogError::Read {
                file: file.to_string(),
                message: format!(
                    "the header names the column `{name}` twice; name each column once"
                ),
            });
        }
        let mut index = [0usize; 5];
        for (slot, name) in index.iter_mut().zip(COLUMNS) {
            *slot = headers.iter().position(|h| h == name).ok_or_else(|| {
                let found = headers.iter().collect::<Vec<_>>().join(",");
                TorqueLogError::MissingColumn {
                    file: file.to_string(),
                    column: name.to_string(),
                    found: quoted(&found),
                }
            })?;
        }
        Ok(LogRows {
            file: file.to_string(),
            reader,
            index,
            record: csv::StringRecord::new(),
            last: None,
        })
    }

    /// The next row, `None` at the end of the file.
    pub fn next_row(&mut self) -> Result<Option<LogRow>, TorqueLogError> {
        let more =
            self.reader
                .read_record(&mut self.record)
                .map_err(|e| TorqueLogError::BadRow {
                    file: self.file.clone(),
                    line: e.position().map(|p| p.line() as usize).unwrap_or(0),
                    message: e.to_string(),
                })?;
        if !more {
            return Ok(None);
        }
        let line = self
            .record
            .position()
            .map(|p| p.line() as usize)
            .unwrap_or(0);
        let bad = |message: String| TorqueLogError::BadRow {
            file: self.file.clone(),
            line,
            message,
        };
        let mut values = [0.0; 5];
        for (k, (&col, name)) in self.index.iter().zip(COLUMNS).enumerate() {
            let cell = self
                .record
                .get(col)
                .ok_or_else(|| bad(format!("missing `{name}` value")))?;
            let v: f64 = cell
                .parse()
                .map_err(|_| bad(format!("`{name}` = {} is not a number", quoted(cell))))?;
            if !v.is_finite() {
                return Err(bad(format!("`{name}` = {} is not finite", quoted(cell))));
            }
            values[k] = v;
        }
        if let Some(last) = self.last {
            if values[0] <= last {
                return Err(bad(format!(
                    "time {} does not increase (previous row: {last})",
                    values[0]
                )));
            }
        }
        self.last = Some(values[0]);
        Ok(Some(LogRow {
            t: values[0],
            torque: [values[1], values[2], values[3], values[4]],
        }))
    }
}

/// What [`scan`] finds in a whole log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogSpan {
    /// First row's time, s.
    pub start: f64,
    /// Last row's time, s.
    pub end: f64,
    /// Number of rows.
    pub rows: u64,
}

/// Checks every row of a log file and returns its span (at least two rows),
/// reading it once with constant memory.
pub fn scan(path: &Path) -> Result<LogSpan, TorqueLogError> {
    let mut rows = LogRows::open(path)?;
    let mut span = LogSpan {
        start: 0.0,
        end: 0.0,
        rows: 0,
    };
    while let Some(row) = rows.next_row()? {
        if span.rows == 0 {
            span.start = row.t;
        }
        span.end = row.t;
        span.rows += 1;
    }
    if span.rows < 2 {
        return Err(TorqueLogError::TooShort {
            file: path.display().to_string(),
            rows: span.rows as usize,
        });
    }
    Ok(span)
}

impl TorqueLog {
    /// Reads a whole CSV file into memory (see [`LogRows`] for the format);
    /// [`replay_rows`] reads a file of any length without this.
    pub fn read(path: &Path) -> Result<TorqueLog, TorqueLogError> {
        Self::collect(LogRows::open(path)?, &path.display().to_string())
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<TorqueLog, TorqueLogError> {
        Self::collect(LogRows::new(text.as_bytes(), file)?, file)
    }

    fn collect<R: Read>(mut rows: LogRows<R>, file: &str) -> Result<TorqueLog, TorqueLogError> {
        let mut log = TorqueLog {
            times: Vec::new(),
            torques: Vec::new(),
        };
        while let Some(row) = rows.next_row()? {
            log.times.push(row.t);
            log.torques.push(row.torque);
        }
        if log.times.len() < 2 {
            return Err(TorqueLogError::TooShort {
                file: file.to_string(),
                rows: log.times.len(),
            });
        }
        Ok(log)
    }

    /// The held torque at `t`: the last row with `t_i <= t`.
    pub fn torque_at(&self, t: f64) -> Vector4<f64> {
        let i = self.times.partition_point(|&ti| ti <= t).saturating_sub(1);
        Vector4::from(self.torques[i])
    }

    /// The rows, as a replay reads them.
    pub fn rows(&self) -> impl Iterator<Item = Result<LogRow, TorqueLogError>> + '_ {
        self.times
            .iter()
            .zip(&self.torques)
            .map(|(&t, &torque)| Ok(LogRow { t, torque }))
    }
}

impl<R: Read> Iterator for LogRows<R> {
    type Item = Result<LogRow, TorqueLogError>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_row().transpose()
    }
}

/// The plant with the torque of the current step held.
struct OpenLoop<'a> {
    plant: &'a Plant,
    torque: Vector4<f64>,
}

impl OdeSystem for OpenLoop<'_> {
    type Error = core::convert::Infallible;
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error> {
        self.plant.derivative(t, x, &self.torque, dx);
        Ok(())
    }
}

/// One replay output row: time, pose, world velocity, wheel speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplaySample {
    /// Time, s.
    pub t: f64,
    /// `(x, y, theta, xdot, ydot, thetadot, w1, w2, w3, w4)`.
    pub values: [f64; 10],
}

/// Column names of a replay trace.
pub const REPLAY_COLUMNS: [&str; 11] = [
    "t", "x", "y", "theta", "xdot", "ydot", "thetadot", "w1", "w2", "w3", "w4",
];

/// How a replay ended early: a bad row found while integrating, the state
/// diverging, or the output failing.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log (a bad row) or the plant (divergence).
    #[error(transparent)]
    Log(#[from] TorqueLogError),
    /// The output could not take a row.
    #[error("cannot write the replay trace: {0}")]
    Output(#[from] std::io::Error),
}

/// How far after a step's start, in steps, a log row still counts as
/// holding from it.
pub const HOLD_TOLERANCE: f64 = 1e-6;

/// Integrates the plant over `span` (the log's first to last time) with RK4
/// steps of `dt` from `pose` and world `velocity`, each step with the
/// torque of the row holding at its start saturated at `limit`, and hands
/// every `stride`-th state to `record`.
/// Reads `rows` as it goes. Stops at a non-finite state
/// ([`TorqueLogError::Diverged`], naming time and state entry).
pub fn replay_rows(
    plant: &Plant,
    rows: impl Iterator<Item = Result<LogRow, TorqueLogError>>,
    span: &LogSpan,
    dt: f64,
    limit: f64,
    stride: u64,
    pose: Vector3<f64>,
    velocity: Vector3<f64>,
    record: &mut dyn FnMut(&ReplaySample) -> std::io::Result<()>,
) -> Result<u64, ReplayError> {
    let n = plant.dimension();
    let mut x = vec![0.0; n];
    plant.initial_state(&pose, &velocity, &mut x);
    let t0 = span.start;
    let steps = ((span.end - t0) / dt).floor() as u64;
    let stride = stride.max(1);
    let mut rk4 = Rk4::new(std::array::from_fn(|_| vec![0.0; n]));
    let mut rows = rows.peekable();
    let mut current: Option<LogRow> = None;
    let mut sys = OpenLoop {
        plant,
        torque: Vector4::zeros(),
    };
    let mut written = 0;
    for k in 0..=steps {
        let t = step_time(t0, dt, k);
        if k % stride == 0 {
            record(&sample(plant, t, &x))?;
            written += 1;
        }
        if k == steps {
            break;
        }
        // The row that holds at t_k: the last with t_i <= t_k, up to
        // `HOLD_TOLERANCE` dt: a log's time stamps (rounded to ns in MCAP,
        // or written in decimal) can land a hair after the step they
        // belong to, which would otherwise hold the previous row a step longer.
        let holds_until = t + HOLD_TOLERANCE * dt;
        while let Some(next) = rows.peek() {
            match next {
                Ok(row) if row.t <= holds_until => current = rows.next().and_then(Result::ok),
                Ok(_) => break,
                Err(_) => return Err(rows.next().expect("peeked").expect_err("an error").into()),
            }
        }
        let held = current.map_or([0.0; 4], |r| r.torque);
        sys.torque = Vector4::from(held).map(|v| mecanum_control::math::saturate(v, limit));
        let Ok(()) = rk4.step(&mut sys, t, dt, &mut x);
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(TorqueLogError::Diverged {
                t: step_time(t0, dt, k + 1),
                what: plant.state_name(i).to_string(),
            }
            .into());
        }
    }
    Ok(written)
}

fn sample(plant: &Plant, t: f64, x: &[f64]) -> ReplaySample {
    let m = plant.measure(x);
    let w = plant.wheel_speeds(x);
    ReplaySample {
        t,
        values: [
            m.pose.x,
            m.pose.y,
            m.pose.z,
            m.velocity.x,
            m.velocity.y,
            m.velocity.z,
            w[0],
            w[1],
            w[2],
            w[3],
        ],
    }
}

/// [`replay_rows`] of an in-memory log, collected.
pub fn replay(
    plant: &Plant,
    log: &TorqueLog,
    dt: f64,
    limit: f64,
    stride: u64,
    pose: Vector3<f64>,
) -> Result<Vec<ReplaySample>, ReplayError> {
    let span = LogSpan {
        start: log.times[0],
        end: *log.times.last().expect("two rows"),
        rows: log.times.len() as u64,
    };
    let mut out = Vec::new();
    replay_rows(
        plant,
        log.rows(),
        &span,
        dt,
        limit,
        stride,
        pose,
        Vector3::zeros(),
        &mut |s| {
            out.push(*s);
            Ok(())
        },
    )?;
    Ok(out)
}

/// The CSV header of a replay trace, with its newline.
pub fn replay_header() -> String {
    let mut out = REPLAY_COLUMNS.join(",");
    out.push('\n');
    out
}

/// One replay row as CSV, appended to `out`.
pub fn push_replay_row(out: &mut String, s: &ReplaySample) {
    let mut row = [0.0; 11];
    row[0] = s.t;
    row[1..].copy_from_slice(&s.values);
    crate::writers::push_row(out, &row);
}

/// A replay trace as CSV text.
pub fn replay_csv(samples: &[ReplaySample]) -> String {
    let mut out = replay_header();
    for s in samples {
        push_replay_row(&mut out, s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_row() {
        let e = TorqueLog::parse("t,tau1,tau2,tau3\n0,1,2,3\n", "f.csv").unwrap_err();
        assert!(
            matches!(e, TorqueLogError::MissingColumn { ref column, .. } if column == "tau4"),
            "{e}"
        );
        let e = TorqueLog::parse("t,tau1,tau2,tau3,tau4\n0,1,2,3,4\n0.1,NaN,0,0,0\n", "f.csv")
            .unwrap_err();
        assert!(matches!(e, TorqueLogError::BadRow { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("tau1"));
        let e = TorqueLog::parse(
            "t,tau1,tau2,tau3,tau4\n0,1,2,3,4\n0.2,0,0,0,0\n0.1,0,0,0,0\n",
            "f.csv",
        )
        .unwrap_err();
        assert!(matches!(e, TorqueLogError::BadRow { line: 4, .. }), "{e}");
        assert!(e.to_string().contains("does not increase"));
        let e = TorqueLog::parse("t,tau1,tau2,tau3,tau4\ninf,1,2,3,4\n1,0,0,0,0\n", "f.csv")
            .unwrap_err();
        assert!(matches!(e, TorqueLogError::BadRow { line: 2, .. }), "{e}");
        let e = TorqueLog::parse("t,tau1,tau2,tau3,tau4\n0,1,2,3,4\n", "f.csv").unwrap_err();
        assert!(matches!(e, TorqueLogError::TooShort { rows: 1, .. }));
    }

    #[test]
    fn a_step_of_torque_is_held_over_each_step_exactly() {
        // No friction, no disturbance, the design plant (18) at theta = 0:
        // a torque on all four wheels pushing along x gives a constant
        // acceleration, so x(t) is piecewise quadratic and RK4 with the
        // torque held over each step is exact. The torque changes at a row
        // that falls on a step boundary (t = 0.5): an integrator that gave
        // the last stage of [0.4, 0.5) the next row's torque would be off.
        let plant = Plant {
            kind: crate::PlantKind::Design,
            model: mecanum_control::RobotModel::new(Default::default()).unwrap(),
            friction: crate::ViscousFriction::constant([0.0; 4]),
            disturbance: crate::WheelDisturbance::none(),
        };
        // The wheel torques that accelerate the robot along x at 1 m/s^2 (17).
        let up = plant.model.wheel_torques(0.0, &Vector3::new(1.0, 0.0, 0.0));
        let row = |t: f64, scale: f64| {
            format!(
                "{t},{},{},{},{}\n",
                scale * up[0],
                scale * up[1],
                scale * up[2],
                scale * up[3]
            )
        };
        let text = format!(
            "t,tau1,tau2,tau3,tau4\n{}{}{}",
            row(0.0, 1.0),
            row(0.5, -2.0),
            row(1.0, -2.0)
        );
        let log = TorqueLog::parse(&text, "f").unwrap();
        let samples = replay(&plant, &log, 0.1, 12.0, 1, Vector3::zeros()).unwrap();
        let a1 = 1.0;
        let exact = |t: f64| {
            if t <= 0.5 {
                0.5 * a1 * t * t
            } else {
                let (x5, v5) = (0.5 * a1 * 0.25, a1 * 0.5);
                x5 + v5 * (t - 0.5) - a1 * (t - 0.5) * (t - 0.5)
            }
        };
        assert_eq!(samples.len(), 11);
        for s in &samples {
            let want = exact(s.t);
            assert!(
                (s.values[0] - want).abs() <= 1e-13 * want.abs().max(1.0),
                "t = {}: x = {:e}, exact {want:e}",
                s.t,
                s.values[0]
            );
        }
    }

    #[test]
    fn a_diverging_replay_stops_and_names_the_state() {
        let plant = Plant {
            kind: crate::PlantKind::WheelSpace,
            model: mecanum_control::RobotModel::new(Default::default()).unwrap(),
            friction: crate::ViscousFriction::constant([0.0; 4]),
            disturbance: crate::WheelDisturbance::none(),
        };
        let log = TorqueLog::parse(
            "t,tau1,tau2,tau3,tau4\n0,1e308,1e308,1e308,1e308\n10,0,0,0,0\n",
            "f",
        )
        .unwrap();
        let e = replay(&plant, &log, 0.1, f64::MAX, 1, Vector3::zeros()).unwrap_err();
        assert!(
            matches!(e, ReplayError::Log(TorqueLogError::Diverged { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("diverged at t = "), "{e}");
    }

    #[test]
    fn long_cells_are_cut_in_messages() {
        let long = "x".repeat(10_000);
        let e = TorqueLog::parse(
            &format!("t,tau1,tau2,tau3,tau4\n0,{long},0,0,0\n1,0,0,0,0\n"),
            "f",
        )
        .unwrap_err()
        .to_string();
        assert!(e.len() < 200, "{} characters", e.len());
        assert!(e.contains("..."), "{e}");
    }

    #[test]
    fn zero_order_hold() {
        let log = TorqueLog::parse(
            "t,tau1,tau2,tau3,tau4\n0,1,0,0,0\n1,2,0,0,0\n2,3,0,0,0\n",
            "f",
        )
        .unwrap();
        assert_eq!(log.torque_at(0.5)[0], 1.0);
        assert_eq!(log.torque_at(1.0)[0], 2.0);
        assert_eq!(log.torque_at(5.0)[0], 3.0);
    }
}
