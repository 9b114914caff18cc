//! The controllers a scenario can run: their identities ([`ControllerId`]),
//! their scenario-file tables ([`ControllerSpec`]) and the controller built
//! from one ([`AnyController`], which implements
//! [`Controller`] by dispatch, as [`mecanum_control::Observer`] does for observers).
//!
//! Each controller is one table under `[controllers]`, named by its id:
//!
//! ```toml
//! [controllers.fxafc-g]          # FXAFC-G
//! observer_input = "applied"
//! [controllers.fxafc-g.gains]    # mecanum_control::FxafcGains
//! a_position = [2.0, 2.0, 2.0]
//! # ...
//! [controllers.fxafc-g.funnel]   # mecanum_control::PrescribedPerformance
//! [controllers.fxafc-g.observer.fxeso]
//! [controllers.fxafc-g.fuzzy]
//! ```
//!
//! The tables' fields are the core types' fields: their names, units and the
//! paper's symbols are documented once, on the core types.
//!
//! Adding a controller touches this file (a [`ControllerId`] variant with its
//! name, a [`ControllerSpec`] variant with its arms, an [`AnyController`] and
//! [`AnyEvaluation`] variant with theirs),
//! the controller's core file, and the scenario files that configure it.

use std::fmt;
use std::str::FromStr;

use mecanum_control::{
    ControlError, ControlEvaluation, Controller, FunnelSample, FuzzyBasis, Fxafc, FxafcEvaluation,
    FxafcGains, FxafcGs, FxafcGsEvaluation, Measurement, Observer, ObserverInput, ParameterError,
    PrescribedPerformance, ReferenceSample, RobotModel, SaturationAwareness, Stsmc,
    StsmcEvaluation, StsmcGains,
};
use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Which controller: the identity used on the command line (`--controller
/// fxafc-g`), as the key of its scenario table (`[controllers.fxafc-g]`), in
/// sweep files, result files and figures.
///
/// [`ControllerId::Custom`] names a controller of the caller's own, run
/// through [`crate::runner::simulate`]; it has no scenario table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerId {
    /// FXAFC-G: the paper's controller, with the prescribed-performance funnel.
    FxafcG,
    /// FXAFC: FXAFC-G without the funnel.
    Fxafc,
    /// STSMC: the observer-based super-twisting sliding-mode baseline.
    Stsmc,
    /// FXAFC-GS: FXAFC-G that keeps a hard funnel under the torque limit
    /// (not in the paper; [`mecanum_control::FxafcGs`]).
    FxafcGs,
    /// A controller of the caller's own, by its name (used in file names:
    /// letters, digits, `-` and `_`).
    Custom(&'static str),
}

impl ControllerId {
    /// Every controller with a scenario table: the paper's three in the
    /// paper's order, then this project's (the order of runs and tables).
    pub const ALL: [ControllerId; 4] = [
        ControllerId::FxafcG,
        ControllerId::Fxafc,
        ControllerId::Stsmc,
        ControllerId::FxafcGs,
    ];

    /// The names of [`ControllerId::ALL`].
    pub const NAMES: &'static [&'static str] = &["fxafc-g", "fxafc", "stsmc", "fxafc-gs"];

    /// `fxafc-g`, `fxafc`, `stsmc`, `fxafc-gs`, or a custom controller's name.
    pub fn name(self) -> &'static str {
        match self {
            ControllerId::FxafcG => "fxafc-g",
            ControllerId::Fxafc => "fxafc",
            ControllerId::Stsmc => "stsmc",
            ControllerId::FxafcGs => "fxafc-gs",
            ControllerId::Custom(name) => name,
        }
    }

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
                    .map_err(|_| E::unknown_variant(v, ControllerId::NAMES))
            }
        }
        d.deserialize_identifier(NameVisitor)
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

/// A problem in a controller table: the key path inside the table (e.g.
/// `observer.fxeso.k_d`) and what is wrong.
pub type LocatedProblem = (String, String);

/// The scenario table of one controller.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerSpec {
    /// `[controllers.fxafc-g]`.
    FxafcG(FxafcSpec),
    /// `[controllers.fxafc]`: as FXAFC-G, normally without a funnel.
    Fxafc(FxafcSpec),
    /// `[controllers.stsmc]`.
    Stsmc(StsmcSpec),
    /// `[controllers.fxafc-gs]`: as FXAFC-G, with a `saturation` table.
    FxafcGs(FxafcSpec),
}

/// FXAFC-G / FXAFC: everything [`Fxafc::new`] takes. Paper: Eqs. (24), (30)-(33), Table 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FxafcSpec {
    /// The gains.
    pub gains: FxafcGains,
    /// The funnel (8), the same on the three axes; absent = no transform (FXAFC).
    #[serde(default)]
    pub funnel: Option<PrescribedPerformance>,
    /// The observer (the paper's: the FXESO (33)).
    pub observer: Observer,
    /// Which input the observer is fed (default `applied`).
    #[serde(default)]
    pub observer_input: ObserverInput,
    /// The fuzzy sets (default 3 per input at {-1, 0, 1}, spread 1: 81 rules).
    #[serde(default)]
    pub fuzzy: Option<FuzzyBasis>,
    /// FXAFC-GS only: its saturation awareness (default
    /// [`SaturationAwareness::DEFAULT`]); refused in the other tables.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<SaturationAwareness>,
}

/// STSMC: everything [`Stsmc::new`] takes besides the robot model (the
/// scenario's `[robot]`). See `docs/model.md`, "STSMC".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StsmcSpec {
    /// The gains.
    pub gains: StsmcGains,
    /// `D0`: the friction STSMC assumes per wheel, N m s/rad.
    pub nominal_friction: [f64; 4],
    /// The observer (the paper's: linear, `beta = 20, 100`).
    pub observer: Observer,
    /// Which input the observer is fed (default `applied`).
    #[serde(default)]
    pub observer_input: ObserverInput,
}

impl ControllerSpec {
    /// The controller's identity.
    pub fn id(&self) -> ControllerId {
        match self {
            ControllerSpec::FxafcG(_) => ControllerId::FxafcG,
            ControllerSpec::Fxafc(_) => ControllerId::Fxafc,
            ControllerSpec::Stsmc(_) => ControllerId::Stsmc,
            ControllerSpec::FxafcGs(_) => ControllerId::FxafcGs,
        }
    }

    /// Reads the table of controller `id` (its body, without the name).
    pub fn deserialize_table<'de, D: serde::Deserializer<'de>>(
        id: ControllerId,
        deserializer: D,
    ) -> Result<Self, D::Error> {
        Ok(match id {
            ControllerId::Custom(name) => {
                return Err(serde::de::Error::unknown_variant(name, ControllerId::NAMES));
            }
            ControllerId::FxafcG => ControllerSpec::FxafcG(FxafcSpec::deserialize(deserializer)?),
            ControllerId::Fxafc => ControllerSpec::Fxafc(FxafcSpec::deserialize(deserializer)?),
            ControllerId::Stsmc => ControllerSpec::Stsmc(StsmcSpec::deserialize(deserializer)?),
            ControllerId::FxafcGs => ControllerSpec::FxafcGs(FxafcSpec::deserialize(deserializer)?),
        })
    }

    /// Serialises the table without its name (the name is its key in `[controllers]`).
    pub fn serialize_table<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ControllerSpec::FxafcG(s) | ControllerSpec::Fxafc(s) | ControllerSpec::FxafcGs(s) => {
                s.serialize(serializer)
            }
            ControllerSpec::Stsmc(s) => s.serialize(serializer),
        }
    }

    /// The prescribed funnel, if the controller has one.
    pub fn funnel(&self) -> Option<PrescribedPerformance> {
        match self {
            ControllerSpec::FxafcG(s) | ControllerSpec::Fxafc(s) | ControllerSpec::FxafcGs(s) => {
                s.funnel
            }
            ControllerSpec::Stsmc(_) => None,
        }
    }

    /// Builds the controller on the nominal robot `model`; a problem is
    /// located by its key path inside the controller's table.
    pub fn build(&self, model: &RobotModel) -> Result<AnyController, LocatedProblem> {
        match self {
            ControllerSpec::FxafcG(s) | ControllerSpec::Fxafc(s) => {
                s.refuse_saturation()?;
                s.build().map(|c| AnyController::Fxafc(Box::new(c)))
            }
            ControllerSpec::FxafcGs(s) => s
                .build_saturation_aware()
                .map(|c| AnyController::FxafcGs(Box::new(c))),
            ControllerSpec::Stsmc(s) => s.build(model).map(|c| AnyController::Stsmc(Box::new(c))),
        }
    }
}

/// `(prefix.field, message)` for a core parameter error found in the part of
/// a table at `prefix` (`gains`, `funnel`, `observer.fxeso`, ...).
fn located(prefix: &str, e: ParameterError) -> LocatedProblem {
    let key = match e.field() {
        Some(field) => format!("{prefix}.{field}"),
        None => prefix.to_string(),
    };
    (key, e.to_string())
}

/// The key of an observer's table: `observer.fxeso` or `observer.linear`.
fn observer_key(o: &Observer) -> &'static str {
    match o {
        Observer::FixedTime(_) => "observer.fxeso",
        Observer::Linear(_) => "observer.linear",
    }
}

impl FxafcSpec {
    /// The controller, each part checked at its own key.
    pub fn build(&self) -> Result<Fxafc, LocatedProblem> {
        use mecanum_control::ExtendedStateObserver;
        self.gains.validate().map_err(|e| located("gains", e))?;
        if let Some(f) = &self.funnel {
            f.validate().map_err(|e| located("funnel", e))?;
        }
        self.observer
            .validate()
            .map_err(|e| located(observer_key(&self.observer), e))?;
        Fxafc::new(
            self.gains,
            self.funnel.map(|f| [f; 3]),
            self.fuzzy.unwrap_or_default(),
            self.observer,
            self.observer_input,
        )
        .map_err(|e| located("", e))
    }
}

impl FxafcSpec {
    /// FXAFC-GS: the FXAFC-G of this table with its saturation awareness;
    /// the funnel is required.
    pub fn build_saturation_aware(&self) -> Result<FxafcGs, LocatedProblem> {
        let fxafc_g = self.build()?;
        let Some(funnel) = self.funnel else {
            return Err((
                "funnel".into(),
                "FXAFC-GS needs a `funnel` table: the funnel it keeps".into(),
            ));
        };
        let awareness = self.saturation.unwrap_or_default();
        awareness.validate().map_err(|e| located("saturation", e))?;
        FxafcGs::new(
            *fxafc_g.gains(),
            [funnel; 3],
            *fxafc_g.basis(),
            self.observer,
            self.observer_input,
            awareness,
        )
        .map_err(|e| located("", e))
    }

    /// Fails if a table other than `[controllers.fxafc-gs]` has a `saturation` table.
    fn refuse_saturation(&self) -> Result<(), LocatedProblem> {
        match self.saturation {
            None => Ok(()),
            Some(_) => Err((
                "saturation".into(),
                "only [controllers.fxafc-gs] takes a `saturation` table".into(),
            )),
        }
    }
}

impl StsmcSpec {
    /// The controller on the nominal robot `model`, each part checked at its own key.
    pub fn build(&self, model: &RobotModel) -> Result<Stsmc, LocatedProblem> {
        use mecanum_control::ExtendedStateObserver;
        self.gains.validate().map_err(|e| located("gains", e))?;
        for (i, d) in self.nominal_friction.iter().enumerate() {
            if !(d.is_finite() && *d >= 0.0) {
                return Err((
                    "nominal_friction".into(),
                    format!(
                        "entry {} must be a finite number >= 0, got {}",
                        i + 1,
                        mecanum_control::error::Num(*d)
                    ),
                ));
            }
        }
        self.observer
            .validate()
            .map_err(|e| located(observer_key(&self.observer), e))?;
        Stsmc::new(
            self.gains,
            self.observer,
            self.observer_input,
            *model,
            Vector4::from(self.nominal_friction),
        )
        .map_err(|e| located("", e))
    }
}

/// A built controller of any kind.
#[derive(Clone, Debug)]
pub enum AnyController {
    /// FXAFC-G or FXAFC.
    Fxafc(Box<Fxafc>),
    /// STSMC.
    Stsmc(Box<Stsmc>),
    /// FXAFC-GS.
    FxafcGs(Box<FxafcGs>),
}

/// Work that is generic over the controller type: [`AnyController::dispatch`]
/// calls it with the concrete controller, so a whole run is compiled for
/// that type (no dispatch per evaluation, and each controller's own,
/// smaller, evaluation type).
pub trait WithController {
    /// What the work returns.
    type Output;
    /// Does the work with the concrete controller.
    fn call<C: Controller>(self, controller: &C) -> Self::Output;
}

impl AnyController {
    /// Calls `work` with the concrete controller inside.
    #[inline]
    pub fn dispatch<W: WithController>(&self, work: W) -> W::Output {
        match self {
            AnyController::Fxafc(c) => work.call(c.as_ref()),
            AnyController::Stsmc(c) => work.call(c.as_ref()),
            AnyController::FxafcGs(c) => work.call(c.as_ref()),
        }
    }
}

/// The evaluation of an [`AnyController`].
// Boxing the large variant would allocate at every evaluation; the value
// lives on the stack for one RK4 stage (or one sample), so its size is cheap.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum AnyEvaluation {
    /// FXAFC-G or FXAFC.
    Fxafc(FxafcEvaluation),
    /// STSMC.
    Stsmc(StsmcEvaluation),
    /// FXAFC-GS.
    FxafcGs(FxafcGsEvaluation),
}

impl ControlEvaluation for AnyEvaluation {
    #[inline]
    fn command(&self) -> Vector3<f64> {
        match self {
            AnyEvaluation::Fxafc(e) => e.command(),
            AnyEvaluation::Stsmc(e) => e.command(),
            AnyEvaluation::FxafcGs(e) => e.command(),
        }
    }

    #[inline]
    fn disturbance_estimate(&self) -> Vector3<f64> {
        match self {
            AnyEvaluation::Fxafc(e) => e.disturbance_estimate(),
            AnyEvaluation::Stsmc(e) => e.disturbance_estimate(),
            AnyEvaluation::FxafcGs(e) => e.disturbance_estimate(),
        }
    }

    #[inline]
    fn funnel(&self) -> Option<FunnelSample> {
        match self {
            AnyEvaluation::Fxafc(e) => e.funnel(),
            AnyEvaluation::Stsmc(e) => e.funnel(),
            AnyEvaluation::FxafcGs(e) => e.funnel(),
        }
    }
}

impl Controller for AnyController {
    type Evaluation = AnyEvaluation;

    fn state_dimension(&self) -> usize {
        match self {
            AnyController::Fxafc(c) => c.state_dimension(),
            AnyController::Stsmc(c) => c.state_dimension(),
            AnyController::FxafcGs(c) => c.state_dimension(),
        }
    }

    fn state_entry(&self, index: usize) -> mecanum_control::controller::StateEntry {
        match self {
            AnyController::Fxafc(c) => c.state_entry(index),
            AnyController::Stsmc(c) => c.state_entry(index),
            AnyController::FxafcGs(c) => c.state_entry(index),
        }
    }

    fn initialize(
        &self,
        t0: f64,
        reference: &ReferenceSample,
        measurement: &Measurement,
        state: &mut [f64],
    ) -> Result<(), ControlError> {
        match self {
            AnyController::Fxafc(c) => c.initialize(t0, reference, measurement, state),
            AnyController::Stsmc(c) => c.initialize(t0, reference, measurement, state),
            AnyController::FxafcGs(c) => c.initialize(t0, reference, measurement, state),
        }
    }

    #[inline]
    fn evaluate(
        &self,
        t: f64,
        state: &[f64],
        reference: &ReferenceSample,
        measurement: &Measurement,
    ) -> Result<AnyEvaluation, ControlError> {
        match self {
            AnyController::Fxafc(c) => c
                .evaluate(t, state, reference, measurement)
                .map(AnyEvaluation::Fxafc),
            AnyController::Stsmc(c) => c
                .evaluate(t, state, reference, measurement)
                .map(AnyEvaluation::Stsmc),
            AnyController::FxafcGs(c) => c
                .evaluate(t, state, reference, measurement)
                .map(AnyEvaluation::FxafcGs),
        }
    }

    #[inline]
    fn state_derivative(
        &self,
        t: f64,
        state: &[f64],
        evaluation: &AnyEvaluation,
        measurement: &Measurement,
        applied_input: &Vector3<f64>,
        state_derivative: &mut [f64],
    ) {
        match (self, evaluation) {
            (AnyController::Fxafc(c), AnyEvaluation::Fxafc(e)) => {
                c.state_derivative(t, state, e, measurement, applied_input, state_derivative)
            }
            (AnyController::Stsmc(c), AnyEvaluation::Stsmc(e)) => {
                c.state_derivative(t, state, e, measurement, applied_input, state_derivative)
            }
            (AnyController::FxafcGs(c), AnyEvaluation::FxafcGs(e)) => {
                c.state_derivative(t, state, e, measurement, applied_input, state_derivative)
            }
            // An evaluation is only ever made by the controller it is given
            // back to (the runner holds them together).
            _ => unreachable!("an evaluation given to another kind of controller"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for id in ControllerId::ALL {
            assert_eq!(id.name().parse::<ControllerId>(), Ok(id));
            assert_eq!(id.to_string(), id.name());
        }
        let e = "pid".parse::<ControllerId>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown controller \"pid\"; choose fxafc-g, fxafc, stsmc or fxafc-gs"
        );
        // A custom controller has a name but no scenario table to parse.
        assert!("mine".parse::<ControllerId>().is_err());
        assert_eq!(
            ControllerId::Custom("mine").index(),
            ControllerId::ALL.len()
        );
    }

    #[test]
    fn a_parameter_error_is_located_at_its_field() {
        let spec = FxafcSpec {
            gains: FxafcGains::PAPER_FXAFC_G,
            funnel: Some(PrescribedPerformance::PAPER),
            observer: Observer::FixedTime(mecanum_control::Fxeso {
                h_d: 0.0,
                ..Default::default()
            }),
            observer_input: ObserverInput::Applied,
            fuzzy: None,
            saturation: None,
        };
        let (key, message) = spec.build().unwrap_err();
        assert_eq!(key, "observer.fxeso.h_d");
        assert!(message.contains("not Hurwitz"), "{message}");
        let spec = FxafcSpec {
            funnel: Some(PrescribedPerformance {
                eta0: 0.001,
                ..PrescribedPerformance::PAPER
            }),
            observer: Observer::FixedTime(Default::default()),
            ..spec
        };
        assert_eq!(spec.build().unwrap_err().0, "funnel.eta0");
    }
}
