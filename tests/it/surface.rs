//! The physical uniform field's surface (spec/model.md `[particles.surface]`,
//! `[particles.surface.recede]`): the exact hull's vertices of the particles not worn away,
//! recomputed after every step with a recession. The hull here is built directly with the
//! geometry's public API, from the stick's body positions, independently of the model's call.

use crate::common;

use chalk::Simulation;
use chalk::geom::Exact;
use chalk::geom::convex_hull;
use chalk::model::generate;
use chalk::num::vec::Vec3;
use common::{scene, with_reading};

/// The hull vertices (ids) of the particles with `live` set, at `body`.
fn hull_vertex_ids(body: &[Vec3], live: &[bool]) -> Vec<bool> {
    let ids: Vec<usize> = (0..body.len()).filter(|&i| live[i]).collect();
    let pts: Vec<Vec3> = ids.iter().map(|&i| Vec3::new(body[i].x, body[i].y, body[i].z)).collect();
    let mut out = vec![false; body.len()];
    for v in convex_hull::<Exact>(&pts).expect("a stick spans volume").vertices() {
        out[ids[v as usize]] = true;
    }
    out
}

/// `[particles.surface]` the bar of issue 12: a physical uniform field's `surface_particles` is
/// the number of its hull's vertices, and the surface particles are exactly those vertices, in
/// the physical and the wear readings; the 2r shell that stood in for the hull counted several
/// times as many (most of them inside the hull), so it would fail here.
#[test]
fn physical_uniform_surface_is_the_hull_vertices() {
    for (particles, seed) in [(300, 7), (2000, 1), (10_000, 3)] {
        for reading in ["physical", "wear"] {
            let s =
                with_reading(&format!("[chalk]\nrepresentation = \"uniform\"\nparticles = {particles}\n[run]\nseed = {seed}\n"), reading);
            let sim = Simulation::new(&s).unwrap();
            let f = sim.field();
            let want = hull_vertex_ids(&f.body, &vec![true; f.len()]);
            assert_eq!(f.surface, want, "{particles} {reading}: the surface is the hull's vertices");
            let vertices = want.iter().filter(|&&v| v).count();
            assert_eq!(sim.summary().surface_particles, vertices, "{particles} {reading}");
            // the old stand-in: within 2r of the inset surface
            let (rd, r, zt) = (
                s.chalk.radius_m - s.chalk.particle_radius_m,
                s.chalk.particle_radius_m,
                s.chalk.length_m / 2.0 - s.chalk.particle_radius_m,
            );
            let shell = f
                .body
                .iter()
                .filter(|p| (p.x * p.x + p.y * p.y).sqrt() >= rd - 2.0 * r || p.z >= zt - 2.0 * r || p.z <= -zt + 2.0 * r)
                .count();
            // (with few particles the shell misses hull vertices; with many it holds several times
            // as many particles as the hull has vertices: 347 against 118 of 2000, 1698 against
            // 222 of 10 000, seed 1)
            assert!(shell != vertices, "{particles} {reading}: shell {shell}, hull vertices {vertices}");
            if particles >= 2000 {
                assert!(shell > 2 * vertices, "{particles} {reading}: shell {shell}, hull vertices {vertices}");
            }
        }
    }
    // the literal field: every particle (on the lateral surface, not all hull vertices)
    let lit = with_reading("[chalk]\nrepresentation = \"uniform\"\nparticles = 300\n", "literal");
    assert!(generate(&lit.chalk, lit.run.reading, 7).surface.iter().all(|&s| s));
}

/// A short tilted uniform stick of 400 particles (radius 0.5 mm) with weak bonds, pushed along
/// the board for 0.5 s: it wears.
const WEARING: &str = "[chalk]\nrepresentation = \"uniform\"\nparticles = 400\nlength_m = 0.01\nparticle_radius_m = 0.0005\nbond_force_n = 0.001\ncenter_m = [0.0, 0.0, 0.00491]\naxis = [0.5, 0.0, -0.8660254037844386]\n[motion]\napplied_force = [[0.0, 0.5, 0.0, -1.0]]\n[run]\nreading = \"physical\"\nduration_s = 0.5\nseed = 7\n";

/// `[particles.surface.recede]` after every step with a recession, the active particles are the
/// hull's vertices of the particles not worn away at their body positions now: some receded
/// vertices leave the surface while not worn away, and some particles interior at the start
/// become surface particles. A resumed run that replays the recessions (`[scene.start]`),
/// including those of exposed particles, has the same surface.
#[test]
fn receding_recomputes_the_surface() {
    let s = scene(WEARING);
    let mut sim = Simulation::new(&s).unwrap();
    let initial = sim.field().surface.clone();
    let (mut steps_with_recession, mut receded_all, mut left, mut exposed) = (0, Vec::new(), 0, 0);
    let z_back = -s.chalk.length_m / 2.0 + s.chalk.particle_radius_m;
    let mut last = None;
    // 20 of the run's 25 steps, so that the resumed run below has steps left
    for _ in 0..20 {
        let rec = sim.step().expect("a step");
        if !rec.receded.is_empty() {
            steps_with_recession += 1;
            receded_all.extend_from_slice(&rec.receded);
            let st = sim.stick();
            let live: Vec<bool> = st.body().iter().map(|b| b.z >= z_back).collect();
            assert_eq!(st.active(), &hull_vertex_ids(st.body(), &live)[..], "step {}", rec.step);
            left += (0..live.len()).filter(|&i| live[i] && initial[i] && !st.active()[i]).count();
            exposed += (0..live.len()).filter(|&i| !initial[i] && st.active()[i]).count();
        }
        last = Some(rec);
    }
    assert!(steps_with_recession >= 5, "the stick wears: {steps_with_recession} steps with recessions");
    assert!(left > 0 && exposed > 0, "vertices left the surface ({left}) and interior particles became surface ones ({exposed})");
    let exposed_receded = receded_all.iter().filter(|&&i| !initial[i as usize]).count();
    assert!(exposed_receded > 0, "an exposed particle receded later");
    // resume: the recorded recessions replayed from the initial field give the same surface
    let last = last.expect("steps");
    let ids: Vec<String> = receded_all.iter().map(|i| i.to_string()).collect();
    let c = last.center;
    let resumed = format!(
        "{WEARING}[start]\nstep = {}\ncenter_m = [{:?}, {:?}, {:?}]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\nreceded = [{}]\n",
        last.step,
        c[0],
        c[1],
        c[2],
        ids.join(", ")
    );
    let r = Simulation::new(&scene(&resumed)).unwrap();
    assert_eq!(r.stick().active(), sim.stick().active(), "a resumed run has the same surface");
    assert_eq!(r.stick().body(), sim.stick().body());
}

/// `[scene.start]`, `[particles.surface.recede]`: a replayed particle may recede until it is
/// worn away and not once more. The surface particle nearest the middle, receded `n` times (`n`
/// the recessions that take it behind the back end), is a valid start; `n + 1` times is
/// rejected, although at the body positions before its last recession it was live.
#[test]
fn a_replay_cannot_recede_a_worn_particle() {
    let s = scene(WEARING);
    let sim = Simulation::new(&s).unwrap();
    let (r, z_back) = (s.chalk.particle_radius_m, -s.chalk.length_m / 2.0 + s.chalk.particle_radius_m);
    let (body, surface) = (sim.stick().body(), &sim.field().surface);
    let i = (0..body.len()).filter(|&i| surface[i]).min_by(|&a, &b| body[a].z.abs().total_cmp(&body[b].z.abs())).unwrap();
    let (mut n, mut z) = (0, body[i].z);
    while z >= z_back {
        z -= 2.0 * r;
        n += 1;
    }
    assert!(n >= 3, "{n} recessions");
    let start = |times: usize| {
        let ids = vec![i.to_string(); times].join(", ");
        format!(
            "{WEARING}[start]\nstep = 1\ncenter_m = [0.0, 0.0, 0.00491]\nvelocity_m_s = [0.0, 0.0, 0.0]\ncontacts = 0\nreceded = [{ids}]\n"
        )
    };
    let worn = Simulation::new(&scene(&start(n))).expect("receding until worn away is a valid start");
    assert!(!worn.stick().active()[i]);
    let Err(e) = Simulation::new(&scene(&start(n + 1))) else { panic!("one recession more is rejected") };
    let e = e.to_string();
    assert!(e.contains("start.receded") && e.contains(&format!("particle {i} recedes after it was worn away")), "{e}");
}
