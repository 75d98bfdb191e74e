//! Property tests over random valid scenes: `[run.finite]` `[run.end.flush]`
//! `[step.correction.bound]` `[trace.determinism]`. Every run ends, stays finite, and keeps
//! marks = broken = receded; the same scene twice gives the same records.

use chalk::num::vec::Vec3;
use chalk::{Scene, Simulation};
use proptest::prelude::*;

#[allow(clippy::too_many_arguments)]
fn scene_text(
    radius: f64,
    length: f64,
    tilt_deg: f64,
    gap: f64,
    force: (f64, f64, f64),
    dt: f64,
    steps: u32,
    bond: f64,
    mu: (f64, f64),
    uniform: bool,
    physical: bool,
    vel: f64,
) -> String {
    let t = tilt_deg.to_radians();
    let axis = Vec3::new(t.sin(), 0.0, -t.cos());
    // lowest rim point `gap` above the board (negative: starts through it)
    let cz = length / 2.0 * t.cos() + radius * t.sin() + gap;
    format!(
        "[chalk]\nradius_m = {radius:?}\nlength_m = {length:?}\nparticle_radius_m = {:?}\nbond_force_n = {bond:?}\nrepresentation = \"{}\"\nsides = 12\ntip_spacing_m = {:?}\nring_spacing_m = {:?}\nparticles = 300\ncenter_m = [0.0, 0.0, {cz:?}]\naxis = [{:?}, 0.0, {:?}]\nvelocity_m_s = [{vel:?}, 0.0, 0.0]\n[board]\nmu_static = {:?}\nmu_kinetic = {:?}\n[motion]\napplied_force = [[0.0, {:?}, {:?}, {:?}]]\n[run]\ntimestep_s = {dt:?}\nduration_s = {:?}\nreading = \"{}\"\nmax_corrections_per_step = 200\n",
        radius / 20.0,
        if uniform { "uniform" } else { "tip-rings" },
        radius / 4.0,
        length / 8.0,
        axis[0],
        axis[2],
        mu.0,
        mu.1,
        force.0,
        force.1,
        force.2,
        dt * steps as f64,
        if physical { "physical" } else { "literal" },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_scenes_end_finite_with_balanced_marks(
        radius in 0.002f64..0.02,
        length in 0.02f64..0.2,
        tilt in 0.0f64..85.0,
        gap in -0.01f64..0.01,
        fx in -10.0f64..10.0, fy in -10.0f64..10.0, fz in -20.0f64..5.0,
        dt in 0.0001f64..0.05,
        steps in 1u32..40,
        bond in 0.0f64..2.0,
        mus in 0.0f64..2.0, muk in 0.0f64..2.0,
        uniform in any::<bool>(),
        physical in any::<bool>(),
        vel in -2.0f64..2.0,
    ) {
        let text = scene_text(radius, length, tilt, gap, (fx, fy, fz), dt, steps, bond, (mus, muk), uniform, physical, vel);
        let scene = Scene::from_toml_str(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        let mut sim = Simulation::new(&scene).unwrap();
        let recs = sim.run_to_end();
        prop_assert!(sim.summary().finite, "non-finite in\n{}", text);
        prop_assert_eq!(recs.len() as u64, scene.steps());
        let broken: usize = recs.iter().map(|r| r.broken.len()).sum();
        let receded: usize = recs.iter().map(|r| r.receded.len()).sum();
        let marks: usize = recs.iter().map(|r| r.marks.len()).sum();
        prop_assert_eq!(broken, receded);
        prop_assert_eq!(broken, marks);
        prop_assert!(recs.iter().all(|r| r.corrections <= 200));
        let again = Simulation::new(&scene).unwrap().run_to_end();
        prop_assert_eq!(recs, again);
    }
}
