//! The hull's point sets, kind by kind: `[hull.corpus]`. Each generator is checked for the
//! property its name promises, so a changed or deleted kind fails here, not in a benchmark.

use chalk::num::vec::Vec3;
use chalk::verify::corpus::{self, KINDS, generate};

fn norm(p: &Vec3) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

fn dist(a: &Vec3, b: &Vec3) -> f64 {
    norm(&Vec3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2]))
}

/// `[hull.corpus]` the random kinds: count, where the points lie, determinism, and a different
/// seed giving different points.
#[test]
fn each_random_kind_is_what_it_says() {
    let ball = corpus::ball(2000, 1);
    assert_eq!(ball.len(), 2000);
    assert!(ball.iter().all(|p| norm(p) <= 1.0 && norm(p) > 1e-3));
    assert!(ball.iter().any(|p| norm(p) < 0.5), "fills the ball, not only its surface");
    assert!(ball.iter().any(|p| p.iter().all(|&c| c < 0.0)) && ball.iter().any(|p| p.iter().all(|&c| c > 0.0)), "opposite octants");
    assert_eq!(ball, corpus::ball(2000, 1));
    assert_ne!(ball, corpus::ball(2000, 2));
    let sphere = corpus::sphere(2000, 1);
    assert!(sphere.iter().all(|p| (norm(p) - 1.0).abs() <= 4e-16), "on the unit sphere");
    let shell = corpus::shell(2000, 1e-3, 1);
    assert!(shell.iter().all(|p| norm(p) <= 1.0 + 4e-16 && norm(p) >= 1.0 - 1e-3 - 4e-16));
    assert!(shell.iter().any(|p| norm(p) < 1.0 - 5e-4), "moved inward by up to w");
    let pairs = corpus::pairs(500, 1e-3, 1);
    assert_eq!(pairs.len(), 1000);
    for p in pairs.chunks(2) {
        assert!((norm(&p[0]) - 1.0).abs() <= 4e-16);
        assert!(dist(&p[0], &p[1]) <= 1e-3 * (1.0 + 1e-12) && dist(&p[0], &p[1]) > 0.0);
    }
    let cluster = corpus::cluster(1000, 1e-3, 1);
    assert!(cluster.iter().all(|p| p.iter().all(|&c| (c - 1.0).abs() <= 5e-4)));
    assert!(cluster.iter().any(|p| (p[0] - 1.0).abs() > 4e-4), "spans the cube");
    let dup = corpus::duplicates(300, 1);
    assert_eq!(dup.len(), 900);
    let mut sorted: Vec<[u64; 3]> = dup.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect();
    sorted.sort_unstable();
    for t in sorted.chunks(3) {
        assert!(t[0] == t[1] && t[1] == t[2], "each point three times");
    }
    sorted.dedup();
    assert_eq!(sorted.len(), 300);
    assert_ne!(dup[..300], corpus::ball(300, 1)[..], "shuffled");
}

/// `[hull.corpus]` the exact kinds: the lattice `{0..k}^3`, points on the cube's faces as
/// multiples of 1/k, and points exactly in one plane (normal (1, 2, 3) x (-2, 1, 5) =
/// (7, -11, 5): every point has `7x - 11y + 5z = 0` exactly).
#[test]
fn each_exact_kind_is_what_it_says() {
    let l = corpus::lattice(4);
    assert_eq!(l.len(), 64);
    assert!(l.iter().all(|p| p.iter().all(|&c| c.fract() == 0.0 && (0.0..=3.0).contains(&c))));
    assert!(l.contains(&Vec3::new(3.0, 0.0, 2.0)));
    let f = corpus::cube_faces(5, 1);
    assert_eq!(f.len(), 6 * 25);
    for (i, p) in f.iter().enumerate() {
        let axis = i / 50;
        let side = if (i / 25) % 2 == 0 { 0.0 } else { 1.0 };
        assert_eq!(p[axis], side, "point {i} on face {axis}={side}");
        assert!(p.iter().all(|&c| (c * 5.0).fract() == 0.0 && (0.0..=1.0).contains(&c)));
    }
    let c = corpus::coplanar(500, 1);
    assert!(c.iter().all(|p| 7.0 * p[0] - 11.0 * p[1] + 5.0 * p[2] == 0.0));
    assert!(c.iter().any(|p| p[0] != c[0][0]), "not all one point");
}

/// `[hull.corpus]` the chalk sticks: about 10 k^2 points of the writing scene's tilted stick,
/// all within the stick's radius of its axis line; `generate` knows every kind of KINDS, each
/// the generator it names, and no other; the corpus lists each kind once.
#[test]
fn the_chalk_sticks_and_the_kinds() {
    for uniform in [false, true] {
        let s = corpus::chalk_stick(6, uniform);
        let n = s.len() as f64;
        assert!((200.0..=700.0).contains(&n), "{n} points for k = 6");
        let axis = Vec3::new(0.3, 0.1, -1.0);
        let a = axis.map(|c| c / norm(&axis));
        // the centroid lies on the axis; every point within 5 mm of the axis line through it
        let m = Vec3::from_fn(|i, _| s.iter().map(|p| p[i]).sum::<f64>() / n);
        for p in &s {
            let d = Vec3::new(p[0] - m[0], p[1] - m[1], p[2] - m[2]);
            let along = d[0] * a[0] + d[1] * a[1] + d[2] * a[2];
            let off = Vec3::new(d[0] - along * a[0], d[1] - along * a[1], d[2] - along * a[2]);
            assert!(norm(&off) <= 0.005 + 1e-3, "{} m off the axis", norm(&off));
        }
    }
    assert_eq!(KINDS.len(), 11);
    for (kind, about) in KINDS {
        let pts = generate(kind, 600, 3).unwrap_or_else(|e| panic!("{kind} is listed but not generated: {e}"));
        assert!(!about.is_empty());
        assert!((150..=2000).contains(&pts.len()), "{kind}: {} points for 600", pts.len());
        assert_eq!(pts, generate(kind, 600, 3).unwrap(), "{kind} is deterministic");
    }
    assert_eq!(generate("ball", 600, 3).unwrap(), corpus::ball(600, 3));
    assert_eq!(generate("sphere", 600, 3).unwrap(), corpus::sphere(600, 3));
    assert_eq!(generate("shell", 600, 3).unwrap(), corpus::shell(600, 1e-13, 3));
    assert_eq!(generate("pairs", 600, 3).unwrap(), corpus::pairs(300, 2e-13, 3));
    assert_eq!(generate("cluster", 600, 3).unwrap(), corpus::cluster(600, 1e-12, 3));
    assert_eq!(generate("lattice", 600, 3).unwrap(), corpus::lattice(8));
    assert_eq!(generate("cube-faces", 600, 3).unwrap(), corpus::cube_faces(10, 3));
    assert_eq!(generate("coplanar", 600, 3).unwrap(), corpus::coplanar(600, 3));
    assert_eq!(generate("duplicates", 600, 3).unwrap(), corpus::duplicates(200, 3));
    assert_eq!(generate("chalk-tip-rings", 600, 3).unwrap(), corpus::chalk_stick(8, false));
    assert_eq!(generate("chalk-uniform", 600, 3).unwrap().len(), 600);
    assert_ne!(generate("chalk-uniform", 600, 3).unwrap(), generate("chalk-uniform", 600, 4).unwrap(), "the seed is the scene's");
    assert!(generate("no-such-kind", 600, 3).is_err());
    let names: Vec<String> = corpus::corpus(0.02).into_iter().map(|s| s.name).collect();
    assert_eq!(names.len(), 11);
    for (kind, _) in KINDS {
        assert!(names.iter().any(|n| n == kind || n.starts_with(&format!("{kind}-"))), "the corpus lacks {kind}");
    }
}
