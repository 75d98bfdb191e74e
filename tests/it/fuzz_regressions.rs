//! Every crash a fuzz target found, as a named test whose input is written out as a Rust
//! literal (spade's habit), so the bug it found stays fixed and a reader sees the input without
//! opening `fuzz/artifacts/`. `fuzz_replay.rs` still replays the whole stored corpus;
//! `every_stored_crash_has_a_named_test` keeps this file and `fuzz/artifacts/` in step.
//! `[hull.format]` `[hull.validate]`
//!
//! A new crash: paste the input from the fuzz target's panic message (`points: &[...]` or
//! `input: b"..."`) into a test here, say what it found and which fix guards it, and check that
//! the test fails with the fix reverted.

use std::path::Path;

use chalk::geom;
use chalk::num::vec::Vec3;
use chalk::verify::invariants::{self, bytes_literal, points_literal};

/// The stored crash inputs (`fuzz/artifacts/<target>/<file>`) and the test that holds each.
const CRASHES: &[(&str, &[u8], &str)] =
    &[("parse_points/crash-facet-count-usize-max", FACET_COUNT_USIZE_MAX, "parse_mesh_facet_count_usize_max")];

/// `fuzz/artifacts/parse_points/crash-facet-count-usize-max`.
const FACET_COUNT_USIZE_MAX: &[u8] = b"18446744073709551615\n";

/// Found by the `parse_points` target: a one-line file holding `usize::MAX`. `parse_mesh`
/// took the line for the facet count of Qhull's `i` format and tested `all.len() == n + 1`,
/// which overflows (a panic in debug builds, a wrong answer in release). Guarded by the fix in
/// `geom::parse_mesh`: `n.checked_add(1) == Some(all.len())`; the input is then read as a
/// `qconvex o` OFF header and refused for its dimension. Checked: with the old comparison put
/// back, this test panics with "attempt to add with overflow".
#[test]
fn parse_mesh_facet_count_usize_max() {
    let text = std::str::from_utf8(FACET_COUNT_USIZE_MAX).unwrap();
    let e = geom::parse_mesh(text).unwrap_err();
    assert_eq!(e.to_string(), "line 1: dimension 18446744073709551615: only 3-dimensional meshes are supported");
    assert!(geom::parse_points(text).is_err(), "not a point file either");
    assert_eq!(invariants::check_parser(FACET_COUNT_USIZE_MAX), Ok(()));
}

/// Every file in `fuzz/artifacts/` is listed in [`CRASHES`] with the same bytes, and its test
/// exists in this file.
#[test]
fn every_stored_crash_has_a_named_test() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut stored = Vec::new();
    for target in std::fs::read_dir(root.join("fuzz/artifacts")).unwrap() {
        let target = target.unwrap().path();
        for f in std::fs::read_dir(&target).unwrap() {
            let f = f.unwrap().path();
            let name = format!("{}/{}", target.file_name().unwrap().to_string_lossy(), f.file_name().unwrap().to_string_lossy());
            stored.push((name, std::fs::read(&f).unwrap()));
        }
    }
    stored.sort();
    let this = std::fs::read_to_string(root.join("tests/it/fuzz_regressions.rs")).unwrap();
    for (name, bytes) in &stored {
        let Some((_, literal, test)) = CRASHES.iter().find(|(n, _, _)| n == name) else {
            panic!("fuzz/artifacts/{name} has no named test in tests/it/fuzz_regressions.rs; its input: {}", bytes_literal(bytes))
        };
        assert_eq!(literal, bytes, "the literal for {name} is the stored file");
        assert!(this.contains(&format!("fn {test}(")), "{test} exists");
    }
    assert_eq!(stored.len(), CRASHES.len(), "every listed crash is stored");
}

/// The literals that failure messages print are Rust that gives back the same values.
#[test]
fn failure_inputs_print_as_rust() {
    let nan = f64::from_bits(0x7ff8_0000_0000_0001);
    let pts = [Vec3::new(0.0, -0.0, 1e-300), Vec3::new(f64::INFINITY, f64::NEG_INFINITY, nan), Vec3::new(0.1, -2.5, 3.0000000000000004)];
    let text = points_literal(&pts);
    assert_eq!(
        text,
        "&[Vec3::new(0.0, -0.0, 1e-300), Vec3::new(f64::INFINITY, f64::NEG_INFINITY, f64::from_bits(0x7ff8000000000001)), Vec3::new(0.1, -2.5, 3.0000000000000004)]"
    );
    // the same, as the compiler reads it
    let pasted: &[Vec3] = &[
        Vec3::new(0.0, -0.0, 1e-300),
        Vec3::new(f64::INFINITY, f64::NEG_INFINITY, f64::from_bits(0x7ff8000000000001)),
        Vec3::new(0.1, -2.5, 3.0000000000000004),
    ];
    assert!(pasted.iter().flat_map(|p| p.iter()).zip(pts.iter().flat_map(|p| p.iter())).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(bytes_literal(b"3 1\n\x00\xff\"\\"), r#"b"3 1\n\x00\xff\"\\""#);
    assert_eq!(bytes_literal(FACET_COUNT_USIZE_MAX), r#"b"18446744073709551615\n""#);
}
