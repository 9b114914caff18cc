//! A scenario with some values replaced by key path, as a sweep file's
//! `[overrides]` do: `robot.mass = 9.0`, `plant.model = "rigid-body"`,
//! `friction.base[2] = 0.5` (`mecanum compare --set`, the Python package's
//! `Scenario.with_overrides`).

use crate::simulation::path_reference::PathReference;
use crate::simulation::scenario::key_path::KeyPath;

use super::schema::Scenario;
use super::suggest::with_suggestion;

/// An override that cannot be applied, or that makes the scenario invalid.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{key}`: {message}")]
pub struct OverrideError {
    /// The key path at fault: the override's own, or the scenario key it
    /// made invalid.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// Parses the value of `key=value` as TOML (`9.0`, `[1, 2]`, `"text"`); a
/// bare word that is not TOML (`rigid-body`) is taken as a string. A number
/// TOML cannot hold is an error that says so (`1e400` is out of range for
/// f64), not a string that fails later as the wrong type.
///
/// ```
/// use mecanum_sim::simulation::scenario::parse_value;
/// assert_eq!(parse_value("9.0"), Ok(toml::Value::Float(9.0)));
/// assert_eq!(parse_value("rigid-body"), Ok(toml::Value::String("rigid-body".into())));
/// assert!(parse_value("1e400").unwrap_err().contains("out of range for f64"));
/// assert!(parse_value("18446744073709551615").unwrap_err().contains("out of range"));
/// ```
pub fn parse_value(text: &str) -> Result<toml::Value, String> {
    match toml::from_str::<toml::Table>(&format!("value = {text}")) {
        Ok(mut table) => Ok(table.remove("value").expect("parsed `value = ...`")),
        Err(_) => match number_out_of_range(text) {
            Some(message) => Err(message),
            None => Ok(toml::Value::String(text.to_string())),
        },
    }
}

/// Why `text`, which reads as a number, is not one TOML can hold.
fn number_out_of_range(text: &str) -> Option<String> {
    let t = text.trim();
    let digits = t.trim_start_matches(['-', '+']);
    let integer = !digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit() || c == '_');
    if integer {
        return Some(format!(
            "{t} is out of range for an integer (from {} to {})",
            i64::MIN,
            i64::MAX
        ));
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_infinite() && !t.to_ascii_lowercase().contains("inf") => Some(format!(
            "{t} is out of range for f64 (the largest magnitude is about 1.8e308)"
        )),
        _ => None,
    }
}

impl Scenario {
    /// The scenario with each `(key path, value)` set in turn, validated as
    /// a whole like a file. The windows and the record interval follow a
    /// changed horizon or step unless set too ([`super::horizon`]). A pose table that is not overridden keeps the
    /// path it was read with; an overridden `reference.table.file` is read
    /// relative to the working directory.
    pub fn with_overrides<'a>(
        &self,
        overrides: impl IntoIterator<Item = (&'a str, toml::Value)>,
    ) -> Result<Scenario, OverrideError> {
        let mut table = toml::Table::try_from(self).map_err(|e| OverrideError {
            key: String::new(),
            message: format!("the scenario cannot be written as TOML: {e}"),
        })?;
        apply_overrides(&mut table, overrides)?;
        let mut scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| OverrideError {
                key: e.path().to_string(),
                message: with_suggestion(e.into_inner().message()),
            })?;
        match (&self.reference, &mut scenario.reference) {
            (
                PathReference::Table { table, path },
                PathReference::Table {
                    table: new_table,
                    path: new_path,
                },
            ) if table == new_table => *new_path = path.clone(),
            (_, reference) => reference
                .load_table(std::path::Path::new(""))
                .map_err(|e| OverrideError {
                    key: "reference.table.file".into(),
                    message: e.to_string(),
                })?,
        }
        scenario
            .validate()
            .map_err(|(key, message)| OverrideError { key, message })?;
        Ok(scenario)
    }
}

/// Sets each `(key path, value)` of `overrides` in the scenario table
/// `table`, in turn, then moves the windows and the record interval that
/// no longer fit by [`super::horizon`]'s rule. Returns the keys set. Both
/// [`Scenario::with_overrides`] and the files read with changes
/// ([`Scenario::load_with_overrides`]) apply their changes here.
pub fn apply_overrides<'a>(
    table: &mut toml::Table,
    overrides: impl IntoIterator<Item = (&'a str, toml::Value)>,
) -> Result<Vec<&'a str>, OverrideError> {
    let before = table.clone();
    let mut keys = Vec::new();
    for (key, value) in overrides {
        let at = |message: String| OverrideError {
            key: key.to_string(),
            message,
        };
        let path = KeyPath::parse(key).map_err(at)?;
        path.set(table, value).map_err(at)?;
        keys.push(key);
    }
    super::horizon::follow_horizon(&before, table, &keys);
    Ok(keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_nominal() -> Scenario {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper-nominal.toml"
        );
        Scenario::load(std::path::Path::new(path)).unwrap()
    }

    #[test]
    fn values_are_set_by_key_path() {
        let s = paper_nominal();
        let changed = s
            .with_overrides([
                ("robot.mass", parse_value("9.0").unwrap()),
                ("plant.model", parse_value("rigid-body").unwrap()),
                ("friction.base[2]", parse_value("0.5").unwrap()),
            ])
            .unwrap();
        assert_eq!(changed.robot.mass, 9.0);
        assert_eq!(
            changed.plant.model,
            crate::simulation::plant::PlantKind::RigidBody
        );
        assert_eq!(changed.friction.base[2], 0.5);
        assert_eq!(changed.robot.half_length, s.robot.half_length);
        assert_eq!(s.with_overrides([]).unwrap(), s);
    }

    #[test]
    fn a_bad_override_names_its_key() {
        let s = paper_nominal();
        let e = s
            .with_overrides([("robot.mass", parse_value("-1.0").unwrap())])
            .unwrap_err();
        assert_eq!(e.key, "robot.mass");
        let e = s
            .with_overrides([("plant.model", parse_value("rigid").unwrap())])
            .unwrap_err();
        assert_eq!(e.key, "plant.model");
        assert!(e.message.contains("`rigid-body`"), "{e}");
        let e = s
            .with_overrides([("robot.mass.x", parse_value("1").unwrap())])
            .unwrap_err();
        assert!(e.message.contains("not a table"), "{e}");
        let e = s
            .with_overrides([("robot.masss", parse_value("1.0").unwrap())])
            .unwrap_err();
        assert!(e.message.contains("masss"), "{e}");
    }
}
