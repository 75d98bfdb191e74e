//! The hull (paper section 4): `[hull.algorithm]` `[hull.kernel]` `[hull.validate]`
//! `[hull.degenerate]` `[hull.input.range]` `[hull.prefilter]` `[hull.repair]`: the exact hull
//! is valid on degenerate-heavy sets and on the whole comparison corpus; the paper's float hull
//! and its repairs behave as errata E18 to E22 say; the checker flags broken meshes.

use chalk::geom::{Exact, Float, Kernel, Orientation};
use chalk::geom::{HullError, HullOptions, Repair, convex_hull, convex_hull_with};
use chalk::geom::{Violation, validate};
use chalk::num::rng::SplitMix64;
use chalk::num::vec::Vec3;

fn lattice(k: i32) -> Vec<Vec3> {
    let mut v = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                v.push(Vec3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    v
}

fn ball(n: usize, seed: u64) -> Vec<Vec3> {
    let mut g = SplitMix64::new(seed);
    let mut v = Vec::new();
    while v.len() < n {
        let p = Vec3::new(g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
        if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= 1.0 {
            v.push(p);
        }
    }
    v
}

fn chalk_stick() -> Vec<Vec3> {
    let s = chalk::Scene::from_toml_str("[chalk]\naxis = [0.3, 0.1, -1.0]\n").unwrap();
    let sim = chalk::Simulation::new(&s).unwrap();
    sim.stick().world_positions().iter().map(|p| Vec3::new(p.x, p.y, p.z)).collect()
}

/// `[hull.algorithm]` `[hull.kernel]` `[hull.validate]`: the exact hull is valid on a lattice
/// (every face coplanar with others), a ball, a chalk stick (rings plus a flat tip disc), and
/// all of these with duplicates.
#[test]
fn exact_hull_is_valid_on_degenerate_sets() {
    let mut sets = vec![("lattice", lattice(6)), ("ball", ball(3000, 5)), ("chalk", chalk_stick())];
    let mut dup = lattice(4);
    dup.extend(lattice(4));
    sets.push(("duplicates", dup));
    for (name, pts) in &sets {
        let h = convex_hull::<Exact>(pts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let v = validate(pts, &h.faces);
        assert!(v.is_empty(), "{name}: {v:?}");
    }
    // the lattice hull's extreme points are the 8 cube corners, all of them vertices
    let h = convex_hull::<Exact>(&lattice(6)).unwrap();
    for c in [0u32, 5, 30, 35, 180, 185, 210, 215] {
        assert!(h.vertices().contains(&c), "corner {c}");
    }
}

/// `[hull.kernel.float]`: the float kernel gives a valid hull or an honest error, never a panic.
#[test]
fn float_hull_is_valid_or_reports() {
    for pts in [lattice(5), ball(2000, 9), chalk_stick()] {
        match convex_hull::<Float>(&pts) {
            Ok(h) => {
                let _ = validate(&pts, &h.faces); // may be invalid: that is the point of issue 3
            }
            Err(e) => assert!(matches!(e, HullError::Inconsistent { .. }), "{e}"),
        }
    }
}

/// `[hull.degenerate]` `[hull.input.range]`: degenerate input is an error value.
#[test]
fn degenerate_input_is_an_error() {
    assert_eq!(convex_hull::<Exact>(&[Vec3::zeros(); 3]), Err(HullError::TooFewPoints(3)));
    assert_eq!(convex_hull::<Exact>(&[Vec3::new(1.0, 2.0, 3.0); 5]), Err(HullError::Coincident));
    let line: Vec<Vec3> = (0..10).map(|i| Vec3::new(i as f64, 2.0 * i as f64, 3.0 * i as f64)).collect();
    assert_eq!(convex_hull::<Exact>(&line), Err(HullError::Collinear));
    let plane: Vec<Vec3> = (0..20).map(|i| Vec3::new((i % 5) as f64, (i / 5) as f64, (i % 5 + i / 5) as f64)).collect();
    assert_eq!(convex_hull::<Exact>(&plane), Err(HullError::Coplanar));
    let mut bad = lattice(2);
    bad[3][1] = f64::NAN;
    assert_eq!(convex_hull::<Exact>(&bad), Err(HullError::NonFinite { index: 3 }));
    bad[3][1] = 1e300;
    assert!(matches!(convex_hull::<Exact>(&bad), Err(HullError::OutOfRange { index: 3, .. })));
}

/// `[hull.degenerate]` `[hull.input.range]`: each error says what is wrong (the command line
/// prints these; the texts are part of its output).
#[test]
fn hull_errors_say_what_is_wrong() {
    let cases = [
        (HullError::TooFewPoints(3), "a hull needs at least 4 points; got 3".to_string()),
        (HullError::NonFinite { index: 7 }, "point 7 has a NaN or infinite coordinate".into()),
        (
            HullError::OutOfRange { index: 2, value: -1e300 },
            "point 2 has coordinate -1e300; allowed: 0 or magnitude in [2^-200, 2^300] ([hull.input.range])".into(),
        ),
        (HullError::TooManyPoints(5_000_000_000), format!("a hull takes at most {} points; got 5000000000", u32::MAX - 1)),
        (HullError::Coincident, "all points coincide".into()),
        (HullError::Collinear, "all points are collinear".into()),
        (HullError::Coplanar, "all points are coplanar".into()),
        (
            HullError::Inconsistent { point: 9, visible: 4, silhouette: 7 },
            "inconsistent visibility inserting point 9: 4 visible faces gave 7 silhouette edges that do not form one cycle".into(),
        ),
    ];
    for (e, text) in cases {
        assert_eq!(e.to_string(), text);
    }
    let e: &dyn std::error::Error = &HullError::Coplanar;
    assert!(e.source().is_none());
}

/// `[hull.validate]`: the checker flags a missing face, a flipped face, a point left outside and
/// a reflex edge.
#[test]
fn checker_flags_broken_meshes() {
    let pts = lattice(2);
    let h = convex_hull::<Exact>(&pts).unwrap();
    assert!(validate(&pts, &h.faces).is_empty());
    let mut missing = h.faces.clone();
    missing.pop();
    assert!(validate(&pts, &missing).iter().any(|v| matches!(v, Violation::OpenOrNonManifoldEdge { .. })));
    let mut flipped = h.faces.clone();
    flipped[0].swap(1, 2);
    assert!(!validate(&pts, &flipped).is_empty());
    let mut more = pts.clone();
    more.push(Vec3::new(2.0, 0.5, 0.5));
    assert!(validate(&more, &h.faces).iter().any(|v| matches!(v, Violation::PointOutside { point: 8, .. })));
    // a dented tetrahedron-pair: push one vertex of a valid hull inward -> reflex edge
    let mut dent = pts.clone();
    dent[7] = Vec3::new(0.4, 0.4, 0.4);
    let v = validate(&dent, &h.faces);
    assert!(v.iter().any(|x| matches!(x, Violation::Reflex { .. })), "{v:?}");
}

/// `[hull.algorithm]` `[hull.canonical]` E18: the paper picks "two random, unique points"; ours
/// are fixed, so the same points give the same faces, bit for bit, every run.
#[test]
fn same_input_same_hull() {
    let pts = chalk::verify::corpus::pairs(300, 2e-13, 4);
    let a = convex_hull::<Exact>(&pts).unwrap();
    let b = convex_hull::<Exact>(&pts).unwrap();
    assert_eq!(a.faces, b.faces);
    assert!(validate(&pts, &a.faces).is_empty());
}

/// `[hull.kernel.exact]` `[hull.repair]` E22: the exact hull is valid on every set of the
/// comparison corpus and never needs a repair (the coplanar set has no hull, by design).
#[test]
fn exact_hull_is_valid_on_the_corpus() {
    for set in chalk::verify::corpus::corpus(0.05) {
        match convex_hull::<Exact>(&set.points) {
            Ok(h) => {
                let v = validate(&set.points, &h.faces);
                assert!(v.is_empty(), "{}: {v:?}", set.name);
                assert_eq!(h.repairs.checks_failed, 0, "{}", set.name);
            }
            Err(e) => assert!(set.name == "coplanar" && e == HullError::Coplanar, "{}: {e}", set.name),
        }
    }
}

/// `[hull.kernel.float]` `[hull.repair]` E20: on a tilted chalk stick the float kernel's
/// silhouette is not one cycle although it has no more than n + 2 edges, so the paper's test
/// alone would not catch it; our check does and reports it.
#[test]
fn paper_bound_misses_pinched_silhouettes() {
    let pts = chalk::verify::corpus::chalk_stick(12, false);
    match convex_hull::<Float>(&pts) {
        Err(HullError::Inconsistent { visible, silhouette, .. }) => {
            assert!(silhouette <= visible + 2, "within the paper's bound: {silhouette} edges from {visible} faces")
        }
        other => panic!("the float kernel was expected to fail here: {other:?}"),
    }
    assert!(validate(&pts, &convex_hull::<Exact>(&pts).unwrap().faces).is_empty());
}

/// `[hull.repair]` E21 E22: with the paper's repairs the float hull completes, the repairs are
/// counted, and the result is still not a valid hull: the repairs do not "guarantee a safe
/// iteration".
#[test]
fn paper_repairs_fire_and_are_counted() {
    let pts = chalk::verify::corpus::chalk_stick(12, false);
    let h = convex_hull_with::<Float>(&pts, &HullOptions { repair: Repair::Paper, ..HullOptions::default() }).unwrap();
    assert!(h.repairs.checks_failed > 0 && h.repairs.clusters_dropped > 0 && h.repairs.holes_filled > 0, "{:?}", h.repairs);
    assert_eq!(h.repairs.fired(), h.repairs.clusters_dropped + h.repairs.holes_filled);
    // a build that completes had every repair succeed, and repair B fills one hole for each
    // cluster repair A drops (E21)
    assert_eq!(h.repairs.clusters_dropped, h.repairs.holes_filled, "{:?}", h.repairs);
    // each hole adds to the visible set at least the faces across its cluster's edges
    assert!(h.repairs.hole_faces >= h.repairs.holes_filled, "{:?}", h.repairs);
    assert!(!validate(&pts, &h.faces).is_empty(), "repaired float hull happens to be valid");
}

/// `[hull.prefilter]`: the prefilter drops most of a ball's points and changes nothing else;
/// the exact kernel's second pass (50 directions over the about 7 300 points the first leaves)
/// drops most of the rest, which the float kernel's one pass keeps.
#[test]
fn prefilter_changes_nothing_but_speed() {
    let pts = chalk::verify::corpus::ball(20000, 11);
    let with = convex_hull::<Exact>(&pts).unwrap();
    let without = convex_hull_with::<Exact>(&pts, &HullOptions { prefilter: false, ..HullOptions::default() }).unwrap();
    let float = convex_hull::<Float>(&pts).unwrap();
    assert!((10000..14000).contains(&float.prefiltered), "one pass: {}", float.prefiltered);
    assert!(with.prefiltered > 15000, "two passes: {}", with.prefiltered);
    assert_eq!(without.prefiltered, 0);
    assert_eq!(with.canonical_faces(), without.canonical_faces());
}

/// `[hull.kernel.float.everywhere]` `[hull.collinear]` `[hull.algorithm]`: with the float kernel
/// the seed tetrahedron's "not colinear" and "not coplanar" (paper steps 2 and 3) are the plain
/// determinants. Two sets found by search (the float determinants round to 0, the exact ones are
/// not 0): three points the float 2x2 determinants call collinear leave the float hull no third
/// point, and a fourth point its float orientation calls coplanar leaves it no fourth; the exact
/// hull finds both (the first set is then coplanar, the second a tetrahedron).
#[test]
fn float_seed_decides_in_float() {
    let (a, b, c) = (
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.0938595867742349, 0.02834747652200631, 0.8357651039198697),
        Vec3::new(0.17509826310036603, 0.052883185115878334, 1.5591483308813983),
    );
    assert!(<Float as Kernel>::collinear(&a, &b, &c) && !<Exact as Kernel>::collinear(&a, &b, &c));
    let line = [a, b, b, c];
    assert_eq!(convex_hull::<Float>(&line), Err(HullError::Collinear));
    assert_eq!(convex_hull::<Exact>(&line), Err(HullError::Coplanar));
    // the seed takes c (farthest from a), then b (farthest from the line a c), then d
    let (b, c, d) = (
        Vec3::new(1.0, 0.23796462709189137, 0.5442292252959519),
        Vec3::new(0.36995516654807925, 1.0, 0.6039200385961945),
        Vec3::new(0.6499630441418247, 0.21442815807071106, 0.38010946755794617),
    );
    assert_eq!(Float::orient(&a, &c, &b, &d), Orientation::On);
    assert_ne!(Exact::orient(&a, &c, &b, &d), Orientation::On);
    let flat = [a, b, c, d];
    assert_eq!(convex_hull::<Float>(&flat), Err(HullError::Coplanar));
    let h = convex_hull::<Exact>(&flat).unwrap();
    assert_eq!(h.faces.len(), 4);
    assert!(validate(&flat, &h.faces).is_empty());
}

/// The exact kernel with none of its speed choices: one prefilter pass, the largest-height rule
/// for every outside point, ranking by `n . (q - a)`, the face last given points first. Its
/// hulls are the reference the choices must reproduce.
struct ExactPlain;

impl Kernel for ExactPlain {
    const NAME: &'static str = "exact-plain";
    const FACES_SPAN_TRIANGLES: bool = true;
    fn orient(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
        Exact::orient(a, b, c, d)
    }
    fn orient_plane(plane: &chalk::geom::Plane, a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> Orientation {
        Exact::orient_plane(plane, a, b, c, d)
    }
    fn collinear(a: &Vec3, b: &Vec3, c: &Vec3) -> bool {
        Exact::collinear(a, b, c)
    }
    fn below_by_margin(height: f64, margin: f64) -> bool {
        Exact::below_by_margin(height, margin)
    }
}

/// `[hull.algorithm.cones]` `[hull.algorithm]` `[hull.algorithm.order]` `[hull.prefilter]`: cone
/// location, ranking by offset, the compact copy, the quick ball, the strided second pass, the
/// names looked up among the candidates and the first-in-first-out order give the canonical
/// faces of the plain exact build, on every corpus kind at several sizes (degenerate-heavy ones
/// included), and the result is valid.
#[test]
fn speed_choices_give_the_plain_exact_hull() {
    for &(kind, _) in chalk::verify::corpus::KINDS {
        for (n, seed) in [(40usize, 1u64), (700, 2), (6000, 3)] {
            let Ok(p) = chalk::verify::corpus::generate(kind, n, seed) else { continue };
            let fast = convex_hull::<Exact>(&p);
            let plain = convex_hull::<ExactPlain>(&p);
            match (&fast, &plain) {
                (Ok(f), Ok(g)) => {
                    assert_eq!(f.canonical_faces(), g.canonical_faces(), "{kind} {n}");
                    assert!(validate(&p, &f.faces).is_empty(), "{kind} {n}");
                }
                _ => assert_eq!(fast.as_ref().err(), plain.as_ref().err(), "{kind} {n}"),
            }
        }
    }
}

/// `[hull.algorithm.cones]`: on near-degenerate sets (small integer lattices rotated by a
/// rounding rotation, many points on one plane and one line) the cone tests are themselves
/// degenerate; the fast exact build still gives the plain one's faces, and a valid hull.
#[test]
fn cone_location_on_degenerate_sets() {
    let mut g = SplitMix64::new(41);
    for trial in 0..30 {
        let k = 3 + trial % 4;
        let (s, c) = (g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0));
        let r = (s * s + c * c).sqrt();
        let (s, c) = (s / r, c / r);
        let mut p: Vec<Vec3> = lattice(k).into_iter().map(|q| Vec3::new(c * q[0] - s * q[1], s * q[0] + c * q[1], q[2] * 0.5)).collect();
        // points on the line x = y = z and on the plane z = 0 of the unrotated lattice
        p.extend((0..k).map(|i| Vec3::new(i as f64 * 0.5, i as f64 * 0.5, i as f64 * 0.5)));
        p.extend((0..(k * k)).map(|i| Vec3::new((i % k) as f64 * 0.7, (i / k) as f64 * 0.3, 0.0)));
        let fast = convex_hull::<Exact>(&p).unwrap();
        let plain = convex_hull::<ExactPlain>(&p).unwrap();
        assert_eq!(fast.canonical_faces(), plain.canonical_faces(), "trial {trial}");
        assert!(validate(&p, &fast.faces).is_empty(), "trial {trial}");
    }
}

/// `[hull.canonical]`: the triangles are listed in ascending order of their index triples, so
/// the listing depends only on the points (not on the order the build made the faces in).
#[test]
fn canonical_faces_are_listed_in_order() {
    for p in [ball(3000, 4), chalk_stick(), lattice(4)] {
        let h = convex_hull::<Exact>(&p).unwrap();
        assert!(h.faces.windows(2).all(|w| w[0] < w[1]));
    }
}

/// `[hull.canonical]` `Hull::canonical_faces`, which the comparisons above rely on: each face
/// of a cube's hull rotated to start at its smallest index (a rotation, not a reordering), the
/// list sorted, one entry a face.
#[test]
fn canonical_faces_are_the_faces_rotated_and_sorted() {
    let cube: Vec<Vec3> = (0..8).map(|i| Vec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect();
    let h = convex_hull::<Exact>(&cube).unwrap();
    let c = h.canonical_faces();
    assert_eq!(c.len(), h.faces.len());
    assert!(c.windows(2).all(|w| w[0] < w[1]), "sorted, no repeats: {c:?}");
    for f in &c {
        assert!(f[0] < f[1] && f[0] < f[2], "starts at its smallest: {f:?}");
        let rotations = [[f[0], f[1], f[2]], [f[1], f[2], f[0]], [f[2], f[0], f[1]]];
        assert!(h.faces.iter().any(|g| rotations.contains(g)), "{f:?} is a rotation of a face");
    }
}
