//! Figures 5, 7 and 8: the ones that run their scene. Figure 5 steps the phases of one step by
//! hand (`Stick::phase1_forces`, `phase2_recede`, `phase3_evaluate` on a copy of the stick) to
//! show the collision pass; Figure 7 colours the particles recently pushed out or receded;
//! Figure 8 is `[render.output]`'s picture of the built-in scene.

use crate::model::BoardFrame;
use crate::model::{CONTACT_SLACK_PER_PARTICLE_RADIUS, Stick};
use crate::model::{Reading, ValidScene};
use crate::num::vec::Vec3;
use crate::sim::Simulation;

use super::camera::{Camera, view_from};
use super::draw::{self, Dot, MeshStyle};
use super::figures::{Figure, FigureError, caption, flags, hull_of, paint_twice, scene};
use super::layout::{BLACK, BLUE, GREEN, GREY, Panel, RED, label, legend, title};
use super::paint::{Painter, Rgb};

/// `[figures.collision]` what phase 3 of one step does to the particles, found by running the
/// phases on a copy of the stick.
#[derive(Debug, Clone)]
pub(super) struct Probe {
    /// World positions when phase 3 begins (after phase 2's recessions), m.
    pub before: Vec<Vec3>,
    /// World positions when phase 3 ends (after its push-outs), m.
    pub after: Vec<Vec3>,
    /// Active particles through the board when phase 3 begins (`[contact.through]`): the
    /// paper's red "not-yet-validated penetrations". Id order.
    pub through: Vec<u32>,
    /// Bonds phase 3 broke (green), in its visiting order.
    pub broken: Vec<u32>,
    /// Penetrations phase 3 did not break, when it pushed the stick out (blue). Id order.
    pub pushed: Vec<u32>,
    /// Push-out corrections.
    pub corrections: u32,
    /// Particles receded by phase 2 of this step.
    pub receded: Vec<u32>,
}

/// `[contact.touching]` the contact level of a reading: 0 (literal) or r.
pub(super) fn contact_level(scene: &ValidScene) -> f64 {
    match scene.run.reading {
        Reading::Literal => 0.0,
        Reading::Physical | Reading::Wear => scene.chalk.particle_radius_m,
    }
}

/// `[contact.through]` the active particles of `world` lying through the board: signed distance
/// below `level - slack` (`[contact.slack]`), in id order.
pub(super) fn through(scene: &ValidScene, stick: &Stick, world: &[Vec3]) -> Vec<u32> {
    let board = stick.board();
    let lim = contact_level(scene) - CONTACT_SLACK_PER_PARTICLE_RADIUS * scene.chalk.particle_radius_m;
    let active = stick.active();
    (0..world.len() as u32).filter(|&i| active[i as usize] && board.height(&world[i as usize]) < lim).collect()
}

/// `[figures.collision]` run the phases of the stick's next step on a copy of it (phase 1, phase
/// 2, the wear reading's settle, phase 3) and say what phase 3 did.
pub(super) fn probe(scene: &ValidScene, stick: &Stick) -> Probe {
    let mut s = stick.clone();
    let forces = s.phase1_forces();
    let (receded, _) = s.phase2_recede();
    if scene.run.reading == Reading::Wear && !receded.is_empty() {
        s.settle(&forces);
    }
    let before = s.world_positions();
    let through = through(scene, &s, &before);
    let ev = s.phase3_evaluate(&forces);
    let broken_set = flags(before.len(), &ev.broken);
    let pushed = if ev.corrections > 0 { through.iter().copied().filter(|&i| !broken_set[i as usize]).collect() } else { Vec::new() };
    Probe { after: s.world_positions(), before, through, broken: ev.broken, pushed, corrections: ev.corrections, receded }
}

/// `[figures.collision]` the first step of a run whose phase 3 shows all three states: at least
/// `min_red` penetrations, a push-out and a broken bond. The simulation is left before that step.
pub(super) fn find_collision(sim: &mut Simulation, min_red: usize) -> Option<Probe> {
    loop {
        let p = probe(sim.scene(), sim.stick());
        if p.through.len() >= min_red && !p.pushed.is_empty() && !p.broken.is_empty() {
            return Some(p);
        }
        sim.step()?;
    }
}

/// The board of a scene as a plane.
fn plane_of(sim: &Simulation) -> BoardFrame {
    super::stick::board_plane(sim)
}

/// Figure 5's picture: three panels in a row.
const FIG5_SIZE: (usize, usize) = (1500, 640);

/// `[figures.collision]` Figure 5: the collision pass of one step, seen edge-on to the board.
pub(super) fn figure() -> Result<Figure, FigureError> {
    let s = scene(5, "collision.toml")?;
    let mut sim = Simulation::new(&s).map_err(|source| FigureError::Run { figure: 5, source })?;
    let p = find_collision(&mut sim, 3).ok_or_else(|| FigureError::NotShown {
        figure: 5,
        what: "no step of the scene has a penetration pushed out and a bond broken".to_string(),
    })?;
    let step = sim.stick().steps_taken() + 1;
    let plane = plane_of(&sim);
    let hull = hull_of(5, &p.before)?;
    sim.step();
    let next = probe(sim.scene(), sim.stick());
    let marks: Vec<Vec3> = sim.marks().marks.iter().map(|m| plane.at([m.u, m.v])).collect();
    let r = s.chalk.particle_radius_m;
    // frame the tip: the particles within 6 r of the board at the start of phase 3
    let near: Vec<Vec3> = p.before.iter().copied().filter(|q| plane.height(q) < 8.0 * r).collect();
    let pw = FIG5_SIZE.0 / 3;
    let ph = FIG5_SIZE.1 - 110;
    // edge-on: along the board's v axis, the board's normal up the picture
    let camera = Camera::framing(plane.v, plane.n, &near, pw, ph, 20.0);
    let r_px = (r * camera.px_per_m).clamp(2.0, 14.0);
    let broken = flags(p.before.len(), &p.broken);
    let pushed = flags(p.before.len(), &p.pushed);
    let red = flags(p.before.len(), &p.through);
    let receded = flags(p.before.len(), &next.receded);
    let colour = |panel: usize, i: usize| -> Rgb {
        match panel {
            0 if red[i] => RED,
            1 if broken[i] => GREEN,
            1 if pushed[i] => BLUE,
            2 if receded[i] => GREEN,
            _ => BLACK,
        }
    };
    let positions = [&p.before, &p.after, &next.before];
    let labels = [
        "phase 3 begins: penetrations (red)".to_string(),
        format!("phase 3 ends: {} push-out(s), broken (green)", p.corrections),
        "next step: marks made, broken receded 2r".to_string(),
    ];
    let (png, svg) = paint_twice(FIG5_SIZE, true, |pt| {
        title(pt, &format!("Figure 5. The progressive collision-parsing algorithm (step {step} of scenes/figures/collision.toml)"));
        for k in 0..3 {
            let origin = [(k * pw) as f64, 50.0];
            label(&mut Panel::new(pt, origin, (pw, 40)), &labels[k]);
            let panel = &mut Panel::new(pt, [origin[0], origin[1] + 40.0], (pw, ph));
            board_edge(panel, &camera, &plane, &near);
            let style = MeshStyle { fill: [236, 236, 236], alpha: 1.0, edges: None };
            draw::convex_mesh(panel, &camera, positions[k], &hull.faces, &style);
            if k == 2 {
                for m in &marks {
                    panel.disc(camera.project(m).0, r_px * 0.8, GREEN, 0.6);
                }
            }
            let dots: Vec<Dot> = positions[k].iter().enumerate().map(|(i, q)| Dot { at: *q, color: colour(k, i), r_px }).collect();
            draw::particles(panel, &camera, &dots);
        }
        legend(
            pt,
            [20.0, FIG5_SIZE.1 as f64 - 16.0],
            &[
                (RED, "penetration, not yet validated"),
                (BLUE, "invalid penetration, pushed out"),
                (GREEN, "broken bond"),
                (BLACK, "other particles"),
            ],
        );
    });
    let drawn = fig5_drawn(step, &p);
    Ok(Figure {
        number: 5,
        name: "collision",
        paper_caption: FIG5_CAPTION,
        scene: "scenes/figures/collision.toml",
        clauses: FIG5_CLAUSES,
        caption: caption(5, FIG5_CAPTION, &drawn, "scenes/figures/collision.toml", &s.hash(), FIG5_CLAUSES),
        png,
        svg,
    })
}

/// What Figure 5 draws, with its numbers.
fn fig5_drawn(step: u64, p: &Probe) -> String {
    format!(
        "Step {step} of the scene, the first whose phase 3 ([step.evaluate]) both pushes the stick out ([step.pushout], {} correction(s)) and breaks bonds ([step.bond]), seen edge-on to the board (the grey band) and framed on the tip. Left: the particles when phase 3 begins, the {} through the board in red ([contact.through]). Middle: when phase 3 ends, the stick pushed out along the normal; the {} penetrations that did not break in blue, the {} broken bonds in green. Right: phase 2 of the next step ([step.recede], [board.mark]): the broken particles marked the board (green dots) and receded 2r along the axis. The light grey shape is the stick's convex hull, drawn only for legibility, as the paper's wireframe is.",
        p.corrections,
        p.through.len(),
        p.pushed.len(),
        p.broken.len()
    )
}

const FIG5_CAPTION: &str = "The progressive collision-parsing algorithm. Red particles are not-yet-validated penetrations; Blue particles are deemed invalid penetrations, and are moved up to the top of the colliding surface; Green particles are broken bonds.";

const FIG5_CLAUSES: &[&str] =
    &["figures.collision", "step.evaluate", "step.bond", "step.pushout", "step.recede", "board.mark", "contact.through"];

/// The board seen edge-on: a band below its plane under the framed points.
fn board_edge(p: &mut dyn Painter, camera: &Camera, plane: &BoardFrame, framed: &[Vec3]) {
    let (w, h) = p.size();
    let y = framed.iter().map(|q| camera.project(&(q - plane.n * plane.height(q))).0[1]).sum::<f64>() / framed.len().max(1) as f64;
    p.rect([0.0, y], [w as f64, h as f64], [214, 222, 214], 1.0);
    p.polyline(&[[0.0, y], [w as f64, y]], 1.5, [90, 110, 90], 1.0);
}

/// Figure 7's picture.
const FIG7_SIZE: (usize, usize) = (1200, 900);

/// `[figures.displaced]` Figure 7: the displaced chalk surface after the run, particles pushed out
/// (blue) or receded (green) during it. The paper's "recently" is the scene's run: with the
/// paper's values the stick settles within its first steps, so a shorter window shows nothing.
pub(super) fn displaced() -> Result<Figure, FigureError> {
    let s = scene(7, "displaced.toml")?;
    let mut sim = Simulation::new(&s).map_err(|source| FigureError::Run { figure: 7, source })?;
    let total = sim.total_steps();
    let n = sim.field().len();
    let (mut moved, mut receded) = (vec![false; n], vec![false; n]);
    while !sim.done() {
        let p = probe(sim.scene(), sim.stick());
        for &i in &p.pushed {
            moved[i as usize] = true;
        }
        let Some(rec) = sim.step() else { break };
        for &i in &rec.receded {
            receded[i as usize] = true;
        }
    }
    let world = sim.stick().world_positions();
    let plane = plane_of(&sim);
    let r = s.chalk.particle_radius_m;
    let low = world.iter().map(|q| plane.height(q)).fold(f64::INFINITY, f64::min);
    let near: Vec<Vec3> = world.iter().copied().filter(|q| plane.height(q) < low + 12.0 * r).collect();
    let forward = view_from(&plane.u, &plane.v, &plane.n, -120.0, -35.0);
    // the particles' panel below the title and the label, and the camera that frames it
    let panel = (FIG7_SIZE.0, FIG7_SIZE.1 - 110);
    let camera = Camera::framing(forward, plane.n, &near, panel.0, panel.1, 30.0);
    let r_px = (r * camera.px_per_m).clamp(1.5, 10.0);
    let lim = low + 14.0 * r;
    let dots: Vec<Dot> = world
        .iter()
        .enumerate()
        .filter(|(_, q)| plane.height(q) < lim)
        .map(|(i, q)| {
            let color = if receded[i] {
                GREEN
            } else if moved[i] {
                BLUE
            } else if sim.stick().active()[i] {
                BLACK
            } else {
                GREY
            };
            Dot { at: *q, color, r_px }
        })
        .collect();
    let (png, _) = paint_twice(FIG7_SIZE, false, |pt| {
        title(pt, "Figure 7. Displacement of the chalk surface");
        label(
            &mut Panel::new(pt, [0.0, 50.0], (FIG7_SIZE.0, 40)),
            &format!(
                "the tip after {} steps of {} s, f_bond = {} N, seen from the board's side",
                total, s.run.timestep_s, s.chalk.bond_force_n
            ),
        );
        draw::particles(&mut Panel::new(pt, [0.0, 90.0], panel), &camera, &dots);
        legend(
            pt,
            [20.0, FIG7_SIZE.1 as f64 - 16.0],
            &[(BLUE, "pushed out during the run"), (GREEN, "receded during the run"), (BLACK, "other")],
        );
    });
    let (n_moved, n_receded) = (moved.iter().filter(|m| **m).count(), receded.iter().filter(|m| **m).count());
    let drawn = format!(
        "The stick's tip after the scene's {total} steps ({} reading, f_bond = {} N, timestep {} s: the paper's values of section 5), seen from the board's side, particles within {} particle radii of the lowest drawn. Blue: the {n_moved} particles that were penetrations pushed out of the board ([step.pushout]) at some step of the run (the whole run is the paper's \"recently\": with these values the stick settles within its first steps); green: the {n_receded} that receded ([step.recede]), 2r into the body; black: the rest. {} marks in all.",
        s.run.reading.as_str(),
        s.chalk.bond_force_n,
        s.run.timestep_s,
        14,
        sim.summary().marks
    );
    Ok(Figure {
        number: 7,
        name: "displaced",
        paper_caption: FIG7_CAPTION,
        scene: "scenes/figures/displaced.toml",
        clauses: FIG7_CLAUSES,
        caption: caption(7, FIG7_CAPTION, &drawn, "scenes/figures/displaced.toml", &s.hash(), FIG7_CLAUSES),
        png,
        svg: None,
    })
}

const FIG7_CAPTION: &str = "Displacement of the chalk surface. Blue and green particles are recently either moved or receeded.";

const FIG7_CLAUSES: &[&str] = &["figures.displaced", "step.pushout", "step.recede", "render.visibility"];

/// `[figures.final]` Figure 8: the built-in scene's stick on the board after its last step
/// (`[render.output]`).
pub(super) fn final_rendering() -> Result<Figure, FigureError> {
    let s = crate::write::builtin();
    let mut sim = Simulation::new(&s).map_err(|source| FigureError::Run { figure: 8, source })?;
    while sim.step().is_some() {}
    let png = super::stick::stick_on_board(&sim).map_err(|source| FigureError::Hull { figure: 8, source })?;
    let drawn = format!(
        "The built-in scene ([scene.builtin]: the hand writes \"{}\" in the wear reading) after its {} steps: the chalk laid on the board, exactly as board.png shows it ([board.deposit]), on the board plane; the worn stick's mesh, the exact convex hull of its {} particles ([output.mesh]), shaded, with its shadow. This is render.png of `chalk run --render` ([render.output]).",
        crate::write::BUILTIN_TEXT,
        sim.summary().steps,
        sim.summary().particles
    );
    Ok(Figure {
        number: 8,
        name: "final",
        paper_caption: "The final rendering.",
        scene: "the built-in scene",
        clauses: FIG8_CLAUSES,
        caption: caption(8, "The final rendering.", &drawn, "the built-in scene (chalk default-scene)", &s.hash(), FIG8_CLAUSES),
        png,
        svg: None,
    })
}

const FIG8_CLAUSES: &[&str] = &["figures.final", "output.render", "output.mesh", "board.deposit", "scene.builtin"];
