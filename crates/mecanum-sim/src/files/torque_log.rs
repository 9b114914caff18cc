//! A torque log for `replay`: a CSV of rows `t,tau1..tau4` (N m), read row
//! by row within the size limit ([`LogRows`]) or whole ([`TorqueLog`]),
//! checked for increasing finite times before a replay starts ([`scan`]).

use std::io::Read;
use std::path::Path;

use nalgebra::Vector4;

use crate::simulation::input::quoted;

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

impl LogRows<crate::simulation::input::BoundedLines<std::fs::File>> {
    /// Opens a file, read through [`crate::simulation::input::BoundedLines`] (bounded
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
        LogRows::new(crate::simulation::input::BoundedLines::new(f), &file)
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
        if let Some(name) = crate::simulation::input::repeated_column(headers.iter()) {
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
    /// `studies::replay::replay_rows` reads a file of any length without this.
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
