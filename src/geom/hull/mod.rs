//! The incremental convex hull of paper section 4 (`[hull.algorithm]`), generic over the
//! orientation kernel: an initial tetrahedron, then for each point outside, the faces it sees,
//! the silhouette (horizon) edges, removal of the visible faces and a cone of new faces.
//! Points wait in the outside set of one face each (Qhull's conflict lists); the next point
//! inserted is the farthest of a face's set (by float plane distance: the choice only affects
//! speed, never the result's validity, which depends only on the kernel's visibility decisions).
//!
//! This file holds the public face of the hull: the input check and the two entry points (the
//! types are `types.rs`). The machinery is in `build.rs` (paper section 4, steps 1 to 4), `repair.rs` (the
//! paper's repairs A and B), `canonical.rs` (the canonical triangulation) and `prefilter.rs`
//! (Akl-Toussaint, with its tolerances).

mod build;
mod canonical;
mod prefilter;
mod repair;
mod types;

pub use prefilter::{DIAMETER_SAFETY, PREFILTER_MARGIN, PREFILTER_MIN_POINTS, SLIVER_MIN_SINE};
pub use types::{DEBUG_CHECK_MAX_POINTS, Hull, HullError, HullOptions, MAX_COORD, MAX_POINTS, MIN_COORD, Repair, Repairs};

use super::predicates::Kernel;
use crate::num::vec::Vec3;

/// The build runs on a compact copy of the candidates when fewer than one point in this many is
/// left by the prefilter (a speed choice only: the copy costs memory, and pays off in cache
/// misses saved when the candidates are scattered through a large input).
const COMPACT_BELOW: usize = 2;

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
