//! A controller unit's parameters: every number of its scenario table
//! (`[controllers.<name>]`, as the scenario runs it: the files it extends
//! merged, the defaults filled in), one FMI parameter each, and the
//! changes an importer made to them, turned back into scenario changes.
//!
//! A table's numbers become `Real` parameters and its integers `Integer`
//! ones, named by their key path in the table (`gains.a_position[2]`,
//! 1-based as FMI's structured names count). Text and booleans (the
//! observer's kind, `precision`) are the unit's structure: they are fixed
//! when the unit is written, and are not parameters.

use toml::Value;

/// The type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParameterValue {
    /// A real number.
    Real(f64),
    /// An integer (FMI's 32 bits).
    Integer(i32),
}

/// One parameter of a controller unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// The FMI name: the key path inside the controller's table.
    pub name: String,
    /// The scenario key of the value (`controllers.fxafc-g.gains.a_position`).
    pub key: String,
    /// The position in the array at `key`, for an array's element.
    pub index: Option<usize>,
    /// The value the scenario gives: the parameter's start value.
    pub start: ParameterValue,
}

/// The parameters of the table `table` of controller `controller`, in the
/// table's order.
pub fn parameters_of(controller: &str, table: &toml::Table) -> Vec<Parameter> {
    let mut out = Vec::new();
    collect(&format!("controllers.{controller}"), "", table, &mut out);
    out
}

fn collect(key: &str, name: &str, table: &toml::Table, out: &mut Vec<Parameter>) {
    for (k, value) in table {
        let key = format!("{key}.{k}");
        let name = if name.is_empty() {
            k.clone()
        } else {
            format!("{name}.{k}")
        };
        match value {
            Value::Table(inner) => collect(&key, &name, inner, out),
            Value::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let Some(start) = number(item) {
                        out.push(Parameter {
                            name: format!("{name}[{}]", i + 1),
                            key: key.clone(),
                            index: Some(i),
                            start,
                        });
                    }
                }
            }
            other => {
                if let Some(start) = number(other) {
                    out.push(Parameter {
                        name,
                        key,
                        index: None,
                        start,
                    });
                }
            }
        }
    }
}

/// The physical unit of parameter `name` where it has one unit: the
/// funnel's decay rate and STSMC's nominal friction. The gains of the
/// fractional powers have units that depend on their exponents, and the
/// funnel's bounds are metres on `x`, `y` and radians on `theta`: those
/// have none in the model description (their descriptions say what they
/// are).
pub fn unit_of(name: &str) -> Option<&'static str> {
    if name == "funnel.decay_rate" {
        Some("1/s")
    } else if name.starts_with("nominal_friction[") {
        Some("N.m.s/rad")
    } else {
        None
    }
}

fn number(value: &Value) -> Option<ParameterValue> {
    match value {
        Value::Float(x) => Some(ParameterValue::Real(*x)),
        Value::Integer(i) => i32::try_from(*i).ok().map(ParameterValue::Integer),
        _ => None,
    }
}

fn as_toml(value: ParameterValue) -> Value {
    match value {
        ParameterValue::Real(x) => Value::Float(x),
        ParameterValue::Integer(i) => Value::Integer(i.into()),
    }
}

/// The scenario changes (`--set`'s key and value) that give the
/// parameters `values` (one per parameter, in order) where they differ
/// from their start values: an array whose element changed is set whole.
/// `table` is the controller's table the parameters came from.
pub fn changes(
    parameters: &[Parameter],
    values: &[ParameterValue],
    root: &toml::Table,
) -> Vec<(String, Value)> {
    let mut out: Vec<(String, Value)> = Vec::new();
    for (p, value) in parameters.iter().zip(values) {
        if *value == p.start {
            continue;
        }
        match p.index {
            None => out.push((p.key.clone(), as_toml(*value))),
            Some(i) => {
                let position = out.iter().position(|(k, _)| *k == p.key);
                let position = match position {
                    Some(position) => position,
                    None => {
                        let Some(array) = lookup(root, &p.key) else {
                            continue;
                        };
                        out.push((p.key.clone(), array.clone()));
                        out.len() - 1
                    }
                };
                if let Value::Array(items) = &mut out[position].1 {
                    items[i] = as_toml(*value);
                }
            }
        }
    }
    out
}

/// The value at the dotted `key` of `root` (a key part may hold `-`, not `.`).
fn lookup<'a>(root: &'a toml::Table, key: &str) -> Option<&'a Value> {
    let mut parts = key.split('.');
    let mut value = root.get(parts.next()?)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> toml::Table {
        toml::from_str(
            r#"
            [controllers.fxafc-g]
            precision = "f32"
            [controllers.fxafc-g.gains]
            a_position = [2.0, 2.0, 2.0]
            k = 5.0
            [controllers.fxafc-g.fuzzy]
            sets = 3
            "#,
        )
        .unwrap()
    }

    #[test]
    fn units_are_given_where_a_parameter_has_one() {
        assert_eq!(unit_of("funnel.decay_rate"), Some("1/s"));
        assert_eq!(unit_of("nominal_friction[3]"), Some("N.m.s/rad"));
        assert_eq!(unit_of("gains.a_position[1]"), None);
        for unit in [unit_of("funnel.decay_rate"), unit_of("nominal_friction[1]")] {
            assert!(
                crate::variables::UNITS
                    .iter()
                    .any(|(u, _)| Some(*u) == unit)
            );
        }
    }

    #[test]
    fn numbers_become_parameters_and_changes_become_scenario_changes() {
        let root = table();
        let controller = root["controllers"]["fxafc-g"].as_table().unwrap();
        let p = parameters_of("fxafc-g", controller);
        let names: Vec<&str> = p.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "fuzzy.sets",
                "gains.a_position[1]",
                "gains.a_position[2]",
                "gains.a_position[3]",
                "gains.k"
            ]
        );
        assert_eq!(p[0].start, ParameterValue::Integer(3));
        let mut values: Vec<ParameterValue> = p.iter().map(|p| p.start).collect();
        assert!(changes(&p, &values, &root).is_empty());
        values[2] = ParameterValue::Real(7.0);
        values[4] = ParameterValue::Real(-1.0);
        let set = changes(&p, &values, &root);
        assert_eq!(
            set,
            [
                (
                    "controllers.fxafc-g.gains.a_position".to_string(),
                    Value::Array(vec![2.0.into(), 7.0.into(), 2.0.into()])
                ),
                (
                    "controllers.fxafc-g.gains.k".to_string(),
                    Value::Float(-1.0)
                ),
            ]
        );
    }
}
