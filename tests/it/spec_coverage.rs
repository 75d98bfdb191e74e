//! Every clause in spec/*.md is cited by the code that implements it and by at least one
//! test; every test named in spec/errata.md exists.

use std::path::Path;

fn read_dir_rs(dir: &Path, out: &mut Vec<(String, String)>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            read_dir_rs(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push((p.display().to_string(), std::fs::read_to_string(&p).unwrap()));
        }
    }
}

/// Every clause ID: the `### [id]` headings of every `spec/*.md`.
fn clauses() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<_> = std::fs::read_dir(root.join("spec"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let spec = std::fs::read_to_string(f).unwrap();
        out.extend(spec.lines().filter_map(|l| l.strip_prefix("### [")).map(|l| l.split(']').next().unwrap().to_string()));
    }
    out
}

/// The doc comments and attributes of every `#[test]` function in `text`: the block of `///`
/// and `#[...]` lines right above a `fn` whose attributes include `#[test]`.
fn test_docs(text: &str) -> String {
    let mut out = String::new();
    let mut block: Vec<&str> = Vec::new();
    for line in text.lines() {
        let l = line.trim_start();
        if l.starts_with("///") || l.starts_with("#[") {
            block.push(l);
            continue;
        }
        if (l.starts_with("fn ") || l.starts_with("pub fn ")) && block.iter().any(|b| b.starts_with("#[test]")) {
            for b in &block {
                out.push_str(b);
                out.push('\n');
            }
        }
        block.clear();
    }
    out
}

#[test]
fn test_docs_reads_only_test_functions() {
    let src = "//! [a.b] module\n/// [c.d] helper\nfn helper() {}\n/// [e.f] checked\n#[test]\nfn t() {\n    // [g.h] body\n}\n";
    assert_eq!(test_docs(src), "/// [e.f] checked\n#[test]\n");
}

/// A clause counts as tested only when a `#[test]` function's doc comment or attribute names it
/// (not a module doc, a helper or a comment in a body).
#[test]
fn every_clause_is_cited_by_code_and_by_a_test() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ids = clauses();
    assert!(ids.len() > 40, "spec/model.md has its clauses: {}", ids.len());
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), ids.len(), "clause IDs are unique");
    let mut tests = Vec::new();
    read_dir_rs(&root.join("tests"), &mut tests);
    let mut src = Vec::new();
    read_dir_rs(&root.join("src"), &mut src);
    // tests inside src count as tests (a `tests.rs` file, or what follows `#[cfg(test)]`); the
    // rest of src is code
    let test_file = |p: &str| p.ends_with("/tests.rs");
    let src_tests: String = src
        .iter()
        .filter_map(|(p, t)| if test_file(p) { Some(test_docs(t)) } else { t.split_once("#[cfg(test)]").map(|(_, b)| test_docs(b)) })
        .collect();
    let src_code: String =
        src.iter().filter(|(p, _)| !test_file(p)).map(|(_, t)| t.split("#[cfg(test)]").next().unwrap().to_string()).collect();
    let test_text: String = tests.iter().map(|(_, t)| test_docs(t)).collect::<String>() + &src_tests;
    let mut missing = Vec::new();
    for id in &ids {
        let tag = format!("[{id}]");
        if !test_text.contains(&tag) {
            missing.push(format!("{tag} is cited by no #[test] function's doc or attribute"));
        }
        if !src_code.contains(&tag) && !src_code.contains(&format!("`{tag}`")) {
            missing.push(format!("{tag} is cited by no code in src/"));
        }
    }
    assert!(missing.is_empty(), "{}", missing.join("\n"));
}

#[test]
fn every_erratum_test_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let errata = std::fs::read_to_string(root.join("spec/errata.md")).unwrap();
    let mut tests = Vec::new();
    read_dir_rs(&root.join("tests"), &mut tests);
    let mut n = 0;
    for cell in errata.split('`').filter(|c| c.contains("::")) {
        let (file, name) = cell.split_once("::").unwrap();
        let text = &tests.iter().find(|(p, _)| p.ends_with(&format!("{file}.rs"))).unwrap_or_else(|| panic!("tests/{file}.rs")).1;
        assert!(text.contains(&format!("fn {name}(")), "errata cite {cell}, which does not exist");
        n += 1;
    }
    assert!(n >= 16, "errata cite their tests: {n}");
}

/// Every clause ID cited in src/ or tests/ (as `` `[a.b]` `` or `// [a.b]`) exists in spec/model.md.
#[test]
fn every_cited_clause_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ids = clauses();
    let mut files = Vec::new();
    read_dir_rs(&root.join("src"), &mut files);
    read_dir_rs(&root.join("tests"), &mut files);
    let mut unknown = Vec::new();
    for (path, text) in files.iter().filter(|(p, _)| !p.ends_with("spec_coverage.rs")) {
        for piece in text.split('[').skip(1) {
            let Some((id, _)) = piece.split_once(']') else { continue };
            let looks_like_clause = id.contains('.')
                && id.chars().next().is_some_and(|c| c.is_ascii_lowercase())
                && id.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '.' || c == '-')
                && !id.ends_with('.')
                && id.split('.').all(|p| !p.is_empty() && p.chars().next().is_some_and(|c| c.is_ascii_lowercase()));
            if looks_like_clause && !ids.iter().any(|c| c == id) {
                unknown.push(format!("{path}: [{id}]"));
            }
        }
    }
    unknown.sort();
    unknown.dedup();
    assert!(unknown.is_empty(), "cited clauses missing from spec/model.md:\n{}", unknown.join("\n"));
}

/// `[conformance.scenes]`: every clause of spec/ is exercised by at least one conformance scene
/// (its `# clauses:` line), and every clause a scene names exists.
#[test]
fn every_clause_is_exercised_by_a_scene() {
    let ids = clauses();
    let cases = chalk::verify::conformance::cases().expect("scenes parse");
    let listed: Vec<&String> = cases.iter().flat_map(|c| &c.clauses).collect();
    // study.* clauses describe reports over many runs (spec/study.md says so), not one scene;
    // [conformance.batch] and [conformance.random] are ways of running many scenes (tested in
    // tests/it/conformance.rs and batch.rs), [conformance.kit] of running them without this crate
    // (tests/it/kit.rs), as [conformance.scenes] says; render.*, figures.* and view.* are
    // about pictures, not traces (spec/pictures.md says so)
    let harness = ["conformance.batch", "conformance.random", "conformance.kit"];
    // FIXME: fracture.* clauses are the elastic network of spec/fracture.md, checked against beam
    // theory in tests/it/fracture.rs; no scene runs it until the wear reading loads it (issue 36,
    // item 3), so none can exercise it yet
    let unrun = |id: &str| id.starts_with("fracture.");
    let pictures = |id: &str| ["render.", "figures.", "view."].iter().any(|p| id.starts_with(p));
    let missing: Vec<&String> = ids
        .iter()
        .filter(|id| !id.starts_with("study.") && !harness.contains(&id.as_str()) && !pictures(id) && !unrun(id) && !listed.contains(id))
        .collect();
    assert!(missing.is_empty(), "clauses no conformance scene exercises: {missing:?}");
    let unknown: Vec<String> =
        cases.iter().flat_map(|c| c.clauses.iter().filter(|id| !ids.contains(id)).map(move |id| format!("{}: {id}", c.name))).collect();
    assert!(unknown.is_empty(), "scenes name clauses spec/ does not have: {unknown:?}");
    // the embedded list the reports roll up over is the same list
    assert_eq!(chalk::verify::conformance::SPEC_CLAUSES.iter().map(|s| s.to_string()).collect::<Vec<_>>(), ids);
}

/// The rows of `spec/errata.md`: id (`E4`) and the row's clause IDs (its Clause cell), from the
/// table's `| E<n> | ... |` lines.
fn errata_rows() -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/errata.md")).unwrap();
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| l.starts_with("| E")) {
        let cells: Vec<&str> = line.split(" | ").collect();
        let id = cells[0].trim_start_matches("| ").trim().to_string();
        let clauses = cited_ids(cells.get(cells.len().saturating_sub(2)).copied().unwrap_or(""));
        rows.push((id, clauses));
    }
    rows
}

/// The `[a.b]` clause IDs written in `text`.
fn cited_ids(text: &str) -> Vec<String> {
    text.split('[')
        .skip(1)
        .filter_map(|p| p.split_once(']').map(|(id, _)| id))
        .filter(|id| id.contains('.') && id.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '.' || c == '-'))
        .map(str::to_string)
        .collect()
}

/// The erratum citations `E<n>` in the comments of `text`: for each, the line (0-based), the
/// id and the comment block it is in (its contiguous comment lines: for a doc comment, the
/// item's whole doc).
fn erratum_citations(text: &str) -> Vec<(usize, String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let is_comment = |l: &str| l.trim_start().starts_with("//");
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(comment) = line.split_once("//").map(|(_, c)| c) else { continue };
        for w in comment.split(|c: char| !c.is_ascii_alphanumeric()) {
            if !(w.len() >= 2 && w.starts_with('E') && w[1..].chars().all(|c| c.is_ascii_digit())) {
                continue;
            }
            let (mut a, mut b) = (i, i);
            while a > 0 && is_comment(lines[a - 1]) {
                a -= 1;
            }
            while b + 1 < lines.len() && is_comment(lines[b + 1]) {
                b += 1;
            }
            out.push((i, w.to_string(), lines[a..=b].join("\n")));
        }
    }
    out
}

/// Every erratum cited in `src/` (`E<n>` in a comment) names a row of
/// `spec/errata.md`, and the comment that cites it (its block of comment lines: for a doc
/// comment, the item's doc) cites one of that row's clauses too, so a citation says which rule
/// of the code it is about and a citation of the wrong row (the push-out's E10 on `ffriction =
/// resist`, whose clause is `[step.resist]`) fails.
#[test]
fn every_cited_erratum_is_the_row_the_code_implements() {
    let rows = errata_rows();
    assert!(rows.len() >= 20, "{} rows", rows.len());
    let mut src = Vec::new();
    read_dir_rs(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut src);
    let mut problems = Vec::new();
    let mut checked = 0;
    for (path, text) in &src {
        for (line, id, block) in erratum_citations(text) {
            checked += 1;
            let at = format!("{path}:{}: {id}", line + 1);
            let Some((_, clauses)) = rows.iter().find(|r| r.0 == id) else {
                problems.push(format!("{at} is not a row of spec/errata.md"));
                continue;
            };
            if !clauses.iter().any(|c| block.contains(&format!("[{c}]"))) {
                problems.push(format!("{at}: the comment cites none of the row's clauses {clauses:?}"));
            }
        }
    }
    assert!(checked >= 10, "{checked} citations found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The erratum check reads each citation with its comment block (not the code or
/// comments around it), and a row's clause IDs from its cell.
#[test]
fn erratum_citations_are_read_with_their_block() {
    let src = "/// [a.b] doc\nfn f() {\n    let x = 1;\n    // first line\n    // cites E4 here\n    y(); // E12 and E\n}\n";
    let c = erratum_citations(src);
    assert_eq!(c.len(), 2);
    assert_eq!((c[0].0, c[0].1.as_str()), (4, "E4"));
    assert_eq!(c[0].2, "    // first line\n    // cites E4 here");
    assert_eq!((c[1].0, c[1].1.as_str()), (5, "E12"));
    assert_eq!(cited_ids("`[step.resist]`, `[x]` and [hull.repair.b]"), ["step.resist", "hull.repair.b"]);
}
