//! The module graph under `src/` (issue 8): which top-level module uses which, read from the
//! `crate::…` paths of its files. There is no import circle, and the computation modules do
//! not reach the presentation ones (`output`, `report`). The CLI glue under `src/cli/` is
//! compiled only into the binary: the library neither declares nor uses it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level modules (`src/X.rs` or `src/X/…`), each with the text of its files.
fn modules() -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for entry in std::fs::read_dir("src").unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        if name == "lib" || name == "main" {
            continue;
        }
        let mut text = String::new();
        collect(&path, &mut text);
        out.entry(name).or_insert_with(String::new).push_str(&text);
    }
    out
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

fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The first path segments after every `crate::` in `text`, including each item of a
/// `crate::{a, b::c, d::{e}}` group.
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

/// Module → the other top-level modules it uses.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let modules = modules();
    modules
        .iter()
        .map(|(name, text)| {
            let uses = crate_uses(text)
                .into_iter()
                .filter(|u| u != name && modules.contains_key(u))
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
    let want: BTreeSet<String> = ["a", "c", "d", "g", "i"].map(String::from).into();
    assert_eq!(crate_uses(text), want);
}

#[test]
fn no_import_circle() {
    let graph = graph();
    assert!(graph.len() >= 15, "modules found: {:?}", graph.keys());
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
fn computation_does_not_reach_presentation() {
    let graph = graph();
    let presentation = ["output", "report", "cli"];
    for module in [
        "eigen",
        "analysis",
        "detail",
        "equilibrium",
        "stiffness",
        "point",
    ] {
        let reached = reach(&graph, module);
        for p in presentation {
            assert!(!reached.contains(p), "{module} reaches {p}: {reached:?}");
        }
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
