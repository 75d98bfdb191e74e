//! The architecture's rules (ARCHITECTURE.md), checked on the source so they stay true: the
//! one-way dependencies between the library's folders, no I/O in the library, the command
//! line's dependencies kept out of it, typed errors in its public API, and short functions.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p.strip_prefix(root()).unwrap().display().to_string();
            out.push((rel, std::fs::read_to_string(&p).unwrap()));
        }
    }
}

/// The library's files (everything in src/ but the command line), without their test modules.
fn library() -> Vec<(String, String)> {
    let mut all = Vec::new();
    rust_files(&root().join("src"), &mut all);
    all.into_iter()
        .filter(|(p, _)| !p.starts_with("src/bin/"))
        .map(|(p, t)| {
            let code = t.split("#[cfg(test)]").next().unwrap().to_string();
            (p, code)
        })
        .collect()
}

/// The code of a file without its comments (line comments and doc comments).
fn code_only(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap()).collect::<Vec<_>>().join("\n")
}

/// Every `crate::<part>` path a file uses.
fn crate_parts(text: &str) -> Vec<String> {
    let code = code_only(text);
    let mut out: Vec<String> = code
        .split("crate::")
        .skip(1)
        .map(|rest| rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect::<String>())
        .filter(|s| !s.is_empty())
        .collect();
    out.sort();
    out.dedup();
    out
}

fn check_imports(folder: &str, allowed: &[&str]) {
    let mut bad = Vec::new();
    for (p, t) in library().iter().filter(|(p, _)| p.starts_with(folder)) {
        for part in crate_parts(t) {
            if !allowed.contains(&part.as_str()) {
                bad.push(format!("{p} uses crate::{part}"));
            }
        }
    }
    assert!(bad.is_empty(), "{folder} may use only {allowed:?}:\n{}", bad.join("\n"));
}

/// `src/num` is the bottom: it uses nothing else of the crate.
#[test]
fn num_imports_nothing_above_it() {
    check_imports("src/num/", &["num"]);
}

/// `src/geom` knows nothing about particles, scenes or the simulation: it uses only `num`.
#[test]
fn geom_imports_nothing_above_num() {
    check_imports("src/geom/", &["geom", "num"]);
}

/// `src/model` is the paper's model: it never uses the oracle (`verify`), the studies, the
/// simulation driver or the trace encoding above it.
#[test]
fn model_imports_neither_verify_nor_study() {
    check_imports("src/model/", &["model", "num", "geom"]);
}

/// The simulation driver and the trace use the model and geometry, never the oracle or the
/// studies.
#[test]
fn sim_and_trace_import_neither_verify_nor_study() {
    check_imports("src/sim/", &["sim", "model", "num", "geom", "trace"]);
    check_imports("src/trace.rs", &["model", "num", "trace"]);
    check_imports("src/export.rs", &["model", "num", "geom"]);
}

/// The studies use the simulation, never the oracle.
#[test]
fn study_does_not_import_verify() {
    check_imports("src/study/", &["study", "sim", "model", "num", "geom", "trace", "write"]);
}

/// Writing (text and drawings into strokes, the writing scene) uses the model and nothing above
/// the simulation.
#[test]
fn write_imports_only_the_model() {
    check_imports("src/write/", &["write", "model", "num", "sim"]);
}

/// The pictures read the simulation, the model and traces, never the oracle or the studies.
#[test]
fn render_imports_neither_verify_nor_study() {
    check_imports("src/render/", &["render", "model", "num", "geom", "sim", "trace", "write"]);
}

/// Where the library may start threads, and why: the oracle's `--jobs` (`[conformance.impl]`),
/// scoped threads that have all ended when the call returns. The model and the simulation never
/// do, so no result depends on them.
const THREADS_ALLOWED: [&str; 1] = ["src/verify/par.rs"];

/// The library does no I/O: no files, no terminal, no clock, no environment, no processes, and
/// no threads but the oracle's (`[conformance.impl]`: [`THREADS_ALLOWED`]). Only the command line
/// (src/bin/chalk/) does. A time limit is a `core::time::Duration`, a plain value: `core` has no
/// clock.
#[test]
fn the_library_does_no_io() {
    let forbidden = [
        "std::fs",
        "std::io::stdin",
        "std::io::stdout",
        "std::io::stderr",
        "println!",
        "eprintln!",
        "print!(",
        "eprint!(",
        "std::time",
        "std::env",
        "std::process",
        "std::thread",
        "std::net",
    ];
    let mut bad = Vec::new();
    for (p, t) in library() {
        let code = code_only(&t);
        for f in forbidden {
            if f == "std::thread" && THREADS_ALLOWED.contains(&p.as_str()) {
                continue;
            }
            if code.contains(f) {
                bad.push(format!("{p}: {f}"));
            }
        }
    }
    assert!(bad.is_empty(), "I/O in the library:\n{}", bad.join("\n"));
}

/// The command line's crates (every `dep:` of the `cli` feature: clap, indicatif, plotters,
/// wait-timeout, ctrlc, nix on Unix, usvg, cpu-time) are optional dependencies enabled only by
/// that feature, and the library never names them, so `cargo build --lib --no-default-features`
/// builds without them.
#[test]
fn cli_dependencies_stay_out_of_the_library() {
    let manifest: toml::Table = std::fs::read_to_string(root().join("Cargo.toml")).unwrap().parse().unwrap();
    let deps = manifest["dependencies"].as_table().unwrap();
    let cli: Vec<&str> = manifest["features"]["cli"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let cli_only: Vec<&str> = cli.iter().filter_map(|v| v.strip_prefix("dep:")).collect();
    for d in ["clap", "indicatif", "plotters", "wait-timeout", "ctrlc", "nix", "usvg", "cpu-time"] {
        assert!(cli_only.contains(&d), "the cli feature enables {d}");
    }
    // a dependency of every platform, or of some (`[target.'cfg(unix)'.dependencies]`)
    let targets = manifest.get("target").and_then(|t| t.as_table());
    let declared = |d: &str| {
        deps.get(d).or_else(|| targets?.values().find_map(|t| t.get("dependencies")?.get(d))).unwrap_or_else(|| panic!("{d} is declared"))
    };
    for d in &cli_only {
        let optional = declared(d).get("optional").and_then(|v| v.as_bool()) == Some(true);
        assert!(optional, "{d} must be an optional dependency");
    }
    // no other feature turns them on, and the library's default build is the only one with the binary
    for (name, list) in manifest["features"].as_table().unwrap() {
        if name != "cli" && name != "default" {
            for v in list.as_array().unwrap() {
                assert!(!cli_only.iter().any(|d| v.as_str().unwrap().contains(d)), "feature {name} enables a CLI crate");
            }
        }
    }
    let mut bad = Vec::new();
    for (p, t) in library() {
        let code = code_only(&t);
        for c in cli_only.iter().map(|d| d.replace('-', "_")) {
            if code.contains(&format!("{c}::")) || code.contains(&format!("use {c}")) {
                bad.push(format!("{p}: {c}"));
            }
        }
    }
    assert!(bad.is_empty(), "the library names a CLI crate:\n{}", bad.join("\n"));
}

/// The command line uses only the library's public API: it is a separate crate (a binary target
/// linking `chalk`), and it pulls in no library file by path.
#[test]
fn the_command_line_uses_only_the_public_api() {
    let mut bin = Vec::new();
    rust_files(&root().join("src/bin"), &mut bin);
    assert!(!bin.is_empty());
    // the command line's own modules: the `mod` lines of its main.rs
    let main = std::fs::read_to_string(root().join("src/bin/chalk/main.rs")).unwrap();
    let modules: Vec<&str> = main.lines().filter_map(|l| l.trim().strip_prefix("mod ").and_then(|m| m.strip_suffix(';'))).collect();
    assert!(modules.contains(&"run") && !modules.contains(&"model"), "{modules:?}");
    for (p, t) in &bin {
        let code = code_only(t);
        assert!(!code.contains("#[path"), "{p} includes a file by path");
        assert!(!code.contains("include!("), "{p} includes source");
        for part in crate_parts(t) {
            assert!(modules.contains(&part.as_str()), "{p}: crate::{part} is not a module of the command line");
        }
    }
}

/// Errors for bad input are typed values: no public function of the library returns
/// `Result<_, String>`.
#[test]
fn no_stringly_typed_errors_in_the_public_api() {
    let mut bad = Vec::new();
    for (p, t) in library() {
        for (i, line) in t.lines().enumerate() {
            let l = line.trim_start();
            if l.starts_with("pub fn") && l.replace(' ', "").contains(",String>") && l.contains("Result<") {
                bad.push(format!("{p}:{}: {}", i + 1, l));
            }
        }
    }
    assert!(bad.is_empty(), "public functions returning Result<_, String>:\n{}", bad.join("\n"));
}

/// The functions of a file with their lengths in lines, found by matching braces from each
/// `fn` (strings and comments are blanked first).
fn function_lengths(text: &str) -> Vec<(usize, String, usize)> {
    let lines: Vec<String> = text.lines().map(blank_strings).collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let name = ["fn ", "pub fn ", "pub(crate) fn ", "pub(super) fn ", "const fn ", "pub const fn "]
            .iter()
            .find_map(|p| t.strip_prefix(p))
            .map(|rest| rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>());
        let Some(name) = name else { continue };
        let (mut depth, mut started) = (0i64, false);
        for (j, m) in lines.iter().enumerate().skip(i) {
            for ch in m.chars() {
                match ch {
                    '{' => {
                        depth += 1;
                        started = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if !started && m.trim_end().ends_with(';') {
                break; // a declaration without a body
            }
            if started && depth <= 0 {
                out.push((i + 1, name.clone(), j - i + 1));
                break;
            }
        }
    }
    out
}

/// A line with string and char literals and comments blanked, so their braces do not count.
fn blank_strings(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if in_str {
            match c {
                '\\' => {
                    chars.next();
                }
                '"' => in_str = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_str = true,
            '/' if chars.peek() == Some(&'/') => break,
            '\'' => {
                // a char literal like '{' or '\n' (lifetimes have no closing quote nearby)
                let rest: String = chars.clone().take(3).collect();
                if rest.chars().nth(1) == Some('\'') {
                    chars.next();
                    chars.next();
                } else if rest.starts_with('\\') && rest.chars().nth(2) == Some('\'') {
                    chars.next();
                    chars.next();
                    chars.next();
                } else {
                    out.push(c);
                }
            }
            _ => out.push(c),
        }
    }
    out
}

/// Longest a function in src/ may be, in lines (house style: split along natural seams).
const MAX_FUNCTION_LINES: usize = 80;

/// No function in src/ (library or command line) is longer than [`MAX_FUNCTION_LINES`].
#[test]
fn no_function_is_over_eighty_lines() {
    let mut all = Vec::new();
    rust_files(&root().join("src"), &mut all);
    let mut long = Vec::new();
    for (p, t) in &all {
        for (line, name, len) in function_lengths(t) {
            if len > MAX_FUNCTION_LINES {
                long.push(format!("{p}:{line} {name}: {len} lines"));
            }
        }
    }
    assert!(long.is_empty(), "functions over {MAX_FUNCTION_LINES} lines:\n{}", long.join("\n"));
}

/// The length counter itself: a function of known length, braces in strings and chars ignored.
#[test]
fn function_lengths_are_counted_right() {
    let src = "fn a() {\n    let s = \"}\";\n    let c = '{';\n    // }\n}\nfn b();\npub fn c(x: u8) -> u8 {\n    x\n}\n";
    assert_eq!(function_lengths(src), vec![(1, "a".to_string(), 5), (7, "c".to_string(), 3)]);
}
