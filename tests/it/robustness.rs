//! Bad input gets an error value naming what is wrong, never a panic: scenes built in code,
//! hostile `[start]` states and reference traces (issue 9's defects, each once a panic).

use chalk::Scene;
use chalk::model::applied_force;
use chalk::num::vec::Vec3;

/// `[motion.applied]`: with no keyframes (possible only in code) the hand's force is zero,
/// not an index panic; a valid scene always has one.
#[test]
fn the_hand_without_keyframes_is_zero() {
    assert_eq!(applied_force(&[], 0.5), Vec3::zeros());
    assert_eq!(applied_force(&[[1.0, 2.0, 3.0, 4.0]], 0.0), Vec3::new(2.0, 3.0, 4.0));
    assert_eq!(applied_force(&[[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 0.0, 0.0]], 0.25), Vec3::new(0.5, 0.0, 0.0));
}

/// `[scene.start]`: a `[start]` that does not fit the field is an error naming the key (the
/// simulation is set up through a `Result`, never a panic).
#[test]
fn a_start_that_does_not_fit_is_an_error() {
    let text = "[run]\nreading = \"physical\"\n[start]\nstep = 3\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 4000000\n";
    let s = Scene::from_toml_str(text).unwrap();
    let e = chalk::Simulation::new(&s).expect_err("too many contacts");
    assert!(matches!(e, chalk::RunError::Start(ref st) if st.key == "start.contacts"), "{e}");
    assert!(e.to_string().contains("more than the scene's"), "{e}");
    // every particle may have collided, not one more; the last id is an id, the next is not
    let n = chalk::Simulation::new(&Scene::from_toml_str("[run]\nreading = \"physical\"\n").unwrap()).unwrap().header().particles;
    let with =
        |c: u64, extra: &str| Scene::from_toml_str(&text.replace("contacts = 4000000", &format!("contacts = {c}\n{extra}"))).unwrap();
    assert!(chalk::Simulation::new(&with(n as u64, &format!("flagged = [{}]", n - 1))).is_ok());
    let e = chalk::Simulation::new(&with(n as u64 + 1, "")).expect_err("one contact more than particles");
    assert!(matches!(e, chalk::RunError::Start(ref st) if st.key == "start.contacts"), "{e}");
    let e = chalk::Simulation::new(&with(0, &format!("flagged = [{n}]"))).expect_err("one past the last id");
    assert!(e.to_string().contains(&format!("start.flagged[0] = {n} is not a particle id")), "{e}");
    let s = Scene::from_toml_str(&text.replace("contacts = 4000000", "contacts = 0\nflagged = [999999]")).unwrap();
    let e = chalk::Simulation::new(&s).expect_err("no such particle");
    assert!(matches!(e, chalk::RunError::Start(ref st) if st.key == "start.flagged"), "{e}");
    assert!(e.to_string().contains("start.flagged[0] = 999999 is not a particle id"), "{e}");
}

/// `[num.stability]`: the reach guard is an error value naming `chalk.density_kg_m3`.
#[test]
fn the_reach_guard_is_an_error_value() {
    let s = Scene::from_toml_str("[chalk]\ndensity_kg_m3 = 1e-300\n[motion]\napplied_force = [[0.0, 1e9, 0.0, -1e9]]\n").unwrap();
    match chalk::Simulation::new(&s) {
        Err(chalk::RunError::Unreachable(r)) => {
            assert!(r.reach_m > 1e150 && r.mass_kg > 0.0, "{r:?}");
            assert!(r.to_string().starts_with("chalk.density_kg_m3:"));
        }
        other => panic!("expected the reach guard, got {:?}", other.map(|_| ())),
    }
}

fn trace_with_initial_step(step: &str, records: &[&str]) -> chalk::trace::Decoded {
    let sim = chalk::Simulation::new(&Scene::paper()).unwrap();
    let header =
        chalk::trace::encode_header(&sim.header()).replacen("\"initial\":{\"step\":0", &format!("\"initial\":{{\"step\":{step}"), 1);
    // built by hand: `trace::decode` itself refuses a record whose step does not follow the
    // initial one ([trace.format]), and these are the teacher's own guards
    chalk::trace::Decoded {
        header: serde_json::from_str(&header).unwrap(),
        records: records.iter().map(|r| serde_json::from_str(r).unwrap()).collect(),
    }
}

/// `[compare.modes]`: a reference trace with a hostile initial step (u64::MAX, so the next
/// step overflows) is refused with the record's number, not an overflow panic.
#[test]
fn a_hostile_initial_step_is_an_error() {
    let r = trace_with_initial_step(&u64::MAX.to_string(), &["{\"step\":0}"]);
    let e = chalk::verify::teacher::reference_starts(&r).expect_err("does not follow");
    assert!(e.to_string().starts_with("record 1: step 0 does not follow step 18446744073709551615"), "{e}");
    let e = chalk::verify::teacher::teacher_forced(&Scene::paper(), &r).expect_err("refused");
    assert!(e.to_string().contains("record 1"), "{e}");
    let text = format!("{}\n{{\"step\":0}}\n", chalk::trace::encode_header(&r.header));
    let e = chalk::trace::decode(&text).expect_err("[trace.format] a step before the initial one");
    assert_eq!(e.to_string(), "line 2: step 0 after step 18446744073709551615: records go in step order");
}

/// `[compare.modes]`: a reference whose state before a step is not one the scene can run from
/// is refused naming that step (the one after the state's): a start at or past the run's end
/// (`[scene.start]`), and a start with more contacts than the field has particles.
#[test]
fn a_reference_state_the_scene_cannot_run_from_names_the_step() {
    let n = Scene::paper().steps();
    let record = |step: u64| {
        format!("{{\"step\":{step},\"center\":[0.0,0.0,0.04],\"velocity\":[0.0,0.0,0.0],\"contacts\":0,\"broken\":[],\"receded\":[]}}")
    };
    let r = trace_with_initial_step(&n.to_string(), &[&record(n + 1)]);
    let e = chalk::verify::teacher::teacher_forced(&Scene::paper(), &r).expect_err("past the end");
    assert!(matches!(e, chalk::verify::teacher::TeacherError::Scene { step, .. } if step == n + 1), "{e}");
    assert!(e.to_string().starts_with(&format!("before step {}: ", n + 1)) && e.to_string().contains("start.step"), "{e}");
    let r = trace_with_initial_step("7", &[&record(8)]);
    let mut r = r;
    r.header.initial.contacts = 4_000_000;
    let e = chalk::verify::teacher::teacher_forced(&Scene::paper(), &r).expect_err("too many contacts");
    assert!(matches!(e, chalk::verify::teacher::TeacherError::Start { step: 8, .. }), "{e}");
    assert!(e.to_string().starts_with("before step 8: "), "{e}");
}

/// `[trace.format]`: an unreadable trace is an error naming the line.
#[test]
fn an_unreadable_trace_names_the_line() {
    assert_eq!(chalk::trace::decode("").unwrap_err(), chalk::trace::TraceError::Empty);
    let e = chalk::trace::decode("{\"format\":1}").unwrap_err();
    assert!(matches!(e, chalk::trace::TraceError::Line { line: 1, .. }), "{e}");
    let sim = chalk::Simulation::new(&Scene::paper()).unwrap();
    let text = format!("{}\n\nnot json\n", chalk::trace::encode_header(&sim.header()));
    assert!(chalk::trace::decode(&text).unwrap_err().to_string().starts_with("line 3: not JSON"));
    // a header of another format is not a chalk trace, whatever else it holds
    let header = chalk::trace::encode_header(&sim.header());
    assert!(chalk::trace::decode(&format!("{header}\n")).is_ok());
    let other = header.replacen("\"format\":\"chalk-trace\"", "\"format\":\"chalk-trace2\"", 1);
    assert_ne!(other, header);
    let e = chalk::trace::decode(&format!("{other}\n")).unwrap_err();
    assert_eq!(e.to_string(), "line 1: format is \"chalk-trace2\", expected \"chalk-trace\"");
}

/// `[num.stability]` the reach of the spec's formula, written from its words: `T`, `v0`, `F`,
/// `reach = (4 * (v0 + (F / m + |g|) * T)) * T`, and the physical mass `density * pi * R * R * L`;
/// `T` is the run's `steps * dt` (`duration_s / 0.02` steps).
fn spec_reach(density: f64, hand: bool, steps: u32) -> f64 {
    let (r_stick, l, g) = (0.005f64, 0.08f64, 9.81f64);
    let m = density * std::f64::consts::PI * r_stick * r_stick * l;
    let t = f64::from(steps) * 0.02;
    let (v0, f) = if hand {
        let (press, mu_s, speed, w) = (1e3, 0.7, 10.0, std::f64::consts::TAU * 1e4);
        (speed, (press + mu_s * (press + m * g)) + (m * w) * speed)
    } else {
        (1e3, (1e9f64 * 1e9 + 1e9 * 1e9).sqrt())
    };
    (4.0 * (v0 + (f / m + g) * t)) * t
}

/// `[num.stability]` the overflow refusal decides by the spec's formula exactly: densities one
/// step either side of where the formula crosses 1e150 are refused and accepted as it says, with
/// keyframes and with a hand (the drive bound), in the physical reading, for runs of 1 s and
/// of 2.5 s (at 1 s, `T` and `1 / T` are the same).
#[test]
fn the_reach_guard_is_the_spec_formula() {
    for (hand, steps) in [(false, 50), (true, 50), (false, 125), (true, 125)] {
        let driver = if hand {
            "[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\nspeed_m_s = 10.0\npress_n = 1000.0\nfrequency_hz = 10000.0\n"
        } else {
            "[chalk]\nvelocity_m_s = [1000.0, 0.0, 0.0]\n[motion]\napplied_force = [[0.0, 1e9, 0.0, -1e9]]\n"
        };
        // bisect on the density (reach falls as the mass grows)
        let (mut lo, mut hi) = (1e-300f64, 1.0f64);
        assert!(spec_reach(lo, hand, steps) > 1e150 && spec_reach(hi, hand, steps) <= 1e150);
        for _ in 0..2000 {
            let mid = (lo * hi).sqrt();
            if mid <= lo || mid >= hi {
                break;
            }
            if spec_reach(mid, hand, steps) > 1e150 { lo = mid } else { hi = mid }
        }
        for (density, refused) in [(lo / (1.0 + 1e-12), true), (hi * (1.0 + 1e-12), false)] {
            let duration = f64::from(steps) * 0.02;
            let text = format!("{driver}\n[run]\nreading = \"physical\"\nduration_s = {duration:?}\n");
            let text = if text.starts_with("[chalk]") {
                text.replacen("[chalk]\n", &format!("[chalk]\ndensity_kg_m3 = {density:?}\n"), 1)
            } else {
                format!("[chalk]\ndensity_kg_m3 = {density:?}\n{text}")
            };
            let s = Scene::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
            let r = chalk::Simulation::new(&s);
            assert_eq!(
                matches!(r, Err(chalk::RunError::Unreachable(_))),
                refused,
                "hand {hand}, {steps} steps, density {density:e}: reach {:e}",
                spec_reach(density, hand, steps)
            );
        }
    }
}

/// `[scene.start]` the rules of a start the spec lists, each an error naming its key: a recession
/// of a particle already worn away by the list's earlier recessions, a recession of an interior
/// particle (no part in contact), a flag on a worn-away particle, and work outside the wear
/// reading; the same ids within the rules are accepted.
#[test]
fn start_rules_are_errors_naming_the_key() {
    let base = "[chalk]\nlength_m = 0.002\nradius_m = 0.001\nparticle_radius_m = 0.0002\ntip_spacing_m = 0.0005\nsides = 6\n";
    let start = |reading: &str, extra: &str| {
        format!(
            "{base}[run]\nreading = \"{reading}\"\n[start]\nstep = 3\ncenter_m = [0.0, 0.0, 0.0012]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 1\n{extra}"
        )
    };
    let key_of = |text: &str| match chalk::Simulation::new(&Scene::from_toml_str(text).unwrap_or_else(|e| panic!("{e}"))) {
        Err(chalk::RunError::Start(e)) => Some(e.key),
        Err(e) => panic!("{e}"),
        Ok(_) => None,
    };
    // particle 0 is on the tip disc: 2 mm of stick takes it past the back after 5 recessions of 0.4 mm
    assert_eq!(key_of(&start("literal", "receded = [0, 0, 0, 0]\nflagged = [0]\n")), None);
    assert_eq!(key_of(&start("literal", "receded = [0, 0, 0, 0, 0, 0, 0, 0]\n")), Some("start.receded"));
    assert_eq!(key_of(&start("literal", "receded = [0, 0, 0, 0, 0, 0]\nflagged = [0]\n")), Some("start.flagged"));
    assert_eq!(key_of(&start("literal", "work_ids = [1]\nwork_j = [1e-9]\n")), Some("start.work_ids"));
    assert_eq!(key_of(&start("wear", "work_ids = [1]\nwork_j = [1e-9]\n")), None);
    // the physical uniform field has interior particles: one of them cannot recede
    let uniform = "[chalk]\nrepresentation = \"uniform\"\nparticles = 400\n[run]\nreading = \"physical\"\n";
    let s = Scene::from_toml_str(uniform).unwrap();
    let field = chalk::model::generate(&s.chalk, s.run.reading, s.run.seed);
    let interior = field.surface.iter().position(|on| !on).expect("an interior particle") as u32;
    let text = format!(
        "{uniform}[start]\nstep = 1\ncenter_m = [0.0, 0.0, 0.0401]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\nreceded = [{interior}]\n"
    );
    assert_eq!(key_of(&text), Some("start.receded"));
}

/// `[run.finite]` `[num.stability]` a held stick whose explicit grip is unstable (the physical
/// reading, 200 Hz at 2 ms: `w dt = 2.5`, past the limit of about 0.83 at `zeta = 1`) runs off
/// towards overflow; once it is farther from its start than the spec's reach (the hand's drive
/// bound and gravity, `(4 * (v0 + (F / m + |g|) * T)) * T`, written from its words here) plus
/// twice its length and diameter, the run stops there, not finite, the distance reported, and
/// `chalk run` exits 3 naming why; the same scene at 0.5 ms (`w dt = 0.63`) writes to its end.
#[test]
fn a_grip_that_runs_off_stops_the_run() {
    let scene = |dt: f64| {
        format!(
            "[hand]\nstrokes = [[[0.0, 0.0], [0.05, 0.0]]]\nfrequency_hz = 200.0\n[run]\nreading = \"physical\"\ntimestep_s = {dt:?}\nduration_s = 0.3\n"
        )
    };
    let s = Scene::from_toml_str(&scene(0.002)).unwrap();
    let mut sim = chalk::Simulation::new(&s).unwrap();
    let records = sim.run_to_end();
    let sum = sim.summary();
    assert!(!sum.finite && (records.len() as u64) < s.steps(), "{sum:?}");
    // the reach from the spec's words: m, F = press + mu_s (press + m g) + m w v, v0 = hand speed
    let (m, g, v, press, mu) = (sum.mass_kg, 9.81f64, 0.2f64, 1.0f64, 0.7f64);
    let w = std::f64::consts::TAU * 200.0;
    let f = (press + mu * (press + m * g)) + (m * w) * v;
    let t = s.steps() as f64 * 0.002;
    let bound = (4.0 * (v + (f / m + g) * t)) * t + 2.0 * (0.08 + 2.0 * 0.005);
    let last = records.last().unwrap();
    let c0 = sim.header().initial.center;
    let d = ((last.center[0] - c0[0]).powi(2) + (last.center[1] - c0[1]).powi(2) + (last.center[2] - c0[2]).powi(2)).sqrt();
    assert!(last.center.iter().all(|x| x.is_finite()));
    assert_eq!(sum.left_reach_m, Some(d));
    assert!(d > bound, "{d} against {bound}");
    // the step before was within it: the run stopped at the first step past the bound
    let prev = &records[records.len() - 2];
    let dp = ((prev.center[0] - c0[0]).powi(2) + (prev.center[1] - c0[1]).powi(2) + (prev.center[2] - c0[2]).powi(2)).sqrt();
    assert!(dp <= bound, "{dp} against {bound}");
    let dir = std::env::temp_dir().join(format!("chalk-runaway-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.toml"), scene(0.002)).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_chalk")).args(["trace", "s.toml"]).current_dir(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("farther than the hand and gravity can carry it ([num.stability])"));
    let _ = std::fs::remove_dir_all(&dir);
    let stable = Scene::from_toml_str(&scene(0.0005)).unwrap();
    let mut sim = chalk::Simulation::new(&stable).unwrap();
    assert_eq!(sim.run_to_end().len() as u64, stable.steps());
    assert!(sim.summary().finite && sim.summary().left_reach_m.is_none());
}
