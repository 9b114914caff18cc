//! Ctrl-C (SIGINT, and SIGTERM): every result file is written to a temporary
//! name and renamed into place, so an interrupted command leaves complete
//! files or none. On the signal the handler removes the temporary files in
//! the output directories the command registered, then exits with 130.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

static OUTPUT_DIRS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler (once, at start-up).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let dirs = OUTPUT_DIRS.lock().map(|d| d.clone()).unwrap_or_default();
        let mut removed = 0;
        for dir in &dirs {
            removed += remove_temporaries(dir);
        }
        eprintln!(
            "\ninterrupted: complete result files were kept, {removed} unfinished temporary file(s) removed"
        );
        std::process::exit(130);
    });
}

/// Registers an output directory whose temporary files the handler removes.
pub fn watch(dir: &Path) {
    if let Ok(mut dirs) = OUTPUT_DIRS.lock() {
        dirs.push(dir.to_path_buf());
    }
}

/// Removes `*.tmp` and `*.tmp.*` files directly in `dir`; returns how many.
pub fn remove_temporaries(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            name.ends_with(".tmp") || name.contains(".tmp.")
        })
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}
