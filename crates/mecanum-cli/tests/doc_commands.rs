//! Every `mecanum` command that the README and the user guide show runs as
//! written: each line of their `sh` blocks that calls `mecanum` (or
//! `cargo run --release --`, the same program) is run by bash, with this
//! build's binary as `mecanum`, from a scratch directory that holds a copy
//! of `scenarios/` (and of the C example's folder), in the order the documents give them. A command must
//! exit 0, or the code its comment states (`# exits 1: ...`).
//!
//! Lines of other programs (`cargo install`, `pip install`, `bash
//! scripts/test`) are not run here: CI runs the test command and the
//! installs itself. `docs/results.md` shows the long runs its tables come
//! from.
//!
//! The README's result tables are the program's output: the README's own
//! `reproduce` (at its defaults, into `results/`) is one of the commands
//! run, and its `claims.md` and `metrics.md` tables must appear in the
//! README as they are (apart from the wall-time column).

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

/// Which build of `mecanum` a documented line runs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Build {
    /// `mecanum ...` and `cargo run --release -- ...`.
    Default,
    /// `cargo run --release --features mujoco -- ...`: the MuJoCo plant's build.
    Mujoco,
}

/// The `mecanum` lines of the `sh` blocks of `text`, of the default build.
fn commands(text: &str, document: &str) -> Vec<Documented> {
    commands_of(text, document, Build::Default)
}

/// The `sh` lines of `text` that `build` runs, each as `mecanum ...`.
fn commands_of(text: &str, document: &str, build: Build) -> Vec<Documented> {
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
        let line = match build {
            Build::Default => match trimmed.strip_prefix("cargo run --release -- ") {
                Some(rest) => format!("mecanum {rest}"),
                None => trimmed.to_string(),
            },
            Build::Mujoco => {
                match trimmed.strip_prefix("cargo run --release --features mujoco -- ") {
                    Some(rest) => format!("mecanum {rest}"),
                    None => continue,
                }
            }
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

/// A scratch directory holding a copy of `scenarios/` (and of the C
/// example's folder), with this build's binary first on `PATH` as
/// `mecanum`: the repository's root, the directory and that `PATH`.
fn scratch(name: &str) -> (PathBuf, PathBuf, String) {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let dir = common::temp_dir(name);
    copy_tree(&root.join("scenarios"), &dir.join("scenarios"));
    // docs/robot.md runs the C example's scenario.
    copy_tree(
        &root.join("crates/mecanum-ffi/examples/c"),
        &dir.join("crates/mecanum-ffi/examples/c"),
    );
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_mecanum"), bin.join("mecanum")).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    (root, dir, path)
}

/// Runs `documented` by bash in `dir` with `path`: commands that share a
/// directory (one writes it, a later one reads or writes it) in order, in
/// one chain; the chains side by side. What failed, in document order.
fn run_documented(documented: &[Documented], dir: &Path, path: &str) -> Vec<String> {
    let run = |c: &Documented| -> Option<String> {
        let started = std::time::Instant::now();
        let o = Command::new("bash")
            .args(["-c", &c.line])
            .current_dir(dir)
            .env("PATH", path)
            .output()
            .unwrap();
        // Each command's time, for `--nocapture` (where the test's time goes).
        eprintln!(
            "{:6.1} s  {}  {}",
            started.elapsed().as_secs_f64(),
            c.at,
            c.line
        );
        (o.status.code() != Some(c.exit_code)).then(|| {
            let stderr = String::from_utf8_lossy(&o.stderr);
            let tail: Vec<&str> = stderr.lines().rev().take(6).collect();
            format!(
                "{} `{}`: exit {:?}, expected {}\n{}",
                c.at,
                c.line,
                o.status.code(),
                c.exit_code,
                tail.into_iter().rev().collect::<Vec<_>>().join("\n")
            )
        })
    };
    let chains = chains(documented);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let lanes = std::thread::available_parallelism().map_or(2, |n| n.get().clamp(2, 4));
    let mut failures: Vec<(usize, String)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..lanes)
            .map(|_| {
                scope.spawn(|| {
                    let mut failed = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                        let Some(chain) = chains.get(k) else { break };
                        for &i in chain {
                            if let Some(f) = run(&documented[i]) {
                                failed.push((i, f));
                            }
                        }
                    }
                    failed
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    failures.sort();
    failures.into_iter().map(|(_, f)| f).collect()
}

#[test]
fn every_command_of_the_readme_and_the_guide_runs_as_written() {
    let (root, dir, path) = scratch("doc-commands");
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
    let failures = run_documented(&documented, &dir, &path);
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    the_readme_tables_are_what_reproduce_wrote(&root, &dir.join("results"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The README's commands of the MuJoCo build (`cargo run --release
/// --features mujoco -- ...` in `sh` blocks) run as written with this
/// build, which must have the feature: "From a log to a tuned controller",
/// end to end.
#[cfg(feature = "mujoco")]
#[test]
fn every_mujoco_command_of_the_readme_runs_as_written() {
    let (root, dir, path) = scratch("doc-commands-mujoco");
    let text = std::fs::read_to_string(root.join("README.md")).unwrap();
    let documented = commands_of(&text, "README.md", Build::Mujoco);
    // The six commands of the closed loop.
    assert!(documented.len() >= 6, "{documented:#?}");
    let failures = run_documented(&documented, &dir, &path);
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // The loop ends in the tuned configuration compared on MuJoCo's robot.
    for out in ["mj-compare-a", "mj-compare-b"] {
        let record = std::fs::read_to_string(dir.join(out).join("compare.json")).unwrap();
        assert!(record.contains("deploy-disturbed-identified"), "{out}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The first path component of a command's `--out`: the directory (or
/// file) it writes.
fn written(line: &str) -> Option<&str> {
    let mut words = line.split_whitespace();
    words.find(|w| *w == "--out")?;
    words.next()?.split('/').next()
}

/// The commands grouped into chains, each in document order: a command that
/// names (as an argument's first path component) what an earlier one wrote
/// joins that one's chain, so it runs after it; two chains it joins become
/// one. Chains are in the order of their first command.
fn chains(commands: &[Documented]) -> Vec<Vec<usize>> {
    let mut chain_of: Vec<usize> = (0..commands.len()).collect();
    fn root(chain_of: &mut [usize], mut i: usize) -> usize {
        while chain_of[i] != i {
            i = chain_of[i];
        }
        i
    }
    for (i, c) in commands.iter().enumerate() {
        for (j, earlier) in commands[..i].iter().enumerate() {
            let Some(out) = written(&earlier.line) else {
                continue;
            };
            let names_it = c
                .line
                .split_whitespace()
                .any(|w| w.split('/').next() == Some(out));
            if names_it {
                let (a, b) = (root(&mut chain_of, j), root(&mut chain_of, i));
                chain_of[a.max(b)] = a.min(b);
            }
        }
    }
    let mut chains: Vec<Vec<usize>> = Vec::new();
    let mut index_of_root = std::collections::BTreeMap::new();
    for i in 0..commands.len() {
        let r = root(&mut chain_of, i);
        let k = *index_of_root.entry(r).or_insert_with(|| {
            chains.push(Vec::new());
            chains.len() - 1
        });
        chains[k].push(i);
    }
    chains
}

/// The table rows of a Markdown text that start with `header`, with the
/// last cell (wall time) dropped when `drop_last` is set.
fn table(text: &str, header: &str, drop_last: bool) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with(header))
        .unwrap_or_else(|| panic!("no table starting with {header:?}"));
    lines[start..]
        .iter()
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            if drop_last {
                l.rsplitn(3, '|').nth(2).unwrap_or(l).to_string()
            } else {
                l.to_string()
            }
        })
        .collect()
}

/// The README's claims and metrics tables against `results`, the output of
/// the README's `reproduce` at its defaults.
fn the_readme_tables_are_what_reproduce_wrote(root: &Path, results: &Path) {
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let read = |name: &str| {
        std::fs::read_to_string(results.join(name)).unwrap_or_else(|e| {
            panic!(
                "the README's `reproduce` wrote no {name} in {}: {e}",
                results.display()
            )
        })
    };
    let (claims, metrics) = (read("claims.md"), read("metrics.md"));
    assert_eq!(
        table(&readme, "| # | claim |", false),
        table(&claims, "| # | claim |", false),
        "README's claims table differs from `reproduce`'s claims.md: update it from a fresh run"
    );
    assert_eq!(
        table(&readme, "| scenario | controller | rmse (m, rad) |", true),
        table(&metrics, "| scenario | controller | rmse (m, rad) |", true),
        "README's metrics table differs from `reproduce`'s metrics.md: update it from a fresh run"
    );
}

#[test]
fn commands_that_share_a_directory_run_in_one_chain_in_order() {
    let text = "```sh\nmecanum compare a.toml --out anim/\nmecanum run b.toml --out quick/\nmecanum animate anim/x.csv --out anim/x.gif\nmecanum sweep s.toml --out shards/1\nmecanum sweep s.toml --out shards/2\nmecanum sweep-merge shards/1 shards/2 --out merged/\nmecanum show b.toml\n```\n";
    let found = commands(text, "t.md");
    assert_eq!(written(&found[2].line), Some("anim"));
    assert_eq!(
        chains(&found),
        [vec![0, 2], vec![1], vec![3, 4, 5], vec![6]]
    );
}

#[test]
fn the_mujoco_builds_commands_are_read_apart() {
    let text = "```sh\nmecanum run a.toml\ncargo run --release --features mujoco -- compare m.toml --out c\ncargo run --release -- check a.toml\n```\n";
    let of = |build| -> Vec<String> {
        commands_of(text, "t.md", build)
            .into_iter()
            .map(|c| c.line)
            .collect()
    };
    assert_eq!(of(Build::Mujoco), ["mecanum compare m.toml --out c"]);
    assert_eq!(
        of(Build::Default),
        ["mecanum run a.toml", "mecanum check a.toml"]
    );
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
