//! # mecanum-fmi
//!
//! The controllers of **mecanum** and the robot as FMI 2.0 Co-Simulation
//! units (FMUs), for Simulink's FMU block, OpenModelica/OMSimulator,
//! Dymola and FMPy. `mecanum fmu SCENARIO --controller NAME` and
//! `mecanum fmu SCENARIO --plant` write them; this crate is both the
//! units' shared library (its `cdylib`, the same for every FMU: what a
//! unit is lies in its `resources/`) and the code that writes them.
//!
//! The controllers are those of the paper
//!
//! > *Fixed-time observer-based adaptive fuzzy tracking control for
//! > Mecanum-wheel mobile robots with guaranteed transient performance*
//!
//! stated in the repository's `docs/model.md`.
//!
//! ## What a unit is
//!
//! * **The controller unit**: the measured pose and velocity in (and the
//!   reference, with the parameter `reference_from_inputs`), the wheel
//!   torques out, with the command, the torques before saturation, the
//!   observer's estimate, the error and the funnel. It samples at the
//!   scenario's rate on the C ABI's sampled-data step (`mecanum-ffi`),
//!   with direct feedthrough: the torques of `t_j` follow the measurement
//!   set at `t_j`. Every number of the scenario's controller table is a
//!   fixed parameter ([`parameters`]).
//! * **The plant unit**: the wheel torques in, the pose, velocity and
//!   wheel speeds out: the C ABI's plant of the scenario (its model,
//!   friction, disturbance and drives; RK4 at `simulation.dt`).
//!
//! Coupled at the scenario's sample period, the two give `mecanum run`'s
//! sampled-data trace bit for bit (`python/tests/test_fmi.py`).
//!
//! ## Why our own layer
//!
//! The crate `fmi-export` writes FMI 3.0 units, which Simulink's FMU block
//! and most importers read less widely than FMI 2.0; FMI 2.0's
//! Co-Simulation interface is 34 C functions, and the units are a thin
//! layer over the C ABI's controller and plant, so that the step is the
//! C ABI's, checked bit for bit against `mecanum run` already.
#![deny(missing_docs)]

pub mod controller_unit;
pub mod fmi2;
pub mod instance;
pub mod model_description;
pub mod package;
pub mod parameters;
pub mod plant_unit;
pub mod unit;
pub mod variables;
