//! Differential fuzzing of an implementation against this crate (`[conformance.random]`): N
//! generated scenes ([`crate::verify::random`]) are run by both and compared in trajectory mode,
//! a row each; the first that fails or errors is shrunk (fewer steps, fewer particles, keys back
//! to defaults, then resumed from our state just before the failing step) while it still fails
//! the same way. Values in, values out: the command line prints the rows and writes the shrunk
//! scene's [files](Shrunk::files).

use crate::model::{Reading, ValidScene};
use crate::sim::Simulation;
use crate::verify::compare::Mode;
use crate::verify::conformance::{Case, Expect, Implementation, Row, Settings, Status, failure_row, judge_trace};
use crate::verify::par::par_map;
use crate::verify::random::{Generated, generate, shrink_candidates, start_before, trace_of};

/// `[conformance.random]` the most candidate scenes tried while shrinking.
pub const MAX_SHRINK_TRIES: usize = 400;

/// The clause a generated scene's row names.
const RANDOM_CLAUSE: &str = "conformance.random";

/// A generated scene as a case of its own: a trace case of one reading, exercising
/// `[conformance.random]`.
fn case_of(g: &Generated, reading: Reading) -> Case {
    Case {
        name: g.name.clone(),
        about: g.about.clone(),
        clauses: vec![RANDOM_CLAUSE.to_string()],
        readings: vec![reading],
        expect: Expect::Trace,
        text: g.scene.to_toml(),
    }
}

/// How one generated scene went.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Its row.
    pub row: Row,
    /// Our trace (empty if this build cannot run the scene).
    pub ours: String,
    /// The implementation's output, or why there is none (its row's reason).
    pub theirs: String,
}

/// `[conformance.random]` run one scene through both and judge it, its regimes after the
/// reason.
fn judge(imp: &dyn Implementation, settings: &Settings, g: &Generated) -> Outcome {
    let reading = g.scene.run.reading;
    let case = case_of(g, reading);
    let Some(ours) = trace_of(&g.scene) else {
        let row = Row::plain(&case, reading, Status::Error, "this build cannot run the generated scene");
        return Outcome { row, ours: String::new(), theirs: String::new() };
    };
    let theirs = match imp.trace(&g.scene, settings.timeout) {
        Ok(t) => t,
        Err(f) => {
            let row = failure_row(&case, reading, &f);
            return Outcome { theirs: row.reason.clone(), row, ours };
        }
    };
    let mut row = judge_trace(&case, reading, &ours, &theirs, &settings.policy, Mode::Trajectory);
    row.reason = format!("{} [{}]", row.reason, g.about);
    Outcome { row, ours, theirs }
}

/// What `chalk conformance --random N --seed S` found.
#[derive(Debug, Clone)]
pub struct RandomRun {
    /// A row per generated scene, in order.
    pub rows: Vec<Row>,
    /// The first failing scene, shrunk; None if every row passed.
    pub shrunk: Option<Shrunk>,
}

/// `[conformance.random]` the first failing scene and what it was shrunk to.
#[derive(Debug, Clone)]
pub struct Shrunk {
    /// The scene first found to fail.
    pub original: Generated,
    /// The smallest scene found that fails the same way.
    pub scene: Generated,
    /// How that scene went.
    pub outcome: Outcome,
    /// Candidates judged, the resumed start included.
    pub tries: usize,
}

/// `[conformance.random]` check `imp` on the `n` scenes of the stream `seed`, in trajectory mode
/// (whatever `settings.mode` says), `settings.jobs` at a time, each row handed to `on_row` as it
/// is judged; then shrink the first that fails or errors (its candidates too judged
/// `settings.jobs` at a time).
pub fn check_random(imp: &dyn Implementation, settings: &Settings, n: u64, seed: u64, on_row: &(dyn Fn(&Row) + Sync)) -> RandomRun {
    let mut rows = Vec::new();
    let mut first: Option<(Generated, Outcome)> = None;
    let chunk = (settings.jobs.max(1) * RANDOM_CHUNK_PER_JOB) as u64;
    let mut from = 0;
    while from < n {
        let indices: Vec<u64> = (from..n.min(from.saturating_add(chunk))).collect();
        from = from.saturating_add(chunk);
        let outcomes = par_map(settings.jobs, &indices, |&i| {
            let g = generate(seed, i);
            let o = judge(imp, settings, &g);
            on_row(&o.row);
            (g, o)
        });
        for (g, o) in outcomes {
            rows.push(o.row.clone());
            if first.is_none() && matches!(o.row.status, Status::Fail | Status::Error) {
                first = Some((g, o));
            }
        }
    }
    let shrunk = first.as_ref().map(|(g, o)| shrink(imp, settings, g, o));
    RandomRun { rows, shrunk }
}

/// `[conformance.random]` the most scenes one check runs: 100,000 (about 20 minutes against
/// `chalk trace` on this 2-core machine, at 2.3 s for 200); their rows are kept for the report
/// (a few hundred bytes each), the scenes and traces only of the first failure. The command
/// line refuses a larger `--random N`.
pub const MAX_SCENES: u64 = 100_000;

/// `[conformance.random]` scenes generated and judged at a time, per job: the check holds this
/// many scenes' traces at once, never `N`.
const RANDOM_CHUNK_PER_JOB: usize = 16;

/// The kind of failure a shrunk scene must keep: a divergence, or an implementation error.
fn same_kind(a: Status, b: Status) -> bool {
    a == b && matches!(a, Status::Fail | Status::Error)
}

/// Where the shrunk scene resumes for its last try: from our own state after the step before
/// the failing step `first`, when that is later than the scene's own start `from` (a scene
/// failing at the first step it runs has nothing to leave out).
fn resume_at(first: u64, from: u64) -> Option<u64> {
    (first > from + 1).then(|| first - 1)
}

/// The step a failure is at: the first divergent step, or for an error the scene's last.
fn failing_step(g: &Generated, row: &Row) -> u64 {
    row.first_divergence.as_ref().map_or(g.scene.steps(), |d| d.step.max(1))
}

fn generated(name: &str, about: &str, scene: ValidScene) -> Generated {
    Generated { name: name.to_string(), scene, about: about.to_string() }
}

/// `[conformance.random]` the greedy shrink: the candidates of the best so far are judged `jobs`
/// at a time, in order; the first that `first_kept` finds to fail the same way becomes the best,
/// and its own candidates are next. It ends when a whole list keeps none, or once `max`
/// candidates have been judged in all (the last batch cut to fit). The best and that number.
fn shrink_greedy<B, C>(
    mut best: B,
    jobs: usize,
    max: usize,
    candidates: impl Fn(&B) -> Vec<C>,
    mut first_kept: impl FnMut(&[C]) -> Option<B>,
) -> (B, usize) {
    let mut tries = 0;
    'shrink: loop {
        let cands = candidates(&best);
        let mut rest = &cands[..];
        while !rest.is_empty() && tries < max {
            let (chunk, next) = rest.split_at(jobs.max(1).min(rest.len()).min(max - tries));
            tries += chunk.len();
            if let Some(b) = first_kept(chunk) {
                best = b;
                continue 'shrink;
            }
            rest = next;
        }
        return (best, tries);
    }
}

/// `[conformance.random]` shrink the failing scene `g` (which went as `o`): greedily through
/// its candidates, at most [`MAX_SHRINK_TRIES`], then resumed from our own state just before
/// its failing step if that still fails the same way.
fn shrink(imp: &dyn Implementation, settings: &Settings, g: &Generated, o: &Outcome) -> Shrunk {
    let kind = o.row.status;
    let candidates = |(b, out): &(Generated, Outcome)| shrink_candidates(&b.scene, failing_step(b, &out.row));
    let first_kept = |chunk: &[ValidScene]| {
        let judged = par_map(settings.jobs, chunk, |s| {
            let c = generated(&g.name, &g.about, s.clone());
            let out = judge(imp, settings, &c);
            (c, out)
        });
        judged.into_iter().find(|(_, out)| same_kind(out.row.status, kind))
    };
    let ((mut best, mut best_out), mut tries) =
        shrink_greedy((g.clone(), o.clone()), settings.jobs, MAX_SHRINK_TRIES, candidates, first_kept);
    // resume from our own state just before the failing step
    let from = best.scene.start.as_ref().map_or(0, |st| st.step);
    if let Some(at) = resume_at(failing_step(&best, &best_out.row), from)
        && let Some(s) = start_before(&best.scene, at, Some(1))
    {
        tries += 1;
        let c = generated(&g.name, &g.about, s);
        let out = judge(imp, settings, &c);
        if same_kind(out.row.status, kind) {
            (best, best_out) = (c, out);
        }
    }
    Shrunk { original: g.clone(), scene: best, outcome: best_out, tries }
}

/// The steps a scene runs (`sim` its simulation): from its `[start]` (step 0 without one) to
/// where it stops (the run's end, or `start.steps` later).
fn steps_run(s: &ValidScene, sim: &Simulation) -> u64 {
    sim.stop_step() - s.start.as_ref().map_or(0, |st| st.step)
}

impl Shrunk {
    /// `[conformance.random]` the files of `DIR/shrunk/`, each name with its text, in the order
    /// they are written: `scene.toml` (the shrunk scene, headed by a comment naming the original
    /// and the failure), `original.toml`, `reference.jsonl` (our trace of the shrunk scene) and
    /// `implementation.txt` (the implementation's output or error).
    pub fn files(&self) -> [(&'static str, String); 4] {
        let (g, o) = (&self.original, &self.outcome);
        let head = format!("# shrunk by chalk conformance --random from {} ({}): {}\n", g.name, g.about, o.row.failure_line());
        [
            ("scene.toml", head + &self.scene.scene.to_toml()),
            ("original.toml", g.scene.to_toml()),
            ("reference.jsonl", o.ours.clone()),
            ("implementation.txt", o.theirs.clone()),
        ]
    }

    /// `[conformance.report]` the report's note on the shrunk scene, written to `dir`: the failure,
    /// the tries, the steps and particles left, and where each file is.
    pub fn note(&self, dir: &str) -> String {
        let s = &self.scene.scene;
        let (runs, particles) = Simulation::new(s).map_or((0, 0), |sim| (steps_run(s, &sim), sim.summary().particles));
        format!(
            "{}: {}; shrunk in {} tries to a scene of {runs} step{} and {particles} particles: {dir}/scene.toml (our trace reference.jsonl, the implementation's output implementation.txt, the scene first found original.toml)",
            self.original.name,
            self.outcome.row.failure_line(),
            self.tries,
            if runs == 1 { "" } else { "s" },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scene;
    use crate::verify::compare::Policy;
    use crate::verify::conformance::{InProcess, RunFailure};
    use core::time::Duration;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Trajectory mode, `jobs` at a time, a second a run.
    fn settings(jobs: usize) -> Settings {
        Settings { mode: Mode::Trajectory, policy: Policy::default(), timeout: Duration::from_secs(1), jobs }
    }

    /// `[conformance.random]` the greedy shrink follows a kept candidate at once and stops after
    /// `max` candidates in all, however they are batched: kept every time, one candidate a list,
    /// 4 tries take 10 to 6; none kept, a list of 5 is judged in batches of 2, 2 and 1; with
    /// `max` 4, batches of 3 and a cut one of 1; `max` 0 judges none.
    #[test]
    fn the_shrink_follows_a_kept_candidate_and_stops_at_its_limit() {
        let down = |b: &u32| vec![b - 1];
        assert_eq!(shrink_greedy(10u32, 1, 4, down, |c: &[u32]| Some(c[0])), (6, 4));
        assert_eq!(shrink_greedy(10u32, 3, 4, down, |c: &[u32]| Some(c[0])), (6, 4));
        let five = |_: &u32| vec![1u32, 2, 3, 4, 5];
        // none kept: the result and the batches judged
        let batches = |jobs: usize, max: usize| {
            let mut seen = Vec::new();
            let got = shrink_greedy(0u32, jobs, max, five, |c: &[u32]| {
                seen.push(c.to_vec());
                None
            });
            (got, seen)
        };
        assert_eq!(batches(2, 400), ((0, 5), vec![vec![1, 2], vec![3, 4], vec![5]]));
        assert_eq!(batches(3, 4), ((0, 4), vec![vec![1, 2, 3], vec![4]]));
        assert_eq!(shrink_greedy(7u32, 2, 0, five, |_: &[u32]| Some(1)), (7, 0));
        // a kept candidate in a later batch: 0 -> 4 (the second batch's), whose list keeps none
        let kept = |c: &[u32]| c.iter().copied().find(|&v| v == 4);
        let once = |b: &u32| if *b == 0 { vec![1u32, 2, 3, 4, 5] } else { vec![9] };
        assert_eq!(shrink_greedy(0u32, 2, 400, once, kept), (4, 5));
    }

    /// `[conformance.random]` the shrunk scene's last try resumes just before its failing step,
    /// and only when that leaves steps out: not for a failure at the first step it runs.
    #[test]
    fn the_last_try_resumes_only_when_it_leaves_steps_out() {
        assert_eq!(resume_at(1, 0), None);
        assert_eq!(resume_at(2, 0), Some(1));
        assert_eq!(resume_at(9, 0), Some(8));
        assert_eq!(resume_at(4, 3), None);
        assert_eq!(resume_at(5, 3), Some(4));
        assert_eq!(resume_at(3, 3), None);
    }

    /// `[conformance.random]` the step the shrinking cuts at and resumes before: a divergence's
    /// step (one at step 0, the initial state, counts as the first step, since a scene cut to
    /// end at step 0 would run nothing), or for an error (no divergence) the scene's last step.
    #[test]
    fn a_failure_is_at_its_first_divergent_step() {
        let s = Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.001\n").unwrap();
        let g = generated("random-1-0", "a test", s);
        let row = |step: Option<u64>| Row {
            scene: g.name.clone(),
            reading: "physical".into(),
            expect: Expect::Trace,
            clauses: Vec::new(),
            status: if step.is_some() { Status::Fail } else { Status::Error },
            reason: String::new(),
            first_divergence: step.map(|step| crate::verify::compare::Divergence {
                step,
                field: "collisions".into(),
                entity: String::new(),
                reference: "1".into(),
                other: "2".into(),
                abs_err: None,
                ulps: None,
                tolerance: None,
            }),
            max_error: None,
            tolerance: None,
            charged: Vec::new(),
        };
        assert_eq!(failing_step(&g, &row(Some(7))), 7);
        assert_eq!(failing_step(&g, &row(Some(0))), 1);
        assert_eq!(failing_step(&g, &row(None)), 10);
    }

    /// `[conformance.random]` `[scene.start]` the shrunk scene's note counts the steps it runs:
    /// all of them without a `[start]`, `start.steps` with one, and the rest of the run from
    /// `start.step` when `start.steps` is not given.
    #[test]
    fn the_shrunk_note_counts_the_steps_run() {
        let s = Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.001\n").unwrap();
        let all = s.steps();
        assert!(all > 5, "{all}");
        let run = |s: &ValidScene| steps_run(s, &Simulation::new(s).unwrap());
        assert_eq!(run(&s), all);
        let one = start_before(&s, 3, Some(1)).unwrap();
        assert_eq!(run(&one), 1);
        let rest = start_before(&s, 3, None).unwrap();
        assert_eq!(run(&rest), all - 3);
    }

    /// `[conformance.random]` a shrink candidate is kept only when it fails the same way: a
    /// divergence stays a divergence, an error an error; a pass, a timeout or a skip is no
    /// failure to keep, and a divergence that became an error (or back) is another finding.
    #[test]
    fn a_shrunk_scene_keeps_its_kind_of_failure() {
        use Status::*;
        let all = [Pass, Fail, Error, Timeout, Skip];
        for a in all {
            for b in all {
                let keep = matches!((a, b), (Fail, Fail) | (Error, Error));
                assert_eq!(same_kind(a, b), keep, "{a:?} then {b:?}");
            }
        }
    }

    /// This crate with one collision too many on every step from step 2 on that has some; its
    /// runs counted.
    struct ExtraCollision(AtomicUsize);

    impl Implementation for ExtraCollision {
        fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
            self.0.fetch_add(1, Ordering::Relaxed);
            let out = InProcess.run(scene_text, limit)?;
            Ok(out.lines().map(|l| more_collisions(l) + "\n").collect())
        }
    }

    fn more_collisions(line: &str) -> String {
        if line.starts_with("{\"step\":0,") || line.starts_with("{\"step\":1,") {
            return line.to_string();
        }
        let Some((a, b)) = line.split_once("\"collisions\":") else { return line.to_string() };
        let digits: String = b.chars().take_while(char::is_ascii_digit).collect();
        match digits.parse::<u64>() {
            Ok(n) if n > 0 => format!("{a}\"collisions\":{}{}", n + 1, &b[digits.len()..]),
            _ => line.to_string(),
        }
    }

    /// `[conformance.random]` generated scenes pass against this crate in-process, and nothing is
    /// shrunk; each row is handed over as it is judged, named `random-SEED-INDEX`.
    #[test]
    fn random_scenes_pass_against_this_crate() {
        let handed = AtomicUsize::new(0);
        let run = check_random(&InProcess, &settings(2), 6, 7, &|_| {
            handed.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(handed.into_inner(), 6);
        assert!(run.rows.iter().enumerate().all(|(i, r)| r.scene == format!("random-7-{i}") && r.status == Status::Pass), "{:?}", run.rows);
        assert!(run.shrunk.is_none());
    }

    /// `[conformance.random]` a bug in one quantity (collisions from step 2 on) is found, charged
    /// to its clause, and the first scene it fails is shrunk to a valid scene of one or two
    /// steps that resumes from our state (`[start]`) and still fails the same way; each try is
    /// one run of the implementation after one for each scene, and the files and the note say
    /// what was found.
    #[test]
    fn random_scenes_find_and_shrink_a_divergence() {
        let imp = ExtraCollision(AtomicUsize::new(0));
        let run = check_random(&imp, &settings(2), 12, 7, &|_| {});
        let failed: Vec<&Row> = run.rows.iter().filter(|r| r.status == Status::Fail).collect();
        assert!(!failed.is_empty() && failed.iter().all(|r| r.charged.contains(&"contact.touching".to_string())), "{failed:?}");
        assert!(run.rows.iter().all(|r| !r.charged.contains(&"step.recede".to_string())));
        let s = run.shrunk.expect("a shrunk scene");
        assert_eq!(s.original.name, failed[0].scene);
        assert_eq!(s.outcome.row.status, Status::Fail);
        assert!(s.scene.scene.start.is_some(), "the shrunk scene resumes");
        assert!(s.tries > 1, "the loop tried candidates, not only the resumed start");
        assert_eq!(imp.0.into_inner(), 12 + s.tries);
        let records = s.outcome.ours.lines().count() - 1;
        assert!((1..=2).contains(&records), "{records} steps left");
        let files = s.files();
        assert_eq!(
            files.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
            ["scene.toml", "original.toml", "reference.jsonl", "implementation.txt"]
        );
        assert!(files[0].1.starts_with(&format!("# shrunk by chalk conformance --random from {} (", s.original.name)));
        assert_eq!(Scene::from_toml_str(&files[0].1).as_ref(), Ok(&s.scene.scene), "the shrunk scene file reads back");
        assert_eq!((&files[2].1, &files[3].1), (&s.outcome.ours, &s.outcome.theirs));
        let note = s.note("R/shrunk");
        assert!(note.contains(&format!("shrunk in {} tries to a scene of {records} step", s.tries)), "{note}");
        assert!(note.contains(" particles: R/shrunk/scene.toml (our trace reference.jsonl, "), "{note}");
    }

    /// `[conformance.random]` an implementation that fails to run is an ERROR row per scene,
    /// its output the failure, and the first is shrunk while it stays an ERROR (never a
    /// divergence).
    #[test]
    fn an_erroring_implementation_is_shrunk_as_an_error() {
        struct Broken;
        impl Implementation for Broken {
            fn run(&self, _: &str, _: Duration) -> Result<String, RunFailure> {
                Err(RunFailure::Exit { code: Some(3), stderr: "out of memory\n".into() })
            }
        }
        let run = check_random(&Broken, &settings(2), 2, 7, &|_| {});
        assert!(run.rows.iter().all(|r| r.status == Status::Error && r.reason == "exit 3: out of memory"), "{:?}", run.rows);
        let s = run.shrunk.expect("a shrunk scene");
        assert_eq!((s.outcome.row.status, s.outcome.theirs.as_str()), (Status::Error, "exit 3: out of memory"));
    }
}
