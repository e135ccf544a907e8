//! The workspace's shape, as docs/architecture.md states it, checked on the sources: which
//! crate may depend on which, no import circle between the modules of a crate, no library file
//! over 800 lines of code (tests aside), and no `unsafe` anywhere.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Each crate and the workspace crates it may depend on (normal dependencies). This table is
/// the one in docs/architecture.md.
const ALLOWED: [(&str, &[&str]); 9] = [
    ("vfrcas-core", &[]),
    ("vfrcas-planner", &["vfrcas-core"]),
    ("vfrcas-formats", &["vfrcas-core"]),
    ("vfrcas-plot", &[]),
    (
        "vfrcas-live",
        &["vfrcas-core", "vfrcas-formats", "vfrcas-plot"],
    ),
    (
        "vfrcas-sim",
        &[
            "vfrcas-core",
            "vfrcas-planner",
            "vfrcas-formats",
            "vfrcas-plot",
        ],
    ),
    (
        "vfrcas-eval",
        &[
            "vfrcas-core",
            "vfrcas-planner",
            "vfrcas-formats",
            "vfrcas-plot",
            "vfrcas-sim",
        ],
    ),
    ("vfrcas-fuzzing", &["vfrcas-formats", "vfrcas-live"]),
    (
        "vfrcas-cli",
        &[
            "vfrcas-core",
            "vfrcas-formats",
            "vfrcas-live",
            "vfrcas-sim",
            "vfrcas-eval",
        ],
    ),
];

const MAX_CODE_LINES: usize = 800;

fn crates() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("Cargo.toml").is_file())
        .collect();
    v.sort();
    v
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The part of a source file before its unit tests.
fn code_of(text: &str) -> &str {
    match text.find("\n#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    }
}

/// `code` without its comment lines (a doc link to a module is not an import of it).
fn without_comments(code: &str) -> String {
    code.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_crate_depends_only_on_the_crates_its_layer_allows() {
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.into_iter().collect();
    let mut seen = BTreeSet::new();
    for dir in crates() {
        let text = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
        let manifest: toml::Table = toml::from_str(&text).unwrap();
        let name = manifest["package"]["name"].as_str().unwrap().to_string();
        let Some(may) = allowed.get(name.as_str()) else {
            panic!("{name} is not in the table of docs/architecture.md (and of this test)");
        };
        seen.insert(name.clone());
        let deps = manifest
            .get("dependencies")
            .and_then(|d| d.as_table())
            .cloned()
            .unwrap_or_default();
        for dep in deps.keys().filter(|d| d.starts_with("vfrcas-")) {
            assert!(
                may.contains(&dep.as_str()),
                "{name} depends on {dep}, which its layer does not allow ({may:?})"
            );
        }
    }
    assert_eq!(seen.len(), ALLOWED.len(), "{seen:?}");
}

/// The modules a file refers to by `crate::name` (top level) or, inside a folder module,
/// `super::name` (a sibling), in its code outside the unit tests.
fn references(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let after = &rest[i + prefix.len()..];
        let name: String = after
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
        rest = after;
    }
    // `use crate::{a, b::c}`
    let mut rest = code;
    let open = format!("{prefix}{{");
    while let Some(i) = rest.find(&open) {
        let after = &rest[i + open.len()..];
        let end = after.find('}').unwrap_or(after.len());
        for part in after[..end].split(',') {
            let name: String = part
                .trim()
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() {
                out.insert(name);
            }
        }
        rest = after;
    }
    out
}

fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(n) {
            Some(1) => {
                let at = path.iter().position(|p| p == n).unwrap();
                let mut c = path[at..].to_vec();
                c.push(n.to_string());
                return Some(c);
            }
            Some(2) => return None,
            _ => {}
        }
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, graph, state, path) {
                return Some(c);
            }
        }
        path.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if let Some(c) = visit(n, graph, &mut state, &mut Vec::new()) {
            return Some(c);
        }
    }
    None
}

/// Top-level module name of a file under `src/` (`modes/cpr.rs` -> `modes`), and, for a file
/// in a folder module, the folder and its own name among its siblings.
fn module_of(src: &Path, file: &Path) -> (String, Option<(String, String)>) {
    let rel = file.strip_prefix(src).unwrap();
    let parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_str().unwrap().trim_end_matches(".rs").to_string())
        .collect();
    let top = parts[0].clone();
    let sibling = (parts.len() == 2 && parts[1] != "mod").then(|| (top.clone(), parts[1].clone()));
    (top, sibling)
}

#[test]
fn no_crate_has_an_import_circle_between_its_modules() {
    let mut checked = 0;
    for dir in crates() {
        let src = dir.join("src");
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let tops: BTreeSet<String> = files.iter().map(|f| module_of(&src, f).0).collect();
        let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        let mut siblings: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        for f in &files {
            let text = std::fs::read_to_string(f).unwrap();
            let code = without_comments(code_of(&text));
            let code = code.as_str();
            let (top, sibling) = module_of(&src, f);
            if top == "lib" || top == "main" {
                continue;
            }
            let refs = references(code, "crate::");
            let e = graph.entry(top.clone()).or_default();
            e.extend(refs.into_iter().filter(|r| *r != top && tops.contains(r)));
            if let Some((folder, name)) = sibling {
                let refs = references(code, "super::");
                siblings
                    .entry(folder)
                    .or_default()
                    .entry(name.clone())
                    .or_default()
                    .extend(refs.into_iter().filter(|r| *r != name));
            }
        }
        let crate_name = dir.file_name().unwrap().to_str().unwrap().to_string();
        if let Some(c) = find_cycle(&graph) {
            panic!(
                "{crate_name}: modules import each other: {}",
                c.join(" -> ")
            );
        }
        for (folder, g) in &siblings {
            let names: BTreeSet<&String> = g.keys().collect();
            let g: BTreeMap<String, BTreeSet<String>> = g
                .iter()
                .map(|(k, v)| {
                    let v = v.iter().filter(|x| names.contains(x)).cloned().collect();
                    (k.clone(), v)
                })
                .collect();
            if let Some(c) = find_cycle(&g) {
                panic!(
                    "{crate_name}/{folder}: files import each other: {}",
                    c.join(" -> ")
                );
            }
        }
        checked += 1;
    }
    assert!(checked >= 9);
}

#[test]
fn cycle_detection_finds_a_planted_circle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("run".into()).or_default().insert("checks".into());
    g.entry("checks".into())
        .or_default()
        .insert("scenario".into());
    assert_eq!(find_cycle(&g), None);
    g.entry("scenario".into()).or_default().insert("run".into());
    assert!(find_cycle(&g).is_some());
    let refs = references(
        "use crate::{checks::Check, scenario};\nlet x = crate::run::go();",
        "crate::",
    );
    assert_eq!(
        refs.into_iter().collect::<Vec<_>>(),
        ["checks", "run", "scenario"]
    );
}

#[test]
fn no_library_file_is_over_800_lines_of_code_and_none_is_unsafe() {
    let mut over = Vec::new();
    for dir in crates() {
        let mut files = Vec::new();
        rust_files(&dir.join("src"), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let rel = f
                .strip_prefix(root())
                .unwrap()
                .to_str()
                .unwrap()
                .replace("crates/vfrcas-cli/../../", "");
            let rel = rel.trim_start_matches("./").to_string();
            let code = code_of(&text);
            assert!(
                !code.contains("unsafe {") && !code.contains("unsafe fn"),
                "{rel}: unsafe code"
            );
            if f.file_name()
                .is_some_and(|n| n == "lib.rs" || n == "main.rs")
            {
                assert!(
                    text.contains("#![forbid(unsafe_code)]"),
                    "{rel}: no #![forbid(unsafe_code)]"
                );
            }
            let n = code.lines().count();
            if n > MAX_CODE_LINES {
                over.push(format!("{rel}: {n} lines of code"));
            }
        }
    }
    assert!(over.is_empty(), "{over:#?}");
}
