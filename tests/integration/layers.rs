//! The layer order of `docs/ARCHITECTURE.md`, checked: every `crate::…` path
//! in the library's code (comments and test modules left out) names a module
//! of the same layer or one below, the modules' graph has no cycle, and
//! within each folder no two files lean on each other. A planted upward
//! import fails it (see `an_upward_import_is_caught`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules, bottom layer first. A module may use
/// its own layer's and lower ones'; the graph as a whole has no cycle.
const LAYERS: &[&[&str]] = &[
    // 0: foundations
    &["math", "simd", "limits", "interrupt"],
    // 1: data and primitives
    &["domain", "particles", "kernels", "bodies", "comm", "exact", "fields"],
    // 2: algorithms, files and figures
    &["io", "plot", "geometry", "setup", "neighbours", "gravity", "physics", "surface", "integrate"],
    // 3: configuration (scene files parsed and checked)
    &["scene"],
    // 4: the split over ranks, and the engine every scheme runs in
    &["decomposition", "engine"],
    // 5: the schemes
    &["simulation", "gas"],
    // 6: experiments built on the library
    &["studies"],
    // 7: a scene run by the engine with its family's records (`sph run`)
    &["run"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// `text` without comments, string literals and what follows `#[cfg(test)]`.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let mut in_string = false;
        let mut previous = ' ';
        let mut kept = String::new();
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if !in_string && c == '/' && chars.get(i + 1) == Some(&'/') {
                break;
            }
            if c == '"' && previous != '\\' && previous != '\'' {
                in_string = !in_string;
            } else if !in_string {
                kept.push(c);
            }
            previous = c;
            i += 1;
        }
        out.push_str(&kept);
        out.push('\n');
    }
    out
}

/// The first path segments after each `prefix` in `code`, through groups:
/// `crate::{a::X, b}` gives `a` and `b`.
fn targets(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let mut rest = code;
    while let Some(at) = rest.find(prefix) {
        let before = rest[..at].chars().next_back();
        rest = &rest[at + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 1;
            let mut word = String::new();
            let mut at_start = true;
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    ',' if depth == 1 => at_start = true,
                    c if depth == 1 && at_start && (c.is_alphanumeric() || c == '_') => word.push(c),
                    _ => {
                        if !word.is_empty() {
                            found.insert(std::mem::take(&mut word));
                        }
                        if !c.is_whitespace() {
                            at_start = false;
                        }
                    }
                }
            }
            if !word.is_empty() {
                found.insert(word);
            }
        } else {
            let word: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !word.is_empty() {
                found.insert(word);
            }
        }
    }
    found
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// A cycle of `graph`, if it has one.
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), 1);
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            match state.get(next.as_str()) {
                Some(1) => {
                    let from = path.iter().position(|n| n == next).unwrap();
                    let mut found = path[from..].to_vec();
                    found.push(next.clone());
                    return Some(found);
                }
                Some(_) => {}
                None => {
                    if let Some(found) = visit(next, graph, state, path) {
                        return Some(found);
                    }
                }
            }
        }
        path.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in graph.keys() {
        if !state.contains_key(node.as_str())
            && let Some(found) = visit(node, graph, &mut state, &mut Vec::new())
        {
            return Some(found);
        }
    }
    None
}

/// What is wrong with the layering of the files `(path under src, text)`.
fn faults(files: &[(String, String)]) -> Vec<String> {
    let mut faults = Vec::new();
    let mut modules: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    // Sibling files of each folder (`mod.rs` aside): folder → file → siblings it uses.
    let mut siblings: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (path, text) in files {
        let parts: Vec<&str> = path.trim_end_matches(".rs").split('/').collect();
        let code = code_of(text);
        let in_bin = parts[0] == "main" || parts[0] == "cli";
        if parts.last() == Some(&"tests") {
            continue;
        }
        if !in_bin && parts[0] != "lib" {
            let own = parts[0];
            let Some(own_layer) = layer_of(own) else {
                faults.push(format!("src/{path}: the module `{own}` is in no layer of the table"));
                continue;
            };
            for target in targets(&code, "crate::") {
                if target == own {
                    continue;
                }
                match layer_of(&target) {
                    Some(l) if l > own_layer => faults.push(format!(
                        "src/{path}: `{own}` (layer {own_layer}) uses `crate::{target}` (layer {l}), a layer above"
                    )),
                    Some(_) => {
                        modules.entry(own.to_string()).or_default().insert(target);
                    }
                    None => {}
                }
            }
        }
        // Siblings: `super::x` from a file in the folder of x.
        if parts.len() >= 2 && parts.last() != Some(&"mod") {
            let folder = parts[..parts.len() - 1].join("/");
            let name = parts[parts.len() - 1].to_string();
            let used = targets(&code, "super::");
            let entry = siblings.entry(folder).or_default().entry(name).or_default();
            entry.extend(used);
        }
    }
    if let Some(found) = cycle(&modules) {
        faults.push(format!("the modules form a cycle: {}", found.join(" → ")));
    }
    for (folder, files) in &siblings {
        let graph: BTreeMap<String, BTreeSet<String>> = files
            .iter()
            .map(|(f, used)| (f.clone(), used.iter().filter(|u| files.contains_key(*u) && *u != f).cloned().collect()))
            .collect();
        if let Some(found) = cycle(&graph) {
            faults.push(format!("the files of src/{folder} form a cycle: {}", found.join(" → ")));
        }
    }
    faults
}

/// The crate's sources, as `(path under src, text)`.
fn crate_sources() -> Vec<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    sources(&src)
        .into_iter()
        .map(|p| (p.strip_prefix(&src).unwrap().display().to_string(), std::fs::read_to_string(&p).unwrap()))
        .collect()
}

#[test]
fn imports_follow_the_layers_and_close_no_cycle() {
    let files = crate_sources();
    assert!(files.len() > 100, "found only {} files", files.len());
    let faults = faults(&files);
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

#[test]
fn every_module_is_in_the_table_and_the_architecture() {
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    let architecture =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/ARCHITECTURE.md")).unwrap();
    for line in lib.lines() {
        if let Some(name) = line.trim().strip_prefix("pub mod ").and_then(|r| r.strip_suffix(';')) {
            assert!(layer_of(name).is_some(), "`{name}` of src/lib.rs is in no layer of the table here");
            assert!(architecture.contains(&format!("`{name}`")), "`{name}` is not in docs/ARCHITECTURE.md");
        }
    }
}

#[test]
fn an_upward_import_is_caught() {
    let mut files = crate_sources();
    // Planted: `math` (layer 0) uses `scene`; the engine's `folder` and
    // `link` lean on each other; `io` and `geometry` on each other.
    let plant = |files: &mut Vec<(String, String)>, path: &str, line: &str| {
        let file = files.iter_mut().find(|(p, _)| p == path).unwrap();
        file.1 = format!("{line}\n{}", file.1);
    };
    plant(&mut files, "math.rs", "use crate::scene::Scene;");
    plant(&mut files, "engine/folder.rs", "use super::link::together;");
    plant(&mut files, "engine/link.rs", "use super::folder::Job;");
    plant(&mut files, "io/mod.rs", "use crate::geometry::Mesh;");
    let all = faults(&files).join("\n");
    assert!(all.contains("`math` (layer 0) uses `crate::scene` (layer 3)"), "{all}");
    assert!(all.contains("the files of src/engine form a cycle"), "{all}");
    assert!(all.contains("the modules form a cycle") && all.contains("geometry") && all.contains("io"), "{all}");
    // Comments, strings and test modules are not imports.
    let quiet = [(
        "math.rs".to_string(),
        "// crate::scene\nconst A: &str = \"crate::scene\";\n#[cfg(test)]\nmod t { use crate::scene; }\n".to_string(),
    )];
    assert!(faults(&quiet).is_empty(), "{:?}", faults(&quiet));
}

/// The files of the schemes that build from a scene: only these read the
/// scene's types; a step, its rates and its solvers read the settings types
/// their own modules define (`integrate::IntegratorKind`,
/// `physics::density::DensityMethod`, `physics::pressure::SolverMethod`, …).
const BUILDERS: &[&str] = &[
    "simulation/build.rs",
    "simulation/state.rs",
    "simulation/distributed.rs",
    "simulation/open_boundaries.rs",
    "gas/build.rs",
    "gas/state.rs",
    "gas/distributed.rs",
    "gas/problems/kelvin_helmholtz.rs",
];

/// The files of `files` in the schemes that use `scene` without being builders.
fn scene_readers(files: &[(String, String)]) -> Vec<String> {
    files
        .iter()
        .filter(|(path, _)| path.starts_with("simulation/") || path.starts_with("gas/"))
        // Test modules build their scenes.
        .filter(|(path, _)| !BUILDERS.contains(&path.as_str()) && !path.ends_with("tests.rs"))
        .filter(|(_, text)| code_of(text).contains("crate::scene"))
        .map(|(path, _)| path.clone())
        .collect()
}

#[test]
fn only_the_builders_of_the_schemes_read_the_scene() {
    let files = crate_sources();
    assert_eq!(scene_readers(&files), Vec::<String>::new());
    // Planted: the WCSPH rates read the scene's density table.
    let mut planted = files.clone();
    let rates = planted.iter_mut().find(|(p, _)| p == "simulation/rates.rs").unwrap();
    rates.1 = format!("use crate::scene::DensityConfig;\n{}", rates.1);
    assert_eq!(scene_readers(&planted), ["simulation/rates.rs"]);
}
