#![allow(clippy::result_large_err)] // a Row is the error report itself: an early row ends a check with `?`
//! This crate checked against its own goldens (`[conformance.golden]`, `[conformance.scenes]`):
//! `chalk conformance` without `--impl`. The trace rows run in-process ([`InProcess`]); a hash
//! row's hash, a reject row's errors and the hull are held to their goldens; and the checks
//! that need this build's `chalk` binary (its refusal of an invalid scene, `chalk hull --check`,
//! `chalk run`'s files) are asked of an [`OwnBuild`], which the command line provides. The
//! verdicts on what the binary did are made here.

use crate::geom::parse_mesh;
use crate::geom::validate_mesh;
use crate::model::{Reading, ValidScene};
use crate::sim::Simulation;

use super::bodies::{hash_body, hull_text, reject_text, run_text, scene_for, trace_run};
use super::cases::{Case, Expect};
use super::check::{Judged, Settings, equal_row, flat, golden_or_error, judge_all, or_error, trace_row};
use super::implementation::InProcess;
use super::rows::{Row, Status};

/// What a check of this build's binary found wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Finding {
    /// The build did the wrong thing (a FAIL row, charging the scene's clauses).
    Fail(String),
    /// The check could not be made (an ERROR row): the binary cannot be found, a file cannot be
    /// written, a command cannot be started.
    Error(String),
}

/// `[plan.outputs]` `[output.formats]` the files of a `chalk run` that the self-check reads.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunOutputs {
    /// Whether `board.png` was written.
    pub board_png: bool,
    /// `chalk.ply`'s text (empty if missing).
    pub ply: String,
    /// `chalk.obj`'s text (empty if missing).
    pub obj: String,
}

/// `[conformance.scenes]` what this build's `chalk run SCENE --out OUT` did (`expect: run`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OwnRun {
    /// The text of its `summary.json`.
    pub summary_json: String,
    /// Its other files.
    pub outputs: RunOutputs,
    /// `[cli.outputs.safety]` what went wrong when it was run again into a non-empty directory it
    /// did not write (it must exit 2 and leave it as it was), one problem a line; none: right.
    pub foreign_dir_problems: Vec<String>,
}

/// `[conformance.golden]` the checks of this crate that only its own binary answers: the
/// command line implements it by running the `chalk` it is.
pub trait OwnBuild: Sync {
    /// `[cli.exit]` `chalk trace` on the invalid scene `scene_text` must exit 2: Ok, or what
    /// went wrong.
    fn refusal(&self, scene_text: &str) -> Result<(), Finding>;

    /// `[cli.hull]` `chalk hull --check` on `points` (`x y z` lines) must exit 0: Ok, or what
    /// went wrong (a FAIL quoting the end of its stderr).
    fn hull_check(&self, points: &str) -> Result<(), Finding>;

    /// `[conformance.scenes]` `chalk run` of `scene`'s canonical TOML into a directory of its
    /// own: its summary, its files and its refusal of a directory it did not write; or why
    /// there is no summary to read (a FAIL: it exited other than 0, or wrote none).
    fn run(&self, scene: &ValidScene) -> Result<OwnRun, Finding>;
}

impl Finding {
    /// The row of this finding.
    fn row(self, case: &Case, reading: Reading) -> Row {
        match self {
            Finding::Fail(r) => Row::plain(case, reading, Status::Fail, r),
            Finding::Error(r) => Row::plain(case, reading, Status::Error, r),
        }
    }
}

/// `[conformance.golden]` `[conformance.report]` this crate checked on `cases` against its
/// goldens, `settings.jobs` rows at a time: trace and warn cases through [`InProcess`] (as
/// [`check`](super::check::check) does), a hash case's hash and totals, a reject case's errors
/// (and `build`'s refusal), the hull (and `chalk hull --check`), `chalk run`'s summary and
/// files. Each row goes to `on_row` as it is judged; all are returned in order.
pub fn check_self(build: &dyn OwnBuild, settings: &Settings, cases: &[&Case], on_row: &(dyn Fn(&Judged) + Sync)) -> Vec<Judged> {
    judge_all(settings.jobs, cases, on_row, |case, reading| match case.expect {
        Expect::Trace | Expect::Warn => flat(trace_row(&InProcess, settings, case, reading)),
        Expect::Hash => Judged::plain(flat_row(hash_row(case, reading))),
        Expect::Reject => Judged::plain(flat_row(reject_row(build, case, reading))),
        Expect::Hull => Judged::plain(flat_row(hull_row(build, case, reading))),
        Expect::Run => Judged::plain(flat_row(run_row(build, case, reading))),
    })
}

fn flat_row(r: Result<Row, Row>) -> Row {
    r.unwrap_or_else(|row| row)
}

/// `expect: hash`: this build's trace hash and totals against the golden.
fn hash_row(case: &Case, reading: Reading) -> Result<Row, Row> {
    let golden = golden_or_error(case, reading)?;
    let scene = or_error(case, reading, scene_for(case, reading))?;
    let (t, summary) = or_error(case, reading, trace_run(&scene))?;
    Ok(equal_row(case, reading, golden, &hash_body(&t, &summary), "trace hash and totals"))
}

/// `expect: reject`: the scene's errors against the golden, once the scene is refused both by
/// the library and (`[cli.exit]`, exit 2) by the command line.
fn reject_row(build: &dyn OwnBuild, case: &Case, reading: Reading) -> Result<Row, Row> {
    let golden = golden_or_error(case, reading)?;
    let got = reject_text(case);
    if got.trim_end() == "accepted" {
        return Ok(Row::plain(case, reading, Status::Fail, "the invalid scene was accepted"));
    }
    build.refusal(&case.text).map_err(|f| f.row(case, reading))?;
    Ok(equal_row(case, reading, golden, &got, "errors"))
}

/// `expect: hull`: the worn stick's hull against its golden, and then (`[cli.hull]`) the same
/// stick's points through `chalk hull --check`.
fn hull_row(build: &dyn OwnBuild, case: &Case, reading: Reading) -> Result<Row, Row> {
    let golden = golden_or_error(case, reading)?;
    let scene = or_error(case, reading, scene_for(case, reading))?;
    let got = or_error(case, reading, hull_text(&scene))?;
    let row = equal_row(case, reading, golden, &got, "hulls");
    if row.status != Status::Pass {
        return Ok(row);
    }
    let mut sim = or_error(case, reading, Simulation::new(&scene))?;
    sim.run_to_end();
    let pts: String = sim.stick().world_positions().iter().map(|p| format!("{:?} {:?} {:?}\n", p.x, p.y, p.z)).collect();
    build.hull_check(&pts).map_err(|f| f.row(case, reading))?;
    Ok(Row::plain(case, reading, Status::Pass, "hulls as golden; chalk hull --check valid"))
}

/// `expect: run`: `chalk run`'s summary against its golden (without its wall-clock time), then
/// its files ([`output_problems`]) and its refusal of a directory it did not write.
fn run_row(build: &dyn OwnBuild, case: &Case, reading: Reading) -> Result<Row, Row> {
    let golden = golden_or_error(case, reading)?;
    let scene = or_error(case, reading, scene_for(case, reading))?;
    let run = build.run(&scene).map_err(|f| f.row(case, reading))?;
    let got = run_text(&run.summary_json).map_err(|e| Row::plain(case, reading, Status::Fail, e.to_string()))?;
    let row = equal_row(case, reading, golden, &got, "summary.json");
    if row.status != Status::Pass {
        return Ok(row);
    }
    let mut problems = output_problems(&scene, &run.outputs);
    // [cli.outputs.safety] a directory chalk did not write is refused, and left as it was
    problems.extend(run.foreign_dir_problems);
    Ok(if problems.is_empty() {
        Row::plain(case, reading, Status::Pass, "summary.json as golden; formats, switched-off output and directory safety hold")
    } else {
        Row::plain(case, reading, Status::Fail, problems.join("; "))
    })
}

/// `[plan.outputs]` an output switched off is not written; `[output.formats]` the rest are:
/// `chalk.obj` is the valid hull of the points of `chalk.ply`. What is wrong, in that order.
pub fn output_problems(scene: &ValidScene, outputs: &RunOutputs) -> Vec<String> {
    let mut problems = Vec::new();
    if outputs.board_png != scene.output.board_png {
        problems.push("board.png written although switched off (or missing although on)".to_string());
    }
    if !outputs.ply.starts_with("ply\n") {
        problems.push("chalk.ply is not a PLY file".into());
    }
    let body = outputs.ply.split_once("\nend_header\n").map_or("", |(_, body)| body);
    let pts: Vec<crate::num::vec::Vec3> = body
        .lines()
        .filter_map(|l| {
            let v: Vec<f64> = l.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            (v.len() >= 3).then(|| crate::num::vec::Vec3::new(v[0], v[1], v[2]))
        })
        .collect();
    match parse_mesh(&outputs.obj) {
        Ok(m) => {
            let v = validate_mesh(&pts, &m.vertices, &m.faces);
            if !v.is_empty() {
                problems.push(format!("chalk.obj is not the valid hull of chalk.ply: {}", v[0].property()));
            }
        }
        Err(e) => problems.push(format!("chalk.obj does not parse: {e}")),
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::super::cases::{cases, golden};
    use super::*;
    use crate::model::Scene;
    use crate::verify::compare::{Mode, Policy};
    use core::time::Duration;

    /// A tetrahedron's points as `chalk.ply` holds them.
    const PLY: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";

    /// The tetrahedron's hull as `chalk.obj`, its last face's corners `last`.
    fn obj(last: &str) -> String {
        format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf {last}\n")
    }

    /// `[plan.outputs]` `[output.formats]` the check of `chalk run`'s files: none at all lacks
    /// `board.png` (the scene has it on), a PLY and an OBJ; a tetrahedron's points and its
    /// outward hull pass; the hull with a face's corners swapped (inward) is not the valid
    /// hull; and `board.png` is found when the scene has it off.
    #[test]
    fn the_output_check_finds_missing_and_wrong_files() {
        let on = Scene::from_toml_str("[output]\nboard_png = true\n").unwrap();
        let off = Scene::from_toml_str("[output]\nboard_png = false\n").unwrap();
        assert_eq!(
            output_problems(&on, &RunOutputs::default()),
            [
                "board.png written although switched off (or missing although on)",
                "chalk.ply is not a PLY file",
                "chalk.obj does not parse: empty mesh file",
            ]
        );
        let good = RunOutputs { board_png: true, ply: PLY.to_string(), obj: obj("2 3 4") };
        assert_eq!(output_problems(&on, &good), Vec::<String>::new());
        let inward = RunOutputs { obj: obj("3 2 4"), ..good.clone() };
        let p = output_problems(&on, &inward);
        assert!(p.len() == 1 && p[0].starts_with("chalk.obj is not the valid hull of chalk.ply: "), "{p:?}");
        assert_eq!(output_problems(&off, &good), ["board.png written although switched off (or missing although on)"]);
    }

    /// A build whose checks answer as told.
    struct Told {
        refusal: Result<(), Finding>,
        hull: Result<(), Finding>,
        run: Result<OwnRun, Finding>,
    }

    impl OwnBuild for Told {
        fn refusal(&self, _: &str) -> Result<(), Finding> {
            self.refusal.clone()
        }
        fn hull_check(&self, _: &str) -> Result<(), Finding> {
            self.hull.clone()
        }
        fn run(&self, _: &ValidScene) -> Result<OwnRun, Finding> {
            self.run.clone()
        }
    }

    /// `chalk run` of the run-outputs scene as it should go: its golden summary, right files.
    fn right_run() -> OwnRun {
        let case = cases().unwrap().into_iter().find(|c| c.name == "run-outputs").unwrap();
        let scene = scene_for(&case, case.readings[0]).unwrap();
        let outputs = RunOutputs { board_png: scene.output.board_png, ply: PLY.to_string(), obj: obj("2 3 4") };
        OwnRun { summary_json: golden("run-outputs").unwrap().to_string(), outputs, foreign_dir_problems: Vec::new() }
    }

    /// The self-check's rows of the named cases, with `build`, one a line: status and reason.
    fn own_rows(build: &Told, names: &[&str]) -> Vec<(Status, String)> {
        let all = cases().unwrap();
        let chosen: Vec<&Case> = names.iter().map(|n| all.iter().find(|c| c.name == *n).unwrap()).collect();
        let s = Settings { mode: Mode::Trajectory, policy: Policy::default(), timeout: Duration::from_secs(1), jobs: 2 };
        check_self(build, &s, &chosen, &|_| {}).into_iter().map(|j| (j.row.status, j.row.reason)).collect()
    }

    /// `[conformance.golden]` `[cli.exit]` `[conformance.scenes]` the self-check holds a reject
    /// case's errors to the golden once the binary refuses it too (a refusal that went wrong is
    /// its FAIL or ERROR), and `chalk run`'s summary to its golden, then its files and its
    /// refusal of a foreign directory (every problem, in order); a run that gave no summary is
    /// what the build says; a trace case runs in-process.
    #[test]
    fn the_self_check_judges_what_its_build_did() {
        let run = || Ok(right_run());
        let told = |refusal, run| Told { refusal, hull: Ok(()), run };
        let (pass, fail, error) = (Status::Pass, Status::Fail, Status::Error);
        let got = own_rows(&told(Ok(()), run()), &["reject-range", "run-outputs", "resting"]);
        assert_eq!(
            &got[..2],
            [
                (pass, "errors as golden".to_string()),
                (pass, "summary.json as golden; formats, switched-off output and directory safety hold".to_string())
            ]
        );
        assert!(got[2..].iter().all(|(s, r)| *s == pass && r.ends_with(" records within tolerance")), "{got:?}");
        let refused = |f: Finding| own_rows(&told(Err(f), run()), &["reject-range"]);
        assert_eq!(refused(Finding::Fail("exited 0".into())), [(fail, "exited 0".to_string())]);
        assert_eq!(refused(Finding::Error("no binary".into())), [(error, "no binary".to_string())]);
        let mut wrong = right_run();
        wrong.outputs.ply = String::new();
        wrong.foreign_dir_problems = vec!["chalk run touched a foreign directory".into()];
        let got = own_rows(&told(Ok(()), Ok(wrong)), &["run-outputs"]);
        assert_eq!(got[0].0, fail);
        assert!(got[0].1.starts_with("chalk.ply is not a PLY file; chalk.obj is not the valid hull of chalk.ply: "), "{got:?}");
        assert!(got[0].1.ends_with("; chalk run touched a foreign directory"), "{got:?}");
        let mut other = right_run();
        other.summary_json = other.summary_json.replacen("\"broken\": 12", "\"broken\": 13", 1);
        let got = own_rows(&told(Ok(()), Ok(other)), &["run-outputs"]);
        assert_eq!(
            got,
            [(fail, "summary.json differs from golden: expected \"  \\\"broken\\\": 12,\", got \"  \\\"broken\\\": 13,\"".to_string())]
        );
        let got = own_rows(&told(Ok(()), Err(Finding::Fail("chalk run exit 1, not exit 0: bad".into()))), &["run-outputs"]);
        assert_eq!(got, [(fail, "chalk run exit 1, not exit 0: bad".to_string())]);
    }

    /// `[conformance.golden]` `[cli.hull]` the hull rows hold the worn stick's hull to its golden
    /// and then ask the build's `chalk hull --check`: what that finds is the row.
    #[test]
    fn the_hull_rows_end_with_the_builds_check() {
        let build = Told { refusal: Ok(()), hull: Err(Finding::Fail("chalk hull --check: not convex".into())), run: Ok(right_run()) };
        let got = own_rows(&build, &["hull"]);
        assert!(!got.is_empty() && got.iter().all(|g| *g == (Status::Fail, "chalk hull --check: not convex".to_string())), "{got:?}");
    }
}
