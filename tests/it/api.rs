//! The API boundary (ARCHITECTURE.md, "The API boundary"): the public modules of the crate and
//! what each re-exports, read from the source, must be the list ARCHITECTURE.md gives, so a new
//! public module or re-export is a decision the map records.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The file of module `module` (segments below `src/`), `a.rs` or `a/mod.rs`.
fn module_file(module: &[String]) -> PathBuf {
    let src = root().join("src");
    if module.is_empty() {
        return src.join("lib.rs");
    }
    let dir = module.iter().fold(src, |p, m| p.join(m));
    let flat = dir.with_extension("rs");
    if flat.exists() { flat } else { dir.join("mod.rs") }
}

/// The statements of `code` that begin with `pub mod` or `pub use` (to their `;`), comments and
/// test modules left out.
fn public_items(code: &str) -> Vec<String> {
    // an inline test module ends the file's API (a `mod tests;` declared elsewhere in it does not)
    let code = code.find("#[cfg(test)]\nmod tests {").map_or(code, |at| &code[..at]);
    let code: String = code.lines().map(|l| l.split("//").next().unwrap()).collect::<Vec<_>>().join("\n");
    let mut out = Vec::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("pub ") {
        let before = &rest[..at];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let starts_line = before[line_start..].trim().is_empty();
        let after = &rest[at + 4..];
        if starts_line && (after.starts_with("mod ") || after.starts_with("use ")) {
            let end = after.find(';').expect("a statement ends");
            out.push(
                after[..end].split_whitespace().collect::<Vec<_>>().join(" ").replace(", }", "}").replace("{ ", "{").replace(" }", "}"),
            );
            rest = &after[end..];
        } else {
            rest = after;
        }
    }
    out
}

/// The API: `chalk::path` for every public module, and `chalk::path: use ...` for every public
/// re-export, from `lib.rs` down through the public modules.
fn api() -> Vec<String> {
    let mut out = Vec::new();
    let mut todo: Vec<Vec<String>> = vec![vec![]];
    while let Some(module) = todo.pop() {
        let text = std::fs::read_to_string(module_file(&module)).unwrap();
        let here = std::iter::once("chalk".to_string()).chain(module.iter().cloned()).collect::<Vec<_>>().join("::");
        for item in public_items(&text) {
            if let Some(name) = item.strip_prefix("mod ") {
                let mut m = module.clone();
                m.push(name.trim().to_string());
                out.push(format!("{here}::{}", name.trim()));
                todo.push(m);
            } else {
                out.push(format!("{here}: pub {item}"));
            }
        }
    }
    out.sort();
    out
}

/// The list in ARCHITECTURE.md: the lines of the fenced block after the line `<!-- api -->`.
fn documented() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let block = text.split("<!-- api -->").nth(1).expect("ARCHITECTURE.md marks the API list with <!-- api -->");
    let body = block.split("```").nth(1).expect("a fenced block");
    let mut v: Vec<String> = body.lines().map(str::trim).filter(|l| !l.is_empty() && *l != "text").map(str::to_string).collect();
    v.sort();
    v
}

/// The public modules and re-exports are exactly the ones ARCHITECTURE.md lists.
#[test]
fn the_api_is_the_one_the_map_lists() {
    let (have, listed) = (api(), documented());
    let missing: Vec<&String> = have.iter().filter(|a| !listed.contains(a)).collect();
    let stale: Vec<&String> = listed.iter().filter(|a| !have.contains(a)).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "ARCHITECTURE.md's API list is out of date.\nin the code, not listed:\n{}\nlisted, not in the code:\n{}",
        missing.iter().map(|s| s.as_str()).collect::<Vec<_>>().join("\n"),
        stale.iter().map(|s| s.as_str()).collect::<Vec<_>>().join("\n")
    );
    assert!(have.iter().any(|a| a == "chalk::geom") && have.iter().any(|a| a.starts_with("chalk: pub use sim::{")), "{have:?}");
}

/// The reader of public items finds `pub mod` and `pub use` statements, whole, on several
/// lines, and nothing private or commented out.
#[test]
fn public_items_are_read_whole() {
    let code = "mod a;\npub mod b;\n// pub mod c;\npub use x::{\n    y,\n    z,\n};\npub(crate) use q::r;\nuse s::t;\n";
    assert_eq!(public_items(code), ["mod b", "use x::{y, z}"]);
    assert!(Path::new(&module_file(&["geom".to_string()])).ends_with("src/geom/mod.rs"));
}
