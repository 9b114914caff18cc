//! The `[controllers]` table of a scenario: one table per controller, keyed
//! by its [`ControllerId`] (`[controllers.fxafc-g]`, `[controllers.stsmc]`),
//! held in [`ControllerId::ALL`] order whatever the order in the file.

use std::fmt;

use serde::de::{DeserializeSeed, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::controllers::{ControllerId, ControllerSpec};

/// The controllers of a scenario, at most one per [`ControllerId`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ControllerSet(Vec<ControllerSpec>);

impl ControllerSet {
    /// The key of the table in a scenario file.
    pub const KEY: &'static str = "controllers";

    /// A set from specifications; a later one replaces an earlier one of the same id.
    pub fn new(specs: impl IntoIterator<Item = ControllerSpec>) -> Self {
        let mut set = ControllerSet::default();
        for s in specs {
            set.insert(s);
        }
        set
    }

    /// Adds a specification, replacing the one of the same id.
    pub fn insert(&mut self, spec: ControllerSpec) {
        self.0.retain(|s| s.id() != spec.id());
        self.0.push(spec);
        self.0.sort_by_key(ControllerSpec::id);
    }

    /// The specification of `id`, if configured.
    pub fn get(&self, id: ControllerId) -> Option<&ControllerSpec> {
        self.0.iter().find(|s| s.id() == id)
    }

    /// The specification of `id` to edit, if configured.
    pub fn get_mut(&mut self, id: ControllerId) -> Option<&mut ControllerSpec> {
        self.0.iter_mut().find(|s| s.id() == id)
    }

    /// The specifications in [`ControllerId::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = &ControllerSpec> {
        self.0.iter()
    }

    /// Number of controllers.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True if no controller is configured.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Reads the body of one controller's table, given its id (the key).
struct TableSeed(ControllerId);

impl<'de> DeserializeSeed<'de> for TableSeed {
    type Value = ControllerSpec;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<ControllerSpec, D::Error> {
        ControllerSpec::deserialize_table(self.0, d)
    }
}

struct SetVisitor;

impl<'de> Visitor<'de> for SetVisitor {
    type Value = ControllerSet;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a table of controller tables ({})",
            ControllerId::choices()
        )
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ControllerSet, A::Error> {
        let mut set = ControllerSet::default();
        while let Some(id) = map.next_key::<ControllerId>()? {
            let spec = map.next_value_seed(TableSeed(id))?;
            set.insert(spec);
        }
        Ok(set)
    }
}

impl<'de> Deserialize<'de> for ControllerSet {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(SetVisitor)
    }
}

/// One controller's table without its name, for serialisation.
struct Table<'a>(&'a ControllerSpec);

impl Serialize for Table<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize_table(s)
    }
}

impl Serialize for ControllerSet {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|spec| (spec.id(), Table(spec))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{paper_nominal, shipped_text};
    use crate::scenario::Scenario;

    #[test]
    fn a_scenario_written_back_to_toml_reads_the_same() {
        let scenario = paper_nominal();
        let text = toml::to_string(&scenario).unwrap();
        assert!(text.contains("[controllers.fxafc-g.gains]"), "{text}");
        let back = Scenario::from_toml(&text, "written.toml").unwrap();
        assert_eq!(back, scenario);
    }

    #[test]
    fn controllers_come_in_the_paper_order_whatever_the_file_order() {
        let scenario = paper_nominal();
        let text = shipped_text("paper-nominal.toml");
        assert_eq!(scenario.controller_ids(), ControllerId::ALL[..3]);
        // STSMC's tables first in the file.
        let start = text.find("[controllers.stsmc]").unwrap();
        let first = text.find("[controllers.fxafc-g]").unwrap();
        let text = format!(
            "{}{}\n{}",
            &text[..first],
            &text[start..],
            &text[first..start]
        );
        let reordered = Scenario::from_toml(&text, "reordered.toml").unwrap();
        assert_eq!(reordered.controller_ids(), ControllerId::ALL[..3]);
        assert_eq!(reordered, scenario);
    }

    #[test]
    fn a_scenario_may_configure_some_controllers_only() {
        let text = shipped_text("paper-nominal.toml");
        let start = text.find("[controllers.fxafc-g]").unwrap();
        let end = text.find("[controllers.stsmc]").unwrap();
        let text = format!("{}{}", &text[..start], &text[end..]);
        let scenario = Scenario::from_toml(&text, "stsmc-only.toml").unwrap();
        assert_eq!(scenario.controller_ids(), [ControllerId::Stsmc]);
        let (key, message) = scenario.build_controller(ControllerId::FxafcG).unwrap_err();
        assert_eq!(key, "controllers.fxafc-g");
        assert!(
            message.contains("no [controllers.fxafc-g] table"),
            "{message}"
        );
        // Without FXAFC-G's funnel, every controller is scored against the paper's.
        assert_eq!(
            scenario.scoring_funnel(),
            mecanum_control::PrescribedPerformance::PAPER
        );
    }
}
