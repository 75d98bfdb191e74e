//! Every stored fuzz input (`fuzz/corpus/<target>/` and the crashes kept in
//! `fuzz/artifacts/<target>/`) replayed through the fuzz target itself: CI has no fuzzer, so
//! this is how a found bug stays fixed. `[hull.validate]` `[hull.canonical]` `[hull.format]`
//!
//! The four targets (`fuzz/fuzz_targets/*.rs`, their own cargo workspace) are compiled here as
//! modules, with a stand-in for `libfuzzer_sys::fuzz_target!` that turns each target's closure
//! into a function `run`. So `cargo clippy --all-targets` and `cargo test` type-check the
//! targets (they cannot rot), and the replay runs exactly their code, panic message included,
//! without building libFuzzer.

use std::path::Path;

// each target file starts with `#![no_main]`, a crate-level attribute that means nothing in a module
#[allow(unused_attributes)]
#[path = "../../fuzz/fuzz_targets/hull_exact.rs"]
mod hull_exact;
#[allow(unused_attributes)]
#[path = "../../fuzz/fuzz_targets/hull_float_vs_exact.rs"]
mod hull_float_vs_exact;
#[allow(unused_attributes)]
#[path = "../../fuzz/fuzz_targets/hull_order.rs"]
mod hull_order;
#[allow(unused_attributes)]
#[path = "../../fuzz/fuzz_targets/parse_points.rs"]
mod parse_points;

fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut out = Vec::new();
    for dir in ["corpus", "artifacts"] {
        let d = root.join(dir).join(target);
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd {
            let p = e.unwrap().path();
            if p.is_file() {
                out.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Run the target on each of its stored inputs; each failure names the file, the target's
/// panic message (the broken invariant and the decoded input as Rust) and the raw input as a
/// byte string, either to paste into `tests/it/fuzz_regressions.rs`.
fn replay(target: &str, run: fn(&[u8])) {
    let all = inputs(target);
    assert!(all.len() >= 5, "fuzz/corpus/{target} holds its seeds: {}", all.len());
    let mut failures = Vec::new();
    for (path, data) in &all {
        if let Err(panic) = std::panic::catch_unwind(|| run(data)) {
            let message = panic.downcast_ref::<String>().cloned().or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()));
            failures.push(format!("{path}: {}\n  input: {}", message.unwrap_or_default(), chalk::verify::invariants::bytes_literal(data)));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn replay_hull_exact() {
    replay("hull_exact", hull_exact::run);
}

#[test]
fn replay_hull_float_vs_exact() {
    replay("hull_float_vs_exact", hull_float_vs_exact::run);
}

#[test]
fn replay_hull_order() {
    replay("hull_order", hull_order::run);
}

#[test]
fn replay_parse_points() {
    replay("parse_points", parse_points::run);
}
