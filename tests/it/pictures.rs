//! Pictures (spec/pictures.md): the renderer, the paper's figures, render.png and the trace
//! viewer. The browser half of the viewer's tests is `tests/browser/run.sh` (headless Chromium).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use chalk::model::Reading;
use chalk::render::view;

fn chalk_cmd(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_chalk")).args(args).current_dir(dir).output().expect("runs")
}

/// A small stick that hovers above the board for a few steps: no marks, a plain board.
const HOVER: &str = "[chalk]\nradius_m = 0.005\nlength_m = 0.03\nparticle_radius_m = 0.0005\nsides = 16\ntip_spacing_m = 0.001\nring_spacing_m = 0.001\ncenter_m = [0.0, 0.0, 0.03]\naxis = [0.5, 0.0, -0.8660254037844386]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\ntimestep_s = 0.002\nduration_s = 0.01\n";

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("chalk-pictures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `[figures.cli]` `[cli.outputs.safety]`: `chalk figures` writes the seven figures, their
/// captions and the index, the same bytes on a second run into its own directory; `--only`
/// picks; an empty directory is taken; a non-empty one it did not write is refused with exit 2, and
/// so is `--only 9`.
#[test]
fn chalk_figures_writes_the_seven_and_refuses_foreign_dirs() {
    let d = tmp("figures");
    let o = chalk_cmd(&["figures", "--out", "f"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for n in 2..=8 {
        assert!(d.join(format!("f/figure-{n}.png")).exists() && d.join(format!("f/figure-{n}.txt")).exists(), "figure {n}");
    }
    for n in [4, 5, 6] {
        assert!(d.join(format!("f/figure-{n}.svg")).exists());
    }
    let index = std::fs::read_to_string(d.join("f/figures.md")).unwrap();
    assert_eq!(index.matches("## Figure ").count(), 7);
    let first: Vec<Vec<u8>> = (2..=8).map(|n| std::fs::read(d.join(format!("f/figure-{n}.png"))).unwrap()).collect();
    let o = chalk_cmd(&["figures", "--out", "f"], &d);
    assert!(o.status.success());
    for (k, n) in (2..=8).enumerate() {
        assert_eq!(std::fs::read(d.join(format!("f/figure-{n}.png"))).unwrap(), first[k], "figure {n} twice the same bytes");
    }
    let o = chalk_cmd(&["figures", "--out", "g", "--only", "6"], &d);
    assert!(o.status.success());
    assert!(d.join("g/figure-6.png").exists() && !d.join("g/figure-2.png").exists());
    std::fs::create_dir_all(d.join("mine")).unwrap();
    std::fs::write(d.join("mine/notes.txt"), "mine").unwrap();
    let o = chalk_cmd(&["figures", "--out", "mine"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not empty"));
    assert_eq!(std::fs::read_to_string(d.join("mine/notes.txt")).unwrap(), "mine");
    assert!(!d.join("mine/figure-2.png").exists());
    std::fs::create_dir_all(d.join("empty")).unwrap();
    let o = chalk_cmd(&["figures", "--out", "empty", "--only", "6"], &d);
    assert!(o.status.success(), "an empty directory is taken: {}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("empty/figure-6.png").exists());
    let o = chalk_cmd(&["figures", "--out", "h", "--only", "9"], &d);
    assert_eq!(o.status.code(), Some(2));
    // a file at --out is not a directory: refused and kept
    std::fs::write(d.join("plain"), "mine").unwrap();
    let o = chalk_cmd(&["figures", "--out", "plain", "--only", "6"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--out plain: exists and is not a directory"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(std::fs::read_to_string(d.join("plain")).unwrap(), "mine");
    let _ = std::fs::remove_dir_all(&d);
}

/// `[render.output]`: `output.render = true` makes `chalk run` write render.png, whose SHA-256
/// summary.json holds; without it (and without `--render`) there is none.
#[test]
fn run_writes_render_png_when_asked() {
    let d = tmp("render");
    std::fs::write(d.join("s.toml"), format!("{HOVER}[output]\nrender = true\n")).unwrap();
    std::fs::write(d.join("plain.toml"), HOVER).unwrap();
    let o = chalk_cmd(&["run", "s.toml", "--out", "o"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(d.join("o/render.png")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    use sha2::Digest;
    let sha: String = sha2::Sha256::digest(&png).iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(s["render_png"]["sha256"].as_str().unwrap(), sha);
    assert_eq!(s["render_png"]["width_px"], 1280);
    let o = chalk_cmd(&["run", "plain.toml", "--out", "p"], &d);
    assert!(o.status.success());
    assert!(!d.join("p/render.png").exists());
    let o = chalk_cmd(&["run", "plain.toml", "--out", "q", "--render"], &d);
    assert!(o.status.success());
    assert_eq!(std::fs::read(d.join("q/render.png")).unwrap(), png, "--render draws the same picture");
    let _ = std::fs::remove_dir_all(&d);
}

/// The JSON the page carries.
fn page_data(html: &str) -> serde_json::Value {
    let start = html.find("<script id=\"chalk-data\" type=\"application/json\">").expect("data script") + 48;
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap()
}

/// A trace of `scene`, and the same trace with the centre of the record of step `k` moved.
fn traces(scene: &str, k: u64) -> (String, String) {
    let t = chalk::verify::conformance::trace_text(&common::scene(scene)).unwrap();
    let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
    for l in lines.iter_mut().skip(1) {
        let mut r: serde_json::Value = serde_json::from_str(l).unwrap();
        if r["step"] == k {
            r["center"][0] = serde_json::json!(r["center"][0].as_f64().unwrap() + 1e-4);
            *l = serde_json::to_string(&r).unwrap();
        }
    }
    (t, lines.join("\n") + "\n")
}

/// The writing scene, shortened: it touches, pushes out, breaks and marks.
const WRITING: &str =
    "[chalk]\ncenter_m = [0.0, 0.0, 0.03724]\naxis = [0.5, 0.0, -0.8660254037844386]\n[run]\nreading = \"physical\"\nduration_s = 0.3\n";

/// `[view.page]` `[view.selftest]`: the page is one file: no URL in it, no script or style
/// fetched, a policy that forbids fetching, the data inlined, the error hook before the script,
/// the self-test's element present; the marker that says chalk wrote it.
#[test]
fn view_page_is_self_contained() {
    let (t, _) = traces(WRITING, 3);
    let s = common::scene(WRITING);
    let html = view::html_from_text(("a.jsonl", &t), None, Some(&s), None).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("http://") && !html.contains("https://"), "no URL");
    for bad in ["<script src", "<link", "<img", "<iframe", "import(", "fetch(", "XMLHttpRequest", "@import"] {
        assert!(!html.contains(bad), "{bad}");
    }
    assert!(html.contains("default-src 'none'"));
    assert!(html.contains(view::GENERATOR) && html.contains(view::SELFTEST_ELEMENT));
    let hook = html.find("window.chalkErrors = []").unwrap();
    assert!(hook < html.find("chalk-data").unwrap(), "errors are recorded from the first script on");
    for id in ["id=\"slider\"", "id=\"play\"", "id=\"jump\"", "id=\"marker\""] {
        assert!(html.contains(id), "{id}");
    }
    // the same input, the same page
    assert_eq!(html, view::html_from_text(("a.jsonl", &t), None, Some(&s), None).unwrap());
}

/// `[view.data]` `[view.states]`: the page's data: the field once (as many offsets as particles),
/// one table row per record and the initial state, each record's sets as big as its `contacts`
/// and `crossing` say, the receded and broken ids and the marks of the trace.
#[test]
fn view_data_replays_the_trace() {
    let (t, _) = traces(WRITING, 3);
    let s = common::scene(WRITING);
    let dec = chalk::trace::decode(&t).unwrap();
    let html = view::html_from_text(("a.jsonl", &t), None, Some(&s), None).unwrap();
    let d = page_data(&html);
    let sc = &d["scene"];
    let n = sc["particles"].as_u64().unwrap() as usize;
    assert_eq!(n, dec.header.particles);
    assert_eq!(sc["offsets"].as_str().unwrap().len(), (n * 12).div_ceil(3) * 4, "three float32 a particle");
    let tr = &d["traces"][0];
    assert_eq!(tr["records"].as_u64().unwrap() as usize, dec.records.len() + 1);
    assert_eq!(tr["table"].as_str().unwrap().len(), ((dec.records.len() + 1) * view::RECORD_FLOATS * 4).div_ceil(3) * 4);
    let events = tr["events"].as_array().unwrap();
    let (mut marks, mut receded, mut touching_sets, mut pen_sets) = (0, 0, 0, 0);
    let mut touching = 0usize;
    for (i, r) in dec.records.iter().enumerate() {
        let e = events.iter().find(|e| e["i"] == i as i64);
        if let Some(e) = e {
            if let Some(tt) = e.get("t") {
                touching = tt.as_array().unwrap().len();
                touching_sets += 1;
            }
            if let Some(p) = e.get("p") {
                assert_eq!(p.as_array().unwrap().len() as u64, r["crossing"].as_u64().unwrap(), "record {i}");
                pen_sets += 1;
            }
            assert_eq!(e.get("r").map_or(0, |x| x.as_array().unwrap().len()), r["receded"].as_array().unwrap().len());
            assert_eq!(e.get("b").map_or(0, |x| x.as_array().unwrap().len()), r["broken"].as_array().unwrap().len());
            marks += e.get("m").map_or(0, |x| x.as_array().unwrap().len() / 3);
            receded += e.get("r").map_or(0, |x| x.as_array().unwrap().len());
        }
        assert_eq!(touching as u64, r["contacts"].as_u64().unwrap(), "record {i}: touching as many as contacts");
    }
    let total_marks: usize = dec.records.iter().map(|r| r["marks"].as_array().unwrap().len()).sum();
    assert_eq!(marks, total_marks);
    assert!(receded > 0 && pen_sets > 0 && touching_sets > 1, "the scene does all of it: {receded} {pen_sets} {touching_sets}");
}

/// `[view.states]` `[step.recede.consumed]`: the page's touching sets are the simulation's own
/// through a run that wears particles away (scenes/conformance/worn-away.toml, the physical
/// reading): after each step, its `contacts` lowest active particles by (height, id), read from
/// the stick itself rather than replayed, so a particle the replay keeps or drops wrongly shows.
#[test]
fn view_states_follow_particles_worn_away() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/conformance/worn-away.toml")).unwrap();
    let s = common::with_reading(&text, "physical");
    let t = chalk::verify::conformance::trace_text(&s).unwrap();
    let d = page_data(&view::html_from_text(("a.jsonl", &t), None, Some(&s), None).unwrap());
    let events = d["traces"][0]["events"].as_array().unwrap();
    let mut sim = chalk::Simulation::new(&s).unwrap();
    let n = s.board.normal.vec3();
    let mut worn = 0;
    let set = |i: i64| -> Option<Vec<u32>> {
        let tt = events.iter().find(|e| e["i"] == i)?.get("t")?;
        Some(tt.as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as u32).collect())
    };
    // record -1 is the state the trace starts from
    let mut shown = set(-1).unwrap_or_default();
    let mut i = 0i64;
    while let Some(r) = sim.step() {
        let st = sim.stick();
        let mut ids: Vec<(f64, u32)> = st
            .world_positions()
            .iter()
            .zip(st.active())
            .enumerate()
            .filter(|(_, (_, a))| **a)
            .map(|(k, (p, _))| (p.dot(&n), k as u32))
            .collect();
        ids.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut touching: Vec<u32> = ids.iter().take(r.contacts).map(|x| x.1).collect();
        touching.sort_unstable();
        if let Some(t) = set(i) {
            shown = t;
        }
        assert_eq!(shown, touching, "step {}", r.step);
        worn = st.active().iter().filter(|a| !**a).count();
        i += 1;
    }
    assert!(worn > 0, "the run wears particles away");
}

/// `[view.data]` `[view.states]`: the state a trace starts from is the event of record -1: a
/// run resumed from a `[start]` with a receded particle sends that id there, with the particles
/// touching at the start (as many as its `contacts`), and record 0's event is its own.
#[test]
fn view_data_starts_from_the_initial_state() {
    let text = format!(
        "{WRITING}[start]\nstep = 2\ncenter_m = [0.0, 0.0, 0.03724]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\nreceded = [0]\n"
    );
    let s = chalk::Scene::from_toml_str(&text).unwrap();
    let t = chalk::verify::conformance::trace_text(&s).unwrap();
    let dec = chalk::trace::decode(&t).unwrap();
    assert_eq!(dec.header.initial.receded, vec![0]);
    let d = page_data(&view::html_from_text(("a.jsonl", &t), None, Some(&s), None).unwrap());
    let events = d["traces"][0]["events"].as_array().unwrap();
    assert_eq!(events[0]["i"], -1, "{}", events[0]);
    assert_eq!(events[0]["r"], serde_json::json!([0]));
    assert_eq!(events[0].get("t").map_or(0, |x| x.as_array().unwrap().len()), 0, "no particle touches at the start");
    assert!(events.iter().skip(1).all(|e| e["i"].as_i64().unwrap() >= 0));
}

/// `[view.scene]`: a scene that did not make the trace is refused; no scene draws no particles
/// and says so; a trace whose ids are not in the scene's field is an error.
#[test]
fn view_needs_the_traces_own_scene() {
    let (t, _) = traces(WRITING, 3);
    let other = common::scene(HOVER);
    let e = view::html_from_text(("a.jsonl", &t), None, Some(&other), None).unwrap_err();
    assert!(matches!(e, view::ViewError::SceneMismatch { .. }), "{e}");
    let html = view::html_from_text(("a.jsonl", &t), None, None, None).unwrap();
    let d = page_data(&html);
    assert!(d["scene"].is_null());
    assert!(d["notes"][0].as_str().unwrap().contains("--scene"));
    // an id past the field
    let s = common::scene(WRITING);
    let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
    let mut r: serde_json::Value = serde_json::from_str(&lines[1]).unwrap();
    r["receded"] = serde_json::json!([999_999]);
    lines[1] = serde_json::to_string(&r).unwrap();
    let bad = lines.join("\n") + "\n";
    let e = view::html_from_text(("a.jsonl", &bad), None, Some(&s), None).unwrap_err();
    assert!(matches!(e, view::ViewError::BadId { id: 999_999, .. }), "{e}");
}

/// `[view.scene]` `[view.cli]`: without `--scene`, the scene is found by the trace's hash among
/// the embedded conformance scenes (in each of their readings) and the built-in scene, and drawn; a trace of a scene
/// chalk does not know gets none, and the page says to give `--scene`.
#[test]
fn view_finds_a_known_scene_by_its_hash() {
    let d = tmp("known");
    let cases = chalk::verify::conformance::cases().unwrap();
    let case = cases.iter().find(|c| c.readings.len() > 1).expect("a case with two readings");
    let r = *case.readings.last().unwrap();
    let s = chalk::verify::conformance::scene_for(case, r).unwrap();
    let text = chalk::verify::conformance::trace_text(&s).unwrap();
    std::fs::write(d.join("k.jsonl"), &text).unwrap();
    let (unknown, _) = traces(HOVER, 1);
    std::fs::write(d.join("u.jsonl"), unknown).unwrap();
    let o = chalk_cmd(&["view", "k.jsonl", "-o", "k.html"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let known = page_data(&std::fs::read_to_string(d.join("k.html")).unwrap());
    let o = chalk_cmd(&["view", "u.jsonl", "-o", "u.html"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let none = page_data(&std::fs::read_to_string(d.join("u.html")).unwrap());
    assert!(none["scene"].is_null());
    assert!(none["notes"][0].as_str().unwrap().contains("--scene"));
    // the found scene is the one the same page gets when it is given
    let given = view::html_from_text(("k.jsonl", &text), None, Some(&s), None).unwrap();
    assert!(!known["scene"].is_null(), "{}", known["notes"]);
    assert_eq!(known["scene"], page_data(&given)["scene"]);
    // the built-in scene is known too, in each reading (the literal one's trace is 100 MB, so
    // the wear and physical readings): `chalk trace`'s output, viewed without `--scene`
    for r in [Reading::Wear, Reading::Physical] {
        let o = chalk_cmd(&["trace", "--reading", r.as_str()], &d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8(o.stdout).unwrap();
        std::fs::write(d.join("b.jsonl"), &text).unwrap();
        let o = chalk_cmd(&["view", "b.jsonl", "-o", "b.html"], &d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let found = page_data(&std::fs::read_to_string(d.join("b.html")).unwrap());
        let s = chalk::write::builtin().with_reading(r);
        let given = view::html_from_text(("b.jsonl", &text), None, Some(&s), None).unwrap();
        assert!(!found["scene"].is_null(), "{r:?}: {}", found["notes"]);
        assert_eq!(found["scene"], page_data(&given)["scene"], "{r:?}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `[view.divergence]` `[view.cli]`: two traces of one scene that differ first at step K: `chalk
/// view` reports K, the page carries it; traces of different scenes are refused with exit 2.
#[test]
fn view_of_two_traces_marks_the_first_divergence() {
    let d = tmp("diverge");
    for k in [1u64, 7, 12] {
        let (a, b) = traces(WRITING, k);
        std::fs::write(d.join("a.jsonl"), &a).unwrap();
        std::fs::write(d.join("b.jsonl"), &b).unwrap();
        std::fs::write(d.join("s.toml"), WRITING).unwrap();
        let o = chalk_cmd(&["view", "a.jsonl", "b.jsonl", "--scene", "s.toml", "-o", "v.html"], &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(err.contains(&format!("first divergence at step {k}")), "{err}");
        let data = page_data(&std::fs::read_to_string(d.join("v.html")).unwrap());
        assert_eq!(data["divergence"]["step"], k);
        assert_eq!(data["traces"].as_array().unwrap().len(), 2);
    }
    // the same trace twice: no divergence
    let o = chalk_cmd(&["view", "a.jsonl", "a.jsonl", "--scene", "s.toml", "-o", "v.html"], &d);
    assert!(o.status.success());
    assert!(page_data(&std::fs::read_to_string(d.join("v.html")).unwrap())["divergence"].is_null());
    // another scene's trace
    std::fs::write(d.join("c.jsonl"), chalk::verify::conformance::trace_text(&common::scene(HOVER)).unwrap()).unwrap();
    let o = chalk_cmd(&["view", "a.jsonl", "c.jsonl", "-o", "w.html"], &d);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("c.jsonl") && err.contains("different scenes"), "{err}");
    assert!(!d.join("w.html").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// `[view.cli]` `[cli.exit]` `[cli.outputs.safety]`: a missing trace, a malformed one (its line
/// named), a scene that is not the trace's: exit 2 with the file's name, no page; `-o` does not
/// replace a file chalk view did not write, nor an input; its own page it replaces; a page in
/// another directory goes there, which must exist.
#[test]
fn view_bad_input_exits_2_and_never_overwrites() {
    let d = tmp("viewbad");
    let (a, _) = traces(HOVER, 1);
    std::fs::write(d.join("a.jsonl"), &a).unwrap();
    let o = chalk_cmd(&["view", "missing.jsonl", "-o", "v.html"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.jsonl"));
    let mut lines: Vec<&str> = a.lines().collect();
    lines[2] = "{\"step\": 2, oops";
    std::fs::write(d.join("bad.jsonl"), lines.join("\n")).unwrap();
    let o = chalk_cmd(&["view", "bad.jsonl", "-o", "v.html"], &d);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.jsonl") && err.contains("line 3"), "{err}");
    std::fs::write(d.join("other.toml"), WRITING).unwrap();
    let o = chalk_cmd(&["view", "a.jsonl", "--scene", "other.toml", "-o", "v.html"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("other.toml"));
    assert!(!d.join("v.html").exists(), "no page for bad input");
    std::fs::write(d.join("mine.html"), "<p>mine</p>").unwrap();
    let o = chalk_cmd(&["view", "a.jsonl", "-o", "mine.html"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(d.join("mine.html")).unwrap(), "<p>mine</p>");
    let o = chalk_cmd(&["view", "a.jsonl", "-o", "a.jsonl"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(d.join("a.jsonl")).unwrap(), a);
    for _ in 0..2 {
        let o = chalk_cmd(&["view", "a.jsonl", "-o", "v.html"], &d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // `-o` in another directory writes there, and only there; a directory that is not there is
    // bad input, named
    std::fs::create_dir(d.join("sub")).unwrap();
    let o = chalk_cmd(&["view", "a.jsonl", "-o", "sub/w.html"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("sub/w.html").is_file() && !d.join("w.html").exists());
    let o = chalk_cmd(&["view", "a.jsonl", "-o", "nodir/w.html"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the directory nodir does not exist"));
    assert!(!d.join("w.html").exists());
    // a file that is not text (so not a page of ours) is refused and kept as it was
    let binary = [0xff_u8, 0xfe, 0x00, 0x80];
    std::fs::write(d.join("b.html"), binary).unwrap();
    let o = chalk_cmd(&["view", "a.jsonl", "-o", "b.html"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("exists and is not a page written by chalk view"));
    assert_eq!(std::fs::read(d.join("b.html")).unwrap(), binary);
    let _ = std::fs::remove_dir_all(&d);
}

/// `[view.cli]` `[view.divergence]`: `chalk conformance` writes a view of each failing trace row
/// beside its reports and `report.html` links the row to it; the view opens at the row's first
/// divergence.
#[test]
fn conformance_links_failing_rows_to_their_views() {
    use std::os::unix::fs::PermissionsExt;
    let d = tmp("conformance");
    let exe = env!("CARGO_BIN_EXE_chalk");
    // corrections doubled in every record that has any
    let corrupt = d.join("corrupt.sh");
    std::fs::write(
        &corrupt,
        format!("#!/bin/sh\nt=$({exe} trace \"$@\") || exit $?; printf '%s\\n' \"$t\" | sed 's/\"corrections\":\\([1-9][0-9]*\\)/\"corrections\":9\\1/'\n"),
    )
    .unwrap();
    std::fs::set_permissions(&corrupt, std::fs::Permissions::from_mode(0o755)).unwrap();
    let o =
        chalk_cmd(&["conformance", "--out", "rep", "--impl", corrupt.to_str().unwrap(), "--scene", "pushout", "--scene", "resting"], &d);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    let rep: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("rep/report.json")).unwrap()).unwrap();
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    let mut failing = 0;
    for row in rep["rows"].as_array().unwrap() {
        let (scene, reading) = (row["scene"].as_str().unwrap(), row["reading"].as_str().unwrap());
        let link = format!("href=\"views/{scene}-{reading}.html\"");
        let page = d.join(format!("rep/views/{scene}-{reading}.html"));
        if row["status"] == "FAIL" {
            failing += 1;
            assert!(html.contains(&link), "{link}");
            let data = page_data(&std::fs::read_to_string(&page).unwrap());
            assert_eq!(data["divergence"]["step"], row["first_divergence"]["step"]);
            assert_eq!(data["traces"][1]["name"], "implementation");
        } else {
            assert!(!html.contains(&link) && !page.exists(), "{scene} {reading} passed: no view");
        }
    }
    assert!(failing > 0);
    let _ = std::fs::remove_dir_all(&d);
}
