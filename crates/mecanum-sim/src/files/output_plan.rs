//! The files a command writes, named in one place before anything runs.
//!
//! Every command that writes lists its outputs in an [`OutputPlan`], with
//! every file it reads. [`OutputPlan::take`] then, before a single run:
//!
//! - refuses two outputs of one name (compared without case, as the file
//!   systems of macOS and Windows compare them), naming both;
//! - refuses an output that is one of the inputs, by resolved path (any
//!   spelling, any symbolic link), `--force` or not, and an output
//!   directory that is an input directory;
//! - refuses a non-empty directory unless `--force` (or, for a sweep, it
//!   resumes the sweep there);
//! - with `--force`, removes what the last command there wrote (the names
//!   in its record [`OUTPUT_RECORD`]) and what this one will write, with
//!   their temporary `.tmp` files, and says what it removed. A file of the
//!   user's, never named in a record, is never removed;
//! - writes the new record, so that a later `--force` finds these files
//!   even if this command is killed half-way.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::files::writers::{
    DirectoryError, DirectoryLock, OUTPUT_RECORD, has_results, lock_output_directory, write_atomic,
};
use crate::simulation::scenario::Scenario;

/// Why a command's outputs cannot be taken: the user's request (two outputs
/// of one name, an output that is an input, a non-empty directory without
/// `--force`) or the file system (a directory that cannot be created,
/// locked or cleaned).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OutputError {
    /// The request cannot be met as given; the message says what to change.
    #[error("{0}")]
    Refused(String),
    /// The file system failed.
    #[error("{0}")]
    Failed(String),
}

/// The suffixes each figure is written with (`<stem>.png`, `<stem>.svg`).
pub const FIGURE_SUFFIXES: [&str; 2] = ["png", "svg"];

/// Locks an output directory (creating it), as [`OutputPlan::take`] does
/// first: a directory another command holds is refused, one that cannot be
/// created or locked is a failure.
pub fn lock_directory(dir: &Path) -> Result<DirectoryLock, OutputError> {
    lock_output_directory(dir).map_err(|e| match e {
        DirectoryError::Io { .. } => OutputError::Failed(e.to_string()),
        _ => OutputError::Refused(e.to_string()),
    })
}

/// What to do with an output directory that already holds files, without
/// `--force`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it (every command but `sweep`).
    Refuse,
    /// Keep its files: `sweep` resumes the sweep it holds (and checks that
    /// it is this sweep).
    Resume,
}

/// The outputs and inputs of one command.
#[derive(Debug)]
pub struct OutputPlan {
    dir: PathBuf,
    /// `(file name, what it is)`, in the order named.
    files: Vec<(String, String)>,
    inputs: Vec<PathBuf>,
    input_dirs: Vec<PathBuf>,
}

/// A taken output directory: locked while this lives.
#[derive(Debug)]
pub struct Outputs {
    _lock: DirectoryLock,
}

impl OutputPlan {
    /// A plan of outputs in `dir`.
    pub fn new(dir: &Path) -> OutputPlan {
        OutputPlan {
            dir: dir.to_path_buf(),
            files: Vec::new(),
            inputs: Vec::new(),
            input_dirs: Vec::new(),
        }
    }

    /// Names an output file, `what` saying what it holds (for the error if
    /// another output of this command has its name).
    pub fn file(
        &mut self,
        name: impl Into<String>,
        what: impl Into<String>,
    ) -> Result<(), OutputError> {
        let (name, what) = (name.into(), what.into());
        if let Some((_, first)) = self
            .files
            .iter()
            .find(|(n, _)| n.to_lowercase() == name.to_lowercase())
        {
            return Err(OutputError::Refused(format!(
                "{}: two outputs of this command would be written to this file ({first}, and {what}); give the scenarios different names",
                self.dir.join(&name).display()
            )));
        }
        self.files.push((name, what));
        Ok(())
    }

    /// Names the trace of one run, `<stem>.csv`, with the partial trace
    /// and reason written instead if the run stops (`RunTrace`).
    pub fn trace(&mut self, stem: &str, what: &str) -> Result<(), OutputError> {
        for suffix in ["csv", "partial.csv", "partial.reason.txt"] {
            self.file(format!("{stem}.{suffix}"), format!("the trace of {what}"))?;
        }
        Ok(())
    }

    /// Names the MCAP copy of a trace (`--mcap`), `<stem>.mcap` or `<stem>.partial.mcap`.
    pub fn trace_mcap(&mut self, stem: &str, what: &str) -> Result<(), OutputError> {
        for suffix in ["mcap", "partial.mcap"] {
            self.file(
                format!("{stem}.{suffix}"),
                format!("the MCAP trace of {what}"),
            )?;
        }
        Ok(())
    }

    /// Names a figure, written as `<stem>.png` and `<stem>.svg`.
    pub fn figure(&mut self, stem: &str, what: &str) -> Result<(), OutputError> {
        for suffix in FIGURE_SUFFIXES {
            self.file(format!("{stem}.{suffix}"), format!("the figure {what}"))?;
        }
        Ok(())
    }

    /// Names a file the command reads.
    pub fn input(&mut self, path: &Path) {
        self.inputs.push(path.to_path_buf());
    }

    /// Names a scenario file and every file it reads (its pose table).
    pub fn scenario(&mut self, path: &Path, scenario: &Scenario) {
        self.input(path);
        for file in scenario.files_read() {
            self.input(file);
        }
    }

    /// Names a directory the command reads (a sweep shard).
    pub fn input_directory(&mut self, dir: &Path) {
        self.input_dirs.push(dir.to_path_buf());
    }

    /// Locks the output directory (creating it) and makes it ready, as the
    /// module's documentation says; prints what `--force` removed.
    pub fn take(self, force: bool, existing: Existing) -> Result<Outputs, OutputError> {
        let lock = lock_directory(&self.dir)?;
        let cannot = |what: &str, e: std::io::Error| {
            OutputError::Failed(format!("cannot {what} {}: {e}", self.dir.display()))
        };
        let root = std::fs::canonicalize(&self.dir).map_err(|e| cannot("resolve", e))?;
        let inputs = Inputs::resolve(&self.inputs);
        for given in &self.input_dirs {
            if std::fs::canonicalize(given).ok().as_ref() == Some(&root) {
                return Err(OutputError::Refused(format!(
                    "--out {} is the input directory {}: its files would be overwritten; choose another --out",
                    self.dir.display(),
                    given.display()
                )));
            }
        }
        for (name, what) in &self.files {
            inputs.refuse(&self.dir.join(name), what)?;
        }
        let non_empty = has_results(&self.dir).map_err(|e| cannot("read", e))?;
        if non_empty && !force && existing == Existing::Refuse {
            return Err(OutputError::Refused(format!(
                "output directory {} exists and is not empty; pass --force to replace the files an earlier command wrote there",
                self.dir.display()
            )));
        }
        let earlier = read_record(&self.dir);
        let mine: BTreeSet<String> = self.files.iter().map(|(n, _)| n.clone()).collect();
        let mut removed = Vec::new();
        if force {
            for name in earlier.union(&mine) {
                for file in [name.clone(), format!("{name}.tmp")] {
                    let path = root.join(&file);
                    if std::fs::symlink_metadata(&path).is_err() || inputs.holds(&path).is_some() {
                        continue;
                    }
                    std::fs::remove_file(&path).map_err(|e| {
                        OutputError::Failed(format!(
                            "--force: cannot remove {}: {e}",
                            path.display()
                        ))
                    })?;
                    removed.push(file);
                }
            }
        }
        // A resumed directory keeps the earlier files, so its record keeps their names.
        let record: BTreeSet<&String> = if force {
            mine.iter().collect()
        } else {
            earlier.iter().chain(&mine).collect()
        };
        let text: String = record.iter().map(|n| format!("{n}\n")).collect();
        write_atomic(&self.dir.join(OUTPUT_RECORD), text.as_bytes())
            .map_err(|e| OutputError::Failed(e.to_string()))?;
        if !removed.is_empty() {
            eprintln!(
                "--force: removed {} file(s) an earlier command wrote in {}: {}",
                removed.len(),
                self.dir.display(),
                listed(&removed)
            );
        }
        Ok(Outputs { _lock: lock })
    }
}

/// The files a command reads, resolved (every symbolic link followed).
pub struct Inputs<'a> {
    /// `(resolved, as given)`.
    files: Vec<(PathBuf, &'a Path)>,
}

impl<'a> Inputs<'a> {
    /// Resolves the inputs that exist (one that does not cannot be overwritten).
    pub fn resolve(given: &'a [PathBuf]) -> Inputs<'a> {
        Inputs {
            files: given
                .iter()
                .filter_map(|g| Some((std::fs::canonicalize(g).ok()?, g.as_path())))
                .collect(),
        }
    }

    /// The input (as given) that writing `path` would overwrite, if any.
    pub fn holds(&self, path: &Path) -> Option<&'a Path> {
        let resolved = resolve(path)?;
        self.files
            .iter()
            .find(|(i, _)| *i == resolved)
            .map(|(_, given)| *given)
    }

    /// Refuses writing `what` to `path` if that overwrites an input.
    pub fn refuse(&self, path: &Path, what: &str) -> Result<(), OutputError> {
        match self.holds(path) {
            Some(given) => Err(OutputError::Refused(format!(
                "{} would be written to {}, which is an input of this command ({}); choose another output or rename the input",
                capitalised(what),
                path.display(),
                given.display()
            ))),
            None => Ok(()),
        }
    }
}

/// Checks, before any work, one file that a command writes by its own path
/// rather than into an output directory (`animate`'s GIF, `replay`'s CSV):
/// not one of the inputs (under any spelling), not a directory, in a
/// directory that exists or can be made, and not there already unless `force`.
pub fn check_output_file(
    path: &Path,
    what: &str,
    inputs: &Inputs<'_>,
    force: bool,
) -> Result<(), OutputError> {
    inputs.refuse(path, what)?;
    if path.is_dir() {
        return Err(OutputError::Refused(format!(
            "--out {} is a directory; give the path of the file to write",
            path.display()
        )));
    }
    // A missing directory is made now, as an output directory is: a
    // directory that cannot be made is refused before any work.
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| {
            OutputError::Refused(format!(
                "--out {}: cannot make the directory {}: {e}",
                path.display(),
                parent.display()
            ))
        })?;
    }
    if path.exists() && !force {
        return Err(OutputError::Refused(format!(
            "--out {} exists; pass --force to overwrite it",
            path.display()
        )));
    }
    Ok(())
}

/// `path` resolved: every symbolic link followed, or, for a file not there
/// yet, its directory resolved and its name.
fn resolve(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = std::fs::canonicalize(path) {
        return Some(p);
    }
    let name = path.file_name()?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(parent).ok()?.join(name))
}

/// The names in a directory's [`OUTPUT_RECORD`]: plain file names only
/// (a line naming another directory is ignored, so an edited record cannot
/// make `--force` remove anything outside the directory).
fn read_record(dir: &Path) -> BTreeSet<String> {
    let Ok(text) = crate::simulation::input::read_bounded(&dir.join(OUTPUT_RECORD)) else {
        return BTreeSet::new();
    };
    text.lines()
        .filter(|line| {
            Path::new(line).file_name() == Some(std::ffi::OsStr::new(line))
                && !crate::files::writers::is_bookkeeping(std::ffi::OsStr::new(line))
        })
        .map(str::to_string)
        .collect()
}

/// At most ten names, then how many more.
fn listed(names: &[String]) -> String {
    let mut text = names
        .iter()
        .take(10)
        .cloned()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > 10 {
        text.push_str(&format!(" and {} more", names.len() - 10));
    }
    text
}

fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    match chars.next() {
        Some(c) => c.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}
