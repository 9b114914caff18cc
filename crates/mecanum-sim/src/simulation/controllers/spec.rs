//! [`ControllerSpec`]: one controller's scenario table, generated from the
//! registry ([`mecanum_control::for_each_controller`]). Each variant holds
//! the [`Configurable::Parameters`] of the controller's core type, read and
//! written by serde, and builds the controller through
//! [`Configurable::from_parameters`], the one place its parameters are checked.

use std::any::Any;

use mecanum_control::{Configurable, LocatedParameterError, PrescribedPerformance, RobotModel};
use serde::{Deserialize, Serialize};

use super::any::AnyController;
use super::id::ControllerId;

/// A problem in a controller table: the key path inside the table (e.g.
/// `observer.fxeso.k_d`; empty for the table itself) and what is wrong.
pub type LocatedProblem = (String, String);

/// `(key inside the table, message)` for a core parameter error.
fn located(e: LocatedParameterError) -> LocatedProblem {
    (e.key().to_string(), e.error.to_string())
}

macro_rules! define_controller_spec {
    ($($(#[$doc:meta])* $variant:ident = $name:literal: $ty:ty,)*) => {
        /// The scenario table of one controller (`[controllers.<name>]`):
        /// the parameters of the controller's core type.
        #[derive(Clone, Debug, PartialEq)]
        pub enum ControllerSpec {
            $($(#[$doc])* $variant(<$ty as Configurable>::Parameters),)*
        }

        impl ControllerSpec {
            /// The controller's identity.
            pub fn id(&self) -> ControllerId {
                match self {
                    $(ControllerSpec::$variant(_) => ControllerId::$variant,)*
                }
            }

            /// Reads the table of controller `id` (its body, without the name).
            pub fn deserialize_table<'de, D: serde::Deserializer<'de>>(
                id: ControllerId,
                deserializer: D,
            ) -> Result<Self, D::Error> {
                Ok(match id {
                    $(ControllerId::$variant => ControllerSpec::$variant(
                        <$ty as Configurable>::Parameters::deserialize(deserializer)?,
                    ),)*
                    ControllerId::Custom(name) => {
                        return Err(serde::de::Error::unknown_variant(name, &ControllerId::NAMES));
                    }
                })
            }

            /// Serialises the table without its name (the name is its key in `[controllers]`).
            pub fn serialize_table<S: serde::Serializer>(
                &self,
                serializer: S,
            ) -> Result<S::Ok, S::Error> {
                match self {
                    $(ControllerSpec::$variant(p) => p.serialize(serializer),)*
                }
            }

            /// The prescribed funnel, if the controller has one.
            pub fn funnel(&self) -> Option<PrescribedPerformance> {
                match self {
                    $(ControllerSpec::$variant(p) => <$ty as Configurable>::prescribed_funnel(p),)*
                }
            }

            /// What the table asks the controller to compute in (`precision`).
            pub fn precision(&self) -> mecanum_control::real::Precision {
                match self {
                    $(ControllerSpec::$variant(p) => <$ty as Configurable>::precision(p),)*
                }
            }

            /// Builds the controller on the nominal robot `model`; a problem is
            /// located by its key path inside the controller's table.
            pub fn build(&self, model: &RobotModel) -> Result<AnyController, LocatedProblem> {
                match self {
                    $(ControllerSpec::$variant(p) => <$ty as Configurable>::from_parameters(p, model)
                        .map(|c| AnyController::$variant(Box::new(c)))
                        .map_err(located),)*
                }
            }

            /// The parameters, as the type `P` if they are of that type (e.g.
            /// [`mecanum_control::FxafcParameters`] for FXAFC-G, FXAFC and
            /// FXAFC-GS): for code about one family of controllers, which
            /// passes over the others without naming them.
            pub fn parameters<P: Any>(&self) -> Option<&P> {
                match self {
                    $(ControllerSpec::$variant(p) => (p as &dyn Any).downcast_ref(),)*
                }
            }

            /// [`ControllerSpec::parameters`], to edit.
            pub fn parameters_mut<P: Any>(&mut self) -> Option<&mut P> {
                match self {
                    $(ControllerSpec::$variant(p) => (p as &mut dyn Any).downcast_mut(),)*
                }
            }
        }
    };
}

mecanum_control::for_each_controller!(define_controller_spec);

/// The defaults of every controller that has them, as a scenario's
/// `[controllers]` table would write them (`defaults.toml`).
const DEFAULTS: &str = include_str!("defaults.toml");

impl ControllerSpec {
    /// The table controller `id` takes when a scenario names it without a
    /// table of its own, or with an empty one (`defaults.toml`: the paper's
    /// gains and the project's defaults); `None` for a controller without
    /// defaults.
    pub fn default_table(id: ControllerId) -> Option<toml::Table> {
        let mut all: toml::Table = toml::from_str(DEFAULTS).expect("defaults.toml parses (tested)");
        match all.remove(id.name())? {
            toml::Value::Table(table) => Some(table),
            _ => None,
        }
    }

    /// [`ControllerSpec::default_table`] read as a specification.
    pub fn default_for(id: ControllerId) -> Option<ControllerSpec> {
        let table = ControllerSpec::default_table(id)?;
        Some(
            ControllerSpec::deserialize_table(id, toml::Value::Table(table))
                .expect("defaults.toml is valid (tested)"),
        )
    }
}

#[cfg(test)]
mod tests {
    use mecanum_control::{
        FxafcGains, FxafcParameters, Fxeso, Observer, ObserverInput, StsmcParameters,
    };

    use super::*;

    fn fxafc_g() -> FxafcParameters {
        FxafcParameters {
            gains: FxafcGains::PAPER_FXAFC_G,
            funnel: Some(PrescribedPerformance::PAPER),
            observer: Observer::FixedTime(Fxeso::default()),
            observer_input: ObserverInput::Applied,
            fuzzy: None,
            pose_filter: None,
            law_velocity: Default::default(),
            precision: Default::default(),
            saturation: None,
        }
    }

    fn model() -> RobotModel {
        RobotModel::new(mecanum_control::RobotParameters::default()).unwrap()
    }

    #[test]
    fn a_parameter_error_is_located_at_its_field() {
        let mut p = fxafc_g();
        p.observer = Observer::FixedTime(Fxeso {
            h_d: 0.0,
            ..Default::default()
        });
        let (key, message) = ControllerSpec::FxafcG(p.clone())
            .build(&model())
            .unwrap_err();
        assert_eq!(key, "observer.fxeso.h_d");
        assert!(message.contains("not Hurwitz"), "{message}");
        p.observer = Observer::FixedTime(Fxeso::default());
        p.funnel = Some(PrescribedPerformance {
            eta0: 0.001,
            ..PrescribedPerformance::PAPER
        });
        let (key, _) = ControllerSpec::FxafcG(p).build(&model()).unwrap_err();
        assert_eq!(key, "funnel.eta0");
    }

    #[test]
    fn each_family_has_its_own_table_rules() {
        let mut p = fxafc_g();
        p.saturation = Some(mecanum_control::SaturationAwareness::DEFAULT);
        let (key, message) = ControllerSpec::FxafcG(p.clone())
            .build(&model())
            .unwrap_err();
        assert_eq!(key, "saturation");
        assert!(message.contains("only [controllers.fxafc-gs]"), "{message}");
        assert!(ControllerSpec::FxafcGs(p.clone()).build(&model()).is_ok());
        p.funnel = None;
        let (key, _) = ControllerSpec::FxafcGs(p).build(&model()).unwrap_err();
        assert_eq!(key, "funnel");
    }

    #[test]
    fn parameters_are_found_by_their_type() {
        let spec = ControllerSpec::Fxafc(fxafc_g());
        assert!(spec.parameters::<FxafcParameters>().is_some());
        assert!(spec.parameters::<StsmcParameters>().is_none());
    }
}
