//! What the harness asks of an implementation (`[conformance.impl]`, `[conformance.batch]`,
//! `[compare.modes]`): a scene file's text in, a trace or a typed failure out, within a time
//! limit; how a teacher-forced trace is put together from runs of one start (or one batch of
//! starts) each; and this crate itself, in-process. An outside program behind a command is the
//! command line's implementation: it alone has processes and a clock.

use core::time::Duration;

use crate::model::{Scene, Start, ValidScene};
use crate::trace::Decoded;
use crate::verify::par::par_map;
use crate::verify::teacher::ReferenceStarts;

use super::bodies::{batch_text, forced_text, trace_run, trace_text};

/// `[conformance.impl]` how a run of an implementation failed to give a trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunFailure {
    /// It ended with a status other than 0.
    Exit {
        /// The exit status; None when it was ended by a signal.
        code: Option<i32>,
        /// Everything it printed on stderr (a row quotes its last lines).
        stderr: String,
    },
    /// It gave neither a trace nor an exit status, and this says why: a command that could not
    /// be started or waited for, a scene file that could not be written, an interrupt, an
    /// in-process run's error. A row quotes it whole.
    NoRun(String),
    /// It printed more than the harness keeps on one of its pipes (a flood): it was ended,
    /// and its output is not judged.
    Flood {
        /// `stdout` or `stderr`.
        stream: String,
        /// The most bytes kept, which it passed.
        limit: usize,
        /// Its first bytes (a row shows them).
        head: String,
    },
    /// No result within `limit`, the time it was given.
    Timeout {
        /// The time limit that ran out.
        limit: Duration,
    },
}

/// `[conformance.impl]` an implementation of the paper the harness checks: given a scene file's
/// text, it prints a trace in our format (`spec/trace.md`), or refuses an invalid scene with
/// exit status 2 and a message on stderr. It must be `Sync`: the harness runs it on `--jobs`
/// threads at once.
///
/// Only [`Implementation::run`] is required; the other methods have the black box's answers and
/// are there for an implementation that can do better ([`InProcess`] does).
///
/// An implementation in Rust, checked on one embedded scene (here it passes this crate's answers
/// on, so every row passes):
///
/// ```
/// use std::time::Duration;
/// use chalk::verify::compare::{Mode, Policy};
/// use chalk::verify::conformance::{self, Implementation, InProcess, RunFailure, Settings, Status};
///
/// struct Mine;
/// impl Implementation for Mine {
///     fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
///         InProcess.run(scene_text, limit)
///     }
/// }
///
/// let cases = conformance::cases()?;
/// let resting: Vec<_> = cases.iter().filter(|c| c.name == "resting").collect();
/// let settings = Settings { mode: Mode::Trajectory, policy: Policy::default(), timeout: Duration::from_secs(60), jobs: 1 };
/// let rows = conformance::check(&Mine, &settings, &resting, &|_judged| {});
/// assert!(rows.iter().all(|j| j.row.status == Status::Pass));
/// # Ok::<(), conformance::CaseError>(())
/// ```
pub trait Implementation: Sync {
    /// Run the scene file `scene_text` (our canonical TOML of a valid scene, a `[start]` or a
    /// batch of `[[start]]` tables in it; for a `reject` case the invalid scene's own text) within
    /// `limit`: what it printed on stdout, or how it failed.
    fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure>;

    /// `[conformance.batch]` whether it reads batch files (`--batch`), so that a teacher-forced
    /// row runs it once per batch of starts instead of once per step. Default: no.
    fn reads_batches(&self) -> bool {
        false
    }

    /// `[conformance.batch]` whether the batch files it reads carry each start after the first
    /// as its changes since the one before (`start.receded_new`, `start.work_new_ids`), the form
    /// of spec version 2; no: every start whole, version 1's form, handed out for this version
    /// only (`--batch whole`). Default: yes.
    fn batch_changes(&self) -> bool {
        true
    }

    /// The whole trace of a valid scene (trajectory mode): by default [`Implementation::run`] on
    /// its canonical TOML (`[scene.ranges]`: every key written out).
    fn trace(&self, scene: &ValidScene, limit: Duration) -> Result<String, RunFailure> {
        self.run(&scene.to_toml(), limit)
    }

    /// `[compare.modes]` the teacher-forced trace of `scene`, each step from `reference`'s state
    /// before it: by default [`forced_by_runs`], with `limit` for each start and `jobs` runs at
    /// once.
    fn forced(&self, scene: &ValidScene, reference: &Decoded, limit: Duration, jobs: usize) -> Result<String, RunFailure> {
        forced_by_runs(self, scene, reference, limit, jobs)
    }
}

/// `[conformance.batch]` the most ids (`receded`, `flagged`, `work_ids` and their changes
/// `receded_new`, `work_new_ids`) one batch file holds: a start that lists every recession so far
/// grows with the run, so a file of a long run's whole starts would grow as the square of its
/// steps (the literal reading's long-run scene: 265 million ids, several GB); in changes, a
/// batch of the whole run fits in most cases.
pub const BATCH_IDS: usize = 1_000_000;

/// `[conformance.batch]` how many ids a start holds, whole or in changes.
fn start_ids(st: &Start) -> usize {
    st.receded.len() + st.flagged.len() + st.work_ids.len() + st.receded_new.as_ref().map_or(0, Vec::len) + st.work_new_ids.len()
}

/// `[conformance.batch]` consecutive starts in groups of at most [`BATCH_IDS`] ids in all (a
/// bigger start alone), none left out, in order.
pub fn batches(starts: &[Start]) -> Vec<&[Start]> {
    let mut out = Vec::new();
    let (mut from, mut ids) = (0, 0);
    for (k, st) in starts.iter().enumerate() {
        let n = start_ids(st);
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

/// `[conformance.impl]` how many one-step starts are handed out at once when each runs alone:
/// this many per job, so that a long run's starts are never all in memory together.
pub const STARTS_IN_FLIGHT_PER_JOB: usize = 8;

/// `[compare.modes]` `[conformance.impl]` `[conformance.batch]` an implementation teacher-forced
/// through its runs: each step from a `[start]` scene holding `reference`'s state before that
/// step (`start.steps = 1`), one run per step, `jobs` at a time, each within `limit`; or, when
/// it [reads batches](Implementation::reads_batches), one run per batch of consecutive starts
/// (at most [`BATCH_IDS`] ids each, a start counted as its changes when the implementation
/// [takes them](Implementation::batch_changes), and whole otherwise; a batch's first start is
/// written whole), one after another, each within
/// `limit` for every start it holds. The starts are made as they are handed out (at most
/// [`STARTS_IN_FLIGHT_PER_JOB`] per job at once, or one batch), so memory stays bounded by one
/// batch, not by the square of the run. The first run's header stands for the run (the forced
/// runs' headers hold their start states), then every run's records in step order, blank lines
/// left out. The first failed run (in step order) is the failure; a reference that cannot teach
/// the scene runs nothing.
pub fn forced_by_runs<I: Implementation + ?Sized>(
    imp: &I,
    scene: &ValidScene,
    reference: &Decoded,
    limit: Duration,
    jobs: usize,
) -> Result<String, RunFailure> {
    let no_run = |e: crate::verify::teacher::TeacherError| RunFailure::NoRun(e.to_string());
    // a reference that cannot teach runs nothing: read it through once first (in changes, so
    // linear)
    for st in ReferenceStarts::new(reference, true) {
        st.map_err(no_run)?;
    }
    let mut header = None;
    let mut body = String::new();
    let mut take = |out: String| {
        let mut lines = out.lines().filter(|l| !l.trim().is_empty());
        let h = lines.next().unwrap_or("").to_string();
        header.get_or_insert(h);
        for l in lines {
            body += l;
            body.push('\n');
        }
    };
    if imp.reads_batches() {
        let changes = imp.batch_changes();
        let mut starts = ReferenceStarts::new(reference, changes);
        let mut group: Vec<Start> = Vec::new();
        let mut ids = 0;
        let run = |group: &[Start]| {
            // a batch may take as long as its starts would one at a time
            let limit = limit.saturating_mul(u32::try_from(group.len()).unwrap_or(u32::MAX));
            imp.run(&scene.batch_to_toml(group), limit)
        };
        while let Some(st) = starts.next() {
            let mut st = st.map_err(no_run)?;
            // a start counts as handed out (its changes, or whole in the whole form), so that a
            // batch's first start, written whole, does not make every batch after a million
            // recessions a batch of one
            let n = start_ids(&st);
            if !group.is_empty() && ids + n > BATCH_IDS {
                take(run(&group)?);
                group.clear();
                ids = 0;
            }
            if group.is_empty() && st.receded_new.is_some() {
                // a batch's first start carries its whole state
                st = starts.whole();
            }
            ids += n;
            group.push(st);
        }
        if !group.is_empty() {
            take(run(&group)?);
        }
    } else {
        let mut starts = ReferenceStarts::new(reference, false);
        let window = jobs.max(1) * STARTS_IN_FLIGHT_PER_JOB;
        loop {
            let group: Vec<Start> = starts.by_ref().take(window).collect::<Result<_, _>>().map_err(no_run)?;
            if group.is_empty() {
                break;
            }
            let outputs = par_map(jobs, &group, |st| {
                let mut s: Scene = scene.to_scene();
                s.start = Some(st.clone());
                imp.run(&s.to_toml(), limit)
            });
            for out in outputs {
                take(out?);
            }
        }
    }
    Ok(header.unwrap_or_default() + "\n" + &body)
}

/// `[conformance.impl]` this crate itself, in-process: what `chalk trace` prints, without a
/// process. It has no clock, so it never times out.
#[derive(Debug, Clone, Copy, Default)]
pub struct InProcess;

impl Implementation for InProcess {
    /// As `chalk trace FILE`: the trace of the scene, or of each `[[start]]` of a batch in
    /// order (`[conformance.batch]`); exit 2 with the scene's errors for a scene it refuses
    /// (`[cli.exit]`), exit 3 for a run that stopped on a non-finite value.
    fn run(&self, scene_text: &str, _limit: Duration) -> Result<String, RunFailure> {
        let refused = |message: String| RunFailure::Exit { code: Some(2), stderr: message + "\n" };
        let batch = Scene::batch_from_toml_str(scene_text).map_err(|e| refused(e.to_string()))?;
        if batch.len() > 1 {
            return batch_text(&batch).map_err(|(k, e)| refused(format!("[[start]] {k}: {e}")));
        }
        let scene = batch.first().ok_or_else(|| refused("no scene".to_string()))?;
        let (text, summary) = trace_run(scene).map_err(|e| refused(e.to_string()))?;
        if !summary.finite {
            let stderr = format!("the run stopped at step {} {}\n", summary.steps, summary.stop_reason());
            return Err(RunFailure::Exit { code: Some(3), stderr });
        }
        Ok(text)
    }

    /// It reads batch files, as `chalk trace` does (and [`InProcess::forced`] needs none).
    fn reads_batches(&self) -> bool {
        true
    }

    /// The scene's trace from one run; a scene that cannot run is [`RunFailure::NoRun`] with
    /// the simulation's error.
    fn trace(&self, scene: &ValidScene, _limit: Duration) -> Result<String, RunFailure> {
        trace_text(scene).map_err(|e| RunFailure::NoRun(e.to_string()))
    }

    /// Teacher-forced in one go, the particle field generated once (`[compare.modes]`); a
    /// reference that cannot teach the scene is [`RunFailure::NoRun`] with why.
    fn forced(&self, scene: &ValidScene, reference: &Decoded, _limit: Duration, _jobs: usize) -> Result<String, RunFailure> {
        forced_text(scene, reference).map_err(|e| RunFailure::NoRun(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::super::bodies::scene_for;
    use super::super::cases::{cases, golden};
    use super::*;
    use crate::model::Reading;
    use crate::verify::compare::{Mode, Policy, compare};
    use crate::verify::teacher::reference_starts;
    use std::sync::Mutex;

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
            receded_new: None,
            work_new_ids: Vec::new(),
            work_new_j: Vec::new(),
            e1: None,
            e2: None,
            axis: None,
            omega_rad_s: None,
            tip_offset_m: None,
        }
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

    /// This crate run through [`InProcess::run`], each run's scene text and time limit noted;
    /// a run whose start is at one of `fail_at` fails with exit 1.
    struct Recorder {
        batch: bool,
        fail_at: Vec<u64>,
        runs: Mutex<Vec<(String, Duration)>>,
    }

    impl Recorder {
        fn new(batch: bool, fail_at: &[u64]) -> Recorder {
            Recorder { batch, fail_at: fail_at.to_vec(), runs: Mutex::new(Vec::new()) }
        }
        fn runs(&self) -> Vec<(String, Duration)> {
            self.runs.lock().unwrap().clone()
        }
    }

    impl Implementation for Recorder {
        fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
            self.runs.lock().unwrap().push((scene_text.to_string(), limit));
            let step = Scene::batch_from_toml_str(scene_text).ok().and_then(|b| b[0].start.as_ref().map(|s| s.step));
            if step.is_some_and(|s| self.fail_at.contains(&s)) {
                return Err(RunFailure::Exit { code: Some(1), stderr: format!("no step after {step:?}\n") });
            }
            InProcess.run(scene_text, limit)
        }
        fn reads_batches(&self) -> bool {
            self.batch
        }
    }

    /// The pushout scene in the literal reading and its golden trace, decoded.
    fn pushout() -> (ValidScene, Decoded) {
        let case = cases().unwrap().into_iter().find(|c| c.name == "pushout").unwrap();
        let scene = scene_for(&case, Reading::Literal).unwrap();
        (scene, crate::trace::decode(golden("pushout-literal").unwrap()).unwrap())
    }

    /// `[compare.modes]` `[conformance.impl]` teacher forcing through runs: one run per step of the
    /// reference (10), each a `[start]` scene of that state with `start.steps = 1` and the time
    /// limit given; the records put together in step order under the first run's header judge
    /// as the reference step by step, and are the same on one thread and on three.
    #[test]
    fn a_forced_trace_is_one_run_per_step_put_together() {
        let (scene, reference) = pushout();
        let limit = Duration::from_secs(2);
        let one = Recorder::new(false, &[]);
        let text = forced_by_runs(&one, &scene, &reference, limit, 1).unwrap();
        let runs = one.runs();
        assert_eq!(runs.len(), 10);
        for (k, (t, l)) in runs.iter().enumerate() {
            let s = Scene::from_toml_str(t).unwrap();
            let st = s.start.as_ref().expect("a start");
            assert_eq!((st.step, st.steps, *l), (k as u64, Some(1), limit), "run {k}");
        }
        let forced = crate::trace::decode(&text).unwrap();
        assert_eq!(forced.records.len(), 10);
        assert!(compare(&reference, &forced, &Policy::default(), Mode::Step).passed());
        let three = Recorder::new(false, &[]);
        assert_eq!(forced_by_runs(&three, &scene, &reference, limit, 3).unwrap(), text);
        assert_eq!(three.runs().len(), 10);
    }

    /// `[conformance.batch]` an implementation that reads batches is run once for the ten starts
    /// (far below [`BATCH_IDS`]), on one file holding them as `[[start]]` tables, with the time
    /// limit of ten starts; what it prints is the trace the runs one by one put together.
    #[test]
    fn a_batch_is_one_run_with_the_time_of_its_starts() {
        let (scene, reference) = pushout();
        let limit = Duration::from_millis(1500);
        let batched = Recorder::new(true, &[]);
        let text = forced_by_runs(&batched, &scene, &reference, limit, 4).unwrap();
        let runs = batched.runs();
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].0.matches("[[start]]").count(), 10);
        assert_eq!(runs[0].1, Duration::from_secs(15));
        assert_eq!(text, forced_by_runs(&Recorder::new(false, &[]), &scene, &reference, limit, 1).unwrap());
    }

    /// `[conformance.impl]` the first run that fails, in step order, is the failure of the forced
    /// trace, whichever ends first; a reference that cannot teach the scene runs nothing and is
    /// a failure naming why.
    #[test]
    fn a_forced_trace_fails_with_its_first_failed_run() {
        let (scene, mut reference) = pushout();
        let limit = Duration::from_secs(1);
        let e = forced_by_runs(&Recorder::new(false, &[7, 3]), &scene, &reference, limit, 3).unwrap_err();
        assert_eq!(e, RunFailure::Exit { code: Some(1), stderr: "no step after Some(3)\n".to_string() });
        reference.records[0].as_object_mut().unwrap().remove("center");
        let r = Recorder::new(false, &[]);
        let e = forced_by_runs(&r, &scene, &reference, limit, 1).unwrap_err();
        assert_eq!(e, RunFailure::NoRun("record 1: center is not an array of 3 numbers".to_string()));
        assert!(r.runs().is_empty());
    }

    /// `[conformance.impl]` `[cli.exit]` this crate in-process answers as `chalk trace` does: a
    /// scene's trace (the same through its text as from the scene), a batch's records
    /// (`[conformance.batch]`), and exit 2 with the errors for an invalid scene; and it needs no
    /// runs to be teacher-forced (`[compare.modes]`).
    #[test]
    fn in_process_answers_as_chalk_trace() {
        let (scene, reference) = pushout();
        let limit = Duration::from_secs(1);
        assert_eq!(InProcess.run(&scene.to_toml(), limit), InProcess.trace(&scene, limit));
        assert_eq!(InProcess.trace(&scene, limit).unwrap(), trace_text(&scene).unwrap());
        let starts = reference_starts(&reference).unwrap();
        let batch = InProcess.run(&scene.batch_to_toml(&starts[..3]), limit).unwrap();
        assert_eq!(batch.lines().count(), 4, "a header and three records");
        let bad = InProcess.run("[chalk]\nradius_m = -1.0\n", limit);
        assert!(matches!(&bad, Err(RunFailure::Exit { code: Some(2), stderr }) if stderr.contains("radius_m")), "{bad:?}");
        let forced = InProcess.forced(&scene, &reference, limit, 1).unwrap();
        assert_eq!(forced, forced_text(&scene, &reference).unwrap());
    }
}
