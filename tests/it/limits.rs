//! The safety limits, at their boundaries: `[scene.contradictions]` (the tip-rings particle
//! bound), `[scene.ranges]`.

use chalk::Scene;
use chalk::model::MAX_PARTICLES;
use chalk::model::tip_rings_upper_bound;

fn tip_rings(radius: f64, tip: f64, length: f64, ring: f64, sides: u32) -> String {
    format!(
        "[chalk]\nrepresentation = \"tip-rings\"\nradius_m = {radius:?}\ntip_spacing_m = {tip:?}\nlength_m = {length:?}\nring_spacing_m = {ring:?}\nsides = {sides}\nparticle_radius_m = 0.0001\n"
    )
}

/// `[scene.contradictions]` the bound is `(2 floor(R/s) + 1)^2 + (floor(L/ring) + 1) sides`:
/// with R = 0.5, s = 0.125 (m = 4, 81 disc points), L = 1, ring = 0.25 (5 rings) and 6 sides,
/// 81 + 30 = 111; and it bounds the generated count, the rings exactly (what it leaves out is
/// the disc's square corners).
#[test]
fn the_tip_rings_bound_is_its_formula_and_bounds_the_field() {
    let s = Scene::from_toml_str(&tip_rings(0.5, 0.125, 1.0, 0.25, 6)).unwrap();
    assert_eq!(tip_rings_upper_bound(&s.chalk), 111.0);
    let mut rng = 0x9e3779b97f4a7c15u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut checked = 0;
    for _ in 0..40 {
        let (radius, length) = (0.002 + 0.006 * next(), 0.004 + 0.03 * next());
        let tip = radius / (1.0 + 9.0 * next());
        let ring = 0.0005 + 0.004 * next();
        let sides = 3 + (next() * 40.0) as u32;
        let Ok(s) = Scene::from_toml_str(&tip_rings(radius, tip, length, ring, sides)) else { continue };
        let n = chalk::Simulation::new(&s).unwrap().summary().particles as f64;
        let bound = tip_rings_upper_bound(&s.chalk);
        let m = (radius / tip).floor();
        let rings = ((length / ring).floor() + 1.0) * f64::from(sides);
        assert!(n <= bound, "{n} particles over the bound {bound}");
        // the disc is at least its inscribed square's points, so the slack is the corners'
        let inscribed = (2.0 * (m / std::f64::consts::SQRT_2).floor() + 1.0).powi(2);
        assert!(n >= inscribed + rings - f64::from(sides), "{n} against {inscribed} + {rings}");
        checked += 1;
    }
    assert!(checked >= 30, "only {checked} of the drawn sticks were valid");
}

/// `[scene.contradictions]` a tip-rings stick of exactly MAX_PARTICLES by the bound is valid,
/// one more side (5,000,000 + 199,999) is refused naming chalk.tip_spacing_m: m = 2 (25 disc
/// points), 199,999 rings (L / ring = 199,998 exactly, powers of two) of 25 sides.
#[test]
fn the_particle_bound_is_inclusive() {
    let tip = 1.0 / 1024.0;
    let ring = 1.0 / 32768.0;
    let length = 199_998.0 * ring;
    let at = Scene::from_toml_str(&tip_rings(2.5 * tip, tip, length, ring, 25)).unwrap();
    assert_eq!(tip_rings_upper_bound(&at.chalk), MAX_PARTICLES as f64);
    let e = Scene::from_toml_str(&tip_rings(2.5 * tip, tip, length, ring, 26)).unwrap_err().to_string();
    assert!(e.contains("chalk.tip_spacing_m") && e.contains("at most 5000000"), "{e}");
    assert!(e.contains("5.200e6"), "the count asked for: {e}");
}

/// `[hull.format]` a point file's header may announce at most MAX_POINTS points: one more is
/// refused at the header's line, naming the limit; exactly MAX_POINTS is read (and then found
/// short); a mesh file's vertex count likewise.
#[test]
fn the_point_limit_is_inclusive() {
    use chalk::geom::MAX_POINTS;
    use chalk::geom::{parse_mesh, parse_points};
    let over = parse_points(&format!("3\n{}\n0 0 0\n", MAX_POINTS + 1)).unwrap_err();
    assert_eq!(over.line, 2);
    assert_eq!(over.message, format!("point count {}: at most {MAX_POINTS} points", MAX_POINTS + 1));
    let at = parse_points(&format!("3\n{MAX_POINTS}\n0 0 0\n")).unwrap_err();
    assert_eq!(at.message, format!("the header says {MAX_POINTS} points but 1 follow"));
    assert_eq!(parse_points("3\n1\n0 0 0\n").unwrap(), vec![chalk::num::vec::Vec3::zeros()]);
    let over = parse_mesh(&format!("OFF\n{} 0 0\n", MAX_POINTS + 1)).unwrap_err();
    assert!(over.message.contains(&format!("at most {MAX_POINTS}")), "{over}");
    let at = parse_mesh(&format!("OFF\n{MAX_POINTS} 0 0\n")).unwrap_err();
    assert!(!at.message.contains("at most"), "{at}");
}

/// `[scene.ranges]` a run may have at most MAX_STEPS steps (`round(duration / timestep)`,
/// `[run.steps]`): with a timestep of 2^-4 s, 6,250,000 s is exactly MAX_STEPS steps and is
/// valid; 1/16 s more is one step over and is refused, naming run.duration_s.
#[test]
fn the_step_limit_is_inclusive() {
    use chalk::model::MAX_STEPS;
    let run = |duration: f64| Scene::from_toml_str(&format!("[run]\ntimestep_s = 0.0625\nduration_s = {duration:?}\n"));
    let at = run(MAX_STEPS as f64 / 16.0).unwrap();
    assert_eq!(at.steps(), MAX_STEPS);
    let e = run((MAX_STEPS + 1) as f64 / 16.0).unwrap_err().to_string();
    assert!(e.contains("run.duration_s") && e.contains(&format!("at most {MAX_STEPS} steps")), "{e}");
}

/// `[num.stability]` with no acceleration at all (no gravity, no applied force) the travel is
/// `|v0| dt`, and the largest timestep within a particle diameter is `2 r / |v0|`: with
/// r = 0.2 mm and v0 = 0.5 m/s, 0.8 ms; the paper's 20 ms carries the stick 10 mm.
#[test]
fn the_travel_limit_without_acceleration_is_the_diameter_over_the_speed() {
    let s = Scene::from_toml_str(
        "[chalk]\nvelocity_m_s = [0.3, 0.0, -0.4]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n",
    )
    .unwrap();
    let sim = chalk::Simulation::new(&s).unwrap();
    let w = chalk::model::stability_warning(&s, sim.header().mass_kg);
    let (key, msg) = w.first().expect("0.02 s at 0.5 m/s is 25 particle diameters");
    assert_eq!(*key, "run.timestep_s");
    let limit: f64 = msg.rsplit("run.timestep_s <= ").next().unwrap().split(' ').next().unwrap().parse().unwrap();
    approx::assert_relative_eq!(limit, 2.0 * 0.0002 / 0.5, max_relative = 1e-3);
    assert!(msg.contains("1.000e-2 m"), "{msg}");
}

/// `[num.stability]` the warning: outside the limit it names the largest timestep within it,
/// and a scene at that timestep is not warned about.
#[test]
fn the_travel_limit_with_acceleration_is_where_a_dt2_over_2_is_the_diameter() {
    let s = Scene::from_toml_str("[run]\nreading = \"physical\"\n").unwrap();
    let sim = chalk::Simulation::new(&s).unwrap();
    let w = chalk::model::stability_warning(&s, sim.header().mass_kg);
    let (key, msg) = w.first().expect("the paper's 0.02 s is outside the limit");
    assert_eq!(*key, "run.timestep_s");
    let limit: f64 = msg.rsplit("run.timestep_s <= ").next().unwrap().split(' ').next().unwrap().parse().unwrap();
    // at the limit the travel is the particle diameter: a = F/m + g, d = a dt^2 / 2
    let a = (0.5f64.hypot(1.0)) / sim.header().mass_kg + 9.81;
    approx::assert_relative_eq!(a * limit * limit / 2.0, 2.0 * s.chalk.particle_radius_m, max_relative = 1e-3);
    let ok = s
        .edit(|ok| {
            ok.run.timestep_s = limit * 0.99;
            ok.run.duration_s = ok.run.timestep_s * 10.0;
        })
        .unwrap();
    assert!(chalk::model::stability_warning(&ok, sim.header().mass_kg).is_empty());
    assert!(chalk::Simulation::new(&ok).unwrap().warnings().is_empty());
    // the limit the warning names is `travel_limit_s`, where a dt^2 / 2 is the diameter (the
    // stick starts at rest); without a hand the grip has no limit
    let exact = chalk::model::travel_limit_s(&s, sim.header().mass_kg);
    approx::assert_relative_eq!(a * exact * exact / 2.0, 2.0 * s.chalk.particle_radius_m, max_relative = 1e-12);
    approx::assert_relative_eq!(exact, limit, max_relative = 1e-3);
    assert_eq!(chalk::model::grip_limit_s(&s), f64::INFINITY);
}

/// `[num.stability]` a stick that starts moving: the travel limit is the timestep where
/// `|v0| dt + a dt^2 / 2` is the particle diameter (`|v0|` = 0.5 m/s, `a` = 1 N / m + 9.81); with
/// nothing driving it (no force, no gravity), where `|v0| dt` is.
#[test]
fn the_travel_limit_of_a_moving_stick_counts_its_start_speed() {
    use chalk::model::travel_limit_s;
    let s = Scene::from_toml_str("[chalk]\nvelocity_m_s = [0.3, 0.0, 0.4]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, -1.0]]\n").unwrap();
    let mass = chalk::Simulation::new(&s).unwrap().header().mass_kg;
    let (v0, a, d) = (0.5, 1.0 / mass + 9.81, 2.0 * s.chalk.particle_radius_m);
    let dt = travel_limit_s(&s, mass);
    approx::assert_relative_eq!(v0 * dt + a * dt * dt / 2.0, d, max_relative = 1e-12);
    let still = Scene::from_toml_str(
        "[chalk]\nvelocity_m_s = [0.3, 0.0, 0.4]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n",
    )
    .unwrap();
    approx::assert_relative_eq!(travel_limit_s(&still, mass), d / v0, max_relative = 1e-15);
}

/// `[scene.ranges]` `motion.applied_force` takes 1 to MAX_KEYFRAMES rows: an empty list and
/// one row more than the limit are refused, naming the key; exactly the limit is read.
#[test]
fn the_keyframe_list_limit_is_inclusive() {
    use chalk::model::MAX_KEYFRAMES;
    let rows = |n: usize| {
        let r: Vec<String> = (0..n).map(|k| format!("[{k}.0, 0.0, 0.0, -1.0]")).collect();
        Scene::from_toml_str(&format!("[motion]\napplied_force = [{}]\n", r.join(", ")))
    };
    for n in [0, MAX_KEYFRAMES + 1] {
        let e = rows(n).unwrap_err().to_string();
        assert!(e.contains("motion.applied_force") && e.contains(&format!("1 to {MAX_KEYFRAMES} arrays")), "{n} rows: {e}");
    }
    assert_eq!(rows(MAX_KEYFRAMES).unwrap().motion.applied_force.len(), MAX_KEYFRAMES);
}

/// `[num.stability]` `[hand.coupling]` a hand's driving force bound is its press, plus static
/// friction on press and weight, plus the pull `m w v` that brings the stick to the hand's
/// speed within a grip period: with press 2 N, mu_s 0.5, m = 0.01 kg, |g| = 10 m/s^2,
/// f = 5 Hz and v = 0.3 m/s, 2 + 0.5 (2 + 0.1) + 0.01 (10 pi) 0.3 = 3.05 + 0.03 pi N.
#[test]
fn a_hands_drive_bound_is_press_friction_and_grip_pull() {
    let s = Scene::from_toml_str(
        "[board]\nmu_static = 0.5\nmu_kinetic = 0.4\n[motion]\ngravity_m_s2 = [0.0, 0.0, -10.0]\n[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\npress_n = 2.0\nfrequency_hz = 5.0\nspeed_m_s = 0.3\n",
    )
    .unwrap();
    let f = chalk::model::drive_bound_n(&s, 0.01);
    approx::assert_relative_eq!(f, 3.05 + 0.03 * std::f64::consts::PI, max_relative = 1e-12);
    approx::assert_relative_eq!(chalk::model::drive_acceleration(&s, 0.01), f / 0.01 + 10.0, max_relative = 1e-12);
}

/// `[scene.ranges]` a `[start]` list (ids or works) of up to `MAX_IDS` items is accepted, one
/// more is not (the limit is inclusive; checked on the count, so no list that long is built).
#[test]
fn the_start_list_limit_is_inclusive() {
    use chalk::model::{MAX_IDS, ids_fit};
    assert!(ids_fit(0) && ids_fit(MAX_IDS));
    assert!(!ids_fit(MAX_IDS + 1));
}

/// `[num.stability]` `[hand.coupling]` the grip's warning: semi-implicit Euler keeps an undamped
/// spring (`hand.damping_ratio = 0`) stable only for `w dt < 2` (`w = 2 pi frequency_hz`), so
/// the lowest frequency with `w dt` at least 2 at the paper's 20 ms is warned about, naming
/// `hand.frequency_hz` and the timestep that keeps within the bound, and the frequency just below
/// it is not.
#[test]
fn the_grip_is_warned_about_from_w_dt_of_two() {
    let dt = 0.02;
    let wdt = |f: f64| std::f64::consts::TAU * f * dt;
    // the lowest float frequency whose w dt is at least 2 (bits are ordered like positive floats)
    let mut f = 2.0 / (std::f64::consts::TAU * dt);
    while wdt(f) >= 2.0 {
        f = f64::from_bits(f.to_bits() - 1);
    }
    while wdt(f) < 2.0 {
        f = f64::from_bits(f.to_bits() + 1);
    }
    let below = f64::from_bits(f.to_bits() - 1);
    let grip = |hz: f64| {
        let s = Scene::from_toml_str(&format!(
            "[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\nfrequency_hz = {hz:?}\ndamping_ratio = 0.0\n[run]\ntimestep_s = {dt:?}\n"
        ))
        .unwrap();
        let sim = chalk::Simulation::new(&s).unwrap();
        chalk::model::stability_warning(&s, sim.header().mass_kg).into_iter().find(|(k, _)| *k == "hand.frequency_hz")
    };
    let (_, msg) = grip(f).unwrap_or_else(|| panic!("w dt = {} at {f} Hz", wdt(f)));
    assert!(
        msg.contains("w dt = 2.000") && msg.contains(&format!("run.timestep_s < {:.3e} s", 2.0 / (std::f64::consts::TAU * f))),
        "{msg}"
    );
    assert_eq!(grip(below), None, "{below} Hz: w dt = {}", wdt(below));
    let s = Scene::from_toml_str(&format!("[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\nfrequency_hz = {f:?}\ndamping_ratio = 0.0\n"))
        .unwrap();
    assert_eq!(chalk::model::grip_limit_s(&s), 2.0 / (std::f64::consts::TAU * f));
    assert_eq!(grip(f / 2.0), None);
}

/// `[num.stability]` `[hand.implicit]` a critically damped grip (the default `damping_ratio = 1`)
/// under semi-implicit Euler is stable only for `w dt < 2 (sqrt 2 - 1) = 0.828` (the step's
/// matrix `[[1 - a^2, a (1 - 2a)], [-a, 1 - 2a]]` has trace `2 - a^2 - 2a` and determinant
/// `1 - 2a`; `1 + trace + det > 0` needs `a^2 + 4a < 4`), so it is warned about at `w dt` 0.85
/// and not at 0.80; the wear reading's implicit grip is warned about at neither, and its limit
/// is infinite.
#[test]
fn a_damped_grip_is_warned_about_below_two() {
    let dt = 0.0005;
    let warned = |wdt: f64, reading: &str| {
        let f = wdt / (std::f64::consts::TAU * dt);
        let s = Scene::from_toml_str(&format!(
            "[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\nfrequency_hz = {f:?}\n[run]\ntimestep_s = {dt:?}\nreading = \"{reading}\"\n"
        ))
        .unwrap();
        let sim = chalk::Simulation::new(&s).unwrap();
        let w = chalk::model::stability_warning(&s, sim.header().mass_kg).into_iter().any(|(k, _)| k == "hand.frequency_hz");
        (w, chalk::model::grip_limit_s(&s))
    };
    let bound = 2.0 * (2.0f64.sqrt() - 1.0);
    approx::assert_relative_eq!(chalk::model::grip_stability_limit(1.0), bound, max_relative = 1e-15);
    let (w, limit) = warned(0.85, "physical");
    assert!(w, "w dt 0.85 is past the damped bound");
    approx::assert_relative_eq!(limit, bound / (0.85 / dt), max_relative = 1e-12);
    assert!(!warned(0.80, "physical").0, "w dt 0.80 is within it");
    assert_eq!(warned(0.85, "wear"), (false, f64::INFINITY));
    assert_eq!(warned(3.0, "wear"), (false, f64::INFINITY));
}

/// The messages of `key`'s errors when `toml` is read (none when it is valid).
fn key_errors(r: Result<chalk::model::ValidScene, chalk::model::SceneErrors>, key: &str) -> Vec<String> {
    match r {
        Ok(_) => vec![],
        Err(e) => e.0.into_iter().filter(|e| e.key == key).map(|e| e.message).collect(),
    }
}

/// `[scene.ranges]` `hand.strokes`: 1 to MAX_STROKES strokes, at most MAX_STROKE_POINTS points in
/// all, each coordinate of magnitude at most 1000 m; every limit inclusive, in the file and in a
/// scene built in code.
#[test]
fn the_stroke_limits_are_inclusive() {
    use chalk::model::{MAX_STROKE_POINTS, MAX_STROKES};
    let file = |strokes: &str| key_errors(Scene::from_toml_str(&format!("[hand]\nstrokes = {strokes}\n")), "hand.strokes");
    let many = |n: usize, point: &str| format!("[{}]", vec![format!("[{point}]"); n].join(", "));
    assert!(file(&many(MAX_STROKES, "[0.0, 0.0]")).is_empty());
    assert!(!file(&many(MAX_STROKES + 1, "[0.0, 0.0]")).is_empty());
    let long = |n: usize| format!("[[{}]]", vec!["[0.0, 0.0]"; n].join(", "));
    assert!(file(&long(MAX_STROKE_POINTS)).is_empty());
    assert!(!file(&long(MAX_STROKE_POINTS + 1)).is_empty());
    // the points of several strokes add up
    let two = format!("[[{}], [[0.0, 0.0]]]", vec!["[0.0, 0.0]"; MAX_STROKE_POINTS].join(", "));
    assert!(file(&two)[0].contains("stroke 1 is invalid"));
    let over = 1000f64.next_up();
    assert!(file("[[[1000.0, -1000.0], [-1000.0, 1000.0]]]").is_empty());
    assert!(!file(&format!("[[[0.0, 0.0], [{over:?}, 0.0]]]")).is_empty());
    assert!(!file(&format!("[[[0.0, {:?}]]]", -over)).is_empty());

    let hand = Scene::from_toml_str("[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n").unwrap();
    let code = |strokes: Vec<Vec<[f64; 2]>>| key_errors(hand.edit(|s| s.hand.as_mut().unwrap().strokes = strokes), "hand.strokes");
    assert!(code(vec![vec![[0.0, 0.0]]; MAX_STROKES]).is_empty());
    assert!(!code(vec![vec![[0.0, 0.0]]; MAX_STROKES + 1]).is_empty());
    assert!(code(vec![vec![[0.0, 0.0]; MAX_STROKE_POINTS]]).is_empty());
    assert!(!code(vec![vec![[0.0, 0.0]; MAX_STROKE_POINTS], vec![[0.0, 0.0]]]).is_empty());
    assert!(code(vec![vec![[1000.0, -1000.0]], vec![[-1000.0, 1000.0]]]).is_empty());
    assert!(code(vec![vec![[0.0, 0.0]], vec![[0.0, -over]]])[0].contains("stroke 1 is invalid"));
    assert!(code(vec![vec![[over, 0.0]]])[0].contains("stroke 0 is invalid"));
    assert!(code(vec![vec![[0.0, 0.0]], vec![]])[0].contains("stroke 1 is invalid"));
}

/// `[scene.ranges]` `motion.applied_force`: a row's time in [0, 1e9] s and each force
/// component in [-1e9, 1e9] N, both ends included, in the file and in code; the row count's
/// limit in code as in the file (`the_keyframe_list_limit_is_inclusive`).
#[test]
fn the_keyframe_values_are_bounded_inclusively() {
    use chalk::model::{MAX_FORCE_N, MAX_KEYFRAME_TIME_S, MAX_KEYFRAMES};
    let file = |rows: &str| key_errors(Scene::from_toml_str(&format!("[motion]\napplied_force = {rows}\n")), "motion.applied_force");
    let (t, f) = (MAX_KEYFRAME_TIME_S, MAX_FORCE_N);
    assert!(file(&format!("[[0.0, {f:?}, {:?}, {f:?}], [{t:?}, 0.0, 0.0, {:?}]]", -f, -f)).is_empty());
    for bad in [
        format!("[[{:?}, 0.0, 0.0, 0.0]]", (0.0f64).next_down()),
        format!("[[0.0, 0.0, 0.0, 0.0], [{:?}, 0.0, 0.0, 0.0]]", t.next_up()),
        format!("[[0.0, {:?}, 0.0, 0.0]]", f.next_up()),
        format!("[[0.0, 0.0, 0.0, {:?}]]", -f.next_up()),
    ] {
        let e = file(&bad);
        assert!(!e.is_empty() && e[0].contains("is invalid"), "{bad}: {e:?}");
    }
    let code = |rows: Vec<[f64; 4]>| key_errors(Scene::paper().edit(|s| s.motion.applied_force = rows), "motion.applied_force");
    assert!(code(vec![[0.0, f, -f, f], [t, 0.0, 0.0, -f]]).is_empty());
    assert!(code(vec![[0.0, 0.0, 0.0, 0.0], [t.next_up(), 0.0, 0.0, 0.0]])[0].contains("row 1 is invalid"));
    assert!(code(vec![[0.0, 0.0, -f.next_up(), 0.0]])[0].contains("row 0 is invalid"));
    let rows = |n: usize| (0..n).map(|k| [k as f64, 0.0, 0.0, -1.0]).collect::<Vec<_>>();
    assert!(code(rows(MAX_KEYFRAMES)).is_empty());
    assert!(code(rows(MAX_KEYFRAMES + 1))[0].contains(&format!("{} rows", MAX_KEYFRAMES + 1)));
}

/// `[scene.ranges]` a 3-vector in a scene built in code: each component of magnitude at most its
/// bound (1000 m for `chalk.center_m`), the bound included, the offending component named.
#[test]
fn a_vector_built_in_code_is_bounded_inclusively() {
    let code = |c: [f64; 3]| key_errors(Scene::paper().edit(|s| s.chalk.center_m = c), "chalk.center_m");
    let over = 1000f64.next_up();
    assert!(code([1000.0, -1000.0, 1000.0]).is_empty());
    assert!(code([0.0, 0.0, -over])[0].contains(&format!("component {} is out of range", -over)));
    assert!(code([over, 0.0, 0.0])[0].contains(&format!("component {over} is out of range")));
}

/// `[num.stability]` the travel warning's bound is inclusive: at v0 = 0.5 m/s without
/// acceleration, a timestep of 0.8 ms carries the stick exactly one particle diameter (0.4 mm;
/// both products are exact: halving, and scaling by powers of two) and is not warned about; the
/// next float up is.
#[test]
fn a_step_of_exactly_a_diameter_is_not_warned_about() {
    let at = |dt: f64| {
        let s = Scene::from_toml_str(&format!(
            "[chalk]\nvelocity_m_s = [0.5, 0.0, 0.0]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\ntimestep_s = {dt:?}\nduration_s = 0.1\n"
        ))
        .unwrap();
        let mass = chalk::Simulation::new(&s).unwrap().header().mass_kg;
        chalk::model::stability_warning(&s, mass).iter().any(|(k, _)| *k == "run.timestep_s")
    };
    assert_eq!(0.5 * 0.0008, 2.0 * 0.0002);
    assert!(!at(0.0008));
    assert!(at(0.0008f64.next_up()));
}

/// `[num.stability]` the reach guard refuses a mass that is not a positive finite number,
/// whatever the reach comes to (an infinite mass would make it 0).
#[test]
fn the_reach_guard_refuses_a_mass_that_is_not_positive_and_finite() {
    let s = Scene::paper();
    assert!(chalk::model::reachable(&s, 0.01).is_ok());
    for m in [f64::INFINITY, f64::NAN, -0.01, 0.0] {
        assert!(chalk::model::reachable(&s, m).is_err(), "mass {m}");
    }
}
