//! The import graph of every crate has no loop, seen at
//! two grains:
//!
//! - **files**: no two files import each other, directly or round a longer
//!   loop. A concept that needs two files each using the other is one
//!   concept split badly, or two that share a third.
//! - **layers**: in every folder, the sub-modules (a file, or a folder taken
//!   whole) import each other without a loop, so each folder's children
//!   stand in an order, lower ones never reaching up. `runtime` using
//!   `report` while one file of `report` uses one of `runtime` is a loop
//!   between layers even when no two files close it.
//!
//! Every crate of the workspace is read as text: each file is a module, and
//! a path `crate::…` or `super::…` outside comments and the unit tests is
//! an edge to the deepest file module it names. A path through a module's
//! re-export (`pub use local::LocalSite;` in `runtime/mod.rs`) is followed
//! to the file that defines the item, so a child reaching a sibling through
//! its parent is seen. A module's use of its ancestors' own items is not an
//! edge, since a parent declaring its children is not an import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;
type Graph = BTreeMap<Module, BTreeSet<Module>>;
/// What a module re-exports: (module, name it is known by there) to the
/// absolute path it stands for.
type Reexports = BTreeMap<(Module, String), Module>;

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
                    let mut p = path.clone();
                    for seg in item.trim().split("::").map(str::trim) {
                        let seg = seg.split_whitespace().next().unwrap_or("");
                        if seg.is_empty() || seg == "self" || seg == "{" {
                            break;
                        }
                        p.push(seg.trim_start_matches('{').to_string());
                    }
                    if p.len() > path.len() {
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

/// The re-exports of module `m`: each `pub use` (any visibility) of a path
/// relative to `m`, to `crate` or to `super`, one entry per name it binds
/// (`as` renames are followed; a `*` glob binds the name `*`).
fn reexports_of(code: &str, m: &Module, out: &mut Reexports) {
    let mut rest = code;
    while let Some(at) = rest.find("pub") {
        let before_ok = at == 0 || {
            let c = rest.as_bytes()[at - 1];
            !(c.is_ascii_alphanumeric() || c == b'_')
        };
        let after = rest[at + 3..].trim_start();
        let after = if let Some(a) = after.strip_prefix('(') {
            a.find(')').map_or(after, |k| a[k + 1..].trim_start())
        } else {
            after
        };
        let Some(body) = after.strip_prefix("use ").filter(|_| before_ok) else {
            rest = &rest[at + 3..];
            continue;
        };
        let end = body.find(';').unwrap_or(body.len());
        bind(body[..end].trim(), m, m.clone(), out);
        rest = &body[end..];
    }
}

/// Binds the names of one use tree `tree`, whose paths start from `prefix`.
fn bind(tree: &str, m: &Module, prefix: Module, out: &mut Reexports) {
    let tree = tree.trim();
    if tree.is_empty() {
        return;
    }
    if let Some(inner) = tree.strip_prefix('{').and_then(|t| t.strip_suffix('}')) {
        let mut depth = 0;
        let mut start = 0;
        for (k, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    bind(&inner[start..k], m, prefix.clone(), out);
                    start = k + 1;
                }
                _ => {}
            }
        }
        bind(&inner[start..], m, prefix, out);
        return;
    }
    let (head, tail) = match tree.find("::") {
        Some(k) => (tree[..k].trim(), Some(&tree[k + 2..])),
        None => (tree, None),
    };
    let mut path = prefix;
    match head {
        "crate" => path.clear(),
        "super" => {
            path.pop();
        }
        "self" if tail.is_none() => return,
        "self" => {}
        "*" => {
            out.insert((m.clone(), "*".into()), path);
            return;
        }
        _ => {
            let name = head.split_whitespace().next().unwrap_or(head);
            path.push(name.to_string());
        }
    }
    match tail {
        Some(t) => bind(t, m, path, out),
        None => {
            let bound = match head.split_once(" as ") {
                Some((_, alias)) => alias.trim().to_string(),
                None => path.last().cloned().unwrap_or_default(),
            };
            out.insert((m.clone(), bound), path);
        }
    }
}

/// The file module an absolute path names, re-exports followed: the
/// deepest module on the path, or the module a re-export of it leads to.
fn resolve(
    mut path: Module,
    modules: &BTreeMap<Module, PathBuf>,
    reexports: &Reexports,
) -> Option<Module> {
    for _ in 0..16 {
        let k = (0..=path.len())
            .rev()
            .find(|&k| modules.contains_key(&path[..k]))?;
        let at = path[..k].to_vec();
        let Some(name) = path.get(k) else {
            return Some(at);
        };
        match reexports.get(&(at.clone(), name.clone())) {
            Some(target) if *target != path[..=k] => {
                let mut next = target.clone();
                next.extend_from_slice(&path[k + 1..]);
                path = next;
            }
            _ => return Some(at),
        }
    }
    None
}

/// The import graph of one crate: file module to the file modules it uses.
fn graph(src: &Path) -> Graph {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeMap<Module, PathBuf> = files
        .iter()
        .map(|f| (module_of(src, f), f.clone()))
        .collect();
    let codes: BTreeMap<Module, String> = modules
        .iter()
        .map(|(m, f)| (m.clone(), code_of(&std::fs::read_to_string(f).unwrap())))
        .collect();
    let mut reexports = Reexports::new();
    for (m, code) in &codes {
        reexports_of(code, m, &mut reexports);
    }
    let mut g = Graph::new();
    for (m, code) in &codes {
        let edges = g.entry(m.clone()).or_default();
        let mut paths = named_paths(code, m);
        // A re-export is a use too: `pub use super::a::X` in b ties b to a.
        paths.extend(
            reexports
                .iter()
                .filter(|((at, _), _)| at == m)
                .map(|(_, to)| to.clone()),
        );
        for path in paths {
            let Some(target) = resolve(path, &modules, &reexports) else {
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

/// The graph among the children of each folder: an edge between two files
/// is an edge between the children of their deepest common folder that
/// hold them (a parent's use of its own child is no edge between children).
fn layers(g: &Graph) -> BTreeMap<Module, Graph> {
    let mut out: BTreeMap<Module, Graph> = BTreeMap::new();
    for (a, targets) in g {
        for b in targets {
            let common = a.iter().zip(b).take_while(|(x, y)| x == y).count();
            if common >= a.len() || common >= b.len() {
                continue;
            }
            let folder = a[..common].to_vec();
            let (ca, cb) = (a[..=common].to_vec(), b[..=common].to_vec());
            out.entry(folder)
                .or_default()
                .entry(ca)
                .or_default()
                .insert(cb);
        }
    }
    out
}

/// Every loop of a graph: its strongly connected components of more than
/// one module (Tarjan), each sorted.
fn loops(g: &Graph) -> Vec<Vec<Module>> {
    struct Walk<'a> {
        g: &'a Graph,
        index: BTreeMap<Module, usize>,
        low: BTreeMap<Module, usize>,
        stack: Vec<Module>,
        on: BTreeSet<Module>,
        out: Vec<Vec<Module>>,
    }
    fn visit(w: &mut Walk, m: &Module) {
        let i = w.index.len();
        w.index.insert(m.clone(), i);
        w.low.insert(m.clone(), i);
        w.stack.push(m.clone());
        w.on.insert(m.clone());
        let g = w.g;
        for n in g.get(m).into_iter().flatten() {
            if !w.index.contains_key(n) {
                visit(w, n);
                let l = w.low[n].min(w.low[m]);
                w.low.insert(m.clone(), l);
            } else if w.on.contains(n) {
                let l = w.index[n].min(w.low[m]);
                w.low.insert(m.clone(), l);
            }
        }
        if w.low[m] == w.index[m] {
            let mut scc = Vec::new();
            while let Some(top) = w.stack.pop() {
                w.on.remove(&top);
                let done = top == *m;
                scc.push(top);
                if done {
                    break;
                }
            }
            if scc.len() > 1 {
                scc.sort();
                w.out.push(scc);
            }
        }
    }
    let mut w = Walk {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for m in g.keys() {
        if !w.index.contains_key(m) {
            visit(&mut w, m);
        }
    }
    w.out.sort();
    w.out
}

fn show(m: &Module) -> String {
    if m.is_empty() {
        "crate root".into()
    } else {
        m.join("::")
    }
}

/// The file edges that tie the children `scc` of `folder` into a loop,
/// one line each, so a reader sees which imports to move.
fn through(g: &Graph, folder: &Module, scc: &[Module]) -> String {
    let child = |m: &Module| -> Option<Module> {
        (m.len() > folder.len() && m.starts_with(folder)).then(|| m[..=folder.len()].to_vec())
    };
    let mut lines = Vec::new();
    for (a, targets) in g {
        for b in targets {
            match (child(a), child(b)) {
                (Some(ca), Some(cb)) if ca != cb && scc.contains(&ca) && scc.contains(&cb) => {
                    lines.push(format!("    {} -> {}", show(a), show(b)));
                }
                _ => {}
            }
        }
    }
    lines.join("\n")
}

/// Every loop of the crate whose sources are `src`, files and layers, one
/// line each.
fn every_loop_in(src: &Path) -> Vec<String> {
    let g = graph(src);
    let name = src.parent().and_then(|p| p.strip_prefix(root()).ok());
    let name = name.map_or_else(|| src.display().to_string(), |n| n.display().to_string());
    let mut found = Vec::new();
    for scc in loops(&g) {
        let names: Vec<String> = scc.iter().map(show).collect();
        found.push(format!("{name}: files {}", names.join(" <-> ")));
    }
    for (folder, lg) in layers(&g) {
        for scc in loops(&lg) {
            let names: Vec<String> = scc.iter().map(show).collect();
            found.push(format!(
                "{name}: layers in {}: {}, through:\n{}",
                show(&folder),
                names.join(" <-> "),
                through(&g, &folder, &scc)
            ));
        }
    }
    found
}

/// Every loop of every crate of the workspace.
fn every_loop() -> Vec<String> {
    let sources = crate_sources();
    assert!(sources.len() >= 10, "the workspace's crates: {sources:?}");
    sources.iter().flat_map(|s| every_loop_in(s)).collect()
}

#[test]
fn no_module_of_a_crate_imports_another_that_imports_it() {
    let found = every_loop();
    assert!(found.is_empty(), "import loops:\n{}", found.join("\n"));
}

/// A crate written to a temporary folder: (path below `src`, text) pairs.
fn scratch_crate(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let src = std::env::temp_dir()
        .join(format!("mmt-import-cycles-{}-{name}", std::process::id()))
        .join("src");
    let _ = std::fs::remove_dir_all(&src);
    for (path, text) in files {
        let file = src.join(path);
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(file, text).unwrap();
    }
    src
}

#[test]
fn a_loop_through_a_parents_re_export_is_seen() {
    // b reaches a::x through a's `pub use`; a::x uses b: a loop of files
    // that a reading of the paths alone (`crate::a`, a folder) misses.
    let src = scratch_crate(
        "reexport",
        &[
            ("lib.rs", "mod a;\nmod b;\n"),
            (
                "a/mod.rs",
                "mod x;\npub use x::{Thing, Other as Renamed};\n",
            ),
            ("a/x.rs", "use crate::b::Helper;\npub struct Thing;\n"),
            ("b.rs", "use crate::a::Thing; // crate::a::x in a comment\n"),
        ],
    );
    let g = graph(&src);
    let a_x: Module = vec!["a".into(), "x".into()];
    assert!(g[&vec!["b".to_string()]].contains(&a_x), "{g:?}");
    let found = loops(&g);
    assert_eq!(found, vec![vec![a_x, vec!["b".to_string()]]], "{g:?}");
    // Without the use in a::x, no loop is left.
    std::fs::write(src.join("a/x.rs"), "pub struct Thing;\n").unwrap();
    assert!(loops(&graph(&src)).is_empty());
}

#[test]
fn a_loop_between_layers_is_seen_when_no_two_files_close_it() {
    // c::p uses d::q and d::r uses c::s: no file loop, but the folders c
    // and d each reach into the other.
    let src = scratch_crate(
        "layers",
        &[
            ("lib.rs", "mod c;\nmod d;\n"),
            ("c/mod.rs", "mod p;\nmod s;\n"),
            ("c/p.rs", "use crate::d::q::Q;\n"),
            ("c/s.rs", "pub struct S;\n"),
            ("d/mod.rs", "mod q;\nmod r;\n"),
            ("d/q.rs", "pub struct Q;\n"),
            ("d/r.rs", "use super::super::c::s::S;\n"),
        ],
    );
    let g = graph(&src);
    assert!(loops(&g).is_empty(), "no file loop: {g:?}");
    let at_root = layers(&g).remove(&Module::new()).unwrap_or_default();
    let (c, d): (Module, Module) = (vec!["c".into()], vec!["d".into()]);
    assert_eq!(loops(&at_root), vec![vec![c, d]]);
    assert!(
        every_loop_in(&src)
            .iter()
            .any(|l| l.contains("layers in crate root: c <-> d")),
        "{:?}",
        every_loop_in(&src)
    );
}

#[test]
fn the_cycle_check_sees_a_loop_through_a_group_and_super() {
    // a uses b through a `{...}` group, b uses a through `super`: a loop;
    // a path in a comment and the unit tests' imports are not edges.
    let src = scratch_crate(
        "group",
        &[
            ("lib.rs", "mod x;\nmod c;\n"),
            ("c.rs", "pub struct C;\n"),
            ("x/mod.rs", "mod a;\nmod b;\n"),
            (
                "x/a.rs",
                "use crate::x::{b::Thing, Other};\n// crate::c is a comment\npub struct Item;\n",
            ),
            (
                "x/b.rs",
                "use super::a::Item;\npub struct Thing;\n#[cfg(test)]\nmod tests { use crate::c; }\n",
            ),
        ],
    );
    let g = graph(&src);
    let (a, b): (Module, Module) = (vec!["x".into(), "a".into()], vec!["x".into(), "b".into()]);
    assert_eq!(g[&a], BTreeSet::from([b.clone()]), "{g:?}");
    assert_eq!(g[&b], BTreeSet::from([a.clone()]), "{g:?}");
    assert_eq!(loops(&g), vec![vec![a, b.clone()]]);
    std::fs::write(src.join("x/b.rs"), "pub struct Thing;\n").unwrap();
    assert!(loops(&graph(&src)).is_empty());
}
