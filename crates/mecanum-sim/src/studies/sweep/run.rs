//! Running a sweep (or one shard of it) into an output directory, resumably.
//!
//! The directory holds:
//!
//! | file | written |
//! |---|---|
//! | `manifest.json` | at the start: fingerprint, shard, controllers, keys |
//! | `journal.jsonl` | one line per finished run, appended and flushed as runs finish |
//! | `runs.jsonl`, `runs.csv`, `summary.json`, `summary.md` | at the end, each to a temporary name and renamed |
//!
//! Restarted on the same directory, a sweep reads the journal (a torn last
//! line from a kill is dropped), skips the runs it holds and runs the rest.
//! The final files are built from the journal's rows sorted by (sample,
//! controller), so a resumed sweep's files equal an uninterrupted one's.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::simulation::controllers::ControllerId;

use crate::files::writers::{WriteError, write_atomic, write_json};
use crate::studies::sweep::row::{SweepRow, rows_csv, rows_jsonl, sort_rows};
use crate::studies::sweep::sample::{draw, run_sample};
use crate::studies::sweep::spec::Sweep;
use crate::studies::sweep::summary::{summarize, summary_markdown};

/// The `K/N` slice of a sweep: samples `[floor((K-1) S / N), floor(K S / N))`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index `K`.
    pub index: u64,
    /// Number of shards `N`.
    pub count: u64,
}

impl Shard {
    /// The whole sweep, `1/1`.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with `1 <= K <= N`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || {
            format!(
                "--shard {text:?}: expected K/N with 1 <= K <= N, e.g. 3/8 for the third of eight slices"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Refuses a shard of a sweep of `samples` that would be empty: more
    /// shards than samples.
    pub fn check(&self, samples: u64) -> Result<(), String> {
        if self.count > samples {
            return Err(format!(
                "--shard {self}: {} shards of a sweep of {samples} samples leave some empty; give at most {samples} shards",
                self.count
            ));
        }
        Ok(())
    }

    /// The sample indices of this shard out of `samples`.
    pub fn range(&self, samples: u64) -> std::ops::Range<u64> {
        let at = |k: u64| ((k as u128 * samples as u128) / self.count as u128) as u64;
        at(self.index - 1)..at(self.index)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What identifies a sweep's output directory.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// The sweep's fingerprint.
    pub fingerprint: String,
    /// The sweep file.
    pub sweep_file: String,
    /// Samples in the whole sweep.
    pub samples: u64,
    /// Sweep seed.
    pub seed: u64,
    /// The slice in this directory.
    pub shard: Shard,
    /// Controllers, in order.
    pub controllers: Vec<ControllerId>,
    /// Swept keys, in order.
    pub keys: Vec<String>,
    /// The files the scenario reads besides itself, with the fingerprints
    /// of their bytes (none for manifests written before they were recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<crate::studies::sweep::spec::InputFile>,
}

impl Manifest {
    /// True if `row` is a run of this shard: a sample of its slice, a
    /// controller of the sweep.
    pub fn covers(&self, row: &SweepRow) -> bool {
        self.shard.range(self.samples).contains(&row.sample)
            && self.controllers.contains(&row.controller)
    }

    /// The runs of this shard: its samples times the controllers.
    pub fn runs(&self) -> u64 {
        self.shard.range(self.samples).count() as u64 * self.controllers.len() as u64
    }

    /// True if `other` is the same shard of the same sweep: all but the
    /// paths of the sweep file and its inputs as spelled, which differ when
    /// the sweep is resumed from another directory or by an absolute path
    /// (the fingerprint covers what the files say).
    pub fn same_shard_as(&self, other: &Manifest) -> bool {
        let what_matters = |m: &Manifest| Manifest {
            sweep_file: String::new(),
            inputs: Vec::new(),
            ..m.clone()
        };
        what_matters(self) == what_matters(other)
    }

    /// The manifest of one shard of a sweep.
    pub fn new(sweep: &Sweep, shard: Shard) -> Self {
        Manifest {
            fingerprint: sweep.fingerprint.clone(),
            sweep_file: sweep.file.display().to_string(),
            samples: sweep.samples,
            seed: sweep.seed,
            shard,
            controllers: sweep.controllers.clone(),
            keys: sweep.keys(),
            inputs: sweep.inputs.clone(),
        }
    }

    /// Reads `manifest.json` of a directory.
    pub fn read(dir: &Path) -> Result<Manifest, SweepError> {
        let path = dir.join(MANIFEST);
        let text =
            crate::simulation::input::read_bounded(&path).map_err(|e| SweepError::Directory {
                dir: dir.to_path_buf(),
                message: format!("cannot read {MANIFEST}: {e}; is this a sweep output directory?"),
            })?;
        serde_json::from_str(&text).map_err(|e| SweepError::Directory {
            dir: dir.to_path_buf(),
            message: format!("{MANIFEST} is not a sweep manifest: {e}"),
        })
    }
}

/// File names in a sweep directory.
pub const MANIFEST: &str = "manifest.json";
/// The journal of finished runs.
pub const JOURNAL: &str = "journal.jsonl";
/// Final rows, JSON lines.
pub const RUNS_JSONL: &str = "runs.jsonl";
/// Final rows, CSV.
pub const RUNS_CSV: &str = "runs.csv";
/// Per-controller summary, JSON.
pub const SUMMARY_JSON: &str = "summary.json";
/// Per-controller summary, Markdown.
pub const SUMMARY_MD: &str = "summary.md";

/// Why a sweep could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The output directory cannot be used.
    #[error("{}: {message}", dir.display())]
    Directory {
        /// The directory.
        dir: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The journal could not be opened or appended to: the sweep stopped at once.
    #[error("cannot write {}: {source}; the sweep stopped, and the runs journaled so far resume", path.display())]
    Journal {
        /// The journal.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Options of one invocation.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Start over in a directory that holds another sweep or other files.
    pub force: bool,
    /// Stop after this many runs in this invocation (for tests of resuming).
    pub stop_after: Option<u64>,
    /// Called with (runs done, runs in the shard) after every run.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
}

/// A finished sweep (or shard, or merge) as its final files hold it.
#[derive(Debug)]
pub struct SweepResults {
    /// The directory's manifest.
    pub manifest: Manifest,
    /// All rows, sorted by (sample, controller).
    pub rows: Vec<SweepRow>,
    /// `summary.md`'s text.
    pub summary: String,
}

/// How an invocation ended.
#[derive(Debug)]
pub enum SweepOutcome {
    /// Every run of the shard is done; the final files are written.
    Complete {
        /// What the final files hold.
        results: SweepResults,
        /// Runs done by this invocation (the rest came from the journal).
        ran: u64,
    },
    /// Stopped early; run again on the same directory to resume.
    Stopped {
        /// Runs done so far (journal included).
        done: u64,
        /// Runs in the shard.
        total: u64,
    },
}

/// A sweep directory opened for its runs: the manifest written (or checked
/// against the directory's), the rows its journal holds, and the journal
/// open for appending. [`run_sweep`] runs the pending runs on this
/// machine's threads; a distributed driver (the Python package's
/// `mecanum.sweep(..., client=...)`) hands them to other machines and
/// [`SweepJournal::record`]s each row as it comes back. Either way the
/// journal is the CLI's, so either resumes the other's directory.
pub struct SweepJournal {
    dir: PathBuf,
    manifest: Manifest,
    done: Vec<SweepRow>,
    seen: BTreeSet<(u64, ControllerId)>,
    file: std::fs::File,
}

impl SweepJournal {
    /// Opens (or, with `force`, starts over in) `dir` for one shard of `sweep`.
    pub fn open(sweep: &Sweep, shard: Shard, dir: &Path, force: bool) -> Result<Self, SweepError> {
        let manifest = Manifest::new(sweep, shard);
        let done = open_directory(dir, &manifest, force)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            .open(dir.join(JOURNAL))
            .map_err(|source| SweepError::Journal {
                path: dir.join(JOURNAL),
                source,
            })?;
        let seen = done.iter().map(|r| (r.sample, r.controller)).collect();
        Ok(SweepJournal {
            dir: dir.to_path_buf(),
            manifest,
            done,
            seen,
            file,
        })
    }

    /// The runs of the shard the journal does not hold, in (sample,
    /// controller) order, each as (sample, index into `sweep.controllers`).
    pub fn pending(&self, sweep: &Sweep) -> Vec<(u64, usize)> {
        self.manifest
            .shard
            .range(sweep.samples)
            .flat_map(|i| (0..sweep.controllers.len()).map(move |c| (i, c)))
            .filter(|(i, c)| !self.seen.contains(&(*i, sweep.controllers[*c])))
            .collect()
    }

    /// The runs of the shard.
    pub fn total(&self) -> u64 {
        self.manifest.runs()
    }

    /// The rows journaled so far.
    pub fn done(&self) -> u64 {
        self.done.len() as u64
    }

    /// Appends `row` to the journal (flushed) unless the journal holds its
    /// (sample, controller) already, or it is not a run of this shard;
    /// returns whether it was written. A row that arrives twice (a task run
    /// again after its worker died) is written once.
    pub fn record(&mut self, row: SweepRow) -> Result<bool, SweepError> {
        if !self.manifest.covers(&row) || !self.seen.insert((row.sample, row.controller)) {
            return Ok(false);
        }
        let line = journal_line(&row, &self.manifest.fingerprint);
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|source| SweepError::Journal {
                path: self.dir.join(JOURNAL),
                source,
            })?;
        self.done.push(row);
        Ok(true)
    }
}

/// Runs (or resumes) one shard of a sweep in `dir`.
pub fn run_sweep(
    sweep: &Sweep,
    shard: Shard,
    dir: &Path,
    options: &RunOptions<'_>,
) -> Result<SweepOutcome, SweepError> {
    let opened = SweepJournal::open(sweep, shard, dir, options.force)?;
    let pending = opened.pending(sweep);
    let total = opened.total();
    let SweepJournal {
        manifest,
        mut done,
        file: journal,
        ..
    } = opened;
    let counter = AtomicU64::new(done.len() as u64);
    let fingerprint = manifest.fingerprint.clone();
    let new_rows = run_pending(
        &pending,
        journal,
        &fingerprint,
        options,
        &counter,
        total,
        |i, c| run_sample(sweep, &draw(sweep, i), sweep.controllers[c]),
    )
    .map_err(|source| SweepError::Journal {
        path: dir.join(JOURNAL),
        source,
    })?;
    let ran = new_rows.len() as u64;
    done.extend(new_rows);
    if (done.len() as u64) < total {
        return Ok(SweepOutcome::Stopped {
            done: done.len() as u64,
            total,
        });
    }
    sort_rows(&mut done, &manifest.controllers);
    let summary = write_results(dir, &manifest, &done)?;
    Ok(SweepOutcome::Complete {
        results: SweepResults {
            manifest,
            rows: done,
            summary,
        },
        ran,
    })
}

/// Runs the pending (sample, controller) pairs in parallel, appending each
/// row to `journal` as it finishes. At the first failed append no further
/// run starts, and the error is returned once the runs in flight end.
fn run_pending<W: Write + Send>(
    pending: &[(u64, usize)],
    journal: W,
    fingerprint: &str,
    options: &RunOptions<'_>,
    counter: &AtomicU64,
    total: u64,
    run: impl Fn(u64, usize) -> SweepRow + Sync,
) -> Result<Vec<SweepRow>, std::io::Error> {
    let journal = Mutex::new(journal);
    // Runs started by this invocation; a run starts only if it gets a slot
    // below `stop_after`, so exactly that many finish.
    let started = AtomicU64::new(0);
    let limit = options.stop_after.unwrap_or(u64::MAX);
    let new_rows = Mutex::new(Vec::new());
    let write_failure = Mutex::new(None);
    // Set at the first failed journal write: no run starts after it.
    let stop = AtomicBool::new(false);
    pending.par_iter().for_each(|&(i, c)| {
        if stop.load(Ordering::SeqCst) || started.fetch_add(1, Ordering::SeqCst) >= limit {
            return;
        }
        let row = run(i, c);
        let line = journal_line(&row, fingerprint);
        {
            let mut file = journal.lock().expect("journal lock");
            if let Err(e) = file.write_all(line.as_bytes()).and_then(|_| file.flush()) {
                stop.store(true, Ordering::SeqCst);
                write_failure.lock().expect("lock").get_or_insert(e);
                return;
            }
        }
        new_rows.lock().expect("rows lock").push(row);
        let n = counter.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some(progress) = options.progress {
            progress(n, total);
        }
    });
    match write_failure.into_inner().expect("lock") {
        Some(e) => Err(e),
        None => Ok(new_rows.into_inner().expect("rows lock")),
    }
}

fn directory(dir: &Path, message: String) -> SweepError {
    SweepError::Directory {
        dir: dir.to_path_buf(),
        message,
    }
}

/// Prepares the directory; returns the rows its journal already holds.
fn open_directory(
    dir: &Path,
    manifest: &Manifest,
    force: bool,
) -> Result<Vec<SweepRow>, SweepError> {
    let entries: Vec<_> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok())
            .filter(|e| !crate::files::writers::is_bookkeeping(&e.file_name()))
            .collect(),
        Err(_) => Vec::new(),
    };
    let has_manifest = dir.join(MANIFEST).exists();
    if !entries.is_empty() && !force {
        if !has_manifest {
            return Err(directory(
                dir,
                "exists, is not empty and holds no sweep; choose another --out or pass --force"
                    .into(),
            ));
        }
        let existing = Manifest::read(dir)?;
        if !existing.same_shard_as(manifest) {
            return Err(directory(
                dir,
                format!(
                    "holds another sweep (fingerprint {}, shard {}) than this one (fingerprint {}, shard {}); choose another --out or pass --force to start over",
                    existing.fingerprint, existing.shard, manifest.fingerprint, manifest.shard
                ),
            ));
        }
        return read_journal(dir, manifest);
    }
    std::fs::create_dir_all(dir).map_err(|e| directory(dir, format!("cannot create: {e}")))?;
    for name in [
        JOURNAL,
        RUNS_JSONL,
        RUNS_CSV,
        SUMMARY_JSON,
        SUMMARY_MD,
        MANIFEST,
    ] {
        let path = dir.join(name);
        if path.exists() {
            std::fs::remove_file(&path)
                .map_err(|e| directory(dir, format!("cannot remove {name}: {e}")))?;
        }
    }
    write_json(&dir.join(MANIFEST), manifest)?;
    write_atomic(&dir.join(JOURNAL), b"")?;
    Ok(Vec::new())
}

/// Reads the journal, keeping whole lines of this shard once each; rewrites it
/// without a torn last line so appends start on a fresh line.
fn read_journal(dir: &Path, manifest: &Manifest) -> Result<Vec<SweepRow>, SweepError> {
    let path = dir.join(JOURNAL);
    let text = match crate::simulation::input::read_bounded(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(directory(dir, format!("cannot read {JOURNAL}: {e}"))),
    };
    let mut seen = BTreeSet::new();
    let mut rows = Vec::new();
    let mut torn = false;
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    for (n, line) in lines.iter().enumerate() {
        let Some(line) = line.strip_suffix('\n') else {
            // The last line, cut short by a kill mid-write.
            torn = true;
            break;
        };
        let row = match parse_journal_line(line, &manifest.fingerprint) {
            Ok(row) => row,
            Err(why) => {
                return Err(directory(
                    dir,
                    format!(
                        "{JOURNAL} line {} {why}: it was edited or written by another sweep; remove the line to run that sample again, or pass --force to start over",
                        n + 1
                    ),
                ));
            }
        };
        if manifest.covers(&row) && seen.insert((row.sample, row.controller)) {
            rows.push(row);
        }
    }
    if torn {
        write_atomic(&path, journal_text(&rows, &manifest.fingerprint).as_bytes())?;
    }
    Ok(rows)
}

/// One journal line: the row's JSON with a `check` of it and the sweep's
/// fingerprint last, so a resumed sweep takes no row it did not write.
fn journal_line(row: &SweepRow, fingerprint: &str) -> String {
    let json = row.to_json_line();
    let body = json.strip_suffix('}').expect("a JSON object");
    format!(
        "{body},\"check\":\"{}\"}}\n",
        line_check(&json, fingerprint)
    )
}

/// The journal of `rows`, one checked line each.
fn journal_text(rows: &[SweepRow], fingerprint: &str) -> String {
    rows.iter().map(|r| journal_line(r, fingerprint)).collect()
}

/// FNV-1a of the sweep's fingerprint and a row's JSON.
fn line_check(json: &str, fingerprint: &str) -> String {
    let mut h = crate::studies::sweep::spec::Fnv::default();
    h.write(fingerprint.as_bytes());
    h.write(&[0]);
    h.write(json.as_bytes());
    format!("{:016x}", h.0)
}

/// A journal line back to its row if its check holds.
fn parse_journal_line(line: &str, fingerprint: &str) -> Result<SweepRow, &'static str> {
    const TAIL: usize = ",\"check\":\"0123456789abcdef\"}".len();
    if line.len() < TAIL || !line.is_char_boundary(line.len() - TAIL) {
        return Err("has no check");
    }
    let (body, tail) = line.split_at(line.len() - TAIL);
    let check = tail
        .strip_prefix(",\"check\":\"")
        .and_then(|t| t.strip_suffix("\"}"))
        .ok_or("has no check")?;
    let json = format!("{body}}}");
    if line_check(&json, fingerprint) != check {
        return Err("does not match its check");
    }
    serde_json::from_str(&json).map_err(|_| "is not a result row")
}

/// Writes runs.jsonl, runs.csv, summary.json and summary.md for sorted,
/// complete rows; returns the summary's Markdown.
pub fn write_results(
    dir: &Path,
    manifest: &Manifest,
    rows: &[SweepRow],
) -> Result<String, WriteError> {
    write_atomic(&dir.join(RUNS_JSONL), rows_jsonl(rows).as_bytes())?;
    write_atomic(
        &dir.join(RUNS_CSV),
        rows_csv(rows, &manifest.keys).as_bytes(),
    )?;
    let summaries = summarize(rows, &manifest.controllers);
    write_json(
        &dir.join(SUMMARY_JSON),
        &serde_json::json!({
            "sweep_file": manifest.sweep_file,
            "fingerprint": manifest.fingerprint,
            "samples": manifest.samples,
            "seed": manifest.seed,
            "shard": manifest.shard.to_string(),
            "keys": manifest.keys,
            "controllers": summaries,
        }),
    )?;
    let failures: Vec<&SweepRow> = rows.iter().filter(|r| !r.succeeded()).collect();
    let title = format!(
        "Sweep `{}`: {} samples, shard {}, seed {}",
        manifest.sweep_file, manifest.samples, manifest.shard, manifest.seed
    );
    let markdown = summary_markdown(&title, &summaries, &failures);
    write_atomic(&dir.join(SUMMARY_MD), markdown.as_bytes())?;
    Ok(markdown)
}

/// Reads the complete rows of a finished shard directory.
pub fn read_results(dir: &Path) -> Result<(Manifest, Vec<SweepRow>), SweepError> {
    let manifest = Manifest::read(dir)?;
    let text = crate::simulation::input::read_bounded(&dir.join(RUNS_JSONL)).map_err(|_| {
        directory(
            dir,
            format!(
                "has no {RUNS_JSONL}: shard {} is not finished; run it again to resume it",
                manifest.shard
            ),
        )
    })?;
    let rows = text
        .lines()
        .enumerate()
        .map(|(n, l)| {
            serde_json::from_str(l)
                .map_err(|e| directory(dir, format!("{RUNS_JSONL} line {}: {e}", n + 1)))
        })
        .collect::<Result<Vec<SweepRow>, _>>()?;
    Ok((manifest, rows))
}

/// Checks that a finished shard's rows are exactly the runs its manifest
/// asks for: every (sample of its slice, controller) once, nothing else.
fn check_shard_rows(dir: &Path, m: &Manifest, rows: &[SweepRow]) -> Result<(), SweepError> {
    let mut seen = BTreeSet::new();
    for row in rows {
        if !m.covers(row) {
            return Err(directory(
                dir,
                format!(
                    "{RUNS_JSONL} holds a run that is not in shard {} (sample {}, controller {}): the shard's files were changed or mixed with another sweep's; run the shard again",
                    m.shard, row.sample, row.controller
                ),
            ));
        }
        if !seen.insert((row.sample, row.controller)) {
            return Err(directory(
                dir,
                format!(
                    "{RUNS_JSONL} holds sample {} of {} twice: the shard's files were changed; run the shard again",
                    row.sample, row.controller
                ),
            ));
        }
    }
    let expected = m.runs() as usize;
    if seen.len() != expected {
        let missing: Vec<String> = m
            .shard
            .range(m.samples)
            .flat_map(|i| m.controllers.iter().map(move |c| (i, *c)))
            .filter(|k| !seen.contains(k))
            .take(5)
            .map(|(i, c)| format!("sample {i} of {c}"))
            .collect();
        return Err(directory(
            dir,
            format!(
                "{RUNS_JSONL} has {} of the {expected} runs of shard {} (missing: {}{}); run the shard again to complete it",
                seen.len(),
                m.shard,
                missing.join(", "),
                if expected - seen.len() > missing.len() {
                    ", ..."
                } else {
                    ""
                }
            ),
        ));
    }
    Ok(())
}

/// Merges finished shard directories into one complete sweep in `out`
/// ([`read_shards`], then [`write_merged`]).
pub fn merge_shards(dirs: &[PathBuf], out: &Path, force: bool) -> Result<SweepResults, SweepError> {
    let (manifest, rows) = read_shards(dirs)?;
    if out.exists() && crate::files::writers::has_results(out).unwrap_or(false) && !force {
        return Err(directory(
            out,
            "exists and is not empty; choose another --out or pass --force".into(),
        ));
    }
    write_merged(out, manifest, rows)
}

/// Reads and checks the finished shard directories of one sweep: every
/// shard once, each complete. Returns the whole sweep's manifest and rows.
pub fn read_shards(dirs: &[PathBuf]) -> Result<(Manifest, Vec<SweepRow>), SweepError> {
    let mut first: Option<Manifest> = None;
    let mut seen_shards = BTreeSet::new();
    let mut rows = Vec::new();
    for dir in dirs {
        let (m, r) = read_results(dir)?;
        if let Some(f) = &first {
            if f.fingerprint != m.fingerprint || f.shard.count != m.shard.count {
                return Err(directory(
                    dir,
                    format!(
                        "is shard {} of sweep {}, but {} is shard {} of sweep {}: only shards of one sweep merge",
                        m.shard,
                        m.fingerprint,
                        dirs[0].display(),
                        f.shard,
                        f.fingerprint
                    ),
                ));
            }
        }
        if !seen_shards.insert(m.shard.index) {
            return Err(directory(dir, format!("shard {} is given twice", m.shard)));
        }
        check_shard_rows(dir, &m, &r)?;
        first.get_or_insert(m);
        rows.extend(r);
    }
    let Some(mut manifest) = first else {
        return Err(directory(
            Path::new("."),
            "no shard directories given".into(),
        ));
    };
    let missing: Vec<String> = (1..=manifest.shard.count)
        .filter(|k| !seen_shards.contains(k))
        .map(|k| format!("{k}/{}", manifest.shard.count))
        .collect();
    if !missing.is_empty() {
        return Err(directory(
            &dirs[0],
            format!("cannot merge: shard(s) {} missing", missing.join(", ")),
        ));
    }
    manifest.shard = Shard::WHOLE;
    Ok((manifest, rows))
}

/// Writes a merged sweep ([`read_shards`]) into `out`.
pub fn write_merged(
    out: &Path,
    manifest: Manifest,
    mut rows: Vec<SweepRow>,
) -> Result<SweepResults, SweepError> {
    std::fs::create_dir_all(out).map_err(|e| directory(out, format!("cannot create: {e}")))?;
    sort_rows(&mut rows, &manifest.controllers);
    write_json(&out.join(MANIFEST), &manifest)?;
    write_atomic(
        &out.join(JOURNAL),
        journal_text(&rows, &manifest.fingerprint).as_bytes(),
    )?;
    let summary = write_results(out, &manifest, &rows)?;
    Ok(SweepResults {
        manifest,
        rows,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::sweep::row::RunStatus;

    /// A journal that fails from its `fail_at`-th write on, as a full disk does.
    struct FullDisk {
        writes: usize,
        fail_at: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.writes += 1;
            if self.writes >= self.fail_at {
                Err(std::io::Error::other("no space left on device"))
            } else {
                Ok(buf.len())
            }
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_failed_journal_write_stops_the_sweep_at_once() {
        let pending: Vec<(u64, usize)> = (0..200).map(|i| (i, 0)).collect();
        let ran = AtomicU64::new(0);
        let counter = AtomicU64::new(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let result = pool.install(|| {
            run_pending(
                &pending,
                FullDisk {
                    writes: 0,
                    fail_at: 3,
                },
                "0123456789abcdef",
                &RunOptions::default(),
                &counter,
                200,
                |i, _| {
                    ran.fetch_add(1, Ordering::SeqCst);
                    std::thread::sleep(std::time::Duration::from_millis(2));
                    SweepRow {
                        sample: i,
                        controller: ControllerId::Stsmc,
                        status: RunStatus::Ok,
                        reason: None,
                        parameters: Default::default(),
                        metrics: None,
                        feasibility: None,
                    }
                },
            )
        });
        let e = result.unwrap_err();
        assert!(e.to_string().contains("no space"), "{e}");
        // The third write fails; only the runs already in flight on the
        // other thread may finish after it.
        let ran = ran.load(Ordering::SeqCst);
        assert!(ran <= 5, "{ran} runs started, of 200");
    }
}
