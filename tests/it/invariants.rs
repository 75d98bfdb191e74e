//! The fuzz targets' helpers, each checked against values worked out by hand:
//! `[hull.validate]` `[hull.degenerate]` (`chalk::verify::invariants`).

use chalk::num::vec::Vec3;
use chalk::verify::invariants::{bytes_literal, degeneracy, points_from_bytes, points_literal, seed_from_bytes, ulps};

/// `[hull.validate]` the four decodings of fuzzer bytes, by the first byte mod 4.
#[test]
fn fuzzer_bytes_decode_four_ways() {
    assert!(points_from_bytes(&[]).is_empty());
    // 0: signed bytes, three a point; a partial point is dropped
    assert_eq!(points_from_bytes(&[4, 1, 255, 128, 7]), vec![Vec3::new(1.0, -1.0, -128.0)]);
    // 1: raw little-endian f64 bits
    let mut raw = vec![1u8];
    for x in [1.5f64, -0.0, f64::INFINITY] {
        raw.extend(x.to_le_bytes());
    }
    let p = points_from_bytes(&raw);
    assert_eq!(p.len(), 1);
    assert_eq!([p[0].x, p[0].y, p[0].z].map(f64::to_bits), [1.5f64.to_bits(), (-0.0f64).to_bits(), f64::INFINITY.to_bits()]);
    // 2: base point (byte % 6; 10 % 6 = 4 is (1, 1, 1)) moved by (signed byte % 8) ulps a coordinate
    let p = points_from_bytes(&[2, 1, 3, 255, 0, 10, 0, 0, 0]);
    assert_eq!(p, vec![Vec3::new(1.0f64.next_up().next_up().next_up(), 0.0f64.next_down(), 0.0), Vec3::new(1.0, 1.0, 1.0)]);
    // 3: 2^20 plus a signed byte times 2^-32, each value exact: one ulp of 2^20 above it and
    // two under (four of the binade below; the bits written out), and 256 distinct values in all
    assert_eq!(
        points_from_bytes(&[3, 1, 0, 254]),
        vec![Vec3::new(f64::from_bits(0x4130_0000_0000_0001), 1048576.0, f64::from_bits(0x412F_FFFF_FFFF_FFFC))]
    );
    let all: Vec<u8> = std::iter::once(3).chain((0..=255u8).flat_map(|b| [b, 0, 0])).collect();
    let mut xs: Vec<u64> = points_from_bytes(&all).iter().map(|p| p[0].to_bits()).collect();
    xs.sort_unstable();
    xs.dedup();
    assert_eq!(xs.len(), 256);
    assert_eq!(points_from_bytes(&[7, 1, 0, 254]), points_from_bytes(&[3, 1, 0, 254]));
}

/// `[hull.validate]` the shuffle seed is the polynomial hash `h = 31 h + b`, wrapping.
#[test]
fn the_shuffle_seed_is_a_polynomial_hash() {
    assert_eq!(seed_from_bytes(&[]), 0);
    assert_eq!(seed_from_bytes(&[1, 2, 3]), (31 + 2) * 31 + 3);
    let long = vec![255u8; 64];
    let want = long.iter().fold(0u64, |h, &b| h.wrapping_mul(31).wrapping_add(u64::from(b)));
    assert_eq!(seed_from_bytes(&long), want);
    assert_ne!(seed_from_bytes(&[1, 2]), seed_from_bytes(&[2, 1]));
}

/// `[hull.validate]` failing inputs print as paste-able Rust with the same values.
#[test]
fn failing_inputs_print_as_rust_literals() {
    let nan = f64::from_bits(0x7ff8_0000_0000_0001);
    assert_eq!(
        points_literal(&[Vec3::new(1.0, -0.0, 0.1), Vec3::new(f64::INFINITY, f64::NEG_INFINITY, nan)]),
        "&[Vec3::new(1.0, -0.0, 0.1), Vec3::new(f64::INFINITY, f64::NEG_INFINITY, f64::from_bits(0x7ff8000000000001))]"
    );
    assert_eq!(points_literal(&[]), "&[]");
    assert_eq!(bytes_literal(b"a\"\n\xff"), "b\"a\\\"\\n\\xff\"");
}

/// `[hull.validate]` `ulps(x, k)` steps k representable numbers up (k > 0) or down.
#[test]
fn ulps_steps_through_the_floats() {
    assert_eq!(ulps(1.0, 0), 1.0);
    assert_eq!(ulps(1.0, 1), 1.0 + f64::EPSILON);
    assert_eq!(ulps(1.0, -1), 1.0 - f64::EPSILON / 2.0);
    assert_eq!(ulps(0.0, -2), -2.0 * f64::from_bits(1));
    assert_eq!(ulps(ulps(0.5, 7), -7), 0.5);
}

/// `[hull.degenerate]` the independent account of why points have no hull.
#[test]
fn degeneracy_is_told_apart() {
    let o = Vec3::new(0.0, 0.0, 0.0);
    assert_eq!(degeneracy(&[]), None);
    assert_eq!(degeneracy(&[o, o, o]), Some("coincident"));
    assert_eq!(degeneracy(&[o, Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 2.0, 2.0), o]), Some("collinear"));
    assert_eq!(degeneracy(&[o, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(5.0, 7.0, 0.0)]), Some("coplanar"));
    assert_eq!(degeneracy(&[o, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1e-300)]), None);
    // a point off the line by one ulp is not collinear
    assert_eq!(degeneracy(&[o, Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 2.0, 2.0f64.next_up())]), Some("coplanar"));
}

/// `[hull.validate]` each kind of broken mesh is named by its property and described with its
/// counts (1-based ids): a tetrahedron with a face missing is open; two tetrahedra are closed
/// but have Euler characteristic 4; a face naming a missing vertex is a bad face; a point beyond
/// a face is outside; a mesh vertex that is no input point is named with it.
#[test]
fn each_violation_is_named_and_described() {
    use chalk::geom::{validate, validate_mesh};
    let pts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
    let tet: Vec<[u32; 3]> = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
    assert!(validate(&pts, &tet).is_empty());
    let names = |v: &[chalk::geom::Violation]| v.iter().map(|x| x.property()).collect::<Vec<_>>();
    let open = validate(&pts, &tet[..3]);
    assert_eq!(names(&open), ["not-manifold"]);
    let manifold = open[0].to_string();
    assert!(manifold.starts_with("not a closed oriented 2-manifold: 3 directed edges"), "{manifold}");
    // two tetrahedra: closed and oriented, but V - E + F = 8 - 12 + 8 = 4
    let mut two = pts.to_vec();
    two.extend(pts.iter().map(|p| Vec3::new(p[0] + 5.0, p[1], p[2])));
    let mut faces = tet.clone();
    faces.extend(tet.iter().map(|f| f.map(|i| i + 4)));
    let v = validate(&two, &faces);
    assert_eq!(names(&v)[0], "euler", "{:?}", names(&v));
    assert_eq!(v[0].to_string(), "Euler: V - E + F = 4, not 2");
    let mut bad = tet.clone();
    bad[3] = [0, 3, 7];
    let v = validate(&pts, &bad);
    assert_eq!(names(&v)[0], "bad-face");
    assert_eq!(v[0].to_string(), "bad face: 1 faces refer to a missing vertex or repeat one; first: face 4");
    // a vertex repeated in any two of the three places is a bad face too
    for (k, repeat) in [[1, 1, 2], [1, 2, 2], [2, 1, 2]].into_iter().enumerate() {
        let mut bad = tet.clone();
        bad[k] = repeat;
        let v = validate(&pts, &bad);
        assert_eq!(names(&v)[0], "bad-face", "{repeat:?}");
        assert!(v[0].to_string().ends_with(&format!("first: face {}", k + 1)), "{}", v[0]);
    }
    let mut outside = pts.to_vec();
    outside.push(Vec3::new(1.0, 1.0, 1.0));
    let v = validate(&outside, &tet);
    assert_eq!(names(&v), ["point-outside"]);
    // (1, 1, 1) is 2 / sqrt(3) above the face x + y + z = 1 (face 3), inside the other three
    match &v[0] {
        chalk::geom::Violation::PointOutside { point, face, distance, count } => {
            assert_eq!((*point, *face, *count), (4, 2, 1));
            assert!((distance - 2.0 / 3f64.sqrt()).abs() < 1e-15, "{distance}");
        }
        other => panic!("{other:?}"),
    }
    assert!(v[0].to_string().starts_with("point outside: 1 input points lie outside the mesh; worst: point 5 at "), "{}", v[0]);
    let v = validate_mesh(
        &pts,
        &[Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)],
        &tet,
    );
    assert_eq!(names(&v), ["vertex-not-input"]);
    assert_eq!(v[0].to_string(), "vertex not an input point: 1 mesh vertices; first: vertex 2 at (2e0, 0e0, 0e0)");
    // inside out: every edge is reflex; the far vertex is 1 m above its face for the five edges
    // of a right-angled face pair and 1/sqrt 3 m for the one under the slanted face, so the
    // deepest is a tie, reported as the first edge in (low, high) vertex order, (0, 1)
    let inside_out: Vec<[u32; 3]> = tet.iter().map(|f| [f[0], f[2], f[1]]).collect();
    let v = validate(&pts[..4], &inside_out);
    let reflex = v.iter().find(|x| x.property() == "reflex-edge").unwrap_or_else(|| panic!("{v:?}"));
    assert!(matches!(reflex, chalk::geom::Violation::Reflex { edge: (0, 1), distance, count: 6 } if *distance == 1.0), "{reflex:?}");
    // a point outside by 2^-540 over a tetrahedron 2^-560 high: every face's error term is
    // larger than the centroid's height, so the inner ball's radius is 0, and the point's
    // squared distance from the centroid underflows to 0 too; on the ball's sphere is not inside
    // it, so the point is still located, and found outside
    let (h, q) = (2f64.powi(-560), 2f64.powi(-540));
    let flat =
        [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, h), Vec3::new(0.25, 0.25, q)];
    let v = validate(&flat, &tet);
    assert!(matches!(v[..], [chalk::geom::Violation::PointOutside { point: 4, count: 1, .. }]), "{v:?}");
    // a face naming a vertex one past the mesh's list is a bad face, not a panic
    let verts = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
    let mut past = tet.clone();
    past[1][2] = 4;
    let v = validate_mesh(&pts, &verts, &past);
    assert_eq!(names(&v), ["bad-face"], "{v:?}");
    assert!(matches!(v[0], chalk::geom::Violation::BadFace { face: 1, count: 1 }), "{v:?}");
}

/// `[hull.validate]` the reported distance of a point outside is its height over the face's
/// plane whichever of the face's edges is the longest (the normal is formed from the two shorter
/// ones): the bottom face of a tetrahedron with a 4 m edge, its vertices in each of the three
/// rotations, and a point 0.5 m below it.
#[test]
fn the_distance_outside_does_not_depend_on_the_faces_rotation() {
    use chalk::geom::{Violation, validate};
    let pts =
        [Vec3::new(0.0, 0.0, 0.0), Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.2, -0.5)];
    for bottom in [[0, 2, 1], [2, 1, 0], [1, 0, 2]] {
        let faces = vec![bottom, [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let v = validate(&pts, &faces);
        match v.as_slice() {
            [Violation::PointOutside { point: 4, face: 0, distance, count: 1 }] => {
                assert!((distance - 0.5).abs() < 1e-15, "{bottom:?}: {distance}");
            }
            other => panic!("{bottom:?}: {other:?}"),
        }
    }
}

/// `[hull.kernel.float.everywhere]` `[hull.degenerate]`: four points off a plane by less than the
/// float determinant can see (the fourth is a rounded point of the plane of the other three):
/// the exact kernel builds their tetrahedron, the float kernel calls them coplanar, and the
/// float-against-exact invariant accepts that (the float kernel may miss a spread, never
/// invent one).
#[test]
fn a_float_coplanar_refusal_of_an_exact_tetrahedron_is_accepted() {
    use chalk::geom::{Exact, Float};
    use chalk::geom::{HullError, convex_hull};
    use chalk::verify::invariants::check_float_vs_exact;
    let mut g = chalk::num::rng::SplitMix64::new(11);
    let pts = (0..10_000)
        .find_map(|_| {
            let p: [Vec3; 3] = std::array::from_fn(|_| Vec3::from_fn(|_, _| g.uniform(-1.0, 1.0)));
            let (s, t) = (g.uniform(0.2, 0.4), g.uniform(0.2, 0.4));
            let d = Vec3::from_fn(|k, _| p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]));
            let pts = vec![p[0], p[1], p[2], d];
            (convex_hull::<Exact>(&pts).is_ok() && convex_hull::<Float>(&pts) == Err(HullError::Coplanar)).then_some(pts)
        })
        .expect("a rounded point of a plane that the float kernel calls coplanar");
    assert_eq!(check_float_vs_exact(&pts), Ok(0));
}
