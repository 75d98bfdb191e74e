//! Panels of a figure: a painter that draws into a sub-rectangle of another, and the palette the
//! figures share (the paper's colours: black particles, red for the surface or a penetration,
//! blue for a pushed-out particle, green for a broken bond).

use super::paint::{Anchor, Painter, Px, Rgb, text};

/// Paper white.
pub(super) const WHITE: Rgb = [255, 255, 255];
/// Particles with no other role.
pub(super) const BLACK: Rgb = [24, 24, 24];
/// The paper's red: hull vertices (Figure 2), ring particles (Figure 4), penetrations (Figure 5).
pub(super) const RED: Rgb = [214, 32, 32];
/// The paper's blue: particles pushed out of the board (Figures 5 and 7).
pub(super) const BLUE: Rgb = [32, 82, 214];
/// The paper's green: broken bonds and receded particles (Figures 5 and 7).
pub(super) const GREEN: Rgb = [24, 160, 64];
/// Particles drawn only for context.
pub(super) const GREY: Rgb = [176, 176, 176];
/// Lines drawn only for context (wireframes, the board's edge).
pub(super) const LIGHT: Rgb = [210, 210, 210];
/// Labels.
pub(super) const INK: Rgb = [40, 40, 40];
/// Capital height of a figure's title, pixels.
pub(super) const TITLE_PX: f64 = 18.0;
/// Capital height of a panel's label, pixels.
pub(super) const LABEL_PX: f64 = 13.0;

/// A painter that draws into the rectangle at `origin` of size `size` of another one, clipped
/// to it while the panel lives (panels do not nest: dropping one stops all clipping).
pub(super) struct Panel<'a, P: Painter + ?Sized> {
    inner: &'a mut P,
    origin: Px,
    size: (usize, usize),
}

impl<'a, P: Painter + ?Sized> Panel<'a, P> {
    /// The panel at `origin` (pixels) of `size` in `inner`.
    pub(super) fn new(inner: &'a mut P, origin: Px, size: (usize, usize)) -> Panel<'a, P> {
        inner.set_clip(Some([origin, [origin[0] + size.0 as f64, origin[1] + size.1 as f64]]));
        Panel { inner, origin, size }
    }

    fn at(&self, p: Px) -> Px {
        [p[0] + self.origin[0], p[1] + self.origin[1]]
    }
}

impl<P: Painter + ?Sized> Drop for Panel<'_, P> {
    fn drop(&mut self) {
        self.inner.set_clip(None);
    }
}

impl<P: Painter + ?Sized> Painter for Panel<'_, P> {
    fn size(&self) -> (usize, usize) {
        self.size
    }

    fn set_clip(&mut self, clip: Option<[Px; 2]>) {
        let full = [self.origin, [self.origin[0] + self.size.0 as f64, self.origin[1] + self.size.1 as f64]];
        self.inner.set_clip(Some(clip.map_or(full, |[lo, hi]| [self.at(lo), self.at(hi)])));
    }

    fn triangle(&mut self, p: [Px; 3], color: Rgb, alpha: f64, smooth: [bool; 3]) {
        let q = p.map(|x| self.at(x));
        self.inner.triangle(q, color, alpha, smooth);
    }

    fn disc(&mut self, c: Px, r: f64, color: Rgb, alpha: f64) {
        let c = self.at(c);
        self.inner.disc(c, r, color, alpha);
    }

    fn polyline(&mut self, pts: &[Px], w: f64, color: Rgb, alpha: f64) {
        let q: Vec<Px> = pts.iter().map(|&p| self.at(p)).collect();
        self.inner.polyline(&q, w, color, alpha);
    }
}

/// A figure's title at the top left.
pub(super) fn title(p: &mut dyn Painter, s: &str) {
    text(p, s, [16.0, 12.0 + TITLE_PX], TITLE_PX, INK, Anchor::Left);
}

/// A panel's label, centred under its top edge.
pub(super) fn label(p: &mut dyn Painter, s: &str) {
    let (w, _) = p.size();
    text(p, s, [w as f64 / 2.0, 8.0 + LABEL_PX], LABEL_PX, INK, Anchor::Centre);
}

/// A legend: a disc of each colour and its meaning, in a row from `at`.
pub(super) fn legend(p: &mut dyn Painter, at: Px, items: &[(Rgb, &str)]) {
    let mut x = at[0];
    for (c, s) in items {
        p.disc([x + 5.0, at[1] - LABEL_PX / 2.0], 5.0, *c, 1.0);
        text(p, s, [x + 16.0, at[1]], LABEL_PX, INK, Anchor::Left);
        x += 16.0 + super::paint::text_width(s, LABEL_PX) + 24.0;
    }
}
