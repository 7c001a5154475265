//! No two files of a crate import each other, directly or round a longer
//! loop (issue 16): a concept that needs two files each using the other is
//! one concept split badly, or two that share a third. Every crate of the
//! workspace is read as text: each file is a module, and a path `crate::…`
//! or `super::…` outside comments and the unit tests is an edge to the
//! deepest file module it names. A module's use of its own ancestors (a
//! child naming its parent's items) is not an edge, since a parent
//! declaring its children is not an import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every `src` folder of a crate in the workspace (its lib.rs or main.rs).
fn crate_sources() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root().to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if !p.is_dir() || name.starts_with('.') || name == "target" {
                continue;
            }
            if name == "src" && (p.join("lib.rs").is_file() || p.join("main.rs").is_file()) {
                out.push(p.clone());
            }
            stack.push(p);
        }
    }
    out.sort();
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module a file is: its path below `src`, `mod.rs`, `lib.rs` and
/// `main.rs` standing for their folder.
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Module = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// The text without comments (doc links are not imports) and without the
/// unit tests at the end of the file.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

fn ident_at(s: &[u8], mut i: usize) -> (String, usize) {
    let start = i;
    while i < s.len() && (s[i].is_ascii_alphanumeric() || s[i] == b'_') {
        i += 1;
    }
    (String::from_utf8_lossy(&s[start..i]).into_owned(), i)
}

/// The paths named after `crate::` or `super::` (a `{a, b::c}` group gives
/// one path per item), resolved against module `m` to absolute paths.
fn named_paths(code: &str, m: &Module) -> Vec<Module> {
    let s = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let boundary = i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_');
        let (word, end) = ident_at(s, i);
        if word.is_empty() {
            i += 1;
            continue;
        }
        if !boundary || (word != "crate" && word != "super") {
            i = end;
            continue;
        }
        let mut base: Module = if word == "crate" {
            Vec::new()
        } else {
            m.clone()
        };
        if word == "super" {
            base.pop();
        }
        let mut j = end;
        let mut path = base;
        loop {
            if !code[j..].starts_with("::") {
                break;
            }
            j += 2;
            if code[j..].starts_with('{') {
                let close = code[j..].find('}').map_or(code.len(), |k| j + k);
                for item in code[j + 1..close].split(',') {
                    let head = item.trim().split("::").next().unwrap_or("").trim();
                    if !head.is_empty() && head != "self" {
                        let mut p = path.clone();
                        p.push(head.to_string());
                        out.push(p);
                    }
                }
                j = close;
                break;
            }
            let (w, e) = ident_at(s, j);
            if w.is_empty() {
                break;
            }
            if w == "super" {
                path.pop();
            } else {
                path.push(w);
            }
            j = e;
        }
        out.push(path);
        i = j.max(i + 1);
    }
    out
}

/// The import graph of one crate: file module to the file modules it uses.
fn graph(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeMap<Module, PathBuf> = files
        .iter()
        .map(|f| (module_of(src, f), f.clone()))
        .collect();
    let mut g: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, file) in &modules {
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let edges = g.entry(m.clone()).or_default();
        for path in named_paths(&code, m) {
            let Some(target) = (0..=path.len())
                .rev()
                .map(|k| path[..k].to_vec())
                .find(|p| modules.contains_key(p))
            else {
                continue;
            };
            let ancestor = target.len() <= m.len() && m[..target.len()] == target[..];
            if !ancestor {
                edges.insert(target);
            }
        }
    }
    g
}

/// One loop of the graph, if there is one, as the modules along it.
fn a_cycle(g: &BTreeMap<Module, BTreeSet<Module>>) -> Option<Vec<Module>> {
    fn visit(
        m: &Module,
        g: &BTreeMap<Module, BTreeSet<Module>>,
        done: &mut BTreeSet<Module>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        if let Some(at) = stack.iter().position(|s| s == m) {
            let mut cycle = stack[at..].to_vec();
            cycle.push(m.clone());
            return Some(cycle);
        }
        if done.contains(m) {
            return None;
        }
        stack.push(m.clone());
        for next in g.get(m).into_iter().flatten() {
            if let Some(c) = visit(next, g, done, stack) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(m.clone());
        None
    }
    let mut done = BTreeSet::new();
    g.keys()
        .find_map(|m| visit(m, g, &mut done, &mut Vec::new()))
}

fn show(m: &Module) -> String {
    if m.is_empty() {
        "crate root".into()
    } else {
        m.join("::")
    }
}

#[test]
fn no_two_files_of_a_crate_import_each_other() {
    let sources = crate_sources();
    assert!(sources.len() >= 10, "the workspace's crates: {sources:?}");
    let mut loops = Vec::new();
    for src in &sources {
        if let Some(c) = a_cycle(&graph(src)) {
            let path: Vec<String> = c.iter().map(show).collect();
            loops.push(format!("{}: {}", src.display(), path.join(" -> ")));
        }
    }
    assert!(loops.is_empty(), "import cycles:\n{}", loops.join("\n"));
}

#[test]
fn the_cycle_check_sees_a_loop_through_a_group_and_super() {
    // a uses b through a `{...}` group, b uses a through `super`: a loop.
    let a = code_of("use crate::x::{b::Thing, Other};\n// crate::c is a comment\n");
    let b = code_of("use super::a::Item;\n#[cfg(test)]\nmod tests { use crate::c; }\n");
    let (ma, mb): (Module, Module) = (vec!["x".into(), "a".into()], vec!["x".into(), "b".into()]);
    let mut g: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, code) in [(&ma, &a), (&mb, &b)] {
        let paths = named_paths(code, m);
        assert!(
            paths
                .iter()
                .all(|p| p.first().map(String::as_str) == Some("x")),
            "{paths:?}"
        );
        let known = [&ma, &mb];
        let edges = g.entry(m.clone()).or_default();
        for p in paths {
            if let Some(t) = known.iter().find(|k| p.starts_with(k)) {
                if *t != m {
                    edges.insert((*t).clone());
                }
            }
        }
    }
    let cycle = a_cycle(&g).expect("a and b import each other");
    assert_eq!(cycle.len(), 3, "{cycle:?}");
    g.get_mut(&mb).unwrap().clear();
    assert!(a_cycle(&g).is_none());
}
