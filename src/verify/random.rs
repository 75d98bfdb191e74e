//! Generated scenes for differential testing (`[conformance.random]`): small valid scenes drawn
//! from a seed, covering every reading, both representations, hands and keyframes, tilted sticks
//! and boards, scenes placed through the board, weak bonds that wear particles away, tight
//! correction bounds and `[start]` states; and the smaller scenes a divergent one is shrunk
//! through. Values in, values out: running an implementation is the command line's job.

use crate::model::{Direction, Hand, Reading, Representation, Scene, Start, ValidScene};
use crate::num::rng::SplitMix64;
use crate::num::vec::{Vec3, cross, dot, norm};
use crate::sim::Simulation;
use crate::trace;
use crate::verify::teacher::reference_starts;

/// Most draws tried for one valid scene before giving up (each draw is valid far more often
/// than not; the bound keeps the generator total).
const MAX_DRAWS: u32 = 1000;

/// One generated scene and what it was drawn to exercise.
#[derive(Debug, Clone)]
pub struct Generated {
    /// `random-SEED-INDEX`.
    pub name: String,
    /// The scene.
    pub scene: ValidScene,
    /// Its regimes, in words (`tip-rings wear hand start ...`).
    pub about: String,
}

// `[conformance.random]` the same scenes on every machine: the generator's logarithms, exponentials,
// sines and cosines are CORE-MATH's, correctly rounded, not the platform's libm

fn log_uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    core_math::exp(rng.uniform(core_math::log(lo), core_math::log(hi)))
}

fn chance(rng: &mut SplitMix64, p: f64) -> bool {
    rng.uniform(0.0, 1.0) < p
}

fn pick<T: Copy>(rng: &mut SplitMix64, items: &[T]) -> T {
    items[(rng.next_u64() % items.len() as u64) as usize]
}

/// A unit vector at `angle` from `axis`, at a random azimuth.
fn tilted(rng: &mut SplitMix64, axis: Vec3, angle: f64) -> Vec3 {
    let helper = if axis.x.abs() < 0.9 { Vec3::new(1.0, 0.0, 0.0) } else { Vec3::new(0.0, 1.0, 0.0) };
    let u = cross(&axis, &helper);
    let u = u / norm(&u);
    let v = cross(&axis, &u);
    let az = rng.uniform(0.0, std::f64::consts::TAU);
    axis * core_math::cos(angle) + (u * core_math::cos(az) + v * core_math::sin(az)) * core_math::sin(angle)
}

fn direction(v: Vec3, scale: f64) -> Direction {
    Direction::new([v.x * scale, v.y * scale, v.z * scale]).expect("a generated direction is one")
}

/// The stick: its representation, sizes and particles.
fn draw_stick(rng: &mut SplitMix64, s: &mut Scene) -> &'static str {
    let c = &mut s.chalk;
    c.radius_m = rng.uniform(0.0015, 0.004);
    c.length_m = rng.uniform(0.003, 0.02);
    if chance(rng, 0.6) {
        c.representation = Representation::TipRings;
        c.tip_spacing_m = rng.uniform(0.0004, 0.001);
        c.ring_spacing_m = rng.uniform(0.0005, 0.002);
        c.sides = rng.uniform(6.0, 25.0) as u32;
        c.particle_radius_m = rng.uniform(0.1, 0.45) * c.tip_spacing_m.min(c.radius_m);
        "tip-rings"
    } else {
        c.representation = Representation::Uniform;
        c.particles = rng.uniform(50.0, 600.0) as u32;
        c.particle_radius_m = rng.uniform(0.05, 0.2) * c.radius_m;
        "uniform"
    }
}

/// The board, the stick's pose on it and its motion; returns the board's normal and a
/// tangent basis, and the regime words.
fn draw_pose(rng: &mut SplitMix64, s: &mut Scene, words: &mut Vec<&'static str>) -> (Vec3, Vec3, Vec3) {
    let up = Vec3::new(0.0, 0.0, 1.0);
    let n = if chance(rng, 0.6) {
        up
    } else {
        let angle = rng.uniform(0.0, 1.5);
        tilted(rng, up, angle)
    };
    s.board.normal = direction(n, rng.uniform(0.5, 3.0));
    let n = s.board.normal.vec3();
    s.board.point_m = [rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01)];
    let theta = if chance(rng, 0.3) { 0.0 } else { rng.uniform(0.0, 1.05) };
    if theta > 0.0 {
        words.push("tilted");
    }
    s.chalk.axis = direction(tilted(rng, -n, theta), rng.uniform(0.5, 3.0));
    let (r, big_r, l) = (s.chalk.particle_radius_m, s.chalk.radius_m, s.chalk.length_m);
    let h0 = rng.uniform(-1.5 * r, 3.0 * r);
    if h0 < 0.0 {
        words.push("through");
    }
    let d = s.chalk.axis.vec3();
    let lift = h0 - dot(&d, &n) * (l / 2.0) + big_r * core_math::sin(theta);
    let u = cross(&n, &tilted(rng, n, 1.0));
    let u = u / norm(&u);
    let v = cross(&n, &u);
    let p = Vec3::from(s.board.point_m) + n * lift + u * rng.uniform(-0.002, 0.002);
    s.chalk.center_m = [p.x, p.y, p.z];
    if chance(rng, 0.5) {
        let w = u * rng.uniform(-0.2, 0.2) + n * rng.uniform(-0.1, 0.02);
        s.chalk.velocity_m_s = [w.x, w.y, w.z];
    }
    if chance(rng, 0.3) {
        let angle = rng.uniform(0.0, 0.8);
        let g = tilted(rng, -n, angle) * rng.uniform(0.0, 30.0);
        s.motion.gravity_m_s2 = [g.x, g.y, g.z];
    }
    (n, u, v)
}

/// The driver: keyframes, or a hand writing short strokes.
fn draw_driver(rng: &mut SplitMix64, s: &mut Scene, frame: (Vec3, Vec3, Vec3), words: &mut Vec<&'static str>) {
    let (n, u, v) = frame;
    let t_end = s.run.duration_s;
    if chance(rng, 0.3) {
        words.push("hand");
        let strokes = (0..rng.uniform(1.0, 4.0) as usize)
            .map(|_| (0..rng.uniform(1.0, 5.0) as usize).map(|_| [rng.uniform(-0.005, 0.005), rng.uniform(-0.005, 0.005)]).collect())
            .collect();
        s.hand = Some(Hand {
            strokes,
            speed_m_s: rng.uniform(0.05, 0.5),
            press_n: rng.uniform(0.0, 3.0),
            frequency_hz: rng.uniform(20.0, 200.0),
            damping_ratio: rng.uniform(0.3, 2.0),
            lift_m: rng.uniform(0.0005, 0.003),
            torsion_n_m_rad: crate::model::DEFAULT_TORSION_N_M_RAD,
            torsion_damping_ratio: 1.0,
        });
        return;
    }
    let keys = rng.uniform(1.0, 5.0) as usize;
    s.motion.applied_force = (0..keys)
        .map(|k| {
            let f = n * (-rng.uniform(0.0, 5.0)) + u * rng.uniform(-3.0, 3.0) + v * rng.uniform(-3.0, 3.0);
            [t_end * k as f64 / keys as f64, f.x, f.y, f.z]
        })
        .collect();
}

/// The board's friction, the bonds, the run and the reading.
fn draw_physics(rng: &mut SplitMix64, s: &mut Scene, words: &mut Vec<&'static str>) {
    s.board.mu_static = rng.uniform(0.0, 1.5);
    s.board.mu_kinetic = rng.uniform(0.0, 1.5);
    s.chalk.bond_force_n = if chance(rng, 0.1) { 0.0 } else { log_uniform(rng, 1e-4, 1.0) };
    if s.chalk.bond_force_n < 0.01 {
        words.push("weak-bonds");
    }
    s.chalk.wear_energy_j_m3 = log_uniform(rng, 1e5, 1e9);
    s.run.reading = pick(rng, &[Reading::Literal, Reading::Physical, Reading::Wear]);
    s.run.timestep_s = log_uniform(rng, 1e-4, 5e-3);
    s.run.duration_s = s.run.timestep_s * rng.uniform(10.0, 150.0).round();
    s.run.seed = rng.next_u64() >> 32;
    if chance(rng, 0.3) {
        s.run.max_corrections_per_step = rng.uniform(1.0, 6.0) as u32;
        words.push("correction-bound");
    }
    s.output.board_png = false;
    s.output.mesh = false;
}

fn draw(rng: &mut SplitMix64) -> Option<(ValidScene, Vec<&'static str>)> {
    let mut s = Scene::paper().to_scene();
    let mut words = vec![draw_stick(rng, &mut s)];
    draw_physics(rng, &mut s, &mut words);
    let frame = draw_pose(rng, &mut s, &mut words);
    draw_driver(rng, &mut s, frame, &mut words);
    words.push(s.run.reading.as_str());
    let scene = s.validate().ok()?;
    // a grip past its explicit integration's stability limit runs off and its run is stopped
    // ([num.stability], [run.finite]): no scene to compare two implementations on
    if scene.run.timestep_s >= crate::model::grip_limit_s(&scene) {
        return None;
    }
    Simulation::new(&scene).ok()?;
    Some((scene, words))
}

/// The scene's own trace (`chalk trace`'s text), or None when it cannot run.
pub fn trace_of(scene: &ValidScene) -> Option<String> {
    crate::verify::conformance::trace_text(scene).ok()
}

/// Our state before step `step + 1` of `scene`'s run, as a `[start]` of `steps` steps.
pub fn start_before(scene: &ValidScene, step: u64, steps: Option<u64>) -> Option<ValidScene> {
    let decoded = trace::decode(&trace_of(scene)?).ok()?;
    let mut st: Start = reference_starts(&decoded).ok()?.into_iter().find(|s| s.step == step)?;
    st.steps = steps;
    let s = scene.with_start(st).ok()?;
    Simulation::new(&s).ok()?;
    Some(s)
}

/// `[conformance.random]` scene `index` of the stream `seed`: the same pair gives the same
/// scene. A quarter resume from a `[start]`: our own state part-way through the run.
pub fn generate(seed: u64, index: u64) -> Generated {
    let mut rng = SplitMix64::new(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17));
    for _ in 0..MAX_DRAWS {
        let Some((scene, mut words)) = draw(&mut rng) else { continue };
        let mut scene = scene;
        let steps = scene.steps();
        if steps > 2 && chance(&mut rng, 0.25) {
            let at = 1 + rng.next_u64() % (steps - 1);
            let run = if chance(&mut rng, 0.5) { None } else { Some(1 + rng.next_u64() % (steps - at)) };
            let Some(s) = start_before(&scene, at, run) else { continue };
            scene = s;
            words.push("start");
        }
        return Generated { name: format!("random-{seed}-{index}"), scene, about: words.join(" ") };
    }
    // every draw of a thousand refused: the paper's scene stands in (it never happens in practice)
    Generated { name: format!("random-{seed}-{index}"), scene: Scene::paper(), about: "paper (no draw was valid)".to_string() }
}

/// `[conformance.random]` smaller scenes to try in place of `scene`, which first diverges at
/// step `first` (1-based), most promising first: the run cut to half of that, to end at that
/// step, or just after it (for the last step's flush), fewer particles, and each key of the canonical TOML back at
/// its default. A scene with a `[start]` keeps its field (its ids refer to it) and is cut only.
pub fn shrink_candidates(scene: &ValidScene, first: u64) -> Vec<ValidScene> {
    let mut out = Vec::new();
    let dt = scene.run.timestep_s;
    let start_step = scene.start.as_ref().map_or(0, |st| st.step);
    // half the run first: an error (a crash, a refusal) has no divergent step to cut at
    for end in [first / 2, first, first + 1] {
        if end < scene.steps() && end > start_step {
            out.extend(scene.edit(|s| {
                s.run.duration_s = end as f64 * dt;
                if let Some(st) = &mut s.start {
                    st.steps = None;
                }
            }));
        }
    }
    if scene.start.is_some() {
        return out;
    }
    out.extend(
        scene.edit(|s| s.chalk.particles = (s.chalk.particles / 2).max(4)).ok().filter(|s| s.chalk.particles != scene.chalk.particles),
    );
    if scene.chalk.representation == Representation::TipRings {
        out.extend(scene.edit(|s| s.chalk.sides = (s.chalk.sides / 2).max(3)).ok().filter(|s| s.chalk.sides != scene.chalk.sides));
        out.extend(scene.edit(|s| s.chalk.tip_spacing_m *= 2.0));
        out.extend(scene.edit(|s| s.chalk.length_m /= 2.0));
    }
    out.extend(without_each_key(scene));
    out.retain(|s| s != scene && Simulation::new(s).is_ok());
    out
}

/// The scene with one key of its canonical TOML left out (back at its default), for each key.
fn without_each_key(scene: &ValidScene) -> Vec<ValidScene> {
    let text = scene.to_toml();
    let lines: Vec<&str> = text.lines().collect();
    let defaults = Scene::paper().to_toml();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with('[') || l.trim().is_empty() || defaults.lines().any(|d| d == *l) {
            continue;
        }
        let kept: Vec<&str> = lines.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, l)| *l).collect();
        if let Ok(s) = Scene::from_toml_str(&(kept.join("\n") + "\n")) {
            out.push(s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[conformance.random]` the stream is deterministic and its scenes valid and small.
    #[test]
    fn generated_scenes_are_valid_small_and_repeatable() {
        for i in 0..40 {
            let a = generate(3, i);
            assert_eq!(a.scene, generate(3, i).scene, "{}", a.name);
            let sim = Simulation::new(&a.scene).unwrap();
            assert!(sim.summary().particles <= 3000, "{} {}", a.name, sim.summary().particles);
            assert!(a.scene.steps() <= 150);
        }
    }

    /// `[conformance.random]` the pose: the stick's centre is within 2 mm of the board's point
    /// along the board, and within the stick's size of it along the normal; a start is part-way through the
    /// run (after step 1, before the last) and a limited one ends within it; a good share of
    /// the scenes have starts, of both kinds; the stick's lowest point is -1.5 r to 3 r above
    /// the board (r the particle radius), and below it in a good share ("through").
    #[test]
    fn poses_are_near_the_board_point_and_starts_inside_the_run() {
        let (mut starts, mut limited, mut through) = (0, 0, 0);
        for i in 0..120 {
            let g = generate(7, i);
            let s = &g.scene;
            let n = s.board.normal.vec3();
            let d = Vec3::from(s.chalk.center_m) - Vec3::from(s.board.point_m);
            let along = d - n * dot(&d, &n);
            assert!(norm(&along) <= 0.002 * (1.0 + 1e-9), "{}: {:e} m along the board", g.name, norm(&along));
            // and its height above the board is within the stick's own size (it starts at,
            // near or through the board, never far off)
            let up = dot(&d, &n);
            assert!(up.abs() <= s.chalk.length_m + s.chalk.radius_m, "{}: {up:e} m off the board", g.name);
            // the lowest point of the stick's end is -1.5 r to 3 r above the board, below it
            // exactly in the scenes called "through"
            let (a, r) = (s.chalk.axis.vec3(), s.chalk.particle_radius_m);
            let gap = up + dot(&a, &n) * s.chalk.length_m / 2.0 - s.chalk.radius_m * norm(&cross(&a, &n));
            assert!((-1.5 * r - 1e-12..=3.0 * r + 1e-12).contains(&gap), "{}: gap {gap:e} for r {r:e}", g.name);
            assert_eq!(gap < 0.0, g.about.contains("through"), "{}: gap {gap:e}, {}", g.name, g.about);
            through += usize::from(gap < 0.0);
            if let Some(st) = &s.start {
                starts += 1;
                assert!(st.step >= 1 && st.step < s.steps(), "{}: start {} of {}", g.name, st.step, s.steps());
                if let Some(k) = st.steps {
                    limited += 1;
                    assert!(k >= 1 && st.step + k <= s.steps(), "{}: {} + {k} of {}", g.name, st.step, s.steps());
                }
            }
        }
        assert!(starts >= 15 && limited >= 5 && limited < starts, "{starts} starts, {limited} limited");
        assert!(through >= 10, "{through} scenes start through the board");
    }

    /// `[conformance.random]` the stream covers what the spec lists, each in about the share it
    /// is drawn with (160 scenes; the windows are four standard deviations of a binomial count):
    /// tip-rings 0.6, a hand 0.3 (keyframes the rest), each reading a third, a tilted stick 0.7,
    /// through the board 1/3 (h0 uniform in -1.5 r to 3 r), weak bonds 0.1 + 0.9 / 2, a
    /// correction bound 0.3, a start a quarter (of the scenes of more than two steps).
    #[test]
    fn the_stream_covers_every_regime_in_its_share() {
        let n = 160;
        let gens: Vec<Generated> = (0..n).map(|i| generate(11, i)).collect();
        let count = |w: &str| gens.iter().filter(|g| g.about.split(' ').any(|x| x == w)).count();
        let within = |w: &str, p: f64| {
            let (k, mean) = (count(w), n as f64 * p);
            let sd = (mean * (1.0 - p)).sqrt();
            assert!((k as f64 - mean).abs() <= 4.0 * sd, "{w}: {k} of {n}, drawn with p = {p}");
        };
        within("tip-rings", 0.6);
        assert_eq!(count("tip-rings") + count("uniform"), n as usize);
        within("hand", 0.3);
        for r in ["literal", "physical", "wear"] {
            within(r, 1.0 / 3.0);
        }
        within("tilted", 0.7);
        within("through", 1.0 / 3.0);
        within("weak-bonds", 0.55);
        within("correction-bound", 0.3);
        within("start", 0.25);
        let tilted_boards = gens.iter().filter(|g| g.scene.board.normal.vec3().z < 1.0 - 1e-12).count();
        assert!((tilted_boards as f64 - 0.4 * n as f64).abs() <= 4.0 * (0.24 * n as f64).sqrt(), "{tilted_boards} tilted boards");
    }

    /// `[conformance.random]` what each scene draws stays in its stated range, both signs where
    /// it is signed, and reaches across it (over 160 scenes): the board's point within 1 cm of
    /// the origin in each coordinate; the stick's centre within 2 mm of it along the board
    /// (under 1 and over 1.5 mm in some); an initial velocity of at most 0.2 m/s along the board
    /// and -0.1 to 0.02 m/s along the normal; gravity at most 30 m/s^2 (over 20 in some); a
    /// hand's stroke points within 5 mm; one to four keyframes at `k / keys` of the run, each
    /// pressing 0 to 5 N onto the board and at most 3 N along each of two board directions (under
    /// 1 N along the board in some); seeds below 2^32 (exact in any JSON reader). The regime
    /// words say what was drawn: "tilted" exactly when the stick is not normal to the board,
    /// "weak-bonds" exactly when the bond force is below 0.01 N, "correction-bound" exactly when
    /// the bound is set.
    #[test]
    fn every_draw_stays_in_its_range() {
        let mut seen = [false; 13];
        for i in 0..160 {
            let g = generate(11, i);
            let s = &g.scene;
            let n = s.board.normal.vec3();
            let along = |w: Vec3| w - n * dot(&w, &n);
            for (k, x) in s.board.point_m.into_iter().enumerate() {
                assert!(x.abs() <= 0.01, "{}: board point {:?}", g.name, s.board.point_m);
                seen[8 + k] |= x < -0.005;
            }
            let off = along(Vec3::from(s.chalk.center_m) - Vec3::from(s.board.point_m));
            seen[2] |= norm(&off) < 1e-3;
            seen[12] |= norm(&off) > 1.5e-3;
            let w = Vec3::from(s.chalk.velocity_m_s);
            assert!(norm(&along(w)) <= 0.2 + 1e-12 && (-0.1 - 1e-12..=0.02 + 1e-12).contains(&dot(&w, &n)), "{}: velocity {w:?}", g.name);
            seen[3] |= dot(&w, &n) < -0.05;
            let gravity = Vec3::from(s.motion.gravity_m_s2);
            assert!(norm(&gravity) <= 30.0, "{}: gravity {gravity:?}", g.name);
            seen[0] |= norm(&gravity) > 20.0;
            if let Some(h) = &s.hand {
                assert!(h.strokes.iter().flatten().flatten().all(|x| x.abs() <= 0.005), "{}: strokes {:?}", g.name, h.strokes);
                seen[4] |= h.strokes.iter().flatten().any(|p| p[0] < -0.0025);
                seen[11] |= h.strokes.iter().flatten().any(|p| p[1] < -0.0025);
            } else {
                let keys = &s.motion.applied_force;
                assert!((1..=4).contains(&keys.len()), "{}: {} keyframes", g.name, keys.len());
                for (k, f) in keys.iter().enumerate() {
                    let t = s.run.duration_s * k as f64 / keys.len() as f64;
                    assert!((f[0] - t).abs() <= 1e-12 * s.run.duration_s, "{}: keyframe {k} at {} s, not {t} s", g.name, f[0]);
                    let f = Vec3::new(f[1], f[2], f[3]);
                    assert!(
                        (-5.0 - 1e-12..=1e-12).contains(&dot(&f, &n)) && norm(&along(f)) <= 3.0 * 2f64.sqrt() + 1e-12,
                        "{}: force {f:?}",
                        g.name
                    );
                    seen[5] |= dot(&f, &n) < -2.5;
                    seen[1] |= norm(&along(f)) < 1.0;
                }
            }
            assert!(s.run.seed < 1 << 32, "{}: seed {}", g.name, s.run.seed);
            let has = |w: &str| g.about.split(' ').any(|x| x == w);
            let normal_to_board = (dot(&s.chalk.axis.vec3(), &n) + 1.0).abs() < 1e-12;
            assert_eq!(has("tilted"), !normal_to_board, "{}: {}", g.name, g.about);
            assert_eq!(has("weak-bonds"), s.chalk.bond_force_n < 0.01, "{}: {} N", g.name, s.chalk.bond_force_n);
            let bound = s.run.max_corrections_per_step != Scene::paper().run.max_corrections_per_step;
            assert_eq!(has("correction-bound"), bound, "{}: {}", g.name, s.run.max_corrections_per_step);
            seen[6] |= bound;
            seen[7] |= s.chalk.bond_force_n == 0.0;
        }
        assert!(seen.iter().all(|&x| x), "each range reached across the scenes: {seen:?}");
    }

    /// `[conformance.random]` the streams of different seeds differ (scene 1 of seeds 0 to 7).
    #[test]
    fn seeds_give_different_streams() {
        let scenes: Vec<Scene> = (0..8).map(|seed| generate(seed, 1).scene.to_scene()).collect();
        for a in 0..8 {
            for b in a + 1..8 {
                assert_ne!(scenes[a], scenes[b], "seeds {a} and {b}");
            }
        }
    }

    /// `[conformance.random]` a tilted direction is a unit vector at the angle asked from the
    /// axis, for any axis (the helper vector must not be parallel to it).
    #[test]
    fn tilted_is_at_its_angle_from_any_axis() {
        let mut rng = SplitMix64::new(3);
        for axis in [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(0.6, 0.0, 0.8),
        ] {
            for angle in [0.0, 0.3, 1.2] {
                let t = tilted(&mut rng, axis, angle);
                assert!((norm(&t) - 1.0).abs() < 1e-12 && (dot(&t, &axis).acos() - angle).abs() < 1e-7, "{axis:?} {angle}: {t:?}");
            }
        }
    }

    /// `[conformance.random]` the spec's shrinking candidates are among them, for a scene first
    /// diverging past the middle of its run: the run cut to half that step, to that step and to
    /// one after it; half the particles (a uniform stick); half the ring sides, twice the tip
    /// spacing, half the length (tip rings; each when valid); a key back at its default (the
    /// wear energy). None is the scene itself, every one runs, and a scene with a start is only cut.
    #[test]
    fn shrink_candidates_are_the_specs() {
        let (mut uniform, mut rings, mut started) = (false, false, false);
        for i in 0..40 {
            let g = generate(13, i);
            let s = &g.scene;
            let first = s.steps() / 2 + 1;
            let c = shrink_candidates(s, first);
            let has = |change: &dyn Fn(&mut Scene)| s.edit(change).map_or(true, |e| c.contains(&e));
            assert!(c.iter().all(|x| x != s && Simulation::new(x).is_ok()), "{}", g.name);
            let start = s.start.as_ref().map_or(0, |st| st.step);
            for end in [first / 2, first, first + 1].into_iter().filter(|&e| e > start && e < s.steps()) {
                let cut = |x: &mut Scene| {
                    x.run.duration_s = end as f64 * s.run.timestep_s;
                    if let Some(st) = &mut x.start {
                        st.steps = None;
                    }
                };
                assert!(s.edit(cut).is_ok_and(|e| c.contains(&e)), "{}: no cut to {end} steps", g.name);
            }
            if s.start.is_some() {
                started = true;
                assert!(c.iter().all(|x| x.chalk == s.chalk && x.board == s.board && x.hand == s.hand), "{}: only cuts", g.name);
                continue;
            }
            let e = Scene::paper().chalk.wear_energy_j_m3;
            assert!(s.chalk.wear_energy_j_m3 == e || has(&|x| x.chalk.wear_energy_j_m3 = e), "{}: wear energy at its default", g.name);
            if s.chalk.representation == Representation::Uniform {
                uniform |= s.chalk.particles > 8;
                assert!(
                    s.chalk.particles <= 4 || has(&|x| x.chalk.particles = (x.chalk.particles / 2).max(4)),
                    "{}: half the particles",
                    g.name
                );
            } else {
                rings = true;
                assert!(s.chalk.sides <= 3 || has(&|x| x.chalk.sides = (x.chalk.sides / 2).max(3)), "{}: half the sides", g.name);
                assert!(has(&|x| x.chalk.tip_spacing_m *= 2.0), "{}: twice the tip spacing", g.name);
                assert!(has(&|x| x.chalk.length_m /= 2.0), "{}: half the length", g.name);
            }
        }
        assert!(uniform && rings && started);
    }

    /// `[conformance.random]` every candidate runs: on a tip-rings stick driven so hard that
    /// half its mass would let the reach guard (`[num.stability]`) refuse it, the half-length
    /// candidate is valid as a scene but is not offered, as it cannot run.
    #[test]
    fn shrink_candidates_leave_out_what_cannot_run() {
        let rings = Scene::paper().edit(|s| s.chalk.representation = Representation::TipRings).expect("tip rings are valid");
        let m = Simulation::new(&rings).expect("the paper's scene runs").stick().mass();
        let t = rings.steps() as f64 * rings.run.timestep_s;
        let g = norm(&Vec3::from(rings.motion.gravity_m_s2));
        // the largest force, and the density whose mass gives it a reach of 0.7 of the guard's
        // limit (no initial speed; the mass is the density's multiple)
        let f = 1e9;
        let mass = f / (0.7 * crate::model::MAX_REACH_M / (crate::model::LITERAL_REACH_FACTOR * t) / t - g);
        let s = rings
            .edit(|s| {
                s.chalk.velocity_m_s = [0.0; 3];
                s.chalk.density_kg_m3 *= mass / m;
                s.motion.applied_force = vec![[0.0, 0.0, 0.0, -f], [1.0, 0.0, 0.0, -f]];
            })
            .expect("a light stick driven hard is a valid scene");
        assert!(Simulation::new(&s).is_ok(), "the driven stick is within the guard");
        let half = s.edit(|x| x.chalk.length_m /= 2.0).expect("half the length is a valid scene");
        assert!(Simulation::new(&half).is_err(), "half the mass is beyond the guard");
        let c = shrink_candidates(&s, s.steps() / 2 + 1);
        assert!(!c.is_empty() && !c.contains(&half), "{} candidates", c.len());
        assert!(c.iter().all(|x| Simulation::new(x).is_ok()));
    }

    /// `[conformance.random]` a cut (a candidate that differs from the scene in its duration,
    /// and a start's step limit, only) ends before the scene's last step and after its start, wherever the divergence is.
    #[test]
    fn shrink_candidates_are_never_longer() {
        let mut cuts = 0;
        for i in 0..8 {
            let g = generate(5, i);
            let (s, start) = (&g.scene, g.scene.start.as_ref().map_or(0, |st| st.step));
            for first in [1, s.steps() / 2, s.steps(), s.steps() + 1] {
                for c in shrink_candidates(s, first) {
                    let mut same: Scene = (*c).clone();
                    same.run.duration_s = s.run.duration_s;
                    same.start.clone_from(&s.start);
                    // (leaving out the duration key gives the default's: not a cut)
                    if same == **s && c.run.duration_s != Scene::paper().run.duration_s {
                        cuts += 1;
                        assert!(
                            c.steps() < s.steps() && c.steps() > start,
                            "{}: {} steps of {}, start {start}",
                            g.name,
                            c.steps(),
                            s.steps()
                        );
                    }
                }
            }
        }
        assert!(cuts >= 8, "{cuts} cuts");
    }
}
