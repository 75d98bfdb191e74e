//! `[conformance.batch]` batch files whose later starts carry their changes: the same traces as
//! whole starts and as each start run alone, a file linear in the run, and the refusals.

use std::sync::Mutex;
use std::time::Duration;

use chalk::Scene;
use chalk::Simulation;
use chalk::model::{Start, ValidScene};
use chalk::trace::{self, Decoded};
use chalk::verify::conformance::{self, Expect, Implementation, InProcess, RunFailure, batch_text, forced_by_runs, scene_for};
use chalk::verify::teacher::{ReferenceStarts, reference_starts, teacher_forced};
use serde_json::Value;

/// Every conformance scene and reading with a golden trace whose run recedes a particle or
/// carries work, with its trace decoded.
fn receding() -> Vec<(String, ValidScene, Decoded)> {
    let mut out = Vec::new();
    for case in conformance::cases().unwrap() {
        if case.expect != Expect::Trace {
            continue;
        }
        for &reading in &case.readings {
            let scene = scene_for(&case, reading).unwrap();
            let (text, _) = conformance::trace_run(&scene).unwrap();
            let decoded = trace::decode(&text).unwrap();
            let list = |r: &Value, k: &str| r.get(k).and_then(Value::as_array).is_some_and(|a| !a.is_empty());
            if decoded.records.iter().any(|r| list(r, "receded") || list(r, "work")) {
                out.push((format!("{} {}", case.name, reading.as_str()), scene, decoded));
            }
        }
    }
    out
}

fn changes_of(reference: &Decoded) -> Vec<Start> {
    ReferenceStarts::new(reference, true).collect::<Result<_, _>>().unwrap()
}

/// The records of each whole start run alone, each on a simulation of its own (the path that
/// knows nothing of batches), under the first start's header.
fn alone(scene: &ValidScene, starts: &[Start]) -> String {
    let mut out = String::new();
    for (k, st) in starts.iter().enumerate() {
        let mut sim = Simulation::new(&scene.with_start(st.clone()).unwrap()).unwrap();
        if k == 0 {
            out += &trace::encode_header(&sim.header());
            out.push('\n');
        }
        while let Some(r) = sim.step() {
            out += &trace::encode_record(&r);
            out.push('\n');
        }
    }
    out
}

/// `[conformance.batch]` `[scene.start]` `[particles.surface.recede]` `[wear.bond]` on every
/// conformance scene that recedes or carries work (the hull surface's and the wear reading's
/// among them): a batch file of changes reads back as one scene per start, the later ones
/// carrying `start.receded_new` (the previous record's recessions) and no whole lists; its trace
/// is the whole starts' batch trace and, record for record, each whole start run alone on a
/// simulation of its own; and teacher forcing (which replays through changes) gives the same
/// records.
#[test]
fn a_batch_of_changes_is_each_start_run_alone() {
    let cases = receding();
    let names: Vec<&str> = cases.iter().map(|(n, _, _)| n.as_str()).collect();
    for want in ["surface-recede physical", "wear-breaking wear", "worn-away literal"] {
        assert!(names.contains(&want), "{want} is not among {names:?}");
    }
    for (name, scene, reference) in &cases {
        let whole = reference_starts(reference).unwrap();
        let changes = changes_of(reference);
        assert_eq!(whole.len(), reference.records.len(), "{name}");
        assert_eq!(changes.len(), whole.len(), "{name}");
        assert_eq!(changes[0], whole[0], "{name}: the first start is whole");
        for (k, (c, w)) in changes.iter().zip(&whole).enumerate().skip(1) {
            let prev = &reference.records[k - 1];
            let ids = |key: &str| -> Vec<u32> {
                prev[key].as_array().unwrap().iter().map(|x| u32::try_from(x.as_u64().unwrap()).unwrap()).collect()
            };
            assert_eq!(c.receded_new.as_deref(), Some(&ids("receded")[..]), "{name} start {k}");
            assert!(c.receded.is_empty() && c.work_ids.is_empty(), "{name} start {k}");
            assert_eq!((c.step, c.center_m, c.flagged.clone()), (w.step, w.center_m, w.flagged.clone()), "{name} start {k}");
        }
        let text = scene.batch_to_toml(&changes);
        assert_eq!(text.matches("receded_new = ").count(), changes.len() - 1, "{name}");
        let read = Scene::batch_from_toml_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let by_changes = batch_text(&read).unwrap();
        let by_whole = batch_text(&Scene::batch_from_toml_str(&scene.batch_to_toml(&whole)).unwrap()).unwrap();
        assert_eq!(by_changes, by_whole, "{name}");
        assert_eq!(by_changes, alone(scene, &whole), "{name}");
        let forced: String = teacher_forced(scene, reference).unwrap().iter().map(|r| trace::encode_record(r) + "\n").collect();
        assert_eq!(by_changes.split_once('\n').unwrap().1, forced, "{name}");
    }
}

/// This crate through [`InProcess::run`], each scene file it is handed kept.
struct Keeper {
    changes: bool,
    files: Mutex<Vec<String>>,
}

impl Implementation for Keeper {
    fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
        self.files.lock().unwrap().push(scene_text.to_string());
        InProcess.run(scene_text, limit)
    }
    fn reads_batches(&self) -> bool {
        true
    }
    fn batch_changes(&self) -> bool {
        self.changes
    }
}

/// How many ids a reference's records hold in `receded`, `broken` and `work`, without the last
/// record (no start follows it).
fn record_ids(reference: &Decoded) -> usize {
    let n = |r: &Value, k: &str| r.get(k).and_then(Value::as_array).map_or(0, Vec::len);
    let all = &reference.records[..reference.records.len() - 1];
    all.iter().map(|r| n(r, "receded") + n(r, "broken") + n(r, "work")).sum()
}

/// `[conformance.batch]` `[compare.modes]` the harness hands a batch-reading implementation one
/// file for a run that fits (the worn-away scene: hundreds of recessions), holding exactly the
/// ids of the header's state and of the records (each start after the first its changes), not
/// every recession again at every start as the whole form does; both forms give the same
/// teacher-forced trace.
#[test]
fn the_harness_hands_out_a_batch_linear_in_the_run() {
    let (_, scene, reference) = receding().into_iter().find(|(n, _, _)| n == "worn-away literal").unwrap();
    let limit = Duration::from_secs(60);
    let by_changes = Keeper { changes: true, files: Mutex::new(Vec::new()) };
    let forced = forced_by_runs(&by_changes, &scene, &reference, limit, 2).unwrap();
    let files = by_changes.files.into_inner().unwrap();
    assert_eq!(files.len(), 1);
    let starts: Vec<Start> = Scene::batch_from_toml_str(&files[0]).unwrap().into_iter().map(|s| s.into_scene().start.unwrap()).collect();
    assert_eq!(starts.len(), reference.records.len());
    let ini = &reference.header.initial;
    let held: usize = starts
        .iter()
        .map(|s| s.receded.len() + s.flagged.len() + s.work_ids.len() + s.receded_new.as_ref().map_or(0, Vec::len) + s.work_new_ids.len())
        .sum();
    assert_eq!(held, ini.receded.len() + ini.flagged.len() + ini.work.len() + record_ids(&reference));
    let whole = Keeper { changes: false, files: Mutex::new(Vec::new()) };
    assert_eq!(forced_by_runs(&whole, &scene, &reference, limit, 2).unwrap(), forced);
    let whole_files = whole.files.into_inner().unwrap();
    let recessions: usize = reference.records.iter().map(|r| r["receded"].as_array().unwrap().len()).sum();
    assert!(recessions > 100, "{recessions}");
    // the whole form lists recession j again in every start after it
    assert!(whole_files.iter().map(String::len).sum::<usize>() > 2 * files[0].len());
}

/// `[conformance.batch]` `[scene.start]` the changes form's refusals, each naming its key: on a
/// lone `[start]` and on a batch's first `[[start]]` (nothing comes before them), beside the
/// whole lists, work changes without `start.receded_new` or out of id order, and a recession of
/// a particle that is not active after the previous start; and `chalk validate` and `chalk
/// trace` read a batch of changes.
#[test]
fn the_changes_form_is_refused_where_it_cannot_hold() {
    let (_, scene, reference) = receding().into_iter().find(|(n, _, _)| n == "worn-away literal").unwrap();
    let changes = changes_of(&reference);
    let errs = |text: &str| Scene::batch_from_toml_str(text).unwrap_err().0;
    let has = |text: &str, key: &str, says: &str| {
        let e = errs(text);
        assert!(e.iter().any(|e| e.key == key && e.message.contains(says)), "{key}: {e:?}");
    };
    let first_as_changes = Start { receded_new: Some(Vec::new()), receded: Vec::new(), ..changes[0].clone() };
    has(&scene.batch_to_toml(&[first_as_changes.clone(), changes[1].clone()]), "start.receded_new", "after the first");
    let mut lone = scene.to_scene();
    lone.start = Some(first_as_changes.clone());
    let e = Scene::from_toml_str(&lone.to_toml()).unwrap_err().0;
    assert!(e.iter().any(|e| e.key == "start.receded_new"), "{e:?}");
    assert!(scene.with_start(first_as_changes).is_err());
    let both = Start { receded: vec![1], ..changes[1].clone() };
    has(&scene.batch_to_toml(&[changes[0].clone(), both]), "start.receded_new", "not both");
    let stray = Start { receded_new: None, work_new_ids: vec![1], work_new_j: vec![0.0], ..changes[1].clone() };
    has(&scene.batch_to_toml(&[changes[0].clone(), stray]), "start.work_new_ids", "goes with start.receded_new");
    let unordered = Start { work_new_ids: vec![5, 3], work_new_j: vec![0.0, 1.0], ..changes[1].clone() };
    has(&scene.batch_to_toml(&[changes[0].clone(), unordered]), "start.work_new_ids", "strictly ascending");
    // a particle inside the uniform stick's hull at the start (the first start has no
    // recessions, so the surface is the generated one), with nothing before it to expose it
    let (_, scene, reference) = receding().into_iter().find(|(n, _, _)| n == "surface-recede physical").unwrap();
    let changes = changes_of(&reference);
    assert!(changes[0].receded.is_empty());
    let field = chalk::model::generate(&scene.chalk, scene.run.reading, scene.run.seed);
    let inner = u32::try_from((0..field.len()).find(|&i| !field.surface[i]).expect("an interior particle")).unwrap();
    let bad = Start { receded_new: Some(vec![inner]), ..changes[1].clone() };
    let batch = Scene::batch_from_toml_str(&scene.batch_to_toml(&[changes[0].clone(), bad])).unwrap();
    let e = batch_text(&batch).unwrap_err();
    assert_eq!(e.0, 2);
    assert!(e.1.to_string().contains(&format!("start.receded_new: particle {inner} recedes")), "{}", e.1);
    let mut b = chalk::Batch::new();
    let e = b.next(&batch[1]).unwrap_err();
    assert!(e.to_string().contains("need the previous [[start]] of the same scene"), "{e}");
}
