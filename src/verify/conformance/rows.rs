//! Judging a row and rolling the rows up (`[conformance.report]`, `[compare.clauses]`): a row
//! per scene and reading with its status and the clauses its failure is charged to, and a
//! roll-up per clause.

use serde::Serialize;

use crate::model::Reading;
use crate::trace;
use crate::verify::compare::{self, Comparison, Divergence, Mode, Policy};

use super::cases::{Case, Expect, GIT_REVISION, SPEC_VERSION, manifest_hash};

/// A row's status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Status {
    /// As expected.
    Pass,
    /// Not as expected.
    Fail,
    /// The implementation crashed, printed no trace, or the check could not run.
    Error,
    /// Ran out of time.
    Timeout,
    /// Not applicable.
    Skip,
}

impl Status {
    /// The name reports use (the same as its JSON form).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Error => "ERROR",
            Status::Timeout => "TIMEOUT",
            Status::Skip => "SKIP",
        }
    }
}

/// One scene in one reading.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Scene.
    pub scene: String,
    /// Reading.
    pub reading: String,
    /// Expectation.
    pub expect: Expect,
    /// Clauses the scene exercises.
    pub clauses: Vec<String>,
    /// Status.
    pub status: Status,
    /// Why (for anything but PASS), or a short account.
    pub reason: String,
    /// The first divergence, for trace comparisons.
    pub first_divergence: Option<Divergence>,
    /// The largest float error: quantity, `|a - b|`, where.
    pub max_error: Option<(String, f64, String)>,
    /// The tolerance applied to that quantity.
    pub tolerance: Option<compare::Tolerance>,
    /// Clauses this row's failure is charged to (`[compare.clauses]`).
    pub charged: Vec<String>,
}

impl Row {
    /// A row with no comparison.
    pub fn plain(case: &Case, reading: Reading, status: Status, reason: impl Into<String>) -> Row {
        Row {
            scene: case.name.clone(),
            reading: reading.as_str().to_string(),
            expect: case.expect,
            clauses: case.clauses.clone(),
            status,
            reason: reason.into(),
            first_divergence: None,
            max_error: None,
            tolerance: None,
            charged: charged_for(status, &case.clauses),
        }
    }

    /// `[conformance.report]` the row's one-line account of a failure: the first divergent step,
    /// quantity, entity and both values when there is one, else the reason.
    pub fn failure_line(&self) -> String {
        let what = format!("{} {} {}", self.status.as_str(), self.scene, self.reading);
        match &self.first_divergence {
            Some(d) => format!("{what}: step {} {} {}: reference {}, other {}", d.step, d.field, d.entity, d.reference, d.other),
            None => format!("{what}: {}", self.reason),
        }
    }
}

/// `[conformance.report]` `[compare.clauses]` the clauses a row without a comparison is charged
/// to: a FAIL (a wrong verdict: an invalid scene accepted, a golden not matched) charges the
/// scene's clauses; an ERROR or a TIMEOUT (the implementation refused its input, crashed,
/// printed no trace or ran out of time: nothing was compared) charges `[conformance.impl]` only.
fn charged_for(status: Status, clauses: &[String]) -> Vec<String> {
    match status {
        Status::Fail => clauses.to_vec(),
        Status::Error | Status::Timeout => vec![IMPL_CLAUSE.to_string()],
        Status::Pass | Status::Skip => Vec::new(),
    }
}

/// The clause an ERROR or TIMEOUT row is charged to.
pub const IMPL_CLAUSE: &str = "conformance.impl";

/// `[trace.format]` `[conformance.impl]` judge `other` (a trace's text) against the golden
/// `reference` text for a trace-like case, both read as streams (`trace::read`: never more than
/// a record of each decoded at once). An output that is not a trace (a line that is not a record,
/// a step repeated or out of order, named by its line) is an ERROR: nothing could be compared.
pub fn judge_trace(case: &Case, reading: Reading, reference: &str, other: &str, policy: &Policy, mode: Mode) -> Row {
    enum Side {
        Golden(trace::TraceError),
        Theirs(trace::TraceError),
    }
    let judged = (|| {
        let (rh, rr) = trace::read(trace::lines_of(reference)).map_err(Side::Golden)?;
        let (oh, or) = trace::read(trace::lines_of(other)).map_err(Side::Theirs)?;
        compare::compare_streams(&rh, &oh, rr.map(|r| r.map_err(Side::Golden)), or.map(|r| r.map_err(Side::Theirs)), policy, mode)
    })();
    match judged {
        Ok(c) => from_comparison(case, reading, &c),
        Err(Side::Golden(e)) => Row::plain(case, reading, Status::Error, format!("the golden trace does not decode: {e}")),
        Err(Side::Theirs(e)) => Row::plain(case, reading, Status::Error, format!("the implementation's output is not a trace: {e}")),
    }
}

/// A row from a comparison.
pub fn from_comparison(case: &Case, reading: Reading, c: &Comparison) -> Row {
    let max = c
        .stats
        .iter()
        .filter(|(q, _)| policy_has(&c.policy, q))
        .max_by(|a, b| {
            let rel = |s: &compare::Stats, q: &str| {
                let t = c.policy.float[q];
                s.max_abs_err / (t.atol + t.rtol).max(f64::MIN_POSITIVE)
            };
            rel(a.1, a.0).total_cmp(&rel(b.1, b.0))
        })
        .map(|(q, s)| (q.clone(), s.max_abs_err, s.max_at.clone()));
    let tolerance = max.as_ref().map(|(q, _, _)| c.policy.float[q]);
    let mut row = Row::plain(case, reading, Status::Pass, format!("{} records within tolerance", c.steps_compared));
    row.max_error = max;
    row.tolerance = tolerance;
    if let Some(d) = &c.first {
        row.status = Status::Fail;
        row.reason = format!(
            "step {} {} {}: reference {}, other {} ({} divergent steps)",
            d.step, d.field, d.entity, d.reference, d.other, c.divergent_steps
        );
        row.first_divergence = Some(d.clone());
        let quantities: Vec<String> = match c.mode {
            Mode::Trajectory => c.first_step_quantities(),
            Mode::Step => c.diverged_quantities().into_iter().map(str::to_string).collect(),
        };
        let mut charged: Vec<String> = quantities.iter().flat_map(|q| compare::clauses_of(q).iter().map(|s| s.to_string())).collect();
        charged.sort();
        charged.dedup();
        row.charged = charged;
    }
    row
}

fn policy_has(p: &Policy, q: &str) -> bool {
    p.float.contains_key(q)
}

/// The roll-up of one clause.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClauseRow {
    /// Clause ID.
    pub clause: String,
    /// PASS, FAIL or SKIP.
    pub status: Status,
    /// Rows exercising it.
    pub scenes: Vec<String>,
    /// Rows charging it with a failure.
    pub failed_in: Vec<String>,
}

/// The whole report (`report.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The implementation under test (`chalk (self)` or the command).
    pub implementation: String,
    /// chalk's version.
    pub chalk_version: String,
    /// chalk's git revision.
    pub git_revision: String,
    /// Spec version.
    pub spec_version: String,
    /// Golden manifest hash.
    pub golden_manifest_sha256: String,
    /// Mode.
    pub mode: Mode,
    /// The tolerances.
    pub policy: Policy,
    /// Rows.
    pub rows: Vec<Row>,
    /// Per clause.
    pub clauses: Vec<ClauseRow>,
    /// Rows passed.
    pub passed: usize,
    /// Rows failed, errored or timed out.
    pub failed: usize,
    /// Of those, rows that errored or timed out (nothing compared; charged to `[conformance.impl]`).
    pub errored: usize,
    /// Rows skipped.
    pub skipped: usize,
    /// What the run found beyond its rows (a shrunk scene and where it was written, for
    /// `--random`), one line each.
    pub notes: Vec<String>,
}

/// `[conformance.report]` the roll-up of one clause: FAIL if a row charges it, else PASS if a
/// passing row exercises it, else SKIP.
fn clause_row(clause: &str, rows: &[Row]) -> ClauseRow {
    let tag = |r: &Row| format!("{}/{}", r.scene, r.reading);
    let exercises = |r: &&Row| r.clauses.iter().any(|c| c == clause);
    let scenes: Vec<String> = rows.iter().filter(exercises).map(tag).collect();
    let failed_in: Vec<String> = rows.iter().filter(|r| r.charged.iter().any(|c| c == clause)).map(tag).collect();
    let passed = rows.iter().filter(exercises).any(|r| r.status == Status::Pass);
    let status = if !failed_in.is_empty() {
        Status::Fail
    } else if passed {
        Status::Pass
    } else {
        Status::Skip
    };
    ClauseRow { clause: clause.to_string(), status, scenes, failed_in }
}

/// Build the report from its rows; `all_clauses` are the spec's clause IDs (for the roll-up,
/// followed by any other clause a row names).
pub fn report(implementation: &str, mode: Mode, policy: &Policy, rows: Vec<Row>, all_clauses: &[String]) -> Report {
    let mut clauses: Vec<String> = all_clauses.to_vec();
    for r in &rows {
        for c in r.clauses.iter().chain(&r.charged) {
            if !clauses.contains(c) {
                clauses.push(c.clone());
            }
        }
    }
    let roll: Vec<ClauseRow> = clauses.iter().map(|c| clause_row(c, &rows)).collect();
    let passed = rows.iter().filter(|r| r.status == Status::Pass).count();
    let failed = rows.iter().filter(|r| matches!(r.status, Status::Fail | Status::Error | Status::Timeout)).count();
    let skipped = rows.iter().filter(|r| r.status == Status::Skip).count();
    let errored = rows.iter().filter(|r| matches!(r.status, Status::Error | Status::Timeout)).count();
    Report {
        implementation: implementation.to_string(),
        chalk_version: env!("CARGO_PKG_VERSION").to_string(),
        git_revision: GIT_REVISION.to_string(),
        spec_version: SPEC_VERSION.to_string(),
        golden_manifest_sha256: manifest_hash(),
        mode,
        policy: policy.clone(),
        rows,
        clauses: roll,
        passed,
        failed,
        errored,
        skipped,
        notes: Vec::new(),
    }
}
