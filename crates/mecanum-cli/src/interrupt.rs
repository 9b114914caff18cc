//! Ctrl-C (SIGINT, and SIGTERM): every result file is written to a temporary
//! name and renamed into place by [`mecanum_sim::writers::write_atomic`], so
//! an interrupted command leaves complete files or none.
//!
//! The handler takes [`mecanum_sim::writers::hold_outputs`], which waits for
//! a file being written to reach its final name and keeps any other from
//! starting, then exits with 130 while still holding it. No temporary file of
//! this process can exist at that moment, so there is nothing to clean up.

/// Installs the handler (once, at start-up).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let _no_file_half_written = mecanum_sim::writers::hold_outputs();
        eprintln!("\ninterrupted: the result files present are complete");
        std::process::exit(130);
    });
}
