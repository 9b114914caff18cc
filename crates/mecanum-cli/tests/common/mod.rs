//! Helpers shared by the CLI's integration tests.

#![allow(dead_code)] // each test file uses some of them

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The text of a file shipped in `scenarios/`, read at run time (so editing
/// a scenario rebuilds no test).
pub fn shipped(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A shipped scenario that extends another, its `extends` made absolute,
/// so the text written anywhere reads the same files (a pose table it names
/// is still read beside wherever it is written).
pub fn shipped_standalone(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let dir = path.parent().expect("a file in scenarios/");
    shipped(name)
        .lines()
        .map(|line| match line.strip_prefix("extends = \"") {
            Some(rest) => {
                let parent = rest.split('"').next().expect("a quoted path");
                format!("extends = {:?}", dir.join(parent).display().to_string())
            }
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// The shipped scenario A.
pub fn nominal() -> String {
    shipped("paper-nominal.toml")
}

/// A fresh, empty temporary directory for test `name` of this test binary.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "mecanum-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `mecanum` binary under test, without colour.
pub fn command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mecanum"));
    c.env("NO_COLOR", "1");
    c
}

/// Runs `mecanum` in `cwd`.
pub fn mecanum(args: &[&str], cwd: &Path) -> Output {
    command().args(args).current_dir(cwd).output().unwrap()
}

/// Scenario A, 1 s at dt = 1e-3.
pub fn short() -> String {
    nominal()
        .replace("t_end = 100.0", "t_end = 1.0")
        .replace("dt = 1e-4", "dt = 1e-3")
        .replace("detail_window = [60.0, 62.0]", "detail_window = [0.0, 0.5]")
        .replace("steady_state_from = 20.0", "steady_state_from = 0.5")
}

/// Asserts a usage error (exit 2) whose message has every one of `words`,
/// and no panic or failed allocation.
pub fn assert_refused(o: &Output, words: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    for w in words {
        assert!(e.contains(w), "`{w}` missing from: {e}");
    }
    assert!(
        !e.contains("panicked") && !e.contains("memory allocation"),
        "{e}"
    );
}

/// The longest run of digits in `text`: a number printed in full (1e300
/// as 301 digits) is a long run.
pub fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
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
    nominal()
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
