//! What an FMU carries besides its library: `resources/unit.toml` (which
//! unit, which controller) and `resources/scenario.toml` (the scenario as
//! it runs, every value written out, as `mecanum show` prints it), and the
//! GUID derived from both, so a changed scenario is a new FMU.

use std::path::Path;

use mecanum_sim::{ControllerId, Scenario};

use crate::variables::UnitKind;

/// The unit file's name in `resources/`.
pub const UNIT_FILE: &str = "unit.toml";
/// The scenario file's name in `resources/`.
pub const SCENARIO_FILE: &str = "scenario.toml";

/// A unit's description: its kind, its controller, its scenario's text.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// Controller or plant.
    pub kind: UnitKind,
    /// The scenario's controller a controller unit runs.
    pub controller: Option<ControllerId>,
    /// The scenario, as it runs (self-contained: no `extends`).
    pub scenario_text: String,
}

/// Why a unit's files cannot be read.
#[derive(Debug)]
pub struct UnitError(pub String);

impl std::fmt::Display for UnitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Unit {
    /// The unit of `kind` (with `controller` for a controller unit) on
    /// `scenario`, its text written out in full.
    pub fn new(
        kind: UnitKind,
        controller: Option<ControllerId>,
        scenario: &Scenario,
    ) -> Result<Unit, UnitError> {
        let scenario_text = toml::to_string(scenario)
            .map_err(|e| UnitError(format!("cannot write the scenario as TOML: {e}")))?;
        Ok(Unit {
            kind,
            controller,
            scenario_text,
        })
    }

    /// The text of `resources/unit.toml`.
    pub fn unit_text(&self) -> String {
        let mut text = format!(
            "# Which unit of mecanum this FMU is (read by its library).\nunit = \"{}\"\n",
            self.kind.name()
        );
        if let Some(id) = self.controller {
            text.push_str(&format!("controller = \"{id}\"\n"));
        }
        text
    }

    /// Reads the unit from an FMU's unpacked `resources` directory.
    pub fn read(resources: &Path) -> Result<Unit, UnitError> {
        let read = |name: &str| {
            std::fs::read_to_string(resources.join(name)).map_err(|e| {
                UnitError(format!(
                    "cannot read {}: {e}",
                    resources.join(name).display()
                ))
            })
        };
        let unit_text = read(UNIT_FILE)?;
        let table: toml::Table = toml::from_str(&unit_text)
            .map_err(|e| UnitError(format!("{UNIT_FILE}: {}", e.message())))?;
        let kind = table
            .get("unit")
            .and_then(|v| v.as_str())
            .and_then(UnitKind::of_name)
            .ok_or_else(|| {
                UnitError(format!(
                    "{UNIT_FILE}: `unit` is not \"controller\" or \"plant\""
                ))
            })?;
        let controller = match table.get("controller").and_then(|v| v.as_str()) {
            Some(name) => Some(
                name.parse::<ControllerId>()
                    .map_err(|e| UnitError(format!("{UNIT_FILE}: controller: {e}")))?,
            ),
            None => None,
        };
        if kind == UnitKind::Controller && controller.is_none() {
            return Err(UnitError(format!(
                "{UNIT_FILE}: a controller unit names its `controller`"
            )));
        }
        Ok(Unit {
            kind,
            controller,
            scenario_text: read(SCENARIO_FILE)?,
        })
    }

    /// The FMU's GUID: a hash of the library's version and both files, in
    /// the 8-4-4-4-12 form. Not a cryptographic hash: it tells a changed
    /// unit from its predecessor, as FMI asks of a GUID.
    pub fn guid(&self) -> String {
        let mut bytes = Vec::new();
        for part in [
            env!("CARGO_PKG_VERSION"),
            &self.unit_text(),
            &self.scenario_text,
        ] {
            bytes.extend_from_slice(part.as_bytes());
            bytes.push(0);
        }
        let a = fnv1a(&bytes, 0xcbf2_9ce4_8422_2325);
        let b = fnv1a(&bytes, 0x6c62_272e_07bb_0142);
        let hex = format!("{a:016x}{b:016x}");
        format!(
            "{{{}-{}-{}-{}-{}}}",
            &hex[0..8],
            &hex[8..12],
            &hex[12..16],
            &hex[16..20],
            &hex[20..32]
        )
    }

    /// The scenario the unit runs, checked, with `changes` applied (the
    /// parameters an importer set), or the scenario's message.
    pub fn scenario(&self, changes: &[(String, toml::Value)]) -> Result<Scenario, UnitError> {
        Scenario::from_toml_with_overrides(
            &self.scenario_text,
            "resources/scenario.toml",
            changes,
            "the FMU's parameters",
        )
        .map_err(|e| UnitError(e.to_string()))
    }
}

/// FNV-1a over `bytes` from the offset basis `basis` (64 bits).
fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    bytes.iter().fold(basis, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guid_follows_the_content() {
        let unit = Unit {
            kind: UnitKind::Plant,
            controller: None,
            scenario_text: "name = \"a\"\n".into(),
        };
        let guid = unit.guid();
        assert_eq!(guid.len(), 38);
        assert_eq!(guid, unit.clone().guid());
        let changed = Unit {
            scenario_text: "name = \"b\"\n".into(),
            ..unit.clone()
        };
        assert_ne!(changed.guid(), guid);
        let controller = Unit {
            kind: UnitKind::Controller,
            controller: Some(ControllerId::FxafcG),
            ..unit
        };
        assert_ne!(controller.guid(), guid);
    }
}
