//! The command line: `[cli.exit]` `[cli.outputs.safety]` `[plan.outputs]` `[output.formats]`.

use crate::common;

use std::path::Path;
use std::process::Command;

fn chalk(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_chalk")).args(args).current_dir(dir).output().expect("runs")
}

fn tmp(name: &str) -> common::TempDir {
    common::TempDir::new("cli", name)
}

/// `[cli.exit]` `[output.formats]`: the default run writes the four files, and summary.json has
/// the promised fields; running again into the same directory replaces them.
#[test]
fn default_run_writes_the_four_files() {
    let d = tmp("default");
    let o = chalk(&["run", "--out", "out"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["trace.jsonl", "board.png", "chalk.ply", "chalk.obj", "summary.json"] {
        assert!(d.join("out").join(f).exists(), "{f}");
    }
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap();
    for k in ["steps", "marks", "receded", "corrections", "max_correction_iterations", "crossing_per_step_mean", "finite", "wall_s"] {
        assert!(!s[k].is_null(), "summary has {k}");
    }
    assert_eq!(s["steps"], chalk::write::builtin().steps());
    // [scene.builtin] [output.writing] the built-in scene writes: its summary says what
    for k in ["worn_volume_m3", "sliding_distance_m", "friction_work_j", "mean_speed_m_s", "hand_lag_max_m", "coverage"] {
        assert!(s[k].as_f64().is_some_and(|x| x > 0.0), "summary has {k} > 0: {}", s[k]);
    }
    // [trace.hash] the summary's hash is the SHA-256 of the file's bytes
    let bytes = std::fs::read(d.join("out/trace.jsonl")).unwrap();
    assert_eq!(s["trace_sha256"].as_str().unwrap(), chalk::trace::hash(std::str::from_utf8(&bytes).unwrap()));
    assert!(!d.join("out/.trace.jsonl.partial").exists());
    let again = chalk(&["run", "--out", "out"], &d);
    assert!(again.status.success());
}

/// `[cli.exit]` `[scene.ranges]`: a broken scene exits 2 and names the key; a missing file too.
#[test]
fn bad_scene_exits_2_naming_the_key() {
    let d = tmp("bad");
    std::fs::write(d.join("bad.toml"), "[board]\nmu_kinetic = -0.5\n").unwrap();
    for cmd in ["validate", "run"] {
        let mut args = vec![cmd, "bad.toml"];
        if cmd == "run" {
            args.extend(["--out", "o"]);
        }
        let o = chalk(&args, &d);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("board.mu_kinetic") && err.contains("line 2, column 14") && err.contains("[0, 100]"), "{err}");
    }
    assert!(!d.join("o").exists(), "nothing written for a bad scene");
    let o = chalk(&["validate", "missing.toml"], &d);
    assert_eq!(o.status.code(), Some(2));
    let o = chalk(&["run", "--frobnicate"], &d);
    assert_eq!(o.status.code(), Some(2), "usage error");
    std::fs::write(d.join("good.toml"), "[chalk]\nsides = 16\n").unwrap();
    let o = chalk(&["validate", "good.toml"], &d);
    assert_eq!(o.status.code(), Some(0));
    // an ordinary scene is reported as one, not as a batch of one start
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("good.toml: valid; ") && out.contains(" steps of 0.02 s, literal reading"), "{out}");
}

/// `[cli.outputs.safety]`: a directory with someone else's files is refused; the scene file is
/// never overwritten.
#[test]
fn refuses_to_overwrite_user_files() {
    let d = tmp("safety");
    std::fs::create_dir_all(d.join("mine")).unwrap();
    std::fs::write(d.join("mine/notes.txt"), "keep me").unwrap();
    let o = chalk(&["run", "--out", "mine"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(d.join("mine/notes.txt")).unwrap(), "keep me");
    std::fs::create_dir_all(d.join("o2")).unwrap();
    std::fs::write(d.join("o2/.chalk-output"), "").unwrap();
    std::fs::write(d.join("o2/summary.json"), "[chalk]\n").unwrap();
    let o = chalk(&["run", "o2/summary.json", "--out", "o2"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(d.join("o2/summary.json")).unwrap(), "[chalk]\n");
}

/// `[plan.outputs]` `[plan.stages]`: switched-off outputs are not written; --explain prints the plan.
#[test]
fn outputs_switched_off_are_not_written() {
    let d = tmp("off");
    std::fs::write(d.join("s.toml"), "[output]\nboard_png = false\nmesh = false\n[run]\nduration_s = 0.1\n").unwrap();
    let o = chalk(&["run", "s.toml", "--out", "o"], &d);
    assert!(o.status.success());
    assert!(d.join("o/trace.jsonl").exists() && d.join("o/summary.json").exists());
    assert!(!d.join("o/board.png").exists() && !d.join("o/chalk.ply").exists());
    let e = chalk(&["run", "s.toml", "--explain"], &d);
    let out = String::from_utf8_lossy(&e.stdout);
    assert!(out.contains("board.raster") && out.contains("left out") && out.contains("output.board_png = false"), "{out}");
    // the plan names its scene: the file (0.1 s at the default 0.02 s is 5 steps), or the
    // built-in scene (`[scene.builtin]`)
    assert!(out.starts_with("plan for s.toml (5 steps, "), "{out}");
    let e = chalk(&["run", "--explain"], &d);
    let out = String::from_utf8_lossy(&e.stdout);
    assert!(out.starts_with(&format!("plan for the built-in scene ({} steps, ", chalk::write::builtin().steps())), "{out}");
}

/// `[output.mesh]` `[output.formats]`: chalk.obj is the valid exact hull of the stick's particles
/// (checked against the particles with the exact checker); with the float kernel the run
/// writes a mesh or says why not, and still succeeds.
#[test]
fn mesh_is_the_valid_hull_of_the_stick() {
    let d = tmp("mesh");
    std::fs::write(d.join("paper.toml"), "# every key at its default: the paper's setup\n").unwrap();
    let o = chalk(&["run", "paper.toml", "--out", "out"], &d);
    assert!(o.status.success());
    let text = std::fs::read_to_string(d.join("out/chalk.obj")).unwrap();
    let mesh = chalk::geom::parse_mesh(&text).unwrap();
    let mut sim = chalk::Simulation::new(&chalk::Scene::paper()).unwrap();
    sim.run_to_end();
    let pts = sim.stick().world_positions();
    let v = chalk::geom::validate_mesh(&pts, &mesh.vertices, &mesh.faces);
    assert!(v.is_empty(), "{v:?}");
    // 32 sides, two end rings: the corners of a prism
    assert_eq!(mesh.vertices.len(), 64);
    std::fs::write(d.join("float.toml"), "[output]\nmesh_kernel = \"float\"\n").unwrap();
    let o = chalk(&["run", "float.toml", "--out", "fl"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("fl/summary.json")).unwrap()).unwrap();
    assert!(s["mesh"]["kernel"] == "float" || s["mesh"]["error"].is_string(), "{}", s["mesh"]);
    std::fs::write(d.join("bad.toml"), "[output]\nmesh_kernel = \"fast\"\n").unwrap();
    let o = chalk(&["validate", "bad.toml"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("output.mesh_kernel"));
}

/// `[conformance.batch]`: `chalk validate` and `chalk trace` read a batch file; a bad start is
/// an input error (exit 2) naming its position.
#[test]
fn validate_and_trace_read_a_batch() {
    let d = tmp("batch");
    let scene = chalk::Scene::from_toml_str(&std::fs::read_to_string("scenes/conformance/pushout.toml").unwrap()).unwrap();
    let (trace, _) = chalk::verify::conformance::trace_run(&scene).unwrap();
    let starts = chalk::verify::teacher::reference_starts(&chalk::trace::decode(&trace).unwrap()).unwrap();
    let text = scene.batch_to_toml(&starts);
    std::fs::write(d.join("batch.toml"), &text).unwrap();
    let o = chalk(&["validate", "batch.toml"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        format!("batch.toml: valid batch of {} starts ([conformance.batch])", starts.len())
    );
    let o = chalk(&["trace", "batch.toml"], &d);
    assert!(o.status.success());
    let batch = chalk::Scene::batch_from_toml_str(&text).unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout), chalk::verify::conformance::batch_text(&batch).unwrap());
    // the third start recedes a particle that does not exist
    let mut bad = starts.clone();
    bad[2].receded = vec![u32::MAX];
    std::fs::write(d.join("bad.toml"), scene.batch_to_toml(&bad)).unwrap();
    for cmd in ["validate", "trace"] {
        let o = chalk(&[cmd, "bad.toml"], &d);
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("[[start]] 3"), "{cmd}: {err}");
    }
}

/// `chalk ARGS` with a reader that takes its first line and goes away: the line, and the exit.
fn first_line_then_close(args: &[&str], dir: &Path) -> (String, std::process::Output) {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let mut c = Command::new(env!("CARGO_BIN_EXE_chalk"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(c.stdout.take().unwrap()).read_line(&mut first).unwrap();
    // the reader is dropped here: chalk's next lines go to a closed pipe
    (first, c.wait_with_output().unwrap())
}

/// `[cli.exit]` a reader that stops early (`chalk hull-compare | head -1`, and each command that
/// streams to stdout: `points`, `hull` without `-o`, `trace`): chalk ends with 141 and says
/// nothing on stderr (the hull's summary line aside), never a panic; a stdout that cannot be
/// written for another reason (a full disk) is named, exit 2, by a command that prints as well.
#[test]
fn a_closed_stdout_ends_quietly() {
    let d = tmp("closed");
    let pts = chalk(&["points", "ball", "200000"], &d);
    std::fs::write(d.join("ball.txt"), &pts.stdout).unwrap();
    // each output meets the closed pipe: hull-compare's next row comes after that row's hulls are
    // timed (seconds after the reader went), the others' outputs are megabytes, more than a pipe
    // holds (64 KiB on Linux)
    for (args, head) in [
        (&["hull-compare", "--scale", "0.2"][..], "| set |"),
        (&["points", "ball", "1000000"][..], "3 chalk points ball"),
        (&["hull", "ball.txt"][..], "# convex hull by chalk"),
        (&["trace"][..], "{\"format\""),
    ] {
        let (first, o) = first_line_then_close(args, &d);
        assert!(first.starts_with(head), "{args:?}: {first}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {err}");
        assert!(err.lines().all(|l| l.starts_with("chalk hull: ")), "{args:?}: {err}");
    }
    // Linux's /dev/full: every write fails, "no space left"; both kinds of command say so, exit 2
    // (one that streams through its own writer, one that prints)
    #[cfg(target_os = "linux")]
    for args in [&["points", "ball", "1000"][..], &["default-scene"][..]] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_chalk")).args(args).stdout(full).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("chalk: cannot write to stdout: ") && !err.contains("panicked"), "{args:?}: {err}");
    }
}

/// `[cli.exit]` `[trace.scene_hash]` `[scene.format]` the smaller commands and options no other
/// test reaches: `validate --hash` (the hash and the bytes it hashes), `schema` in both forms,
/// `run --reading` (the summary says which), `run --out` onto a file (exit 2, the file kept),
/// `write` with neither text nor drawing (exit 2, nothing made), `trace --teacher` (our own trace forced on
/// itself gives it back).
#[test]
fn smaller_commands_and_options() {
    let d = tmp("smaller");
    std::fs::write(d.join("s.toml"), "[run]\nduration_s = 0.1\n").unwrap();
    let o = chalk(&["validate", "s.toml", "--hash"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let s = chalk::Scene::from_toml_str("[run]\nduration_s = 0.1\n").unwrap();
    assert!(out.starts_with(&format!("scene_hash {}\n{}\n", s.hash(), s.hash_input())), "{out}");
    assert!(out.contains("s.toml: valid; "), "{out}");

    let o = chalk(&["schema"], &d);
    let schema: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(schema, chalk::Scene::json_schema());
    let o = chalk(&["schema", "--markdown"], &d);
    assert_eq!(String::from_utf8_lossy(&o.stdout), chalk::Scene::keys_markdown());

    let o = chalk(&["run", "s.toml", "--reading", "wear", "--out", "w"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = std::fs::read_to_string(d.join("w/trace.jsonl")).unwrap();
    let header: serde_json::Value = serde_json::from_str(t.lines().next().unwrap()).unwrap();
    assert_eq!(header["reading"], "wear");
    assert_eq!(header["scene_hash"].as_str().unwrap(), s.with_reading(chalk::model::Reading::Wear).hash());

    std::fs::write(d.join("taken"), "mine\n").unwrap();
    let o = chalk(&["run", "s.toml", "--out", "taken"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out taken: exists and is not a directory"));
    assert_eq!(std::fs::read_to_string(d.join("taken")).unwrap(), "mine\n");

    let o = chalk(&["write", "--out", "nothing"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("required arguments were not provided"));
    assert!(!d.join("nothing").exists());

    let o = chalk(&["trace", "s.toml"], &d);
    assert!(o.status.success());
    std::fs::write(d.join("ref.jsonl"), &o.stdout).unwrap();
    let forced = chalk(&["trace", "s.toml", "--teacher", "ref.jsonl"], &d);
    assert!(forced.status.success(), "{}", String::from_utf8_lossy(&forced.stderr));
    assert_eq!(forced.stdout, o.stdout);
}

/// `[output.writing]` `[plan.stages]` a writing scene's summary holds the writing quantities
/// whatever `output.board_png` says: with the board switched off the deposit map is left out,
/// so `coverage` is null, and the rest are there (the built-in scene, shortened to 0.4 s).
#[test]
fn a_writing_summary_does_not_depend_on_the_board() {
    let d = tmp("writing-no-board");
    let mut scene = chalk::write::builtin().to_scene();
    scene.run.duration_s = 0.4;
    scene.output.board_png = false;
    std::fs::write(d.join("scene.toml"), scene.to_toml()).unwrap();
    let o = chalk(&["run", "scene.toml", "--out", "out"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!d.join("out/board.png").exists());
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap();
    for k in ["worn_volume_m3", "sliding_distance_m", "friction_work_j", "mean_speed_m_s", "hand_lag_max_m"] {
        assert!(s[k].as_f64().is_some_and(|x| x > 0.0), "summary has {k} > 0: {}", s[k]);
    }
    assert!(s["touching_s"].as_f64().is_some_and(|x| x > 0.0) && s["mean_normal_n"].as_f64().is_some());
    assert!(s.as_object().unwrap().contains_key("coverage") && s["coverage"].is_null(), "{}", s["coverage"]);
}
