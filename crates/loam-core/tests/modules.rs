//! loam-core's modules import each other without a circle: no module imports, directly or
//! through others, a module that imports it back. Read from the sources (comments aside), over
//! the top-level modules of `src/` (a folder is one module), with the crate root's re-exports
//! (`crate::State`, `crate::World`) resolved to the modules they come from.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn code_lines(src: &str) -> impl Iterator<Item = &str> {
    src.lines().map(|l| l.split("//").next().unwrap())
}

fn identifiers_after<'a>(line: &'a str, prefix: &str) -> Vec<&'a str> {
    line.match_indices(prefix)
        .map(|(i, _)| {
            let rest = &line[i + prefix.len()..];
            let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
            &rest[..end]
        })
        .filter(|s| !s.is_empty())
        .collect()
}

/// Names the crate root re-exports, to the module they come from (`State` to `state`).
fn root_exports(lib: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for line in code_lines(lib).filter(|l| l.trim_start().starts_with("pub use ")) {
        let path = line.trim_start().trim_start_matches("pub use ").trim_end_matches(';');
        let module = path.split("::").next().unwrap().to_string();
        let names = path.rsplit("::").next().unwrap().trim_matches(|c| c == '{' || c == '}');
        for name in names.split(',').map(|n| n.trim()).filter(|n| !n.is_empty()) {
            out.insert(name.to_string(), module.clone());
        }
    }
    out
}

fn import_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let exports = root_exports(&lib);
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let relative = file.strip_prefix(&src).unwrap();
        let first = relative.components().next().unwrap().as_os_str().to_string_lossy().to_string();
        if first == "lib.rs" {
            continue;
        }
        let module = first.trim_end_matches(".rs").to_string();
        let text = std::fs::read_to_string(&file).unwrap();
        let imports = graph.entry(module.clone()).or_default();
        for line in code_lines(&text) {
            for name in identifiers_after(line, "crate::") {
                let target = exports.get(name).cloned().unwrap_or_else(|| name.to_string());
                if target != module && target != "wgpu" {
                    imports.insert(target);
                }
            }
            // `use crate::{a, b}` names modules or root items inside braces.
            if let Some(group) = line.split("crate::{").nth(1) {
                for name in group.split('}').next().unwrap().split(',').map(|n| n.trim().split("::").next().unwrap().trim()) {
                    let target = exports.get(name).cloned().unwrap_or_else(|| name.to_string());
                    if !target.is_empty() && target != module && target != "self" {
                        imports.insert(target);
                    }
                }
            }
        }
    }
    graph
}

/// A circle through `start`, if any (depth first).
fn circle_from(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    fn walk(graph: &BTreeMap<String, BTreeSet<String>>, start: &str, at: &str, path: &mut Vec<String>, seen: &mut BTreeSet<String>) -> bool {
        for next in graph.get(at).into_iter().flatten() {
            if next == start {
                path.push(next.clone());
                return true;
            }
            if seen.insert(next.clone()) {
                path.push(next.clone());
                if walk(graph, start, next, path, seen) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let mut path = vec![start.to_string()];
    walk(graph, start, start, &mut path, &mut BTreeSet::new()).then_some(path)
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let graph = import_graph();
    assert!(graph.len() >= 15, "read the modules of src/: {:?}", graph.keys());
    assert!(graph["gpu"].contains("kernels") && graph["cpu"].contains("units"), "the graph holds real imports: {graph:?}");
    for module in graph.keys() {
        if let Some(circle) = circle_from(&graph, module) {
            panic!("import circle: {}", circle.join(" -> "));
        }
    }
}

#[test]
fn the_circle_check_finds_a_circle() {
    let mut graph = BTreeMap::new();
    graph.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    graph.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    graph.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(circle_from(&graph, "a").unwrap(), ["a", "b", "c", "a"]);
    graph.get_mut("c").unwrap().clear();
    assert!(circle_from(&graph, "a").is_none());
}
