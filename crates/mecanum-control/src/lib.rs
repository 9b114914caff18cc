//! # mecanum-control
//!
//! The controller core of **mecanum**: a `no_std`, allocation-free
//! implementation of the robot model and controllers of
//!
//! > *Fixed-time observer-based adaptive fuzzy tracking control for
//! > Mecanum-wheel mobile robots with guaranteed transient performance*
//! > (FXAFC-G).
//!
//! `docs/model.md` in the repository states every equation and every choice
//! the paper leaves open; the docs cite it as `docs/model.md §n`. Equation
//! numbers `(n)` in the docs are the paper's.
//!
//! ## The model
//!
//! With pose `q = (x, y, theta)`, wheel speeds `w` (4) and `R(theta)` the
//! body-to-world rotation:
//!
//! ```text
//! qdot = R(theta) J w,      M wdot + D(t) w = tau_sat + d(t)              (10)-(15)
//! M    = J^T diag(m, m, Iz) J + I_M I4
//! ```
//!
//! Mapping the 3-D command through `tau = M J+ R(theta)^T taubar` (17) gives
//! the design model
//!
//! ```text
//! qddot = F(theta) qdot + taubar + dbar,   F(theta) = -R J M^-1 D J+ R^T   (18)
//! ```
//!
//! ## The controllers
//!
//! * [`Fxafc`] with a funnel: FXAFC-G, (24), (30)-(33); without: FXAFC.
//! * [`FxafcGs`]: FXAFC-G that keeps a hard funnel under the torque limit
//!   (an anti-windup state and a funnel that widens only while the drive
//!   saturates; not in the paper, docs/model.md §11).
//! * [`Stsmc`]: the super-twisting baseline (a reconstruction, docs/model.md §7).
//!
//! Each is a dynamic system ([`Controller`]): its state lives in a caller-owned
//! `[f64]`, its output and state derivative are pure functions. Observers
//! ([`Fxeso`], [`LinearEso`]) share one interface, [`ExtendedStateObserver`].
//!
//! ## In f64 or in f32
//!
//! Everything above computes in `f64` by default. For a single-precision
//! FPU (a Cortex-M4F) the same controllers compute in `f32`:
//! `Fxafc::paper_fxafc_g().with_precision::<f32>()` is a
//! `Controller<f32>`, with the model of (17) from [`RobotModel::cast`] and
//! its state in `[f32]`; time stays `f64` ([`real`], docs/model.md §16).
//!
//! ## Departures from the paper (docs/model.md §9)
//!
//! * Rotation convention corrected: `qdot = R(theta) qdot_r` (the paper prints the inverse).
//! * `M` derived from `J` (the printed `M` has wheels 3 and 4 swapped).
//! * `gamma_f = kappa_f = 0.1`, the fuzzy sets, and the STSMC law are project choices.
//!
//! ## Symbol table
//!
//! | paper | Rust |
//! |---|---|
//! | `L1, L2, r, Iz, I_M, m` | [`RobotParameters`] `half_length`, `half_width`, `wheel_radius`, `yaw_inertia`, `wheel_inertia`, `mass` |
//! | `J`, `J+` | [`MecanumKinematics`] `jacobian`, `pseudo_inverse` |
//! | `M`, `M_q` | [`RobotModel`] `inertia`, `world_inertia` |
//! | `F(theta) qdot` | [`RobotModel::drift`] |
//! | `eta0, eta_inf, a_eta` | [`PrescribedPerformance`] `eta0`, `eta_inf`, `decay_rate` |
//! | `z, v, sigma` | [`performance::TransformedError`] `normalised`, `transformed`, `sensitivity` |
//! | `a_1..3, b_1..3, a_4..6, b_4..6` | [`FxafcGains`] `a_position`, `b_position`, `a_velocity`, `b_velocity` |
//! | `lambda_f, gamma_f, kappa_f, psi, 2q-1` | [`FxafcGains`] `lambda_f`, `gamma_f`, `kappa_f`, `psi`, `power` |
//! | `k4, h4, kd, hd, wd, mu1, mu2, nu1, nu2` | [`Fxeso`] `k_x`, `h_x`, `k_d`, `h_d`, `w_d`, `mu1`, `mu2`, `nu1`, `nu2` |
//! | `xi(x)`, `thetahat` | [`fuzzy::BasisValues`], [`Fxafc::weights`] |
//! | `K1, K2, lambda, beta1, beta2` | [`StsmcGains`] `k1`, `k2`, `lambda`; [`LinearEso`] `beta1`, `beta2` |
//! | FXAFC-GS's `z_on, l, k, c, g` (not in the paper) | [`SaturationAwareness`] `activation`, `return_rate`, `return_gain`, `compensation_rate`, `hold_rate` |
#![no_std]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod actuator;
pub mod command_terms;
pub mod controller;
pub mod dynamics;
pub mod elementary;
pub mod error;
pub mod fuzzy;
#[cfg(feature = "serde")]
pub mod fuzzy_serde;
pub mod fxafc;
pub mod fxafc_gs;
pub mod integrate;
pub mod kinematics;
pub mod lane_math;
pub mod law_inputs;
pub mod math;
pub mod observer;
pub mod params;
pub mod performance;
pub mod pose_filter;
pub mod real;
pub mod reference;
pub mod sampled;
pub mod stsmc;
#[cfg(test)]
mod test_seed;
mod wide_loops;

/// The user guide's Rust block, compiled and run by `cargo test` (doctests).
#[cfg(doctest)]
#[doc = include_str!("../../../docs/guide.md")]
struct GuideDoctests;

pub use actuator::{Actuator, DriveCommand, SaturationMode, drive_command};
pub use command_terms::CommandTerms;
pub use controller::{
    Configurable, ControlEvaluation, Controller, FunnelSample, Measurement, StateEntry, StateIndex,
};
pub use dynamics::RobotModel;
pub use error::{ControlError, LocatedParameterError, ParameterError};
pub use fuzzy::{FuzzyBasis, MembershipSets};
pub use fxafc::{FunnelBounds, Fxafc, FxafcEvaluation, FxafcGains, FxafcParameters};
pub use fxafc_gs::{FxafcGs, FxafcGsEvaluation, SaturationAwareness};
pub use kinematics::MecanumKinematics;
pub use law_inputs::LawInputs;
pub use observer::{ExtendedStateObserver, Fxeso, LawVelocity, LinearEso, Observer, ObserverInput};
pub use params::RobotParameters;
pub use performance::PrescribedPerformance;
pub use pose_filter::PoseFilter;
pub use reference::{AnyReference, Circle, ConstantPose, Lemniscate, Reference, ReferenceSample};
pub use stsmc::{Stsmc, StsmcEvaluation, StsmcGains, StsmcParameters};

pub use nalgebra;

/// The controller registry: every controller a scenario file can name,
/// declared once, in the order of runs, tables and figure colours (the
/// paper's three in the paper's order, then this project's).
///
/// Each entry is `Variant = "name": Type`, with `Type` implementing
/// [`Configurable`] (its parameter table is the scenario's
/// `[controllers.<name>]`). Two names may share a type: FXAFC-G and FXAFC are
/// one [`Fxafc`], with and without a funnel.
///
/// The macro hands the list to `$callback!`, which the simulator uses to
/// generate its controller identity, table, dispatch and name lists
/// (`mecanum_sim::simulation::controllers`): adding a controller is its core file, a
/// line here and its scenario table.
///
/// ```
/// macro_rules! names {
///     ($($(#[$doc:meta])* $variant:ident = $name:literal: $ty:ty,)*) => {
///         [$($name),*]
///     };
/// }
/// assert_eq!(
///     mecanum_control::for_each_controller!(names),
///     ["fxafc-g", "fxafc", "stsmc", "fxafc-gs"]
/// );
/// ```
#[macro_export]
macro_rules! for_each_controller {
    ($callback:ident) => {
        $callback! {
            /// FXAFC-G: the paper's controller, with the prescribed-performance funnel.
            FxafcG = "fxafc-g": $crate::Fxafc,
            /// FXAFC: FXAFC-G without the funnel.
            Fxafc = "fxafc": $crate::Fxafc,
            /// STSMC: the observer-based super-twisting sliding-mode baseline.
            Stsmc = "stsmc": $crate::Stsmc,
            /// FXAFC-GS: FXAFC-G that keeps a hard funnel under the torque
            /// limit (not in the paper; [`mecanum_control::FxafcGs`]).
            FxafcGs = "fxafc-gs": $crate::FxafcGs,
        }
    };
}
