//! The hull's public types: what goes in (the coordinate range, the options), what comes out
//! (the faces, the repairs that fired) and why there may be no hull. The build (`build.rs`) and
//! the prefilter use them; they use nothing of the hull.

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

/// Options of [`convex_hull_with`](super::convex_hull_with).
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
