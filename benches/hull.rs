//! Hull timings (`cargo bench --bench hull`): the exact kernel against the paper's float kernel
//! on corpus sets, in one run. For the ratio against Qhull's qconvex, `benches/qconvex.sh`.

use chalk::geom::convex_hull;
use chalk::geom::{Exact, Float};

fn main() {
    divan::main();
}

fn set(name: &str) -> Vec<chalk::num::vec::Vec3> {
    match name {
        "ball-1e5" => chalk::verify::corpus::ball(100_000, 1),
        "sphere-2e4" => chalk::verify::corpus::sphere(20_000, 2),
        "chalk-tip-rings-2.5e4" => chalk::verify::corpus::chalk_stick(50, false),
        "shell-W1e-13-1e4" => chalk::verify::corpus::shell(10_000, 1e-13, 3),
        _ => unreachable!("unknown set {name}"),
    }
}

const SETS: &[&str] = &["ball-1e5", "sphere-2e4", "chalk-tip-rings-2.5e4", "shell-W1e-13-1e4"];

#[divan::bench(args = SETS, sample_count = 10)]
fn exact(b: divan::Bencher, name: &str) {
    let p = set(name);
    b.bench(|| convex_hull::<Exact>(divan::black_box(&p)).map(|h| h.faces.len()));
}

#[divan::bench(args = SETS, sample_count = 10)]
fn float(b: divan::Bencher, name: &str) {
    let p = set(name);
    b.bench(|| convex_hull::<Float>(divan::black_box(&p)).map(|h| h.faces.len()).ok());
}
