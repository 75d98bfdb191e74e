//! `chalk run` and `chalk validate`: a scene in, the trace, the board, the mesh and the summary
//! out (`[run.loop]`, `[output.formats]`, `[cli.outputs.safety]`).

use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use chalk::StageId;
use chalk::model::ValidScene;
use chalk::{Simulation, export, trace};

use crate::files::{EXIT_NON_FINITE, Failure, Outcome, ReadingArg, failure, load_scene_in, scene_name, write_atomic};

/// `chalk run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene file (TOML 1.0); the built-in scene when omitted.
    scene: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, short = 'o', required_unless_present = "explain")]
    out: Option<PathBuf>,
    /// Print the plan (each stage, kept or left out, and why) and exit without running.
    #[arg(long)]
    explain: bool,
    /// Override the scene's run.reading.
    #[arg(long, value_enum)]
    reading: Option<ReadingArg>,
    /// Write into DIR even if it holds files chalk did not write (ours are still replaced
    /// only by complete new files).
    #[arg(long)]
    force: bool,
    /// Also write render.png, the worn stick on the board ([render.output]), as if the scene
    /// set output.render = true (the scene and its hash are unchanged).
    #[arg(long)]
    render: bool,
}

/// `chalk validate`.
#[derive(clap::Args)]
pub struct ValidateArgs {
    /// Scene file.
    scene: PathBuf,
    /// Also print the scene hash and the bytes it hashes ([trace.scene_hash]).
    #[arg(long)]
    hash: bool,
}

/// The files `chalk run` writes, and the marker that says a directory is ours.
const OUTPUTS: &[&str] = &["trace.jsonl", "board.png", "chalk.ply", "chalk.obj", "summary.json", "scene.toml", "render.png"];
const MARKER: &str = ".chalk-output";
/// A run longer than this shows a progress bar (on a terminal).
const PROGRESS_AFTER: Duration = Duration::from_secs(1);

fn simulation(scene: &ValidScene, context: &str) -> Result<Simulation, Failure> {
    let sim = Simulation::new(scene).map_err(|e| failure(context, &e))?;
    for (k, w) in sim.warnings() {
        eprintln!("chalk: warning: {k}: {w}");
    }
    Ok(sim)
}

/// `chalk validate SCENE`.
pub fn cmd_validate(a: &ValidateArgs) -> Outcome {
    let mut batch = crate::trace::load_batch(&a.scene, None)?;
    if batch.len() > 1 {
        // [conformance.batch] each start is checked as the scene it stands for
        let name = a.scene.display().to_string();
        simulation(&batch[0], &format!("{name}: [[start]] 1"))?;
        for (k, scene) in batch.iter().enumerate().skip(1) {
            Simulation::new(scene).map_err(|e| failure(&format!("{name}: [[start]] {}", k + 1), &e))?;
        }
        println!("{name}: valid batch of {} starts ([conformance.batch])", batch.len());
        return Ok(());
    }
    // an ordinary scene file is a batch of one: it was read and checked above
    let scene = batch.pop().expect("a scene file is a batch of at least one scene");
    let sim = simulation(&scene, &a.scene.display().to_string())?;
    if a.hash {
        println!("scene_hash {}\n{}", scene.hash(), scene.hash_input());
    }
    println!(
        "{}: valid; {} particles ({} on the surface), {} steps of {} s, {} reading",
        a.scene.display(),
        sim.summary().particles,
        sim.summary().surface_particles,
        sim.total_steps(),
        scene.run.timestep_s,
        scene.run.reading.as_str()
    );
    Ok(())
}

/// `[cli.outputs.safety]`: refuse a directory holding files chalk did not write, and refuse to
/// write over the scene file itself.
fn prepare_out_dir(dir: &Path, scene: Option<&Path>, force: bool) -> Outcome {
    let err = |m: String| Failure::input(m);
    if dir.exists() {
        if !dir.is_dir() {
            return Err(err(format!("--out {}: exists and is not a directory", dir.display())));
        }
        let ours = dir.join(MARKER).exists();
        let entries: Vec<_> =
            std::fs::read_dir(dir).map_err(|e| err(format!("--out {}: cannot list: {e}", dir.display())))?.filter_map(|e| e.ok()).collect();
        if !entries.is_empty() && !ours && !force {
            return Err(err(format!(
                "--out {}: the directory is not empty and was not written by chalk; pick an empty or new directory, or pass --force",
                dir.display()
            )));
        }
    } else {
        std::fs::create_dir_all(dir).map_err(|e| err(format!("--out {}: cannot create: {e}", dir.display())))?;
    }
    if let Some(scene) = scene
        && let (Ok(s), Ok(d)) = (scene.canonicalize(), dir.canonicalize())
        && OUTPUTS.iter().any(|name| s == d.join(name))
    {
        return Err(err(format!("the scene file {} would be overwritten by an output; move it or pick another --out", scene.display())));
    }
    std::fs::write(dir.join(MARKER), "This directory holds outputs of `chalk run`; chalk may replace its own files here.\n")
        .map_err(|e| err(format!("--out {}: cannot write: {e}", dir.display())))
}

/// The trace, streamed to a temporary file with an incremental hash, renamed into place once
/// complete (`[trace.hash]`).
struct TraceFile {
    tmp: PathBuf,
    out: BufWriter<std::fs::File>,
    hasher: trace::Hasher,
}

impl TraceFile {
    fn create(dir: &Path) -> Result<TraceFile, Failure> {
        let tmp = dir.join(".trace.jsonl.partial");
        let f = std::fs::File::create(&tmp).map_err(|e| Failure::input(format!("cannot write {}: {e}", tmp.display())))?;
        Ok(TraceFile { tmp, out: BufWriter::new(f), hasher: trace::Hasher::default() })
    }

    fn line(&mut self, line: &str) -> Outcome {
        self.hasher.update(line);
        self.hasher.update("\n");
        writeln!(self.out, "{line}").map_err(|e| Failure::input(format!("cannot write {}: {e}", self.tmp.display())))
    }

    /// Flush, sync and rename into place; the trace's SHA-256.
    fn finish(self, dir: &Path) -> Result<String, Failure> {
        let tmp = self.tmp;
        let f = self.out.into_inner().map_err(|e| Failure::input(format!("cannot write {}: {e}", tmp.display())))?;
        f.sync_all().map_err(|e| Failure::input(format!("cannot write {}: {e}", tmp.display())))?;
        std::fs::rename(&tmp, dir.join("trace.jsonl")).map_err(|e| Failure::input(format!("cannot write trace.jsonl: {e}")))?;
        Ok(self.hasher.finish())
    }
}

/// `[cli.progress]` whether the progress bar is to be shown now: not yet shown, stderr a terminal (asked only when
/// the rest holds), and the run longer than [`PROGRESS_AFTER`] so far.
fn progress_due(shown: bool, terminal: impl Fn() -> bool, elapsed: Duration) -> bool {
    !shown && elapsed > PROGRESS_AFTER && terminal()
}

/// Take every step, streaming the records; a progress bar after [`PROGRESS_AFTER`] on a terminal.
fn run_steps(sim: &mut Simulation, trace: &mut Option<TraceFile>, started: Instant) -> Outcome {
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(sim.total_steps());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps ({eta} left)")
            .expect("template")
            .progress_chars("=> "),
    );
    let mut shown = false;
    while let Some(rec) = sim.step() {
        if let Some(t) = trace.as_mut() {
            t.line(&trace::encode_record(&rec))?;
        }
        if progress_due(shown, || std::io::stderr().is_terminal(), started.elapsed()) {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown = true;
        }
        bar.set_position(rec.step);
    }
    bar.finish_and_clear();
    Ok(())
}

/// `board.png` and its entry in the summary.
fn write_board(sim: &Simulation, dir: &Path) -> Result<serde_json::Value, Failure> {
    let raster = sim.board_raster();
    write_atomic(dir, "board.png", &export::png(&raster))?;
    Ok(serde_json::json!({
        "width_px": raster.width, "height_px": raster.height, "m_per_px": raster.m_per_px,
        "origin_uv_m": raster.origin_uv,
        "note": "board coordinates (u, v) in the board's frame [board.frame]; lower-left corner at origin_uv_m, u to the right, v up"
    }))
}

/// `chalk.ply`, `chalk.obj` and the mesh's entry in the summary (`[output.mesh]`).
fn write_mesh(sim: &Simulation, dir: &Path, written: &mut Vec<&'static str>) -> Result<serde_json::Value, Failure> {
    let pts = sim.stick().world_positions();
    write_atomic(dir, "chalk.ply", export::ply_points(&pts).as_bytes())?;
    written.push("chalk.ply");
    match sim.mesh() {
        Ok(m) => {
            let comments = vec![
                format!("the worn chalk stick: convex hull of its {} particles, world frame, metres ([output.mesh])", m.points.len()),
                format!("{} kernel, {} vertices, {} faces", m.kernel, m.hull.vertices().len(), m.hull.faces.len()),
            ];
            let obj = chalk::geom::write_obj(&m.points, &m.hull.faces, chalk::geom::ObjVertices::Hull, &comments);
            write_atomic(dir, "chalk.obj", obj.as_bytes())?;
            written.push("chalk.obj");
            Ok(serde_json::json!({"kernel": m.kernel, "vertices": m.hull.vertices().len(), "faces": m.hull.faces.len()}))
        }
        Err(e) => {
            eprintln!("chalk: warning: no chalk.obj: the hull of the stick failed: {e}");
            Ok(serde_json::json!({"error": e.to_string()}))
        }
    }
}

/// `chalk run [SCENE] --out DIR`.
pub fn cmd_run(a: &RunArgs) -> Outcome {
    let scene = load_scene_in(a.scene.as_deref(), a.reading)?;
    if a.explain {
        let sim = simulation(&scene, "")?;
        println!("plan for {} ({} steps, {} particles):", scene_name(a.scene.as_deref()), sim.total_steps(), sim.summary().particles);
        for s in &sim.plan().stages {
            println!("  {:<24} {:<9} {}", s.name, if s.kept { "kept" } else { "left out" }, s.why);
        }
        return Ok(());
    }
    let dir = a.out.as_deref().expect("clap requires --out without --explain");
    run_scene(&scene, a.scene.as_deref(), dir, &Options { force: a.force, render: a.render }, &[])
}

/// How `run_scene` writes.
pub struct Options {
    /// `--force`: write into a directory chalk did not make.
    pub force: bool,
    /// `--render`: write render.png whatever the scene's `output.render`.
    pub render: bool,
}

/// SHA-256 of bytes, lowercase hex.
fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// `[render.output]` `render.png` and its entry in the summary: the stick on the board at the
/// last step. A hull that fails is a warning, like `chalk.obj`'s.
fn write_render(sim: &Simulation, dir: &Path, written: &mut Vec<&'static str>) -> Result<serde_json::Value, Failure> {
    match chalk::render::stick_on_board(sim) {
        Ok(raster) => {
            let png = export::png(&raster);
            write_atomic(dir, "render.png", &png)?;
            written.push("render.png");
            Ok(serde_json::json!({"width_px": raster.width, "height_px": raster.height, "sha256": sha256_hex(&png)}))
        }
        Err(e) => {
            eprintln!("chalk: warning: no render.png: the hull of the stick failed: {e}");
            Ok(serde_json::json!({"error": e.to_string()}))
        }
    }
}

/// Run `scene` into `dir`: the trace, the board, the mesh and the summary (and `extra` files,
/// name and bytes, written first). `scene_path` is the user's scene file, never overwritten.
pub fn run_scene(scene: &ValidScene, scene_path: Option<&Path>, dir: &Path, opts: &Options, extra: &[(&'static str, &[u8])]) -> Outcome {
    let started = Instant::now();
    let mut sim = simulation(scene, "")?;
    prepare_out_dir(dir, scene_path, opts.force)?;
    for (name, bytes) in extra {
        write_atomic(dir, name, bytes)?;
    }
    let plan = sim.plan().clone();
    let mut trace_file = if plan.keeps(StageId::TraceEncode) { Some(TraceFile::create(dir)?) } else { None };
    if let Some(t) = trace_file.as_mut() {
        t.line(&trace::encode_header(&sim.header()))?;
    }
    run_steps(&mut sim, &mut trace_file, started)?;
    let lib_summary = sim.summary().clone();
    let mut written: Vec<&str> = extra.iter().map(|e| e.0).collect();
    let trace_sha = match trace_file {
        Some(t) => {
            written.push("trace.jsonl");
            Some(t.finish(dir)?)
        }
        None => None,
    };
    let board_info = if plan.keeps(StageId::BoardRaster) {
        written.push("board.png");
        write_board(&sim, dir)?
    } else {
        serde_json::Value::Null
    };
    let mesh_info = if plan.keeps(StageId::Mesh) { write_mesh(&sim, dir, &mut written)? } else { serde_json::Value::Null };
    let render_info = if scene.output.render || opts.render { Some(write_render(&sim, dir, &mut written)?) } else { None };
    let wall_s = started.elapsed().as_secs_f64();
    let mut summary = serde_json::to_value(&lib_summary).expect("summary");
    summary["wall_s"] = serde_json::json!(wall_s);
    summary["board_png"] = board_info;
    summary["scene_hash"] = serde_json::json!(scene.hash());
    if let Some(h) = trace_sha {
        summary["trace_sha256"] = serde_json::json!(h);
    }
    summary["mesh"] = mesh_info;
    if let Some(r) = render_info {
        summary["render_png"] = r;
    }
    if scene.writes() {
        // [output.writing] what a writing run wrote, whether or not its board is drawn
        let w = serde_json::to_value(sim.writing()).expect("writing summary");
        for (k, v) in w.as_object().expect("object") {
            summary[k] = v.clone();
        }
    }
    summary["outputs"] = serde_json::json!(written);
    let text = serde_json::to_string_pretty(&summary).expect("summary") + "\n";
    write_atomic(dir, "summary.json", text.as_bytes())?;
    let _ = writeln!(
        std::io::stderr(),
        "chalk: {} steps, {} marks, {} corrections, {:.1} particles crossing per step, {:.3} s -> {}",
        lib_summary.steps,
        lib_summary.marks,
        lib_summary.corrections,
        lib_summary.crossing_per_step_mean,
        wall_s,
        dir.display()
    );
    if !lib_summary.finite {
        return Err(Failure {
            code: EXIT_NON_FINITE,
            lines: vec![format!("the run stopped at step {} on a non-finite value; outputs hold the steps up to it", lib_summary.steps)],
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[cli.progress]` the progress bar appears once, on a terminal, after the first second: not on
    /// a pipe, not before, not a second time.
    #[test]
    fn progress_is_due_once_on_a_terminal_after_a_second() {
        let (yes, no) = (|| true, || false);
        let later = PROGRESS_AFTER + Duration::from_millis(1);
        assert!(progress_due(false, yes, later));
        assert!(!progress_due(false, no, later));
        assert!(!progress_due(false, yes, PROGRESS_AFTER));
        assert!(!progress_due(true, yes, later));
    }
}
