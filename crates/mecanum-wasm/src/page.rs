//! What the page asks of the simulator, in plain Rust (the JavaScript
//! bridge is `lib.rs`), so that it is tested natively: a scenario read from
//! its text with `--set` changes, and a run of one of its controllers that
//! hands back what the CLI's `mecanum run` writes (`metrics.json`, the trace
//! CSV) and the complete scenario it ran.

use mecanum_sim::files::trace_csv::{header, push_sample};
use mecanum_sim::simulation::input::with_files_in_memory;
use mecanum_sim::simulation::runner::{TraceSink, run_scenario_into, settings::check_step_count};
use mecanum_sim::simulation::scenario::parse_value;
use mecanum_sim::simulation::trace::{TraceColumns, TraceSample};
use mecanum_sim::studies::claims::{RunRecord, metrics_json};
use mecanum_sim::{ControllerId, RunSettings, Scenario, ScenarioError};
use serde::Serialize;

/// The longest run the page takes, in steps: a browser tab runs about as
/// fast as the CLI on one core, so this is half a minute of FXAFC-G or so;
/// longer runs belong to the CLI, which also streams the trace to a file.
pub const PAGE_MAX_STEPS: u64 = 20_000_000;

/// The most trace rows the page keeps (it holds the whole trace in memory).
pub const PAGE_MAX_TRACE_ROWS: u64 = 1_000_000;

/// What failed, for the page to show where.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ErrorKind {
    /// The scenario text: located at line and column.
    Scenario,
    /// A change (`--set`, a slider, the horizon or the step).
    Change,
    /// The controller cannot be built or run with this scenario.
    Controller,
}

/// A problem reported to the page: the CLI's one-line message, and where
/// it is when it is in the scenario text.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PageError {
    /// What failed.
    pub kind: ErrorKind,
    /// The message as the CLI prints it, e.g.
    /// ``scenario.toml:12:7: `robot.mass`: must be > 0``.
    pub message: String,
    /// The file the problem is in (the scenario, or a file it extends).
    pub file: String,
    /// 1-based line, 0 if the problem has no position.
    pub line: usize,
    /// 1-based column, 0 if the problem has no position.
    pub column: usize,
    /// The key path at fault, if any.
    pub key: String,
}

impl PageError {
    fn of_scenario(e: ScenarioError) -> Self {
        PageError {
            kind: ErrorKind::Scenario,
            message: e.to_string(),
            file: e.file,
            line: e.line,
            column: e.column,
            key: e.key,
        }
    }

    fn unlocated(kind: ErrorKind, key: &str, message: String) -> Self {
        PageError {
            kind,
            message,
            file: String::new(),
            line: 0,
            column: 0,
            key: key.to_string(),
        }
    }
}

/// A change by key path, as `--set KEY=VALUE` gives it: the key and the
/// value's text (parsed as TOML, a bare word as a string).
pub type Change = (String, String);

/// Reads the scenario `text` (named `file`, which the files it extends are
/// relative to; `files` are the files it may read, by path) and applies the
/// `changes` in order, as the CLI's `--set` does.
pub fn load(
    files: &[(String, String)],
    file: &str,
    text: &str,
    changes: &[Change],
) -> Result<Scenario, PageError> {
    let mut overrides = Vec::with_capacity(changes.len());
    for (key, value) in changes {
        let value = parse_value(value.trim()).map_err(|e| {
            PageError::unlocated(ErrorKind::Change, key, format!("--set {key}={value}: {e}"))
        })?;
        overrides.push((key.clone(), value));
    }
    // The changes apply before any check, as the CLI's do; a value a
    // change set is the change's error, not the text's.
    with_files_in_memory(files, || {
        Scenario::from_toml_with_overrides(text, file, &overrides, "--set")
    })
    .map_err(|e| {
        if e.from_changes {
            PageError::unlocated(ErrorKind::Change, &e.key, e.to_string())
        } else {
            PageError::of_scenario(e)
        }
    })
}

/// What the page knows of a scenario before it runs it.
#[derive(Serialize)]
pub struct Description<'a> {
    /// The whole scenario, every value written out, as its TOML tables.
    pub scenario: &'a Scenario,
    /// The controllers it configures, in the registry's order.
    pub controllers: Vec<ControllerId>,
    /// Every controller a scenario can name, in the registry's order (the
    /// order of the project's colours).
    pub registry: &'static [&'static str],
    /// The steps a run takes.
    pub steps: u64,
}

/// The [`Description`] of a scenario.
pub fn describe(scenario: &Scenario) -> Description<'_> {
    Description {
        scenario,
        controllers: scenario.controller_ids(),
        registry: &ControllerId::NAMES,
        steps: RunSettings::from_scenario(scenario).steps(),
    }
}

/// A run's results, as the CLI's `mecanum run` writes them (JavaScript
/// reads the fields as properties).
#[wasm_bindgen::prelude::wasm_bindgen(getter_with_clone)]
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// `metrics.json`, byte for byte the CLI's but for the wall time.
    pub metrics_json: String,
    /// The trace CSV, byte for byte the CLI's `<scenario>-<controller>.csv`.
    pub trace_csv: String,
    /// The scenario as run, complete, as TOML (`mecanum run` takes it).
    pub scenario_toml: String,
    /// Why the run stopped early, if it did (the trace and metrics are
    /// then up to that time, as the CLI's `.partial.csv`).
    pub stopped: Option<String>,
}

/// Trace rows as CSV text, with progress reported every hundredth of the run.
struct CsvSink<'a> {
    csv: String,
    columns: TraceColumns,
    t_end: f64,
    next_report: f64,
    progress: &'a mut dyn FnMut(f64),
}

impl TraceSink for CsvSink<'_> {
    fn push(&mut self, sample: &TraceSample) -> std::io::Result<()> {
        push_sample(&mut self.csv, sample, self.columns);
        let share = sample.t / self.t_end;
        if share >= self.next_report {
            (self.progress)(share);
            self.next_report = share + 0.01;
        }
        Ok(())
    }
}

/// Runs `controller` (a name of [`ControllerId::NAMES`]) on `scenario`,
/// calling `progress` with the share of the horizon done.
pub fn run(
    scenario: &Scenario,
    controller: &str,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, PageError> {
    let id: ControllerId = controller.parse().map_err(|e| {
        PageError::unlocated(ErrorKind::Controller, "", format!("{controller}: {e}"))
    })?;
    scenario.build_controller(id).map_err(|(key, message)| {
        PageError::unlocated(ErrorKind::Controller, &key, format!("`{key}`: {message}"))
    })?;
    let settings = RunSettings::from_scenario(scenario);
    check_step_count(settings.t_end, settings.dt, PAGE_MAX_STEPS).map_err(|m| {
        PageError::unlocated(
            ErrorKind::Change,
            "simulation.dt",
            format!("{m}; the page runs at most {PAGE_MAX_STEPS:.0e} steps, the CLI more"),
        )
    })?;
    if settings.trace_rows() > PAGE_MAX_TRACE_ROWS {
        return Err(PageError::unlocated(
            ErrorKind::Change,
            "simulation.record_interval",
            format!(
                "the run records {} trace rows; the page keeps at most {PAGE_MAX_TRACE_ROWS}: raise simulation.record_interval",
                settings.trace_rows()
            ),
        ));
    }
    let columns = scenario.trace_columns(id);
    let mut csv = String::with_capacity(settings.trace_rows() as usize * 400 + 400);
    csv.push_str(&header(columns));
    let mut sink = CsvSink {
        csv,
        columns,
        t_end: settings.t_end,
        next_report: 0.0,
        progress,
    };
    let (response, stopped) = match run_scenario_into(scenario, id, &settings, &mut sink) {
        Ok(r) => (r, None),
        Err(f) => (f.partial, Some(f.error.to_string())),
    };
    (sink.progress)(1.0);
    let record = RunRecord::of(&response);
    let metrics = serde_json::to_string_pretty(&metrics_json(std::slice::from_ref(&record)))
        .expect("metrics serialise");
    let scenario_toml = toml::to_string(scenario).map_err(|e| {
        PageError::unlocated(
            ErrorKind::Scenario,
            "",
            format!("the scenario cannot be written as TOML: {e}"),
        )
    })?;
    Ok(RunOutput {
        metrics_json: metrics,
        trace_csv: sink.csv,
        scenario_toml,
        stopped,
    })
}
