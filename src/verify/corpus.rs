//! Point sets for comparing hulls (`chalk hull-compare`, benches, tests): each is generated from
//! a seed, so every run and every machine sees the same points (`[hull.corpus]`).

use crate::model::{Scene, ValidScene};
use crate::num::rng::SplitMix64;
use crate::num::vec::Vec3;
use crate::sim::Simulation;

/// A named point set.
#[derive(Debug, Clone)]
pub struct PointSet {
    /// Short name, also the file stem when written out.
    pub name: String,
    /// What it is and why it is hard.
    pub about: String,
    /// The points.
    pub points: Vec<Vec3>,
}

fn unit_ball(g: &mut SplitMix64) -> Vec3 {
    loop {
        let p = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
        let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        if r2 <= 1.0 && r2 > 1e-6 {
            return p;
        }
    }
}

fn on_sphere(g: &mut SplitMix64) -> Vec3 {
    let p = unit_ball(g);
    let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    p.map(|c| c / r)
}

/// `n` points uniform in the unit ball.
pub fn ball(n: usize, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    (0..n).map(|_| unit_ball(&mut g)).collect()
}

/// `n` points on the unit sphere (each within rounding of radius 1: every point is a vertex in
/// exact arithmetic only if it is extreme, which rounding may spoil).
pub fn sphere(n: usize, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    (0..n).map(|_| on_sphere(&mut g)).collect()
}

/// rbox `s W<w>`: points on the unit sphere moved radially by up to `w` (a thin shell).
pub fn shell(n: usize, w: f64, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let p = on_sphere(&mut g);
            let s = 1.0 - g.uniform(0.0, w);
            p.map(|c| c * s)
        })
        .collect()
}

/// rbox `s C1,<r>`: points on the unit sphere, each with a second point within `r` of it.
pub fn pairs(n: usize, r: f64, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    let mut v = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let p = on_sphere(&mut g);
        v.push(p);
        let d = unit_ball(&mut g);
        v.push(Vec3::new(p[0] + r * d[0], p[1] + r * d[1], p[2] + r * d[2]));
    }
    v
}

/// `n` points uniform in a cube of side `size` centred at (1, 1, 1): large offset, tiny features.
pub fn cluster(n: usize, size: f64, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    (0..n).map(|_| Vec3::from([0, 1, 2].map(|_| 1.0 + g.uniform(-size / 2.0, size / 2.0)))).collect()
}

/// The integer lattice `{0..k}^3`: every face has many exactly coplanar points.
pub fn lattice(k: u32) -> Vec<Vec3> {
    let mut v = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                v.push(Vec3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    v
}

/// Points on the six faces of the unit cube, as multiples of 1/k: coplanar points on every facet
/// and collinear points on every edge.
pub fn cube_faces(k: u32, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    let mut v = Vec::new();
    for axis in 0..3 {
        for side in [0.0, 1.0] {
            for _ in 0..(k * k) {
                let mut p = Vec3::zeros();
                for (j, c) in p.iter_mut().enumerate() {
                    *c = if j == axis { side } else { (g.next_u64() % (k as u64 + 1)) as f64 / k as f64 };
                }
                v.push(p);
            }
        }
    }
    v
}

/// `n` points exactly in one tilted plane (integer combinations of two integer vectors): no hull.
pub fn coplanar(n: usize, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    let (u, w) = ([1.0, 2.0, 3.0], [-2.0, 1.0, 5.0]);
    (0..n)
        .map(|_| {
            let (a, b) = ((g.next_u64() % 1000) as f64, (g.next_u64() % 1000) as f64);
            Vec3::new(a * u[0] + b * w[0], a * u[1] + b * w[1], a * u[2] + b * w[2])
        })
        .collect()
}

/// A ball of `n` points with every point repeated three times, shuffled.
pub fn duplicates(n: usize, seed: u64) -> Vec<Vec3> {
    let b = ball(n, seed);
    let mut v: Vec<Vec3> = b.iter().chain(&b).chain(&b).copied().collect();
    let mut g = SplitMix64::new(seed ^ 0xD0D0);
    for i in (1..v.len()).rev() {
        let j = (g.next_u64() % (i as u64 + 1)) as usize;
        v.swap(i, j);
    }
    v
}

/// The world positions of a stick at the tilt of the writing scene (axis `[0.3, 0.1, -1]`), in
/// the tip-rings representation with about `10 k^2` points (`k` sets sides `4k`, `2k + 1`
/// rings and a tip grid of about `2 k^2` points), or the uniform one with `n = 10 k^2` points.
pub fn chalk_stick(k: u32, uniform: bool) -> Vec<Vec3> {
    let scene = Scene::from_toml_str(&stick_toml(k, uniform)).expect("corpus scene is valid");
    stick_points(&scene).expect("a corpus stick runs")
}

/// The scene of [`chalk_stick`].
fn stick_toml(k: u32, uniform: bool) -> String {
    let (r, l) = (0.005, 0.08);
    if uniform {
        format!("[chalk]\nrepresentation = \"uniform\"\nparticles = {}\naxis = [0.3, 0.1, -1.0]\n", 10 * k * k)
    } else {
        format!(
            "[chalk]\naxis = [0.3, 0.1, -1.0]\nsides = {}\nring_spacing_m = {:?}\ntip_spacing_m = {:?}\nparticle_radius_m = {:?}\n",
            4 * k,
            l / (2.0 * k as f64),
            r / (0.8 * k as f64),
            (r / (0.8 * k as f64)) / 4.0
        )
    }
}

/// `[hull.corpus]` why a point set cannot be generated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CorpusError {
    /// Not one of [`KINDS`].
    #[error("unknown kind `{0}`; allowed: {names}", names = KINDS.iter().map(|k| k.0).collect::<Vec<_>>().join(", "))]
    UnknownKind(String),
    /// More points than the kind can have.
    #[error(
        "{kind} of {n} points: allowed range 1 to {max} for this kind (a chalk stick has at most {} particles, [scene.contradictions])",
        crate::model::MAX_PARTICLES
    )]
    TooMany {
        /// The kind.
        kind: String,
        /// The points asked for.
        n: usize,
        /// The most it can have.
        max: usize,
    },
}

/// `[hull.corpus]` the most points [`generate`] makes of `kind`: the chalk sticks are scenes, so
/// at most [`crate::model::MAX_PARTICLES`] particles (the tip-rings stick's `k` grows as
/// `sqrt(n / 10)`, so its limit is the largest `n` whose `k` still fits); the other kinds have
/// no limit of their own (`usize::MAX`).
pub fn max_points(kind: &str) -> usize {
    match kind {
        "chalk-uniform" => crate::model::MAX_PARTICLES as usize,
        "chalk-tip-rings" => {
            let fits = |k: u32| Scene::from_toml_str(&stick_toml(k, false)).is_ok();
            let (mut lo, mut hi) = (3u32, 100_000u32);
            while lo + 1 < hi {
                let mid = lo + (hi - lo) / 2;
                if fits(mid) { lo = mid } else { hi = mid }
            }
            // round(sqrt(n / 10)) <= lo exactly while n < 10 (lo + 1/2)^2
            let edge = 10.0 * (f64::from(lo) + 0.5).powi(2);
            (edge.ceil() as usize).saturating_sub(1)
        }
        _ => usize::MAX,
    }
}

/// The placed stick's particles (world frame), before any step.
fn stick_points(scene: &ValidScene) -> Option<Vec<Vec3>> {
    let sim = Simulation::new(scene).ok()?;
    Some(sim.stick().world_positions())
}

/// The comparison corpus at `scale` (1.0: the default sizes, about 0.4 million points in all).
pub fn corpus(scale: f64) -> Vec<PointSet> {
    let n = |base: f64| ((base * scale).round() as usize).max(8);
    let k = |base: f64| ((base * scale.sqrt()).round() as u32).max(3);
    let set = |name: &str, about: &str, points: Vec<Vec3>| PointSet { name: name.into(), about: about.into(), points };
    vec![
        set("ball", "uniform in the unit ball", ball(n(100_000.0), 1)),
        set("sphere", "on the unit sphere: every point nearly extreme", sphere(n(20_000.0), 2)),
        set("chalk-tip-rings", "a tilted chalk stick: rings and a flat tip disc (paper Figure 4)", chalk_stick(k(50.0), false)),
        set("chalk-uniform", "a tilted chalk stick: random points on the lateral surface (paper Figure 3)", chalk_stick(k(20.0), true)),
        set("lattice", "integer lattice 20^3: coplanar points on every facet", lattice(k(20.0).min(200))),
        set("cube-faces", "points on the faces of the unit cube, multiples of 1/k", cube_faces(k(30.0), 3)),
        set("coplanar", "all points in one plane: no hull (an error, [hull.degenerate])", coplanar(n(1000.0), 4)),
        set("duplicates", "a ball with every point three times", duplicates(n(3000.0), 5)),
        set("shell-W1e-13", "rbox s W1e-13: sphere points moved inward by up to 1e-13", shell(n(1000.0), 1e-13, 6)),
        set("pairs-C1,2e-13", "rbox s C1,2e-13: sphere points, each with a twin within 2e-13", pairs(n(1000.0), 2e-13, 7)),
        set("cluster-1e-12", "points in a 1e-12 cube at (1, 1, 1)", cluster(n(1000.0), 1e-12, 8)),
    ]
}

/// The kinds [`generate`] knows, with what each is.
pub const KINDS: &[(&str, &str)] = &[
    ("ball", "uniform in the unit ball"),
    ("sphere", "on the unit sphere"),
    ("shell", "rbox s W1e-13: a sphere shell 1e-13 thick"),
    ("pairs", "rbox s C1,2e-13: sphere points in near-coincident pairs (n/2 pairs)"),
    ("cluster", "uniform in a 1e-12 cube at (1, 1, 1)"),
    ("lattice", "the integer lattice k^3 with k = cbrt(n)"),
    ("cube-faces", "on the faces of the unit cube, multiples of 1/k"),
    ("coplanar", "all in one plane"),
    ("duplicates", "a ball of n/3 points, each three times"),
    ("chalk-tip-rings", "a tilted chalk stick, rings and tip disc (about n points)"),
    ("chalk-uniform", "a tilted chalk stick, random points on its lateral surface"),
];

/// `n` points of `kind` (one of [`KINDS`]) from `seed`; an unknown kind, or more points than
/// [`max_points`] allows, is an error.
pub fn generate(kind: &str, n: usize, seed: u64) -> Result<Vec<Vec3>, CorpusError> {
    if !KINDS.iter().any(|k| k.0 == kind) {
        return Err(CorpusError::UnknownKind(kind.to_string()));
    }
    let max = max_points(kind);
    if n > max {
        return Err(CorpusError::TooMany { kind: kind.to_string(), n, max });
    }
    let k = |n: usize| ((n as f64 / 10.0).sqrt().round() as u32).max(3);
    Ok(match kind {
        "ball" => ball(n, seed),
        "sphere" => sphere(n, seed),
        "shell" => shell(n, 1e-13, seed),
        "pairs" => pairs(n / 2, 2e-13, seed),
        "cluster" => cluster(n, 1e-12, seed),
        "lattice" => lattice(((n as f64).cbrt().round() as u32).max(2)),
        "cube-faces" => cube_faces(((n as f64 / 6.0).sqrt().round() as u32).max(2), seed),
        "coplanar" => coplanar(n, seed),
        "duplicates" => duplicates(n / 3, seed),
        "chalk-tip-rings" => chalk_stick(k(n), false),
        _ => {
            let s = Scene::from_toml_str(&format!(
                "[chalk]\nrepresentation = \"uniform\"\nparticles = {n}\naxis = [0.3, 0.1, -1.0]\n[run]\nseed = {seed}\n"
            ));
            match s {
                Ok(s) => stick_points(&s).unwrap_or_else(|| chalk_stick(k(n), true)),
                Err(_) => chalk_stick(k(n), true),
            }
        }
    })
}
