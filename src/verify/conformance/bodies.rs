//! What a case's golden snapshot holds, computed by this crate (`[conformance.golden]`): the
//! trace, the teacher-forced trace, the trace's hash and totals, the hull, the scene's errors
//! and `chalk run`'s summary.

use crate::geom::Exact;
use crate::geom::convex_hull;
use crate::geom::validate;
use crate::model::{Reading, Scene, SceneErrors, ValidScene};
use crate::num::vec::Vec3;
use crate::sim::{Batch, RunError, Simulation, Summary};
use crate::trace;
use crate::verify::teacher::{TeacherError, teacher_forced};

use super::cases::{Case, Expect};

/// Why a case's body cannot be computed. Each message is the wrapped error's own.
#[derive(Debug, thiserror::Error)]
pub enum ConformanceError {
    /// The case's scene does not parse or validate.
    #[error(transparent)]
    Scene(#[from] SceneErrors),
    /// The scene cannot be run.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The reference trace cannot teach the scene (`[compare.modes]`).
    #[error(transparent)]
    Teacher(#[from] TeacherError),
    /// `chalk run`'s summary is not JSON.
    #[error("summary.json is not JSON: {0}")]
    SummaryJson(#[source] serde_json::Error),
    /// `chalk run`'s summary is JSON but not an object.
    #[error("summary.json is not an object")]
    SummaryNotObject,
    /// An `expect: run` case: its body comes from the `chalk` binary's files.
    #[error("run cases are computed through the chalk binary")]
    NeedsBinary,
}

/// The case's scene in a reading.
pub fn scene_for(case: &Case, reading: Reading) -> Result<ValidScene, SceneErrors> {
    Scene::from_toml_str(&case.text).map(|s| s.with_reading(reading))
}

/// A whole trace of `scene`, as `chalk trace` prints it, and the run's totals, from one run.
pub fn trace_run(scene: &ValidScene) -> Result<(String, Summary), RunError> {
    // [plan.records-only] the records and the totals only: no deposit map
    let mut sim = Simulation::new(scene)?.records_only();
    let mut out = trace::encode_header(&sim.header()) + "\n";
    while let Some(r) = sim.step() {
        out += &trace::encode_record(&r);
        out.push('\n');
    }
    Ok((out, sim.summary().clone()))
}

/// `[conformance.batch]` the trace of a batch: the first scene's header, then every scene's
/// records in order (each scene a `[start]` of the same run, set up by [`Batch`]: a start that
/// carries its changes goes on from the one before it). Fails on the first scene that cannot
/// run, with its 1-based place in the batch.
pub fn batch_text(scenes: &[ValidScene]) -> Result<String, (usize, RunError)> {
    let mut out = String::new();
    let mut batch = Batch::new();
    for (k, scene) in scenes.iter().enumerate() {
        let mut sim = batch.next(scene).map_err(|e| (k + 1, e))?.records_only();
        if k == 0 {
            out += &trace::encode_header(&sim.header());
            out.push('\n');
        }
        while let Some(r) = sim.step() {
            out += &trace::encode_record(&r);
            out.push('\n');
        }
    }
    Ok(out)
}

/// A whole trace of `scene`, as `chalk trace` prints it.
pub fn trace_text(scene: &ValidScene) -> Result<String, RunError> {
    trace_run(scene).map(|(t, _)| t)
}

/// The teacher-forced trace of `scene` against `reference` (`[compare.modes]`).
pub fn forced_text(scene: &ValidScene, reference: &trace::Decoded) -> Result<String, ConformanceError> {
    let sim = Simulation::new(scene)?;
    let mut out = trace::encode_header(&sim.header()) + "\n";
    for r in teacher_forced(scene, reference)? {
        out += &trace::encode_record(&r);
        out.push('\n');
    }
    Ok(out)
}

/// What an `expect: hash` golden holds: the trace's SHA-256 and the run's totals.
pub fn hash_text(scene: &ValidScene) -> Result<String, RunError> {
    trace_run(scene).map(|(text, summary)| hash_body(&text, &summary))
}

/// The `expect: hash` body of a trace and its run's totals.
pub fn hash_body(text: &str, summary: &Summary) -> String {
    let summary = serde_json::to_string_pretty(summary).expect("summary is JSON");
    format!("trace_sha256: {}\nsummary: {summary}\n", trace::hash(text))
}

/// One line of [`hull_text`]: the exact hull of `pts` (counts, the SHA-256 of its canonical
/// faces, the checker's verdict), or why there is none.
fn hull_line(name: &str, pts: &[Vec3]) -> String {
    let h = match convex_hull::<Exact>(pts) {
        Ok(h) => h,
        Err(e) => return format!("{name}: {} points, no hull: {e}\n", pts.len()),
    };
    let faces: String = h.faces.iter().map(|f| format!("{} {} {}\n", f[0], f[1], f[2])).collect();
    let v = validate(pts, &h.faces);
    let verdict = if v.is_empty() {
        "valid".to_string()
    } else {
        format!("INVALID {}", v.iter().map(|x| x.property()).collect::<Vec<_>>().join(","))
    };
    format!(
        "{name}: {} points, {} vertices, {} faces, faces_sha256 {}, {verdict}\n",
        pts.len(),
        h.vertices().len(),
        h.faces.len(),
        trace::hash(&faces)
    )
}

/// What an `expect: hull` golden holds: the worn stick's exact hull (counts, the SHA-256 of its
/// canonical faces, the checker's verdict) and the exact hull of each set of the comparison
/// corpus at scale 0.01 (`[hull.corpus]`), a line each.
pub fn hull_text(scene: &ValidScene) -> Result<String, RunError> {
    let mut sim = Simulation::new(scene)?;
    sim.run_to_end();
    let stick: Vec<Vec3> = sim.stick().world_positions();
    let mut out = hull_line("stick", &stick);
    for set in crate::verify::corpus::corpus(0.01) {
        out += &hull_line(&set.name, &set.points);
    }
    Ok(out)
}

/// What an `expect: reject` golden holds: the scene's errors, one a line.
pub fn reject_text(case: &Case) -> String {
    match Scene::from_toml_str(&case.text) {
        Ok(s) => match Simulation::new(&s) {
            Ok(_) => "accepted\n".to_string(),
            Err(e) => format!("{e}\n"),
        },
        Err(e) => format!("{e}\n"),
    }
}

/// What an `expect: run` golden holds, from `chalk run`'s `summary.json` text: the summary
/// without its wall-clock time (`[trace.determinism]`).
pub fn run_text(summary_json: &str) -> Result<String, ConformanceError> {
    let mut v: serde_json::Value = serde_json::from_str(summary_json).map_err(ConformanceError::SummaryJson)?;
    let obj = v.as_object_mut().ok_or(ConformanceError::SummaryNotObject)?;
    obj.remove("wall_s");
    Ok(serde_json::to_string_pretty(&v).expect("JSON") + "\n")
}

/// The golden body of a case in a reading, computed by this crate (what `tests/it/golden.rs`
/// locks). `run` cases need `chalk run`'s summary, so they are not computed here.
pub fn expected_body(case: &Case, reading: Reading) -> Result<String, ConformanceError> {
    Ok(match case.expect {
        Expect::Reject => reject_text(case),
        Expect::Run => return Err(ConformanceError::NeedsBinary),
        Expect::Trace | Expect::Warn => trace_text(&scene_for(case, reading)?)?,
        Expect::Hash => hash_text(&scene_for(case, reading)?)?,
        Expect::Hull => hull_text(&scene_for(case, reading)?)?,
    })
}
