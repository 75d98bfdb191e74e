//! The initial representation of the stick (paper section 2), in the stick's body frame:
//! x and y across the stick, z along the axis d, the tip at `z = +L/2`, the held end at `-L/2`.
//!
//! Clauses: `[particles.frame]`, `[particles.tip-rings]`, `[particles.uniform]`,
//! `[particles.inset]`, `[particles.surface]`, `[particles.order]`.

use crate::geom::Exact;
use crate::geom::convex_hull;
use crate::model::scene::{Chalk, Reading, Representation};
use crate::num::rng::SplitMix64;
use crate::num::vec::Vec3;

/// What a particle was generated as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParticleKind {
    /// A point of the tip disc (paper Figure 4, "a dense plane of particles at the tip").
    Tip,
    /// A point of an evenly spaced ring (Figure 4, "circular edge particles").
    Ring,
    /// A random point of the uniform field (Figures 2 and 3).
    Volume,
}

/// The generated field, in creation order (`[particles.order]`): ids are indices.
#[derive(Debug, Clone)]
pub struct ParticleField {
    /// Body-frame positions, m.
    pub body: Vec<Vec3>,
    /// Whether the particle takes part in contact (`[particles.surface]`).
    pub surface: Vec<bool>,
    /// What each particle was generated as.
    pub kind: Vec<ParticleKind>,
}

/// Tries allowed to the rejection sampler before it gives up on a draw; the chance of needing
/// more than this is below 1e-600 (acceptance is at least pi/4 per try), so it never happens,
/// but it makes termination a fact rather than a probability.
pub const MAX_REJECTION_TRIES: u32 = 1000;

/// `[particles.inset]` how far particle centres sit inside the stick's geometric surface:
/// 0 in the literal reading (centres on the surface, Figure 3's `x^2 + y^2 = 1`), the particle
/// radius in the physical reading (each sphere lies inside the stick and touches its surface).
pub fn inset(chalk: &Chalk, reading: Reading) -> f64 {
    match reading {
        Reading::Literal => 0.0,
        Reading::Physical | Reading::Wear => chalk.particle_radius_m,
    }
}

/// `[particles.inset]` `[step.recede.consumed]` the body z of the back of the field, the held end
/// `-L/2 + inset`: the lowest a particle is placed, and past which a receded one is worn away.
pub fn z_back(chalk: &Chalk, reading: Reading) -> f64 {
    -chalk.length_m / 2.0 + inset(chalk, reading)
}

/// `[step.recede.consumed]` whether a particle at body z is worn away: past the held end
/// (`z < z_back`, [`z_back`]).
pub fn past_the_back(z: f64, z_back: f64) -> bool {
    z < z_back
}

/// The inset geometry of `[particles.inset]`: `Rd = R - inset`, `z_tip`, `z_back`.
struct Inset {
    rd: f64,
    z_tip: f64,
    z_back: f64,
}

impl Inset {
    fn new(chalk: &Chalk, reading: Reading) -> Inset {
        let inset = inset(chalk, reading);
        Inset { rd: chalk.radius_m - inset, z_tip: chalk.length_m / 2.0 - inset, z_back: z_back(chalk, reading) }
    }
}

/// Build the field for `chalk` in `reading`, drawing from `[rng.splitmix64]` seeded with `seed`.
pub fn generate(chalk: &Chalk, reading: Reading, seed: u64) -> ParticleField {
    let mut f = ParticleField { body: Vec::new(), surface: Vec::new(), kind: Vec::new() };
    let g = Inset::new(chalk, reading);
    match chalk.representation {
        Representation::TipRings => {
            tip_disc(&mut f, chalk, &g);
            rings(&mut f, chalk, &g);
        }
        Representation::Uniform => uniform(&mut f, chalk, reading, seed, &g),
    }
    f
}

/// `[particles.tip-rings]` the tip disc: the square grid of spacing s, points strictly inside
/// the circle of radius `Rd`, rows by y then x, both ascending (`j, i = -M, -M + 1, ..., M`,
/// both ends included).
fn tip_disc(f: &mut ParticleField, chalk: &Chalk, g: &Inset) {
    let s = chalk.tip_spacing_m;
    let m = (g.rd / s).floor() as i64;
    for j in -m..=m {
        for i in -m..=m {
            let x = i as f64 * s;
            let y = j as f64 * s;
            if x * x + y * y < g.rd * g.rd {
                f.push(Vec3::new(x, y, g.z_tip), true, ParticleKind::Tip);
            }
        }
    }
}

/// `[particles.tip-rings]` the rings: ring k at `z_tip - k * ring_spacing` for `k = 0, 1, ...,
/// K` (K included), K the largest with z still at or above `z_back`; point m of a ring at angle
/// `(2 pi m) / sides` for `m = 0, 1, ..., sides - 1`, its cos and sin correctly rounded
/// (CORE-MATH, so every language can reproduce them bit for bit: CRlibm and MPFR give the same).
fn rings(f: &mut ParticleField, chalk: &Chalk, g: &Inset) {
    let rs = chalk.ring_spacing_m;
    let k_max = ((g.z_tip - g.z_back) / rs).floor() as i64;
    for k in 0..=k_max {
        let z = g.z_tip - k as f64 * rs;
        for mm in 0..chalk.sides {
            let theta = std::f64::consts::TAU * mm as f64 / chalk.sides as f64;
            f.push(Vec3::new(g.rd * core_math::cos(theta), g.rd * core_math::sin(theta), z), true, ParticleKind::Ring);
        }
    }
}

/// `[particles.uniform]` literal: Figure 3's "x, y = Rand[-r, r] where x^2 + y^2 = 1" read as:
/// draw x and y in [-R, R), then scale the pair onto the circle of radius R. Every particle lies
/// on the lateral surface.
fn on_circle(rng: &mut SplitMix64, rd: f64) -> (f64, f64) {
    for _ in 0..MAX_REJECTION_TRIES {
        let x = rng.uniform(-rd, rd);
        let y = rng.uniform(-rd, rd);
        let rho = (x * x + y * y).sqrt();
        if rho > 0.0 {
            return (x * rd / rho, y * rd / rho);
        }
    }
    (rd, 0.0)
}

/// `[particles.uniform]` physical: uniform in the disc of radius `Rd` by rejection from the square.
fn in_disc(rng: &mut SplitMix64, rd: f64) -> (f64, f64) {
    for _ in 0..MAX_REJECTION_TRIES {
        let x = rng.uniform(-rd, rd);
        let y = rng.uniform(-rd, rd);
        if x * x + y * y <= rd * rd {
            return (x, y);
        }
    }
    (0.0, 0.0)
}

/// `[particles.uniform]` the uniform field, x then y then z per particle, and which take part in
/// contact (`[particles.surface]`).
fn uniform(f: &mut ParticleField, chalk: &Chalk, reading: Reading, seed: u64, g: &Inset) {
    let mut rng = SplitMix64::new(seed);
    for _ in 0..chalk.particles {
        let (x, y) = match reading {
            Reading::Literal => on_circle(&mut rng, g.rd),
            Reading::Physical | Reading::Wear => in_disc(&mut rng, g.rd),
        };
        let z = rng.uniform(g.z_back, g.z_tip);
        // [particles.surface] literal: every particle is on the lateral surface; physical: the
        // hull's vertices, selected once the field is complete (below).
        f.push(Vec3::new(x, y, z), reading == Reading::Literal, ParticleKind::Volume);
    }
    if reading != Reading::Literal {
        f.surface = hull_surface(&f.body, &vec![true; f.body.len()]);
    }
}

/// `[particles.surface]` the physical uniform field's surface: which of the `live` particles
/// (at body positions `body`) are vertices of the exact convex hull of the live ones (paper
/// Figure 2, "surface particles are determined by their presence in the ... convex hull"),
/// the hull's canonical corners (`[hull.canonical]`: a particle on a face or an edge but not a
/// corner is not a vertex; of coincident particles, the smallest id). When the live particles
/// span no volume (fewer than 4, or all coplanar), every live particle is a surface particle.
/// Never a live particle outside a hull: the exact kernel decides every test.
pub fn hull_surface(body: &[Vec3], live: &[bool]) -> Vec<bool> {
    let ids: Vec<usize> = (0..body.len()).filter(|&i| live[i]).collect();
    let pts: Vec<Vec3> = ids.iter().map(|&i| body[i]).collect();
    let mut surface = vec![false; body.len()];
    match convex_hull::<Exact>(&pts) {
        Ok(h) => {
            for v in h.vertices() {
                surface[ids[v as usize]] = true;
            }
        }
        // no volume (or, never for a stick's coordinates, outside `[hull.input.range]`)
        Err(_) => {
            for &i in &ids {
                surface[i] = true;
            }
        }
    }
    surface
}

impl ParticleField {
    fn push(&mut self, p: Vec3, surface: bool, kind: ParticleKind) {
        self.body.push(p);
        self.surface.push(surface);
        self.kind.push(kind);
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.body.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }
}
