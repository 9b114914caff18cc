//! **What one run is.** The plant and the signals around it, the
//! controllers a scenario can run, the scenario file, the runner, and what
//! a run yields. A run's data takes this way through the rooms:
//!
//! ```text
//! scenario file ─▶ scenario/ (Scenario: load, extends, overrides, checks)
//!               ─▶ runner/   (Job, continuous or sampled-data stepping)
//!               ─▶ step.rs   (StepSample: one plant step)
//!               ─▶ metrics.rs (every step)  and  trace.rs (every record interval)
//!               ─▶ response.rs (SimulationResponse)  ─▶ crate::files
//! ```
//!
//! The rooms, bottom first:
//! - the files a run reads: [`input`] (size limit, located errors);
//! - the robot and its surroundings: [`plant`], [`mujoco`] (the
//!   contact-physics plant: its settings, its generated model, MuJoCo
//!   stepped), [`friction`],
//!   [`disturbance`], [`sensor`], [`conditions`] (`[sampling]`,
//!   `[mismatch]`), [`floor`] (its friction), [`time_cache`], [`time_grid`] (what must be a whole
//!   number of steps);
//! - the path: [`spline`], [`path_reference`];
//! - the controllers a scenario can name, from the core's registry:
//!   [`controllers`];
//! - the loop: [`closed_loop`] (one ODE), [`driven_plant`] (the plant and its
//!   drives under a held torque);
//! - the scenario file: [`scenario`];
//! - a run and what it yields: [`runner`], [`step`], [`grip`] (how much of
//!   the floor's friction each wheel uses), [`trace`], [`metrics`],
//!   [`metric_columns`] (every figure as a table column), [`response`].

pub mod closed_loop;
pub mod conditions;
pub mod controllers;
pub mod disturbance;
pub mod driven_plant;
pub mod floor;
pub mod friction;
pub mod grip;
pub mod input;
pub mod metric_columns;
pub mod metrics;
pub mod mujoco;
pub mod path_reference;
pub mod plant;
pub mod response;
pub mod runner;
pub mod scenario;
pub mod sensor;
pub mod spline;
pub mod step;
pub mod time_cache;
pub mod time_grid;
pub mod trace;
