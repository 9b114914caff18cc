//! The search: CMA-ES (the `cmaes` crate) over the tuned parameters, each
//! candidate scored on the same samples, resumable from a journal.
//!
//! The optimiser works in unit coordinates: parameter `j` at `u_j` in
//! `[0, 1]` of its range (linear or logarithmic). A candidate outside the box
//! is evaluated at the nearest point inside it, and `P |u - clamp(u)|^2` is
//! added to what the optimiser sees so the search comes back in (`P` the
//! failure penalty). The start (the base scenario's values) is evaluated
//! first, as generation 0.
//!
//! Determinism: CMA-ES draws from its own seeded generator, a generation's
//! candidates are drawn before any is evaluated, and a candidate's score
//! depends only on its values (its samples are the sweep's, by index). So a
//! seed gives the same candidates and the same best, whatever the thread
//! count, up to the evaluation budget; a wall-time budget stops earlier on a
//! slower machine.
//!
//! Budgets are checked before every candidate, the start included (the
//! wall time counts from before it), so a search stops within one
//! candidate's time of its budget. A generation that the evaluation budget
//! cuts short runs its candidates in CMA-ES's order, so the same ones run
//! whatever the thread count.
//!
//! Cancellation ([`crate::simulation::runner::cancel`], which the Python package
//! requests on Ctrl-C, or the search's own [`TuneOptions::cancel`]): no
//! candidate evaluated while it is requested is journaled, and the search
//! ends with [`TuneError::Cancelled`].
//!
//! Resume: every candidate simulated is appended to `tune-journal.jsonl`
//! (its values' bit patterns and its score) and flushed. Restarted on the
//! same directory, the search runs again from the seed, and each candidate
//! the journal holds is answered from it without running: the optimiser
//! retraces its path to where it stopped and goes on.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use cmaes::{CMAESOptions, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::files::writers::{WriteError, write_atomic, write_json};
use crate::studies::sweep::sample::{draw, run_sample};
use crate::studies::sweep::{RunStatus, SweepRow};
use crate::studies::tune::score::Score;
use crate::studies::tune::spec::Tuning;

/// The tuning's identity, written first.
pub const MANIFEST: &str = "tune-manifest.json";
/// One line per simulated candidate.
pub const JOURNAL: &str = "tune-journal.jsonl";

/// Why a tuning could not run.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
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
    /// The journal could not be appended to: the tuning stopped.
    #[error("cannot write {}: {source}; the tuning stopped, and the candidates journaled so far resume", path.display())]
    Journal {
        /// The journal.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The optimiser refused its options.
    #[error("the optimiser refused its options: {0}")]
    Optimiser(String),
    /// Cancelled by the host ([`crate::simulation::runner::cancel`]); the candidates
    /// journaled so far resume.
    #[error("the tuning was cancelled; run it again on the same directory to resume")]
    Cancelled,
}

/// What identifies a tuning's directory.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TuneManifest {
    /// The tuning's fingerprint.
    pub fingerprint: String,
    /// The tuning file.
    pub tuning: String,
}

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The generation (0: the start).
    pub generation: u64,
    /// The parameters' values, in the tuning file's order.
    pub values: Vec<f64>,
    /// Its score.
    pub score: Score,
}

/// Why the search ended.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// `max_evaluations` candidates were evaluated.
    EvaluationBudget,
    /// `max_wall_seconds` passed.
    WallTime,
    /// CMA-ES stopped on its own (its reasons, e.g. `TolFun`).
    Converged(String),
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::EvaluationBudget => write!(f, "the evaluation budget"),
            StopReason::WallTime => write!(f, "the wall-time budget"),
            StopReason::Converged(why) => write!(f, "CMA-ES converged ({why})"),
        }
    }
}

/// A finished search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneResults {
    /// Every candidate, by generation, each generation's best first.
    pub evaluations: Vec<Evaluation>,
    /// Index of the best candidate (the lowest objective, the earliest on a tie).
    pub best: usize,
    /// Why the search ended.
    pub stopped_by: StopReason,
}

impl TuneResults {
    /// The best candidate.
    pub fn best(&self) -> &Evaluation {
        &self.evaluations[self.best]
    }

    /// The start (the base scenario's values).
    pub fn start(&self) -> &Evaluation {
        &self.evaluations[0]
    }

    /// For each candidate in order, the index of the best candidate up to
    /// it (the earliest on a tie).
    pub fn best_so_far(&self) -> Vec<usize> {
        let mut best = Vec::with_capacity(self.evaluations.len());
        for (i, e) in self.evaluations.iter().enumerate() {
            let kept = best
                .last()
                .copied()
                .filter(|&b: &usize| self.evaluations[b].score.objective <= e.score.objective);
            best.push(kept.unwrap_or(i));
        }
        best
    }
}

/// How an invocation ended.
#[derive(Debug)]
pub enum TuneOutcome {
    /// The search ended by a budget or by converging.
    Complete {
        /// Its results.
        results: TuneResults,
        /// Candidates simulated by this invocation (the rest came from the journal).
        simulated: u64,
    },
    /// Stopped by `stop_after_generations`; run again to resume.
    Stopped {
        /// Candidates evaluated so far.
        evaluations: u64,
    },
}

/// Options of one invocation.
#[derive(Default)]
pub struct TuneOptions<'a> {
    /// Start over in a directory that holds another tuning or other files.
    pub force: bool,
    /// Stop after this many generations of this invocation (for tests of resuming).
    pub stop_after_generations: Option<u64>,
    /// Called with (candidates evaluated, the budget) after each candidate.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// Runs a candidate's samples elsewhere (the Python package's Dask
    /// client) instead of on this machine's threads: the candidate's values
    /// to its rows, one per sample in sample order, as [`candidate_row`]
    /// gives them. The search, its journal and its results are the same.
    pub rows: Option<&'a CandidateRows>,
    /// This search's own cancellation, besides the process-wide
    /// [`crate::simulation::runner::cancel`] of a real Ctrl-C: set (by `rows` when the
    /// remote evaluation failed), it stops this search and no other run.
    pub cancel: Option<&'a AtomicBool>,
}

/// A candidate's values to its rows, computed elsewhere ([`TuneOptions::rows`]).
pub type CandidateRows = dyn Fn(&Tuning, &[f64]) -> Vec<SweepRow> + Send + Sync;

/// The sweep a candidate runs: the tuning's, its base scenario with the
/// candidate's values set; the reason if they make it invalid.
pub fn candidate_sweep(
    tuning: &Tuning,
    values: &[f64],
) -> Result<crate::studies::sweep::Sweep, String> {
    let mut sweep = tuning.sweep.clone();
    sweep.base = tuning.candidate_table(values)?;
    Ok(sweep)
}

/// Sample `i`'s row of a candidate whose sweep is `candidate` ([`candidate_sweep`]).
pub fn candidate_row(
    tuning: &Tuning,
    candidate: &crate::studies::sweep::Sweep,
    i: u64,
) -> SweepRow {
    run_sample(candidate, &draw(&tuning.sweep, i), tuning.controller)
}

/// One journal line.
#[derive(Serialize, Deserialize)]
struct JournalLine {
    /// The tuning's fingerprint.
    fingerprint: String,
    /// The values' bit patterns (hex), exact where decimal might not be.
    bits: Vec<String>,
    /// The score.
    score: Score,
}

fn bits(values: &[f64]) -> Vec<String> {
    values
        .iter()
        .map(|v| format!("{:016x}", v.to_bits()))
        .collect()
}

/// Runs the tuned controller with `values` on the tuning's samples, here
/// or through `rows`.
pub fn evaluate(tuning: &Tuning, values: &[f64], rows: Option<&CandidateRows>) -> Score {
    let rows: Vec<SweepRow> = match (candidate_sweep(tuning, values), rows) {
        (Ok(_), Some(remote)) => remote(tuning, values),
        (Ok(sweep), None) => (0..tuning.samples)
            .into_par_iter()
            .map(|i| candidate_row(tuning, &sweep, i))
            .collect(),
        (Err(message), _) => (0..tuning.samples)
            .map(|i| SweepRow {
                sample: i,
                controller: tuning.controller,
                status: RunStatus::Invalid,
                reason: Some(message.clone()),
                parameters: Default::default(),
                metrics: None,
                feasibility: None,
            })
            .collect(),
    };
    tuning.objective.score(&rows)
}

/// Runs (or resumes) the search in `dir`.
pub fn run_tuning(
    tuning: &Tuning,
    dir: &Path,
    options: &TuneOptions<'_>,
) -> Result<TuneOutcome, TuneError> {
    let manifest = TuneManifest {
        fingerprint: tuning.fingerprint.clone(),
        tuning: tuning.file.display().to_string(),
    };
    let known = open_directory(dir, &manifest, options.force)?;
    let journal_path = dir.join(JOURNAL);
    let journal = std::fs::OpenOptions::new()
        .append(true)
        .open(&journal_path)
        .map_err(|source| TuneError::Journal {
            path: journal_path.clone(),
            source,
        })?;
    let search = Search {
        tuning,
        clock: Instant::now(),
        exhausted: Mutex::new(None),
        // The start is the first candidate admitted.
        admitted: AtomicU64::new(1),
        known: Mutex::new(known),
        journal: Mutex::new(journal),
        failure: Mutex::new(None),
        records: Mutex::new(Vec::new()),
        generation: AtomicU64::new(0),
        simulated: AtomicU64::new(0),
        progress: options.progress,
        rows: options.rows,
        cancel: options.cancel,
    };
    let start: Vec<f64> = tuning.parameters.iter().map(|p| p.start).collect();
    search.candidate(&start);
    if search.cancelled() {
        return Err(TuneError::Cancelled);
    }
    // A candidate past a budget is not run: the objective is NaN, which
    // ends CMA-ES's generation (and the search) with the budget's reason.
    let objective = |u: &DVector<f64>| search.objective(u.as_slice()).unwrap_or(f64::NAN);
    let initial: Vec<f64> = tuning.parameters.iter().map(|p| p.unit(p.start)).collect();
    let mut cma = CMAESOptions::new(initial, tuning.initial_step).seed(tuning.seed);
    if let Some(lambda) = tuning.population {
        cma = cma.population_size(lambda);
    }
    let mut cma = cma
        .build(objective)
        .map_err(|e| TuneError::Optimiser(format!("{e:?}")))?;
    let lambda = cma.parameters().lambda() as u64;
    let mut generations = 0;
    let stopped_by = loop {
        search.check_journal(&journal_path)?;
        if let Some(reason) = search.budget_spent() {
            break reason;
        }
        if options.stop_after_generations == Some(generations) {
            return Ok(TuneOutcome::Stopped {
                evaluations: search.evaluated(),
            });
        }
        generations += 1;
        search.generation.store(generations, Ordering::SeqCst);
        // A generation that the evaluation budget cuts short is evaluated
        // in CMA-ES's order, so which of its candidates run does not depend
        // on the threads; the others run in parallel (each candidate's
        // samples run in parallel either way).
        let end = if search.evaluated() + lambda > tuning.max_evaluations {
            cma.next()
        } else {
            cma.next_parallel()
        };
        if search.cancelled() {
            return Err(TuneError::Cancelled);
        }
        if let Some(reason) = search.exhausted.lock().expect("exhausted lock").clone() {
            search.check_journal(&journal_path)?;
            break reason;
        }
        if let Some(end) = end {
            search.check_journal(&journal_path)?;
            let reasons: Vec<String> = end.reasons.iter().map(|r| format!("{r:?}")).collect();
            break StopReason::Converged(reasons.join(", "));
        }
    };
    // The optimiser holds the objective, which borrows the search.
    drop(cma);
    let simulated = search.simulated.load(Ordering::SeqCst);
    let mut evaluations = search.records.into_inner().expect("records lock");
    // Candidates of one generation are evaluated in parallel: order them by
    // score (then values) so the list does not depend on the threads.
    evaluations.sort_by(|a, b| {
        a.generation
            .cmp(&b.generation)
            .then(a.score.objective.total_cmp(&b.score.objective))
            .then_with(|| {
                let bits =
                    |e: &Evaluation| e.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                bits(a).cmp(&bits(b))
            })
    });
    // `min_by` keeps the first of equal minima: the earliest on a tie.
    let best = (0..evaluations.len())
        .min_by(|&a, &b| {
            evaluations[a]
                .score
                .objective
                .total_cmp(&evaluations[b].score.objective)
        })
        .expect("the start is evaluated");
    Ok(TuneOutcome::Complete {
        results: TuneResults {
            evaluations,
            best,
            stopped_by,
        },
        simulated,
    })
}

/// The state shared by the optimiser's parallel evaluations.
struct Search<'a> {
    tuning: &'a Tuning,
    /// Started before the start candidate: `max_wall_seconds` counts it.
    clock: Instant,
    /// The budget that stopped a candidate from running, if one did.
    exhausted: Mutex<Option<StopReason>>,
    /// Candidates admitted to run (the start included), within the budget or not.
    admitted: AtomicU64,
    /// Scores by the values' bit patterns: the journal's and this run's.
    known: Mutex<HashMap<Vec<String>, Score>>,
    journal: Mutex<std::fs::File>,
    /// The first failed journal write.
    failure: Mutex<Option<std::io::Error>>,
    records: Mutex<Vec<Evaluation>>,
    generation: AtomicU64,
    simulated: AtomicU64,
    progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    rows: Option<&'a CandidateRows>,
    cancel: Option<&'a AtomicBool>,
}

impl Search<'_> {
    /// A real Ctrl-C (every call's), or this search's own cancellation.
    fn cancelled(&self) -> bool {
        crate::simulation::runner::cancel::requested()
            || self.cancel.is_some_and(|c| c.load(Ordering::SeqCst))
    }

    /// Candidates evaluated so far (journal answers included).
    fn evaluated(&self) -> u64 {
        self.records.lock().expect("records lock").len() as u64
    }

    /// The budget spent, if one is: checked before every candidate, so the
    /// search stops within one candidate's time.
    fn budget_spent(&self) -> Option<StopReason> {
        if self.evaluated() >= self.tuning.max_evaluations {
            return Some(StopReason::EvaluationBudget);
        }
        self.tuning
            .max_wall_seconds
            .filter(|w| self.clock.elapsed().as_secs_f64() >= *w)
            .map(|_| StopReason::WallTime)
    }

    /// What CMA-ES minimises at unit coordinates `u`; `None`, and the
    /// candidate not run, once a budget is spent.
    fn objective(&self, u: &[f64]) -> Option<f64> {
        let values: Vec<f64> = self
            .tuning
            .parameters
            .iter()
            .zip(u)
            .map(|(p, u)| p.value(*u))
            .collect();
        let outside: f64 = u.iter().map(|u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
        // A slot of the evaluation budget is taken before the candidate
        // runs, so two threads cannot both take the last one.
        let admitted = self.admitted.fetch_add(1, Ordering::SeqCst);
        let spent = if admitted >= self.tuning.max_evaluations {
            Some(StopReason::EvaluationBudget)
        } else {
            self.budget_spent()
        };
        if let Some(reason) = spent {
            self.exhausted
                .lock()
                .expect("exhausted lock")
                .get_or_insert(reason);
            return None;
        }
        let score = self.candidate(&values).objective;
        Some((score + self.tuning.objective.failure_penalty * outside).min(f64::MAX))
    }

    /// The score of a candidate: from the journal, or run and journaled.
    fn candidate(&self, values: &[f64]) -> Score {
        let key = bits(values);
        let cached = self.known.lock().expect("known lock").get(&key).cloned();
        let score = match cached {
            Some(score) => score,
            None => {
                let score = evaluate(self.tuning, values, self.rows);
                if self.cancelled() {
                    // Its runs may have stopped early: neither journaled nor counted.
                    return score;
                }
                self.simulated.fetch_add(1, Ordering::SeqCst);
                self.append(&key, &score);
                self.known
                    .lock()
                    .expect("known lock")
                    .insert(key, score.clone());
                score
            }
        };
        let n = {
            let mut records = self.records.lock().expect("records lock");
            records.push(Evaluation {
                generation: self.generation.load(Ordering::SeqCst),
                values: values.to_vec(),
                score: score.clone(),
            });
            records.len() as u64
        };
        if let Some(progress) = self.progress {
            progress(n, self.tuning.max_evaluations);
        }
        score
    }

    /// Appends a journal line; the first failure is kept for the loop to report.
    fn append(&self, bits: &[String], score: &Score) {
        let line = serde_json::to_string(&JournalLine {
            fingerprint: self.tuning.fingerprint.clone(),
            bits: bits.to_vec(),
            score: score.clone(),
        })
        .expect("a journal line serialises");
        let mut file = self.journal.lock().expect("journal lock");
        if let Err(e) = writeln!(file, "{line}").and_then(|_| file.flush()) {
            self.failure.lock().expect("lock").get_or_insert(e);
        }
    }

    /// Stops the search at a failed journal write.
    fn check_journal(&self, path: &Path) -> Result<(), TuneError> {
        match self.failure.lock().expect("lock").take() {
            Some(source) => Err(TuneError::Journal {
                path: path.to_path_buf(),
                source,
            }),
            None => Ok(()),
        }
    }
}

fn directory(dir: &Path, message: String) -> TuneError {
    TuneError::Directory {
        dir: dir.to_path_buf(),
        message,
    }
}

/// Prepares the directory; returns the scores its journal holds.
fn open_directory(
    dir: &Path,
    manifest: &TuneManifest,
    force: bool,
) -> Result<HashMap<Vec<String>, Score>, TuneError> {
    let manifest_path = dir.join(MANIFEST);
    let holds_files = std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .filter_map(|e| e.ok())
            .any(|e| !crate::files::writers::is_bookkeeping(&e.file_name()))
    });
    if holds_files && !manifest_path.exists() && !force {
        return Err(directory(
            dir,
            "exists, is not empty and holds no tuning; choose another --out or pass --force".into(),
        ));
    }
    if manifest_path.exists() && !force {
        let text = crate::simulation::input::read_bounded(&manifest_path)
            .map_err(|e| directory(dir, format!("cannot read {MANIFEST}: {e}")))?;
        let existing: TuneManifest = serde_json::from_str(&text)
            .map_err(|e| directory(dir, format!("{MANIFEST} is not a tuning's manifest: {e}")))?;
        if existing.fingerprint != manifest.fingerprint {
            return Err(directory(
                dir,
                format!(
                    "holds another tuning (fingerprint {}, {}) than this one (fingerprint {}); choose another --out or pass --force to start over",
                    existing.fingerprint, existing.tuning, manifest.fingerprint
                ),
            ));
        }
        return read_journal(dir, &manifest.fingerprint);
    }
    std::fs::create_dir_all(dir).map_err(|e| directory(dir, format!("cannot create: {e}")))?;
    write_json(&manifest_path, manifest)?;
    write_atomic(&dir.join(JOURNAL), b"")?;
    Ok(HashMap::new())
}

/// Reads the journal's whole lines; rewrites it without a torn last line so
/// appends start on a fresh line.
fn read_journal(dir: &Path, fingerprint: &str) -> Result<HashMap<Vec<String>, Score>, TuneError> {
    let path = dir.join(JOURNAL);
    let text = match crate::simulation::input::read_bounded(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(directory(dir, format!("cannot read {JOURNAL}: {e}"))),
    };
    let mut known = HashMap::new();
    let mut whole = String::new();
    let mut torn = false;
    for (n, line) in text.split_inclusive('\n').enumerate() {
        let Some(body) = line.strip_suffix('\n') else {
            torn = true;
            break;
        };
        let entry: JournalLine = serde_json::from_str(body).map_err(|_| {
            directory(
                dir,
                format!(
                    "{JOURNAL} line {} is not a journaled candidate: remove the line, or pass --force to start over",
                    n + 1
                ),
            )
        })?;
        if entry.fingerprint != fingerprint {
            return Err(directory(
                dir,
                format!(
                    "{JOURNAL} line {} was written by another tuning; pass --force to start over",
                    n + 1
                ),
            ));
        }
        known.insert(entry.bits, entry.score);
        whole.push_str(line);
    }
    if torn {
        write_atomic(&path, whole.as_bytes())?;
    }
    Ok(known)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn evaluation(objective: f64) -> Evaluation {
        Evaluation {
            generation: 0,
            values: vec![objective],
            score: Score {
                objective,
                ok_share: 1.0,
                ok_share_of_feasible: None,
                feasible: true,
                figures: Vec::new(),
                statuses: Default::default(),
            },
        }
    }

    #[test]
    fn the_best_so_far_keeps_the_earliest_of_equal_objectives() {
        let results = TuneResults {
            evaluations: [3.0, 4.0, 2.0, 2.0, 5.0, 1.0].map(evaluation).to_vec(),
            best: 5,
            stopped_by: StopReason::EvaluationBudget,
        };
        assert_eq!(results.best_so_far(), [0, 0, 2, 2, 2, 5]);
    }
}
