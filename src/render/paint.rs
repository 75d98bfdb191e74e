//! `[render.raster]` the two surfaces a picture is painted on: an RGB raster with antialiased
//! triangles, discs and lines ([`Canvas`]), and an SVG document with the same primitives
//! ([`Svg`]). A figure paints once through [`Painter`] and gets either. Labels are drawn in the
//! single-stroke Hershey font the writing uses (`write::FONT`), as lines, so text looks the same
//! on both and needs no font file.
//!
//! Every colour is blended in sRGB values, in the order the primitives come; no threads, no
//! hash maps, only `+ - * /` and `sqrt`, so the same calls give the same bytes everywhere.

use std::fmt::Write as _;

use crate::model::Raster;
use crate::write::FONT;

/// An sRGB colour, 8 bits a channel.
pub type Rgb = [u8; 3];

/// Where picture coordinates live: pixels, x to the right, y down, the origin at the top-left
/// corner of the top-left pixel (a pixel's centre is at `+0.5`).
pub(super) type Px = [f64; 2];

/// `[render.raster]` width of the antialiasing ramp across an edge, pixels: coverage goes from 0
/// to 1 over one pixel centred on the edge (a box filter's coverage of a straight edge).
pub(super) const AA_RAMP_PX: f64 = 1.0;

/// What a picture is painted with.
pub(super) trait Painter {
    /// Width and height, pixels.
    fn size(&self) -> (usize, usize);
    /// Fill the triangle `p` with `color` at opacity `alpha`. Edge `i` runs from `p[i]` to
    /// `p[(i + 1) % 3]`; `smooth[i]` antialiases it. An edge shared with a neighbouring
    /// triangle of the same surface is left hard, so the two never let the background through.
    fn triangle(&mut self, p: [Px; 3], color: Rgb, alpha: f64, smooth: [bool; 3]);
    /// Fill the disc of radius `r` around `c`.
    fn disc(&mut self, c: Px, r: f64, color: Rgb, alpha: f64);
    /// A polyline of width `w` with round caps and joins.
    fn polyline(&mut self, pts: &[Px], w: f64, color: Rgb, alpha: f64);
    /// Clip what follows to the rectangle from `lo` to `hi` (pixels), or stop clipping.
    fn set_clip(&mut self, clip: Option<[Px; 2]>);
    /// An axis-aligned rectangle from corner `a` to corner `b`.
    fn rect(&mut self, a: Px, b: Px, color: Rgb, alpha: f64) {
        let (c, d) = ([b[0], a[1]], [a[0], b[1]]);
        self.triangle([a, c, b], color, alpha, [true, true, false]);
        self.triangle([a, b, d], color, alpha, [false, true, true]);
    }
    /// A convex polygon (fanned from its first corner), its outline antialiased.
    fn convex(&mut self, pts: &[Px], color: Rgb, alpha: f64) {
        let n = pts.len();
        for k in 1..n.saturating_sub(1) {
            self.triangle([pts[0], pts[k], pts[k + 1]], color, alpha, [k == 1, true, k + 2 == n]);
        }
    }
}

/// The raster surface: RGB values in `[0, 1]`, row-major, top row first.
#[derive(Debug, Clone)]
pub(super) struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<f64>,
    clip: Option<[Px; 2]>,
}

fn unit(c: Rgb) -> [f64; 3] {
    [f64::from(c[0]) / 255.0, f64::from(c[1]) / 255.0, f64::from(c[2]) / 255.0]
}

impl Canvas {
    /// A canvas filled with `background`.
    pub(super) fn new(width: usize, height: usize, background: Rgb) -> Canvas {
        let b = unit(background);
        Canvas { width, height, rgb: (0..width * height).flat_map(|_| b).collect(), clip: None }
    }

    /// Blend `color` at opacity `a` into pixel `(x, y)`.
    pub(super) fn blend(&mut self, x: usize, y: usize, color: [f64; 3], a: f64) {
        if a <= 0.0 || x >= self.width || y >= self.height {
            return;
        }
        let a = a.min(1.0);
        let i = (y * self.width + x) * 3;
        for (v, c) in self.rgb[i..i + 3].iter_mut().zip(color) {
            *v += (c - *v) * a;
        }
    }

    /// Set pixel `(x, y)`.
    pub(super) fn set(&mut self, x: usize, y: usize, color: [f64; 3]) {
        let i = (y * self.width + x) * 3;
        self.rgb[i..i + 3].copy_from_slice(&color);
    }

    /// The pixels whose centres may lie within `pad` of the box `lo..hi`, clipped to the canvas.
    fn span(&self, lo: Px, hi: Px, pad: f64) -> Option<(usize, usize, usize, usize)> {
        let [cl, ch] = self.clip.unwrap_or([[0.0, 0.0], [self.width as f64, self.height as f64]]);
        let x0 = (lo[0] - pad - 0.5).floor().max(cl[0].floor()).max(0.0);
        let y0 = (lo[1] - pad - 0.5).floor().max(cl[1].floor()).max(0.0);
        let x1 = (hi[0] + pad + 0.5).ceil().min(ch[0].ceil()).min(self.width as f64);
        let y1 = (hi[1] + pad + 0.5).ceil().min(ch[1].ceil()).min(self.height as f64);
        (x0 < x1 && y0 < y1 && x1 > 0.0 && y1 > 0.0).then_some((x0 as usize, x1 as usize, y0 as usize, y1 as usize))
    }

    /// The picture as an 8-bit raster (each value rounded to the nearest level).
    pub(super) fn into_raster(self) -> Raster {
        let rgb = self.rgb.iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
        Raster { width: self.width, height: self.height, m_per_px: 0.0, origin_uv: [0.0, 0.0], rgb }
    }

    /// A stroked segment from `a` to `b`, width `w`: each pixel's coverage from its centre's
    /// distance to the segment.
    fn segment(&mut self, a: Px, b: Px, w: f64, color: [f64; 3], alpha: f64) {
        let half = (w / 2.0).max(AA_RAMP_PX / 2.0);
        let thin = (w / (2.0 * half)).min(1.0); // a line thinner than a pixel is fainter instead
        let lo = [a[0].min(b[0]), a[1].min(b[1])];
        let hi = [a[0].max(b[0]), a[1].max(b[1])];
        let Some((x0, x1, y0, y1)) = self.span(lo, hi, half + AA_RAMP_PX) else { return };
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        for y in y0..y1 {
            for x in x0..x1 {
                let (px, py) = (x as f64 + 0.5 - a[0], y as f64 + 0.5 - a[1]);
                let t = if len2 > 0.0 { ((px * dx + py * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let (ex, ey) = (px - t * dx, py - t * dy);
                let d = (ex * ex + ey * ey).sqrt();
                let cover = ramp(half - d);
                self.blend(x, y, color, cover * thin * alpha);
            }
        }
    }
}

/// Coverage of a pixel whose centre lies `d` pixels inside an edge: a linear ramp over
/// [`AA_RAMP_PX`].
fn ramp(d: f64) -> f64 {
    (d / AA_RAMP_PX + 0.5).clamp(0.0, 1.0)
}

impl Painter for Canvas {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn set_clip(&mut self, clip: Option<[Px; 2]>) {
        self.clip = clip;
    }

    fn triangle(&mut self, p: [Px; 3], color: Rgb, alpha: f64, smooth: [bool; 3]) {
        let area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if area == 0.0 || !area.is_finite() {
            return;
        }
        let s = area.signum();
        // inward unit normals of the edges, so that d > 0 inside
        let mut edges = [(0.0, 0.0, 0.0); 3];
        for i in 0..3 {
            let (a, b) = (p[i], p[(i + 1) % 3]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = (ex * ex + ey * ey).sqrt();
            let (nx, ny) = (-ey * s / len, ex * s / len);
            edges[i] = (nx, ny, -(nx * a[0] + ny * a[1]));
        }
        let lo = [p[0][0].min(p[1][0]).min(p[2][0]), p[0][1].min(p[1][1]).min(p[2][1])];
        let hi = [p[0][0].max(p[1][0]).max(p[2][0]), p[0][1].max(p[1][1]).max(p[2][1])];
        let Some((x0, x1, y0, y1)) = self.span(lo, hi, AA_RAMP_PX) else { return };
        let c = unit(color);
        for y in y0..y1 {
            for x in x0..x1 {
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                let mut cover: f64 = 1.0;
                for (i, &(nx, ny, k)) in edges.iter().enumerate() {
                    let d = nx * cx + ny * cy + k;
                    cover = cover.min(if smooth[i] { ramp(d) } else { f64::from(u8::from(d >= 0.0)) });
                }
                self.blend(x, y, c, cover * alpha);
            }
        }
    }

    fn disc(&mut self, c: Px, r: f64, color: Rgb, alpha: f64) {
        let rr = r.max(AA_RAMP_PX / 2.0);
        let faint = (r * r / (rr * rr)).min(1.0); // a disc smaller than a pixel is fainter instead
        let Some((x0, x1, y0, y1)) = self.span(c, c, rr + AA_RAMP_PX) else { return };
        let col = unit(color);
        for y in y0..y1 {
            for x in x0..x1 {
                let (dx, dy) = (x as f64 + 0.5 - c[0], y as f64 + 0.5 - c[1]);
                let d = (dx * dx + dy * dy).sqrt();
                self.blend(x, y, col, ramp(rr - d) * faint * alpha);
            }
        }
    }

    fn polyline(&mut self, pts: &[Px], w: f64, color: Rgb, alpha: f64) {
        let c = unit(color);
        match pts {
            [] => {}
            [p] => self.segment(*p, *p, w, c, alpha),
            _ => {
                for s in pts.windows(2) {
                    self.segment(s[0], s[1], w, c, alpha);
                }
            }
        }
    }
}

/// The SVG surface: elements in painting order, coordinates to 0.01 px.
#[derive(Debug, Clone)]
pub(super) struct Svg {
    width: usize,
    height: usize,
    body: String,
    clips: usize,
    clipping: bool,
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

fn opacity(kind: &str, alpha: f64) -> String {
    if alpha >= 1.0 { String::new() } else { format!(" {kind}-opacity=\"{alpha:.3}\"") }
}

impl Svg {
    /// An SVG document filled with `background`.
    pub(super) fn new(width: usize, height: usize, background: Rgb) -> Svg {
        let mut s = Svg { width, height, body: String::new(), clips: 0, clipping: false };
        let _ = writeln!(s.body, "<rect width=\"{width}\" height=\"{height}\" fill=\"{}\"/>", hex(background));
        s
    }

    /// The document's text.
    pub(super) fn finish(mut self) -> String {
        self.set_clip(None);
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n{}</svg>\n",
            self.body,
            w = self.width,
            h = self.height
        )
    }
}

fn points(pts: &[Px]) -> String {
    pts.iter().map(|p| format!("{:.2},{:.2}", p[0], p[1])).collect::<Vec<_>>().join(" ")
}

impl Painter for Svg {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn set_clip(&mut self, clip: Option<[Px; 2]>) {
        if self.clipping {
            self.body.push_str("</g>\n");
            self.clipping = false;
        }
        if let Some([lo, hi]) = clip {
            self.clips += 1;
            let _ = writeln!(
                self.body,
                "<clipPath id=\"clip{n}\"><rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\"/></clipPath><g clip-path=\"url(#clip{n})\">",
                lo[0],
                lo[1],
                hi[0] - lo[0],
                hi[1] - lo[1],
                n = self.clips
            );
            self.clipping = true;
        }
    }

    fn triangle(&mut self, p: [Px; 3], color: Rgb, alpha: f64, smooth: [bool; 3]) {
        // hard (shared) edges get a hairline of the fill's colour so a viewer's own
        // antialiasing does not open seams between neighbours
        let seam = if smooth.iter().all(|&s| s) || alpha < 1.0 {
            String::new()
        } else {
            format!(" stroke=\"{}\" stroke-width=\"0.5\" stroke-linejoin=\"round\"", hex(color))
        };
        let _ = writeln!(self.body, "<polygon points=\"{}\" fill=\"{}\"{}{seam}/>", points(&p), hex(color), opacity("fill", alpha));
    }

    fn disc(&mut self, c: Px, r: f64, color: Rgb, alpha: f64) {
        let _ = writeln!(
            self.body,
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"{}\"{}/>",
            c[0],
            c[1],
            r,
            hex(color),
            opacity("fill", alpha)
        );
    }

    fn polyline(&mut self, pts: &[Px], w: f64, color: Rgb, alpha: f64) {
        if pts.is_empty() {
            return;
        }
        let pts = if pts.len() == 1 { vec![pts[0], pts[0]] } else { pts.to_vec() };
        let _ = writeln!(
            self.body,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{w:.2}\" stroke-linecap=\"round\" stroke-linejoin=\"round\"{}/>",
            points(&pts),
            hex(color),
            opacity("stroke", alpha)
        );
    }
}

/// `[render.raster]` where a label is anchored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Anchor {
    /// `at` is the left end of the baseline.
    Left,
    /// `at` is the middle of the baseline.
    Centre,
}

/// The width of `text` in pixels at capital height `cap_px`.
pub(super) fn text_width(text: &str, cap_px: f64) -> f64 {
    let s = cap_px / FONT.cap_height;
    text.chars().filter_map(|c| FONT.glyph(c)).map(|g| g.advance * s).sum()
}

/// `[render.raster]` a label in the Hershey font: capital height `cap_px`, its baseline at `at`
/// (characters outside the font are skipped).
pub(super) fn text(p: &mut dyn Painter, text: &str, at: Px, cap_px: f64, color: Rgb, anchor: Anchor) {
    let s = cap_px / FONT.cap_height;
    let mut pen = match anchor {
        Anchor::Left => at[0],
        Anchor::Centre => at[0] - text_width(text, cap_px) / 2.0,
    };
    let w = (cap_px / 9.0).max(1.0);
    for ch in text.chars() {
        let Some(g) = FONT.glyph(ch) else { continue };
        for stroke in &g.strokes {
            let pts: Vec<Px> = stroke.iter().map(|q| [pen + q[0] * s, at[1] + (q[1] - FONT.baseline) * s]).collect();
            p.polyline(&pts, w, color, 1.0);
        }
        pen += g.advance * s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: Rgb = [255, 255, 255];

    /// The 8-bit red value of pixel `(x, y)` after `paint` on a 10 x 10 black canvas.
    fn red(paint: impl FnOnce(&mut Canvas), x: usize, y: usize) -> u8 {
        let mut c = Canvas::new(10, 10, [0, 0, 0]);
        paint(&mut c);
        c.into_raster().rgb[(y * 10 + x) * 3]
    }

    /// `[render.raster]` a segment's coverage from each pixel centre's distance, worked out by
    /// hand: a 2 px line along y = 5.25 covers the row whose centres lie 0.25 px from it fully,
    /// the rows 0.75 and 1.25 px away by `ramp(1 - d)` = 0.75 and 0.25 (191.25 and 63.75 of 255),
    /// and nothing 1.75 px away; a 0.5 px line is drawn a pixel wide at half strength (0.75 of
    /// coverage times 0.5: 95.6).
    #[test]
    fn a_segment_covers_pixels_by_distance() {
        let line = |w: f64| move |c: &mut Canvas| c.segment([1.0, 5.25], [9.0, 5.25], w, [1.0; 3], 1.0);
        assert_eq!([red(line(2.0), 5, 5), red(line(2.0), 5, 4), red(line(2.0), 5, 6), red(line(2.0), 5, 7)], [255, 191, 64, 0]);
        assert_eq!(red(line(0.5), 5, 5), 96);
        // beyond the end the cap is round: pixel (0, 5)'s centre is sqrt(0.5^2 + 0.25^2) = 0.559 px
        // from the end point, ramp(1 - 0.559) = 0.941 (240.0)
        assert_eq!(red(line(2.0), 0, 5), 240);
        // a segment of zero length is a dot of the line's width
        assert_eq!(red(|c: &mut Canvas| c.segment([5.5, 5.5], [5.5, 5.5], 2.0, [1.0; 3], 1.0), 5, 5), 255);
    }

    /// `[render.raster]` a disc's coverage, by hand: radius 2 around (5, 5): the pixel whose
    /// centre is 0.71 px away is full, the one 1.58 px away `ramp(2 - 1.58)` = 0.92 (234.3), the
    /// one 2.55 px away empty; a disc of radius 0.25 is a pixel-wide disc at (0.25 / 0.5)^2 = 1/4
    /// of the strength (63.75).
    #[test]
    fn a_disc_covers_pixels_by_distance() {
        let disc = |r: f64| move |c: &mut Canvas| c.disc([5.0, 5.0], r, WHITE, 1.0);
        assert_eq!([red(disc(2.0), 5, 5), red(disc(2.0), 6, 5), red(disc(2.0), 7, 5)], [255, 234, 0]);
        assert_eq!(red(|c: &mut Canvas| c.disc([5.5, 5.5], 0.25, WHITE, 1.0), 5, 5), 64);
        // half opacity blends halfway: 127.5 rounds to 128
        assert_eq!(red(|c: &mut Canvas| c.disc([5.0, 5.0], 2.0, WHITE, 0.5), 5, 5), 128);
    }

    /// `[render.raster]` a triangle: a pixel deep inside is full, one outside empty, one whose
    /// centre lies on a smooth edge half covered (127.5 rounds to 128), and the same edge left
    /// hard covers it fully (d >= 0 counts as inside).
    #[test]
    fn a_triangle_covers_inside_and_ramps_its_edges() {
        let tri = |smooth: bool| move |c: &mut Canvas| c.triangle([[0.5, 0.0], [0.5, 10.0], [10.0, 10.0]], WHITE, 1.0, [smooth; 3]);
        assert_eq!(red(tri(true), 2, 8), 255);
        assert_eq!(red(tri(true), 8, 2), 0);
        // pixel (0, 5): centre x = 0.5, on the edge x = 0.5
        assert_eq!(red(tri(true), 0, 5), 128);
        assert_eq!(red(tri(false), 0, 5), 255);
    }

    /// `[render.raster]` blending by hand: an opacity above 1 counts as 1, one at or below 0
    /// changes nothing (a negative one would push the pixel away from the colour), and a pixel
    /// off the canvas (x = width would be the next row's first) is left alone.
    #[test]
    fn blending_clamps_its_opacity_and_stays_on_the_canvas() {
        let mut c = Canvas::new(2, 2, [0, 0, 0]);
        c.blend(0, 0, [1.0; 3], 2.0);
        c.blend(1, 0, [1.0; 3], -1.0);
        c.blend(2, 0, [1.0; 3], 1.0);
        c.blend(0, 2, [1.0; 3], 1.0);
        c.blend(1, 1, [1.0, 0.5, 0.0], 0.5);
        assert_eq!(c.into_raster().rgb, vec![255, 255, 255, 0, 0, 0, 0, 0, 0, 128, 64, 0]);
    }

    /// `[render.raster]` a clip is taken to whole pixels, from floor(lo) to ceil(hi): clipped to
    /// (2.5, 3.5)-(6.5, 7.25), a triangle over the whole canvas paints columns 2 to 6 and rows 3
    /// to 7; a clip off the canvas paints nothing.
    #[test]
    fn clipping_keeps_whole_pixels() {
        let big = [[-5.0, -5.0], [30.0, -5.0], [-5.0, 30.0]];
        let mut c = Canvas::new(10, 10, [0, 0, 0]);
        c.set_clip(Some([[2.5, 3.5], [6.5, 7.25]]));
        c.triangle(big, WHITE, 1.0, [false; 3]);
        let r = c.into_raster();
        let lit = |x: usize, y: usize| r.rgb[(y * 10 + x) * 3] == 255;
        for y in 0..10 {
            for x in 0..10 {
                assert_eq!(lit(x, y), (2..7).contains(&x) && (3..8).contains(&y), "({x}, {y})");
            }
        }
        let mut c = Canvas::new(10, 10, [0, 0, 0]);
        c.set_clip(Some([[20.0, 20.0], [30.0, 30.0]]));
        c.triangle(big, WHITE, 1.0, [false; 3]);
        c.set_clip(None);
        c.disc([-10.0, 5.0], 2.0, WHITE, 1.0);
        c.disc([25.0, 5.0], 2.0, WHITE, 1.0);
        assert!(c.into_raster().rgb.iter().all(|&v| v == 0));
    }

    /// `[render.raster]` a triangle is the same whichever way round its corners go; one with
    /// its corners on a line, or a corner not a number, paints nothing.
    #[test]
    fn triangles_either_way_round_and_degenerate_ones() {
        let paint = |p: [Px; 3]| {
            let mut c = Canvas::new(10, 10, [0, 0, 0]);
            c.triangle(p, WHITE, 1.0, [true; 3]);
            c.into_raster().rgb
        };
        let ccw = paint([[0.5, 0.0], [0.5, 10.0], [10.0, 10.0]]);
        assert_eq!(ccw, paint([[0.5, 0.0], [10.0, 10.0], [0.5, 10.0]]));
        assert!(ccw.contains(&255));
        assert!(paint([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]]).iter().all(|&v| v == 0));
        assert!(paint([[1.0, 1.0], [f64::NAN, 5.0], [9.0, 1.0]]).iter().all(|&v| v == 0));
    }

    /// `[render.raster]` a rectangle and the same square as a convex polygon, by hand: the square
    /// from (2.25, 2.25) to (6.75, 6.75) covers the pixels whose centres lie 0.25 px inside its
    /// sides by ramp(0.25) = 0.75 (191.25 -> 191) on all four sides (every outline edge smooth),
    /// a pixel whose centre lies on its diagonal fully (the two halves' shared edge is hard), and
    /// the pixels 0.75 px outside not at all; two corners are no polygon.
    #[test]
    fn rectangles_and_convex_polygons_by_hand() {
        let (a, b) = ([2.25, 2.25], [6.75, 6.75]);
        let rect = |c: &mut Canvas| c.rect(a, b, WHITE, 1.0);
        let square = |c: &mut Canvas| c.convex(&[a, [6.75, 2.25], b, [2.25, 6.75]], WHITE, 1.0);
        for x in 0..10 {
            for y in 0..10 {
                assert_eq!(red(rect, x, y), red(square, x, y), "({x}, {y})");
            }
        }
        let at = |x, y| red(rect, x, y);
        assert_eq!([at(4, 4), at(3, 3), at(5, 5)], [255, 255, 255], "the diagonal and inside");
        assert_eq!([at(4, 2), at(6, 4), at(4, 6), at(2, 4)], [191, 191, 191, 191], "the four sides");
        assert_eq!([at(4, 1), at(7, 4), at(4, 7), at(1, 4)], [0, 0, 0, 0], "outside");
        assert!((0..100).all(|i| red(|c: &mut Canvas| c.convex(&[a, b], WHITE, 1.0), i % 10, i / 10) == 0));
    }
}
