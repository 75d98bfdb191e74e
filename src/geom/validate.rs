//! One exact checker for any triangle mesh against its input points (`[hull.validate]`): unit
//! tests, property tests, fuzz targets, debug builds of the hull and `chalk check-hull` all call
//! [`validate`] (or [`validate_mesh`], which first maps a mesh's own vertex list onto the points).

use std::collections::{BTreeMap, HashMap};

use super::predicates::{Exact, Kernel, Orientation, Plane, c3, collinear};
use crate::num::vec::{Vec3, coord_key, cross, dot, norm};

/// One violated property, with its first or worst offender and how many offend.
#[derive(Debug, Clone, PartialEq)]
pub enum Violation {
    /// A mesh vertex is not one of the input points (exact coordinates).
    VertexNotInput {
        /// Mesh vertex index (0-based).
        vertex: usize,
        /// Its coordinates.
        at: Vec3,
        /// How many mesh vertices are not input points.
        count: usize,
    },
    /// A face refers to a vertex that does not exist, or repeats a vertex.
    BadFace {
        /// Face index (0-based).
        face: usize,
        /// How many faces are bad.
        count: usize,
    },
    /// A face's three vertices are collinear (zero area).
    DegenerateFace {
        /// Face index.
        face: usize,
        /// How many faces are degenerate.
        count: usize,
    },
    /// A directed edge appears in more than one face, or its reverse (twin) in none: not a
    /// closed, consistently oriented 2-manifold.
    OpenOrNonManifoldEdge {
        /// The directed edge (vertex indices).
        edge: (u32, u32),
        /// How many faces use it in this direction.
        uses: usize,
        /// How many twins are used by how many faces.
        twin_uses: usize,
        /// How many directed edges offend.
        count: usize,
    },
    /// V - E + F is not 2.
    Euler {
        /// V - E + F.
        characteristic: i64,
    },
    /// An edge is reflex: the far vertex of one face lies strictly above the other. The worst
    /// is the one whose far vertex is farthest above (float distance).
    Reflex {
        /// The edge.
        edge: (u32, u32),
        /// Float distance of the far vertex above the other face's plane.
        distance: f64,
        /// How many edges are reflex.
        count: usize,
    },
    /// The mesh is not convex and too large for the brute-force point test (more than
    /// [`BRUTE_FORCE_PAIRS`] point-face pairs): whether points lie outside was not checked.
    PointsNotChecked {
        /// Input points.
        points: usize,
        /// Faces.
        faces: usize,
    },
    /// An input point lies strictly above a face (outside the mesh). The worst is the one
    /// farthest outside (float distance).
    PointOutside {
        /// The point (0-based input index).
        point: usize,
        /// A face it is above.
        face: usize,
        /// Float distance above that face's plane.
        distance: f64,
        /// How many input points are outside.
        count: usize,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::VertexNotInput { vertex, at, count } => write!(
                f,
                "vertex not an input point: {count} mesh vertices; first: vertex {} at ({:e}, {:e}, {:e})",
                vertex + 1,
                at[0],
                at[1],
                at[2]
            ),
            Violation::BadFace { face, count } => {
                write!(f, "bad face: {count} faces refer to a missing vertex or repeat one; first: face {}", face + 1)
            }
            Violation::DegenerateFace { face, count } => {
                write!(f, "degenerate face: {count} faces have collinear vertices (zero area); first: face {}", face + 1)
            }
            Violation::OpenOrNonManifoldEdge { edge, uses, twin_uses, count } => write!(
                f,
                "not a closed oriented 2-manifold: {count} directed edges are not used exactly once with their twin used exactly once; first: edge {}->{} used {uses} times, twin {twin_uses} times",
                edge.0 + 1,
                edge.1 + 1
            ),
            Violation::Euler { characteristic } => write!(f, "Euler: V - E + F = {characteristic}, not 2"),
            Violation::Reflex { edge, distance, count } => write!(
                f,
                "reflex edge: {count} edges are not convex; worst: edge {}-{}, far vertex {distance:e} above the other face",
                edge.0 + 1,
                edge.1 + 1
            ),
            Violation::PointsNotChecked { points, faces } => write!(
                f,
                "points not checked: the mesh is not convex, and {points} points x {faces} faces is beyond the brute-force test's {BRUTE_FORCE_PAIRS} pairs"
            ),
            Violation::PointOutside { point, face, distance, count } => write!(
                f,
                "point outside: {count} input points lie outside the mesh; worst: point {} at {distance:e} above face {}",
                point + 1,
                face + 1
            ),
        }
    }
}

impl Violation {
    /// A stable short name for the property.
    pub fn property(&self) -> &'static str {
        match self {
            Violation::VertexNotInput { .. } => "vertex-not-input",
            Violation::BadFace { .. } => "bad-face",
            Violation::DegenerateFace { .. } => "degenerate-face",
            Violation::OpenOrNonManifoldEdge { .. } => "not-manifold",
            Violation::Euler { .. } => "euler",
            Violation::Reflex { .. } => "reflex-edge",
            Violation::PointOutside { .. } => "point-outside",
            Violation::PointsNotChecked { .. } => "points-not-checked",
        }
    }
}

/// Most point-face pairs the brute-force point test (used only on a non-convex mesh) visits.
pub const BRUTE_FORCE_PAIRS: usize = 300_000_000;

/// Distance of `q` above the plane of `(a, b, c)` (for reporting the worst offender only): the
/// determinant from orient3d over the normal's length, the normal formed from the two shorter
/// edges (the vertex opposite the longest edge as origin), which keeps it accurate on slivers.
fn distance(a: &Vec3, b: &Vec3, c: &Vec3, q: &Vec3) -> f64 {
    let det = -robust::orient3d(c3(a), c3(b), c3(c), c3(q));
    let l = norm(&normal_from_shorter_edges(a, b, c));
    if l > 0.0 { det / l } else { 0.0 }
}

/// The float normal of `(a, b, c)` from its two shorter edges (the vertex opposite the longest
/// edge as origin).
fn normal_from_shorter_edges(a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let (ab, bc, ca) = (norm(&(b - a)), norm(&(c - b)), norm(&(a - c)));
    if ab >= bc && ab >= ca {
        cross(&(a - c), &(b - c))
    } else if bc >= ca {
        cross(&(b - a), &(c - a))
    } else {
        cross(&(c - b), &(a - b))
    }
}

/// Check `faces` (indices into `points`, counter-clockwise seen from outside) as the convex hull
/// of `points`, with exact predicates. Returns every violated property (empty: valid).
/// A valid result implies every extreme input point is a hull vertex (a non-vertex point on a
/// closed convex mesh containing all points is a convex combination of vertices), and every hull
/// vertex is an input point (faces index the points).
pub fn validate(points: &[Vec3], faces: &[[u32; 3]]) -> Vec<Violation> {
    validate_impl(points, points.len(), faces)
}

/// Check a mesh with its own vertex list (as read from an OBJ or OFF file) as the hull of
/// `points`: each mesh vertex must be an input point with exactly the same coordinates; then as
/// [`validate`].
pub fn validate_mesh(points: &[Vec3], vertices: &[Vec3], faces: &[[u32; 3]]) -> Vec<Violation> {
    if vertices.is_empty() {
        return validate(points, faces);
    }
    let mut index: HashMap<[u64; 3], u32> = HashMap::with_capacity(points.len());
    for (i, q) in points.iter().enumerate() {
        index.entry(coord_key(q)).or_insert(i as u32);
    }
    let mut all = points.to_vec();
    let mut map = Vec::with_capacity(vertices.len());
    let mut missing: Option<(usize, Vec3)> = None;
    let mut count = 0;
    for (i, v) in vertices.iter().enumerate() {
        match index.get(&coord_key(v)) {
            Some(&j) => map.push(j),
            None => {
                count += 1;
                missing.get_or_insert((i, *v));
                map.push(all.len() as u32);
                all.push(*v);
            }
        }
    }
    let mapped: Vec<[u32; 3]> =
        faces.iter().map(|f| f.map(|v| if (v as usize) < map.len() { map[v as usize] } else { u32::MAX })).collect();
    let mut out = Vec::new();
    if let Some((vertex, at)) = missing {
        out.push(Violation::VertexNotInput { vertex, at, count });
    }
    out.extend(validate_impl(&all, points.len(), &mapped));
    out
}

/// The checks of `[hull.validate]` in order, on the points `all` (the first `n_input` are the
/// input; the rest are mesh vertices that are not input points) and the mesh `faces`.
fn validate_impl(all: &[Vec3], n_input: usize, faces: &[[u32; 3]]) -> Vec<Violation> {
    if let Some(bad) = bad_faces(all.len(), faces) {
        return vec![bad];
    }
    let mut out = Vec::new();
    let degenerate = degenerate_faces(all, faces);
    let no_degenerate = degenerate.is_none();
    out.extend(degenerate);
    let edges = directed_edges(faces);
    let not_manifold = open_or_non_manifold_edge(&edges);
    let manifold = not_manifold.is_none();
    out.extend(not_manifold);
    let chi = euler_characteristic(faces, &edges);
    if faces.is_empty() || (manifold && chi != 2) {
        out.push(Violation::Euler { characteristic: chi });
    }
    let mut convex = manifold && chi == 2 && no_degenerate;
    if manifold && let Some(reflex) = reflex_edge(all, faces, &edges) {
        out.push(reflex);
        convex = false;
    }
    let outside = if convex {
        let nb = neighbours(faces, &edges);
        Locator::new(all, faces, &nb).map_or_else(|| points_outside_brute(all, n_input, faces), |l| l.points_outside(n_input))
    } else {
        points_outside_brute(all, n_input, faces)
    };
    out.extend(outside);
    out
}

/// Each directed edge `(from, to)` with the faces that use it and their far vertices.
type Edges = BTreeMap<(u32, u32), Vec<(usize, u32)>>;

/// Faces that refer to a vertex that does not exist (of `n` points) or repeat one.
fn bad_faces(n: usize, faces: &[[u32; 3]]) -> Option<Violation> {
    let n = n as u32;
    let bad: Vec<usize> = faces
        .iter()
        .enumerate()
        .filter(|(_, f)| f.iter().any(|&v| v >= n) || f[0] == f[1] || f[1] == f[2] || f[0] == f[2])
        .map(|(i, _)| i)
        .collect();
    bad.first().map(|&face| Violation::BadFace { face, count: bad.len() })
}

/// Faces whose three vertices are exactly collinear.
fn degenerate_faces(all: &[Vec3], faces: &[[u32; 3]]) -> Option<Violation> {
    let pt = |v: u32| &all[v as usize];
    let degenerate: Vec<usize> =
        faces.iter().enumerate().filter(|(_, f)| collinear(pt(f[0]), pt(f[1]), pt(f[2]))).map(|(i, _)| i).collect();
    degenerate.first().map(|&face| Violation::DegenerateFace { face, count: degenerate.len() })
}

/// The directed edges of `faces`, each with its users (face, far vertex).
fn directed_edges(faces: &[[u32; 3]]) -> Edges {
    let mut edges = Edges::new();
    for (i, f) in faces.iter().enumerate() {
        for k in 0..3 {
            edges.entry((f[k], f[(k + 1) % 3])).or_default().push((i, f[(k + 2) % 3]));
        }
    }
    edges
}

/// The first directed edge (in edge order) not used exactly once with its twin used exactly
/// once, and how many such edges there are. A twin that no face uses is an offending directed
/// edge too, counted from its side.
fn open_or_non_manifold_edge(edges: &Edges) -> Option<Violation> {
    let mut first_bad = None;
    let mut bad_edges = 0;
    for (e, users) in edges {
        let twin = edges.get(&(e.1, e.0)).map_or(0, |v| v.len());
        if users.len() != 1 || twin != 1 {
            bad_edges += 1;
            first_bad.get_or_insert((*e, users.len(), twin));
        }
    }
    first_bad.map(|(edge, uses, twin_uses)| Violation::OpenOrNonManifoldEdge { edge, uses, twin_uses, count: bad_edges })
}

/// V - E + F, with E the number of directed edges over 2 (rounded up).
fn euler_characteristic(faces: &[[u32; 3]], edges: &Edges) -> i64 {
    let mut verts: Vec<u32> = faces.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    verts.len() as i64 - edges.len().div_ceil(2) as i64 + faces.len() as i64
}

/// Whether directed edge `e` runs from its lower vertex to its higher: the one direction of
/// each undirected edge that [`reflex_edge`] visits it from (no edge joins a vertex to itself:
/// [`bad_faces`] refuses such faces first).
fn low_to_high(e: &(u32, u32)) -> bool {
    e.0 < e.1
}

/// On a closed oriented manifold: the edges whose far vertex of one face lies exactly above the
/// other face, the worst (farthest above, float distance) first.
fn reflex_edge(all: &[Vec3], faces: &[[u32; 3]], edges: &Edges) -> Option<Violation> {
    let pt = |v: u32| &all[v as usize];
    let mut worst: Option<((u32, u32), f64)> = None;
    let mut count = 0;
    for (e, users) in edges.iter().filter(|(e, _)| low_to_high(e)) {
        let (f, _) = users[0];
        let (_, far) = edges[&(e.1, e.0)][0];
        let t = faces[f];
        if Exact::orient(pt(t[0]), pt(t[1]), pt(t[2]), pt(far)) == Orientation::Above {
            count += 1;
            let d = distance(pt(t[0]), pt(t[1]), pt(t[2]), pt(far));
            if worst.is_none_or(|(_, w)| d > w) {
                worst = Some((*e, d));
            }
        }
    }
    worst.map(|(edge, distance)| Violation::Reflex { edge, distance, count })
}

/// The neighbour of each face across each of its edges, on a closed oriented manifold.
fn neighbours(faces: &[[u32; 3]], edges: &Edges) -> Vec<[u32; 3]> {
    faces.iter().map(|f| [0, 1, 2].map(|k| edges[&(f[(k + 1) % 3], f[k])][0].0 as u32)).collect()
}

/// Every (point, face) pair, with a float filter: exact orient only near a face's plane.
fn points_outside_brute(all: &[Vec3], n_input: usize, faces: &[[u32; 3]]) -> Option<Violation> {
    points_outside_within(all, n_input, faces, BRUTE_FORCE_PAIRS)
}

/// [`points_outside_brute`] with at most `max_pairs` point-face pairs, else not checked.
fn points_outside_within(all: &[Vec3], n_input: usize, faces: &[[u32; 3]], max_pairs: usize) -> Option<Violation> {
    if n_input.saturating_mul(faces.len()) > max_pairs {
        return Some(Violation::PointsNotChecked { points: n_input, faces: faces.len() });
    }
    let pt = |v: u32| &all[v as usize];
    let mut worst: Option<(usize, usize, f64)> = None;
    let mut count = 0;
    let planes: Vec<Plane> = faces.iter().map(|t| Plane::new(pt(t[0]), pt(t[1]), pt(t[2]))).collect();
    let mut ambiguous: Vec<usize> = Vec::new();
    for (pi, q) in all[..n_input].iter().enumerate() {
        // float-decided faces first; the near-zero cases are settled exactly only when no face
        // is clearly below the point, and only until one is Above
        let mut here: Option<(usize, f64)> = None;
        ambiguous.clear();
        for (fi, plane) in planes.iter().enumerate() {
            let t = faces[fi];
            let a = pt(t[0]);
            let dd = q - a;
            let s = dot(&plane.n, &dd);
            let m = plane.error_bound(&dd);
            if s > m {
                let dist = distance(a, pt(t[1]), pt(t[2]), q);
                if here.is_none_or(|(_, w)| dist > w) {
                    here = Some((fi, dist));
                }
            } else if s >= -m {
                ambiguous.push(fi);
            }
        }
        if here.is_none() {
            for &fi in &ambiguous {
                let t = faces[fi];
                if Exact::orient(pt(t[0]), pt(t[1]), pt(t[2]), q) == Orientation::Above {
                    here = Some((fi, distance(pt(t[0]), pt(t[1]), pt(t[2]), q)));
                    break;
                }
            }
        }
        if let Some((fi, dist)) = here {
            count += 1;
            if worst.is_none_or(|(_, _, w)| dist > w) {
                worst = Some((pi, fi, dist));
            }
        }
    }
    worst.map(|(point, face, distance)| Violation::PointOutside { point, face, distance, count })
}

/// Per-face error term of the inner-ball shortcut (dimensionless; it multiplies
/// `max(|e1| |e2|, |b - o| |c - o|) |a - o| / |n|`, a length, with `e1 = b - a`, `e2 = c - a`,
/// `n = e1 x e2` in floats). The float distance of the interior point `o` below face
/// `(a, b, c)` (as the private `distance` computes it: `robust::orient3d`'s value over the
/// length of a float normal) is within that term of the exact distance. The smallest of the
/// faces' lower bounds, shrunk by [`INNER_BALL_SHRINK`], is the radius of a ball about `o`
/// inside the mesh: the point locator of a convex mesh counts the points in it as inside
/// without a walk. This is the one float decision of the checker.
///
/// Why the term is a bound: `robust::orient3d` returns a value within `7.8e-16 P` of the exact
/// determinant (its stage-A bound `(7 + 56u) u`, the loosest of its stages), where `P`, its
/// permanent over `a - o`, `b - o`, `c - o`, is at most `3 |a - o| |b - o| |c - o|`
/// (Cauchy-Schwarz on each of its three terms): an error below `2.4e-15 |a - o| |b - o|
/// |c - o|`, which the `|b - o| |c - o|` side of the max covers 428 times over. The rounding
/// of the normal's length adds a relative error of a few `u |e1| |e2| / |n|` (large only on a
/// sliver), at most `|a - o|` times that in the distance, which the `|e1| |e2|` side covers
/// over 1000 times. So every face's lower bound is below its exact distance, and the ball,
/// whose radius is at most the nearest face's lower bound, is inside the mesh.
///
/// History: the term was `1e-12 |e1| |e2| |a - o| / |n|` alone, a bound only when
/// `|b - o| |c - o| <= 428 |e1| |e2|`; on the small faces of fine meshes it was not (19 faces
/// of a 20 000-point sphere had a lower bound above their distance; on a 10^6-point sphere the
/// error was up to 1.6e4 times the term). `inner_ball_term_bounds_every_face` keeps it sound.
/// Larger walks more points (never a different verdict); below about `2.4e-15` it is unsound.
pub const INNER_BALL_ERR: f64 = 1e-12;

/// Relative shrink of the inner ball (dimensionless), applied to its radius and again to the
/// radius squared. It covers the rounding of the squared distance `|q - o|^2` that the test
/// computes (three differences, three products, two sums: a relative error below `5u`, about
/// 6e-16), of `r^2`, and of the subtraction in each face's lower bound; 1e-12 is over 1000
/// times that. Larger only walks more points; below `5u` a point just outside the ball's
/// sphere could be counted inside. The two shrinks are two margins, each enough alone, so a
/// mutant that flips either one changes no verdict (both are listed as equivalent in
/// `.cargo/mutants.toml`, each relying on the other).
pub const INNER_BALL_SHRINK: f64 = 1e-12;

/// Point location in a closed convex mesh: the cone from an interior point `o` through each face
/// partitions space, a walk across faces finds the cone holding a point, and the point is
/// outside exactly when it is above that cone's face. All decisions exact, but for the
/// inner-ball shortcut ([`INNER_BALL_ERR`]).
struct Locator<'a> {
    all: &'a [Vec3],
    faces: &'a [[u32; 3]],
    nb: &'a [[u32; 3]],
    o: Vec3,
    /// Radius of a ball about `o` taken to be inside the mesh ([`INNER_BALL_ERR`] says when
    /// that is sound).
    r_in: f64,
    /// A face to start each walk from, per cell of [`BINS`] x [`BINS`] on each of the six
    /// faces of a cube about `o` (`u32::MAX`: none).
    bins: Vec<u32>,
    /// Steps a walk may take before the point is tested against every face instead (a
    /// generous budget: a walk ends in far fewer steps on any mesh it can end on).
    walk_limit: usize,
}

/// Cells per side of each cube face of the walk's start table (a count): a speed choice; the
/// walk's result does not depend on where it starts.
const BINS: usize = 24;

/// Multiplier and increment of the walk's random choice of first edge: Knuth's MMIX linear
/// congruential generator (any full-period constants would do; the walk's result is exact).
const WALK_LCG: (u64, u64) = (6364136223846793005, 1442695040888963407);

/// The walk's initial state for [`Locator::points_outside`] (the 64-bit golden ratio; any value
/// would do).
const WALK_SEED: u64 = 0x9E37_79B9_7F4A_7C15;

/// The centroid of the mesh's vertices (the sum in ascending vertex order, then divided).
fn vertex_centroid(all: &[Vec3], faces: &[[u32; 3]]) -> Vec3 {
    let mut vs: Vec<u32> = faces.iter().flatten().copied().collect();
    vs.sort_unstable();
    vs.dedup();
    let mut o = Vec3::zeros();
    for &v in &vs {
        for k in 0..3 {
            o[k] += all[v as usize][k];
        }
    }
    o.map(|c| c / vs.len() as f64)
}

/// The inner ball's radius about `o` ([`INNER_BALL_ERR`], [`INNER_BALL_SHRINK`]); None when
/// `o` is not exactly strictly inside every face.
fn inner_radius(all: &[Vec3], faces: &[[u32; 3]], o: &Vec3) -> Option<f64> {
    let pt = |v: u32| &all[v as usize];
    let mut r_in = f64::INFINITY;
    for t in faces {
        let (a, b, c) = (pt(t[0]), pt(t[1]), pt(t[2]));
        if Exact::orient(a, b, c, o) != Orientation::Below {
            return None;
        }
        r_in = r_in.min(inner_distance_lower_bound(a, b, c, o));
    }
    Some(if r_in.is_finite() { r_in.max(0.0) * (1.0 - INNER_BALL_SHRINK) } else { 0.0 })
}

/// The float distance of `o` below face `(a, b, c)` less its error term ([`INNER_BALL_ERR`]).
fn inner_distance_lower_bound(a: &Vec3, b: &Vec3, c: &Vec3, o: &Vec3) -> f64 {
    let (e1, e2) = ((b - a), (c - a));
    let n = cross(&e1, &e2);
    let l = norm(&n);
    let d = a - o;
    let dist = -distance(a, b, c, o);
    let scale = (norm(&e1) * norm(&e2)).max(norm(&(b - o)) * norm(&(c - o)));
    let err = INNER_BALL_ERR * scale * norm(&d) / l;
    dist - err
}

impl<'a> Locator<'a> {
    /// The locator of a closed convex mesh, from its vertices' centroid; None when that is not
    /// exactly strictly inside every face (then the caller uses brute force).
    fn new(all: &'a [Vec3], faces: &'a [[u32; 3]], nb: &'a [[u32; 3]]) -> Option<Self> {
        let o = vertex_centroid(all, faces);
        let r_in = inner_radius(all, faces, &o)?;
        let mut l = Locator { all, faces, nb, o, r_in, bins: vec![u32::MAX; 6 * BINS * BINS], walk_limit: 4 * faces.len() + 16 };
        for (fi, t) in faces.iter().enumerate() {
            let mut c = Vec3::zeros();
            for &v in t {
                for k in 0..3 {
                    c[k] += all[v as usize][k] / 3.0;
                }
            }
            let b = l.bin(&c);
            l.bins[b] = fi as u32;
        }
        Some(l)
    }

    /// The start-table cell of the direction of `q` from `o`.
    fn bin(&self, q: &Vec3) -> usize {
        let d = q - self.o;
        let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
        let (face, u, v, m) = if ax >= ay && ax >= az {
            (if d[0] > 0.0 { 0 } else { 1 }, d[1], d[2], ax)
        } else if ay >= az {
            (if d[1] > 0.0 { 2 } else { 3 }, d[0], d[2], ay)
        } else {
            (if d[2] > 0.0 { 4 } else { 5 }, d[0], d[1], az)
        };
        if m == 0.0 || !m.is_finite() {
            return 0;
        }
        let cell = |x: f64| (((x / m + 1.0) * 0.5 * BINS as f64) as usize).min(BINS - 1);
        face * BINS * BINS + cell(u) * BINS + cell(v)
    }

    /// The face whose cone holds `q`, or None if the walk did not end (then use brute force).
    fn locate(&self, q: &Vec3, start: u32, salt: &mut u64) -> Option<u32> {
        let pt = |v: u32| &self.all[v as usize];
        let mut f = start;
        for _ in 0..self.walk_limit {
            let t = self.faces[f as usize];
            // stochastic walk: try the edges from a varying first one (terminates with
            // probability 1 on any triangulation)
            *salt = salt.wrapping_mul(WALK_LCG.0).wrapping_add(WALK_LCG.1);
            let r = (*salt >> 33) as usize % 3;
            let mut moved = false;
            for j in 0..3 {
                let k = (r + j) % 3;
                if Exact::orient(&self.o, pt(t[k]), pt(t[(k + 1) % 3]), q) == Orientation::Below {
                    f = self.nb[f as usize][k];
                    moved = true;
                    break;
                }
            }
            if !moved {
                return Some(f);
            }
        }
        None
    }

    #[cfg(test)]
    fn points_outside_one(&self, q: &Vec3) -> bool {
        let pt = |v: u32| &self.all[v as usize];
        let mut salt = 1;
        let f = self.locate(q, self.bins[self.bin(q)].min(self.faces.len() as u32 - 1), &mut salt).expect("walk ends");
        let t = self.faces[f as usize];
        Exact::orient(pt(t[0]), pt(t[1]), pt(t[2]), q) == Orientation::Above
    }

    fn points_outside(&self, n_input: usize) -> Option<Violation> {
        let pt = |v: u32| &self.all[v as usize];
        let mut worst: Option<(usize, usize, f64)> = None;
        let mut count = 0;
        let mut last = 0u32;
        let mut salt = WALK_SEED;
        let r2 = self.r_in * self.r_in * (1.0 - INNER_BALL_SHRINK);
        for (pi, q) in self.all[..n_input].iter().enumerate() {
            let d = q - self.o;
            if dot(&d, &d) < r2 {
                continue;
            }
            let b = self.bins[self.bin(q)];
            let start = if b == u32::MAX { last } else { b };
            let hit = match self.locate(q, start, &mut salt) {
                Some(f) => {
                    last = f;
                    let t = self.faces[f as usize];
                    (Exact::orient(pt(t[0]), pt(t[1]), pt(t[2]), q) == Orientation::Above).then_some(f as usize)
                }
                None => self.faces.iter().position(|t| Exact::orient(pt(t[0]), pt(t[1]), pt(t[2]), q) == Orientation::Above),
            };
            if let Some(fi) = hit {
                count += 1;
                let t = self.faces[fi];
                let dist = distance(pt(t[0]), pt(t[1]), pt(t[2]), q);
                if worst.is_none_or(|(_, _, w)| dist > w) {
                    worst = Some((pi, fi, dist));
                }
            }
        }
        worst.map(|(point, face, distance)| Violation::PointOutside { point, face, distance, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::hull::convex_hull;
    use crate::num::rng::SplitMix64;

    /// `[hull.validate]` the brute-force point test checks up to its pair limit and no further:
    /// 4 points against a tetrahedron's 4 faces are 16 pairs, checked (all inside or on) with
    /// a limit of 16, not checked with 15, which is a violation that says so.
    #[test]
    fn the_brute_force_test_stops_at_its_pair_limit() {
        let p = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert!(validate(&p, &faces).is_empty(), "the faces are the tetrahedron's, outward");
        assert_eq!(points_outside_within(&p, 4, &faces, 16), None);
        let v = points_outside_within(&p, 4, &faces, 15).expect("16 pairs are beyond 15");
        assert_eq!(v, Violation::PointsNotChecked { points: 4, faces: 4 });
        assert_eq!(v.property(), "points-not-checked");
        assert!(v.to_string().starts_with("points not checked: the mesh is not convex, and 4 points x 4 faces is beyond"), "{v}");
    }

    /// `[hull.validate]` the worst offender on ties: of two points equally far outside (one point
    /// listed twice), the first; of two faces a point is equally far above, the first (brute force and walk alike).
    #[test]
    fn the_worst_offender_is_the_first_on_ties() {
        let mut p = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        // one point twice below z = 0 (face 0), by 1
        p.extend([Vec3::new(0.2, 0.2, -1.0), Vec3::new(0.2, 0.2, -1.0)]);
        let edges = directed_edges(&faces);
        let nb = neighbours(&faces, &edges);
        let walk = Locator::new(&p, &faces, &nb).expect("a tetrahedron has an inside").points_outside(p.len());
        for v in [points_outside_within(&p, p.len(), &faces, usize::MAX), walk] {
            let Some(Violation::PointOutside { point, face, distance: d, count }) = v else { panic!("{v:?}") };
            assert_eq!((point, face, count), (4, 0, 2));
            assert!((d - 1.0).abs() < 1e-12, "{d}");
        }
        // beyond x = 0 (face 2) and y = 0 (face 1) by 1 each
        let q = vec![p[0], p[1], p[2], p[3], Vec3::new(-1.0, -1.0, 0.2)];
        let Some(Violation::PointOutside { point, face, .. }) = points_outside_within(&q, q.len(), &faces, usize::MAX) else {
            panic!("outside")
        };
        assert_eq!((point, face), (4, 1));
    }

    /// `[hull.validate]` the reflex edge reported is the worst: an octahedron with its top vertex
    /// pushed below its four neighbours' plane, off centre, has several reflex edges at
    /// different depths; the one reported is the deepest (by a cross-product height computed
    /// here), which is not the first in edge order, with the count of all.
    #[test]
    fn the_reflex_edge_reported_is_the_deepest() {
        let p = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.3, 0.1, -0.2),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        let edges = directed_edges(&faces);
        let height = |t: [u32; 3], q: u32| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            let n = cross(&(b - a), &(c - a));
            dot(&n, &(p[q as usize] - a)) / dot(&n, &n).sqrt()
        };
        // every edge (a < b): the far vertex of its other face above the face that has a -> b
        let mut reflex: Vec<((u32, u32), f64)> = Vec::new();
        for (i, t) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let other = faces.iter().position(|g| (0..3).any(|j| (g[j], g[(j + 1) % 3]) == (b, a))).unwrap();
                let far = faces[other].iter().copied().find(|&v| v != a && v != b).unwrap();
                let h = height(faces[i], far);
                if a < b && h > 1e-9 {
                    reflex.push(((a, b), h));
                }
            }
        }
        reflex.sort_by_key(|r| r.0);
        let deepest = *reflex.iter().max_by(|x, y| x.1.total_cmp(&y.1)).unwrap();
        assert!(reflex.len() >= 3 && deepest.0 != reflex[0].0, "{reflex:?}");
        let Some(Violation::Reflex { edge, distance, count }) = reflex_edge(&p, &faces, &edges) else { panic!("a reflex edge") };
        assert_eq!((edge, count), (deepest.0, reflex.len()), "{reflex:?}");
        assert!((distance - deepest.1).abs() < 1e-12, "{distance} against {deepest:?}");
    }

    /// `[hull.validate]` the reported distance above a face: the height over the unit normal
    /// (3 above the plane z = 0 of a right triangle, -2 below it, either orientation's sign), and
    /// 0 for a face with no area (its normal has length 0), never NaN.
    #[test]
    fn distance_is_the_height_and_zero_on_a_face_without_area() {
        let (a, b, c) = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        let near = |d: f64, want: f64| assert!((d - want).abs() < 1e-12, "{d} for {want}");
        near(distance(&a, &b, &c, &Vec3::new(0.3, 0.2, 3.0)), 3.0);
        near(distance(&a, &c, &b, &Vec3::new(0.3, 0.2, 3.0)), -3.0);
        near(distance(&a, &b, &c, &Vec3::new(5.0, -7.0, -2.0)), -2.0);
        assert_eq!(distance(&a, &a, &a, &Vec3::new(0.0, 0.0, 1.0)), 0.0);
        assert_eq!(distance(&a, &b, &Vec3::new(4.0, 0.0, 0.0), &Vec3::new(0.0, 0.0, 1.0)), 0.0);
    }

    /// `[hull.validate]`: the walk-based point location agrees with the brute-force test on
    /// every point of a cloud around a hull (inside, on vertices, just outside, far outside).
    #[test]
    fn locator_agrees_with_brute_force() {
        let mut g = SplitMix64::new(3);
        let mut pts: Vec<Vec3> = Vec::new();
        while pts.len() < 400 {
            let p = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
            if dot(&p, &p) <= 1.0 {
                pts.push(p);
            }
        }
        let h = convex_hull::<Exact>(&pts).unwrap();
        let mut probes = pts.clone();
        for i in 0..3000 {
            let s = [0.5, 0.99, 1.0, 1.001, 1.05, 3.0][i % 6];
            let p = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
            probes.push(p.map(|c| c * s));
        }
        let edges = directed_edges(&h.faces);
        let nb = neighbours(&h.faces, &edges);
        let loc = Locator::new(&probes, &h.faces, &nb).expect("interior point");
        let mut outside = 0;
        for (i, q) in probes.iter().enumerate() {
            let brute = h
                .faces
                .iter()
                .any(|t| Exact::orient(&probes[t[0] as usize], &probes[t[1] as usize], &probes[t[2] as usize], q) == Orientation::Above);
            let one = loc.points_outside_one(q);
            assert_eq!(brute, one, "probe {i} {q:?}");
            outside += brute as usize;
        }
        assert!(outside > 500 && outside < 3000, "{outside}");
        // and the whole-set answers agree
        let a = loc.points_outside(probes.len());
        let b = points_outside_brute(&probes, probes.len(), &h.faces);
        assert_eq!(a.map(|v| v.to_string()), b.map(|v| v.to_string()));
        // when every walk gives up at once, each point is tested against every face: as many
        // outside, and the worst reported above a face that sees it, by its distance to that face
        let no_walk = Locator { walk_limit: 0, ..loc };
        let Some(Violation::PointOutside { point, face, distance: d, count }) = no_walk.points_outside(probes.len()) else {
            panic!("points outside")
        };
        let t = h.faces[face].map(|v| &probes[v as usize]);
        assert_eq!(count, outside);
        assert_eq!(Exact::orient(t[0], t[1], t[2], &probes[point]), Orientation::Above);
        assert_eq!(d, distance(t[0], t[1], t[2], &probes[point]));
    }

    /// `det[a - o, b - o, c - o]` in double-double arithmetic (error about `u^2` of the terms):
    /// a reference for the float determinant.
    fn det_double_double(a: &Vec3, b: &Vec3, c: &Vec3, o: &Vec3) -> f64 {
        type Dd = (f64, f64);
        fn two_sum(a: f64, b: f64) -> Dd {
            let s = a + b;
            let bb = s - a;
            (s, (a - (s - bb)) + (b - bb))
        }
        fn add(x: Dd, y: Dd) -> Dd {
            let (s, e) = two_sum(x.0, y.0);
            two_sum(s, e + x.1 + y.1)
        }
        fn mul(x: Dd, y: Dd) -> Dd {
            let p = x.0 * y.0;
            two_sum(p, x.0.mul_add(y.0, -p) + x.0 * y.1 + x.1 * y.0)
        }
        let neg = |x: Dd| (-x.0, -x.1);
        let diff = |p: &Vec3| [0, 1, 2].map(|k| two_sum(p[k], -o[k]));
        let (ad, bd, cd) = (diff(a), diff(b), diff(c));
        let minor = |x: Dd, y: Dd, z: Dd, w: Dd| add(mul(x, y), neg(mul(z, w)));
        let t1 = mul(ad[2], minor(bd[0], cd[1], cd[0], bd[1]));
        let t2 = mul(bd[2], minor(cd[0], ad[1], ad[0], cd[1]));
        let t3 = mul(cd[2], minor(ad[0], bd[1], bd[0], ad[1]));
        let d = add(add(t1, t2), t3);
        d.0 + d.1
    }

    /// `[hull.validate]` the inner ball's per-face term ([`INNER_BALL_ERR`]) bounds the error
    /// of every face: on a 20 000-point sphere, no face's lower bound exceeds its distance
    /// computed in double-double, where the old term (`|e1| |e2|` alone) was exceeded on 19
    /// faces (counted here too, so the test would fail if the max were dropped); and the inner
    /// radius it gives is within a millionth of the true in-radius.
    #[test]
    fn inner_ball_term_bounds_every_face() {
        // first the term itself, worked by hand on a face whose sizes differ: the face
        // (0,0,-3) (0,4,-3) (4,0,-3) lies 3 m below o = 0; |e1| |e2| = 16, |b - o| |c - o| = 25,
        // |a - o| = 3, |n| = 16, so the term is INNER_BALL_ERR * 25 * 3 / 16
        let (a, b, c) = (Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, 4.0, -3.0), Vec3::new(4.0, 0.0, -3.0));
        let lower = inner_distance_lower_bound(&a, &b, &c, &Vec3::zeros());
        approx::assert_relative_eq!(3.0 - lower, INNER_BALL_ERR * 25.0 * 3.0 / 16.0, max_relative = 1e-3);
        // and one where the edges from a are the longer pair: a = (-10,-10,-1), b = (0,1,-1),
        // c = (1,0,-1), 1 m below o; |e1| |e2| = 221 > |b - o| |c - o| = 2, |a - o| = sqrt 201,
        // |n| = 21
        let (a, b, c) = (Vec3::new(-10.0, -10.0, -1.0), Vec3::new(0.0, 1.0, -1.0), Vec3::new(1.0, 0.0, -1.0));
        let lower = inner_distance_lower_bound(&a, &b, &c, &Vec3::zeros());
        approx::assert_relative_eq!(1.0 - lower, INNER_BALL_ERR * 221.0 * 201f64.sqrt() / 21.0, max_relative = 1e-3);
        let mut g = SplitMix64::new(2);
        let mut pts: Vec<Vec3> = Vec::new();
        while pts.len() < 20_000 {
            let p = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
            let r = norm(&p);
            if r <= 1.0 && r > 0.1 {
                pts.push(p.map(|c| c / r));
            }
        }
        let h = convex_hull::<Exact>(&pts).unwrap();
        let o = vertex_centroid(&pts, &h.faces);
        let (mut over, mut over_old, mut in_radius) = (0, 0, f64::INFINITY);
        for t in &h.faces {
            let (a, b, c) = (&pts[t[0] as usize], &pts[t[1] as usize], &pts[t[2] as usize]);
            // the exact distance, up to the normal's rounding (far below the term)
            let true_dist = det_double_double(a, b, c, &o).abs() / norm(&normal_from_shorter_edges(a, b, c));
            in_radius = in_radius.min(true_dist);
            if inner_distance_lower_bound(a, b, c, &o) > true_dist {
                over += 1;
            }
            let n = norm(&cross(&(b - a), &(c - a)));
            let old_term = INNER_BALL_ERR * norm(&(b - a)) * norm(&(c - a)) * norm(&(a - o)) / n;
            if -distance(a, b, c, &o) - old_term > true_dist {
                over_old += 1;
            }
        }
        let r_in = inner_radius(&pts, &h.faces, &o).expect("o inside");
        assert!(r_in < in_radius, "the radius {r_in} stays below the in-radius {in_radius}");
        // and it is a useful bound: within a millionth of the in-radius (the error term is tiny)
        assert!(r_in > in_radius * (1.0 - 1e-6), "the radius {r_in} is close to the in-radius {in_radius}");
        assert_eq!(over, 0, "faces whose lower bound exceeds their distance");
        assert_eq!(over_old, 19, "faces whose lower bound by the old term exceeds their distance");
    }
}
