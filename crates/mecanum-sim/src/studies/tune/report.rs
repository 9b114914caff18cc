//! A finished tuning's files: `best.toml` (a complete scenario that `run`,
//! `compare` and a sweep take as it is), `tune.json` (every candidate and
//! its score) and `tune.md` (the best against the start, and the
//! convergence by generation).

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::files::writers::{write_atomic, write_json};
use crate::studies::tune::TuneError;
use crate::studies::tune::search::{Evaluation, TuneResults};
use crate::studies::tune::spec::{Scale, Tuning};

/// The best candidate's scenario.
pub const BEST_TOML: &str = "best.toml";
/// Every candidate.
pub const TUNE_JSON: &str = "tune.json";
/// The summary.
pub const TUNE_MD: &str = "tune.md";

/// One tuned parameter in `tune.json`.
#[derive(Serialize)]
struct ParameterRecord<'a> {
    key: &'a str,
    low: f64,
    high: f64,
    scale: Scale,
    start: f64,
    best: f64,
}

/// `tune.json`.
#[derive(Serialize)]
struct TuneRecord<'a> {
    tuning: String,
    description: &'a str,
    sweep: String,
    controller: String,
    samples: u64,
    seed: u64,
    fingerprint: &'a str,
    stopped_by: String,
    parameters: Vec<ParameterRecord<'a>>,
    start: &'a Evaluation,
    best: &'a Evaluation,
    evaluations: &'a [Evaluation],
}

/// The scenario of the best candidate, as TOML text with a header saying
/// where it came from.
pub fn best_scenario(tuning: &Tuning, results: &TuneResults) -> Result<String, String> {
    let best = results.best();
    let table = tuning.candidate_table(&best.values)?;
    let body = toml::to_string(&table).map_err(|e| e.to_string())?;
    let mut header = format!(
        "# Tuned by `mecanum tune {}`: {} on samples 0..{} of {} (seed {}).\n# Objective {:.6e} (start {:.6e}); {} of {} samples ok; feasible: {}.\n",
        tuning.file.display(),
        tuning.controller,
        tuning.samples,
        tuning.sweep.file.display(),
        tuning.seed,
        best.score.objective,
        results.start().score.objective,
        (best.score.ok_share * tuning.samples as f64).round(),
        tuning.samples,
        best.score.feasible
    );
    for (p, v) in tuning.parameters.iter().zip(&best.values) {
        let _ = writeln!(header, "#   {} = {v} (start {})", p.key, p.start);
    }
    Ok(format!("{header}\n{body}"))
}

/// The text of `best.toml`, checked as `run` and `check` would read it; or
/// why there is none: no candidate finished a single sample (a failed
/// sample costs more than any finished one, so the best has the fewest
/// failures), or its scenario does not build.
pub fn best_verdict(tuning: &Tuning, results: &TuneResults) -> Result<String, String> {
    let best = results.best();
    if best.score.ok_share == 0.0 {
        return Err(format!(
            "no candidate finished a single one of the {} samples inside the funnel, so {BEST_TOML} is not written; widen the ranges, start elsewhere or ease the scenario",
            tuning.samples
        ));
    }
    let table = tuning.candidate_table(&best.values)?;
    crate::studies::sweep::spec::build_scenario(&table).map_err(|m| {
        format!("the best candidate's scenario is invalid ({m}), so {BEST_TOML} is not written")
    })?;
    best_scenario(tuning, results)
}

/// What [`write_results`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// `tune.md`'s text.
    pub summary: String,
    /// Why there is no `best.toml` ([`best_verdict`]), if there is none.
    pub no_best: Option<String>,
}

/// Writes `best.toml` (when [`best_verdict`] gives one), `tune.json` and
/// `tune.md`.
pub fn write_results(
    dir: &Path,
    tuning: &Tuning,
    results: &TuneResults,
) -> Result<Written, TuneError> {
    let best = results.best();
    let best_path = dir.join(BEST_TOML);
    let verdict = best_verdict(tuning, results);
    match &verdict {
        Ok(scenario) => write_atomic(&best_path, scenario.as_bytes())?,
        // No stale best.toml of an earlier search is left to be taken for this one's.
        Err(_) => match std::fs::remove_file(&best_path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(TuneError::Directory {
                    dir: dir.to_path_buf(),
                    message: format!("cannot remove the earlier {BEST_TOML}: {e}"),
                });
            }
            _ => {}
        },
    }
    let record = TuneRecord {
        tuning: tuning.file.display().to_string(),
        description: &tuning.description,
        sweep: tuning.sweep.file.display().to_string(),
        controller: tuning.controller.to_string(),
        samples: tuning.samples,
        seed: tuning.seed,
        fingerprint: &tuning.fingerprint,
        stopped_by: results.stopped_by.to_string(),
        parameters: tuning
            .parameters
            .iter()
            .zip(&best.values)
            .map(|(p, v)| ParameterRecord {
                key: &p.key,
                low: p.low,
                high: p.high,
                scale: p.scale,
                start: p.start,
                best: *v,
            })
            .collect(),
        start: results.start(),
        best,
        evaluations: &results.evaluations,
    };
    write_json(&dir.join(TUNE_JSON), &record)?;
    let no_best = verdict.err();
    let markdown = summary_markdown(tuning, results, no_best.as_deref());
    write_atomic(&dir.join(TUNE_MD), markdown.as_bytes())?;
    Ok(Written {
        summary: markdown,
        no_best,
    })
}

fn number(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4e}"))
}

/// `tune.md`; `no_best` says why there is no `best.toml`, if there is none.
pub fn summary_markdown(tuning: &Tuning, results: &TuneResults, no_best: Option<&str>) -> String {
    let (start, best) = (results.start(), results.best());
    let mut md = format!(
        "# Tuning {} on {}\n\n{} candidates ({} generations), stopped by {}. Each candidate ran on samples 0..{} of {} (the same draws for every candidate).\n\n",
        tuning.controller,
        tuning.file.display(),
        results.evaluations.len(),
        results.evaluations.last().map_or(0, |e| e.generation),
        results.stopped_by,
        tuning.samples,
        tuning.sweep.file.display()
    );
    if let Some(why) = no_best {
        let _ = writeln!(md, "**No tuned scenario:** {why}.\n");
    }
    md.push_str("| parameter | start | best | range |\n|---|---|---|---|\n");
    for (p, v) in tuning.parameters.iter().zip(&best.values) {
        let scale = match p.scale {
            Scale::Linear => "linear",
            Scale::Log => "log",
        };
        let _ = writeln!(
            md,
            "| `{}` | {} | {v:.6} | [{}, {}] {scale} |",
            p.key, p.start, p.low, p.high
        );
    }
    md.push_str("\n| figure | start | best |\n|---|---|---|\n");
    let _ = writeln!(
        md,
        "| objective | {:.4e} | {:.4e} |",
        start.score.objective, best.score.objective
    );
    let _ = writeln!(
        md,
        "| samples ok | {:.1}% | {:.1}% |",
        100.0 * start.score.ok_share,
        100.0 * best.score.ok_share
    );
    let of_feasible =
        |share: Option<f64>| share.map_or("-".into(), |v| format!("{:.1}%", 100.0 * v));
    let _ = writeln!(
        md,
        "| samples ok, of the feasible draws | {} | {} |",
        of_feasible(start.score.ok_share_of_feasible),
        of_feasible(best.score.ok_share_of_feasible)
    );
    let _ = writeln!(
        md,
        "| feasible | {} | {} |",
        start.score.feasible, best.score.feasible
    );
    for (s, b) in start.score.figures.iter().zip(&best.score.figures) {
        let bound = s.max.map_or(String::new(), |m| format!(" (at most {m})"));
        let _ = writeln!(
            md,
            "| {} {}{bound} | {} | {} |",
            s.statistic,
            s.metric,
            number(s.value),
            number(b.value)
        );
    }
    md.push_str("\n## Convergence\n\n| generation | candidates so far | best objective so far | feasible so far |\n|---|---|---|---|\n");
    let best_so_far = results.best_so_far();
    let mut feasible = 0;
    for (i, e) in results.evaluations.iter().enumerate() {
        let so_far = results.evaluations[best_so_far[i]].score.objective;
        feasible += e.score.feasible as usize;
        let last_of_generation = results
            .evaluations
            .get(i + 1)
            .is_none_or(|n| n.generation != e.generation);
        if last_of_generation {
            let _ = writeln!(
                md,
                "| {} | {} | {so_far:.4e} | {feasible} |",
                e.generation,
                i + 1
            );
        }
    }
    md
}
