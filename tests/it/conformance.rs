//! `chalk conformance`: `[conformance.report]` `[conformance.impl]` `[conformance.scenes]`
//! `[compare.clauses]`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use chalk::verify::conformance;
use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("chalk-conf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn conformance(out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chalk")).arg("conformance").arg("--out").arg(out).args(extra).output().unwrap()
}

fn report(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

/// A report's rows of one scene.
fn scene_rows<'a>(rep: &'a Value, scene: &str) -> Vec<&'a Value> {
    rep["rows"].as_array().unwrap().iter().filter(|r| r["scene"] == scene).collect()
}

fn clause_status(rep: &Value, id: &str) -> String {
    rep["clauses"].as_array().unwrap().iter().find(|c| c["clause"] == id).unwrap()["status"].as_str().unwrap().to_string()
}

#[cfg(unix)]
fn script(dir: &Path, name: &str, body: &str) -> String {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join(name);
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p.display().to_string()
}

/// `[conformance.report]`: this crate against its own goldens: every row passes, every clause is
/// exercised, the three reports are written and the last line is the count.
#[test]
fn self_conformance_passes_and_reports() {
    let out = tmp("self");
    let o = conformance(&out, &[]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    let rep = report(&out);
    let rows = rep["rows"].as_array().unwrap().len();
    assert!(rows >= 30, "{rows} rows");
    assert_eq!(stdout.lines().last().unwrap(), format!("{rows} passed, 0 failed"));
    for c in rep["clauses"].as_array().unwrap() {
        // study.* clauses are about reports over many runs, not scenes (spec/study.md); so are
        // the harness's batches, random scenes and kit ([conformance.scenes]); render.*, figures.* and
        // view.* are about pictures, not traces (spec/pictures.md)
        let id = c["clause"].as_str().unwrap();
        let many = id.starts_with("study.") || ["conformance.batch", "conformance.random", "conformance.kit"].contains(&id);
        let pictures = ["render.", "figures.", "view."].iter().any(|p| id.starts_with(p));
        // FIXME: fracture.* (spec/fracture.md) is run by no scene until the wear reading loads
        // the network (issue 36, item 3); tests/it/fracture.rs checks it against beam theory
        let unrun = id.starts_with("fracture.");
        let want = if many || pictures || unrun { "SKIP" } else { "PASS" };
        assert_eq!(c["status"], want, "clause {} is not established by the scenes", c["clause"]);
    }
    for k in ["implementation", "chalk_version", "git_revision", "spec_version", "golden_manifest_sha256", "mode"] {
        assert!(rep[k].is_string(), "{k}");
    }
    assert_eq!(rep["golden_manifest_sha256"].as_str().unwrap().len(), 64);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| resting | physical | Trace | PASS |") && md.trim_end().ends_with("passed, 0 failed"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("<td>worn-away</td>"));
    // the hull rows match their golden and then pass `chalk hull --check` too ([cli.hull])
    let hull = scene_rows(&rep, "hull");
    assert!(!hull.is_empty() && hull.iter().all(|r| r["reason"] == "hulls as golden; chalk hull --check valid"), "{hull:?}");
    // teacher-forced against itself too
    let o = conformance(&out, &["--mode", "step", "--scene", "bonds-breaking", "--scene", "pushout"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(report(&out)["rows"].as_array().unwrap().len(), 4);
    let _ = std::fs::remove_dir_all(&out);
}

/// `[conformance.impl]` through the process edge: a wrapper around `chalk trace` passes every
/// scene it can be given, whole and (on one scene) teacher-forced a run per step; the hull and
/// run rows are skipped, and the long run's rows are judged against this build's live trace
/// and say so. (How rows are judged is tested with implementations in Rust, in
/// `chalk::verify::conformance`.)
#[cfg(unix)]
#[test]
fn an_honest_wrapper_passes_through_the_process_edge() {
    let dir = tmp("impl");
    let honest = format!("{} trace", env!("CARGO_BIN_EXE_chalk"));
    let out = dir.join("honest");
    let o = conformance(&out, &["--impl", &honest]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    let rep = report(&out);
    let skipped: Vec<&str> =
        rep["rows"].as_array().unwrap().iter().filter(|r| r["status"] == "SKIP").map(|r| r["scene"].as_str().unwrap()).collect();
    assert!(skipped.iter().all(|s| ["hull", "run-outputs", "writing-outputs"].contains(s)), "{skipped:?}");
    let live = "(against this build's live trace, which matches the golden hash)";
    let long = scene_rows(&rep, "long-run");
    assert!(!long.is_empty() && long.iter().all(|r| r["status"] == "PASS" && r["reason"].as_str().unwrap().ends_with(live)), "{long:?}");
    // step mode, one run per step, on one scene
    let out = dir.join("step");
    let o = conformance(&out, &["--impl", &honest, "--mode", "step", "--scene", "resume"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.report]`: a report directory holding someone else's report.json is not
/// overwritten; one holding our own reports is.
#[test]
fn foreign_report_files_are_not_overwritten() {
    let out = tmp("foreign");
    // our own reports are recognised (report.json by its key, report.md and report.html by
    // their words) and written over
    for _ in 0..2 {
        let o = conformance(&out, &["--scene", "resting"]);
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    }
    std::fs::write(out.join("report.json"), "{\"mine\": true}\n").unwrap();
    let o = conformance(&out, &["--scene", "resting"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(out.join("report.json")).unwrap(), "{\"mine\": true}\n");
    let _ = std::fs::remove_dir_all(&out);
}

/// `chalk conformance --out OUT EXTRA...` with `TMPDIR` set to `tmpdir` (where it makes its
/// work directory).
fn conformance_in(tmpdir: &Path, out: &Path, extra: &[&str]) -> Output {
    std::fs::create_dir_all(tmpdir).unwrap();
    Command::new(env!("CARGO_BIN_EXE_chalk")).env("TMPDIR", tmpdir).arg("conformance").arg("--out").arg(out).args(extra).output().unwrap()
}

/// What is left in a directory.
fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect()
}

/// `[conformance.scenes]` a scene's comment lines are checked: each problem is a typed error
/// naming the scene, with the message the command prints.
#[test]
fn case_comment_lines_are_checked() {
    use chalk::verify::conformance::{CaseError, Expect, parse_case};
    let ok = "# about: a scene\n# clauses: run.loop\n# readings: literal physical\n# expect: trace\n[run]\n";
    let c = parse_case("x", ok).unwrap();
    assert_eq!((c.about.as_str(), c.readings.len(), c.expect), ("a scene", 2, Expect::Trace));
    let e = parse_case("x", &ok.replace("physical", "fysical")).unwrap_err();
    assert_eq!(e, CaseError::UnknownReading { case: "x".into(), reading: "fysical".into() });
    assert_eq!(e.to_string(), "x: unknown reading \"fysical\"");
    let e = parse_case("x", &ok.replace("expect: trace", "expect: maybe")).unwrap_err();
    assert_eq!(e, CaseError::UnknownExpect { case: "x".into(), expect: "maybe".into() });
    assert_eq!(e.to_string(), "x: unknown expect \"maybe\"");
    let e = parse_case("x", &ok.replace("# clauses: run.loop", "# clauses:")).unwrap_err();
    assert_eq!(e, CaseError::Missing { case: "x".into(), key: "clauses" });
    assert_eq!(e.to_string(), "x: no `# clauses:` line at the top");
    // only the comment lines at the top are read
    let e = parse_case("x", &ok.replace("# expect: trace\n[run]\n", "[run]\n# expect: trace\n")).unwrap_err();
    assert_eq!(e, CaseError::Missing { case: "x".into(), key: "expect" });
}

/// `[conformance.golden]` a golden body that cannot be computed is a typed error that carries
/// the library's own: a scene's errors, a reference that cannot teach the scene, a summary that
/// is not a JSON object, a `run` case (which needs the binary).
#[test]
fn golden_bodies_report_typed_errors() {
    use chalk::model::Reading;
    use chalk::verify::conformance::{ConformanceError, Expect};
    let cases = conformance_cases();
    let run = cases.iter().find(|c| c.expect == Expect::Run).unwrap();
    assert!(matches!(conformance::expected_body(run, run.readings[0]), Err(ConformanceError::NeedsBinary)));
    let reject = cases.iter().find(|c| c.name == "reject-range").unwrap();
    let e = conformance::scene_for(reject, Reading::Physical).unwrap_err();
    assert_eq!(format!("{e}\n"), conformance::reject_text(reject), "the reject golden holds the scene's errors");
    // a reference whose first record has no centre cannot teach
    let resting = cases.iter().find(|c| c.name == "resting").unwrap();
    let scene = conformance::scene_for(resting, Reading::Physical).unwrap();
    let mut reference = chalk::trace::decode(&conformance::trace_text(&scene).unwrap()).unwrap();
    assert_eq!(conformance::forced_text(&scene, &reference).unwrap(), conformance::trace_text(&scene).unwrap());
    reference.records[0].as_object_mut().unwrap().remove("center");
    let e = conformance::forced_text(&scene, &reference).unwrap_err();
    assert!(matches!(e, ConformanceError::Teacher(_)), "{e:?}");
    assert_eq!(e.to_string(), "record 1: center is not an array of 3 numbers");
    assert!(matches!(conformance::run_text("{"), Err(ConformanceError::SummaryJson(_))));
    assert!(conformance::run_text("{").unwrap_err().to_string().starts_with("summary.json is not JSON: "));
    assert_eq!(conformance::run_text("[]").unwrap_err().to_string(), "summary.json is not an object");
    assert_eq!(conformance::run_text("{\"wall_s\": 1.5, \"steps\": 3}").unwrap(), "{\n  \"steps\": 3\n}\n");
}

fn conformance_cases() -> Vec<chalk::verify::conformance::Case> {
    chalk::verify::conformance::cases().expect("the embedded scenes parse")
}

/// Whether `pid` is a live (not zombie) `sleep` process.
#[cfg(unix)]
fn sleep_alive(pid: u32) -> bool {
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else { return false };
    // "PID (COMM) STATE ..."
    let (comm, rest) = stat.split_once(") ").map(|(a, b)| (a.split_once(" (").map_or("", |x| x.1), b)).unwrap_or(("", ""));
    comm == "sleep" && !rest.starts_with('Z')
}

/// `[conformance.impl]` a run out of time is ended with every process it started: the
/// implementation runs in a process group of its own and the group is killed. Here a wrapper
/// script starts a `sleep 1000` and waits for it; after `--timeout 1` neither survives.
#[cfg(unix)]
#[test]
fn a_timeout_ends_the_implementations_children_too() {
    let dir = tmp("group");
    let pids = dir.join("sleep.pids");
    let hang = script(&dir, "hang.sh", &format!("sleep 1000 &\necho $! >> {}\nwait", pids.display()));
    let out = dir.join("out");
    let o = conformance(&out, &["--impl", &hang, "--scene", "resting", "--timeout", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(report(&out)["rows"].as_array().unwrap().iter().all(|r| r["status"] == "TIMEOUT"));
    let pids: Vec<u32> = std::fs::read_to_string(&pids).unwrap().lines().map(|l| l.trim().parse().unwrap()).collect();
    assert_eq!(pids.len(), 2, "one run per reading");
    // SIGKILL is delivered at once; allow a moment for the processes to go
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    while pids.iter().any(|p| sleep_alive(*p)) && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let survivors: Vec<u32> = pids.iter().copied().filter(|p| sleep_alive(*p)).collect();
    for p in &survivors {
        let _ = Command::new("kill").arg("-KILL").arg(p.to_string()).status();
    }
    assert!(survivors.is_empty(), "the implementation's children outlived its timeout: {survivors:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.report]` `[cli.outputs.safety]` the work directory (`$TMPDIR/chalk-conformance-`
/// and a random name) is removed however the command ends: here the rows ran but `report.json`
/// cannot be written (the implementation put a file of its own there while it ran, and a report
/// is checked again just before it is written), so the command stops with exit 2. (A directory
/// at the old fixed temporary name no longer stops it: temporary names are random.)
#[test]
fn the_work_directory_is_removed_when_a_report_cannot_be_written() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tmp("workdir");
    let out = dir.join("out");
    std::fs::create_dir_all(out.join(".report.json.partial")).unwrap();
    let imp = dir.join("imp.sh");
    let body =
        format!("#!/bin/sh\necho mine > {}\nexec \"{}\" trace \"$@\"\n", out.join("report.json").display(), env!("CARGO_BIN_EXE_chalk"));
    std::fs::write(&imp, body).unwrap();
    std::fs::set_permissions(&imp, std::fs::Permissions::from_mode(0o755)).unwrap();
    let tmpdir = dir.join("tmp");
    let o = conformance_in(&tmpdir, &out, &["--scene", "resting", "--impl", &imp.display().to_string()]);
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(2), "{stdout}{stderr}");
    assert!(stdout.starts_with("PASS    resting"), "the rows ran: {stdout}");
    assert!(stderr.contains("report.json: exists and is not a chalk conformance report"), "{stderr}");
    assert_eq!(entries(&tmpdir), Vec::<String>::new(), "the work directory is left behind");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.report]` the work directory is removed even when the command dies in the
/// middle of its rows: here its stdout is closed before it prints the first row (printing to
/// a closed pipe panics today; a panic used to leave the directory behind).
#[test]
fn the_work_directory_is_removed_when_the_command_dies_mid_run() {
    let dir = tmp("workdir-dies");
    let tmpdir = dir.join("tmp");
    std::fs::create_dir_all(&tmpdir).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_chalk"))
        .env("TMPDIR", &tmpdir)
        .arg("conformance")
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--scene", "resting", "--scene", "pushout"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let status = child.wait().unwrap();
    assert!(!status.success(), "a command that cannot print its rows does not succeed");
    assert_eq!(entries(&tmpdir), Vec::<String>::new(), "the work directory is left behind");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.impl]` through the process edge: a reject scene is handed over as its own text,
/// and a refusal (exit 2 with a message on stderr) passes; a process ended by a signal is no
/// refusal. (The other answers are judged in `chalk::verify::conformance`'s tests.)
#[cfg(unix)]
#[test]
fn a_refusal_is_exit_2_with_a_message() {
    let dir = tmp("refuse");
    let scene = std::fs::read_to_string("scenes/conformance/reject-range.toml").unwrap();
    for (name, body, want) in [
        ("signal", "kill -s KILL $$", "FAIL"),
        ("copies", &format!("cp \"$1\" {}/handed.toml; echo no >&2; exit 2", dir.display()), "PASS"),
    ] {
        let imp = script(&dir, &format!("{name}.sh"), body);
        let out = dir.join(name);
        let o = conformance(&out, &["--impl", &imp, "--scene", "reject-range"]);
        let rows = report(&out)["rows"].as_array().unwrap().clone();
        assert!(rows.iter().all(|r| r["status"] == want), "{name}: {rows:?}");
        assert_eq!(o.status.code(), Some(if want == "PASS" { 0 } else { 1 }), "{name}");
    }
    let signal = report(&dir.join("signal"))["rows"][0]["reason"].as_str().unwrap().to_string();
    assert!(signal.starts_with("killed by a signal, not exit 2: "), "{signal}");
    assert_eq!(std::fs::read_to_string(dir.join("handed.toml")).unwrap(), scene);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.random]` the same seed gives the same scenes on every machine: the start of the
/// stream of seed 7 is pinned (each scene's name, `[trace.scene_hash]` and regimes), so a change
/// of the generator, or a platform whose arithmetic rounds otherwise, shows here. Written by
/// the generator itself; what makes the scenes right is their tests in `verify::random`.
#[test]
fn the_random_stream_is_pinned() {
    let body: String = (0..16)
        .map(|i| {
            let g = chalk::verify::random::generate(7, i);
            format!("{} {} {}\n", g.name, g.scene.hash(), g.about)
        })
        .collect();
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/golden/random"));
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("stream-7", body));
}

/// `[conformance.impl]` `[cli.exit]` an interrupt ends every run of the implementation still
/// going, with what it started, removes the work directory and exits 130 with a message, writing
/// no report. Here SIGINT goes to chalk alone, as the terminal's Ctrl-C does (the runs are in
/// groups of their own); each run starts a sleep in its group, notes its pid and waits for it.
/// Should the test fail, a guard kills chalk and the sleeps.
#[cfg(target_os = "linux")]
#[test]
fn an_interrupt_ends_the_runs_and_removes_the_work_directory() {
    use std::time::{Duration, Instant};
    struct Reap(Vec<u32>);
    impl Drop for Reap {
        fn drop(&mut self) {
            for p in &self.0 {
                let _ = Command::new("sh").args(["-c", &format!("kill -s KILL {p} 2>/dev/null")]).status();
            }
        }
    }
    let dir = tmp("interrupt");
    let tmpdir = dir.join("tmp");
    std::fs::create_dir_all(&tmpdir).unwrap();
    let d = dir.display();
    let slow = script(&dir, "slow.sh", &format!("sleep 300 & echo $! > {d}/n.$$; mv {d}/n.$$ {d}/sleep.$$; wait"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_chalk"))
        .env("TMPDIR", &tmpdir)
        .arg("conformance")
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--impl", &slow, "--scene", "resting", "--jobs", "2", "--timeout", "30"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut reap = Reap(vec![child.id()]);
    let sleeps = || -> Vec<u32> {
        let mut v: Vec<u32> = entries(&dir)
            .iter()
            .filter(|n| n.starts_with("sleep."))
            .map(|n| std::fs::read_to_string(dir.join(n)).unwrap().trim().parse().unwrap())
            .collect();
        v.sort_unstable();
        v
    };
    let start = Instant::now();
    while sleeps().len() < 2 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let pids = sleeps();
    reap.0.extend(&pids);
    assert_eq!(pids.len(), 2, "both rows' runs started");
    assert!(pids.iter().all(|&p| sleep_alive(p)), "the sleeps run before the interrupt");
    assert!(Command::new("sh").args(["-c", &format!("kill -s INT {}", child.id())]).status().unwrap().success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(30), "chalk conformance did not end within 30 s of SIGINT");
        std::thread::sleep(Duration::from_millis(20));
    };
    reap.0.remove(0); // chalk is reaped: its pid is no longer its
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("chalk: interrupted: 2 running processes ended, no report written"), "{stderr}");
    let start = Instant::now();
    while pids.iter().any(|&p| sleep_alive(p)) && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!pids.iter().any(|&p| sleep_alive(p)), "a run's sleep outlived the interrupt");
    reap.0.clear();
    assert_eq!(entries(&tmpdir), Vec::<String>::new(), "the work directory is left behind");
    assert!(!dir.join("out").join("report.json").exists(), "a report of rows that did not run");
    let _ = std::fs::remove_dir_all(&dir);
}

fn report_rows(out: &Path) -> Vec<Value> {
    report(out)["rows"].as_array().unwrap().clone()
}

/// `[conformance.batch]` through the process edge: step mode against `chalk trace` one run per
/// step and one batch run per scene, its later starts as changes (`--batch`, `--batch changes`)
/// or whole (`--batch whole`), give the same rows, and they pass (`chalk trace` reads both
/// forms); `--batch` without `--impl`, `--batch` of another form, and `--jobs 0`, are refused.
#[cfg(unix)]
#[test]
fn step_mode_is_the_same_one_by_one_and_batched() {
    let dir = tmp("batch");
    let honest = format!("{} trace", env!("CARGO_BIN_EXE_chalk"));
    let scenes = ["--scene", "resume", "--scene", "pushout"];
    let mut runs = Vec::new();
    let forms = [
        ("one", vec!["--jobs", "2"]),
        ("batch", vec!["--batch"]),
        ("changes", vec!["--batch", "changes"]),
        ("whole", vec!["--batch", "whole"]),
    ];
    for (name, extra) in forms {
        let out = dir.join(name);
        let mut args = vec!["--impl", &honest, "--mode", "step"];
        args.extend(scenes);
        args.extend(extra);
        let o = conformance(&out, &args);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", String::from_utf8_lossy(&o.stdout));
        runs.push(report_rows(&out));
    }
    assert_eq!(runs[0].len(), 3);
    for r in &runs[1..] {
        assert_eq!(&runs[0], r);
    }
    let bogus = ["--impl", &honest, "--mode", "step", "--batch", "some"];
    for bad in [vec!["--batch"], vec!["--jobs", "0"], bogus.to_vec()] {
        let o = conformance(&dir.join("bad"), &bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(!o.stderr.is_empty());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.random]` through the process edge: a bug in one quantity is found and the shrunk
/// scene is written to `shrunk/` with both traces: the scene is valid and resumes, and the pair
/// still diverges; a second run may write over its own `shrunk/`, not over a stranger's. (The
/// finding and the shrinking are tested with implementations in Rust, in
/// `chalk::verify::differential`.)
#[cfg(unix)]
#[test]
fn random_scenes_find_and_shrink_a_divergence() {
    let dir = tmp("random");
    let exe = env!("CARGO_BIN_EXE_chalk");
    // one collision too many on every step from step 2 on that has some
    let buggy = script(
        &dir,
        "buggy.sh",
        &format!("{exe} trace \"$@\" | perl -pe 's/\"collisions\":([1-9][0-9]*)/q(\"collisions\":).($1+1)/e unless /^.\"step\":[01],/'"),
    );
    let out = dir.join("buggy");
    let o = conformance(&out, &["--random", "12", "--seed", "7", "--impl", &buggy, "--jobs", "2"]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    let rep = report(&out);
    assert_eq!(clause_status(&rep, "contact.touching"), "FAIL");
    let shrunk = out.join("shrunk");
    for f in ["scene.toml", "original.toml", "reference.jsonl", "implementation.txt", ".chalk-shrunk"] {
        assert!(shrunk.join(f).is_file(), "{f}");
    }
    let scene = std::fs::read_to_string(shrunk.join("scene.toml")).unwrap();
    assert!(scene.starts_with("# shrunk by chalk conformance --random from random-7-"), "{scene}");
    assert!(scene.contains("\n[start]\n"), "the shrunk scene resumes: {scene}");
    let note = rep["notes"][0].as_str().unwrap();
    assert!(note.contains(&format!("{}/scene.toml", shrunk.display())), "{note}");
    assert!(String::from_utf8_lossy(&o.stdout).lines().any(|l| l == note), "the note is printed");
    let v = Command::new(exe).args(["validate"]).arg(shrunk.join("scene.toml")).output().unwrap();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
    let c =
        Command::new(exe).args(["compare"]).arg(shrunk.join("reference.jsonl")).arg(shrunk.join("implementation.txt")).output().unwrap();
    assert_eq!(c.status.code(), Some(1), "the shrunk pair still diverges");
    // a second run may write over its own shrunk/, not over a stranger's
    let o = conformance(&out, &["--random", "3", "--seed", "7", "--impl", &buggy]);
    assert_eq!(o.status.code(), Some(1));
    std::fs::remove_file(shrunk.join(".chalk-shrunk")).unwrap();
    let o = conformance(&out, &["--random", "3", "--seed", "7", "--impl", &buggy]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("was not written by chalk conformance --random"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.impl]` `[cli.exit]`: bad harness arguments are exit 2 with the allowed range
/// (`--timeout`, an empty `--impl`, `--random` with `--scene`), before any directory is made;
/// an implementation that exits non-zero on a valid scene is an ERROR row naming its exit code
/// and the end of its stderr.
#[cfg(unix)]
#[test]
fn harness_arguments_and_a_failing_implementation() {
    let dir = tmp("args");
    for (args, needle) in [
        (&["--timeout", "0"][..], "--timeout must be a number of seconds in (0, 86400]; got 0"),
        (&["--timeout", "86401"][..], "--timeout must be a number of seconds in (0, 86400]; got 86401"),
        (&["--impl", " "][..], "--impl: empty command"),
        (&["--random", "3", "--scene", "resting"][..], "--random generates its own scenes in trajectory mode"),
    ] {
        let out = dir.join("never");
        let o = conformance(&out, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains(needle), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(!out.exists(), "{args:?}");
    }
    let broken = script(&dir, "broken.sh", "echo 'first line' >&2; echo 'out of memory' >&2; exit 3");
    let out = dir.join("broken");
    let o = conformance(&out, &["--impl", &broken, "--scene", "resting"]);
    assert_eq!(o.status.code(), Some(1));
    let rows = report_rows(&out);
    assert!(!rows.is_empty());
    for r in &rows {
        assert_eq!(r["status"], "ERROR", "{r}");
        let reason = r["reason"].as_str().unwrap();
        assert!(reason.starts_with("exit 3: ") && reason.contains("out of memory"), "{reason}");
    }
    // a command that does not exist: every row an ERROR saying it cannot start
    let out = dir.join("missing");
    let o = conformance(&out, &["--impl", "/no/such/implementation", "--scene", "resting"]);
    assert_eq!(o.status.code(), Some(1));
    for r in &report_rows(&out) {
        assert_eq!(r["status"], "ERROR", "{r}");
        assert!(r["reason"].as_str().unwrap().starts_with("cannot start \"/no/such/implementation\": "), "{r}");
    }
    // a scene that is not one of the embedded ones
    let o = conformance(&dir.join("x"), &["--scene", "no-such-scene"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no such scene"));
    // the longest timeout allowed is taken
    let o = conformance(&dir.join("long"), &["--impl", &broken, "--scene", "resting", "--timeout", "86400"]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[conformance.impl]` `[compare.modes]` `[conformance.random]` the oracle from Rust: an
/// implementation written as a Rust type (here this crate's own answers, passed on) is checked
/// through the public API on embedded scenes, whole and teacher-forced a run per step, and on
/// generated scenes; it passes every row, and each row is handed over as it is judged.
#[test]
fn the_oracle_runs_from_rust() {
    use chalk::verify::compare::{Mode, Policy};
    use chalk::verify::conformance::{Implementation, InProcess, RunFailure, Settings, Status, check};
    use std::time::Duration;
    struct Mine;
    impl Implementation for Mine {
        fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
            InProcess.run(scene_text, limit)
        }
    }
    let cases = conformance_cases();
    let chosen: Vec<_> = cases.iter().filter(|c| ["resting", "reject-range"].contains(&c.name.as_str())).collect();
    for mode in [Mode::Trajectory, Mode::Step] {
        let settings = Settings { mode, policy: Policy::default(), timeout: Duration::from_secs(10), jobs: 2 };
        let handed = std::sync::Mutex::new(0);
        let judged = check(&Mine, &settings, &chosen, &|_| *handed.lock().unwrap() += 1);
        assert_eq!((judged.len(), handed.into_inner().unwrap()), (3, 3));
        assert!(judged.iter().all(|j| j.row.status == Status::Pass && j.view.is_none()), "{mode:?}: {judged:?}");
        if mode == Mode::Trajectory {
            let random = chalk::verify::differential::check_random(&Mine, &settings, 3, 1, &|_| {});
            assert!(random.rows.iter().all(|r| r.status == Status::Pass) && random.shrunk.is_none(), "{:?}", random.rows);
        }
    }
}
