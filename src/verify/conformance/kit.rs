//! `[conformance.kit]` the suite as plain files an implementer can run without Rust: each case's
//! scene, the expected trace, the starts of step mode, the rules and tolerances of the
//! comparison, a manifest with SHA-256s, and a runner in Python (standard library only) that
//! gives `chalk conformance`'s verdicts. Values out: the command line writes the files.

use serde_json::{Value, json};

use crate::model::{Reading, Start, ValidScene};
use crate::trace;
use crate::verify::compare::{HEADER_FIELDS, INITIAL_FIELDS, Policy, RECORD_FIELDS};
use crate::verify::random;
use crate::verify::teacher::ReferenceStarts;

use super::bodies::{hash_body, scene_for, trace_run};
use super::cases::{Case, Expect, GIT_REVISION, SPEC_VERSION, golden, golden_name, manifest_hash};

/// `[conformance.kit]` the runner, `run.py` at the kit's top.
pub const KIT_RUNNER: &str = include_str!("../../../assets/kit/run.py");

/// `[conformance.kit]` the kit's layout version (the manifest's `kit`).
pub const KIT_VERSION: u32 = 1;

/// One file of a kit: its path under the kit's directory (`/`-separated) and its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KitFile {
    /// Path under the kit's directory.
    pub path: String,
    /// Contents.
    pub text: String,
}

/// `[conformance.kit]` why a kit cannot be made: the case and reading whose reference trace or
/// starts cannot be made, and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{case} {reading}: {message}")]
pub struct KitError {
    /// The case.
    pub case: String,
    /// The reading.
    pub reading: String,
    /// What went wrong.
    pub message: String,
}

/// One case of a kit: the case and, per reading it runs in, the scene and reference trace.
struct Entry {
    case: Case,
    readings: Vec<(Reading, Option<(ValidScene, String)>)>,
}

/// `[conformance.kit]` the embedded suite (`cases`) as a kit. A case that has a trace (trace,
/// warn and hash) gets per reading its canonical scene (`READING.scene.toml`), the reference
/// trace (`READING.trace.jsonl`: the golden, or for a hash case this build's live trace while it
/// matches the golden hash) and the teacher-forced starts as a batch of changes
/// (`READING.starts.toml`, `[conformance.batch]`); every case its scene file (`scene.toml`).
/// Fails naming the case whose reference cannot be made.
pub fn export_suite(cases: &[&Case]) -> Result<Vec<KitFile>, KitError> {
    let mut entries = Vec::new();
    for case in cases {
        let readings: &[Reading] = if case.expect.per_reading() { &case.readings } else { &case.readings[..1] };
        let mut rs = Vec::new();
        for &reading in readings {
            if !matches!(case.expect, Expect::Trace | Expect::Warn | Expect::Hash) {
                rs.push((reading, None));
                continue;
            }
            let at = |message: String| KitError { case: case.name.clone(), reading: reading.as_str().to_string(), message };
            let scene = scene_for(case, reading).map_err(|e| at(e.to_string()))?;
            let name = golden_name(case, reading);
            let body = golden(&name).ok_or_else(|| at(format!("no golden golden/{name}.snap in this build")))?;
            let reference = if case.expect == Expect::Hash {
                let (t, summary) = trace_run(&scene).map_err(|e| at(e.to_string()))?;
                if hash_body(&t, &summary).trim_end() != body.trim_end() {
                    return Err(at("this build's own trace no longer matches its golden hash".to_string()));
                }
                t
            } else {
                body.trim_end().to_string() + "\n"
            };
            rs.push((reading, Some((scene, reference))));
        }
        entries.push(Entry { case: (*case).clone(), readings: rs });
    }
    kit(&entries, "the embedded suite".to_string())
}

/// `[conformance.kit]` `[conformance.random]` the scenes `random::generate(seed, i)` for i in
/// 0..n as a kit, each an `expect: trace` case in its own reading, its reference this build's
/// trace. A generated scene whose run stops early (the stream has a few) is left out, as
/// `--random` leaves it to the row that runs it.
pub fn export_random(n: u64, seed: u64) -> Result<Vec<KitFile>, KitError> {
    let mut entries = Vec::new();
    for i in 0..n {
        let g = random::generate(seed, i);
        let Some(reference) = random::trace_of(&g.scene) else { continue };
        let reading = g.scene.run.reading;
        let case = Case {
            name: g.name.clone(),
            about: g.about.clone(),
            clauses: vec!["conformance.random".to_string()],
            readings: vec![reading],
            expect: Expect::Trace,
            text: g.scene.to_toml(),
        };
        entries.push(Entry { case, readings: vec![(reading, Some((g.scene, reference)))] });
    }
    kit(&entries, format!("--random {n} --seed {seed}"))
}

/// The kit's files: every entry's, `rules.json`, `run.py`, then `manifest.json` holding the
/// SHA-256 of each of the others.
fn kit(entries: &[Entry], source: String) -> Result<Vec<KitFile>, KitError> {
    let mut files = Vec::new();
    let mut listed = Vec::new();
    for e in entries {
        let dir = format!("cases/{}", e.case.name);
        files.push(KitFile { path: format!("{dir}/scene.toml"), text: e.case.text.clone() });
        for (reading, traced) in &e.readings {
            let Some((scene, reference)) = traced else { continue };
            let r = reading.as_str();
            let at = |message: String| KitError { case: e.case.name.clone(), reading: r.to_string(), message };
            let decoded = trace::decode(reference).map_err(|err| at(format!("reference: {err}")))?;
            let starts: Vec<Start> = ReferenceStarts::new(&decoded, true).collect::<Result<_, _>>().map_err(|err| at(err.to_string()))?;
            files.push(KitFile { path: format!("{dir}/{r}.scene.toml"), text: scene.to_toml() });
            files.push(KitFile { path: format!("{dir}/{r}.trace.jsonl"), text: reference.clone() });
            files.push(KitFile { path: format!("{dir}/{r}.starts.toml"), text: scene.batch_to_toml(&starts) });
        }
        listed.push(json!({
            "name": e.case.name,
            "about": e.case.about,
            "clauses": e.case.clauses,
            "readings": e.case.readings.iter().map(|r| r.as_str()).collect::<Vec<_>>(),
            "expect": e.case.expect,
            "per_reading": e.case.expect.per_reading(),
        }));
    }
    files.push(KitFile { path: "rules.json".to_string(), text: rules() });
    files.push(KitFile { path: "run.py".to_string(), text: KIT_RUNNER.to_string() });
    let hashes: serde_json::Map<String, Value> = files.iter().map(|f| (f.path.clone(), Value::from(trace::hash(&f.text)))).collect();
    let manifest = json!({
        "kit": KIT_VERSION,
        "source": source,
        "spec_version": SPEC_VERSION,
        "chalk_version": env!("CARGO_PKG_VERSION"),
        "git_revision": GIT_REVISION,
        "golden_manifest_sha256": manifest_hash(),
        "cases": listed,
        "files": hashes,
    });
    files.push(KitFile { path: "manifest.json".to_string(), text: serde_json::to_string_pretty(&manifest).expect("JSON") + "\n" });
    Ok(files)
}

/// `[conformance.kit]` `[compare.tolerance]` the comparison as data: the record, header and
/// initial-state fields with their rules in walking order, and the default tolerances.
fn rules() -> String {
    let tolerances: serde_json::Map<String, Value> =
        Policy::default().float.iter().map(|(q, t)| (q.clone(), json!({ "atol": t.atol, "rtol": t.rtol }))).collect();
    let rule = |r| format!("{r:?}");
    let v = json!({
        "record_fields": RECORD_FIELDS.iter().map(|(f, r)| json!([f, rule(r)])).collect::<Vec<_>>(),
        "header_fields": HEADER_FIELDS.iter().map(|(f, q, r)| json!([f, q, rule(r)])).collect::<Vec<_>>(),
        "initial_fields": INITIAL_FIELDS.iter().map(|(f, q, r)| json!([f, q, rule(r)])).collect::<Vec<_>>(),
        "tolerances": tolerances,
    });
    serde_json::to_string_pretty(&v).expect("JSON") + "\n"
}
