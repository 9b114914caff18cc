//! Ablations of FXAFC-G: the scenario's FXAFC-G with one part changed at a
//! time, to see which part does the work.
//!
//! | variant | change |
//! |---|---|
//! | `baseline` | none |
//! | `no-adaptation` | `lambda_f = 0`: the fuzzy weights stay at 0, `thetahat^T xi` vanishes |
//! | `linear-eso` | FXESO (33) replaced by the linear ESO of `[stsmc]` (the paper's `beta = 20, 100` if absent) |
//! | `no-transform` | no funnel: the error transform (20)-(21) off, with `[fxafc]`'s gains if present (FXAFC) |
//! | `observer-command` | the observer is fed the unsaturated command instead of the applied torque |
//! | `direction-preserving` | the torque vector is scaled as a whole instead of saturated per wheel |
//!
//! Every variant is a complete scenario, validated like one read from a file.

use crate::actuator::SaturationMode;
use crate::scenario::{FxafcSettings, ObserverInputSetting, ObserverSettings, Scenario};

/// One ablation: a name, what it changes, and the changed scenario.
#[derive(Clone, Debug)]
pub struct Ablation {
    /// Short name (`no-adaptation`).
    pub name: &'static str,
    /// What is changed, in words.
    pub change: String,
    /// The scenario with FXAFC-G changed.
    pub scenario: Scenario,
}

/// Why the ablations cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AblationError {
    /// The scenario has no `[fxafc_g]` table.
    #[error("the scenario has no [fxafc_g] table: ablations change FXAFC-G")]
    NoFxafcG,
    /// A variant does not validate.
    #[error("ablation `{name}` is not a valid scenario: `{key}`: {message}")]
    Invalid {
        /// The variant.
        name: &'static str,
        /// Offending key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// The baseline and the five ablations of FXAFC-G, in the order of the table above.
pub fn ablations(base: &Scenario) -> Result<Vec<Ablation>, AblationError> {
    let g = base.fxafc_g.as_ref().ok_or(AblationError::NoFxafcG)?;
    let mut out = Vec::new();
    let mut variant = |name: &'static str, change: String, edit: &dyn Fn(&mut Scenario)| {
        let mut scenario = base.clone();
        edit(&mut scenario);
        out.push(Ablation {
            name,
            change,
            scenario,
        });
    };
    variant("baseline", "none".into(), &|_| {});
    variant(
        "no-adaptation",
        format!("lambda_f = 0 (was {})", g.lambda_f),
        &|s: &mut Scenario| fxafc_g(s).lambda_f = 0.0,
    );
    let linear = base
        .stsmc
        .as_ref()
        .map(|s| s.observer)
        .filter(|o| matches!(o, ObserverSettings::Linear { .. }))
        .unwrap_or(ObserverSettings::Linear {
            beta1: 20.0,
            beta2: 100.0,
        });
    let ObserverSettings::Linear { beta1, beta2 } = linear else {
        unreachable!("filtered to linear")
    };
    variant(
        "linear-eso",
        format!("FXESO -> linear ESO, beta1 = {beta1}, beta2 = {beta2}"),
        &|s: &mut Scenario| fxafc_g(s).observer = linear,
    );
    let fxafc = base.fxafc.clone();
    let transform_change = match &fxafc {
        Some(f) => format!(
            "no funnel, a_position = {:?}, b_position = {:?} (FXAFC's gains)",
            f.a_position, f.b_position
        ),
        None => "no funnel".into(),
    };
    variant("no-transform", transform_change, &|s: &mut Scenario| {
        let g = fxafc_g(s);
        g.funnel = None;
        if let Some(f) = &fxafc {
            g.a_position = f.a_position;
            g.b_position = f.b_position;
        }
    });
    variant(
        "observer-command",
        "observer fed the unsaturated command".into(),
        &|s: &mut Scenario| fxafc_g(s).observer_input = ObserverInputSetting::Command,
    );
    variant(
        "direction-preserving",
        "torque vector scaled as a whole at the limit".into(),
        &|s: &mut Scenario| s.actuator.saturation = SaturationMode::DirectionPreserving,
    );
    for a in &out {
        a.scenario
            .validate()
            .map_err(|(key, message)| AblationError::Invalid {
                name: a.name,
                key,
                message,
            })?;
    }
    Ok(out)
}

fn fxafc_g(s: &mut Scenario) -> &mut FxafcSettings {
    s.fxafc_g.as_mut().expect("checked in ablations()")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_ablation_changes_one_part() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper-nominal.toml"
        );
        let base = Scenario::load(std::path::Path::new(path)).unwrap();
        let all = ablations(&base).unwrap();
        let names: Vec<_> = all.iter().map(|a| a.name).collect();
        assert_eq!(
            names,
            [
                "baseline",
                "no-adaptation",
                "linear-eso",
                "no-transform",
                "observer-command",
                "direction-preserving"
            ]
        );
        assert_eq!(all[0].scenario, base);
        for a in &all[1..] {
            assert_ne!(a.scenario, base, "{}", a.name);
            // Only FXAFC-G or the actuator changes.
            let mut back = a.scenario.clone();
            back.fxafc_g = base.fxafc_g.clone();
            back.actuator = base.actuator;
            assert_eq!(back, base, "{}", a.name);
        }
        assert_eq!(all[1].scenario.fxafc_g.as_ref().unwrap().lambda_f, 0.0);
        assert!(all[3].scenario.fxafc_g.as_ref().unwrap().funnel.is_none());
    }
}
