//! The hull's bit-for-bit before/after harness (`cargo bench --bench hull_fingerprint -- [FILE
//! ...]`): for every `chalk points` kind at several sizes and seeds, the comparison corpus,
//! every stored fuzz input and any point files given, one line per set and kernel with a
//! SHA-256 of the canonical faces (or the error) and the exact checker's verdict. An
//! optimisation of the exact hull must leave every `exact` line unchanged: save the output
//! before, run it after, `diff` the two. `benches/fingerprint.sh` adds Qhull's precision sets.
//!
//! Not a timing: this is a bench target only so that it builds optimised and stays out of
//! `cargo test`.

use std::path::Path;

use chalk::geom::validate;
use chalk::geom::{Exact, Float, Kernel};
use chalk::geom::{Hull, HullError, convex_hull};
use chalk::verify::corpus;
use chalk::verify::invariants::points_from_bytes;
use sha2::{Digest, Sha256};

fn main() {
    let mut sets: Vec<(String, Vec<chalk::num::vec::Vec3>)> = Vec::new();
    for &(kind, _) in corpus::KINDS {
        for (n, seeds) in [(10usize, 1..4u64), (100, 1..4), (1000, 1..3), (20_000, 1..2), (100_000, 1..2)] {
            for seed in seeds {
                if let Ok(p) = corpus::generate(kind, n, seed) {
                    sets.push((format!("{kind}-{n}-s{seed}"), p));
                }
            }
        }
    }
    for s in corpus::corpus(0.05).into_iter().chain(corpus::corpus(1.0)) {
        sets.push((format!("corpus-{}-{}", s.name, s.points.len()), s.points));
    }
    sets.push(("ball-1000000-s1".into(), corpus::ball(1_000_000, 1)));
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    for dir in ["corpus", "artifacts"] {
        for target in ["hull_exact", "hull_float_vs_exact", "hull_order"] {
            let Ok(rd) = std::fs::read_dir(fuzz.join(dir).join(target)) else { continue };
            let mut files: Vec<_> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            files.sort();
            for f in files {
                let data = std::fs::read(&f).expect("readable fuzz input");
                sets.push((format!("fuzz-{dir}-{target}-{}", f.file_name().unwrap().to_string_lossy()), points_from_bytes(&data)));
            }
        }
    }
    for arg in std::env::args().skip(1).filter(|a| !a.starts_with("--")) {
        let text = std::fs::read_to_string(&arg).expect("readable point file");
        let p = chalk::geom::parse_points(&text).expect("a point file");
        sets.push((format!("file-{}", Path::new(&arg).file_name().unwrap().to_string_lossy()), p));
    }
    for (name, p) in &sets {
        println!("{name} exact {}", line::<Exact>(p));
        println!("{name} float {}", line::<Float>(p));
    }
}

/// `faces=<n> sha=<16 hex> <verdict>` or `error <message>`.
fn line<K: Kernel>(p: &[chalk::num::vec::Vec3]) -> String {
    match convex_hull::<K>(p) {
        Ok(h) => format!("faces={} sha={} {}", h.faces.len(), sha(&h), verdict(p, &h)),
        Err(e @ HullError::Inconsistent { .. }) => format!("error {e}"),
        Err(e) => format!("error {e}"),
    }
}

fn sha(h: &Hull) -> String {
    let mut s = Sha256::new();
    for f in h.canonical_faces() {
        for v in f {
            s.update(v.to_le_bytes());
        }
    }
    s.finalize().iter().take(8).map(|b| format!("{b:02x}")).collect()
}

fn verdict(p: &[chalk::num::vec::Vec3], h: &Hull) -> String {
    let v = validate(p, &h.faces);
    if v.is_empty() { "valid".into() } else { v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join("; ") }
}
