//! [`ControllerId`]: which controller, by name, generated from the registry
//! ([`mecanum_control::for_each_controller`]), so the names, their order and
//! every list of them follow from one declaration.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

macro_rules! define_controller_id {
    ($($(#[$doc:meta])* $variant:ident = $name:literal: $ty:ty,)*) => {
        /// Which controller: the identity used on the command line
        /// (`--controller fxafc-g`), as the key of its scenario table
        /// (`[controllers.fxafc-g]`), in sweep files, result files and figures.
        ///
        /// The variants are the registry's, in its order (the derived `Ord`
        /// is that order). [`ControllerId::Custom`] names a controller of the
        /// caller's own, run through [`crate::simulation::runner::simulate`]; it has no
        /// scenario table.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum ControllerId {
            $($(#[$doc])* $variant,)*
            /// A controller of the caller's own, by its name (used in file
            /// names: letters, digits, `-` and `_`).
            Custom(&'static str),
        }

        impl ControllerId {
            /// Every controller with a scenario table, in the registry's
            /// order (the order of runs and tables).
            pub const ALL: [ControllerId; [$($name),*].len()] = [$(ControllerId::$variant),*];

            /// The names of [`ControllerId::ALL`], in its order.
            pub const NAMES: [&'static str; [$($name),*].len()] = [$($name),*];

            /// The registry's name (`fxafc-g`, `stsmc`, ...), or a custom controller's.
            pub fn name(self) -> &'static str {
                match self {
                    $(ControllerId::$variant => $name,)*
                    ControllerId::Custom(name) => name,
                }
            }
        }
    };
}

mecanum_control::for_each_controller!(define_controller_id);

impl ControllerId {
    /// The name in figures and tables: `FXAFC-G`, `FXAFC`, `STSMC`.
    pub fn label(self) -> String {
        self.name().to_uppercase()
    }

    /// Position in [`ControllerId::ALL`] (custom controllers come after), e.g. to pick a colour.
    pub fn index(self) -> usize {
        Self::ALL
            .iter()
            .position(|c| *c == self)
            .unwrap_or(Self::ALL.len())
    }

    /// The names, for messages: `fxafc-g, fxafc, stsmc or fxafc-gs`.
    pub fn choices() -> String {
        match Self::NAMES.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => Self::NAMES.join(""),
        }
    }
}

impl fmt::Display for ControllerId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for ControllerId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for ControllerId {
    /// One of [`ControllerId::NAMES`]; anything else is serde's "unknown
    /// variant `x`, expected one of ..." (which gets a did-you-mean).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct NameVisitor;
        impl serde::de::Visitor<'_> for NameVisitor {
            type Value = ControllerId;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a controller name ({})", ControllerId::choices())
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ControllerId, E> {
                v.parse()
                    .map_err(|_| E::unknown_variant(v, &ControllerId::NAMES))
            }
        }
        d.deserialize_identifier(NameVisitor)
    }
}

impl ControllerId {
    /// The controller a trace file's stem names, `<scenario>-<controller>`
    /// (`nominal-fxafc-g`), the longest name that fits (`fxafc-gs` before
    /// `fxafc-g`).
    ///
    /// ```
    /// use mecanum_sim::ControllerId;
    /// assert_eq!(ControllerId::of_trace_stem("nominal-fxafc-gs"), Some(ControllerId::FxafcGs));
    /// assert_eq!(ControllerId::of_trace_stem("nominal-fxafc"), Some(ControllerId::Fxafc));
    /// assert_eq!(ControllerId::of_trace_stem("robot-log"), None);
    /// ```
    pub fn of_trace_stem(stem: &str) -> Option<ControllerId> {
        Self::ALL
            .into_iter()
            .filter(|c| stem == c.name() || stem.ends_with(&format!("-{}", c.name())))
            .max_by_key(|c| c.name().len())
    }
}

/// An unknown controller name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown controller {given:?}; choose {}", ControllerId::choices())]
pub struct UnknownController {
    /// The name given.
    pub given: String,
}

impl FromStr for ControllerId {
    type Err = UnknownController;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownController {
                given: s.to_string(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for (id, name) in ControllerId::ALL.into_iter().zip(ControllerId::NAMES) {
            assert_eq!(id.name(), name);
            assert_eq!(name.parse::<ControllerId>(), Ok(id));
            assert_eq!(id.to_string(), name);
        }
        let e = "pid".parse::<ControllerId>().unwrap_err();
        let expected = format!(
            "unknown controller \"pid\"; choose {}",
            ControllerId::choices()
        );
        assert_eq!(e.to_string(), expected);
        for name in ControllerId::NAMES {
            assert!(ControllerId::choices().contains(name), "{name}");
        }
        // A custom controller has a name but no scenario table to parse.
        assert!("mine".parse::<ControllerId>().is_err());
        assert_eq!(
            ControllerId::Custom("mine").index(),
            ControllerId::ALL.len()
        );
    }

    #[test]
    fn the_order_of_all_is_the_order_of_the_enum() {
        let mut sorted = ControllerId::ALL;
        sorted.sort();
        assert_eq!(sorted, ControllerId::ALL);
        for (i, id) in ControllerId::ALL.into_iter().enumerate() {
            assert_eq!(id.index(), i);
        }
    }
}
