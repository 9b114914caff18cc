//! # mecanum-ffi
//!
//! A C ABI for the controllers of **mecanum** (FXAFC-G, FXAFC, STSMC and
//! FXAFC-GS), so firmware, a `ros2_control` controller or a Simulink
//! S-function can run them. The header is `include/mecanum.h`, generated
//! by cbindgen from this crate and committed.
//!
//! The controllers are those of the paper
//!
//! > *Fixed-time observer-based adaptive fuzzy tracking control for
//! > Mecanum-wheel mobile robots with guaranteed transient performance*
//!
//! and of the repository's `docs/model.md`, which states every equation.
//!
//! ## One control step
//!
//! [`mecanum_controller_step`] is one sample of a sampled-data loop at
//! `t_j` (the simulator's `[sampling]` mode, `docs/model.md`, "Sampled-data
//! control"):
//!
//! 1. unless it is the first step, the controller's state is advanced over
//!    the `period` since the last step by forward Euler, with the previous
//!    evaluation held and the torque the wheels received since then
//!    (`applied_torque`, or the torque the last step returned) mapped back
//!    to the design model, `taubar_applied = R J M^-1 tau_applied`;
//!    the first step initialises the state instead;
//! 2. the controller evaluates its command `taubar` at `(t_j, q_j, qdot_j)`
//!    and the reference;
//! 3. the command is mapped to wheel torques by (17) at the measured
//!    heading, `tau = M J+ R(theta)^T taubar`, and saturated at the
//!    torque limit: these are the torques to send to the drives.
//!
//! This is the simulator's sampled-data step operation for operation, so a
//! C loop against the ABI's plant ([`scenario`], std builds) reproduces
//! `mecanum run` of the same scenario bit for bit.
//!
//! ## Two precisions
//!
//! A controller computes in `f64` or in `f32` (`MecanumParameters::precision`,
//! [`MECANUM_PRECISION_F64`] or [`MECANUM_PRECISION_F32`], or
//! `precision = "f32"` in a scenario's controller table): in `f32` its state,
//! its law and the input map (17) are single precision and the clock stays
//! `f64`, as the simulator runs it (`docs/model.md` §16). Either step takes
//! either handle: [`mecanum_controller_step`] with doubles (rounded to `f32`
//! for an `f32` handle, as a C cast rounds), [`mecanum_controller_step_f32`]
//! with floats (converting nothing on an `f32` handle: a Cortex-M4F's
//! firmware). [`mecanum_controller_precision`] says which a handle has.
//!
//! ## Two builds
//!
//! * **std** (default): controllers and plants from scenario files (the
//!   CLI's schema and error messages), heap-allocated handles, and every
//!   panic caught at the boundary (reported as [`MecanumStatus::Panic`]).
//! * **no_std** (`--no-default-features`, for firmware; add the
//!   `panic-handler` feature if the firmware has no panic handler of its
//!   own): controllers from [`MecanumParameters`] placed in memory the
//!   caller provides ([`mecanum_controller_init`]); nothing allocates.
//!
//! ## Ownership and threads
//!
//! A handle is owned by the caller from its creation to its
//! `*_destroy`. A handle may move between threads, but it is not to be
//! used by two threads at once: a call takes it mutably (even readers
//! such as [`mecanum_controller_output`] are plain reads of a handle that
//! a concurrent step would be writing). Distinct handles share nothing and
//! may be used from distinct threads at the same time. No call keeps a
//! pointer it was given, except the memory of [`mecanum_controller_init`],
//! which the controller uses until it is destroyed.
//!
//! ## Errors
//!
//! Every entry point returns a [`MecanumStatus`] (or a value with a stated
//! meaning for invalid input). A function that can fail for a reason worth
//! reading takes a `message` buffer and writes a NUL-terminated
//! description into it, truncated to its `capacity` (a buffer of 512 bytes
//! holds every message but a scenario file's longest).
//! [`mecanum_controller_step`] writes none; its error is kept and read by
//! [`mecanum_controller_last_error`]. `step` allocates nothing.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

pub mod controller;
mod deployed;
mod guard;
pub mod parameters;
#[cfg(feature = "std")]
pub mod scenario;
pub mod status;

pub use controller::*;
pub use parameters::*;
#[cfg(feature = "std")]
pub use scenario::*;
pub use status::*;

/// The firmware build's panic handler (feature `panic-handler`): parks the
/// core; a watchdog resets it. Nothing in the controllers panics on valid
/// input: every entry point checks its arguments first.
#[cfg(all(feature = "panic-handler", not(feature = "std"), not(test)))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
