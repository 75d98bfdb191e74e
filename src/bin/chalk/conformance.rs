//! `chalk conformance` (`[conformance.report]`, `[conformance.impl]`): parses the flags, runs
//! the check (`chalk::verify::conformance::check` against `--impl`'s process, `check_self`
//! without it, `chalk::verify::differential::check_random` with `--random`), prints each row as
//! it is judged, writes the views of failing rows and the reports. This is the part that touches
//! processes, files and the clock; the judging is the library's. The self-check's runs of this
//! build's own binary (the library's `OwnBuild`) are here too.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use chalk::model::ValidScene;
use chalk::verify::compare::Mode;
use chalk::verify::conformance::{
    self, Case, CaseError, Finding, Implementation, InProcess, Judged, OwnBuild, OwnRun, Report, Row, RunOutputs, Settings, Status,
    exit_text, tail,
};

use crate::files::{self, EXIT_INPUT, EXIT_VERDICT, ExitStatus, Failure, Outcome, failure};
use crate::process::{Process, WorkDir, run_own};
use chalk::verify::differential::MAX_SCENES;

/// `chalk conformance`.
#[derive(clap::Args)]
pub struct ConformanceArgs {
    /// The implementation under test: a command (split on whitespace, no shell) that is run
    /// with a scene file's path as its last argument and prints a trace on stdout.
    #[arg(long = "impl")]
    implementation: Option<String>,
    /// Report directory (created if missing).
    #[arg(long, short = 'o', required_unless_present = "export")]
    out: Option<PathBuf>,
    /// Write the suite (or, with --random, the generated scenes) as a conformance kit into DIR
    /// ([conformance.kit]): scenes, expected traces, step-mode starts, rules, a manifest with
    /// SHA-256s and run.py, a runner in Python needing no Rust. DIR must not exist or be empty.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["implementation", "out", "batch"])]
    export: Option<PathBuf>,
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
    /// and reading (per million ids), of a file holding every step's state as a [[start]]
    /// table, each after the first as its changes since the one before (`changes`, the
    /// default), or each whole (`whole`: spec version 1's form, for this version only).
    #[arg(long, value_enum, value_name = "FORM", num_args = 0..=1, default_missing_value = "changes")]
    batch: Option<BatchForm>,
    /// Differential fuzzing ([conformance.random]): N generated scenes instead of the embedded
    /// ones, in trajectory mode; the first divergent one is shrunk and written to OUT/shrunk/.
    #[arg(long, value_name = "N")]
    random: Option<u64>,
    /// The stream of generated scenes --random draws from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// `--batch FORM`: how a batch file's later starts are written (`[conformance.batch]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BatchForm {
    /// Each start after the first as its changes since the one before (spec version 2).
    Changes,
    /// Every start whole (spec version 1's form, handed out for this version only).
    Whole,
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
    if a.batch.is_some() && cmd.is_none() {
        return Err(Failure::input("--batch describes the implementation under --impl; give --impl too"));
    }
    if a.random.is_some() && (!a.scene.is_empty() || a.mode.mode() == Mode::Step) {
        return Err(Failure::input("--random generates its own scenes in trajectory mode: leave out --scene and --mode step"));
    }
    if let Some(n) = a.random.filter(|&n| n > MAX_SCENES) {
        return Err(Failure::input(format!("--random {n}: at most {MAX_SCENES} scenes a check ([conformance.random]); run several seeds")));
    }
    let cases = conformance::cases().map_err(|e| failure("embedded scenes", &e))?;
    let chosen = chosen_cases(&cases, &a.scene)?;
    if let Some(dir) = &a.export {
        return export_kit(dir, &chosen, a.random.map(|n| (n, a.seed)));
    }
    let out = a.out.as_ref().expect("clap requires --out without --export");
    crate::process::become_subreaper();
    files::create_dir(out)?;
    for name in REPORTS {
        check_report(out, name)?;
    }
    let work = WorkDir::create()?;
    let settings = Settings { mode: a.mode.mode(), policy, timeout: Duration::from_secs_f64(a.timeout), jobs };
    let process = cmd.map(|cmd| Process { cmd, work: &work, batch: a.batch.map(|f| f == BatchForm::Changes) });
    let (rows, notes) = match a.random {
        Some(n) => {
            let imp: &dyn Implementation = match &process {
                Some(p) => p,
                None => &InProcess,
            };
            crate::differential::random_rows(imp, &settings, n, a.seed, out, &print_row)?
        }
        None => (run_rows(process.as_ref(), &settings, &chosen, &work, out), Vec::new()),
    };
    crate::process::runs_done();
    crate::process::end_escaped();
    let all: Vec<String> = conformance::SPEC_CLAUSES.iter().map(|s| s.to_string()).collect();
    let name =
        a.implementation.as_deref().map_or_else(|| format!("chalk {} (self, in-process)", env!("CARGO_PKG_VERSION")), str::to_string);
    let mut rep = conformance::report(&name, settings.mode, &settings.policy, rows, &all);
    rep.notes = notes;
    write_reports(out, &rep)?;
    stdout_failure()?;
    for n in &rep.notes {
        println!("{n}");
    }
    let failing: Vec<&str> = rep.clauses.iter().filter(|c| c.status == Status::Fail).map(|c| c.clause.as_str()).collect();
    if !failing.is_empty() {
        println!("failing clauses: {}", failing.join(" "));
    }
    println!("reports: {}", out.join("report.{json,md,html}").display());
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
/// `[conformance.kit]` `chalk conformance --export DIR`: the kit's files written into DIR, which
/// must not exist or be empty (a kit is never mixed with other files), each through a temporary
/// file and a rename, `manifest.json` last.
fn export_kit(dir: &Path, cases: &[&Case], random: Option<(u64, u64)>) -> Outcome {
    let kit = match random {
        Some((n, seed)) => conformance::export_random(n, seed),
        None => conformance::export_suite(cases),
    }
    .map_err(|e| Failure::input(format!("--export: {e}")))?;
    if std::fs::symlink_metadata(dir).is_ok() {
        let empty = std::fs::read_dir(dir).map(|mut d| d.next().is_none()).unwrap_or(false);
        if !empty || !std::fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir()) {
            return Err(Failure::input(format!(
                "--export {}: exists and is not an empty directory; a kit goes into a new one",
                dir.display()
            )));
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("--export {}: cannot create: {e}", dir.display())))?;
    for f in &kit {
        let path = dir.join(&f.path);
        let parent = path.parent().expect("a kit file lies in the kit");
        std::fs::create_dir_all(parent).map_err(|e| Failure::input(format!("--export {}: cannot create: {e}", parent.display())))?;
        let name = path.file_name().expect("a kit file has a name").to_string_lossy().to_string();
        files::write_atomic(parent, &name, f.text.as_bytes())?;
    }
    let cases = kit.iter().filter(|f| f.path.ends_with("/scene.toml")).count();
    println!(
        "kit: {} ({} cases, {} files); run it with: python3 {}/run.py --impl CMD --out REPORT",
        dir.display(),
        cases,
        kit.len(),
        dir.display()
    );
    Ok(())
}

fn chosen_cases<'c>(cases: &'c [Case], only: &[String]) -> Result<Vec<&'c Case>, Failure> {
    if let Some(bad) = only.iter().find(|n| !cases.iter().any(|c| &c.name == *n)) {
        return Err(Failure::input(format!(
            "--scene {bad:?}: no such scene; the scenes are {}",
            cases.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(cases.iter().filter(|c| only.is_empty() || only.contains(&c.name)).collect())
}

/// Every row of the chosen cases: the implementation's under `--impl`, else this build's against
/// its goldens. Each is printed as it is judged, after a failing trace row's view is written.
fn run_rows(process: Option<&Process>, settings: &Settings, cases: &[&Case], work: &WorkDir, out: &Path) -> Vec<Row> {
    let on_row = |j: &Judged| {
        if let Some(v) = &j.view {
            crate::view::row_view(out, &j.row, v);
        }
        print_row(&j.row);
    };
    let judged = match process {
        Some(p) => conformance::check(p, settings, cases, &on_row),
        None => conformance::check_self(&Build { work }, settings, cases, &on_row),
    };
    judged.into_iter().map(|j| j.row).collect()
}

/// Set when a row's line could not be written to stdout (rows are printed from the threads that
/// judge them, where a `println!` panic would end the whole check): the command then ends as
/// a failed stdout does (`[cli.exit]`), after its reports are written.
static STDOUT_FAILED: std::sync::Mutex<Option<std::io::Error>> = std::sync::Mutex::new(None);

/// One row as a line of the command's output.
fn print_row(row: &Row) {
    use std::io::Write as _;
    let line = format!("{:<7} {:<26} {:<8} {}", row.status.as_str(), row.scene, row.reading, row.reason);
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
        STDOUT_FAILED.lock().unwrap_or_else(|p| p.into_inner()).get_or_insert(e);
    }
}

/// `[cli.exit]` the failure of a stdout a row could not be written to, if any.
fn stdout_failure() -> Outcome {
    match STDOUT_FAILED.lock().unwrap_or_else(|p| p.into_inner()).take() {
        Some(e) => Err(files::stdout_failed(e.kind() == std::io::ErrorKind::BrokenPipe, e)),
        None => Ok(()),
    }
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

/// `[conformance.golden]` this build's own `chalk` binary, run for the self-check rows
/// (`conformance::check_self`), its scene files and outputs in the work directory.
struct Build<'w> {
    work: &'w WorkDir,
}

impl Build<'_> {
    /// The binary running now.
    fn exe() -> Result<PathBuf, Finding> {
        std::env::current_exe().map_err(|e| Finding::Error(format!("cannot find the chalk binary: {e}")))
    }

    /// `text` in a new file of the work directory.
    fn file(&self, text: &str) -> Result<PathBuf, Finding> {
        self.work.scene_file(text).map_err(Finding::Error)
    }
}

impl OwnBuild for Build<'_> {
    fn refusal(&self, scene_text: &str) -> Result<(), Finding> {
        let (exe, path) = (Build::exe()?, self.file(scene_text)?);
        own_refusal_problem(&exe, &path).map_or(Ok(()), |p| Err(Finding::Fail(p)))
    }

    fn hull_check(&self, points: &str) -> Result<(), Finding> {
        let (exe, path) = (Build::exe()?, self.file(points)?);
        own_hull_check(&exe, &path, &self.work.join(format!("stick-{}.obj", self.work.serial())))
    }

    fn run(&self, scene: &ValidScene) -> Result<OwnRun, Finding> {
        let (exe, path) = (Build::exe()?, self.file(&scene.to_toml())?);
        let serial = self.work.serial();
        let out = self.work.join(format!("run-{serial}"));
        let summary_json = own_run_summary(&exe, &path, &out).map_err(Finding::Fail)?;
        let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap_or_default();
        let outputs = RunOutputs { board_png: out.join("board.png").exists(), ply: read("chalk.ply"), obj: read("chalk.obj") };
        let foreign_dir_problems = foreign_dir_problem(&exe, &path, &self.work.join(format!("foreign-{serial}")));
        Ok(OwnRun { summary_json, outputs, foreign_dir_problems })
    }
}

/// `[cli.exit]` this build's `chalk trace` on an invalid scene must exit 2: what is wrong if not.
fn own_refusal_problem(exe: &Path, scene: &Path) -> Option<String> {
    let code = run_own(Command::new(exe).arg("trace").arg(scene)).ok().and_then(|o| o.status.code());
    (code != Some(2)).then(|| format!("chalk trace exited {code:?} on an invalid scene; expected 2"))
}

/// `[cli.hull]` this build's `chalk hull --check` on the points in `points`, writing `obj`: Ok if
/// it exits 0, a FAIL with the end of its stderr if not, an ERROR if it cannot be run.
fn own_hull_check(exe: &Path, points: &Path, obj: &Path) -> Result<(), Finding> {
    match run_own(Command::new(exe).args(["hull", "--check", "--vertices", "hull", "-o"]).arg(obj).arg(points)) {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => Err(Finding::Fail(format!("chalk hull --check: {}", tail(&String::from_utf8_lossy(&o.stderr))))),
        Err(e) => Err(Finding::Error(format!("chalk hull: {e}"))),
    }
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
    use super::CaseError;
    // what the tests that run scripts standing in for a build use
    #[cfg(unix)]
    use {
        super::{Finding, foreign_dir_problem, own_hull_check, own_refusal_problem, own_run_summary},
        crate::files::scratch::{fresh, script, script_given},
        std::path::Path,
    };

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
    /// POINTS`: exit 0 passes; another exit is a FAIL, quoting the last lines of its stderr; a
    /// build that cannot be started is an ERROR. Each script fails unless given those arguments.
    #[cfg(unix)]
    #[test]
    fn the_hull_check_reports_a_build_that_fails_it() {
        let _g = crate::process::global_state_for_test();
        let d = fresh("hull-check");
        let (points, obj) = (d.join("points.xyz"), d.join("stick.obj"));
        let args = format!("hull --check --vertices hull -o {} {}", obj.display(), points.display());
        let check = |name: &str, body: &str| own_hull_check(&script_given(&d, name, &args, body), &points, &obj);
        assert_eq!(check("valid", "exit 0"), Ok(()));
        assert_eq!(
            check("invalid", "echo one >&2; echo two >&2; echo three >&2; echo 'not convex' >&2; exit 1"),
            Err(Finding::Fail("chalk hull --check: two / three / not convex".to_string()))
        );
        let e = own_hull_check(&d.join("missing"), &points, &obj);
        assert!(matches!(&e, Err(Finding::Error(r)) if r.starts_with("chalk hull: ")), "{e:?}");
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
