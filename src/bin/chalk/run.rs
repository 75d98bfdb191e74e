//! `chalk run` and `chalk validate`: a scene in, the trace, the board, the mesh and the summary
//! out (`[run.loop]`, `[output.formats]`, `[cli.outputs.safety]`).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use chalk::StageId;
use chalk::model::ValidScene;
use chalk::{Simulation, export, trace};

use crate::files::{EXIT_NON_FINITE, Failure, Outcome, ReadingArg, failure, load_scene_in, scene_name};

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

/// The simulation of `scene`, its warnings printed: the model's (`[num.stability]`) and the
/// run's cost above the limits of `[scene.warnings]` (`chalk::estimate`: a trace over 1 GiB, a
/// run over a minute), before anything runs.
fn simulation(scene: &ValidScene, context: &str) -> Result<Simulation, Failure> {
    simulation_in(scene, context, None)
}

/// [`simulation`] of a scene read from `file` (its path, and for a batch the 0-based `[[start]]`):
/// an error the run finds names its key's line and column in the file (`[scene.ranges]`).
fn simulation_in(scene: &ValidScene, context: &str, file: Option<(&Path, Option<usize>)>) -> Result<Simulation, Failure> {
    let sim = Simulation::new(scene).map_err(|e| run_failure(context, file, &e))?;
    for (k, w) in sim.warnings() {
        eprintln!("chalk: warning: {k}: {w}");
    }
    for w in chalk::estimate(scene, sim.total_steps(), sim.summary().surface_particles).warnings() {
        eprintln!("chalk: warning: {w}");
    }
    Ok(sim)
}

/// `[scene.ranges]` a run's refusal of its scene, with the line and column of the key at fault
/// when the scene file writes it (the mass check's `chalk.density_kg_m3`, a `[start]` key).
fn run_failure(context: &str, file: Option<(&Path, Option<usize>)>, e: &chalk::RunError) -> Failure {
    let key = match e {
        chalk::RunError::Start(s) => s.key,
        chalk::RunError::Unreachable(_) => "chalk.density_kg_m3",
    };
    let place = file.and_then(|(p, start)| {
        let text = crate::files::read_text(p).ok()?;
        chalk::Scene::key_position(&text, key, start)
    });
    match place {
        Some((l, c)) if context.is_empty() => failure(&format!("line {l}, column {c}"), e),
        Some((l, c)) => failure(&format!("{context}: line {l}, column {c}"), e),
        None => failure(context, e),
    }
}

/// `chalk validate SCENE`.
pub fn cmd_validate(a: &ValidateArgs) -> Outcome {
    let mut batch = crate::trace::load_batch(&a.scene, None)?;
    if batch.len() > 1 {
        // [conformance.batch] each start is checked as the scene it stands for
        let name = a.scene.display().to_string();
        simulation_in(&batch[0], &format!("{name}: [[start]] 1"), Some((&a.scene, Some(0))))?;
        // each later start from the one before it, as `chalk trace` runs them
        let mut starts = chalk::Batch::new();
        for (k, scene) in batch.iter().enumerate() {
            starts.next(scene).map_err(|e| run_failure(&format!("{name}: [[start]] {}", k + 1), Some((&a.scene, Some(k))), &e))?;
        }
        println!("{name}: valid batch of {} starts ([conformance.batch])", batch.len());
        return Ok(());
    }
    // an ordinary scene file is a batch of one: it was read and checked above
    let scene = batch.pop().expect("a scene file is a batch of at least one scene");
    let sim = simulation_in(&scene, &a.scene.display().to_string(), Some((&a.scene, None)))?;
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
/// write over the scene file itself. Whether the directory was ours before (it held the marker).
fn prepare_out_dir(dir: &Path, scene: Option<&Path>, force: bool) -> Result<bool, Failure> {
    let err = |m: String| Failure::input(m);
    let ours = match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => return Err(err(format!("--out {}: exists and is not a directory", dir.display()))),
        Ok(_) => {
            let ours = std::fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.is_file());
            let mut entries = std::fs::read_dir(dir).map_err(|e| err(format!("--out {}: cannot list: {e}", dir.display())))?;
            if entries.next().is_some() && !ours && !force {
                return Err(err(format!(
                    "--out {}: the directory is not empty and was not written by chalk; pick an empty or new directory, or pass --force",
                    dir.display()
                )));
            }
            ours
        }
        Err(_) => {
            std::fs::create_dir_all(dir).map_err(|e| err(format!("--out {}: cannot create: {e}", dir.display())))?;
            false
        }
    };
    if let Some(scene) = scene
        && let (Ok(s), Ok(d)) = (scene.canonicalize(), dir.canonicalize())
        && OUTPUTS.iter().any(|name| s == d.join(name))
    {
        return Err(err(format!("the scene file {} would be overwritten by an output; move it or pick another --out", scene.display())));
    }
    if !ours {
        create_marker(dir)?;
    }
    Ok(ours)
}

/// `[cli.outputs.safety]` the marker, created exclusively (never through a link planted at its
/// name); one another run made a moment ago is kept (the lock then decides).
fn create_marker(dir: &Path) -> Outcome {
    use std::io::Write as _;
    let p = dir.join(MARKER);
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&p) {
        Ok(mut f) => f.write_all(MARKER_TEXT.as_bytes()).map_err(|e| Failure::input(format!("--out {}: cannot write: {e}", dir.display()))),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => crate::files::output_target(&p, "--out").map(|_| ()),
        Err(e) => Err(Failure::input(format!("--out {}: cannot write: {e}", dir.display()))),
    }
}

/// What the marker file says.
const MARKER_TEXT: &str = "This directory holds outputs of `chalk run`; chalk may replace its own files here.\n";

/// `[cli.outputs.safety]` a run's output set, written into a staging directory of its own
/// inside the output directory (`.chalk-staging-` and a random name, created exclusively) and
/// moved into place only when complete ([`OutputSet::commit`]): a failed or interrupted run
/// leaves the previous set whole and no partial file. The output directory is locked for the
/// run (an exclusive `flock` on its marker): a second run into it is refused, never mixed in.
pub struct OutputSet {
    dir: PathBuf,
    staging: PathBuf,
    written: Vec<&'static str>,
    /// Whether the directory carried the marker before this run: only then are old outputs
    /// this run does not write removed.
    was_ours: bool,
    committed: bool,
    #[cfg(unix)]
    _lock: nix::fcntl::Flock<std::fs::File>,
}

impl OutputSet {
    /// Prepare `dir` (`prepare_out_dir`), lock it and make the staging directory.
    pub fn begin(dir: &Path, scene: Option<&Path>, force: bool) -> Result<OutputSet, Failure> {
        let was_ours = prepare_out_dir(dir, scene, force)?;
        #[cfg(unix)]
        let lock = lock_dir(dir)?;
        remove_stale_staging(dir);
        let staging = loop {
            let p = dir.join(format!(".chalk-staging-{}", crate::files::random_suffix()));
            match std::fs::create_dir(&p) {
                Ok(()) => break p,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Failure::input(format!("--out {}: cannot write: {e}", dir.display()))),
            }
        };
        crate::files::list_for_interrupt(&staging);
        Ok(OutputSet {
            dir: dir.to_path_buf(),
            staging,
            written: Vec::new(),
            was_ours,
            committed: false,
            #[cfg(unix)]
            _lock: lock,
        })
    }

    /// A new file of the set, to be written and then [`OutputSet::add`]ed.
    fn temp(&self) -> Result<crate::files::TempFile, Failure> {
        crate::files::TempFile::create(&self.staging)
    }

    /// A finished file of the set, moved into the staging directory under its name.
    fn add(&mut self, name: &'static str, file: crate::files::TempFile) -> Outcome {
        file.persist(&self.staging.join(name))?;
        self.written.push(name);
        Ok(())
    }

    /// Write a whole file of the set.
    pub fn write(&mut self, name: &'static str, bytes: &[u8]) -> Outcome {
        let mut t = self.temp()?;
        t.write_all(bytes)?;
        self.add(name, t)
    }

    /// The names written so far, in order.
    pub fn written(&self) -> &[&'static str] {
        &self.written
    }

    /// `[cli.outputs.safety]` move the set into place, `summary.json` last: the old summary is
    /// removed first (a set without one is incomplete), every file renamed over its old one,
    /// the outputs of an earlier run this one did not write removed (chalk's own names, in a
    /// directory that carried the marker), then the summary. An interrupt waits for this.
    pub fn commit(mut self, summary: &[u8]) -> Outcome {
        self.write("summary.json", summary)?;
        crate::files::set_committing(true);
        let r = self.move_into_place();
        crate::files::set_committing(false);
        r
    }

    fn move_into_place(&mut self) -> Outcome {
        let fail = |name: &str, e: std::io::Error| Failure::input(format!("cannot write {}: {e}", name));
        let _ = std::fs::remove_file(self.dir.join("summary.json"));
        for name in self.written.iter().filter(|n| **n != "summary.json") {
            std::fs::rename(self.staging.join(name), self.dir.join(name)).map_err(|e| fail(name, e))?;
        }
        if self.was_ours {
            for name in OUTPUTS.iter().filter(|n| !self.written.contains(n)) {
                let p = self.dir.join(name);
                if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file() || m.file_type().is_symlink()) {
                    std::fs::remove_file(&p).map_err(|e| fail(name, e))?;
                }
            }
        }
        std::fs::rename(self.staging.join("summary.json"), self.dir.join("summary.json")).map_err(|e| fail("summary.json", e))?;
        self.committed = true;
        let _ = std::fs::remove_dir(&self.staging);
        crate::files::unlist(&self.staging);
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            crate::files::unlist(&self.staging);
        }
    }
}

/// `[cli.outputs.safety]` an exclusive lock on the output directory for the run: `flock` on its
/// marker (opened without following a link), which the system releases when the process ends
/// however it ends. A directory another run holds is refused, naming it.
#[cfg(unix)]
fn lock_dir(dir: &Path) -> Result<nix::fcntl::Flock<std::fs::File>, Failure> {
    use std::os::unix::fs::OpenOptionsExt;
    let marker = dir.join(MARKER);
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(nix::fcntl::OFlag::O_NOFOLLOW.bits())
        .open(&marker)
        .map_err(|e| Failure::input(format!("--out {}: cannot open {MARKER}: {e}", dir.display())))?;
    nix::fcntl::Flock::lock(f, nix::fcntl::FlockArg::LockExclusiveNonblock).map_err(|(_, e)| {
        Failure::input(format!(
            "--out {}: another chalk run is writing into this directory (its {MARKER} is locked: {e}); wait for it or pick another --out",
            dir.display()
        ))
    })
}

/// Remove the staging directories an earlier run left behind (one killed outright): only names
/// of ours, and only under the directory's lock.
fn remove_stale_staging(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(".chalk-staging-") || name.starts_with(".chalk-tmp-") {
            let p = e.path();
            let _ = if e.file_type().is_ok_and(|t| t.is_dir()) { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
        }
    }
}

/// The trace, streamed to a temporary file of the set with an incremental hash, added to the
/// set once complete (`[trace.hash]`).
struct TraceFile {
    file: crate::files::TempFile,
    hasher: trace::Hasher,
}

impl TraceFile {
    fn create(set: &OutputSet) -> Result<TraceFile, Failure> {
        Ok(TraceFile { file: set.temp()?, hasher: trace::Hasher::default() })
    }

    fn line(&mut self, line: &str) -> Outcome {
        self.hasher.update(line);
        self.hasher.update("\n");
        self.file.write_all(line.as_bytes())?;
        self.file.write_all(b"\n")
    }

    /// Add it to the set; the trace's SHA-256.
    fn finish(self, set: &mut OutputSet) -> Result<String, Failure> {
        set.add("trace.jsonl", self.file)?;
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
fn write_board(sim: &Simulation, set: &mut OutputSet) -> Result<serde_json::Value, Failure> {
    let raster = sim.board_raster();
    set.write("board.png", &export::png(&raster))?;
    Ok(serde_json::json!({
        "width_px": raster.width, "height_px": raster.height, "m_per_px": raster.m_per_px,
        "origin_uv_m": raster.origin_uv,
        "note": "board coordinates (u, v) in the board's frame [board.frame]; lower-left corner at origin_uv_m, u to the right, v up"
    }))
}

/// `chalk.ply`, `chalk.obj` and the mesh's entry in the summary (`[output.mesh]`).
fn write_mesh(sim: &Simulation, set: &mut OutputSet) -> Result<serde_json::Value, Failure> {
    // [fracture.run] the piece in the hand; a cut-off piece left the run and is not written
    let pts = sim.stick().held_world_positions();
    set.write("chalk.ply", export::ply_points(&pts).as_bytes())?;
    let cut_off = write_cut_off(sim, set)?;
    let mut info = match sim.mesh() {
        Ok(m) => {
            let comments = vec![
                format!("the worn chalk stick: convex hull of its {} particles, world frame, metres ([output.mesh])", m.points.len()),
                format!("{} kernel, {} vertices, {} faces", m.kernel, m.hull.vertices().len(), m.hull.faces.len()),
            ];
            let obj = chalk::geom::write_obj(&m.points, &m.hull.faces, chalk::geom::ObjVertices::Hull, &comments);
            set.write("chalk.obj", obj.as_bytes())?;
            serde_json::json!({"kernel": m.kernel, "vertices": m.hull.vertices().len(), "faces": m.hull.faces.len()})
        }
        Err(e) => {
            eprintln!("chalk: warning: no chalk.obj: the hull of the stick failed: {e}");
            serde_json::json!({"error": e.to_string()})
        }
    };
    if let Some(c) = cut_off {
        info["cut_off"] = c;
    }
    Ok(info)
}

/// `[fracture.pieces.shown]` `cut-off.ply` and `cut-off.obj` when the stick snapped: the pieces
/// cut off, where they broke (world frame, m): every particle in the PLY, and in the OBJ each
/// piece's exact convex hull, one closed shell per piece, from the tip. None (and no files) when
/// nothing was cut off.
fn write_cut_off(sim: &Simulation, set: &mut OutputSet) -> Result<Option<serde_json::Value>, Failure> {
    use chalk::geom::{Exact, convex_hull};
    let pieces = sim.stick().cut_off_pieces();
    if pieces.is_empty() {
        return Ok(None);
    }
    let all: Vec<chalk::Vec3> = pieces.iter().flatten().copied().collect();
    set.write("cut-off.ply", export::ply_points(&all).as_bytes())?;
    let mut faces = Vec::new();
    let mut base = 0u32;
    let mut counts = Vec::new();
    for p in &pieces {
        match convex_hull::<Exact>(p) {
            Ok(h) => {
                counts.push(serde_json::json!({"particles": p.len(), "vertices": h.vertices().len(), "faces": h.faces.len()}));
                faces.extend(h.faces.iter().map(|f| f.map(|v| v + base)));
            }
            Err(e) => {
                eprintln!("chalk: warning: no cut-off.obj: the hull of a cut-off piece failed: {e}");
                return Ok(Some(serde_json::json!({"pieces": pieces.len(), "particles": all.len(), "error": e.to_string()})));
            }
        }
        base += p.len() as u32;
    }
    let comments = vec![format!(
        "the pieces cut off the stick, where they broke ({} of them, {} particles): each its exact convex hull, a closed shell, world frame, metres ([fracture.pieces.shown])",
        pieces.len(),
        all.len()
    )];
    let obj = chalk::geom::write_obj(&all, &faces, chalk::geom::ObjVertices::Hull, &comments);
    set.write("cut-off.obj", obj.as_bytes())?;
    Ok(Some(serde_json::json!({"pieces": counts})))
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
fn write_render(sim: &Simulation, set: &mut OutputSet) -> Result<serde_json::Value, Failure> {
    match chalk::render::stick_on_board(sim) {
        Ok(raster) => {
            let png = export::png(&raster);
            set.write("render.png", &png)?;
            Ok(serde_json::json!({"width_px": raster.width, "height_px": raster.height, "sha256": sha256_hex(&png)}))
        }
        Err(e) => {
            eprintln!("chalk: warning: no render.png: the hull of the stick failed: {e}");
            Ok(serde_json::json!({"error": e.to_string()}))
        }
    }
}

/// Run `scene` into `dir`: the trace, the board, the mesh and the summary (and `extra` files,
/// name and bytes, written first), as one output set ([`OutputSet`]: staged, then moved into
/// place whole, `summary.json` last). `scene_path` is the user's scene file, never overwritten.
pub fn run_scene(scene: &ValidScene, scene_path: Option<&Path>, dir: &Path, opts: &Options, extra: &[(&'static str, &[u8])]) -> Outcome {
    let started = Instant::now();
    let mut sim = simulation_in(scene, "", scene_path.map(|p| (p, None)))?;
    crate::files::end_on_interrupt();
    let mut set = OutputSet::begin(dir, scene_path, opts.force)?;
    for (name, bytes) in extra {
        set.write(name, bytes)?;
    }
    let plan = sim.plan().clone();
    let mut trace_file = if plan.keeps(StageId::TraceEncode) { Some(TraceFile::create(&set)?) } else { None };
    if let Some(t) = trace_file.as_mut() {
        t.line(&trace::encode_header(&sim.header()))?;
    }
    run_steps(&mut sim, &mut trace_file, started)?;
    let lib_summary = sim.summary().clone();
    let trace_sha = trace_file.map(|t| t.finish(&mut set)).transpose()?;
    let board_info = if plan.keeps(StageId::BoardRaster) { write_board(&sim, &mut set)? } else { serde_json::Value::Null };
    let mesh_info = if plan.keeps(StageId::Mesh) { write_mesh(&sim, &mut set)? } else { serde_json::Value::Null };
    let render_info = if scene.output.render || opts.render { Some(write_render(&sim, &mut set)?) } else { None };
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
    summary["outputs"] = serde_json::json!(set.written());
    let text = serde_json::to_string_pretty(&summary).expect("summary") + "\n";
    set.commit(text.as_bytes())?;
    eprintln!(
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
            lines: vec![format!(
                "the run stopped at step {} {}; outputs hold the steps up to it",
                lib_summary.steps,
                lib_summary.stop_reason()
            )],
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
