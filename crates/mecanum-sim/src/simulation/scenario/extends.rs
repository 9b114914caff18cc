//! Scenarios that inherit: `extends = "paper-nominal.toml"` at the top of a
//! scenario file takes every value of that file (its path relative to the
//! extending file) and replaces those the extending file writes.
//!
//! - The files are merged table by table: `[robot] mass = 9.0` changes the
//!   mass and keeps the rest of `[robot]`. A value that is not a table
//!   (a number, a string, an array) is replaced whole.
//! - A table that chooses one of several kinds is replaced whole when the
//!   extending file writes it, so the choice can change: `[reference]`
//!   (`lemniscate`, `circle`, `constant`, `table`, `waypoints`) and each
//!   controller's `observer` (`fxeso`, `linear`).
//! - Chains are allowed (a file may extend a file that extends another, at
//!   most [`MAX_DEPTH`] deep); a cycle is refused.
//! - A relative `reference.table.file` is relative to the file that wrote it.
//! - A file that changes the horizon (`simulation.t_end`) or the step moves
//!   the inherited windows that no longer fit by the rule of
//!   [`super::horizon`], as `--t-end` does: `t_end = 40` over the paper's
//!   `detail_window = [60, 62]` gives `[24, 24.8]`. A window the file writes
//!   itself is kept as written.
//! - An error names the file and line where the offending value was written.

use std::path::{Path, PathBuf};

use crate::simulation::input::{ScenarioError, key_span, read_input_file};

/// The key that names the file a scenario extends.
pub const EXTENDS: &str = "extends";

/// The longest chain of files extending each other.
pub const MAX_DEPTH: usize = 16;

/// One file of a chain.
#[derive(Clone, Debug)]
pub struct Layer {
    /// The file, as named.
    pub file: String,
    /// Its text.
    pub text: String,
    /// Its table, `extends` removed and a relative pose table anchored to the file.
    pub table: toml::Table,
}

/// The chain of `file` (whose text is `text`): the file first, then the
/// file it extends, and so on. A file without `extends` is a chain of one.
pub fn read_chain(file: &str, text: &str) -> Result<Vec<Layer>, ScenarioError> {
    let mut chain: Vec<Layer> = Vec::new();
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut next = Some((file.to_string(), text.to_string()));
    while let Some((file, text)) = next.take() {
        let mut table: toml::Table = toml::from_str(&text)
            .map_err(|e| ScenarioError::at(&file, &text, "", e.message().to_string(), e.span()))?;
        let at_extends = |message: String| {
            ScenarioError::at(&file, &text, EXTENDS, message, key_span(&text, EXTENDS))
        };
        if let Some(resolved) = std::fs::canonicalize(&file)
            .ok()
            .or_else(|| crate::simulation::input::in_memory_path(Path::new(&file)))
        {
            // The first file is in `seen` before its parent is read, so a
            // file seen again has a child in the chain: the one that names it.
            if let (true, Some(child)) = (seen.contains(&resolved), chain.last()) {
                return Err(ScenarioError::at(
                    &child.file,
                    &child.text,
                    EXTENDS,
                    format!(
                        "the files extend each other in a cycle (back to {file}); break the cycle"
                    ),
                    key_span(&child.text, EXTENDS),
                ));
            }
            seen.push(resolved);
        }
        let dir = Path::new(&file)
            .parent()
            .unwrap_or(Path::new(""))
            .to_path_buf();
        match table.remove(EXTENDS) {
            None => {}
            Some(toml::Value::String(parent)) => {
                if chain.len() + 1 >= MAX_DEPTH {
                    return Err(at_extends(format!(
                        "more than {MAX_DEPTH} files extend each other; shorten the chain"
                    )));
                }
                let path = dir.join(&parent);
                let parent_text = read_input_file(&path).map_err(|e| {
                    at_extends(format!(
                        "cannot read the file it extends, {}: {}",
                        path.display(),
                        e.message
                    ))
                })?;
                next = Some((path.display().to_string(), parent_text));
            }
            Some(other) => {
                return Err(at_extends(format!(
                    "must be the path of a scenario file (a string), got {}",
                    other.type_str()
                )));
            }
        }
        anchor_pose_table(&mut table, &dir);
        chain.push(Layer { file, text, table });
    }
    Ok(chain)
}

/// The chain merged: the last file's table, then each file before it
/// merged over it, the inherited windows following each file's horizon
/// ([`super::horizon::follow_horizon`], with the keys that file writes in
/// `[simulation]` as the ones set).
pub fn merged(chain: &[Layer]) -> toml::Table {
    let mut table = toml::Table::new();
    for layer in chain.iter().rev() {
        let before = table.clone();
        merge(&mut table, layer.table.clone(), "");
        if !before.is_empty() {
            let written: Vec<String> = match layer.table.get("simulation") {
                Some(toml::Value::Table(simulation)) => simulation
                    .keys()
                    .map(|key| format!("simulation.{key}"))
                    .collect(),
                _ => Vec::new(),
            };
            let written: Vec<&str> = written.iter().map(String::as_str).collect();
            super::horizon::follow_horizon(&before, &mut table, &written);
        }
    }
    table
}

/// Merges `over` into `base` table by table; the tables that choose one
/// kind are replaced whole (the module's rules).
pub fn merge(base: &mut toml::Table, over: toml::Table, at: &str) {
    for (key, value) in over {
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(mine)), toml::Value::Table(theirs)) if !is_choice(&path) => {
                merge(mine, theirs, &path)
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// True for a table that chooses one of several kinds.
fn is_choice(path: &str) -> bool {
    path == "reference"
        || path.strip_prefix("controllers.").is_some_and(|rest| {
            rest.split_once('.')
                .is_some_and(|(_, key)| key == "observer")
        })
}

/// The file of the chain that wrote `key` (a dotted key path), for an
/// error: the first that has it, or else the first that has the longest
/// part of it.
pub fn writer_of<'a>(chain: &'a [Layer], key: &str) -> &'a Layer {
    let depth = |layer: &Layer| {
        let mut table = &layer.table;
        let mut found = 0;
        for (i, part) in key.split('.').filter(|p| !p.is_empty()).enumerate() {
            let name = part.split('[').next().unwrap_or(part);
            match table.get(name) {
                Some(toml::Value::Table(t)) => {
                    table = t;
                    found = i + 1;
                }
                Some(_) => return i + 1,
                None => return found,
            }
        }
        found
    };
    let best = chain.iter().map(depth).max().unwrap_or(0);
    chain
        .iter()
        .find(|layer| depth(layer) == best)
        .unwrap_or(&chain[0])
}

/// Makes a relative `reference.table.file` relative to `dir`, the
/// directory of the file that wrote it.
pub fn anchor_pose_table(table: &mut toml::Table, dir: &Path) {
    let Some(toml::Value::Table(reference)) = table.get_mut("reference") else {
        return;
    };
    let Some(toml::Value::Table(pose_table)) = reference.get_mut("table") else {
        return;
    };
    if let Some(toml::Value::String(file)) = pose_table.get_mut("file") {
        if Path::new(file.as_str()).is_relative() && !dir.as_os_str().is_empty() {
            *file = dir.join(file.as_str()).display().to_string();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    fn layer(text: &str) -> Layer {
        Layer {
            file: "f.toml".into(),
            text: text.into(),
            table: table(text),
        }
    }

    #[test]
    fn inherited_windows_follow_a_shorter_horizon_and_written_ones_stay() {
        let parent = layer(
            "[simulation]\nt_end = 100.0\ndt = 1e-4\nrecord_interval = 0.01\nsteady_state_from = 20.0\ndetail_window = [60.0, 62.0]\n",
        );
        let child = layer("[simulation]\nt_end = 40.0\n");
        let table = merged(&[child, parent.clone()]);
        let window: Vec<f64> = table["simulation"]["detail_window"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect();
        assert!(
            (window[0] - 24.0).abs() < 1e-12 && (window[1] - 24.8).abs() < 1e-12,
            "{window:?}"
        );
        assert_eq!(
            table["simulation"]["steady_state_from"].as_float(),
            Some(20.0)
        );
        // A window the child writes is its own, even if it does not fit.
        let child = layer("[simulation]\nt_end = 40.0\ndetail_window = [50.0, 52.0]\n");
        let table = merged(&[child, parent]);
        assert_eq!(
            table["simulation"]["detail_window"],
            toml::Value::Array(vec![50.0.into(), 52.0.into()])
        );
    }

    #[test]
    fn tables_merge_key_by_key_and_choices_are_replaced_whole() {
        let mut base = table(
            "[robot]\nmass = 8.0\ninertia = 1.0\n[reference.lemniscate]\nx_amplitude = 5.0\n[controllers.stsmc.observer.linear]\nbeta1 = 20.0\n[controllers.stsmc.gains]\nk1 = 2.0\nk2 = 0.1\n",
        );
        merge(
            &mut base,
            table(
                "[robot]\nmass = 9.0\n[reference.circle]\nradius = 1.0\n[controllers.stsmc.observer.fxeso]\nk_x = 1.0\n[controllers.stsmc.gains]\nk1 = 3.0\n",
            ),
            "",
        );
        assert_eq!(
            base,
            table(
                "[robot]\nmass = 9.0\ninertia = 1.0\n[reference.circle]\nradius = 1.0\n[controllers.stsmc.observer.fxeso]\nk_x = 1.0\n[controllers.stsmc.gains]\nk1 = 3.0\nk2 = 0.1\n"
            )
        );
    }
}
