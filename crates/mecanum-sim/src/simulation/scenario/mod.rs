//! Scenario files (TOML): the schema ([`Scenario`]), loading with
//! file:line:col errors ([`load`]), validation ([`validate`]) and
//! did-you-mean suggestions ([`suggest`]).
//!
//! The tables are the core types themselves (`[robot]` is a
//! [`mecanum_control::RobotParameters`], `[reference.lemniscate]` a
//! [`mecanum_control::Lemniscate`], `[controllers.fxafc-g.gains]` a
//! [`mecanum_control::FxafcGains`], ...), so a key has one name in the file,
//! in error messages and in Rust, documented once on the core field. Every
//! table refuses unknown keys. `scenarios/paper-nominal.toml` and
//! `scenarios/paper-disturbed.toml` write out every parameter.

pub mod controller_set;
pub mod extends;
pub mod horizon;
pub mod key_path;
pub mod load;
pub mod on_robot;
pub mod overrides;
pub mod schema;
pub mod suggest;
pub mod validate;

pub use crate::simulation::input::{
    MAX_FILE_BYTES, ScenarioError, key_span, key_span_in, line_column, quoted, read_input_file,
    read_limited,
};
pub use controller_set::ControllerSet;
pub use overrides::{OverrideError, parse_value};
pub use suggest::with_suggestion;

pub use schema::{InitialState, PlantSettings, Scenario, SimulationSettings};
