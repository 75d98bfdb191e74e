//! The trace: `[trace.format]` `[trace.floats]` `[trace.determinism]` `[trace.hash]`
//! `[plan.stages]` `[plan.outputs]` `[run.finite]` `[board.raster]` `[output.formats]`
//! `[num.arith]` `[num.unit]` `[particles.surface]`.

use crate::common;

use chalk::StageId;
use chalk::{Scene, Simulation, export, trace};
use common::{scene, with_reading};

fn encoded(s: &chalk::model::ValidScene) -> String {
    let mut sim = Simulation::new(s).unwrap();
    let mut out = trace::encode_header(&sim.header()) + "\n";
    while let Some(r) = sim.step() {
        out += &trace::encode_record(&r);
        out.push('\n');
    }
    out
}

/// `[plan.records-only]` a run that keeps its records only (`chalk trace`, the harness's
/// reference traces, batches and teacher forcing) prints the trace of a run that lays the
/// board's chalk, byte for byte, and its plan leaves the deposits out: every conformance scene
/// with a trace, in each of its readings, and the built-in writing scene in each reading
/// (the wear reading's strips, contact levels and textured board among them).
#[test]
fn a_records_only_run_prints_the_full_runs_trace() {
    use chalk::verify::conformance::{self, Expect, scene_for};
    let mut scenes = Vec::new();
    for case in conformance::cases().unwrap() {
        if matches!(case.expect, Expect::Trace | Expect::Warn) {
            for &reading in &case.readings {
                scenes.push((format!("{} {}", case.name, reading.as_str()), scene_for(&case, reading).unwrap()));
            }
        }
    }
    for r in [chalk::Reading::Literal, chalk::Reading::Physical, chalk::Reading::Wear] {
        scenes.push((format!("built-in {}", r.as_str()), chalk::write::builtin().with_reading(r)));
    }
    let mut laid = 0;
    for (name, scene) in &scenes {
        let Ok(sim) = Simulation::new(scene) else { continue };
        laid += usize::from(sim.plan().keeps(StageId::BoardDeposits));
        assert!(!sim.records_only().plan().keeps(StageId::BoardDeposits), "{name}");
        assert_eq!(conformance::trace_run(scene).unwrap().0, encoded(scene), "{name}");
    }
    assert!(laid >= 4, "only {laid} of the scenes lay chalk in a full run");
}

const WRITING: &str = "[chalk]\ncenter_m = [0.0, 0.0, 0.03724]\naxis = [0.5, 0.0, -0.8660254037844386]\n";

/// `[trace.determinism]` `[trace.hash]` `[num.arith]`: the same scene twice gives the same bytes
/// (and the same hash); a different seed on a random field gives different bytes.
#[test]
fn same_scene_gives_identical_bytes() {
    for reading in ["literal", "physical"] {
        let s = with_reading(WRITING, reading);
        let a = encoded(&s);
        assert_eq!(a, encoded(&s));
        assert_eq!(trace::hash(&a), trace::hash(&encoded(&s)));
    }
    let u = scene("[chalk]\nrepresentation = \"uniform\"\nparticles = 500\n[run]\nseed = 3\nduration_s = 0.1\n");
    let v = u.edit(|v| v.run.seed = 4).unwrap();
    assert_ne!(encoded(&u), encoded(&v));
}

/// `[trace.format]` `[trace.floats]`: the header comes first with the initial state; record k
/// holds step k at t = k dt; every float reads back to the same bits.
#[test]
fn trace_layout_and_float_round_trip() {
    let s = with_reading(WRITING, "physical");
    let text = encoded(&s);
    let d = trace::decode(&text).expect("decodes");
    assert_eq!(d.header.version, trace::TRACE_VERSION);
    assert_eq!(d.header.initial.center, s.chalk.center_m);
    assert_eq!(d.records.len() as u64, s.steps());
    let mut sim = Simulation::new(&s).unwrap();
    for (k, rec) in d.records.iter().enumerate() {
        let ours = sim.step().unwrap();
        assert_eq!(rec["step"].as_u64(), Some(k as u64 + 1));
        assert_eq!(rec["t"].as_f64(), Some((k as f64 + 1.0) * 0.02));
        for (key, want) in [
            ("center", ours.center),
            ("velocity", ours.velocity),
            ("f_normal", ours.f_normal),
            ("f_friction", ours.f_friction),
            ("f_net", ours.f_net),
        ] {
            let arr: Vec<f64> = rec[key].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            for c in 0..3 {
                assert_eq!(arr[c].to_bits(), want[c].to_bits(), "{key} bits at step {}", k + 1);
            }
        }
        for key in ["collisions", "corrections", "broken", "receded", "marks"] {
            assert!(!rec[key].is_null(), "record has {key}");
        }
    }
}

/// `[plan.stages]` `[plan.outputs]`: switched-off outputs are left out of the plan, with a reason.
#[test]
fn plan_leaves_out_what_is_not_asked_for() {
    let s = scene("[output]\nboard_png = false\nmesh = false\n");
    let p = chalk::plan(&s);
    assert!(!p.keeps(StageId::BoardRaster) && !p.keeps(StageId::Mesh) && p.keeps(StageId::TraceEncode));
    assert!(p.stages.iter().find(|x| x.name == "mesh").unwrap().why.contains("output.mesh = false"));
    let z = scene("[run]\nduration_s = 0.0\n");
    assert!(!chalk::plan(&z).keeps(StageId::Step));
    // [particles.surface]: only the physical uniform field needs a surface selection
    assert!(chalk::plan(&scene("[chalk]\nrepresentation = \"uniform\"\n[run]\nreading = \"physical\"\n")).keeps(StageId::ParticlesSurface));
    assert!(!chalk::plan(&Scene::paper()).keeps(StageId::ParticlesSurface));
}

/// `[run.finite]`: an extreme but valid scene stays finite, and the flag is reported.
#[test]
fn extreme_scene_stays_finite() {
    let s = scene(
        "[chalk]\ndensity_kg_m3 = 0.001\nbond_force_n = 0.0\n[motion]\napplied_force = [[0.0, 1000000000.0, 0.0, -1000000000.0]]\n[run]\nduration_s = 0.2\n",
    );
    let mut sim = Simulation::new(&s).unwrap();
    sim.run_to_end();
    assert!(sim.summary().finite);
}

/// `[board.raster]` `[output.formats]` `[num.unit]`: the raster shows chalk where marks are and
/// the PNG decodes to the same pixels; the PLY header counts the points.
#[test]
fn raster_png_and_ply() {
    let s = with_reading(WRITING, "physical");
    let mut sim = Simulation::new(&s).unwrap();
    sim.run_to_end();
    assert!(!sim.marks().marks.is_empty());
    let r = sim.marks().raster(0.0002, sim.initial_uv());
    assert_eq!(r.m_per_px, 0.0001);
    let m = sim.marks().marks[0];
    let px = ((m.u - r.origin_uv[0]) / r.m_per_px) as usize;
    let py = r.height - 1 - ((m.v - r.origin_uv[1]) / r.m_per_px) as usize;
    let i = (py * r.width + px) * 3;
    assert!(r.rgb[i] > 150, "chalk-white pixel under a mark: {}", r.rgb[i]);
    assert!(r.rgb[0] < 60, "board-green corner");
    let bytes = export::png(&r);
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width as usize, info.height as usize), (r.width, r.height));
    assert_eq!(&buf[..info.buffer_size()], &r.rgb[..]);
    let ply = export::ply_points(&sim.stick().world_positions());
    assert!(ply.contains(&format!("element vertex {}\n", sim.stick().len())));
    assert_eq!(chalk::num::vec::unit_or_zero(&nalgebra::Vector3::new(3.0, 0.0, 4.0)), nalgebra::Vector3::new(0.6, 0.0, 0.8));
}

/// The digits (no point, no trailing zeros but one) and the decimal exponent of a `{:e}` text.
fn sci_digits(e: &str) -> (String, i32) {
    let (mantissa, exp) = e.split_once('e').unwrap();
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    let trimmed = digits.trim_end_matches('0');
    (if trimmed.is_empty() { "0".to_string() } else { trimmed.to_string() }, exp.parse().unwrap())
}

/// `[trace.floats]` the layout of a float, written from the spec's words: the shortest
/// round-trip digits (here from Rust's `{:e}`, an independent shortest formatter, and its exact
/// expansion for ties), positional for decimal exponents -5..=15, else `d.ddde±N`.
fn spec_float(x: f64) -> String {
    if x == 0.0 {
        return if x.is_sign_negative() { "-0.0".into() } else { "0.0".into() };
    }
    let sign = if x.is_sign_negative() { "-" } else { "" };
    let (mut digits, mut exp) = sci_digits(&format!("{:e}", x.abs()));
    // a tie between two shortest decimals goes to the even last digit: `{:e}` rounds it up, so
    // when the exact value is the truncation followed by a single 5, take the truncation if even
    let (exact, exact_exp) = sci_digits(&format!("{:.800e}", x.abs()));
    let n = digits.len();
    let rest = exact[n.min(exact.len())..].trim_end_matches('0');
    if rest == "5" && exact.as_bytes()[n - 1] % 2 == 0 {
        digits = exact[..n].trim_end_matches('0').to_string();
        exp = exact_exp;
    }
    let n = digits.len() as i32;
    let body = if (-5..=15).contains(&exp) {
        if exp >= n - 1 {
            format!("{digits}{}.0", "0".repeat((exp - n + 1) as usize))
        } else if exp >= 0 {
            format!("{}.{}", &digits[..=exp as usize], &digits[exp as usize + 1..])
        } else {
            format!("0.{}{digits}", "0".repeat((-exp - 1) as usize))
        }
    } else {
        let rest = if n > 1 { format!(".{}", &digits[1..]) } else { String::new() };
        format!("{}{rest}e{}{}", &digits[..1], if exp < 0 { '-' } else { '+' }, exp.abs())
    };
    format!("{sign}{body}")
}

/// `[trace.floats]` the spec's layout is serde_json's, on the spec's examples, on decimal
/// boundaries and on a hundred thousand random binary64 bit patterns (every exponent).
#[test]
fn the_float_layout_is_the_one_the_spec_gives() {
    for (x, want) in [
        (1.0, "1.0"),
        (1425.0, "1425.0"),
        (1e15, "1000000000000000.0"),
        (0.634, "0.634"),
        (12345.678, "12345.678"),
        (0.0004, "0.0004"),
        (0.00001, "0.00001"),
        (1e-6, "1e-6"),
        (1.5e-7, "1.5e-7"),
        (1e16, "1e+16"),
        (f64::MAX, "1.7976931348623157e+308"),
        (5e-324, "5e-324"),
        (-0.0, "-0.0"),
        // exactly 1096351047260804.25: both 17-digit neighbours are nearest, the even one is taken
        (f64::from_bits(0x430f2900f5c4d422), "1096351047260804.2"),
    ] {
        assert_eq!(spec_float(x), want, "the rule on {x:?}");
        assert_eq!(serde_json::to_string(&x).unwrap(), want, "serde_json on {x:?}");
    }
    let mut rng = chalk::num::rng::SplitMix64::new(5);
    let mut checked = 0;
    while checked < 100_000 {
        let x = f64::from_bits(rng.next_u64());
        if !x.is_finite() {
            continue;
        }
        let near = [x, (x * 1e6).round() / 1e6, 10f64.powi((x.to_bits() % 40) as i32 - 20)];
        for y in near.into_iter().filter(|y| y.is_finite()) {
            assert_eq!(serde_json::to_string(&y).unwrap(), spec_float(y), "bits {:#x}", y.to_bits());
            checked += 1;
        }
    }
}

/// The pushout conformance scene and the state before each step of its run, as `[start]`s.
fn pushout_and_its_starts() -> (chalk::model::ValidScene, Vec<chalk::model::Start>) {
    let scene = chalk::Scene::from_toml_str(&std::fs::read_to_string("scenes/conformance/pushout.toml").unwrap()).unwrap();
    let (trace, _) = chalk::verify::conformance::trace_run(&scene).unwrap();
    let starts = chalk::verify::teacher::reference_starts(&chalk::trace::decode(&trace).unwrap()).unwrap();
    (scene, starts)
}

/// `[output.formats]` `[scene.start]` summary.json's totals are the sums and extremes of the
/// records the run made, for a whole run and for one resumed at step 4 (its means over its own
/// steps, not over the steps before the start).
#[test]
fn the_summary_is_the_records_totals_also_when_resumed() {
    let (scene, starts) = pushout_and_its_starts();
    let mut resumed = scene.to_scene();
    resumed.start = Some(chalk::model::Start { steps: None, ..starts[4].clone() });
    for s in [scene.clone(), resumed.validate().unwrap()] {
        let mut sim = Simulation::new(&s).unwrap();
        let recs = sim.run_to_end();
        let sum = sim.summary();
        let from = s.start.as_ref().map_or(0, |st| st.step);
        assert_eq!(recs.len() as u64, s.steps() - from);
        assert_eq!(sum.steps, s.steps());
        let crossing: usize = recs.iter().map(|r| r.crossing).sum();
        assert!(crossing > 0);
        assert_eq!(sum.crossing_per_step_mean, crossing as f64 / recs.len() as f64, "from step {from}");
        assert_eq!(sum.crossing_per_step_max, recs.iter().map(|r| r.crossing).max().unwrap());
        assert_eq!(sum.corrections, recs.iter().map(|r| u64::from(r.corrections)).sum::<u64>());
        assert_eq!(sum.max_correction_iterations, recs.iter().map(|r| r.corrections).max().unwrap());
        assert_eq!(sum.correction_bound_hits, recs.iter().filter(|r| r.correction_bound_hit).count() as u64);
        assert_eq!(sum.marks, recs.iter().map(|r| r.marks.len() as u64).sum::<u64>());
        assert_eq!(sum.broken, recs.iter().map(|r| r.broken.len() as u64).sum::<u64>());
        assert_eq!(sum.receded, recs.iter().map(|r| r.receded.len() as u64).sum::<u64>());
        assert!(sum.finite);
    }
}

/// `[scene.start]` `[trace.format]` a run resumed at step 4 for 2 steps: its header's initial
/// time is 4 dt, it makes exactly records 5 and 6 and then stops; `[scene.warnings]` a scene
/// warned about says so through the simulation too; the simulation's Debug is a short account.
#[test]
fn a_resumed_run_starts_at_its_step_and_takes_its_steps() {
    let (scene, starts) = pushout_and_its_starts();
    let mut s = scene.to_scene();
    s.start = Some(chalk::model::Start { steps: Some(2), ..starts[4].clone() });
    let s = s.validate().unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.header().initial.step, 4);
    assert_eq!(sim.header().initial.t, 4.0 * s.run.timestep_s);
    assert_eq!((sim.total_steps(), sim.stop_step()), (s.steps(), 6));
    assert!(s.steps() > 6);
    let recs = sim.run_to_end();
    assert_eq!(recs.iter().map(|r| r.step).collect::<Vec<_>>(), vec![5, 6]);
    assert!(sim.step().is_none());
    let debug = format!("{sim:?}");
    assert!(debug.starts_with("Simulation {") && debug.contains(&s.hash()) && debug.contains("step: 6"), "{debug}");
    let warned = chalk::Scene::from_toml_str(&std::fs::read_to_string("scenes/conformance/warn-stability.toml").unwrap()).unwrap();
    let w = Simulation::new(&warned).unwrap().warnings();
    assert!(w.iter().any(|(k, _)| *k == "run.timestep_s"), "{w:?}");
}

/// `[plan.outputs]` `[wear.bond]` leaving the board image out (no strips laid) changes no
/// physics: the wear reading's work, wear and recessions are those of the run that draws.
#[test]
fn leaving_the_board_out_keeps_the_wear() {
    let run = |board: bool| {
        let s = Scene::from_toml_str(&format!("{WRITING}[run]\nreading = \"wear\"\nduration_s = 0.4\n[output]\nboard_png = {board}\n"))
            .unwrap();
        let mut sim = Simulation::new(&s).unwrap();
        sim.run_to_end();
        let w = sim.writing();
        (w.worn_volume_m3, w.friction_work_j, sim.summary().receded)
    };
    let drawn = run(true);
    assert!(drawn.0 > 0.0 && drawn.1 > 0.0, "{drawn:?}");
    assert_eq!(run(false), drawn);
}
