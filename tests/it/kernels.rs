//! The orientation kernels, decision by decision: `[hull.kernel]` `[hull.kernel.exact]`
//! `[hull.kernel.float]`.

use chalk::geom::{Exact, Float, Kernel, Orientation, Plane};
use chalk::num::vec::Vec3;

const A: Vec3 = Vec3::new(0.0, 0.0, 0.0);
const B: Vec3 = Vec3::new(1.0, 0.0, 0.0);
const C: Vec3 = Vec3::new(0.0, 1.0, 0.0);

fn both<K: Kernel>(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
    let o = K::orient(a, b, c, d);
    assert_eq!(K::orient_plane(&Plane::new(a, b, c), a, b, c, d), o, "{}: orient_plane against orient at {d:?}", K::NAME);
    o
}

/// `[hull.kernel]` (0,0,0), (1,0,0), (0,1,0) are counter-clockwise seen from +z: a point above
/// them is Above, below Below, in their plane On, in both kernels and both entry points; and
/// swapping two vertices flips the answer.
#[test]
fn the_sides_of_a_triangle_in_both_kernels() {
    for (d, want) in [
        (Vec3::new(0.2, 0.3, 1.0), Orientation::Above),
        (Vec3::new(0.2, 0.3, -1e-300), Orientation::Below),
        (Vec3::new(5.0, -7.0, 0.0), Orientation::On),
    ] {
        assert_eq!(both::<Exact>(&A, &B, &C, &d), want, "exact at {d:?}");
        assert_eq!(both::<Float>(&A, &B, &C, &d), want, "float at {d:?}");
        let flipped = match want {
            Orientation::Above => Orientation::Below,
            Orientation::Below => Orientation::Above,
            Orientation::On => Orientation::On,
        };
        assert_eq!(both::<Exact>(&A, &C, &B, &d), flipped);
        assert_eq!(both::<Float>(&A, &C, &B, &d), flipped);
    }
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self) -> Vec3 {
        Vec3::new(self.next() * 2.0 - 1.0, self.next() * 2.0 - 1.0, self.next() * 2.0 - 1.0)
    }
}

fn plain_sign(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
    let e1 = Vec3::new(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let e2 = Vec3::new(c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    let h = n[0] * (d[0] - a[0]) + n[1] * (d[1] - a[1]) + n[2] * (d[2] - a[2]);
    if h > 0.0 {
        Orientation::Above
    } else if h < 0.0 {
        Orientation::Below
    } else {
        Orientation::On
    }
}

/// `[hull.kernel.float]` the float kernel is the sign of `((b - a) x (c - a)) . (d - a)` in
/// binary64, in that order, on general and on nearly coplanar points; `[hull.kernel.exact]` the
/// exact kernel's float filter never decides differently from orient3d, and on the nearly
/// coplanar points the two kernels disagree somewhere (the float one is really plain float) while
/// on well separated points they agree.
#[test]
fn float_is_the_plain_determinant_and_exact_is_exact() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut disagree = 0;
    for k in 0..20_000 {
        let (a, b, c) = (rng.point(), rng.point(), rng.point());
        let d = if k % 2 == 0 {
            rng.point()
        } else {
            // d on the plane of a, b, c up to rounding: a + s (b - a) + t (c - a)
            let (s, t) = (rng.next() * 40.0 - 20.0, rng.next() * 40.0 - 20.0);
            Vec3::from_fn(|i, _| a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]))
        };
        let f = both::<Float>(&a, &b, &c, &d);
        assert_eq!(f, plain_sign(&a, &b, &c, &d), "float at {a:?} {b:?} {c:?} {d:?}");
        let e = both::<Exact>(&a, &b, &c, &d);
        if k % 2 == 0 {
            assert_eq!(e, f, "well separated points: {a:?} {b:?} {c:?} {d:?}");
        } else if e != f {
            disagree += 1;
        }
    }
    assert!(disagree > 100, "the float kernel should be wrong on some nearly coplanar points: {disagree}");
    // the filter's bound scales with the coordinates: at 1e6 the float error of a nearly
    // coplanar determinant is far above 1, and the filter must still defer to orient3d
    // (and at 1e9, where the bound's terms are above 1 and their sum is less than their product)
    let mut wrong_float = 0;
    for k in 0..10_000 {
        let scale = if k % 2 == 0 { 1e6 } else { 1e9 };
        let (a, b, c) = (rng.point().map(|x| x * scale), rng.point().map(|x| x * scale), rng.point().map(|x| x * scale));
        let (s, t) = (rng.next() * 4.0 - 2.0, rng.next() * 4.0 - 2.0);
        let d = Vec3::from_fn(|i, _| a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]));
        let exact = both::<Exact>(&a, &b, &c, &d);
        if plain_sign(&a, &b, &c, &d) != exact {
            wrong_float += 1;
        }
    }
    assert!(wrong_float > 100, "{wrong_float}");
}

/// `[hull.kernel.exact]` the filter's bound is `FILTER * sum_i (|e1_j e2_k| + |e1_k e2_j|) |dd_i|`
/// (the permanent of the determinant's terms): for e1 = (1, 2, 3), e2 = (-4, 5, 6) the weights
/// are (2*6 + 3*5, 3*4 + 1*6, 1*5 + 2*4) = (27, 18, 13) times FILTER, and for dd = (3, -2, 0.5)
/// the bound is FILTER * (81 + 36 + 6.5) (no component 1, so a product is not a quotient).
#[test]
fn the_filter_bound_is_the_permanent() {
    use chalk::geom::FILTER;
    let a = Vec3::new(1.0, 1.0, 1.0);
    let (b, c) = (Vec3::new(2.0, 3.0, 4.0), Vec3::new(-3.0, 6.0, 7.0));
    let p = Plane::new(&a, &b, &c);
    assert_eq!(p.n, Vec3::new(2.0 * 6.0 - 3.0 * 5.0, 3.0 * -4.0 - 1.0 * 6.0, 1.0 * 5.0 - 2.0 * -4.0));
    assert_eq!(p.perm, Vec3::new(27.0 * FILTER, 18.0 * FILTER, 13.0 * FILTER));
    assert_eq!(p.error_bound(&Vec3::new(3.0, -2.0, 0.5)), 81.0 * FILTER + 36.0 * FILTER + 6.5 * FILTER);
    assert_eq!(p.height(&a, &Vec3::new(2.0, -1.0, 1.5)), p.n[0] - 2.0 * p.n[1] + 0.5 * p.n[2]);
}

/// The sign of `det[b - a, c - a, d - a]` by `robust`'s orient3d alone (no filter, no frame), in
/// the kernels' convention.
fn robust_sign(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
    let c3 = |p: &Vec3| robust::Coord3D { x: p[0], y: p[1], z: p[2] };
    let det = robust::orient3d(c3(a), c3(b), c3(c), c3(d));
    if det < 0.0 {
        Orientation::Above
    } else if det > 0.0 {
        Orientation::Below
    } else {
        Orientation::On
    }
}

/// `[hull.kernel.exact]` the float filter (`FILTER = 2^-50`, Shewchuk's stage-A bound rounded
/// up) never decides a sign the exact predicate does not give, on input biased toward what makes
/// it fail: triangles of a tilted plane through coordinates near 0.03 (the chalk stick's tip disc)
/// and near 1000, with the fourth point on the plane up to rounding, nudged by 0 to 3 units in
/// the last place per coordinate, and exactly coplanar integer combinations. Many tests must fall
/// through (the filter is unsure), many must be decided, and many decided within 2.25 times the
/// bound (the ones the earlier 2e-15 left to exact arithmetic), so the bound's edge is exercised.
#[test]
fn the_filter_agrees_with_the_exact_sign_on_nearly_coplanar_points() {
    use chalk::geom::FILTER;
    assert_eq!(FILTER, 2f64.powi(-50));
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut decided, mut undecided, mut near_edge) = (0, 0, 0);
    for k in 0..60_000 {
        let (centre, spread) = [(0.03, 0.005), (1000.0, 1.0), (0.0, 1.0)][k % 3];
        // a tilted plane z = x/3 + y/7 (in floats), then each point nudged off it by rounding
        let on_plane = |rng: &mut Rng| {
            let (x, y) = (centre + spread * (rng.next() * 2.0 - 1.0), centre + spread * (rng.next() * 2.0 - 1.0));
            Vec3::new(x, y, x / 3.0 + y / 7.0)
        };
        let (a, b, c) = (on_plane(&mut rng), on_plane(&mut rng), on_plane(&mut rng));
        let mut d = if k % 5 == 4 {
            // an exactly coplanar integer combination of lattice points (small integers)
            let q = |rng: &mut Rng| Vec3::from_fn(|_, _| (rng.next() * 9.0).floor() - 4.0);
            let (a2, b2, c2) = (q(&mut rng), q(&mut rng), q(&mut rng));
            let (s, t) = ((rng.next() * 7.0).floor() - 3.0, (rng.next() * 7.0).floor() - 3.0);
            let d2 = Vec3::from_fn(|i, _| a2[i] + s * (b2[i] - a2[i]) + t * (c2[i] - a2[i]));
            check(&a2, &b2, &c2, &d2, &mut decided, &mut undecided, &mut near_edge);
            on_plane(&mut rng)
        } else {
            let (s, t) = (rng.next() * 8.0 - 4.0, rng.next() * 8.0 - 4.0);
            Vec3::from_fn(|i, _| a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]))
        };
        for i in 0..3 {
            for _ in 0..(rng.next() * 4.0) as usize {
                d[i] = if rng.next() < 0.5 { d[i].next_up() } else { d[i].next_down() };
            }
        }
        check(&a, &b, &c, &d, &mut decided, &mut undecided, &mut near_edge);
    }
    assert!(decided > 5_000 && undecided > 5_000 && near_edge > 200, "{decided} decided, {undecided} not, {near_edge} near the bound");
}

/// One test of [`the_filter_agrees_with_the_exact_sign_on_nearly_coplanar_points`]: the filter's
/// decision, if any, is the exact sign, and the kernel's answer is too.
fn check(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3, decided: &mut usize, undecided: &mut usize, near_edge: &mut usize) {
    let plane = Plane::new(a, b, c);
    let exact = robust_sign(a, b, c, d);
    assert_eq!(Exact::orient_plane(&plane, a, b, c, d), exact, "{a:?} {b:?} {c:?} {d:?}");
    match Exact::orient_filtered(&plane, a, d) {
        Some(o) => {
            assert_eq!(o, exact, "the filter decided wrongly: {a:?} {b:?} {c:?} {d:?}");
            *decided += 1;
            let dd = Vec3::new(d[0] - a[0], d[1] - a[1], d[2] - a[2]);
            if plane.height(a, d).abs() <= 2.25 * plane.error_bound(&dd) {
                *near_edge += 1;
            }
        }
        None => *undecided += 1,
    }
}
