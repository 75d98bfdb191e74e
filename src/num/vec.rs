//! The one vector type of the crate and its operations, each with a fixed evaluation order.
//!
//! Clause `[num.arith]`: every dot product is `(a.x*b.x + a.y*b.y) + a.z*b.z`, evaluated left to
//! right in IEEE-754 binary64 with round-to-nearest-even and no fused multiply-add; a norm is the
//! correctly rounded `sqrt` of that dot product; the cross product is
//! `[a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0]` (each product rounded, then the difference);
//! vector sums, differences and scalings are component-wise (nalgebra's operators). Written out
//! here (rather than using `nalgebra`'s `dot`, `norm` or `cross`, which `clippy.toml` forbids)
//! so that the order is stated and another implementation can reproduce our numbers bit for bit.
//!
//! The model (world positions, velocities, forces), the hull (its points) and the pictures all
//! use [`Vec3`]; plain `[f64; 3]` arrays appear only in the formats that go in and out (scene
//! keys, trace records), converted at that edge with `Vec3::from` and `<[f64; 3]>::from`.
//! Every caller of these functions gets the same bits, so a rounding-level change to one of them
//! changes the model, the hull's float rankings, the prefilter's margins and the checker's
//! reported distances together; never rewrite one in another order.

/// A 3-vector of `f64` (metres, newtons, m/s... the unit is the caller's).
pub type Vec3 = nalgebra::Vector3<f64>;

/// `[num.arith]` the cross product `a x b` in the stated order.
#[inline]
pub fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    Vec3::new(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x)
}

/// The lexicographic order of two points: by x, then y, then z (`None` if a coordinate is NaN).
/// nalgebra's own `PartialOrd` on vectors is the component-wise partial order (`None` for
/// `(0, 1)` against `(1, 0)`), not this one; points are never compared with it.
#[inline]
pub fn lex_cmp(a: &Vec3, b: &Vec3) -> Option<std::cmp::Ordering> {
    use std::cmp::Ordering::Equal;
    match a.x.partial_cmp(&b.x)? {
        Equal => match a.y.partial_cmp(&b.y)? {
            Equal => a.z.partial_cmp(&b.z),
            o => Some(o),
        },
        o => Some(o),
    }
}

/// A point's coordinates as a hashable key that is equal exactly when the coordinates compare
/// equal as numbers: the bit patterns of `c + 0.0`. Adding `+0.0` folds `-0.0` into `+0.0`
/// (`-0.0 + 0.0 = +0.0` under round-to-nearest) and leaves every other value unchanged, so the
/// points `(0, 1, 2)` and `(-0, 1, 2)`, which are the same point, get the same key. Callers
/// never pass NaN (`[hull.input.range]` refuses it), for which bit equality and `==` differ.
#[inline]
pub fn coord_key(p: &Vec3) -> [u64; 3] {
    [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()]
}

/// `[num.arith]` dot product in the stated order.
#[inline]
pub fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `[num.arith]` Euclidean norm: `sqrt(dot(a, a))`.
#[inline]
pub fn norm(a: &Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// `[num.unit]` the unit vector of `a`, or the zero vector when `|a| = 0`.
/// Each component is divided by the norm (not multiplied by its reciprocal).
#[inline]
pub fn unit_or_zero(a: &Vec3) -> Vec3 {
    let n = norm(a);
    if n > 0.0 { Vec3::new(a.x / n, a.y / n, a.z / n) } else { Vec3::zeros() }
}

/// `true` when all three components are finite.
#[inline]
pub fn is_finite(a: &Vec3) -> bool {
    a.x.is_finite() && a.y.is_finite() && a.z.is_finite()
}

/// `[place.basis]` an orthonormal right-handed basis `(e1, e2)` completing the unit vector `d`
/// to `(e1, e2, d)`. The construction is Duff et al., "Building an Orthonormal Basis, Revisited"
/// (JCGT 2017), listing 3: no trigonometry, no branch but the sign of `d.z`, so it is
/// reproducible bit for bit. `d` must be a unit vector.
pub fn orthonormal_basis(d: &Vec3) -> (Vec3, Vec3) {
    let sign = if d.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + d.z);
    let b = d.x * d.y * a;
    let e1 = Vec3::new(1.0 + sign * d.x * d.x * a, sign * b, -sign * d.x);
    let e2 = Vec3::new(b, sign + d.y * d.y * a, -d.y);
    (e1, e2)
}

/// `x*e1 + y*e2 + z*e3` summed in that order: the map from a local frame to world offsets.
#[inline]
pub fn combine(e1: &Vec3, e2: &Vec3, e3: &Vec3, local: &Vec3) -> Vec3 {
    Vec3::new(
        e1.x * local.x + e2.x * local.y + e3.x * local.z,
        e1.y * local.x + e2.y * local.y + e3.y * local.z,
        e1.z * local.x + e2.z * local.y + e3.z * local.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal_and_right_handed() {
        for d in [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -1.0),
            unit_or_zero(&Vec3::new(1.0, 2.0, 3.0)),
            unit_or_zero(&Vec3::new(-1.0, 0.5, -0.1)),
            Vec3::new(1.0, 0.0, 0.0),
        ] {
            let (e1, e2) = orthonormal_basis(&d);
            approx::assert_abs_diff_eq!(dot(&e1, &e2), 0.0, epsilon = 1e-15);
            approx::assert_abs_diff_eq!(dot(&e1, &d), 0.0, epsilon = 1e-15);
            approx::assert_abs_diff_eq!(norm(&e1), 1.0, epsilon = 1e-15);
            approx::assert_abs_diff_eq!(norm(&e2), 1.0, epsilon = 1e-15);
            let c = cross(&e1, &e2);
            approx::assert_abs_diff_eq!(dot(&c, &d), 1.0, epsilon = 1e-15);
        }
    }

    /// `[num.arith]`: the stated order, checked on values where another order would round
    /// differently.
    #[test]
    fn stated_order() {
        // (1e16 + 1) + -1e16 rounds to 0 (1e16 + 1 is not representable); 1 + (1e16 - 1e16) = 1
        assert_eq!(dot(&Vec3::new(1e16, 1.0, -1e16), &Vec3::new(1.0, 1.0, 1.0)), 0.0);
        assert_eq!(cross(&Vec3::new(1.0, 0.0, 0.0), &Vec3::new(0.0, 1.0, 0.0)), Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(cross(&Vec3::new(1.0, 2.0, 3.0), &Vec3::new(4.0, 5.0, 6.0)), Vec3::new(-3.0, 6.0, -3.0));
        assert_eq!(Vec3::new(1.0, 2.0, 3.0) - Vec3::new(0.5, 0.5, 0.5), Vec3::new(0.5, 1.5, 2.5));
        assert_eq!(norm(&Vec3::new(3.0, 4.0, 12.0)), 13.0);
    }

    /// `-0.0` and `+0.0` are one coordinate; other values keep their bits.
    #[test]
    fn coord_key_folds_negative_zero() {
        let v = Vec3::new;
        assert_eq!(coord_key(&v(-0.0, 1.0, -2.5)), coord_key(&v(0.0, 1.0, -2.5)));
        assert_eq!(coord_key(&v(-0.0, 0.0, 0.0)), [0, 0, 0]);
        assert_ne!(coord_key(&v(1.0, 0.0, 0.0)), coord_key(&v(1.0f64.next_up(), 0.0, 0.0)));
        assert_eq!(coord_key(&v(-1.5, 7.0, 1e-300)), [(-1.5f64).to_bits(), 7.0f64.to_bits(), 1e-300f64.to_bits()]);
    }

    /// Points compare lexicographically (x, then y, then z), not component-wise.
    #[test]
    fn points_compare_lexicographically() {
        use std::cmp::Ordering::{Equal, Greater, Less};
        let v = Vec3::new;
        assert_eq!(lex_cmp(&v(0.0, 1.0, 0.0), &v(1.0, 0.0, 0.0)), Some(Less));
        assert_eq!(lex_cmp(&v(1.0, 0.0, 5.0), &v(1.0, 0.5, -5.0)), Some(Less));
        assert_eq!(lex_cmp(&v(1.0, 2.0, 3.0), &v(1.0, 2.0, 2.0)), Some(Greater));
        assert_eq!(lex_cmp(&v(-0.0, 2.0, 3.0), &v(0.0, 2.0, 3.0)), Some(Equal));
        assert_eq!(lex_cmp(&v(f64::NAN, 0.0, 0.0), &v(0.0, 0.0, 0.0)), None);
    }

    #[test]
    fn unit_of_zero_is_zero() {
        assert_eq!(unit_or_zero(&Vec3::zeros()), Vec3::zeros());
    }
}
