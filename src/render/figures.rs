//! `[figures.scenes]` the paper's Figures 2 to 8 regenerated from the model, each from a named
//! scene (`scenes/figures/`, embedded here, or the built-in scene), with a caption naming the
//! scene and the clauses the figure shows. The figures of particle fields (2, 3, 4, 6) need no
//! run; Figures 5, 7 and 8 run their scene (`super::collision`), with the helpers here.

use crate::geom::Exact;
use crate::geom::{HullError, convex_hull};
use crate::model::Raster;
use crate::model::Stick;
use crate::model::{ParticleKind, generate};
use crate::model::{Reading, Scene, SceneErrors, ValidScene};
use crate::num::vec::Vec3;
use crate::sim::RunError;

use super::camera::{Camera, view_from};
use super::draw::{self, Dot, MeshStyle};
use super::layout::{BLACK, GREY, INK, LIGHT, Panel, RED, WHITE, label, legend, title};
use super::paint::{Canvas, Painter, Svg};

/// One regenerated figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// The paper's figure number, 2 to 8.
    pub number: u32,
    /// Short name (`figure-N` files carry the number; this says what it is).
    pub name: &'static str,
    /// The paper's caption.
    pub paper_caption: &'static str,
    /// The scene it is made from: a path under `scenes/`, or `the built-in scene`.
    pub scene: &'static str,
    /// The clauses it shows.
    pub clauses: &'static [&'static str],
    /// The picture.
    pub png: Raster,
    /// The same picture as SVG, for the figures with few enough elements.
    pub svg: Option<String>,
    /// The caption file's text: what is drawn, the scene and its hash, the clauses, the numbers.
    pub caption: String,
}

/// Why a figure could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FigureError {
    /// A figure's scene does not parse or validate.
    #[error("the scene of figure {figure}: {source}")]
    Scene {
        /// Figure number.
        figure: u32,
        /// The errors.
        source: SceneErrors,
    },
    /// A figure's scene cannot be run.
    #[error("the scene of figure {figure}: {source}")]
    Run {
        /// Figure number.
        figure: u32,
        /// Why.
        source: RunError,
    },
    /// A hull failed.
    #[error("the hull of figure {figure}: {source}")]
    Hull {
        /// Figure number.
        figure: u32,
        /// Why.
        source: HullError,
    },
    /// The scene never shows what the figure needs.
    #[error("figure {figure}: {what}")]
    NotShown {
        /// Figure number.
        figure: u32,
        /// What was not found.
        what: String,
    },
    /// No such figure.
    #[error("the paper has figures 2 to 8 that chalk regenerates; got {0}")]
    Unknown(u32),
}

/// The scenes of the figures, by file name under `scenes/figures/`.
pub const SCENES: &[(&str, &str)] = &[
    ("cylinder.toml", include_str!("../../scenes/figures/cylinder.toml")),
    ("uniform.toml", include_str!("../../scenes/figures/uniform.toml")),
    ("tip-rings.toml", include_str!("../../scenes/figures/tip-rings.toml")),
    ("collision.toml", include_str!("../../scenes/figures/collision.toml")),
    ("hull.toml", include_str!("../../scenes/figures/hull.toml")),
    ("displaced.toml", include_str!("../../scenes/figures/displaced.toml")),
];

/// The figure numbers chalk regenerates.
pub const NUMBERS: [u32; 7] = [2, 3, 4, 5, 6, 7, 8];

/// The embedded scene `file` of figure `figure`.
pub(super) fn scene(figure: u32, file: &str) -> Result<ValidScene, FigureError> {
    let text = SCENES.iter().find(|(n, _)| *n == file).map(|(_, t)| *t).ok_or(FigureError::Unknown(figure))?;
    Scene::from_toml_str(text).map_err(|source| FigureError::Scene { figure, source })
}

/// `[figures.scenes]` the figures of particle fields, which need no run: 2, 3, 4 and 6 (None
/// for another number; [`super::figure`] gives every figure).
pub(super) fn field_figure(n: u32) -> Option<Result<Figure, FigureError>> {
    Some(match n {
        2 => cylinder(),
        3 => uniform(),
        4 => tip_rings(),
        6 => hull_progress(),
        _ => return None,
    })
}

/// The world positions of a scene's field as placed (`[place.transform]`), and the field's kinds.
pub(super) fn placed(scene: &ValidScene, reading: Reading) -> (Vec<Vec3>, Vec<ParticleKind>) {
    let scene = scene.with_reading(reading);
    let field = generate(&scene.chalk, reading, scene.run.seed);
    let stick = Stick::new(&scene, &field);
    (stick.world_positions(), field.kind)
}

/// The exact hull of world points.
pub(super) fn hull_of(figure: u32, points: &[Vec3]) -> Result<crate::geom::Hull, FigureError> {
    let pts: Vec<Vec3> = points.to_vec();
    convex_hull::<Exact>(&pts).map_err(|source| FigureError::Hull { figure, source })
}

/// The world frame's axes.
pub(super) fn axes() -> (Vec3, Vec3, Vec3) {
    (Vec3::x(), Vec3::y(), Vec3::z())
}

/// The caption file: the paper's caption, what is drawn, the scene, its hash and the clauses.
pub(super) fn caption(number: u32, paper: &str, drawn: &str, scene: &str, hash: &str, clauses: &[&str]) -> String {
    let cited: Vec<String> = clauses.iter().map(|c| format!("[{c}]")).collect();
    format!(
        "Figure {number}. {paper}\n\n{drawn}\n\nScene: {scene} (scene hash {hash}).\nClauses: {}.\nRegenerated by `chalk figures` ([figures.scenes]).\n",
        cited.join(" ")
    )
}

/// Paint with `paint` on a raster of `size` and, if `svg`, on an SVG of the same size.
pub(super) fn paint_twice(size: (usize, usize), svg: bool, paint: impl Fn(&mut dyn Painter)) -> (Raster, Option<String>) {
    let mut canvas = Canvas::new(size.0, size.1, WHITE);
    paint(&mut canvas);
    let svg = svg.then(|| {
        let mut s = Svg::new(size.0, size.1, WHITE);
        paint(&mut s);
        s.finish()
    });
    (canvas.into_raster(), svg)
}

/// Figure 2's picture.
const FIG2_SIZE: (usize, usize) = (900, 1000);

/// `[figures.cylinder]` Figure 2: the 10,000-particle uniform cylinder, hull vertices red.
fn cylinder() -> Result<Figure, FigureError> {
    let s = scene(2, "cylinder.toml")?;
    let (world, _) = placed(&s, s.run.reading);
    let hull = hull_of(2, &world)?;
    let on_hull = flags(world.len(), &hull.vertices());
    let (x, y, z) = axes();
    let camera = Camera::framing(view_from(&x, &y, &z, -35.0, 22.0), z, &world, FIG2_SIZE.0, FIG2_SIZE.1 - 60, 50.0);
    let dots: Vec<Dot> = world
        .iter()
        .zip(&on_hull)
        .map(|(p, &h)| if h { Dot { at: *p, color: RED, r_px: 2.6 } } else { Dot { at: *p, color: BLACK, r_px: 1.4 } })
        .collect();
    let mut canvas = Canvas::new(FIG2_SIZE.0, FIG2_SIZE.1, WHITE);
    title(&mut canvas, "Figure 2. 10,000 particle cylinder");
    {
        let mut panel = Panel::new(&mut canvas, [0.0, 60.0], (FIG2_SIZE.0, FIG2_SIZE.1 - 60));
        draw::particles(&mut panel, &camera, &dots);
    }
    let n_hull = hull.vertices().len();
    legend(&mut canvas, [20.0, FIG2_SIZE.1 as f64 - 16.0], &[(RED, "on the convex hull"), (BLACK, "inside")]);
    let drawn = format!(
        "The {} particles of the uniform field in the stick's volume (physical reading of [particles.uniform]: uniform in the disc, uniform along the axis), drawn as discs farthest first. Red: the {n_hull} vertices of their exact convex hull ([hull.algorithm]), the paper's \"surface\" particles; black: the others.",
        world.len()
    );
    Ok(Figure {
        number: 2,
        name: "cylinder",
        paper_caption: "10,000 particle cylinder",
        scene: "scenes/figures/cylinder.toml",
        clauses: FIG2_CLAUSES,
        caption: caption(2, "10,000 particle cylinder", &drawn, "scenes/figures/cylinder.toml", &s.hash(), FIG2_CLAUSES),
        png: canvas.into_raster(),
        svg: None,
    })
}

const FIG2_CLAUSES: &[&str] = &["figures.cylinder", "particles.uniform", "hull.algorithm", "render.visibility"];

/// A flag per particle, set for the ids in `ids`.
pub(super) fn flags(n: usize, ids: &[u32]) -> Vec<bool> {
    let mut f = vec![false; n];
    for &i in ids {
        f[i as usize] = true;
    }
    f
}

/// Figure 3's picture: two readings side by side, a side view over an end view.
const FIG3_SIZE: (usize, usize) = (1200, 1000);

/// `[figures.uniform]` Figure 3: the uniform generation in both readings, placed in the world.
fn uniform() -> Result<Figure, FigureError> {
    let s = scene(3, "uniform.toml")?;
    let axis = s.chalk.axis.vec3();
    let (_, e2) = crate::num::vec::orthonormal_basis(&axis);
    let (x, y, z) = axes();
    let mut canvas = Canvas::new(FIG3_SIZE.0, FIG3_SIZE.1, WHITE);
    title(&mut canvas, "Figure 3. 3-D Particle Generation");
    let formula = "x, y = Rand[-r, r] where x^2 + y^2 = 1; z = Rand[-L/2, L/2]; store (t (x, y, z) + c)";
    super::paint::text(&mut canvas, formula, [16.0, 56.0], super::layout::LABEL_PX, INK, super::paint::Anchor::Left);
    let (pw, ph) = (FIG3_SIZE.0 / 2, (FIG3_SIZE.1 - 90) / 2);
    let readings = [(Reading::Literal, "literal: on the circle of radius R"), (Reading::Physical, "physical: in the disc of radius R - r")];
    let mut counts = Vec::new();
    for (col, (reading, what)) in readings.iter().enumerate() {
        let (world, _) = placed(&s, *reading);
        let dots: Vec<Dot> = world.iter().map(|p| Dot { at: *p, color: BLACK, r_px: 1.6 }).collect();
        let views = [(view_from(&x, &y, &z, -90.0, 10.0), z, "side view"), (-axis, e2, "end view")];
        for (row, (forward, up, name)) in views.iter().enumerate() {
            let origin = [(col * pw) as f64, 70.0 + (row * ph) as f64];
            label(&mut Panel::new(&mut canvas, origin, (pw, 40)), &format!("{what}: {name}"));
            let camera = Camera::framing(*forward, *up, &world, pw, ph - 40, 30.0);
            draw::particles(&mut Panel::new(&mut canvas, [origin[0], origin[1] + 40.0], (pw, ph - 40)), &camera, &dots);
        }
        counts.push(world.len());
    }
    let drawn = format!(
        "The scene's {} particles generated by [particles.uniform] in each reading and placed by [place.transform] (t the rotation taking the body z axis to the scene's axis, c the centre). Left, the literal reading: x and y drawn in [-R, R) and scaled onto the circle, so every particle lies on the lateral surface; right, the physical reading: x and y uniform in the disc (rejection from the square), z uniform along the axis. Top: seen from the side; bottom: seen along the axis.",
        counts[0]
    );
    Ok(Figure {
        number: 3,
        name: "uniform",
        paper_caption: "3-D Particle Generation",
        scene: "scenes/figures/uniform.toml",
        clauses: FIG3_CLAUSES,
        caption: caption(3, "3-D Particle Generation", &drawn, "scenes/figures/uniform.toml", &s.hash(), FIG3_CLAUSES),
        png: canvas.into_raster(),
        svg: None,
    })
}

const FIG3_CLAUSES: &[&str] = &["figures.uniform", "particles.uniform", "place.transform", "rng.splitmix64"];

/// Figure 4's picture.
const FIG4_SIZE: (usize, usize) = (1000, 900);

/// `[figures.tip-rings]` Figure 4: the tip-and-rings field, ring particles red.
fn tip_rings() -> Result<Figure, FigureError> {
    let s = scene(4, "tip-rings.toml")?;
    let (world, kinds) = placed(&s, s.run.reading);
    let hull = hull_of(4, &world)?;
    let (x, y, z) = axes();
    let camera = Camera::framing(view_from(&x, &y, &z, -30.0, -28.0), z, &world, FIG4_SIZE.0, FIG4_SIZE.1 - 60, 50.0);
    let dots: Vec<Dot> = world
        .iter()
        .zip(&kinds)
        .map(|(p, k)| Dot { at: *p, color: if *k == ParticleKind::Ring { RED } else { BLACK }, r_px: 3.2 })
        .collect();
    let rings = kinds.iter().filter(|k| **k == ParticleKind::Ring).count();
    let (png, svg) = paint_twice(FIG4_SIZE, true, |p| fig4_paint(p, &camera, &world, &hull.faces, &dots));
    let drawn = format!(
        "The {} particles of the tip-and-rings field ([particles.tip-rings]): {} on the square grid of the tip disc (black) and {rings} on {} evenly spaced rings of {} points (red), seen from below the tip. Every particle takes part in contact ([particles.surface]). The grey wireframe is the field's exact convex hull, drawn only to make the shape legible, as the paper's figures do.",
        world.len(),
        world.len() - rings,
        rings / s.chalk.sides as usize,
        s.chalk.sides
    );
    Ok(Figure {
        number: 4,
        name: "tip-rings",
        paper_caption: "1,000 particle approximation",
        scene: "scenes/figures/tip-rings.toml",
        clauses: FIG4_CLAUSES,
        caption: caption(4, "1,000 particle approximation", &drawn, "scenes/figures/tip-rings.toml", &s.hash(), FIG4_CLAUSES),
        png,
        svg,
    })
}

const FIG4_CLAUSES: &[&str] = &["figures.tip-rings", "particles.tip-rings", "particles.surface", "render.visibility"];

fn fig4_paint(p: &mut dyn Painter, camera: &Camera, world: &[Vec3], faces: &[[u32; 3]], dots: &[Dot]) {
    title(p, &format!("Figure 4. {} particle approximation", dots.len()));
    let (w, h) = p.size();
    {
        let mut panel = Panel::new(p, [0.0, 60.0], (w, h - 60));
        let style = MeshStyle { fill: WHITE, alpha: 0.0, edges: Some((LIGHT, 0.8)) };
        draw::convex_mesh(&mut panel, camera, world, faces, &style);
        draw::particles(&mut panel, camera, dots);
    }
    legend(p, [20.0, h as f64 - 16.0], &[(RED, "ring (edge) particles"), (BLACK, "tip grid particles")]);
}

/// Figure 6's picture: four panels in a row.
const FIG6_SIZE: (usize, usize) = (1600, 560);

/// `[figures.hull]` the iterations Figure 6 shows: the tetrahedron (0), the following
/// iteration, and iterations 16 and 35.
pub const HULL_ITERATIONS: [usize; 4] = [0, 1, 16, 35];

/// `[figures.hull]` Figure 6: the hull of the first `4 + k` particles (creation order) after
/// iteration k. The hull of a point set is unique, so this is the paper's incremental hull after
/// it has visited k points beyond the tetrahedron in that order, whichever order our builder
/// inserts them in ([hull.algorithm]'s farthest-first outside sets give the same hull).
fn hull_progress() -> Result<Figure, FigureError> {
    let s = scene(6, "hull.toml")?;
    let (world, _) = placed(&s, s.run.reading);
    let (x, y, z) = axes();
    let pw = FIG6_SIZE.0 / HULL_ITERATIONS.len();
    let ph = FIG6_SIZE.1 - 100;
    let camera = Camera::framing(view_from(&x, &y, &z, -35.0, 22.0), z, &world, pw, ph, 30.0);
    let mut hulls = Vec::new();
    for &k in &HULL_ITERATIONS {
        hulls.push(hull_of(6, &world[..4 + k])?);
    }
    let (png, svg) = paint_twice(FIG6_SIZE, true, |p| {
        title(p, "Figure 6. The progressive succession of the convex hull algorithm");
        for (j, (&k, hull)) in HULL_ITERATIONS.iter().zip(&hulls).enumerate() {
            let origin = [(j * pw) as f64, 50.0];
            let name = if k == 0 { "the tetrahedron".to_string() } else { format!("iteration {k}") };
            label(&mut Panel::new(p, origin, (pw, 40)), &name);
            fig6_panel(&mut Panel::new(p, [origin[0], origin[1] + 40.0], (pw, ph)), &camera, &world, 4 + k, hull);
        }
        legend(
            p,
            [20.0, FIG6_SIZE.1 as f64 - 16.0],
            &[
                (RED, "hull vertex"),
                (BLACK, "inserted, inside"),
                (super::layout::BLUE, "inserted this iteration"),
                (GREY, "not yet visited"),
            ],
        );
    });
    let drawn = format!(
        "The hull of the first 4 + k of the scene's {} particles (creation order, [particles.order]) for k = 0 (the tetrahedron of the first four), 1, 16 and 35, with the exact kernel: front faces shaded and outlined, back edges light. Red: the hull's vertices; black: visited particles inside; blue ring: the particle visited in that iteration; grey: particles not yet visited. The paper's builder visits the points in order; ours takes each face's farthest outside point first, and the hull of a set is unique, so the pictures are the paper's algorithm's states.",
        world.len()
    );
    Ok(Figure {
        number: 6,
        name: "hull",
        paper_caption: "The progressive succession of the convex hull algorithm.",
        scene: "scenes/figures/hull.toml",
        clauses: FIG6_CLAUSES,
        caption: caption(
            6,
            "The progressive succession of the convex hull algorithm.",
            &drawn,
            "scenes/figures/hull.toml",
            &s.hash(),
            FIG6_CLAUSES,
        ),
        png,
        svg,
    })
}

const FIG6_CLAUSES: &[&str] = &["figures.hull", "hull.algorithm", "hull.canonical", "particles.order", "render.visibility"];

fn fig6_panel(p: &mut dyn Painter, camera: &Camera, world: &[Vec3], visited: usize, hull: &crate::geom::Hull) {
    let back = MeshStyle { fill: WHITE, alpha: 0.0, edges: Some((LIGHT, 1.0)) };
    let reversed: Vec<[u32; 3]> = hull.faces.iter().map(|f| [f[0], f[2], f[1]]).collect();
    draw::convex_mesh(p, camera, world, &reversed, &back);
    let on_hull = flags(world.len(), &hull.vertices());
    let dots: Vec<Dot> = world
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let (color, r_px) = if i >= visited {
                (GREY, 2.5)
            } else if on_hull[i] {
                (RED, 4.5)
            } else {
                (BLACK, 3.5)
            };
            Dot { at: *q, color, r_px }
        })
        .collect();
    draw::particles(p, camera, &dots);
    let front = MeshStyle { fill: [200, 214, 236], alpha: 0.35, edges: Some((INK, 1.2)) };
    draw::convex_mesh(p, camera, world, &hull.faces, &front);
    for d in dots.iter().filter(|d| d.color == RED) {
        p.disc(camera.project(&d.at).0, d.r_px, RED, 1.0);
    }
    if visited > 4 {
        let c = camera.project(&world[visited - 1]).0;
        p.polyline(&ring(c, 8.0), 2.0, super::layout::BLUE, 1.0);
    }
}

/// A circle of radius `r` around `c` as a closed polyline.
pub(super) fn ring(c: super::paint::Px, r: f64) -> Vec<super::paint::Px> {
    (0..=32)
        .map(|k| {
            let t = std::f64::consts::TAU * f64::from(k) / 32.0;
            [c[0] + r * core_math::cos(t), c[1] + r * core_math::sin(t)]
        })
        .collect()
}
