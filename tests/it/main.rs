//! The integration tests, one binary: each module is one part of the spec (its doc says which),
//! so a test run links the crate once. The browser half of the viewer's tests is
//! `tests/browser/run.sh`.
// Checks worked out independently of the crate may use nalgebra's own reductions, which
// clippy.toml forbids in the crate itself ([num.arith]).
#![allow(clippy::disallowed_methods)]

// the fuzz targets' `use libfuzzer_sys::fuzz_target;` finds the stand-in below (fuzz_replay
// compiles the targets as its modules); it must sit at the crate's root
extern crate self as libfuzzer_sys;

/// Stand-in for `libfuzzer_sys::fuzz_target!` (its `|data: &[u8]| body` form): defines
/// `pub fn run(data: &[u8])` with the target's body.
#[macro_export]
macro_rules! fuzz_target {
    (|$data:ident: &[u8]| $body:block) => {
        /// The fuzz target's body.
        pub fn run($data: &[u8]) $body
    };
}

#[allow(dead_code)]
mod common;

mod api;
mod architecture;
mod batch;
mod cli;
mod compare;
mod conformance;
mod corpus;
mod cycles;
mod fracture;
mod fuzz_regressions;
mod fuzz_replay;
mod golden;
mod hostile;
mod hull;
mod hull_cli;
mod hull_props;
mod invariants;
mod kernels;
mod kit;
mod limits;
mod model;
mod pictures;
mod properties;
mod raster;
mod render;
mod robustness;
mod scene;
mod spec_coverage;
mod study;
mod surface;
mod trace;
mod trace_schema;
mod writing;
