//! Reading a scenario file: TOML parsing, with errors located at
//! file:line:col with the key path and the source text ([`crate::simulation::input`]).

use std::ops::Range;
use std::path::Path;

use super::controller_set::{fill_empty_tables, has_empty_tables};
use super::extends::{EXTENDS, Layer, merged, read_chain, writer_of};
use super::overrides::apply_overrides;
use super::schema::Scenario;
use super::suggest::with_suggestion;
use crate::simulation::input::{ScenarioError, key_span, read_input_file};
use crate::simulation::scenario::key_path::KeyPath;

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read_input_file(path)?;
        Scenario::from_toml(&text, &path.display().to_string())
    }

    /// Reads a scenario file with `overrides` (key path, value) applied
    /// to its table before anything is checked, so a change can make a
    /// file valid that is not valid alone (`--t-end 40` on a path that
    /// ends at 40 s). The windows follow a changed horizon
    /// ([`super::horizon`]). An error in a value an override set names it
    /// as changed `by` (for example `"--set/--t-end/--dt"`); any other is
    /// located in the file that wrote the value.
    pub fn load_with_overrides(
        path: &Path,
        overrides: &[(String, toml::Value)],
        by: &str,
    ) -> Result<Scenario, ScenarioError> {
        let text = read_input_file(path)?;
        Scenario::from_toml_with_overrides(&text, &path.display().to_string(), overrides, by)
    }

    /// [`Scenario::from_toml`] with `overrides` applied first, as
    /// [`Scenario::load_with_overrides`] does.
    pub fn from_toml_with_overrides(
        text: &str,
        file: &str,
        overrides: &[(String, toml::Value)],
        by: &str,
    ) -> Result<Scenario, ScenarioError> {
        if overrides.is_empty() {
            return Scenario::from_toml(text, file);
        }
        let chain = read_chain(file, text)?;
        if is_sweep_file(&chain[0].table) {
            // The same refusal as without changes.
            return Scenario::from_toml(text, file);
        }
        let changed = |key: &str, message: String| ScenarioError::of_change(file, by, key, message);
        let mut table = merged(&chain);
        fill_empty_tables(&mut table);
        let keys = apply_overrides(
            &mut table,
            overrides.iter().map(|(k, v)| (k.as_str(), v.clone())),
        )
        .map_err(|e| changed(&e.key, e.message))?;
        // Every key was parsed by `apply_overrides` already.
        let set: Vec<KeyPath> = keys.iter().filter_map(|k| KeyPath::parse(k).ok()).collect();
        let set_by_override =
            |key: &str| KeyPath::parse(key).is_ok_and(|key| set.iter().any(|k| k.overlaps(&key)));
        Scenario::from_merged_table(table, &|key, message| {
            if set_by_override(&key) {
                changed(&key, message)
            } else {
                let layer = writer_of(&chain, &key);
                let span = key_span(&layer.text, &key);
                ScenarioError::at(&layer.file, &layer.text, &key, message, span)
            }
        })
    }

    /// Parses and validates scenario text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let locate = |key: String, message: String, span: Option<Range<usize>>| {
            ScenarioError::at(file, text, &key, message, span)
        };
        let deserializer = toml::Deserializer::parse(text)
            .map_err(|e| locate(String::new(), e.message().to_string(), e.span()))?;
        // The text as a table, parsed once for the checks below.
        let table = toml::from_str::<toml::Table>(text).ok();
        if table.as_ref().is_some_and(is_sweep_file) {
            return Err(locate(
                "scenario".into(),
                "this is a sweep file (it names a base `scenario` and its `samples`), not a scenario: run it with `mecanum sweep`, or give its base scenario".into(),
                key_span(text, "scenario"),
            ));
        }
        // A file that extends another, or names a controller with an empty
        // table, is read as a table (merged, defaults filled in).
        let as_table = table
            .as_ref()
            .is_some_and(|t| t.contains_key(EXTENDS) || has_empty_tables(t));
        if as_table {
            return Scenario::from_chain(&read_chain(file, text)?);
        }
        let mut scenario: Scenario =
            serde_path_to_error::deserialize(deserializer).map_err(|e| {
                let key = e.path().to_string();
                let inner = e.into_inner();
                let span = inner.span().or_else(|| key_span(text, &key));
                locate(
                    if key == "." { String::new() } else { key },
                    with_suggestion(inner.message()),
                    span,
                )
            })?;
        // A pose table is read relative to the scenario file.
        let base = Path::new(file).parent().unwrap_or(Path::new(""));
        scenario.reference.load_table(base)?;
        scenario.validate().map_err(|(key, message)| {
            let span = key_span(text, &key);
            locate(key, message, span)
        })?;
        Ok(scenario)
    }

    /// The scenario of a chain of files that extend each other
    /// ([`super::extends`]); an error is located in the file that wrote
    /// the offending value.
    pub fn from_chain(chain: &[Layer]) -> Result<Scenario, ScenarioError> {
        let locate = |key: String, message: String| {
            let layer = writer_of(chain, &key);
            let span = key_span(&layer.text, &key);
            ScenarioError::at(&layer.file, &layer.text, &key, message, span)
        };
        let mut table = merged(chain);
        fill_empty_tables(&mut table);
        Scenario::from_merged_table(table, &locate)
    }

    /// The scenario of `table`, a chain's merged table (with any overrides
    /// applied), deserialized and validated; `locate` makes an error of a
    /// key and a message.
    fn from_merged_table(
        table: toml::Table,
        locate: &dyn Fn(String, String) -> ScenarioError,
    ) -> Result<Scenario, ScenarioError> {
        let mut scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let key = e.path().to_string();
                let key = if key == "." { String::new() } else { key };
                locate(key, with_suggestion(e.into_inner().message()))
            })?;
        // Each file's pose table was made relative to that file already
        // (an overridden one is relative to the working directory).
        scenario.reference.load_table(Path::new(""))?;
        scenario
            .validate()
            .map_err(|(key, message)| locate(key, message))?;
        Ok(scenario)
    }
}

/// True for a sweep file's table: a top-level `scenario` path and
/// `samples`, and no `[simulation]` of its own.
fn is_sweep_file(t: &toml::Table) -> bool {
    t.get("scenario").is_some_and(toml::Value::is_str)
        && t.contains_key("samples")
        && !t.contains_key("simulation")
}
