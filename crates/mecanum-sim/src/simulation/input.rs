//! Reading the files a run takes (scenarios, sweep files, reference
//! tables, torque logs): the size limit, errors located at file:line:col
//! with the key path and the source text, and an I/O error in words
//! ([`io_cause`]). Below every module that reads or writes files, so none
//! of them imports another for these.

use std::ops::Range;
use std::path::{Path, PathBuf};

/// An I/O error as a cause in a message: a full disk says so first.
///
/// ```
/// let full = std::io::Error::from(std::io::ErrorKind::StorageFull);
/// assert!(mecanum_sim::simulation::input::io_cause(&full).starts_with("the disk is full"));
/// ```
pub fn io_cause(e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::StorageFull {
        format!("the disk is full ({e}); free some space and run it again")
    } else {
        e.to_string()
    }
}

/// The largest scenario or sweep file read (the parser holds it in memory).
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// A scenario problem, located in its file: `file:line:col: `key`: message`,
/// or `file: message` for a problem of the whole file (no position, no key).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {}", self.location(), self.keyed_message())]
pub struct ScenarioError {
    /// The file (or `<string>`).
    pub file: String,
    /// 1-based line (0 if unknown).
    pub line: usize,
    /// 1-based column (0 if unknown).
    pub column: usize,
    /// The dotted key path, e.g. `controllers.fxafc-g.observer.fxeso.k_d`.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
    /// Byte span in the source, if known.
    pub span: Option<Range<usize>>,
    /// The source text, for reports.
    pub source_text: String,
    /// True if the value at fault was set by a change (an override:
    /// `--set`, `--t-end`, a page's slider), not written in a file; `file`
    /// then names the file with the changes ([`ScenarioError::of_change`]).
    pub from_changes: bool,
}

impl ScenarioError {
    /// An error at a byte span of `text` (line and column computed from it).
    pub fn at(
        file: &str,
        text: &str,
        key: &str,
        message: String,
        span: Option<Range<usize>>,
    ) -> Self {
        let (line, column) = span
            .as_ref()
            .map(|s| line_column(text, s.start))
            .unwrap_or((0, 0));
        ScenarioError {
            file: file.to_string(),
            line,
            column,
            key: key.to_string(),
            message,
            span,
            source_text: text.to_string(),
            from_changes: false,
        }
    }

    /// An error in a value a change set: `file` is the file that was read
    /// and `by` what changed it (`wp.toml with --set/--t-end/--dt: ...`).
    pub fn of_change(file: &str, by: &str, key: &str, message: String) -> Self {
        ScenarioError {
            from_changes: true,
            ..ScenarioError::at(&format!("{file} with {by}"), "", key, message, None)
        }
    }

    /// An error about a file as a whole (unreadable, too large).
    pub fn whole_file(file: &str, message: String) -> Self {
        ScenarioError::at(file, "", "", message, None)
    }

    /// `file:line:col`, or `file` alone when there is no position.
    pub fn location(&self) -> String {
        if self.line == 0 {
            self.file.clone()
        } else {
            format!("{}:{}:{}", self.file, self.line, self.column)
        }
    }

    /// `` `key`: message ``, or the message alone when there is no key.
    pub fn keyed_message(&self) -> String {
        if self.key.is_empty() {
            self.message.clone()
        } else {
            format!("`{}`: {}", self.key, self.message)
        }
    }
}

/// The most characters of an input quoted in a message.
pub const QUOTED_CHARS: usize = 40;

/// Text from an input, for a message: quoted, and cut at [`QUOTED_CHARS`]
/// characters (`"abc..."`), so a huge cell or name gives a short message.
pub fn quoted(text: &str) -> String {
    let mut out: String = text.chars().take(QUOTED_CHARS).collect();
    if text.chars().nth(QUOTED_CHARS).is_some() {
        out.push_str("...");
    }
    format!("{out:?}")
}

/// Reads a scenario or sweep file, refusing files over [`MAX_FILE_BYTES`].
/// The limit is applied while reading, so a device or a pipe that never ends
/// (`/dev/zero`) is refused after [`MAX_FILE_BYTES`] bytes too.
pub fn read_input_file(path: &Path) -> Result<String, ScenarioError> {
    read_limited(path, MAX_FILE_BYTES, "scenario and sweep files")
}

/// Reads at most `limit` bytes of a UTF-8 text file; more is an error that
/// names `what` is limited.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<String, ScenarioError> {
    let bytes = read_limited_bytes(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| {
        ScenarioError::whole_file(
            &path.display().to_string(),
            format!(
                "cannot read the file: it is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// Reads at most `limit` bytes of a file (text or binary, such as an MCAP
/// log); more is an error that names `what` is limited.
pub fn read_limited_bytes(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, ScenarioError> {
    use std::io::Read;
    let file = path.display().to_string();
    let cannot =
        |e: std::io::Error| ScenarioError::whole_file(&file, format!("cannot read the file: {e}"));
    let bytes = match in_memory(path) {
        Some(text) => text.into_bytes(),
        None => {
            if path.is_dir() {
                return Err(ScenarioError::whole_file(
                    &file,
                    "is a directory, not a file".into(),
                ));
            }
            let mut bytes = Vec::new();
            std::fs::File::open(path)
                .map_err(cannot)?
                .take(limit + 1)
                .read_to_end(&mut bytes)
                .map_err(cannot)?;
            bytes
        }
    };
    if bytes.len() as u64 > limit {
        return Err(ScenarioError::whole_file(
            &file,
            format!("the file has more than {limit} bytes; {what} are at most {limit} bytes"),
        ));
    }
    Ok(bytes)
}

std::thread_local! {
    static IN_MEMORY: std::cell::RefCell<Vec<(PathBuf, String)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Runs `f` with `files` (path, text) read in place of the file system's:
/// [`read_limited`] (so scenario files, the files they extend and pose
/// tables) finds a file of this list by its path, `.` and `..` resolved,
/// before it looks on disk. This is how a page in a browser, which has no
/// files, reads the shipped scenarios; the list is this thread's and is
/// dropped when `f` returns.
///
/// ```
/// use mecanum_sim::simulation::input::{read_input_file, with_files_in_memory};
/// let files = [("scenarios/a.toml".to_string(), "x = 1".to_string())];
/// let text = with_files_in_memory(&files, || read_input_file("scenarios/deploy/../a.toml".as_ref()));
/// assert_eq!(text.unwrap(), "x = 1");
/// assert!(read_input_file("scenarios/a.toml".as_ref()).is_err());
/// ```
pub fn with_files_in_memory<R>(files: &[(String, String)], f: impl FnOnce() -> R) -> R {
    let list = files
        .iter()
        .map(|(path, text)| (resolve_dots(Path::new(path)), text.clone()))
        .collect();
    let before = IN_MEMORY.with(|m| std::mem::replace(&mut *m.borrow_mut(), list));
    let out = f();
    IN_MEMORY.with(|m| *m.borrow_mut() = before);
    out
}

/// The text of `path` if it is one of [`with_files_in_memory`]'s files.
fn in_memory(path: &Path) -> Option<String> {
    let path = resolve_dots(path);
    IN_MEMORY.with(|m| {
        m.borrow()
            .iter()
            .find(|(p, _)| *p == path)
            .map(|(_, text)| text.clone())
    })
}

/// The path of an in-memory file as [`with_files_in_memory`] keys it (for a
/// cycle check where `canonicalize` has no file system to ask).
pub fn in_memory_path(path: &Path) -> Option<PathBuf> {
    in_memory(path).map(|_| resolve_dots(path))
}

/// `path` with `.` dropped and `dir/..` taken out, without the file system.
fn resolve_dots(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// 1-based line and column of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, column)
}

/// The byte span of a dotted key path (`a.b[2].c`) in TOML text, if present;
/// falls back to the nearest enclosing key that is present.
pub fn key_span(text: &str, path: &str) -> Option<Range<usize>> {
    let mut parts: Vec<(&str, Option<usize>)> = Vec::new();
    for seg in path.split('.').filter(|s| !s.is_empty()) {
        match seg.split_once('[') {
            Some((name, idx)) => parts.push((name, idx.trim_end_matches(']').parse().ok())),
            None => parts.push((seg, None)),
        }
    }
    key_span_in(text, &parts)
}

/// [`key_span`] for a path given as (key, optional array index) segments, so
/// a key may itself contain dots (a quoted TOML key like `"simulation.t_end"`).
pub fn key_span_in(text: &str, parts: &[(&str, Option<usize>)]) -> Option<Range<usize>> {
    use toml::de::{DeTable, DeValue};
    let doc = DeTable::parse(text).ok()?;
    let mut table = doc.get_ref();
    let mut best: Option<Range<usize>> = None;
    for &(name, index) in parts {
        let Some((key, value)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
            return best;
        };
        best = Some(key.span());
        let mut value = value;
        if let Some(i) = index {
            if let DeValue::Array(a) = value.get_ref() {
                if let Some(v) = a.get(i) {
                    best = Some(v.span());
                    value = v;
                }
            }
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ => return best,
        }
    }
    best
}

/// The largest torque log or other streamed table read, bytes.
pub const MAX_STREAM_BYTES: u64 = 1 << 30;

/// The longest line of a streamed table, bytes: a row of numbers is far
/// shorter, so a longer line is not a table (`/dev/zero`, a binary file).
pub const MAX_LINE_BYTES: u64 = 1 << 16;

/// A reader of a streamed text input that fails, rather than reading on
/// without end, after [`MAX_STREAM_BYTES`] in all or a line longer than
/// [`MAX_LINE_BYTES`]: memory stays bounded whatever the input is.
///
/// ```
/// use std::io::Read;
/// let mut r = mecanum_sim::simulation::input::BoundedLines::new(std::io::repeat(b'0'));
/// let e = r.read_to_end(&mut Vec::new()).unwrap_err();
/// assert!(e.to_string().contains("longer than"), "{e}");
/// ```
pub struct BoundedLines<R> {
    inner: R,
    total: u64,
    line: u64,
    limit: u64,
}

impl<R> BoundedLines<R> {
    /// Wraps `inner`.
    pub fn new(inner: R) -> Self {
        Self::with_limit(inner, MAX_STREAM_BYTES)
    }

    /// Wraps `inner`, failing after `limit` bytes in all (trace files may
    /// be larger than [`MAX_STREAM_BYTES`]).
    pub fn with_limit(inner: R, limit: u64) -> Self {
        BoundedLines {
            inner,
            total: 0,
            line: 0,
            limit,
        }
    }
}

impl<R: std::io::Read> std::io::Read for BoundedLines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.total += n as u64;
        if self.total > self.limit {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "the input has more than {} bytes, the most read",
                    self.limit
                ),
            ));
        }
        for &b in &buf[..n] {
            if b == b'\n' {
                self.line = 0;
            } else {
                self.line += 1;
                if self.line > MAX_LINE_BYTES {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!(
                            "a line is longer than {MAX_LINE_BYTES} bytes: this is not a table of numbers"
                        ),
                    ));
                }
            }
        }
        Ok(n)
    }
}

/// Reads a whole text file through [`BoundedLines`]: for the files a
/// command writes and reads back (a sweep's manifest, journal and rows),
/// which may be large but are never endless.
pub fn read_bounded(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    BoundedLines::new(std::fs::File::open(path)?).read_to_string(&mut text)?;
    Ok(text)
}

/// Refuses a CSV header that names a column twice (which of the two would
/// be read is not the reader's to guess): the repeated name.
///
/// ```
/// assert_eq!(mecanum_sim::simulation::input::repeated_column(["t", "x", "y", "x"]), Some("x".to_string()));
/// assert_eq!(mecanum_sim::simulation::input::repeated_column(["t", "x"]), None);
/// ```
pub fn repeated_column<'a>(headers: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let mut seen = std::collections::BTreeSet::new();
    headers
        .into_iter()
        .find(|h| !seen.insert(*h))
        .map(str::to_string)
}
