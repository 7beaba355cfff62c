//! The module graph under `src/`, read from the `crate::…` paths of its files. The folders of
//! `src/` are the layers of the table in `src/lib.rs`, in that order: a layer imports only from
//! the layers above it, the table names every folder in the order of [`LAYERS`], and within a
//! layer the modules form no import circle. The CLI glue under `src/cli/` is compiled only into
//! the binary: the library neither declares nor uses it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The layers, top (imports nothing of the crate) to bottom (may import every layer above).
const LAYERS: [&str; 10] = [
    "math",
    "mechanics",
    "model",
    "stiffness",
    "analysis",
    "forces",
    "exact",
    "scenario",
    "run",
    "present",
];

/// The modules of `src/` two levels deep (`run::point` for `src/run/point.rs`, `model` for
/// `src/model/mod.rs`, `mechanics::shape` for everything under `src/mechanics/shape/`), each
/// with the text of its files; `cli` for the binary's glue.
fn modules() -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir("src").unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        if name == "lib" || name == "main" {
            continue;
        }
        if path.is_dir() && name != "cli" {
            for inner in std::fs::read_dir(&path).unwrap() {
                let inner = inner.unwrap().path();
                let stem = inner.file_stem().unwrap().to_str().unwrap().to_owned();
                let key = if stem == "mod" {
                    name.clone()
                } else {
                    format!("{name}::{stem}")
                };
                let mut text = String::new();
                collect(&inner, &mut text);
                out.entry(key).or_insert_with(String::new).push_str(&text);
            }
        } else {
            let mut text = String::new();
            collect(&path, &mut text);
            out.entry(name).or_insert_with(String::new).push_str(&text);
        }
    }
    out
}

/// The layer of a module: its first path segment.
fn layer(module: &str) -> &str {
    module.split("::").next().unwrap_or(module)
}

fn collect(path: &Path, text: &mut String) {
    if path.is_dir() {
        for entry in std::fs::read_dir(path).unwrap() {
            collect(&entry.unwrap().path(), text);
        }
    } else if path.extension().is_some_and(|e| e == "rs") {
        let source = std::fs::read_to_string(path).unwrap();
        for line in source.lines() {
            // Comments (and doc links) are not uses.
            text.push_str(line.split("//").next().unwrap_or(""));
            text.push('\n');
        }
    }
}

/// The path at the start of `s` (`a::b::C` of `a::b::C;`), up to its first `{` or non-path
/// character.
fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
        .unwrap_or(s.len());
    s[..end].trim_end_matches(':')
}

/// The paths after every `crate::` in `text` (`a::b::C`, or `d` of `d::{e, f}`), including
/// each item of a `crate::{a, b::c, d::{e}}` group.
fn crate_uses(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (at, _) in text.match_indices("crate::") {
        let rest = &text[at + "crate::".len()..];
        let Some(group) = rest.strip_prefix('{') else {
            out.insert(ident(rest).to_owned());
            continue;
        };
        let (mut depth, mut start) = (0usize, 0usize);
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    out.insert(ident(group[start..].trim_start()).to_owned());
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    out.insert(ident(group[start..].trim_start()).to_owned());
                    start = i + 1;
                }
                _ => {}
            }
        }
    }
    out
}

/// The module a `crate::` path names: its first two segments where they are a module
/// (`run::sweep`), else its first (`model` of `model::Grasp`).
fn module_of<'a>(path: &str, modules: &'a BTreeMap<String, String>) -> Option<&'a str> {
    let mut parts = path.split("::");
    let first = parts.next()?;
    let two = parts.next().map(|second| format!("{first}::{second}"));
    two.as_deref()
        .and_then(|t| modules.get_key_value(t))
        .or_else(|| modules.get_key_value(first))
        .map(|(k, _)| k.as_str())
}

/// Module → the other modules it uses.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let modules = modules();
    modules
        .iter()
        .map(|(name, text)| {
            let uses = crate_uses(text)
                .iter()
                .filter_map(|u| module_of(u, &modules))
                .filter(|u| u != name)
                .map(str::to_owned)
                .collect();
            (name.clone(), uses)
        })
        .collect()
}

/// Every module `from` reaches through the graph.
fn reach(graph: &BTreeMap<String, BTreeSet<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_owned()];
    while let Some(m) = stack.pop() {
        for next in graph.get(&m).into_iter().flatten() {
            if seen.insert(next.clone()) {
                stack.push(next.clone());
            }
        }
    }
    seen
}

#[test]
fn the_scanner_reads_paths_and_groups() {
    let text = "use crate::a::B;\nuse crate::{c, d::{E, F}, g::H};\nlet x = crate::i::j();";
    let want: BTreeSet<String> = ["a::B", "c", "d", "g::H", "i::j"].map(String::from).into();
    assert_eq!(crate_uses(text), want);
}

#[test]
fn no_import_circle() {
    let graph = graph();
    assert!(graph.len() >= 30, "modules found: {:?}", graph.keys());
    for (module, uses) in &graph {
        for used in uses {
            assert!(
                !reach(&graph, used).contains(module),
                "circle: {module} uses {used}, which reaches {module} again"
            );
        }
    }
}

#[test]
fn the_folders_are_the_layers_of_the_table() {
    let modules = modules();
    let found: BTreeSet<&str> = modules
        .keys()
        .map(|m| layer(m))
        .filter(|l| *l != "cli")
        .collect();
    let want: BTreeSet<&str> = LAYERS.into();
    assert_eq!(
        found, want,
        "a top-level module of src/ is not a layer of LAYERS (or gone)"
    );
    // The table of src/lib.rs names the layers in this order.
    let lib = std::fs::read_to_string("src/lib.rs").unwrap();
    let table: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("//! | [`"))
        .filter_map(|l| l.split('`').next())
        .collect();
    assert_eq!(table, LAYERS, "the layer table of src/lib.rs");
}

#[test]
fn each_layer_imports_only_from_the_layers_above() {
    let graph = graph();
    let rank = |m: &str| LAYERS.iter().position(|l| *l == layer(m));
    for (module, uses) in &graph {
        let Some(own) = rank(module) else { continue };
        for used in uses {
            let theirs = rank(used).unwrap_or(usize::MAX);
            assert!(
                theirs <= own,
                "{module} (layer {}) uses {used} (layer {}), which lies below it",
                LAYERS[own],
                layer(used)
            );
        }
    }
}

#[test]
fn the_order_check_sees_every_layer() {
    // Not vacuous: the graph has edges from the bottom layers to the top ones.
    let graph = graph();
    for (module, used) in [
        ("run::sweep", "run::point"),
        ("present::report", "analysis"),
        ("forces::stability_opt", "math::eigen"),
    ] {
        assert!(
            graph[module].contains(used),
            "{module} -> {:?}",
            graph[module]
        );
    }
}

#[test]
fn the_cli_glue_is_only_in_the_binary() {
    let graph = graph();
    assert!(
        graph.contains_key("cli"),
        "modules found: {:?}",
        graph.keys()
    );
    let lib = std::fs::read_to_string("src/lib.rs").unwrap();
    for line in lib.lines() {
        let code = line.split("//").next().unwrap_or("").trim();
        assert!(
            !(code.contains("mod cli") || code.contains("mod commands")),
            "src/lib.rs declares CLI glue: {line}"
        );
    }
    let main = std::fs::read_to_string("src/main.rs").unwrap();
    assert!(
        main.contains("pub mod commands;"),
        "src/main.rs no longer holds the CLI glue"
    );
    for (module, uses) in &graph {
        assert!(
            !uses.contains("cli"),
            "library module {module} uses the CLI glue"
        );
    }
}
