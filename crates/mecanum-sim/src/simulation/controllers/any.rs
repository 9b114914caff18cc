//! [`AnyController`]: a built controller of any kind, generated from the
//! registry ([`mecanum_control::for_each_controller`]), with
//! [`AnyController::dispatch`] to hand the concrete controller to generic
//! code and [`AnyEvaluation`] for callers that want one type.

use mecanum_control::{
    Configurable, ControlError, ControlEvaluation, Controller, FunnelSample, Measurement,
    ReferenceSample,
};
use nalgebra::Vector3;

/// Work that is generic over the controller type: [`AnyController::dispatch`]
/// calls it with the concrete controller, so a whole run is compiled for
/// that type (no dispatch per evaluation, and each controller's own,
/// smaller, evaluation type).
pub trait WithController {
    /// What the work returns.
    type Output;
    /// Does the work with the concrete controller.
    fn call<C: Configurable>(self, controller: &C) -> Self::Output;
}

macro_rules! define_any_controller {
    ($($(#[$doc:meta])* $variant:ident = $name:literal: $ty:ty,)*) => {
        /// A built controller of any kind: one variant per registry entry.
        #[derive(Clone, Debug)]
        pub enum AnyController {
            $($(#[$doc])* $variant(Box<$ty>),)*
        }

        /// The evaluation of an [`AnyController`].
        // Boxing the large variant would allocate at every evaluation; the value
        // lives on the stack for one RK4 stage (or one sample), so its size is cheap.
        #[allow(clippy::large_enum_variant)]
        #[derive(Clone, Copy, Debug)]
        pub enum AnyEvaluation {
            $($(#[$doc])* $variant(<$ty as Controller>::Evaluation),)*
        }

        impl AnyController {
            /// Calls `work` with the concrete controller inside.
            #[inline]
            pub fn dispatch<W: WithController>(&self, work: W) -> W::Output {
                match self {
                    $(AnyController::$variant(c) => work.call(c.as_ref()),)*
                }
            }
        }

        impl ControlEvaluation for AnyEvaluation {
            #[inline]
            fn command(&self) -> Vector3<f64> {
                match self {
                    $(AnyEvaluation::$variant(e) => e.command(),)*
                }
            }

            #[inline]
            fn disturbance_estimate(&self) -> Vector3<f64> {
                match self {
                    $(AnyEvaluation::$variant(e) => e.disturbance_estimate(),)*
                }
            }

            #[inline]
            fn funnel(&self) -> Option<FunnelSample> {
                match self {
                    $(AnyEvaluation::$variant(e) => e.funnel(),)*
                }
            }
        }

        impl Controller for AnyController {
            type Evaluation = AnyEvaluation;

            fn state_dimension(&self) -> usize {
                match self {
                    $(AnyController::$variant(c) => c.state_dimension(),)*
                }
            }

            fn state_entry(&self, index: usize) -> mecanum_control::controller::StateEntry {
                match self {
                    $(AnyController::$variant(c) => c.state_entry(index),)*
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
                    $(AnyController::$variant(c) => c.initialize(t0, reference, measurement, state),)*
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
                    $(AnyController::$variant(c) => c
                        .evaluate(t, state, reference, measurement)
                        .map(AnyEvaluation::$variant),)*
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
                    $((AnyController::$variant(c), AnyEvaluation::$variant(e)) => {
                        c.state_derivative(t, state, e, measurement, applied_input, state_derivative)
                    })*
                    // An evaluation is only ever made by the controller it is given
                    // back to (the runner holds them together).
                    #[allow(unreachable_patterns)]
                    _ => unreachable!("an evaluation given to another kind of controller"),
                }
            }
        }
    };
}

mecanum_control::for_each_controller!(define_any_controller);
