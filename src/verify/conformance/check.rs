#![allow(clippy::result_large_err)] // a Row is the error report itself: an early row ends a check with `?`
//! Checking an implementation on the conformance scenes (`[conformance.scenes]`,
//! `[conformance.impl]`, `[conformance.report]`): a row per scene and reading, judged as each
//! case expects, `--jobs` at a time, each handed to the caller as it is judged, with the view
//! a failing trace row should get (`[view.cli]`). Values in, values out: the caller prints the
//! rows and writes the views.

use core::time::Duration;

use crate::model::{Reading, ValidScene};
use crate::sim::Simulation;
use crate::trace;
use crate::verify::compare::{Mode, Policy};
use crate::verify::par::par_map;

use super::bodies::{hash_body, scene_for, trace_run};
use super::cases::{Case, Expect, golden, golden_name};
use super::implementation::{Implementation, RunFailure};
use super::rows::{Row, Status, judge_trace};

/// How a check runs: the mode, the tolerances, each run's time limit and the runs at once.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// `--mode`: whole runs, or teacher-forced (`[compare.modes]`).
    pub mode: Mode,
    /// The tolerances (`[compare.tolerance]`).
    pub policy: Policy,
    /// `--timeout`: the time each run of the implementation is given (a batch: this for each of
    /// its starts, `[conformance.batch]`).
    pub timeout: Duration,
    /// `--jobs`: the most runs of the implementation at once, and rows judged at once (at
    /// least 1).
    pub jobs: usize,
}

/// `[view.cli]` the view a failing trace row gets: the reference trace and the
/// implementation's, side by side on the scene, opened at the row's first divergence.
#[derive(Debug, Clone, PartialEq)]
pub struct FailureView {
    /// `SCENE-READING.html`, the page's name in the report's `views/` (`report.html` links it).
    pub file: String,
    /// The scene the traces ran.
    pub scene: ValidScene,
    /// The reference trace's text (the golden's, or this build's live trace).
    pub reference: String,
    /// The implementation's trace, as judged.
    pub other: String,
}

/// One judged row and, for a trace row that diverged, its view.
#[derive(Debug, Clone, PartialEq)]
pub struct Judged {
    /// The row.
    pub row: Row,
    /// The view to write, for a FAIL row with a first divergence.
    pub view: Option<FailureView>,
}

impl Judged {
    /// A row with no view.
    pub fn plain(row: Row) -> Judged {
        Judged { row, view: None }
    }
}

/// `[conformance.scenes]` the rows of `cases`: every reading of a case whose golden is per
/// reading, else its first; each judged by `judge`, `jobs` at a time, handed to `on_row` as it
/// is judged (on the thread that judged it), all returned in order.
pub(super) fn judge_all(
    jobs: usize,
    cases: &[&Case],
    on_row: &(dyn Fn(&Judged) + Sync),
    judge: impl Fn(&Case, Reading) -> Judged + Sync,
) -> Vec<Judged> {
    let mut units: Vec<(&Case, Reading)> = Vec::new();
    for case in cases {
        let readings: &[Reading] = if case.expect.per_reading() { &case.readings } else { &case.readings[..1] };
        units.extend(readings.iter().map(|&r| (*case, r)));
    }
    par_map(jobs, &units, |&(case, reading)| {
        let judged = judge(case, reading);
        on_row(&judged);
        judged
    })
}

/// `[conformance.impl]` `[conformance.report]` check `imp` on `cases` against this crate: a
/// trace, warn or hash case by its trace (against the golden; a hash case against this build's
/// live trace while that matches its golden hash), whole or teacher-forced as `settings.mode`
/// says; a reject case by its refusal ([`refusal_row`]); hull and run cases are SKIPped (a trace
/// carries no mesh and no files). Rows run `settings.jobs` at a time, but one at a time in step
/// mode when `imp` reads no batches: then a row's steps do (a row is hundreds of runs). Each
/// row goes to `on_row` as it is judged; all are returned in order.
pub fn check(imp: &dyn Implementation, settings: &Settings, cases: &[&Case], on_row: &(dyn Fn(&Judged) + Sync)) -> Vec<Judged> {
    let rows_at_once = if settings.mode == Mode::Step && !imp.reads_batches() { 1 } else { settings.jobs };
    judge_all(rows_at_once, cases, on_row, |case, reading| match case.expect {
        Expect::Trace | Expect::Warn | Expect::Hash => flat(trace_row(imp, settings, case, reading)),
        Expect::Reject => Judged::plain(refusal_row(case, reading, imp.run(&case.text, settings.timeout))),
        Expect::Hull => {
            Judged::plain(Row::plain(case, reading, Status::Skip, "the trace carries no mesh: the hull is checked for this crate only"))
        }
        Expect::Run => Judged::plain(Row::plain(case, reading, Status::Skip, "chalk run's files are checked for this crate only")),
    })
}

/// A row that ended early, as a judged row.
pub(super) fn flat(r: Result<Judged, Row>) -> Judged {
    r.unwrap_or_else(Judged::plain)
}

/// A failed step of a check as its ERROR row, so the checks can use `?`.
pub(super) fn or_error<T, E: std::fmt::Display>(case: &Case, reading: Reading, r: Result<T, E>) -> Result<T, Row> {
    r.map_err(|e| Row::plain(case, reading, Status::Error, e.to_string()))
}

/// `[conformance.golden]` the embedded golden body of a case in a reading, or the ERROR row
/// saying this build has none.
pub(super) fn golden_or_error(case: &Case, reading: Reading) -> Result<&'static str, Row> {
    let name = golden_name(case, reading);
    golden(&name).ok_or_else(|| {
        Row::plain(case, reading, Status::Error, format!("no golden snapshot golden/{name}.snap in this build (run the tests to make it)"))
    })
}

/// `[conformance.report]` `got` against the golden body `want` (trailing whitespace aside):
/// PASS `WHAT as golden`, or FAIL quoting the first line that differs.
pub(super) fn equal_row(case: &Case, reading: Reading, want: &str, got: &str, what: &str) -> Row {
    if want.trim_end() == got.trim_end() {
        Row::plain(case, reading, Status::Pass, format!("{what} as golden"))
    } else {
        let (w, g) = first_difference(want, got);
        Row::plain(case, reading, Status::Fail, format!("{what} differs from golden: expected {w:?}, got {g:?}"))
    }
}

/// `[conformance.report]` the first line where `want` and `got` differ (trailing whitespace
/// aside), `(end)` standing for the line the shorter one lacks.
fn first_difference<'a>(want: &'a str, got: &'a str) -> (&'a str, &'a str) {
    let (mut w, mut g) = (want.trim_end().lines(), got.trim_end().lines());
    loop {
        match (w.next(), g.next()) {
            (Some(a), Some(b)) if a == b => {}
            (a, b) => return (a.unwrap_or("(end)"), b.unwrap_or("(end)")),
        }
    }
}

/// `[conformance.report]` the last three lines of an output (a stderr), joined by ` / `: what a
/// row quotes of it.
pub fn tail(s: &str) -> String {
    let t: Vec<&str> = s.lines().rev().take(3).collect();
    t.into_iter().rev().collect::<Vec<_>>().join(" / ")
}

/// `[conformance.report]` an exit status in words: `exit 2`, or `killed by a signal` (None).
pub fn exit_text(code: Option<i32>) -> String {
    code.map_or("killed by a signal".to_string(), |c| format!("exit {c}"))
}

/// `[conformance.impl]` `[conformance.report]` the row of a run that gave no trace: an ERROR
/// naming the exit status and the end of its stderr, or why it did not run; a TIMEOUT naming
/// the limit. (Nothing was compared: `[conformance.impl]` alone is charged.)
pub fn failure_row(case: &Case, reading: Reading, failure: &RunFailure) -> Row {
    match failure {
        RunFailure::Exit { code, stderr } => Row::plain(case, reading, Status::Error, format!("{}: {}", exit_text(*code), tail(stderr))),
        RunFailure::NoRun(e) => Row::plain(case, reading, Status::Error, e.clone()),
        RunFailure::Timeout { limit } => Row::plain(case, reading, Status::Timeout, format!("no result within {} s", limit.as_secs_f64())),
        RunFailure::Flood { stream, limit, head } => Row::plain(
            case,
            reading,
            Status::Error,
            format!("printed more than {limit} bytes on {stream} (a flood; the run was ended); it began {:?}", head),
        ),
    }
}

/// `[conformance.impl]` how an implementation answered an invalid scene: a refusal is exit 2
/// with a message on stderr; exit 0, another code, a signal or silence is not. A run that could
/// not be made is an ERROR, one out of time a TIMEOUT.
pub fn refusal_row(case: &Case, reading: Reading, ran: Result<String, RunFailure>) -> Row {
    let row = |status, reason: String| Row::plain(case, reading, status, reason);
    match ran {
        Err(RunFailure::Exit { code: Some(2), stderr }) if !stderr.trim().is_empty() => {
            row(Status::Pass, format!("refused: exit 2: {}", tail(&stderr)))
        }
        Err(RunFailure::Exit { code: Some(2), .. }) => {
            row(Status::Fail, "exit 2 but no message on stderr: a refusal names what is wrong".to_string())
        }
        Err(RunFailure::Exit { code, stderr }) => row(
            Status::Fail,
            format!("{}, not exit 2: a crash or another failure is not a refusal ([conformance.impl]): {}", exit_text(code), tail(&stderr)),
        ),
        Ok(_) => row(Status::Fail, "the implementation accepted an invalid scene (exit 0)".to_string()),
        Err(f) => failure_row(case, reading, &f),
    }
}

/// `expect: trace`, `warn` and `hash`: the implementation's trace against the reference (the
/// golden; for `hash`, this build's live trace), whole or teacher-forced; a FAIL with a first
/// divergence gets its view.
pub(super) fn trace_row(imp: &dyn Implementation, settings: &Settings, case: &Case, reading: Reading) -> Result<Judged, Row> {
    let golden = golden_or_error(case, reading)?;
    let reference = if case.expect == Expect::Hash {
        let scene = or_error(case, reading, scene_for(case, reading))?;
        let (t, summary) = or_error(case, reading, trace_run(&scene))?;
        live_reference(case, reading, golden, &hash_body(&t, &summary), t)?
    } else {
        golden.to_string()
    };
    let scene = or_error(case, reading, scene_for(case, reading))?;
    if case.expect == Expect::Warn && Simulation::new(&scene).map(|s| s.warnings().is_empty()).unwrap_or(true) {
        return Err(Row::plain(case, reading, Status::Fail, "the scene should be warned about ([scene.warnings]) but is not"));
    }
    let decoded = trace::decode(&reference).map_err(|e| Row::plain(case, reading, Status::Error, format!("golden trace: {e}")))?;
    let other = match settings.mode {
        Mode::Trajectory => imp.trace(&scene, settings.timeout),
        Mode::Step => imp.forced(&scene, &decoded, settings.timeout, settings.jobs),
    }
    .map_err(|f| failure_row(case, reading, &f))?;
    let mut row = judge_trace(case, reading, &reference, &other, &settings.policy, settings.mode);
    if case.expect == Expect::Hash && row.status == Status::Pass {
        row.reason = format!("{} (against this build's live trace, which matches the golden hash)", row.reason);
    }
    Ok(with_view(row, scene, reference, other))
}

/// `[view.cli]` a row with the view it gets: a FAIL with a first divergence gets one.
pub(super) fn with_view(row: Row, scene: ValidScene, reference: String, other: String) -> Judged {
    if row.status == Status::Fail && row.first_divergence.is_some() {
        let file = format!("{}-{}.html", row.scene, row.reading);
        return Judged { row, view: Some(FailureView { file, scene, reference, other }) };
    }
    Judged::plain(row)
}

/// `[conformance.golden]` an `expect: hash` case run against an implementation: our live trace
/// `live` is the reference only while its hash and totals `ours` still match the golden, so a
/// build whose model changed gives an ERROR row, not a verdict on the implementation.
fn live_reference(case: &Case, reading: Reading, golden: &str, ours: &str, live: String) -> Result<String, Row> {
    if golden.trim_end() != ours.trim_end() {
        return Err(Row::plain(case, reading, Status::Error, "this build's own trace no longer matches its golden hash"));
    }
    Ok(live)
}

#[cfg(test)]
mod tests {
    use super::super::cases::cases;
    use super::super::implementation::InProcess;
    use super::*;
    use std::sync::{Condvar, Mutex};

    /// Whole runs or teacher-forced, `jobs` at a time, half a second a run.
    fn settings(mode: Mode, jobs: usize) -> Settings {
        Settings { mode, policy: Policy::default(), timeout: Duration::from_millis(500), jobs }
    }

    /// The embedded cases of these names.
    fn named(names: &[&str]) -> Vec<Case> {
        let all = cases().unwrap();
        names.iter().map(|n| all.iter().find(|c| c.name == *n).unwrap_or_else(|| panic!("no case {n}")).clone()).collect()
    }

    /// Check `imp` on the named cases, rows not handed anywhere.
    fn rows(imp: &dyn Implementation, s: &Settings, names: &[&str]) -> Vec<Judged> {
        let cases = named(names);
        check(imp, s, &cases.iter().collect::<Vec<_>>(), &|_| {})
    }

    /// This crate with every line of its output passed through `edit` (a broken implementation).
    struct Edited(fn(&str) -> String);

    impl Implementation for Edited {
        fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
            let out = InProcess.run(scene_text, limit)?;
            Ok(out.lines().map(|l| (self.0)(l) + "\n").collect())
        }
    }

    /// Corrections times nine plus their own digits (`"corrections":2` becomes `92`), where
    /// there are any.
    fn corrections_corrupted(line: &str) -> String {
        match line.split_once("\"corrections\":") {
            Some((a, b)) if !b.starts_with('0') => format!("{a}\"corrections\":9{b}"),
            _ => line.to_string(),
        }
    }

    /// An implementation that always fails the same way.
    struct Fails(RunFailure);

    impl Implementation for Fails {
        fn run(&self, _: &str, _: Duration) -> Result<String, RunFailure> {
            Err(self.0.clone())
        }
    }

    /// `[conformance.report]` a row that differs from its golden quotes the first line that
    /// differs, on both sides, and `(end)` for a line one side lacks.
    #[test]
    fn a_differing_row_quotes_the_first_differing_line() {
        assert_eq!(first_difference("a\nb\nc\n", "a\nx\ny\n"), ("b", "x"));
        assert_eq!(first_difference("a\nb", "a"), ("b", "(end)"));
        assert_eq!(first_difference("a\n", "a\nb\n"), ("(end)", "b"));
    }

    /// `[conformance.golden]` an `expect: hash` case against an implementation keeps this build's
    /// live trace as the reference while its hash body matches the golden (trailing whitespace
    /// aside), and is an ERROR row, naming why, once it does not.
    #[test]
    fn a_live_trace_whose_hash_left_the_golden_is_an_error() {
        let case = Case {
            name: "long".into(),
            about: String::new(),
            clauses: vec!["conformance.golden".into()],
            readings: vec![Reading::Physical],
            expect: Expect::Hash,
            text: String::new(),
        };
        let keep = live_reference(&case, Reading::Physical, "sha256 ab\n", "sha256 ab", "live".into());
        assert_eq!(keep.map_err(|r| r.reason), Ok("live".to_string()));
        let row = live_reference(&case, Reading::Physical, "sha256 ab\n", "sha256 cd\n", "live".into()).unwrap_err();
        assert_eq!((row.status, row.scene.as_str()), (Status::Error, "long"));
        assert_eq!(row.reason, "this build's own trace no longer matches its golden hash");
    }

    /// `[conformance.impl]` `[compare.clauses]` `[view.cli]` an implementation that corrupts one
    /// quantity (corrections) fails the rows where it has any, charged to exactly the clauses
    /// that produce it, each with the view to write: the golden against what it printed; a
    /// scene without corrections still passes, with no view. Each row is handed over as it
    /// is judged.
    #[test]
    fn a_corrupted_quantity_fails_its_clauses_with_a_view() {
        let seen = Mutex::new(Vec::new());
        let cases = named(&["pushout", "never-touches"]);
        let judged = check(&Edited(corrections_corrupted), &settings(Mode::Trajectory, 2), &cases.iter().collect::<Vec<_>>(), &|j| {
            seen.lock().unwrap().push(j.row.clone())
        });
        let mut handed = seen.into_inner().unwrap();
        handed.sort_by(|a, b| (&a.scene, &a.reading).cmp(&(&b.scene, &b.reading)));
        let mut returned: Vec<Row> = judged.iter().map(|j| j.row.clone()).collect();
        returned.sort_by(|a, b| (&a.scene, &a.reading).cmp(&(&b.scene, &b.reading)));
        assert_eq!(handed, returned);
        assert_eq!(judged.len(), 4);
        for j in &judged {
            let r = &j.row;
            if r.scene == "never-touches" {
                assert_eq!((r.status, &j.view), (Status::Pass, &None), "{r:?}");
                continue;
            }
            assert_eq!(r.status, Status::Fail, "{r:?}");
            assert_eq!(r.first_divergence.as_ref().unwrap().field, "corrections");
            assert_eq!(r.charged, ["step.correction.bound", "step.pushout"]);
            let v = j.view.as_ref().expect("a failing trace row's view");
            assert_eq!(v.file, format!("pushout-{}.html", r.reading));
            assert_eq!(v.reference, golden(&format!("pushout-{}", r.reading)).unwrap());
            assert!(v.other.contains("\"corrections\":91,") && v.scene.start.is_none());
        }
    }

    /// `[conformance.impl]` `[conformance.report]` a run that gives no trace is an ERROR row
    /// naming its exit status and the last three lines of its stderr, or why it did not run, or
    /// a TIMEOUT row naming the limit; each charges `[conformance.impl]` only (nothing was
    /// compared), whatever the scene's clauses.
    #[test]
    fn a_run_without_a_trace_charges_the_implementation_only() {
        let crash = RunFailure::Exit { code: Some(3), stderr: "zero\nfirst line\nsecond\nout of memory\n".into() };
        for (failure, status, reason) in [
            (crash, Status::Error, "exit 3: first line / second / out of memory"),
            (RunFailure::Exit { code: None, stderr: String::new() }, Status::Error, "killed by a signal: "),
            (RunFailure::NoRun("cannot start \"x\": no such file".into()), Status::Error, "cannot start \"x\": no such file"),
            (RunFailure::Timeout { limit: Duration::from_millis(500) }, Status::Timeout, "no result within 0.5 s"),
        ] {
            let judged = rows(&Fails(failure), &settings(Mode::Trajectory, 1), &["resting"]);
            assert_eq!(judged.len(), 2);
            for j in judged {
                assert_eq!((j.row.status, j.row.reason.as_str()), (status, reason));
                assert_eq!((j.row.charged, j.view), (vec!["conformance.impl".to_string()], None));
            }
        }
    }

    /// `[conformance.impl]` a reject scene must be refused with exit status 2 and a message on
    /// stderr; a silent exit 2, a crash, another status, a signal or exit 0 is no refusal (a
    /// FAIL); a run that cannot be made is an ERROR and one out of time a TIMEOUT.
    #[test]
    fn a_refusal_is_exit_2_with_a_message() {
        let case = &named(&["reject-range"])[0];
        let exit = |code, stderr: &str| Err(RunFailure::Exit { code, stderr: stderr.to_string() });
        for (ran, status, reason) in [
            (exit(Some(2), "bad scene: x.toml\n"), Status::Pass, "refused: exit 2: bad scene: x.toml"),
            (exit(Some(2), " \n"), Status::Fail, "exit 2 but no message on stderr: a refusal names what is wrong"),
            (
                exit(Some(101), "panicked\n"),
                Status::Fail,
                "exit 101, not exit 2: a crash or another failure is not a refusal ([conformance.impl]): panicked",
            ),
            (
                exit(None, ""),
                Status::Fail,
                "killed by a signal, not exit 2: a crash or another failure is not a refusal ([conformance.impl]): ",
            ),
            (Ok("{}".to_string()), Status::Fail, "the implementation accepted an invalid scene (exit 0)"),
            (Err(RunFailure::NoRun("interrupted".into())), Status::Error, "interrupted"),
            (Err(RunFailure::Timeout { limit: Duration::from_secs(2) }), Status::Timeout, "no result within 2 s"),
        ] {
            let row = refusal_row(case, Reading::Literal, ran);
            assert_eq!((row.status, row.reason.as_str()), (status, reason));
        }
    }

    /// `[conformance.impl]` `[conformance.scenes]` a reject scene is handed over as its own text
    /// (an invalid scene has no canonical form) and this crate in-process refuses it; hull and
    /// run cases are skipped for an implementation (a trace carries no mesh and no files).
    #[test]
    fn reject_cases_get_their_own_text_and_hull_and_run_cases_are_skipped() {
        struct Handed(Mutex<Vec<String>>);
        impl Implementation for Handed {
            fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
                self.0.lock().unwrap().push(scene_text.to_string());
                InProcess.run(scene_text, limit)
            }
        }
        let handed = Handed(Mutex::new(Vec::new()));
        let judged = rows(&handed, &settings(Mode::Trajectory, 1), &["reject-range", "hull", "run-outputs"]);
        assert_eq!(handed.0.into_inner().unwrap(), [named(&["reject-range"])[0].text.clone()]);
        let got: Vec<(&str, Status)> = judged.iter().map(|j| (j.row.scene.as_str(), j.row.status)).collect();
        let hull_rows = named(&["hull"])[0].readings.len();
        assert_eq!(got[0], ("reject-range", Status::Pass), "{:?}", judged[0].row);
        assert!(judged[0].row.reason.starts_with("refused: exit 2: "), "{}", judged[0].row.reason);
        assert_eq!(got.len(), 2 + hull_rows);
        assert!(got[1..].iter().all(|&(_, s)| s == Status::Skip), "{got:?}");
        assert_eq!(judged[1].row.reason, "the trace carries no mesh: the hull is checked for this crate only");
        assert_eq!(judged.last().unwrap().row.reason, "chalk run's files are checked for this crate only");
    }

    /// `[conformance.impl]` `[trace.format]` an implementation's trace is untrusted input: one
    /// whose `scene_hash` is not ASCII (a character across byte 12) is judged without a panic,
    /// and passes (the hash is only a note); one that prints each record twice (wrong, then
    /// right) is an ERROR naming the repeated step's line, in trajectory and step mode (it used
    /// to pass: the last record of a step won).
    #[test]
    fn odd_traces_from_an_implementation_are_judged() {
        fn twice(line: &str) -> String {
            if line.starts_with("{\"step\":") { format!("{line}\n{line}") } else { line.to_string() }
        }
        fn odd_hash(line: &str) -> String {
            match line.split_once("\"scene_hash\":\"") {
                Some((a, b)) => format!("{a}\"scene_hash\":\"0éééééééééééééé{}", &b[b.find('"').unwrap()..]),
                None => line.to_string(),
            }
        }
        fn wrong_then_right(line: &str) -> String {
            if line.starts_with("{\"step\":") { format!("{}\n{line}", corrections_corrupted(line)) } else { line.to_string() }
        }
        let s = settings(Mode::Trajectory, 2);
        for mode in [Mode::Trajectory, Mode::Step] {
            for edit in [twice as fn(&str) -> String, wrong_then_right] {
                for j in rows(&Edited(edit), &settings(mode, 2), &["pushout"]) {
                    assert_eq!(j.row.status, Status::Error, "{:?}", j.row);
                    assert!(
                        j.row.reason.starts_with("the implementation's output is not a trace: line 3: step 1 again"),
                        "{}",
                        j.row.reason
                    );
                }
            }
        }
        for j in rows(&Edited(odd_hash), &s, &["resting", "pushout"]) {
            assert_eq!(j.row.status, Status::Pass, "{:?}", j.row);
        }
    }

    /// Runs that count how many of them go at once, the first `meet` waiting (up to 5 s) until
    /// that many have started.
    struct Counting {
        meet: usize,
        batch: bool,
        state: Mutex<(usize, usize, usize, bool)>,
        started: Condvar,
    }

    impl Counting {
        fn new(meet: usize, batch: bool) -> Counting {
            Counting { meet, batch, state: Mutex::new((0, 0, 0, false)), started: Condvar::new() }
        }
        /// The most runs seen at once, and whether a first run gave up waiting for the others.
        fn seen(&self) -> (usize, bool) {
            let s = self.state.lock().unwrap();
            (s.2, s.3)
        }
    }

    impl Implementation for Counting {
        fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
            let mut s = self.state.lock().unwrap();
            // (started, running, most running, a first run ran alone)
            s.0 += 1;
            s.1 += 1;
            s.2 = s.2.max(s.1);
            if s.0 <= self.meet {
                self.started.notify_all();
                let (g, waited) = self.started.wait_timeout_while(s, Duration::from_secs(5), |s| s.0 < self.meet).unwrap();
                s = g;
                s.3 |= waited.timed_out();
            }
            drop(s);
            let out = InProcess.run(scene_text, limit);
            self.state.lock().unwrap().1 -= 1;
            out
        }
        fn reads_batches(&self) -> bool {
            self.batch
        }
    }

    /// `[conformance.impl]` outside step mode the rows run `--jobs` at a time: with two jobs the
    /// two rows of one scene run at once (each first waits for the other to start, and neither
    /// gives up).
    #[test]
    fn trajectory_rows_run_jobs_at_a_time() {
        let imp = Counting::new(2, false);
        let judged = rows(&imp, &settings(Mode::Trajectory, 2), &["resting"]);
        assert!(judged.iter().all(|j| j.row.status == Status::Pass));
        assert_eq!(imp.seen(), (2, false));
    }

    /// `[conformance.impl]` `[conformance.batch]` in step mode a row's steps run `--jobs` at a
    /// time and the rows one after another, so never more than `--jobs` runs at once, and
    /// `--jobs` do run at once (the first two wait for each other); with batches the rows run
    /// `--jobs` at a time instead, a run each. Both pass, with the same rows.
    #[test]
    fn step_mode_runs_at_most_jobs_at_once() {
        let steps = Counting::new(2, false);
        let one_by_one = rows(&steps, &settings(Mode::Step, 2), &["pushout"]);
        assert_eq!(steps.seen(), (2, false));
        assert_eq!(steps.state.lock().unwrap().0, 20, "a run per step of each reading");
        let batched = Counting::new(2, true);
        let by_batch = rows(&batched, &settings(Mode::Step, 2), &["pushout"]);
        assert_eq!(batched.seen(), (2, false));
        assert_eq!(batched.state.lock().unwrap().0, 2, "a run per row");
        assert!(one_by_one.iter().all(|j| j.row.status == Status::Pass), "{:?}", one_by_one[0].row);
        assert_eq!(one_by_one, by_batch);
    }

    /// `[conformance.batch]` an implementation that claims to read batches but runs only the
    /// first start of each fails in step mode: its trace has one record where the reference
    /// has one a step.
    #[test]
    fn reading_only_the_first_start_of_a_batch_fails() {
        struct FirstOnly;
        impl Implementation for FirstOnly {
            fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
                let first: String = scene_text.split("[[start]]").take(2).collect::<Vec<_>>().join("[[start]]");
                InProcess.run(&first, limit)
            }
            fn reads_batches(&self) -> bool {
                true
            }
        }
        for j in rows(&FirstOnly, &settings(Mode::Step, 1), &["resume"]) {
            assert_eq!(j.row.status, Status::Fail, "{:?}", j.row);
        }
    }
}
