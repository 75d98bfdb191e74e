//! No circles between files (ARCHITECTURE.md): the folder rules (`architecture.rs`) keep the
//! imports between folders one-way; this keeps them one-way between the files of a folder too.
//! Each `use` and each `crate::`/`super::`/`self::` path a file names is resolved to the file
//! that defines the item (through `pub use` re-exports), and the graph of files must have no
//! cycle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A source file as a module: its path segments from its crate's root (`src/a/b.rs` and
/// `src/a/b/mod.rs` are `["a", "b"]`; the command line's files start with `"<bin>"`).
struct File {
    path: String,
    module: Vec<String>,
    code: String,
}

fn module_of(rel: &str) -> Vec<String> {
    let rel = rel.strip_prefix("src/").unwrap().strip_suffix(".rs").unwrap();
    let mut segs: Vec<String> = if let Some(bin) = rel.strip_prefix("bin/chalk/") {
        std::iter::once("<bin>".to_string()).chain(bin.split('/').map(str::to_string)).collect()
    } else {
        rel.split('/').map(str::to_string).collect()
    };
    if matches!(segs.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        segs.pop();
    }
    segs
}

fn files() -> Vec<File> {
    fn walk(dir: &Path, root: &Path, out: &mut Vec<File>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, root, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(root).unwrap().display().to_string();
                let text = std::fs::read_to_string(&p).unwrap();
                let code: String = text
                    .split("#[cfg(test)]")
                    .next()
                    .unwrap()
                    .lines()
                    .map(|l| l.split("//").next().unwrap())
                    .collect::<Vec<_>>()
                    .join("\n");
                if !rel.ends_with("/tests.rs") {
                    out.push(File { module: module_of(&rel), path: rel, code });
                }
            }
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    walk(&root.join("src"), &root, &mut out);
    out
}

/// The items a file defines at its top level (and the macros it defines anywhere).
fn defined(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in code.lines() {
        if let Some(rest) = line.trim_start().strip_prefix("macro_rules!") {
            out.insert(rest.trim().trim_end_matches('{').trim().to_string());
        }
        if line.starts_with(' ') || line.starts_with('\t') {
            continue;
        }
        let mut words = line.split_whitespace().peekable();
        while let Some(w) = words.peek() {
            if w.starts_with("pub") || *w == "unsafe" || *w == "async" || (*w == "const" && line.contains("const fn")) {
                words.next();
            } else {
                break;
            }
        }
        if let (Some(kind), Some(name)) = (words.next(), words.next())
            && ["fn", "struct", "enum", "trait", "type", "const", "static", "union"].contains(&kind)
        {
            let name: String = name.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

/// Every `use` tree of `code`, expanded into paths (`a::{b, c::d}` is `a::b` and `a::c::d`), each
/// with whether it is a `pub use` and the name it binds.
fn uses(code: &str) -> Vec<(bool, Vec<String>, String)> {
    fn expand(prefix: &[String], tree: &str, out: &mut Vec<(Vec<String>, String)>) {
        let tree = tree.trim();
        if let Some(open) = tree.find('{') {
            let head: Vec<String> = tree[..open].split("::").map(str::trim).filter(|s| !s.is_empty()).map(str::to_string).collect();
            let inner = &tree[open + 1..tree.rfind('}').unwrap()];
            let mut depth = 0;
            let mut start = 0;
            let base: Vec<String> = prefix.iter().cloned().chain(head).collect();
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        expand(&base, &inner[start..i], out);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            expand(&base, &inner[start..], out);
            return;
        }
        if tree.is_empty() {
            return;
        }
        let (path, alias) = match tree.split_once(" as ") {
            Some((p, a)) => (p.trim(), Some(a.trim())),
            None => (tree, None),
        };
        let mut segs: Vec<String> = prefix.to_vec();
        segs.extend(path.split("::").map(str::trim).map(str::to_string));
        if segs.last().map(String::as_str) == Some("self") {
            segs.pop();
        }
        let name = alias.map(str::to_string).unwrap_or_else(|| segs.last().cloned().unwrap_or_default());
        out.push((segs, name));
    }
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("use ") {
        let before = &rest[..at];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let lead = before[line_start..].trim();
        let is_use = lead.is_empty() || lead == "pub" || lead.starts_with("pub(");
        let end = rest[at..].find(';').map_or(rest.len(), |e| at + e);
        if is_use {
            let mut paths = Vec::new();
            expand(&[], &rest[at + 4..end], &mut paths);
            out.extend(paths.into_iter().map(|(p, n)| (!lead.is_empty(), p, n)));
        }
        rest = &rest[end.min(rest.len())..];
        if rest.is_empty() {
            break;
        }
        rest = &rest[1..];
    }
    out
}

/// The `crate::`, `super::` and `self::` paths of `code` outside its `use` items.
fn inline_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for line in code.lines().filter(|l| !l.trim_start().starts_with("use ") && !l.trim_start().starts_with("pub use ")) {
        for root in ["crate::", "super::", "self::"] {
            for (i, _) in line.match_indices(root) {
                if i > 0 && line[..i].chars().last().is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
                    continue;
                }
                let path: String = line[i..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':').collect();
                out.push(path.split("::").filter(|s| !s.is_empty()).map(str::to_string).collect());
            }
        }
    }
    out
}

/// The files and what resolves names to them.
struct Tree {
    by_module: BTreeMap<Vec<String>, usize>,
    defined: Vec<BTreeSet<String>>,
    reexports: Vec<BTreeMap<String, Vec<String>>>,
}

impl Tree {
    /// The absolute path (from the crate root) of `path` as written in the file of `module`.
    fn absolute(&self, module: &[String], path: &[String]) -> Option<Vec<String>> {
        let crate_root: Vec<String> = if module.first().map(String::as_str) == Some("<bin>") { vec!["<bin>".into()] } else { vec![] };
        let first = path.first()?.as_str();
        let (mut base, rest) = match first {
            "crate" => (crate_root, &path[1..]),
            "self" => (module.to_vec(), &path[1..]),
            "super" => {
                let mut b = module.to_vec();
                let mut k = 0;
                while path.get(k).map(String::as_str) == Some("super") {
                    b.pop();
                    k += 1;
                }
                (b, &path[k..])
            }
            // a child module named directly
            _ => {
                let mut child = module.to_vec();
                child.push(first.to_string());
                if !self.by_module.contains_key(&child) {
                    return None;
                }
                (module.to_vec(), path)
            }
        };
        base.extend(rest.iter().cloned());
        Some(base)
    }

    /// The file that defines the item at absolute `path`, following re-exports (at most a few).
    fn resolve(&self, path: &[String], hops: usize) -> Option<usize> {
        if hops > 8 {
            return None;
        }
        for k in (0..=path.len()).rev() {
            let Some(&f) = self.by_module.get(&path[..k]) else { continue };
            let Some(name) = path.get(k) else { return Some(f) };
            if self.defined[f].contains(name) {
                return Some(f);
            }
            if let Some(target) = self.reexports[f].get(name) {
                return self.resolve(target, hops + 1);
            }
            return Some(f);
        }
        None
    }
}

/// The import graph of the crate's files: an edge from a file to every file whose item it names.
fn graph(files: &[File]) -> Vec<BTreeSet<usize>> {
    let by_module: BTreeMap<Vec<String>, usize> = files.iter().enumerate().map(|(i, f)| (f.module.clone(), i)).collect();
    let mut tree =
        Tree { by_module, defined: files.iter().map(|f| defined(&f.code)).collect(), reexports: vec![BTreeMap::new(); files.len()] };
    for (i, f) in files.iter().enumerate() {
        for (public, path, name) in uses(&f.code) {
            if public && let Some(abs) = tree.absolute(&f.module, &path) {
                tree.reexports[i].insert(name, abs);
            }
        }
    }
    let mut edges = vec![BTreeSet::new(); files.len()];
    for (i, f) in files.iter().enumerate() {
        let named = uses(&f.code).into_iter().map(|(_, p, _)| p).chain(inline_paths(&f.code));
        for path in named {
            if let Some(j) = tree.absolute(&f.module, &path).and_then(|abs| tree.resolve(&abs, 0))
                && j != i
            {
                edges[i].insert(j);
            }
        }
    }
    edges
}

/// The cycles of a graph: its strongly connected components of more than one node (Tarjan).
fn cycles(edges: &[BTreeSet<usize>]) -> Vec<Vec<usize>> {
    struct S<'a> {
        edges: &'a [BTreeSet<usize>],
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(s: &mut S<'_>, v: usize) {
        s.index[v] = Some(s.next);
        s.low[v] = s.next;
        s.next += 1;
        s.stack.push(v);
        s.on[v] = true;
        for &w in s.edges[v].iter() {
            match s.index[w] {
                None => {
                    visit(s, w);
                    s.low[v] = s.low[v].min(s.low[w]);
                }
                Some(iw) if s.on[w] => s.low[v] = s.low[v].min(iw),
                _ => {}
            }
        }
        if Some(s.low[v]) == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on[w] = false;
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort_unstable();
                s.out.push(comp);
            }
        }
    }
    let n = edges.len();
    let mut s = S { edges, index: vec![None; n], low: vec![0; n], on: vec![false; n], stack: Vec::new(), next: 0, out: Vec::new() };
    for v in 0..n {
        if s.index[v].is_none() {
            visit(&mut s, v);
        }
    }
    s.out
}

/// No two files of the crate (library or command line) import each other, directly or round a
/// longer circle.
#[test]
fn no_file_imports_itself_round_a_circle() {
    let files = files();
    let edges = graph(&files);
    assert!(edges.iter().map(BTreeSet::len).sum::<usize>() > 100, "the graph has its edges");
    let found: Vec<String> =
        cycles(&edges).iter().map(|c| c.iter().map(|&i| files[i].path.as_str()).collect::<Vec<_>>().join(" <-> ")).collect();
    assert!(found.is_empty(), "circles between files:\n{}", found.join("\n"));
}

/// The resolver and the cycle finder on a small tree: a child that uses its parent's own item
/// closes a circle with the parent's re-export of it; one that goes through a re-export to a
/// sibling does not; Tarjan finds the three-file circle and nothing else.
#[test]
fn the_circle_finder_finds_circles_and_only_those() {
    let mk = |path: &str, code: &str| File { path: path.into(), module: module_of(path), code: code.into() };
    let files = vec![
        mk("src/a/mod.rs", "mod b;\nmod c;\npub use b::B;\npub struct A;\n"),
        mk("src/a/b.rs", "use super::A;\npub struct B;\n"),
        mk("src/a/c.rs", "use crate::a::B;\npub fn c() {}\n"),
    ];
    let e = graph(&files);
    assert_eq!(e[0], BTreeSet::from([1]), "mod.rs re-exports b's item");
    assert_eq!(e[1], BTreeSet::from([0]), "b uses mod.rs's own item");
    assert_eq!(e[2], BTreeSet::from([1]), "c reaches b through the re-export");
    assert_eq!(cycles(&e), vec![vec![0, 1]]);
    let three = vec![BTreeSet::from([1]), BTreeSet::from([2]), BTreeSet::from([0, 3]), BTreeSet::new()];
    assert_eq!(cycles(&three), vec![vec![0, 1, 2]]);
    assert_eq!(uses("pub use x::{y, z::{self, w as v}};\nuse q::r;").len(), 4);
}
