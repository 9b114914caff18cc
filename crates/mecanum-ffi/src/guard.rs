//! No panic crosses the boundary: in the std build every entry point runs
//! inside `catch_unwind`, and a panic is reported as
//! [`MecanumStatus::Panic`]. The no_std build has no unwinding (firmware
//! is built with `panic = "abort"` and a handler that parks the core).

use crate::MecanumStatus;

/// Runs `body`, turning a panic into [`MecanumStatus::Panic`].
#[cfg(feature = "std")]
pub(crate) fn guarded(body: impl FnOnce() -> MecanumStatus) -> MecanumStatus {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)).unwrap_or(MecanumStatus::Panic)
}

/// Runs `body` (no unwinding without std).
#[cfg(not(feature = "std"))]
pub(crate) fn guarded(body: impl FnOnce() -> MecanumStatus) -> MecanumStatus {
    body()
}
