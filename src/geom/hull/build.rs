//! `[hull.algorithm]` the build itself, paper section 4 step by step: steps 1 to 3 choose the
//! initial tetrahedron, step 4 inserts the outside points one eye at a time (the visible walk,
//! the silhouette, the cone of new faces, the reassignment of outside points). Each function
//! is named by the step it implements; the paper's p1 to p4 are `p0` to `p3` here.

use std::marker::PhantomData;

use super::types::{HullError, MAX_COORD, MIN_COORD, Repair, Repairs};
use crate::geom::predicates::{Kernel, Orientation, Plane, orient3d_float};
use crate::num::hash::FxMap;
use crate::num::vec::{Vec3, cross, dot, lex_cmp};

/// The largest outside set (its capacity, in points) kept for a later face when its face dies:
/// most sets are a few points, and a large one handed to a face that gets a few would hold its
/// memory to the end (peak memory grew by a tenth on the 1e6-point ball with every set kept).
const SPARE_MAX: usize = 32;

/// One triangle of the hull under construction, counter-clockwise seen from outside.
#[derive(Debug, Clone)]
pub(super) struct Face {
    /// Corners, as indices into the points.
    pub(super) v: [u32; 3],
    /// `nb[i]`: the face across edge `(v[i], v[(i + 1) % 3])`.
    pub(super) nb: [u32; 3],
    /// The float normal and filter bound of the face, for the kernel and for ranking.
    plane: Plane,
    /// `n . a` in floats (a the first corner), for ranking by [`Kernel::RANK_BY_OFFSET`].
    off: f64,
    /// False once the face has been seen from an eye and replaced by the cone.
    pub(super) alive: bool,
    /// The points this face is the first to see (Qhull's conflict list), waiting to be eyes.
    outside: Vec<u32>,
    /// The insertion (its epoch) in which this face was found visible.
    pub(super) mark: u32,
}

/// The faces built so far over the points `p`, with the kernel `K` deciding every visibility.
pub(super) struct Builder<'a, K: Kernel> {
    p: &'a [Vec3],
    /// Every face ever made, alive or not; indices into it are the faces' names.
    pub(super) faces: Vec<Face>,
    /// The paper's repairs that fired.
    pub(super) repairs: Repairs,
    /// Points inserted as eyes.
    pub(super) inserted: usize,
    /// A point strictly inside the initial tetrahedron (so inside every later hull), from which
    /// step 4 locates outside points by cones ([`Kernel::LOCATE_BY_CONES`]); None without.
    center: Option<Vec3>,
    /// Dead faces whose slots new faces take ([`Kernel::REUSE_FACES`]).
    free: Vec<u32>,
    /// Emptied outside sets of dead faces, whose memory the next faces given points take (an
    /// allocation saved per face; what a set holds, and so every decision, is the same).
    spare: Vec<Vec<u32>>,
    _k: PhantomData<K>,
}

/// The working lists of one step-4 insertion, kept across insertions to reuse their memory.
#[derive(Default)]
struct Round {
    /// The current insertion's number; a face with `mark == epoch` is visible from its eye.
    epoch: u32,
    /// The faces that see the eye, in the order the walk found them.
    visible: Vec<u32>,
    /// The silhouette: `(visible face, edge slot)` of each edge whose neighbour is not visible.
    horizon: Vec<(u32, usize)>,
    /// The walk's stack.
    walk: Vec<u32>,
    /// For each silhouette vertex, the index in `horizon` of the edge leaving it.
    start: FxMap<u32, usize>,
    /// The visible faces' outside points, to be given to the new faces.
    pending: Vec<u32>,
    /// The new faces, one per silhouette edge, in the order of `horizon`.
    new: Vec<u32>,
    /// Cone location: the silhouette's edges in cycle order (indices into `horizon`), the start
    /// vertex `u_k` of each, the planes `(c, eye, u_k)` and `(c, u_k, u_k+1)` through the centre
    /// `c` (the eye is above every second plane, and `u_k+1` above every first: `Builder::cones`).
    cycle: Vec<usize>,
    /// `cycle_of[j]`: the cycle position of silhouette edge `j` (the inverse of `cycle`).
    cycle_of: Vec<usize>,
    cycle_u: Vec<u32>,
    side: Vec<Plane>,
    base: Vec<Plane>,
    /// The new faces' ranking data in `new`'s order, side by side (every outside point of the
    /// visible faces is ranked against every new face).
    rank: Vec<Rank>,
}

/// What [`Builder::height`] reads of a face: its float normal, `n . a` and its first corner `a`.
#[derive(Clone, Copy)]
struct Rank {
    n: Vec3,
    off: f64,
    a: Vec3,
}

impl Rank {
    /// [`Builder::height`] of `q` above the face.
    fn height<K: Kernel>(&self, q: &Vec3) -> f64 {
        if K::RANK_BY_OFFSET { dot(&self.n, q) - self.off } else { dot(&self.n, &(q - self.a)) }
    }
}

/// Build the hull of the candidates `cand` (indices into `p`): steps 1 to 3, then step 4 for
/// the face last given a non-empty outside set (with [`Kernel::FIRST_IN_FIRST_OUT`], the first
/// given one not yet taken), until no face has one.
pub(super) fn build<'a, K: Kernel>(p: &'a [Vec3], cand: &[u32], repair: Repair) -> Result<Builder<'a, K>, HullError> {
    let corners = steps_1_to_3_initial_points::<K>(p, cand)?;
    let mut b = Builder::<K>::new(p);
    let mut stack = b.steps_1_to_3_initial_tetrahedron(corners, cand);
    if K::LOCATE_BY_CONES {
        b.center = b.inner_center(corners);
    }
    let mut round = Round::default();
    if K::FIRST_IN_FIRST_OUT {
        let (mut queue, mut given) = (std::collections::VecDeque::from(stack), Vec::new());
        while let Some(f) = queue.pop_front() {
            b.step_4_insert(f, repair, &mut round, &mut given)?;
            queue.extend(given.drain(..));
        }
    } else {
        while let Some(f) = stack.pop() {
            b.step_4_insert(f, repair, &mut round, &mut stack)?;
        }
    }
    Ok(b)
}

/// `[hull.algorithm]` steps 1 to 3 made deterministic (E18): the four corners of the initial
/// tetrahedron, or why the candidates span no volume (`[hull.degenerate]`), as kernel `K`
/// decides.
fn steps_1_to_3_initial_points<K: Kernel>(p: &[Vec3], cand: &[u32]) -> Result<[usize; 4], HullError> {
    let (i0, i1) = step_1_two_points(p, cand)?;
    let i2 = step_2_third_point::<K>(p, cand, i0, i1)?;
    let i3 = step_3_fourth_point::<K>(p, cand, [i0, i1, i2])?;
    Ok([i0, i1, i2, i3])
}

/// Step 1 ("two random, unique points"): p0 the lexicographically smallest candidate, p1 the
/// first candidate farthest from it (float squared distance, to rank only).
fn step_1_two_points(p: &[Vec3], cand: &[u32]) -> Result<(usize, usize), HullError> {
    let i0 = *cand.iter().min_by(|&&a, &&b| lex_cmp(&p[a as usize], &p[b as usize]).expect("finite")).expect("non-empty") as usize;
    let d2 = |a: &Vec3, b: &Vec3| dot(&(a - b), &(a - b));
    let mut i1 = i0;
    let mut best = -1.0;
    for &i in cand {
        let q = &p[i as usize];
        let d = d2(q, &p[i0]);
        if q != &p[i0] && d > best {
            best = d;
            i1 = i as usize;
        }
    }
    if i1 == i0 {
        return Err(HullError::Coincident);
    }
    Ok((i0, i1))
}

/// Step 2 ("a third point, not colinear with p1 and p2"): the first candidate, by decreasing
/// float distance from the line p0 p1, that is not collinear with p0 and p1 (`K::collinear`).
fn step_2_third_point<K: Kernel>(p: &[Vec3], cand: &[u32], i0: usize, i1: usize) -> Result<usize, HullError> {
    let line = p[i1] - p[i0];
    let key = |i: u32| {
        let c = cross(&line, &(p[i as usize] - p[i0]));
        -dot(&c, &c)
    };
    first_by(cand, key, |i| !K::collinear(&p[i0], &p[i1], &p[i as usize])).map(|i| i as usize).ok_or(HullError::Collinear)
}

/// Step 3 ("a fourth point, not coplanar with p1, p2, and p3"): the first candidate, by
/// decreasing float |orient|, that is not coplanar with p0, p1 and p2 (`K::orient`).
fn step_3_fourth_point<K: Kernel>(p: &[Vec3], cand: &[u32], [i0, i1, i2]: [usize; 3]) -> Result<usize, HullError> {
    let key = |i: u32| -orient3d_float(&p[i0], &p[i1], &p[i2], &p[i as usize]).abs();
    first_by(cand, key, |i| K::orient(&p[i0], &p[i1], &p[i2], &p[i as usize]) != Orientation::On)
        .map(|i| i as usize)
        .ok_or(HullError::Coplanar)
}

/// The first candidate, in increasing `key` (ties by index), that passes `ok`. One linear scan
/// finds the smallest key; only if that candidate fails `ok` are the candidates sorted.
fn first_by(cand: &[u32], key: impl Fn(u32) -> f64, ok: impl Fn(u32) -> bool) -> Option<u32> {
    let mut best: Option<(f64, u32)> = None;
    for &i in cand {
        let k = key(i);
        if best.is_none_or(|(bk, bi)| k.total_cmp(&bk).then(i.cmp(&bi)).is_lt()) {
            best = Some((k, i));
        }
    }
    let (_, b) = best?;
    if ok(b) {
        return Some(b);
    }
    let mut order: Vec<(f64, u32)> = cand.iter().map(|&i| (key(i), i)).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    order.into_iter().map(|(_, i)| i).find(|&i| ok(i))
}

/// Twin links among the faces `ids`, which must form a closed surface.
fn link_all(faces: &mut [Face], ids: &[u32]) {
    let mut edge: FxMap<(u32, u32), (u32, usize)> = FxMap::default();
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

impl<'a, K: Kernel> Builder<'a, K> {
    /// A builder over `p` with no faces yet.
    fn new(p: &'a [Vec3]) -> Self {
        Builder {
            p,
            faces: Vec::new(),
            repairs: Repairs::default(),
            inserted: 0,
            center: None,
            free: Vec::new(),
            spare: Vec::new(),
            _k: PhantomData,
        }
    }
}

impl<K: Kernel> Builder<'_, K> {
    /// The kernel's decision: where point `q` lies against face `f`.
    fn orient(&self, f: usize, q: u32) -> Orientation {
        self.orient_at(f, &self.p[q as usize])
    }

    /// The kernel's decision: where the point `x` (not necessarily an input point) lies against
    /// face `f`.
    fn orient_at(&self, f: usize, x: &Vec3) -> Orientation {
        let face = &self.faces[f];
        let v = face.v;
        K::orient_plane(&face.plane, &self.p[v[0] as usize], &self.p[v[1] as usize], &self.p[v[2] as usize], x)
    }

    /// The centre for cone location: a float weighted mean of the tetrahedron's corners, if it is
    /// strictly inside the tetrahedron (as the kernel decides) and its coordinates are within
    /// `[hull.input.range]` (so the kernel stays exact with it); None otherwise (a tetrahedron
    /// too thin for its centroid in floats to land inside).
    fn inner_center(&self, corners: [usize; 4]) -> Option<Vec3> {
        let p = self.p;
        let [a, b, c, d] = corners.map(|i| p[i]);
        // unequal weights, so that the centre shares no symmetry plane with the points (a centre
        // in the plane of a ring of points makes every cone test against that ring degenerate)
        let x = Vec3::from_fn(|k, _| (0.1 * a[k] + 0.2 * b[k]) + (0.3 * c[k] + 0.4 * d[k]));
        let in_range = |v: f64| v == 0.0 || (MIN_COORD..=MAX_COORD).contains(&v.abs());
        (x.iter().all(|&v| in_range(v)) && (0..4).all(|f| self.orient_at(f, &x) == Orientation::Below)).then_some(x)
    }

    /// [`Kernel::orient_filtered`] of point `q` against face `f`.
    fn orient_filtered(&self, f: usize, q: u32) -> Option<Orientation> {
        let face = &self.faces[f];
        K::orient_filtered(&face.plane, &self.p[face.v[0] as usize], &self.p[q as usize])
    }

    /// Float height of q above face f (to rank points and faces only, never to decide).
    fn height(&self, f: usize, q: u32) -> f64 {
        self.rank(f).height::<K>(&self.p[q as usize])
    }

    /// The ranking data of face `f`.
    fn rank(&self, f: usize) -> Rank {
        let face = &self.faces[f];
        Rank { n: face.plane.n, off: face.off, a: self.p[face.v[0] as usize] }
    }

    fn add_face(&mut self, v: [u32; 3]) -> u32 {
        let plane = Plane::new(&self.p[v[0] as usize], &self.p[v[1] as usize], &self.p[v[2] as usize]);
        let off = dot(&plane.n, &self.p[v[0] as usize]);
        let face = Face { v, nb: [u32::MAX; 3], plane, off, alive: true, outside: Vec::new(), mark: 0 };
        if let Some(f) = self.free.pop() {
            self.faces[f as usize] = face;
            return f;
        }
        self.faces.push(face);
        (self.faces.len() - 1) as u32
    }

    /// `[hull.algorithm]` steps 1 to 3, the tetrahedron: its four faces, oriented by the kernel
    /// so that p3 is below the base, and every other candidate in the outside set of the first face that sees it. Returns the
    /// faces with a non-empty outside set, the stack step 4 starts from.
    fn steps_1_to_3_initial_tetrahedron(&mut self, [i0, i1, i2, i3]: [usize; 4], cand: &[u32]) -> Vec<u32> {
        let p = self.p;
        let (a, b, c, d) = match K::orient(&p[i0], &p[i1], &p[i2], &p[i3]) {
            Orientation::Below => (i0 as u32, i1 as u32, i2 as u32, i3 as u32),
            _ => (i0 as u32, i2 as u32, i1 as u32, i3 as u32),
        };
        for v in [[a, b, c], [b, a, d], [c, b, d], [a, c, d]] {
            self.add_face(v);
        }
        link_all(&mut self.faces, &[0, 1, 2, 3]);
        for &q in cand {
            if [a, b, c, d].contains(&q) {
                continue;
            }
            if let Some(f) = (0..4).find(|&f| self.orient(f, q) == Orientation::Above) {
                self.faces[f].outside.push(q);
            }
        }
        (0..4u32).filter(|&f| !self.faces[f as usize].outside.is_empty()).collect()
    }

    /// `[hull.algorithm]` step 4 ("for every point pn outside") for face `f`, if it is still
    /// alive and has outside points: its farthest outside point is the eye; the faces it sees,
    /// their silhouette, the cone of new faces over it, and the visible faces' outside points
    /// handed on. New faces with outside points go on `stack`.
    fn step_4_insert(&mut self, f: u32, repair: Repair, r: &mut Round, stack: &mut Vec<u32>) -> Result<(), HullError> {
        let fi = f as usize;
        if !self.faces[fi].alive || self.faces[fi].outside.is_empty() {
            return Ok(());
        }
        let eye = self.step_4_eye(fi);
        self.inserted += 1;
        self.step_4_visible_walk(f, eye, r);
        self.step_4_silhouette(eye, repair, r)?;
        self.step_4_cone(eye, r);
        self.step_4_reassign(eye, r, stack);
        Ok(())
    }

    /// Step 4's point pn, the eye: the farthest outside point of face `f` (first on ties).
    fn step_4_eye(&self, f: usize) -> u32 {
        let mut eye = self.faces[f].outside[0];
        let mut best = f64::NEG_INFINITY;
        for &q in &self.faces[f].outside {
            let h = self.height(f, q);
            if h > best {
                best = h;
                eye = q;
            }
        }
        eye
    }

    /// `[hull.algorithm]` step 4's "each triangle with its normal facing pn" (E19): the faces that see the eye
    /// strictly, found by a walk across neighbours from `f`, marked with a new epoch.
    fn step_4_visible_walk(&mut self, f: u32, eye: u32, r: &mut Round) {
        r.epoch += 1;
        r.visible.clear();
        r.walk.clear();
        r.walk.push(f);
        self.faces[f as usize].mark = r.epoch;
        while let Some(g) = r.walk.pop() {
            r.visible.push(g);
            for k in 0..3 {
                let h = self.faces[g as usize].nb[k];
                if self.faces[h as usize].mark == r.epoch {
                    continue;
                }
                if self.orient(h as usize, eye) == Orientation::Above {
                    self.faces[h as usize].mark = r.epoch;
                    r.walk.push(h);
                }
            }
        }
    }

    /// `[hull.algorithm]` step 4's silhouette edges (E20): the visible faces' edges whose neighbour is not
    /// visible, which must form one simple cycle of at most V + 2 edges. Otherwise the check
    /// fails: with [`Repair::Paper`] the paper's repairs run and the check is made once more
    /// (`[hull.repair]`); a failure that stays is an `Inconsistent` error.
    fn step_4_silhouette(&mut self, eye: u32, repair: Repair, r: &mut Round) -> Result<(), HullError> {
        self.silhouette(&r.visible, r.epoch, &mut r.horizon);
        if self.one_cycle(&r.horizon, r.visible.len(), &mut r.start) {
            return Ok(());
        }
        self.repairs.checks_failed += 1;
        let repaired = repair == Repair::Paper && self.repair(&mut r.visible, &r.horizon, r.epoch) && {
            self.silhouette(&r.visible, r.epoch, &mut r.horizon);
            self.one_cycle(&r.horizon, r.visible.len(), &mut r.start)
        };
        if repaired {
            Ok(())
        } else {
            Err(HullError::Inconsistent { point: eye as usize, visible: r.visible.len(), silhouette: r.horizon.len() })
        }
    }

    /// Silhouette edges `(face, edge slot)` of the faces marked `epoch`.
    fn silhouette(&self, visible: &[u32], epoch: u32, out: &mut Vec<(u32, usize)>) {
        out.clear();
        for &g in visible {
            for k in 0..3 {
                let h = self.faces[g as usize].nb[k];
                if self.faces[h as usize].mark != epoch {
                    out.push((g, k));
                }
            }
        }
    }

    /// Whether the silhouette is one simple cycle of at most `visible + 2` edges; on success
    /// `start` maps each silhouette vertex to the index of the edge leaving it.
    fn one_cycle(&self, horizon: &[(u32, usize)], visible: usize, start: &mut FxMap<u32, usize>) -> bool {
        start.clear();
        // a disc of V visible triangles with I interior vertices has V + 2 - 2I boundary edges,
        // so never more than V + 2 (the paper's observation)
        if horizon.len() > visible + 2 || horizon.len() < 3 {
            return false;
        }
        for (j, &(g, k)) in horizon.iter().enumerate() {
            if start.insert(self.faces[g as usize].v[k], j).is_some() {
                return false;
            }
        }
        let mut j = 0;
        for step in 1..=horizon.len() {
            let (g, k) = horizon[j];
            match start.get(&self.faces[g as usize].v[(k + 1) % 3]) {
                Some(&nj) => j = nj,
                None => return false,
            }
            if j == 0 && step != horizon.len() {
                return false;
            }
        }
        j == 0
    }

    /// Step 4's "for each silhouette edge: create a triangle between its two vertices, and pn":
    /// one new face `(u, v, eye)` per silhouette edge `(u, v)`, in silhouette order, linked to
    /// the face across the edge and to its two new neighbours; `r.new[j]` is the face of
    /// silhouette edge `j`.
    fn step_4_cone(&mut self, eye: u32, r: &mut Round) {
        r.new.clear();
        for &(g, k) in &r.horizon {
            let gv = self.faces[g as usize].v;
            let (u, v) = (gv[k], gv[(k + 1) % 3]);
            let outer = self.faces[g as usize].nb[k];
            let nf = self.add_face([u, v, eye]);
            r.new.push(nf);
            self.faces[nf as usize].nb[0] = outer;
            let of = &mut self.faces[outer as usize];
            let slot = (0..3).find(|&s| of.v[s] == v && of.v[(s + 1) % 3] == u).expect("twin edge");
            of.nb[slot] = nf;
        }
        for j in 0..r.horizon.len() {
            let nf = r.new[j];
            let [_, v, _] = self.faces[nf as usize].v;
            // edge (v, eye) borders the new face starting at v; edge (eye, u) the one ending at u
            let next = r.new[r.start[&v]];
            self.faces[nf as usize].nb[1] = next;
            self.faces[next as usize].nb[2] = nf;
        }
    }

    /// Step 4's "delete ... this triangle", and the outside points it held: the visible faces
    /// die; each of their outside points goes to the new face of largest float height if that
    /// face sees it, else to the first new face that sees it; a point no new face sees is
    /// inside and is dropped. New faces with outside points are pushed last to first.
    /// With [`Kernel::REUSE_FACES`] the dead faces' slots go to later insertions' new faces.
    fn step_4_reassign(&mut self, eye: u32, r: &mut Round, stack: &mut Vec<u32>) {
        r.pending.clear();
        for &g in &r.visible {
            let fg = &mut self.faces[g as usize];
            fg.alive = false;
            r.pending.append(&mut fg.outside);
            // (a larger one is freed here, as a dead face without REUSE_FACES keeps its slot)
            let emptied = std::mem::take(&mut fg.outside);
            if (1..=SPARE_MAX).contains(&emptied.capacity()) {
                self.spare.push(emptied);
            }
        }
        // (ranking data and cone set-up only when some point other than the eye is to be placed)
        let placing = r.pending.iter().any(|&q| q != eye);
        let cones = self.center.filter(|_| placing);
        if placing {
            r.rank.clear();
            r.rank.extend(r.new.iter().map(|&nf| self.rank(nf as usize)));
        }
        if let Some(c) = cones {
            self.cones(&c, eye, r);
        }
        for &q in &r.pending {
            if q == eye {
                continue;
            }
            if let Some(nf) = self.new_face_seeing(q, eye, &r.new, &r.rank, cones.map(|_| &*r)) {
                let outside = &mut self.faces[nf as usize].outside;
                if outside.capacity() == 0
                    && let Some(spare) = self.spare.pop()
                {
                    *outside = spare;
                }
                outside.push(q);
            }
        }
        for &nf in r.new.iter().rev() {
            if !self.faces[nf as usize].outside.is_empty() {
                stack.push(nf);
            }
        }
        if K::REUSE_FACES {
            self.free.extend_from_slice(&r.visible);
        }
    }

    /// Cone location's set-up for one insertion (`[hull.algorithm.cones]`, exact kernel): the cone of
    /// new face `(u_k, u_k+1, eye)` from the centre `c` is bounded by the planes `(c, eye, u_k)`,
    /// `(c, eye, u_k+1)` and `(c, u_k, u_k+1)`. As `c` is strictly inside the hull, the radial
    /// projection from `c` is one-to-one on its boundary: the new faces' cones turn once around
    /// the line `c`-eye, each by less than half a turn, all the same way. The sides need no test:
    /// `c` is strictly below each new face, that is `orient(u_k, u_k+1, eye, c)` is Below, so the
    /// odd permutation `orient(c, u_k, u_k+1, eye)` is Above (the eye above every base plane),
    /// and so is its even permutation `orient(c, eye, u_k, u_k+1)` (every turn the same way, and
    /// no plane degenerate). Debug builds check both.
    fn cones(&self, c: &Vec3, eye: u32, r: &mut Round) {
        let h = r.horizon.len();
        let (p, pe) = (self.p, &self.p[eye as usize]);
        r.cycle.clear();
        r.cycle_u.clear();
        r.cycle_of.clear();
        r.cycle_of.resize(h, 0);
        let mut j = 0;
        for pos in 0..h {
            let (g, k) = r.horizon[j];
            let fv = self.faces[g as usize].v;
            r.cycle_of[j] = pos;
            r.cycle.push(j);
            r.cycle_u.push(fv[k]);
            j = r.start[&fv[(k + 1) % 3]];
        }
        r.side.clear();
        r.base.clear();
        for k in 0..h {
            let (u, v) = (&p[r.cycle_u[k] as usize], &p[r.cycle_u[(k + 1) % h] as usize]);
            let (side, base) = (Plane::new(c, pe, u), Plane::new(c, u, v));
            debug_assert_eq!(K::orient_plane(&side, c, pe, u, v), Orientation::Above, "a cone's turn");
            debug_assert_eq!(K::orient_plane(&base, c, u, v, pe), Orientation::Above, "the eye's side of a base");
            r.side.push(side);
            r.base.push(base);
        }
    }

    /// Cone location of the outside point `q` of a visible face (`[hull.algorithm.cones]`, exact
    /// kernel), starting at the wedge at cycle position `k` (the top face's): the new face whose
    /// closed cone from the centre contains `q`; `Some(Some(f))` when `f` sees `q`, `Some(None)`
    /// when it does not (then `q` is in the tetrahedron of the centre and `f`, inside the hull:
    /// dropped); None when `q` is in no new face's cone (it is in an old face's: the
    /// largest-height rule decides). The walk goes the way the first plane `q` is not behind
    /// faces: the wedges tile the turn around the centre-eye line, each by less than half a turn,
    /// so a wedge holds `q` exactly when `q` is behind neither of its planes, and `h` steps visit
    /// every wedge.
    fn by_cone(&self, q: u32, eye: u32, k: usize, r: &Round) -> Option<Option<u32>> {
        let (turn, back) = (Orientation::Above, Orientation::Below);
        let h = r.cycle.len();
        let side = |k: usize| self.side(q, eye, k, r);
        let in_cone = |k: usize| {
            if !self.below_base(q, k, r) {
                return None;
            }
            let f = r.new[r.cycle[k]];
            Some((self.orient(f as usize, q) == Orientation::Above).then_some(f))
        };
        let mut j = k;
        if side(k) == back {
            // behind plane k: wedges k - 1, k - 2, ..., each bounded ahead by a plane q is behind
            for _ in 1..h {
                j = (j + h - 1) % h;
                if side(j) != back {
                    return in_cone(j);
                }
            }
            return None;
        }
        // not behind plane k: wedges k, k + 1, ..., each bounded behind by a plane q is not behind
        for _ in 0..h {
            if side((j + 1) % h) != turn {
                return in_cone(j);
            }
            j = (j + 1) % h;
        }
        None
    }

    /// Where `q` lies against the plane `(c, eye, u_k)` of cone location.
    fn side(&self, q: u32, eye: u32, k: usize, r: &Round) -> Orientation {
        let c = self.center.as_ref().expect("cone location has a centre");
        K::orient_plane(&r.side[k], c, &self.p[eye as usize], &self.p[r.cycle_u[k] as usize], &self.p[q as usize])
    }

    /// Whether `q` is on the eye's side of the plane `(c, u_k, u_k+1)`, or on it.
    fn below_base(&self, q: u32, k: usize, r: &Round) -> bool {
        let c = self.center.as_ref().expect("cone location has a centre");
        let (p, h) = (self.p, r.cycle.len());
        let b = K::orient_plane(&r.base[k], c, &p[r.cycle_u[k] as usize], &p[r.cycle_u[(k + 1) % h] as usize], &p[q as usize]);
        b != Orientation::Below
    }

    /// The face of `new_faces` that takes point `q`: the one of largest float height (first on
    /// ties) if it sees `q`; else, with cone location (`cones`), none if `q` is in that face's
    /// cone, else the face whose cone holds `q` if it sees `q`; else the first other one that
    /// sees it; None if none does.
    fn new_face_seeing(&self, q: u32, eye: u32, new_faces: &[u32], ranks: &[Rank], cones: Option<&Round>) -> Option<u32> {
        let (mut top_j, mut top_h) = (0, f64::NEG_INFINITY);
        let pq = &self.p[q as usize];
        for (j, rank) in ranks.iter().enumerate() {
            let h = rank.height::<K>(pq);
            if h > top_h {
                top_h = h;
                top_j = j;
            }
        }
        let top = new_faces[top_j];
        let Some(r) = cones else {
            if self.orient(top as usize, q) == Orientation::Above {
                return Some(top);
            }
            return new_faces.iter().copied().find(|&nf| nf != top && self.orient(nf as usize, q) == Orientation::Above);
        };
        // the top face's decision if the float filter gives it; an undecided one waits until it
        // is needed (only when q is in the top face's cone, where the walk starts), and needs
        // exact arithmetic then
        let quick = self.orient_filtered(top as usize, q);
        if quick == Some(Orientation::Above) {
            return Some(top);
        }
        if let Some(located) = self.by_cone(q, eye, r.cycle_of[top_j], r) {
            return located;
        }
        let tested = quick.is_some();
        new_faces.iter().copied().find(|&nf| !(tested && nf == top) && self.orient(nf as usize, q) == Orientation::Above)
    }

    /// The live faces, renumbered densely in slot order (creation order unless
    /// [`Kernel::REUSE_FACES`]), with their neighbour links.
    pub(super) fn live_faces(&self) -> (Vec<[u32; 3]>, Vec<[u32; 3]>) {
        let mut faces: Vec<[u32; 3]> = Vec::new();
        let mut new_id = vec![u32::MAX; self.faces.len()];
        for (i, f) in self.faces.iter().enumerate() {
            if f.alive {
                new_id[i] = faces.len() as u32;
                faces.push(f.v);
            }
        }
        let nb = self.faces.iter().filter(|f| f.alive).map(|f| f.nb.map(|g| new_id[g as usize])).collect();
        (faces, nb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::predicates::Exact;
    use crate::num::rng::SplitMix64;

    /// `[hull.algorithm.cones]` `[hull.input.range]` the cone centre is the tetrahedron's mean
    /// with weights 0.1, 0.2, 0.3, 0.4, kept when each coordinate is 0 or within the input range:
    /// a centre with an exact 0 coordinate is kept; one whose coordinate is below the range
    /// (the float residue of a mean that would be 0, at 2^-170) is not.
    #[test]
    fn the_cone_centre_may_be_zero_but_not_below_the_input_range() {
        let mean = |c: &[Vec3; 4]| -> Vec3 { Vec3::from_fn(|k, _| (0.1 * c[0][k] + 0.2 * c[1][k]) + (0.3 * c[2][k] + 0.4 * c[3][k])) };
        let zero = [Vec3::new(-4.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 0.0)];
        assert_eq!(mean(&zero), Vec3::new(0.0, 0.2, 0.3));
        let s = 2f64.powi(-170);
        let tiny = [Vec3::new(s, 0.0, 0.0), Vec3::new(s, s, 0.0), Vec3::new(s, 0.0, s), Vec3::new(-1.5 * s, 0.0, 0.0)];
        let x = mean(&tiny)[0];
        assert!(x != 0.0 && x.abs() < crate::geom::hull::MIN_COORD, "{x:e}");
        for (c, want) in [(zero, Some(mean(&zero))), (tiny, None)] {
            let mut b = Builder::<Exact>::new(&c);
            b.steps_1_to_3_initial_tetrahedron([0, 1, 2, 3], &[0, 1, 2, 3]);
            assert_eq!(b.inner_center([0, 1, 2, 3]), want, "{c:?}");
        }
    }

    /// Where `q` lies in the cone `conv(c, (u, v, e))` seen from `c`, by solving
    /// `q - c = a (u - c) + b (v - c) + g (e - c)` (Cramer's rule in floats): `Some(true)` when all
    /// three coefficients are clearly positive, `Some(false)` when one is clearly negative, None
    /// when the float solve cannot tell.
    fn in_cone_by_solve(c: &Vec3, [u, v, e]: [&Vec3; 3], q: &Vec3) -> Option<bool> {
        let (m, x) = ([(u - c), (v - c), (e - c)], (q - c));
        let det = |a: &Vec3, b: &Vec3, d: &Vec3| dot(a, &cross(b, d));
        let d = det(&m[0], &m[1], &m[2]);
        let coef = Vec3::new(det(&x, &m[1], &m[2]) / d, det(&m[0], &x, &m[2]) / d, det(&m[0], &m[1], &x) / d);
        if coef.iter().all(|&a| a > 1e-9) {
            Some(true)
        } else if coef.iter().any(|&a| a < -1e-9) {
            Some(false)
        } else {
            None
        }
    }

    /// `[hull.algorithm]` step 1: p0 is the lexicographically smallest candidate, and p1 the
    /// farthest from it, the *first* in candidate order on ties: of three points at squared
    /// distance 1 from the origin, the first listed.
    #[test]
    fn step_1_takes_the_first_farthest_point() {
        let p = [
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        assert_eq!(step_1_two_points(&p, &[0, 1, 2, 3, 4]).unwrap(), (1, 2));
        assert_eq!(step_1_two_points(&p, &[4, 3, 2, 1, 0]).unwrap(), (1, 4));
        assert_eq!(step_1_two_points(&p, &[0, 1]).unwrap(), (1, 0));
    }

    /// `[hull.algorithm]` step 4's eye is the farthest outside point of its face by float height,
    /// the *first* of its outside set on ties: beyond the initial tetrahedron's face z = 0,
    /// (1, 1, -1) and (0.5, 0.5, -1) are both 1 away and (1, 0.5, -0.5) is 0.5 away; the eye is
    /// the first of the two tied points in candidate order, in both orders.
    #[test]
    fn the_eye_is_the_first_farthest_outside_point() {
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
            Vec3::new(0.0, 0.0, 4.0),
            Vec3::new(1.0, 1.0, -1.0),
            Vec3::new(0.5, 0.5, -1.0),
            Vec3::new(1.0, 0.5, -0.5),
        ];
        for cand in [[0u32, 1, 2, 3, 4, 5, 6], [0, 1, 2, 3, 5, 4, 6]] {
            let mut b = Builder::<Exact>::new(&p);
            let _ = b.steps_1_to_3_initial_tetrahedron([0, 1, 2, 3], &cand);
            let f = (0..b.faces.len()).find(|&f| b.faces[f].outside.len() == 3).expect("the face z = 0 sees the three points");
            let out = b.faces[f].outside.clone();
            let (h4, h5, h6) = (b.height(f, 4), b.height(f, 5), b.height(f, 6));
            assert!(h4 == h5 && h6 < h4, "{h4} {h5} {h6}");
            assert_eq!(b.step_4_eye(f), cand[4], "{out:?}");
        }
    }

    /// The unit octahedron's corners: +-x, +-y, +-z.
    fn octahedron() -> Vec<Vec3> {
        vec![
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -1.0),
        ]
    }

    /// `[hull.algorithm]` an outside point goes to the new face of largest float height, the
    /// first of them on ties: (2, 0, 2) is at the same height (3, in whole numbers, so exactly)
    /// over the octahedron's faces (1, 0, 0), (0, +-1, 0), (0, 0, 1), and it goes to whichever is
    /// listed first; (2, 0.5, 2), seen by both at heights 3.5 and 2.5 (in the same units), goes
    /// to the higher one in either order.
    #[test]
    fn a_point_goes_to_the_highest_new_face_the_first_on_ties() {
        let mut p = octahedron();
        p.extend([Vec3::new(2.0, 0.0, 2.0), Vec3::new(2.0, 0.5, 2.0)]);
        let b = build::<Exact>(&p, &[0, 1, 2, 3, 4, 5], Repair::None).expect("an octahedron");
        let face = |vs: [u32; 3]| {
            (0..b.faces.len() as u32).find(|&f| b.faces[f as usize].alive && vs.iter().all(|v| b.faces[f as usize].v.contains(v))).unwrap()
        };
        let (f, g) = (face([0, 2, 4]), face([0, 3, 4]));
        let (rf, rg) = (b.rank(f as usize), b.rank(g as usize));
        assert_eq!(rf.height::<Exact>(&p[6]), rg.height::<Exact>(&p[6]), "a tie");
        assert_eq!(b.new_face_seeing(6, 6, &[f, g], &[rf, rg], None), Some(f));
        assert_eq!(b.new_face_seeing(6, 6, &[g, f], &[rg, rf], None), Some(g));
        assert!(rf.height::<Exact>(&p[7]) > rg.height::<Exact>(&p[7]) && rg.height::<Exact>(&p[7]) > 0.0);
        assert_eq!(b.new_face_seeing(7, 7, &[f, g], &[rf, rg], None), Some(f));
        assert_eq!(b.new_face_seeing(7, 7, &[g, f], &[rg, rf], None), Some(f));
    }

    /// `[hull.algorithm]` E20, the silhouette check, on the faces of an octahedron: one face's
    /// three edges are one cycle (each vertex mapped to the edge leaving it); two of them, an edge
    /// listed twice, more edges than the visible faces allow (V + 2), fewer than 3, and the edges
    /// of two opposite faces (two cycles) are not.
    #[test]
    fn one_cycle_accepts_a_single_simple_cycle_only() {
        let p = octahedron();
        let b = build::<Exact>(&p, &[0, 1, 2, 3, 4, 5], Repair::None).expect("an octahedron");
        let live: Vec<u32> = (0..b.faces.len() as u32).filter(|&f| b.faces[f as usize].alive).collect();
        assert_eq!(live.len(), 8);
        let f0 = live[0];
        let v0 = b.faces[f0 as usize].v;
        let opposite = *live.iter().find(|&&g| b.faces[g as usize].v.iter().all(|v| !v0.contains(v))).expect("an opposite face");
        let edges = |f: u32| (0..3).map(move |k| (f, k));
        let mut start = FxMap::default();
        let one: Vec<(u32, usize)> = edges(f0).collect();
        assert!(b.one_cycle(&one, 1, &mut start));
        for (j, &(g, k)) in one.iter().enumerate() {
            assert_eq!(start[&b.faces[g as usize].v[k]], j);
        }
        assert!(!b.one_cycle(&one[..2], 1, &mut start), "an open chain");
        assert!(!b.one_cycle(&one, 0, &mut start), "3 edges > 0 + 2");
        assert!(!b.one_cycle(&[one[0], one[1], one[1]], 1, &mut start), "an edge twice");
        assert!(!b.one_cycle(&one[..0], 0, &mut start));
        let two: Vec<(u32, usize)> = edges(f0).chain(edges(opposite)).collect();
        assert!(!b.one_cycle(&two, 4, &mut start), "two cycles");
        assert!(!b.one_cycle(&two, 3, &mut start), "6 edges > 3 + 2");
    }

    /// `[hull.algorithm.cones]`: at every insertion of exact builds over random balls and flat
    /// discs, cone location of each outside point of a visible face, walked from every wedge,
    /// gives the face whose cone holds the point (Some(face) if the face sees it, Some(None) if
    /// not), and None for a point in no new face's cone, as a float solve for the point's
    /// coordinates in each cone finds where it can tell.
    #[test]
    fn cone_location_finds_the_cone_a_solve_finds() {
        let (mut in_some_cone, mut in_none, mut dropped) = (0, 0, 0);
        for seed in 1..=8u64 {
            let flat = if seed % 2 == 0 { 0.05 } else { 1.0 };
            let mut rng = SplitMix64::new(seed);
            let p: Vec<Vec3> = (0..300)
                .map(|_| {
                    loop {
                        let x = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                        if dot(&x, &x) < 1.0 {
                            break Vec3::new(x[0], x[1], x[2] * flat);
                        }
                    }
                })
                .collect();
            let cand: Vec<u32> = (0..p.len() as u32).collect();
            let corners = steps_1_to_3_initial_points::<Exact>(&p, &cand).expect("a ball spans a volume");
            let mut b = Builder::<Exact>::new(&p);
            let mut stack = b.steps_1_to_3_initial_tetrahedron(corners, &cand);
            let c = b.inner_center(corners).expect("the tetrahedron's centre is inside it");
            b.center = Some(c);
            let mut r = Round::default();
            while let Some(f) = stack.pop() {
                let fi = f as usize;
                if !b.faces[fi].alive || b.faces[fi].outside.is_empty() {
                    continue;
                }
                let eye = b.step_4_eye(fi);
                b.step_4_visible_walk(f, eye, &mut r);
                b.step_4_silhouette(eye, Repair::None, &mut r).expect("exact builds stay consistent");
                b.step_4_cone(eye, &mut r);
                b.cones(&c, eye, &mut r);
                let outside: Vec<u32> = r.visible.iter().flat_map(|&g| b.faces[g as usize].outside.clone()).filter(|&q| q != eye).collect();
                for q in outside {
                    let pq = &p[q as usize];
                    let solved: Vec<Option<bool>> =
                        r.new.iter().map(|&nf| in_cone_by_solve(&c, b.faces[nf as usize].v.map(|i| &p[i as usize]), pq)).collect();
                    if solved.contains(&None) {
                        continue;
                    }
                    let holder = solved.iter().position(|&s| s == Some(true)).map(|j| r.new[j]);
                    let expect = holder.map(|nf| (b.orient(nf as usize, q) == Orientation::Above).then_some(nf));
                    match expect {
                        None => in_none += 1,
                        Some(None) => dropped += 1,
                        Some(Some(_)) => in_some_cone += 1,
                    }
                    for k in 0..r.cycle.len() {
                        assert_eq!(b.by_cone(q, eye, k, &r), expect, "seed {seed}: point {q} walked from wedge {k}");
                    }
                }
                b.inserted += 1;
                b.step_4_reassign(eye, &mut r, &mut stack);
            }
        }
        // every kind of answer was checked, many times
        assert!(in_some_cone > 100 && in_none > 100 && dropped > 100, "{in_some_cone} {in_none} {dropped}");
    }
}
