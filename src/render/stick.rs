//! `[render.output]` the worn stick on the board (paper Figure 8, "the final rendering"): the
//! board's image (the marks, or the chalk laid, exactly as `board.png` shows them) on the board
//! plane, the shadow of the stick, and the stick's mesh (`[output.mesh]`'s exact hull) shaded
//! above it, seen obliquely from the chalk's side of the board.

use crate::geom::Exact;
use crate::geom::{HullError, convex_hull};
use crate::model::Reading;
use crate::model::{BoardFrame, Raster};
use crate::num::vec::Vec3;
use crate::sim::Simulation;

use super::camera::{Camera, view_from};
use super::draw::{self, MeshStyle};
use super::layout::Panel;
use super::paint::{Anchor, Canvas, Painter, Rgb, text};

/// `[render.output]` the picture's size, pixels.
pub const RENDER_SIZE: (usize, usize) = (1280, 800);

/// `[render.output]` the camera's azimuth and elevation in the board's frame `(u, v, n)`,
/// degrees: from the lower right of the stick, 55 degrees above the board's plane.
pub(super) const RENDER_VIEW_DEG: (f64, f64) = (-60.0, 55.0);

/// `[render.output]` the most of the board a picture frames, m: a run whose marks spread
/// farther (a literal-reading stick flung across the board) is framed around the tip.
pub(super) const FRAME_LIMIT_M: f64 = 0.3;

/// `[render.output]` margin around the framed region, pixels.
pub(super) const FRAME_MARGIN_PX: f64 = 40.0;

/// `[render.output]` the least radius a mark is drawn with, pixels: a mark is a particle's disc
/// (`[board.raster]`), often smaller than a pixel at the picture's scale, and drawn at least this
/// big so that it shows.
pub(super) const MARK_MIN_PX: f64 = 1.5;

/// The colour of a mark drawn over the board's image.
pub const MARK_RGB: Rgb = [245, 245, 238];

/// The chalk's colour before shading.
pub(super) const CHALK_RGB: Rgb = [238, 236, 226];

/// `[fracture.pieces.shown]` a cut-off piece's colour before shading: a rose no part of the
/// picture has otherwise (its red well above its green, unlike the chalk's near-grey, the board's
/// green and the marks' white), so the pieces are told apart in any shade.
pub const CUT_RGB: Rgb = [196, 106, 154];

/// The labels' colour.
pub(super) const LABEL_RGB: Rgb = [214, 222, 214];

/// `[board.raster]` / `[board.deposit]` the board's image as `board.png` has it: the chalk laid
/// in the wear reading, the paper's marks otherwise (`Simulation::board_raster`).
pub(super) fn board_image(sim: &Simulation) -> Raster {
    sim.board_raster()
}

fn scene_reading(sim: &Simulation) -> Reading {
    sim.scene().run.reading
}

/// The board plane of a simulation (`[board.frame]`).
pub(super) fn board_plane(sim: &Simulation) -> BoardFrame {
    *sim.stick().board()
}

/// The part of the board to frame, board coordinates `(lo, hi)`: the image's extent, or a
/// square of [`FRAME_LIMIT_M`] around the tip where the image is larger.
fn board_region(image: &Raster, tip_uv: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let lo = image.origin_uv;
    let hi = [lo[0] + image.width as f64 * image.m_per_px, lo[1] + image.height as f64 * image.m_per_px];
    let half = FRAME_LIMIT_M / 2.0;
    let clip = |k: usize| {
        if hi[k] - lo[k] > FRAME_LIMIT_M { (tip_uv[k] - half, tip_uv[k] + half) } else { (lo[k], hi[k]) }
    };
    let (u, v) = (clip(0), clip(1));
    ([u.0, v.0], [u.1, v.1])
}

/// `[render.output]` `[fracture.pieces.shown]` the picture of a simulation as it is now: the
/// board's image on the board, the exact hull of the particles the hand holds (all of them unless
/// the stick snapped), shaded, with its shadow, and each piece cut off where it broke, its own
/// hull in [`CUT_RGB`] with its shadow (a piece too flat for a hull: its particles' discs); a
/// label with the step, the time and the reading.
pub fn stick_on_board(sim: &Simulation) -> Result<Raster, HullError> {
    let world = sim.stick().held_world_positions();
    let hull = convex_hull::<Exact>(&world)?;
    let mut bodies = vec![(world, hull.faces.clone(), hull.vertices(), CHALK_RGB)];
    for piece in sim.stick().cut_off_pieces() {
        // a piece too thin for a hull (one flat ring of particles) is drawn as its particles
        match convex_hull::<Exact>(&piece) {
            Ok(h) => bodies.push((piece, h.faces.clone(), h.vertices(), CUT_RGB)),
            Err(_) => {
                let all = (0..piece.len() as u32).collect();
                bodies.push((piece, Vec::new(), all, CUT_RGB));
            }
        }
    }
    let image = board_image(sim);
    let plane = board_plane(sim);
    let tip = sim.stick().tip();
    let (lo, hi) = board_region(&image, [tip[0], tip[1]]);
    let mut frame: Vec<Vec3> = bodies.iter().flat_map(|(pts, _, verts, _)| verts.iter().map(|&i| pts[i as usize])).collect();
    frame.extend([plane.at(lo), plane.at(hi), plane.at([lo[0], hi[1]]), plane.at([hi[0], lo[1]])]);
    let forward = view_from(&plane.u, &plane.v, &plane.n, RENDER_VIEW_DEG.0, RENDER_VIEW_DEG.1);
    let (w, h) = RENDER_SIZE;
    let camera = Camera::framing(forward, plane.v, &frame, w, h, FRAME_MARGIN_PX);
    let mut canvas = Canvas::new(w, h, [20, 24, 22]);
    let all = [f64::NEG_INFINITY, f64::NEG_INFINITY];
    draw::board(&mut canvas, &camera, &plane, &image, all, [f64::INFINITY, f64::INFINITY]);
    let marks: Vec<Vec3> =
        if scene_reading(sim) == Reading::Wear { Vec::new() } else { sim.marks().marks.iter().map(|m| plane.at([m.u, m.v])).collect() };
    let r_px = (sim.scene().chalk.particle_radius_m * camera.px_per_m).max(MARK_MIN_PX);
    for m in &marks {
        canvas.disc(camera.project(m).0, r_px, MARK_RGB, 1.0);
    }
    let l = draw::light(&camera);
    for (pts, _, _, _) in &bodies {
        draw::shadow(&mut canvas, &camera, &plane, pts, &l);
    }
    // [render.visibility] bodies farthest first (the depth of their hull vertices' mean; ties in
    // order): each convex body is exact by back-face culling, and separate pieces do not
    // interpenetrate where they are left
    let depth = |(pts, _, verts, _): &(Vec<Vec3>, Vec<[u32; 3]>, Vec<u32>, Rgb)| {
        verts.iter().map(|&i| camera.project(&pts[i as usize]).1).sum::<f64>() / verts.len().max(1) as f64
    };
    let mut order: Vec<(f64, usize)> = bodies.iter().enumerate().map(|(k, b)| (depth(b), k)).collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    for (_, k) in order {
        let (pts, faces, _, fill) = &bodies[k];
        if faces.is_empty() {
            let r_px = (sim.scene().chalk.particle_radius_m * camera.px_per_m).max(MARK_MIN_PX);
            let dots: Vec<draw::Dot> = pts.iter().map(|&at| draw::Dot { at, color: *fill, r_px }).collect();
            draw::particles(&mut canvas, &camera, &dots);
        } else {
            let style = MeshStyle { fill: *fill, alpha: 1.0, edges: None };
            draw::convex_mesh(&mut canvas, &camera, pts, faces, &style);
        }
    }
    let scene = sim.scene();
    let label = format!(
        "step {}   t = {:.4} s   {} reading   {} marks",
        sim.stick().steps_taken(),
        sim.stick().steps_taken() as f64 * scene.run.timestep_s,
        scene.run.reading.as_str(),
        sim.summary().marks
    );
    let label = match bodies.len() - 1 {
        0 => label,
        1 => format!("{label}   snapped: 1 piece cut off, left where it broke"),
        n => format!("{label}   snapped: {n} pieces cut off, left where they broke"),
    };
    text(&mut canvas, &label, [24.0, h as f64 - 22.0], 16.0, LABEL_RGB, Anchor::Left);
    let outside = |q: &Vec3| {
        let p = camera.project(q).0;
        p[0] < 0.0 || p[1] < 0.0 || p[0] > w as f64 || p[1] > h as f64
    };
    if marks.iter().any(outside) {
        marks_inset(&mut canvas, &plane, &marks, sim.stick().center);
    }
    Ok(canvas.into_raster())
}

/// `[render.output]` the inset that shows the marks from above when some fall outside the
/// picture (a stick that slid far from where it marked), pixels: its size, and its margin.
pub(super) const INSET_SIZE: (usize, usize) = (440, 250);

/// The marks seen from above in an inset at the top right, with how far they lie from the stick.
fn marks_inset(canvas: &mut Canvas, plane: &BoardFrame, marks: &[Vec3], stick: Vec3) {
    let (w, _) = RENDER_SIZE;
    let origin = [(w - INSET_SIZE.0 - 16) as f64, 16.0];
    let (iw, ih) = INSET_SIZE;
    let camera = Camera::framing(-plane.n, plane.v, marks, iw, ih - 30, 24.0);
    let nearest = marks.iter().map(|m| crate::num::vec::norm(&(m - stick))).fold(f64::INFINITY, f64::min);
    let mut panel = Panel::new(canvas, origin, (iw, ih));
    panel.rect([0.0, 0.0], [iw as f64, ih as f64], [38, 58, 45], 1.0);
    panel.polyline(
        &[[0.5, 0.5], [iw as f64 - 0.5, 0.5], [iw as f64 - 0.5, ih as f64 - 0.5], [0.5, ih as f64 - 0.5], [0.5, 0.5]],
        1.0,
        LABEL_RGB,
        1.0,
    );
    for m in marks {
        let p = camera.project(m).0;
        panel.disc([p[0], p[1] + 30.0], 2.0, MARK_RGB, 1.0);
    }
    let label = format!("{} marks seen from above, {:.2} m away", marks.len(), nearest);
    text(&mut panel, &label, [10.0, 20.0], 12.0, LABEL_RGB, Anchor::Left);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(width: usize, height: usize, m_per_px: f64, origin_uv: [f64; 2]) -> Raster {
        Raster { width, height, m_per_px, origin_uv, rgb: Vec::new() }
    }

    /// `[render.output]` the framed region by hand: an image 0.25 m x 0.125 m is framed whole;
    /// one 0.5 m wide is cut to 0.3 m centred on the tip's u (1.5: 1.35 to 1.65), its height
    /// (0.25 m) kept; an image exactly 0.3 m across is not "more than 0.3 m" and is framed whole.
    #[test]
    fn the_frame_is_the_image_or_a_square_round_the_tip() {
        assert_eq!(board_region(&image(2, 1, 0.125, [1.0, -2.0]), [9.0, 9.0]), ([1.0, -2.0], [1.25, -1.875]));
        let (lo, hi) = board_region(&image(4, 2, 0.125, [1.0, -2.0]), [1.5, 7.0]);
        assert!((lo[0] - 1.35).abs() < 1e-12 && (hi[0] - 1.65).abs() < 1e-12, "{lo:?} {hi:?}");
        assert_eq!((lo[1], hi[1]), (-2.0, -1.75));
        let (lo, hi) = board_region(&image(2, 4, 0.125, [1.0, -2.0]), [9.0, -1.5]);
        assert_eq!((lo[0], hi[0]), (1.0, 1.25));
        assert!((lo[1] + 1.65).abs() < 1e-12 && (hi[1] + 1.35).abs() < 1e-12, "{lo:?} {hi:?}");
        assert_eq!(board_region(&image(1, 1, 0.3, [0.0, 0.0]), [5.0, 5.0]), ([0.0, 0.0], [0.3, 0.3]));
    }
}
