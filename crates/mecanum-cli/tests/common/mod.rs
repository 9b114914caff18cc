//! Helpers shared by the CLI's integration tests.

#![allow(dead_code)] // each test file uses some of them

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The shipped scenario A.
pub const NOMINAL: &str = include_str!("../../../../scenarios/paper-nominal.toml");

/// A fresh, empty temporary directory for one test.
pub fn temp_dir(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mecanum-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `mecanum` in `cwd`.
pub fn mecanum(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mecanum"))
        .args(args)
        .current_dir(cwd)
        .env("NO_COLOR", "1")
        .output()
        .unwrap()
}

/// stderr with miette's frame and line wrapping removed.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr)
        .replace(['│', '×'], " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// Scenario A whose FXAFC-G leaves its funnel at about 3.9 s (its observer
/// fed the unsaturated command), 10 s at dt = 1e-3.
pub fn failing_scenario() -> String {
    NOMINAL
        .replacen(
            "observer_input = \"applied\"",
            "observer_input = \"command\"",
            1,
        )
        .replace("t_end = 100.0", "t_end = 10.0")
        .replace("dt = 1e-4", "dt = 1e-3")
        .replace("detail_window = [60.0, 62.0]", "detail_window = [1.0, 2.0]")
        .replace("steady_state_from = 20.0", "steady_state_from = 5.0")
}
