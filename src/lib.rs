//! chalk: a verification-first reference implementation of the particle model of blackboard
//! chalk (the paper in `shared/paper.txt`; its rules as numbered clauses in `spec/`).
//!
//! The library does no I/O: it takes values and returns values. Files, the terminal and the
//! clock live in the command-line layer (`src/main.rs`).

pub mod board;
pub mod compare;
pub mod conformance;
pub mod corpus;
pub mod export;
pub mod geom;
pub mod particles;
pub mod plan;
pub mod rng;
pub mod scene;
pub mod sim;
pub mod step;
pub mod study;
pub mod trace;
pub mod vec;

pub use scene::Scene;
pub use sim::Simulation;
