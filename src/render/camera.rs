//! `[render.camera]` an orthographic camera: world points to picture pixels and a depth. The
//! model only translates the stick (section 3.1: "Apply T to all particles"), so one fixed
//! camera per picture is enough; orthographic, so a picture's scale is one number and a
//! framing is a bounding box.

use crate::num::vec::{Vec3, cross, dot, norm};

use super::paint::Px;

/// An orthographic camera looking along `forward`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Camera {
    /// Unit vector to the picture's right (world).
    pub right: Vec3,
    /// Unit vector up the picture (world).
    pub up: Vec3,
    /// Unit viewing direction, from the eye into the scene (world).
    pub forward: Vec3,
    /// The world point at the picture's centre.
    pub center: Vec3,
    /// Pixels per metre.
    pub px_per_m: f64,
    /// Picture width, pixels.
    pub width: usize,
    /// Picture height, pixels.
    pub height: usize,
}

fn unit(v: Vec3) -> Vec3 {
    let n = norm(&v);
    assert!(n > 0.0 && n.is_finite(), "a camera direction must be a non-zero finite vector");
    v / n
}

impl Camera {
    /// The camera looking along `forward` with `up_hint` as near to the picture's up as it can
    /// be, framing `points` with `margin_px` to spare on every side (the scale is the largest
    /// that fits both ways).
    pub(super) fn framing(forward: Vec3, up_hint: Vec3, points: &[Vec3], width: usize, height: usize, margin_px: f64) -> Camera {
        let forward = unit(forward);
        let right = unit(cross(&forward, &up_hint));
        let up = cross(&right, &forward);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            let q = [dot(p, &right), dot(p, &up)];
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        if points.is_empty() {
            (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
        }
        let span = [(hi[0] - lo[0]).max(1e-12), (hi[1] - lo[1]).max(1e-12)];
        let px_per_m = ((width as f64 - 2.0 * margin_px) / span[0]).min((height as f64 - 2.0 * margin_px) / span[1]);
        let depth = points.iter().map(|p| dot(p, &forward)).sum::<f64>() / points.len().max(1) as f64;
        let center = right * ((lo[0] + hi[0]) / 2.0) + up * ((lo[1] + hi[1]) / 2.0) + forward * depth;
        Camera { right, up, forward, center, px_per_m, width, height }
    }

    /// `[render.camera]` the pixel a world point falls on, and its depth along `forward`, m
    /// (larger is farther).
    pub(super) fn project(&self, p: &Vec3) -> (Px, f64) {
        let d = p - self.center;
        let x = self.width as f64 / 2.0 + dot(&d, &self.right) * self.px_per_m;
        let y = self.height as f64 / 2.0 - dot(&d, &self.up) * self.px_per_m;
        ([x, y], dot(&d, &self.forward))
    }

    /// The world point of pixel `px` on the plane through the picture's centre facing the
    /// camera; the ray through it runs along `forward`.
    pub(super) fn unproject(&self, px: Px) -> Vec3 {
        let x = (px[0] - self.width as f64 / 2.0) / self.px_per_m;
        let y = (self.height as f64 / 2.0 - px[1]) / self.px_per_m;
        self.center + self.right * x + self.up * y
    }

    /// `[render.visibility]` whether a face with outward normal `n` faces the camera.
    pub(super) fn faces(&self, n: &Vec3) -> bool {
        dot(n, &self.forward) < 0.0
    }
}

/// A view direction from azimuth and elevation, degrees, in the frame `(e1, e2, e3)`: the eye
/// sits at `cos(el) cos(az) e1 + cos(el) sin(az) e2 + sin(el) e3` and looks toward the origin
/// (cos and sin from core-math, correctly rounded, the same on every platform).
pub(super) fn view_from(e1: &Vec3, e2: &Vec3, e3: &Vec3, azimuth_deg: f64, elevation_deg: f64) -> Vec3 {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    let eye = e1 * (core_math::cos(el) * core_math::cos(az)) + e2 * (core_math::cos(el) * core_math::sin(az)) + e3 * core_math::sin(el);
    -eye
}
