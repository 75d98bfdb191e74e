#![allow(clippy::result_large_err)] // a Row is the error report itself, built once per scene
//! `chalk conformance` (`[conformance.report]`, `[conformance.impl]`): runs every conformance
//! scene against this crate or a black-box implementation and writes the reports. This is the
//! part that touches processes, files and the clock; judging lives in `chalk::verify::conformance`.

use std::path::Path;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use chalk::model::scene::{Reading, ValidScene};
use chalk::trace::Decoded;
use chalk::verify::compare::{Mode, Policy};
use chalk::verify::conformance::{self, Case, CaseError, Expect, Report, Row, Status};

use crate::files::{self, EXIT_INPUT, EXIT_VERDICT, ExitStatus, Failure, Outcome, failure};
use crate::process::{Ran, WorkDir, par_map, run_cmd, run_own, tail};

/// `chalk conformance`.
#[derive(clap::Args)]
pub struct ConformanceArgs {
    /// The implementation under test: a command (split on whitespace, no shell) that is run
    /// with a scene file's path as its last argument and prints a trace on stdout.
    #[arg(long = "impl")]
    implementation: Option<String>,
    /// Report directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
    /// trajectory: whole runs; step: teacher-forced, one run of the implementation per step.
    #[arg(long, value_enum, default_value = "trajectory")]
    mode: crate::trace::ModeArg,
    /// Seconds allowed to each run of the implementation.
    #[arg(long, default_value_t = 60.0)]
    timeout: f64,
    /// Override a float tolerance: QUANTITY=ATOL,RTOL; repeatable.
    #[arg(long)]
    tol: Vec<String>,
    /// Only this scene (repeatable).
    #[arg(long)]
    scene: Vec<String>,
    /// Runs of the implementation at once (and rows judged at once): default, the cores.
    #[arg(long)]
    jobs: Option<usize>,
    /// The implementation reads batches ([conformance.batch]): in --mode step, one run per scene
    /// and reading, of a file holding every step's state as a [[start]] table.
    #[arg(long)]
    batch: bool,
    /// Differential fuzzing ([conformance.random]): N generated scenes instead of the embedded
    /// ones, in trajectory mode; the first divergent one is shrunk and written to OUT/shrunk/.
    #[arg(long, value_name = "N")]
    random: Option<u64>,
    /// The stream of generated scenes --random draws from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// The embedded scenes are part of the binary: one that does not parse is reported like bad
/// input (exit 2), as it always was.
impl ExitStatus for CaseError {
    fn exit_code(&self) -> u8 {
        EXIT_INPUT
    }
}

/// The reports, in the order they are written.
pub const REPORTS: [&str; 3] = ["report.json", "report.md", "report.html"];

/// Most runs of the implementation at once.
const MAX_JOBS: usize = 256;

/// `chalk conformance`.
pub fn cmd_conformance(a: &ConformanceArgs) -> Outcome {
    crate::process::end_runs_on_interrupt();
    let policy = crate::trace::policy(&a.tol)?;
    if !(a.timeout.is_finite() && a.timeout > 0.0 && a.timeout <= 86_400.0) {
        return Err(Failure::input(format!("--timeout must be a number of seconds in (0, 86400]; got {}", a.timeout)));
    }
    let jobs = a.jobs.unwrap_or_else(crate::process::default_jobs);
    if !(1..=MAX_JOBS).contains(&jobs) {
        return Err(Failure::input(format!("--jobs must be an integer in [1, {MAX_JOBS}]; got {jobs}")));
    }
    let cmd = implementation_command(a.implementation.as_deref())?;
    if a.batch && cmd.is_none() {
        return Err(Failure::input("--batch describes the implementation under --impl; give --impl too"));
    }
    if a.random.is_some() && (!a.scene.is_empty() || a.mode.mode() == Mode::Step) {
        return Err(Failure::input("--random generates its own scenes in trajectory mode: leave out --scene and --mode step"));
    }
    let cases = conformance::cases().map_err(|e| failure("embedded scenes", &e))?;
    let chosen = chosen_cases(&cases, &a.scene)?;
    files::create_dir(&a.out)?;
    for name in REPORTS {
        check_report(&a.out, name)?;
    }
    let ctx = Ctx {
        cmd,
        mode: a.mode.mode(),
        policy,
        timeout: Duration::from_secs_f64(a.timeout),
        work: WorkDir::create()?,
        jobs,
        batch: a.batch,
        out: a.out.clone(),
    };
    let (rows, notes) = match a.random {
        Some(n) => crate::differential::random_rows(&ctx, n, a.seed, &a.out)?,
        None => (run_rows(&ctx, &chosen), Vec::new()),
    };
    crate::process::runs_done();
    let all: Vec<String> = conformance::SPEC_CLAUSES.iter().map(|s| s.to_string()).collect();
    let name =
        a.implementation.as_deref().map_or_else(|| format!("chalk {} (self, in-process)", env!("CARGO_PKG_VERSION")), str::to_string);
    let mut rep = conformance::report(&name, ctx.mode, &ctx.policy, rows, &all);
    rep.notes = notes;
    write_reports(&a.out, &rep)?;
    for n in &rep.notes {
        println!("{n}");
    }
    let failing: Vec<&str> = rep.clauses.iter().filter(|c| c.status == Status::Fail).map(|c| c.clause.as_str()).collect();
    if !failing.is_empty() {
        println!("failing clauses: {}", failing.join(" "));
    }
    println!("reports: {}", a.out.join("report.{json,md,html}").display());
    println!("{}", conformance::summary_line(&rep));
    if rep.failed == 0 { Ok(()) } else { Err(Failure::quiet(EXIT_VERDICT)) }
}

/// `--impl`, split on whitespace.
fn implementation_command(implementation: Option<&str>) -> Result<Option<Vec<String>>, Failure> {
    let cmd: Option<Vec<String>> = implementation.map(|c| c.split_whitespace().map(str::to_string).collect());
    if cmd.as_ref().is_some_and(|c| c.is_empty()) {
        return Err(Failure::input("--impl: empty command"));
    }
    Ok(cmd)
}

/// The cases `--scene` picks (all of them without it), in name order.
fn chosen_cases<'c>(cases: &'c [Case], only: &[String]) -> Result<Vec<&'c Case>, Failure> {
    if let Some(bad) = only.iter().find(|n| !cases.iter().any(|c| &c.name == *n)) {
        return Err(Failure::input(format!(
            "--scene {bad:?}: no such scene; the scenes are {}",
            cases.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(cases.iter().filter(|c| only.is_empty() || only.contains(&c.name)).collect())
}

/// Every row of the chosen cases, each printed as it is judged. Rows run `--jobs` at a time,
/// except in step mode against an outside implementation without `--batch`, where the steps of
/// each row do (a row is hundreds of runs).
fn run_rows(ctx: &Ctx, cases: &[&Case]) -> Vec<Row> {
    let mut units: Vec<(&Case, Reading)> = Vec::new();
    for case in cases {
        let readings: &[Reading] = if case.expect.per_reading() { &case.readings } else { &case.readings[..1] };
        units.extend(readings.iter().map(|&r| (*case, r)));
    }
    let rows_at_once = if ctx.steps_in_parallel() { 1 } else { ctx.jobs };
    par_map(rows_at_once, &units, |&(case, reading)| {
        let row = flat(match case.expect {
            Expect::Trace | Expect::Warn | Expect::Hash => trace_row(ctx, case, reading),
            Expect::Reject => reject_row(ctx, case, reading),
            Expect::Hull => hull_row(ctx, case, reading),
            Expect::Run => run_row(ctx, case, reading),
        });
        print_row(&row);
        row
    })
}

/// One row as a line of the command's output.
pub fn print_row(row: &Row) {
    println!("{:<7} {:<26} {:<8} {}", row.status.as_str(), row.scene, row.reading, row.reason);
}

/// Refuse a report name holding a file that is not one of our reports.
fn check_report(dir: &Path, name: &str) -> Outcome {
    let ours = |t: &str| t.contains("golden_manifest_sha256") || t.contains("golden manifest sha256");
    files::refuse_foreign(dir, name, ours, "a chalk conformance report")
}

/// `report.json`, `report.md` and `report.html`, each checked again just before it is written.
fn write_reports(dir: &Path, rep: &Report) -> Outcome {
    let json = serde_json::to_string_pretty(rep).expect("report is JSON") + "\n";
    for (name, text) in REPORTS.into_iter().zip([json, conformance::render_md(rep), conformance::render_html(rep)]) {
        check_report(dir, name)?;
        files::write_atomic(dir, name, text.as_bytes())?;
    }
    Ok(())
}

/// What every row needs: the implementation, the mode, the tolerances and the work directory.
pub struct Ctx {
    /// `--impl`, split; None: this crate, in-process.
    pub cmd: Option<Vec<String>>,
    /// `--mode`.
    pub mode: Mode,
    /// The tolerances.
    pub policy: Policy,
    /// `--timeout`.
    pub timeout: Duration,
    /// Scene files and this build's outputs.
    pub work: WorkDir,
    /// `--jobs`.
    pub jobs: usize,
    /// `--batch`.
    pub batch: bool,
    /// `--out`: where a failing trace row's view goes (`[view.cli]`, `views/`).
    pub out: PathBuf,
}

impl Ctx {
    /// Whether the steps of a row, not the rows, run `--jobs` at a time.
    fn steps_in_parallel(&self) -> bool {
        self.cmd.is_some() && self.mode == Mode::Step && !self.batch
    }

    /// Run the implementation on a scene text; Err is the row to report.
    pub fn outside(&self, case: &Case, reading: Reading, text: &str) -> Result<String, Row> {
        self.outside_within(case, reading, text, self.timeout)
    }

    /// [`Ctx::outside`] with a time limit of its own (a batch's: `--timeout` for each start).
    fn outside_within(&self, case: &Case, reading: Reading, text: &str, timeout: Duration) -> Result<String, Row> {
        let cmd = self.cmd.as_ref().expect("outside implementation");
        let path = or_error(case, reading, self.work.scene_file(text))?;
        match run_cmd(cmd, &path, timeout) {
            Ran::Ok(s) => Ok(s),
            Ran::Failed(code, err) => Err(Row::plain(case, reading, Status::Error, format!("{}: {}", exit_text(code), tail(&err)))),
            Ran::NoStart(e) => Err(Row::plain(case, reading, Status::Error, e)),
            Ran::Timeout => Err(Row::plain(case, reading, Status::Timeout, format!("no result within {} s", timeout.as_secs_f64()))),
        }
    }
}

/// `exit 2`, or `killed by a signal`.
fn exit_text(code: Option<i32>) -> String {
    code.map_or("killed by a signal".to_string(), |c| format!("exit {c}"))
}

/// A failed step of a check as its ERROR row, so the checks can use `?`.
fn or_error<T, E: std::fmt::Display>(case: &Case, reading: Reading, r: Result<T, E>) -> Result<T, Row> {
    r.map_err(|e| Row::plain(case, reading, Status::Error, e.to_string()))
}

fn flat(r: Result<Row, Row>) -> Row {
    r.unwrap_or_else(|row| row)
}

fn golden_or_error(case: &Case, reading: Reading) -> Result<&'static str, Row> {
    let name = conformance::golden_name(case, reading);
    conformance::golden(&name).ok_or_else(|| {
        Row::plain(case, reading, Status::Error, format!("no golden snapshot golden/{name}.snap in this build (run the tests to make it)"))
    })
}

fn self_exe(case: &Case, reading: Reading) -> Result<PathBuf, Row> {
    std::env::current_exe().map_err(|e| Row::plain(case, reading, Status::Error, format!("cannot find the chalk binary: {e}")))
}

fn equal_row(case: &Case, reading: Reading, want: &str, got: &str, what: &str) -> Row {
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

/// `expect: trace`, `warn` and `hash`: the implementation's trace against the reference.
fn trace_row(ctx: &Ctx, case: &Case, reading: Reading) -> Result<Row, Row> {
    let golden = golden_or_error(case, reading)?;
    let reference = if case.expect == Expect::Hash {
        let scene = or_error(case, reading, conformance::scene_for(case, reading))?;
        let (t, summary) = or_error(case, reading, conformance::trace_run(&scene))?;
        let ours = conformance::hash_body(&t, &summary);
        if ctx.cmd.is_none() {
            return Ok(equal_row(case, reading, golden, &ours, "trace hash and totals"));
        }
        live_reference(case, reading, golden, &ours, t)?
    } else {
        golden.to_string()
    };
    let scene = or_error(case, reading, conformance::scene_for(case, reading))?;
    if case.expect == Expect::Warn && chalk::Simulation::new(&scene).map(|s| s.warnings().is_empty()).unwrap_or(true) {
        return Ok(Row::plain(case, reading, Status::Fail, "the scene should be warned about ([scene.warnings]) but is not"));
    }
    let decoded = chalk::trace::decode(&reference).map_err(|e| Row::plain(case, reading, Status::Error, format!("golden trace: {e}")))?;
    let other = other_trace(ctx, case, reading, &scene, &decoded)?;
    let mut row = conformance::judge_trace(case, reading, &reference, &other, &ctx.policy, ctx.mode);
    if row.status == Status::Fail && row.first_divergence.is_some() {
        crate::view::row_view(&ctx.out, &row, &scene, &reference, &other);
    }
    if case.expect == Expect::Hash && row.status == Status::Pass {
        row.reason = format!("{} (against this build's live trace, which matches the golden hash)", row.reason);
    }
    Ok(row)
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

/// The trace to judge: ours or the implementation's, whole or teacher-forced (`[compare.modes]`).
fn other_trace(ctx: &Ctx, case: &Case, reading: Reading, scene: &ValidScene, reference: &Decoded) -> Result<String, Row> {
    match (&ctx.cmd, ctx.mode) {
        (None, Mode::Trajectory) => or_error(case, reading, conformance::trace_text(scene)),
        (None, Mode::Step) => or_error(case, reading, conformance::forced_text(scene, reference)),
        (Some(_), Mode::Trajectory) => ctx.outside(case, reading, &scene.to_toml()),
        (Some(_), Mode::Step) => forced_outside(ctx, case, reading, scene, reference),
    }
}

/// The implementation teacher-forced: each step from a `[start]` scene holding the reference's
/// state before that step, the records put together into one trace. One run per step
/// (`--jobs` at a time), or with `--batch` one run per batch of consecutive starts
/// (`[conformance.batch]`: as many as hold [`BATCH_IDS`] ids in all, at least one).
fn forced_outside(ctx: &Ctx, case: &Case, reading: Reading, scene: &ValidScene, reference: &Decoded) -> Result<String, Row> {
    let starts = or_error(case, reading, chalk::verify::teacher::reference_starts(reference))?;
    let groups: Vec<&[chalk::model::scene::Start]> = if ctx.batch { batches(&starts) } else { starts.chunks(1).collect() };
    // the rows run --jobs at a time in batch mode (`run_rows`), a row's steps otherwise
    let outputs = par_map(if ctx.batch { 1 } else { ctx.jobs }, &groups, |group| {
        if !ctx.batch {
            let mut s = scene.to_scene();
            s.start = Some(group[0].clone());
            return ctx.outside(case, reading, &s.to_toml());
        }
        // a batch may take as long as its starts would one at a time
        let limit = ctx.timeout.saturating_mul(u32::try_from(group.len()).unwrap_or(u32::MAX));
        ctx.outside_within(case, reading, &scene.batch_to_toml(group), limit)
    });
    let mut header = None;
    let mut body = String::new();
    for out in outputs {
        let out = out?;
        let mut lines = out.lines().filter(|l| !l.trim().is_empty());
        let h = lines.next().unwrap_or("").to_string();
        header.get_or_insert(h);
        for l in lines {
            body += l;
            body.push('\n');
        }
    }
    // the forced runs' headers hold the start states; the first one stands for the run
    Ok(header.unwrap_or_default() + "\n" + &body)
}

/// `[conformance.batch]` the most ids (`receded`, `flagged`, `work_ids`) one batch file holds:
/// a start lists every recession so far, so one file of a long run's starts grows as the square
/// of its steps (the literal reading's long-run scene: 265 million ids, several GB).
pub const BATCH_IDS: usize = 1_000_000;

/// Consecutive starts in groups of at most [`BATCH_IDS`] ids (a bigger start alone).
fn batches(starts: &[chalk::model::scene::Start]) -> Vec<&[chalk::model::scene::Start]> {
    let mut out = Vec::new();
    let (mut from, mut ids) = (0, 0);
    for (k, st) in starts.iter().enumerate() {
        let n = st.receded.len() + st.flagged.len() + st.work_ids.len();
        if k > from && ids + n > BATCH_IDS {
            out.push(&starts[from..k]);
            (from, ids) = (k, 0);
        }
        ids += n;
    }
    if from < starts.len() {
        out.push(&starts[from..]);
    }
    out
}

/// `expect: reject`: the scene must be refused. An outside implementation gets the scene's own
/// text (an invalid scene has no canonical form) and must exit 2 with a message on stderr.
fn reject_row(ctx: &Ctx, case: &Case, reading: Reading) -> Result<Row, Row> {
    if let Some(cmd) = &ctx.cmd {
        let path = or_error(case, reading, ctx.work.scene_file(&case.text))?;
        return Ok(refusal_row(case, reading, run_cmd(cmd, &path, ctx.timeout), ctx.timeout));
    }
    let golden = golden_or_error(case, reading)?;
    let got = conformance::reject_text(case);
    if got.trim_end() == "accepted" {
        return Ok(Row::plain(case, reading, Status::Fail, "the invalid scene was accepted"));
    }
    // and the command line refuses it with exit 2 ([cli.exit])
    let exe = self_exe(case, reading)?;
    let path = or_error(case, reading, ctx.work.scene_file(&case.text))?;
    if let Some(problem) = own_refusal_problem(&exe, &path) {
        return Ok(Row::plain(case, reading, Status::Fail, problem));
    }
    Ok(equal_row(case, reading, golden, &got, "errors"))
}

/// `[cli.exit]` this build's `chalk trace` on an invalid scene must exit 2: what is wrong if not.
fn own_refusal_problem(exe: &Path, scene: &Path) -> Option<String> {
    let code = run_own(Command::new(exe).arg("trace").arg(scene)).ok().and_then(|o| o.status.code());
    (code != Some(2)).then(|| format!("chalk trace exited {code:?} on an invalid scene; expected 2"))
}

/// `[conformance.impl]` how an outside implementation answered an invalid scene: a refusal is
/// exit 2 with a message on stderr; exit 0, another code, a signal or silence is not.
fn refusal_row(case: &Case, reading: Reading, ran: Ran, timeout: Duration) -> Row {
    let row = |status, reason: String| Row::plain(case, reading, status, reason);
    match ran {
        Ran::Failed(Some(2), err) if !err.trim().is_empty() => row(Status::Pass, format!("refused: exit 2: {}", tail(&err))),
        Ran::Failed(Some(2), _) => row(Status::Fail, "exit 2 but no message on stderr: a refusal names what is wrong".to_string()),
        Ran::Failed(code, err) => row(
            Status::Fail,
            format!("{}, not exit 2: a crash or another failure is not a refusal ([conformance.impl]): {}", exit_text(code), tail(&err)),
        ),
        Ran::Ok(_) => row(Status::Fail, "the implementation accepted an invalid scene (exit 0)".to_string()),
        Ran::NoStart(e) => row(Status::Error, e),
        Ran::Timeout => row(Status::Timeout, format!("no result within {} s", timeout.as_secs_f64())),
    }
}

/// `expect: hull`: the worn stick's hull against its golden, and through `chalk hull --check`.
fn hull_row(ctx: &Ctx, case: &Case, reading: Reading) -> Result<Row, Row> {
    if ctx.cmd.is_some() {
        return Ok(Row::plain(case, reading, Status::Skip, "the trace carries no mesh: the hull is checked for this crate only"));
    }
    let golden = golden_or_error(case, reading)?;
    let scene = or_error(case, reading, conformance::scene_for(case, reading))?;
    let got = or_error(case, reading, conformance::hull_text(&scene))?;
    let row = equal_row(case, reading, golden, &got, "hulls");
    if row.status != Status::Pass {
        return Ok(row);
    }
    // [cli.hull] the same stick through `chalk hull --check`
    let mut sim = or_error(case, reading, chalk::Simulation::new(&scene))?;
    sim.run_to_end();
    let pts: String = sim.stick().world_positions().iter().map(|p| format!("{:?} {:?} {:?}\n", p.x, p.y, p.z)).collect();
    let exe = self_exe(case, reading)?;
    let path = or_error(case, reading, ctx.work.scene_file(&pts))?;
    let (status, reason) = own_hull_check(&exe, &path, &ctx.work.join("stick.obj"));
    Ok(Row::plain(case, reading, status, reason))
}

/// `[cli.hull]` this build's `chalk hull --check` on the points in `points`, writing `obj`: PASS
/// if it exits 0, FAIL with the end of its stderr if not, ERROR if it cannot be run. (It runs
/// after the hull matched its golden, so a PASS's reason says both.)
fn own_hull_check(exe: &Path, points: &Path, obj: &Path) -> (Status, String) {
    match run_own(Command::new(exe).args(["hull", "--check", "--vertices", "hull", "-o"]).arg(obj).arg(points)) {
        Ok(o) if o.status.success() => (Status::Pass, "hulls as golden; chalk hull --check valid".to_string()),
        Ok(o) => (Status::Fail, format!("chalk hull --check: {}", tail(&String::from_utf8_lossy(&o.stderr)))),
        Err(e) => (Status::Error, format!("chalk hull: {e}")),
    }
}

/// `expect: run`: `chalk run`'s summary against its golden, its files, and its refusal of a
/// directory it did not write.
fn run_row(ctx: &Ctx, case: &Case, reading: Reading) -> Result<Row, Row> {
    if ctx.cmd.is_some() {
        return Ok(Row::plain(case, reading, Status::Skip, "chalk run's files are checked for this crate only"));
    }
    let golden = golden_or_error(case, reading)?;
    let scene = or_error(case, reading, conformance::scene_for(case, reading))?;
    let exe = self_exe(case, reading)?;
    let path = or_error(case, reading, ctx.work.scene_file(&scene.to_toml()))?;
    let serial = ctx.work.serial();
    let out = ctx.work.join(format!("run-{serial}"));
    let summary = own_run_summary(&exe, &path, &out).map_err(|e| Row::plain(case, reading, Status::Fail, e))?;
    let got = conformance::run_text(&summary).map_err(|e| Row::plain(case, reading, Status::Fail, e.to_string()))?;
    let row = equal_row(case, reading, golden, &got, "summary.json");
    if row.status != Status::Pass {
        return Ok(row);
    }
    let mut problems = output_problems(&scene, &out);
    // [cli.outputs.safety] a directory chalk did not write is refused, and left as it was
    problems.extend(foreign_dir_problem(&exe, &path, &ctx.work.join(format!("foreign-{serial}"))));
    Ok(if problems.is_empty() {
        Row::plain(case, reading, Status::Pass, "summary.json as golden; formats, switched-off output and directory safety hold")
    } else {
        Row::plain(case, reading, Status::Fail, problems.join("; "))
    })
}

/// `[conformance.scenes]` (`expect: run`) this build's `chalk run SCENE --out OUT`: the text of
/// its `summary.json`, or what went wrong (an exit other than 0, with the end of its stderr; a
/// build that cannot be started; no `summary.json` to read).
fn own_run_summary(exe: &Path, scene: &Path, out: &Path) -> Result<String, String> {
    let o = run_own(Command::new(exe).arg("run").arg(scene).arg("--out").arg(out)).map_err(|e| format!("chalk run: {e}"))?;
    if !o.status.success() {
        return Err(format!("chalk run {}, not exit 0: {}", exit_text(o.status.code()), tail(&String::from_utf8_lossy(&o.stderr))));
    }
    std::fs::read_to_string(out.join("summary.json")).map_err(|e| format!("chalk run exited 0 but its summary.json cannot be read: {e}"))
}

/// `[plan.outputs]` an output switched off is not written; `[output.formats]` the rest are:
/// `chalk.obj` is the valid hull of the points of `chalk.ply`.
fn output_problems(scene: &ValidScene, out: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    if out.join("board.png").exists() != scene.output.board_png {
        problems.push("board.png written although switched off (or missing although on)".to_string());
    }
    let ply = std::fs::read_to_string(out.join("chalk.ply")).unwrap_or_default();
    let obj = std::fs::read_to_string(out.join("chalk.obj")).unwrap_or_default();
    if !ply.starts_with("ply\n") {
        problems.push("chalk.ply is not a PLY file".into());
    }
    let body = ply.split_once("\nend_header\n").map_or("", |(_, body)| body);
    let pts: Vec<chalk::num::vec::Vec3> = body
        .lines()
        .filter_map(|l| {
            let v: Vec<f64> = l.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            (v.len() >= 3).then(|| chalk::num::vec::Vec3::new(v[0], v[1], v[2]))
        })
        .collect();
    match chalk::geom::format::parse_mesh(&obj) {
        Ok(m) => {
            let v = chalk::geom::validate::validate_mesh(&pts, &m.vertices, &m.faces);
            if !v.is_empty() {
                problems.push(format!("chalk.obj is not the valid hull of chalk.ply: {}", v[0].property()));
            }
        }
        Err(e) => problems.push(format!("chalk.obj does not parse: {e}")),
    }
    problems
}

/// `[cli.outputs.safety]` `chalk run` into `foreign`, a non-empty directory it did not write,
/// must exit 2 and leave it as it was.
fn foreign_dir_problem(exe: &Path, scene: &Path, foreign: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let _ = std::fs::create_dir_all(foreign);
    let _ = std::fs::write(foreign.join("notes.txt"), "mine\n");
    let st = run_own(Command::new(exe).arg("run").arg(scene).arg("--out").arg(foreign));
    if st.ok().and_then(|o| o.status.code()) != Some(2) {
        problems.push("chalk run into a foreign non-empty directory did not exit 2".into());
    }
    if std::fs::read_to_string(foreign.join("notes.txt")).ok().as_deref() != Some("mine\n")
        || std::fs::read_dir(foreign).map(|d| d.count()).unwrap_or(0) != 1
    {
        problems.push("chalk run touched a foreign directory".into());
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::{BATCH_IDS, CaseError, batches, first_difference, live_reference, output_problems};
    use crate::files::scratch::fresh;
    use chalk::model::scene::{Reading, Start};
    use chalk::verify::conformance::{Case, Expect, Status};
    // what the tests that run scripts standing in for a build use
    #[cfg(unix)]
    use {
        super::{foreign_dir_problem, own_hull_check, own_refusal_problem, own_run_summary},
        crate::files::scratch::{script, script_given},
        std::path::Path,
    };

    fn start(receded: usize, flagged: usize, work: usize) -> Start {
        Start {
            step: 0,
            center_m: [0.0; 3],
            velocity_m_s: [0.0; 3],
            contacts: 0,
            flagged: vec![1; flagged],
            receded: vec![2; receded],
            steps: Some(1),
            work_ids: vec![3; work],
            work_j: vec![0.5; work],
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

    /// `[conformance.batch]` consecutive starts go in groups of at most [`BATCH_IDS`] ids, counting
    /// receded, flagged and work ids; a start bigger than that goes alone; none is left out.
    #[test]
    fn batches_hold_at_most_the_id_limit() {
        let half = BATCH_IDS / 2;
        let starts = [start(half, 0, 0), start(0, half, 0), start(0, 0, 1), start(BATCH_IDS + 1, 0, 0), start(1, 1, 1)];
        let sizes: Vec<usize> = batches(&starts).iter().map(|b| b.len()).collect();
        assert_eq!(sizes, [2, 1, 1, 1]);
        let small = [start(1, 0, 0), start(0, 1, 0), start(0, 0, 1)];
        assert_eq!(batches(&small).iter().map(|b| b.len()).collect::<Vec<_>>(), [3]);
        assert!(batches(&[]).is_empty());
    }

    /// `[cli.outputs.safety]` the self-check of `chalk run`'s refusal finds a build that exits
    /// other than 2 into a foreign directory, or exits 2 but writes there (a new file, or its
    /// file changed); a build that exits 2 and leaves it alone passes. Each `chalk` here is a
    /// script (`run SCENE --out DIR`: the directory is `$4`), run as the build's own commands
    /// are, listed for an interrupt (so under [`crate::process::global_state_for_test`]).
    #[cfg(unix)]
    #[test]
    fn the_foreign_directory_check_finds_a_build_that_touches_it() {
        let _g = crate::process::global_state_for_test();
        let d = fresh("foreign");
        let problems =
            |name: &str, body: &str| foreign_dir_problem(&script(&d, name, body), Path::new("scene.toml"), &d.join(format!("{name}-dir")));
        assert_eq!(problems("refuses", "exit 2"), Vec::<String>::new());
        assert_eq!(problems("accepts", "exit 0"), ["chalk run into a foreign non-empty directory did not exit 2"]);
        assert_eq!(problems("adds", "echo x > \"$4/summary.json\"; exit 2"), ["chalk run touched a foreign directory"]);
        assert_eq!(problems("changes", "echo y > \"$4/notes.txt\"; exit 2"), ["chalk run touched a foreign directory"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[cli.exit]` the self-check of this build's refusal of an invalid scene: `chalk trace
    /// SCENE` must exit 2; exit 0, exit 1 and a build that cannot be started are each named.
    /// Each script fails unless given `trace` and the scene's path.
    #[cfg(unix)]
    #[test]
    fn the_refusal_check_finds_a_build_that_does_not_exit_2() {
        let _g = crate::process::global_state_for_test();
        let d = fresh("refusal");
        let scene = d.join("bad.toml");
        let args = format!("trace {}", scene.display());
        let problem = |name: &str, body: &str| own_refusal_problem(&script_given(&d, name, &args, body), &scene);
        assert_eq!(problem("refuses", "exit 2"), None);
        assert_eq!(problem("accepts", "exit 0").as_deref(), Some("chalk trace exited Some(0) on an invalid scene; expected 2"));
        assert_eq!(problem("fails", "exit 1").as_deref(), Some("chalk trace exited Some(1) on an invalid scene; expected 2"));
        assert_eq!(
            own_refusal_problem(&d.join("missing"), &scene).as_deref(),
            Some("chalk trace exited None on an invalid scene; expected 2")
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[cli.hull]` the self-check of this build's `chalk hull --check --vertices hull -o OBJ
    /// POINTS`: exit 0 passes; another exit fails, quoting the last lines of its stderr; a build
    /// that cannot be started is an error. Each script fails unless given those arguments.
    #[cfg(unix)]
    #[test]
    fn the_hull_check_reports_a_build_that_fails_it() {
        let _g = crate::process::global_state_for_test();
        let d = fresh("hull-check");
        let (points, obj) = (d.join("points.xyz"), d.join("stick.obj"));
        let args = format!("hull --check --vertices hull -o {} {}", obj.display(), points.display());
        let check = |name: &str, body: &str| own_hull_check(&script_given(&d, name, &args, body), &points, &obj);
        assert_eq!(check("valid", "exit 0"), (Status::Pass, "hulls as golden; chalk hull --check valid".to_string()));
        assert_eq!(
            check("invalid", "echo one >&2; echo two >&2; echo three >&2; echo 'not convex' >&2; exit 1"),
            (Status::Fail, "chalk hull --check: two / three / not convex".to_string())
        );
        let (status, reason) = own_hull_check(&d.join("missing"), &points, &obj);
        assert!(status == Status::Error && reason.starts_with("chalk hull: "), "{status:?} {reason}");
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[conformance.scenes]` the self-check of this build's `chalk run SCENE --out OUT` gives
    /// the summary it wrote; a build that exits 1 is named with its exit and the end of its
    /// stderr, one that exits 0 without a summary and one that cannot be started are named too.
    /// Each script fails unless given those arguments.
    #[cfg(unix)]
    #[test]
    fn the_run_check_reads_the_summary_or_names_the_failure() {
        let _g = crate::process::global_state_for_test();
        let d = fresh("run-check");
        let (scene, out) = (d.join("scene.toml"), d.join("out"));
        let args = format!("run {} --out {}", scene.display(), out.display());
        let summary = |name: &str, body: &str| own_run_summary(&script_given(&d, name, &args, body), &scene, &out);
        assert_eq!(summary("writes", "mkdir -p \"$4\" && echo '{\"steps\": 3}' > \"$4/summary.json\""), Ok("{\"steps\": 3}\n".to_string()));
        assert_eq!(summary("fails", "echo 'bad scene' >&2; exit 1"), Err("chalk run exit 1, not exit 0: bad scene".to_string()));
        std::fs::remove_dir_all(&out).unwrap();
        let e = summary("silent", "exit 0").unwrap_err();
        assert!(e.starts_with("chalk run exited 0 but its summary.json cannot be read: "), "{e}");
        let e = own_run_summary(&d.join("missing"), &scene, &out).unwrap_err();
        assert!(e.starts_with("chalk run: "), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[plan.outputs]` `[output.formats]` the self-check of `chalk run`'s files: an empty
    /// directory lacks `board.png` (the scene has it on), a PLY and an OBJ; a tetrahedron's
    /// points and its outward hull pass; the hull with a face's corners swapped (inward) is
    /// not the valid hull; and `board.png` is found when the scene has it off.
    #[test]
    fn the_output_check_finds_missing_and_wrong_files() {
        let d = fresh("outputs");
        let on = chalk::model::scene::Scene::from_toml_str("[output]\nboard_png = true\n").unwrap();
        let off = chalk::model::scene::Scene::from_toml_str("[output]\nboard_png = false\n").unwrap();
        assert_eq!(
            output_problems(&on, &d),
            [
                "board.png written although switched off (or missing although on)",
                "chalk.ply is not a PLY file",
                "chalk.obj does not parse: empty mesh file",
            ]
        );
        std::fs::write(d.join("board.png"), "").unwrap();
        let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
        std::fs::write(d.join("chalk.ply"), ply).unwrap();
        let obj = |last: &str| format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf {last}\n");
        std::fs::write(d.join("chalk.obj"), obj("2 3 4")).unwrap();
        assert_eq!(output_problems(&on, &d), Vec::<String>::new());
        std::fs::write(d.join("chalk.obj"), obj("3 2 4")).unwrap();
        let p = output_problems(&on, &d);
        assert!(p.len() == 1 && p[0].starts_with("chalk.obj is not the valid hull of chalk.ply: "), "{p:?}");
        std::fs::write(d.join("chalk.obj"), obj("2 3 4")).unwrap();
        assert_eq!(output_problems(&off, &d), ["board.png written although switched off (or missing although on)"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    /// The embedded scenes always parse (the conformance corpus's tests read each one), so this
    /// path runs only if one is broken: it is then reported like bad input, exit 2 (the README's
    /// exit codes), with the scene and the line it lacks.
    #[test]
    fn a_broken_embedded_case_is_bad_input() {
        let f = crate::files::failure("embedded scenes", &CaseError::Missing { case: "x.toml".into(), key: "about" });
        assert_eq!(f.code, 2);
        assert!(f.lines.iter().any(|l| l.contains("x.toml") && l.contains("# about:")), "{:?}", f.lines);
    }
}
