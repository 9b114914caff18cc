//! Dotted key paths into a scenario's TOML table: `robot.mass`,
//! `friction.base[2]`, `disturbance.sinusoids[0].amplitude`.

use toml::Value;

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A parsed key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyPath(pub Vec<Segment>);

impl KeyPath {
    /// Parses `a.b[2].c`; refuses empty segments and bad indices.
    pub fn parse(text: &str) -> Result<KeyPath, String> {
        let mut segments = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(format!(
                    "{text:?} is not a key path like `robot.mass` or `friction.base[2]`"
                ));
            }
            segments.push(Segment::Key(name.to_string()));
            while !rest.is_empty() {
                let close = rest
                    .find(']')
                    .ok_or_else(|| format!("{text:?}: unclosed `[`"))?;
                let index = rest[1..close].parse::<usize>().map_err(|_| {
                    format!("{text:?}: `{}` is not an array index", &rest[..=close])
                })?;
                segments.push(Segment::Index(index));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(format!("{text:?}: unexpected `{rest}` after an index"));
                }
            }
        }
        Ok(KeyPath(segments))
    }

    /// Sets the value at the path, creating missing tables along the way.
    pub fn set(&self, table: &mut toml::Table, value: Value) -> Result<(), String> {
        let slot = self.slot(table)?;
        *slot = value;
        Ok(())
    }

    /// The value at the path (a missing leaf is created as an empty table and
    /// replaced by the caller).
    fn slot<'a>(&self, table: &'a mut toml::Table) -> Result<&'a mut Value, String> {
        let mut segments = self.0.iter();
        let Some(Segment::Key(first)) = segments.next() else {
            return Err("empty key path".into());
        };
        let mut current = table
            .entry(first.clone())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        let mut walked = first.clone();
        for segment in segments {
            current = match (segment, current) {
                (Segment::Key(k), Value::Table(t)) => {
                    walked = format!("{walked}.{k}");
                    t.entry(k.clone())
                        .or_insert_with(|| Value::Table(toml::Table::new()))
                }
                (Segment::Index(i), Value::Array(a)) => {
                    let len = a.len();
                    let array = std::mem::take(&mut walked);
                    walked = format!("{array}[{i}]");
                    a.get_mut(*i).ok_or_else(|| match len {
                        0 => format!("`{walked}`: index {i} is out of range: `{array}` is empty"),
                        _ => format!(
                            "`{walked}`: index {i} is out of range: `{array}` has {len} entries (indices 0 to {})",
                            len - 1
                        ),
                    })?
                }
                (Segment::Key(k), other) => {
                    return Err(format!(
                        "`{walked}` is a {}, not a table, so it has no key `{k}`",
                        other.type_str()
                    ));
                }
                (Segment::Index(i), other) => {
                    return Err(format!(
                        "`{walked}` is a {}, not an array, so it has no entry [{i}]",
                        other.type_str()
                    ));
                }
            };
        }
        Ok(current)
    }
}

/// Sets a number at the path, or every entry of an array of numbers there
/// (a per-axis gain `a_velocity = [100.0, 100.0, 100.0]` tuned as one value),
/// each by [`set_number`]'s rule.
pub fn set_number_in_each(
    path: &KeyPath,
    table: &mut toml::Table,
    value: f64,
) -> Result<(), String> {
    let slot = path.slot(table)?;
    if let Value::Array(entries) = slot {
        if entries.is_empty() || !entries.iter().all(is_number) {
            return Err("the scenario holds an array there that is not all numbers".into());
        }
        for entry in entries.iter_mut() {
            *entry = number_like(entry, value);
        }
        return Ok(());
    }
    set_number(path, table, value)
}

/// The value at the path: `Ok(None)` where a table along it lacks the key
/// (the scenario's default applies there); an error, naming the range or
/// the kind, for an index past an array's end or a step into a value that
/// is not a table or array.
pub fn value_at(path: &KeyPath, table: &toml::Table) -> Result<Option<Value>, String> {
    let mut probe = table.clone();
    Ok(match path.slot(&mut probe)? {
        // A key that was missing, made by the walk.
        Value::Table(t) if t.is_empty() => None,
        value => Some(value.clone()),
    })
}

impl KeyPath {
    /// Whether one path is the other or lies inside it (`friction.base`
    /// and `friction.base[0]`): setting both would set one value twice.
    pub fn overlaps(&self, other: &KeyPath) -> bool {
        let n = self.0.len().min(other.0.len());
        self.0[..n] == other.0[..n]
    }
}

fn is_number(value: &Value) -> bool {
    matches!(value, Value::Integer(_) | Value::Float(_))
}

/// `value` as an integer where `like` is one (rounded), a float otherwise.
fn number_like(like: &Value, value: f64) -> Value {
    match like {
        Value::Integer(_) => Value::Integer(value.round() as i64),
        _ => Value::Float(value),
    }
}

/// Sets a number at the path: an integer if the scenario holds an integer
/// there (rounded), a float otherwise; refuses to replace a table or array.
pub fn set_number(path: &KeyPath, table: &mut toml::Table, value: f64) -> Result<(), String> {
    let slot = path.slot(table)?;
    *slot = match slot {
        Value::Integer(_) => Value::Integer(value.round() as i64),
        Value::Float(_) => Value::Float(value),
        Value::Table(t) if t.is_empty() => Value::Float(value),
        other => {
            return Err(format!(
                "the scenario holds a {} there, not a number",
                other.type_str()
            ));
        }
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_and_set() {
        let mut t: toml::Table = toml::from_str(
            "[robot]\nmass = 8.0\n[friction]\nbase = [0.3, 0.4]\n[sensor]\ndelay_samples = 1\n",
        )
        .unwrap();
        set_number(&KeyPath::parse("robot.mass").unwrap(), &mut t, 9.5).unwrap();
        set_number(&KeyPath::parse("friction.base[1]").unwrap(), &mut t, 0.5).unwrap();
        set_number(&KeyPath::parse("mismatch.mass").unwrap(), &mut t, 1.1).unwrap();
        set_number(
            &KeyPath::parse("sensor.delay_samples").unwrap(),
            &mut t,
            2.6,
        )
        .unwrap();
        assert_eq!(t["robot"]["mass"].as_float(), Some(9.5));
        assert_eq!(t["friction"]["base"][1].as_float(), Some(0.5));
        assert_eq!(t["mismatch"]["mass"].as_float(), Some(1.1));
        assert_eq!(t["sensor"]["delay_samples"].as_integer(), Some(3));
        let out_of_range = set_number(&KeyPath::parse("friction.base[4]").unwrap(), &mut t, 1.0);
        assert!(out_of_range.unwrap_err().contains("out of range"));
        let not_number = set_number(&KeyPath::parse("robot").unwrap(), &mut t, 1.0);
        assert!(not_number.unwrap_err().contains("not a number"));
        for bad in ["", "robot..mass", "a[x]", "a[1", "a[1]b", "a b"] {
            assert!(KeyPath::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(
            KeyPath::parse("d.s[0].a").unwrap().0,
            [
                Segment::Key("d".into()),
                Segment::Key("s".into()),
                Segment::Index(0),
                Segment::Key("a".into())
            ]
        );
    }
}
