//! The simulator's layers, read from its own `use` lines and paths: every
//! import runs down (`simulation`, then `files`, then `studies`), no file of
//! the crate imports another in a circle, and nothing inside the crate
//! imports through `lib.rs`'s re-exports (they are for users). The same
//! check runs over the CLI's files for circles.
//!
//! Run with `--nocapture` to see each layer's files, lines and arrows.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom first: a file of a layer may import only its own
/// layer and the ones before it.
const LAYERS: [&str; 3] = ["simulation", "files", "studies"];

/// One crate's source files (test modules left out) and the arrows between
/// them: `from -> to` when `from` names an item of `to`. `lib.rs` is the
/// crate's face for its users: its re-exports draw no arrow, and a file
/// that names an item through them is listed in `through_face`.
struct ImportGraph {
    root: PathBuf,
    lines: BTreeMap<PathBuf, usize>,
    arrows: BTreeMap<PathBuf, BTreeSet<PathBuf>>,
    through_face: BTreeSet<PathBuf>,
}

impl ImportGraph {
    fn read(root: &Path) -> Self {
        let mut files = Vec::new();
        collect_rust_files(root, &mut files);
        let mut lines = BTreeMap::new();
        let mut arrows = BTreeMap::new();
        let mut through_face = BTreeSet::new();
        let face = root.join("lib.rs");
        for file in &files {
            let text = std::fs::read_to_string(file).unwrap();
            let code = without_test_items(&without_comments(&text));
            lines.insert(file.clone(), text.lines().count());
            let module = module_of(root, file);
            let children = child_modules(&code);
            let mut targets = BTreeSet::new();
            for path in paths_named(&code) {
                let target = resolve(root, &module, &children, &path);
                match target {
                    Some(target) if target == face => {
                        through_face.insert(file.clone());
                    }
                    Some(target) if &target != file && file != &face => {
                        targets.insert(target);
                    }
                    _ => {}
                }
            }
            arrows.insert(file.clone(), targets);
        }
        through_face.remove(&face);
        ImportGraph {
            root: root.to_path_buf(),
            lines,
            arrows,
            through_face,
        }
    }

    fn name(&self, file: &Path) -> String {
        file.strip_prefix(&self.root).unwrap().display().to_string()
    }

    /// Every set of two or more files that reach each other.
    fn circles(&self) -> Vec<Vec<PathBuf>> {
        let reach: BTreeMap<&PathBuf, BTreeSet<PathBuf>> = self
            .arrows
            .keys()
            .map(|file| (file, self.reachable_from(file)))
            .collect();
        let mut seen = BTreeSet::new();
        let mut circles = Vec::new();
        for (file, reached) in &reach {
            if seen.contains(*file) {
                continue;
            }
            let circle: Vec<PathBuf> = reached
                .iter()
                .filter(|other| other != file && reach[other].contains(*file))
                .cloned()
                .chain(std::iter::once((*file).clone()))
                .collect();
            if circle.len() > 1 {
                seen.extend(circle.iter().cloned());
                circles.push(circle);
            }
        }
        circles
    }

    fn reachable_from(&self, start: &Path) -> BTreeSet<PathBuf> {
        let mut reached = BTreeSet::new();
        let mut stack = vec![start.to_path_buf()];
        while let Some(file) = stack.pop() {
            for next in self.arrows.get(&file).into_iter().flatten() {
                if reached.insert(next.clone()) {
                    stack.push(next.clone());
                }
            }
        }
        reached
    }

    fn describe_circles(&self) -> String {
        self.circles()
            .iter()
            .map(|circle| {
                let mut words = String::new();
                for file in circle {
                    for next in &self.arrows[file] {
                        if circle.contains(next) {
                            words.push_str(&format!(
                                "\n  {} -> {}",
                                self.name(file),
                                self.name(next)
                            ));
                        }
                    }
                }
                words
            })
            .collect()
    }
}

fn collect_rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect_rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs")
            && path.file_name().is_some_and(|n| n != "tests.rs")
        {
            out.push(path);
        }
    }
}

/// The source without `//` and `/* */` comments (doc links name no
/// dependency) and without string literals' contents.
fn without_comments(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i..].starts_with(b"//") {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if bytes[i..].starts_with(b"/*") {
            while i < bytes.len() && !bytes[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if bytes[i] == b'"' && (i == 0 || bytes[i - 1] != b'\'') {
            out.push('"');
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' {
                if bytes[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            out.push('"');
            i += 1;
        } else {
            out.push(bytes[i] as char);
            i += 1;
        }
    }
    out
}

/// The source without the items under `#[cfg(test)]` (test modules may use
/// any fixture of the crate).
fn without_test_items(code: &str) -> String {
    let mut out = String::with_capacity(code.len());
    let mut rest = code;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at + "#[cfg(test)]".len()..];
        let mut depth = 0usize;
        let mut end = item.len();
        for (i, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = i + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = i + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// The module path of a file: `src/a/b.rs` and `src/a/b/mod.rs` are `a::b`.
fn module_of(root: &Path, file: &Path) -> Vec<String> {
    let relative = file.strip_prefix(root).unwrap();
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The modules a file declares (`mod x;`), which its paths may name bare.
fn child_modules(code: &str) -> BTreeSet<String> {
    code.split(';')
        .filter_map(|statement| {
            let words: Vec<&str> = statement.split_whitespace().collect();
            let at = words.iter().position(|w| *w == "mod")?;
            (at + 2 == words.len()).then(|| words[at + 1].to_string())
        })
        .collect()
}

/// Every path the code names: each leaf of its `use` trees, and every path
/// written inline that starts at `crate`, `super`, `self` or a name.
fn paths_named(code: &str) -> Vec<Vec<String>> {
    let mut paths = Vec::new();
    let mut rest = String::new();
    for statement in code.split_inclusive(';') {
        match use_keyword_at(statement) {
            Some(at) => {
                rest.push_str(&statement[..at]);
                let tree = statement[at + "use".len()..].trim_end_matches(';');
                expand_use_tree(tree.trim(), &[], &mut paths);
            }
            None => rest.push_str(statement),
        }
    }
    let bytes = rest.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let word_start = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if word_start && (bytes[i].is_ascii_alphabetic() || bytes[i] == b'_') {
            let mut end = i;
            while end < bytes.len()
                && (bytes[end].is_ascii_alphanumeric() || bytes[end] == b'_' || bytes[end] == b':')
            {
                end += 1;
            }
            let path: Vec<String> = rest[i..end]
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
            if path.len() > 1 {
                paths.push(path);
            }
            i = end;
        } else {
            i += 1;
        }
    }
    paths
}

/// Where a statement's `use` keyword stands (a whole word followed by
/// white space: after `pub`, `pub(crate)`, an attribute or a closing brace
/// alike), if it has one.
fn use_keyword_at(statement: &str) -> Option<usize> {
    let bytes = statement.as_bytes();
    statement
        .match_indices("use")
        .map(|(at, _)| at)
        .find(|&at| {
            let starts_word =
                at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
            let ends_word = bytes.get(at + 3).is_some_and(|b| b.is_ascii_whitespace());
            starts_word && ends_word
        })
}

fn expand_use_tree(tree: &str, prefix: &[String], out: &mut Vec<Vec<String>>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let mut head: Vec<String> = prefix.to_vec();
        head.extend(
            tree[..open]
                .split("::")
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::to_string),
        );
        let inner = &tree[open + 1..tree.rfind('}').unwrap()];
        let mut depth = 0;
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_use_tree(&inner[start..i], &head, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        expand_use_tree(&inner[start..], &head, out);
    } else if !tree.is_empty() {
        let leaf = tree.split(" as ").next().unwrap();
        let mut path = prefix.to_vec();
        path.extend(leaf.split("::").map(str::trim).map(str::to_string));
        out.push(path);
    }
}

/// The file that defines the module a path ends in (the longest prefix of
/// it that is a module with a file), or `None` for a path outside the crate.
fn resolve(
    root: &Path,
    module: &[String],
    children: &BTreeSet<String>,
    path: &[String],
) -> Option<PathBuf> {
    let (mut at, rest): (Vec<String>, &[String]) = match path[0].as_str() {
        "crate" | "$crate" => (Vec::new(), &path[1..]),
        "self" => (module.to_vec(), &path[1..]),
        "super" => {
            let mut at = module.to_vec();
            let mut rest = path;
            while rest.first().is_some_and(|s| s == "super") {
                at.pop();
                rest = &rest[1..];
            }
            (at, rest)
        }
        first if children.contains(first) => (module.to_vec(), path),
        _ => return None,
    };
    let mut file = module_file(root, &at)?;
    for segment in rest {
        at.push(segment.clone());
        match module_file(root, &at) {
            Some(next) => file = next,
            None => break,
        }
    }
    Some(file)
}

fn module_file(root: &Path, module: &[String]) -> Option<PathBuf> {
    if module.is_empty() {
        return ["lib.rs", "main.rs"]
            .iter()
            .map(|f| root.join(f))
            .find(|p| p.exists());
    }
    let dir: PathBuf = module.iter().collect();
    [
        root.join(&dir).with_extension("rs"),
        root.join(&dir).join("mod.rs"),
    ]
    .into_iter()
    .find(|p| p.exists())
}

fn crate_src(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(name)
        .join("src")
}

fn layer_of(graph: &ImportGraph, file: &Path) -> Option<usize> {
    let first = graph.name(file);
    let first = first.split('/').next().unwrap().trim_end_matches(".rs");
    LAYERS.iter().position(|layer| *layer == first)
}

#[test]
fn the_simulator_imports_only_downward_and_in_no_circle() {
    let graph = ImportGraph::read(&crate_src("mecanum-sim"));
    let lib = graph.root.join("lib.rs");
    let mut wrong = Vec::new();
    for (file, targets) in &graph.arrows {
        if file == &lib {
            continue;
        }
        let Some(from) = layer_of(&graph, file) else {
            wrong.push(format!(
                "{} is in no layer (top-level modules: {LAYERS:?})",
                graph.name(file)
            ));
            continue;
        };
        if graph.through_face.contains(file) {
            wrong.push(format!(
                "{} names an item through lib.rs's re-exports; name the item's own module",
                graph.name(file)
            ));
        }
        for target in targets {
            if let Some(to) = layer_of(&graph, target) {
                if to > from {
                    wrong.push(format!(
                        "{} ({}) imports {} ({}), a layer above it",
                        graph.name(file),
                        LAYERS[from],
                        graph.name(target),
                        LAYERS[to]
                    ));
                }
            }
        }
    }
    let circles = graph.describe_circles();
    assert!(
        wrong.is_empty() && circles.is_empty(),
        "{}\ncircles:{circles}",
        wrong.join("\n")
    );
    for (index, layer) in LAYERS.iter().enumerate() {
        let files: Vec<&PathBuf> = graph
            .lines
            .keys()
            .filter(|f| layer_of(&graph, f) == Some(index))
            .collect();
        let lines: usize = files.iter().map(|f| graph.lines[*f]).sum();
        let arrows: usize = files.iter().map(|f| graph.arrows[*f].len()).sum();
        println!(
            "{layer}: {} files, {lines} lines, {arrows} arrows",
            files.len()
        );
    }
}

#[test]
fn the_cli_and_the_other_crates_import_in_no_circle() {
    for name in [
        "mecanum-cli",
        "mecanum-control",
        "mecanum-plot",
        "mecanum-ffi",
    ] {
        let graph = ImportGraph::read(&crate_src(name));
        let circles = graph.describe_circles();
        assert!(circles.is_empty(), "{name}: circles:{circles}");
    }
}

#[test]
fn the_reader_finds_a_circle_and_an_arrow_up() {
    let dir = std::env::temp_dir().join(format!("mecanum-layers-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("simulation")).unwrap();
    std::fs::write(
        src.join("lib.rs"),
        "pub mod simulation;\npub mod studies;\n",
    )
    .unwrap();
    std::fs::write(
        src.join("simulation/mod.rs"),
        "//! x\npub mod a;\npub mod b;\n",
    )
    .unwrap();
    std::fs::write(
        src.join("simulation/a.rs"),
        "pub struct A;\nfn f() { use crate::simulation::{b::B}; }\n",
    )
    .unwrap();
    std::fs::write(
        src.join("simulation/b.rs"),
        "use super::{a::A, c};\npub struct B(crate::studies::S);\n#[cfg(test)]\nmod tests { use crate::studies::T; }\n",
    )
    .unwrap();
    std::fs::write(src.join("studies.rs"), "pub struct S;\n").unwrap();
    let graph = ImportGraph::read(&src);
    let a = src.join("simulation/a.rs");
    let b = src.join("simulation/b.rs");
    assert_eq!(graph.circles().len(), 1);
    assert!(graph.arrows[&a].contains(&b));
    assert!(graph.arrows[&b].contains(&a));
    assert!(graph.arrows[&b].contains(&src.join("studies.rs")));
    assert_eq!(layer_of(&graph, &b), Some(0));
    assert_eq!(layer_of(&graph, &src.join("studies.rs")), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// ARCHITECTURE.md's tables of the simulator's rooms: `(room, what it
/// holds)` for every row whose room is a path under one of the layers.
fn architecture_rooms() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../ARCHITECTURE.md"),
    )
    .unwrap();
    let section = text
        .split("## The simulator's rooms")
        .nth(1)
        .expect("ARCHITECTURE.md has a section \"The simulator's rooms\"");
    let section = section.split("\n## ").next().unwrap();
    section
        .lines()
        .filter_map(|line| {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            let room = cells.get(1)?.strip_prefix('`')?.strip_suffix('`')?;
            LAYERS
                .iter()
                .any(|layer| room.starts_with(&format!("{layer}/")))
                .then(|| (room.to_string(), cells[2..].join("|")))
        })
        .collect()
}

#[test]
fn the_architecture_tables_name_every_room_of_the_simulator_and_no_other() {
    let src = crate_src("mecanum-sim");
    let rooms = architecture_rooms();
    assert!(rooms.len() > 20, "{rooms:?}");
    let mut wrong = Vec::new();
    for (room, _) in &rooms {
        if !src.join(room).exists() {
            wrong.push(format!(
                "ARCHITECTURE.md names `{room}`, which is not in the tree"
            ));
        }
    }
    let mut files = Vec::new();
    collect_rust_files(&src, &mut files);
    for file in files {
        let relative = file.strip_prefix(&src).unwrap().display().to_string();
        let is_layer_face = LAYERS.iter().any(|l| relative == format!("{l}/mod.rs"));
        if relative == "lib.rs" || is_layer_face {
            continue;
        }
        let named = rooms.iter().any(|(room, what)| {
            *room == relative
                || (room.ends_with('/')
                    && relative
                        .strip_prefix(room.as_str())
                        .is_some_and(|rest| what.contains(&format!("`{rest}`"))))
        });
        if !named {
            wrong.push(format!(
                "`{relative}` is in no row of ARCHITECTURE.md's \"The simulator's rooms\" (a row of its own, or named in its folder's row)"
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
