//! The incremental convex hull of paper section 4 (`[hull.algorithm]`), generic over the
//! orientation kernel: an initial tetrahedron, then for each point outside, the faces it sees,
//! the silhouette (horizon) edges, removal of the visible faces and a cone of new faces.
//! Points wait in the outside set of one face each (Qhull's conflict lists); the next point
//! inserted is the farthest of a face's set (by float plane distance: the choice only affects
//! speed, never the result's validity, which depends only on the kernel's visibility decisions).

use std::collections::HashMap;
use std::marker::PhantomData;

use super::predicates::{Kernel, Orientation, collinear};

/// `[hull.input.range]` largest coordinate magnitude accepted: orient3d forms products of three
/// coordinate differences, which must not overflow (2^1023); 2^300 leaves room.
pub const MAX_COORD: f64 = 2.037035976334486e90; // 2^300
/// `[hull.input.range]` smallest non-zero coordinate magnitude accepted: below it the products of
/// differences can underflow and the exact predicate stops being exact.
pub const MIN_COORD: f64 = 4.909093465297727e-91; // 2^-300

/// Why there is no hull (`[hull.degenerate]`).
#[derive(Debug, Clone, PartialEq)]
pub enum HullError {
    /// Fewer than 4 points.
    TooFewPoints(usize),
    /// A coordinate is NaN or infinite.
    NonFinite {
        /// Point index.
        index: usize,
    },
    /// A coordinate is outside `[hull.input.range]`.
    OutOfRange {
        /// Point index.
        index: usize,
        /// The coordinate.
        value: f64,
    },
    /// All points coincide.
    Coincident,
    /// All points lie on one line.
    Collinear,
    /// All points lie in one plane.
    Coplanar,
    /// The kernel's decisions were inconsistent (only the float kernel): the silhouette of the
    /// faces seen from a point was not one simple cycle.
    Inconsistent {
        /// The point being inserted.
        point: usize,
        /// Visible faces found.
        visible: usize,
        /// Silhouette edges found.
        silhouette: usize,
    },
}

impl std::fmt::Display for HullError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HullError::TooFewPoints(n) => write!(f, "a hull needs at least 4 points; got {n}"),
            HullError::NonFinite { index } => write!(f, "point {index} has a NaN or infinite coordinate"),
            HullError::OutOfRange { index, value } => {
                write!(f, "point {index} has coordinate {value:e}; allowed: 0 or magnitude in [2^-300, 2^300]")
            }
            HullError::Coincident => write!(f, "all points coincide"),
            HullError::Collinear => write!(f, "all points are collinear"),
            HullError::Coplanar => write!(f, "all points are coplanar"),
            HullError::Inconsistent { point, visible, silhouette } => write!(
                f,
                "inconsistent visibility inserting point {point}: {visible} visible faces gave {silhouette} silhouette edges that do not form one cycle"
            ),
        }
    }
}

impl std::error::Error for HullError {}

/// A closed triangle mesh over the input points: faces counter-clockwise seen from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Triangles as indices into the input points.
    pub faces: Vec<[u32; 3]>,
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

#[derive(Debug, Clone)]
struct Face {
    v: [u32; 3],
    /// `nb[i]`: the face across edge `(v[i], v[(i + 1) % 3])`.
    nb: [u32; 3],
    alive: bool,
    outside: Vec<u32>,
    mark: u32,
}

/// `[hull.input.range]` check the input at the API edge.
pub fn check_input(points: &[[f64; 3]]) -> Result<(), HullError> {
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
    Ok(())
}

struct Builder<'a, K: Kernel> {
    p: &'a [[f64; 3]],
    faces: Vec<Face>,
    _k: PhantomData<K>,
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl<K: Kernel> Builder<'_, K> {
    fn orient(&self, f: usize, q: u32) -> Orientation {
        let v = self.faces[f].v;
        K::orient(&self.p[v[0] as usize], &self.p[v[1] as usize], &self.p[v[2] as usize], &self.p[q as usize])
    }

    /// Float distance-like score of q above face f (for choosing the farthest point only).
    fn height(&self, f: usize, q: u32) -> f64 {
        let v = self.faces[f].v;
        let a = &self.p[v[0] as usize];
        let n = cross(&sub(&self.p[v[1] as usize], a), &sub(&self.p[v[2] as usize], a));
        dot(&n, &sub(&self.p[q as usize], a))
    }

    fn add_face(&mut self, v: [u32; 3]) -> u32 {
        self.faces.push(Face { v, nb: [u32::MAX; 3], alive: true, outside: Vec::new(), mark: 0 });
        (self.faces.len() - 1) as u32
    }
}

/// Build the convex hull of `points` with kernel `K` (`[hull.algorithm]`).
pub fn convex_hull<K: Kernel>(points: &[[f64; 3]]) -> Result<Hull, HullError> {
    check_input(points)?;
    let p = points;
    // [hull.algorithm] initial tetrahedron: p0: the lexicographically smallest point; p1: the first point farthest
    // from it; p2: the first point farthest from the line p0 p1 that is exactly not collinear;
    // p3: the first point of largest |float orient| that is exactly not coplanar.
    let i0 = (0..p.len()).min_by(|&a, &b| p[a].partial_cmp(&p[b]).expect("finite")).expect("non-empty");
    let d2 = |a: &[f64; 3], b: &[f64; 3]| dot(&sub(a, b), &sub(a, b));
    let mut i1 = i0;
    let mut best = -1.0;
    for (i, q) in p.iter().enumerate() {
        let d = d2(q, &p[i0]);
        if q != &p[i0] && d > best {
            best = d;
            i1 = i;
        }
    }
    if i1 == i0 {
        return Err(HullError::Coincident);
    }
    let line = sub(&p[i1], &p[i0]);
    let mut order: Vec<(f64, usize)> =
        p.iter().enumerate().map(|(i, q)| (-dot(&cross(&line, &sub(q, &p[i0])), &cross(&line, &sub(q, &p[i0]))), i)).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let i2 = order.iter().map(|&(_, i)| i).find(|&i| !collinear(&p[i0], &p[i1], &p[i])).ok_or(HullError::Collinear)?;
    let mut order: Vec<(f64, usize)> =
        p.iter().enumerate().map(|(i, q)| (-super::predicates::orient3d_float(&p[i0], &p[i1], &p[i2], q).abs(), i)).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let i3 = order
        .iter()
        .map(|&(_, i)| i)
        .find(|&i| super::predicates::Exact::orient_is_not_on(&p[i0], &p[i1], &p[i2], &p[i]))
        .ok_or(HullError::Coplanar)?;

    let mut b = Builder::<K> { p, faces: Vec::new(), _k: PhantomData };
    // orient the base so that p3 is below it (inside), with the exact kernel: the initial
    // tetrahedron is always built exactly.
    let (a, bb, c, d) = match super::predicates::Exact::orient(&p[i0], &p[i1], &p[i2], &p[i3]) {
        Orientation::Below => (i0 as u32, i1 as u32, i2 as u32, i3 as u32),
        _ => (i0 as u32, i2 as u32, i1 as u32, i3 as u32),
    };
    for v in [[a, bb, c], [bb, a, d], [c, bb, d], [a, c, d]] {
        b.add_face(v);
    }
    link_all(&mut b.faces, &[0, 1, 2, 3]);
    // assign every other point to the first face that sees it
    let mut stack: Vec<u32> = Vec::new();
    for q in 0..p.len() as u32 {
        if [a, bb, c, d].contains(&q) {
            continue;
        }
        if let Some(f) = (0..4).find(|&f| b.orient(f, q) == Orientation::Above) {
            b.faces[f].outside.push(q);
        }
    }
    for f in 0..4u32 {
        if !b.faces[f as usize].outside.is_empty() {
            stack.push(f);
        }
    }
    let mut epoch = 0u32;
    let mut visible: Vec<u32> = Vec::new();
    let mut horizon: Vec<(u32, usize)> = Vec::new();
    let mut bfs: Vec<u32> = Vec::new();
    while let Some(f) = stack.pop() {
        let fi = f as usize;
        if !b.faces[fi].alive || b.faces[fi].outside.is_empty() {
            continue;
        }
        // the eye: the farthest outside point of this face (first on ties)
        let mut eye = b.faces[fi].outside[0];
        let mut best = b.height(fi, eye);
        for &q in &b.faces[fi].outside[1..] {
            let h = b.height(fi, q);
            if h > best {
                best = h;
                eye = q;
            }
        }
        // [hull.algorithm] visible: faces that see the eye strictly, found by a walk from f
        epoch += 1;
        visible.clear();
        horizon.clear();
        bfs.clear();
        bfs.push(f);
        b.faces[fi].mark = epoch;
        while let Some(g) = bfs.pop() {
            visible.push(g);
            for k in 0..3 {
                let h = b.faces[g as usize].nb[k];
                let hf = &b.faces[h as usize];
                if hf.mark == epoch {
                    continue;
                }
                if b.orient(h as usize, eye) == Orientation::Above {
                    b.faces[h as usize].mark = epoch;
                    bfs.push(h);
                }
            }
        }
        // [hull.algorithm] silhouette: edges of visible faces whose neighbour is not visible
        for &g in &visible {
            for k in 0..3 {
                let h = b.faces[g as usize].nb[k];
                if b.faces[h as usize].mark != epoch {
                    horizon.push((g, k));
                }
            }
        }
        // a disc of V visible triangles with I interior vertices has V + 2 - 2I boundary edges,
        // so never more than V + 2 (the paper's observation); and the silhouette must be one
        // simple cycle: one edge starting at each boundary vertex, all reached by one walk
        let mut start: HashMap<u32, usize> = HashMap::with_capacity(horizon.len());
        let mut consistent = horizon.len() <= visible.len() + 2
            && horizon.iter().enumerate().all(|(j, &(g, k))| start.insert(b.faces[g as usize].v[k], j).is_none());
        if consistent {
            let mut j = 0;
            for step in 1..=horizon.len() {
                let (g, k) = horizon[j];
                let end = b.faces[g as usize].v[(k + 1) % 3];
                match start.get(&end) {
                    Some(&nj) => j = nj,
                    None => {
                        consistent = false;
                        break;
                    }
                }
                if j == 0 && step != horizon.len() {
                    consistent = false;
                    break;
                }
            }
            consistent &= j == 0;
        }
        if !consistent {
            return Err(HullError::Inconsistent { point: eye as usize, visible: visible.len(), silhouette: horizon.len() });
        }
        // [hull.algorithm] cone: one new face per silhouette edge (u, v): (u, v, eye)
        let first_new = b.faces.len() as u32;
        for &(g, k) in &horizon {
            let gv = b.faces[g as usize].v;
            let (u, v) = (gv[k], gv[(k + 1) % 3]);
            let outer = b.faces[g as usize].nb[k];
            let nf = b.add_face([u, v, eye]);
            b.faces[nf as usize].nb[0] = outer;
            let of = &mut b.faces[outer as usize];
            let slot = (0..3).find(|&s| of.v[s] == v && of.v[(s + 1) % 3] == u).expect("twin edge");
            of.nb[slot] = nf;
        }
        for j in 0..horizon.len() {
            let nf = first_new + j as u32;
            let [_, v, _] = b.faces[nf as usize].v;
            // edge (v, eye) borders the new face starting at v; edge (eye, u) the one ending at u
            let next = first_new + start[&v] as u32;
            b.faces[nf as usize].nb[1] = next;
            b.faces[next as usize].nb[2] = nf;
        }
        // [hull.algorithm] reassignment: the visible faces' outside points go to the first new face that sees
        // them; the others are inside and are dropped
        let mut pending: Vec<u32> = Vec::new();
        for &g in &visible {
            let fg = &mut b.faces[g as usize];
            fg.alive = false;
            pending.extend(std::mem::take(&mut fg.outside));
        }
        let new_count = horizon.len() as u32;
        for q in pending {
            if q == eye {
                continue;
            }
            if let Some(nf) = (first_new..first_new + new_count).find(|&nf| b.orient(nf as usize, q) == Orientation::Above) {
                b.faces[nf as usize].outside.push(q);
            }
        }
        for nf in (first_new..first_new + new_count).rev() {
            if !b.faces[nf as usize].outside.is_empty() {
                stack.push(nf);
            }
        }
    }
    Ok(Hull { faces: b.faces.iter().filter(|f| f.alive).map(|f| f.v).collect() })
}

fn link_all(faces: &mut [Face], ids: &[u32]) {
    let mut edge: HashMap<(u32, u32), (u32, usize)> = HashMap::new();
    for &f in ids {
        let v = faces[f as usize].v;
        for k in 0..3 {
            edge.insert((v[k], v[(k + 1) % 3]), (f, k));
        }
    }
    for &f in ids {
        let v = faces[f as usize].v;
        for k in 0..3 {
            let (g, _) = edge[&(v[(k + 1) % 3], v[k])];
            faces[f as usize].nb[k] = g;
        }
    }
}

impl super::predicates::Exact {
    /// Whether `d` is exactly off the plane of `a, b, c`.
    pub fn orient_is_not_on(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> bool {
        <Self as Kernel>::orient(a, b, c, d) != Orientation::On
    }
}
