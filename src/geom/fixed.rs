//! `[hull.kernel.exact.fixed]` the exact orientation in integer arithmetic, when the twelve
//! coordinates of a test fit one fixed-point frame.
//!
//! Every finite binary64 value is `m 2^q` with an integer `m`. When the twelve coordinates of the
//! four points are all integer multiples of one `2^lo` below `2^(lo + 61)` in magnitude, they are
//! exact `i64`s in units of `2^lo`, their differences exact `i64`s (below `2^62`), the normal's
//! components exact `i128`s (below `2^125`) and the determinant an exact 192-bit integer (below
//! `2^189`). Its sign is the exact sign, with no rounding anywhere: the same decision as
//! Shewchuk's adaptive `orient3d`, which needs its slowest stages exactly when the determinant is
//! near zero and the differences are not exact (the chalk stick's tip disc and rings). Outside
//! the frame (coordinates spanning more than 61 bits), the caller falls back to `robust`.

use std::cmp::Ordering;

use crate::num::vec::Vec3;

/// Most bits the frame may span: every scaled coordinate is below `2^MAX_SPAN_BITS` in
/// magnitude, so a difference of two is below `2^62` (an `i64`), a product of two differences
/// below `2^124` and a normal's component, a difference of two such products, below `2^125` (an
/// `i128`). 62 or more could overflow the `i64` differences.
pub const MAX_SPAN_BITS: i32 = 61;

/// `x = sign * m * 2^unit` for finite `x`: the significand `m` (with its implicit bit for a
/// normal number) and the exponent of its last bit.
fn parts(x: f64) -> (u64, i32) {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1 << 52) - 1);
    if e == 0 { (frac, -1074) } else { (frac | (1 << 52), e - 1075) }
}

/// The exponents of the lowest and highest set bits of `m 2^unit` for `m > 0`:
/// `2^low` divides it and it is below `2^(high + 1)`.
fn bit_range(m: u64, unit: i32) -> (i32, i32) {
    (unit + m.trailing_zeros() as i32, unit + 63 - m.leading_zeros() as i32)
}

/// `m 2^unit / 2^lo` as an integer, given that `2^lo` divides it and the quotient is below
/// `2^63` (0 for `m = 0`, whatever the exponents).
fn scaled(m: u64, unit: i32, lo: i32) -> i64 {
    if m == 0 {
        0
    } else if unit >= lo {
        (m << (unit - lo)) as i64
    } else {
        (m >> (lo - unit)) as i64
    }
}

/// A 192-bit unsigned integer: `hi 2^128 + lo`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct U192 {
    hi: u64,
    lo: u128,
}

impl U192 {
    const ZERO: U192 = U192 { hi: 0, lo: 0 };

    /// `a b` exactly, for `a < 2^127` (then `(a >> 64) b < 2^127`, and adding the low part's
    /// carry cannot overflow).
    fn mul(a: u128, b: u64) -> U192 {
        let low = (a as u64 as u128) * b as u128;
        let mid = (a >> 64) * b as u128 + (low >> 64);
        U192 { hi: (mid >> 64) as u64, lo: (mid << 64) | (low & u64::MAX as u128) }
    }

    /// `self + o`, for sums below `2^192`.
    fn add(self, o: U192) -> U192 {
        let (lo, carry) = self.lo.overflowing_add(o.lo);
        U192 { hi: self.hi + o.hi + carry as u64, lo }
    }
}

/// `[hull.kernel.exact.fixed]` the exact sign of `det[b - a, c - a, d - a]` as its order against
/// zero (`Greater` when positive: `d` on the side from which `a, b, c` appear counter-clockwise,
/// the kernels' `Above`), or None when a coordinate is not finite or the twelve coordinates span
/// more than [`MAX_SPAN_BITS`] bits. It knows nothing of the kernels: `predicates` names the sign.
pub(super) fn orient3d_fixed(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Option<Ordering> {
    let xs = [a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2]];
    let (mut m, mut unit) = ([0u64; 12], [0i32; 12]);
    let (mut umin, mut umax) = (i32::MAX, i32::MIN);
    for i in 0..12 {
        if !xs[i].is_finite() {
            return None;
        }
        (m[i], unit[i]) = parts(xs[i]);
        if m[i] != 0 {
            umin = umin.min(unit[i]);
            umax = umax.max(unit[i]);
        }
    }
    if umin == i32::MAX {
        // all twelve are zero: four coincident points
        return Some(Ordering::Equal);
    }
    // quick frame: every significand is below 2^53, so in units of the smallest last bit every
    // coordinate is below 2^(umax - umin + 53); otherwise the exact bit ranges decide
    let lo = if umax - umin + 53 <= MAX_SPAN_BITS {
        umin
    } else {
        let (mut lo, mut hi) = (i32::MAX, i32::MIN);
        for i in (0..12).filter(|&i| m[i] != 0) {
            let (l, h) = bit_range(m[i], unit[i]);
            lo = lo.min(l);
            hi = hi.max(h);
        }
        if hi + 1 - lo > MAX_SPAN_BITS {
            return None;
        }
        lo
    };
    let v = |i: usize| {
        let q = scaled(m[i], unit[i], lo);
        if xs[i] < 0.0 { -q } else { q }
    };
    let (a, b, c, d) = ([v(0), v(1), v(2)], [v(3), v(4), v(5)], [v(6), v(7), v(8)], [v(9), v(10), v(11)]);
    let diff = |p: &[i64; 3]| [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let (e1, e2, dd) = (diff(&b), diff(&c), diff(&d));
    let cross = |j: usize, k: usize| e1[j] as i128 * e2[k] as i128 - e1[k] as i128 * e2[j] as i128;
    let n = [cross(1, 2), cross(2, 0), cross(0, 1)];
    // the determinant n . dd as the positive terms' sum against the negative terms'
    let (mut pos, mut neg) = (U192::ZERO, U192::ZERO);
    for i in 0..3 {
        let t = U192::mul(n[i].unsigned_abs(), dd[i].unsigned_abs());
        if (n[i] < 0) == (dd[i] < 0) {
            pos = pos.add(t);
        } else {
            neg = neg.add(t);
        }
    }
    Some(pos.cmp(&neg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::num::rng::SplitMix64;

    /// The sign `robust` gives, in this module's convention.
    fn by_robust(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Ordering {
        let c3 = |p: &Vec3| robust::Coord3D { x: p[0], y: p[1], z: p[2] };
        let det = robust::orient3d(c3(a), c3(b), c3(c), c3(d));
        if det < 0.0 {
            Ordering::Greater
        } else if det > 0.0 {
            Ordering::Less
        } else {
            Ordering::Equal
        }
    }

    /// `[hull.kernel.exact.fixed]` the significands, bit ranges and scaling, on values worked by
    /// hand.
    #[test]
    fn bit_ranges_and_scaling() {
        let range = |x: f64| {
            let (m, unit) = parts(x);
            bit_range(m, unit)
        };
        assert_eq!(parts(1.0), (1 << 52, -52));
        assert_eq!(parts(-6.0), (3 << 51, -50));
        assert_eq!(parts(5e-324), (1, -1074));
        assert_eq!(parts(0.0), (0, -1074));
        assert_eq!(range(1.0), (0, 0));
        assert_eq!(range(-6.0), (1, 2));
        assert_eq!(range(0.75), (-2, -1));
        assert_eq!(range(f64::MIN_POSITIVE), (-1022, -1022));
        assert_eq!(range(5e-324), (-1074, -1074));
        assert_eq!(range(1.0 + f64::EPSILON), (-52, 0));
        let sc = |x: f64, lo: i32| {
            let (m, unit) = parts(x);
            scaled(m, unit, lo)
        };
        assert_eq!(sc(0.75, -2), 3);
        assert_eq!(sc(6.0, 1), 3);
        assert_eq!(sc(6.0, -3), 48);
        assert_eq!(sc(0.0, 7), 0);
        assert_eq!(sc(1.0 + f64::EPSILON, -52), (1 << 52) + 1);
    }

    /// `[hull.kernel.exact.fixed]` 192-bit products and sums against `u128` arithmetic where it
    /// fits, and at the bounds the determinant can reach, worked by hand.
    #[test]
    fn wide_products_and_sums() {
        let mut rng = SplitMix64::new(3);
        for _ in 0..10_000 {
            let (a, b) = (rng.next_u64() >> 1, rng.next_u64() >> 1);
            let p = U192::mul(a as u128, b);
            assert_eq!(p, U192 { hi: 0, lo: a as u128 * b as u128 });
            let (x, y) = (rng.next_u64() as u128, rng.next_u64() as u128);
            assert_eq!(U192 { hi: 0, lo: x }.add(U192 { hi: 0, lo: y }), U192 { hi: 0, lo: x + y });
        }
        // (2^125 - 1)(2^62 - 1) = 2^187 - 2^125 - 2^62 + 1
        let p = U192::mul((1 << 125) - 1, (1 << 62) - 1);
        assert_eq!(p, U192 { hi: (1 << 59) - 1, lo: (u128::MAX - (1 << 125) + 1) - (1 << 62) + 1 });
        // 2^127 + 2^127 carries into the top limb
        let half = U192 { hi: 0, lo: 1 << 127 };
        assert_eq!(half.add(half), U192 { hi: 1, lo: 0 });
        assert_eq!(half.add(half).add(U192 { hi: 2, lo: 5 }), U192 { hi: 3, lo: 5 });
        // ordering: the top limb first
        assert!(U192 { hi: 1, lo: 0 } > U192 { hi: 0, lo: u128::MAX });
    }

    /// Points on the lattice `k 2^e` for small `k`, many of them coplanar, shifted by `off`.
    fn lattice(rng: &mut SplitMix64, e: i32, off: f64) -> Vec3 {
        let s = 2f64.powi(e);
        Vec3::from_fn(|_, _| off + (rng.next_u64() % 5) as f64 * s)
    }

    /// `[hull.kernel.exact.fixed]` the same sign as `robust` on random points, on lattice points
    /// (many coplanar), on points of a plane through large coordinates nudged by one unit in the
    /// last place, and on both sides of the frame's limit (where it answers None).
    #[test]
    fn agrees_with_robust() {
        let mut rng = SplitMix64::new(11);
        let (mut decided, mut on) = (0, 0);
        let mut check = |p: [Vec3; 4]| {
            if let Some(o) = orient3d_fixed(&p[0], &p[1], &p[2], &p[3]) {
                assert_eq!(o, by_robust(&p[0], &p[1], &p[2], &p[3]), "{p:?}");
                decided += 1;
                on += (o == Ordering::Equal) as usize;
            }
        };
        for _ in 0..20_000 {
            let r = |rng: &mut SplitMix64| Vec3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
            check([r(&mut rng), r(&mut rng), r(&mut rng), r(&mut rng)]);
            let e = -((rng.next_u64() % 40) as i32);
            let off = [0.0, 0.75, -3.0, 1024.5][(rng.next_u64() % 4) as usize];
            check([0, 1, 2, 3].map(|_| lattice(&mut rng, e, off)));
            // a tilted plane z = x/3 + y/7 through points near 1000, d nudged by an ulp
            let q = |rng: &mut SplitMix64| {
                let (x, y) = (1000.0 + rng.uniform(0.0, 1.0), 1000.0 + rng.uniform(0.0, 1.0));
                Vec3::new(x, y, x / 3.0 + y / 7.0)
            };
            let mut d = q(&mut rng);
            d[2] = Vec3::new(d[2], d[2].next_up(), d[2].next_down())[(rng.next_u64() % 3) as usize];
            check([q(&mut rng), q(&mut rng), q(&mut rng), d]);
            // huge coordinates k 2^e, e from 60 to 110 each: every last bit at least 2^8, a span
            // too wide for the quick frame and narrow enough for the exact bit ranges
            let huge =
                |rng: &mut SplitMix64| Vec3::from_fn(|_, _| (1 + rng.next_u64() % 7) as f64 * 2f64.powi(60 + (rng.next_u64() % 51) as i32));
            check([huge(&mut rng), huge(&mut rng), huge(&mut rng), huge(&mut rng)]);
        }
        // the frame's limit: 2^0 and 2^-60 span 61 bits (decided), 2^0 and 2^-61 span 62 (not)
        let t = |z: f64| {
            orient3d_fixed(&Vec3::new(0.0, 0.0, 0.0), &Vec3::new(1.0, 0.0, 0.0), &Vec3::new(0.0, 1.0, 0.0), &Vec3::new(0.5, 0.5, z))
        };
        assert_eq!(t(2f64.powi(-60)), Some(Ordering::Greater));
        assert_eq!(t(-(2f64.powi(-60))), Some(Ordering::Less));
        assert_eq!(t(0.0), Some(Ordering::Equal));
        assert_eq!(t(2f64.powi(-61)), None);
        // the largest values the frame takes: coordinates of magnitude 2^61 - 2^8 beside 1, in
        // units of 1 (61 bits), so differences near 2^62 and a determinant near 2^187
        let m = 2f64.powi(61) - 256.0;
        let big = [Vec3::new(m, -m, m), Vec3::new(-m, m, -m), Vec3::new(m, m, -m), Vec3::new(-m, -m, 1.0)];
        assert!(orient3d_fixed(&big[0], &big[1], &big[2], &big[3]).is_some());
        check(big);
        check([Vec3::new(m, m, m), Vec3::new(-m, m, m), Vec3::new(m, -m, m), Vec3::new(-m, -m, m - 256.0)]);
        check([Vec3::new(m, m, m), Vec3::new(-m, m, m), Vec3::new(m, -m, m), Vec3::new(1.0, 3.0, m)]);
        assert!(decided > 75_000 && on > 1_000, "{decided} decided, {on} on");
        assert_eq!(orient3d_fixed(&Vec3::zeros(), &Vec3::zeros(), &Vec3::zeros(), &Vec3::zeros()), Some(Ordering::Equal));
        assert_eq!(
            orient3d_fixed(&Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0), &Vec3::new(0.0, 1.0, 0.0), &Vec3::new(f64::NAN, 0.0, 1.0)),
            None
        );
        assert_eq!(
            orient3d_fixed(&Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0), &Vec3::new(0.0, f64::INFINITY, 0.0), &Vec3::new(0.0, 0.0, 1.0)),
            None
        );
    }
}
