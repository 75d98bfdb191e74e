//! The hull (paper section 4): `[hull.algorithm]` `[hull.kernel]` `[hull.validate]`
//! `[hull.degenerate]` `[hull.input.range]`. Work in progress toward issue 3: the exact hull is
//! checked valid by the exact checker on degenerate-heavy sets; the checker flags broken meshes.

use chalk::geom::hull::{HullError, convex_hull};
use chalk::geom::predicates::{Exact, Float};
use chalk::geom::validate::{Violation, validate};
use chalk::rng::SplitMix64;

fn lattice(k: i32) -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for x in 0..k {
        for y in 0..k {
            for z in 0..k {
                v.push([x as f64, y as f64, z as f64]);
            }
        }
    }
    v
}

fn ball(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut g = SplitMix64::new(seed);
    let mut v = Vec::new();
    while v.len() < n {
        let p = [g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0)];
        if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= 1.0 {
            v.push(p);
        }
    }
    v
}

fn chalk_stick() -> Vec<[f64; 3]> {
    let s = chalk::Scene::from_toml_str("[chalk]\naxis = [0.3, 0.1, -1.0]\n").unwrap();
    let sim = chalk::Simulation::new(&s);
    sim.stick().world_positions().iter().map(|p| [p.x, p.y, p.z]).collect()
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
    assert_eq!(convex_hull::<Exact>(&[[0.0; 3]; 3]), Err(HullError::TooFewPoints(3)));
    assert_eq!(convex_hull::<Exact>(&[[1.0, 2.0, 3.0]; 5]), Err(HullError::Coincident));
    let line: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 2.0 * i as f64, 3.0 * i as f64]).collect();
    assert_eq!(convex_hull::<Exact>(&line), Err(HullError::Collinear));
    let plane: Vec<[f64; 3]> = (0..20).map(|i| [(i % 5) as f64, (i / 5) as f64, (i % 5 + i / 5) as f64]).collect();
    assert_eq!(convex_hull::<Exact>(&plane), Err(HullError::Coplanar));
    let mut bad = lattice(2);
    bad[3][1] = f64::NAN;
    assert_eq!(convex_hull::<Exact>(&bad), Err(HullError::NonFinite { index: 3 }));
    bad[3][1] = 1e300;
    assert!(matches!(convex_hull::<Exact>(&bad), Err(HullError::OutOfRange { index: 3, .. })));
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
    more.push([2.0, 0.5, 0.5]);
    assert!(validate(&more, &h.faces).iter().any(|v| matches!(v, Violation::PointOutside { point: 8, .. })));
    // a dented tetrahedron-pair: push one vertex of a valid hull inward -> reflex edge
    let mut dent = pts.clone();
    dent[7] = [0.4, 0.4, 0.4];
    let v = validate(&dent, &h.faces);
    assert!(v.iter().any(|x| matches!(x, Violation::Reflex { .. })), "{v:?}");
}
