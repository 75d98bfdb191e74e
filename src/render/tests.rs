//! The renderer's own tests (`spec/pictures.md`): the camera, the painters, the stick on its
//! board and the paper's figures, from inside the crate (the command line's pictures are
//! tested in `tests/it/pictures.rs`).
// Checks worked out independently may use nalgebra's own reductions ([num.arith] forbids them
// in the crate's code).
#![allow(clippy::disallowed_methods)]

use super::camera::{Camera, view_from};
use super::draw::{self, Dot, MeshStyle};
use super::figures;
use super::paint::{Anchor, Canvas, Painter, Px, Rgb, Svg};
use crate::model::{BoardFrame, Raster, Scene, ValidScene};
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

/// What a [`Recorder`] was asked to paint.
#[derive(Debug, Clone, PartialEq)]
enum Call {
    Triangle([Px; 3], Rgb, f64, [bool; 3]),
    Disc(Px, f64, Rgb, f64),
    Polyline(Vec<Px>, f64, Rgb, f64),
    Clip(Option<[Px; 2]>),
}

/// A painter that records its calls, to check what a drawing asks for rather than its pixels.
struct Recorder {
    size: (usize, usize),
    calls: Vec<Call>,
}

impl Recorder {
    fn new(w: usize, h: usize) -> Recorder {
        Recorder { size: (w, h), calls: Vec::new() }
    }

    fn polylines(&self) -> Vec<&Vec<Px>> {
        self.calls.iter().filter_map(|c| if let Call::Polyline(p, ..) = c { Some(p) } else { None }).collect()
    }
}

impl Painter for Recorder {
    fn size(&self) -> (usize, usize) {
        self.size
    }
    fn triangle(&mut self, p: [Px; 3], color: Rgb, alpha: f64, smooth: [bool; 3]) {
        self.calls.push(Call::Triangle(p, color, alpha, smooth));
    }
    fn disc(&mut self, c: Px, r: f64, color: Rgb, alpha: f64) {
        self.calls.push(Call::Disc(c, r, color, alpha));
    }
    fn polyline(&mut self, pts: &[Px], w: f64, color: Rgb, alpha: f64) {
        self.calls.push(Call::Polyline(pts.to_vec(), w, color, alpha));
    }
    fn set_clip(&mut self, clip: Option<[Px; 2]>) {
        self.calls.push(Call::Clip(clip));
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

fn close3(a: Vec3, b: Vec3) -> bool {
    (a - b).norm() < 1e-12
}

/// A camera looking down -z with +x to the right and +y up, 100 px a metre, 200 x 100 px,
/// centred on (1, 2, 3).
fn axis_camera() -> Camera {
    Camera {
        right: Vec3::x(),
        up: Vec3::y(),
        forward: -Vec3::z(),
        center: Vec3::new(1.0, 2.0, 3.0),
        px_per_m: 100.0,
        width: 200,
        height: 100,
    }
}

/// `[render.camera]` the clause's formula by hand: `(W/2 + (p - c).right s, H/2 - (p - c).up s)`
/// and the depth `(p - c).forward`; the centre falls on the picture's middle, y grows down the
/// picture, and a point 2 m along `forward` is 2 m deep. Unprojecting a pixel gives the point
/// on the centre's plane, and a face is seen when its normal points against `forward`.
#[test]
fn camera_projects_known_points_to_known_pixels() {
    let cam = axis_camera();
    assert_eq!(cam.project(&Vec3::new(1.0, 2.0, 3.0)), ([100.0, 50.0], 0.0));
    // (0.5, 0.25, -2) from the centre: 50 px right, 25 px up, 2 m deep
    assert_eq!(cam.project(&Vec3::new(1.5, 2.25, 1.0)), ([150.0, 25.0], 2.0));
    // (-1, -1, 1): 100 px left (the left edge), 100 px down, 1 m in front of the centre
    assert_eq!(cam.project(&Vec3::new(0.0, 1.0, 4.0)), ([0.0, 150.0], -1.0));
    assert_eq!(cam.unproject([150.0, 25.0]), Vec3::new(1.5, 2.25, 3.0));
    assert_eq!(cam.unproject([0.0, 100.0]), Vec3::new(0.0, 1.5, 3.0));
    assert!(cam.faces(&Vec3::z()), "a normal toward the eye");
    assert!(!cam.faces(&-Vec3::z()) && !cam.faces(&Vec3::x()), "away from the eye, or edge-on");
    // a turned camera: right (0.6, 0.8, 0), up z, forward (0.8, -0.6, 0), 10 px a metre, 100 x 100
    let cam = Camera {
        right: Vec3::new(0.6, 0.8, 0.0),
        up: Vec3::z(),
        forward: Vec3::new(0.8, -0.6, 0.0),
        center: Vec3::zeros(),
        px_per_m: 10.0,
        width: 100,
        height: 100,
    };
    // (3, 4, 0) is 5 m along right; (4, -3, 2) is 2 m up and 5 m along forward
    let (q, d) = cam.project(&Vec3::new(3.0, 4.0, 0.0));
    assert!(close(q[0], 100.0) && close(q[1], 50.0) && close(d, 0.0), "{q:?} {d}");
    let (q, d) = cam.project(&Vec3::new(4.0, -3.0, 2.0));
    assert!(close(q[0], 50.0) && close(q[1], 30.0) && close(d, 5.0), "{q:?} {d}");
}

/// `[render.camera]` a framing worked out by hand: looking along -z (given as (0, 0, -2)) with
/// (0, 1, 1) as the up hint, right is +x and up +y; the points span 2 m by 1 m, so 240 x 100 px
/// less 20 px margins fit (240 - 40) / 2 = 100 or (100 - 40) / 1 = 60 px a metre: 60. The
/// centre is the box's middle (1, 0.5) at the points' mean depth along forward, (0 + 0 - 4) / 3,
/// that is z = 4/3. No points: the square from -1 to 1, (100 - 40) / 2 = 30 px a metre.
#[test]
fn camera_framing_by_hand() {
    let pts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 0.0), Vec3::new(1.0, 0.5, 4.0)];
    let cam = Camera::framing(Vec3::new(0.0, 0.0, -2.0), Vec3::new(0.0, 1.0, 1.0), &pts, 240, 100, 20.0);
    assert_eq!((cam.right, cam.up, cam.forward), (Vec3::x(), Vec3::y(), -Vec3::z()));
    assert_eq!(cam.px_per_m, 60.0);
    assert!(close3(cam.center, Vec3::new(1.0, 0.5, 4.0 / 3.0)), "{:?}", cam.center);
    assert_eq!((cam.width, cam.height), (240, 100));
    // the height is what limits: the box touches the margins at y = 80 and 20, and its 120 px
    // across are centred, x = 60 to 180
    let (a, b) = (cam.project(&pts[0]).0, cam.project(&pts[1]).0);
    assert!(close(a[1], 80.0) && close(b[1], 20.0) && close(a[0], 60.0) && close(b[0], 180.0), "{a:?} {b:?}");
    let empty = Camera::framing(-Vec3::z(), Vec3::y(), &[], 240, 100, 20.0);
    assert_eq!(empty.px_per_m, 30.0);
    assert!(close3(empty.center, Vec3::zeros()));
}

/// `[render.camera]` `[render.output]` view directions by hand: the eye at azimuth 0, elevation
/// 0 sits on e1 and looks along -e1; at azimuth 90 along -e2; at elevation 90 along -e3; and
/// render.png's (-60, 55) looks along -(cos 55 cos 60, -cos 55 sin 60, sin 55) = -(0.286788,
/// -0.496732, 0.819152) (the sines and cosines from a table).
#[test]
fn view_directions_by_hand() {
    let (x, y, z) = (Vec3::x(), Vec3::y(), Vec3::z());
    assert_eq!(view_from(&x, &y, &z, 0.0, 0.0), -x);
    assert!((view_from(&x, &y, &z, 90.0, 0.0) + y).norm() < 1e-15);
    assert!((view_from(&x, &y, &z, 0.0, 90.0) + z).norm() < 1e-15);
    let f = view_from(&x, &y, &z, -60.0, 55.0);
    assert!((f - Vec3::new(-0.286788, 0.496732, -0.819152)).norm() < 1e-6, "{f:?}");
    // in another frame the same angles give the same combination of its axes
    let g = view_from(&y, &z, &x, -60.0, 55.0);
    assert!((g - Vec3::new(-0.819152, -0.286788, 0.496732)).norm() < 1e-6, "{g:?}");
}

/// `[render.visibility]` the light and Lambert's law by hand: for a camera with right x, up y
/// and forward -z the light is (-0.45, 0.6, 0.65) / sqrt(0.985); a face lit head-on keeps its
/// colour, one facing away keeps the ambient 0.45 (200 -> 90), one at n.l = 1/2 keeps
/// 0.45 + 0.55 / 2 = 0.725 (200 -> 145, 40 -> 29, 255 -> 184.875 -> 185); `darker` scales.
#[test]
fn light_and_shading_by_hand() {
    let l = draw::light(&axis_camera());
    assert!(close3(l * 0.985f64.sqrt(), Vec3::new(-0.45, 0.6, 0.65)), "{l:?}");
    let l = Vec3::z();
    assert_eq!(draw::shade([200, 100, 0], &Vec3::z(), &l), [200, 100, 0]);
    assert_eq!(draw::shade([200, 100, 0], &-Vec3::z(), &l), [90, 45, 0]);
    let half = Vec3::new(0.0, 3f64.sqrt() / 2.0, 0.5);
    assert_eq!(draw::shade([200, 40, 255], &half, &l), [145, 29, 185]);
    assert_eq!(draw::darker([200, 100, 50], 0.5), [100, 50, 25]);
    assert_eq!(draw::darker([200, 100, 50], 0.3), [60, 30, 15]);
}

/// A 2 x 2 board image, 0.5 m a pixel, its lower-left corner at (10, 20): red, green on top,
/// blue, white below. Pixel (x, row) has its centre at u = 10 + (x + 0.5) 0.5,
/// v = 20 + (2 - row - 0.5) 0.5.
fn four_pixels() -> Raster {
    Raster { width: 2, height: 2, m_per_px: 0.5, origin_uv: [10.0, 20.0], rgb: vec![255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255] }
}

fn close_rgb(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| close(a[k], b[k]))
}

/// `[render.output]` `[board.raster]` sampling the board's image: at a pixel's centre its own
/// colour, halfway between centres the mean, a quarter of the way the blend by hand; within
/// half a pixel outside the image the edge pixel's colour, and from a whole pixel out (the
/// boundary itself included) the image's corner pixel, its background.
#[test]
fn board_sampling_at_pixel_centres() {
    let img = four_pixels();
    let (red, green, blue, white) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]);
    for (uv, want) in [([10.25, 20.75], red), ([10.75, 20.75], green), ([10.25, 20.25], blue), ([10.75, 20.25], white)] {
        assert!(close_rgb(draw::sample(&img, uv), want), "{uv:?}");
    }
    assert!(close_rgb(draw::sample(&img, [10.5, 20.5]), [0.5, 0.5, 0.5]));
    assert!(close_rgb(draw::sample(&img, [10.625, 20.75]), [0.25, 0.75, 0.0]));
    assert!(close_rgb(draw::sample(&img, [10.25, 20.375]), [0.25, 0.0, 0.75]));
    // 0.2 m (0.4 px) left of the image, beside the lower-left pixel: clamped to it
    assert!(close_rgb(draw::sample(&img, [9.8, 20.25]), blue));
    assert!(close_rgb(draw::sample(&img, [11.2, 20.25]), white));
    // a whole pixel (from the centre) out on each side: the background, red
    for uv in [[9.75, 20.25], [11.25, 20.25], [10.75, 21.25], [10.75, 19.75], [0.0, 0.0]] {
        assert!(close_rgb(draw::sample(&img, uv), red), "{uv:?}");
    }
}

/// `[render.output]` the board drawn through a camera that looks straight at it with one canvas
/// pixel per image pixel, the picture's centre on the board's point (2, 2): canvas pixel
/// (x, row) samples the board at its centre, (x + 0.5, 3.5 - row), which is image pixel (x, row)'s
/// centre, so the canvas is the image exactly; the region `lo..hi` keeps pixels whose centres
/// lie in it, its edges included.
#[test]
fn the_board_is_sampled_at_each_pixel_centre() {
    let rgb: Vec<u8> = (0..16usize).flat_map(|i| [(i * 15) as u8, (255 - i * 15) as u8, (i * 37 % 251) as u8]).collect();
    let image = Raster { width: 4, height: 4, m_per_px: 1.0, origin_uv: [0.0, 0.0], rgb: rgb.clone() };
    let plane = BoardFrame { origin: Vec3::zeros(), u: Vec3::x(), v: Vec3::y(), n: Vec3::z() };
    let cam = Camera {
        right: Vec3::x(),
        up: Vec3::y(),
        forward: -Vec3::z(),
        center: Vec3::new(2.0, 2.0, 0.0),
        px_per_m: 1.0,
        width: 4,
        height: 4,
    };
    let all = ([f64::NEG_INFINITY; 2], [f64::INFINITY; 2]);
    let mut c = Canvas::new(4, 4, [1, 2, 3]);
    draw::board(&mut c, &cam, &plane, &image, all.0, all.1);
    assert_eq!(c.into_raster().rgb, rgb);
    // u from 0.5 to 3.5 (every column's centre), v from 0.5 to 2.5: rows 1 to 3, not row 0 (v = 3.5)
    let mut c = Canvas::new(4, 4, [1, 2, 3]);
    draw::board(&mut c, &cam, &plane, &image, [0.5, 0.5], [3.5, 2.5]);
    let r = c.into_raster();
    for x in 0..4 {
        assert_eq!(px(&r, x, 0), [1, 2, 3], "row 0 is outside");
        for row in 1..4 {
            assert_eq!(px(&r, x, row), px(&image, x, row));
        }
    }
}

/// `[render.output]` the ray through a pixel meets the board by hand: a camera at (0, 0, 2)
/// looking along (0.6, 0, -0.8) meets the plane z = 1 (board origin (1, 1, 1), u = x, v = y)
/// after 1.25 m from the picture's centre, at (0.75, 0, 1), board coordinates (-0.25, -1); from
/// the top-right corner pixel, (0.8, 1, 2.6), after 2 m at (2, 1, 1), board (1, 0); a ray along
/// the board never meets it.
#[test]
fn a_pixels_ray_meets_the_board() {
    let plane = BoardFrame { origin: Vec3::new(1.0, 1.0, 1.0), u: Vec3::x(), v: Vec3::y(), n: Vec3::z() };
    let mut cam = Camera {
        right: Vec3::y(),
        up: Vec3::new(0.8, 0.0, 0.6),
        forward: Vec3::new(0.6, 0.0, -0.8),
        center: Vec3::new(0.0, 0.0, 2.0),
        px_per_m: 1.0,
        width: 2,
        height: 2,
    };
    let h = draw::hit(&plane, &cam, [1.0, 1.0]).unwrap();
    assert!(close(h[0], -0.25) && close(h[1], -1.0), "{h:?}");
    let h = draw::hit(&plane, &cam, [2.0, 0.0]).unwrap();
    assert!(close(h[0], 1.0) && close(h[1], 0.0), "{h:?}");
    cam.forward = Vec3::x();
    assert_eq!(draw::hit(&plane, &cam, [1.0, 1.0]), None);
}

/// A camera looking down -z at the origin, `s` px a metre, `size` px square (101: the origin
/// falls on (50.5, 50.5), pixel (50, 50)'s centre).
fn top_camera(s: f64, size: usize) -> Camera {
    Camera { right: Vec3::x(), up: Vec3::y(), forward: -Vec3::z(), center: Vec3::zeros(), px_per_m: s, width: size, height: size }
}

/// `[render.visibility]` particle discs: two at one depth are painted in index order (the later
/// one is seen); a disc of 2 px or more has a rim of 0.55 of its colour 0.3 of its radius wide:
/// radius 10, a pixel 9 px from the centre is rim (200 -> 110), 0 px is the fill; radius 2, a
/// pixel 1 px out lies 0.4 px inside the inner disc of radius 1.4, so ramp = 0.9 of the fill
/// over the rim, 110 + 90 0.9 = 191; radius 1.5 has no rim, 1 px out is the fill (ramp 1).
#[test]
fn discs_tie_by_index_and_have_rims() {
    let cam = top_camera(1.0, 101);
    let (a, b) = (Dot { at: Vec3::zeros(), color: [200, 0, 0], r_px: 10.0 }, Dot { at: Vec3::zeros(), color: [0, 0, 200], r_px: 10.0 });
    for (dots, want) in [([a, b], [0, 0, 200]), ([b, a], [200, 0, 0])] {
        let mut c = Canvas::new(101, 101, [0, 0, 0]);
        draw::particles(&mut c, &cam, &dots);
        assert_eq!(px(&c.into_raster(), 50, 50), want);
    }
    let red = |r_px: f64, x: usize| {
        let mut c = Canvas::new(101, 101, [0, 0, 0]);
        draw::particles(&mut c, &cam, &[Dot { at: Vec3::zeros(), color: [200, 0, 0], r_px }]);
        px(&c.into_raster(), x, 50)[0]
    };
    assert_eq!([red(10.0, 50), red(10.0, 59)], [200, 110]);
    assert_eq!(red(2.0, 51), 191);
    assert_eq!(red(1.5, 51), 200);
}

/// The convex hull in the plane, by hand: a square with a point inside, one on an edge and a
/// duplicate corner is its four corners counter-clockwise from the lowest; fewer than three
/// distinct points come back sorted; three are a triangle counter-clockwise.
#[test]
fn hull_2d_by_hand() {
    let pts = vec![[2.0, 2.0], [0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [1.0, 0.0], [0.0, 2.0], [0.0, 0.0]];
    assert_eq!(draw::hull_2d(pts), vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]);
    assert_eq!(draw::hull_2d(vec![[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]]), vec![[0.0, 0.0], [1.0, 1.0]]);
    assert_eq!(draw::hull_2d(vec![[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]]), vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
}

/// `[render.output]` a shadow by hand, seen from above (10 px a metre): the square of points
/// (+-1, +-1) at height 1 over the board z = 0, lit from straight above, shades the square
/// x, y in 40..60 px at 0.35 (255 -> 165.75 -> 166); lit along (1, 0, 1) / sqrt 2 it falls 1 m
/// toward -u (x in 30..50); a light behind the board or along it casts none.
#[test]
fn shadows_by_hand() {
    let plane = BoardFrame { origin: Vec3::zeros(), u: Vec3::x(), v: Vec3::y(), n: Vec3::z() };
    let cam = top_camera(10.0, 100);
    let pts: Vec<Vec3> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].iter().map(|&(x, y)| Vec3::new(x, y, 1.0)).collect();
    let shade_at = |l: Vec3, x: usize| {
        let mut c = Canvas::new(100, 100, [255, 255, 255]);
        draw::shadow(&mut c, &cam, &plane, &pts, &l);
        px(&c.into_raster(), x, 50)[0]
    };
    assert_eq!([shade_at(Vec3::z(), 50), shade_at(Vec3::z(), 45), shade_at(Vec3::z(), 35)], [166, 166, 255]);
    let slant = Vec3::new(1.0, 0.0, 1.0) / 2f64.sqrt();
    assert_eq!([shade_at(slant, 35), shade_at(slant, 45), shade_at(slant, 55)], [166, 166, 255]);
    assert_eq!([shade_at(-Vec3::z(), 50), shade_at(Vec3::x(), 50)], [255, 255]);
}

/// `[render.visibility]` the unit cube seen along -z: of its twelve triangles only the top two
/// face the camera (the sides are edge-on), each drawn once in the shaded colour, n.l =
/// 0.65 / sqrt(0.985) = 0.65493, 200 (0.45 + 0.55 0.65493) = 162.04 -> 162 (#a2a2a2), with a
/// seam stroke on the one edge the two share (hard, its neighbour in front); its edges are the
/// square's four and the diagonal once: five lines.
#[test]
fn a_cube_from_above_draws_its_top_once() {
    let pts: Vec<Vec3> = (0..8).map(|i: u32| Vec3::new(f64::from(i & 1), f64::from((i >> 1) & 1), f64::from((i >> 2) & 1))).collect();
    let h = crate::geom::convex_hull::<crate::geom::Exact>(&pts).unwrap();
    let cam = Camera::framing(-Vec3::z(), Vec3::y(), &pts, 100, 100, 10.0);
    let style = MeshStyle { fill: [200, 200, 200], alpha: 1.0, edges: Some(([255, 0, 0], 1.0)) };
    let mut rec = Recorder::new(100, 100);
    draw::convex_mesh(&mut rec, &cam, &pts, &h.faces, &style);
    let tris: Vec<&Call> = rec.calls.iter().filter(|c| matches!(c, Call::Triangle(..))).collect();
    assert_eq!(tris.len(), 2);
    for t in &tris {
        let Call::Triangle(_, color, alpha, smooth) = t else { unreachable!() };
        assert_eq!((*color, *alpha), ([162, 162, 162], 1.0));
        assert_eq!(smooth.iter().filter(|s| !**s).count(), 1, "one hard edge, the shared diagonal: {smooth:?}");
    }
    assert_eq!(rec.polylines().len(), 5);
    // half transparent: every edge smooth
    let mut rec = Recorder::new(100, 100);
    draw::convex_mesh(&mut rec, &cam, &pts, &h.faces, &MeshStyle { alpha: 0.5, edges: None, ..style });
    assert!(rec.calls.iter().all(|c| matches!(c, Call::Triangle(_, _, a, s) if *a == 0.5 && *s == [true; 3])), "{:?}", rec.calls);
    let mut c = Canvas::new(100, 100, [0, 0, 0]);
    draw::convex_mesh(&mut c, &cam, &pts, &h.faces, &MeshStyle { edges: None, ..style });
    assert_eq!(px(&c.into_raster(), 50, 50), [162, 162, 162]);
}

/// A circle of 33 points, the last the first again, every one `r` from the centre: by hand,
/// radius 8 around (10, 20) passes (18, 20), (10, 28), (2, 20), (10, 12) at k = 0, 8, 16, 24.
#[test]
fn a_ring_is_a_closed_circle() {
    let r = figures::ring([10.0, 20.0], 8.0);
    assert_eq!(r.len(), 33);
    for (k, want) in [(0, [18.0, 20.0]), (8, [10.0, 28.0]), (16, [2.0, 20.0]), (24, [10.0, 12.0]), (32, [18.0, 20.0])] {
        assert!(close(r[k][0], want[0]) && close(r[k][1], want[1]), "{k}: {:?}", r[k]);
    }
    for p in &r {
        assert!(close(((p[0] - 10.0).powi(2) + (p[1] - 20.0).powi(2)).sqrt(), 8.0), "{p:?}");
    }
}

/// `[render.raster]` `[write.text]` the text painter by hand, with the font's capital I (`73 4
/// M4,1 L4,22`: advance 8, one stroke down the middle from the cap line y = 1 to the baseline
/// y = 22): at capital height 21 (one font unit a pixel) an I at (100, 50) is the line
/// (104, 29)-(104, 50), 21 / 9 px wide; at 42 it is twice as far in and tall; at 4.5 the width
/// is held at 1 px; centred, "II" (16 px wide) starts at 92; characters outside the font are
/// skipped.
#[test]
fn text_by_hand() {
    let ink = [1, 2, 3];
    let calls = |s: &str, at: Px, cap: f64, anchor: Anchor| {
        let mut rec = Recorder::new(200, 100);
        super::paint::text(&mut rec, s, at, cap, ink, anchor);
        rec.calls
    };
    assert_eq!(
        calls("I", [100.0, 50.0], 21.0, Anchor::Left),
        vec![Call::Polyline(vec![[104.0, 29.0], [104.0, 50.0]], 21.0 / 9.0, ink, 1.0)]
    );
    assert_eq!(
        calls("I", [100.0, 50.0], 42.0, Anchor::Left),
        vec![Call::Polyline(vec![[108.0, 8.0], [108.0, 50.0]], 42.0 / 9.0, ink, 1.0)]
    );
    let small = calls("I", [100.0, 50.0], 4.5, Anchor::Left);
    let Call::Polyline(p, w, ..) = &small[0] else { panic!("{small:?}") };
    assert!(*w == 1.0 && close(p[0][0], 100.0 + 4.0 * 4.5 / 21.0) && close(p[0][1], 45.5) && close(p[1][1], 50.0), "{small:?}");
    let xs = |c: Vec<Call>| c.iter().map(|c| if let Call::Polyline(p, ..) = c { p[0][0] } else { f64::NAN }).collect::<Vec<_>>();
    assert_eq!(xs(calls("II", [100.0, 50.0], 21.0, Anchor::Centre)), vec![96.0, 104.0]);
    assert_eq!(xs(calls("I\u{1F600}I", [100.0, 50.0], 21.0, Anchor::Left)), vec![104.0, 112.0]);
    assert_eq!(super::paint::text_width("II", 42.0), 32.0);
    assert_eq!(super::paint::text_width("\u{1F600}", 42.0), 0.0);
}

/// Panels by hand: a panel at (10, 20) of 50 x 40 clips to (10, 20)-(60, 60) while it lives,
/// moves everything by its origin, clips inside itself in its own coordinates (and back to
/// itself for none), and stops clipping when dropped; the title's capitals stand from y = 12 to
/// 30 (baseline 12 + 18) at x = 16, a label is centred under the panel's top edge (an I's
/// stroke on the middle, from 8 to 21), a legend's discs are 5 px across at x + 5 and step by
/// 16 + the text's width + 24.
#[test]
fn panels_and_labels_by_hand() {
    let c = [9, 9, 9];
    let mut rec = Recorder::new(300, 200);
    {
        let mut p = super::layout::Panel::new(&mut rec, [10.0, 20.0], (50, 40));
        assert_eq!(p.size(), (50, 40));
        p.disc([1.0, 2.0], 3.0, c, 0.5);
        p.triangle([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], c, 1.0, [true, false, true]);
        p.polyline(&[[1.0, 1.0], [2.0, 2.0]], 2.0, c, 1.0);
        p.set_clip(Some([[1.0, 2.0], [3.0, 4.0]]));
        p.set_clip(None);
    }
    assert_eq!(
        rec.calls,
        vec![
            Call::Clip(Some([[10.0, 20.0], [60.0, 60.0]])),
            Call::Disc([11.0, 22.0], 3.0, c, 0.5),
            Call::Triangle([[10.0, 20.0], [11.0, 20.0], [10.0, 21.0]], c, 1.0, [true, false, true]),
            Call::Polyline(vec![[11.0, 21.0], [12.0, 22.0]], 2.0, c, 1.0),
            Call::Clip(Some([[11.0, 22.0], [13.0, 24.0]])),
            Call::Clip(Some([[10.0, 20.0], [60.0, 60.0]])),
            Call::Clip(None),
        ]
    );
    let mut rec = Recorder::new(200, 100);
    super::layout::title(&mut rec, "I");
    let s = 18.0 / 21.0;
    let Call::Polyline(p, ..) = &rec.calls[0] else { panic!() };
    assert!(close(p[0][0], 16.0 + 4.0 * s) && close(p[0][1], 12.0) && close(p[1][1], 30.0), "{p:?}");
    let mut rec = Recorder::new(200, 100);
    super::layout::label(&mut rec, "I");
    let Call::Polyline(p, ..) = &rec.calls[0] else { panic!() };
    assert!(close(p[0][0], 100.0) && close(p[0][1], 8.0) && close(p[1][1], 21.0), "{p:?}");
    let mut rec = Recorder::new(200, 100);
    super::layout::legend(&mut rec, [20.0, 100.0], &[([1, 0, 0], "I"), ([2, 0, 0], "II")]);
    let discs: Vec<&Call> = rec.calls.iter().filter(|c| matches!(c, Call::Disc(..))).collect();
    let w = 8.0 * 13.0 / 21.0; // the I's advance at capital height 13
    assert_eq!(discs.len(), 2);
    let Call::Disc(d0, r0, c0, _) = discs[0] else { panic!() };
    let Call::Disc(d1, _, c1, _) = discs[1] else { panic!() };
    assert_eq!((*d0, *r0, *c0, *c1), ([25.0, 93.5], 5.0, [1, 0, 0], [2, 0, 0]));
    assert!(close(d1[0], 25.0 + 16.0 + w + 24.0) && d1[1] == 93.5, "{d1:?}");
    // the first label's I stands at x + 16 + 4 font units
    let Call::Polyline(p, ..) = &rec.calls[1] else { panic!() };
    assert!(close(p[0][0], 36.0 + 4.0 * 13.0 / 21.0), "{p:?}");
}

/// `[render.raster]` the SVG surface's text by hand: the background, a disc, a one-point
/// polyline (drawn as a zero-length line), a clipped triangle with a seam on its hard edge, a
/// second clip closing the first group, a translucent triangle without a seam, the groups
/// closed at the end; an empty polyline writes nothing.
#[test]
fn svg_text_by_hand() {
    let mut s = Svg::new(10, 20, [1, 2, 255]);
    s.disc([1.234, 5.678], 2.0, [255, 0, 16], 0.5);
    s.polyline(&[[1.0, 2.0]], 1.5, [0, 0, 0], 1.0);
    s.polyline(&[], 1.5, [0, 0, 0], 1.0);
    s.set_clip(Some([[1.0, 2.0], [4.0, 6.5]]));
    s.triangle([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [16, 32, 48], 1.0, [true, false, true]);
    s.set_clip(Some([[0.0, 0.0], [5.0, 5.0]]));
    s.triangle([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [16, 32, 48], 0.25, [false, false, false]);
    s.polyline(&[[0.0, 0.0], [1.0, 1.0]], 2.0, [0, 0, 0], 0.75);
    let want = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"20\" viewBox=\"0 0 10 20\">\n\
<rect width=\"10\" height=\"20\" fill=\"#0102ff\"/>\n\
<circle cx=\"1.23\" cy=\"5.68\" r=\"2.00\" fill=\"#ff0010\" fill-opacity=\"0.500\"/>\n\
<polyline points=\"1.00,2.00 1.00,2.00\" fill=\"none\" stroke=\"#000000\" stroke-width=\"1.50\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>\n\
<clipPath id=\"clip1\"><rect x=\"1.00\" y=\"2.00\" width=\"3.00\" height=\"4.50\"/></clipPath><g clip-path=\"url(#clip1)\">\n\
<polygon points=\"0.00,0.00 1.00,0.00 0.00,1.00\" fill=\"#102030\" stroke=\"#102030\" stroke-width=\"0.5\" stroke-linejoin=\"round\"/>\n\
</g>\n\
<clipPath id=\"clip2\"><rect x=\"0.00\" y=\"0.00\" width=\"5.00\" height=\"5.00\"/></clipPath><g clip-path=\"url(#clip2)\">\n\
<polygon points=\"0.00,0.00 1.00,0.00 0.00,1.00\" fill=\"#102030\" fill-opacity=\"0.250\"/>\n\
<polyline points=\"0.00,0.00 1.00,1.00\" fill=\"none\" stroke=\"#000000\" stroke-width=\"2.00\" stroke-linecap=\"round\" stroke-linejoin=\"round\" stroke-opacity=\"0.750\"/>\n\
</g>\n\
</svg>\n";
    assert_eq!(s.finish(), want);
    // a triangle with every edge smooth needs no seam
    let mut s = Svg::new(1, 1, [0, 0, 0]);
    s.triangle([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [16, 32, 48], 1.0, [true; 3]);
    assert!(s.finish().contains("<polygon points=\"0.00,0.00 1.00,0.00 0.00,1.00\" fill=\"#102030\"/>\n"));
}
