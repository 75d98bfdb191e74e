#![allow(clippy::result_large_err)] // a Row is the error report itself
//! `chalk conformance --random N` (`[conformance.random]`): differential fuzzing of an
//! implementation against this crate. N generated scenes (`chalk::verify::random`) are run by
//! both and compared in trajectory mode, a row each; the first that diverges is shrunk (fewer
//! steps, fewer particles, keys back to defaults, then resumed from our state just before the
//! divergent step) while it still diverges the same way, and written out with both traces.

use std::path::Path;

use chalk::model::scene::{Reading, ValidScene};
use chalk::verify::compare::Mode;
use chalk::verify::conformance::{self, Case, Expect, Row, Status};
use chalk::verify::random::{Generated, generate, shrink_candidates, start_before, trace_of};

use crate::conformance::{Ctx, print_row};
use crate::files::{self, Failure};
use crate::process::par_map;

/// Most candidate scenes tried while shrinking.
const MAX_SHRINK_TRIES: usize = 400;
/// Where the shrunk scene and its traces go, under `--out`.
const SHRUNK_DIR: &str = "shrunk";
/// The marker that says `SHRUNK_DIR` is ours to overwrite.
const SHRUNK_MARKER: &str = ".chalk-shrunk";
/// The files written there.
const SHRUNK_FILES: [&str; 4] = ["scene.toml", "original.toml", "reference.jsonl", "implementation.txt"];

/// The clause a generated scene's row names.
const RANDOM_CLAUSE: &str = "conformance.random";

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

/// How a scene went: the row, our trace and the implementation's output (or why there is none).
struct Outcome {
    row: Row,
    ours: String,
    theirs: String,
}

/// Run one scene through both and judge it.
fn judge(ctx: &Ctx, g: &Generated) -> Outcome {
    let reading = g.scene.run.reading;
    let case = case_of(g, reading);
    let Some(ours) = trace_of(&g.scene) else {
        let row = Row::plain(&case, reading, Status::Error, "this build cannot run the generated scene");
        return Outcome { row, ours: String::new(), theirs: String::new() };
    };
    let theirs = match &ctx.cmd {
        None => trace_of(&g.scene).unwrap_or_default(),
        Some(_) => match ctx.outside(&case, reading, &g.scene.to_toml()) {
            Ok(t) => t,
            Err(row) => return Outcome { theirs: row.reason.clone(), row, ours },
        },
    };
    let mut row = conformance::judge_trace(&case, reading, &ours, &theirs, &ctx.policy, Mode::Trajectory);
    row.reason = format!("{} [{}]", row.reason, g.about);
    Outcome { row, ours, theirs }
}

/// `chalk conformance --random N --seed S`: the rows, and a note on the shrunk scene.
pub fn random_rows(ctx: &Ctx, n: u64, seed: u64, out: &Path) -> Result<(Vec<Row>, Vec<String>), Failure> {
    let dir = out.join(SHRUNK_DIR);
    check_shrunk_dir(&dir)?;
    let indices: Vec<u64> = (0..n).collect();
    let outcomes = par_map(ctx.jobs, &indices, |&i| {
        let g = generate(seed, i);
        let o = judge(ctx, &g);
        print_row(&o.row);
        (g, o)
    });
    let first = outcomes.iter().find(|(_, o)| matches!(o.row.status, Status::Fail | Status::Error));
    let notes = match first {
        Some((g, o)) => vec![shrink_and_write(ctx, g, o, &dir)?],
        None => Vec::new(),
    };
    Ok((outcomes.into_iter().map(|(_, o)| o.row).collect(), notes))
}

/// Refuse a `shrunk/` directory that holds files but not our marker.
fn check_shrunk_dir(dir: &Path) -> Result<(), Failure> {
    let entries = std::fs::read_dir(dir).map(|d| d.count()).unwrap_or(0);
    if entries > 0 && !dir.join(SHRUNK_MARKER).exists() {
        return Err(Failure::input(format!(
            "{}: exists and was not written by chalk conformance --random; pick another --out",
            dir.display()
        )));
    }
    Ok(())
}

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

/// Shrink the failing scene, write it and both traces under `dir`, and say what was found.
fn shrink_and_write(ctx: &Ctx, g: &Generated, o: &Outcome, dir: &Path) -> Result<String, Failure> {
    let kind = o.row.status;
    let start = (g.clone(), Outcome { row: o.row.clone(), ours: o.ours.clone(), theirs: o.theirs.clone() });
    let candidates = |(b, out): &(Generated, Outcome)| shrink_candidates(&b.scene, failing_step(b, &out.row));
    let first_kept = |chunk: &[ValidScene]| {
        let judged = par_map(ctx.jobs, chunk, |s| {
            let c = generated(&g.name, &g.about, s.clone());
            let out = judge(ctx, &c);
            (c, out)
        });
        judged.into_iter().find(|(_, out)| same_kind(out.row.status, kind))
    };
    let ((mut best, mut best_out), mut tries) = shrink_greedy(start, ctx.jobs, MAX_SHRINK_TRIES, candidates, first_kept);
    // resume from our own state just before the failing step
    let from = best.scene.start.as_ref().map_or(0, |st| st.step);
    if let Some(at) = resume_at(failing_step(&best, &best_out.row), from)
        && let Some(s) = start_before(&best.scene, at, Some(1))
    {
        tries += 1;
        let c = generated(&g.name, &g.about, s);
        let out = judge(ctx, &c);
        if same_kind(out.row.status, kind) {
            (best, best_out) = (c, out);
        }
    }
    write_shrunk(dir, g, &best, &best_out, tries)
}

/// The steps a scene runs (`sim` its simulation): from its `[start]` (step 0 without one) to
/// where it stops (the run's end, or `start.steps` later).
fn steps_run(s: &ValidScene, sim: &chalk::Simulation) -> u64 {
    sim.stop_step() - s.start.as_ref().map_or(0, |st| st.step)
}

/// Write the shrunk scene and both traces under `dir`: the last runs have ended, so from here an
/// interrupt is ignored and the files (and then the reports) are written whole
/// (`[conformance.impl]`).
fn write_shrunk(dir: &Path, g: &Generated, best: &Generated, o: &Outcome, tries: usize) -> Result<String, Failure> {
    crate::process::runs_done();
    files::create_dir(dir)?;
    files::write_atomic(dir, SHRUNK_MARKER, b"written by chalk conformance --random\n")?;
    let s = &best.scene;
    let (runs, particles) = chalk::Simulation::new(s).map_or((0, 0), |sim| (steps_run(s, &sim), sim.summary().particles));
    let head = format!("# shrunk by chalk conformance --random from {} ({}): {}\n", g.name, g.about, o.row.failure_line());
    let texts = [head + &s.to_toml(), g.scene.to_toml(), o.ours.clone(), o.theirs.clone()];
    for (name, text) in SHRUNK_FILES.iter().zip(texts) {
        files::write_atomic(dir, name, text.as_bytes())?;
    }
    Ok(format!(
        "{}: {}; shrunk in {tries} tries to a scene of {runs} step{} and {particles} particles: {}/scene.toml (our trace reference.jsonl, the implementation's output implementation.txt, the scene first found original.toml)",
        g.name,
        o.row.failure_line(),
        if runs == 1 { "" } else { "s" },
        dir.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let s = chalk::model::scene::Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.001\n").unwrap();
        let g = generated("random-1-0", "a test", s);
        let row = |step: Option<u64>| Row {
            scene: g.name.clone(),
            reading: "physical".into(),
            expect: Expect::Trace,
            clauses: Vec::new(),
            status: if step.is_some() { Status::Fail } else { Status::Error },
            reason: String::new(),
            first_divergence: step.map(|step| chalk::verify::compare::Divergence {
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

    /// `[conformance.random]` `[cli.outputs.safety]` `shrunk/` may be written when it is
    /// missing, empty, or ours (it holds the marker); one holding a file of someone else's is
    /// refused.
    #[test]
    fn shrunk_is_refused_only_when_it_holds_a_strangers_files() {
        let d = crate::files::scratch::fresh("shrunk-dir");
        assert!(check_shrunk_dir(&d.join("missing")).is_ok());
        std::fs::create_dir_all(d.join("empty")).unwrap();
        assert!(check_shrunk_dir(&d.join("empty")).is_ok(), "an empty directory");
        std::fs::create_dir_all(d.join("ours")).unwrap();
        std::fs::write(d.join("ours").join(SHRUNK_MARKER), "").unwrap();
        std::fs::write(d.join("ours/scene.toml"), "").unwrap();
        assert!(check_shrunk_dir(&d.join("ours")).is_ok());
        std::fs::create_dir_all(d.join("theirs")).unwrap();
        std::fs::write(d.join("theirs/notes.txt"), "mine").unwrap();
        assert!(check_shrunk_dir(&d.join("theirs")).is_err());
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[conformance.impl]` `[conformance.random]` writing `shrunk/` comes after the last run,
    /// so it first makes an interrupt ignored: the files are written whole. They are the
    /// marker and the four named files, the scene headed by what failed. (Under
    /// [`crate::process::global_state_for_test`], which starts it with interrupts not ignored.)
    #[test]
    fn writing_the_shrunk_scene_ignores_interrupts_and_writes_every_file() {
        let _g = crate::process::global_state_for_test();
        assert!(!crate::process::interrupts_ignored());
        let d = crate::files::scratch::fresh("shrunk-write");
        let s = chalk::model::scene::Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.001\n").unwrap();
        let g = generated("random-1-0", "a test", s);
        let row = Row::plain(&case_of(&g, g.scene.run.reading), g.scene.run.reading, Status::Error, "it broke");
        let o = Outcome { row, ours: "our trace".into(), theirs: "their output".into() };
        let note = write_shrunk(&d, &g, &g, &o, 3).unwrap();
        assert!(crate::process::interrupts_ignored());
        assert!(note.starts_with("random-1-0: ") && note.contains("shrunk in 3 tries to a scene of 10 steps and "), "{note}");
        assert!(d.join(SHRUNK_MARKER).exists());
        let read = |f: &str| std::fs::read_to_string(d.join(f)).unwrap();
        assert!(read("scene.toml").starts_with("# shrunk by chalk conformance --random from random-1-0 (a test): "));
        assert_eq!(read("original.toml"), g.scene.to_toml());
        assert_eq!(read("reference.jsonl"), "our trace");
        assert_eq!(read("implementation.txt"), "their output");
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[conformance.random]` `[scene.start]` the shrunk scene's note counts the steps it runs:
    /// all of them without a `[start]`, `start.steps` with one, and the rest of the run from
    /// `start.step` when `start.steps` is not given.
    #[test]
    fn the_shrunk_note_counts_the_steps_run() {
        let s = chalk::model::scene::Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.001\n").unwrap();
        let all = s.steps();
        assert!(all > 5, "{all}");
        let run = |s: &ValidScene| steps_run(s, &chalk::Simulation::new(s).unwrap());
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
}
