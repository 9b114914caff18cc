//! Reading a trace CSV back (`mecanum run`'s `<scenario>-<controller>.csv`,
//! `compare`'s, the Python package's, the browser page's): the columns by
//! name, every cell a number, errors located at `file:line`. `mecanum
//! animate` reads traces with it.

use std::path::Path;

use crate::simulation::input::{BoundedLines, ScenarioError, quoted, repeated_column};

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
}
