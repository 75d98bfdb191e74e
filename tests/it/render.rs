//! The pictures under test from outside (spec/pictures.md): `render.png` and every figure locked
//! by golden hashes of their pixels (`golden/render/`, as `golden/raster/` locks `board.png`),
//! with a check that one changed pixel fails the golden; and the viewer's embedded data decoded
//! here, independently of the page's script, and compared with the trace it was built from.
//!
//! The goldens are snapshots by nature: they were taken from pictures that were looked at (the
//! figures against the paper's, `render.png` of each scene by eye), and they lock those bytes.
//! A change to a picture is reviewed with `cargo insta review` (CI runs with `CI=true`, where a
//! changed or missing snapshot fails).

use crate::common;

use chalk::model::Raster;
use chalk::render::view;
use sha2::{Digest, Sha256};

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

fn settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/golden/render"));
    s.set_prepend_module_to_snapshot(false);
    s.set_omit_expression(true);
    s
}

/// What a golden of a picture holds: its size and the SHA-256 of its pixels (row-major RGB).
fn raster_summary(r: &Raster) -> String {
    format!("width {}\nheight {}\nrgb sha256 {}\n", r.width, r.height, sha256(&r.rgb))
}

/// A small stick that hovers above the board for a few steps: no marks, a plain board.
const HOVER: &str = "[chalk]\nradius_m = 0.005\nlength_m = 0.03\nparticle_radius_m = 0.0005\nsides = 16\ntip_spacing_m = 0.001\nring_spacing_m = 0.001\ncenter_m = [0.0, 0.0, 0.03]\naxis = [0.5, 0.0, -0.8660254037844386]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\ntimestep_s = 0.002\nduration_s = 0.01\n";

/// The scenes whose render.png is golden: the hovering stick (a plain board), the paper's
/// writing scene (its marks, and the inset that shows them from above: the stick slides far
/// from them), the wear reading's writing-outputs scene (the chalk laid, `[board.deposit]`).
fn render_scenes() -> Vec<(&'static str, chalk::ValidScene)> {
    let file = |p: &str| std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/").to_string() + p).unwrap();
    vec![
        ("render-hover", common::scene(HOVER)),
        ("render-writing-physical", common::scene(&file("scenes/writing.toml"))),
        ("render-writing-outputs-wear", common::scene(&file("scenes/conformance/writing-outputs.toml"))),
    ]
}

/// The picture a run of `scene` writes as render.png, as pixels.
fn render_of(scene: &chalk::ValidScene) -> Raster {
    let mut sim = chalk::Simulation::new(scene).unwrap();
    sim.run_to_end();
    chalk::render::stick_on_board(&sim).unwrap()
}

/// render.png's golden: the pixels' size and hash, and the hash of the PNG file's bytes.
fn render_summary(r: &Raster) -> String {
    format!("{}png sha256 {}\n", raster_summary(r), sha256(&chalk::export::png(r)))
}

/// `[render.output]` `[render.raster]` render.png of three fixed scenes, locked by the hashes of
/// its pixels and of its PNG bytes: a change to any pixel changes a golden.
#[test]
fn render_png_is_golden() {
    for (name, scene) in render_scenes() {
        let r = render_of(&scene);
        assert_eq!((r.width, r.height), chalk::render::RENDER_SIZE);
        settings().bind(|| insta::assert_snapshot!(name, render_summary(&r)));
    }
}

/// `[figures.scenes]` `[figures.cylinder]` `[figures.uniform]` `[figures.tip-rings]`
/// `[figures.collision]` `[figures.hull]` `[figures.displaced]` `[figures.final]` every figure
/// locked by the hashes of its pixels and of its SVG (for the figures that have one), with its
/// caption's text.
#[test]
fn figures_are_golden() {
    for n in chalk::render::FIGURE_NUMBERS {
        let f = chalk::render::figure(n).unwrap();
        let svg = f.svg.as_deref().map_or("none".to_string(), |s| sha256(s.as_bytes()));
        let body = format!("{}svg sha256 {svg}\ncaption:\n{}", raster_summary(&f.png), f.caption);
        settings().bind(|| insta::assert_snapshot!(format!("figure-{n}"), body));
    }
}

/// The body of a stored golden (what follows the snapshot file's header).
fn stored(name: &str) -> String {
    let text = std::fs::read_to_string(format!("{}/golden/render/{name}.snap", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let body = text.strip_prefix("---\n").and_then(|t| t.split_once("\n---\n")).map(|(_, b)| b).expect("a snapshot header");
    body.trim_end().to_string()
}

/// `[render.output]` the goldens catch a single pixel: render.png of the hovering stick matches
/// its stored golden, and the same picture with one channel of one pixel moved by one level (the
/// first, a middle and the last pixel, each in turn) does not.
#[test]
fn a_changed_pixel_fails_the_golden() {
    let (name, scene) = render_scenes().swap_remove(0);
    let r = render_of(&scene);
    let golden = stored(name);
    assert_eq!(render_summary(&r).trim_end(), golden, "the picture matches its golden");
    let n = r.rgb.len();
    for at in [0, n / 2 + 1, n - 1] {
        let mut changed = r.clone();
        changed.rgb[at] ^= 1;
        assert_ne!(render_summary(&changed).trim_end(), golden, "byte {at} changed");
        assert_ne!(raster_summary(&changed), raster_summary(&r));
    }
}

/// RFC 4648 base64 decoded by hand (no `=` but at the end; a character outside the alphabet
/// panics).
fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        u32::from(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {:?}", char::from(c)),
        })
    };
    assert_eq!(s.len() % 4, 0, "whole quanta");
    let body = s.trim_end_matches('=');
    assert!(s.len() - body.len() <= 2);
    let (mut out, mut acc, mut bits) = (Vec::new(), 0u32, 0);
    for c in body.bytes() {
        acc = (acc << 6) | val(c);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

fn f32s(s: &str) -> Vec<f32> {
    let bytes = unbase64(s);
    assert_eq!(bytes.len() % 4, 0);
    bytes.chunks(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// The JSON the page carries.
fn page_data(html: &str) -> serde_json::Value {
    let tag = "<script id=\"chalk-data\" type=\"application/json\">";
    let start = html.find(tag).expect("data script") + tag.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// Equal as float32, NaN equal to NaN (the page's "no hand").
fn same(a: f32, b: f32) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn f3(r: &serde_json::Value, key: &str) -> [f32; 3] {
    match r.get(key).and_then(|v| v.as_array()) {
        Some(a) => std::array::from_fn(|k| a[k].as_f64().unwrap() as f32),
        None => [f32::NAN; 3],
    }
}

/// One trace's table checked against the trace: 19 float32 a record (`[view.data]`), the first
/// row the header's initial state (its step and centre, no forces, no hand, zero counts), then
/// each record's step, centre, normal, friction and applied forces, the hand's target (NaN
/// without a hand), contacts, crossing and corrections, in the trace's order.
fn check_table(table: &str, dec: &chalk::trace::Decoded) {
    let t = f32s(table);
    assert_eq!(view::RECORD_FLOATS, 19);
    assert_eq!(t.len(), (dec.records.len() + 1) * 19);
    let init = &dec.header.initial;
    let c = init.center.map(|x| x as f32);
    let want0 =
        [init.step as f32, c[0], c[1], c[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, 0.0, 0.0, 0.0];
    assert!(t[..19].iter().zip(&want0).all(|(a, b)| same(*a, *b)), "the initial row: {:?}", &t[..19]);
    for (i, r) in dec.records.iter().enumerate() {
        let row = &t[(i + 1) * 19..(i + 2) * 19];
        let mut want = vec![r["step"].as_u64().unwrap() as f32];
        for key in ["center", "f_normal", "f_friction", "f_applied", "hand"] {
            want.extend(f3(r, key));
        }
        for key in ["contacts", "crossing", "corrections"] {
            want.push(r[key].as_u64().unwrap() as f32);
        }
        assert!(row.iter().zip(&want).all(|(a, b)| same(*a, *b)), "record {i}: {row:?} against {want:?}");
    }
}

/// One trace's events checked against the trace: a record's event holds its receded and
/// broken ids and its marks (each coordinate rounded to 0.1 um), and a record without an event
/// has none of them.
fn check_events(events: &[serde_json::Value], dec: &chalk::trace::Decoded) -> usize {
    let ids = |v: Option<&serde_json::Value>| -> Vec<u64> {
        v.map_or_else(Vec::new, |a| a.as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect())
    };
    let mut marks = 0;
    for (i, r) in dec.records.iter().enumerate() {
        let e = events.iter().find(|e| e["i"] == i as i64);
        assert_eq!(ids(e.and_then(|e| e.get("r"))), ids(r.get("receded")), "record {i}'s receded");
        assert_eq!(ids(e.and_then(|e| e.get("b"))), ids(r.get("broken")), "record {i}'s broken");
        let got: Vec<f64> =
            e.and_then(|e| e.get("m")).map_or_else(Vec::new, |m| m.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect());
        let want: Vec<f64> =
            r["marks"].as_array().unwrap().iter().flat_map(|m| m.as_array().unwrap().iter().map(|x| x.as_f64().unwrap())).collect();
        assert_eq!(got.len(), want.len(), "record {i}'s marks");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 0.5e-7 + 1e-15, "record {i}: mark coordinate {g} against {w}");
            assert!((g / 1e-7 - (g / 1e-7).round()).abs() < 1e-6, "record {i}: {g} is a whole number of 0.1 um");
        }
        marks += want.len() / 3;
    }
    let mut is: Vec<i64> = events.iter().map(|e| e["i"].as_i64().unwrap()).collect();
    assert!(is.windows(2).all(|w| w[0] < w[1]), "one event a record, in order: {is:?}");
    is.retain(|&i| i >= dec.records.len() as i64);
    assert!(is.is_empty(), "no event past the last record");
    marks
}

/// The writing scene, shortened: it touches, pushes out, breaks and marks.
const WRITING: &str =
    "[chalk]\ncenter_m = [0.0, 0.0, 0.03724]\naxis = [0.5, 0.0, -0.8660254037844386]\n[run]\nreading = \"physical\"\nduration_s = 0.3\n";

/// `[view.data]` `[view.page]` the page's data decoded here and compared with what it was
/// built from: the scene's particles (the offsets from the centre of the stick as the run placed
/// it, float32, and which take part in contact), the board's frame (right-handed, unit, the
/// scene's point and normal), the trace's metadata, its table row by row and its events.
#[test]
fn view_data_decodes_to_its_trace() {
    // the decoder first, on RFC 4648's vectors (section 10)
    for (plain, coded) in
        [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE="), ("foobar", "Zm9vYmFy")]
    {
        assert_eq!(unbase64(coded), plain.as_bytes());
    }
    let s = common::scene(WRITING);
    let text = chalk::verify::conformance::trace_text(&s).unwrap();
    let dec = chalk::trace::decode(&text).unwrap();
    let html = view::html_from_text(("a.jsonl", &text), None, Some(&s), None).unwrap();
    let d = page_data(&html);
    let sc = &d["scene"];
    assert_eq!(sc["hash"], s.hash());
    assert_eq!(sc["reading"], "physical");
    assert_eq!(sc["particle_radius_m"].as_f64().unwrap(), s.chalk.particle_radius_m);
    assert_eq!(sc["recede_m"].as_f64().unwrap(), 2.0 * s.chalk.particle_radius_m);
    let sim = chalk::Simulation::new(&s).unwrap();
    let stick = sim.stick();
    let world = stick.world_positions();
    assert_eq!(sc["particles"].as_u64().unwrap() as usize, world.len());
    assert_eq!(world.len(), dec.header.particles);
    let offsets = f32s(sc["offsets"].as_str().unwrap());
    assert_eq!(offsets.len(), 3 * world.len());
    for (i, p) in world.iter().enumerate() {
        let want = [p.x - stick.center.x, p.y - stick.center.y, p.z - stick.center.z].map(|x| x as f32);
        assert_eq!(offsets[3 * i..3 * i + 3], want, "particle {i}'s offset");
    }
    assert_eq!(stick.center.as_slice(), dec.header.initial.center, "the offsets are from the trace's first centre");
    let active: String = stick.active().iter().map(|&a| if a { '1' } else { '0' }).collect();
    assert_eq!(sc["active"], active);
    let v3 = |k: &str| -> [f64; 3] { std::array::from_fn(|i| sc[k][i].as_f64().unwrap()) };
    assert_eq!(v3("board_point"), s.board.point_m);
    assert_eq!(v3("axis"), s.chalk.axis.vec3().as_slice());
    let (u, v, n) = (chalk::Vec3::from(v3("board_u")), chalk::Vec3::from(v3("board_v")), chalk::Vec3::from(v3("board_normal")));
    assert!((n - s.board.normal.vec3()).norm() < 1e-15);
    assert!((u.norm() - 1.0).abs() < 1e-12 && (v.norm() - 1.0).abs() < 1e-12 && u.dot(&v).abs() < 1e-12 && u.dot(&n).abs() < 1e-12);
    assert!((u.cross(&v) - n).norm() < 1e-12, "(u, v, n) right-handed");
    let tr = &d["traces"][0];
    assert_eq!(tr["name"], "a.jsonl");
    assert_eq!(tr["reading"], dec.header.reading);
    assert_eq!(tr["scene_hash"], dec.header.scene_hash);
    assert_eq!(tr["timestep_s"].as_f64().unwrap(), dec.header.timestep_s);
    assert_eq!(tr["initial_step"].as_u64().unwrap(), dec.header.initial.step);
    assert_eq!(tr["records"].as_u64().unwrap() as usize, dec.records.len() + 1);
    check_table(tr["table"].as_str().unwrap(), &dec);
    let marks = check_events(tr["events"].as_array().unwrap(), &dec);
    assert!(marks > 0, "the scene marks");
    assert_eq!(d["divergence"], serde_json::Value::Null);
    assert_eq!(d["notes"], serde_json::json!([]));
}

/// `[view.data]` `[view.divergence]` `[view.page]` two traces of one scene: each trace's table
/// and events decode to that trace; the divergence given is the page's. A trace whose table is
/// larger than one piece of the page (`view::CHUNK_BYTES`, 48 KiB: a hovering stick's 700
/// steps, 701 rows of 76 bytes) decodes whole, the pieces joined; without a scene the page has
/// none, and says so.
#[test]
fn view_data_of_two_traces_and_of_a_long_one() {
    let s = common::scene(WRITING);
    let a = chalk::verify::conformance::trace_text(&s).unwrap();
    // the second trace: the first with record 3's centre moved
    let mut lines: Vec<String> = a.lines().map(str::to_string).collect();
    let mut r: serde_json::Value = serde_json::from_str(&lines[4]).unwrap();
    r["center"][0] = serde_json::json!(r["center"][0].as_f64().unwrap() + 1e-4);
    lines[4] = serde_json::to_string(&r).unwrap();
    let b = lines.join("\n") + "\n";
    let div = view::FirstDivergence { step: 3, what: "centre x <differs> & more".to_string() };
    let first = "<a&\"b>.jsonl";
    let html = view::html_from_text((first, &a), Some(("b.jsonl", &b)), Some(&s), Some(&div)).unwrap();
    let d = page_data(&html);
    for (k, (name, text)) in [(first, &a), ("b.jsonl", &b)].into_iter().enumerate() {
        let dec = chalk::trace::decode(text).unwrap();
        let tr = &d["traces"][k];
        assert_eq!(tr["name"], name);
        check_table(tr["table"].as_str().unwrap(), &dec);
        check_events(tr["events"].as_array().unwrap(), &dec);
    }
    assert_eq!(d["divergence"], serde_json::json!({ "step": 3, "what": "centre x <differs> & more" }));
    // the title names both, HTML-escaped; the data holds no `<`, `>` or `&` (written \u003c,
    // \u003e, \u0026), yet reads back to the names and the divergence as given
    assert!(html.contains("<title>chalk view: &lt;a&amp;&quot;b&gt;.jsonl vs b.jsonl</title>"), "the title names both");
    let tag = "<script id=\"chalk-data\" type=\"application/json\">";
    let data = &html[html.find(tag).unwrap() + tag.len()..];
    let data = &data[..data.find("</script>").unwrap()];
    assert!(!data.contains('<') && !data.contains('>') && !data.contains('&'));
    assert!(data.contains("\\u003ca\\u0026\\\"b\\u003e.jsonl"), "the first name, escaped");
    // the long trace: 1.4 s of 2 ms steps, without gravity (the stick stays where it is)
    let long = common::scene(
        &HOVER.replace("duration_s = 0.01", "duration_s = 1.4").replace("[motion]\n", "[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\n"),
    );
    let t = chalk::verify::conformance::trace_text(&long).unwrap();
    let dec = chalk::trace::decode(&t).unwrap();
    assert_eq!(dec.records.len(), 700);
    const { assert!(701 * 76 > view::CHUNK_BYTES && view::CHUNK_BYTES.is_multiple_of(3)) };
    let d = page_data(&view::html_from_text(("long.jsonl", &t), None, None, None).unwrap());
    check_table(d["traces"][0]["table"].as_str().unwrap(), &dec);
    check_events(d["traces"][0]["events"].as_array().unwrap(), &dec);
    assert_eq!(d["scene"], serde_json::Value::Null);
    assert_eq!(d["notes"].as_array().unwrap().len(), 1);
}

/// `[render.output]` the inset that shows the marks from above is drawn only when some mark falls
/// outside the picture: at the step of the shortened writing scene's first marks they lie under
/// the tip, inside the picture (which frames the stick), so where the inset's border would run (its top-left
/// corner, pixel (1280 - 16 - 440, 16), in the labels' colour (214, 222, 214)) there is none;
/// the paper's writing scene, whose stick slides metres from its marks, has it.
#[test]
fn the_marks_inset_only_when_a_mark_falls_outside() {
    let corner = |r: &Raster| {
        let i = (16 * r.width + (1280 - 16 - 440)) * 3;
        [r.rgb[i], r.rgb[i + 1], r.rgb[i + 2]]
    };
    // the shortened writing scene stopped at the step of its first marks, made under the tip
    let mut sim = chalk::Simulation::new(&common::scene(WRITING)).unwrap();
    while sim.marks().marks.is_empty() {
        sim.step().expect("the scene marks before its end");
    }
    assert_ne!(corner(&chalk::render::stick_on_board(&sim).unwrap()), [214, 222, 214], "no inset");
    assert_eq!(corner(&render_of(&render_scenes()[1].1)), [214, 222, 214], "the inset's border");
}

/// `scenes/snap.toml`, which snaps at step 625 (`tests/it/fracture.rs`).
fn snap_scene() -> chalk::ValidScene {
    common::scene(&std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/snap.toml")).unwrap())
}

/// Pixels of the rose of a cut-off piece: red more than 30 levels above green, blue more than
/// 20 above it. `CUT_RGB` (196, 106, 154) shaded by `k` in [0.45, 1] (the ambient floor) keeps
/// both: at 0.45 it is (88, 48, 69), 40 and 21 above green. Nothing else in the picture has
/// them: the chalk's (238, 236, 226) shaded has red within 2 of green, the board is green, the
/// marks and labels near white, the shadows dark.
fn rose_pixels(r: &Raster) -> usize {
    r.rgb.chunks(3).filter(|p| i32::from(p[0]) > i32::from(p[1]) + 30 && i32::from(p[2]) > i32::from(p[1]) + 20).count()
}

/// `[fracture.pieces.shown]` `[render.output]` render.png of a snapped stick shows the cut-off
/// piece apart: no pixel of its rose before the break (step 600), many after it (steps 700 and
/// 1000); the piece is left where it broke (its particles' positions the same at 700 and at
/// 1000, not where the stick has carried its body positions since), and it is the particles the
/// run cut off.
#[test]
fn a_snapped_stick_shows_its_cut_off_piece() {
    assert_eq!(chalk::render::CUT_RGB, [196, 106, 154]);
    let mut sim = chalk::Simulation::new(&snap_scene()).unwrap();
    while sim.stick().steps_taken() < 600 {
        sim.step().unwrap();
    }
    assert!(sim.stick().cut_off_pieces().is_empty());
    assert_eq!(rose_pixels(&chalk::render::stick_on_board(&sim).unwrap()), 0, "no cut-off piece before the break");
    while sim.stick().steps_taken() < 700 {
        sim.step().unwrap();
    }
    let at_700 = sim.stick().cut_off_pieces();
    let held_700 = sim.stick().held_world_positions();
    assert_eq!(at_700.len(), 1, "one piece cut off");
    let cut = (0..sim.stick().body().len()).filter(|&i| sim.stick().is_cut(i)).count();
    assert_eq!(at_700[0].len(), cut);
    assert_eq!(at_700[0].len() + held_700.len(), sim.stick().body().len());
    let lit = rose_pixels(&chalk::render::stick_on_board(&sim).unwrap());
    assert!(lit > 10_000, "{lit} rose pixels after the break");
    sim.run_to_end();
    assert_eq!(sim.stick().cut_off_pieces(), at_700, "the piece is left where it broke");
    // where the piece would be had it ridden along with the stick since the break
    let along: Vec<chalk::Vec3> =
        sim.stick().world_positions().iter().enumerate().filter(|(i, _)| sim.stick().is_cut(*i)).map(|(_, p)| *p).collect();
    assert_ne!(along, at_700[0], "the stick moved on after the break");
    assert!(rose_pixels(&chalk::render::stick_on_board(&sim).unwrap()) > 10_000);
}

/// `[fracture.pieces.shown]` `[view.data]` the viewer's page of a snapped run says which
/// particles were cut off and when: one event, in the record of the step that snapped, holding
/// exactly the particles the run cut off (replayed from the trace's `snapped`, not read from the
/// run); a run that does not snap has none.
#[test]
fn the_view_marks_the_cut_off_piece() {
    let scene = snap_scene();
    let mut sim = chalk::Simulation::new(&scene).unwrap();
    let records = sim.run_to_end();
    let snapped: Vec<usize> =
        records.iter().enumerate().filter(|(_, r)| r.snapped.as_ref().is_some_and(|s| !s.is_empty())).map(|(i, _)| i).collect();
    assert_eq!(snapped.len(), 1);
    let cut: Vec<u64> = (0..sim.stick().body().len()).filter(|&i| sim.stick().is_cut(i)).map(|i| i as u64).collect();
    let text = chalk::verify::conformance::trace_text(&scene).unwrap();
    let html = view::html_from_text(("snap", &text), None, Some(&scene), None).unwrap();
    let data = page_data(&html);
    let events = data["traces"][0]["events"].as_array().unwrap();
    let with_x: Vec<&serde_json::Value> = events.iter().filter(|e| e.get("x").is_some()).collect();
    assert_eq!(with_x.len(), 1);
    assert_eq!(with_x[0]["i"].as_u64(), Some(snapped[0] as u64));
    let got: Vec<u64> = with_x[0]["x"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(got, cut);
    let plain = common::scene(HOVER);
    let text = chalk::verify::conformance::trace_text(&plain).unwrap();
    let html = view::html_from_text(("hover", &text), None, Some(&plain), None).unwrap();
    assert!(page_data(&html)["traces"][0]["events"].as_array().unwrap().iter().all(|e| e.get("x").is_none()));
}
