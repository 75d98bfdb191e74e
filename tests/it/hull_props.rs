//! Property tests of the hull (`[hull.validate]`, `[hull.canonical]`, `[hull.degenerate]`,
//! `[hull.kernel.float]`, `[hull.repair]`), with generators biased to degenerate input. The
//! invariants themselves live in `chalk::verify::invariants`, shared with the fuzz targets.

use chalk::geom::Float;
use chalk::geom::{HullOptions, Repair, convex_hull_with};
use chalk::num::vec::Vec3;
use chalk::verify::invariants::{check_exact, check_float_vs_exact, check_order_invariance, points_literal, ulps};
use proptest::prelude::*;

/// Integer points from a few planes: exactly coplanar integer combinations `o + a u + b w`.
fn coplanar_planes() -> impl Strategy<Value = Vec<Vec3>> {
    let plane = (prop::array::uniform3(-3i32..=3), prop::array::uniform3(-3i32..=3), prop::array::uniform3(-3i32..=3));
    (prop::collection::vec(plane, 1..4), prop::collection::vec((0usize..4, -4i32..=4, -4i32..=4), 4..60)).prop_map(|(planes, picks)| {
        picks
            .into_iter()
            .map(|(k, a, b)| {
                let (o, u, w) = planes[k % planes.len()];
                Vec3::from_fn(|i, _| (o[i] + a * u[i] + b * w[i]) as f64)
            })
            .collect()
    })
}

/// Points from a small lattice with many duplicates.
fn duplicates() -> impl Strategy<Value = Vec<Vec3>> {
    prop::collection::vec(prop::array::uniform3(0i32..3), 4..50)
        .prop_flat_map(|v| {
            let n = v.len();
            (Just(v), prop::collection::vec(0..n, 0..40))
        })
        .prop_map(|(v, extra)| {
            let mut out: Vec<Vec3> = v.iter().map(|p| Vec3::from(p.map(|c| c as f64))).collect();
            let copies: Vec<Vec3> = extra.iter().map(|&i| out[i]).collect();
            out.extend(copies);
            out
        })
}

/// Collinear subdivisions: integer points along a few lines, plus a few others.
fn collinear() -> impl Strategy<Value = Vec<Vec3>> {
    (
        prop::collection::vec((prop::array::uniform3(-5i32..=5), prop::array::uniform3(-2i32..=2)), 1..4),
        prop::collection::vec((0usize..4, -6i32..=6), 4..40),
        prop::collection::vec(prop::array::uniform3(-5i32..=5), 0..3),
    )
        .prop_map(|(lines, picks, others)| {
            let mut v: Vec<Vec3> = picks
                .into_iter()
                .map(|(k, t)| {
                    let (p, d) = lines[k % lines.len()];
                    Vec3::from_fn(|i, _| (p[i] + t * d[i]) as f64)
                })
                .collect();
            v.extend(others.iter().map(|p| Vec3::from(p.map(|c| c as f64))));
            v
        })
}

/// Exactly cospherical integer points: all integer solutions of x^2 + y^2 + z^2 = r^2 for a
/// few r, a random subset.
fn cospherical() -> impl Strategy<Value = Vec<Vec3>> {
    (prop::sample::select(vec![3i32, 5, 7, 9, 11]), prop::collection::vec(any::<bool>(), 300)).prop_map(|(r, keep)| {
        let mut all = Vec::new();
        for x in -r..=r {
            for y in -r..=r {
                for z in -r..=r {
                    if x * x + y * y + z * z == r * r {
                        all.push(Vec3::new(x as f64, y as f64, z as f64));
                    }
                }
            }
        }
        let mut v: Vec<Vec3> = all.iter().zip(keep.iter().cycle()).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
        if v.len() < 4 {
            v = all;
        }
        v
    })
}

/// A unit cube's corners and face points, each coordinate moved by up to +-k ulps.
fn ulp_perturbed() -> impl Strategy<Value = Vec<Vec3>> {
    prop::collection::vec((prop::array::uniform3(0u8..=2), prop::array::uniform3(-3i64..=3)), 4..60)
        .prop_map(|v| v.into_iter().map(|(p, k)| Vec3::from_fn(|i, _| ulps(p[i] as f64 * 0.5, k[i]))).collect())
}

/// Thin shells: sphere points scaled by `1 - w t`, w from 1e-16 to 1e-12.
fn thin_shell() -> impl Strategy<Value = Vec<Vec3>> {
    (-16i32..=-12, prop::collection::vec((prop::array::uniform3(-1.0f64..1.0), 0.0f64..1.0), 8..80)).prop_map(|(e, v)| {
        let w = 10f64.powi(e);
        v.into_iter()
            .filter_map(|(p, t)| {
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                (r > 1e-3).then(|| Vec3::from(p.map(|c| c / r * (1.0 - w * t))))
            })
            .collect()
    })
}

/// Large offsets with tiny features: 2^k + small integers times 2^-j.
fn offset_tiny() -> impl Strategy<Value = Vec<Vec3>> {
    (20i32..=60, 20i32..=60, prop::collection::vec(prop::array::uniform3(-4i32..=4), 4..50)).prop_map(|(k, j, v)| {
        let (o, s) = (2f64.powi(k), 2f64.powi(-j));
        v.into_iter().map(|p| Vec3::from(p.map(|c| o + c as f64 * s))).collect()
    })
}

fn degenerate_sets() -> impl Strategy<Value = Vec<Vec3>> {
    prop_oneof![coplanar_planes(), duplicates(), collinear(), cospherical(), ulp_perturbed(), thin_shell(), offset_tiny()]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// `[hull.validate]` `[hull.degenerate]`: the exact hull is valid, or the input is
    /// degenerate by an independent test.
    #[test]
    fn exact_hull_is_always_valid(points in degenerate_sets()) {
        if let Err(e) = check_exact(&points) {
            prop_assert!(false, "{e}\npoints: {}", points_literal(&points));
        }
    }

    /// `[hull.canonical]`: the exact hull does not depend on the order of the input.
    #[test]
    fn exact_hull_is_order_invariant(points in degenerate_sets(), seed in any::<u64>()) {
        if let Err(e) = check_order_invariance(&points, seed) {
            prop_assert!(false, "{e}\npoints: {}\nseed: {seed}", points_literal(&points));
        }
    }

    /// `[hull.kernel.float]` `[hull.repair]`: the float hull has the exact vertex set or a
    /// reported failure; never a panic.
    #[test]
    fn float_hull_matches_or_reports(points in degenerate_sets()) {
        if let Err(e) = check_float_vs_exact(&points) {
            prop_assert!(false, "{e}\npoints: {}", points_literal(&points));
        }
    }
}

/// `[hull.repair]` the float-against-exact invariant runs the paper's repairs too: on a pinched
/// chalk stick, where the float hull needs them (tests/it/hull.rs), it passes and they fired.
#[test]
fn float_against_exact_runs_the_repairs() {
    let pts = chalk::verify::corpus::chalk_stick(12, false);
    let fired = check_float_vs_exact(&pts).expect("the invariant holds");
    assert!(fired > 0, "the paper's pass fired {fired} repairs");
    let paper = HullOptions { repair: Repair::Paper, ..HullOptions::default() };
    assert_eq!(fired, convex_hull_with::<Float>(&pts, &paper).expect("the repaired float hull").repairs.fired());
}
