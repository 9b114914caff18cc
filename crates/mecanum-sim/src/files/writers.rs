//! Result files written atomically: through a temporary file renamed into
//! place, so a reader never sees a truncated file under its final name
//! ([`write_atomic`], [`write_json`]), or streamed while a run goes on into
//! a temporary file renamed when it ends ([`StreamFile`], which
//! [`crate::files::trace_csv::TraceWriter`] writes a trace into, so memory
//! does not grow with the horizon); and the output directory's lock and
//! record of what the last command wrote there.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::simulation::input::io_cause;

/// A write failure, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {}", path.display(), io_cause(source))]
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

/// The lock file that [`lock_output_directory`] keeps in an output directory
/// (left in place: removing it could let two commands lock two files).
pub const LOCK_FILE: &str = ".mecanum.lock";

/// An exclusive hold on an output directory, for as long as it lives.
#[derive(Debug)]
pub struct DirectoryLock {
    _file: std::fs::File,
}

/// Why an output directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum DirectoryError {
    /// Another process holds the directory's lock.
    #[error(
        "output directory {} is in use by another mecanum command (it holds {}); wait for it to finish or choose another --out",
        dir.display(),
        LOCK_FILE
    )]
    InUse {
        /// The directory.
        dir: PathBuf,
    },
    /// The path exists and is not a directory.
    #[error("--out {}: {what}", dir.display())]
    NotADirectory {
        /// The path given.
        dir: PathBuf,
        /// What it is instead.
        what: String,
    },
    /// The directory or its lock file cannot be created.
    #[error("cannot use {} as output directory: {source}", dir.display())]
    Io {
        /// The directory.
        dir: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Creates `dir` if needed and takes an exclusive lock on it (an advisory
/// `flock` on [`LOCK_FILE`] inside it), so that two commands never write
/// into one directory at once. Refuses a path that is a file or a dangling
/// symbolic link, saying which.
pub fn lock_output_directory(dir: &Path) -> Result<DirectoryLock, DirectoryError> {
    if let Ok(meta) = std::fs::symlink_metadata(dir) {
        let not_a_dir = |what: String| DirectoryError::NotADirectory {
            dir: dir.to_path_buf(),
            what,
        };
        if meta.file_type().is_symlink() && std::fs::metadata(dir).is_err() {
            let target = std::fs::read_link(dir)
                .map(|t| t.display().to_string())
                .unwrap_or_else(|_| "?".into());
            return Err(not_a_dir(format!(
                "is a symbolic link to {target}, which does not exist; create the target directory or give another path"
            )));
        }
        if !dir.is_dir() {
            return Err(not_a_dir(
                "is a file, not a directory; give a directory for the results".into(),
            ));
        }
    }
    let io = |source| DirectoryError::Io {
        dir: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(dir.join(LOCK_FILE))
        .map_err(io)?;
    match try_lock(&file) {
        Ok(true) => Ok(DirectoryLock { _file: file }),
        Ok(false) => Err(DirectoryError::InUse {
            dir: dir.to_path_buf(),
        }),
        Err(e) => Err(io(e)),
    }
}

/// Takes the lock of `file` without waiting: false if another process holds it.
#[cfg(not(target_arch = "wasm32"))]
fn try_lock(file: &std::fs::File) -> std::io::Result<bool> {
    match fs4::FileExt::try_lock(file) {
        Ok(()) => Ok(true),
        Err(fs4::TryLockError::WouldBlock) => Ok(false),
        Err(fs4::TryLockError::Error(e)) => Err(e),
    }
}

/// A browser build has no files to lock (nor to write).
#[cfg(target_arch = "wasm32")]
fn try_lock(_: &std::fs::File) -> std::io::Result<bool> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// The record of the files the last command in an output directory may
/// have written, one name a line: `--force` removes exactly these (and
/// their `.tmp` files), never a file of the user's.
pub const OUTPUT_RECORD: &str = ".mecanum-outputs";

/// True for the directory's own bookkeeping files ([`LOCK_FILE`],
/// [`OUTPUT_RECORD`]), which are not results.
pub fn is_bookkeeping(name: &std::ffi::OsStr) -> bool {
    name == LOCK_FILE || name == OUTPUT_RECORD
}

/// True if `dir` holds files other than its bookkeeping ([`is_bookkeeping`]).
pub fn has_results(dir: &Path) -> std::io::Result<bool> {
    Ok(std::fs::read_dir(dir)?
        .filter_map(Result::ok)
        .any(|e| !is_bookkeeping(&e.file_name())))
}

/// Temporary files of [`TraceWriter`]s in progress, for the interrupt handler.
static STREAMS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// [`hold_outputs`], and removes the temporary files of the traces being
/// streamed: for an interrupt handler that exits while holding the guard.
/// A stream is created and renamed under the same lock, so none can appear
/// or reach its final name meanwhile.
pub fn hold_outputs_and_discard_streams() -> MutexGuard<'static, ()> {
    let guard = hold_outputs();
    for tmp in STREAMS
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .iter()
    {
        let _ = std::fs::remove_file(tmp);
    }
    guard
}

fn temporary(path: &Path) -> PathBuf {
    with_suffix(path, "tmp")
}

/// `stem.suffix`: the suffix appended to the whole file name, never in
/// place of a part after a dot (`v1.2-nominal` + `png` is
/// `v1.2-nominal.png`, where `Path::with_extension` gives `v1.png`). Every
/// output name of a command is made with it.
///
/// ```
/// use std::path::Path;
/// use mecanum_sim::files::writers::with_suffix;
/// assert_eq!(with_suffix(Path::new("out/v1.2-fxafc-g"), "png"), Path::new("out/v1.2-fxafc-g.png"));
/// assert_eq!(with_suffix(Path::new("a"), "partial.csv"), Path::new("a.partial.csv"));
/// ```
pub fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_owned();
    name.push(".");
    name.push(suffix);
    PathBuf::from(name)
}

/// A file written piece by piece to `path.tmp` and renamed to its final
/// name by [`StreamFile::finish`]; dropped unfinished, it removes its
/// temporary file, and the interrupt handler removes it too
/// ([`hold_outputs_and_discard_streams`]).
pub struct StreamFile {
    tmp: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl StreamFile {
    /// Starts `path.tmp`.
    pub fn create(path: &Path) -> Result<StreamFile, WriteError> {
        let _no_interrupt_meanwhile = hold_outputs();
        let tmp = temporary(path);
        let file = std::fs::File::create(&tmp).map_err(|source| WriteError {
            path: path.to_path_buf(),
            source,
        })?;
        STREAMS
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(tmp.clone());
        Ok(StreamFile {
            tmp,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// Appends bytes.
    pub fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.write_all(bytes),
            None => Err(std::io::Error::other("the file is already finished")),
        }
    }

    /// Flushes to disk and renames the file to `to`.
    pub fn finish(mut self, to: &Path) -> Result<(), WriteError> {
        let err = |source| WriteError {
            path: to.to_path_buf(),
            source,
        };
        let out = self.out.take().expect("finished once");
        let flushed = out
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|file| file.sync_all());
        let _no_interrupt_meanwhile = hold_outputs();
        let renamed = flushed.and_then(|()| std::fs::rename(&self.tmp, to));
        if renamed.is_err() {
            // A file that could not be written whole is not kept.
            let _ = std::fs::remove_file(&self.tmp);
        }
        self.forget();
        renamed.map_err(err)
    }

    /// Takes the temporary file off the interrupt handler's list.
    fn forget(&self) {
        STREAMS
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .retain(|p| p != &self.tmp);
    }
}

/// A [`StreamFile`] is written and sought like its file (an MCAP writer
/// seeks back to fill in its summary).
impl Write for StreamFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        match &mut self.out {
            Some(out) => out.write(bytes),
            None => Err(std::io::Error::other("the file is already finished")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.out {
            Some(out) => out.flush(),
            None => Ok(()),
        }
    }
}

impl std::io::Seek for StreamFile {
    fn seek(&mut self, position: std::io::SeekFrom) -> std::io::Result<u64> {
        match &mut self.out {
            Some(out) => out.seek(position),
            None => Err(std::io::Error::other("the file is already finished")),
        }
    }
}

impl Drop for StreamFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
            self.forget();
        }
    }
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
    let tmp = temporary(path);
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
    fn an_output_directory_is_locked_once() {
        let dir = std::env::temp_dir().join(format!("mecanum-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let held = lock_output_directory(&dir).unwrap();
        // A second hold (another file description, as another process has) is refused.
        let e = lock_output_directory(&dir).unwrap_err();
        assert!(matches!(e, DirectoryError::InUse { .. }), "{e}");
        assert!(e.to_string().contains("in use"), "{e}");
        assert!(!has_results(&dir).unwrap());
        drop(held);
        let again = lock_output_directory(&dir).unwrap();
        drop(again);
        // A file, and a dangling link, are named for what they are.
        let file = dir.join("a-file");
        std::fs::write(&file, "x").unwrap();
        let e = lock_output_directory(&file).unwrap_err().to_string();
        assert!(e.contains("is a file, not a directory"), "{e}");
        let link = dir.join("dangling");
        std::os::unix::fs::symlink(dir.join("nowhere"), &link).unwrap();
        let e = lock_output_directory(&link).unwrap_err().to_string();
        assert!(
            e.contains("symbolic link") && e.contains("does not exist"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Reliability round 3, case 21: a full disk left the `.tmp` behind
    /// and did not say the disk was full.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_is_named_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("mecanum-full-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("nominal-stsmc.csv");
        // /dev/full takes the file's place: every write fails with ENOSPC.
        std::os::unix::fs::symlink("/dev/full", temporary(&target)).unwrap();
        let mut f = StreamFile::create(&target).unwrap();
        let written = (0..100).try_for_each(|_| f.write_all(&[b'1'; 4096]));
        let e = written.unwrap_err();
        assert!(io_cause(&e).starts_with("the disk is full"), "{e}");
        let e = f.finish(&target).unwrap_err().to_string();
        assert!(
            e.contains("nominal-stsmc.csv") && e.contains("the disk is full"),
            "{e}"
        );
        assert!(
            std::fs::symlink_metadata(temporary(&target)).is_err(),
            "the .tmp is removed"
        );
        assert!(!target.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
