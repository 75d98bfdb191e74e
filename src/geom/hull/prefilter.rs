//! `[hull.prefilter]` Akl-Toussaint: the points extreme in 14 directions (the axes and the cube
//! diagonals) span a small exact hull; a point strictly inside it by a float margin far above
//! the float error (so the decision is exact) cannot be a vertex and is dropped.
//!
//! Its three tolerances are below, each with its unit, its reason and what changing it does.
//! None of them can change the canonical hull: they decide only which points the build visits
//! ([`Hull::prefiltered`](super::Hull::prefiltered) counts the others), as long as
//! [`PREFILTER_MARGIN`] stays above the float error bound derived in its doc.

use super::build::{Builder, build};
use super::types::Repair;
use crate::geom::predicates::Kernel;
use crate::num::vec::{Vec3, cross, dot, norm};

/// Fewest points for which the prefilter runs (a count). Below it, the 14 extremes and their
/// small exact hull cost about as much as they could save; every point is kept. A speed choice
/// only: any value gives the same canonical hull.
pub const PREFILTER_MIN_POINTS: usize = 64;

/// Safety factor on the float bounding-box diagonal (dimensionless), making `D` an upper bound
/// on `|q - a|` for every input point `q` and every corner `a` of the small hull. Both lie in
/// the box `[lo, hi]`, so `|q - a| <= |hi - lo|` exactly; the float `norm(hi - lo)` (three
/// rounded differences, three products, two sums and a square root) is at most about `5u`
/// below it (`u = 2^-53`). Any factor above `1 + 5u` is enough; 1.01 is far above it. Lowering
/// it under `1 + 5u` would let `D` fall short of the distances the margin must cover.
pub const DIAMETER_SAFETY: f64 = 1.01;

/// Margin of the drop test, relative to `|e1| |e2| D` (dimensionless; the float height
/// `n . (q - a)` with `n = e1 x e2`, `e1 = b - a`, `e2 = c - a`, has the units of a length
/// cubed). A point is dropped only when `n . (q - a) < -PREFILTER_MARGIN |e1| |e2| D` for every
/// face `(a, b, c)` of the small hull.
///
/// Why that is exact: the binary64 value of `n . (q - a)` (all of `e1`, `e2`, `q - a`, `n` and
/// the dot product rounded) differs from the exact `det[b - a, c - a, q - a]` by at most
/// `gamma_8 P` (looser than the bound behind [`FILTER`](crate::geom::predicates::FILTER)), `gamma_8 = 8u / (1 - 8u)`,
/// with `P = sum_i (|e1_j e2_k| + |e1_k e2_j|) |q_i - a_i|`. Each weight
/// `|e1_j e2_k| + |e1_k e2_j|` is at most `|e1| |e2|` (Cauchy-Schwarz), so
/// `P <= sqrt(3) |e1| |e2| |q - a|` and the error is below `1.6e-15 |e1| |e2| |q - a|`, that is
/// below `16 u |e1| |e2| D`. 1e-12 is about 560 times that bound (the few roundings in
/// computing the margin itself are covered many times over), so a float height below
/// `-margin` proves the exact determinant negative: `q` is strictly below every face of the
/// small hull, strictly inside it, and no vertex of the whole hull.
///
/// Warning: below about `1.6e-15` the prefilter is unsound (it may drop a hull vertex). Above
/// 1e-12 it drops fewer points (slower, same hull).
pub const PREFILTER_MARGIN: f64 = 1e-12;

/// Smallest accepted `|n| / (|e1| |e2|)` of a face of the small hull (dimensionless: the sine
/// of the face's angle at its first corner, in floats). With a face thinner than that, the
/// prefilter keeps every point. Not a condition of soundness (the bound of
/// [`PREFILTER_MARGIN`] holds for a face of any shape); a conservative guard from the
/// original design, which gives up on a small hull with a sliver face rather than use it.
/// Changing it changes only which points are visited, never the canonical hull.
pub const SLIVER_MIN_SINE: f64 = 1e-6;

/// The 14 directions: the axes and the cube diagonals.
const DIRS: [Vec3; 14] = [
    Vec3::new(1.0, 0.0, 0.0),
    Vec3::new(-1.0, 0.0, 0.0),
    Vec3::new(0.0, 1.0, 0.0),
    Vec3::new(0.0, -1.0, 0.0),
    Vec3::new(0.0, 0.0, 1.0),
    Vec3::new(0.0, 0.0, -1.0),
    Vec3::new(1.0, 1.0, 1.0),
    Vec3::new(1.0, 1.0, -1.0),
    Vec3::new(1.0, -1.0, 1.0),
    Vec3::new(1.0, -1.0, -1.0),
    Vec3::new(-1.0, 1.0, 1.0),
    Vec3::new(-1.0, 1.0, -1.0),
    Vec3::new(-1.0, -1.0, 1.0),
    Vec3::new(-1.0, -1.0, -1.0),
];

/// A face of the small hull as the prefilter tests it: a corner `a`, the float normal `n` and
/// the margin below which `n . (q - a)` proves `q` strictly below the face.
struct InnerPlane {
    a: Vec3,
    n: Vec3,
    margin: f64,
    /// `|e1| |e2|` in floats: at least `|n|` but for a few roundings.
    scale: f64,
}

/// A ball inside the small hull (`[hull.prefilter]`'s quick test): a point whose float squared
/// distance from `c` is below `r2` is strictly inside, by more than any face's margin, so the
/// plane test would drop it too; the ball only spares it the test of every face.
///
/// Why: with `N` the exact normal of a face and `det(q) = N . (q - a)` its exact height,
/// `det(q) <= det(c) + |N| |q - c|`, `|N| <= |e1| |e2|`, and `det(c)` is at most the float
/// height `H(c)` plus its error, which is far below the face's margin. The radius for the face
/// is `(-H(c) - 3 margin) / (|e1| |e2| (1 + 1e-9))`: inside it `det(q) < -2 margin`, so the float
/// height of `q` is below `-margin` (the exact kernel's test) and below 0 (the float kernel's).
/// The smallest radius over the faces, shrunk by `1e-9` against the rounding of these few
/// operations and of the squared distance (a few units of `2^-53` each), is the ball's.
struct Quick {
    c: Vec3,
    r2: f64,
}

impl Quick {
    fn new(planes: &[InnerPlane], corners: &[Vec3]) -> Quick {
        let n = corners.len() as f64;
        let c = Vec3::from_fn(|k, _| corners.iter().map(|q| q[k]).sum::<f64>() / n);
        let mut r = f64::INFINITY;
        for pl in planes {
            let h = dot(&pl.n, &(c - pl.a));
            r = r.min((-h - 3.0 * pl.margin) / (pl.scale * (1.0 + 1e-9)));
        }
        let r = r * (1.0 - 1e-9);
        // no ball when the centre is not inside by the margins (or nothing is finite)
        let r2 = if r > 0.0 && r.is_finite() { r * r * (1.0 - 1e-9) } else { -1.0 };
        Quick { c, r2 }
    }

    fn holds(&self, q: &Vec3) -> bool {
        let d = q - self.c;
        dot(&d, &d) < self.r2
    }
}

/// `[hull.prefilter]` the indices of the points kept, ascending: all of them with fewer than
/// [`PREFILTER_MIN_POINTS`] points, a degenerate small hull, a sliver face
/// ([`SLIVER_MIN_SINE`]) or (with [`Kernel::PREFILTER_BY_SAMPLE`], from [`SAMPLE_MIN_POINTS`]) a sample of which the small
/// hull holds almost none ([`SAMPLE_SKIP_BELOW`]); else those not strictly inside the small hull as kernel `K` decides
/// (the exact kernel: below every face by [`PREFILTER_MARGIN`]; the float kernel: the plain
/// determinant negative on every face), the small hull itself built with `K`.
pub(super) fn prefilter<K: Kernel>(p: &[Vec3]) -> Vec<u32> {
    let all = || (0..p.len() as u32).collect();
    if p.len() < PREFILTER_MIN_POINTS {
        return all();
    }
    let (ext, lo, hi) = extremes(p);
    let sub_pts: Vec<Vec3> = ext.iter().map(|&i| p[i as usize]).collect();
    let Ok(small) = build::<K>(&sub_pts, &(0..sub_pts.len() as u32).collect::<Vec<_>>(), Repair::None) else {
        return all();
    };
    let diam = norm(&(hi - lo)) * DIAMETER_SAFETY;
    if !diam.is_finite() {
        return all();
    }
    let Some(planes) = inner_planes(&small, &sub_pts, diam) else { return all() };
    let quick = Quick::new(&planes, &sub_pts);
    if K::PREFILTER_BY_SAMPLE && p.len() >= SAMPLE_MIN_POINTS && few_inside::<K>(p, &planes, &quick) {
        return all();
    }
    let kept: Vec<u32> = (0..p.len() as u32).filter(|&i| !inside::<K>(&planes, &quick, &p[i as usize])).collect();
    if K::SECOND_PREFILTER_PASS && kept.len() >= SECOND_PASS_MIN_POINTS {
        return second_pass::<K>(p, &kept, diam).unwrap_or(kept);
    }
    kept
}

/// Whether `q` is strictly below every plane, as kernel `K` decides from height and margin
/// (the quick ball first: the same decision for the points it holds).
fn inside<K: Kernel>(planes: &[InnerPlane], quick: &Quick, q: &Vec3) -> bool {
    quick.holds(q) || planes.iter().all(|pl| K::below_by_margin(dot(&pl.n, &(q - pl.a)), pl.margin))
}

/// The sample of [`Kernel::PREFILTER_BY_SAMPLE`] is every this-many-th point (a count; a speed
/// choice only: which points the build visits never decides the exact kernel's hull).
pub(super) const SAMPLE_STRIDE: usize = 64;

/// Fewest points for which the prefilter samples them first (a count): a sample of at least 64
/// points. Fewer points are filtered whatever a sample would say (a few points in a small
/// sample, the extremes among them, would decide for all).
pub(super) const SAMPLE_MIN_POINTS: usize = 64 * SAMPLE_STRIDE;

/// The prefilter runs no pass when fewer than one sampled point in this many is inside the
/// small hull (a count; a speed choice only, like [`SAMPLE_STRIDE`]): its passes would cost a
/// test of every point (every face of the small hull, for a point on the surface) to drop
/// almost none. On a sphere, an rbox shell and the chalk sticks' surfaces it drops none.
pub(super) const SAMPLE_SKIP_BELOW: usize = 16;

/// Whether fewer than one in [`SAMPLE_SKIP_BELOW`] of every [`SAMPLE_STRIDE`]-th point of `p`
/// is strictly inside the small hull (`planes`, `quick`), as kernel `K` decides.
fn few_inside<K: Kernel>(p: &[Vec3], planes: &[InnerPlane], quick: &Quick) -> bool {
    let (mut sampled, mut held) = (0, 0);
    for q in p.iter().step_by(SAMPLE_STRIDE) {
        sampled += 1;
        held += inside::<K>(planes, quick, q) as usize;
    }
    held * SAMPLE_SKIP_BELOW < sampled
}

/// Fewest points left after the first pass for which the exact kernel runs a second one (a
/// count; a speed choice only, like every prefilter constant but the margin).
pub(super) const SECOND_PASS_MIN_POINTS: usize = 4096;

/// The second pass looks for its extremes among every this-many-th survivor of the first (a
/// count; a speed choice only: any input points span a small hull that is inside the whole
/// hull, and the extremes of an eighth of the survivors are nearly those of all of them).
pub(super) const SECOND_PASS_STRIDE: usize = 8;

/// The second pass's 50 directions: the 26 of `{-1, 0, 1}^3` and the 24 orderings of
/// `(+-1, +-2, 0)`, in that order, each loop ascending.
fn second_pass_dirs() -> Vec<Vec3> {
    let mut d = Vec::new();
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    d.push(Vec3::new(x as f64, y as f64, z as f64));
                }
            }
        }
    }
    for x in -2i32..=2 {
        for y in -2i32..=2 {
            for z in -2i32..=2 {
                let mut a = [x.abs(), y.abs(), z.abs()];
                a.sort_unstable();
                if a == [0, 1, 2] {
                    d.push(Vec3::new(x as f64, y as f64, z as f64));
                }
            }
        }
    }
    d
}

/// `[hull.prefilter]` the exact kernel's second pass over the first pass's survivors `cand`
/// (ascending): the same test against the small exact hull of the survivors extreme in
/// [`second_pass_dirs`] (first on ties) among every [`SECOND_PASS_STRIDE`]-th of them, with the first pass's `diam` (the bounding box of all
/// points, so still at least every `|q - a|`). None when that small hull is degenerate or has a
/// sliver face. The first pass's 14 extremes span a polytope that leaves about a third of a
/// ball's points; this one, with about 100 faces, leaves far fewer, and costs a pass over the
/// survivors only.
fn second_pass<K: Kernel>(p: &[Vec3], cand: &[u32], diam: f64) -> Option<Vec<u32>> {
    let dirs = second_pass_dirs();
    let mut best = vec![(f64::NEG_INFINITY, 0u32); dirs.len()];
    for &i in cand.iter().step_by(SECOND_PASS_STRIDE) {
        take_extremes(&dirs, &mut best, i, &p[i as usize]);
    }
    let mut ext: Vec<u32> = best.iter().map(|b| b.1).collect();
    ext.sort_unstable();
    ext.dedup();
    let sub_pts: Vec<Vec3> = ext.iter().map(|&i| p[i as usize]).collect();
    let small = build::<K>(&sub_pts, &(0..sub_pts.len() as u32).collect::<Vec<_>>(), Repair::None).ok()?;
    let planes = inner_planes(&small, &sub_pts, diam)?;
    let quick = Quick::new(&planes, &sub_pts);
    Some(cand.iter().copied().filter(|&i| !inside::<K>(&planes, &quick, &p[i as usize])).collect())
}

/// For each of `dirs`, point `q` (index `i`) replaces the best so far in `best` when its float
/// dot product is larger: the first point stays on ties.
#[inline]
fn take_extremes(dirs: &[Vec3], best: &mut [(f64, u32)], i: u32, q: &Vec3) {
    for (d, bst) in dirs.iter().zip(best.iter_mut()) {
        let s = dot(d, q);
        if s > bst.0 {
            *bst = (s, i);
        }
    }
}

/// The extreme point in each of [`DIRS`] (by float dot product, first on ties), ascending and
/// without repeats, and the bounding box `(lo, hi)`.
fn extremes(p: &[Vec3]) -> (Vec<u32>, Vec3, Vec3) {
    let mut best = [(f64::NEG_INFINITY, 0u32); 14];
    let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
    for (i, q) in p.iter().enumerate() {
        take_extremes(&DIRS, &mut best, i as u32, q);
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let mut ext: Vec<u32> = best.iter().map(|b| b.1).collect();
    ext.sort_unstable();
    ext.dedup();
    (ext, lo, hi)
}

/// The small hull's faces with their margins ([`PREFILTER_MARGIN`]) for points within `diam`
/// of every corner; None when a face is a sliver ([`SLIVER_MIN_SINE`]) or a margin is not
/// finite (it always is within `[hull.input.range]`).
fn inner_planes<K: Kernel>(small: &Builder<'_, K>, sub_pts: &[Vec3], diam: f64) -> Option<Vec<InnerPlane>> {
    let mut planes = Vec::new();
    for f in small.faces.iter().filter(|f| f.alive) {
        let (a, b, c) = (sub_pts[f.v[0] as usize], sub_pts[f.v[1] as usize], sub_pts[f.v[2] as usize]);
        let (e1, e2) = ((b - a), (c - a));
        let n = cross(&e1, &e2);
        let scale = norm(&e1) * norm(&e2);
        let margin = PREFILTER_MARGIN * scale * diam;
        if !(margin.is_finite() && norm(&n) >= SLIVER_MIN_SINE * scale) {
            return None;
        }
        planes.push(InnerPlane { a, n, margin, scale });
    }
    Some(planes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::predicates::{Exact, Float};
    use crate::num::rng::SplitMix64;

    /// `[hull.prefilter]` the 14 directions are the 6 axis directions and the 8 cube diagonals,
    /// each once (built here from their signs).
    #[test]
    fn the_directions_are_the_axes_and_the_diagonals() {
        let mut want: Vec<[i8; 3]> = Vec::new();
        for k in 0..3 {
            for s in [1, -1] {
                let mut d = [0; 3];
                d[k] = s;
                want.push(d);
            }
        }
        for x in [1, -1] {
            for y in [1, -1] {
                for z in [1, -1] {
                    want.push([x, y, z]);
                }
            }
        }
        let mut got: Vec<[i8; 3]> = DIRS.iter().map(|d| [d.x as i8, d.y as i8, d.z as i8]).collect();
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want);
    }

    /// `[hull.prefilter]` with the exact kernel a set of which the sample is all on the surface
    /// (a sphere) keeps every point, running no pass, and a ball (most of its points inside the
    /// small hull) is still filtered; the float kernel's one pass runs on the sphere as before
    /// (and drops none of it). The exact hulls are the same either way (`tests/it/hull.rs`).
    #[test]
    fn a_sample_mostly_outside_the_small_hull_skips_the_passes() {
        let mut rng = SplitMix64::new(3);
        let ball: Vec<Vec3> = std::iter::repeat_with(|| Vec3::from_fn(|_, _| rng.uniform(-1.0, 1.0)))
            .filter(|q| dot(q, q) < 1.0 && dot(q, q) > 1e-6)
            .take(5000)
            .collect();
        let sphere: Vec<Vec3> = ball.iter().map(|q| q / norm(q)).collect();
        let n = |p: &[Vec3]| p.len();
        assert_eq!(prefilter::<Exact>(&sphere).len(), n(&sphere));
        assert_eq!(prefilter::<Float>(&sphere).len(), n(&sphere));
        let (ext, _, _) = extremes(&sphere);
        let sub: Vec<Vec3> = ext.iter().map(|&i| sphere[i as usize]).collect();
        let (planes, _) = small_hull_planes(&sphere);
        assert!(few_inside::<Exact>(&sphere, &planes, &Quick::new(&planes, &sub)));
        assert!(n(&sphere) >= SAMPLE_MIN_POINTS);
        assert!(prefilter::<Exact>(&ball).len() < n(&ball) / 2, "{}", prefilter::<Exact>(&ball).len());
        let (planes, sub) = small_hull_planes(&ball);
        assert!(!few_inside::<Exact>(&ball, &planes, &Quick::new(&planes, &sub)));
    }

    fn small_hull_planes(p: &[Vec3]) -> (Vec<InnerPlane>, Vec<Vec3>) {
        let (ext, lo, hi) = extremes(p);
        let sub_pts: Vec<Vec3> = ext.iter().map(|&i| p[i as usize]).collect();
        let small = build::<Exact>(&sub_pts, &(0..sub_pts.len() as u32).collect::<Vec<_>>(), Repair::None).unwrap();
        let diam = norm(&(hi - lo)) * DIAMETER_SAFETY;
        (inner_planes(&small, &sub_pts, diam).unwrap(), sub_pts)
    }

    /// `[hull.prefilter]` a small hull with a sliver face gives no planes (so every point is
    /// kept): a tetrahedron 1000 across whose face on z = 0 has a sine of at most `4e-9` at
    /// each corner, below `SLIVER_MIN_SINE` (the test is of the sine, whatever the size). Its fat twin (that corner
    /// moved to `(500, 500, 0)`) gives a plane a face, and none when the margin is not finite
    /// (an infinite diameter).
    #[test]
    fn a_sliver_face_or_an_infinite_margin_gives_no_planes() {
        let planes = |p: &[Vec3], diam: f64| {
            let small = build::<Exact>(p, &[0, 1, 2, 3], Repair::None).unwrap();
            inner_planes(&small, p, diam).map(|v| v.len())
        };
        let sliver = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1000.0, 0.0, 0.0), Vec3::new(500.0, 1e-6, 0.0), Vec3::new(500.0, 500.0, 1000.0)];
        let fat = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1000.0, 0.0, 0.0), Vec3::new(500.0, 500.0, 0.0), Vec3::new(500.0, 500.0, 1000.0)];
        assert_eq!(planes(&sliver, 1e4), None);
        assert_eq!(planes(&fat, 1e4), Some(4));
        assert_eq!(planes(&fat, f64::INFINITY), None);
    }

    /// `[hull.prefilter]` the extremes: the point of largest float dot product in each of the 14
    /// directions, the first on ties (both passes share the rule): with (1, 0, 0) listed twice,
    /// the first copy is the extreme along +x and along the four diagonals it ties on, and the
    /// second copy is none; the bounding box is the points'.
    #[test]
    fn the_extremes_are_the_first_on_ties() {
        let p = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        assert_eq!(extremes(&p), (vec![0, 2, 3, 4, 5, 6], Vec3::repeat(-1.0), Vec3::repeat(1.0)));
    }

    /// `[hull.prefilter]` the second pass's 50 directions: the 26 of `{-1, 0, 1}^3` first, in
    /// ascending loops, then the 24 orderings of `(+-1, +-2, 0)`, all different.
    #[test]
    fn the_second_pass_has_the_specs_fifty_directions() {
        let d = second_pass_dirs();
        assert_eq!(d.len(), 50);
        assert_eq!((d[0], d[12], d[25]), (Vec3::new(-1.0, -1.0, -1.0), Vec3::new(0.0, 0.0, -1.0), Vec3::new(1.0, 1.0, 1.0)));
        assert!(d[..26].iter().all(|v| v.iter().all(|c| c.abs() <= 1.0)));
        let mut rest: Vec<[i32; 3]> = d[26..].iter().map(|v| [v.x as i32, v.y as i32, v.z as i32]).collect();
        assert_eq!((rest[0], rest[23]), ([-2, -1, 0], [2, 1, 0]));
        for v in &rest {
            let mut a = v.map(i32::abs);
            a.sort_unstable();
            assert_eq!(a, [0, 1, 2], "{v:?}");
        }
        rest.sort_unstable();
        rest.dedup();
        assert_eq!(rest.len(), 24);
    }

    /// 14 points at the axes' ends (distance 1) and the corners of a cube (0.6): each is the
    /// extreme of one of the prefilter's 14 directions.
    fn axes_and_corners() -> Vec<Vec3> {
        let mut p: Vec<Vec3> = Vec::new();
        for k in 0..3 {
            for s in [-1.0, 1.0] {
                let mut q = Vec3::zeros();
                q[k] = s;
                p.push(q);
            }
        }
        for x in [-0.6, 0.6] {
            for y in [-0.6, 0.6] {
                for z in [-0.6, 0.6] {
                    p.push(Vec3::new(x, y, z));
                }
            }
        }
        p
    }

    /// `[hull.prefilter]` the prefilter runs from `PREFILTER_MIN_POINTS` points on: 14 points at
    /// the axes' and diagonals' ends around 50 near the centre lose those 50; one point fewer and
    /// every point is kept.
    #[test]
    fn the_prefilter_runs_from_its_fewest_points() {
        let mut p = axes_and_corners();
        let mut g = SplitMix64::new(9);
        while p.len() < PREFILTER_MIN_POINTS {
            p.push(Vec3::new(g.uniform(-0.1, 0.1), g.uniform(-0.1, 0.1), g.uniform(-0.1, 0.1)));
        }
        assert_eq!(prefilter::<Exact>(&p), (0..14).collect::<Vec<u32>>());
        assert_eq!(prefilter::<Exact>(&p[..PREFILTER_MIN_POINTS - 1]).len(), PREFILTER_MIN_POINTS - 1);
    }

    /// `[hull.prefilter]` the margin is relative (`PREFILTER_MARGIN |e1| |e2| D`, the height's own
    /// units), so the prefilter keeps the same points of a set scaled by a power of 2 that keeps
    /// it within `[hull.input.range]` (every float operation scales exactly): 50 points inside the
    /// small hull by less than the margin, just below its vertex (1, 0, 0), are kept at every
    /// scale, as are the 14 extremes, and the centre is dropped (the prefilter ran).
    #[test]
    fn the_prefilter_keeps_the_same_points_at_every_scale() {
        let mut p = axes_and_corners();
        // at most 50 * 2^-45 = 1.4e-12 below the vertex: within 1e-12 D of its faces (D >= 2)
        p.extend((1..=50).map(|i| Vec3::new(1.0 - f64::from(i) * 2f64.powi(-45), 0.0, 0.0)));
        p.push(Vec3::zeros());
        let kept: Vec<u32> = (0..p.len() as u32 - 1).collect();
        for k in [-20, 0, 20, 100] {
            let scaled: Vec<Vec3> = p.iter().map(|q| q.map(|c| c * 2f64.powi(k))).collect();
            assert_eq!(prefilter::<Exact>(&scaled), kept, "scaled by 2^{k}");
        }
    }

    /// `[hull.prefilter]`'s quick ball: on a ball of points offset from the origin, the ball
    /// holds a good share of the points (it is used), and every point it holds is one the face
    /// test drops with either kernel (it decides nothing the face test would not); the points
    /// just outside its radius are not all held.
    #[test]
    fn quick_ball_holds_only_points_the_face_test_drops() {
        let mut g = SplitMix64::new(5);
        let mut p = Vec::new();
        while p.len() < 20_000 {
            let q = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
            if q[0] * q[0] + q[1] * q[1] + q[2] * q[2] <= 1.0 {
                p.push(Vec3::new(q[0] * 3.0 + 100.0, q[1] * 3.0 - 7.0, q[2] * 3.0 + 0.5));
            }
        }
        let (planes, sub_pts) = small_hull_planes(&p);
        let quick = Quick::new(&planes, &sub_pts);
        assert!(quick.r2 > 0.0);
        let face_test = |q: &Vec3, float: bool| {
            planes.iter().all(|pl| {
                let h = dot(&pl.n, &(q - pl.a));
                if float { Float::below_by_margin(h, pl.margin) } else { Exact::below_by_margin(h, pl.margin) }
            })
        };
        let held: Vec<&Vec3> = p.iter().filter(|q| quick.holds(q)).collect();
        assert!(held.len() > p.len() / 10, "the ball holds {} of {}", held.len(), p.len());
        assert!(held.iter().all(|q| face_test(q, false) && face_test(q, true)));
        // the ball is the one its radius says: towards the nearest face plane, a point at 1.01
        // times the radius is not held, one at 0.99 times it is (and the face test drops it)
        let r = quick.r2.sqrt();
        let nearest = planes
            .iter()
            .min_by(|a, b| {
                let da = -dot(&a.n, &(quick.c - a.a)) / norm(&a.n);
                let db = -dot(&b.n, &(quick.c - b.a)) / norm(&b.n);
                da.total_cmp(&db)
            })
            .unwrap();
        let u = nearest.n.map(|x| x / norm(&nearest.n));
        let out = Vec3::new(quick.c[0] + 1.01 * r * u[0], quick.c[1] + 1.01 * r * u[1], quick.c[2] + 1.01 * r * u[2]);
        assert!(!quick.holds(&out));
        let inn = Vec3::new(quick.c[0] + 0.99 * r * u[0], quick.c[1] + 0.99 * r * u[1], quick.c[2] + 0.99 * r * u[2]);
        assert!(quick.holds(&inn) && face_test(&inn, false));
    }

    /// `[hull.prefilter]`: a centre outside the small hull by more than the margins gives no
    /// ball (it holds nothing, not even the centre).
    #[test]
    fn no_quick_ball_without_a_centre_inside() {
        let mut g = SplitMix64::new(9);
        let p: Vec<Vec3> = (0..500).map(|_| Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0))).collect();
        let (planes, _) = small_hull_planes(&p);
        let quick = Quick::new(&planes, &[Vec3::new(5.0, 5.0, 5.0)]);
        assert!(quick.r2 < 0.0);
        assert!(!quick.holds(&quick.c));
    }

    /// `[hull.prefilter]` the ball holds a point whose squared distance is below the squared
    /// radius, as the spec says (strictly: the radius is shrunk already, so holding one at
    /// exactly the radius would still be sound, but it is not what the spec says): a point at
    /// exactly the radius (2 from the centre, exact in floats) is not held, one a step nearer is.
    #[test]
    fn the_quick_ball_is_open() {
        let quick = Quick { c: Vec3::new(1.0, 2.0, 3.0), r2: 4.0 };
        assert!(!quick.holds(&Vec3::new(3.0, 2.0, 3.0)) && !quick.holds(&Vec3::new(1.0, 2.0, 1.0)));
        assert!(quick.holds(&Vec3::new(3.0f64.next_down(), 2.0, 3.0)));
    }
}
