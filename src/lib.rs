//! chalk: a verification-first reference implementation of the particle model of blackboard
//! chalk (the paper in `shared/paper.txt`; its rules as numbered clauses in `spec/`).
//!
//! The library does no I/O: it takes values and returns values. Files, the terminal and the
//! clock live in the command-line layer (`src/bin/chalk/`). `ARCHITECTURE.md` maps the folders.
//!
//! # The API
//!
//! What this page re-exports, and the public modules below, are the API boundary; every other
//! file is private to the crate (`ARCHITECTURE.md`, "The API boundary", lists them, and a test
//! keeps that list true).
//!
//! **Run a scene** ([`Scene`], [`Simulation`]): a scene is TOML; a valid one runs step by step.
//!
//! ```
//! let scene = chalk::Scene::from_toml_str("[run]\nduration_s = 0.1\nreading = \"physical\"\n").unwrap();
//! let mut sim = chalk::Simulation::new(&scene).unwrap();
//! let records = sim.run_to_end();
//! assert_eq!(records.len() as u64, scene.steps());
//! assert!(sim.summary().finite);
//! ```
//!
//! **Traces** ([`trace`]): a run as text, read back from anywhere, hashed.
//!
//! ```
//! let scene = chalk::Scene::paper();
//! let mut sim = chalk::Simulation::new(&scene).unwrap();
//! let mut text = chalk::trace::encode_header(&sim.header()) + "\n";
//! while let Some(r) = sim.step() {
//!     text += &(chalk::trace::encode_record(&r) + "\n");
//! }
//! let decoded = chalk::trace::decode(&text).unwrap();
//! assert_eq!(decoded.records.len() as u64, scene.steps());
//! assert_eq!(chalk::trace::hash(&text).len(), 64);
//! ```
//!
//! **Compare traces** ([`verify::compare`]), **check another implementation**
//! ([`verify::conformance`]: an [`Implementation`](verify::conformance::Implementation) runs
//! scenes; `InProcess` is this crate) and **fuzz it** ([`verify::differential`]).
//!
//! ```
//! use chalk::verify::compare::{Mode, Policy, compare};
//! let text = chalk::verify::conformance::trace_text(&chalk::Scene::paper()).unwrap();
//! let t = chalk::trace::decode(&text).unwrap();
//! assert!(compare(&t, &t, &Policy::default(), Mode::Trajectory).passed());
//! ```
//!
//! **The hull and its checker** ([`geom`]), **the model's phases** ([`model`]), **writing text**
//! ([`write`](mod@write)), **studies** of error, stability and wear ([`study`]), **pictures** ([`render`])
//! and **file bytes** ([`export`]): each module's page has its example.

pub mod export;
pub mod geom;
pub mod model;
pub mod num;
pub mod render;
mod sim;
pub mod study;
pub mod trace;
pub mod verify;
pub mod write;

pub use model::{Reading, Scene, SceneErrors, ValidScene};
pub use num::vec::Vec3;
pub use sim::{
    Batch, Estimate, Plan, RunError, Simulation, Stage, StageId, StickMesh, Summary, WritingSummary, estimate, field_hash, plan,
};
