//! The MuJoCo plant: a robot whose wheels are rollers touching a floor,
//! simulated by MuJoCo's contact physics instead of the project's equations.
//!
//! - [`settings`]: the `[plant.mujoco]` table;
//! - [`mjcf`]: the MuJoCo model generated from the scenario's robot (built
//!   without MuJoCo: `mecanum show --mjcf` works in every build);
//! - `engine` (with the `mujoco` cargo feature): MuJoCo loaded and stepped.
//!
//! The runner steps it in `simulation::runner::contact` (with the feature).

#[cfg(feature = "mujoco")]
pub mod engine;
pub mod mjcf;
pub mod settings;

/// Whether this build has the MuJoCo plant, and if not, how to get it.
pub fn availability() -> Result<(), &'static str> {
    if cfg!(feature = "mujoco") {
        Ok(())
    } else {
        Err(UNAVAILABLE)
    }
}

/// What a build without the `mujoco` feature says when asked to run the MuJoCo plant.
pub const UNAVAILABLE: &str = "this build of mecanum has no MuJoCo plant: install MuJoCo 3.17.0 and build with the \
     `mujoco` feature (`export MUJOCO_DYNAMIC_LINK_DIR=$(bash scripts/mujoco-lib)` then \
     `cargo build --release --features mujoco`; docs/mujoco.md)";
