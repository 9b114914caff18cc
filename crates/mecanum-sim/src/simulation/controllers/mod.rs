//! The controllers a scenario can run, generated from the one registry
//! ([`mecanum_control::for_each_controller`]): their identities
//! ([`ControllerId`], `id.rs`), their scenario-file tables
//! ([`ControllerSpec`], `spec.rs`) and the controller built from one
//! ([`AnyController`], `any.rs`, which implements [`mecanum_control::Controller`]
//! by dispatch, as [`mecanum_control::Observer`] does for observers).
//!
//! Each controller is one table under `[controllers]`, named by its id:
//!
//! ```toml
//! [controllers.fxafc-g]          # mecanum_control::FxafcParameters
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
//! paper's symbols are documented once, on the core types. Nothing in this
//! module names a controller: the three files expand the registry's list.

mod any;
mod id;
mod spec;

pub use any::{AnyController, AnyEvaluation, WithController};
pub use id::{ControllerId, UnknownController};
pub use spec::{ControllerSpec, LocatedProblem};
