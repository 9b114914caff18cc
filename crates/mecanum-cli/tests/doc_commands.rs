//! Every `mecanum` command that the README and the user guide show runs as
//! written: each line of their `sh` blocks that calls `mecanum` (or
//! `cargo run --release --`, the same program) is run by bash, with this
//! build's binary as `mecanum`, from a scratch directory that holds a copy
//! of `scenarios/`, in the order the documents give them. A command must
//! exit 0, or the code its comment states (`# exits 1: ...`).
//!
//! Lines of other programs (`cargo install`, `pip install`, `bash
//! scripts/test`) are not run here: CI runs the test command and the
//! installs itself. `docs/results.md` shows the long runs its tables come
//! from; the README's reproduction among them is run by `readme.rs`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

/// The documents whose commands are run, relative to the repository.
const DOCUMENTS: [&str; 3] = ["README.md", "docs/guide.md", "docs/robot.md"];

/// One documented command: where it is written and what it should exit with.
#[derive(Debug)]
struct Documented {
    line: String,
    at: String,
    exit_code: i32,
}

/// The `mecanum` lines of the `sh` blocks of `text`.
fn commands(text: &str, document: &str) -> Vec<Documented> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for (n, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if let Some(info) = trimmed.strip_prefix("```") {
            in_sh = !in_sh && info.trim() == "sh";
            continue;
        }
        if !in_sh {
            continue;
        }
        let line = match trimmed.strip_prefix("cargo run --release -- ") {
            Some(rest) => format!("mecanum {rest}"),
            None => trimmed.to_string(),
        };
        if !line.starts_with("mecanum ") {
            continue;
        }
        let exit_code = line
            .split_once("# exits ")
            .and_then(|(_, rest)| rest.split(|c: char| !c.is_ascii_digit()).next())
            .and_then(|code| code.parse().ok())
            .unwrap_or(0);
        out.push(Documented {
            line,
            at: format!("{document}:{}", n + 1),
            exit_code,
        });
    }
    out
}

/// Copies the directory `from` into `to`, recursively.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn every_command_of_the_readme_and_the_guide_runs_as_written() {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let dir = common::temp_dir("doc-commands");
    copy_tree(&root.join("scenarios"), &dir.join("scenarios"));
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_mecanum"), bin.join("mecanum")).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );

    let mut seen = BTreeSet::new();
    let mut documented = Vec::new();
    for document in DOCUMENTS {
        let text = std::fs::read_to_string(root.join(document)).unwrap();
        for c in commands(&text, document) {
            if seen.insert(c.line.clone()) {
                documented.push(c);
            }
        }
    }
    // The documents show more than a dozen distinct commands: finding fewer
    // means the blocks were not read.
    assert!(documented.len() >= 15, "{documented:#?}");

    let mut failures = Vec::new();
    for c in &documented {
        let o = Command::new("bash")
            .args(["-c", &c.line])
            .current_dir(&dir)
            .env("PATH", &path)
            .output()
            .unwrap();
        if o.status.code() != Some(c.exit_code) {
            let stderr = String::from_utf8_lossy(&o.stderr);
            let tail: Vec<&str> = stderr.lines().rev().take(6).collect();
            failures.push(format!(
                "{} `{}`: exit {:?}, expected {}\n{}",
                c.at,
                c.line,
                o.status.code(),
                c.exit_code,
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_command_reader_finds_commands_and_their_exit_codes() {
    let text = "text\n```sh\nmecanum run a.toml --out x/   # note\ncargo run --release -- check a.toml\npip install ./python\nmecanum compare a.toml   # exits 1: it stops\n```\n```toml\nmecanum = 1\n```\n";
    let found = commands(text, "t.md");
    let lines: Vec<(&str, i32)> = found
        .iter()
        .map(|c| (c.line.as_str(), c.exit_code))
        .collect();
    assert_eq!(
        lines,
        [
            ("mecanum run a.toml --out x/   # note", 0),
            ("mecanum check a.toml", 0),
            ("mecanum compare a.toml   # exits 1: it stops", 1)
        ]
    );
    assert_eq!(found[1].at, "t.md:4");
}
