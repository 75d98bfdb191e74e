//! One exact checker for any triangle mesh against its input points (`[hull.validate]`): unit
//! tests, property tests, fuzz targets and `chalk check-hull` all call [`validate`].

use std::collections::BTreeMap;

use super::predicates::{Exact, Kernel, Orientation, collinear};

/// One violated property, with its worst (or first) offender.
#[derive(Debug, Clone, PartialEq)]
pub enum Violation {
    /// A face refers to a point index that does not exist, or repeats a vertex.
    BadFace {
        /// Face index.
        face: usize,
    },
    /// A face's three vertices are collinear (zero area).
    DegenerateFace {
        /// Face index.
        face: usize,
    },
    /// A directed edge appears in more than one face, or its reverse in none (not a closed,
    /// consistently oriented 2-manifold).
    OpenOrNonManifoldEdge {
        /// The directed edge.
        edge: (u32, u32),
        /// How many faces use it in this direction.
        uses: usize,
    },
    /// V - E + F is not 2.
    Euler {
        /// V - E + F.
        characteristic: i64,
    },
    /// An edge is reflex: the far vertex of one face lies strictly above the other.
    Reflex {
        /// The edge.
        edge: (u32, u32),
    },
    /// An input point lies strictly outside a face's plane.
    PointOutside {
        /// The point.
        point: usize,
        /// A face it is outside of.
        face: usize,
        /// How many (point, face) pairs are outside in all.
        count: usize,
    },
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::BadFace { face } => write!(f, "face {face} refers to a missing point or repeats a vertex"),
            Violation::DegenerateFace { face } => write!(f, "face {face} has collinear vertices (zero area)"),
            Violation::OpenOrNonManifoldEdge { edge, uses } => {
                write!(
                    f,
                    "edge {}->{} is used {uses} times in that direction and must be used once, with its twin once",
                    edge.0 + 1,
                    edge.1 + 1
                )
            }
            Violation::Euler { characteristic } => write!(f, "V - E + F = {characteristic}, not 2"),
            Violation::Reflex { edge } => write!(f, "edge {}-{} is reflex (the mesh is not convex there)", edge.0 + 1, edge.1 + 1),
            Violation::PointOutside { point, face, count } => {
                write!(f, "input point {} lies outside face {face} ({count} point-face pairs outside in all)", point + 1)
            }
        }
    }
}

/// Check `faces` (indices into `points`, counter-clockwise seen from outside) as the convex hull
/// of `points`, with exact predicates. Returns every violated property (empty: valid).
/// A valid result implies every extreme input point is a hull vertex (a non-vertex point on a
/// closed convex mesh containing all points is a convex combination of vertices).
pub fn validate(points: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<Violation> {
    let mut out = Vec::new();
    let n = points.len() as u32;
    for (i, f) in faces.iter().enumerate() {
        if f.iter().any(|&v| v >= n) || f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
            out.push(Violation::BadFace { face: i });
            return out;
        }
    }
    for (i, f) in faces.iter().enumerate() {
        if collinear(&points[f[0] as usize], &points[f[1] as usize], &points[f[2] as usize]) {
            out.push(Violation::DegenerateFace { face: i });
            break;
        }
    }
    // directed edges -> (face, far vertex)
    let mut edges: BTreeMap<(u32, u32), Vec<(usize, u32)>> = BTreeMap::new();
    for (i, f) in faces.iter().enumerate() {
        for k in 0..3 {
            edges.entry((f[k], f[(k + 1) % 3])).or_default().push((i, f[(k + 2) % 3]));
        }
    }
    let mut manifold = true;
    for (e, users) in &edges {
        let twin = edges.get(&(e.1, e.0)).map_or(0, |v| v.len());
        if users.len() != 1 || twin != 1 {
            out.push(Violation::OpenOrNonManifoldEdge { edge: *e, uses: users.len() });
            manifold = false;
            break;
        }
    }
    let mut verts: Vec<u32> = faces.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    let chi = verts.len() as i64 - (edges.len() / 2) as i64 + faces.len() as i64;
    if faces.is_empty() || (manifold && chi != 2) {
        out.push(Violation::Euler { characteristic: chi });
    }
    if manifold {
        for (e, users) in &edges {
            if e.0 > e.1 {
                continue;
            }
            let (f, _) = users[0];
            let (_, far) = edges[&(e.1, e.0)][0];
            let t = faces[f];
            let o = Exact::orient(&points[t[0] as usize], &points[t[1] as usize], &points[t[2] as usize], &points[far as usize]);
            if o == Orientation::Above {
                out.push(Violation::Reflex { edge: *e });
                break;
            }
        }
    }
    let mut first = None;
    let mut count = 0;
    for (fi, t) in faces.iter().enumerate() {
        let (a, b, c) = (&points[t[0] as usize], &points[t[1] as usize], &points[t[2] as usize]);
        for (pi, q) in points.iter().enumerate() {
            if Exact::orient(a, b, c, q) == Orientation::Above {
                count += 1;
                first.get_or_insert((pi, fi));
            }
        }
    }
    if let Some((point, face)) = first {
        out.push(Violation::PointOutside { point, face, count });
    }
    out
}
