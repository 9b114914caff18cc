//! Ctrl-C (SIGINT, and SIGTERM): every result file is written to a temporary
//! name and renamed into place by [`mecanum_sim::files::writers::write_atomic`], so
//! an interrupted command leaves complete files or none.
//!
//! The handler takes [`mecanum_sim::files::writers::hold_outputs_and_discard_streams`],
//! which waits for a file being written to reach its final name, keeps any
//! other from starting, and removes the temporary files of traces being
//! streamed by runs in progress; then it exits with 130 while still holding
//! it. No temporary file of this process exists at that moment.

/// What the handler prints when a command writes no result files (`web`);
/// unset, it says the files present are complete.
static MESSAGE: std::sync::OnceLock<&'static str> = std::sync::OnceLock::new();

/// Installs the handler (once, at start-up).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let _no_file_half_written = mecanum_sim::files::writers::hold_outputs_and_discard_streams();
        let message = MESSAGE
            .get()
            .copied()
            .unwrap_or("interrupted: the result files present are complete");
        eprintln!("\n{message}");
        std::process::exit(130);
    });
}

/// Sets what Ctrl-C prints, for a command that writes no result files.
pub fn on_interrupt_say(message: &'static str) {
    let _ = MESSAGE.set(message);
}
