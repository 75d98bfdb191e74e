//! Embeds the conformance scenes, the golden snapshots and the spec version into the library
//! (`chalk::verify::conformance`), so the `chalk` binary carries its oracle wherever it is copied.
use std::fmt::Write;
use std::path::Path;

fn files(dir: &Path, ext: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == ext) {
                let name = p.file_stem().expect("file name").to_string_lossy().into_owned();
                out.push((name, p.canonicalize().expect("path").display().to_string()));
            }
        }
    }
    out.sort();
    out
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    println!("cargo:rerun-if-changed=scenes/conformance");
    println!("cargo:rerun-if-changed=golden");
    println!("cargo:rerun-if-changed=spec/trace.md");
    println!("cargo:rerun-if-changed=spec");
    let mut src = String::new();
    for (konst, dir, ext) in [("SCENES", "scenes/conformance", "toml"), ("GOLDEN", "golden", "snap")] {
        let list = files(&root.join(dir), ext);
        for (_, p) in &list {
            println!("cargo:rerun-if-changed={p}");
        }
        writeln!(src, "/// Embedded `{dir}/*.{ext}`: (file stem, contents), in name order.").unwrap();
        writeln!(src, "pub const {konst}: &[(&str, &str)] = &[").unwrap();
        for (name, p) in &list {
            writeln!(src, "    ({name:?}, include_str!({p:?})),").unwrap();
        }
        writeln!(src, "];").unwrap();
    }
    let mut clauses = Vec::new();
    for (_, p) in files(&root.join("spec"), "md") {
        println!("cargo:rerun-if-changed={p}");
        let text = std::fs::read_to_string(&p).expect("spec file");
        clauses.extend(text.lines().filter_map(|l| l.strip_prefix("### [")).filter_map(|l| l.split(']').next()).map(str::to_string));
    }
    writeln!(src, "/// Every clause ID of `spec/*.md`, in file and then heading order.\npub const SPEC_CLAUSES: &[&str] = &{clauses:?};")
        .unwrap();
    let spec = std::fs::read_to_string(root.join("spec/trace.md")).unwrap_or_default();
    let version =
        spec.lines().find_map(|l| l.strip_prefix("Spec version: ")).and_then(|l| l.split_whitespace().next()).unwrap_or("unknown");
    writeln!(src, "/// The spec version (`spec/trace.md`).\npub const SPEC_VERSION: &str = {version:?};").unwrap();
    let rev = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".to_string());
    writeln!(src, "/// The git revision this was built from (`unknown` outside git).\npub const GIT_REVISION: &str = {rev:?};").unwrap();
    for p in [".git/HEAD", ".git/refs/heads", ".git/packed-refs"] {
        if root.join(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
    let out = Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR")).join("embedded.rs");
    std::fs::write(out, src).expect("write embedded.rs");
}
