//! `[conformance.golden]` the golden snapshots: every conformance scene in each of its readings,
//! locked with insta into `golden/` (one snapshot per scene and reading, the clauses in its
//! info). A changed or missing snapshot fails (CI runs with `CI=true`); `cargo insta review`
//! shows the change. `[conformance.scenes]`

use std::process::Command;

use chalk::verify::conformance::{self, Expect};

fn settings(case: &conformance::Case, reading: &str) -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/golden"));
    s.set_prepend_module_to_snapshot(false);
    s.set_omit_expression(true);
    s.set_info(&serde_json::json!({ "scene": case.name, "reading": reading, "about": case.about, "clauses": case.clauses }));
    s
}

fn run_body(case: &conformance::Case, reading: chalk::model::Reading) -> String {
    let dir = std::env::temp_dir().join(format!("chalk-golden-{}-{}", case.name, std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, conformance::scene_for(case, reading).unwrap().to_toml()).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_chalk")).arg("run").arg(&scene).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "chalk run {}: {}", case.name, String::from_utf8_lossy(&o.stderr));
    let body = conformance::run_text(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    body
}

/// Every scene's golden body, computed now, equals its snapshot.
#[test]
fn golden_snapshots() {
    let cases = conformance::cases().expect("the conformance scenes parse");
    assert!(cases.len() >= 15, "scenes/conformance holds its scenes: {}", cases.len());
    for case in &cases {
        let readings: Vec<_> = if case.expect.per_reading() { case.readings.clone() } else { case.readings[..1].to_vec() };
        for reading in readings {
            let body = match case.expect {
                Expect::Run => run_body(case, reading),
                _ => conformance::expected_body(case, reading).unwrap_or_else(|e| panic!("{}: {e}", case.name)),
            };
            let name = conformance::golden_name(case, reading);
            settings(case, reading.as_str()).bind(|| insta::assert_snapshot!(name, body));
        }
    }
}
