//! The `[controllers]` table of a scenario: one table per controller, keyed
//! by its [`ControllerId`] (`[controllers.fxafc-g]`, `[controllers.stsmc]`),
//! held in [`ControllerId::ALL`] order whatever the order in the file.

use std::fmt;

use serde::de::{DeserializeSeed, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::simulation::controllers::{ControllerId, ControllerSpec};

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

/// Replaces every empty controller table of a scenario table
/// (`[controllers.fxafc-gs]` with nothing under it) by the controller's
/// defaults ([`ControllerSpec::default_table`]); returns whether any was.
pub fn fill_empty_tables(scenario: &mut toml::Table) -> bool {
    let Some(toml::Value::Table(controllers)) = scenario.get_mut(ControllerSet::KEY) else {
        return false;
    };
    let mut filled = false;
    for (name, table) in controllers.iter_mut() {
        let empty = matches!(table, toml::Value::Table(t) if t.is_empty());
        let defaults = name
            .parse::<ControllerId>()
            .ok()
            .and_then(ControllerSpec::default_table);
        if let (true, Some(defaults)) = (empty, defaults) {
            *table = toml::Value::Table(defaults);
            filled = true;
        }
    }
    filled
}

/// True if the scenario table has an empty controller table that
/// [`fill_empty_tables`] fills (without copying the table to find out).
pub fn has_empty_tables(scenario: &toml::Table) -> bool {
    let Some(toml::Value::Table(controllers)) = scenario.get(ControllerSet::KEY) else {
        return false;
    };
    controllers.iter().any(|(name, table)| {
        matches!(table, toml::Value::Table(t) if t.is_empty())
            && name
                .parse::<ControllerId>()
                .ok()
                .and_then(ControllerSpec::default_table)
                .is_some()
    })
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
    use crate::simulation::scenario::Scenario;
    use crate::studies::bench::{paper_nominal, shipped_text};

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
        // A controller without a table runs with its defaults.
        assert!(scenario.build_controller(ControllerId::FxafcG).is_ok());
        // Without FXAFC-G's table, every controller is scored against the paper's funnel.
        assert_eq!(
            scenario.scoring_funnel(),
            mecanum_control::PrescribedPerformance::PAPER
        );
    }

    #[test]
    fn the_defaults_are_the_shipped_tables_and_fill_a_named_empty_table() {
        use crate::studies::bench::shipped_path;
        let paper = Scenario::load(&shipped_path("paper-nominal.toml")).unwrap();
        let beyond = Scenario::load(&shipped_path("beyond/wheel-space-nominal.toml")).unwrap();
        for id in ControllerId::ALL {
            let shipped = paper.controllers.get(id).or(beyond.controllers.get(id));
            assert_eq!(
                ControllerSpec::default_for(id).as_ref(),
                shipped,
                "{id}: defaults.toml and the shipped scenarios differ"
            );
        }
        let text = format!(
            "{}\n[controllers.fxafc-gs]\n",
            shipped_text("paper-nominal.toml")
        );
        let scenario = Scenario::from_toml(&text, "with-gs.toml").unwrap();
        assert_eq!(
            scenario.controllers.get(ControllerId::FxafcGs),
            beyond.controllers.get(ControllerId::FxafcGs)
        );
        assert_eq!(scenario.controller_ids().len(), 4);
    }
}
