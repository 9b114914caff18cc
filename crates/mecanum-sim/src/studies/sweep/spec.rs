//! The sweep file: which scenario, which controllers, how many samples, and
//! the distributions of the swept parameters.
//!
//! ```toml
//! scenario = "paper-disturbed-1khz.toml"   # relative to the sweep file
//! controllers = ["fxafc-g", "fxafc", "stsmc"]
//! samples = 200
//! seed = 2026
//!
//! [overrides]                               # fixed changes to every sample
//! "simulation.t_end" = 30.0
//!
//! [[parameter]]
//! key = "mismatch.mass"                     # any numeric scenario value
//! distribution = "uniform"                  # uniform | normal | log-uniform
//! low = 0.8
//! high = 1.2
//! ```
//!
//! A key is a dotted path into the scenario file with `[i]` for array entries
//! (`friction.base[2]`, `disturbance.sinusoids[0].amplitude`); tables absent
//! from the scenario are created (`mismatch.mass`). Every parameter is checked
//! when the sweep is loaded by building the scenario at the centre of its
//! distribution, so a misspelt key is reported before any run.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::simulation::controllers::ControllerId;
use crate::simulation::scenario::key_path::{KeyPath, set_number};
use crate::simulation::scenario::{
    Scenario, ScenarioError, key_span, key_span_in, read_input_file, with_suggestion,
};

/// The largest number of samples a sweep may ask for: results are held in
/// memory (about 1 KB per run) before the final files are written.
pub const MAX_SAMPLES: u64 = 1_000_000;

/// Refuses a number of samples outside `1..=MAX_SAMPLES`: the file's
/// `samples` and `mecanum sweep --samples` alike.
pub fn check_samples(samples: u64) -> Result<(), String> {
    if (1..=MAX_SAMPLES).contains(&samples) {
        Ok(())
    } else {
        Err(format!(
            "must be between 1 and {MAX_SAMPLES} (results are held in memory, about 1 KB per run), got {samples}"
        ))
    }
}

/// The sweep file as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scenario, relative to the sweep file.
    pub scenario: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Controllers run on every sample.
    pub controllers: Vec<String>,
    /// Number of samples.
    pub samples: u64,
    /// Sweep seed: sample `i` draws from stream `i` of ChaCha8 seeded with it.
    pub seed: u64,
    /// Fixed changes applied to every sample before the draws.
    #[serde(default)]
    pub overrides: toml::Table,
    /// The swept parameters (`[[parameter]]`).
    #[serde(default, rename = "parameter")]
    pub parameters: Vec<ParameterSpec>,
}

/// One `[[parameter]]` as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Dotted key path into the scenario.
    pub key: String,
    /// `uniform`, `normal` or `log-uniform`.
    pub distribution: DistributionKind,
    /// Lower bound (uniform, log-uniform).
    pub low: Option<f64>,
    /// Upper bound (uniform, log-uniform).
    pub high: Option<f64>,
    /// Mean (normal).
    pub mean: Option<f64>,
    /// Standard deviation (normal).
    pub std: Option<f64>,
}

/// The distribution families.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistributionKind {
    /// `U(low, high)`.
    Uniform,
    /// `N(mean, std^2)`.
    Normal,
    /// `exp(U(ln low, ln high))`.
    LogUniform,
}

/// A checked distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution {
    /// `U(low, high)`, `low <= high`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// `N(mean, std^2)`, `std >= 0`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
    },
    /// `exp(U(ln low, ln high))`, `0 < low <= high`.
    LogUniform {
        /// Lower bound (> 0).
        low: f64,
        /// Upper bound.
        high: f64,
    },
}

impl Distribution {
    /// The value at `u` in `[0, 1)` (uniform families) or at the standard normal `z`.
    pub fn value(&self, u: f64, z: f64) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::Normal { mean, std } => mean + std * z,
            Distribution::LogUniform { low, high } => (low.ln() + (high.ln() - low.ln()) * u).exp(),
        }
    }

    /// The centre: mid-range, mean or geometric mean.
    pub fn centre(&self) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => 0.5 * (low + high),
            Distribution::Normal { mean, .. } => mean,
            Distribution::LogUniform { low, high } => (low * high).sqrt(),
        }
    }
}

/// A checked swept parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// The key as written.
    pub key: String,
    /// The parsed path.
    pub path: KeyPath,
    /// Its distribution.
    pub distribution: Distribution,
}

/// A loaded, checked sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file.
    pub file: PathBuf,
    /// The base scenario file.
    pub scenario_file: PathBuf,
    /// The base scenario as a TOML table (overrides applied).
    pub base: toml::Table,
    /// Controllers, in the file's order.
    pub controllers: Vec<ControllerId>,
    /// Number of samples.
    pub samples: u64,
    /// Sweep seed.
    pub seed: u64,
    /// The swept parameters, in the file's order.
    pub parameters: Vec<Parameter>,
    /// FNV-1a hash of the sweep and scenario texts: shards and resumed runs
    /// must have the same.
    pub fingerprint: String,
    /// The files the base scenario reads besides itself (its pose table),
    /// each with the fingerprint of its bytes; they are in [`Sweep::fingerprint`] too.
    pub inputs: Vec<InputFile>,
    /// A sample whose run would take more steps is recorded as invalid
    /// (default [`crate::simulation::runner::settings::MAX_STEPS`]).
    pub max_steps: u64,
}

/// The sweep file's text, for locating its problems.
pub(crate) struct Source<'a> {
    pub(crate) file: String,
    pub(crate) text: &'a str,
}

impl Source<'_> {
    /// The file's text as `T`; a problem is located at its key, with a
    /// did-you-mean for a misspelt one.
    pub(crate) fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        let (file, text) = (&self.file, self.text);
        let deserializer = toml::Deserializer::parse(text)
            .map_err(|e| ScenarioError::at(file, text, "", e.message().to_string(), e.span()))?;
        serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let key = e.path().to_string();
            let inner = e.into_inner();
            let span = inner.span().or_else(|| key_span(text, &key));
            let key = if key == "." { String::new() } else { key };
            ScenarioError::at(file, text, &key, with_suggestion(inner.message()), span)
        })
    }

    /// A problem at a dotted key of the sweep file.
    pub(crate) fn locate(&self, key: &str, message: String) -> ScenarioError {
        let span = key_span(self.text, key);
        ScenarioError::at(&self.file, self.text, key, message, span)
    }

    /// A problem at the quoted key inside `[overrides]`, e.g. `"simulation.t_end"`.
    fn locate_override(&self, key: &str, message: String) -> ScenarioError {
        let span = key_span_in(self.text, &[("overrides", None), (key, None)]);
        ScenarioError::at(
            &self.file,
            self.text,
            &format!("overrides.{key:?}"),
            message,
            span,
        )
    }
}

impl Sweep {
    /// Reads and checks a sweep file and its base scenario.
    pub fn load(path: &Path) -> Result<Sweep, ScenarioError> {
        Sweep::load_on(path, None)
    }

    /// [`Sweep::load`] with the base scenario `scenario` (a path as given,
    /// relative to the current directory) in place of the file's
    /// `scenario`, when given: the same overrides and draws on a scenario
    /// of one's own (`sweep --scenario`, `tune --scenario`: a model
    /// `identify` wrote, say). It joins the fingerprint as the file's own
    /// base does.
    pub fn load_on(path: &Path, scenario: Option<&Path>) -> Result<Sweep, ScenarioError> {
        let file = path.display().to_string();
        let text = read_input_file(path)?;
        let src = Source {
            file: file.clone(),
            text: &text,
        };
        let spec: SweepFile = src.parse()?;
        let controllers = check_controllers(&spec, &src)?;
        check_samples(spec.samples).map_err(|message| src.locate("samples", message))?;
        let scenario_file = match scenario {
            Some(file) => file.to_path_buf(),
            None => path.parent().unwrap_or(Path::new(".")).join(&spec.scenario),
        };
        let scenario_text = read_base(&scenario_file, scenario.is_some(), &controllers, &src)?;
        let chain = crate::simulation::scenario::extends::read_chain(
            &scenario_file.display().to_string(),
            &scenario_text,
        )?;
        let mut base = crate::simulation::scenario::extends::merged(&chain);
        apply_overrides(&spec, &mut base, &src)?;
        let parameters = check_parameters(&spec, &base, &src)?;
        let mut fingerprint = Fnv::default();
        fingerprint.write(text.as_bytes());
        fingerprint.write(&[0]);
        // The base scenario and every file it extends.
        for layer in &chain {
            fingerprint.write(layer.text.as_bytes());
        }
        let inputs = fingerprint_inputs(&base, &mut fingerprint);
        Ok(Sweep {
            file: path.to_path_buf(),
            scenario_file,
            base,
            controllers,
            samples: spec.samples,
            seed: spec.seed,
            parameters,
            fingerprint: format!("{:016x}", fingerprint.0),
            inputs,
            max_steps: crate::simulation::runner::settings::MAX_STEPS,
        })
    }

    /// The sweep with more overrides of its base scenario (`sweep --set`,
    /// `--t-end`, `--dt`), applied after the file's own by the same rule
    /// ([`crate::simulation::scenario::horizon`]); a relative `reference.table.file` is
    /// relative to the current directory. They join the fingerprint, so
    /// shards run with other changes do not merge. A key that a parameter
    /// sweeps is refused (each draw would replace it).
    pub fn with_overrides(mut self, overrides: &[(String, toml::Value)]) -> Result<Sweep, String> {
        if overrides.is_empty() {
            return Ok(self);
        }
        let before = self.base.clone();
        let mut fingerprint = Fnv::default();
        fingerprint.write(self.fingerprint.as_bytes());
        for (key, value) in overrides {
            if let Some(p) = self
                .parameters
                .iter()
                .find(|p| replaced_by_draw(key, &p.key))
            {
                return Err(format!(
                    "`{key}` is swept ({:?}): each draw would replace the change; leave it out",
                    p.key
                ));
            }
            let path = KeyPath::parse(key).map_err(|m| format!("`{key}`: {m}"))?;
            let value = match value {
                toml::Value::String(file) if key == TABLE_FILE && Path::new(file).is_relative() => {
                    let dir = std::env::current_dir().map_err(|e| format!("`{key}`: {e}"))?;
                    toml::Value::String(dir.join(file).display().to_string())
                }
                other => other.clone(),
            };
            fingerprint.write(&[0]);
            fingerprint.write(format!("{key}={value}").as_bytes());
            path.set(&mut self.base, value)
                .map_err(|m| format!("`{key}`: {m}"))?;
        }
        let keys: Vec<&str> = overrides.iter().map(|(k, _)| k.as_str()).collect();
        crate::simulation::scenario::horizon::follow_horizon(&before, &mut self.base, &keys);
        build_scenario(&self.base)?;
        self.inputs = fingerprint_inputs(&self.base, &mut fingerprint);
        self.fingerprint = format!("{:016x}", fingerprint.0);
        Ok(self)
    }

    /// The swept keys, in order.
    pub fn keys(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.key.clone()).collect()
    }
}

/// A file a sweep's scenario reads, as the manifest records it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct InputFile {
    /// Its path, as the sweep resolved it.
    pub path: String,
    /// FNV-1a of its bytes.
    pub fingerprint: String,
}

/// The key of a pose table's file, the one path a scenario reads.
const TABLE_FILE: &str = "reference.table.file";

/// The bytes of every file the scenario `base` reads (its pose table, if
/// any), for the fingerprint: editing the table between shards gives
/// another sweep. `(path, bytes)`.
fn files_read(base: &toml::Table) -> Vec<(String, Vec<u8>)> {
    let file = base
        .get("reference")
        .and_then(|r| r.get("table"))
        .and_then(|t| t.get("file"))
        .and_then(toml::Value::as_str);
    file.into_iter()
        .map(|f| {
            let bytes = crate::simulation::input::read_limited(
                Path::new(f),
                crate::simulation::input::MAX_FILE_BYTES,
                "pose tables",
            )
            .map(String::into_bytes)
            .unwrap_or_default();
            (f.to_string(), bytes)
        })
        .collect()
}

/// The files the scenario `base` reads ([`files_read`]), each with the
/// fingerprint of its bytes; the bytes join `fingerprint` too.
fn fingerprint_inputs(base: &toml::Table, fingerprint: &mut Fnv) -> Vec<InputFile> {
    files_read(base)
        .into_iter()
        .map(|(file, bytes)| {
            fingerprint.write(&[0]);
            fingerprint.write(&bytes);
            let mut own = Fnv::default();
            own.write(&bytes);
            InputFile {
                path: file,
                fingerprint: format!("{:016x}", own.0),
            }
        })
        .collect()
}

/// The controllers, each named once.
fn check_controllers(
    spec: &SweepFile,
    src: &Source<'_>,
) -> Result<Vec<ControllerId>, ScenarioError> {
    if spec.controllers.is_empty() {
        return Err(src.locate(
            "controllers",
            format!("name at least one controller: {}", ControllerId::choices()),
        ));
    }
    let mut controllers = Vec::new();
    for (i, name) in spec.controllers.iter().enumerate() {
        let key = format!("controllers[{i}]");
        let kind: ControllerId = name.parse().map_err(|e| src.locate(&key, format!("{e}")))?;
        if controllers.contains(&kind) {
            return Err(src.locate(&key, format!("controller {name:?} is listed twice")));
        }
        controllers.push(kind);
    }
    Ok(controllers)
}

/// The base scenario's text, checked as a scenario on its own (its
/// errors point into its file) that can run every controller of the sweep.
/// `given`: the file came from `--scenario`, not from the sweep file's
/// `scenario` key, where a problem reading it is otherwise reported.
fn read_base(
    scenario_file: &Path,
    given: bool,
    controllers: &[ControllerId],
    src: &Source<'_>,
) -> Result<String, ScenarioError> {
    // Read with the same size limit as any input file.
    let scenario_text = read_input_file(scenario_file).map_err(|e| {
        if given {
            e
        } else {
            src.locate(
                "scenario",
                format!(
                    "the base scenario {}: {}",
                    scenario_file.display(),
                    e.message
                ),
            )
        }
    })?;
    let base_scenario = Scenario::from_toml(&scenario_text, &scenario_file.display().to_string())?;
    for id in controllers {
        if let Err((key, message)) = base_scenario.build_controller(*id) {
            return Err(src.locate(
                "controllers",
                format!("the base scenario cannot run {id}: `{key}`: {message}"),
            ));
        }
    }
    Ok(scenario_text)
}

/// Applies `[overrides]` to the base table; a problem, or an invalid
/// scenario, is reported at the override that caused it.
fn apply_overrides(
    spec: &SweepFile,
    base: &mut toml::Table,
    src: &Source<'_>,
) -> Result<(), ScenarioError> {
    let before = base.clone();
    for (key, value) in &spec.overrides {
        let path = KeyPath::parse(key)
            .map_err(|m| src.locate_override(key, format!("key {key:?}: {m}")))?;
        // A relative path is relative to the file that wrote it: this sweep file.
        let value = match value {
            toml::Value::String(file) if key == TABLE_FILE && Path::new(file).is_relative() => {
                let dir = Path::new(&src.file).parent().unwrap_or(Path::new(""));
                toml::Value::String(dir.join(file).display().to_string())
            }
            other => other.clone(),
        };
        path.set(base, value)
            .map_err(|m| src.locate_override(key, format!("key {key:?}: {m}")))?;
    }
    let keys: Vec<&str> = spec.overrides.keys().map(String::as_str).collect();
    crate::simulation::scenario::horizon::follow_horizon(&before, base, &keys);
    let Err((scenario_key, message)) = build_scenario_keyed(base) else {
        return Ok(());
    };
    let message =
        format!("the base scenario with these overrides is invalid: `{scenario_key}`: {message}");
    // At the override that set the offending value if one did: the
    // same key, or the only override under the offending key or above it.
    let exact = spec.overrides.keys().find(|k| **k == scenario_key);
    let mut related = spec
        .overrides
        .keys()
        .filter(|k| nested(&scenario_key, k) || nested(k, &scenario_key));
    let culprit = exact.or(match (related.next(), related.next()) {
        (Some(only), None) => Some(only),
        _ => None,
    });
    Err(match culprit {
        Some(key) => src.locate_override(key, message),
        None => src.locate("overrides", message),
    })
}

/// The swept parameters, each checked by building the scenario at the
/// centre of its distribution.
fn check_parameters(
    spec: &SweepFile,
    base: &toml::Table,
    src: &Source<'_>,
) -> Result<Vec<Parameter>, ScenarioError> {
    let mut parameters: Vec<Parameter> = Vec::new();
    for (i, p) in spec.parameters.iter().enumerate() {
        let at = |field: &str| format!("parameter[{i}].{field}");
        let path = KeyPath::parse(&p.key).map_err(|m| src.locate(&at("key"), m))?;
        if parameters.iter().any(|q| q.key == p.key) {
            return Err(src.locate(&at("key"), format!("{:?} is swept twice", p.key)));
        }
        if let Some(o) = spec.overrides.keys().find(|o| replaced_by_draw(o, &p.key)) {
            return Err(src.locate(
                &at("key"),
                format!(
                    "{:?} is swept, and [overrides] sets {o:?}: each draw would replace the override; keep one of the two",
                    p.key
                ),
            ));
        }
        let distribution = check_distribution(p).map_err(|(field, m)| src.locate(&at(field), m))?;
        let mut probe = base.clone();
        set_number(&path, &mut probe, distribution.centre())
            .map_err(|m| src.locate(&at("key"), m))?;
        build_scenario(&probe).map_err(|m| {
            src.locate(
                &at("key"),
                format!(
                    "the scenario with {} = {} is invalid: {m}",
                    p.key,
                    distribution.centre()
                ),
            )
        })?;
        parameters.push(Parameter {
            key: p.key.clone(),
            path,
            distribution,
        });
    }
    Ok(parameters)
}

/// True if key path `inner` lies inside `outer` (`robot.mass` in `robot`,
/// `friction.base[2]` in `friction.base`).
fn nested(outer: &str, inner: &str) -> bool {
    inner
        .strip_prefix(outer)
        .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
}

/// True if every draw of the swept key `swept` replaces the override at
/// `overridden` whole: the same key, or one inside it. (An override of a
/// whole array with one element swept is kept for the other elements.)
pub(crate) fn replaced_by_draw(overridden: &str, swept: &str) -> bool {
    overridden == swept || nested(swept, overridden)
}

/// Deserialises and validates a scenario table; the error names the key.
pub fn build_scenario(table: &toml::Table) -> Result<Scenario, String> {
    build_scenario_keyed(table).map_err(|(key, message)| format!("`{key}`: {message}"))
}

/// [`build_scenario`] with the failing scenario key apart from the message.
fn build_scenario_keyed(table: &toml::Table) -> Result<Scenario, (String, String)> {
    let mut scenario: Scenario =
        serde_path_to_error::deserialize(toml::Value::Table(table.clone())).map_err(|e| {
            let key = e.path().to_string();
            (key, with_suggestion(e.into_inner().message()))
        })?;
    // The table's path was made absolute when the sweep was loaded.
    scenario
        .reference
        .load_table(Path::new(""))
        .map_err(|e| ("reference.table.file".to_string(), e.to_string()))?;
    scenario.validate()?;
    Ok(scenario)
}

fn check_distribution(p: &ParameterSpec) -> Result<Distribution, (&'static str, String)> {
    let need = |field: &'static str, v: Option<f64>| -> Result<f64, (&'static str, String)> {
        match v {
            None => Err((
                field,
                format!("a {} distribution needs `{field}`", name(p.distribution)),
            )),
            Some(v) if !v.is_finite() => Err((field, format!("must be finite, got {v}"))),
            Some(v) => Ok(v),
        }
    };
    let refuse = |field: &'static str, v: Option<f64>| match v {
        Some(_) => Err((
            field,
            format!(
                "`{field}` is not a parameter of a {} distribution",
                name(p.distribution)
            ),
        )),
        None => Ok(()),
    };
    match p.distribution {
        DistributionKind::Uniform | DistributionKind::LogUniform => {
            refuse("mean", p.mean)?;
            refuse("std", p.std)?;
            let (low, high) = (need("low", p.low)?, need("high", p.high)?);
            if low > high {
                return Err(("low", format!("low = {low} is greater than high = {high}")));
            }
            if p.distribution == DistributionKind::LogUniform {
                if !(low > 0.0) {
                    return Err((
                        "low",
                        format!("a log-uniform distribution needs low > 0, got {low}"),
                    ));
                }
                Ok(Distribution::LogUniform { low, high })
            } else {
                Ok(Distribution::Uniform { low, high })
            }
        }
        DistributionKind::Normal => {
            refuse("low", p.low)?;
            refuse("high", p.high)?;
            let (mean, std) = (need("mean", p.mean)?, need("std", p.std)?);
            if std < 0.0 {
                return Err(("std", format!("must be >= 0, got {std}")));
            }
            Ok(Distribution::Normal { mean, std })
        }
    }
}

fn name(kind: DistributionKind) -> &'static str {
    match kind {
        DistributionKind::Uniform => "uniform",
        DistributionKind::Normal => "normal",
        DistributionKind::LogUniform => "log-uniform",
    }
}

/// 64-bit FNV-1a, for fingerprints (stable across platforms and versions).
#[derive(Clone, Copy, Debug)]
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Hashes more bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}
