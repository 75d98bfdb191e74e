//! `[render.visibility]` drawing the model's things through a camera: a convex mesh by back-face
//! culling alone (exact for one convex body: every face that faces the camera is seen whole),
//! particles as discs painted farthest first, the board as a textured plane, and the shadow of
//! a convex body on it.

use std::collections::BTreeMap;

use crate::model::{BoardFrame, Raster};
use crate::num::vec::{Vec3, dot, norm};

use super::camera::Camera;
use super::paint::{Canvas, Painter, Px, Rgb};

/// Fraction of a face's colour it keeps facing away from the light (the ambient term).
pub(super) const AMBIENT: f64 = 0.45;

/// The light's direction (toward the light), fixed to the camera: from the upper left, in front.
pub(super) fn light(camera: &Camera) -> Vec3 {
    let l = camera.up * 0.6 - camera.right * 0.45 - camera.forward * 0.65;
    l / norm(&l)
}

/// `c` shaded by Lambert's law with [`AMBIENT`]: `c (AMBIENT + (1 - AMBIENT) max(0, n.l))`.
pub(super) fn shade(c: Rgb, n: &Vec3, l: &Vec3) -> Rgb {
    let k = AMBIENT + (1.0 - AMBIENT) * dot(n, l).max(0.0);
    c.map(|x| (f64::from(x) * k).round().clamp(0.0, 255.0) as u8)
}

/// `c` scaled toward black by `k` in `[0, 1]`.
pub(super) fn darker(c: Rgb, k: f64) -> Rgb {
    c.map(|x| (f64::from(x) * k).round() as u8)
}

/// How a mesh is drawn.
#[derive(Debug, Clone, Copy)]
pub(super) struct MeshStyle {
    /// Base colour of the faces (shaded by [`shade`]).
    pub fill: Rgb,
    /// Opacity of the faces.
    pub alpha: f64,
    /// Colour and width (pixels) of the front faces' edges, if drawn.
    pub edges: Option<(Rgb, f64)>,
}

/// A face's outward normal (faces run counter-clockwise seen from outside).
fn normal(p: &[Vec3], f: &[u32; 3]) -> Vec3 {
    let (a, b, c) = (p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]);
    let n = crate::num::vec::cross(&(b - a), &(c - a));
    let l = norm(&n);
    if l > 0.0 { n / l } else { n }
}

/// `[render.visibility]` a closed convex mesh (faces counter-clockwise seen from outside):
/// each face facing the camera, flat-shaded; an edge is antialiased only on the silhouette
/// (where the neighbour faces away), so neighbours never show a seam.
pub(super) fn convex_mesh(painter: &mut dyn Painter, camera: &Camera, points: &[Vec3], faces: &[[u32; 3]], style: &MeshStyle) {
    let l = light(camera);
    let front: Vec<bool> = faces.iter().map(|f| camera.faces(&normal(points, f))).collect();
    // each directed edge's face, to find the neighbour across it
    let mut across: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for (k, f) in faces.iter().enumerate() {
        for i in 0..3 {
            across.insert((f[i], f[(i + 1) % 3]), k);
        }
    }
    let px = |i: u32| camera.project(&points[i as usize]).0;
    for f in faces.iter().zip(&front).filter(|(_, fr)| **fr).map(|(f, _)| f) {
        let smooth: [bool; 3] =
            std::array::from_fn(|i| across.get(&(f[(i + 1) % 3], f[i])).is_none_or(|&nb| !front[nb]) || style.alpha < 1.0);
        let color = shade(style.fill, &normal(points, f), &l);
        painter.triangle([px(f[0]), px(f[1]), px(f[2])], color, style.alpha, smooth);
    }
    if let Some((color, w)) = style.edges {
        for (k, f) in faces.iter().enumerate().filter(|(k, _)| front[*k]) {
            for i in 0..3 {
                let (a, b) = (f[i], f[(i + 1) % 3]);
                // each edge once: from the face that owns it with a < b, or whose twin is hidden
                let twin_front = across.get(&(b, a)).is_some_and(|&nb| front[nb] && nb != k);
                if a < b || !twin_front {
                    painter.polyline(&[px(a), px(b)], w, color, 1.0);
                }
            }
        }
    }
}

/// One particle to draw.
#[derive(Debug, Clone, Copy)]
pub(super) struct Dot {
    /// World position, m.
    pub at: Vec3,
    /// Fill colour.
    pub color: Rgb,
    /// Radius, pixels.
    pub r_px: f64,
}

/// Width of the darker rim of a particle disc, as a fraction of its radius (depth cue).
pub(super) const RIM_FRACTION: f64 = 0.3;

/// `[render.visibility]` particles as discs, farthest first (ties by index, so the order is
/// total), each with a darker rim so overlapping discs stay distinct.
pub(super) fn particles(painter: &mut dyn Painter, camera: &Camera, dots: &[Dot]) {
    let mut order: Vec<(f64, usize)> = dots.iter().enumerate().map(|(i, d)| (camera.project(&d.at).1, i)).collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    for (_, i) in order {
        let d = &dots[i];
        let (c, _) = camera.project(&d.at);
        if d.r_px >= 2.0 {
            painter.disc(c, d.r_px, darker(d.color, 0.55), 1.0);
            painter.disc(c, d.r_px * (1.0 - RIM_FRACTION), d.color, 1.0);
        } else {
            painter.disc(c, d.r_px, d.color, 1.0);
        }
    }
}

/// Where the camera's ray through pixel `px` meets the board `plane`, in board coordinates.
pub(super) fn hit(plane: &BoardFrame, camera: &Camera, px: Px) -> Option<[f64; 2]> {
    let o = camera.unproject(px);
    let den = dot(&camera.forward, &plane.n);
    if den == 0.0 {
        return None;
    }
    let t = dot(&(plane.origin - o), &plane.n) / den;
    let q = o + camera.forward * t - plane.origin;
    Some([dot(&q, &plane.u), dot(&q, &plane.v)])
}

/// The colour of board point `uv` in an image of the board (`[board.raster]`, `[board.deposit]`):
/// bilinear between pixel centres; off the image, the image's own background (its corner pixel).
pub(super) fn sample(board: &Raster, uv: [f64; 2]) -> [f64; 3] {
    let px = |x: usize, y: usize| {
        let i = (y * board.width + x) * 3;
        [f64::from(board.rgb[i]), f64::from(board.rgb[i + 1]), f64::from(board.rgb[i + 2])].map(|c| c / 255.0)
    };
    // image x grows with u; image rows count down from the top, v grows up
    let fx = (uv[0] - board.origin_uv[0]) / board.m_per_px - 0.5;
    let fy = board.height as f64 - (uv[1] - board.origin_uv[1]) / board.m_per_px - 0.5;
    if !(fx > -1.0 && fy > -1.0 && fx < board.width as f64 && fy < board.height as f64) {
        return px(0, 0);
    }
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let clamp = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64) as usize;
    let (xa, xb) = (clamp(x0, board.width), clamp(x0 + 1.0, board.width));
    let (ya, yb) = (clamp(y0, board.height), clamp(y0 + 1.0, board.height));
    let (a, b, c, d) = (px(xa, ya), px(xb, ya), px(xa, yb), px(xb, yb));
    std::array::from_fn(|k| (a[k] * (1.0 - tx) + b[k] * tx) * (1.0 - ty) + (c[k] * (1.0 - tx) + d[k] * tx) * ty)
}

/// The board seen by the camera: every pixel whose ray meets the plane inside `lo..hi` (board
/// coordinates, m) takes the board image's colour there.
pub(super) fn board(canvas: &mut Canvas, camera: &Camera, plane: &BoardFrame, image: &Raster, lo: [f64; 2], hi: [f64; 2]) {
    let (w, h) = canvas.size();
    for y in 0..h {
        for x in 0..w {
            let Some(uv) = hit(plane, camera, [x as f64 + 0.5, y as f64 + 0.5]) else { continue };
            if uv[0] >= lo[0] && uv[0] <= hi[0] && uv[1] >= lo[1] && uv[1] <= hi[1] {
                canvas.set(x, y, sample(image, uv));
            }
        }
    }
}

/// The convex hull of points in the plane, counter-clockwise (Andrew's monotone chain; exact
/// ties kept out), for a shadow's outline.
pub(super) fn hull_2d(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = out.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &p in iter {
            while out.len() >= start + 2 && cross(out[out.len() - 2], out[out.len() - 1], p) <= 0.0 {
                out.pop();
            }
            out.push(p);
        }
        out.pop();
    }
    out
}

/// Opacity of a shadow on the board.
pub(super) const SHADOW_ALPHA: f64 = 0.35;

/// The shadow of a convex body (its points) on the plane, cast along `-l` (`l` toward the
/// light), as a darkened polygon; the part of the body behind the plane casts none.
pub(super) fn shadow(painter: &mut dyn Painter, camera: &Camera, plane: &BoardFrame, points: &[Vec3], l: &Vec3) {
    let ln = dot(l, &plane.n);
    if ln <= 0.0 {
        return; // the light is behind the board
    }
    let uv: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let s = plane.height(p).max(0.0);
            let q = p - l * (s / ln) - plane.origin;
            [dot(&q, &plane.u), dot(&q, &plane.v)]
        })
        .collect();
    let outline: Vec<Px> = hull_2d(uv).into_iter().map(|q| camera.project(&plane.at(q)).0).collect();
    painter.convex(&outline, [0, 0, 0], SHADOW_ALPHA);
}
