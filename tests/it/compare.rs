//! `chalk compare` and its library: `[compare.tolerance]` `[compare.modes]` `[compare.clauses]`
//! `[scene.start]` `[trace.field_hash]` `[trace.ids]`.

use std::process::Command;

use chalk::trace::{self, Decoded};
use chalk::verify::compare::{self, Mode, Policy, PolicyError, Tolerance};
use chalk::verify::conformance;
use serde_json::Value;

/// A golden trace with some of everything: forces, bonds, recessions, marks, corrections.
fn reference() -> String {
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    conformance::trace_text(&conformance::scene_for(&case, chalk::model::Reading::Physical).unwrap()).unwrap()
}

fn decode(t: &str) -> Decoded {
    trace::decode(t).unwrap()
}

/// The text with record `step`'s `field` (component `k` of a 3-array, or the value) replaced.
fn perturbed(text: &str, step: u64, field: &str, k: Option<usize>, f: impl Fn(f64) -> f64) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut r: Value = serde_json::from_str(&lines[step as usize]).unwrap();
    assert_eq!(r["step"].as_u64(), Some(step));
    let slot = match k {
        Some(k) => &mut r[field][k],
        None => &mut r[field],
    };
    *slot = Value::from(f(slot.as_f64().unwrap()));
    lines[step as usize] = serde_json::to_string(&r).unwrap();
    lines.join("\n") + "\n"
}

/// `[compare.tolerance]`: for every float quantity, a change just inside `atol + rtol * max` is
/// accepted and one just outside is named by step, field and component. The expected verdicts
/// come from the tolerance formula, not from running compare.
#[test]
fn perturbations_inside_and_outside_tolerance_are_told_apart() {
    let text = reference();
    let r = decode(&text);
    let policy = Policy::default();
    let step = 7;
    for (field, k) in [("center", 0), ("velocity", 0), ("f_applied", 0), ("f_gravity", 2), ("f_normal", 2), ("f_friction", 0), ("f_net", 2)]
    {
        let a = r.records[step as usize - 1][field][k].as_f64().unwrap();
        let t = policy.float[field];
        let allowed = t.atol + t.rtol * a.abs();
        // inside: 0.9 of the allowance; outside: 1.1 of it (to first order in rtol)
        let inside = perturbed(&text, step, field, Some(k), |x| x + 0.9 * allowed);
        let c = compare::compare(&r, &decode(&inside), &policy, Mode::Trajectory);
        assert!(c.passed(), "{field}: a change of 0.9 x tolerance must pass: {:?}", c.first);
        assert!(c.stats[field].max_abs_err > 0.0, "{field}: the change was seen");
        let outside = perturbed(&text, step, field, Some(k), |x| x + 1.1 * allowed);
        let c = compare::compare(&r, &decode(&outside), &policy, Mode::Trajectory);
        let d = c.first.expect("1.1 x tolerance must diverge");
        assert_eq!((d.step, d.field.as_str(), d.entity.as_str()), (step, field, ["x", "y", "z"][k]), "{field}");
        assert_eq!(c.divergent_steps, 1);
        assert!(d.ulps.unwrap() > 0);
    }
}

/// `[compare.tolerance]` `[trace.ids]`: counts and id lists are exact; a mark is named by its
/// index and id.
#[test]
fn counts_ids_and_marks_are_named() {
    let text = reference();
    let r = decode(&text);
    let step = r.records.iter().position(|x| !x["receded"].as_array().unwrap().is_empty()).unwrap() as u64 + 1;
    let c = compare::compare(&r, &decode(&perturbed(&text, step, "contacts", None, |x| x + 1.0)), &Policy::default(), Mode::Trajectory);
    let d = c.first.unwrap();
    assert_eq!((d.step, d.field.as_str()), (step, "contacts"));
    // swap the first receded id for another: the list differs at index 0
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut rec: Value = serde_json::from_str(&lines[step as usize]).unwrap();
    let id = rec["receded"][0].as_u64().unwrap();
    rec["receded"][0] = Value::from(id + 1);
    lines[step as usize] = serde_json::to_string(&rec).unwrap();
    let c = compare::compare(&r, &decode(&(lines.join("\n") + "\n")), &Policy::default(), Mode::Trajectory);
    let d = c.first.unwrap();
    assert_eq!((d.step, d.field.as_str(), d.entity.as_str()), (step, "receded", "[0]"));
    assert_eq!(d.reference, id.to_string());
    // an id list that is not a list (an implementation's `"receded": 7`) differs as a whole
    rec["receded"] = Value::from(7);
    lines[step as usize] = serde_json::to_string(&rec).unwrap();
    let c = compare::compare(&r, &decode(&(lines.join("\n") + "\n")), &Policy::default(), Mode::Trajectory);
    let d = c.first.unwrap();
    assert_eq!((d.step, d.field.as_str(), d.entity.as_str(), d.other.as_str()), (step, "receded", "list", "7"));
    assert!(d.reference.starts_with('['), "{}", d.reference);
    // a mark's y beyond tolerance
    let mut rec: Value = serde_json::from_str(text.lines().nth(step as usize).unwrap()).unwrap();
    rec["marks"][0][1] = Value::from(rec["marks"][0][1].as_f64().unwrap() + 1e-6);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[step as usize] = serde_json::to_string(&rec).unwrap();
    let c = compare::compare(&r, &decode(&(lines.join("\n") + "\n")), &Policy::default(), Mode::Trajectory);
    let d = c.first.unwrap();
    assert_eq!((d.field.as_str(), d.entity.as_str()), ("marks", format!("mark 0 (id {id}) y").as_str()));
    assert_eq!(compare::clauses_of("marks"), &["board.mark"]);
}

/// `[compare.tolerance]` the formula, NaN and ulps.
#[test]
fn tolerance_formula_and_ulps() {
    let t = Tolerance { atol: 1e-12, rtol: 1e-9 };
    assert!(t.accepts(1.0, 1.0 + 0.9e-9));
    assert!(!t.accepts(1.0, 1.0 + 1.1e-9 + 1e-12));
    assert!(t.accepts(0.0, 0.9e-12));
    assert!(!t.accepts(0.0, 1.1e-12));
    assert!(t.accepts(f64::NAN, f64::NAN));
    assert!(!t.accepts(f64::NAN, 0.0));
    assert_eq!(compare::ulps(1.0, 1.0f64.next_up()), 1);
    assert_eq!(compare::ulps(-0.0, 0.0), 0);
    assert_eq!(compare::ulps(-f64::from_bits(1), f64::from_bits(1)), 2);
    assert_eq!(compare::ulps(f64::NAN, f64::NAN), 0);
    assert_eq!((compare::ulps(f64::NAN, 1.0), compare::ulps(1.0, f64::NAN)), (u64::MAX, u64::MAX));
}

/// The text with its header's `key` set to `value`.
fn with_header(text: &str, key: &str, value: Value) -> String {
    let (header, rest) = text.split_once('\n').unwrap();
    let mut h: Value = serde_json::from_str(header).unwrap();
    h[key] = value;
    serde_json::to_string(&h).unwrap() + "\n" + rest
}

/// `[compare.modes]` `[trace.field_hash]`: what the header cannot compare is a note, not a
/// divergence: a trace without a field hash (the fields are then not compared directly), seeds
/// that differ; a record only the other trace has is a divergence at its step.
#[test]
fn header_notes_and_a_record_only_the_other_has() {
    let text = reference();
    let r = decode(&text);
    let c = compare::compare(&r, &decode(&with_header(&text, "field_hash", Value::from(""))), &Policy::default(), Mode::Trajectory);
    assert!(c.passed() && c.notes == ["a trace has no field_hash: the particle fields were not compared directly"], "{:?}", c.notes);
    assert!(compare::compare(&r, &r, &Policy::default(), Mode::Trajectory).notes.is_empty());
    let seed = r.header.seed;
    let c = compare::compare(&r, &decode(&with_header(&text, "seed", Value::from(seed + 1))), &Policy::default(), Mode::Trajectory);
    assert!(c.notes.contains(&format!("seeds differ: {seed} vs {}", seed + 1)), "{:?}", c.notes);
    // one more record, after the last
    let last = text.lines().last().unwrap();
    let mut extra: Value = serde_json::from_str(last).unwrap();
    let end = extra["step"].as_u64().unwrap() + 1;
    extra["step"] = Value::from(end);
    let longer = text.clone() + &serde_json::to_string(&extra).unwrap() + "\n";
    let c = compare::compare(&r, &decode(&longer), &Policy::default(), Mode::Trajectory);
    let d = c.first.as_ref().expect("an extra record diverges");
    assert_eq!(
        (d.step, d.field.as_str(), d.reference.as_str(), d.other.as_str()),
        (end, "records", "(missing)", &*format!("\"step {end}\"")),
        "{d:?}"
    );
}

/// `[compare.modes]` the step-mode report lists the first divergence and the next nine, one
/// line each; the trajectory report only the first.
#[test]
fn the_step_report_lists_ten_divergences() {
    let text = reference();
    let mut bad = text.clone();
    for step in 1..=12 {
        bad = perturbed(&bad, step, "f_net", Some(0), |x| x * 1.01 + 1.0);
    }
    let (r, b) = (decode(&text), decode(&bad));
    let out = compare::render(&compare::compare(&r, &b, &Policy::default(), Mode::Step));
    assert!(out.contains("first divergence: step 1, f_net x:"), "{out}");
    for step in 2..=10 {
        assert!(out.contains(&format!("\n  step {step}: f_net x: reference ")), "step {step}: {out}");
    }
    assert!(!out.contains("\n  step 11: ") && out.contains("divergent steps: 12\n"), "{out}");
    let out = compare::render(&compare::compare(&r, &b, &Policy::default(), Mode::Trajectory));
    assert!(!out.contains("\n  step 2: "), "{out}");
}

/// `[compare.tolerance]` an infinite difference is never within tolerance, whatever `rtol`
/// (before the fix `1.0` against `inf` passed: `inf <= atol + rtol * inf`); equal infinities
/// agree, as both NaN do; NaN agrees with nothing else.
#[test]
fn infinities_agree_only_with_themselves() {
    let (inf, nan) = (f64::INFINITY, f64::NAN);
    for t in [Tolerance { atol: 1e-12, rtol: 1e-9 }, Tolerance { atol: 0.0, rtol: 1e-12 }, Tolerance { atol: 1.0, rtol: 1.0 }] {
        // an infinity against a number
        for x in [0.0, 1.0, -1.0, f64::MAX, f64::MIN] {
            assert!(!t.accepts(x, inf) && !t.accepts(inf, x), "{t:?}: {x} against inf");
            assert!(!t.accepts(x, -inf) && !t.accepts(-inf, x), "{t:?}: {x} against -inf");
        }
        // equal and opposite infinities
        assert!(t.accepts(inf, inf) && t.accepts(-inf, -inf), "{t:?}");
        assert!(!t.accepts(-inf, inf) && !t.accepts(inf, -inf), "{t:?}");
        // NaN
        assert!(t.accepts(nan, nan), "{t:?}");
        for x in [0.0, 1.0, inf, -inf] {
            assert!(!t.accepts(nan, x) && !t.accepts(x, nan), "{t:?}: NaN against {x}");
        }
    }
    // the infinite threshold of a huge rtol still covers every finite difference
    assert!(Tolerance { atol: 0.0, rtol: 1e300 }.accepts(1e10, 2e10));
}

/// `[compare.tolerance]` a tolerance override is a typed error naming the quantity and what is
/// allowed, with the message `--tol` prints.
#[test]
fn tolerance_overrides_are_checked() {
    let mut p = Policy::default();
    assert!(p.set_from_str("center=1e-6,0").is_ok());
    assert_eq!(p.float["center"], Tolerance { atol: 1e-6, rtol: 0.0 });
    let e = p.set_from_str("centre=1,1").unwrap_err();
    assert_eq!(e, PolicyError::UnknownQuantity { quantity: "centre".into() });
    assert_eq!(
        e.to_string(),
        "no float quantity \"centre\"; allowed: all, t, center, velocity, f_applied, f_gravity, f_normal, f_friction, f_net, marks, hand, work, e1, e2, axis, omega, tip_offset, mass_kg, timestep_s"
    );
    let e = p.set_from_str("center=-1,0").unwrap_err();
    assert_eq!(e, PolicyError::Invalid { quantity: "center".into(), tolerance: Tolerance { atol: -1.0, rtol: 0.0 } });
    assert_eq!(e.to_string(), "tolerance for center: atol and rtol must be finite and >= 0; got -1, 0");
    assert!(matches!(p.set("all", Tolerance { atol: 0.0, rtol: f64::INFINITY }), Err(PolicyError::Invalid { .. })));
    for bad in ["center", "center=1", "center=x,1", "=,"] {
        let e = p.set_from_str(bad).unwrap_err();
        assert_eq!(e, PolicyError::Syntax { text: bad.into() });
        assert_eq!(e.to_string(), format!("--tol {bad:?}: expected QUANTITY=ATOL,RTOL, e.g. center=1e-12,1e-9"));
    }
    assert_eq!(p.float["center"], Tolerance { atol: 1e-6, rtol: 0.0 }, "a refused override changes nothing");
    assert!(p.set("all", Tolerance { atol: 1.0, rtol: 0.0 }).is_ok());
    assert!(p.float.values().all(|t| *t == Tolerance { atol: 1.0, rtol: 0.0 }));
}

/// The field names of a JSON object, in order.
fn keys(v: &Value) -> Vec<String> {
    v.as_object().expect("an object").keys().cloned().collect()
}

/// `[compare.tolerance]` `[compare.clauses]` `[trace.schema]` the oracle judges every field a
/// record has: each field `StepRecord` serialises is in `RECORD_FIELDS` and the other way round;
/// each float field has a tolerance and each quantity compare can name has clauses, and every
/// tolerance and every clause entry belongs to a quantity compare names. The same for the
/// header: each field `Header` serialises is compared or listed as deliberately not.
#[test]
fn every_trace_field_is_compared_and_charged() {
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let scene = conformance::scene_for(&case, chalk::model::Reading::Physical).unwrap();
    let mut sim = chalk::Simulation::new(&scene).unwrap();
    let record = serde_json::to_value(sim.step().unwrap()).unwrap();
    let mut fields = keys(&record);
    // the optional fields: a hand's target, the wear reading's work, a fracture run's break
    let writing = chalk::Scene::from_toml_str(
        "[chalk]\ncenter_m = [0.0, 0.0, 0.03724]\naxis = [0.5, 0.0, -0.8660254037844386]\n[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n[fracture]\n[run]\ntimestep_s = 0.0005\nreading = \"wear\"\n",
    )
    .unwrap();
    let mut w = chalk::Simulation::new(&writing).unwrap();
    let wear_record = serde_json::to_value(w.step().unwrap()).unwrap();
    for f in keys(&wear_record) {
        if !fields.contains(&f) {
            fields.push(f);
        }
    }
    let mut table: Vec<String> = compare::RECORD_FIELDS.iter().map(|(f, _)| f.to_string()).collect();
    fields.sort();
    table.sort();
    assert_eq!(table, fields, "RECORD_FIELDS (left) against the fields StepRecord serialises (right), each once");

    let floats: Vec<&str> = compare::FLOAT_QUANTITIES.iter().map(|q| q.0).collect();
    let quantities = compare::quantities();
    for (field, rule) in compare::RECORD_FIELDS {
        assert_eq!(rule.is_float(), floats.contains(field), "{field} ({rule:?}): a float field has a tolerance, and only a float field");
    }
    for (field, quantity, rule) in compare::HEADER_FIELDS.iter().chain(compare::INITIAL_FIELDS) {
        assert_eq!(rule.is_float(), floats.contains(quantity), "header {field} ({rule:?}) as {quantity}");
    }
    for q in &quantities {
        assert!(!compare::clauses_of(q).is_empty(), "a divergence in {q} is charged to no clause (QUANTITY_CLAUSES)");
    }
    for (q, _) in compare::QUANTITY_CLAUSES {
        assert!(quantities.contains(q), "QUANTITY_CLAUSES charges {q}, which compare never names");
    }
    for q in &floats {
        assert!(quantities.contains(q), "FLOAT_QUANTITIES has a tolerance for {q}, which compare never names");
    }

    // the header and its initial state
    let header = serde_json::to_value(sim.header()).unwrap();
    let not_compared: Vec<&str> = compare::NOT_COMPARED.iter().map(|(f, _)| *f).collect();
    let judged = |path: &str| not_compared.contains(&path);
    for field in keys(&header) {
        let compared =
            compare::HEADER_FIELDS.iter().any(|(f, _, _)| *f == field) || [compare::FIELD_HASH, compare::INITIAL].contains(&field.as_str());
        assert!(compared != judged(&field), "header field {field}: compared, or listed in NOT_COMPARED (exactly one)");
    }
    for field in keys(&header[compare::INITIAL]) {
        let compared = compare::INITIAL_FIELDS.iter().any(|(f, _, _)| *f == field);
        assert!(compared != judged(&format!("initial.{field}")), "initial.{field}: compared, or listed in NOT_COMPARED (exactly one)");
    }
    for path in not_compared {
        let found = match path.strip_prefix("initial.") {
            Some(f) => header[compare::INITIAL].get(f).is_some(),
            None => header.get(path).is_some(),
        };
        assert!(found, "NOT_COMPARED lists {path}, which the header does not have");
    }
}

/// A trace's text with its header's `scene_hash` replaced.
fn with_scene_hash(text: &str, hash: &str) -> String {
    let (header, rest) = text.split_once('\n').unwrap();
    let mut h: Value = serde_json::from_str(header).unwrap();
    h["scene_hash"] = Value::from(hash);
    serde_json::to_string(&h).unwrap() + "\n" + rest
}

/// A scene hash that is not ASCII, with a character across byte 12 (where the note used to cut
/// it); the note shows its first 12 characters, `0ééééééééééé`.
const ODD_HASH: &str = "0éééééééééééééé";

/// `[compare.modes]` a scene hash is untrusted text: one that is not ASCII gives the note (cut
/// at a character) and the normal verdict, never a panic; through the library and `chalk
/// compare` (exit 0, as the traces agree).
#[test]
fn a_non_ascii_scene_hash_is_a_note_not_a_panic() {
    let text = reference();
    let odd = with_scene_hash(&text, ODD_HASH);
    let c = compare::compare(&decode(&text), &decode(&odd), &Policy::default(), Mode::Trajectory);
    assert!(c.passed(), "{:?}", c.first);
    let ours = &decode(&text).header.scene_hash[..12];
    assert!(c.notes.iter().any(|n| n.starts_with(&format!("scene hashes differ ({ours} vs 0ééééééééééé)"))), "{:?}", c.notes);
    let c = compare::compare(&decode(&odd), &decode(&with_scene_hash(&text, "€")), &Policy::default(), Mode::Step);
    assert!(c.passed() && c.notes.iter().any(|n| n.starts_with("scene hashes differ (0ééééééééééé vs €)")), "{:?}", c.notes);

    let dir = std::env::temp_dir().join(format!("chalk-compare-hash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("a.jsonl"), &text).unwrap();
    std::fs::write(dir.join("odd.jsonl"), &odd).unwrap();
    for args in [
        &["compare", "a.jsonl", "odd.jsonl"][..],
        &["compare", "odd.jsonl", "a.jsonl", "--json"],
        &["compare", "a.jsonl", "odd.jsonl", "--mode", "step"],
    ] {
        let o = chalk_cmd().args(args).current_dir(&dir).output().unwrap();
        let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert_eq!(o.status.code(), Some(0), "{args:?}: {out}{err}");
        assert!(out.contains("0ééééééééééé") && !err.contains("panicked"), "{args:?}: {out}{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[compare.modes]` `[scene.start]`: teacher forcing our own trace gives it back byte for byte
/// (so resuming from a recorded state loses nothing); in step mode every divergent step is
/// listed, in trajectory mode the first is the finding.
#[test]
fn teacher_forcing_reproduces_our_trace_and_step_mode_lists_every_step() {
    let text = reference();
    let r = decode(&text);
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let scene = conformance::scene_for(&case, chalk::model::Reading::Physical).unwrap();
    assert_eq!(conformance::forced_text(&scene, &r).unwrap(), text);
    let bad = perturbed(&perturbed(&text, 3, "f_net", Some(0), |x| x * 1.01), 9, "velocity", Some(2), |x| x + 1.0);
    let c = compare::compare(&r, &decode(&bad), &Policy::default(), Mode::Step);
    assert_eq!(c.divergent_steps, 2);
    assert_eq!(c.divergences.iter().map(|d| (d.step, d.field.as_str())).collect::<Vec<_>>(), vec![(3, "f_net"), (9, "velocity")]);
    let mut q = c.diverged_quantities();
    q.sort();
    assert_eq!(q, vec!["f_net", "velocity"]);
}

/// `[scene.start]`: a run resumed from the state a trace records after step k gives exactly the
/// rest of the uninterrupted run; a start that does not fit the field is an error naming the key.
#[test]
fn a_resumed_run_continues_the_original_exactly() {
    let text = reference();
    let r = decode(&text);
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let scene = conformance::scene_for(&case, chalk::model::Reading::Physical).unwrap();
    let starts = chalk::verify::teacher::reference_starts(&r).unwrap();
    let k = starts.iter().position(|s| !s.receded.is_empty() && !s.flagged.is_empty()).expect("a state with flags and recessions");
    let mut st = starts[k].clone();
    st.steps = None;
    let s = scene.edit(|s| s.start = Some(st.clone())).unwrap();
    let toml = s.to_toml();
    let back = chalk::Scene::from_toml_str(&toml).expect("a [start] scene round-trips through TOML");
    assert_eq!(back, s);
    let resumed = conformance::trace_text(&back).unwrap();
    let tail: Vec<&str> = text.lines().skip(1 + k).collect();
    assert_eq!(resumed.lines().skip(1).collect::<Vec<_>>(), tail);
    // bad starts
    let bad = s.edit(|b| b.start.as_mut().unwrap().flagged = vec![100_000]).unwrap();
    let e = chalk::Simulation::new(&bad).err().unwrap().to_string();
    assert!(e.contains("start.flagged[0] = 100000") && e.contains("allowed 0..="), "{e}");
    let e = chalk::Scene::from_toml_str("[start]\nstep = 1\n").unwrap_err().to_string();
    assert!(e.contains("start.center_m") && e.contains("required"), "{e}");
    let e = chalk::Scene::from_toml_str("[start]\nstep = 50\ncenter_m = [0.0, 0.0, 1.0]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("start.step") && e.contains("less than the run's steps, 50"), "{e}");
}

/// `[trace.field_hash]`: the header's field hash follows the particles, and differs with them.
#[test]
fn field_hash_tracks_the_field() {
    let a = chalk::Scene::from_toml_str("[chalk]\nrepresentation = \"uniform\"\nparticles = 50\n").unwrap();
    let b = a.edit(|b| b.run.seed = 2).unwrap();
    let h = |s: &chalk::model::ValidScene| chalk::Simulation::new(s).unwrap().header().field_hash;
    assert_eq!(h(&a).len(), 64);
    assert_eq!(h(&a), h(&a.clone()));
    assert_ne!(h(&a), h(&b));
    // independent recomputation from the field
    let sim = chalk::Simulation::new(&a).unwrap();
    assert_eq!(chalk::field_hash(sim.field()), h(&a));
}

fn chalk_cmd() -> Command {
    Command::new(env!("CARGO_BIN_EXE_chalk"))
}

/// `[compare.modes]` the command: exit 0 within tolerance, 1 diverged (naming step and field),
/// 2 unreadable.
#[test]
fn compare_command_exit_codes() {
    let dir = std::env::temp_dir().join(format!("chalk-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = reference();
    std::fs::write(dir.join("a.jsonl"), &text).unwrap();
    std::fs::write(dir.join("b.jsonl"), perturbed(&text, 12, "f_friction", Some(0), |x| x * 1.001 + 1e-9)).unwrap();
    std::fs::write(dir.join("junk.jsonl"), "not a trace\n").unwrap();
    let run = |args: &[&str]| chalk_cmd().args(args).current_dir(&dir).output().unwrap();
    let o = run(&["compare", "a.jsonl", "a.jsonl"]);
    assert_eq!(o.status.code(), Some(0));
    let o = run(&["compare", "a.jsonl", "b.jsonl"]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("first divergence: step 12, f_friction x"), "{out}");
    let o = run(&["compare", "a.jsonl", "b.jsonl", "--tol", "f_friction=1,0"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    let o = run(&["compare", "a.jsonl", "junk.jsonl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("junk.jsonl: line 1"));
    let o = run(&["compare", "a.jsonl", "b.jsonl", "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["first"]["step"], 12);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.golden]` a golden snapshot file reads as the trace it holds, so `chalk compare`
/// takes `golden/*.snap` directly; line numbers in errors stay the file's.
#[test]
fn golden_snapshot_files_compare_as_traces() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/golden/pushout-physical.snap");
    let snap = std::fs::read_to_string(path).unwrap();
    let d = trace::decode(&snap).expect("a snapshot decodes");
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "pushout").unwrap();
    let ours = conformance::trace_text(&conformance::scene_for(&case, chalk::model::Reading::Physical).unwrap()).unwrap();
    assert!(compare::compare(&decode(&ours), &d, &Policy::default(), Mode::Trajectory).passed());
    assert_eq!(d.records.len(), decode(&ours).records.len());
    let o = chalk_cmd().args(["compare", path, path]).output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let broken = snap.replacen("{\"step\":3,", "{\"step\":3,,", 1);
    let e = trace::decode(&broken).unwrap_err();
    let line = snap.lines().position(|l| l.starts_with("{\"step\":3,")).unwrap() + 1;
    assert!(e.to_string().starts_with(&format!("line {line}:")), "{e}");
}

/// `[conformance.report]` `[compare.clauses]` a row's largest error is the quantity with the
/// largest `|a - b| / (atol + rtol)` of its own tolerance, not the largest `|a - b|` (a quantity
/// whose tolerance is widened drops behind one with a smaller error); a row that
/// diverges is a FAIL charged to the diverging quantity's clauses, with the step, field, both
/// values and the count of divergent steps in its reason.
#[test]
fn a_rows_largest_error_and_its_charge() {
    let text = reference();
    let r = decode(&text);
    let policy = Policy::default();
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let reading = chalk::model::Reading::Physical;
    let allowance = |field: &str, step: usize, k: usize| {
        let t = policy.float[field];
        (t.atol + t.rtol * r.records[step - 1][field][k].as_f64().unwrap().abs(), t)
    };
    let (a_n, t_n) = allowance("f_normal", 5, 2);
    let (a_c, _) = allowance("center", 3, 2);
    let both = perturbed(&perturbed(&text, 5, "f_normal", Some(2), |x| x + 0.5 * a_n), 3, "center", Some(2), |x| x + 0.1 * a_c);
    let c = compare::compare(&r, &decode(&both), &policy, Mode::Trajectory);
    let row = conformance::from_comparison(&case, reading, &c);
    assert_eq!(row.status, conformance::Status::Pass);
    assert_eq!(row.reason, format!("{} records within tolerance", r.records.len()));
    let (q, err, at) = row.max_error.clone().unwrap();
    assert_eq!(q, "f_normal");
    assert!((err - 0.5 * a_n).abs() <= 1e-3 * a_n, "{err} against {}", 0.5 * a_n);
    assert!(at.contains('5'), "{at}");
    assert_eq!(row.tolerance, Some(t_n));
    assert!(row.charged.is_empty() && row.first_divergence.is_none());
    // outside: FAIL, charged to f_normal's clauses only, in order and once each
    let out = perturbed(&text, 5, "f_normal", Some(2), |x| x + 3.0 * a_n);
    let c = compare::compare(&r, &decode(&out), &policy, Mode::Trajectory);
    let row = conformance::from_comparison(&case, reading, &c);
    assert_eq!(row.status, conformance::Status::Fail);
    let mut want: Vec<String> = compare::clauses_of("f_normal").iter().map(|s| s.to_string()).collect();
    want.sort();
    want.dedup();
    assert_eq!(row.charged, want);
    assert!(row.reason.starts_with("step 5 f_normal z: reference ") && row.reason.ends_with("(1 divergent steps)"), "{}", row.reason);
    // step mode charges every diverging quantity, trajectory mode those of the first step
    let two = perturbed(&perturbed(&text, 5, "f_normal", Some(2), |x| x + 3.0 * a_n), 9, "velocity", Some(0), |x| x + 1.0);
    let step_row = conformance::from_comparison(&case, reading, &compare::compare(&r, &decode(&two), &policy, Mode::Step));
    let traj_row = conformance::from_comparison(&case, reading, &compare::compare(&r, &decode(&two), &policy, Mode::Trajectory));
    assert!(step_row.charged.contains(&"step.integrate".to_string()), "{:?}", step_row.charged);
    assert!(!traj_row.charged.contains(&"step.integrate".to_string()), "{:?}", traj_row.charged);
    // with f_normal's tolerance widened 1e5-fold, its larger |a - b| over (atol + rtol) is below
    // center's smaller one over center's: the row names center
    let mut wide = Policy::default();
    wide.set("f_normal", Tolerance { atol: t_n.atol * 1e5, rtol: t_n.rtol * 1e5 }).unwrap();
    let (a_c, t_c) = allowance("center", 3, 2);
    let mixed = perturbed(&perturbed(&text, 5, "f_normal", Some(2), |x| x + 100.0 * a_n), 3, "center", Some(2), |x| x + 0.9 * a_c);
    let c = compare::compare(&r, &decode(&mixed), &wide, Mode::Trajectory);
    let row = conformance::from_comparison(&case, reading, &c);
    assert_eq!(row.status, conformance::Status::Pass);
    assert!(c.stats["f_normal"].max_abs_err > 10.0 * c.stats["center"].max_abs_err, "the larger absolute error is f_normal's");
    assert_eq!(row.max_error.as_ref().map(|m| m.0.as_str()), Some("center"));
    assert_eq!(row.tolerance, Some(t_c));
}

/// `[compare.modes]` `[wear.bond]` the starts teacher forcing builds from a wear-reading trace
/// carry each particle's work so far: record k's start holds, for every id, the last `work`
/// value the records before k gave it (zeros left out), and forcing the trace through itself
/// reproduces it.
#[test]
fn teacher_starts_carry_the_wear_readings_work() {
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "hand-lift").unwrap();
    let scene = conformance::scene_for(&case, chalk::model::Reading::Wear).unwrap();
    let text = conformance::trace_text(&scene).unwrap();
    let r = decode(&text);
    let starts = chalk::verify::teacher::reference_starts(&r).unwrap();
    assert_eq!(starts.len(), r.records.len());
    let mut work = std::collections::BTreeMap::new();
    let mut carried = 0;
    for (k, rec) in r.records.iter().enumerate() {
        let want: Vec<(u32, f64)> = work.iter().filter(|(_, j)| **j != 0.0).map(|(i, j)| (*i, *j)).collect();
        let got: Vec<(u32, f64)> = starts[k].work_ids.iter().copied().zip(starts[k].work_j.iter().copied()).collect();
        assert_eq!(got, want, "start {k}");
        carried += got.len();
        for p in rec["work"].as_array().map(Vec::as_slice).unwrap_or_default() {
            work.insert(p[0].as_u64().unwrap() as u32, p[1].as_f64().unwrap());
        }
    }
    assert!(carried > 100, "the scene carries work: {carried}");
    let forced = conformance::forced_text(&scene, &r).unwrap();
    let c = compare::compare(&r, &decode(&forced), &Policy::default(), Mode::Step);
    assert!(c.passed(), "{:?}", c.first);
}

/// `[compare.tolerance]` a value that is not a number in both traces (here one record's `t`,
/// null in both) is compared as text: it agrees, and it counts as one value compared, as each
/// number does (so the quantity's count is one per record).
#[test]
fn a_non_numeric_value_counts_as_compared() {
    let text = reference();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut r: Value = serde_json::from_str(&lines[5]).unwrap();
    r["t"] = Value::Null;
    lines[5] = serde_json::to_string(&r).unwrap();
    let nulled = lines.join("\n") + "\n";
    let (a, b) = (decode(&nulled), decode(&nulled));
    let c = compare::compare(&a, &b, &Policy::default(), Mode::Trajectory);
    assert!(c.passed(), "{:?}", c.first);
    assert_eq!(c.stats["t"].compared, a.records.len() as u64);
    assert_eq!(c.stats["t"].diverged, 0);
    // against the numbers it is a divergence named by step and field
    let c = compare::compare(&decode(&text), &b, &Policy::default(), Mode::Trajectory);
    let d = c.first.expect("null against a number diverges");
    assert_eq!((d.step, d.field.as_str()), (5, "t"));
}

/// `[compare.tolerance]` a quantity's largest error is placed at its first occurrence: two
/// records off by the same amount (x = 0 against x = 1 at steps 4 and 9) name the earlier one.
#[test]
fn the_largest_error_is_placed_at_its_first_step() {
    let text = reference();
    let set = |t: &str, v: f64| perturbed(&perturbed(t, 4, "center", Some(0), |_| v), 9, "center", Some(0), |_| v);
    let c = compare::compare(&decode(&set(&text, 0.0)), &decode(&set(&text, 1.0)), &Policy::default(), Mode::Trajectory);
    assert_eq!(c.stats["center"].max_abs_err, 1.0);
    assert_eq!(c.stats["center"].max_at, "step 4 x");
}

/// `[compare.tolerance]` an exact quantity, and a list of ids as a whole, counts one value
/// compared per record, as a float does (a trace against itself: every record's `collisions`,
/// `contacts`, `broken` and `receded`, none diverged).
#[test]
fn an_exact_quantity_counts_one_value_a_record() {
    let a = decode(&reference());
    let c = compare::compare(&a, &a, &Policy::default(), Mode::Trajectory);
    assert!(c.passed(), "{:?}", c.first);
    assert!(a.records.iter().all(|r| r["receded"].is_array() && r["broken"].is_array()), "every record lists its ids");
    for q in ["collisions", "contacts", "broken", "receded"] {
        assert_eq!((c.stats[q].compared, c.stats[q].diverged), (a.records.len() as u64, 0), "{q}");
    }
}

/// `[conformance.impl]` `[compare.clauses]`: an output that is not a trace, or a golden that does
/// not decode, is an ERROR row charged to the implementation clause, saying which; the status
/// names are the reports' words.
#[test]
fn an_output_that_is_not_a_trace_is_an_error_row() {
    let case = conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let reading = chalk::model::Reading::Physical;
    let text = reference();
    let judge = |r: &str, o: &str| conformance::judge_trace(&case, reading, r, o, &Policy::default(), Mode::Trajectory);
    let row = judge(&text, "not json\n");
    assert_eq!((row.status, row.charged.clone()), (conformance::Status::Error, vec![conformance::IMPL_CLAUSE.to_string()]));
    assert!(row.reason.starts_with("the implementation's output is not a trace: "), "{}", row.reason);
    let row = judge("{}\n", &text);
    assert_eq!(row.status, conformance::Status::Error);
    assert!(row.reason.starts_with("the golden trace does not decode: "), "{}", row.reason);
    assert_eq!(judge(&text, &text).status, conformance::Status::Pass);
    use conformance::Status::*;
    let names: Vec<&str> = [Pass, Fail, Error, Timeout, Skip].into_iter().map(conformance::Status::as_str).collect();
    assert_eq!(names, ["PASS", "FAIL", "ERROR", "TIMEOUT", "SKIP"]);
    for s in [Pass, Fail, Error, Timeout, Skip] {
        assert_eq!(serde_json::to_value(s).unwrap(), Value::from(s.as_str()), "the JSON form is the name");
    }
}

/// The paper's scene in the wear reading for 150 steps: every record but the first carries work.
fn long_wear_trace() -> String {
    let s = chalk::Scene::from_toml_str("[run]\nreading = \"wear\"\nduration_s = 3.0\n").unwrap();
    conformance::trace_text(&s).unwrap()
}

/// `[compare.clauses]` `[wear.bond]` a record whose work list lacks a pair diverges on the pairs
/// (not only on the pairs both lists have).
#[test]
fn a_missing_work_pair_diverges() {
    let text = long_wear_trace();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut r: Value = serde_json::from_str(&lines[20]).unwrap();
    let n = r["work"].as_array().unwrap().len();
    assert!(n > 1);
    r["work"].as_array_mut().unwrap().pop();
    lines[20] = serde_json::to_string(&r).unwrap();
    let short = lines.join("\n") + "\n";
    let c = compare::compare(&decode(&text), &decode(&short), &Policy::default(), Mode::Trajectory);
    let d = c.first.as_ref().expect("a pair fewer diverges");
    assert_eq!((d.step, d.field.as_str(), d.entity.as_str()), (20, "work", "pairs"), "{d:?}");
}

/// `[compare.modes]` step mode keeps the first `KEEP` divergent steps' divergences (one each)
/// and counts them all; the report's ulps column is the count of units in the last place.
#[test]
fn step_mode_keeps_the_first_hundred_divergences() {
    let text = long_wear_trace();
    let r = decode(&text);
    let steps = r.records.len() as u64;
    assert!(steps > compare::KEEP as u64);
    let mut bad = text.clone();
    for step in 1..=steps {
        bad = perturbed(&bad, step, "velocity", Some(0), |x| x + 1.0);
    }
    let c = compare::compare(&r, &decode(&bad), &Policy::default(), Mode::Step);
    assert_eq!((c.divergent_steps, c.divergences.len()), (steps, compare::KEEP));
    assert_eq!(c.divergences.last().unwrap().step, compare::KEEP as u64);
    let out = compare::render(&c);
    let row = out.lines().find(|l| l.starts_with("velocity ")).expect("a velocity row");
    let ulps = row.split_whitespace().nth(4).unwrap();
    assert!(ulps.parse::<u64>().is_ok_and(|u| u > 0), "{row}");
}

/// `[compare.modes]` a 3-vector with another length is compared as one value (the whole array
/// named, not a missing component); trajectory mode notes that later divergences may be
/// consequences only when there are later ones (two divergent steps, not one).
#[test]
fn a_short_vector_is_one_value_and_the_consequence_note_needs_two_steps() {
    let text = reference();
    let r = decode(&text);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut rec: Value = serde_json::from_str(&lines[5]).unwrap();
    rec["center"].as_array_mut().unwrap().pop();
    lines[5] = serde_json::to_string(&rec).unwrap();
    let short = lines.join("\n") + "\n";
    let c = compare::compare(&r, &decode(&short), &Policy::default(), Mode::Step);
    let d = c.divergences.iter().find(|d| d.field == "center").expect("the short center diverges");
    assert_eq!((d.step, d.entity.as_str(), d.abs_err), (5, "", None), "{d:?}");
    assert_eq!(d.other, serde_json::to_string(&rec["center"]).unwrap());
    let note = |c: &compare::Comparison| c.notes.iter().any(|n| n.starts_with("trajectory mode:"));
    let one = perturbed(&text, 4, "velocity", Some(0), |x| x + 1.0);
    let c = compare::compare(&r, &decode(&one), &Policy::default(), Mode::Trajectory);
    assert_eq!(c.divergent_steps, 1);
    assert!(!note(&c), "{:?}", c.notes);
    let two = perturbed(&one, 8, "velocity", Some(0), |x| x + 1.0);
    let c = compare::compare(&r, &decode(&two), &Policy::default(), Mode::Trajectory);
    assert!(c.divergent_steps >= 2 && note(&c), "{} steps: {:?}", c.divergent_steps, c.notes);
    assert!(!note(&compare::compare(&r, &decode(&two), &Policy::default(), Mode::Step)));
}
