//! `[study.stability]` the stability matrix: named parameter grids of stiff and extreme cases,
//! each in both readings, and the classes a finished run falls in.

use serde::Serialize;

use super::metrics::Metrics;
use crate::model::{Direction, Reading, Representation, Scene};

/// A case's class (`[study.stability]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Class {
    /// Finite, no faster than the hand and gravity can make it, in front of the board, no bound
    /// hit.
    Stable,
    /// Finite, but physically wrong: up to [`KE_RUNAWAY`] times the kinetic energy the hand and
    /// gravity can supply (the literal reading's own forces add energy: errata E4 `[step.normal]`,
    /// E7 `[step.friction.kinetic]`, E15 `[step.share]`), ends behind the board, or hit the
    /// correction bound.
    BoundedButWrong,
    /// Non-finite, or a runaway: more than [`KE_RUNAWAY`] times that energy.
    Unstable,
}

impl Class {
    /// The name reports use (the same as its JSON form).
    pub fn as_str(self) -> &'static str {
        match self {
            Class::Stable => "stable",
            Class::BoundedButWrong => "bounded-but-wrong",
            Class::Unstable => "unstable",
        }
    }
}

/// Slack on the kinetic-energy bound: rounding.
pub const KE_SLACK: f64 = 1.01;

/// Kinetic energy over the external supply above which a run counts as a runaway: an order of
/// magnitude more than the hand and gravity can give (the literal normal force alone, pushing
/// into the board with the load's own magnitude, can give 4 times).
pub const KE_RUNAWAY: f64 = 10.0;

/// `[study.stability]` classify a finished run, with the reason.
pub fn classify(m: &Metrics, length_m: f64) -> (Class, String) {
    if let Some(d) = m.left_reach_m {
        return (
            Class::Unstable,
            format!("runaway: {d:.3e} m from its start after step {}, past its forces' reach ([run.finite])", m.steps_taken),
        );
    }
    if !m.finite {
        return (Class::Unstable, format!("non-finite after step {}", m.steps_taken));
    }
    if m.ke_growth.is_nan() || m.ke_growth > KE_RUNAWAY {
        return (Class::Unstable, format!("runaway: kinetic energy {:.3e} times what the hand and gravity can supply", m.ke_growth));
    }
    if m.ke_growth > KE_SLACK {
        return (
            Class::BoundedButWrong,
            format!("kinetic energy {:.3e} times what the hand and gravity can supply: the model's own forces add energy", m.ke_growth),
        );
    }
    if m.final_height_m < -length_m {
        return (Class::BoundedButWrong, format!("the stick ends {:.3e} m behind the board", -m.final_height_m));
    }
    if m.bound_hits > 0 {
        return (Class::BoundedButWrong, format!("the correction bound was hit in {} steps", m.bound_hits));
    }
    (Class::Stable, "finite, within the energy bound, in front of the board".to_string())
}

/// One named stability case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Grid it comes from.
    pub grid: &'static str,
    /// Name: grid and parameter values.
    pub name: String,
    /// The scene (reading set).
    pub scene: Scene,
}

fn base() -> Scene {
    Scene::from_toml_str(
        "[chalk]\nradius_m = 0.005\nlength_m = 0.04\nparticle_radius_m = 0.0005\nsides = 12\ntip_spacing_m = 0.002\nring_spacing_m = 0.005\ncenter_m = [0.0, 0.0, 0.0205]\n\n[motion]\napplied_force = [[0.0, 0.5, 0.0, -1.0]]\n\n[run]\nduration_s = 0.2\n",
    )
    .expect("the stability base scene is valid")
    .into_scene()
}

/// Point the stick along `axis` and place its lowest point 0.1 mm above the board.
fn tilt(s: &mut Scene, axis: [f64; 3]) {
    let d = Direction::new(axis).expect("a tilt is a direction");
    s.chalk.axis = d;
    let a = d.get();
    let a = crate::num::vec::Vec3::from(a);
    // lowest point of the cylinder along -z: L/2 |a_z| + R sqrt(1 - a_z^2)
    let low = s.chalk.length_m / 2.0 * a.z.abs() + s.chalk.radius_m * (1.0 - a.z * a.z).max(0.0).sqrt();
    s.chalk.center_m = [0.0, 0.0, low + 0.0001];
}

/// `[study.stability]` the matrix: named parameter grids, each case in both readings.
pub fn stability_cases() -> Vec<Case> {
    let mut cases = Cases(Vec::new());
    bond_x_timestep(&mut cases);
    friction_x_orientation(&mut cases);
    force_x_density(&mut cases);
    radius_x_start_depth(&mut cases);
    velocity_x_friction(&mut cases);
    uniform(&mut cases);
    misc(&mut cases);
    grip_x_timestep(&mut cases);
    cases.0
}

/// The matrix being built: each case pushed in both readings.
struct Cases(Vec<Case>);

impl Cases {
    fn push(&mut self, grid: &'static str, name: String, s: Scene) {
        for reading in [Reading::Literal, Reading::Physical, Reading::Wear] {
            let mut s = s.clone();
            s.run.reading = reading;
            self.0.push(Case { grid, name: format!("{name} {}", reading.as_str()), scene: s });
        }
    }
}

fn bond_x_timestep(out: &mut Cases) {
    for fb in [1e-6, 1e-3, 0.02, 1.0, 1e3, 1e6] {
        for dt in [1e-5, 1e-4, 1e-3, 0.02, 0.05, 0.1] {
            let mut s = base();
            s.chalk.bond_force_n = fb;
            s.run.timestep_s = dt;
            s.run.duration_s = if dt < 1e-4 { 0.02 } else { 0.2 };
            out.push("bond-x-timestep", format!("f_bond={fb:e} dt={dt:e}"), s);
        }
    }
}

fn friction_x_orientation(out: &mut Cases) {
    for (fname, ms, mk) in [("frictionless", 0.0, 0.0), ("mu=2", 2.0, 2.0), ("mu_s<mu_k", 0.3, 0.6)] {
        for (oname, axis) in [
            ("perpendicular", [0.0, 0.0, -1.0]),
            ("tilted-30", [0.5, 0.0, -0.866]),
            ("grazing-3deg", [0.9986, 0.0, -0.0523]),
            ("parallel", [1.0, 0.0, 0.0]),
        ] {
            for dt in [0.02, 0.001] {
                let mut s = base();
                s.board.mu_static = ms;
                s.board.mu_kinetic = mk;
                tilt(&mut s, axis);
                s.run.timestep_s = dt;
                out.push("friction-x-orientation", format!("{fname} {oname} dt={dt}"), s);
            }
        }
    }
}

fn force_x_density(out: &mut Cases) {
    for f in [0.0, 10.0, 1e3, 1e6] {
        for rho in [1.0, 1425.0, 1e6] {
            let mut s = base();
            s.motion.applied_force = vec![[0.0, f * 0.3, 0.0, -f]];
            s.chalk.density_kg_m3 = rho;
            out.push("force-x-density", format!("|F|={f:e} rho={rho:e}"), s);
        }
    }
}

fn radius_x_start_depth(out: &mut Cases) {
    for r in [1e-6, 0.0005, 0.0049] {
        for depth in [0.0, 0.001, 0.01, 0.05] {
            let mut s = base();
            s.chalk.particle_radius_m = r;
            s.chalk.center_m[2] -= depth;
            out.push("radius-x-start-depth", format!("r={r:e} depth={depth}"), s);
        }
    }
}

fn velocity_x_friction(out: &mut Cases) {
    for v in [0.0, 1.0, 100.0] {
        for (fname, ms, mk) in [("frictionless", 0.0, 0.0), ("default", 0.7, 0.634), ("mu=2", 2.0, 2.0)] {
            let mut s = base();
            s.chalk.velocity_m_s = [v, 0.0, -v];
            s.board.mu_static = ms;
            s.board.mu_kinetic = mk;
            out.push("velocity-x-friction", format!("v={v} {fname}"), s);
        }
    }
}

fn uniform(out: &mut Cases) {
    for fb in [1e-3, 0.15, 1e3] {
        for dt in [1e-3, 0.02] {
            let mut s = base();
            s.chalk.representation = Representation::Uniform;
            s.chalk.particles = 300;
            s.chalk.bond_force_n = fb;
            s.run.timestep_s = dt;
            out.push("uniform", format!("f_bond={fb:e} dt={dt}"), s);
        }
    }
}

fn misc(out: &mut Cases) {
    let mut s = base();
    s.motion.gravity_m_s2 = [0.0, 0.0, 0.0];
    s.motion.applied_force = vec![[0.0, 0.0, 0.0, 0.0]];
    out.push("misc", "zero gravity, no hand".to_string(), s);
    for (name, period) in [("reversing stroke 0.1 s", 0.1), ("reversing stroke 0.02 s", 0.02)] {
        let mut s = base();
        s.motion.applied_force = (0..=10).map(|i| [i as f64 * period, if i % 2 == 0 { 1.0 } else { -1.0 }, 0.0, -1.0]).collect();
        s.run.duration_s = period * 10.0;
        out.push("misc", name.to_string(), s);
    }
    let mut s = base();
    s.motion.applied_force = vec![[0.0, 0.0, 0.0, 5.0]];
    out.push("misc", "pulled away from the board".to_string(), s);
    // regression: ran into NaN at step 1 before [num.stability]'s reach check; now refused
    let mut s = base();
    s.chalk.density_kg_m3 = 1e-300;
    s.motion.applied_force = vec![[0.0, 1e9, 0.0, -1e9]];
    out.push("misc", "impossibly light (1e-300 kg/m^3, 1e9 N)".to_string(), s);
}

/// `[num.stability]` `[hand.implicit]` the hand's grip against the timestep: a 2 cm stroke
/// drawn by a critically damped grip of 50 Hz to 5 kHz at 0.5 and 2 ms (`w dt` from 0.16 to 63):
/// semi-implicit Euler, the paper's readings', is stable only below `w dt` 0.83; the wear
/// reading's implicit grip at every one.
fn grip_x_timestep(out: &mut Cases) {
    for hz in [50.0, 200.0, 1000.0, 5000.0] {
        for dt in [5e-4, 2e-3] {
            let text = format!(
                "[chalk]\nradius_m = 0.005\nlength_m = 0.04\nparticle_radius_m = 0.0005\nsides = 12\ntip_spacing_m = 0.002\nring_spacing_m = 0.005\n\n[hand]\nstrokes = [[[0.0, 0.0]]]\nfrequency_hz = {hz:?}\n\n[run]\ntimestep_s = {dt:?}\n"
            );
            let base = Scene::from_toml_str(&text).expect("the grip base scene is valid");
            let s = crate::write::scene(&base, vec![vec![[0.0, 0.0], [0.02, 0.0]]]).expect("a 2 cm stroke").into_scene();
            out.push("grip-x-timestep", format!("grip {hz} Hz dt={dt:e}"), s);
        }
    }
}

/// One case's line in the stability reports (the wall time comes from the caller's clock).
#[derive(Debug, Clone, Serialize)]
pub struct CaseRow {
    /// Grid.
    pub grid: &'static str,
    /// Case name.
    pub case: String,
    /// Reading.
    pub reading: String,
    /// Class, or `None` when the scene was refused.
    pub class: Option<Class>,
    /// Why.
    pub reason: String,
    /// Every step was taken.
    pub finished: bool,
    /// Every value stayed finite.
    pub finite: bool,
    /// Most corrections in one step.
    pub max_corrections: u32,
    /// Steps in which the correction bound was hit.
    pub bound_hit_steps: u64,
    /// Mean particles through the board per step.
    pub crossing_mean: f64,
    /// Most particles through the board in a step.
    pub crossing_max: usize,
    /// Kinetic energy over the external supply.
    pub ke_growth: f64,
    /// Marks made.
    pub marks: u64,
    /// Steps asked for.
    pub steps: u64,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Run one case (validating its scene first) and make its row; `wall_s` is left 0.
pub fn run_case(c: &Case) -> CaseRow {
    let reading = c.scene.run.reading.as_str().to_string();
    let measured = c.scene.clone().validate().map_err(super::metrics::StudyError::from).and_then(|s| Ok(super::metrics::run_metrics(&s)?));
    let mut row = CaseRow {
        grid: c.grid,
        case: c.name.clone(),
        reading,
        class: None,
        reason: String::new(),
        finished: false,
        finite: true,
        max_corrections: 0,
        bound_hit_steps: 0,
        crossing_mean: 0.0,
        crossing_max: 0,
        ke_growth: 0.0,
        marks: 0,
        steps: 0,
        wall_s: 0.0,
    };
    match measured {
        Ok(m) => {
            let (class, reason) = classify(&m, c.scene.chalk.length_m);
            row.class = Some(class);
            row.reason = reason;
            row.finished = m.steps_taken == m.steps;
            row.finite = m.finite;
            row.max_corrections = m.max_corrections;
            row.bound_hit_steps = m.bound_hits;
            row.crossing_mean = m.crossing_mean;
            row.crossing_max = m.crossing_max;
            row.ke_growth = m.ke_growth;
            row.marks = m.marks;
            row.steps = m.steps;
        }
        Err(e) => row.reason = format!("rejected with a clear error: {}", e.to_string().replace('\n', "; ")),
    }
    row
}

/// The grids of [`stability_cases`], in order.
pub fn grids(cases: &[Case]) -> Vec<&'static str> {
    let mut g: Vec<&str> = cases.iter().map(|c| c.grid).collect();
    g.dedup();
    g
}

/// The one-line summary of a matrix run.
pub fn summary(rows: &[CaseRow]) -> String {
    let count = |k: Class| rows.iter().filter(|r| r.class == Some(k)).count();
    let (stable, wrong, unstable) = (count(Class::Stable), count(Class::BoundedButWrong), count(Class::Unstable));
    let nonfinite = rows.iter().filter(|r| !r.finite).count();
    let rejected = rows.iter().filter(|r| r.class.is_none()).count();
    // a hang cannot happen in the library (every loop is bounded); the slowest case says how close
    let slowest = rows.iter().map(|r| r.wall_s).fold(0.0, f64::max);
    format!(
        "{} cases: {stable} stable, {wrong} bounded-but-wrong, {unstable} unstable, {nonfinite} non-finite, 0 hangs, {rejected} rejected (slowest case {slowest:.2} s)",
        rows.len()
    )
}

fn class_name(c: Option<Class>) -> &'static str {
    c.map_or("rejected", Class::as_str)
}

/// `stability.csv` (after its comment line).
pub fn render_csv(rows: &[CaseRow]) -> String {
    let mut csv = String::from(
        "grid,case,reading,class,finished,finite,max_corrections,bound_hit_steps,crossing_mean,crossing_max,ke_growth,marks,steps,wall_s,reason\n",
    );
    for r in rows {
        csv += &format!(
            "{},\"{}\",{},{},{},{},{},{},{:.3},{},{:.4e},{},{},{:.4},\"{}\"\n",
            r.grid,
            r.case,
            r.reading,
            class_name(r.class),
            r.finished,
            r.finite,
            r.max_corrections,
            r.bound_hit_steps,
            r.crossing_mean,
            r.crossing_max,
            r.ke_growth,
            r.marks,
            r.steps,
            r.wall_s,
            r.reason.replace('"', "'")
        );
    }
    csv
}

/// `stability.md`.
pub fn render_md(rows: &[CaseRow], grids: &[&str]) -> String {
    let mut md = format!(
        "# Stability study ({})\n\n{}\n\nClasses ([study.stability]): **unstable**: a non-finite value, or a runaway: kinetic energy above {} times what the hand and gravity alone could supply (speed bound |v0| + (max |F_applied| / m + |g|) t); **bounded-but-wrong**: finite, but above {} times that energy (the model's own forces add energy), or the stick ends more than its length behind the board, or the correction bound was hit; **stable**: otherwise.\n\n",
        super::convergence::MARK,
        summary(rows),
        KE_RUNAWAY,
        KE_SLACK
    );
    md += "| grid | cases | stable | bounded-but-wrong | unstable | rejected |\n|---|---|---|---|---|---|\n";
    for g in grids {
        let gr: Vec<&CaseRow> = rows.iter().filter(|r| r.grid == *g).collect();
        if gr.is_empty() {
            continue;
        }
        let c = |k: Option<Class>| gr.iter().filter(|r| r.class == k).count();
        md += &format!(
            "| {g} | {} | {} | {} | {} | {} |\n",
            gr.len(),
            c(Some(Class::Stable)),
            c(Some(Class::BoundedButWrong)),
            c(Some(Class::Unstable)),
            c(None)
        );
    }
    md += "\n| case | class | why | max corrections | crossing mean / max | KE growth | marks |\n|---|---|---|---|---|---|---|\n";
    for r in rows {
        md += &format!(
            "| {} | {} | {} | {} | {:.1} / {} | {:.3e} | {} |\n",
            r.case,
            class_name(r.class),
            r.reason.replace('|', "/"),
            r.max_corrections,
            r.crossing_mean,
            r.crossing_max,
            r.ke_growth,
            r.marks
        );
    }
    md
}

/// `stability.json`: the matrix's cases and the fracture cases (`[fracture.stability]`).
pub fn render_json(rows: &[CaseRow], fracture: &[FractureRow]) -> serde_json::Value {
    serde_json::json!({
        "generator": super::convergence::MARK,
        "summary": summary(rows),
        "ke_slack": KE_SLACK,
        "ke_runaway": KE_RUNAWAY,
        "cases": rows,
        "fracture_summary": fracture_summary(fracture),
        "fracture": fracture
    })
}

/// `[fracture.stability]` the grid name the fracture cases report under (and `--grid` selects).
pub const FRACTURE_GRID: &str = "fracture";

/// `[fracture.stability]` the tip load across of the network cases, N: small enough that no
/// bond of the default stick breaks (its breaking load is about 3.9 N), so a case measures the
/// solve alone.
pub const FRACTURE_PROBE_N: f64 = 1.0e-3;

/// What a fracture case does (`[fracture.stability]`).
#[derive(Debug, Clone)]
pub enum FractureKind {
    /// Build the network of `shape` in `material`, break the bonds `cut` by hand, and load it
    /// with `loads` under the break rule (`[fracture.break]`).
    Network {
        /// The network's geometry.
        shape: crate::model::Shape,
        /// Its material (unchecked: the network checks it).
        material: crate::model::Material,
        /// Bonds broken before the load (a notch, a neck).
        cut: Vec<usize>,
        /// One load per station (a station count that does not match is the case's mistake).
        loads: Vec<crate::model::StationLoad>,
    },
    /// Run a scene with `[fracture]` in the wear reading to its end (`[fracture.run]`).
    Run(Box<Scene>),
}

/// One fracture case of the stability study.
#[derive(Debug, Clone)]
pub struct FractureCase {
    /// Its name: what is extreme about it.
    pub name: String,
    /// What it does.
    pub kind: FractureKind,
}

/// `[fracture.stability]` one fracture case's outcome: solved (with the solve's residual and
/// condition estimate), or refused with the error; every number in it finite or the row says so.
#[derive(Debug, Clone, Serialize)]
pub struct FractureRow {
    /// Case name.
    pub case: String,
    /// `network` or `run`.
    pub kind: &'static str,
    /// `solved` (a network's load went through), `finished` (a run took every step), `refused`
    /// (an error value, named below), `stopped` (a run stopped on a refused solve).
    pub outcome: &'static str,
    /// The last solve's relative residual (networks that solved).
    pub residual: Option<f64>,
    /// The last factorisation's condition estimate (networks that solved).
    pub condition: Option<f64>,
    /// The thinnest neck of the held piece, `left/of` sectors (networks that solved).
    pub neck: Option<String>,
    /// Bonds broken (by the load; a run's over all its steps).
    pub broken: usize,
    /// Pieces after.
    pub pieces: usize,
    /// Steps taken of the steps asked for (runs).
    pub steps: Option<(u64, u64)>,
    /// The first step in which a bond broke (runs).
    pub snapped_step: Option<u64>,
    /// The error, when refused or stopped.
    pub error: Option<String>,
    /// Every number the case produced (displacements, stresses, residual, condition, the run's
    /// state) is finite: the claim the study checks.
    pub finite: bool,
}

/// The default stick (`chalk.*` defaults: R = 5 mm, 80 mm, 75 sides, 0.4 mm rings).
fn default_chalk() -> crate::model::Chalk {
    Scene::from_toml_str("").expect("the empty scene is valid").into_scene().chalk
}

/// `[fracture.stability]` the network of the default stick at `spacing_m` with `sides` sectors,
/// held over 30 mm.
fn fracture_shape(sides: u32, spacing_m: f64, held_length_m: f64) -> crate::model::Shape {
    let mut c = default_chalk();
    c.sides = sides;
    super::fracture::shape(&c, spacing_m, held_length_m)
}

/// `[fracture.stability]` the fracture cases: necks of fewer and fewer sectors (reported with
/// their condition estimate, then refused above [`crate::model::FRACTURE_CONDITION_LIMIT`]),
/// extreme moduli, strengths and spacings, huge and non-finite loads, and runs of a snapping
/// scene at the extremes its keys allow.
pub fn fracture_cases() -> Vec<FractureCase> {
    use crate::model::{Material, StationLoad};
    let mut out = Vec::new();
    let across = |stations: usize, f: f64| super::fracture::tip_load(stations, crate::num::vec::Vec3::new(f, f, 0.0));
    let mut network = |name: String, shape: crate::model::Shape, material: Material, cut: Vec<usize>, loads: Vec<StationLoad>| {
        out.push(FractureCase { name, kind: FractureKind::Network { shape, material, cut, loads } })
    };
    // necks: an interface in the middle of the free length cut down to `left` sectors, in a
    // chalk too strong to break (the case measures the solve, not the break rule)
    let unbreakable = Material { strength_pa: 1.0e300, ..Material::chalk() };
    for (sides, left) in [(75, 75), (75, 37), (75, 8), (75, 2), (75, 1), (75, 0), (300, 1), (1000, 1), (2000, 1), (4000, 1)] {
        let s = fracture_shape(sides, 0.0004, 0.03);
        let held_from = s.stations_z_m.iter().position(|&z| z <= s.grip_edge_z_m).expect("the grip clamps a station");
        let k = held_from / 2;
        let cut = (left..sides).map(|m| k * sides as usize + m as usize).collect();
        let n = s.stations_z_m.len();
        network(format!("neck {left} of {sides} sectors"), s, unbreakable, cut, across(n, FRACTURE_PROBE_N));
    }
    let chalk = Material::chalk();
    // the material at its extremes, past what a scene allows
    for (name, m) in [
        ("E = 1 Pa", Material { young_modulus_pa: 1.0, ..chalk }),
        ("E = 1e20 Pa", Material { young_modulus_pa: 1.0e20, ..chalk }),
        ("nu = 0", Material { poisson_ratio: 0.0, ..chalk }),
        ("nu = 0.4999999", Material { poisson_ratio: 0.4999999, ..chalk }),
        ("sigma_t = 1e-300 Pa", Material { strength_pa: 1.0e-300, ..chalk }),
        ("sigma_t = 1e300 Pa", Material { strength_pa: 1.0e300, ..chalk }),
        ("E = 0", Material { young_modulus_pa: 0.0, ..chalk }),
        ("E = NaN", Material { young_modulus_pa: f64::NAN, ..chalk }),
    ] {
        let s = fracture_shape(75, 0.0004, 0.03);
        let n = s.stations_z_m.len();
        network(format!("{name}, 1 N across"), s, m, Vec::new(), across(n, 1.0));
    }
    // spacings: ever finer rings (more stations, a larger condition), and too coarse a one
    for spacing in [1.0e-5, 2.0e-6, 0.07] {
        let s = fracture_shape(75, spacing, 0.03);
        let n = s.stations_z_m.len();
        network(format!("spacing {spacing:e} m ({n} stations)"), s, chalk, Vec::new(), across(n, FRACTURE_PROBE_N));
    }
    let s = fracture_shape(75, 0.0004, 1.0e-5);
    let n = s.stations_z_m.len();
    network("held over 1e-5 m (clamps no station)".to_string(), s, chalk, Vec::new(), across(n, FRACTURE_PROBE_N));
    // loads: huge across, huge along the axis (pressed: no tension), past overflow, not a number
    let s = fracture_shape(75, 0.0004, 0.03);
    let n = s.stations_z_m.len();
    for f in [1.0e6, 1.0e200, 1.0e308] {
        network(format!("{f:e} N across"), s.clone(), chalk, Vec::new(), across(n, f));
    }
    network(
        "1e6 N along the axis".to_string(),
        s.clone(),
        chalk,
        Vec::new(),
        super::fracture::tip_load(n, crate::num::vec::Vec3::new(0.0, 0.0, -1.0e6)),
    );
    network("NaN N across".to_string(), s, chalk, Vec::new(), across(n, f64::NAN));
    // runs: the snapping scene of scenes/snap.toml (a 45 degree press, 0 to 10 N over 0.5 s,
    // here 0.35 s of it: it snaps at 0.3125 s) at the extremes of its keys, and pressed far harder
    for (name, keys, force) in [
        ("run: snap.toml's stick", "", 10.0),
        ("run: E = 1 Pa", "young_modulus_pa = 1.0\n", 10.0),
        ("run: E = 1e-300 Pa", "young_modulus_pa = 1.0e-300\n", 10.0),
        ("run: E = 9e12 Pa", "young_modulus_pa = 9.0e12\n", 10.0),
        ("run: sigma_t = 1e-6 Pa", "strength_pa = 1.0e-6\n", 10.0),
        ("run: sigma_t = 9e11 Pa", "strength_pa = 9.0e11\n", 10.0),
        ("run: nu = 0.499", "poisson_ratio = 0.499\n", 10.0),
        ("run: held over 79 of 80 mm", "held_length_m = 0.079\n", 10.0),
        ("run: pressed with 1e6 N", "", 1.0e6),
    ] {
        let text = format!(
            "[chalk]\ncenter_m = [0.0, 0.0, 0.0319]\naxis = [0.7071067811865476, 0.0, -0.7071067811865476]\n\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, {:?}]]\n\n[fracture]\n{}{keys}\n[run]\ntimestep_s = 0.0005\nduration_s = 0.35\nreading = \"wear\"\n",
            -force,
            if keys.starts_with("held") { "" } else { "held_length_m = 0.03\n" }
        );
        let s = Scene::from_toml_str(&text).expect("a fracture stability scene is valid").into_scene();
        out.push(FractureCase { name: name.to_string(), kind: FractureKind::Run(Box::new(s)) });
    }
    out
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `[fracture.stability]` run one fracture case and make its row.
pub fn run_fracture_case(c: &FractureCase) -> FractureRow {
    let mut row = FractureRow {
        case: c.name.clone(),
        kind: "network",
        outcome: "refused",
        residual: None,
        condition: None,
        neck: None,
        broken: 0,
        pieces: 1,
        steps: None,
        snapped_step: None,
        error: None,
        finite: true,
    };
    match &c.kind {
        FractureKind::Network { shape, material, cut, loads } => {
            let loaded = crate::model::Network::new(shape.clone(), *material).and_then(|mut net| {
                for &b in cut {
                    net.break_bond(b);
                }
                net.load(loads)
            });
            match loaded {
                Ok(l) => {
                    let s = &l.solution;
                    row.outcome = "solved";
                    row.residual = Some(s.residual);
                    row.condition = Some(s.condition);
                    row.neck = Some(format!("{}/{}", s.neck.sectors_left, s.neck.sectors));
                    row.broken = l.broken.len();
                    row.pieces = l.pieces.len();
                    row.finite =
                        all_finite(&[s.residual, s.condition]) && all_finite(&s.stress_pa) && s.displacement.iter().all(|d| all_finite(d));
                }
                Err(e) => {
                    row.error = Some(e.to_string());
                    row.finite = !matches!(e, crate::model::FractureError::IllConditioned { condition, residual, .. } if condition.is_nan() || residual.is_nan());
                }
            }
        }
        FractureKind::Run(scene) => {
            row.kind = "run";
            match scene.clone().validate().map_err(super::metrics::StudyError::from).and_then(|s| Ok(crate::sim::Simulation::new(&s)?)) {
                Err(e) => row.error = Some(e.to_string().replace('\n', "; ")),
                Ok(mut sim) => {
                    while let Some(r) = sim.step() {
                        let snapped = r.snapped.as_ref().map_or(0, Vec::len);
                        if snapped > 0 && row.snapped_step.is_none() {
                            row.snapped_step = Some(r.step);
                        }
                        row.broken += snapped;
                        row.pieces = r.pieces.unwrap_or(1);
                    }
                    row.steps = Some((sim.stick().steps_taken(), sim.total_steps()));
                    let error = sim.stick().fracture_error().map(ToString::to_string);
                    row.outcome = match (&error, sim.summary().finite) {
                        (Some(_), _) => "stopped",
                        (None, true) => "finished",
                        (None, false) => "non-finite",
                    };
                    row.finite = sim.summary().finite || error.is_some();
                    row.error = error;
                }
            }
        }
    }
    row
}

/// `[fracture.stability]` the one-line summary of the fracture cases.
pub fn fracture_summary(rows: &[FractureRow]) -> String {
    let count = |o: &str| rows.iter().filter(|r| r.outcome == o).count();
    format!(
        "{} fracture cases: {} solved, {} finished, {} refused with an error, {} stopped on a refused solve, {} with a NaN or an unreported non-finite value",
        rows.len(),
        count("solved"),
        count("finished"),
        count("refused"),
        count("stopped"),
        rows.iter().filter(|r| !r.finite).count()
    )
}

/// `[fracture.stability]` the fracture cases' section of `stability.md` (empty without rows).
pub fn render_fracture_md(rows: &[FractureRow]) -> String {
    if rows.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "\n## Fracture cases ([fracture.stability])\n\n{}\n\nEach case builds the elastic network of `spec/fracture.md` and loads it (a tip load across, {FRACTURE_PROBE_N:e} N unless named), or runs a snapping scene; a solve is refused above the condition limit {:e} or the residual limit {:e} ([fracture.conditioning]), never a NaN.\n\n| case | kind | outcome | relative residual | condition estimate | neck | bonds broken | pieces | steps | snapped at step | error | finite |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        fracture_summary(rows),
        crate::model::FRACTURE_CONDITION_LIMIT,
        crate::model::FRACTURE_RESIDUAL_LIMIT
    );
    let e = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2e}"));
    for r in rows {
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.case,
            r.kind,
            r.outcome,
            e(r.residual),
            e(r.condition),
            r.neck.as_deref().unwrap_or("-"),
            r.broken,
            r.pieces,
            r.steps.map_or("-".to_string(), |(a, b)| format!("{a} of {b}")),
            r.snapped_step.map_or("-".to_string(), |s| s.to_string()),
            r.error.as_deref().unwrap_or("-").replace('|', "/"),
            r.finite
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[study.stability]` a tilted case's stick starts with its lowest point 0.1 mm above the
    /// board: the lowest of many points sampled on its two end rims, found without the closed
    /// form `tilt` uses.
    #[test]
    fn a_tilted_stick_starts_a_tenth_of_a_millimetre_above_the_board() {
        for axis in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [1.0, 2.0, -3.0]] {
            let mut s = base();
            tilt(&mut s, axis);
            let (c, r, half) = (s.chalk.center_m, s.chalk.radius_m, s.chalk.length_m / 2.0);
            let a = s.chalk.axis.get();
            // two unit vectors perpendicular to the axis
            let (u, v) = crate::num::vec::orthonormal_basis(&crate::num::vec::Vec3::from(a));
            let mut low = f64::INFINITY;
            for end in [-half, half] {
                for k in 0..100_000 {
                    let th = k as f64 * std::f64::consts::TAU / 100_000.0;
                    let z = c[2] + end * a[2] + r * (th.cos() * u[2] + th.sin() * v[2]);
                    low = low.min(z);
                }
            }
            assert!((low - 1e-4).abs() < 1e-9, "axis {axis:?}: lowest point {low}");
        }
    }
}
