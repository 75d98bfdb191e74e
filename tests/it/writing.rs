//! Writing (spec/wear.md): the hand, the wear model, the board's chalk, text and drawings, and
//! the built-in scene. Expected values are worked out here from the clauses' formulas.

use std::path::PathBuf;
use std::process::Command;

use chalk::model::{HandInput, HandMode, HandPlan};
use chalk::model::{Reading, Scene, ValidScene};
use chalk::num::vec::Vec3;
use chalk::write;

/// A straight stroke of `d` metres along u on the built-in base, in `reading`.
fn stroke(d: f64, reading: Reading, change: impl FnOnce(&mut chalk::Scene)) -> ValidScene {
    let mut base = Scene::from_toml_str(write::BASE_SCENE).unwrap().with_reading(reading).to_scene();
    change(&mut base);
    write::scene(&base.validate().unwrap(), vec![vec![[0.0, 0.0], [d, 0.0]]]).unwrap()
}

fn run(scene: &ValidScene) -> (chalk::Simulation, Vec<chalk::model::StepRecord>) {
    let mut sim = chalk::Simulation::new(scene).unwrap();
    let recs = sim.run_to_end();
    (sim, recs)
}

/// `[hand.strokes]`: a hand and the keyframes cannot both drive the stick; the error names
/// `motion.applied_force` with its place. Strokes are checked (a stroke needs a point; points are
/// in range), and the canonical TOML of a scene with a hand leaves the keyframes out.
#[test]
fn a_hand_replaces_the_keyframes() {
    let both = "[motion]\napplied_force = [[0.0, 1.0, 0.0, 0.0]]\n[hand]\nstrokes = [[[0.0, 0.0]]]\n";
    let e = Scene::from_toml_str(both).unwrap_err();
    assert_eq!(e.0.len(), 1, "{e}");
    assert_eq!((e.0[0].key.as_str(), e.0[0].line), ("motion.applied_force", Some(2)), "{e}");
    let e = Scene::from_toml_str("[hand]\nstrokes = [[[0.0, 0.0]], []]\n").unwrap_err().to_string();
    assert!(e.contains("hand.strokes (line 2, column 26): stroke 1 is invalid"), "{e}");
    let e = Scene::from_toml_str("[hand]\nstrokes = [[[0.0, 2000.0]]]\n").unwrap_err().to_string();
    assert!(e.contains("hand.strokes") && e.contains("[-1000, 1000] m"), "{e}");
    let e = Scene::from_toml_str("[hand]\nspeed_m_s = 0.1\n").unwrap_err().to_string();
    assert!(e.contains("hand.strokes: required when the scene has a [hand] table"), "{e}");
    let s = Scene::from_toml_str("[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n").unwrap();
    let text = s.to_toml();
    assert!(text.contains("[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n") && !text.contains("applied_force"), "{text}");
    assert_eq!(Scene::from_toml_str(&text).unwrap(), s);
}

/// `[hand.schedule]` `[hand.lift]`: from the tip's start, each stroke is approached at the lift
/// height, lowered onto, drawn at h = 0 and left upward, every move straight at the speed; a dot
/// presses for lift / speed; the target is linear within a move and holds after the last.
#[test]
fn the_hand_follows_its_schedule() {
    let strokes = vec![vec![[0.0, 0.0], [0.03, 0.04]], vec![[0.1, 0.0]]];
    let input = HandInput { strokes: &strokes, speed_m_s: 0.5, lift_m: 0.002, start: Vec3::new(0.0, 0.0, 0.012) };
    let plan = HandPlan::new(&input, 1.0, 100.0, 1.0, 0.01);
    let kinds: Vec<(HandMode, Vec3)> = plan.segments.iter().map(|s| (s.mode, s.to)).collect();
    let hold = HandMode::Hold;
    let press = HandMode::Press;
    assert_eq!(
        kinds,
        vec![
            (hold, Vec3::new(0.0, 0.0, 0.002)),   // down from 12 mm to the lift height
            (hold, Vec3::new(0.0, 0.0, 0.0)),     // onto the board
            (press, Vec3::new(0.03, 0.04, 0.0)),  // the stroke, 5 cm
            (hold, Vec3::new(0.03, 0.04, 0.002)), // up
            (hold, Vec3::new(0.1, 0.0, 0.002)),   // across to the dot
            (hold, Vec3::new(0.1, 0.0, 0.0)),     // down
            (press, Vec3::new(0.1, 0.0, 0.0)),    // the dot: pressed for lift / speed
            (hold, Vec3::new(0.1, 0.0, 0.002)),   // up
        ]
    );
    let durations: Vec<f64> = plan.segments.iter().map(|s| s.t1 - s.t0).collect();
    let across = (0.07f64 * 0.07 + 0.04 * 0.04).sqrt() / 0.5;
    let want = [0.01 / 0.5, 0.002 / 0.5, 0.05 / 0.5, 0.002 / 0.5, across, 0.002 / 0.5, 0.002 / 0.5, 0.002 / 0.5];
    for (d, w) in durations.iter().zip(want) {
        approx::assert_relative_eq!(*d, w, max_relative = 1e-12);
    }
    // halfway along the stroke: halfway there, moving at the stroke's velocity
    let s = &plan.segments[2];
    let mid = plan.target((s.t0 + s.t1) / 2.0);
    approx::assert_relative_eq!(mid.position[0], 0.015, max_relative = 1e-12);
    approx::assert_relative_eq!(mid.position[1], 0.02, max_relative = 1e-12);
    approx::assert_relative_eq!(mid.velocity[0], 0.3, max_relative = 1e-12);
    approx::assert_relative_eq!(mid.velocity[1], 0.4, max_relative = 1e-12);
    assert_eq!(mid.mode, HandMode::Press);
    // at the stroke's first instant the target is at its start and already moving (a segment
    // holds from its start time on; its end time belongs to the next)
    let start = plan.target(s.t0);
    approx::assert_relative_eq!(start.velocity[0], 0.3, max_relative = 1e-12);
    approx::assert_relative_eq!(start.velocity[1], 0.4, max_relative = 1e-12);
    assert_eq!((start.position, start.mode), (Vec3::new(0.0, 0.0, 0.0), HandMode::Press));
    let first = plan.target(0.0);
    assert_eq!(first.velocity, Vec3::new(0.0, 0.0, -0.5));
    let after = plan.target(plan.end_s() + 1.0);
    assert_eq!((after.position, after.velocity, after.mode), (Vec3::new(0.1, 0.0, 0.002), Vec3::zeros(), HandMode::Hold));
}

/// `[hand.coupling]` `[hand.normal]`: the grip's force is `k (target - tip) + c (rate - v)` in
/// the board's plane with `k = m w^2` and `c = 2 zeta m w`; along the normal the press while
/// drawing, the same spring on the height otherwise.
#[test]
fn the_grip_is_a_spring_and_a_damper() {
    let strokes = vec![vec![[0.0, 0.0], [0.1, 0.0]]];
    let input = HandInput { strokes: &strokes, speed_m_s: 0.2, lift_m: 0.002, start: Vec3::new(0.0, 0.0, 0.002) };
    let (m, f, zeta) = (0.009, 50.0, 0.7);
    let plan = HandPlan::new(&input, 1.5, f, zeta, m);
    // the hand starts at the lift height over the first point: no move of zero length, so down,
    // the stroke and up
    assert_eq!(plan.segments.len(), 3, "{:?}", plan.segments);
    let w = 2.0 * std::f64::consts::PI * f;
    approx::assert_relative_eq!(plan.stiffness_n_m, m * w * w, max_relative = 1e-12);
    approx::assert_relative_eq!(plan.damping_n_s_m, 2.0 * zeta * m * w, max_relative = 1e-12);
    let frame = chalk::model::BoardFrame { origin: Vec3::zeros(), u: Vec3::x(), v: Vec3::y(), n: Vec3::z() };
    let drawing = plan.target(plan.segments[1].t0 + 0.1);
    assert_eq!(drawing.mode, HandMode::Press);
    let tip = Vec3::new(drawing.position[0] - 0.001, drawing.position[1] + 0.0005, 0.0);
    let v = Vec3::new(0.1, 0.0, 0.0);
    let force = plan.force(&drawing, &tip, &v, &frame);
    approx::assert_relative_eq!(force.x, plan.stiffness_n_m * 0.001 + plan.damping_n_s_m * (0.2 - 0.1), max_relative = 1e-9);
    approx::assert_relative_eq!(force.y, -plan.stiffness_n_m * 0.0005, max_relative = 1e-9);
    assert_eq!(force.z, -1.5);
    let lifted = plan.target(plan.end_s());
    let force = plan.force(&lifted, &Vec3::new(0.1, 0.0, 0.0015), &Vec3::new(0.0, 0.0, 0.01), &frame);
    approx::assert_relative_eq!(force.z, plan.stiffness_n_m * 0.0005 - plan.damping_n_s_m * 0.01, max_relative = 1e-9);
}

/// `[hand.coupling]` `[hand.turn]`: on the built-in base the stick follows the hand: 20 ms after
/// the stroke starts its contact point (`v + omega x (tip_offset - r n)`, from the record) moves
/// within 10 % of the hand's speed, and while pressing the tip lags by less than 2 mm (the centre
/// of pressure moves over the worn facet as it forms, `[wear.patch]`).
#[test]
fn the_stick_follows_the_hand() {
    let scene = stroke(0.1, Reading::Wear, |_| {});
    let (sim, recs) = run(&scene);
    let plan = sim.stick().hand().unwrap().clone();
    let press = plan.segments.iter().find(|s| s.mode == HandMode::Press).unwrap();
    let dt = scene.run.timestep_s;
    let k = ((press.t0 + 0.020) / dt).round() as usize;
    let r = &recs[k];
    let n = Vec3::from(scene.board.normal.vec3());
    let lever = Vec3::from(r.tip_offset.unwrap()) - n * scene.chalk.particle_radius_m;
    let v = Vec3::from(r.velocity) + Vec3::from(r.omega.unwrap()).cross(&lever);
    let speed = (v - n * v.dot(&n)).norm();
    assert!((speed - scene.hand.as_ref().unwrap().speed_m_s).abs() < 0.1 * 0.2, "{speed} m/s at 20 ms");
    let lag = sim.writing().hand_lag_max_m.unwrap();
    assert!(lag < 2e-3, "lag {lag}");
}

/// `[hand.implicit]` `[hand.turn]`: the wear reading's grips are implicit, so a grip far past
/// semi-implicit Euler's bound (`w dt` = 6.3 at 2 kHz and 0.5 ms, against 0.83) is stable: the
/// stick follows the hand within a millimetre, stays near the board and writes the stroke.
#[test]
fn a_stiff_grip_is_stable_in_the_wear_reading() {
    let scene = stroke(0.03, Reading::Wear, |s| {
        let h = s.hand.as_mut().unwrap();
        h.frequency_hz = 2000.0;
        h.torsion_n_m_rad = 1.0e3;
    });
    let (sim, recs) = run(&scene);
    assert!(sim.summary().finite);
    let start = Vec3::from(scene.chalk.center_m);
    let far = recs.iter().map(|r| (Vec3::from(r.center) - start).norm()).fold(0.0, f64::max);
    assert!(far < 0.05, "the stick stays within its stroke: {far} m");
    let w = sim.writing();
    assert!(w.hand_lag_max_m.unwrap() < 1e-3, "{w:?}");
    assert!(w.sliding_distance_m > 0.02, "{w:?}");
}

/// `[wear.reading]`: where nothing slides the wear reading is the physical one: a free fall onto
/// the board gives the same centres, velocities and forces in both.
#[test]
fn the_wear_reading_is_physical_where_nothing_slides() {
    let text = "[chalk]\ncenter_m = [0.0, 0.0, 0.0405]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, -1.0]]\n[run]\ntimestep_s = 0.0005\nduration_s = 0.05\n";
    let s = Scene::from_toml_str(text).unwrap();
    let (_, p) = run(&s.with_reading(Reading::Physical));
    let (_, w) = run(&s.with_reading(Reading::Wear));
    assert!(p.iter().any(|r| r.contacts > 0), "it lands");
    for (a, b) in p.iter().zip(&w) {
        assert_eq!(
            (a.center, a.velocity, a.f_normal, a.f_friction, a.contacts),
            (b.center, b.velocity, b.f_normal, b.f_friction, b.contacts)
        );
        assert!(b.broken.is_empty() && b.work.as_ref().unwrap().iter().all(|x| x.1 == 0.0), "no slip, no work");
    }
}

/// `[wear.volume]`: one recession removes `s^2 2r` (tip-rings) or `pi Rd^2 L / n` (uniform); the
/// strip is `s` (or `sqrt(V / 2r)`) wide; the bond energy is `w V`.
#[test]
fn the_volume_one_recession_removes() {
    let s = Scene::from_toml_str("[chalk]\ntip_spacing_m = 0.0005\nparticle_radius_m = 0.0001\nwear_energy_j_m3 = 3.0e7\n").unwrap();
    let m = chalk::model::WearModel::new(&s.chalk, Reading::Wear);
    approx::assert_relative_eq!(m.volume_m3, 0.0005 * 0.0005 * 0.0002, max_relative = 1e-15);
    assert_eq!(m.width_m, 0.0005);
    approx::assert_relative_eq!(m.bond_energy_j, 3.0e7 * m.volume_m3, max_relative = 1e-15);
    let u = Scene::from_toml_str("[chalk]\nrepresentation = \"uniform\"\nparticles = 2000\n").unwrap();
    let m = chalk::model::WearModel::new(&u.chalk, Reading::Wear);
    let rd: f64 = 0.005 - 0.0002;
    approx::assert_relative_eq!(m.volume_m3, std::f64::consts::PI * rd * rd * 0.08 / 2000.0, max_relative = 1e-12);
    approx::assert_relative_eq!(m.width_m, (m.volume_m3 / 0.0004).sqrt(), max_relative = 1e-12);
}

/// `[hand.turn]` Rodrigues' rotation of `x` by the rotation vector `phi`, worked out here.
fn rodrigues(x: Vec3, phi: Vec3) -> Vec3 {
    let t = phi.norm();
    if t == 0.0 {
        return x;
    }
    let k = phi / t;
    x * t.cos() + k.cross(&x) * t.sin() + k * (k.dot(&x) * (1.0 - t.cos()))
}

/// `[wear.bond]` `[wear.patch]` `[hand.turn]`: each step the friction work
/// `W = max(0, -f_friction . dx_c)` (the contact point's displacement, the turn included) is
/// shared over the particles the record lists; a particle's work grows by its share; it is
/// flagged the step its work reaches `w V`, which it then loses. From the trace alone: every
/// share is non-negative, a particle not flagged holds less than `w V`, and the shares sum to W;
/// the worn volume is the friction work over w.
#[test]
fn bonds_break_by_frictional_work() {
    let scene = stroke(0.03, Reading::Wear, |s| s.chalk.wear_energy_j_m3 = 2.0e6);
    let (sim, recs) = run(&scene);
    let e = sim.stick().wear().bond_energy_j;
    let n = Vec3::from(scene.board.normal.vec3());
    let r_p = scene.chalk.particle_radius_m;
    let dt = scene.run.timestep_s;
    let mut work: std::collections::BTreeMap<u32, f64> = std::collections::BTreeMap::new();
    let mut flagged = 0;
    let mut shared = 0;
    for (k, r) in recs.iter().enumerate() {
        let pairs = r.work.as_ref().unwrap();
        let before_center = if k == 0 { Vec3::from(scene.chalk.center_m) } else { Vec3::from(recs[k - 1].center) };
        let phi = Vec3::from(r.omega.unwrap()) * dt;
        // the contact point before the turn: the tip offset after the step, turned back
        let cop = rodrigues(Vec3::from(r.tip_offset.unwrap()), -phi) - n * r_p;
        let dx_c = (Vec3::from(r.center) - before_center) + (rodrigues(cop, phi) - cop);
        let w = (-(Vec3::from(r.f_friction).dot(&dx_c))).max(0.0);
        let mut sum = 0.0;
        for &(id, j) in pairs {
            let before = work.get(&id).copied().unwrap_or(0.0);
            let broke = r.broken.contains(&id);
            let share = j - before + if broke { e } else { 0.0 };
            assert!(share >= -1e-12 * e, "step {}: id {id} share {share}", r.step);
            assert!(broke || j < e, "step {}: id {id} holds {j} J of {e} J unflagged", r.step);
            sum += share;
            work.insert(id, j);
            flagged += usize::from(broke);
        }
        if !pairs.is_empty() {
            shared += 1;
            approx::assert_relative_eq!(sum, w, max_relative = 1e-6, epsilon = 1e-7 * e);
        } else {
            assert!(w == 0.0 || Vec3::from(r.f_friction) == Vec3::zeros(), "step {}: work {w} with nobody touching", r.step);
        }
    }
    assert!(shared > 100, "steps that shared work: {shared}");
    assert!(flagged > 5, "bonds broke: {flagged}");
    let writing = sim.writing();
    approx::assert_relative_eq!(writing.worn_volume_m3, writing.friction_work_j / 2.0e6, max_relative = 1e-9);
}

/// `[wear.friction]`: while bonds break, the wear reading's friction stays Coulomb's
/// (`mu_k |f_normal|` while sliding); the physical reading's drops to `f_bond` per breaking
/// particle.
#[test]
fn friction_stays_coulomb_while_bonds_break() {
    let scene = stroke(0.03, Reading::Wear, |s| s.chalk.wear_energy_j_m3 = 2.0e6);
    let (_, recs) = run(&scene);
    let sliding: Vec<_> = recs.iter().filter(|r| r.collisions > 0 && r.contacts > 0 && Vec3::from(r.velocity).norm() > 0.05).collect();
    assert!(sliding.len() > 20);
    for r in &sliding {
        let n = Vec3::from(r.f_normal).norm();
        approx::assert_relative_eq!(Vec3::from(r.f_friction).norm(), 0.634 * n, max_relative = 1e-12);
    }
    let phys = stroke(0.03, Reading::Physical, |_| {});
    let (_, recs) = run(&phys);
    let low = recs.iter().filter(|r| !r.broken.is_empty()).all(|r| Vec3::from(r.f_friction).norm() < 0.634 * Vec3::from(r.f_normal).norm());
    assert!(low, "the physical reading's breaking friction is below Coulomb's");
}

/// `[wear.deposit]` `[wear.trail]` `[board.coverage]`: the chalk on the board is the worn volume,
/// it lies along the stroke, and the line has no gap: every 0.5 mm of the stroke has chalk within
/// a millimetre; most of the swept area shows chalk (the paper's readings leave dots).
#[test]
fn the_chalk_lies_along_the_stroke_without_gaps() {
    let scene = stroke(0.05, Reading::Wear, |_| {});
    let (sim, _) = run(&scene);
    let d = sim.deposits();
    approx::assert_relative_eq!(d.total_m3(), sim.writing().worn_volume_m3, max_relative = 1e-9);
    let sum: f64 = d.cells().iter().map(|c| c.1).sum();
    approx::assert_relative_eq!(sum, d.total_m3(), max_relative = 1e-9);
    let cell = chalk::model::DEPOSIT_CELL_M;
    let shows = |u: f64, v: f64| {
        d.cells().iter().any(|&((i, j), vol)| {
            ((i as f64 + 0.5) * cell - u).hypot((j as f64 + 0.5) * cell - v) < 1e-3 && chalk::model::Deposits::opacity(vol) > 0.5
        })
    };
    let tip_v = d.cells().iter().map(|c| c.0.1).sum::<i64>() as f64 / d.cells().len() as f64 * cell;
    for k in 2..98 {
        assert!(shows(k as f64 * 0.0005, tip_v), "a gap at u = {} mm", k as f64 * 0.5);
    }
    let wear_cov = sim.writing().coverage.unwrap();
    let (p, _) = run(&stroke(0.05, Reading::Physical, |_| {}));
    let phys_cov = p.writing().coverage.unwrap();
    // the wear reading's coverage is the mean opacity of the swept cells ([board.coverage]): a
    // grainy line, partly covered, never saturated
    assert!(wear_cov > 0.3 && wear_cov < 0.95 && phys_cov < 0.6, "coverage: wear {wear_cov}, physical {phys_cov}");
}

/// `[board.deposit]`: a cell's opacity is `1 - exp(-t / 1 um)` of its thickness; a square strip
/// of two cells' width lays its volume on four cells equally, and the image's pixels blend chalk
/// over the board by that opacity (values worked out by hand).
#[test]
fn the_board_image_shows_thickness() {
    let cell = chalk::model::DEPOSIT_CELL_M;
    let mut d = chalk::model::Deposits::default();
    let vol = 4.0 * cell * cell * 1.0e-6; // 1 um over four cells
    d.add(&chalk::model::Deposit {
        from: [2.0 * cell, 2.0 * cell],
        to: [2.0 * cell, 2.0 * cell],
        volume_m3: vol,
        width_m: 2.0 * cell,
        level: f64::NEG_INFINITY,
    });
    let cells = d.cells();
    // the square spans [1.5, 2.5] cells... centred on a cell corner at (2, 2): four full cells
    assert_eq!(cells.iter().map(|c| c.0).collect::<Vec<_>>(), vec![(1, 1), (1, 2), (2, 1), (2, 2)], "{cells:?}");
    for c in &cells {
        approx::assert_relative_eq!(c.1, vol / 4.0, max_relative = 1e-9);
    }
    let a = 1.0 - (-1.0f64).exp(); // 1 um against 1 um
    approx::assert_relative_eq!(chalk::model::Deposits::opacity(vol / 4.0), a, max_relative = 1e-9);
    let r = d.raster([0.0, 0.0]);
    assert_eq!((r.width, r.height), (2 + 16, 2 + 16));
    let px = |x: usize, y: usize| &r.rgb[(y * r.width + x) * 3..(y * r.width + x) * 3 + 3];
    let blend = |board: f64, chalk: f64| (board + (chalk - board) * a).round() as u8;
    assert_eq!(px(8, 8), &[blend(38.0, 245.0), blend(58.0, 245.0), blend(45.0, 240.0)]);
    assert_eq!(px(0, 0), &[38, 58, 45]);
}

/// `[output.writing]` `[cli.write]` `[cli.exit]`: `chalk write` writes the scene it ran beside
/// the outputs, its summary has the writing quantities; text outside the font, an unreadable SVG
/// or a height out of range exit 2 naming the problem.
#[test]
fn chalk_write_writes_and_refuses_bad_input() {
    let dir = std::env::temp_dir().join(format!("chalk-write-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let chalk = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_chalk")).args(args).current_dir(&dir).output().unwrap();
    let o = chalk(&["write", "hi", "--out", "hi", "--height-m", "0.02"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("hi/scene.toml")).unwrap();
    let scene = Scene::from_toml_str(&text).unwrap();
    let strokes = write::layout("hi", &write::FONT, 0.02, [0.0, 0.0]).unwrap();
    assert_eq!(scene.hand.as_ref().unwrap().strokes, strokes, "scene.toml holds the laid-out strokes");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("hi/summary.json")).unwrap()).unwrap();
    assert!(summary["worn_volume_m3"].as_f64().unwrap() > 0.0 && summary["coverage"].as_f64().unwrap() > 0.5, "{summary}");
    // a base scene of the user's keeps its keys (here the hand's lift), `--reading` overrides
    // its reading, and a blank text has nothing to draw
    let base = write::BASE_SCENE.replace("[hand]\n", "[hand]\nlift_m = 0.004\n");
    std::fs::write(dir.join("base.toml"), base).unwrap();
    let o = chalk(&["write", "hi", "--scene", "base.toml", "--reading", "physical", "--out", "b", "--height-m", "0.02"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = Scene::from_toml_str(&std::fs::read_to_string(dir.join("b/scene.toml")).unwrap()).unwrap();
    assert_eq!((b.run.reading, b.hand.as_ref().unwrap().lift_m), (Reading::Physical, 0.004));
    assert_eq!(b.hand.as_ref().unwrap().strokes, strokes);
    let o = chalk(&["write", " ", "--out", "w"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("TEXT: the text: nothing to draw"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = chalk(&["write", "caf\u{e9}", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("at character 3"), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(dir.join("bad.svg"), "<svg><path d=").unwrap();
    let o = chalk(&["write", "--svg", "bad.svg", "--out", "y"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.svg: not an SVG file"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = chalk(&["write", "a", "--height-m", "5", "--out", "z"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("height must be a finite number in [0.001, 2] m"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[write.text]`: a glyph's strokes scaled by height / 21 from the font's units, y flipped about
/// the baseline (y = 22), the pen advancing by the glyph's width; a newline goes down 32 units.
#[test]
fn text_is_laid_out_from_the_font() {
    // 'A' in the font: M9,1 L1,22 M9,1 L17,22 M4,15 L14,15, half width 9
    let s = write::layout("A\nA", &write::FONT, 0.021, [1.0, 2.0]).unwrap();
    let mm = 0.001;
    let want =
        [vec![[1.0 + 9.0 * mm, 2.0 + 21.0 * mm], [1.0 + 1.0 * mm, 2.0]], vec![[1.0 + 9.0 * mm, 2.0 + 21.0 * mm], [1.0 + 17.0 * mm, 2.0]]];
    for (got, w) in s.iter().zip(&want) {
        for (p, q) in got.iter().zip(w) {
            approx::assert_relative_eq!(p[0], q[0], max_relative = 1e-12);
            approx::assert_relative_eq!(p[1], q[1], max_relative = 1e-12);
        }
    }
    assert_eq!(s.len(), 6);
    approx::assert_relative_eq!(s[3][1][1], 2.0 - 32.0 * mm, max_relative = 1e-12); // second line's baseline
    let ab = write::layout("AB", &write::FONT, 0.021, [0.0, 0.0]).unwrap();
    let b_left = ab[3..].iter().flatten().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    assert!(b_left >= 18.0 * mm, "B starts after A's advance of 2 x 9 units: {b_left}");
    assert_eq!(
        write::layout("a\u{1}", &write::FONT, 0.05, [0.0, 0.0]).unwrap_err(),
        write::WriteError::Character { index: 1, found: '\u{1}' }
    );
}

/// `[write.fit]`: a drawing is scaled to the height asked, its lower-left corner to the origin,
/// proportions kept; a drawing of one point has nothing to draw.
#[test]
fn drawings_are_fitted() {
    let d = vec![vec![[10.0, 20.0], [30.0, 60.0]], vec![[20.0, 40.0]]];
    let f = write::fit(&d, 0.04, [0.5, 0.5]).unwrap();
    assert_eq!(f, vec![vec![[0.5, 0.5], [0.52, 0.54]], vec![[0.51, 0.52]]]);
    assert!(write::fit(&[vec![[1.0, 1.0]]], 0.04, [0.0, 0.0]).is_err());
}

/// `[write.text]` `[write.fit]` `[write.scene]` what has nothing to draw, or a height out of
/// range, is refused by name: text of blanks, an empty drawing, strokes that are all empty, a
/// height outside [MIN_HEIGHT_M, MAX_HEIGHT_M] (its ends accepted); empty strokes among others
/// are dropped; a base scene's hand keeps its keys, and one without a hand gets every hand key
/// at its default.
#[test]
fn nothing_to_draw_and_heights_out_of_range_are_refused() {
    use write::WriteError::{Empty, Height};
    let o = [0.0, 0.0];
    assert_eq!(write::layout("  \n ", &write::FONT, 0.05, o).unwrap_err(), Empty("the text"));
    assert_eq!(write::fit(&[], 0.05, o).unwrap_err(), Empty("the drawing"));
    assert_eq!(write::fit(&[vec![], vec![]], 0.05, o).unwrap_err(), Empty("the drawing"));
    let line = vec![vec![[0.0, 0.0], [1.0, 1.0]]];
    for h in [write::MIN_HEIGHT_M, write::MAX_HEIGHT_M] {
        assert!(write::layout("A", &write::FONT, h, o).is_ok() && write::fit(&line, h, o).is_ok(), "{h}");
    }
    for h in [write::MIN_HEIGHT_M.next_down(), write::MAX_HEIGHT_M.next_up(), f64::NAN, f64::INFINITY] {
        assert!(matches!(write::layout("A", &write::FONT, h, o), Err(Height(x)) if x.to_bits() == h.to_bits()), "{h}");
        assert!(matches!(write::fit(&line, h, o), Err(Height(x)) if x.to_bits() == h.to_bits()), "{h}");
    }
    let base = Scene::from_toml_str(write::BASE_SCENE).unwrap();
    assert_eq!(write::scene(&base, vec![vec![], vec![]]).unwrap_err(), Empty("the strokes"));
    let one = vec![vec![[0.02, 0.03], [0.05, 0.03]]];
    let with_gaps = write::scene(&base, vec![vec![], one[0].clone(), vec![]]).unwrap();
    assert_eq!(with_gaps, write::scene(&base, one.clone()).unwrap());
    // without a hand in the base: the defaults of a scene whose [hand] gives only its strokes
    let bare = base.edit(|s| s.hand = None).unwrap();
    let s = write::scene(&bare, one.clone()).unwrap();
    let defaults = Scene::from_toml_str("[hand]\nstrokes = [[[0.02, 0.03], [0.05, 0.03]]]\n").unwrap();
    assert_eq!(s.hand, defaults.hand);
    // with a hand in the base: its keys kept, its strokes replaced
    let high = base.edit(|s| s.hand.as_mut().unwrap().lift_m = 0.004).unwrap();
    let hand = write::scene(&high, one.clone()).unwrap().hand.clone().unwrap();
    assert_eq!((hand.lift_m, hand.strokes), (0.004, one));
}

/// `[write.scene]`: the writing scene places the stick (translated, not turned) with its tip
/// reference `lift_m` above the first point, at rest, and runs the schedule plus 50 ms.
#[test]
fn the_writing_scene_places_the_stick() {
    let base = Scene::from_toml_str(write::BASE_SCENE).unwrap();
    let s = write::scene(&base, vec![vec![[0.02, 0.03], [0.05, 0.03]]]).unwrap();
    let sim = chalk::Simulation::new(&s).unwrap();
    let tip = sim.stick().tip();
    let lift = s.hand.as_ref().unwrap().lift_m;
    approx::assert_relative_eq!(tip[0], 0.02, epsilon = 1e-12);
    approx::assert_relative_eq!(tip[1], 0.03, epsilon = 1e-12);
    approx::assert_relative_eq!(tip[2], lift, epsilon = 1e-12);
    assert_eq!(s.chalk.axis, base.chalk.axis);
    let end = sim.stick().hand().unwrap().end_s();
    let dt = s.run.timestep_s;
    approx::assert_relative_eq!(s.run.duration_s, ((end + write::SETTLE_S) / dt).ceil() * dt, max_relative = 1e-12);
}

/// `[hand.coupling]` `[board.frame]` the tip's `[u, v, h]` is measured from the board's point:
/// moving the board and the stick by the same vector (along the board and off it) leaves it
/// the same, as it leaves a point's board coordinates (the point moved too); `board_uv` undoes
/// `board_point_at`.
#[test]
fn the_tip_is_measured_from_the_board_point() {
    let base = Scene::from_toml_str(write::BASE_SCENE).unwrap();
    let s = write::scene(&base, vec![vec![[0.02, 0.03], [0.05, 0.03]]]).unwrap();
    let d = [0.3, -0.2, 0.1];
    let moved = s
        .edit(|m| {
            for (k, dk) in d.iter().enumerate() {
                m.board.point_m[k] += dk;
                m.chalk.center_m[k] += dk;
            }
        })
        .unwrap();
    let (sa, sb) = (chalk::Simulation::new(&s).unwrap(), chalk::Simulation::new(&moved).unwrap());
    let (a, b) = (sa.stick().tip(), sb.stick().tip());
    for k in 0..3 {
        approx::assert_relative_eq!(a[k], b[k], epsilon = 1e-12);
    }
    // and so are a world point's board coordinates, and the world point at given ones
    let q = chalk::num::vec::Vec3::new(0.11, 0.07, 0.02);
    let dq = chalk::num::vec::Vec3::from(d);
    let (ua, ub) = (sa.stick().board().uv(&q), sb.stick().board().uv(&(q + dq)));
    approx::assert_relative_eq!(ua[0], ub[0], epsilon = 1e-12);
    approx::assert_relative_eq!(ua[1], ub[1], epsilon = 1e-12);
    let uvh = chalk::num::vec::Vec3::new(0.04, -0.01, 0.003);
    let shift = sb.stick().board().world(&uvh) - sa.stick().board().world(&uvh);
    approx::assert_relative_eq!((shift - dq).norm(), 0.0, epsilon = 1e-12);
    // uv undoes world
    let back = sb.stick().board().uv(&sb.stick().board().world(&uvh));
    approx::assert_relative_eq!(back[0], uvh[0], epsilon = 1e-12);
    approx::assert_relative_eq!(back[1], uvh[1], epsilon = 1e-12);
}

/// `[scene.builtin]`: the built-in scene writes "chalk" in the wear reading, inside the
/// timestep limit (no warning), as a continuous line; `chalk default-scene` prints it, and the
/// conformance scene `builtin` is it.
#[test]
fn the_built_in_scene_writes() {
    let s = write::builtin();
    assert_eq!(s.run.reading, Reading::Wear);
    assert_eq!(s.hand.as_ref().unwrap().strokes, write::layout("chalk", &write::FONT, write::DEFAULT_HEIGHT_M, [0.0, 0.0]).unwrap());
    let (sim, _) = run(&s);
    assert!(sim.warnings().is_empty(), "{:?}", sim.warnings());
    let w = sim.writing();
    assert!(w.coverage.unwrap() > 0.3 && w.worn_volume_m3 > 0.0, "{w:?}");
    let printed = Command::new(env!("CARGO_BIN_EXE_chalk")).arg("default-scene").output().unwrap();
    assert_eq!(Scene::from_toml_str(&String::from_utf8(printed.stdout).unwrap()).unwrap(), s);
    let case = std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/conformance/builtin.toml")).unwrap();
    assert_eq!(Scene::from_toml_str(&case).unwrap(), s, "scenes/conformance/builtin.toml is the built-in scene");
}

/// `[write.fit]` `[cli.write]`: the conformance scene `write-svg` holds the strokes `chalk write
/// --svg scenes/drawings/star.svg --height-m 0.03` lays out.
#[test]
fn the_svg_scene_is_what_chalk_write_lays_out() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("chalk-write-svg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(env!("CARGO_BIN_EXE_chalk"))
        .args(["write", "--svg"])
        .arg(root.join("scenes/drawings/star.svg"))
        .args(["--height-m", "0.03", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ran = Scene::from_toml_str(&std::fs::read_to_string(dir.join("scene.toml")).unwrap()).unwrap();
    let case = Scene::from_toml_str(&std::fs::read_to_string(root.join("scenes/conformance/write-svg.toml")).unwrap()).unwrap();
    assert_eq!(ran, case);
    let strokes = &ran.hand.as_ref().unwrap().strokes;
    let v = strokes.iter().flatten().map(|p| p[1]);
    let (lo, hi) = v.clone().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    approx::assert_relative_eq!(hi - lo, 0.03, max_relative = 1e-9);
    assert!(strokes.len() >= 2, "the star and the circle");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[wear.settle]`: in the wear reading a pressed stick never leaves the board when its touching
/// particle recedes: every step of a stroke after the first contact, up to the lift, touches;
/// the physical reading's stick does leave it.
#[test]
fn a_pressed_stick_stays_on_the_board() {
    let check = |reading| {
        let scene = stroke(0.05, reading, |s| s.chalk.wear_energy_j_m3 = 2.0e6);
        let (sim, recs) = run(&scene);
        let plan = sim.stick().hand().unwrap().clone();
        let press = plan.segments.iter().find(|s| s.mode == HandMode::Press).unwrap();
        let dt = scene.run.timestep_s;
        let pressing: Vec<_> =
            recs.iter().filter(|r| (r.step as f64 - 1.0) * dt > press.t0 + 0.005 && (r.step as f64) * dt < press.t1).collect();
        let receded = pressing.iter().filter(|r| !r.receded.is_empty()).count();
        let airborne = pressing.iter().filter(|r| r.contacts == 0).count();
        (receded, airborne)
    };
    let (receded, airborne) = check(Reading::Wear);
    assert!(receded > 10 && airborne == 0, "wear: {receded} recessions, {airborne} steps touching nothing");
    let (receded, airborne) = check(Reading::Physical);
    assert!(receded > 10 && airborne > 0, "physical: {receded} recessions, {airborne} steps touching nothing");
}

/// `[run.finite]` `[num.stability]` `[board.deposit]` an explicit grip past its stability bound
/// (the physical reading, 1 kHz at 0.5 ms: `w dt` 3.1 against 0.83) runs off until its values are
/// not finite: the run stops there as not finite, and laying the chalk of a stick flung that far
/// panics nowhere (the strip bound: it panicked on an i64 overflow before). The same grip in the
/// wear reading, implicit, writes its stroke and stays finite.
#[test]
fn a_runaway_grip_is_not_a_finite_run() {
    let text = "[chalk]\nradius_m = 0.005\nlength_m = 0.04\nparticle_radius_m = 0.0005\nsides = 12\ntip_spacing_m = 0.002\nring_spacing_m = 0.005\n[hand]\nstrokes = [[[0.0, 0.0]]]\nfrequency_hz = 1000.0\n[run]\nreading = \"physical\"\ntimestep_s = 0.0005\n";
    let base = Scene::from_toml_str(text).unwrap();
    let s = write::scene(&base, vec![vec![[0.0, 0.0], [0.02, 0.0]]]).unwrap();
    let (sim, recs) = run(&s);
    assert!(!sim.summary().finite, "a runaway is not a finite run");
    assert!((recs.len() as u64) < s.steps(), "it stops: {} of {} steps", recs.len(), s.steps());
    let (w, _) = run(&s.with_reading(Reading::Wear));
    assert!(w.summary().finite && w.writing().worn_volume_m3 > 0.0);
}
