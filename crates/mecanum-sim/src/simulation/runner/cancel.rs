//! Cooperative cancellation of every run in the process: a host that cannot
//! end the process on Ctrl-C (the Python package) requests it, and each run
//! stops at its next trace row with [`super::RunError::Cancelled`]. The CLI
//! does not use it: its Ctrl-C handler ends the process.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every run in progress to stop.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Withdraws the request, so later runs go on.
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// True while a cancellation is requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
