//! The incremental convex hull of paper section 4 (`[hull.algorithm]`), generic over the
//! orientation kernel: an initial tetrahedron, then for each point outside, the faces it sees,
//! the silhouette (horizon) edges, removal of the visible faces and a cone of new faces.
//! Points wait in the outside set of one face each (Qhull's conflict lists); the next point
//! inserted is the farthest of a face's set (by float plane distance: the choice only affects
//! speed, never the result's validity, which depends only on the kernel's visibility decisions).
//!
//! This file holds the public face of the hull: its types, the input check and the two entry
//! points. The machinery is in `build.rs` (paper section 4, steps 1 to 4), `repair.rs` (the
//! paper's repairs A and B), `canonical.rs` (the canonical triangulation) and `prefilter.rs`
//! (Akl-Toussaint, with its tolerances).

mod build;
mod canonical;
mod prefilter;
mod repair;

pub use prefilter::{DIAMETER_SAFETY, PREFILTER_MARGIN, PREFILTER_MIN_POINTS, SLIVER_MIN_SINE};

use super::predicates::Kernel;
use crate::num::vec::Vec3;

/// `[hull.input.range]` largest coordinate magnitude accepted: orient3d forms products of three
/// coordinate differences, which must not overflow (2^1023); 2^300 leaves room.
pub const MAX_COORD: f64 = 2.037035976334486e90; // 2^300
/// `[hull.input.range]` smallest non-zero coordinate magnitude accepted: below it the error
/// terms of products of differences can underflow and the exact predicate stops being exact.
pub const MIN_COORD: f64 = 6.223015277861142e-61; // 2^-200

/// Most points accepted: faces index points with `u32`, and `u32::MAX` marks "no face".
pub const MAX_POINTS: usize = (u32::MAX - 1) as usize;

/// Debug builds check every exact hull of at most this many points with the exact checker
/// (`[hull.validate]`); above it the check would dominate the tests' run time.
pub const DEBUG_CHECK_MAX_POINTS: usize = 20_000;

/// The build runs on a compact copy of the candidates when fewer than one point in this many is
/// left by the prefilter (a speed choice only: the copy costs memory, and pays off in cache
/// misses saved when the candidates are scattered through a large input).
const COMPACT_BELOW: usize = 2;

/// Why there is no hull (`[hull.degenerate]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HullError {
    /// Fewer than 4 points.
    #[error("a hull needs at least 4 points; got {0}")]
    TooFewPoints(usize),
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a NaN or infinite coordinate")]
    NonFinite {
        /// Point index.
        index: usize,
    },
    /// A coordinate is outside `[hull.input.range]`.
    #[error("point {index} has coordinate {value:e}; allowed: 0 or magnitude in [2^-200, 2^300] ([hull.input.range])")]
    OutOfRange {
        /// Point index.
        index: usize,
        /// The coordinate.
        value: f64,
    },
    /// More than [`MAX_POINTS`] points (faces index points with `u32`).
    #[error("a hull takes at most {MAX_POINTS} points; got {0}")]
    TooManyPoints(usize),
    /// All points coincide.
    #[error("all points coincide")]
    Coincident,
    /// All points lie on one line.
    #[error("all points are collinear")]
    Collinear,
    /// All points lie in one plane.
    #[error("all points are coplanar")]
    Coplanar,
    /// The kernel's decisions were inconsistent (only the float kernel): the silhouette of the
    /// faces seen from a point was not one simple cycle.
    #[error(
        "inconsistent visibility inserting point {point}: {visible} visible faces gave {silhouette} silhouette edges that do not form one cycle"
    )]
    Inconsistent {
        /// The point being inserted.
        point: usize,
        /// Visible faces found.
        visible: usize,
        /// Silhouette edges found.
        silhouette: usize,
    },
}

/// A closed triangle mesh over the input points: faces counter-clockwise seen from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Triangles as indices into the input points.
    pub faces: Vec<[u32; 3]>,
    /// The paper's repairs that fired (`[hull.repair]`; only with [`Repair::Paper`]).
    pub repairs: Repairs,
    /// Points discarded before the build as strictly inside the hull of the extreme points
    /// (`[hull.prefilter]`).
    pub prefiltered: usize,
    /// Points inserted as eyes.
    pub inserted: usize,
}

/// Counts of the paper's repairs (`[hull.repair]`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Repairs {
    /// Insertions whose silhouette check failed (more than n + 2 edges, or not one cycle).
    pub checks_failed: usize,
    /// Repair A: silhouette clusters discarded (all but the largest).
    pub clusters_dropped: usize,
    /// Repair B: holes filled.
    pub holes_filled: usize,
    /// Repair B: triangles added to the visible set by hole filling.
    pub hole_faces: usize,
}

impl Repairs {
    /// Total repairs fired (A and B).
    pub fn fired(&self) -> usize {
        self.clusters_dropped + self.holes_filled
    }
}

/// Whether the float kernel's silhouette failures are repaired as the paper describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Repair {
    /// A failed silhouette check is an `Inconsistent` error.
    #[default]
    None,
    /// Repair A (keep the largest silhouette cluster) then B (fill holes), then check again.
    Paper,
}

/// Options of [`convex_hull_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HullOptions {
    /// `[hull.repair]`.
    pub repair: Repair,
    /// `[hull.prefilter]` discard points strictly inside the hull of the extreme points first.
    pub prefilter: bool,
    /// `[hull.canonical]` merge exactly coplanar faces into facets, drop vertices that are not
    /// corners, and triangulate each facet as a fan from its lexicographically smallest corner.
    pub canonical: bool,
}

impl Default for HullOptions {
    fn default() -> Self {
        HullOptions { repair: Repair::None, prefilter: true, canonical: true }
    }
}

impl Hull {
    /// The hull's vertices, ascending.
    pub fn vertices(&self) -> Vec<u32> {
        let mut v: Vec<u32> = self.faces.iter().flatten().copied().collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The face set in a canonical form: each face rotated to start at its smallest index, the
    /// list sorted. Two hulls of the same points with the same faces compare equal.
    pub fn canonical_faces(&self) -> Vec<[u32; 3]> {
        let mut f: Vec<[u32; 3]> = self
            .faces
            .iter()
            .map(|t| {
                let k = (0..3).min_by_key(|&i| t[i]).expect("3");
                [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
            })
            .collect();
        f.sort_unstable();
        f
    }
}

/// `[hull.input.range]` check the input at the API edge.
pub fn check_input(points: &[Vec3]) -> Result<(), HullError> {
    for (i, p) in points.iter().enumerate() {
        for &c in p {
            if !c.is_finite() {
                return Err(HullError::NonFinite { index: i });
            }
            let a = c.abs();
            if a != 0.0 && !(MIN_COORD..=MAX_COORD).contains(&a) {
                return Err(HullError::OutOfRange { index: i, value: c });
            }
        }
    }
    if points.len() < 4 {
        return Err(HullError::TooFewPoints(points.len()));
    }
    if too_many_points(points.len()) {
        return Err(HullError::TooManyPoints(points.len()));
    }
    Ok(())
}

/// Whether `n` points are more than a hull takes ([`MAX_POINTS`], inclusive: a list that long
/// cannot be built in a test, so the bound is tested on the count).
fn too_many_points(n: usize) -> bool {
    n > MAX_POINTS
}

/// Build the convex hull of `points` with kernel `K` and the default options.
pub fn convex_hull<K: Kernel>(points: &[Vec3]) -> Result<Hull, HullError> {
    convex_hull_with::<K>(points, &HullOptions::default())
}

/// Build the convex hull of `points` with kernel `K` (`[hull.algorithm]`): check the input,
/// prefilter (`[hull.prefilter]`), build, keep the live faces and, if asked, make them
/// canonical (`[hull.canonical]`). Debug builds check every exact hull of up to
/// [`DEBUG_CHECK_MAX_POINTS`] points with the exact checker (`[hull.validate]`).
pub fn convex_hull_with<K: Kernel>(points: &[Vec3], opts: &HullOptions) -> Result<Hull, HullError> {
    check_input(points)?;
    let candidates: Vec<u32> = if opts.prefilter { prefilter::prefilter::<K>(points) } else { (0..points.len() as u32).collect() };
    let prefiltered = points.len() - candidates.len();
    // the candidates copied together, in order, when the prefilter left few (indices map
    // monotonically, so every tie the build breaks by index falls the same way): the build then
    // walks memory it owns; `to_input` maps its indices back
    let compact: Option<Vec<Vec3>> =
        (candidates.len() < points.len() / COMPACT_BELOW).then(|| candidates.iter().map(|&i| points[i as usize]).collect());
    let own: Vec<u32>;
    let (pts, cand): (&[Vec3], &[u32]) = match &compact {
        Some(c) => {
            own = (0..c.len() as u32).collect();
            (c, &own)
        }
        None => (points, &candidates),
    };
    let to_input = |v: u32| if compact.is_some() { candidates[v as usize] } else { v };
    let b = build::build::<K>(pts, cand, opts.repair).map_err(|e| match e {
        HullError::Inconsistent { point, visible, silhouette } => {
            HullError::Inconsistent { point: to_input(point as u32) as usize, visible, silhouette }
        }
        e => e,
    })?;
    let (faces, nb) = b.live_faces();
    let mut faces: Vec<[u32; 3]> = if compact.is_some() { faces.iter().map(|f| f.map(to_input)).collect() } else { faces };
    let (repairs, inserted) = (b.repairs, b.inserted);
    drop(b);
    if opts.canonical {
        faces = canonical::canonicalize::<K>(points, &candidates, &faces, &nb);
    }
    let hull = Hull { faces, repairs, prefiltered, inserted };
    if cfg!(debug_assertions) && K::NAME == "exact" && points.len() <= DEBUG_CHECK_MAX_POINTS {
        let v = super::validate::validate(points, &hull.faces);
        debug_assert!(v.is_empty(), "exact hull failed the checker: {v:?}");
    }
    Ok(hull)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[hull.algorithm]` `Hull::inserted` counts the eyes (the counts of
    /// `[hull.algorithm.order]`): for points in convex position every point but the first
    /// simplex's four is inserted once, with either kernel. 20 points on the moment curve
    /// `(t, t^2, t^3)` are each a vertex of their hull (a cyclic polytope, integer coordinates),
    /// whose `2n - 4` faces are triangles.
    #[test]
    fn every_vertex_but_the_simplexs_is_inserted_once() {
        use crate::geom::predicates::{Exact, Float};
        let p: Vec<Vec3> = (1..=20).map(f64::from).map(|t| Vec3::new(t, t * t, t * t * t)).collect();
        for h in [convex_hull::<Exact>(&p).unwrap(), convex_hull::<Float>(&p).unwrap()] {
            assert_eq!((h.inserted, h.faces.len(), h.vertices().len()), (16, 36, 20));
        }
    }

    /// `[hull.input.range]` the point limit is inclusive.
    #[test]
    fn the_point_limit_is_inclusive() {
        assert!(!too_many_points(MAX_POINTS) && !too_many_points(4));
        assert!(too_many_points(MAX_POINTS + 1));
    }
}
