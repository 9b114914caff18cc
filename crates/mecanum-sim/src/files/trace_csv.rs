//! The trace as CSV, written and read back: `mecanum run`'s
//! `<scenario>-<controller>.csv` (and `compare`'s, `reproduce`'s, the
//! Python package's, the browser page's). One header of column names
//! ([`header`]), one row per recorded sample, each number in the fewest
//! digits that read back to the same `f64` ([`push_number`]). Written whole
//! ([`trace_csv`]), row by row while a run goes on ([`TraceWriter`], or
//! [`push_sample`] into a string, as the page does), and read back by name
//! with errors located at `file:line` ([`TraceTable`], for `mecanum animate`).

use std::path::Path;

use crate::files::writers::{StreamFile, WriteError};
use crate::simulation::input::{BoundedLines, ScenarioError, quoted, repeated_column};
use crate::simulation::runner::recording::TraceSink;
use crate::simulation::trace::{TraceColumns, TraceSample};

/// The header line of a trace with `columns`, with its newline.
pub fn header(columns: TraceColumns) -> String {
    let mut line = TraceSample::columns(columns).join(",");
    line.push('\n');
    line
}

/// Appends one sample as a row of a trace with `columns`.
pub fn push_sample(out: &mut String, sample: &TraceSample, columns: TraceColumns) {
    push_row(out, &sample.values()[..columns.len()]);
}

/// The trace as CSV text, one row per sample, the columns of `columns`
/// ([`TraceSample::columns`]).
pub fn trace_csv(samples: &[TraceSample], columns: TraceColumns) -> String {
    let mut out = String::with_capacity(samples.len() * 400 + 400);
    out.push_str(&header(columns));
    for s in samples {
        push_sample(&mut out, s, columns);
    }
    out
}

/// Appends `values` as one CSV row, each number in the fewest digits that
/// read back to the same f64 ([`push_number`]).
pub fn push_row(out: &mut String, values: &[f64]) {
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_number(out, *v);
    }
    out.push('\n');
}

/// Appends `v` in the fewest digits that read back to the same f64: plain
/// (`12`, `0.5`, `-4.949962677172921`) for magnitudes in [1e-4, 1e15), in
/// scientific notation (`1.1102230246251565e-16`) outside, where plain
/// notation would spell out the zeros (`0.000000000000000111...`).
///
/// ```
/// let mut s = String::new();
/// mecanum_sim::files::trace_csv::push_number(&mut s, 1.1102230246251565e-16);
/// s.push(' ');
/// mecanum_sim::files::trace_csv::push_number(&mut s, 12.0);
/// assert_eq!(s, "1.1102230246251565e-16 12");
/// ```
pub fn push_number(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    let a = v.abs();
    let _ = if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    };
}

/// A trace CSV written row by row while its run goes on (a [`StreamFile`]);
/// its bytes equal [`trace_csv`]'s.
pub struct TraceWriter {
    file: StreamFile,
    line: String,
    columns: TraceColumns,
}

impl TraceWriter {
    /// Starts `path.tmp` with the header of `columns`.
    pub fn create(path: &Path, columns: TraceColumns) -> Result<TraceWriter, WriteError> {
        let mut file = StreamFile::create(path)?;
        file.write_all(header(columns).as_bytes())
            .map_err(|source| WriteError {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(TraceWriter {
            file,
            line: String::with_capacity(1024),
            columns,
        })
    }

    /// Flushes the rows to disk and renames the file to `to`.
    pub fn finish(self, to: &Path) -> Result<(), WriteError> {
        self.file.finish(to)
    }
}

impl TraceSink for TraceWriter {
    fn push(&mut self, sample: &TraceSample) -> std::io::Result<()> {
        self.line.clear();
        push_sample(&mut self.line, sample, self.columns);
        self.file.write_all(self.line.as_bytes())
    }
}

/// The columns a trace needs to be drawn: time, pose, reference, wheel torques.
pub const DRAWN_COLUMNS: [&str; 11] = [
    "t",
    "x",
    "y",
    "theta",
    "x_ref",
    "y_ref",
    "theta_ref",
    "tau1",
    "tau2",
    "tau3",
    "tau4",
];

/// The largest trace file read: 2 GB, the largest a run writes unasked
/// (`runner::settings::MAX_TRACE_BYTES`).
pub const MAX_TRACE_FILE_BYTES: u64 = crate::simulation::runner::settings::MAX_TRACE_BYTES;

/// A trace read back: its columns, each a vector of the rows' values.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceTable {
    /// The header's names, in order.
    pub names: Vec<String>,
    /// `columns[j][i]`: row `i` of column `names[j]`.
    pub columns: Vec<Vec<f64>>,
}

impl TraceTable {
    /// Reads a trace CSV; `required` columns must be present.
    pub fn read(path: &Path, required: &[&str]) -> Result<TraceTable, ScenarioError> {
        let file = path.display().to_string();
        let whole = |message: String| ScenarioError::whole_file(&file, message);
        let metadata =
            std::fs::metadata(path).map_err(|e| whole(format!("cannot read the file: {e}")))?;
        if !metadata.is_file() {
            return Err(whole(
                "not a regular file (a directory, a device or a pipe); give a trace CSV".into(),
            ));
        }
        if metadata.len() > MAX_TRACE_FILE_BYTES {
            return Err(whole(format!(
                "the file has {} bytes; trace files are read up to {MAX_TRACE_FILE_BYTES} bytes",
                metadata.len()
            )));
        }
        // Bounded while reading too: a file that grows, or one line without
        // end, stops the reader rather than memory.
        let file =
            std::fs::File::open(path).map_err(|e| whole(format!("cannot read the file: {e}")))?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(BoundedLines::with_limit(file, MAX_TRACE_FILE_BYTES));
        let names: Vec<String> = reader
            .headers()
            .map_err(|e| whole(format!("cannot read the header: {e}")))?
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        if let Some(name) = repeated_column(names.iter().map(String::as_str)) {
            return Err(whole(format!("the header names column {name} twice")));
        }
        let missing: Vec<&str> = required
            .iter()
            .copied()
            .filter(|c| !names.iter().any(|n| n == c))
            .collect();
        if !missing.is_empty() {
            return Err(whole(format!(
                "not a mecanum trace: no column {} (a trace CSV of `mecanum run`, `compare`, Python or the page)",
                missing.join(", ")
            )));
        }
        let mut columns = vec![Vec::new(); names.len()];
        for (i, record) in reader.records().enumerate() {
            let line = i + 2;
            let at = |message: String| ScenarioError {
                line,
                ..whole(message)
            };
            let record = record.map_err(|e| at(format!("{e}")))?;
            for (j, cell) in record.iter().enumerate() {
                let value: f64 = cell.trim().parse().map_err(|_| {
                    at(format!(
                        "column {}: {} is not a number",
                        names[j],
                        quoted(cell)
                    ))
                })?;
                columns[j].push(value);
            }
        }
        if columns.first().is_none_or(Vec::is_empty) {
            return Err(whole("the trace has no rows".into()));
        }
        let table = TraceTable { names, columns };
        if let Some(ts) = table.column("t") {
            check_times(ts).map_err(|(row, message)| ScenarioError {
                line: row + 2,
                ..whole(message)
            })?;
        }
        Ok(table)
    }

    /// The column `name`, if the trace has it.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let j = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[j])
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The index of the last row at or before time `t` (rows in time order).
    pub fn row_at(&self, t: f64) -> usize {
        let ts = self.column("t").unwrap_or(&[]);
        ts.partition_point(|&x| x <= t).saturating_sub(1)
    }
}

/// A trace's times are finite and increase from row to row: the row (from
/// 0) and what is wrong, otherwise.
fn check_times(ts: &[f64]) -> Result<(), (usize, String)> {
    for (i, &t) in ts.iter().enumerate() {
        if !t.is_finite() {
            return Err((i, format!("column t: {t} is not a finite time")));
        }
        if i > 0 && t <= ts[i - 1] {
            return Err((
                i,
                format!(
                    "column t: {t} s does not come after the row before it ({} s): a trace's rows are in time order",
                    ts[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::files::writers::hold_outputs_and_discard_streams;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("mecanum-trace-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_trace_reads_back_by_column_and_a_bad_cell_is_located() {
        let path = write("ok.csv", "t,x\n0,1.5\n0.5,2\n1,NaN\n");
        let t = TraceTable::read(&path, &["t", "x"]).unwrap();
        assert_eq!(t.rows(), 3);
        assert_eq!(t.column("x").unwrap()[..2], [1.5, 2.0]);
        assert!(t.column("x").unwrap()[2].is_nan());
        assert_eq!((t.row_at(-1.0), t.row_at(0.7), t.row_at(9.0)), (0, 1, 2));

        let path = write("bad.csv", "t,x\n0,1\n0.5,oops\n");
        let e = TraceTable::read(&path, &["t"]).unwrap_err();
        assert_eq!(e.line, 3);
        assert!(
            e.to_string().contains("column x: \"oops\" is not a number"),
            "{e}"
        );

        let path = write("missing.csv", "t,x\n0,1\n");
        let e = TraceTable::read(&path, &DRAWN_COLUMNS).unwrap_err();
        assert!(e.to_string().contains("no column y, theta"), "{e}");
    }

    #[test]
    fn a_streamed_trace_equals_the_whole_one_and_leaves_no_temporary() {
        use crate::simulation::runner::TraceSink;
        let dir = std::env::temp_dir().join(format!("mecanum-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let samples: Vec<TraceSample> = (0..5)
            .map(|k| TraceSample {
                t: k as f64 * 0.1,
                pose: [1.0 / 3.0, -2e-300, k as f64],
                ..TraceSample::default()
            })
            .collect();
        let p = dir.join("s.csv");
        for columns in [TraceColumns::WithOwnFunnel, TraceColumns::WithoutOwnFunnel] {
            let mut w = TraceWriter::create(&p, columns).unwrap();
            assert!(dir.join("s.csv.tmp").exists());
            for s in &samples {
                w.push(s).unwrap();
            }
            w.finish(&p).unwrap();
            let text = std::fs::read_to_string(&p).unwrap();
            assert_eq!(text, trace_csv(&samples, columns));
            let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            assert_eq!(header.len(), columns.len());
            assert_eq!(
                header.contains(&"rho1"),
                columns == TraceColumns::WithOwnFunnel
            );
        }
        assert!(!dir.join("s.csv.tmp").exists());
        // Dropped unfinished (a failed write, an error elsewhere): nothing left.
        let q = dir.join("q.csv");
        let w = TraceWriter::create(&q, TraceColumns::default()).unwrap();
        drop(w);
        assert!(!dir.join("q.csv.tmp").exists() && !q.exists());
        // The interrupt handler removes a stream in progress.
        let r = dir.join("r.csv");
        let _w = TraceWriter::create(&r, TraceColumns::default()).unwrap();
        drop(hold_outputs_and_discard_streams());
        assert!(!dir.join("r.csv.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn floats_round_trip() {
        let values = [
            0.1,
            1.0 / 3.0,
            -2e-300,
            1.1102230246251565e-16,
            -0.0,
            1e-4,
            9.999999999999999e-5,
            1e15,
            -7919.859666165109,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
        ];
        let mut s = String::new();
        push_row(&mut s, &values);
        let back: Vec<f64> = s.trim().split(',').map(|v| v.parse().unwrap()).collect();
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} read back as {b} from {s}");
        }
        // No cell spells out a run of zeros.
        assert!(!s.contains("00000"), "{s}");
    }
}
