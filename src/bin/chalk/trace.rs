//! `chalk trace` and `chalk compare` (`[compare.modes]`, `[compare.tolerance]`): a scene's trace
//! on stdout, and one trace judged against another.

use std::path::PathBuf;

use chalk::verify::compare::{self, Mode, Policy};
use chalk::verify::conformance;

use crate::files::{EXIT_NON_FINITE, Failure, Outcome, ReadingArg, load_scene_in, read_trace, stream_trace, trace_failure};

/// `--mode`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ModeArg {
    /// Whole runs.
    Trajectory,
    /// Teacher-forced: each step from the reference's state before it.
    Step,
}

impl ModeArg {
    /// The library's mode.
    pub fn mode(self) -> Mode {
        match self {
            ModeArg::Trajectory => Mode::Trajectory,
            ModeArg::Step => Mode::Step,
        }
    }
}

/// `chalk trace`.
#[derive(clap::Args)]
pub struct TraceArgs {
    /// Scene file; the built-in scene when omitted.
    scene: Option<PathBuf>,
    /// Override the scene's run.reading.
    #[arg(long, value_enum)]
    reading: Option<ReadingArg>,
    /// Teacher forcing: compute each step from this reference trace's state before it
    /// (a trace of the same scene) instead of from our own previous step.
    #[arg(long)]
    teacher: Option<PathBuf>,
}

/// `chalk compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// The reference trace (ours).
    reference: PathBuf,
    /// The trace to check.
    other: PathBuf,
    /// trajectory: a whole run; step: OTHER is teacher-forced (each step from REFERENCE's state).
    #[arg(long, value_enum, default_value = "trajectory")]
    mode: ModeArg,
    /// Override a float tolerance: QUANTITY=ATOL,RTOL (QUANTITY `all` for every one); repeatable.
    #[arg(long)]
    tol: Vec<String>,
    /// Print the comparison as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The tolerance policy with `--tol` overrides.
pub fn policy(tol: &[String]) -> Result<Policy, Failure> {
    let mut policy = Policy::default();
    for t in tol {
        policy.set_from_str(t).map_err(Failure::input)?;
    }
    Ok(policy)
}

/// `chalk trace [SCENE] [--teacher REF]`.
pub fn cmd_trace(a: &TraceArgs) -> Outcome {
    let (text, summary) = match (&a.scene, &a.teacher) {
        (_, Some(t)) => {
            let scene = load_scene_in(a.scene.as_deref(), a.reading)?;
            let reference = read_trace(t)?;
            let text =
                conformance::forced_text(&scene, &reference).map_err(|e| Failure::input(format!("--teacher {}: {e}", t.display())))?;
            (text, None)
        }
        (Some(path), None) => {
            let batch = load_batch(path, a.reading)?;
            if batch.len() > 1 {
                let at = |(k, e): (usize, chalk::RunError)| Failure::input(format!("{}: [[start]] {k}: {e}", path.display()));
                (conformance::batch_text(&batch).map_err(at)?, None)
            } else {
                let (text, summary) = conformance::trace_run(&batch[0]).map_err(Failure::input)?;
                (text, Some(summary))
            }
        }
        (None, None) => {
            let (text, summary) = conformance::trace_run(&load_scene_in(None, a.reading)?).map_err(Failure::input)?;
            (text, Some(summary))
        }
    };
    print_trace(&text)?;
    if let Some(s) = summary.filter(|s| !s.finite) {
        return Err(Failure { code: EXIT_NON_FINITE, lines: vec![format!("the run stopped at step {} {}", s.steps, s.stop_reason())] });
    }
    Ok(())
}

/// A trace on stdout (`[cli.exit]`: a closed pipe is exit 141, quietly).
fn print_trace(text: &str) -> Outcome {
    crate::files::to_stdout(|w| w.write_all(text.as_bytes()))
}

/// `[conformance.batch]` the scene file at `path` as a batch (one scene per `[[start]]`, or the
/// scene itself), `--reading` applied to each.
pub fn load_batch(path: &std::path::Path, reading: Option<crate::files::ReadingArg>) -> Result<Vec<chalk::model::ValidScene>, Failure> {
    let text = crate::files::read_text(path)?;
    let scenes = chalk::Scene::batch_from_toml_str(&text).map_err(|e| crate::files::failure(&path.display().to_string(), &e))?;
    Ok(scenes.into_iter().map(|s| reading.map_or_else(|| s.clone(), |r| s.with_reading(r.reading()))).collect())
}

/// `chalk compare REF OTHER` (`[compare.modes]`, `[trace.format]`): both traces read as
/// streams, a record of each at a time, so a trace of any length is compared in bounded
/// memory; a line that is not a record, or a step repeated or out of order, is bad input naming
/// the file and the line (exit 2).
pub fn cmd_compare(a: &CompareArgs) -> Outcome {
    let policy = policy(&a.tol)?;
    let (rh, rr) = stream_trace(&a.reference)?;
    let (oh, or) = stream_trace(&a.other)?;
    let named = |path: &std::path::Path| {
        let path = path.to_path_buf();
        move |e: chalk::trace::TraceError| trace_failure(&path, &e)
    };
    let c = compare::compare_streams(
        &rh,
        &oh,
        rr.map(|r| r.map_err(named(&a.reference))),
        or.map(|r| r.map_err(named(&a.other))),
        &policy,
        a.mode.mode(),
    )?;
    if a.json {
        let text = serde_json::to_string_pretty(&c).expect("comparison is JSON");
        crate::files::to_stdout(|w| writeln!(w, "{text}"))?;
    } else {
        crate::files::to_stdout(|w| w.write_all(compare::render(&c).as_bytes()))?;
    }
    if c.passed() { Ok(()) } else { Err(Failure::verdict(Vec::new())) }
}
