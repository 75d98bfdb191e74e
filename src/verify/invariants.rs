//! The hull's invariants as functions (`[hull.validate]`, `[hull.canonical]`, `[hull.degenerate]`):
//! property tests, the fuzz targets in `fuzz/` and the replay of stored fuzz inputs in
//! `tests/it/fuzz_replay.rs` all call these, so a failure found one way is checked every way.

use std::collections::BTreeSet;

use crate::geom::{self, FormatError};
use crate::geom::{Exact, Float, Kernel, Orientation, collinear};
use crate::geom::{Hull, HullError, HullOptions, Repair, convex_hull, convex_hull_with};
use crate::geom::{Violation, validate};
use crate::num::vec::{Vec3, coord_key};

/// A broken invariant: what a property test, a fuzz target or the corpus replay reports.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InvariantError {
    /// The exact hull failed the checker.
    #[error("exact hull invalid: {0:?}")]
    ExactInvalid(Vec<Violation>),
    /// The exact hull refused the input for a reason the input does not have.
    #[error("unexpected error from the exact hull: {0}")]
    ExactUnexpected(HullError),
    /// The exact hull's degeneracy error disagrees with the independent [`degeneracy`] test.
    #[error("exact hull said {said}; the independent test says {independent:?}")]
    DegeneracyDisagrees {
        /// What the hull said (`coincident`, `collinear`, `coplanar`).
        said: &'static str,
        /// What [`degeneracy`] says.
        independent: Option<&'static str>,
    },
    /// A float hull the checker accepts has other vertices than the exact hull.
    #[error("float hull ({repair:?}) is valid but its vertex set differs from the exact hull's")]
    FloatVerticesDiffer {
        /// The float hull's repair option.
        repair: Repair,
    },
    /// The exact hull refused input (not as degenerate) that the float hull built a hull of.
    #[error("exact refused the input ({0}) but float built a hull")]
    FloatBuiltRefused(HullError),
    /// The float hull failed with an error other than `Inconsistent` or a degeneracy.
    #[error("float failed with an unexpected error: {0}")]
    FloatUnexpected(HullError),
    /// The exact hull of the shuffled points failed.
    #[error("the shuffled points gave no hull: {0}")]
    ShuffledNoHull(HullError),
    /// The exact canonical hull changed with the input order.
    #[error("canonical faces differ after shuffling: {original} vs {shuffled} faces")]
    OrderDependent {
        /// Faces of the hull of the points as given.
        original: usize,
        /// Faces of the hull of the shuffled points.
        shuffled: usize,
    },
    /// Accepted points, written back, parse to other values.
    #[error("points written back parse to different values")]
    RoundTripDiffers,
    /// Accepted points, written back, do not parse.
    #[error("points written back do not parse: {0}")]
    RoundTripUnparsed(FormatError),
}

/// Points from fuzzer bytes. The first byte picks a decoding, biased to degenerate input:
/// 0: coordinates from single bytes as small integers (many coplanar and collinear points,
/// duplicates); 1: raw f64 bits (anything, NaN included); 2: a few base points plus k-ulp
/// perturbations; 3: 2^20 plus a signed byte times 2^-32, the ulp of 2^20 (a large offset,
/// features of 1 to 255 such steps; each value exact).
pub fn points_from_bytes(data: &[u8]) -> Vec<Vec3> {
    let Some((&mode, rest)) = data.split_first() else { return Vec::new() };
    match mode % 4 {
        0 => rest.chunks_exact(3).map(|c| Vec3::new(c[0] as i8 as f64, c[1] as i8 as f64, c[2] as i8 as f64)).collect(),
        1 => rest
            .chunks_exact(24)
            .map(|c| Vec3::from_fn(|k, _| f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().expect("8 bytes"))))
            .collect(),
        2 => {
            let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.5, 0.25, 0.125]];
            rest.chunks_exact(4)
                .map(|c| {
                    let b = base[c[0] as usize % base.len()];
                    Vec3::from_fn(|k, _| ulps(b[k], c[k + 1] as i8 as i64 % 8))
                })
                .collect()
        }
        _ => rest.chunks_exact(3).map(|c| Vec3::from_fn(|k, _| 1048576.0 + (c[k] as i8 as f64) * 2f64.powi(-32))).collect(),
    }
}

/// The `hull_order` fuzz target's shuffle seed for the input `data` (a polynomial hash of the
/// bytes), so the target and the replay of its corpus shuffle alike.
pub fn seed_from_bytes(data: &[u8]) -> u64 {
    data.iter().fold(0u64, |h, &b| h.wrapping_mul(31).wrapping_add(b as u64))
}

/// `points` as a Rust expression with exactly these values, to paste from a failure message
/// into a regression test: `&[Vec3::new(x, y, z), ...]` with shortest round-trip decimals (`-0.0` kept),
/// infinities as `f64::INFINITY` and `f64::NEG_INFINITY`, a NaN as `f64::from_bits(0x...)`
/// (its payload kept).
pub fn points_literal(points: &[Vec3]) -> String {
    let num = |c: f64| {
        if c.is_nan() {
            format!("f64::from_bits({:#018x})", c.to_bits())
        } else if c.is_infinite() {
            (if c > 0.0 { "f64::INFINITY" } else { "f64::NEG_INFINITY" }).to_string()
        } else {
            format!("{c:?}")
        }
    };
    let rows: Vec<String> = points.iter().map(|p| format!("Vec3::new({}, {}, {})", num(p[0]), num(p[1]), num(p[2]))).collect();
    format!("&[{}]", rows.join(", "))
}

/// `data` as a Rust byte-string literal (`b"..."`, non-printable bytes as `\xNN`), to paste
/// from a failure message into a regression test.
pub fn bytes_literal(data: &[u8]) -> String {
    format!("b\"{}\"", data.escape_ascii())
}

/// `x` moved by `k` units in the last place.
pub fn ulps(x: f64, k: i64) -> f64 {
    let mut y = x;
    for _ in 0..k.unsigned_abs() {
        y = if k > 0 { y.next_up() } else { y.next_down() };
    }
    y
}

/// An independent account of why `points` have no hull, or None if they span 3-D. Brute force
/// over the points with exact predicates (not the hull's code path).
pub fn degeneracy(points: &[Vec3]) -> Option<&'static str> {
    let a = points.first()?;
    let Some(b) = points.iter().find(|p| *p != a) else { return Some("coincident") };
    let Some(c) = points.iter().find(|p| !collinear(a, b, p)) else { return Some("collinear") };
    if points.iter().all(|d| Exact::orient(a, b, c, d) == Orientation::On) { Some("coplanar") } else { None }
}

/// Exact hull invariants: a valid hull by the checker, or a degenerate-input error that the
/// independent [`degeneracy`] test agrees with. Input outside `[hull.input.range]` must be
/// refused, never mis-hulled.
pub fn check_exact(points: &[Vec3]) -> Result<(), InvariantError> {
    judge_exact(points, convex_hull::<Exact>(points))
}

/// The verdict of [`check_exact`] on a hull's `result` for `points` (the exact hull's there; a
/// forged result in the tests, so that each way of failing is seen to fail).
fn judge_exact(points: &[Vec3], result: Result<Hull, HullError>) -> Result<(), InvariantError> {
    match result {
        Ok(h) => {
            let v = validate(points, &h.faces);
            if v.is_empty() { Ok(()) } else { Err(InvariantError::ExactInvalid(v)) }
        }
        Err(HullError::NonFinite { index }) if points[index].iter().any(|c| !c.is_finite()) => Ok(()),
        Err(HullError::OutOfRange { index, value }) if points[index].iter().any(|&c| c == value) => Ok(()),
        Err(HullError::TooFewPoints(n)) if n < 4 => Ok(()),
        Err(e) => {
            let expected = match e {
                HullError::Coincident => "coincident",
                HullError::Collinear => "collinear",
                HullError::Coplanar => "coplanar",
                _ => return Err(InvariantError::ExactUnexpected(e)),
            };
            match degeneracy(points) {
                Some(d) if d == expected => Ok(()),
                independent => Err(InvariantError::DegeneracyDisagrees { said: expected, independent }),
            }
        }
    }
}

/// Vertex coordinates of a face list (as [`coord_key`]s: -0 as +0).
fn vertex_coords(points: &[Vec3], faces: &[[u32; 3]]) -> BTreeSet<[u64; 3]> {
    faces.iter().flatten().map(|&v| coord_key(&points[v as usize])).collect()
}

/// Face list as coordinate triples, each rotated to start at its smallest, sorted.
fn face_coords(points: &[Vec3], faces: &[[u32; 3]]) -> Vec<[[u64; 3]; 3]> {
    let mut out: Vec<[[u64; 3]; 3]> = faces
        .iter()
        .map(|f| {
            let t = f.map(|v| coord_key(&points[v as usize]));
            let k = (0..3).min_by_key(|&i| t[i]).expect("3");
            [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect();
    out.sort_unstable();
    out
}

/// Float hull against exact: the float hull (with and without the paper's repairs) either
/// fails with a reported `Inconsistent` error, or the checker reports its defects, or it is
/// valid and has exactly the exact hull's vertex set. Never a panic. Ok: the repairs the
/// paper's pass fired (0 when its float hull failed).
pub fn check_float_vs_exact(points: &[Vec3]) -> Result<usize, InvariantError> {
    let exact = convex_hull::<Exact>(points);
    let mut fired = 0;
    for repair in [Repair::None, Repair::Paper] {
        let fl = convex_hull_with::<Float>(points, &HullOptions { repair, ..HullOptions::default() });
        fired = judge_float(points, &exact, fl, repair)?.unwrap_or(fired);
    }
    Ok(fired)
}

/// The verdict of [`check_float_vs_exact`] on one float result `float` (built with `repair`)
/// beside the `exact` one for `points` (the hulls' there; forged results in the tests, so that
/// each way of failing is seen to fail). Ok: the repairs the float hull fired, if it built one.
fn judge_float(
    points: &[Vec3],
    exact: &Result<Hull, HullError>,
    float: Result<Hull, HullError>,
    repair: Repair,
) -> Result<Option<usize>, InvariantError> {
    let degenerate = |e: &HullError| matches!(e, HullError::Coplanar | HullError::Collinear | HullError::Coincident);
    match (exact, float) {
        (_, Err(HullError::Inconsistent { .. })) => Ok(None),
        (Ok(e), Ok(f)) => {
            if validate(points, &f.faces).is_empty() && vertex_coords(points, &e.faces) != vertex_coords(points, &f.faces) {
                return Err(InvariantError::FloatVerticesDiffer { repair });
            }
            Ok(Some(f.repairs.fired()))
        }
        (Err(e), Ok(_)) if !degenerate(e) => Err(InvariantError::FloatBuiltRefused(e.clone())),
        (Err(_), Ok(_)) => Ok(None), // the float kernel may see a spread where there is none
        (Ok(_), Err(f)) if !matches!(f, HullError::Coplanar | HullError::Collinear) => Err(InvariantError::FloatUnexpected(f)),
        (Ok(_), Err(_)) => Ok(None),  // the float kernel may see flat what is not
        (Err(_), Err(_)) => Ok(None), // both refuse, whichever degeneracy each names
    }
}

/// Insertion-order invariance: the exact canonical hull of `points` and of the same points in
/// another order (a permutation drawn from `seed`) have the same faces, as coordinates.
pub fn check_order_invariance(points: &[Vec3], seed: u64) -> Result<(), InvariantError> {
    let Ok(a) = convex_hull::<Exact>(points) else { return Ok(()) };
    let mut perm: Vec<usize> = (0..points.len()).collect();
    let mut g = crate::num::rng::SplitMix64::new(seed);
    for i in (1..perm.len()).rev() {
        let j = (g.next_u64() % (i as u64 + 1)) as usize;
        perm.swap(i, j);
    }
    let shuffled: Vec<Vec3> = perm.iter().map(|&i| points[i]).collect();
    let b = convex_hull::<Exact>(&shuffled).map_err(InvariantError::ShuffledNoHull)?;
    if face_coords(points, &a.faces) == face_coords(&shuffled, &b.faces) {
        Ok(())
    } else {
        Err(InvariantError::OrderDependent { original: a.faces.len(), shuffled: b.faces.len() })
    }
}

/// The point parser never panics; whatever it accepts, written back as shortest round-trip
/// decimals, parses to the same values.
pub fn check_parser(data: &[u8]) -> Result<(), InvariantError> {
    let Ok(text) = std::str::from_utf8(data) else { return Ok(()) };
    let _ = geom::parse_mesh(text);
    let Ok(pts) = geom::parse_points(text) else { return Ok(()) };
    let mut again = String::new();
    for p in &pts {
        again.push_str(&format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]));
    }
    match geom::parse_points(&again) {
        Ok(q) if q.iter().zip(&pts).all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)) && q.len() == pts.len() => Ok(()),
        Ok(_) => Err(InvariantError::RoundTripDiffers),
        Err(e) => Err(InvariantError::RoundTripUnparsed(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ulps` moves up for positive k, down for negative, not at all for 0.
    #[test]
    fn ulps_moves_by_whole_units_in_the_last_place() {
        assert_eq!(ulps(1.0, 2), 1.0f64.next_up().next_up());
        assert_eq!(ulps(1.0, -1), 1.0f64.next_down());
        assert_eq!(ulps(-0.5, 1), (-0.5f64).next_up());
        assert_eq!(ulps(3.0, 0), 3.0);
    }

    /// `[hull.validate]` `[hull.degenerate]` `[hull.input.range]` the exact invariant fails each
    /// wrong result a hull could give: a mesh that is not the hull, an error about a point
    /// that has no such coordinate, too few points for 4 or more, a degeneracy the points do
    /// not have, an error the exact kernel never gives; and it accepts each right one.
    #[test]
    fn the_exact_invariant_fails_every_wrong_result() {
        let tet = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        let judge = |p: &[Vec3], r: Result<Hull, HullError>| judge_exact(p, r);
        let good = convex_hull::<Exact>(&tet).unwrap();
        assert!(judge(&tet, Ok(good.clone())).is_ok());
        let mut five = tet.to_vec();
        five.push(Vec3::new(2.0, 2.0, 2.0));
        assert!(matches!(judge(&five, Ok(good)), Err(InvariantError::ExactInvalid(_))));
        let unexpected = |r: Result<(), InvariantError>| matches!(r, Err(InvariantError::ExactUnexpected(_)));
        assert!(unexpected(judge(&tet, Err(HullError::NonFinite { index: 2 }))));
        let mut nan = tet;
        nan[2][1] = f64::NAN;
        assert!(judge(&nan, Err(HullError::NonFinite { index: 2 })).is_ok());
        assert!(unexpected(judge(&nan, Err(HullError::NonFinite { index: 1 }))));
        let mut big = tet;
        big[3][0] = 1e300;
        assert!(judge(&big, Err(HullError::OutOfRange { index: 3, value: 1e300 })).is_ok());
        assert!(unexpected(judge(&big, Err(HullError::OutOfRange { index: 3, value: 1e299 }))));
        assert!(unexpected(judge(&big, Err(HullError::OutOfRange { index: 2, value: 1e300 }))));
        assert!(judge(&tet[..3], Err(HullError::TooFewPoints(3))).is_ok());
        assert!(unexpected(judge(&tet, Err(HullError::TooFewPoints(4)))));
        let flat = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0)];
        assert!(judge(&flat, Err(HullError::Coplanar)).is_ok());
        let disagrees = |r, said| matches!(r, Err(InvariantError::DegeneracyDisagrees { said: s, .. }) if s == said);
        assert!(disagrees(judge(&flat, Err(HullError::Collinear)), "collinear"));
        assert!(disagrees(judge(&tet, Err(HullError::Coplanar)), "coplanar"));
        assert!(disagrees(judge(&tet, Err(HullError::Coincident)), "coincident"));
        assert!(unexpected(judge(&tet, Err(HullError::Inconsistent { point: 3, visible: 1, silhouette: 2 }))));
        assert!(unexpected(judge(&tet, Err(HullError::TooManyPoints(4)))));
    }

    /// `[hull.validate]` `[hull.degenerate]` the float-against-exact invariant fails each wrong
    /// pair a float hull could give beside the exact one: a valid hull with other vertices, a
    /// hull of input the exact hull refused for a reason other than a degeneracy, an error other
    /// than `Inconsistent` or flatness where the exact hull built one; and it accepts the rest,
    /// giving the repairs of the hulls it accepts.
    #[test]
    fn the_float_invariant_fails_every_wrong_pair() {
        // a tetrahedron and the middle of its edge from corner 0 to corner 1, which the exact
        // hull leaves out
        let tet = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.5, 0.0, 0.0),
        ];
        let exact = convex_hull::<Exact>(&tet);
        let good = exact.clone().unwrap();
        assert_eq!(vertex_coords(&tet, &good.faces).len(), 4);
        let judge = |e: &Result<Hull, HullError>, f, r| judge_float(&tet, e, f, r);
        let mut repaired = good.clone();
        repaired.repairs.holes_filled = 2;
        repaired.repairs.clusters_dropped = 1;
        assert_eq!(judge(&exact, Ok(repaired), Repair::Paper), Ok(Some(3)));
        assert_eq!(judge(&exact, Ok(good.clone()), Repair::None), Ok(Some(0)));
        // a valid hull with other vertices: the two faces on the edge 0-1 split at its middle
        let mut other = good.clone();
        other.faces = good
            .faces
            .iter()
            .flat_map(|&f| match (0..3).find(|&i| [f[i], f[(i + 1) % 3]] == [0, 1] || [f[i], f[(i + 1) % 3]] == [1, 0]) {
                Some(i) => vec![[f[i], 4, f[(i + 2) % 3]], [4, f[(i + 1) % 3], f[(i + 2) % 3]]],
                None => vec![f],
            })
            .collect();
        assert_eq!((other.faces.len(), validate(&tet, &other.faces)), (6, vec![]));
        let differ = judge(&exact, Ok(other), Repair::Paper);
        assert_eq!(differ, Err(InvariantError::FloatVerticesDiffer { repair: Repair::Paper }));
        // an invalid float hull (a face missing) is the checker's to report, not this invariant's
        let mut holed = good.clone();
        holed.faces.pop();
        assert_eq!(judge(&exact, Ok(holed), Repair::None), Ok(Some(0)));
        let inconsistent = || Err(HullError::Inconsistent { point: 4, visible: 1, silhouette: 2 });
        assert_eq!(judge(&exact, inconsistent(), Repair::Paper), Ok(None));
        assert_eq!(judge(&Err(HullError::Coplanar), inconsistent(), Repair::Paper), Ok(None));
        for d in [HullError::Coplanar, HullError::Collinear, HullError::Coincident] {
            assert_eq!(judge(&Err(d.clone()), Ok(good.clone()), Repair::None), Ok(None), "{d}");
            assert_eq!(judge(&Err(d.clone()), Err(HullError::Coplanar), Repair::None), Ok(None), "{d}");
        }
        for refused in [HullError::TooFewPoints(3), HullError::NonFinite { index: 1 }, HullError::TooManyPoints(5)] {
            let r = judge(&Err(refused.clone()), Ok(good.clone()), Repair::None);
            assert_eq!(r, Err(InvariantError::FloatBuiltRefused(refused)));
        }
        for flat in [HullError::Coplanar, HullError::Collinear] {
            assert_eq!(judge(&exact, Err(flat.clone()), Repair::None), Ok(None), "{flat}");
        }
        for wrong in [HullError::Coincident, HullError::TooFewPoints(3), HullError::NonFinite { index: 0 }] {
            assert_eq!(judge(&exact, Err(wrong.clone()), Repair::None), Err(InvariantError::FloatUnexpected(wrong)));
        }
        // on real points the float hull of this tetrahedron agrees and fires nothing
        assert_eq!(check_float_vs_exact(&tet), Ok(0));
    }

    /// The float-against-exact invariant compares vertex sets by coordinates: the points the faces
    /// use (each once, unused points left out, -0 as +0), and faces as coordinate triples rotated
    /// to start at their smallest corner, sorted, so that the same surface over points listed
    /// in another order compares equal.
    #[test]
    fn vertex_and_face_coordinates() {
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(-0.0, 0.0, 1.0),
            Vec3::new(9.0, 9.0, 9.0),
        ];
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let v = vertex_coords(&p, &faces);
        assert_eq!(v.len(), 4);
        assert!(v.contains(&coord_key(&Vec3::new(0.0, 0.0, 1.0))) && !v.contains(&coord_key(&p[4])));
        // the same tetrahedron over the points in reverse order, its faces listed backwards and
        // each starting at another corner
        let q: Vec<Vec3> = p.iter().rev().copied().collect();
        let re = |f: [u32; 3]| f.map(|i| 4 - i);
        let faces_q: Vec<[u32; 3]> = faces.iter().rev().map(|&f| re([f[1], f[2], f[0]])).collect();
        assert_eq!(vertex_coords(&q, &faces_q), v);
        assert_eq!(face_coords(&q, &faces_q), face_coords(&p, &faces));
        // turned the other way round, a face is another face
        let flipped: Vec<[u32; 3]> = faces.iter().map(|f| [f[0], f[2], f[1]]).collect();
        assert_ne!(face_coords(&p, &flipped), face_coords(&p, &faces));
    }
}
