//! Orientation kernels (`[hull.kernel]`): the hull is written once, generic over [`Kernel`].

use crate::num::vec::{Vec3, cross, dot};

/// Where a point lies relative to an oriented triangle `(a, b, c)`; "above" is the side from
/// which `a, b, c` appear counter-clockwise (the outside of a hull face).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// Strictly on the outer side.
    Above,
    /// Strictly on the inner side.
    Below,
    /// Coplanar.
    On,
}

/// A 3-D orientation predicate.
pub trait Kernel {
    /// Stable name (`exact`, `float`).
    const NAME: &'static str;
    /// Whether the prefilter runs its second pass (`[hull.prefilter]`): the exact kernel only,
    /// a speed choice that cannot change its hull; the float kernel keeps the one pass, so its
    /// decisions (and hull-compare's float rows) stay those of the 14 directions.
    const SECOND_PREFILTER_PASS: bool = false;

    /// Whether the prefilter first tests a sample of the points and keeps them all, running no
    /// pass, when the sample shows the small hull holds almost none (`[hull.prefilter]`: points
    /// on a sphere, or a chalk stick's surface): the exact kernel only, a speed choice that
    /// cannot change its hull; the float kernel's decisions stay those of its one pass.
    const PREFILTER_BY_SAMPLE: bool = false;

    /// Whether every face the hull builds spans a triangle (no three collinear corners): true of
    /// the exact kernel, whose new face `(u, v, eye)` has its eye strictly above a face through
    /// `u` and `v`, so off their line. `[hull.canonical]` then takes a one-face facet's three
    /// corners without testing them. A float face may be degenerate.
    const FACES_SPAN_TRIANGLES: bool = false;

    /// Whether step 4 hands each outside point of the visible faces to the new face whose cone
    /// from an interior point contains it (`[hull.algorithm.cones]`): the exact kernel
    /// only, a speed choice that cannot change its canonical hull; the float kernel keeps the
    /// paper's largest-height rule, so its decisions stay those the spec gives.
    const LOCATE_BY_CONES: bool = false;

    /// Whether the build ranks by the float height `n . q - n . a` (with `n . a` kept with the
    /// face, so ranking reads no corner of the face) rather than `n . (q - a)`: the exact kernel
    /// only, as ranking never decides its hull; the float kernel's ranking stays the spec's.
    const RANK_BY_OFFSET: bool = false;

    /// Whether the build gives the slots of faces that died to later new faces (memory: the
    /// live faces rather than every face ever made): the exact kernel only, as which slot a face
    /// has never decides its hull (canonical faces are listed sorted); the float kernel keeps
    /// the faces in creation order, the order its decisions follow.
    const REUSE_FACES: bool = false;

    /// Whether step 4 takes the faces with outside points in the order they were given them
    /// (first in, first out) rather than the last given first (`[hull.algorithm.order]`): the
    /// exact kernel only, as the order of insertions never decides its canonical hull; the float
    /// kernel keeps the spec's order, the order its decisions follow.
    const FIRST_IN_FIRST_OUT: bool = false;

    /// `[hull.canonical]` whether two faces that share an edge are coplanar: face `t` and its
    /// neighbour `u`, with `t_far` the vertex of `t` not on the edge and `u_far` that of `u`.
    /// The exact orientation of four points is 0 in any order, so one test decides: `u_far`
    /// against `t`. The float kernel overrides it (`[hull.kernel.float.everywhere]`).
    fn coplanar_neighbours(t: [&Vec3; 3], t_far: &Vec3, u: [&Vec3; 3], u_far: &Vec3) -> bool {
        let _ = (t_far, u);
        Self::orient(t[0], t[1], t[2], u_far) == Orientation::On
    }

    /// Orientation of `d` against the triangle `(a, b, c)`.
    fn orient(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation;

    /// The same decision as [`Kernel::orient`], given the triangle's float normal
    /// `n = (b - a) x (c - a)` and its error scale `e = |b - a| |c - a|`, both from
    /// [`Plane::new`]; a kernel may use them to decide faster, never differently.
    fn orient_plane(plane: &Plane, a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation;

    /// The decision of [`Kernel::orient_plane`] when it needs no more than the float filter,
    /// None when it would need more (exact arithmetic); a kernel without a filter says None.
    fn orient_filtered(plane: &Plane, a: &Vec3, d: &Vec3) -> Option<Orientation> {
        let _ = (plane, a, d);
        None
    }

    /// `[hull.collinear]` whether `a`, `b`, `c` lie on one line (the seed triangle's test and
    /// the canonical corners'), as this kernel decides (`[hull.kernel.float.everywhere]`).
    fn collinear(a: &Vec3, b: &Vec3, c: &Vec3) -> bool;

    /// `[hull.prefilter]` whether a float height `n . (q - a)` proves `q` strictly below a face
    /// of the small hull, given the face's drop margin (`PREFILTER_MARGIN |e1| |e2| D`); the
    /// float kernel ignores the margin (`[hull.kernel.float.everywhere]`).
    fn below_by_margin(height: f64, margin: f64) -> bool;
}

/// A triangle's float normal and error bound (`[hull.kernel.exact]` filter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// `(b - a) x (c - a)` in binary64.
    pub n: Vec3,
    /// `FILTER * (|e1_y e2_z| + |e1_z e2_y|, ...)`: the permanent's weights per coordinate of
    /// `d - a`; a float `n . (d - a)` larger in magnitude than `perm . |d - a|` has the exact sign.
    pub perm: Vec3,
}

/// Safety factor of the float filter (dimensionless), Shewchuk's orient3d stage-A bound rounded
/// up to a power of two: `8u = 2^-50` (about 8.9e-16; u = 2^-53).
///
/// Why it is enough: `n . (d - a)` with `e1 = b - a`, `e2 = c - a`, `dd = d - a` rounded, `n`'s
/// components `e1_j e2_k - e1_k e2_j` and the dot product in binary64 is the expression of
/// Shewchuk's `orient3d` (the triple product of three rounded differences from one of the four
/// points, 2x2 minors first; here `a` is that point rather than `d`, which changes none of the
/// operations the bound counts). J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and
/// Fast Robust Geometric Predicates", Discrete Comput. Geom. 18 (1997), section 4.3 (and
/// `o3derrboundA` in his `predicates.c`, `O3DERRBOUND_A` in the `robust` crate): its float value
/// differs from the exact `det[b - a, c - a, d - a]` by at most `(7u + 56u^2) P`, with `P` the
/// permanent `sum_i (|e1_j e2_k| + |e1_k e2_j|) |dd_i|` of the same rounded products and
/// differences, summed in floats. [`Plane::error_bound`] computes `FILTER P` with at most five
/// roundings (`|p1| + |p2|`, the product by FILTER, which is exact for a power of two, the
/// product by `|dd_i|` and two additions), so it is at least `8u (1 - u)^5 P`, above
/// `(7u + 56u^2)(1 + u)^3 P` (Shewchuk's bound with his own float permanent's roundings) by about
/// `u P`. A float `|n . dd|` above it therefore has the exact sign. Needs no overflow or underflow
/// (`[hull.input.range]`). Warning: below `7u + 56u^2` the filter is unsound (it may decide a sign
/// wrongly); above, it only sends more tests to exact arithmetic (it was 2e-15 before: about 2.25
/// times looser, the same decisions, more of them exact).
pub const FILTER: f64 = 8.881784197001252e-16; // 2^-50

impl Plane {
    /// The plane of `(a, b, c)`.
    pub fn new(a: &Vec3, b: &Vec3, c: &Vec3) -> Plane {
        let (e1, e2) = (b - a, c - a);
        let n = cross(&e1, &e2);
        let p = |j: usize, k: usize| FILTER * ((e1[j] * e2[k]).abs() + (e1[k] * e2[j]).abs());
        Plane { n, perm: Vec3::new(p(1, 2), p(2, 0), p(0, 1)) }
    }

    /// `n . (d - a)` in binary64.
    pub fn height(&self, a: &Vec3, d: &Vec3) -> f64 {
        dot(&self.n, &(d - a))
    }

    /// The filter's error bound `perm . |dd|` for `dd = d - a`: a float height `n . dd` larger
    /// in magnitude has the exact sign of `det[b - a, c - a, d - a]` ([`FILTER`]).
    pub fn error_bound(&self, dd: &Vec3) -> f64 {
        self.perm[0] * dd[0].abs() + self.perm[1] * dd[1].abs() + self.perm[2] * dd[2].abs()
    }
}

/// `[hull.kernel.exact]` the exact sign: a float filter, then integer arithmetic when the
/// coordinates fit one fixed-point frame (`[hull.kernel.exact.fixed]`), else Shewchuk's adaptive
/// exact `orient3d` (the `robust` crate), exact for every finite input whose products do not
/// overflow or underflow (`[hull.input.range]`).
#[derive(Debug, Clone, Copy)]
pub struct Exact;

/// `[hull.kernel.float]` the plain binary64 determinant, as the paper's implementation had it.
#[derive(Debug, Clone, Copy)]
pub struct Float;

/// A point as `robust`'s coordinate type.
pub(super) fn c3(p: &Vec3) -> robust::Coord3D<f64> {
    robust::Coord3D { x: p[0], y: p[1], z: p[2] }
}

fn sign(det: f64) -> Orientation {
    // robust's convention: positive when d lies below the plane of a, b, c.
    if det > 0.0 {
        Orientation::Below
    } else if det < 0.0 {
        Orientation::Above
    } else {
        Orientation::On
    }
}

impl Kernel for Exact {
    const NAME: &'static str = "exact";
    const SECOND_PREFILTER_PASS: bool = true;
    const PREFILTER_BY_SAMPLE: bool = true;
    const FACES_SPAN_TRIANGLES: bool = true;
    const LOCATE_BY_CONES: bool = true;
    const RANK_BY_OFFSET: bool = true;
    const REUSE_FACES: bool = true;
    const FIRST_IN_FIRST_OUT: bool = true;
    fn collinear(a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
        collinear(a, b, c)
    }
    /// Below by more than the margin, which exceeds the float error of the height
    /// (`PREFILTER_MARGIN`'s derivation): an exact decision.
    fn below_by_margin(height: f64, margin: f64) -> bool {
        height < -margin
    }
    /// The float filter on the triangle's plane, then the exact sign (`exact_sign`).
    fn orient(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
        Self::orient_plane(&Plane::new(a, b, c), a, b, c, d)
    }

    /// A float filter in front of the exact sign: `det[b - a, c - a, d - a] = n . (d - a)`
    /// exactly, and the float value has the exact sign when it exceeds the error bound;
    /// otherwise the exact sign (`exact_sign`).
    fn orient_plane(plane: &Plane, a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
        Self::orient_filtered(plane, a, d).unwrap_or_else(|| exact_sign(a, b, c, d))
    }

    /// The float filter alone: the sign of `n . (d - a)` when it exceeds the error bound.
    fn orient_filtered(plane: &Plane, a: &Vec3, d: &Vec3) -> Option<Orientation> {
        let dd = d - a;
        let s = dot(&plane.n, &dd);
        let m = plane.error_bound(&dd);
        if s > m {
            Some(Orientation::Above)
        } else if s < -m {
            Some(Orientation::Below)
        } else {
            None
        }
    }
}

/// `[hull.kernel.exact]` the exact sign of `det[b - a, c - a, d - a]`, with no filter in front:
/// in integers when the coordinates fit one frame (`[hull.kernel.exact.fixed]`), else
/// Shewchuk's adaptive `orient3d`.
fn exact_sign(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
    match super::fixed::orient3d_fixed(a, b, c, d) {
        Some(std::cmp::Ordering::Greater) => Orientation::Above,
        Some(std::cmp::Ordering::Less) => Orientation::Below,
        Some(std::cmp::Ordering::Equal) => Orientation::On,
        None => sign(robust::orient3d(c3(a), c3(b), c3(c), c3(d))),
    }
}

/// The determinant in Shewchuk's `orient3dfast` order (used to rank candidate points only).
pub fn orient3d_float(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> f64 {
    let (adx, ady, adz) = (a[0] - d[0], a[1] - d[1], a[2] - d[2]);
    let (bdx, bdy, bdz) = (b[0] - d[0], b[1] - d[1], b[2] - d[2]);
    let (cdx, cdy, cdz) = (c[0] - d[0], c[1] - d[1], c[2] - d[2]);
    adx * (bdy * cdz - bdz * cdy) + bdx * (cdy * adz - cdz * ady) + cdx * (ady * bdz - adz * bdy)
}

impl Kernel for Float {
    const NAME: &'static str = "float";
    /// The paper's test, "the triangle with its normal facing pn": the sign of
    /// `((b - a) x (c - a)) . (d - a)` in binary64, evaluated in that order.
    fn orient(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
        float_sign(Plane::new(a, b, c).height(a, d))
    }
    fn orient_plane(plane: &Plane, a: &Vec3, _b: &Vec3, _c: &Vec3, d: &Vec3) -> Orientation {
        float_sign(plane.height(a, d))
    }
    /// Both float orientations 0: `u_far` against `t` and `t_far` against `u`. The plain
    /// determinant of four nearly coplanar points can be 0 in one order and not in the other, so
    /// one side's test would make the facets depend on which face the build made first.
    fn coplanar_neighbours(t: [&Vec3; 3], t_far: &Vec3, u: [&Vec3; 3], u_far: &Vec3) -> bool {
        Self::orient(t[0], t[1], t[2], u_far) == Orientation::On && Self::orient(u[0], u[1], u[2], t_far) == Orientation::On
    }
    /// The plain binary64 2x2 determinants of the three axis projections, all exactly 0.
    fn collinear(a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
        let o = |i: usize, j: usize| (b[i] - a[i]) * (c[j] - a[j]) - (b[j] - a[j]) * (c[i] - a[i]);
        o(0, 1) == 0.0 && o(1, 2) == 0.0 && o(0, 2) == 0.0
    }
    /// The paper's determinant alone: strictly negative, no margin.
    fn below_by_margin(height: f64, _margin: f64) -> bool {
        height < 0.0
    }
}

fn float_sign(s: f64) -> Orientation {
    if s > 0.0 {
        Orientation::Above
    } else if s < 0.0 {
        Orientation::Below
    } else {
        Orientation::On
    }
}

/// `[hull.collinear]` exact collinearity of three points: all three axis projections are
/// collinear by `robust::orient2d`.
pub fn collinear(a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
    let o = |i: usize, j: usize| {
        robust::orient2d(robust::Coord { x: a[i], y: a[j] }, robust::Coord { x: b[i], y: b[j] }, robust::Coord { x: c[i], y: c[j] })
    };
    o(0, 1) == 0.0 && o(1, 2) == 0.0 && o(0, 2) == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ranking determinant is `det[a - d, b - d, c - d]` (robust's `orient3d`): on small
    /// integer coordinates, where every product and sum is exact, the two agree exactly, with all
    /// three of the expansion's terms nonzero.
    #[test]
    fn the_ranking_determinant_is_orient3d() {
        let sets = [
            (Vec3::new(3.0, 1.0, 2.0), Vec3::new(-1.0, 4.0, 1.0), Vec3::new(2.0, -2.0, 5.0), Vec3::new(1.0, 1.0, -1.0)),
            (Vec3::new(0.0, 7.0, -3.0), Vec3::new(5.0, 2.0, 2.0), Vec3::new(-4.0, -1.0, 6.0), Vec3::new(2.0, 3.0, 1.0)),
        ];
        for (a, b, c, d) in sets {
            let want = robust::orient3d(c3(&a), c3(&b), c3(&c), c3(&d));
            assert!(want != 0.0);
            assert_eq!(orient3d_float(&a, &b, &c, &d), want, "{a:?} {b:?} {c:?} {d:?}");
        }
    }

    /// `[hull.kernel.exact]` `[hull.kernel.float]` `[hull.collinear]`: a point a tiny step above a plane through
    /// large coordinates: the exact kernel sees it, the float one gets it wrong or says On.
    #[test]
    fn exact_sees_what_float_misses() {
        let a = Vec3::new(0.0, 0.0, 0.0);
        let b = Vec3::new(1.0, 0.0, 0.0);
        let c = Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(Exact::orient(&a, &b, &c, &Vec3::new(0.3, 0.3, 1.0)), Orientation::Above);
        assert_eq!(Exact::orient(&a, &b, &c, &Vec3::new(0.3, 0.3, -1.0)), Orientation::Below);
        assert_eq!(Exact::orient(&a, &b, &c, &Vec3::new(7.0, -3.0, 0.0)), Orientation::On);
        // the plane z = 0 through points offset by 2^40, probed 2^-20 above it
        let o = 1099511627776.0;
        let (a, b, c) = (Vec3::new(o, o, 0.0), Vec3::new(o + 1.0, o, 0.0), Vec3::new(o, o + 1.0, 0.0));
        let d = Vec3::new(o + 0.25, o + 0.25, 2f64.powi(-20));
        assert_eq!(Exact::orient(&a, &b, &c, &d), Orientation::Above);
        assert!(collinear(&Vec3::new(0.0, 0.0, 0.0), &Vec3::new(1.0, 1.0, 1.0), &Vec3::new(3.0, 3.0, 3.0)));
        assert!(!collinear(&Vec3::new(0.0, 0.0, 0.0), &Vec3::new(1.0, 1.0, 1.0), &Vec3::new(3.0, 3.0, 3.0000000000000004)));
    }
}
