//! `[board.texture]` the board's surface, on which the wear reading lays its chalk: a seeded
//! random field of heights (a Gaussian field of RMS `board.roughness_m` and correlation length
//! `board.roughness_length_m`), and how deep into it a pressed stick reaches (`[board.contact]`).
//! A model change beyond the paper; the measured defect it fixes is in `spec/wear.md`.

use crate::num::rng::SplitMix64;

/// The texture of one board: its seed and scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Texture {
    /// The field's seed (from `run.seed`).
    pub seed: u64,
    /// `board.roughness_length_m`: the spacing of the field's lattice, m.
    pub length_m: f64,
    /// `board.roughness_m`: the RMS height, m.
    pub roughness_m: f64,
    /// `chalk.layer_stiffness_pa_m`: the pressure per metre of the chalk's worn face pressed into
    /// the texture, Pa/m.
    pub stiffness_pa_m: f64,
}

/// `[board.texture]` what is mixed into `run.seed` for the board's field, so the field is not the
/// particles' stream.
pub const TEXTURE_SEED_MIX: u64 = 0x7E57_0B0A_2D5E_ED01;

/// `[board.contact]` the bisection's bracket for the contact level, in RMS heights: beyond 38 the
/// Gaussian tail underflows binary64 (no cell is reached); below -38 every cell is.
pub const LEVEL_BRACKET: f64 = 38.0;

/// `[board.contact]` bisection steps for the contact level: each halves the bracket, so 64 reach
/// the rounding of binary64 from a bracket of 76.
pub const LEVEL_STEPS: u32 = 64;

impl Texture {
    /// `[board.texture]` the field's value at lattice node `(a, b)`: a standard Gaussian from
    /// SplitMix64 seeded with `seed ^ (a * 0x9E3779B97F4A7C15) ^ (b * 0xC2B2AE3D27D4EB4F)` (wrapping
    /// products of the two's-complement bits): `u1 = 1 - next_unit`, `u2 = next_unit`,
    /// `sqrt(-2 log u1) * cos(2 pi u2)` (Box-Muller; log and cos correctly rounded, CORE-MATH).
    pub fn node(&self, a: i64, b: i64) -> f64 {
        let key = self.seed ^ (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        let mut g = SplitMix64::new(key);
        let u1 = 1.0 - g.next_unit();
        let u2 = g.next_unit();
        (-2.0 * core_math::log(u1)).sqrt() * core_math::cos(std::f64::consts::TAU * u2)
    }

    /// `[board.texture]` the field at board point `(u, v)`, in RMS heights (a standard Gaussian
    /// at every point): with `x = u / L`, `y = v / L` (`L` the lattice spacing), `a = floor(x)`,
    /// `b = floor(y)`, `sx = fx fx (3 - 2 fx)` for `fx = x - a` (and `sy` alike), the four nodes'
    /// weights `(1 - sx)(1 - sy)`, `sx (1 - sy)`, `(1 - sx) sy`, `sx sy` (in that order `w0..w3`);
    /// the value is `(w0 g00 + w1 g10 + w2 g01 + w3 g11) / sqrt(w0 w0 + w1 w1 + w2 w2 + w3 w3)`,
    /// each sum left to right.
    pub fn height_at(&self, u: f64, v: f64) -> f64 {
        self.height_with(u, v, &mut |a, b| self.node(a, b))
    }

    /// [`Texture::height_at`] with the nodes' values from `node` (a cache of [`Texture::node`]:
    /// the same numbers, each node drawn once instead of once per cell around it).
    pub fn height_with(&self, u: f64, v: f64, node: &mut dyn FnMut(i64, i64) -> f64) -> f64 {
        let (x, y) = (u / self.length_m, v / self.length_m);
        let (a, b) = (x.floor(), y.floor());
        let (fx, fy) = (x - a, y - b);
        let sx = fx * fx * (3.0 - 2.0 * fx);
        let sy = fy * fy * (3.0 - 2.0 * fy);
        let w = [(1.0 - sx) * (1.0 - sy), sx * (1.0 - sy), (1.0 - sx) * sy, sx * sy];
        let (a, b) = (a as i64, b as i64);
        let g = [node(a, b), node(a + 1, b), node(a, b + 1), node(a + 1, b + 1)];
        (w[0] * g[0] + w[1] * g[1] + w[2] * g[2] + w[3] * g[3]) / (w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]).sqrt()
    }

    /// `[board.contact]` how deep a face pressed with `pressure_pa` reaches into the texture: the
    /// level `z` (in RMS heights) such that the chalk, a layer of stiffness `k` pressed onto the
    /// heights above `z`, carries the pressure: `p / (k s) = G(z)`, `G(z) = phi(z) - z Q(z)`
    /// (`phi` the standard normal density `exp(-z z / 2) / sqrt(2 pi)`, `Q(z) = erfc(z / sqrt 2) / 2`
    /// its upper tail, CORE-MATH's exp and erfc): the mean overlap of a Gaussian field with a plane
    /// at `z`. `G` falls from infinity to 0, so the level is found by bisection of
    /// `[-LEVEL_BRACKET, LEVEL_BRACKET]`, [`LEVEL_STEPS`] halvings, keeping the half whose
    /// `G(mid) >= target` holds the level (`mid = (lo + hi) / 2`; `lo = mid` when
    /// `G(mid) > target`, else `hi = mid`), the result `(lo + hi) / 2`. The fraction of the board
    /// the face touches is `Q(z)`.
    pub fn contact_level(&self, pressure_pa: f64) -> f64 {
        let target = pressure_pa / (self.stiffness_pa_m * self.roughness_m);
        let (mut lo, mut hi) = (-LEVEL_BRACKET, LEVEL_BRACKET);
        for _ in 0..LEVEL_STEPS {
            let mid = (lo + hi) / 2.0;
            if overlap(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo + hi) / 2.0
    }
}

/// `[board.contact]` the standard normal's upper tail `Q(z) = erfc(z / sqrt 2) / 2`.
pub fn upper_tail(z: f64) -> f64 {
    0.5 * core_math::erfc(z / std::f64::consts::SQRT_2)
}

/// `[board.contact]` `G(z) = phi(z) - z Q(z)`, the mean overlap of a standard Gaussian field with
/// the plane at `z`, evaluated in that order.
pub fn overlap(z: f64) -> f64 {
    let phi = core_math::exp(-(z * z) / 2.0) / (std::f64::consts::TAU).sqrt();
    phi - z * upper_tail(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture() -> Texture {
        Texture { seed: 7, length_m: 2e-4, roughness_m: 1e-6, stiffness_pa_m: 1e11 }
    }

    /// `[board.texture]` the field is a standard Gaussian at every point: mean 0 and variance 1
    /// over many points (to sampling error), at nodes and between them alike; it is smooth on
    /// the scale of a lattice cell and repeats nothing across it; the same seed gives the same
    /// field, another seed another.
    #[test]
    fn the_field_is_a_smooth_standard_gaussian() {
        let t = texture();
        let (mut s1, mut s2, mut n) = (0.0, 0.0, 0.0);
        for i in 0..200 {
            for j in 0..200 {
                let g = t.height_at(i as f64 * 0.37e-4, j as f64 * 0.41e-4);
                s1 += g;
                s2 += g * g;
                n += 1.0;
            }
        }
        let (mean, var) = (s1 / n, s2 / n - (s1 / n) * (s1 / n));
        assert!(mean.abs() < 0.1 && (var - 1.0).abs() < 0.1, "mean {mean}, variance {var}");
        // smooth: neighbours 1 um apart differ little; points a lattice spacing apart are unlike
        let near =
            (0..100).map(|k| (t.height_at(k as f64 * 1e-3, 0.0) - t.height_at(k as f64 * 1e-3 + 1e-6, 0.0)).abs()).fold(0.0, f64::max);
        assert!(near < 0.2, "{near}");
        assert_eq!(t.height_at(3e-4, 5e-4), texture().height_at(3e-4, 5e-4));
        assert_ne!(t.height_at(3e-4, 5e-4), Texture { seed: 8, ..t }.height_at(3e-4, 5e-4));
        // at a node the value is the node's own
        assert_eq!(t.height_at(2.0 * 2e-4, 3.0 * 2e-4), t.node(2, 3));
    }

    /// `[board.contact]` G is the Gaussian's mean overlap: G(0) = 1 / sqrt(2 pi), G falls, G(z) ->
    /// -z far below and -> 0 far above; the level carries the pressure (G(level) = p / (k s) to
    /// rounding), falls as the pressure grows, and the touched fraction Q(level) rises with it.
    #[test]
    fn the_level_carries_the_pressure() {
        assert!((overlap(0.0) - 1.0 / std::f64::consts::TAU.sqrt()).abs() < 1e-15);
        assert!((overlap(-10.0) - 10.0).abs() < 1e-12 && overlap(10.0) < 1e-20);
        let t = texture();
        let mut last = f64::INFINITY;
        for p in [1e3, 1e4, 3e4, 1e5, 3e5, 1e6] {
            let z = t.contact_level(p);
            assert!((overlap(z) - p / 1e5).abs() <= 1e-12 * (1.0 + p / 1e5), "p {p}: z {z}");
            assert!(z < last);
            last = z;
        }
        assert!(upper_tail(t.contact_level(2e4)) < upper_tail(t.contact_level(2e5)));
        assert!(t.contact_level(0.0) >= LEVEL_BRACKET - 1e-9, "no pressure reaches nothing");
    }
}
