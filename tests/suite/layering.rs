//! The crate's layering, as `src/lib.rs` documents it in its "Layers" table: every `crate::`
//! or `super::` import of a top-level module points to its own layer or a lower one, no two
//! top-level modules import each other (directly or through others), and the README carries
//! the same table.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The layer table of lib.rs's crate docs: its lines without the `//! ` prefix.
fn layer_table_lines() -> Vec<String> {
    let lib = std::fs::read_to_string(src_dir().join("lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| l.strip_prefix("//! "))
        .filter(|l| l.starts_with('|'))
        .map(str::to_string)
        .collect()
}

/// Layer rank (0 low, 1 middle, 2 high) of each top-level module, from the table.
fn layers() -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for line in layer_table_lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let rank = match cells.get(1) {
            Some(&"low") => 0,
            Some(&"middle") => 1,
            Some(&"high") => 2,
            _ => continue,
        };
        for m in cells[2].split(',') {
            out.insert(m.trim().trim_matches('`').to_string(), rank);
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file: `systems/marine/mod.rs` → [systems, marine].
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    parts
}

/// The identifier at the start of `s`.
fn ident(s: &str) -> String {
    s.trim()
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// Top-level modules named by `crate::x…` and `super::…` paths of one file (comments and
/// `#[cfg(test)]` parts left out).
fn imports(text: &str, me: &[String]) -> BTreeSet<String> {
    let code: String = text
        .split("#[cfg(test)]")
        .next()
        .unwrap()
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices("crate::") {
        let before = code[..i].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let rest = &code[i + 7..];
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::X, b}`: every first segment in the braces.
            let group = &group[..group.find('}').unwrap_or(group.len())];
            for item in group.split(',') {
                let name = ident(item);
                if !name.is_empty() {
                    out.insert(name);
                }
            }
            continue;
        }
        let name = ident(rest);
        if !name.is_empty() {
            out.insert(name);
        }
    }
    // `super::x` from a file directly under a top-level module's folder names a sibling of
    // that module only when the file is the top-level module itself (src/x/mod.rs).
    if me.len() == 1 {
        for (i, _) in code.match_indices("super::") {
            let name = ident(&code[i + 7..]);
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

/// Edges between top-level modules: who imports whom.
fn edges() -> BTreeMap<String, BTreeSet<String>> {
    let src = src_dir();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let me = module_path(rel);
        if me == ["lib"] || me == ["main"] {
            continue;
        }
        let top = me[0].clone();
        let text = std::fs::read_to_string(&f).unwrap();
        for m in imports(&text, &me) {
            if m != top {
                out.entry(top.clone()).or_default().insert(m);
            }
        }
    }
    out
}

#[test]
fn every_top_level_module_has_a_layer() {
    let layers = layers();
    let mut top: Vec<String> = std::fs::read_dir(src_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() || p.extension().is_some_and(|x| x == "rs"))
        .map(|p| module_path(Path::new(p.file_name().unwrap()))[0].clone())
        .filter(|m| m != "lib" && m != "main")
        .collect();
    top.sort();
    top.dedup();
    let missing: Vec<&String> = top.iter().filter(|m| !layers.contains_key(*m)).collect();
    assert!(
        missing.is_empty(),
        "modules without a layer in lib.rs's table: {missing:?}"
    );
    assert!(
        layers.len() >= 15,
        "the layer table names {} modules",
        layers.len()
    );
}

#[test]
fn imports_never_point_to_a_higher_layer() {
    let layers = layers();
    let mut upward = Vec::new();
    for (from, tos) in edges() {
        for to in tos {
            if let (Some(a), Some(b)) = (layers.get(&from), layers.get(&to)) {
                if b > a {
                    upward.push(format!("{from} (layer {a}) imports {to} (layer {b})"));
                }
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

#[test]
fn no_import_cycle_between_top_level_modules() {
    let e = edges();
    // Depth-first search for a back edge; report the cycle it closes.
    fn visit(
        m: &str,
        e: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_string(), 1);
        stack.push(m.to_string());
        for n in e.get(m).into_iter().flatten() {
            match state.get(n.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = stack.iter().position(|s| s == n).unwrap();
                    let mut cycle = stack[start..].to_vec();
                    cycle.push(n.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(n, e, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(m.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in e.keys() {
        if state.get(m.as_str()).copied().unwrap_or(0) == 0 {
            let cycle = visit(m, &e, &mut state, &mut Vec::new());
            assert!(
                cycle.is_none(),
                "import cycle: {}",
                cycle.unwrap().join(" -> ")
            );
        }
    }
}

#[test]
fn the_check_sees_a_cycle_when_there_is_one() {
    // The scanner itself: `crate::` paths are found, comments and tests are not.
    let me = vec!["a".to_string()];
    let found = imports(
        "use crate::b::X;\nfn f() { crate::c::g(); }\nuse crate::{f::Y, g};\n// crate::d\n#[cfg(test)]\nuse crate::e;",
        &me,
    );
    assert_eq!(
        found.into_iter().collect::<Vec<_>>(),
        ["b", "c", "f", "g"].map(String::from).to_vec()
    );
}

#[test]
fn readme_carries_the_layer_table_of_the_crate_docs() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let table = layer_table_lines().join("\n");
    assert!(
        readme.contains(&table),
        "README.md's layer table differs from src/lib.rs's; copy it:\n{table}"
    );
}
