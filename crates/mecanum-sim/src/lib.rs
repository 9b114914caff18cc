//! # mecanum-sim
//!
//! The simulator of **mecanum**: plant models, friction and disturbance
//! signals, scenario files, the closed-loop runner, the response object,
//! metrics and writers. Built on the `no_std` core `mecanum-control`.
//!
//! A run in a few lines: load a scenario file ([`Scenario::load`]), run one
//! of its controllers ([`run_scenario`], or [`run_scenario_with`] with other
//! [`RunSettings`]) and read the [`SimulationResponse`]: its trace rows and
//! its [`Metrics`].
//!
//! ```no_run
//! use mecanum_sim::{ControllerId, Scenario, run_scenario};
//!
//! let scenario = Scenario::load("scenarios/paper-nominal.toml".as_ref()).unwrap();
//! let response = run_scenario(&scenario, ControllerId::FxafcG).unwrap();
//! println!("steady-state RMSE {:e}", response.metrics.overall.ss_rmse);
//! ```
//!
//! A controller of one's own runs through [`runner::simulate`] with a
//! [`runner::Job`] (see `examples/own_controller.rs`). The scenario file's
//! tables are described in [`scenario`]; the equations and every project
//! choice in the repository's `docs/model.md`.
#![deny(missing_docs)]

pub mod disturbance;
pub mod friction;
pub mod plant;

pub use disturbance::{Sinusoid, WheelDisturbance};
pub use friction::ViscousFriction;
pub use plant::{Plant, PlantKind, PlantSignals};
pub mod ablation;
pub use mecanum_control::actuator;
pub mod bench;
pub mod closed_loop;
pub mod conditions;
pub mod controllers;
pub mod driven_plant;
pub mod feasibility;
pub mod input;
#[cfg(feature = "mcap")]
pub mod mcap_trace;
pub mod metric_columns;
pub mod metrics;
pub mod noise_gain;
pub mod path_reference;
pub mod response;
#[cfg(feature = "mcap")]
pub mod robot_log;
pub mod runner;
pub mod scenario;

pub use controllers::{AnyController, ControllerId, ControllerSpec};
pub use metrics::Metrics;
pub use response::{SimulationResponse, TraceSample};
pub use runner::{RunError, RunFailure, RunSettings, run_scenario, run_scenario_with};
pub use scenario::{Scenario, ScenarioError};
pub mod claims;
pub mod replay;
pub mod sensor;
pub mod spline;
pub mod sweep;
pub mod table;
pub mod theory;
pub mod time_cache;
pub mod trace_file;
#[cfg(feature = "tune")]
pub mod tune;
pub mod writers;
