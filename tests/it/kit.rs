//! `[conformance.kit]` the suite as plain files and its Python runner: the runner's verdicts are
//! `chalk conformance`'s, against this crate and against broken implementations, in both modes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("chalk-kit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn chalk(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chalk")).args(args).output().unwrap()
}

#[cfg(unix)]
fn script(dir: &Path, name: &str, body: &str) -> String {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join(name);
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p.display().to_string()
}

/// Each row of a report as (scene, reading, status, first divergence's step, quantity, entity).
fn verdicts(report: &Path) -> Vec<(String, String, String, String)> {
    let rep: Value = serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    let s = |v: &Value| v.as_str().map_or_else(|| v.to_string(), str::to_string);
    rep["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let d = &r["first_divergence"];
            let first = if d.is_null() { String::new() } else { format!("step {} {} {}", d["step"], s(&d["field"]), s(&d["entity"])) };
            (s(&r["scene"]), s(&r["reading"]), s(&r["status"]), first)
        })
        .collect()
}

/// The scenes the check runs: every kind of expectation (trace, warn, reject, hull, run), the
/// hull surface, the wear reading with its work and turning stick, a resumed start.
const SCENES: &[&str] = &[
    "pushout",
    "resume",
    "surface-recede",
    "wear-breaking",
    "worn-away",
    "reject-range",
    "reject-start",
    "warn-friction",
    "hull",
    "run-outputs",
];

/// `[conformance.kit]` `[conformance.report]` `[conformance.batch]` `chalk conformance --export`
/// writes a kit whose manifest holds the SHA-256 of every other file; `python3 run.py` over it
/// gives, row for row, the status and the first divergence (step, quantity, entity) that `chalk
/// conformance` gives: against `chalk trace`, against a wrapper that drops a trace's last line
/// (and so passes refusals on as exit 0), against one that crashes on uniform sticks, one that
/// floods its stdout and one that repeats a header field (refused) or a record key (the last
/// holds); in
/// trajectory mode and in step mode with batches. A kit changed by hand is refused; an
/// existing directory is not written into.
#[cfg(unix)]
#[test]
fn the_kit_runner_gives_the_verdicts_of_chalk_conformance() {
    let dir = tmp("verdicts");
    let kit = dir.join("kit");
    let mut args = vec!["conformance", "--export", kit.to_str().unwrap()];
    for s in SCENES {
        args.extend(["--scene", s]);
    }
    let o = chalk(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest: Value = serde_json::from_str(&std::fs::read_to_string(kit.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["cases"].as_array().unwrap().len(), SCENES.len());
    for (path, sha) in manifest["files"].as_object().unwrap() {
        let text = std::fs::read_to_string(kit.join(path)).unwrap();
        assert_eq!(chalk::trace::hash(&text), sha.as_str().unwrap(), "{path}");
    }
    let exe = env!("CARGO_BIN_EXE_chalk");
    let honest = format!("{exe} trace");
    let short = script(&dir, "short.sh", &format!("\"{exe}\" trace \"$1\" | sed '$d'"));
    let crash = script(&dir, "crash.sh", &format!("grep -q 'representation = \"uniform\"' \"$1\" && exit 1\nexec \"{exe}\" trace \"$1\""));
    // a flood on uniform sticks: the trace, then 300 MB of blank lines (which a reader skips:
    // past the 256 MiB either harness keeps, an ERROR, not a pass); a header with a typed field
    // twice on uniform sticks (refused by both), a record with a key twice elsewhere (the last
    // holds in both: it passes)
    let flood = script(
        &dir,
        "flood.sh",
        &format!(
            "\"{exe}\" trace \"$1\"\ngrep -q 'representation = \"uniform\"' \"$1\" && head -c 300000000 /dev/zero | tr '\\0' '\\n'\nexit 0"
        ),
    );
    let dup = script(
        &dir,
        "dup.sh",
        &format!(
            "if grep -q 'representation = \"uniform\"' \"$1\"; then \"{exe}\" trace \"$1\" | sed '1s/\"seed\":/\"seed\":7,\"seed\":/'; else \"{exe}\" trace \"$1\" | sed '2s/\"corrections\":/\"corrections\":5,\"corrections\":/'; fi"
        ),
    );
    let runs: [(&str, &str, &[&str]); 7] = [
        ("honest", &honest, &[]),
        ("short", &short, &[]),
        ("crash", &crash, &[]),
        ("flood", &flood, &[]),
        ("dup", &dup, &[]),
        ("honest-step", &honest, &["--mode", "step", "--batch"]),
        ("short-step", &short, &["--mode", "step", "--batch"]),
    ];
    for (name, imp, extra) in runs {
        let ours = dir.join(format!("{name}-chalk"));
        let mut a = vec!["conformance", "--impl", imp, "--out", ours.to_str().unwrap()];
        for s in SCENES {
            a.extend(["--scene", s]);
        }
        a.extend(extra);
        let o = chalk(&a);
        assert!(o.status.code().is_some_and(|c| c <= 1), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let theirs = dir.join(format!("{name}-kit"));
        let o = Command::new("python3")
            .arg(kit.join("run.py"))
            .args(["--impl", imp, "--out", theirs.to_str().unwrap()])
            .args(extra)
            .output()
            .expect("python3 (3.11 or later) runs the kit's runner");
        assert!(o.status.code().is_some_and(|c| c <= 1), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let (want, got) = (verdicts(&ours.join("report.json")), verdicts(&theirs.join("report.json")));
        assert_eq!(got, want, "{name}");
        let statuses: Vec<&str> = want.iter().map(|v| v.2.as_str()).collect();
        match name {
            "honest" | "honest-step" => assert!(statuses.iter().all(|s| *s == "PASS" || *s == "SKIP"), "{name}: {want:?}"),
            "short" | "short-step" => assert!(want.iter().any(|v| v.3.contains(" records record")), "{name}: {want:?}"),
            "dup" => assert!(statuses.contains(&"PASS"), "{name}: {want:?}"),
            _ => assert!(statuses.contains(&"ERROR") && statuses.contains(&"PASS"), "{name}: {want:?}"),
        }
        if name != "honest" && name != "honest-step" {
            assert!(statuses.contains(&"FAIL") || statuses.contains(&"ERROR"), "{name}: {want:?}");
        }
    }
    // a kit changed by hand is refused; a kit goes into a new or empty directory only
    let trace = kit.join("cases/pushout/literal.trace.jsonl");
    let mut t = std::fs::read_to_string(&trace).unwrap();
    t.push('\n');
    std::fs::write(&trace, t).unwrap();
    let o = Command::new("python3")
        .arg(kit.join("run.py"))
        .args(["--impl", &honest, "--out", dir.join("x").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("the kit was changed"));
    let o = chalk(&["conformance", "--export", kit.to_str().unwrap(), "--scene", "pushout"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an empty directory"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.kit]` `[conformance.random]` `--random N --seed S --export DIR` writes the
/// generated scenes the same way (one case each, its reference our trace), and the runner
/// passes this crate on them.
#[cfg(unix)]
#[test]
fn generated_scenes_export_as_a_kit() {
    let dir = tmp("random");
    let kit = dir.join("kit");
    let o = chalk(&["conformance", "--random", "6", "--seed", "3", "--export", kit.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest: Value = serde_json::from_str(&std::fs::read_to_string(kit.join("manifest.json")).unwrap()).unwrap();
    let names: Vec<&str> = manifest["cases"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert!(!names.is_empty() && names.iter().all(|n| n.starts_with("random-3-")), "{names:?}");
    let honest = format!("{} trace", env!("CARGO_BIN_EXE_chalk"));
    let out = dir.join("rep");
    let o = Command::new("python3").arg(kit.join("run.py")).args(["--impl", &honest, "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(verdicts(&out.join("report.json")).iter().all(|v| v.2 == "PASS"));
    let _ = std::fs::remove_dir_all(&dir);
}
