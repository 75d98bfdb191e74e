//! The renderer's own tests (`spec/pictures.md`): the camera, the painters, the stick on its
//! board and the paper's figures, from inside the crate (the command line's pictures are
//! tested in `tests/it/pictures.rs`).
// Checks worked out independently may use nalgebra's own reductions ([num.arith] forbids them
// in the crate's code).
#![allow(clippy::disallowed_methods)]

use super::camera::{Camera, view_from};
use super::draw::{self, Dot, MeshStyle};
use super::figures;
use super::paint::{Canvas, Painter, Svg};
use crate::model::{Raster, Scene, ValidScene};
use crate::num::vec::Vec3;
use crate::sim::Simulation;

/// A scene from TOML, valid.
fn scene(text: &str) -> ValidScene {
    Scene::from_toml_str(text).expect("a valid scene")
}

fn px(r: &Raster, x: usize, y: usize) -> [u8; 3] {
    let i = (y * r.width + x) * 3;
    [r.rgb[i], r.rgb[i + 1], r.rgb[i + 2]]
}

/// A small stick that hovers above the board for a few steps: no marks, a plain board.
const HOVER: &str = "[chalk]\nradius_m = 0.005\nlength_m = 0.03\nparticle_radius_m = 0.0005\nsides = 16\ntip_spacing_m = 0.001\nring_spacing_m = 0.001\ncenter_m = [0.0, 0.0, 0.03]\naxis = [0.5, 0.0, -0.8660254037844386]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\ntimestep_s = 0.002\nduration_s = 0.01\n";

/// `[render.camera]`: a framing puts every framed point inside the margin, at the largest scale
/// that fits, and unprojecting a pixel gives back the point that projects onto it.
#[test]
fn camera_frames_points_inside_the_margin() {
    let pts = [Vec3::new(-0.01, 0.0, 0.0), Vec3::new(0.02, 0.005, 0.0), Vec3::new(0.0, -0.01, 0.003)];
    let (x, y, z) = (Vec3::x(), Vec3::y(), Vec3::z());
    let cam = Camera::framing(view_from(&x, &y, &z, 0.0, 90.0), y, &pts, 400, 300, 20.0);
    let mut touches = 0;
    for p in &pts {
        let (q, _) = cam.project(p);
        assert!(q[0] >= 20.0 - 1e-9 && q[0] <= 380.0 + 1e-9 && q[1] >= 20.0 - 1e-9 && q[1] <= 280.0 + 1e-9, "{q:?}");
        if (q[0] - 20.0).abs() < 1e-6 || (q[0] - 380.0).abs() < 1e-6 || (q[1] - 20.0).abs() < 1e-6 || (q[1] - 280.0).abs() < 1e-6 {
            touches += 1;
        }
        let back = cam.unproject(q);
        let (q2, _) = cam.project(&back);
        assert!((q2[0] - q[0]).abs() < 1e-9 && (q2[1] - q[1]).abs() < 1e-9);
    }
    assert!(touches >= 2, "the largest scale that fits touches the margin on two sides: {touches}");
    // seen from above (+z), +x is to the right
    assert!(cam.project(&pts[1]).0[0] > cam.project(&pts[0]).0[0]);
}

/// `[render.visibility]` `[render.raster]`: a cube seen along -z shows exactly its top face's
/// square (back faces culled, inside pixels the shaded fill, outside the background); the nearer
/// of two overlapping discs is the one seen, whatever order they come in.
#[test]
fn convex_mesh_and_discs_are_seen_as_they_should_be() {
    let pts: Vec<Vec3> = (0..8).map(|i: u32| Vec3::new(f64::from(i & 1), f64::from((i >> 1) & 1), f64::from((i >> 2) & 1))).collect();
    let h = crate::geom::convex_hull::<crate::geom::Exact>(&pts).unwrap();
    let cam = Camera::framing(-Vec3::z(), Vec3::y(), &pts, 100, 100, 10.0);
    let mut c = Canvas::new(100, 100, [0, 0, 0]);
    draw::convex_mesh(&mut c, &cam, &pts, &h.faces, &MeshStyle { fill: [200, 200, 200], alpha: 1.0, edges: None });
    let r = c.into_raster();
    for y in 0..100 {
        for x in 0..100 {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let inside = cx > 11.0 && cx < 89.0 && cy > 11.0 && cy < 89.0;
            let outside = !(9.0..=91.0).contains(&cx) || !(9.0..=91.0).contains(&cy);
            let v = px(&r, x, y);
            if inside {
                assert!(v[0] > 80 && v[0] == v[1] && v[1] == v[2], "({x}, {y}) inside the top face: {v:?}");
            }
            if outside {
                assert_eq!(v, [0, 0, 0], "({x}, {y}) off the cube");
            }
        }
    }
    // discs: the near one (smaller depth) wins wherever they overlap, in either order
    let cam = Camera::framing(-Vec3::z(), Vec3::y(), &[Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0)], 100, 100, 0.0);
    let near = Dot { at: Vec3::new(0.0, 0.0, 1.0), color: [255, 0, 0], r_px: 10.0 };
    let far = Dot { at: Vec3::new(0.1, 0.0, 0.0), color: [0, 0, 255], r_px: 10.0 };
    for dots in [[near, far], [far, near]] {
        let mut c = Canvas::new(100, 100, [0, 0, 0]);
        draw::particles(&mut c, &cam, &dots);
        let r = c.into_raster();
        assert_eq!(px(&r, 51, 50), [255, 0, 0]);
    }
}

/// `[render.raster]`: one painting gives a raster and an SVG of the same primitives; the SVG
/// references nothing outside itself, and a clipped panel draws nothing outside its rectangle.
#[test]
fn raster_and_svg_paint_the_same_and_panels_clip() {
    let paint = |p: &mut dyn Painter| {
        p.disc([50.0, 50.0], 10.0, [255, 0, 0], 1.0);
        p.polyline(&[[0.0, 0.0], [99.0, 99.0]], 2.0, [0, 255, 0], 1.0);
        super::paint::text(p, "Fig 5", [10.0, 90.0], 12.0, [0, 0, 255], super::paint::Anchor::Left);
    };
    let mut c = Canvas::new(100, 100, [255, 255, 255]);
    paint(&mut c);
    let mut s = Svg::new(100, 100, [255, 255, 255]);
    paint(&mut s);
    let svg = s.finish();
    assert_eq!(svg.matches("<circle").count(), 1);
    assert!(svg.matches("<polyline").count() > 3, "the line and the label's strokes");
    assert!(!svg.contains("href"), "nothing linked");
    let r = c.into_raster();
    assert_eq!(px(&r, 45, 50), [255, 0, 0]);
    let mut c = Canvas::new(100, 100, [255, 255, 255]);
    {
        let mut panel = super::layout::Panel::new(&mut c, [0.0, 0.0], (50, 100));
        panel.rect([0.0, 0.0], [100.0, 100.0], [0, 0, 0], 1.0);
    }
    let r = c.into_raster();
    assert_eq!(px(&r, 25, 50), [0, 0, 0]);
    assert_eq!(px(&r, 75, 50), [255, 255, 255], "clipped to the panel");
}

fn is_chalk(v: [u8; 3]) -> bool {
    // the stick's colour shaded: bright and grey; the board is dark green, the shadow darker
    v.iter().all(|&c| c > 90) && v[0].abs_diff(v[2]) < 40
}

/// `[render.output]`: the stick on the board: chalk-coloured pixels where the stick's particles
/// project, the board's colour far from them, the same bytes twice.
#[test]
fn stick_on_board_shows_the_stick_where_it_is() {
    let s = scene(HOVER);
    let mut sim = Simulation::new(&s).unwrap();
    while sim.step().is_some() {}
    let r = super::stick_on_board(&sim).unwrap();
    assert_eq!((r.width, r.height), super::stick::RENDER_SIZE);
    assert_eq!(r.rgb, super::stick_on_board(&sim).unwrap().rgb, "deterministic");
    // the camera, built again from the clause's numbers, and the stick's particles projected
    let world = sim.stick().world_positions();
    let plane = super::stick::board_plane(&sim);
    let image = super::stick::board_image(&sim);
    let lo = image.origin_uv;
    let hi = [lo[0] + image.width as f64 * image.m_per_px, lo[1] + image.height as f64 * image.m_per_px];
    let hull = figures::hull_of(8, &world).unwrap();
    let mut frame: Vec<Vec3> = hull.vertices().iter().map(|&i| world[i as usize]).collect();
    frame.extend([plane.at(lo), plane.at(hi), plane.at([lo[0], hi[1]]), plane.at([hi[0], lo[1]])]);
    let fwd = view_from(&plane.u, &plane.v, &plane.n, -60.0, 55.0);
    let cam = Camera::framing(fwd, plane.v, &frame, 1280, 800, 40.0);
    let proj: Vec<[f64; 2]> = world.iter().map(|p| cam.project(p).0).collect();
    let (mut bx0, mut by0, mut bx1, mut by1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for q in &proj {
        (bx0, by0, bx1, by1) = (bx0.min(q[0]), by0.min(q[1]), bx1.max(q[0]), by1.max(q[1]));
    }
    // the stick's axis midpoint is inside the hull: its pixel is chalk
    let mid = cam.project(&sim.stick().center).0;
    assert!(is_chalk(px(&r, mid[0] as usize, mid[1] as usize)), "{:?} at the stick's centre", px(&r, mid[0] as usize, mid[1] as usize));
    let mut chalk_px = 0;
    for y in 0..r.height - 60 {
        for x in 0..r.width {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let far = cx < bx0 - 20.0 || cx > bx1 + 20.0 || cy < by0 - 20.0 || cy > by1 + 20.0;
            if is_chalk(px(&r, x, y)) {
                assert!(!far, "chalk colour at ({x}, {y}), far from the stick");
                chalk_px += 1;
            }
        }
    }
    assert!(chalk_px > 2000, "the stick covers pixels: {chalk_px}");
    assert!(!is_chalk(px(&r, 2, 2)));
}

/// `[figures.scenes]` `[figures.cylinder]` `[figures.uniform]` `[figures.tip-rings]`
/// `[figures.collision]` `[figures.hull]` `[figures.displaced]` `[figures.final]`: every figure
/// is made, twice the same bytes; its caption names its scene, the scene's hash and its clauses
/// (its own first); what it draws is in its pixels (the paper's colours) and in its caption's
/// numbers.
#[test]
fn every_figure_is_deterministic_and_captioned() {
    let red = |r: &Raster| r.rgb.chunks(3).filter(|c| c[0] > 180 && c[1] < 80 && c[2] < 80).count();
    let blue = |r: &Raster| r.rgb.chunks(3).filter(|c| c[2] > 180 && c[0] < 80).count();
    let green = |r: &Raster| r.rgb.chunks(3).filter(|c| c[1] > 130 && c[0] < 60 && c[2] < 100).count();
    for n in figures::NUMBERS {
        let a = super::figure(n).unwrap();
        let b = super::figure(n).unwrap();
        assert_eq!(a.png.rgb, b.png.rgb, "figure {n} is deterministic");
        assert_eq!(a.svg, b.svg);
        assert_eq!(a.caption, b.caption);
        assert_eq!(a.number, n);
        assert!(a.caption.starts_with(&format!("Figure {n}. {}", a.paper_caption)), "{}", a.caption);
        assert!(a.caption.contains(a.scene.trim_start_matches("the ")) || a.scene == "the built-in scene");
        for c in a.clauses {
            assert!(a.caption.contains(&format!("[{c}]")), "figure {n}'s caption cites [{c}]");
        }
        assert!(a.clauses[0].starts_with("figures."), "figure {n} cites its own clause first");
        if let Some(svg) = &a.svg {
            assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
        }
        let scene_hash = a.caption.split("scene hash ").nth(1).unwrap().split(')').next().unwrap();
        assert_eq!(scene_hash.len(), 64, "figure {n}");
        match n {
            2 => {
                let s = figures::scene(2, "cylinder.toml").unwrap();
                assert_eq!(scene_hash, s.hash());
                let (world, _) = figures::placed(&s, s.run.reading);
                assert_eq!(world.len(), 10_000);
                let hv = figures::hull_of(2, &world).unwrap().vertices().len();
                assert!(a.caption.contains(&format!("the {hv} vertices")), "{}", a.caption);
                assert!(red(&a.png) > 200, "red hull vertices drawn");
            }
            4 => {
                assert!(red(&a.png) > 200, "red ring particles drawn");
                assert!(a.caption.contains("on the square grid of the tip disc"));
            }
            5 => {
                // all three of the paper's colours, and the numbers say phase 3 did all three
                assert!(red(&a.png) > 100 && blue(&a.png) > 100 && green(&a.png) > 100);
                let num = |after: &str| a.caption.split(after).nth(1).unwrap().split_whitespace().next().unwrap().parse::<usize>().unwrap();
                assert!(num("Left: the particles when phase 3 begins, the ") >= 3);
                assert!(num("Middle: when phase 3 ends, the stick pushed out along the normal; the ") > 0);
            }
            6 => {
                assert_eq!(figures::HULL_ITERATIONS, [0, 1, 16, 35]);
                assert!(a.svg.as_ref().unwrap().matches("<polygon").count() > 4 * 4);
            }
            7 => assert!(blue(&a.png) > 100 && green(&a.png) > 0, "pushed out and receded particles"),
            8 => assert_eq!(scene_hash, crate::write::builtin().hash()),
            _ => {}
        }
    }
    assert!(super::figure(9).is_err() && super::figure(1).is_err());
}

/// `[render.output]`: render.png of `scenes/writing.toml` shows its marks (in an inset: the stick
/// slides metres away from them) as well as the stick.
#[test]
fn render_of_the_writing_scene_shows_its_marks() {
    let s = scene(include_str!("../../scenes/writing.toml"));
    let mut sim = Simulation::new(&s).unwrap();
    while sim.step().is_some() {}
    assert!(sim.summary().marks > 0);
    let r = super::stick_on_board(&sim).unwrap();
    let marks = r.rgb.chunks(3).filter(|c| *c == super::stick::MARK_RGB).count();
    assert!(marks >= sim.summary().marks as usize, "{marks} mark pixels");
    assert!(r.rgb.chunks(3).filter(|c| is_chalk([c[0], c[1], c[2]])).count() > 2000, "the stick");
}
