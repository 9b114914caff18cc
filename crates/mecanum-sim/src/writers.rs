//! Writers: CSV traces and JSON, always through a temporary file renamed into
//! place, so a reader never sees a truncated file under its final name.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::response::TraceSample;

/// A write failure, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// The target file.
    pub path: PathBuf,
    /// The cause.
    pub source: std::io::Error,
}

/// Held by [`write_atomic`] from the creation of a temporary file to its
/// rename, so whoever holds it knows that no temporary file of this process
/// exists.
static OUTPUT_LOCK: Mutex<()> = Mutex::new(());

/// Waits until no result file of this process is half-written, and keeps any
/// new one from starting while the returned guard lives.
///
/// For an interrupt handler: it takes the guard and exits the process while
/// holding it, so every result file is either complete under its final name
/// or was never created. Writers that run meanwhile block in
/// [`write_atomic`] until the process is gone.
pub fn hold_outputs() -> MutexGuard<'static, ()> {
    OUTPUT_LOCK.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Writes `bytes` to `path` atomically: `path.tmp` first, then a rename; on
/// failure the temporary file is removed and `path` is untouched. Writes are
/// serialised by the lock of [`hold_outputs`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let _no_interrupt_meanwhile = hold_outputs();
    let err = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    let result = written.and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        // A failed write (e.g. a full disk) leaves no half-written temporary.
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

/// The trace as CSV text, one row per sample, columns [`TraceSample::COLUMNS`].
pub fn trace_csv(samples: &[TraceSample]) -> String {
    let mut out = String::with_capacity(samples.len() * 400 + 400);
    out.push_str(&TraceSample::COLUMNS.join(","));
    out.push('\n');
    for s in samples {
        push_row(&mut out, &s.values());
    }
    out
}

/// Appends `values` as one CSV row (shortest round-trip float formatting).
pub fn push_row(out: &mut String, values: &[f64]) {
    use std::fmt::Write as _;
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{v}");
    }
    out.push('\n');
}

/// Writes a trace CSV atomically.
pub fn write_trace_csv(path: &Path, samples: &[TraceSample]) -> Result<(), WriteError> {
    write_atomic(path, trace_csv(samples).as_bytes())
}

/// Writes pretty JSON atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), WriteError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| WriteError {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("mecanum-writers-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        write_atomic(&p, b"t,x\n0,1\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "t,x\n0,1\n");
        assert!(!dir.join("a.csv.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn no_file_is_started_while_the_outputs_are_held() {
        let dir = std::env::temp_dir().join(format!("mecanum-hold-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("held.csv");
        let held = hold_outputs();
        let writer = {
            let p = p.clone();
            std::thread::spawn(move || write_atomic(&p, b"t\n0\n"))
        };
        // However long the holder waits, the writer cannot have created
        // anything: not the file, not its temporary.
        std::thread::sleep(std::time::Duration::from_millis(50));
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(names.is_empty(), "{names:?} written while held");
        drop(held);
        writer.join().unwrap().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "t\n0\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn floats_round_trip() {
        let mut s = String::new();
        push_row(&mut s, &[0.1, 1.0 / 3.0, -2e-300]);
        let back: Vec<f64> = s.trim().split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(back, vec![0.1, 1.0 / 3.0, -2e-300]);
    }
}
