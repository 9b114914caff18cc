//! # mecanum-sim
//!
//! The simulator of **mecanum**, built on the `no_std` core
//! `mecanum-control`, in three layers, each importing only the ones before
//! it (checked by `tests/layers.rs`):
//!
//! 1. [`simulation`]: what one run is. A scenario file becomes a
//!    [`Scenario`]; the runner steps the closed loop and hands each plant
//!    step, as a [`simulation::step::StepSample`], to the metrics and to the
//!    trace; the run ends as a [`SimulationResponse`].
//! 2. [`files`]: what is written and read back. Every result file (the
//!    output plan of a command's directory, atomic writers, the trace as CSV
//!    and as MCAP, Markdown tables) and the robot logs a replay reads.
//! 3. [`studies`]: what is built on many runs: sweeps, tuning, ablations,
//!    the paper's claims, feasibility, the theory behind `check`, where
//!    noise goes, open-loop replay and the benchmark fixtures.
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
//! A controller of one's own runs through [`simulation::runner::simulate`]
//! with a [`simulation::runner::Job`] (see `examples/own_controller.rs`).
//! The scenario file's tables are described in [`simulation::scenario`]; the
//! equations and every project choice in the repository's `docs/model.md`.
//!
//! The names below are re-exported for users; the crate's own files name
//! each item by the module that defines it.
#![deny(missing_docs)]

pub mod files;
pub mod simulation;
pub mod studies;

pub use mecanum_control::actuator;
pub use simulation::controllers::{AnyController, ControllerId, ControllerSpec};
pub use simulation::disturbance::{Sinusoid, WheelDisturbance};
pub use simulation::friction::ViscousFriction;
pub use simulation::metrics::Metrics;
pub use simulation::plant::{Plant, PlantKind, PlantSignals};
pub use simulation::response::SimulationResponse;
pub use simulation::runner::{RunError, RunFailure, RunSettings, run_scenario, run_scenario_with};
pub use simulation::scenario::{Scenario, ScenarioError};
pub use simulation::trace::TraceSample;
