//! Open-loop replay: drive a plant with a logged torque time series
//! (zero-order hold between rows) and record its state. This is how a user
//! checks the model against logs from a real robot.

use std::path::Path;

use mecanum_control::integrate::{OdeSystem, Rk4, step_time};
use nalgebra::{Vector3, Vector4};

use crate::Plant;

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
    /// Fewer than two rows.
    #[error("{file}: needs at least two data rows to define a time span, found {rows}")]
    TooShort {
        /// File.
        file: String,
        /// Rows found.
        rows: usize,
    },
}

impl TorqueLog {
    /// Reads a CSV file with a header containing `t,tau1,tau2,tau3,tau4` (any order, extra columns ignored).
    pub fn read(path: &Path) -> Result<TorqueLog, TorqueLogError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| TorqueLogError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &file)
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<TorqueLog, TorqueLogError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| TorqueLogError::Read {
                file: file.to_string(),
                message: e.to_string(),
            })?
            .clone();
        let mut index = [0usize; 5];
        for (slot, name) in index.iter_mut().zip(["t", "tau1", "tau2", "tau3", "tau4"]) {
            *slot = headers.iter().position(|h| h == name).ok_or_else(|| {
                TorqueLogError::MissingColumn {
                    file: file.to_string(),
                    column: name.to_string(),
                    found: headers.iter().collect::<Vec<_>>().join(","),
                }
            })?;
        }
        let mut log = TorqueLog {
            times: Vec::new(),
            torques: Vec::new(),
        };
        for record in reader.records() {
            let record = record.map_err(|e| TorqueLogError::BadRow {
                file: file.to_string(),
                line: e.position().map(|p| p.line() as usize).unwrap_or(0),
                message: e.to_string(),
            })?;
            let line = record.position().map(|p| p.line() as usize).unwrap_or(0);
            let bad = |message: String| TorqueLogError::BadRow {
                file: file.to_string(),
                line,
                message,
            };
            let mut values = [0.0; 5];
            for (k, (&col, name)) in index
                .iter()
                .zip(["t", "tau1", "tau2", "tau3", "tau4"])
                .enumerate()
            {
                let cell = record
                    .get(col)
                    .ok_or_else(|| bad(format!("missing `{name}` value")))?;
                let v: f64 = cell
                    .parse()
                    .map_err(|_| bad(format!("`{name}` = {cell:?} is not a number")))?;
                if !v.is_finite() {
                    return Err(bad(format!("`{name}` = {cell} is not finite")));
                }
                values[k] = v;
            }
            if let Some(&last) = log.times.last() {
                if values[0] <= last {
                    return Err(bad(format!(
                        "time {} does not increase (previous row: {last})",
                        values[0]
                    )));
                }
            }
            log.times.push(values[0]);
            log.torques
                .push([values[1], values[2], values[3], values[4]]);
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
}

struct OpenLoop<'a> {
    plant: &'a Plant,
    log: &'a TorqueLog,
    limit: f64,
}

impl OdeSystem for OpenLoop<'_> {
    type Error = core::convert::Infallible;
    fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error> {
        let tau = self
            .log
            .torque_at(t)
            .map(|v| mecanum_control::math::saturate(v, self.limit));
        self.plant.derivative(t, x, &tau, dx);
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

/// Integrates the plant from the log's first to its last time with RK4 steps
/// of `dt`, torques saturated at `limit`, recording every `stride` steps.
pub fn replay(
    plant: &Plant,
    log: &TorqueLog,
    dt: f64,
    limit: f64,
    stride: u64,
    pose: Vector3<f64>,
) -> Vec<ReplaySample> {
    let n = plant.dimension();
    let mut x = vec![0.0; n];
    plant.initial_state(&pose, &Vector3::zeros(), &mut x);
    let t0 = log.times[0];
    let t1 = *log.times.last().expect("two rows");
    let steps = ((t1 - t0) / dt).floor() as u64;
    let mut rk4 = Rk4::new(std::array::from_fn(|_| vec![0.0; n]));
    let mut sys = OpenLoop { plant, log, limit };
    let record = |t: f64, x: &[f64]| {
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
    };
    let mut out = Vec::with_capacity((steps / stride.max(1) + 1) as usize);
    for k in 0..=steps {
        let t = step_time(t0, dt, k);
        if k % stride.max(1) == 0 {
            out.push(record(t, &x));
        }
        if k == steps {
            break;
        }
        let Ok(()) = rk4.step(&mut sys, t, dt, &mut x);
    }
    out
}

/// A replay trace as CSV text.
pub fn replay_csv(samples: &[ReplaySample]) -> String {
    let mut out = REPLAY_COLUMNS.join(",");
    out.push('\n');
    for s in samples {
        let mut row = [0.0; 11];
        row[0] = s.t;
        row[1..].copy_from_slice(&s.values);
        crate::writers::push_row(&mut out, &row);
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
