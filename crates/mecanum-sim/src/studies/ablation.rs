//! Ablations of FXAFC-G: the scenario's FXAFC-G with one part changed at a
//! time, to see which part does the work.
//!
//! | variant | change |
//! |---|---|
//! | `baseline` | none |
//! | `no-adaptation` | `lambda_f = 0`: the fuzzy weights stay at 0, `thetahat^T xi` vanishes |
//! | `linear-eso` | FXESO (33) replaced by the linear ESO of `[controllers.stsmc]` (the paper's `beta = 20, 100` if absent) |
//! | `no-transform` | no funnel: the error transform (20)-(21) off, with `[controllers.fxafc]`'s gains if present (FXAFC) |
//! | `observer-command` | the observer is fed the unsaturated command instead of the applied torque |
//! | `pose-filter` | the law reads a complementary-filtered pose ([`POSE_FILTER_BANDWIDTH`]; `no-pose-filter` if the scenario has one) |
//! | `observer-velocity` | the law reads the observer's velocity `xhat` (`measured-velocity` if the scenario's does) |
//! | `filtered-inputs` | both, the filter at [`FILTERED_INPUTS_BANDWIDTH`] integrating `xhat`: the deploy configurations' inputs |
//! | `direction-preserving` | the torque vector is scaled as a whole instead of saturated per wheel |
//!
//! A scenario with a `[controllers.fxafc-gs]` table gets two rows more, run
//! with their own controller:
//!
//! | variant | change |
//! |---|---|
//! | `saturation-aware` | FXAFC-GS as configured |
//! | `saturation-aware-off` | FXAFC-GS's table run as FXAFC-G: no anti-windup state, no widening |
//!
//! Every variant is a complete scenario, validated like one read from a file.

use mecanum_control::{
    FxafcParameters, LawVelocity, LinearEso, Observer, ObserverInput, PoseFilter, StsmcParameters,
};

use crate::simulation::controllers::{ControllerId, ControllerSpec};
use crate::simulation::scenario::Scenario;
use mecanum_control::actuator::SaturationMode;

/// One ablation: a name, what it changes, and the changed scenario.
#[derive(Clone, Debug)]
pub struct Ablation {
    /// Short name (`no-adaptation`).
    pub name: &'static str,
    /// What is changed, in words.
    pub change: String,
    /// The controller the variant runs.
    pub controller: ControllerId,
    /// The scenario with FXAFC-G changed.
    pub scenario: Scenario,
}

/// Why the ablations cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AblationError {
    /// The scenario has no `[controllers.fxafc-g]` table.
    #[error("the scenario has no [controllers.fxafc-g] table: ablations change FXAFC-G")]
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

/// The baseline and the five ablations of FXAFC-G, then FXAFC-GS with and
/// without its saturation awareness if the scenario configures it, in the
/// order of the table above; each validated like a file.
pub fn ablations(base: &Scenario) -> Result<Vec<Ablation>, AblationError> {
    let mut out = fxafc_g_variants(base)?;
    out.extend(saturation_aware_variants(base));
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

/// A variant of `base` run with `controller`: `edit` applied to a copy.
fn variant(
    base: &Scenario,
    name: &'static str,
    controller: ControllerId,
    change: String,
    edit: impl Fn(&mut Scenario),
) -> Ablation {
    let mut scenario = base.clone();
    edit(&mut scenario);
    Ablation {
        name,
        change,
        controller,
        scenario,
    }
}

/// The bandwidth of the pose filter the ablation switches on, rad/s
/// ([`PoseFilter`]): well below a 1 kHz sampling rate, above the funnel's
/// decay rate.
pub const POSE_FILTER_BANDWIDTH: f64 = 20.0;

/// The bandwidth of the `filtered-inputs` row's pose filter, rad/s: the
/// deploy configurations' filter, which integrates the observer's velocity.
pub const FILTERED_INPUTS_BANDWIDTH: f64 = 2.0;

/// The baseline and FXAFC-G with one part changed at a time.
fn fxafc_g_variants(base: &Scenario) -> Result<Vec<Ablation>, AblationError> {
    let g = fxafc_spec(base, ControllerId::FxafcG).ok_or(AblationError::NoFxafcG)?;
    let of_g = |name, change, edit: &dyn Fn(&mut Scenario)| {
        variant(base, name, ControllerId::FxafcG, change, edit)
    };
    let stsmc = base
        .controllers
        .get(ControllerId::Stsmc)
        .and_then(ControllerSpec::parameters::<StsmcParameters>);
    let linear = match stsmc.map(|s| s.observer) {
        Some(Observer::Linear(eso)) => eso,
        _ => LinearEso::PAPER,
    };
    let LinearEso { beta1, beta2 } = linear;
    let fxafc = fxafc_spec(base, ControllerId::Fxafc).map(|f| f.gains);
    let transform_change = match &fxafc {
        Some(f) => format!(
            "no funnel, a_position = {:?}, b_position = {:?} (FXAFC's gains)",
            f.a_position, f.b_position
        ),
        None => "no funnel".into(),
    };
    Ok(vec![
        of_g("baseline", "none".into(), &|_| {}),
        of_g(
            "no-adaptation",
            format!("lambda_f = 0 (was {})", g.gains.lambda_f),
            &|s| fxafc_g(s).gains.lambda_f = 0.0,
        ),
        of_g(
            "linear-eso",
            format!("FXESO -> linear ESO, beta1 = {beta1}, beta2 = {beta2}"),
            &|s| fxafc_g(s).observer = Observer::Linear(linear),
        ),
        of_g("no-transform", transform_change, &|s| {
            let g = fxafc_g(s);
            g.funnel = None;
            if let Some(f) = &fxafc {
                g.gains.a_position = f.a_position;
                g.gains.b_position = f.b_position;
            }
        }),
        of_g(
            "observer-command",
            "observer fed the unsaturated command".into(),
            &|s| fxafc_g(s).observer_input = ObserverInput::Command,
        ),
        match g.pose_filter {
            None => of_g(
                "pose-filter",
                format!("complementary pose filter, bandwidth = {POSE_FILTER_BANDWIDTH} rad/s"),
                &|s| {
                    fxafc_g(s).pose_filter = Some(PoseFilter {
                        velocity: Default::default(),
                        bandwidth: POSE_FILTER_BANDWIDTH,
                    })
                },
            ),
            Some(f) => of_g(
                "no-pose-filter",
                format!(
                    "the measured pose (was a pose filter of {} rad/s)",
                    f.bandwidth
                ),
                &|s| fxafc_g(s).pose_filter = None,
            ),
        },
        match g.law_velocity {
            LawVelocity::Measured => of_g(
                "observer-velocity",
                "the law reads the observer's velocity xhat".into(),
                &|s| fxafc_g(s).law_velocity = LawVelocity::Observer,
            ),
            LawVelocity::Observer => of_g(
                "measured-velocity",
                "the law reads the measured velocity (was the observer's)".into(),
                &|s| fxafc_g(s).law_velocity = LawVelocity::Measured,
            ),
        },
        of_g(
            "filtered-inputs",
            format!(
                "pose filter of {FILTERED_INPUTS_BANDWIDTH} rad/s integrating xhat, the law reading xhat"
            ),
            &|s| {
                let g = fxafc_g(s);
                g.pose_filter = Some(PoseFilter {
                    bandwidth: FILTERED_INPUTS_BANDWIDTH,
                    velocity: LawVelocity::Observer,
                });
                g.law_velocity = LawVelocity::Observer;
            },
        ),
        of_g(
            "direction-preserving",
            "torque vector scaled as a whole at the limit".into(),
            &|s| s.actuator.saturation = SaturationMode::DirectionPreserving,
        ),
    ])
}

/// FXAFC-GS as configured, and its table run as FXAFC-G; none if the
/// scenario has no FXAFC-GS table.
fn saturation_aware_variants(base: &Scenario) -> Vec<Ablation> {
    let Some(gs) = fxafc_spec(base, ControllerId::FxafcGs).cloned() else {
        return Vec::new();
    };
    vec![
        variant(
            base,
            "saturation-aware",
            ControllerId::FxafcGs,
            "FXAFC-GS as configured".into(),
            |_| {},
        ),
        variant(
            base,
            "saturation-aware-off",
            ControllerId::FxafcG,
            "FXAFC-GS's table run as FXAFC-G (no anti-windup, no widening)".into(),
            |s| {
                let mut spec = gs.clone();
                spec.saturation = None;
                s.controllers.insert(ControllerSpec::FxafcG(spec));
            },
        ),
    ]
}

/// The FXAFC-family table of controller `id`, if the scenario has it.
fn fxafc_spec(s: &Scenario, id: ControllerId) -> Option<&FxafcParameters> {
    s.controllers.get(id)?.parameters()
}

fn fxafc_g(s: &mut Scenario) -> &mut FxafcParameters {
    s.controllers
        .get_mut(ControllerId::FxafcG)
        .and_then(ControllerSpec::parameters_mut)
        .expect("checked in ablations()")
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
                "pose-filter",
                "observer-velocity",
                "filtered-inputs",
                "direction-preserving"
            ]
        );
        assert_eq!(all[0].scenario, base);
        for a in &all[1..] {
            assert_ne!(a.scenario, base, "{}", a.name);
            // Only FXAFC-G or the actuator changes.
            let mut back = a.scenario.clone();
            back.controllers = base.controllers.clone();
            back.actuator = base.actuator;
            assert_eq!(back, base, "{}", a.name);
        }
        let g = |i: usize| fxafc_spec(&all[i].scenario, ControllerId::FxafcG).unwrap();
        assert_eq!(g(1).gains.lambda_f, 0.0);
        assert!(g(3).funnel.is_none());
        assert_eq!(
            g(5).pose_filter.map(|f| f.bandwidth),
            Some(POSE_FILTER_BANDWIDTH)
        );
        assert_eq!(g(6).law_velocity, LawVelocity::Observer);
    }

    #[test]
    fn a_scenario_with_fxafc_gs_gets_its_saturation_aware_rows() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/beyond/rigid-body-nominal.toml"
        );
        let base = Scenario::load(std::path::Path::new(path)).unwrap();
        let all = ablations(&base).unwrap();
        let tail: Vec<_> = all[9..].iter().map(|a| (a.name, a.controller)).collect();
        assert_eq!(
            tail,
            [
                ("saturation-aware", ControllerId::FxafcGs),
                ("saturation-aware-off", ControllerId::FxafcG)
            ]
        );
        assert!(
            all[..9]
                .iter()
                .all(|a| a.controller == ControllerId::FxafcG)
        );
        // "Off" is FXAFC-GS's own table without its saturation table.
        let mut gs = fxafc_spec(&base, ControllerId::FxafcGs).unwrap().clone();
        assert!(gs.saturation.is_some());
        gs.saturation = None;
        assert_eq!(
            fxafc_spec(&all[8].scenario, ControllerId::FxafcG),
            Some(&gs)
        );
    }
}
