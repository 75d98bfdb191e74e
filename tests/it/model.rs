//! Tests of the model's clauses (spec/model.md). Each test names the clauses it checks; every
//! expected value is worked out here from the clause or a closed form, never copied from a run.

use crate::common;

use approx::assert_relative_eq;
use chalk::Simulation;
use chalk::model::CONTACT_SLACK_PER_PARTICLE_RADIUS;
use chalk::model::ParticleKind;
use chalk::model::applied_force;
use common::{distances, stick, with_reading};
use nalgebra::Vector3;
use std::f64::consts::PI;

const READINGS: [&str; 2] = ["literal", "physical"];

/// A tilted stick (30 degrees from the normal), its rim 0.1 mm above the board, pushed along +x:
/// the writing scene of `scenes/writing.toml`.
const WRITING: &str = "[chalk]\ncenter_m = [0.0, 0.0, 0.03724]\naxis = [0.5, 0.0, -0.8660254037844386]\n";

/// `[step.integrate]` `[motion.applied]` `[step.net]` `[mass.chalk]` `[run.steps]`:
/// free fall (with a constant applied force) matches semi-implicit Euler's closed form
/// `v_k = v0 + k a dt`, `x_k = x0 + k v0 dt + a dt^2 k(k+1)/2`, step for step, in both readings.
#[test]
fn free_fall_matches_semi_implicit_euler() {
    for reading in READINGS {
        let s = with_reading(
            "[chalk]\ncenter_m = [0.0, 0.0, 1.0]\nvelocity_m_s = [0.1, 0.0, 0.0]\n[motion]\napplied_force = [[0.0, 0.0, 0.002, -0.001]]\n[run]\ntimestep_s = 0.01\nduration_s = 0.3\n",
            reading,
        );
        let mut sim = Simulation::new(&s).unwrap();
        let m = sim.header().mass_kg;
        let recs = sim.run_to_end();
        assert_eq!(recs.len(), 30, "[run.steps] round(0.3 / 0.01) = 30");
        let a = Vector3::new(0.0, 0.002 / m, -9.81 + -0.001 / m);
        let (x0, v0, dt) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.1, 0.0, 0.0), 0.01);
        for r in &recs {
            let k = r.step as f64;
            let v = v0 + a * (k * dt);
            let x = x0 + v0 * (k * dt) + a * (dt * dt * k * (k + 1.0) / 2.0);
            for c in 0..3 {
                assert_relative_eq!(r.velocity[c], v[c], epsilon = 1e-12, max_relative = 1e-12);
                assert_relative_eq!(r.center[c], x[c], epsilon = 1e-12, max_relative = 1e-12);
            }
            assert_eq!(r.collisions, 0, "never touches");
            assert_eq!(r.f_normal, [0.0; 3]);
        }
    }
}

/// `[mass.chalk]`: literal mass is the sum of particle spheres, physical the cylinder.
#[test]
fn mass_by_reading() {
    let lit = with_reading("", "literal");
    let phy = with_reading("", "physical");
    let n = Simulation::new(&lit).unwrap().summary().particles as f64;
    let r: f64 = 0.0002;
    assert_relative_eq!(Simulation::new(&lit).unwrap().header().mass_kg, n * 1425.0 * 4.0 / 3.0 * PI * r.powi(3), max_relative = 1e-14);
    assert_relative_eq!(Simulation::new(&phy).unwrap().header().mass_kg, 1425.0 * PI * 0.005 * 0.005 * 0.08, max_relative = 1e-14);
}

/// `[particles.tip-rings]` `[particles.inset]` `[particles.order]` `[particles.frame]`
/// `[particles.surface]`: the counts are lattice points strictly inside the circle (counted here
/// with integers) plus (K + 1) rings of `sides`; tip particles come first.
#[test]
fn tip_rings_counts_and_inset() {
    // literal: Rd/s = 0.005/0.0004 = 12.5 -> i^2 + j^2 < 156.25; rings: 0.08/0.0004 = 200 -> 201
    // physical: Rd/s = 0.0048/0.0004 = 12 -> i^2 + j^2 < 144; rings: 0.0796/0.0004 = 199 -> 200
    for (reading, r2x4, rings, z_tip, rd) in [("literal", 625, 201, 0.04, 0.005), ("physical", 576, 200, 0.0398, 0.0048)] {
        let s = with_reading("", reading);
        let f = chalk::model::generate(&s.chalk, s.run.reading, 1);
        let tip = (-13i64..=13).flat_map(|j| (-13i64..=13).map(move |i| (i, j))).filter(|(i, j)| 4 * (i * i + j * j) < r2x4).count();
        assert_eq!(f.len(), tip + rings * 32, "{reading}");
        assert!(f.kind[..tip].iter().all(|k| *k == ParticleKind::Tip));
        assert!(f.kind[tip..].iter().all(|k| *k == ParticleKind::Ring));
        assert!(f.surface.iter().all(|s| *s), "every tip-rings particle is a surface particle");
        for p in &f.body[..tip] {
            assert_relative_eq!(p.z, z_tip, max_relative = 1e-15);
        }
        for p in &f.body[tip..] {
            assert_relative_eq!((p.x * p.x + p.y * p.y).sqrt(), rd, max_relative = 1e-14);
        }
        // ring 0 sits at the tip, the last ring at or above the held end
        assert_relative_eq!(f.body[tip].z, z_tip, max_relative = 1e-15);
        assert!(f.body.last().unwrap().z >= -z_tip - 1e-15);
    }
}

/// `[particles.uniform]` `[rng.splitmix64]` `[rng.unit]`: literal particles lie on the lateral
/// surface; physical ones fill the inset volume; the same seed gives the same field.
#[test]
fn uniform_literal_on_surface_physical_in_volume() {
    let base = "[chalk]\nrepresentation = \"uniform\"\nparticles = 2000\n";
    let lit = with_reading(base, "literal");
    let f = chalk::model::generate(&lit.chalk, lit.run.reading, 7);
    assert_eq!((f.len(), f.is_empty()), (2000, false));
    let none = chalk::model::ParticleField { body: vec![], surface: vec![], kind: vec![] };
    assert_eq!((none.len(), none.is_empty()), (0, true));
    let sim = Simulation::new(&lit).unwrap();
    assert_eq!((sim.stick().len(), sim.stick().is_empty()), (2000, false));
    for p in &f.body {
        assert_relative_eq!((p.x * p.x + p.y * p.y).sqrt(), 0.005, max_relative = 1e-14);
        assert!(p.z >= -0.04 && p.z < 0.04);
    }
    let phy = with_reading(base, "physical");
    let g = chalk::model::generate(&phy.chalk, phy.run.reading, 7);
    let mut inner = 0;
    for p in &g.body {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        assert!(rho <= 0.0048 + 1e-15 && p.z >= -0.0398 && p.z < 0.0398);
        if rho < 0.0024 {
            inner += 1;
        }
    }
    // area fraction of the inner half-radius disc is 1/4: about 500 of 2000
    assert!((400..600).contains(&inner), "physical field is uniform in the disc: {inner}");
    assert!(g.surface.iter().any(|s| !s), "interior particles exist and are not surface particles");
    let again = chalk::model::generate(&phy.chalk, phy.run.reading, 7);
    assert_eq!(g.body, again.body);
    let other = chalk::model::generate(&phy.chalk, phy.run.reading, 8);
    assert_ne!(g.body, other.body);
}

/// `[place.basis]` `[place.transform]`: the tip disc's centre particle sits at centre + d L/2.
#[test]
fn tip_sits_at_center_plus_half_length() {
    let s = with_reading("[chalk]\naxis = [1.0, 2.0, -2.0]\ncenter_m = [0.1, 0.2, 0.3]\n", "literal");
    let st = stick(&s);
    let f = chalk::model::generate(&s.chalk, s.run.reading, 1);
    let centre_id = f.body.iter().position(|p| p.x == 0.0 && p.y == 0.0 && f.kind[0] == ParticleKind::Tip).unwrap();
    let d = Vector3::new(1.0, 2.0, -2.0) / 3.0;
    let expect = Vector3::new(0.1, 0.2, 0.3) + d * 0.04;
    let got = st.world_positions()[centre_id];
    for c in 0..3 {
        assert_relative_eq!(got[c], expect[c], epsilon = 1e-15);
    }
    // a ring point lies at distance R from the axis
    let ring = st.world_positions()[f.kind.iter().position(|k| *k == ParticleKind::Ring).unwrap()];
    let rel = ring - Vector3::new(0.1, 0.2, 0.3);
    let radial = rel - d * rel.dot(&d);
    assert_relative_eq!(radial.norm(), 0.005, max_relative = 1e-13);
}

/// `[step.normal]` `[step.friction.static]` `[step.stick]` `[step.collisions.initial]`
/// `[particles.inset]`: a stick standing on the board (tip face at z = 0) under a tangential
/// load below mu_s N does not move in the physical reading; in the literal reading the normal
/// force points into the board and the stick sinks.
#[test]
fn resting_literal_sinks_physical_holds() {
    let base = "[chalk]\ncenter_m = [0.0, 0.0, 0.04]\n[motion]\napplied_force = [[0.0, 0.3, 0.0, -1.0]]\n[run]\nduration_s = 0.5\n";
    let phy = with_reading(base, "physical");
    let mut sim = Simulation::new(&phy).unwrap();
    assert!(sim.header().initial.contacts > 0, "[step.collisions.initial] in contact from the start");
    let m = sim.header().mass_kg;
    assert!(0.3 < 0.7 * (1.0 + m * 9.81), "the load is below static friction");
    for r in sim.run_to_end() {
        assert_eq!(r.center, [0.0, 0.0, 0.04], "step {}", r.step);
        assert_eq!(r.velocity, [0.0, 0.0, 0.0]);
        assert!(r.broken.is_empty() && r.corrections == 0);
        assert_relative_eq!(r.f_normal[2], 1.0 + m * 9.81, max_relative = 1e-15);
        assert_relative_eq!(r.f_friction[0], -0.3, max_relative = 1e-12);
    }
    let lit = with_reading(base, "literal");
    let mut sim = Simulation::new(&lit).unwrap();
    let recs = sim.run_to_end();
    assert!(recs[0].f_normal[2] < 0.0, "literal normal force points into the board");
    assert!(recs[0].center[2] < 0.04, "literal stick sinks into the board in step 1");
}

/// `[step.friction.kinetic]` `[step.rest]`: in the physical reading a stick sliding with no
/// applied force stops within 1% of v0^2 / (2 mu_k g), and then stays put.
#[test]
fn sliding_stops_at_closed_form() {
    let s = with_reading(
        "[chalk]\ncenter_m = [0.0, 0.0, 0.04]\nvelocity_m_s = [1.0, 0.0, 0.0]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\ntimestep_s = 0.0005\nduration_s = 0.3\n",
        "physical",
    );
    let recs = Simulation::new(&s).unwrap().run_to_end();
    let stop = 1.0 / (2.0 * 0.634 * 9.81);
    let last = recs.last().unwrap();
    assert_eq!(last.velocity, [0.0, 0.0, 0.0]);
    assert!(((last.center[0] - stop) / stop).abs() < 0.01, "stopped at {} m, closed form {stop} m", last.center[0]);
    assert_eq!(last.center[2], 0.04, "stays on the board");
}

/// `[step.friction.kinetic]` `[step.friction.breakaway]`: literal friction points along the load
/// (with mu_s when breaking away); physical friction opposes motion (with mu_k).
#[test]
fn friction_direction_by_reading() {
    let base = "[chalk]\ncenter_m = [0.0, 0.0, 0.04]\n[motion]\napplied_force = [[0.0, 2.0, 0.0, -1.0]]\n";
    for reading in READINGS {
        let s = with_reading(base, reading);
        let mut st = stick(&s);
        let big_n = 1.0 + st.mass() * 9.81; // |load . n|, the same magnitude in both readings
        // at rest, load 2 N above mu_s N: breakaway
        let f = st.phase1_forces();
        assert!(f.at_rest && !f.static_hold);
        match reading {
            "literal" => assert_relative_eq!(f.f_friction[0], 0.7 * big_n, max_relative = 1e-14),
            _ => assert_relative_eq!(f.f_friction[0], -0.634 * big_n, max_relative = 1e-14),
        }
        // moving against the load (-x) faster than friction stops in a step (physical limit
        // mu_k N dt / m is about 1.5 m/s here): literal still along the load, physical along +x
        // too (opposing the velocity), with mu_k in both
        st.velocity = Vector3::new(-5.0, 0.0, 0.0);
        let f = st.phase1_forces();
        assert!(!f.at_rest);
        assert_relative_eq!(f.f_friction[0], 0.634 * big_n, max_relative = 1e-14);
        // moving with the load (+x): literal along the load, physical against the motion
        st.velocity = Vector3::new(5.0, 0.0, 0.0);
        let f = st.phase1_forces();
        let sign = if reading == "literal" { 1.0 } else { -1.0 };
        assert_relative_eq!(f.f_friction[0], sign * 0.634 * big_n, max_relative = 1e-14);
    }
}

/// `[step.rest]`: literal "vel == 0" is exact; physical allows what friction stops in a step.
#[test]
fn rest_test_by_reading() {
    let base = "[chalk]\ncenter_m = [0.0, 0.0, 0.04]\n";
    let mut lit = stick(&with_reading(base, "literal"));
    lit.velocity = Vector3::new(1e-300, 0.0, 0.0);
    assert!(!lit.phase1_forces().at_rest);
    let mut phy = stick(&with_reading(base, "physical"));
    let n_mag = 1.0 + phy.mass() * 9.81;
    let limit = 0.634 * n_mag * 0.02 / phy.mass();
    phy.velocity = Vector3::new(limit * 0.999, 0.0, 0.0);
    assert!(phy.phase1_forces().at_rest);
    phy.velocity = Vector3::new(limit * 1.001, 0.0, 0.0);
    assert!(!phy.phase1_forces().at_rest);
}

/// `[step.perp]`: f_perp + (load . n) n = load, and f_perp is tangential.
#[test]
fn perp_is_the_tangential_load() {
    let s = with_reading(
        "[chalk]\ncenter_m = [0.0, 0.0, 0.04]\n[board]\nnormal = [0.0, 0.6, 0.8]\npoint_m = [0.0, 0.0, 0.0]\n[motion]\napplied_force = [[0.0, 0.3, -0.2, -1.0]]\n",
        "physical",
    );
    let st = stick(&s);
    let f = st.phase1_forces();
    let n = Vector3::new(0.0, 0.6, 0.8);
    let load = f.f_gravity + f.f_applied;
    assert_relative_eq!(f.f_perp.dot(&n), 0.0, epsilon = 1e-15);
    let back = f.f_perp + n * load.dot(&n);
    for c in 0..3 {
        assert_relative_eq!(back[c], load[c], epsilon = 1e-15);
    }
}

/// A copy of `toml` with the stick lowered so its lowest active particle sits exactly at the
/// contact level (`depth` = 0) or `depth` below it.
fn placed_at_depth(toml: &str, reading: &str, depth: f64) -> chalk::model::ValidScene {
    let s = with_reading(toml, reading);
    let st = stick(&s);
    let level = if reading == "literal" { 0.0 } else { s.chalk.particle_radius_m };
    let lowest = distances(&s, &st).into_iter().fold(f64::INFINITY, f64::min);
    let mut c = s.chalk.center_m;
    c[2] -= lowest - level + depth;
    s.edit(|s2| s2.chalk.center_m = c).expect("still valid")
}

/// `[contact.touching]` `[contact.through]` `[contact.slack]` `[step.pushout]` `[step.recount]`
/// `[step.evaluate]` `[contact.distance]`: a stick started 1 mm through the board is pushed out
/// in phase 3 until its lowest particle is on the surface; the crossing count is the number of
/// particles through the board, counted here from world positions.
#[test]
fn pushout_puts_lowest_particle_on_the_surface() {
    for reading in READINGS {
        // bonds too strong to break, so every through particle is corrected
        let s = placed_at_depth(&format!("{WRITING}bond_force_n = 100.0\n"), reading, 0.001);
        let level = if reading == "literal" { 0.0 } else { s.chalk.particle_radius_m };
        let slack = CONTACT_SLACK_PER_PARTICLE_RADIUS * s.chalk.particle_radius_m;
        let mut st = stick(&s);
        let through = distances(&s, &st).iter().filter(|d| **d < level - slack).count();
        assert!(through > 1);
        let f = st.phase1_forces();
        st.phase2_recede();
        let ev = st.phase3_evaluate(&f);
        assert_eq!(ev.crossing, through, "{reading}");
        assert!(ev.corrections >= 1);
        let d = distances(&s, &st);
        let lowest = d.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!((lowest - level).abs() <= slack, "{reading}: lowest at {lowest}, level {level}");
        let touching = d.iter().filter(|x| **x <= level + slack).count();
        assert_eq!(ev.collisions_after, touching);
        assert!(touching >= 1, "the pushed particle counts in its own recount");
    }
}

/// `[step.loop]`: literal continues after a push-out (one pass), physical restarts (a pass
/// per correction plus one that makes none). Both end with no particle through the board.
#[test]
fn loop_continue_or_restart() {
    for reading in READINGS {
        let s = placed_at_depth(&format!("{WRITING}bond_force_n = 100.0\n"), reading, 0.002);
        let level = if reading == "literal" { 0.0 } else { s.chalk.particle_radius_m };
        let mut st = stick(&s);
        let f = st.phase1_forces();
        let ev = st.phase3_evaluate(&f);
        assert!(ev.corrections >= 2, "{reading}: a tilted stick needs several corrections, got {}", ev.corrections);
        if reading == "literal" {
            assert_eq!(ev.passes, 1);
        } else {
            assert_eq!(ev.passes, ev.corrections + 1);
        }
        let slack = CONTACT_SLACK_PER_PARTICLE_RADIUS * s.chalk.particle_radius_m;
        assert!(distances(&s, &st).iter().all(|d| *d >= level - slack));
    }
}

/// `[step.correction.bound]`: with a bound of 1 the loop stops correcting and says so.
#[test]
fn correction_bound_is_reported() {
    let s = placed_at_depth(WRITING, "physical", 0.002).edit(|s| s.run.max_corrections_per_step = 1).unwrap();
    let mut st = stick(&s);
    let f = st.phase1_forces();
    let ev = st.phase3_evaluate(&f);
    assert_eq!(ev.corrections, 1);
    assert!(ev.bound_hit);
}

/// `[step.pushout.velocity]`: physical removes the into-board velocity on a push-out; literal
/// keeps it.
#[test]
fn pushout_velocity_by_reading() {
    for reading in READINGS {
        let s = placed_at_depth(WRITING, reading, 0.001).edit(|s| s.chalk.velocity_m_s = [0.5, 0.0, -1.0]).unwrap();
        let mut st = stick(&s);
        let f = st.phase1_forces();
        let ev = st.phase3_evaluate(&f);
        assert!(ev.corrections > 0);
        if reading == "literal" {
            assert_eq!(st.velocity, Vector3::new(0.5, 0.0, -1.0));
        } else {
            assert_eq!(st.velocity, Vector3::new(0.5, 0.0, 0.0));
        }
    }
}

/// `[step.bond]` `[step.recede]` `[board.mark]` `[board.frame]`: a stick resting on one rim
/// particle with the default load: the friction share exceeds f_bond, so the particle is
/// flagged, and next step it marks the board below it and recedes by exactly 2r along -d.
#[test]
fn single_contact_breaks_and_recedes() {
    for reading in READINGS {
        let s = placed_at_depth(WRITING, reading, 0.0);
        let mut sim = Simulation::new(&s).unwrap();
        let contacts = sim.header().initial.contacts;
        assert!((1..=2).contains(&contacts), "{reading}: rests on the rim: {contacts}");
        let before = sim.stick().body().to_vec();
        let r1 = sim.step().unwrap();
        let friction = (r1.f_friction[0].powi(2) + r1.f_friction[1].powi(2)).sqrt();
        assert!(!r1.broken.is_empty(), "{reading}: the share {friction}/{contacts} exceeds 0.15 N");
        let r2 = sim.step().unwrap();
        assert_eq!(r2.receded, r1.broken, "flagged in step 1, receded in step 2");
        assert_eq!(r2.marks.len(), r2.receded.len());
        for (id, m) in r2.receded.iter().zip(&r2.marks) {
            let i = *id as usize;
            assert_eq!(sim.stick().body()[i].z, before[i].z - 2.0 * 0.0002);
            assert_relative_eq!(m[2], 0.0, epsilon = 1e-15);
        }
        let mk = sim.marks().marks[0];
        // board frame for n = +z: Duff basis gives u = (1, 0, 0), v = (0, 1, 0)
        assert_relative_eq!(mk.u, r2.marks[0][0], epsilon = 1e-15);
        assert_relative_eq!(mk.v, r2.marks[0][1], epsilon = 1e-15);
    }
}

/// `[step.recede.consumed]`: a particle receded past the held end no longer takes part.
#[test]
fn receded_past_the_held_end_is_worn_away() {
    let s = with_reading("[chalk]\nlength_m = 0.002\nparticle_radius_m = 0.0002\ncenter_m = [0.0, 0.0, 0.001]\n", "literal");
    let mut st = stick(&s);
    let before = st.active().iter().filter(|a| **a).count();
    // recede particle 0 (a tip particle at z = +L/2) six times: 0.001 - 6 * 0.0004 < -0.001
    for _ in 0..6 {
        st.flagged = vec![0];
        st.phase2_recede();
    }
    assert!(!st.active()[0]);
    assert_eq!(st.active().iter().filter(|a| **a).count(), before - 1);
}

/// `[step.resist]` `[step.net]` `[step.integrate]`: the record's net force is the sum of its
/// parts, and velocity and centre follow semi-implicit Euler from the previous record.
#[test]
fn net_force_and_integration_follow_the_clauses() {
    let s = with_reading(WRITING, "literal");
    let mut sim = Simulation::new(&s).unwrap();
    let m = sim.header().mass_kg;
    let mut prev_v = [0.0; 3];
    let mut prev_c = s.chalk.center_m;
    for r in sim.run_to_end().into_iter().take(10) {
        for c in 0..3 {
            assert_eq!(r.f_net[c], r.f_gravity[c] + r.f_applied[c] + r.f_normal[c] + r.f_friction[c]);
            if r.corrections == 0 {
                let v = prev_v[c] + r.f_net[c] / m * 0.02;
                assert_eq!(r.velocity[c], v);
                assert_eq!(r.center[c], prev_c[c] + v * 0.02);
            }
        }
        prev_v = r.velocity;
        prev_c = r.center;
    }
}

/// `[step.share]`: in the physical reading the friction actually applied never exceeds phase 1's
/// friction; in the literal reading it can (the erratum), shown on a deep start.
#[test]
fn resist_never_exceeds_friction_physical() {
    for (reading, depth) in [("physical", 0.01), ("literal", 0.01)] {
        let s = placed_at_depth(WRITING, reading, 0.0);
        // one rim contact counted initially, then the stick is 1 cm deep when phase 3 runs
        let mut st = stick(&s);
        let f = st.phase1_forces();
        let mut c = s.chalk.center_m;
        c[2] -= depth;
        st.center = Vector3::from(c);
        let ev = st.phase3_evaluate(&f);
        let fm = f.f_friction.norm();
        if reading == "physical" {
            assert!(ev.resist <= fm * (1.0 + 1e-12), "resist {} > friction {fm}", ev.resist);
        } else {
            assert!(ev.resist > 2.0 * fm, "literal resist {} vs friction {fm}", ev.resist);
        }
    }
}

/// `[motion.applied]`: piecewise linear, held outside the keyframes.
#[test]
fn applied_force_interpolates_and_holds() {
    let k = [[1.0, 0.0, 2.0, -4.0], [3.0, 2.0, 2.0, 0.0]];
    assert_eq!(applied_force(&k, 0.0), Vector3::new(0.0, 2.0, -4.0));
    assert_eq!(applied_force(&k, 2.0), Vector3::new(1.0, 2.0, -2.0));
    assert_eq!(applied_force(&k, 9.0), Vector3::new(2.0, 2.0, 0.0));
}

/// `[run.end.flush]` `[run.loop]` `[board.mark]`: over a run, marks = broken bonds = recessions,
/// every mark lies on the board, and the summary's totals are the sums over the records.
#[test]
fn marks_equal_broken_equal_receded() {
    for reading in READINGS {
        let s = with_reading(WRITING, reading);
        let mut sim = Simulation::new(&s).unwrap();
        let recs = sim.run_to_end();
        let broken: usize = recs.iter().map(|r| r.broken.len()).sum();
        let receded: usize = recs.iter().map(|r| r.receded.len()).sum();
        let marks: usize = recs.iter().map(|r| r.marks.len()).sum();
        assert!(broken > 0, "{reading}: the writing scene breaks bonds");
        assert_eq!(broken, receded);
        assert_eq!(broken, marks);
        let sum = sim.summary();
        assert_eq!(sum.marks as usize, marks);
        assert_eq!(sum.corrections, recs.iter().map(|r| u64::from(r.corrections)).sum::<u64>());
        assert!(recs.iter().flat_map(|r| &r.marks).all(|m| m[2].abs() < 1e-12));
        assert!(sum.finite);
    }
}
