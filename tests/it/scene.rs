//! Scene parsing and validation: `[scene.format]` `[scene.ranges]` `[scene.contradictions]`
//! `[scene.warnings]` `[run.steps]` `[trace.scene_hash]`.

use chalk::Scene;

fn errors(toml: &str) -> Vec<chalk::model::SceneError> {
    match Scene::from_toml_str(toml) {
        Ok(_) => panic!("expected an error for:\n{toml}"),
        Err(e) => e.0,
    }
}

fn one(toml: &str, key: &str, line: usize, column: usize, mentions: &str) {
    let errs = errors(toml);
    let e = errs.iter().find(|e| e.key == key).unwrap_or_else(|| panic!("no error for {key}: {errs:?}"));
    assert_eq!((e.line, e.column), (Some(line), Some(column)), "{e}");
    assert!(e.to_string().contains(mentions), "{e} should mention {mentions:?}");
}

/// `[scene.ranges]`: each error names the key, its line and column, and the allowed range.
#[test]
fn out_of_range_values_name_key_line_column_and_range() {
    one("[chalk]\nradius_m = -1.0\n", "chalk.radius_m", 2, 12, "(0, 1] m");
    one("[chalk]\nradius_m = nan\n", "chalk.radius_m", 2, 12, "finite");
    one("[chalk]\n\n  bond_force_n = inf\n", "chalk.bond_force_n", 3, 18, "[0, 1000000000000] N");
    one("[run]\ntimestep_s = 0.0\n", "run.timestep_s", 2, 14, "(0, 10] s");
    one("[chalk]\nsides = 2\n", "chalk.sides", 2, 9, "[3, 100000]");
    one("[chalk]\nsides = 3.5\n", "chalk.sides", 2, 9, "an integer");
    one("[run]\nreading = \"sideways\"\n", "run.reading", 2, 11, "\"literal\", \"physical\"");
    one("[chalk]\naxis = [0.0, 0.0, 0.0]\n", "chalk.axis", 2, 8, "zero vector");
    one("[board]\nnormal = [0.0, 1.0]\n", "board.normal", 2, 10, "3 finite numbers");
    one("[chalk]\ncenter_m = [0.0, nan, 0.0]\n", "chalk.center_m", 2, 18, "out of range");
    one("[motion]\napplied_force = [[0.0, 1.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0]]\n", "motion.applied_force", 2, 40, "strictly increase");
    one("[output]\ntrace = \"yes\"\n", "output.trace", 2, 9, "true or false");
}

/// `[scene.format]`: unknown keys and sections, wrong types and TOML syntax errors.
#[test]
fn unknown_keys_and_bad_syntax() {
    one("[chalk]\nradius = 0.1\n", "chalk.radius", 2, 1, "allowed keys in [chalk] are radius_m");
    one("[chalkboard]\nx = 1\n", "chalkboard", 1, 2, "unknown section");
    let e = &errors("[chalk]\nradius_m = = 3\n")[0];
    assert_eq!(e.key, "chalk.radius_m");
    assert_eq!(e.line, Some(2));
    assert!(e.message.contains("not valid TOML"));
    // the key of a bad line among others, in its section, with lines after it
    let e = &errors("[chalk]\nradius_m = 0.005\n[board]\nmu_static = = 3 # a note\nmu_kinetic = 0.2\n[run]\nseed = 1\n")[0];
    assert_eq!((e.key.as_str(), e.line), ("board.mu_static", Some(4)), "{e}");
    // a value line that ends with ']' (an array) is not a section header; a header with a
    // comment after it is one
    let e = &errors("[run]\nduration_s = 1.0\n[chalk]\ncenter_m = [0.0, 0.0, 0.05]\nradius_m = = 1\n")[0];
    assert_eq!((e.key.as_str(), e.line), ("chalk.radius_m", Some(5)), "{e}");
    let e = &errors("[chalk]\nradius_m = 0.005\n[run] # a note\nduration_s = = 1\n")[0];
    assert_eq!((e.key.as_str(), e.line), ("run.duration_s", Some(4)), "{e}");
    // a section written as an array of tables: only [[start]] may be one (a batch), and not here
    let e = errors("[[chalk]]\nradius_m = 0.005\n");
    assert!(e.iter().any(|e| e.key == "chalk" && e.message == "must be a table"), "{e:?}");
    // (and its tables are not read: the bad step is not reported as well)
    let e = errors("[[start]]\nstep = -1\n");
    assert!(e.len() == 1 && e[0].key == "start" && e[0].message.contains("is a batch ([conformance.batch])"), "{e:?}");
    // every error is reported, not just the first
    assert_eq!(errors("[chalk]\nradius_m = -1.0\nlength_m = -1.0\n").len(), 2);
    // integers are accepted where floats are expected
    assert_eq!(Scene::from_toml_str("[chalk]\ndensity_kg_m3 = 1500\n").unwrap().chalk.density_kg_m3, 1500.0);
}

/// `[scene.contradictions]`
#[test]
fn contradictions_name_the_key() {
    one("[chalk]\nradius_m = 0.001\nparticle_radius_m = 0.002\n", "chalk.particle_radius_m", 3, 21, "less than chalk.radius_m");
    one("[chalk]\ntip_spacing_m = 0.000001\n", "chalk.tip_spacing_m", 2, 17, "at most 5000000");
    one("[run]\ntimestep_s = 0.00000001\nduration_s = 10000000.0\n", "run.duration_s", 3, 14, "at most 100000000 steps");
    // a particle as wide as the stick is long (2 r = length exactly) is refused, a smaller one not
    one(
        "[chalk]\nlength_m = 0.002\nparticle_radius_m = 0.001\n",
        "chalk.particle_radius_m",
        3,
        21,
        "less than chalk.length_m / 2 = 0.001 m",
    );
    assert!(Scene::from_toml_str("[chalk]\nlength_m = 0.002\nparticle_radius_m = 0.00099\n").is_ok());
    // a particle as wide as the stick (r = radius exactly) is refused, the next float down not
    one("[chalk]\nradius_m = 0.003\nparticle_radius_m = 0.003\n", "chalk.particle_radius_m", 3, 21, "less than chalk.radius_m");
    let below = format!("[chalk]\nradius_m = 0.003\nparticle_radius_m = {:?}\nsides = 3\n", 0.003f64.next_down());
    assert!(Scene::from_toml_str(&below).is_ok());
}

/// `[scene.contradictions]` `[scene.start]` a `[start]`'s lists and step limit: one work value per
/// id, ids ascending, values above 0, and the start's step plus its steps within the run (50 steps: 3 + 47 is allowed, 3 + 48 is not).
#[test]
fn start_contradictions_name_the_key() {
    let start =
        |extra: &str| format!("[start]\nstep = 3\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\n{extra}");
    let key = |text: &str| errors(text).iter().map(|e| (e.key.clone(), e.to_string())).next().unwrap();
    let (k, msg) = key(&start("work_ids = [1, 2]\nwork_j = [0.5]\n"));
    assert_eq!(k, "start.work_j");
    assert!(msg.contains("one value per id of start.work_ids (2); got 1"), "{msg}");
    // the work a record leaves: ids ascending, each once, values above 0 (issue 34's [5, 3], [3, 3]
    // and 0.0, once copied into initial.work verbatim)
    for ids in ["[5, 3]", "[3, 3]"] {
        let (k, msg) = key(&start(&format!("work_ids = {ids}\nwork_j = [0.5, 0.5]\n")));
        assert_eq!(k, "start.work_ids", "{ids}");
        assert!(msg.contains("strictly ascending"), "{msg}");
    }
    let (k, msg) = key(&start("work_ids = [3]\nwork_j = [0.0]\n"));
    assert_eq!(k, "start.work_j");
    assert!(msg.contains("above 0") && msg.contains("value 0 is 0"), "{msg}");
    assert!(Scene::from_toml_str(&start("steps = 47\n")).is_ok());
    let (k, msg) = key(&start("steps = 48\n"));
    assert_eq!(k, "start.steps");
    assert!(msg.contains("at most the run's steps, 50; got 3 + 48"), "{msg}");
    let (k, _) = key(&start("").replace("step = 3", "step = 50"));
    assert_eq!(k, "start.step");
    assert!(Scene::from_toml_str(&start("").replace("step = 3", "step = 49")).is_ok());
}

/// `[scene.warnings]` `[run.steps]`
#[test]
fn warnings_and_steps() {
    let s = Scene::from_toml_str("[board]\nmu_static = 0.1\nmu_kinetic = 0.5\n[run]\nduration_s = 0.05\ntimestep_s = 0.02\n").unwrap();
    assert!(s.warnings().iter().any(|(k, _)| *k == "board.mu_static"));
    // equal coefficients are not warned about (static friction at least kinetic)
    let equal = Scene::from_toml_str("[board]\nmu_static = 0.5\nmu_kinetic = 0.5\n").unwrap();
    assert!(!equal.warnings().iter().any(|(k, _)| *k == "board.mu_static"), "{:?}", equal.warnings());
    assert_eq!(s.steps(), 3, "round(2.5) = 3");
    assert_eq!(Scene::paper().steps(), 50);
    // a run shorter than half a step has none, and says so; half a step rounds up to one
    let w = Scene::from_toml_str("[run]\nduration_s = 0.009\ntimestep_s = 0.02\n").unwrap();
    assert_eq!(w.steps(), 0);
    assert_eq!(w.warnings(), vec![("run.duration_s", "the run has zero steps".to_string())]);
    let one_step = Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.02\n").unwrap();
    assert_eq!((one_step.steps(), one_step.warnings()), (1, vec![]));
}

/// `[trace.scene_hash]`: the hash depends on every value and on nothing else.
#[test]
fn scene_hash_is_stable_and_sensitive() {
    let a = Scene::paper();
    let b = Scene::from_toml_str("# a comment\n[chalk]\nradius_m = 0.005\n").unwrap();
    assert_eq!(a.hash(), b.hash());
    let c = Scene::from_toml_str("[chalk]\nradius_m = 0.0050000001\n").unwrap();
    assert_ne!(a.hash(), c.hash());
    assert_eq!(a.hash().len(), 64);
}

/// The schema lists every field with its range and default.
#[test]
fn schema_covers_every_field() {
    let schema = Scene::json_schema();
    for f in chalk::model::fields() {
        let (s, k) = f.key.split_once('.').unwrap();
        let p = &schema["properties"][s]["properties"][k];
        assert!(p.is_object(), "{} missing from the schema", f.key);
        assert!(p["description"].as_str().unwrap().contains("Allowed"));
    }
}

/// A scene with every key set to a value that is not its default (and a `[start]` table).
const EVERY_KEY: &str = r#"
[chalk]
radius_m = 0.006
length_m = 0.07
density_kg_m3 = 1500.5
particle_radius_m = 0.00025
bond_force_n = 0.2
representation = "uniform"
sides = 17
tip_spacing_m = 0.0005
ring_spacing_m = 0.0007
particles = 1234
center_m = [0.001, -0.002, 0.05]
axis = [0.5, 0.0, -0.8660254037844386]
velocity_m_s = [0.01, 0.02, -0.03]
wear_energy_j_m3 = 2.5e8
layer_stiffness_pa_m = 3.0e10

[board]
point_m = [0.0, 0.0, 0.001]
normal = [0.0, 0.6, 0.8]
mu_static = 0.8
mu_kinetic = 0.5
roughness_m = 2.0e-6
roughness_length_m = 3.0e-4

[motion]
gravity_m_s2 = [0.0, 0.0, -9.8]

[hand]
strokes = [[[0.0, 0.0], [0.01, 0.02]], [[0.03, 0.0]]]
speed_m_s = 0.3
press_n = 2.0
frequency_hz = 40.0
damping_ratio = 0.8
lift_m = 0.003
torsion_n_m_rad = 0.5
torsion_damping_ratio = 0.7

[run]
timestep_s = 0.001
duration_s = 0.2
seed = 7
reading = "physical"
max_corrections_per_step = 99

[output]
trace = false
board_png = false
mesh = false
mesh_kernel = "float"
render = true

[start]
step = 3
center_m = [0.0, 0.0, 0.04]
velocity_m_s = [0.0, 0.0, -0.1]
contacts = 5
flagged = [1, 2]
receded = [3, 3]
steps = 4
work_ids = [2, 9]
work_j = [0.001, 0.0025]
"#;

/// The keys [`EVERY_KEY`] cannot hold in the physical reading: a turning stick's state, which
/// belongs to the wear reading with a hand (`[hand.turn]`).
const TURNING: &str = "[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n[run]\nreading = \"wear\"\n[start]\nstep = 3\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, -0.1]\ncontacts = 5\nflagged = []\nreceded = []\ne1 = [1.0, 0.0, 0.0]\ne2 = [0.0, 1.0, 0.0]\naxis = [0.0, 0.0, 1.0]\nomega_rad_s = [0.1, 0.0, -0.2]\ntip_offset_m = [0.0, 0.001, -0.04]\n";

/// The keys only a batch's later `[[start]]` holds: its changes (`[conformance.batch]`). The
/// round trip reads the batch and writes its second start back as a batch.
const CHANGES: &str = "[run]\nreading = \"wear\"\n[[start]]\nstep = 3\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, -0.1]\ncontacts = 5\n[[start]]\nstep = 4\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, -0.1]\ncontacts = 5\nreceded_new = [4, 4]\nwork_new_ids = [2, 7]\nwork_new_j = [0.0, 0.003]\n";

/// The keys [`EVERY_KEY`] cannot hold in the physical reading: the elastic stick that snaps,
/// the wear reading's (`[fracture.keys]`).
const FRACTURE: &str =
    "[run]\nreading = \"wear\"\n[fracture]\nyoung_modulus_pa = 4.5e9\nstrength_pa = 3.0e6\npoisson_ratio = 0.2\nheld_length_m = 0.02\n";

/// The keys [`EVERY_KEY`] cannot hold together with a hand: the applied force.
const APPLIED: &str = "[motion]\napplied_force = [[0.0, 0.25, 0.0, -0.5], [0.5, 0.3, 0.1, -0.6]]\n";

/// The value line of `key` (`section.name`) in a canonical TOML text.
fn value_of(toml: &str, key: &str) -> Option<String> {
    let (section, name) = key.split_once('.').unwrap();
    let mut current = "";
    for l in toml.lines() {
        // (a batch's [[start]] tables are its start sections)
        if let Some(s) = l.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = s.trim_matches(|c| c == '[' || c == ']');
        } else if current == section
            && let Some(v) = l.strip_prefix(&format!("{name} = "))
        {
            return Some(v.to_string());
        }
    }
    None
}

/// `[scene.format]`: every key, set to a value that is not its default, survives the canonical
/// TOML round trip, and the table of keys lists exactly the keys the file can hold.
#[test]
fn every_key_round_trips_with_a_non_default_value() {
    let defaults = Scene::paper().to_toml();
    let mut texts = Vec::new();
    for src in [EVERY_KEY, APPLIED, TURNING, FRACTURE] {
        let s = Scene::from_toml_str(src).unwrap_or_else(|e| panic!("{e}"));
        let text = s.to_toml();
        let back = Scene::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, s);
        assert_eq!(back.to_toml(), text, "the canonical text is a fixed point");
        texts.push((src, text));
    }
    let batch = Scene::batch_from_toml_str(CHANGES).unwrap_or_else(|e| panic!("{e}"));
    let starts: Vec<_> = batch.iter().map(|s| s.start.clone().unwrap()).collect();
    let text = batch[0].batch_to_toml(&starts);
    assert_eq!(Scene::batch_from_toml_str(&text).unwrap(), batch);
    texts.push((CHANGES, text.replace("[[start]]", "[start]")));
    for f in chalk::model::fields() {
        let set = texts.iter().find(|(src, _)| value_of(src, f.key).is_some());
        let (_, text) = set.unwrap_or_else(|| panic!("{} is not set by a test scene", f.key));
        let v = value_of(text, f.key).unwrap_or_else(|| panic!("{} is not written out", f.key));
        assert_ne!(Some(v), value_of(&defaults, f.key), "{} is at its default in the test scene", f.key);
    }
    // and nothing is written that the table does not list
    let keys = chalk::model::fields();
    let mut section = String::new();
    for l in texts.iter().flat_map(|t| t.1.lines()).filter(|l| !l.is_empty()) {
        match l.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            Some(s) => section = s.to_string(),
            None => {
                let name = l.split(" = ").next().unwrap();
                assert!(keys.iter().any(|f| f.key == format!("{section}.{name}")), "{section}.{name} is not in the table");
            }
        }
    }
}

/// `[scene.ranges]` `[scene.contradictions]`: a scene built in code is checked against the same
/// ranges and contradictions as a parsed one, without a trip through TOML; the error names the
/// key and the range.
#[test]
fn a_scene_built_in_code_is_validated() {
    let bad = |change: fn(&mut chalk::Scene)| -> String {
        let mut s = Scene::paper().to_scene();
        change(&mut s);
        s.validate().expect_err("invalid").to_string()
    };
    assert!(bad(|s| s.chalk.radius_m = -1.0).contains("chalk.radius_m: must be a finite number in (0, 1] m; got -1"));
    assert!(bad(|s| s.chalk.density_kg_m3 = f64::NAN).contains("chalk.density_kg_m3"));
    assert!(bad(|s| s.chalk.center_m = [0.0, f64::INFINITY, 0.0]).contains("chalk.center_m: must be an array of 3 finite numbers"));
    assert!(bad(|s| s.chalk.sides = 2).contains("chalk.sides: must be an integer in [3, 100000]; got 2"));
    // the step reads keyframe 0: a scene with none is refused, not run into a panic
    assert!(bad(|s| s.motion.applied_force.clear()).contains("motion.applied_force"));
    assert!(bad(|s| s.motion.applied_force = vec![[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]).contains("strictly increase"));
    assert!(bad(|s| s.chalk.particle_radius_m = 0.01).contains("must be less than chalk.radius_m"));
    // a hostile [start]: steps that overflow are an error, not a panic
    let st = chalk::model::Start { steps: Some(u64::MAX), ..with_start_work(&[]) };
    let e = Scene::paper().edit(|s| s.start = Some(st)).expect_err("overflowing steps").to_string();
    assert!(e.contains("start.steps"), "{e}");
    // a valid change passes, and directions stay unit vectors (they can only be made so)
    let d = chalk::model::Direction::new([0.0, 3.0, 4.0]).unwrap();
    assert_eq!(d.get(), [0.0, 0.6, 0.8]);
    assert!(chalk::model::Direction::new([0.0, 0.0, 0.0]).is_err());
    assert!(Scene::paper().edit(|s| s.chalk.axis = d).is_ok());
}

/// `[scene.format]` `[scene.ranges]`: `spec/scene-keys.md` is the table of keys, generated; the
/// spec lists every key's range without our binary. `CHALK_BLESS=1 cargo test --test scene`
/// rewrites it after a change of the table.
#[test]
fn spec_scene_keys_is_the_table_of_keys() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/spec/scene-keys.md");
    let want = Scene::keys_markdown();
    if std::env::var_os("CHALK_BLESS").is_some() {
        std::fs::write(path, &want).unwrap();
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "spec/scene-keys.md is not the table of keys: regenerate it with `cargo run -- schema --markdown > spec/scene-keys.md`"
    );
    for f in chalk::model::fields() {
        let row = have.lines().find(|l| l.starts_with(&format!("| `{}` |", f.key))).unwrap_or_else(|| panic!("{} has no row", f.key));
        assert!(row.contains(&f.kind.range_text("").replace('|', "\\|")), "{row}");
    }
}

/// `[scene.ranges]` a direction is kept as given: the canonical TOML writes it so, and reading
/// the written scene gives the same unit vector, the same hash and the same text, for random
/// directions of random sizes. The old form (writing the unit vector) would not: renormalising
/// a unit vector changes its last bit for a good part of them, counted here so the check can fail.
#[test]
fn a_rewritten_scene_normalises_its_directions_as_the_original() {
    let mut rng = chalk::num::rng::SplitMix64::new(11);
    let mut renormalised_differs = 0;
    for _ in 0..2000 {
        let scale = 10f64.powi((rng.next_u64() % 7) as i32 - 3);
        let mut v = [0.0; 3];
        for x in &mut v {
            *x = (rng.uniform(-1.0, 1.0) * scale * 1e6).round() / 1e6;
        }
        if v == [0.0; 3] {
            continue;
        }
        v[2] = -v[2].abs() - 1e-3;
        let src =
            format!("[chalk]\naxis = [{:?}, {:?}, {:?}]\n[board]\nnormal = [{:?}, {:?}, {:?}]\n", v[0], v[1], v[2], -v[0], v[2], -v[1]);
        let a = Scene::from_toml_str(&src).unwrap_or_else(|e| panic!("{e}\n{src}"));
        let text = a.to_toml();
        let b = Scene::from_toml_str(&text).unwrap();
        assert_eq!(b.chalk.axis.get(), a.chalk.axis.get(), "{src}");
        assert_eq!(b.board.normal.get(), a.board.normal.get(), "{src}");
        assert_eq!(b.hash(), a.hash(), "{src}");
        assert_eq!(b.to_toml(), text);
        assert_eq!(a.chalk.axis.given(), v, "the axis is kept as given");
        let unit = a.chalk.axis.get();
        if chalk::model::Direction::new(unit).unwrap().get() != unit {
            renormalised_differs += 1;
        }
    }
    assert!(renormalised_differs > 100, "renormalising changed only {renormalised_differs} of 2000 axes");
}

/// `[scene.ranges]` `[scene.start]` a `[start]` state is a state the model reached: any finite
/// centre and velocity is accepted (the literal reading flies far past the input bounds), a
/// non-finite one is refused naming the key; the input `chalk.center_m` stays bounded.
#[test]
fn start_states_are_bounded_by_finiteness_not_by_the_input_ranges() {
    let start = |c: &str, v: &str| format!("[start]\nstep = 1\ncenter_m = {c}\nvelocity_m_s = {v}\ncontacts = 0\n");
    for (c, v) in [("[0.0, 0.0, 1e300]", "[-1e250, 0.0, 3e5]"), ("[1.7976931348623157e308, 0.0, 0.0]", "[0.0, 0.0, -1e308]")] {
        let s = Scene::from_toml_str(&start(c, v)).unwrap_or_else(|e| panic!("{e}"));
        let back = Scene::from_toml_str(&s.to_toml()).unwrap();
        assert_eq!(back.start, s.start);
    }
    one(&start("[0.0, nan, 0.0]", "[0.0, 0.0, 0.0]"), "start.center_m", 3, 18, "an array of 3 finite numbers m");
    one(&start("[0.0, 0.0, 0.0]", "[0.0, 0.0, -inf]"), "start.velocity_m_s", 4, 27, "finite");
    one("[chalk]\ncenter_m = [0.0, 0.0, 1e4]\n", "chalk.center_m", 2, 23, "[-1000, 1000] m");
    one("[chalk]\nvelocity_m_s = [2e3, 0.0, 0.0]\n", "chalk.velocity_m_s", 2, 17, "[-1000, 1000] m/s");
}

/// The indented blocks of the `[trace.scene_hash]` clause and the hashes it names.
fn hash_vectors() -> (Vec<String>, Vec<String>) {
    let spec = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/spec/model.md")).unwrap();
    let clause = spec.split("### [trace.scene_hash]").nth(1).unwrap().split("\n### ").next().unwrap();
    let mut blocks: Vec<String> = Vec::new();
    let mut open = false;
    for l in clause.lines() {
        match l.strip_prefix("    ") {
            Some(b) if open => {
                let last = blocks.last_mut().unwrap();
                last.push_str(b);
                last.push('\n');
            }
            Some(b) => {
                blocks.push(format!("{b}\n"));
                open = true;
            }
            None => open = false,
        }
    }
    let hashes: Vec<String> = clause
        .split("to `")
        .skip(1)
        .filter_map(|s| s.split('`').next())
        .filter(|h| h.len() == 64 && h.chars().all(|c| c.is_ascii_hexdigit()))
        .map(str::to_string)
        .collect();
    (blocks, hashes)
}

fn sha256_hex(s: &str) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(s.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// `[trace.scene_hash]` the spec's two test vectors: the bytes hashed for the empty scene file
/// and for a scene with a hand, a `[start]`, a non-unit axis and the post-version-1 keys, and
/// their SHA-256 (computed here with `sha2`, not through the crate's hash).
#[test]
fn the_scene_hash_test_vectors_of_the_spec_hold() {
    let (blocks, hashes) = hash_vectors();
    assert_eq!((blocks.len(), hashes.len()), (3, 2), "{blocks:?} {hashes:?}");
    let empty = Scene::from_toml_str("").unwrap();
    assert_eq!(empty.hash_input(), blocks[0].trim_end());
    assert_eq!(sha256_hex(blocks[0].trim_end()), hashes[0]);
    assert_eq!(empty.hash(), hashes[0]);
    let second = Scene::from_toml_str(&blocks[1]).unwrap_or_else(|e| panic!("{e}\n{}", blocks[1]));
    assert_eq!(second.hash_input(), blocks[2].trim_end());
    assert_eq!(sha256_hex(blocks[2].trim_end()), hashes[1]);
    assert_eq!(second.hash(), hashes[1]);
}

/// `[conformance.batch]`: a batch file written from a trace's starts reads back as one scene per
/// start, each the scene with that start; `chalk trace` of the batch is the first header and
/// every start's records in order, the same as running each start alone; an array of tables
/// anywhere else is an error that names the key.
#[test]
fn a_batch_is_one_scene_per_start() {
    let scene = Scene::from_toml_str(&std::fs::read_to_string("scenes/conformance/pushout.toml").unwrap()).unwrap();
    let (trace, _) = chalk::verify::conformance::trace_run(&scene).unwrap();
    let decoded = chalk::trace::decode(&trace).unwrap();
    let starts = chalk::verify::teacher::reference_starts(&decoded).unwrap();
    assert!(starts.len() >= 3);
    let text = scene.batch_to_toml(&starts);
    assert_eq!(text.matches("\n[[start]]\n").count(), starts.len());
    // a scene that has a start of its own is written without it (only the batch's starts)
    let with_start = scene.with_start(starts[1].clone()).unwrap();
    assert_eq!(with_start.batch_to_toml(&starts), text);
    assert!(!text.contains("\n[start]\n"));
    let batch = Scene::batch_from_toml_str(&text).unwrap();
    assert_eq!(batch.len(), starts.len());
    let mut alone = String::new();
    for (k, (b, st)) in batch.iter().zip(&starts).enumerate() {
        assert_eq!(b.start.as_ref(), Some(st), "start {k}");
        let mut s = scene.to_scene();
        s.start = Some(st.clone());
        assert_eq!(b, &s.validate().unwrap(), "start {k}");
        let (t, _) = chalk::verify::conformance::trace_run(b).unwrap();
        let mut lines = t.lines();
        let header = lines.next().unwrap();
        if k == 0 {
            alone += header;
            alone.push('\n');
        }
        for l in lines {
            alone += l;
            alone.push('\n');
        }
    }
    assert_eq!(chalk::verify::conformance::batch_text(&batch).unwrap(), alone);
    // starts of another reading or seed get their own field ([particles.order]: it depends on
    // the stick, the reading and the seed): a batch that mixes them is each start's trace run alone
    use chalk::model::Reading;
    // (each start differs from the one before in one of the three; a uniform stick's field
    // depends on the seed, a tip-rings one's does not; it is pressed into the board, so its
    // field shows in its collisions)
    let uniform = Scene::from_toml_str(
        "[chalk]\nrepresentation = \"uniform\"\nparticles = 400\nlength_m = 0.04\ncenter_m = [0.0, 0.0, 0.0199]\n\n[motion]\napplied_force = [[0.0, 0.5, 0.0, -1.0]]\n\n[run]\nduration_s = 0.002\ntimestep_s = 0.0005\n",
    ).unwrap();
    let mixed = [
        batch[0].with_reading(Reading::Literal),
        batch[1].with_reading(Reading::Physical),
        batch[2].with_reading(Reading::Physical).edit(|s| s.chalk.sides += 1).unwrap(),
        uniform.clone(),
        uniform.edit(|s| s.run.seed += 1).unwrap(),
    ];
    let mut alone = String::new();
    for (k, b) in mixed.iter().enumerate() {
        let (t, _) = chalk::verify::conformance::trace_run(b).unwrap();
        alone.extend(t.lines().skip(usize::from(k > 0)).map(|l| format!("{l}\n")));
    }
    assert_eq!(chalk::verify::conformance::batch_text(&mixed).unwrap(), alone);
    // an ordinary scene is a batch of one; a [start] among [[start]] tables is a TOML error
    assert_eq!(Scene::batch_from_toml_str(&scene.to_toml()).unwrap().len(), 1);
    let e = Scene::batch_from_toml_str(&format!("{text}\n[start]\nstep = 1\n")).unwrap_err().to_string();
    assert!(e.contains(&format!("line {}", text.lines().count() + 2)) && e.contains("duplicate key"), "{e}");
    // arrays of tables are for [[start]] only, and only in a batch
    let e = Scene::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("[conformance.batch]"), "{e}");
    let e = Scene::batch_from_toml_str("[[chalk]]\nradius_m = 0.005\n").unwrap_err().to_string();
    assert!(e.contains("chalk"), "{e}");
    // a batch's starts are tables: an array of numbers under `start` is refused at its item
    let e = Scene::batch_from_toml_str("start = [1, 2]\n").unwrap_err().to_string();
    assert!(e.contains("each [[start]] must be a table") && e.contains("line 1, column 10"), "{e}");
    // a bad start is named by its position
    let bad = text.replacen("contacts = ", "contacts = 99999999", 2).replacen("contacts = 99999999", "contacts = ", 1);
    let e = Scene::batch_from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("start"), "{e}");
    // a start's contradiction in a batch names its table; one of the scene's own keys does not
    // (it is every start's), nor does a single scene's start
    let st = |step: u64| format!("[[start]]\nstep = {step}\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\n");
    let e = Scene::batch_from_toml_str(&format!("{}{}", st(1), st(50))).unwrap_err().to_string();
    assert!(e.contains("[[start]] 2: must be less than the run's steps, 50"), "{e}");
    let e = Scene::batch_from_toml_str(&format!("[chalk]\nradius_m = 0.003\nparticle_radius_m = 0.003\n{}{}", st(1), st(2)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("chalk.particle_radius_m") && !e.contains("[[start]]"), "{e}");
    let e = Scene::batch_from_toml_str(&st(50).replace("[[start]]", "[start]")).unwrap_err().to_string();
    assert!(e.contains("start.step") && !e.contains("[[start]]"), "{e}");
}

/// `[scene.ranges]` the rarer shapes of a bad value, each named: a boolean where a number goes
/// (shown as itself), a choice that is not a string, an id that is not an integer, a list item
/// out of its range (from TOML and from code), a keyframe row and a stroke that are invalid
/// when a scene is built in code, no strokes at all, and a direction component too large.
#[test]
fn rarer_bad_values_name_the_item() {
    let start = "[start]\nstep = 1\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\n";
    let hand = "[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n";
    let first = |toml: &str, key: &str| {
        let errs = errors(toml);
        errs.iter().find(|e| e.key == key).unwrap_or_else(|| panic!("no error for {key}: {errs:?}")).to_string()
    };
    let e = first("[chalk]\nradius_m = true\n", "chalk.radius_m");
    assert!(e.contains("got true"), "{e}");
    let e = first("[chalk]\nrepresentation = 3\n", "chalk.representation");
    assert!(e.contains("got 3") && e.contains("tip-rings"), "{e}");
    let e = first(&format!("{start}receded = [0, 1.5]\n"), "start.receded");
    assert!(e.contains("item 1 (1.5) is not an id"), "{e}");
    let e = first(&format!("[run]\nreading = \"wear\"\n{start}work_ids = [0, 1]\nwork_j = [0.5, -1.0]\n"), "start.work_j");
    assert!(e.contains("item 1 (-1.0) is out of range"), "{e}");
    let code = |change: &dyn Fn(&mut chalk::Scene)| match Scene::paper().edit(change) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    };
    let e = code(&|s| s.motion.applied_force = vec![[0.0, 0.0, 0.0, 0.0], [1.0, f64::NAN, 0.0, 0.0]]);
    assert!(e.contains("motion.applied_force") && e.contains("row 1 is invalid"), "{e}");
    let with_hand = Scene::from_toml_str(hand).unwrap();
    let e = match with_hand.edit(|s| s.hand.as_mut().unwrap().strokes = vec![vec![[0.0, 0.0]], vec![[f64::INFINITY, 0.0]]]) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("an infinite stroke point"),
    };
    assert!(e.contains("hand.strokes") && e.contains("stroke 1 is invalid"), "{e}");
    let e = match with_hand.edit(|s| s.hand.as_mut().unwrap().strokes.clear()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("no strokes"),
    };
    assert!(e.contains("hand.strokes") && e.contains("0 strokes"), "{e}");
    // a value of more than 80 characters is cut to its first 80 and "..." (1e300 is printed
    // as 301 digits); one of 80 (1e79) is shown whole
    let e = code(&|s| s.run.duration_s = 1e300);
    let got = e.split("got ").nth(1).unwrap_or_else(|| panic!("no value shown: {e}"));
    assert_eq!(got.trim_end(), format!("1{}...", "0".repeat(79)), "{e}");
    let e = code(&|s| s.run.duration_s = 1e79);
    let got = e.split("got ").nth(1).unwrap_or_else(|| panic!("no value shown: {e}"));
    assert_eq!(got.trim_end(), format!("1{}", "0".repeat(79)), "exactly 80 characters are shown whole: {e}");
    let e = code(&|s| s.run.duration_s = -1.5);
    assert!(e.trim_end().ends_with("got -1.5"), "a short value is shown whole: {e}");
    let st = with_start_work(&[0.5, -1.0]);
    let e = code(&|s| {
        s.run.reading = chalk::model::Reading::Wear;
        s.start = Some(st.clone());
    });
    assert!(e.contains("start.work_j") && e.contains("item 1 (-1) is out of range"), "{e}");
    assert!(chalk::model::Direction::new([2e6, 0.0, 0.0]).is_err());
    assert!(chalk::model::Direction::new([1e6, 0.0, 0.0]).is_ok());
}

fn with_start_work(work: &[f64]) -> chalk::model::Start {
    chalk::model::Start {
        step: 1,
        center_m: [0.0, 0.0, 0.04],
        velocity_m_s: [0.0; 3],
        contacts: 0,
        flagged: vec![],
        receded: vec![],
        steps: None,
        work_ids: (0..work.len() as u32).collect(),
        work_j: work.to_vec(),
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

/// The errors of `toml` that are `key`'s range error (its allowed range in the message): none
/// when the scene parses.
fn range_errors(toml: &str, key: &str, range: &str) -> usize {
    match Scene::from_toml_str(toml) {
        Ok(_) => 0,
        Err(e) => e.0.iter().filter(|e| e.key == key && e.message.contains(range)).count(),
    }
}

/// `[scene.ranges]` every number-valued key, from the table of keys, at each end of its range
/// and one step (the next float, the next integer) past it: a bound is in or out as the range
/// says, in the file (a scene built in code: tests/it/limits.rs).
#[test]
fn every_range_holds_at_its_ends() {
    use chalk::model::Kind;
    let mut checked = 0;
    for f in chalk::model::fields() {
        let (sec, name) = f.key.split_once('.').unwrap();
        let range = f.range_text();
        let at = |v: String, ok: bool| {
            let toml = format!("[{sec}]\n{name} = {v}\n");
            let n = range_errors(&toml, f.key, &range);
            assert_eq!(n == 0, ok, "{} = {v}: {}", f.key, if ok { "refused" } else { "accepted" });
        };
        match f.kind {
            Kind::Float(r) => {
                at(format!("{:?}", r.max), true);
                at(format!("{:?}", r.max.next_up()), false);
                if r.min_open {
                    at(format!("{:?}", r.min), false);
                    at(format!("{:?}", r.min.next_up()), true);
                } else {
                    at(format!("{:?}", r.min), true);
                    at(format!("{:?}", r.min.next_down()), false);
                }
            }
            Kind::Int(r) => {
                at(r.max.to_string(), true);
                at(r.min.to_string(), true);
                if let Some(over) = r.max.checked_add(1) {
                    at(over.to_string(), false);
                }
                if let Some(under) = r.min.checked_sub(1) {
                    at(under.to_string(), false);
                }
            }
            Kind::Vec3 { max_abs } if max_abs < f64::MAX => {
                let (m, over) = (max_abs, max_abs.next_up());
                at(format!("[{m:?}, {:?}, {m:?}]", -m), true);
                at(format!("[{over:?}, 0.0, 0.0]"), false);
                at(format!("[0.0, 0.0, {:?}]", -over), false);
            }
            _ => continue,
        }
        checked += 1;
    }
    // spec/scene-keys.md lists 40 keys with a number range or a bounded 3-vector (the four of
    // [fracture] among them)
    assert_eq!(checked, 40, "keys with number ranges");
}

/// `[fracture.keys]` `[compare.modes]` a fracture scene cannot be resumed from a start, however
/// the start comes (a `[start]` carries no broken bonds): parsing refuses it, and so does
/// `with_start`, which teacher forcing uses, so a step-mode check of such a scene is an error,
/// never a run from an intact network.
#[test]
fn a_fracture_scene_takes_no_start() {
    let snap = Scene::from_toml_str(&std::fs::read_to_string("scenes/snap.toml").unwrap()).unwrap();
    let start = chalk::model::Start { step: 0, ..with_start_work(&[]) };
    let e = snap.with_start(start.clone()).unwrap_err().0;
    assert!(e.len() == 1 && e[0].key == "fracture" && e[0].message.contains("no broken bonds"), "{e:?}");
    assert!(snap.with_batch_start(start.clone()).is_err());
    let mut s = snap.to_scene();
    s.start = Some(start);
    let e = Scene::from_toml_str(&s.to_toml()).unwrap_err().0;
    assert!(e.iter().any(|e| e.key == "fracture" && e.message.contains("no broken bonds")), "{e:?}");
}
