//! Conformance (`[conformance.scenes]`, `[conformance.golden]`, `[conformance.report]`,
//! `[conformance.impl]`): the embedded scenes and golden snapshots, what each check expects, the
//! [`Implementation`] a check runs, how a row is judged and how the report reads. Values in,
//! values out; running an outside program is the CLI's job (its `Implementation`).
//!
//! The public items are all here; the machinery is in eight files: `cases` (the embedded scenes
//! and goldens), `bodies` (what a case's golden holds, computed by this crate),
//! `implementation` (what an implementation is asked, teacher forcing through its runs, and
//! [`InProcess`]), `kit` (the suite as plain files and a Python runner), `check` (the rows of an
//! implementation), `own` (the rows of this crate
//! against its goldens and its own binary), `rows` (judging a trace and rolling the rows up
//! into a report) and `render` (the report as Markdown and HTML).

mod bodies;
mod cases;
mod check;
mod implementation;
mod kit;
mod own;
mod render;
mod rows;

pub use bodies::{
    ConformanceError, batch_text, expected_body, forced_text, hash_body, hash_text, hull_text, reject_text, run_text, scene_for, trace_run,
    trace_text,
};
pub use cases::{
    Case, CaseError, Expect, GIT_REVISION, GOLDEN, SCENES, SPEC_CLAUSES, SPEC_VERSION, cases, golden, golden_name, manifest_hash,
    parse_case, snapshot_body,
};
pub use check::{FailureView, Judged, Settings, check, exit_text, failure_row, refusal_row, tail};
pub use implementation::{BATCH_IDS, Implementation, InProcess, RunFailure, batches, forced_by_runs};
pub use kit::{KIT_RUNNER, KIT_VERSION, KitError, KitFile, export_random, export_suite};
pub use own::{Finding, OwnBuild, OwnRun, RunOutputs, check_self, output_problems};
pub use render::{render_html, render_md, summary_line};
pub use rows::{ClauseRow, IMPL_CLAUSE, Report, Row, Status, from_comparison, judge_trace, report};
