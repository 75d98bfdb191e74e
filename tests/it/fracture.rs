//! `spec/fracture.md`: the stick's elastic network against beam theory, the break rule, the
//! pieces and the conditioning check. The expectations are the closed forms of
//! `[fracture.cantilever]`, derived independently of the network (Euler–Bernoulli; Timoshenko's
//! shear term where it is the limit).

use chalk::Reading;
use chalk::Vec3;
use chalk::model::{FractureError, Material, Network, Shape, StationLoad, station_loads, z_back};
use std::f64::consts::PI;

/// `[fracture.cantilever]` the tolerance on deflection and stress at the default
/// resolution, relative. What the network leaves at the defaults: the grip's edge rounded to a
/// station (up to one spacing, 0.4 mm of 50 mm: up to 0.8 % in stress, 2.4 % in deflection) and
/// the shear Timoshenko adds (1.3 % in deflection).
const BEAM_TOLERANCE: f64 = 0.05;

/// `[fracture.break]` the tolerance on the breaking load, relative.
const BREAK_TOLERANCE: f64 = 0.10;

/// How close the observed orders must come to the midpoint rule's 2 (deflection) and the half
/// spacing's 1 (stress at the grip): the ladder's higher terms move them by about 0.01.
const ORDER_TOLERANCE: f64 = 0.1;

/// The default stick of the wear reading (`Scene::paper()`'s chalk), held over `held_m`.
fn shape(spacing_m: f64, sides: u32, held_m: f64) -> Shape {
    let mut c = chalk::Scene::paper().chalk.clone();
    c.ring_spacing_m = spacing_m;
    c.sides = sides;
    let c = &c;
    let z_tip = c.length_m / 2.0 - chalk::model::inset(c, Reading::Wear);
    Shape::rings(c.radius_m, c.length_m, z_tip, z_back(c, Reading::Wear), spacing_m, sides, held_m)
}

fn default_shape() -> Shape {
    let c = chalk::Scene::paper().chalk.clone();
    shape(c.ring_spacing_m, c.sides, DEFAULT_HELD_M)
}

/// `[fracture.keys]` the default held length, m.
const DEFAULT_HELD_M: f64 = 0.03;

fn tip_load(stations: usize, force: Vec3) -> Vec<StationLoad> {
    let mut loads = vec![StationLoad::zero(); stations];
    loads[0].force_n = force;
    loads
}

fn last_clamped(net: &Network) -> usize {
    net.clamped().iter().position(|&c| c).expect("a clamped station")
}

fn second_moment(r: f64) -> f64 {
    PI * r.powi(4) / 4.0
}

fn relative(model: f64, expected: f64) -> f64 {
    (model - expected).abs() / expected.abs()
}

/// `[fracture.cantilever]` `[fracture.stations]` `[fracture.bond]` `[fracture.grip]` `[fracture.system]` the tip of a
/// cantilevered stick deflects `F L^3 / (3 E I)` within 5 % at the default resolution.
#[test]
fn the_tip_deflects_as_a_cantilever() {
    let s = default_shape();
    let (e, r) = (Material::chalk().young_modulus_pa, s.radius_m);
    let l = s.stations_z_m[0] - s.grip_edge_z_m;
    let mut net = Network::new(s.clone(), Material::chalk()).unwrap();
    let f = 1.0;
    let sol = net.solve(&tip_load(s.stations_z_m.len(), Vec3::new(f, 0.0, 0.0))).unwrap();
    let expected = f * l.powi(3) / (3.0 * e * second_moment(r));
    let err = relative(sol.displacement[0][0], expected);
    assert!(err < BEAM_TOLERANCE, "tip deflection {} against {expected}: {err}", sol.displacement[0][0]);
    // and the deflection is across the load only
    assert!(sol.displacement[0][1].abs() < 1e-12 * expected && sol.displacement[0][2].abs() < 1e-9 * expected);
}

/// `[fracture.cantilever]` `[fracture.stress]` the largest bending stress is `32 F L / (pi d^3)`
/// within 5 %, at the interface in front of the grip, tension on the side the load pulls away
/// from; with L from the last clamped station it is `32 F (L - s/2) / (pi d^3)` to rounding (the
/// interface half a spacing in front of it; a sector's largest stress is the section's).
#[test]
fn the_largest_stress_is_at_the_grip() {
    let s = default_shape();
    let l = s.stations_z_m[0] - s.grip_edge_z_m;
    let d = 2.0 * s.radius_m;
    let n = s.sectors as usize;
    let mut net = Network::new(s.clone(), Material::chalk()).unwrap();
    let f = 1.0;
    let sol = net.solve(&tip_load(s.stations_z_m.len(), Vec3::new(f, 0.0, 0.0))).unwrap();
    let (id, stress) = sol.largest().unwrap();
    let expected = 32.0 * f * l / (PI * d.powi(3));
    let err = relative(stress, expected);
    assert!(err < BEAM_TOLERANCE, "grip stress {stress} against {expected}: {err}");
    let arm = s.stations_z_m[0] - s.stations_z_m[last_clamped(&net)] - s.spacing_m / 2.0;
    assert!(relative(stress, 32.0 * f * arm / (PI * d.powi(3))) < 1e-9);
    assert_eq!(id / n, last_clamped(&net) - 1, "the largest stress is in front of the grip");
    // a load along +x bends the tip towards +x: the fibre at -x (sector n/2) is stretched
    assert_eq!(id % n, n / 2);
    // the compressed side's largest tension is at the sector's apex, on the neutral axis: 0
    assert!(sol.stress_pa[id - n / 2].abs() < 1e-9 * stress);
}

/// The observed order `log(e1 / e2) / log(h1 / h2)` of each pair of a ladder.
fn orders(h: &[f64], e: &[f64]) -> Vec<f64> {
    h.windows(2).zip(e.windows(2)).map(|(h, e)| (e[0] / e[1]).ln() / (h[0] / h[1]).ln()).collect()
}

/// `[fracture.cantilever]` `[fracture.bond]` convergence with the spacing: with L from the last
/// clamped station, the tip deflection tends to Timoshenko's `F L^3 / (3 E I) + F L / (G A)`
/// with order 2 (the midpoint rule) and the grip's stress to `32 F L / (pi d^3)` with order 1
/// (the interface sits half a spacing in front of the grip).
#[test]
fn the_network_converges_with_the_spacing() {
    let m = Material::chalk();
    let ladder = [0.0016, 0.0008, 0.0004, 0.0002];
    let (mut e_defl, mut e_stress) = (Vec::new(), Vec::new());
    for &h in &ladder {
        let s = shape(h, 32, DEFAULT_HELD_M);
        let mut net = Network::new(s.clone(), m).unwrap();
        let c = last_clamped(&net);
        let l = s.stations_z_m[0] - s.stations_z_m[c];
        let r = s.radius_m;
        let sol = net.solve(&tip_load(s.stations_z_m.len(), Vec3::new(1.0, 0.0, 0.0))).unwrap();
        let timoshenko = l.powi(3) / (3.0 * m.young_modulus_pa * second_moment(r)) + l / (m.shear_modulus_pa() * PI * r * r);
        e_defl.push(relative(sol.displacement[0][0], timoshenko));
        e_stress.push(relative(sol.largest().unwrap().1, 32.0 * l / (PI * (2.0 * r).powi(3))));
    }
    let (p_defl, p_stress) = (orders(&ladder, &e_defl), orders(&ladder, &e_stress));
    for p in &p_defl {
        assert!((p - 2.0).abs() < ORDER_TOLERANCE, "deflection orders {p_defl:?} (errors {e_defl:?})");
    }
    for p in &p_stress {
        assert!((p - 1.0).abs() < ORDER_TOLERANCE, "stress orders {p_stress:?} (errors {e_stress:?})");
    }
}

/// `[fracture.bond]` the sectors sum to the disc's polar moment: a twisting moment T at the tip
/// turns it by `T L / (G J)`.
#[test]
fn the_tip_twists_as_a_shaft() {
    let s = default_shape();
    let m = Material::chalk();
    let mut net = Network::new(s.clone(), m).unwrap();
    let l = s.stations_z_m[0] - s.stations_z_m[last_clamped(&net)];
    let mut loads = vec![StationLoad::zero(); s.stations_z_m.len()];
    loads[0].moment_n_m = Vec3::new(0.0, 0.0, 0.01);
    let sol = net.solve(&loads).unwrap();
    let expected = 0.01 * l / (m.shear_modulus_pa() * PI * s.radius_m.powi(4) / 2.0);
    assert!(relative(sol.displacement[0][5], expected) < 1e-9, "{} against {expected}", sol.displacement[0][5]);
}

/// `[fracture.break]` `[fracture.pieces]` `[fracture.cantilever]` the stick breaks at `sigma_t pi
/// d^3 / (32 L)` within 10 %, at the grip, into two pieces of which the grip holds the back one;
/// just below that load no bond breaks.
#[test]
fn the_stick_snaps_at_the_grip_at_the_breaking_load() {
    let s = default_shape();
    let m = Material::chalk();
    let l = s.stations_z_m[0] - s.grip_edge_z_m;
    let expected = m.strength_pa * PI * (2.0 * s.radius_m).powi(3) / (32.0 * l);
    let stations = s.stations_z_m.len();
    let mut probe = Network::new(s.clone(), m).unwrap();
    // the network is linear: its breaking load is the strength over the stress of a unit load
    let unit = probe.solve(&tip_load(stations, Vec3::new(1.0, 0.0, 0.0))).unwrap();
    let breaking = m.strength_pa / unit.largest().unwrap().1;
    assert!(relative(breaking, expected) < BREAK_TOLERANCE, "breaking load {breaking} N against {expected} N");
    let below = Network::new(s.clone(), m).unwrap().load(&tip_load(stations, Vec3::new(0.99 * breaking, 0.0, 0.0))).unwrap();
    assert!(below.broken.is_empty() && below.pieces.len() == 1);
    let mut net = Network::new(s.clone(), m).unwrap();
    let snap = net.load(&tip_load(stations, Vec3::new(1.01 * breaking, 0.0, 0.0))).unwrap();
    let c = last_clamped(&net);
    let n = s.sectors as usize;
    assert_eq!(snap.broken[0] / n, c - 1, "the first bond breaks in front of the grip");
    assert_eq!(snap.pieces.len(), 2, "pieces {:?}, broken {:?}", snap.pieces, snap.broken);
    assert_eq!((snap.pieces[0].first_station, snap.pieces[0].last_station, snap.pieces[0].held), (0, c - 1, false));
    assert_eq!((snap.pieces[1].first_station, snap.pieces[1].last_station, snap.pieces[1].held), (c, stations - 1, true));
    assert!(snap.broken.iter().all(|id| id / n == c - 1), "the crack runs through one interface: {:?}", snap.broken);
    assert_eq!(snap.broken.len(), n, "every sector of it");
    // each break refactors, but the last: it leaves the grip holding all there is, nothing to solve
    assert_eq!(snap.factorizations as usize, n);
    // what is left, the held stub, carries nothing
    assert!(snap.solution.stress_pa.iter().all(|&x| x == 0.0));
}

/// `[fracture.cantilever]` `[fracture.stress]` pressed along its axis by the breaking load (and
/// by a hundred times it) the stick does not break: its stress is `-F / A` in every bond.
#[test]
fn a_stick_pressed_along_its_axis_does_not_break() {
    let s = default_shape();
    let m = Material::chalk();
    let l = s.stations_z_m[0] - s.grip_edge_z_m;
    let breaking = m.strength_pa * PI * (2.0 * s.radius_m).powi(3) / (32.0 * l);
    for factor in [1.0, 100.0] {
        let f = factor * breaking;
        let mut net = Network::new(s.clone(), m).unwrap();
        let out = net.load(&tip_load(s.stations_z_m.len(), Vec3::new(0.0, 0.0, -f))).unwrap();
        assert!(out.broken.is_empty() && out.pieces.len() == 1);
        let area = PI * s.radius_m * s.radius_m;
        let c = last_clamped(&net);
        let n = s.sectors as usize;
        for &x in &out.solution.stress_pa[..(c * n)] {
            assert!(relative(x, -f / area) < 1e-9, "{x} against {}", -f / area);
        }
    }
}

/// `[fracture.system]` the factorisation is kept: new loads re-solve, a broken bond refactors.
#[test]
fn the_factorisation_is_kept_until_a_bond_breaks() {
    let s = default_shape();
    let stations = s.stations_z_m.len();
    let mut net = Network::new(s, Material::chalk()).unwrap();
    net.solve(&tip_load(stations, Vec3::new(1.0, 0.0, 0.0))).unwrap();
    net.solve(&tip_load(stations, Vec3::new(0.0, 2.0, -1.0))).unwrap();
    assert_eq!(net.factorizations(), 1);
    net.break_bond(3);
    net.solve(&tip_load(stations, Vec3::new(0.0, 2.0, -1.0))).unwrap();
    assert_eq!(net.factorizations(), 2);
}

/// `[fracture.system]` `[fracture.load]` determinism: the same stick and loads give the same
/// bits; a particle's force reaches its station with its moment.
#[test]
fn the_same_loads_give_the_same_bits() {
    let s = default_shape();
    let points = [Vec3::new(0.004, 0.0, s.stations_z_m[0]), Vec3::new(0.0, -0.003, s.stations_z_m[2] + 1e-5)];
    let forces = [Vec3::new(0.0, 0.3, 1.0), Vec3::new(0.5, 0.0, 0.2)];
    let loads = station_loads(&s, &points, &forces);
    assert_eq!(loads[0].force_n, forces[0]);
    assert_eq!(loads[0].moment_n_m, Vec3::new(0.0, -0.004, 0.004 * 0.3));
    assert_eq!(loads[2].force_n, forces[1]);
    let a = Network::new(s.clone(), Material::chalk()).unwrap().load(&loads).unwrap();
    let b = Network::new(s, Material::chalk()).unwrap().load(&loads).unwrap();
    let bits = |v: &[[f64; 6]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.solution.displacement), bits(&b.solution.displacement));
}

/// `[fracture.grip]` `[fracture.conditioning]` bad input is an error, never a panic or a NaN: a
/// grip that clamps nothing, a load that is not finite; a nearly cut stick (one sector of 32 left
/// at an interface) solves with its neck reported, and a stick cut through by hand leaves its
/// tip piece out of the solve.
#[test]
fn a_nearly_cut_stick_is_reported_not_a_nan() {
    let held_nothing = shape(0.0004, 32, 1e-5);
    assert!(matches!(Network::new(held_nothing, Material::chalk()), Err(FractureError::NoClampedStation { .. })));
    let s = default_shape();
    let stations = s.stations_z_m.len();
    let n = s.sectors as usize;
    let mut net = Network::new(s, Material::chalk()).unwrap();
    let mut bad = tip_load(stations, Vec3::new(1.0, 0.0, 0.0));
    bad[4].force_n.y = f64::NAN;
    assert_eq!(net.solve(&bad), Err(FractureError::NonFiniteLoad { station: 4 }));
    let k = 50;
    for m in 1..n {
        net.break_bond(k * n + m);
    }
    let sol = net.solve(&tip_load(stations, Vec3::new(0.0, 1e-3, 0.0))).unwrap();
    assert_eq!((sol.neck.interface, sol.neck.sectors_left), (k, 1));
    assert!(sol.residual < chalk::model::FRACTURE_RESIDUAL_LIMIT);
    assert!(sol.displacement.iter().flatten().all(|x| x.is_finite()));
    net.break_bond(k * n);
    let sol = net.solve(&tip_load(stations, Vec3::new(0.0, 1.0, 0.0))).unwrap();
    assert!(sol.displacement[..=k].iter().flatten().all(|&x| x == 0.0), "the tip piece is out of the solve");
    assert_eq!(net.pieces().len(), 2);
}

/// `[fracture.keys]` `[fracture.stations]` the defaults are the stated estimates, a value out of
/// range is an error naming it, and a particle belongs to the nearest station (clamped to the
/// ends).
#[test]
fn the_keys_have_their_estimates_and_ranges() {
    let m = Material::chalk();
    assert_eq!((m.young_modulus_pa, m.strength_pa, m.poisson_ratio), (3.0e9, 2.0e6, 0.25));
    let bad = Material { poisson_ratio: 0.5, ..m };
    let err = Network::new(default_shape(), bad).unwrap_err();
    assert!(err.to_string().contains("poisson_ratio"), "{err}");
    let bad = Material { young_modulus_pa: f64::NAN, ..m };
    assert!(Network::new(default_shape(), bad).unwrap_err().to_string().contains("young_modulus_pa"));
    let s = default_shape();
    let last = s.stations_z_m.len() - 1;
    assert_eq!(s.station_of(s.stations_z_m[0] + 1.0), 0);
    assert_eq!(s.station_of(s.stations_z_m[3] - 0.4 * s.spacing_m), 3);
    assert_eq!(s.station_of(s.stations_z_m[3] - 0.6 * s.spacing_m), 4);
    assert_eq!(s.station_of(-1.0), last);
    assert_eq!(s.station_of(f64::NAN), 0);
}

/// `[study.fracture]` the study's rows: at the default spacing the comparisons are within the
/// issue's tolerances, the stick snaps at the grip and holds pressed along its axis; the neck
/// sweep reports every solve, finite; the report has its three tables.
#[test]
fn the_fracture_study_reports_its_rows() {
    use chalk::study::fracture as fs;
    let chalk = chalk::Scene::paper().chalk.clone();
    let m = Material::chalk();
    let row = fs::beam_row(&chalk, m, DEFAULT_HELD_M, chalk.ring_spacing_m).unwrap();
    assert!(row.deflection_error() < BEAM_TOLERANCE && row.stress_error() < BEAM_TOLERANCE);
    assert!(row.breaking_error() < BREAK_TOLERANCE && row.snaps_at_grip && row.axial_holds, "{row:?}");
    let necks = fs::neck_rows(&chalk, m, DEFAULT_HELD_M).unwrap();
    assert_eq!(necks.iter().map(|n| (n.sectors, n.sectors_left)).collect::<Vec<_>>(), [(32, 32), (32, 16), (32, 4), (32, 1), (2000, 1)]);
    for n in &necks[..4] {
        let (residual, condition) = *n.outcome.as_ref().unwrap();
        assert!(n.finite && residual < chalk::model::FRACTURE_RESIDUAL_LIMIT && condition < chalk::model::FRACTURE_CONDITION_LIMIT);
    }
    // the finely cut stick's neck is reported, not solved into noise
    assert!(matches!(necks[4].outcome, Err(FractureError::IllConditioned { neck, .. }) if neck.sectors_left == 1), "{:?}", necks[4]);
    let profile = fs::stress_profile(&chalk, m, DEFAULT_HELD_M).unwrap();
    let top = profile.iter().fold(0.0f64, |a, p| a.max(p.1));
    assert!((top - 0.99).abs() < 1e-9, "the grip's bond at 99 % of the strength: {top}");
    let md = fs::render_md(&chalk, m, DEFAULT_HELD_M, &[row], &necks, &[]);
    assert!(md.contains("## Against beam theory") && md.contains("## A nearly cut stick") && md.contains("## Cost of the solve"));
}

/// `[fracture.break]` `[fracture.stress]` a load across in no sector's direction (0.3 rad from
/// x) and with a press along the axis: the breaking load is still within 10 % of the closed form
/// (the axial part adds `-F_z / A`, here 1 % of the bending stress), and the crack still runs
/// through the one interface in front of the grip.
#[test]
fn an_oblique_press_snaps_the_stick_at_the_grip() {
    let s = default_shape();
    let m = Material::chalk();
    let l = s.stations_z_m[0] - s.grip_edge_z_m;
    let expected = m.strength_pa * PI * (2.0 * s.radius_m).powi(3) / (32.0 * l);
    let stations = s.stations_z_m.len();
    let dir = Vec3::new(0.3f64.cos(), 0.3f64.sin(), -0.5);
    let unit = Network::new(s.clone(), m).unwrap().solve(&tip_load(stations, dir)).unwrap();
    let breaking = m.strength_pa / unit.largest().unwrap().1;
    assert!(relative(breaking, expected) < BREAK_TOLERANCE, "breaking load {breaking} N against {expected} N");
    let mut net = Network::new(s.clone(), m).unwrap();
    let snap = net.load(&tip_load(stations, dir * (1.01 * breaking))).unwrap();
    let c = last_clamped(&net);
    let n = s.sectors as usize;
    assert_eq!(snap.pieces.len(), 2, "pieces {:?}", snap.pieces);
    assert!(snap.broken.iter().all(|id| id / n == c - 1), "{:?}", snap.broken);
}

// ---- fracture in a run: `[fracture.run]`, `[fracture.record]`, `[fracture.keys]` in a scene

/// A small stick that snaps (`scenes/snap.toml` coarsened: 40 mm, 8 sides, rings every 2 mm):
/// held over 15 mm of its 40, tilted 45 degrees, pressed along the board's normal from 0 to 20 N.
const SNAP: &str = "[chalk]\nradius_m = 0.004\nlength_m = 0.04\nparticle_radius_m = 0.0005\nsides = 8\ntip_spacing_m = 0.002\nring_spacing_m = 0.002\ncenter_m = [0.0, 0.0, 0.01707]\naxis = [0.7071067811865476, 0.0, -0.7071067811865476]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0], [0.2, 0.0, 0.0, -20.0]]\n[fracture]\nheld_length_m = 0.015\n[run]\ntimestep_s = 0.01\nduration_s = 0.2\nreading = \"wear\"\n";

/// [`SNAP`] as a scene.
fn snap_scene() -> chalk::ValidScene {
    chalk::Scene::from_toml_str(SNAP).unwrap_or_else(|e| panic!("{e}"))
}

/// Every record of a run.
fn records(scene: &chalk::ValidScene) -> Vec<chalk::model::StepRecord> {
    let mut sim = chalk::Simulation::new(scene).unwrap();
    let mut out = Vec::new();
    while let Some(r) = sim.step() {
        out.push(r);
    }
    assert!(sim.summary().finite, "the run is finite");
    out
}

/// `[fracture.keys]` `[scene.contradictions]` the table is the wear reading's: elsewhere it is an
/// error naming `fracture` and the reading; a held length that clamps nothing names its key.
#[test]
fn a_fracture_table_is_refused_outside_the_wear_reading() {
    for reading in ["literal", "physical"] {
        let e = chalk::Scene::from_toml_str(&format!("[fracture]\n[run]\nreading = \"{reading}\"\n")).expect_err("refused").to_string();
        assert!(e.contains("fracture") && e.contains("wear") && e.contains(reading), "{e}");
    }
    let e =
        chalk::Scene::from_toml_str("[fracture]\nheld_length_m = 0.0001\n[run]\nreading = \"wear\"\n").expect_err("refused").to_string();
    assert!(e.contains("fracture.held_length_m"), "{e}");
    let e = chalk::Scene::from_toml_str("[fracture]\nheld_length_m = 0.2\n[run]\nreading = \"wear\"\n").expect_err("refused").to_string();
    assert!(e.contains("fracture.held_length_m") && e.contains("chalk.length_m"), "{e}");
    assert!(chalk::Scene::from_toml_str("[fracture]\n[run]\nreading = \"wear\"\n").is_ok());
}

/// `[trace.scene_hash]` `[fracture.record]` a scene without `[fracture]` hashes and records as
/// before: no `fracture` in the hashed bytes, no `snapped` or `pieces` in a record.
#[test]
fn a_scene_without_fracture_has_no_fracture_fields() {
    let mut s = snap_scene().to_scene();
    s.fracture = None;
    let s = s.validate().unwrap();
    assert!(!s.hash_input().contains("fracture"));
    let text = chalk::verify::conformance::trace_text(&s).unwrap();
    assert!(!text.contains("snapped") && !text.contains("pieces"));
    assert!(snap_scene().hash_input().contains("\"fracture\":{"));
}

/// `[fracture.run]` `[fracture.break]` `[fracture.cantilever]` a stick held over 15 mm, tilted
/// 45 degrees and pressed ever harder along the board's normal snaps when the bending stress in
/// front of the grip passes the strength. Expected, from beam theory (not from the run): the
/// contact force `N` along the normal acts at the tip's lowest rim point, at `L` along the axis
/// from the interface in front of the grip; its bending moment there is `N (L sin t - R cos t)`
/// (the rim offset's moment of the axial part opposes the transverse part's) and its axial part
/// `N cos t` compresses, so the largest fibre stress is `N (32 (L sin t - R cos t) / (pi d^3) -
/// cos t / A)`, and the break load is the strength over that.
#[test]
fn the_pressed_stick_snaps_at_the_beam_theory_load() {
    let scene = snap_scene().edit(|s| s.run.timestep_s = 0.001).unwrap();
    let c = &scene.chalk;
    let f = scene.fracture.clone().unwrap();
    let (r, s, rp) = (c.radius_m, c.ring_spacing_m, c.particle_radius_m);
    // the rings' stations (wear inset rp) and the grip's edge; the first clamped station and the
    // interface in front of it
    let z_tip = c.length_m / 2.0 - rp;
    let edge = -c.length_m / 2.0 + f.held_length_m;
    let first_clamped = ((z_tip - edge) / s).ceil() as usize;
    let interface = first_clamped - 1;
    let z_interface = z_tip - (interface as f64 + 0.5) * s;
    // the lowest rim particle: at radius R - rp, on the tip's station
    let lever = z_tip - z_interface;
    let t = std::f64::consts::FRAC_PI_4;
    let d = 2.0 * r;
    let per_newton = 32.0 * (lever * t.sin() - (r - rp) * t.cos()) / (PI * d * d * d) - t.cos() / (PI * r * r);
    let breaking_n = f.strength_pa / per_newton;
    let recs = records(&scene);
    let k = recs.iter().position(|r| !r.snapped.as_ref().unwrap().is_empty()).expect("the stick snaps");
    let load = |r: &chalk::model::StepRecord| r.f_normal[2];
    assert!(load(&recs[k]) >= breaking_n * (1.0 - BREAK_TOLERANCE), "snapped at {} N, expected {breaking_n} N", load(&recs[k]));
    assert!(load(&recs[k - 1]) <= breaking_n * (1.0 + BREAK_TOLERANCE), "held at {} N, expected {breaking_n} N", load(&recs[k - 1]));
    // the bonds that broke are of the interface in front of the grip, and it is cut through
    let bonds = recs[k].snapped.clone().unwrap();
    assert!(bonds.iter().all(|&b| b as usize / c.sides as usize == interface), "{bonds:?} not all of interface {interface}");
    assert_eq!(bonds.len(), c.sides as usize, "the interface is cut through in the step: {bonds:?}");
    assert!(recs[..k].iter().all(|r| r.pieces == Some(1)));
    assert!(recs[k..].iter().all(|r| r.pieces == Some(2)));
    assert!(recs[k + 1..].iter().all(|r| r.snapped.as_ref().unwrap().is_empty()), "the held piece, short, does not break again");
}

/// `[fracture.run]` the tip piece leaves the run: after the snap no particle of its stations
/// carries work or recedes; the held piece comes down on its broken end and touches again.
#[test]
fn the_cut_off_piece_leaves_the_run() {
    let scene = snap_scene();
    let c = &scene.chalk;
    let field = chalk::model::generate(c, Reading::Wear, scene.run.seed);
    let f = scene.fracture.clone().unwrap();
    let z_tip = c.length_m / 2.0 - c.particle_radius_m;
    let edge = -c.length_m / 2.0 + f.held_length_m;
    let first_clamped = ((z_tip - edge) / c.ring_spacing_m).ceil() as usize;
    // the cut runs through the interface in front of the grip: the tip piece is what lies beyond it
    let z_cut = z_tip - (first_clamped as f64 - 0.5) * c.ring_spacing_m;
    let recs = records(&scene);
    let k = recs.iter().position(|r| !r.snapped.as_ref().unwrap().is_empty()).expect("the stick snaps");
    for r in &recs[k + 1..] {
        let ids = r.work.iter().flatten().map(|w| w.0).chain(r.receded.iter().copied());
        for id in ids {
            assert!(field.body[id as usize].z < z_cut, "step {}: particle {id} of the cut-off piece is in the run", r.step);
        }
    }
    assert!(recs[k + 1..].iter().any(|r| r.contacts > 0), "the held piece comes down on its broken end");
}

/// `[fracture.cantilever]` pressed along its axis by more than the tilted stick's breaking load,
/// the stick does not break: its stress is compressive.
#[test]
fn a_run_pressing_along_the_axis_does_not_snap() {
    let scene = snap_scene()
        .edit(|s| {
            s.chalk.axis = chalk::model::Direction::new([0.0, 0.0, -1.0]).unwrap();
            s.chalk.center_m = [0.0, 0.0, s.chalk.length_m / 2.0 + 0.0001];
        })
        .unwrap();
    let recs = records(&scene);
    assert!(recs.iter().any(|r| r.f_normal[2] > 15.0), "pressed hard");
    assert!(recs.iter().all(|r| r.snapped.as_ref().unwrap().is_empty() && r.pieces == Some(1)));
}

/// `[trace.determinism]` `[fracture.run]` the same scene gives the same bytes.
#[test]
fn a_fracture_run_is_deterministic() {
    let a = chalk::verify::conformance::trace_text(&snap_scene()).unwrap();
    let b = chalk::verify::conformance::trace_text(&snap_scene()).unwrap();
    assert_eq!(a, b);
    assert!(a.contains("\"pieces\":2"));
}

/// `[fracture.stability]` `[fracture.conditioning]` the stability study's fracture cases: every
/// row solved or refused with an error, none with a NaN; a neck of fewer sectors is worse
/// conditioned (the estimate grows as the 75-sector stick's neck goes from 75 to 1 sector) and
/// past the limit is refused naming the neck; overflowing and non-finite loads are refused.
#[test]
fn the_stability_study_reports_its_fracture_cases() {
    use chalk::study::stability::{fracture_cases, run_fracture_case};
    let rows: Vec<_> = fracture_cases().iter().map(run_fracture_case).collect();
    assert!(rows.len() >= 30, "{}", rows.len());
    for r in &rows {
        assert!(r.finite, "{r:?}");
        assert!(matches!(r.outcome, "solved" | "finished" | "refused"), "{r:?}");
        assert_eq!(r.outcome == "refused", r.error.is_some(), "{r:?}");
        for v in [r.residual, r.condition].into_iter().flatten() {
            assert!(v.is_finite() && v >= 0.0, "{r:?}");
        }
    }
    let row = |name: &str| rows.iter().find(|r| r.case == name).unwrap_or_else(|| panic!("no case {name}"));
    let cond = |name: &str| row(name).condition.unwrap_or_else(|| panic!("{name} did not solve: {:?}", row(name)));
    let necks = ["neck 75 of 75 sectors", "neck 37 of 75 sectors", "neck 8 of 75 sectors", "neck 2 of 75 sectors", "neck 1 of 75 sectors"];
    for w in necks.windows(2) {
        assert!(cond(w[1]) > cond(w[0]), "{} {} then {} {}", w[0], cond(w[0]), w[1], cond(w[1]));
    }
    assert_eq!(row("neck 1 of 75 sectors").neck.as_deref(), Some("1/75"));
    assert!(cond("neck 1 of 1000 sectors") < chalk::model::FRACTURE_CONDITION_LIMIT);
    for name in ["neck 1 of 2000 sectors", "neck 1 of 4000 sectors"] {
        let e = row(name).error.as_deref().unwrap_or_else(|| panic!("{name} was not refused"));
        assert!(e.contains("ill-conditioned") && e.contains("with 1 of"), "{e}");
    }
    // a neck cut through is two pieces, the cut-off one out of the system
    assert_eq!(row("neck 0 of 75 sectors").pieces, 2);
    for name in ["1e200 N across", "1e308 N across"] {
        assert!(row(name).error.as_deref().is_some_and(|e| e.contains("overflows")), "{:?}", row(name));
    }
    assert!(row("NaN N across").error.as_deref().is_some_and(|e| e.contains("not finite")));
    // 1e6 N across breaks the stick in two; along the axis it only presses it
    assert_eq!((row("1e6 N across").pieces, row("1e6 N along the axis").broken), (2, 0));
}

/// `[fracture.conditioning]` a load near `f64::MAX` is refused as an overflow, never a solution
/// holding NaN stresses (the break rule, stopping at a NaN, returned one before the check).
#[test]
fn an_overflowing_load_is_refused_not_a_nan() {
    let s = default_shape();
    let n = s.stations_z_m.len();
    let mut net = Network::new(s, Material::chalk()).unwrap();
    let got = net.load(&tip_load(n, Vec3::new(1e308, 1e308, 0.0)));
    assert!(matches!(got, Err(FractureError::Overflow { load_n, .. }) if load_n == 1e308), "{got:?}");
    // the same network still solves an ordinary load afterwards
    let sol = net.solve(&tip_load(n, Vec3::new(1.0, 0.0, 0.0))).unwrap();
    assert!(sol.stress_pa.iter().all(|s| s.is_finite()));
}

/// `[fracture.stability]` `[fracture.cantilever]` the snapping run's Young's modulus does not
/// move its break: the cantilever in front of the grip is statically determinate (its moment
/// at the grip is `F L` whatever E is) and the rigid stick's contact forces do not know E, so
/// E = 1e-300 Pa and 9e12 Pa snap in the step the default does.
#[test]
fn the_snap_step_does_not_depend_on_the_modulus() {
    use chalk::study::stability::{fracture_cases, run_fracture_case};
    let rows: Vec<_> = fracture_cases().iter().filter(|c| c.name.starts_with("run: ")).map(run_fracture_case).collect();
    let step = |name: &str| rows.iter().find(|r| r.case == name).unwrap().snapped_step;
    assert!(step("run: snap.toml's stick").is_some());
    for name in ["run: E = 1 Pa", "run: E = 1e-300 Pa", "run: E = 9e12 Pa", "run: nu = 0.499"] {
        assert_eq!(step(name), step("run: snap.toml's stick"), "{name}");
    }
    assert_eq!(step("run: sigma_t = 9e11 Pa"), None);
}

/// `[fracture.figure]` how close the figure's stress at the grip must come to beam theory's,
/// relative: the rim point's lever is the particles' ring radius, the load shared over the patch
/// (not one point), about 0.5 % at snap.toml's resolution.
const FIGURE_TOLERANCE: f64 = 0.02;

/// `[fracture.figure]` `[fracture.cantilever]` the figure of `scenes/snap.toml`: the stress along
/// the stick in the steps before the break is largest in front of the grip and there follows beam
/// theory's `N (32 (L sin t - R' cos t) / (pi d^3) - cos t / A)` (derived as in
/// `the_pressed_stick_snaps_at_the_beam_theory_load`, here from snap.toml's own stick), below
/// the strength in the step before the break and above it in the breaking step; after it, two
/// pieces: the tip's, cut off, up to the interface in front of the grip, and the held one.
#[test]
fn the_snap_figure_follows_beam_theory() {
    use chalk::study::fracture::{SNAP_SCENE, snap_figure};
    let scene = chalk::Scene::from_toml_str(SNAP_SCENE).unwrap();
    let fig = snap_figure(&scene).unwrap();
    let c = &scene.chalk;
    let f = scene.fracture.clone().unwrap();
    let (r, s, rp) = (c.radius_m, c.ring_spacing_m, c.particle_radius_m);
    let z_tip = c.length_m / 2.0 - rp;
    let edge = -c.length_m / 2.0 + f.held_length_m;
    // the interface in front of the first clamped station (z <= edge)
    let first_clamped = ((z_tip - edge) / s - 1e-9).ceil() as usize;
    let lever = (first_clamped as f64 - 0.5) * s;
    let t = std::f64::consts::FRAC_PI_4;
    let d = 2.0 * r;
    let per_newton = 32.0 * (lever * t.sin() - (r - rp) * t.cos()) / (PI * d * d * d) - t.cos() / (PI * r * r);
    assert!(fig.lines.len() >= 4, "{}", fig.lines.len());
    for l in &fig.lines {
        let (at, top) = l.stress.iter().fold((0.0, f64::NEG_INFINITY), |b, &(x, st)| if st > b.1 { (x, st) } else { b });
        assert!((at - lever).abs() < 1e-9, "step {}: largest at {at} m, not at the grip's interface {lever} m", l.step);
        let beam = l.normal_n * per_newton / f.strength_pa;
        assert!(relative(top, beam) < FIGURE_TOLERANCE, "step {}: {top} against beam theory's {beam}", l.step);
    }
    let n = fig.lines.len();
    assert_eq!(fig.lines[n - 1].step, fig.lines[n - 2].step + 1);
    let top = |k: usize| fig.lines[k].stress.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    assert!(top(n - 2) <= 1.0 && top(n - 1) > 1.0, "{} then {}", top(n - 2), top(n - 1));
    assert_eq!(fig.pieces.len(), 2);
    assert!(!fig.pieces[0].2 && fig.pieces[1].2, "{:?}", fig.pieces);
    assert!((fig.cut_at_m[0] - lever).abs() < 1e-9 && fig.pieces[0].1 == fig.cut_at_m[0]);
}
