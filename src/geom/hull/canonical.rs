//! `[hull.canonical]` the canonical triangulation of a hull: faces grouped into facets by exact
//! coplanarity across shared edges; a vertex is kept when it is a corner (not collinear with its
//! two boundary neighbours) of some facet; each facet becomes a fan from its lexicographically
//! smallest corner; each vertex is named by the smallest input index with its coordinates. A
//! facet whose boundary is not one simple cycle (only in a broken float hull) keeps its
//! triangles and all its vertices. Coplanarity and collinearity are the kernel's decisions
//! (exact, or the float kernel's plain determinants: `[hull.kernel.float.everywhere]`).

use crate::geom::predicates::Kernel;
use crate::num::hash::FxMap;
use crate::num::vec::{Vec3, coord_key, lex_cmp};

/// `corner[v]`: vertex `v` is not on the hull.
const ABSENT: u8 = 0;
/// `corner[v]`: a vertex of the hull, a corner of none of its facets.
const NOT_CORNER: u8 = 1;
/// `corner[v]`: a corner of some facet (kept).
const CORNER: u8 = 2;

/// One facet: its faces (ascending) and its boundary cycle, None when that is not one simple
/// cycle of at least 3 vertices. A facet of one face when every face spans a triangle
/// ([`Kernel::FACES_SPAN_TRIANGLES`]) is [`Facet::One`]: its boundary is the face's own cycle
/// and its three vertices are corners, so it needs no maps, tests or lists of its own (on a
/// sphere every facet is one face, and those lists were most of canonicalisation's time).
enum Facet<'o> {
    One([u32; 3]),
    Many { faces: &'o [usize], boundary: Option<Vec<u32>> },
}

/// `[hull.canonical]` the canonical faces of the hull `faces` (with neighbour links `nb`) over
/// the points `p`, in ascending order of their index triples. `cand` (ascending) are the points
/// the build was given: every point with a vertex's coordinates is among them (the prefilter
/// decides from coordinates alone, and it kept the vertex), so names are looked up there.
pub(super) fn canonicalize<K: Kernel>(p: &[Vec3], cand: &[u32], faces: &[[u32; 3]], nb: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let facet_of = facet_roots::<K>(p, faces, nb);
    // the faces of each facet, ascending, facets in the order of their roots (the smallest face)
    let mut order: Vec<usize> = (0..faces.len()).collect();
    order.sort_by_key(|&f| (facet_of[f], f));
    // whether each vertex is a corner of some facet (every vertex of a facet without a simple
    // boundary counts as one)
    let mut corner = vec![ABSENT; p.len()];
    let facets: Vec<Facet> = order
        .chunk_by(|&f, &g| facet_of[f] == facet_of[g])
        .map(|fs| {
            if K::FACES_SPAN_TRIANGLES && fs.len() == 1 {
                return one_face_facet(faces[fs[0]], &mut corner);
            }
            let boundary = boundary_cycle(faces, nb, &facet_of, fs);
            mark_corners::<K>(p, faces, fs, boundary.as_deref(), &mut corner);
            Facet::Many { faces: fs, boundary }
        })
        .collect();
    let (name, renames) = smallest_names(p, cand, &corner);
    let rename = |v: u32| if renames { name.get(&coord_key(&p[v as usize])).copied().unwrap_or(v) } else { v };
    let mut out = Vec::with_capacity(faces.len());
    for facet in &facets {
        triangulate(p, faces, facet, &corner, &rename, &mut out);
    }
    // listed in ascending order of their index triples, so that the listing too depends only on
    // the points, never on the order in which the build made the faces
    out.sort_unstable();
    out
}

/// The facet of each face, named by its smallest face: union-find over the edges whose two
/// faces are coplanar as the kernel decides ([`Kernel::coplanar_neighbours`]: exactly, or both
/// float orientations 0).
fn facet_roots<K: Kernel>(p: &[Vec3], faces: &[[u32; 3]], nb: &[[u32; 3]]) -> Vec<usize> {
    let nf = faces.len();
    let mut parent: Vec<usize> = (0..nf).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let pt = |v: u32| &p[v as usize];
    for f in 0..nf {
        for &g in &nb[f] {
            let g = g as usize;
            if g <= f {
                continue;
            }
            // the vertex of each face not on the shared edge
            let (t, u) = (faces[f], faces[g]);
            // (a float hull's neighbours always have them: every eye is a new point)
            let (Some(t_far), Some(u_far)) = (off_edge(&t, &u), off_edge(&u, &t)) else { continue };
            if K::coplanar_neighbours(t.map(pt), pt(t_far), u.map(pt), pt(u_far)) {
                let (a, b) = (find(&mut parent, f), find(&mut parent, g));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    (0..nf).map(|f| find(&mut parent, f)).collect()
}

/// The vertex of face `t` that its neighbour `u` lacks: the one off their shared edge.
fn off_edge(t: &[u32; 3], u: &[u32; 3]) -> Option<u32> {
    t.iter().copied().find(|v| !u.contains(v))
}

/// The boundary of the facet made of faces `fs`, as a vertex cycle starting at its smallest
/// vertex index; None when it is not one simple cycle of at least 3 vertices.
fn boundary_cycle(faces: &[[u32; 3]], nb: &[[u32; 3]], facet_of: &[usize], fs: &[usize]) -> Option<Vec<u32>> {
    let root = facet_of[fs[0]];
    let mut next: FxMap<u32, u32> = FxMap::default();
    let mut simple = true;
    for &f in fs {
        for k in 0..3 {
            if facet_of[nb[f][k] as usize] != root {
                simple &= next.insert(faces[f][k], faces[f][(k + 1) % 3]).is_none();
            }
        }
    }
    let mut cycle = Vec::new();
    if simple && !next.is_empty() {
        let s = *next.keys().min().expect("non-empty");
        let mut v = s;
        loop {
            cycle.push(v);
            // (a float facet's boundary may stop at a vertex: not one cycle)
            let Some(&w) = next.get(&v) else { break };
            v = w;
            // a walk that has visited as many vertices as there are edges is done: back at
            // `s` it is the whole boundary, else it is not one cycle through `s`
            if v == s || cycle.len() == next.len() {
                break;
            }
        }
        simple = v == s && cycle.len() == next.len();
    }
    (simple && cycle.len() >= 3).then_some(cycle)
}

/// A facet of one face `t` when every face spans a triangle (the exact kernel's, see
/// [`Kernel::FACES_SPAN_TRIANGLES`]): what [`boundary_cycle`] and [`mark_corners`] would give
/// it, without their maps and collinearity tests: its three vertices are corners.
fn one_face_facet<'o>(t: [u32; 3], corner: &mut [u8]) -> Facet<'o> {
    for v in t {
        corner[v as usize] = CORNER;
    }
    Facet::One(t)
}

/// Record in `corner` which vertices of a facet are corners: on a simple `boundary`, those not
/// collinear with their two neighbours on it; without one, every vertex of its faces `fs`.
fn mark_corners<K: Kernel>(p: &[Vec3], faces: &[[u32; 3]], fs: &[usize], boundary: Option<&[u32]>, corner: &mut [u8]) {
    let Some(cycle) = boundary else {
        for &f in fs {
            for v in faces[f] {
                corner[v as usize] = CORNER;
            }
        }
        return;
    };
    let pt = |v: u32| &p[v as usize];
    let m = cycle.len();
    for i in 0..m {
        let (a, v, c) = (cycle[(i + m - 1) % m], cycle[i], cycle[(i + 1) % m]);
        let here = if K::collinear(pt(a), pt(v), pt(c)) { NOT_CORNER } else { CORNER };
        let e = &mut corner[v as usize];
        *e = (*e).max(here);
    }
}

/// The name of each kept vertex (by coordinates): the smallest index among the candidates `cand`
/// (ascending) with the same coordinates; and whether any kept vertex is named other than by
/// its own index (without duplicates none is, and the names need not be looked up).
fn smallest_names(p: &[Vec3], cand: &[u32], corner: &[u8]) -> (FxMap<[u64; 3], u32>, bool) {
    let mut name: FxMap<[u64; 3], u32> = FxMap::default();
    let mut renames = false;
    for &v in cand {
        if corner[v as usize] == CORNER {
            let n = name.entry(coord_key(&p[v as usize])).or_insert(v);
            renames |= *n != v;
        }
    }
    for &i in cand {
        if let Some(n) = name.get_mut(&coord_key(&p[i as usize]))
            && i < *n
        {
            *n = i;
            renames = true;
        }
    }
    (name, renames)
}

/// Append the canonical triangles of `facet` to `out`: a fan over its kept corners from the
/// lexicographically smallest, in boundary order; its own faces when it has no simple boundary
/// or fewer than 3 corners. Vertices renamed by `rename`.
fn triangulate(p: &[Vec3], faces: &[[u32; 3]], facet: &Facet, corner: &[u8], rename: &impl Fn(u32) -> u32, out: &mut Vec<[u32; 3]>) {
    let pt = |v: u32| &p[v as usize];
    let smallest = |kept: &[u32]| (0..kept.len()).min_by(|&a, &b| lex_cmp(pt(kept[a]), pt(kept[b])).expect("finite")).expect("corners");
    let (fs, cycle) = match facet {
        // the fan of three corners is the one triangle from its lexicographically smallest
        Facet::One(t) => {
            let s = smallest(t);
            return out.push([t[s], t[(s + 1) % 3], t[(s + 2) % 3]].map(rename));
        }
        Facet::Many { faces: fs, boundary } => (fs, boundary),
    };
    let own = || fs.iter().map(|&f| faces[f].map(rename));
    let Some(cycle) = cycle else { return out.extend(own()) };
    let kept: Vec<u32> = cycle.iter().copied().filter(|&v| corner[v as usize] == CORNER).collect();
    if kept.len() < 3 {
        return out.extend(own());
    }
    let s = smallest(&kept);
    let m = kept.len();
    for i in 1..m - 1 {
        out.push([kept[s], kept[(s + i) % m], kept[(s + i + 1) % m]].map(rename));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[hull.canonical]` a facet's boundary: two faces sharing an edge have the four-vertex cycle
    /// from the smallest vertex; two faces of one facet that touch only at a vertex (only in a
    /// broken float hull) have a boundary through that vertex twice, not one simple cycle, even
    /// when the edges kept last close a cycle through every vertex; nor do two apart, or a
    /// boundary whose walk from its start runs into a loop without it.
    #[test]
    fn a_boundary_through_a_vertex_twice_is_not_simple() {
        // face 2 stands for the rest of the hull (another facet)
        let faces = [[0, 1, 2], [0, 2, 3], [7, 8, 9]];
        let nb = [[2, 2, 1], [0, 2, 2], [0, 0, 0]];
        assert_eq!(boundary_cycle(&faces, &nb, &[0, 0, 2], &[0, 1]), Some(vec![0, 1, 2, 3]));
        let pinched = [[0, 1, 2], [2, 3, 4], [7, 8, 9]];
        let nb = [[2, 2, 2], [2, 2, 2], [0, 0, 0]];
        assert_eq!(boundary_cycle(&pinched, &nb, &[0, 0, 2], &[0, 1]), None);
        // boundary edges 1-0, then 0-1, 1-2, 2-0, then 0-3, 3-1 (the others inside the facet):
        // vertices 0 and 1 each start two, and the last of each happen to close a cycle through
        // every vertex (0, 3, 1, 2), which is still not the boundary
        let faces = [[1, 0, 5], [0, 1, 2], [0, 3, 1], [7, 8, 9]];
        let nb = [[3, 1, 1], [3, 3, 3], [3, 3, 0], [0, 0, 0]];
        assert_eq!(boundary_cycle(&faces, &nb, &[0, 0, 0, 3], &[0, 1, 2]), None);
        // two triangles apart: the walk from 0 is back at 0 after three of the six edges,
        // and going round again would meet all six counts, but it is not one cycle
        let apart = [[0, 1, 2], [3, 4, 5], [7, 8, 9]];
        let nb = [[2, 2, 2], [2, 2, 2], [0, 0, 0]];
        assert_eq!(boundary_cycle(&apart, &nb, &[0, 0, 2], &[0, 1]), None);
        // a walk that runs into a loop away from its start: boundary edges 0-1 and 1-2 of face
        // 0 (its 2-0 inside), 2-3 and 3-1 of face 1 (its 1-2 inside), so 1, 2, 3 go round
        // without 0; the walk stops after as many vertices as edges (without the guard it
        // would not stop), and it is not one cycle
        let rho = [[0, 1, 2], [2, 3, 1], [7, 8, 9]];
        let nb = [[2, 2, 1], [2, 2, 0], [0, 0, 0]];
        assert_eq!(boundary_cycle(&rho, &nb, &[0, 0, 2], &[0, 1]), None);
    }

    /// `[hull.canonical]` names: each kept vertex by the smallest candidate index with its
    /// coordinates; a rename is reported when a kept vertex has a duplicate among the candidates
    /// before it, or shares its coordinates with another kept vertex, and not otherwise.
    #[test]
    fn names_are_the_smallest_index_with_the_coordinates() {
        let p = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0)];
        let corner = [CORNER, CORNER, NOT_CORNER, ABSENT];
        let (name, renames) = smallest_names(&p, &[0, 1, 2, 3], &corner);
        assert!(!renames);
        assert_eq!((name[&coord_key(&p[0])], name[&coord_key(&p[1])]), (0, 1));
        // vertex 2 kept, its duplicate 0 a candidate before it
        let (name, renames) = smallest_names(&p, &[0, 1, 2, 3], &[ABSENT, CORNER, CORNER, ABSENT]);
        assert!(renames);
        assert_eq!(name[&coord_key(&p[2])], 0);
        // two kept vertices with one point's coordinates (a broken float hull)
        let (name, renames) = smallest_names(&p, &[1, 3], &[ABSENT, CORNER, ABSENT, CORNER]);
        assert!(renames);
        assert_eq!(name[&coord_key(&p[3])], 1);
    }

    /// `[hull.kernel.float.everywhere]` `[hull.canonical]` two float faces across an edge are one
    /// facet only when both float orientations are 0. A nearly flat quad (a, b, c and
    /// d = b + c - a, rounded) under an apex: its two base faces' orientations disagree, 0 from
    /// one face and not from the other, so the base stays two facets whichever face the build
    /// listed first, and every facet is one face rotated to its lexicographically smallest corner.
    #[test]
    fn float_faces_are_one_facet_only_when_both_orientations_are_0() {
        use crate::geom::hull::{HullOptions, convex_hull_with};
        use crate::geom::predicates::{Float, Orientation};
        let p = [
            Vec3::new(1.4000000000000001, 5.3, 0.18884253801232276),
            Vec3::new(8.9, 5.3999999999999995, 0.15149273071814381),
            Vec3::new(2.3600000000000003, 14.8, 0.07471450121230581),
            Vec3::new(9.860000000000001, 14.899999999999999, 0.03736469391812686),
            Vec3::new(5.630000000000001, 10.1, -5.0),
        ];
        let raw = convex_hull_with::<Float>(&p, &HullOptions { canonical: false, ..Default::default() }).unwrap().faces;
        assert_eq!(raw.len(), 6);
        let pt = |v: u32| &p[v as usize];
        let far = |t: &[u32; 3], u: &[u32; 3]| off_edge(t, u).unwrap();
        let base: Vec<[u32; 3]> = raw.iter().copied().filter(|t| !t.contains(&4)).collect();
        let orient = |t: &[u32; 3], q: u32| Float::orient(pt(t[0]), pt(t[1]), pt(t[2]), pt(q)) == Orientation::On;
        let (on_t, on_u) = (orient(&base[0], far(&base[1], &base[0])), orient(&base[1], far(&base[0], &base[1])));
        assert!(on_t != on_u, "the input must make the two orders disagree");
        // the faces the neighbour links name: across edge (t[k], t[k + 1]), the other face with both
        let links = |faces: &[[u32; 3]]| -> Vec<[u32; 3]> {
            let other = |f: usize, a: u32, b: u32| {
                (0..faces.len()).find(|&g| g != f && faces[g].contains(&a) && faces[g].contains(&b)).unwrap() as u32
            };
            (0..faces.len()).map(|f| [0, 1, 2].map(|k| other(f, faces[f][k], faces[f][(k + 1) % 3]))).collect()
        };
        let smallest_first = |t: &[u32; 3]| {
            let s = (0..3).min_by(|&i, &j| lex_cmp(pt(t[i]), pt(t[j])).unwrap()).unwrap();
            [t[s], t[(s + 1) % 3], t[(s + 2) % 3]]
        };
        let mut expected: Vec<[u32; 3]> = raw.iter().map(smallest_first).collect();
        expected.sort_unstable();
        let reversed: Vec<[u32; 3]> = raw.iter().rev().copied().collect();
        for faces in [raw.clone(), reversed] {
            assert_eq!(canonicalize::<Float>(&p, &[0, 1, 2, 3, 4], &faces, &links(&faces)), expected, "faces in the order {faces:?}");
        }
    }
}
