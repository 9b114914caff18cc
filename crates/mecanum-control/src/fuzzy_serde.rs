//! The scenario-file form of [`FuzzyBasis`] (feature `serde`), read without
//! an allocator:
//!
//! ```toml
//! [controllers.fxafc-g.fuzzy]   # per input (theta, xdot, ydot, thetadot)
//! centres = [[-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]
//! spreads = [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]
//! ```
//!
//! The lists are read into fixed arrays of [`MAX_SETS_PER_INPUT`] entries and
//! checked while they are read, so an error is reported at the key that holds
//! the bad value: a count, a non-finite centre or a spread that is not
//! positive at `centres` or `spreads` (the one read second, for a count that
//! differs between the two), a grid over [`crate::fuzzy::MAX_RULES`] rules at
//! the table.

use core::fmt;

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::ser::SerializeStruct;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::fuzzy::{FUZZY_INPUTS, FuzzyBasis, MAX_SETS_PER_INPUT, MembershipSets};

/// Names of the fuzzy inputs, in order.
pub const FUZZY_INPUT_NAMES: [&str; FUZZY_INPUTS] = ["theta", "xdot", "ydot", "thetadot"];

const FIELDS: &[&str] = &["centres", "spreads"];

/// The values of one input as read: up to [`MAX_SETS_PER_INPUT`] of them.
#[derive(Clone, Copy)]
struct Values {
    count: usize,
    values: [f64; MAX_SETS_PER_INPUT],
}

impl Values {
    fn as_slice(&self) -> &[f64] {
        &self.values[..self.count]
    }
}

/// Which list is being read, and the other one if it was read first.
#[derive(Clone, Copy)]
struct ListSeed<'a> {
    field: &'static str,
    other: Option<&'a [Values; FUZZY_INPUTS]>,
}

impl<'de> DeserializeSeed<'de> for ListSeed<'_> {
    type Value = [Values; FUZZY_INPUTS];
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for ListSeed<'_> {
    type Value = [Values; FUZZY_INPUTS];

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{FUZZY_INPUTS} lists of {}, one per input (theta, xdot, ydot, thetadot)",
            self.field
        )
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = [Values {
            count: 0,
            values: [0.0; MAX_SETS_PER_INPUT],
        }; FUZZY_INPUTS];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element_seed(InputSeed { input: i })?
                .ok_or_else(|| {
                    de::Error::custom(format_args!(
                        "`{}` needs {FUZZY_INPUTS} lists, one per input (theta, xdot, ydot, thetadot); got {i}",
                        self.field
                    ))
                })?;
        }
        if seq.next_element::<de::IgnoredAny>()?.is_some() {
            return Err(de::Error::custom(format_args!(
                "`{}` needs {FUZZY_INPUTS} lists, one per input (theta, xdot, ydot, thetadot); got more",
                self.field
            )));
        }
        for (i, v) in out.iter().enumerate() {
            if let Some(other) = self.other {
                let (nc, ns) = match self.field {
                    "spreads" => (other[i].count, v.count),
                    _ => (v.count, other[i].count),
                };
                if nc != ns {
                    return Err(de::Error::custom(format_args!(
                        "input {i} ({}): centres and spreads need the same number of entries, one spread per set: centres has {nc}, spreads has {ns}",
                        FUZZY_INPUT_NAMES[i]
                    )));
                }
            }
            check_input(self.field, i, v)?;
        }
        Ok(out)
    }
}

/// The count and values of one input's list (centres finite and strictly
/// increasing, spreads at least [`crate::fuzzy::MIN_SPREAD`]).
fn check_input<E: de::Error>(field: &str, i: usize, v: &Values) -> Result<(), E> {
    let name = FUZZY_INPUT_NAMES[i];
    if v.count == 0 {
        return Err(E::custom(format_args!(
            "input {i} ({name}): fuzzy input {i} has 0 sets; allowed 1..={MAX_SETS_PER_INPUT}"
        )));
    }
    let checked = match field {
        "spreads" => MembershipSets::check_spreads(i, v.as_slice()),
        _ => MembershipSets::check_centres(i, v.as_slice()),
    };
    checked.map_err(|e| E::custom(format_args!("input {i} ({name}): {e}")))
}

/// One input's list.
#[derive(Clone, Copy)]
struct InputSeed {
    input: usize,
}

impl<'de> DeserializeSeed<'de> for InputSeed {
    type Value = Values;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Values, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for InputSeed {
    type Value = Values;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a list of at most {MAX_SETS_PER_INPUT} numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Values, A::Error> {
        let mut v = Values {
            count: 0,
            values: [0.0; MAX_SETS_PER_INPUT],
        };
        let mut given = 0;
        while let Some(x) = seq.next_element::<f64>()? {
            if given < MAX_SETS_PER_INPUT {
                v.values[given] = x;
            }
            given += 1;
        }
        if given > MAX_SETS_PER_INPUT {
            return Err(de::Error::custom(format_args!(
                "input {} ({}): fuzzy input {} has {given} sets; allowed 1..={MAX_SETS_PER_INPUT}",
                self.input, FUZZY_INPUT_NAMES[self.input], self.input
            )));
        }
        v.count = given;
        Ok(v)
    }
}

/// The two keys of the table.
enum Field {
    Centres,
    Spreads,
}

impl<'de> Deserialize<'de> for Field {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct FieldVisitor;
        impl Visitor<'_> for FieldVisitor {
            type Value = Field;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("`centres` or `spreads`")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Field, E> {
                match v {
                    "centres" => Ok(Field::Centres),
                    "spreads" => Ok(Field::Spreads),
                    _ => Err(E::unknown_field(v, FIELDS)),
                }
            }
        }
        d.deserialize_identifier(FieldVisitor)
    }
}

struct BasisVisitor;

impl<'de> Visitor<'de> for BasisVisitor {
    type Value = FuzzyBasis;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a table with `centres` and `spreads`")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<FuzzyBasis, A::Error> {
        let mut centres: Option<[Values; FUZZY_INPUTS]> = None;
        let mut spreads: Option<[Values; FUZZY_INPUTS]> = None;
        while let Some(key) = map.next_key::<Field>()? {
            match key {
                Field::Centres => {
                    if centres.is_some() {
                        return Err(de::Error::duplicate_field("centres"));
                    }
                    centres = Some(map.next_value_seed(ListSeed {
                        field: "centres",
                        other: spreads.as_ref(),
                    })?);
                }
                Field::Spreads => {
                    if spreads.is_some() {
                        return Err(de::Error::duplicate_field("spreads"));
                    }
                    spreads = Some(map.next_value_seed(ListSeed {
                        field: "spreads",
                        other: centres.as_ref(),
                    })?);
                }
            }
        }
        let centres = centres.ok_or_else(|| de::Error::missing_field("centres"))?;
        let spreads = spreads.ok_or_else(|| de::Error::missing_field("spreads"))?;
        let mut sets = [MembershipSets::project_default(); FUZZY_INPUTS];
        for i in 0..FUZZY_INPUTS {
            sets[i] = MembershipSets::new(i, centres[i].as_slice(), spreads[i].as_slice())
                .map_err(|e| {
                    de::Error::custom(format_args!("input {i} ({}): {e}", FUZZY_INPUT_NAMES[i]))
                })?;
        }
        FuzzyBasis::new(sets).map_err(de::Error::custom)
    }
}

impl<'de> Deserialize<'de> for FuzzyBasis {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_struct("FuzzyBasis", FIELDS, BasisVisitor)
    }
}

/// The per-input lists of one field, for serialisation.
struct Lists<'a>(&'a FuzzyBasis, bool);

impl Serialize for Lists<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let mut seq = s.serialize_seq(Some(FUZZY_INPUTS))?;
        for sets in self.0.inputs() {
            seq.serialize_element(if self.1 {
                sets.spreads()
            } else {
                sets.centres()
            })?;
        }
        seq.end()
    }
}

impl Serialize for FuzzyBasis {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_struct("FuzzyBasis", 2)?;
        t.serialize_field("centres", &Lists(self, false))?;
        t.serialize_field("spreads", &Lists(self, true))?;
        t.end()
    }
}
