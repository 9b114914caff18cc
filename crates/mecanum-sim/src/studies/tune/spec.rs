//! The tuning file: which sweep's samples to tune on, which controller, the
//! parameters with their bounds, the objective and the budget.
//!
//! ```toml
//! sweep = "sweep-tuning.toml"      # relative to this file: base scenario and draws
//! controller = "stsmc"
//! samples = 24                     # the sweep's samples 0..24 (default: all)
//! seed = 1                         # the optimiser's seed
//! population = 8                   # candidates per generation (default 4 + 3 ln n)
//! initial_step = 0.25              # CMA-ES's first step, in units of each range
//! max_evaluations = 200            # candidates, the start included
//! max_wall_seconds = 1800.0        # optional: stop earlier, keeping the best so far
//!
//! [[parameter]]
//! key = "controllers.stsmc.gains.k1"   # a number, or an array of numbers set as one
//! low = 0.5
//! high = 20.0
//! scale = "log"                        # linear | log
//!
//! [objective]
//! failure_penalty = 100.0              # per share of samples not `ok`
//! [[objective.minimize]]
//! metric = "chattering_tv_rate"        # a metric column's name
//! statistic = "p50"                    # mean | p50 | p95 | max over the `ok` samples
//! unit = 1000.0                        # the term is statistic / unit * weight
//! [[objective.constraint]]
//! metric = "ss_sat_fraction"
//! statistic = "p95"
//! max = 0.05
//! ```
//!
//! Every candidate runs on the same samples of the sweep (common random
//! numbers): sample `i`'s draws depend only on the sweep's seed and `i`, so
//! two candidates differ only by their gains.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::simulation::controllers::ControllerId;
use crate::simulation::metric_columns::{METRIC_NAMES, MetricId};
use crate::simulation::scenario::key_path::{KeyPath, Segment, set_number_in_each, value_at};
use crate::simulation::scenario::{ScenarioError, read_input_file};
use crate::studies::sweep::spec::{Fnv, Source, Sweep, build_scenario, replaced_by_draw};

/// The tuning file as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TuningFile {
    /// The sweep file whose base scenario and samples the candidates run on,
    /// relative to the tuning file.
    pub sweep: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The controller tuned.
    pub controller: String,
    /// Samples `0..samples` of the sweep (default: all of them).
    pub samples: Option<u64>,
    /// The optimiser's seed.
    pub seed: u64,
    /// Candidates per generation (CMA-ES's lambda; default `4 + floor(3 ln n)`).
    pub population: Option<usize>,
    /// The first step of the search, in units of each parameter's range.
    #[serde(default = "default_initial_step")]
    pub initial_step: f64,
    /// Candidates evaluated at most, the start included.
    pub max_evaluations: u64,
    /// Seconds of evaluation after which no new generation starts.
    pub max_wall_seconds: Option<f64>,
    /// The tuned parameters (`[[parameter]]`).
    #[serde(rename = "parameter")]
    pub parameters: Vec<TunedSpec>,
    /// What is minimised.
    pub objective: ObjectiveSpec,
}

fn default_initial_step() -> f64 {
    0.25
}

/// One `[[parameter]]` as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TunedSpec {
    /// Dotted key path into the scenario, as a sweep's.
    pub key: String,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
    /// How the search moves between the bounds.
    #[serde(default)]
    pub scale: Scale,
    /// Where the search starts (default: the base scenario's value).
    pub start: Option<f64>,
}

/// How a parameter's range is searched.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// Evenly in the value.
    #[default]
    Linear,
    /// Evenly in the value's logarithm (gains over decades; `low > 0`).
    Log,
}

/// `[objective]` as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// Added per share of samples whose status is not `ok`, and per unit of
    /// a constraint's relative excess.
    #[serde(default = "default_failure_penalty")]
    pub failure_penalty: f64,
    /// Weighted figures to minimise.
    #[serde(default)]
    pub minimize: Vec<TermSpec>,
    /// Bounds a candidate must meet to be called feasible.
    #[serde(default, rename = "constraint")]
    pub constraints: Vec<ConstraintSpec>,
}

fn default_failure_penalty() -> f64 {
    100.0
}

/// One `[[objective.minimize]]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// A metric column's name (`chattering_tv_rate`).
    pub metric: String,
    /// Which statistic over the `ok` samples.
    pub statistic: Statistic,
    /// The figure is divided by it (so terms of different units add).
    #[serde(default = "one")]
    pub unit: f64,
    /// The term's weight.
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// One `[[objective.constraint]]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// A metric column's name.
    pub metric: String,
    /// Which statistic over the `ok` samples.
    pub statistic: Statistic,
    /// Its largest allowed value.
    pub max: f64,
}

/// A statistic of a figure over a candidate's `ok` samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Statistic {
    /// The mean.
    Mean,
    /// The median.
    P50,
    /// The 95th percentile.
    P95,
    /// The largest value.
    Max,
}

impl Statistic {
    /// `mean`, `p50`, `p95`, `max`.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Mean => "mean",
            Statistic::P50 => "p50",
            Statistic::P95 => "p95",
            Statistic::Max => "max",
        }
    }
}

/// A checked tuned parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct TunedParameter {
    /// The key as written.
    pub key: String,
    /// The parsed path.
    pub path: KeyPath,
    /// Lower bound.
    pub low: f64,
    /// Upper bound (`> low`).
    pub high: f64,
    /// Linear or logarithmic.
    pub scale: Scale,
    /// Where the search starts.
    pub start: f64,
}

impl TunedParameter {
    /// The value at `u` in `[0, 1]` of the range (clamped).
    pub fn value(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self.scale {
            Scale::Linear => self.low + (self.high - self.low) * u,
            Scale::Log => (self.low.ln() + (self.high.ln() - self.low.ln()) * u).exp(),
        }
    }

    /// Where `value` lies in the range, `0..=1`.
    pub fn unit(&self, value: f64) -> f64 {
        match self.scale {
            Scale::Linear => (value - self.low) / (self.high - self.low),
            Scale::Log => (value.ln() - self.low.ln()) / (self.high.ln() - self.low.ln()),
        }
    }
}

/// A checked objective term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Term {
    /// The figure.
    pub metric: MetricId,
    /// Its statistic.
    pub statistic: Statistic,
    /// Divided by.
    pub unit: f64,
    /// Weight.
    pub weight: f64,
}

/// A checked constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    /// The figure.
    pub metric: MetricId,
    /// Its statistic.
    pub statistic: Statistic,
    /// Largest allowed value.
    pub max: f64,
}

/// The checked objective.
#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    /// Per share of samples not `ok`.
    pub failure_penalty: f64,
    /// Terms minimised.
    pub terms: Vec<Term>,
    /// Constraints.
    pub constraints: Vec<Constraint>,
}

/// A loaded, checked tuning file.
#[derive(Clone, Debug)]
pub struct Tuning {
    /// The tuning file.
    pub file: PathBuf,
    /// Its free-text description.
    pub description: String,
    /// The sweep whose base scenario and samples the candidates run on.
    pub sweep: Sweep,
    /// The controller tuned.
    pub controller: ControllerId,
    /// Samples `0..samples` of the sweep.
    pub samples: u64,
    /// The optimiser's seed.
    pub seed: u64,
    /// Candidates per generation (None: CMA-ES's default).
    pub population: Option<usize>,
    /// First step, in units of the ranges.
    pub initial_step: f64,
    /// Candidates at most.
    pub max_evaluations: u64,
    /// Wall-time bound, s.
    pub max_wall_seconds: Option<f64>,
    /// The tuned parameters, in the file's order.
    pub parameters: Vec<TunedParameter>,
    /// What is minimised.
    pub objective: Objective,
    /// FNV-1a of the tuning file (its budget left out) and the sweep's
    /// fingerprint: a resumed tuning must have the same.
    pub fingerprint: String,
}

impl Tuning {
    /// Reads and checks a tuning file, its sweep and the sweep's base scenario;
    /// `overrides` (`tune --set`) change the base scenario as `sweep --set` does.
    pub fn load(path: &Path, overrides: &[(String, toml::Value)]) -> Result<Tuning, ScenarioError> {
        Tuning::load_on(path, None, overrides)
    }

    /// [`Tuning::load`] with the sweep's base scenario replaced by
    /// `scenario` when given ([`Sweep::load_on`]): the tuning file's search
    /// on a model of one's own, `identify`'s say (`tune --scenario`).
    pub fn load_on(
        path: &Path,
        scenario: Option<&Path>,
        overrides: &[(String, toml::Value)],
    ) -> Result<Tuning, ScenarioError> {
        let file = path.display().to_string();
        let text = read_input_file(path)?;
        let src = Source {
            file: file.clone(),
            text: &text,
        };
        let spec: TuningFile = src.parse()?;
        let sweep_file = path.parent().unwrap_or(Path::new(".")).join(&spec.sweep);
        let sweep = Sweep::load_on(&sweep_file, scenario)
            .map_err(|e| src.locate("sweep", format!("the sweep {}: {e}", sweep_file.display())))?
            .with_overrides(overrides)
            .map_err(|e| src.locate("sweep", format!("with --set/--t-end/--dt: {e}")))?;
        let controller: ControllerId = spec
            .controller
            .parse()
            .map_err(|e| src.locate("controller", format!("{e}")))?;
        let base = build_scenario(&sweep.base).map_err(|m| src.locate("sweep", m))?;
        if let Err((key, message)) = base.build_controller(controller) {
            return Err(src.locate(
                "controller",
                format!("the sweep's base scenario cannot run {controller}: `{key}`: {message}"),
            ));
        }
        let samples = spec.samples.unwrap_or(sweep.samples);
        if samples == 0 || samples > sweep.samples {
            return Err(src.locate(
                "samples",
                format!(
                    "must be between 1 and the sweep's {} samples, got {samples}",
                    sweep.samples
                ),
            ));
        }
        if spec.max_evaluations == 0 {
            return Err(src.locate("max_evaluations", "must be at least 1".into()));
        }
        if !(spec.initial_step > 0.0 && spec.initial_step <= 1.0) {
            return Err(src.locate(
                "initial_step",
                format!(
                    "must be in (0, 1] (a share of each parameter's range), got {}",
                    spec.initial_step
                ),
            ));
        }
        if let Err(message) = check_population(spec.population, spec.max_evaluations) {
            return Err(src.locate("population", message));
        }
        if let Some(w) = spec
            .max_wall_seconds
            .filter(|w| !(*w > 0.0 && w.is_finite()))
        {
            return Err(src.locate(
                "max_wall_seconds",
                format!("must be a positive number of seconds, got {w}"),
            ));
        }
        let parameters = check_parameters(&spec, &sweep, &src)?;
        let objective = check_objective(&spec.objective, &src)?;
        // The budget is left out: a search resumed with a larger one goes on.
        let searched = TuningFile {
            max_evaluations: 0,
            max_wall_seconds: None,
            ..spec.clone()
        };
        let mut fingerprint = Fnv::default();
        fingerprint.write(
            serde_json::to_string(&searched)
                .expect("a tuning file serialises")
                .as_bytes(),
        );
        fingerprint.write(&[0]);
        fingerprint.write(sweep.fingerprint.as_bytes());
        Ok(Tuning {
            file: path.to_path_buf(),
            description: spec.description,
            sweep,
            controller,
            samples,
            seed: spec.seed,
            population: spec.population,
            initial_step: spec.initial_step,
            max_evaluations: spec.max_evaluations,
            max_wall_seconds: spec.max_wall_seconds,
            parameters,
            objective,
            fingerprint: format!("{:016x}", fingerprint.0),
        })
    }

    /// The sweep's base scenario with a candidate's values set, as a table.
    pub fn candidate_table(&self, values: &[f64]) -> Result<toml::Table, String> {
        let mut table = self.sweep.base.clone();
        for (p, v) in self.parameters.iter().zip(values) {
            set_number_in_each(&p.path, &mut table, *v).map_err(|m| format!("`{}`: {m}", p.key))?;
        }
        Ok(table)
    }

    /// The parameters' keys, in order.
    pub fn keys(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.key.clone()).collect()
    }
}

/// The tuned parameters, each checked against the sweep's base scenario.
fn check_parameters(
    spec: &TuningFile,
    sweep: &Sweep,
    src: &Source<'_>,
) -> Result<Vec<TunedParameter>, ScenarioError> {
    if spec.parameters.is_empty() {
        return Err(src.locate(
            "parameter",
            "name at least one [[parameter]] to tune".into(),
        ));
    }
    let mut parameters: Vec<TunedParameter> = Vec::new();
    for (i, p) in spec.parameters.iter().enumerate() {
        let at = |field: &str| format!("parameter[{i}].{field}");
        let path = KeyPath::parse(&p.key).map_err(|m| src.locate(&at("key"), m))?;
        if let Some(q) = parameters.iter().find(|q| q.path.overlaps(&path)) {
            return Err(src.locate(
                &at("key"),
                if q.key == p.key {
                    format!("{:?} is tuned twice", p.key)
                } else {
                    format!(
                        "{:?} overlaps {:?}, tuned before it: both would set the same value; keep one",
                        p.key, q.key
                    )
                },
            ));
        }
        if let [Segment::Key(table), Segment::Key(other), ..] = path.0.as_slice() {
            if table == "controllers" && *other != spec.controller {
                return Err(src.locate(
                &at("key"),
                format!(
                    "{:?} is a parameter of {other}, but this file tunes {}: it would change nothing the candidates run",
                    p.key, spec.controller
                ),
                ));
            }
        }
        if let Some(s) = sweep
            .parameters
            .iter()
            .find(|s| replaced_by_draw(&p.key, &s.key))
        {
            return Err(src.locate(
                &at("key"),
                format!(
                    "{:?} is drawn by the sweep ({:?}): a tuned value would be replaced by every draw",
                    p.key, s.key
                ),
            ));
        }
        if !(p.low.is_finite() && p.high.is_finite() && p.low < p.high) {
            return Err(src.locate(
                &at("high"),
                format!(
                    "needs finite bounds with low < high, got [{}, {}]",
                    p.low, p.high
                ),
            ));
        }
        if p.scale == Scale::Log && p.low <= 0.0 {
            return Err(src.locate(
                &at("low"),
                format!("a log scale needs low > 0, got {}", p.low),
            ));
        }
        let start = match (p.start, start_in_base(&path, &p.key, &sweep.base, p.start)) {
            (_, Err(m)) => return Err(src.locate(&at("key"), m)),
            (Some(s), _) => s,
            (None, Ok(Some(s))) => s,
            (None, Ok(None)) => {
                return Err(src.locate(
                    &at("key"),
                    if is_integer_parameter(&path, &sweep.base, 0.5 * (p.low + p.high)) {
                        integer_refusal(&p.key)
                    } else {
                        format!(
                            "the base scenario does not set `{}` (its default applies there); give `start`",
                            p.key
                        )
                    },
                ));
            }
        };
        if !(p.low..=p.high).contains(&start) {
            return Err(src.locate(
                &at(if p.start.is_some() { "start" } else { "low" }),
                format!(
                    "the start {start} (the base scenario's value unless `start` is given) is outside [{}, {}]",
                    p.low, p.high
                ),
            ));
        }
        // A misspelt key or a value of the wrong kind is refused here; a
        // candidate that makes an invalid scenario scores as failed.
        let mut table = sweep.base.clone();
        set_number_in_each(&path, &mut table, start).map_err(|m| src.locate(&at("key"), m))?;
        if let Err(m) = build_scenario(&table) {
            return Err(src.locate(
                &at("key"),
                if is_integer_parameter(&path, &sweep.base, start) {
                    integer_refusal(&p.key)
                } else {
                    format!("the scenario with {} = {start} is invalid: {m}", p.key)
                },
            ));
        }
        parameters.push(TunedParameter {
            key: p.key.clone(),
            path,
            low: p.low,
            high: p.high,
            scale: p.scale,
            start,
        });
    }
    Ok(parameters)
}

/// The largest `objective.failure_penalty`: a score is at most a few times
/// it, so it stays finite and journals as a number.
pub const MAX_FAILURE_PENALTY: f64 = 1e100;

/// The largest `population`: CMA-ES holds a generation's candidates and
/// their samples' rows in memory.
pub const MAX_POPULATION: usize = 10_000;

/// Refuses a population under 2, over [`MAX_POPULATION`], or larger than
/// the evaluation budget (not one generation would finish).
pub fn check_population(population: Option<usize>, max_evaluations: u64) -> Result<(), String> {
    match population {
        Some(p) if p < 2 => Err(format!("population must be at least 2, got {p}")),
        Some(p) if p > MAX_POPULATION => Err(format!(
            "population must be at most {MAX_POPULATION} candidates per generation, got {p}"
        )),
        Some(p) if p as u64 > max_evaluations => Err(format!(
            "population = {p} is larger than the budget max_evaluations = {max_evaluations}: not one generation would finish; lower population or raise max_evaluations"
        )),
        _ => Ok(()),
    }
}

/// Whether the scenario's schema holds an integer at `path`: a float
/// there does not build, the same value as an integer does.
fn is_integer_parameter(path: &KeyPath, base: &toml::Table, value: f64) -> bool {
    let with = |v: toml::Value| {
        let mut table = base.clone();
        path.set(&mut table, v).is_ok() && build_scenario(&table).is_ok()
    };
    let integer = value.round().clamp(0.0, i32::MAX as f64) as i64;
    !with(toml::Value::Float(value + 0.5)) && with(toml::Value::Integer(integer))
}

/// Why an integer parameter is refused.
fn integer_refusal(key: &str) -> String {
    format!(
        "`{key}` is an integer parameter: integer parameters cannot be tuned (the search moves over real numbers); sweep it, or fix it with --set"
    )
}

/// The start the base scenario gives a tuned key: its number, or the one
/// value of an array whose entries are all equal; `None` where the scenario
/// does not set it. An integer is refused, and so is an array whose entries
/// differ unless a `given` start sets them all alike.
fn start_in_base(
    path: &KeyPath,
    key: &str,
    base: &toml::Table,
    given: Option<f64>,
) -> Result<Option<f64>, String> {
    use toml::Value;
    match value_at(path, base)?.as_ref() {
        None => Ok(None),
        Some(Value::Float(f)) => Ok(Some(*f)),
        Some(Value::Integer(_)) => Err(integer_refusal(key)),
        Some(Value::Array(entries))
            if !entries.is_empty()
                && entries
                    .iter()
                    .all(|e| matches!(e, Value::Float(_) | Value::Integer(_))) =>
        {
            if entries.iter().any(Value::is_integer) {
                return Err(integer_refusal(key));
            }
            let values: Vec<f64> = entries.iter().filter_map(Value::as_float).collect();
            if given.is_none() && values.iter().any(|v| *v != values[0]) {
                return Err(format!(
                    "`{key}` holds {values:?}, whose entries differ: tuned as one value, every entry would be set alike; tune `{key}[0]`, `{key}[1]`, ... each, or give `start` to set them all"
                ));
            }
            Ok(Some(values[0]))
        }
        Some(other) => Err(format!(
            "`{key}` holds a {}, not a number or an array of numbers",
            other.type_str()
        )),
    }
}

/// A metric column by its name, or an error that lists the names.
fn metric(name: &str, key: &str, src: &Source<'_>) -> Result<MetricId, ScenarioError> {
    MetricId::from_name(name).ok_or_else(|| {
        src.locate(
            key,
            format!(
                "unknown metric {name:?}; the metrics are {}",
                METRIC_NAMES.join(", ")
            ),
        )
    })
}

fn check_objective(spec: &ObjectiveSpec, src: &Source<'_>) -> Result<Objective, ScenarioError> {
    if !(spec.failure_penalty > 0.0 && spec.failure_penalty <= MAX_FAILURE_PENALTY) {
        return Err(src.locate(
            "objective.failure_penalty",
            format!(
                "must be a positive number up to {MAX_FAILURE_PENALTY:e} (every term is capped at it, so scores stay finite), got {:e}",
                spec.failure_penalty
            ),
        ));
    }
    if spec.minimize.is_empty() {
        return Err(src.locate(
            "objective",
            "name at least one [[objective.minimize]] figure".into(),
        ));
    }
    let mut terms = Vec::new();
    for (i, t) in spec.minimize.iter().enumerate() {
        let at = |field: &str| format!("objective.minimize[{i}].{field}");
        let id = metric(&t.metric, &at("metric"), src)?;
        if !(t.unit > 0.0 && t.unit.is_finite()) {
            return Err(src.locate(&at("unit"), format!("must be positive, got {}", t.unit)));
        }
        if !(t.weight >= 0.0 && t.weight.is_finite()) {
            return Err(src.locate(
                &at("weight"),
                format!("must be zero or positive, got {}", t.weight),
            ));
        }
        terms.push(Term {
            metric: id,
            statistic: t.statistic,
            unit: t.unit,
            weight: t.weight,
        });
    }
    let mut constraints = Vec::new();
    for (i, c) in spec.constraints.iter().enumerate() {
        let at = |field: &str| format!("objective.constraint[{i}].{field}");
        let id = metric(&c.metric, &at("metric"), src)?;
        if !(c.max > 0.0 && c.max.is_finite()) {
            return Err(src.locate(&at("max"), format!("must be positive, got {}", c.max)));
        }
        constraints.push(Constraint {
            metric: id,
            statistic: c.statistic,
            max: c.max,
        });
    }
    Ok(Objective {
        failure_penalty: spec.failure_penalty,
        terms,
        constraints,
    })
}
