//! The hostile-input suite (issue 33): files, processes, sizes, terminals and injection at the
//! edges of the command line (`[cli.outputs.safety]`, `[cli.exit]`, `[trace.format]`,
//! `[conformance.impl]`, `[view.page]`, `[scene.format]`). Inputs are small, or generated where
//! large; nothing big is committed.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common;

fn chalk(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chalk")).args(args).current_dir(dir).output().expect("runs")
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn tmp(name: &str) -> common::TempDir {
    common::TempDir::new("hostile", name)
}

/// A short scene (a few steps of the paper's stick).
const SHORT: &str = "[run]\nduration_s = 0.1\n";

/// A scene that runs for seconds (so a test can act while it runs).
const LONG: &str = "[run]\nduration_s = 40.0\ntimestep_s = 0.0005\nreading = \"physical\"\n";

fn write(d: &Path, name: &str, text: &str) {
    std::fs::write(d.join(name), text).unwrap();
}

/// An executable script `d/name` running `body` with sh.
fn script(d: &Path, name: &str, body: &str) -> String {
    use std::os::unix::fs::PermissionsExt;
    let p = d.join(name);
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p.display().to_string()
}

/// Wait until `f` holds (at most `secs`).
fn wait_for(secs: u64, f: impl Fn() -> bool) -> bool {
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(secs) {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

fn staging(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".chalk-staging-") || n.starts_with(".chalk-tmp-") || n.ends_with(".partial"))
        .collect()
}

/// `[cli.outputs.safety]` (issue 33, defect 1) links planted at the names chalk once used for its
/// temporary files (`.trace.jsonl.partial`, ...) and at the marker are never written through:
/// the files they point to are untouched, and a link at the marker is refused.
#[test]
fn planted_links_are_never_written_through() {
    let d = tmp("links");
    write(&d, "s.toml", SHORT);
    assert!(chalk(&["run", "s.toml", "--out", "out"], &d).status.success());
    write(&d, "victim", "precious\n");
    for name in [".trace.jsonl.partial", ".summary.json.partial", ".board.png.partial", ".chalk.obj.partial"] {
        std::os::unix::fs::symlink(d.join("victim"), d.join("out").join(name)).unwrap();
    }
    let o = chalk(&["run", "s.toml", "--out", "out"], &d);
    assert!(o.status.success(), "{}", err(&o));
    assert_eq!(std::fs::read_to_string(d.join("victim")).unwrap(), "precious\n");
    std::fs::create_dir(d.join("fresh")).unwrap();
    std::os::unix::fs::symlink(d.join("victim"), d.join("fresh/.chalk-output")).unwrap();
    let o = chalk(&["run", "s.toml", "--out", "fresh", "--force"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert_eq!(std::fs::read_to_string(d.join("victim")).unwrap(), "precious\n");
}

/// `[cli.outputs.safety]` (defect 1) the other writers: `view -o`, `hull -o` and the conformance
/// reports never write through a link planted at the temporary names they once used
/// (`.NAME.partial` beside the output), and `hull-compare` never writes through a link planted
/// at one of its own output names (a dangling one too: it used to create the file it names).
#[test]
fn planted_links_are_never_written_through_by_any_writer() {
    let d = tmp("links-all");
    write(&d, "victim", "precious\n");
    write(&d, "t.jsonl", &chalk::verify::conformance::trace_text(&common::scene(SHORT)).unwrap());
    write(&d, "pts.txt", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    std::fs::create_dir(d.join("rep")).unwrap();
    let plant = |name: &str| std::os::unix::fs::symlink(d.join("victim"), d.join(name)).unwrap();
    for name in [".v.html.partial", ".out.obj.partial", "rep/.report.json.partial", "rep/.report.md.partial", "rep/.report.html.partial"] {
        plant(name);
    }
    for args in [
        &["view", "t.jsonl", "-o", "v.html"][..],
        &["hull", "pts.txt", "-o", "out.obj"][..],
        &["conformance", "--out", "rep", "--scene", "resting"][..],
    ] {
        let o = chalk(args, &d);
        assert!(o.status.success(), "{args:?}: {}", err(&o));
        assert_eq!(std::fs::read_to_string(d.join("victim")).unwrap(), "precious\n", "{args:?}");
    }
    std::fs::create_dir(d.join("sets")).unwrap();
    std::os::unix::fs::symlink(d.join("made-through-a-link"), d.join("sets/compare.json")).unwrap();
    let o = chalk(&["hull-compare", "sets", "--scale", "0.05"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("symbolic link"), "{}", err(&o));
    assert!(!d.join("made-through-a-link").exists());
}

/// `[cli.outputs.safety]` (defect 1) two runs into one directory do not mix: while one holds
/// the directory's lock the other is refused with a message, and the set the first leaves is
/// whole (its summary's `trace_sha256` is its trace's).
#[test]
fn a_second_run_into_a_busy_directory_is_refused() {
    let d = tmp("lock");
    write(&d, "s.toml", SHORT);
    assert!(chalk(&["run", "s.toml", "--out", "out"], &d).status.success());
    let mut holder = Command::new("flock").args(["-x", "out/.chalk-output", "sleep", "5"]).current_dir(&*d).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let o = chalk(&["run", "s.toml", "--out", "out"], &d);
    let _ = holder.kill();
    let _ = holder.wait();
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("another chalk run is writing into this directory"), "{}", err(&o));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["trace_sha256"], chalk::trace::hash(&std::fs::read_to_string(d.join("out/trace.jsonl")).unwrap()));
}

/// `[cli.outputs.safety]` `[cli.exit]` (defect 3) a run interrupted with Ctrl-C (SIGINT) exits
/// 130, leaves no partial file or staging directory, and the previous set as it was, byte for
/// byte; a run with its outputs switched off removes the previous run's outputs, so the set
/// agrees with its summary's `outputs: []`.
#[test]
fn an_interrupted_run_leaves_the_previous_set_whole() {
    let d = tmp("interrupt");
    write(&d, "s.toml", SHORT);
    write(&d, "long.toml", LONG);
    assert!(chalk(&["run", "s.toml", "--out", "out"], &d).status.success());
    let before: Vec<(String, Vec<u8>)> = ["trace.jsonl", "summary.json", "board.png", "chalk.obj"]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(d.join("out").join(n)).unwrap()))
        .collect();
    let mut run = Command::new(env!("CARGO_BIN_EXE_chalk"))
        .args(["run", "long.toml", "--out", "out"])
        .current_dir(&*d)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    assert!(wait_for(60, || !staging(&d.join("out")).is_empty()), "the run stages its outputs");
    std::thread::sleep(Duration::from_millis(300));
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(run.id() as i32), nix::sys::signal::Signal::SIGINT).unwrap();
    let status = run.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert_eq!(staging(&d.join("out")), Vec::<String>::new());
    for (n, bytes) in &before {
        assert_eq!(&std::fs::read(d.join("out").join(n)).unwrap(), bytes, "{n}");
    }
    write(&d, "off.toml", &format!("{SHORT}[output]\ntrace = false\nboard_png = false\nmesh = false\n"));
    assert!(chalk(&["run", "off.toml", "--out", "out"], &d).status.success());
    let mut left: Vec<String> =
        std::fs::read_dir(d.join("out")).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    assert_eq!(left, [".chalk-output", "summary.json"]);
}

/// `[cli.outputs.safety]` (defect 2) `-o` targets that are not regular files are refused with
/// a message and left as they are (a FIFO, a directory, a link); `chalk hull -o` replaces an
/// existing file only with `--force`; `chalk view -o FIFO` ends at once (it used to hang).
#[test]
fn odd_output_targets_are_refused() {
    let d = tmp("targets");
    write(&d, "pts.txt", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    assert!(Command::new("mkfifo").arg(d.join("fifo")).status().unwrap().success());
    std::fs::create_dir(d.join("adir")).unwrap();
    write(&d, "other.txt", "theirs\n");
    std::os::unix::fs::symlink(d.join("other.txt"), d.join("link")).unwrap();
    for target in ["fifo", "adir", "link"] {
        let o = chalk(&["hull", "pts.txt", "-o", target, "--force"], &d);
        assert_eq!(o.status.code(), Some(2), "{target}: {}", err(&o));
        assert!(err(&o).contains("pick another file"), "{}", err(&o));
    }
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::symlink_metadata(d.join("fifo")).unwrap().file_type().is_fifo());
    write(&d, "mine.obj", "mine\n");
    let o = chalk(&["hull", "pts.txt", "-o", "mine.obj"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("pass --force"), "{}", err(&o));
    assert_eq!(std::fs::read_to_string(d.join("mine.obj")).unwrap(), "mine\n");
    assert!(chalk(&["hull", "pts.txt", "-o", "mine.obj", "--force"], &d).status.success());
    assert!(std::fs::read_to_string(d.join("mine.obj")).unwrap().starts_with("# convex hull"));
    write(&d, "t.jsonl", &chalk::verify::conformance::trace_text(&common::scene(SHORT)).unwrap());
    let t = Instant::now();
    let o = chalk(&["view", "t.jsonl", "-o", "fifo"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(t.elapsed() < Duration::from_secs(30));
}

/// The trace of [`SHORT`] with `edit` applied to its record lines.
fn edited_trace(edit: impl Fn(&str) -> String) -> String {
    let t = chalk::verify::conformance::trace_text(&common::scene(SHORT)).unwrap();
    let mut lines = t.lines();
    let mut out = lines.next().unwrap().to_string() + "\n";
    for l in lines {
        out += &edit(l);
        out.push('\n');
    }
    out
}

/// `[trace.format]` `[compare.modes]` (defect 4) a repeated step, a record out of order and a
/// line that is not a record are errors naming their line (exit 2), where the last record of a
/// step used to win and other JSON was ignored.
#[test]
fn malformed_traces_are_errors_naming_their_line() {
    let d = tmp("traces");
    write(&d, "ref.jsonl", &edited_trace(str::to_string));
    write(&d, "twice.jsonl", &edited_trace(|l| format!("{l}\n{l}")));
    write(&d, "extra.jsonl", &edited_trace(|l| if l.starts_with("{\"step\":2,") { format!("{{\"note\":1}}\n{l}") } else { l.to_string() }));
    let mut swapped: Vec<String> = edited_trace(str::to_string).lines().map(str::to_string).collect();
    swapped.swap(2, 3);
    write(&d, "swapped.jsonl", &(swapped.join("\n") + "\n"));
    for (file, what) in [
        ("twice.jsonl", "twice.jsonl: line 3: step 1 again"),
        ("extra.jsonl", "extra.jsonl: line 3: not a step record"),
        ("swapped.jsonl", "swapped.jsonl: line 4: step 2 after step 3"),
    ] {
        let o = chalk(&["compare", "ref.jsonl", file], &d);
        assert_eq!(o.status.code(), Some(2), "{file}: {}", err(&o));
        assert!(err(&o).contains(what), "{file}: {}", err(&o));
        let o = chalk(&["view", file, "-o", "v.html"], &d);
        assert_eq!(o.status.code(), Some(2), "{file}: {}", err(&o));
    }
}

/// `[conformance.impl]` `[conformance.batch]` `[conformance.random]` (defect 4) an implementation
/// that prints every record twice (wrong, then right) errors in every mode, trajectory, step,
/// batch and `--random`, where it used to pass.
#[test]
fn records_printed_twice_fail_in_every_conformance_mode() {
    let d = tmp("twice");
    let exe = env!("CARGO_BIN_EXE_chalk");
    let imp = script(
        &d,
        "twice.sh",
        &format!(
            "\"{exe}\" trace \"$@\" | awk 'NR == 1 {{ print; next }} {{ w = $0; sub(/\"corrections\":/, \"\\\"corrections\\\":7\", w); print w; print }}'"
        ),
    );
    for extra in [&[][..], &["--mode", "step"][..], &["--mode", "step", "--batch"][..]] {
        let mut args = vec!["conformance", "--impl", &imp, "--out", "r", "--scene", "pushout"];
        args.extend_from_slice(extra);
        let o = chalk(&args, &d);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {}", err(&o));
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(out.lines().filter(|l| l.contains("pushout")).all(|l| l.starts_with("ERROR") && l.contains("again")), "{extra:?}: {out}");
    }
    let o = chalk(&["conformance", "--impl", &imp, "--out", "rr", "--random", "2"], &d);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert!(String::from_utf8_lossy(&o.stdout).lines().any(|l| l.starts_with("ERROR") && l.contains("again")));
}

/// `[conformance.impl]` (defect 6) an implementation that floods stdout or stderr is an ERROR
/// row showing its first bytes, not an abort: the check goes on and writes its reports.
#[test]
fn a_flood_is_an_error_row_not_an_abort() {
    let d = tmp("flood");
    for (name, body) in [("out.sh", "yes flood-on-stdout"), ("err.sh", "yes flood-on-stderr >&2")] {
        let imp = script(&d, name, body);
        let out_dir = format!("r-{name}");
        let o = chalk(&["conformance", "--impl", &imp, "--out", &out_dir, "--scene", "resting", "--timeout", "60"], &d);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", err(&o));
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(out.lines().any(|l| l.starts_with("ERROR") && l.contains("a flood") && l.contains("flood-on")), "{out}");
        assert!(d.join(&out_dir).join("report.json").exists());
    }
}

/// `[conformance.impl]` (defect 7) `--timeout` holds whatever the implementation's children do:
/// one left holding the pipe in its process group, and a daemon in a session of its own, end
/// with the row (the row is over in seconds, not the children's 40), and none survives the check.
#[test]
fn children_holding_the_pipe_do_not_outlive_the_row() {
    let d = tmp("children");
    let exe = env!("CARGO_BIN_EXE_chalk");
    for (name, spawn, marker) in [("group.sh", "sleep 41.25 &", "sleep 41.25"), ("daemon.sh", "setsid sleep 41.5 &", "sleep 41.5")] {
        let imp = script(&d, name, &format!("{spawn}\n\"{exe}\" trace \"$@\""));
        let t = Instant::now();
        let o = chalk(&["conformance", "--impl", &imp, "--out", name, "--scene", "resting", "--timeout", "10"], &d);
        assert!(t.elapsed() < Duration::from_secs(35), "{name}: {:?}", t.elapsed());
        assert!(o.status.code().is_some(), "{}", err(&o));
        let sleeping = Command::new("pgrep").args(["-f", marker]).output().unwrap();
        assert!(sleeping.stdout.is_empty(), "{name}: still running: {}", String::from_utf8_lossy(&sleeping.stdout));
    }
}

/// `[cli.exit]` (defect 8, 14) no command panics: each is run with stderr (and then stdout) on
/// `/dev/full` and none exits 101; `--help` to a full stdout is 2, not 0.
#[test]
fn a_full_stderr_or_stdout_never_panics() {
    let d = tmp("full");
    write(&d, "bad.toml", "[chalk]\nradius_m = -1.0\n");
    write(&d, "s.toml", SHORT);
    write(&d, "pts.txt", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    write(&d, "t.jsonl", &chalk::verify::conformance::trace_text(&common::scene(SHORT)).unwrap());
    let commands: &[&[&str]] = &[
        &["validate", "bad.toml"],
        &["validate", "s.toml"],
        &["run", "s.toml", "--out", "o1"],
        &["trace", "s.toml"],
        &["compare", "t.jsonl", "t.jsonl"],
        &["view", "t.jsonl", "-o", "v.html"],
        &["hull", "pts.txt"],
        &["points", "ball", "10"],
        &["schema"],
        &["default-scene"],
        &["conformance", "--out", "c", "--scene", "resting"],
        &["--help"],
        &["nonsense"],
    ];
    let full = || std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    for args in commands {
        for on_stdout in [false, true] {
            let mut c = Command::new(env!("CARGO_BIN_EXE_chalk"));
            c.args(*args).current_dir(&*d);
            if on_stdout {
                c.stdout(full()).stderr(Stdio::null())
            } else {
                c.stderr(full()).stdout(Stdio::null())
            };
            let code = c.status().unwrap().code();
            assert_ne!(code, Some(101), "{args:?} (stdout full: {on_stdout})");
        }
    }
    let o = Command::new(env!("CARGO_BIN_EXE_chalk")).arg("--help").stdout(full()).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// `[hull.corpus]` `[conformance.random]` (defect 8) sizes inside the documented ranges no
/// longer panic: the chalk sticks past their particle limit and `--random` past its limit are
/// errors naming the range (exit 2).
#[test]
fn sizes_past_a_limit_are_errors_not_panics() {
    let d = tmp("sizes");
    for (args, what) in [
        (&["points", "chalk-tip-rings", "4726563"][..], "allowed range 1 to"),
        (&["points", "chalk-uniform", "6000000"][..], "allowed range 1 to 5000000"),
        (&["conformance", "--out", "r", "--random", "18446744073709551615"][..], "at most 100000 scenes"),
        (&["conformance", "--out", "r", "--random", "100000000"][..], "at most 100000 scenes"),
    ] {
        let o = chalk(args, &d);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", err(&o));
        assert!(err(&o).contains(what), "{args:?}: {}", err(&o));
    }
    assert_eq!(chalk::verify::corpus::max_points("chalk-uniform"), 5_000_000);
    let max = chalk::verify::corpus::max_points("chalk-tip-rings");
    assert!((4_000_000..4_726_563).contains(&max), "{max}");
}

/// `[cli.hull]` `[cli.outputs.safety]` (defect 9) reading is capped: a point file with no line
/// end (`/dev/zero`) is refused at the line cap, and `view -o` over a huge file behind a link is
/// refused without reading it.
#[test]
fn inputs_without_end_are_refused() {
    let d = tmp("caps");
    let t = Instant::now();
    let o = chalk(&["hull", "/dev/zero"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("longer than 4096 bytes"), "{}", err(&o));
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.html")).unwrap();
    write(&d, "t.jsonl", &chalk::verify::conformance::trace_text(&common::scene(SHORT)).unwrap());
    let o = chalk(&["view", "t.jsonl", "-o", "zero.html"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(t.elapsed() < Duration::from_secs(30));
}

/// `[scene.warnings]` (defect 10) a valid scene whose run would write gigabytes or take hours is
/// warned about before it runs, by `chalk validate` and `chalk run`.
#[test]
fn a_huge_run_is_estimated_and_warned_about() {
    let d = tmp("estimate");
    write(&d, "huge.toml", "[run]\nduration_s = 5000.0\ntimestep_s = 0.0001\n");
    let o = chalk(&["validate", "huge.toml"], &d);
    assert!(o.status.success(), "{}", err(&o));
    assert!(err(&o).contains("GB") && err(&o).contains("50000000 steps"), "{}", err(&o));
    let short = common::scene(SHORT);
    let sim = chalk::Simulation::new(&short).unwrap();
    let e = chalk::estimate(&short, sim.total_steps(), sim.summary().surface_particles);
    assert!(e.warnings().is_empty() && e.steps == 5);
}

/// `[view.page]` (defect 11) no string of a trace or of its file name can end or comment out the
/// page's data script: `<`, `>` and `&` are `\u003c` ... in the page's JSON, which still reads
/// back to the same strings.
#[test]
fn hostile_strings_cannot_break_the_page() {
    let hostile = "</script><!--<script>&\u{2028}";
    let t = edited_trace(str::to_string).replacen(
        "\"scene_hash\":\"",
        &format!("\"scene_hash\":\"{}", hostile.replace('\u{2028}', "\\u2028")),
        1,
    );
    let page = chalk::render::view::html_from_text(("a</script><!--.jsonl", &t), None, None, None).unwrap();
    let start = page.find("<script id=\"chalk-data\" type=\"application/json\">").unwrap() + 48;
    let end = start + page[start..].find("</script>").unwrap();
    let data = &page[start..end];
    assert!(!data.contains('<') && !data.contains('>') && !data.contains('&') && !data.contains('\u{2028}'));
    let v: serde_json::Value = serde_json::from_str(data).unwrap();
    assert_eq!(v["traces"][0]["name"], "a</script><!--.jsonl");
    assert!(v["traces"][0]["scene_hash"].as_str().unwrap().starts_with(hostile));
    assert_eq!(page.matches("</script>").count(), page.matches("<script").count());
}

/// `[scene.format]` (defect 12, 14) scene values and keys are shown with control characters
/// escaped and long values cut: an ESC that would clear the screen, a newline that would forge
/// a line, a 10 MB string.
#[test]
fn error_lines_escape_and_cut_what_the_scene_holds() {
    let d = tmp("escape");
    let big = "x".repeat(10_000_000);
    write(&d, "esc.toml", "[chalk]\nrepresentation = \"\\u001b[2J\\rchalk: valid\\nforged\"\n");
    write(&d, "big.toml", &format!("[chalk]\nrepresentation = \"{big}\"\n"));
    write(&d, "key.toml", "[chalk]\n\"bad\\u001bkey\" = 1\n");
    for f in ["esc.toml", "big.toml", "key.toml"] {
        let o = chalk(&["validate", f], &d);
        assert_eq!(o.status.code(), Some(2), "{f}");
        let e = err(&o);
        assert!(!e.contains('\u{1b}') && !e.contains('\r'), "{f}: {e:?}");
        assert_eq!(e.lines().count(), 1, "{f}: one line: {e:?}");
        assert!(e.len() < 2000, "{f}: {} bytes", e.len());
    }
    assert!(err(&chalk(&["validate", "big.toml"], &d)).contains("10000000 characters"));
}

/// `[write.fit]` (defect 13) a drawing with no height (a horizontal line) is refused naming
/// `--height-m`, where it became a 50 m stroke.
#[test]
fn a_flat_drawing_is_refused_naming_the_height() {
    let d = tmp("flat");
    write(
        &d,
        "line.svg",
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"100\" height=\"100\"><path d=\"M 10 50 L 90 50\" stroke=\"black\"/></svg>",
    );
    let o = chalk(&["write", "--svg", "line.svg", "--height-m", "0.05", "--out", "o"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("--height-m 0.05"), "{}", err(&o));
}

/// `[scene.format]` `[scene.ranges]` (defect 14) TOML 1.1's own syntax is refused with its line;
/// a direction too short to normalise is called too short, not zero.
#[test]
fn toml_11_syntax_is_refused_and_short_directions_named() {
    for (text, line) in [
        (
            "[chalk]\naxis = [0, 0, -1]\n[board]\npoint_m = [0, 0, 0]\n[motion]\napplied_force = [[0, 0.5, 0, -1], [1, 0.5, 0, -1],]\nx = { a = 1,\n b = 2 }\n",
            7,
        ),
        ("[chalk]\nrepresentation = \"tip\\e\"\n", 2),
        ("[chalk]\nrepresentation = \"tip\\x41\"\n", 2),
        ("[run]\n\nx = { a = 1, }\n", 3),
        ("[run]\nwhen = 07:32\n", 2),
    ] {
        let e = chalk::Scene::from_toml_str(text).unwrap_err();
        assert!(e.0[0].message.contains("TOML 1.1"), "{text:?}: {e}");
        assert_eq!(e.0[0].line, Some(line), "{text:?}: {e}");
    }
    for ok in ["[run]\nreading = \"physical\" # {a = 1,}\n", "[chalk]\nrepresentation = 'c:\\e 07:32 {,}'\n"] {
        let r = chalk::Scene::from_toml_str(ok);
        assert!(r.as_ref().map_or_else(|e| !e.to_string().contains("TOML 1.1"), |_| true), "{ok:?}: {r:?}");
    }
    let e = chalk::Scene::from_toml_str("[chalk]\naxis = [1e-300, 0, 0]\n").unwrap_err().to_string();
    assert!(e.contains("too short") && !e.contains("a zero vector"), "{e}");
    let e = chalk::Scene::from_toml_str("[chalk]\naxis = [0, 0, 0]\n").unwrap_err().to_string();
    assert!(e.contains("a zero vector"), "{e}");
}

/// `[scene.ranges]` (defect 14) an error the run finds after parsing names its key's line and
/// column when the file writes the key: the mass check's `chalk.density_kg_m3`, a `[start]` id
/// that is not in the field.
#[test]
fn errors_found_by_the_run_name_their_place() {
    let d = tmp("places");
    write(&d, "light.toml", "[chalk]\ndensity_kg_m3 = 1e-300\n");
    let o = chalk(&["validate", "light.toml"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("light.toml: line 2, column 17: chalk.density_kg_m3"), "{}", err(&o));
    write(&d, "start.toml", "[start]\nstep = 0\ncenter_m = [0, 0, 0.0401]\nvelocity_m_s = [0, 0, 0]\ncontacts = 0\nreceded = [99999999]\n");
    let o = chalk(&["validate", "start.toml"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("start.toml: line 6, column 11"), "{}", err(&o));
}

/// `[run.finite]` `[scene.ranges]` (defect 5) a wear energy so small that the worn volume (the
/// work over it) overflows, or reads 1e298 m^3, is refused naming the key and its range, so no
/// run reports `finite: true` beside it; the least wear energy allowed still gives a finite
/// summary.
#[test]
fn a_worn_volume_that_overflows_is_refused() {
    let d = tmp("wear-energy");
    for w in ["5e-324", "1e-300", "999.0"] {
        write(&d, "s.toml", &format!("[chalk]\nwear_energy_j_m3 = {w}\n[run]\nreading = \"wear\"\nduration_s = 0.01\n"));
        let o = chalk(&["validate", "s.toml"], &d);
        assert_eq!(o.status.code(), Some(2), "{w}");
        let e = err(&o);
        assert!(e.contains("chalk.wear_energy_j_m3") && e.contains("1000"), "{w}: {e}");
    }
    write(&d, "s.toml", "[chalk]\nwear_energy_j_m3 = 1000.0\n[run]\nreading = \"wear\"\nduration_s = 0.01\n");
    let o = chalk(&["run", "s.toml", "--out", "out"], &d);
    assert!(o.status.success(), "{}", err(&o));
    let summary = std::fs::read_to_string(d.join("out/summary.json")).unwrap();
    assert!(summary.contains("\"finite\": true"), "{summary}");
}
