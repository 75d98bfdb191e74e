//! `chalk study convergence|stability` (`[study.convergence]`, `[study.stability]`): runs the
//! ladders and the matrix, times them (the clock lives here), plots, and writes the reports the
//! library renders.

use std::path::{Path, PathBuf};
use std::time::Instant;

use chalk::model::{Scene, ValidScene};
use chalk::study::convergence::{self, MARK, QUANTITIES, ReportHeader};
use chalk::study::{self, Metrics, Rung, stability, wear};

use crate::files::{self, Failure, Outcome, ReadingArg, failure, finish_progress, load_scene_in, progress_bar};

/// `chalk study`.
#[derive(clap::Subcommand)]
pub enum StudyCommand {
    /// Work-precision study: the scene at a ladder of timesteps and of particle resolutions,
    /// errors against the finest rung, fitted orders; convergence.{csv,json,md,svg} in DIR.
    Convergence(ConvergenceArgs),
    /// Stability matrix: at least 200 stiff and extreme cases from named grids, each in every
    /// reading, classified, then the fracture cases (grid "fracture": necks, extreme materials,
    /// spacings and loads, snapping runs); stability.{csv,json,md} in DIR.
    Stability(StabilityArgs),
    /// Wear study: worn volume against load, sliding distance, particle radius and tilt
    /// azimuth in each reading, with fitted exponents; wear.{csv,json,md,svg} in DIR.
    Wear(WearArgs),
    /// Line study: what the wear reading's line looks like after use, across resolutions,
    /// presses, a circle, a stick on its side, pushed and dragged, with verdicts;
    /// line.{csv,json,md} in DIR.
    Line(LineArgs),
    /// Fracture study: the stick's elastic network against beam theory over a spacing ladder,
    /// the observed orders, a nearly cut stick, the stress along the stick before the break and
    /// the solve's cost against a dense solve; and scenes/snap.toml's stress before it snaps and
    /// its pieces after; fracture.{csv,md,svg} and snap.{csv,svg} in DIR.
    Fracture(FractureArgs),
}

/// `chalk study fracture`.
#[derive(clap::Args)]
pub struct FractureArgs {
    /// Base scene (its stick); the built-in scene when omitted.
    scene: Option<PathBuf>,
    /// Report directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
}

/// `chalk study line`.
#[derive(clap::Args)]
pub struct LineArgs {
    /// Base scene (its stick, board and hand, in the wear reading); the built-in scene when
    /// omitted.
    scene: Option<PathBuf>,
    /// Report directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
    /// Leave out the two costliest runs (3 m of pre-wear, the finest spacing).
    #[arg(long)]
    quick: bool,
}

/// `chalk study wear`.
#[derive(clap::Args)]
pub struct WearArgs {
    /// Base scene (its stick, board and hand); the built-in scene when omitted.
    scene: Option<PathBuf>,
    /// Report directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
}

/// `chalk study convergence`.
#[derive(clap::Args)]
pub struct ConvergenceArgs {
    /// Scene file; the built-in scene when omitted.
    scene: Option<PathBuf>,
    /// Report directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
    /// Override the scene's run.reading.
    #[arg(long, value_enum)]
    reading: Option<ReadingArg>,
    /// Rungs of the timestep ladder dt0 / 2^k, the finest the reference.
    #[arg(long, default_value_t = 6)]
    dt_rungs: u32,
    /// Rungs of the resolution ladder (spacings / 2^k), the finest the reference.
    #[arg(long, default_value_t = 3)]
    resolution_rungs: u32,
    /// Runs per rung; the median wall time is reported.
    #[arg(long, default_value_t = 3)]
    repeats: u32,
}

/// `chalk study stability`.
#[derive(clap::Args)]
pub struct StabilityArgs {
    /// Report directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
    /// Only this grid (repeatable).
    #[arg(long)]
    grid: Vec<String>,
}

/// Dispatch `chalk study`.
pub fn cmd_study(which: &StudyCommand) -> Outcome {
    match which {
        StudyCommand::Convergence(a) => cmd_convergence(a),
        StudyCommand::Stability(a) => cmd_stability(a),
        StudyCommand::Wear(a) => cmd_wear(a),
        StudyCommand::Line(a) => cmd_line(a),
        StudyCommand::Fracture(a) => cmd_fracture(a),
    }
}

/// Refuse a report name holding a file this command did not write.
fn check_ours(dir: &Path, name: &str) -> Outcome {
    files::refuse_foreign(dir, name, |t| t.contains(MARK), "a chalk study report")
}

/// Write the reports; refuses to replace a file this command did not write.
fn write_reports(dir: &Path, reports: &[(&str, String)]) -> Outcome {
    for (name, text) in reports {
        check_ours(dir, name)?;
        files::write_atomic(dir, name, text.as_bytes())?;
    }
    Ok(())
}

/// A ladder's rungs: h and the scene.
type Ladder = Vec<(f64, ValidScene)>;

/// Validate every rung, so a bad ladder is refused before anything runs.
fn ladders(scene: &ValidScene, a: &ConvergenceArgs) -> Result<Vec<(&'static str, Ladder)>, Failure> {
    let mut out = Vec::new();
    for (name, l) in
        [("timestep", study::dt_ladder(scene, a.dt_rungs)), ("resolution", study::resolution_ladder(scene, a.resolution_rungs))]
    {
        let mut valid = Vec::new();
        for (h, s) in l {
            let s: Scene = s;
            let v = s.validate().map_err(|e| failure(&format!("the {name} ladder's rung h = {h:e} is not a valid scene"), &e))?;
            valid.push((h, v));
        }
        out.push((name, valid));
    }
    Ok(out)
}

/// Run each rung `repeats` times: its metrics and the median wall time.
fn run_ladder(ladder: &'static str, l: &[(f64, ValidScene)], repeats: u32, pb: &indicatif::ProgressBar) -> Result<Vec<Rung>, Failure> {
    let mut runs: Vec<(f64, f64, Metrics, f64)> = Vec::new();
    for (h, s) in l {
        let mut times = Vec::new();
        let mut m = None;
        for _ in 0..repeats {
            let t0 = Instant::now();
            m = Some(study::run_metrics(s).map_err(|e| failure(&format!("{ladder} rung h = {h:e}"), &e))?);
            times.push(t0.elapsed().as_secs_f64());
            pb.inc(1);
        }
        times.sort_by(f64::total_cmp);
        runs.push((*h, s.run.timestep_s, m.expect("repeats >= 1"), times[times.len() / 2]));
    }
    let reference = runs.last().expect("rungs").2.clone();
    Ok(runs
        .into_iter()
        .enumerate()
        .map(|(i, (h, timestep_s, m, wall))| Rung {
            ladder,
            rung: i,
            h,
            timestep_s,
            particles: m.particles,
            steps: m.steps,
            wall_s_median: wall,
            errors: study::rel_errors(&m, &reference).into_iter().map(|(q, e)| (q.to_string(), e)).collect(),
            metrics: m,
        })
        .collect())
}

/// `chalk study convergence`.
pub fn cmd_convergence(a: &ConvergenceArgs) -> Outcome {
    if !(2..=10).contains(&a.dt_rungs) || !(2..=6).contains(&a.resolution_rungs) {
        return Err(Failure::input(format!(
            "--dt-rungs must be in [2, 10] and --resolution-rungs in [2, 6]; got {} and {}",
            a.dt_rungs, a.resolution_rungs
        )));
    }
    if !(1..=50).contains(&a.repeats) {
        return Err(Failure::input(format!("--repeats must be in [1, 50]; got {}", a.repeats)));
    }
    let scene = load_scene_in(a.scene.as_deref(), a.reading)?;
    let ladders = ladders(&scene, a)?;
    files::create_dir(&a.out)?;
    for n in ["convergence.csv", "convergence.json", "convergence.md", "convergence.svg"] {
        check_ours(&a.out, n)?;
    }
    let total: u64 = ladders.iter().map(|(_, l)| l.len() as u64 * u64::from(a.repeats)).sum();
    let pb = progress_bar(total, "runs");
    let mut rungs = Vec::new();
    for (ladder, l) in &ladders {
        rungs.extend(run_ladder(ladder, l, a.repeats, &pb)?);
    }
    finish_progress(pb);
    let fits = convergence::fit_rows(&rungs, scene.run.reading);
    let scene_name = files::scene_name(a.scene.as_deref());
    let header = ReportHeader { scene_name: &scene_name, scene: &scene, repeats: a.repeats };
    let md = convergence::render_md(&header, &rungs, &fits);
    write_reports(
        &a.out,
        &[
            (
                "convergence.csv",
                format!("# {MARK} convergence; the finest rung of each ladder is the reference\n{}", convergence::render_csv(&rungs)),
            ),
            ("convergence.json", serde_json::to_string_pretty(&convergence::render_json(&header, &rungs, &fits)).expect("JSON") + "\n"),
            ("convergence.md", md.clone()),
            ("convergence.svg", plot(&rungs, &QUANTITIES)),
        ],
    )?;
    print!("{md}");
    println!("reports: {}", a.out.join("convergence.{csv,json,md,svg}").display());
    Ok(())
}

/// `convergence.svg`: relative error against wall time, one series per quantity and ladder.
/// `[study.convergence]` one line of the plot: the rungs of `ladder`, as (median wall time,
/// relative error of quantity `qi`), the rungs with no positive error left out (a log axis).
fn error_series(rungs: &[Rung], qi: usize, ladder: &str) -> Vec<(f64, f64)> {
    rungs
        .iter()
        .filter(|r| r.ladder == ladder)
        .filter_map(|r| r.errors[qi].1.filter(|x| on_log_axis(*x)).map(|e| (r.wall_s_median.max(1e-6), e)))
        .collect()
}

fn plot(rungs: &[Rung], quantities: &[&str]) -> String {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let pts: Vec<(f64, f64)> = rungs
            .iter()
            .flat_map(|r| r.errors.iter().filter_map(move |(_, e)| e.filter(|x| on_log_axis(*x)).map(|x| (r.wall_s_median.max(1e-6), x))))
            .collect();
        let frame = plot_range(&pts);
        let (x0, x1, y0, y1) = frame;
        let chart = drawable(frame).then(|| {
            ChartBuilder::on(&root)
                .caption("chalk study convergence: relative error against wall time", ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        });
        if let Some(Ok(mut chart)) = chart {
            let _ = chart.configure_mesh().x_desc("median wall time (s)").y_desc("relative error").draw();
            let colors = [RED, BLUE, GREEN, MAGENTA];
            for (qi, q) in quantities.iter().enumerate() {
                for (li, ladder) in ["timestep", "resolution"].iter().enumerate() {
                    let series = error_series(rungs, qi, ladder);
                    if series.is_empty() {
                        continue;
                    }
                    let c = colors[qi % colors.len()];
                    let style = if li == 0 { c.stroke_width(2) } else { c.mix(0.6).stroke_width(1) };
                    if let Ok(s) = chart.draw_series(LineSeries::new(series.clone(), style)) {
                        s.label(format!("{q} ({ladder})")).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                    }
                    let _ = chart.draw_series(series.iter().map(|p| Circle::new(*p, 3, c.filled())));
                }
            }
            let _ = chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw();
        }
        let _ = root.present();
    }
    svg
}

/// `chalk study stability`: the matrix, then the fracture cases (`[fracture.stability]`; the
/// grid `fracture`).
pub fn cmd_stability(a: &StabilityArgs) -> Outcome {
    let cases = study::stability_cases();
    let mut known = stability::grids(&cases);
    known.push(stability::FRACTURE_GRID);
    if let Some(bad) = a.grid.iter().find(|g| !known.contains(&g.as_str())) {
        return Err(Failure::input(format!("--grid {bad:?}: no such grid; the grids are {}", known.join(", "))));
    }
    files::create_dir(&a.out)?;
    for n in ["stability.csv", "stability.json", "stability.md"] {
        check_ours(&a.out, n)?;
    }
    let chosen: Vec<&study::Case> = cases.iter().filter(|c| a.grid.is_empty() || a.grid.iter().any(|g| g == c.grid)).collect();
    let fracture_cases =
        if a.grid.is_empty() || a.grid.iter().any(|g| g == stability::FRACTURE_GRID) { stability::fracture_cases() } else { Vec::new() };
    let pb = progress_bar((chosen.len() + fracture_cases.len()) as u64, "cases");
    let mut rows = Vec::new();
    for c in &chosen {
        let t0 = Instant::now();
        let mut row = stability::run_case(c);
        row.wall_s = t0.elapsed().as_secs_f64();
        rows.push(row);
        pb.inc(1);
    }
    let mut fracture_rows = Vec::new();
    for c in &fracture_cases {
        fracture_rows.push(stability::run_fracture_case(c));
        pb.inc(1);
    }
    finish_progress(pb);
    let summary = stability::summary(&rows);
    write_reports(
        &a.out,
        &[
            ("stability.csv", format!("# {MARK} stability\n{}", stability::render_csv(&rows))),
            ("stability.json", serde_json::to_string_pretty(&stability::render_json(&rows, &fracture_rows)).expect("JSON") + "\n"),
            ("stability.md", stability::render_md(&rows, &known) + &stability::render_fracture_md(&fracture_rows)),
        ],
    )?;
    println!("reports: {}", a.out.join("stability.{csv,json,md}").display());
    if !fracture_rows.is_empty() {
        println!("{}", stability::fracture_summary(&fracture_rows));
    }
    println!("{summary}");
    if rows.iter().any(|r| !r.finite) || fracture_rows.iter().any(|r| !r.finite) { Err(Failure::verdict(Vec::new())) } else { Ok(()) }
}

/// `chalk study wear`.
pub fn cmd_wear(a: &WearArgs) -> Outcome {
    let base = files::load_scene(a.scene.as_deref())?;
    let scene_name = files::scene_name(a.scene.as_deref());
    let cases = wear::wear_cases(&base).map_err(|e| Failure::input(format!("the wear study's scenes: {e}")))?;
    files::create_dir(&a.out)?;
    for n in ["wear.csv", "wear.json", "wear.md", "wear.svg"] {
        check_ours(&a.out, n)?;
    }
    let pb = progress_bar(cases.len() as u64, "runs");
    let mut rows = Vec::new();
    for c in &cases {
        rows.push(wear::run_wear_case(c).map_err(|e| Failure::input(format!("{} {:e}: {e}", c.sweep, c.value)))?);
        pb.inc(1);
    }
    finish_progress(pb);
    let verdicts = wear::verdicts(&rows);
    let md = wear::render_md(&scene_name, &rows, &verdicts);
    write_reports(
        &a.out,
        &[
            ("wear.csv", format!("# {MARK} wear\n{}", wear::render_csv(&rows))),
            ("wear.json", serde_json::to_string_pretty(&wear::render_json(&scene_name, &rows, &verdicts)).expect("JSON") + "\n"),
            ("wear.md", md.clone()),
            ("wear.svg", wear_plot(&rows)),
        ],
    )?;
    print!("{}", md.split("\n| sweep |").next().unwrap_or(&md));
    println!("reports: {}", a.out.join("wear.{csv,json,md,svg}").display());
    Ok(())
}

/// One case of `chalk study line` as run: its row and wall seconds, or what stopped it.
type LineRun = Result<(chalk::study::line_study::LineRow, f64), String>;

/// `chalk study line`: the cases on two threads (each run is independent and deterministic, so
/// the rows do not depend on the order they finish in), then the reports.
pub fn cmd_line(a: &LineArgs) -> Outcome {
    use chalk::study::line_study;
    let base = files::load_scene(a.scene.as_deref())?;
    if base.run.reading != chalk::model::Reading::Wear || base.hand.is_none() {
        return Err(Failure::input(
            "chalk study line: the base scene must be in the wear reading (run.reading = \"wear\") with a [hand]".to_string(),
        ));
    }
    let scene_name = files::scene_name(a.scene.as_deref());
    let cases = line_study::line_cases(&base, a.quick).map_err(|e| Failure::input(format!("the line study's scenes: {e}")))?;
    files::create_dir(&a.out)?;
    for n in ["line.csv", "line.json", "line.md"] {
        check_ours(&a.out, n)?;
    }
    let pb = progress_bar(cases.len() as u64, "runs");
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<Option<LineRun>>> = std::sync::Mutex::new(vec![None; cases.len()]);
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(cases.len()).max(1);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some(c) = cases.get(k) else { break };
                    let t0 = Instant::now();
                    let r = line_study::run_line_case(c)
                        .map(|row| (row, t0.elapsed().as_secs_f64()))
                        .map_err(|e| format!("{} {:e}: {e}", c.sweep, c.value));
                    results.lock().unwrap_or_else(std::sync::PoisonError::into_inner)[k] = Some(r);
                    pb.inc(1);
                }
            });
        }
    });
    finish_progress(pb);
    let mut rows = Vec::new();
    let mut times = Vec::new();
    for r in results.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner) {
        let (row, s) = r.expect("every case ran").map_err(Failure::input)?;
        rows.push(row);
        times.push(s);
    }
    let verdicts = line_study::line_verdicts(&rows);
    let mut md = line_study::render_md(&scene_name, &rows, &verdicts);
    md.push_str("\nWall time per run (s, two runs at a time): ");
    md.push_str(&rows.iter().zip(&times).map(|(r, s)| format!("{} {} {s:.1}", r.sweep, r.value)).collect::<Vec<_>>().join(", "));
    md.push('\n');
    write_reports(
        &a.out,
        &[
            ("line.csv", format!("# {MARK} line\n{}", line_study::render_csv(&rows))),
            ("line.json", serde_json::to_string_pretty(&line_study::render_json(&scene_name, &rows, &verdicts)).expect("JSON") + "\n"),
            ("line.md", md.clone()),
        ],
    )?;
    print!("{}", md.split("\n| sweep |").next().unwrap_or(&md));
    println!("reports: {}", a.out.join("line.{csv,json,md}").display());
    Ok(())
}

/// `wear.svg`: worn volume against load and against sliding distance, log-log, one series a
/// reading.
fn wear_plot(rows: &[wear::WearRow]) -> String {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 450)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let (left, right) = root.split_horizontally(500);
        for (area, sweep, xname) in [(left, "load", "mean normal force (N)"), (right, "distance", "sliding distance (m)")] {
            let pts: Vec<(f64, f64, &str)> = rows
                .iter()
                .filter(|r| r.sweep == sweep && on_log_axis(r.worn_volume_m3))
                .map(|r| (if sweep == "load" { r.mean_normal_n } else { r.sliding_distance_m }, r.worn_volume_m3, r.reading.as_str()))
                .filter(|p| on_log_axis(p.0))
                .collect();
            let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
            let frame = log_frame(&xy, (1.5, 3.0), (0.1, 10.0, 1e-12, 1e-6));
            if !drawable(frame) {
                continue;
            }
            let (x0, x1, y0, y1) = frame;
            let chart = ChartBuilder::on(&area)
                .caption(format!("{MARK} wear: worn volume against {sweep}"), ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale());
            let Ok(mut chart) = chart else { continue };
            let _ = chart.configure_mesh().x_desc(xname).y_desc("worn volume (m^3)").draw();
            for (reading, color) in [("literal", RED), ("physical", BLUE), ("wear", GREEN)] {
                let series: Vec<(f64, f64)> = pts.iter().filter(|p| p.2 == reading).map(|p| (p.0, p.1)).collect();
                if series.is_empty() {
                    continue;
                }
                if let Ok(s) = chart.draw_series(LineSeries::new(series.clone(), color.stroke_width(2))) {
                    s.label(reading).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
                }
                let _ = chart.draw_series(series.iter().map(|p| Circle::new(*p, 3, color.filled())));
            }
            let _ = chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw();
        }
        let _ = root.present();
    }
    svg
}

/// `[study.fracture]` the largest network the dense solve is timed on, unknowns: a dense
/// Cholesky of 3000 unknowns is 9e9 flops and 72 MB, seconds on a shared core.
const DENSE_MAX_UNKNOWNS: usize = 3000;

/// `chalk study fracture`: the library's comparisons, the solves timed here (the clock is the
/// command line's), the reports.
pub fn cmd_fracture(a: &FractureArgs) -> Outcome {
    use chalk::model::Material;
    use chalk::study::fracture as fs;
    let base = files::load_scene(a.scene.as_deref())?;
    let chalk = base.chalk.clone();
    let (material, held) = (Material::chalk(), 0.03);
    let bad = |e: chalk::model::FractureError| Failure::input(format!("the fracture study: {e}"));
    files::create_dir(&a.out)?;
    for n in ["fracture.csv", "fracture.md", "fracture.svg", "snap.csv", "snap.svg"] {
        check_ours(&a.out, n)?;
    }
    let rows: Vec<fs::BeamRow> =
        fs::SPACING_LADDER_M.iter().map(|&h| fs::beam_row(&chalk, material, held, h)).collect::<Result<_, _>>().map_err(bad)?;
    let necks = fs::neck_rows(&chalk, material, held).map_err(bad)?;
    let profile = fs::stress_profile(&chalk, material, held).map_err(bad)?;
    let costs: Vec<fs::CostRow> = fs::SPACING_LADDER_M.iter().map(|&h| solve_cost(&chalk, material, held, h)).collect::<Result<_, _>>()?;
    let snap_scene = chalk::Scene::from_toml_str(fs::SNAP_SCENE).map_err(|e| Failure::input(format!("scenes/snap.toml: {e}")))?;
    let snap = fs::snap_figure(&snap_scene).map_err(|e| Failure::input(format!("the fracture study's snap figure: {e}")))?;
    let md = fs::render_md(&chalk, material, held, &rows, &necks, &costs) + &fs::render_snap_md(&snap);
    let mut csv =
        format!("# {MARK} fracture: stress at 99 % of the breaking load, over the strength\ninterface_z_m,stress_over_strength\n");
    for (z, st) in &profile {
        csv.push_str(&format!("{z:e},{st:e}\n"));
    }
    let mut snap_csv = format!(
        "# {MARK} fracture: scenes/snap.toml, the stress along the stick in the steps before the break, over the strength\nstep,normal_n,distance_from_tip_m,stress_over_strength\n"
    );
    for l in &snap.lines {
        for (x, st) in &l.stress {
            snap_csv.push_str(&format!("{},{:e},{x:e},{st:e}\n", l.step, l.normal_n));
        }
    }
    write_reports(
        &a.out,
        &[
            ("fracture.csv", csv),
            ("fracture.md", md.clone()),
            ("fracture.svg", fracture_plot(&profile)),
            ("snap.csv", snap_csv),
            ("snap.svg", snap_plot(&snap)),
        ],
    )?;
    print!("{md}");
    println!("reports: {}", a.out.join("fracture.{csv,md,svg}").display());
    println!("         {}", a.out.join("snap.{csv,svg}").display());
    Ok(())
}

/// `[study.fracture]` timings per network and solver, of which the median is reported: the
/// machine is shared, and a single timing of a millisecond solve is noise.
const TIMING_REPEATS: usize = 5;

/// The median of `v` (sorted in place), s.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `[study.fracture]` time one network's sparse factorisation and re-solve and, when it is small
/// enough, faer's dense Cholesky of the same matrix; the two solutions compared.
fn solve_cost(
    chalk: &chalk::model::Chalk,
    material: chalk::model::Material,
    held: f64,
    spacing: f64,
) -> Result<chalk::study::fracture::CostRow, Failure> {
    use chalk::study::fracture as fs;
    use faer::linalg::solvers::Solve;
    let bad = |e: chalk::model::FractureError| Failure::input(format!("the fracture study: {e}"));
    let s = fs::shape(chalk, spacing, held);
    let loads = fs::tip_load(s.stations_z_m.len(), chalk::Vec3::new(1.0, 0.0, 0.0));
    // the median of TIMING_REPEATS fresh factorisations (a first solve: assembly, factor, condition
    // estimate and one solve) and of as many re-solves, the factor's time the difference
    let mut firsts = Vec::new();
    let mut resolves = Vec::new();
    let mut last = None;
    for _ in 0..TIMING_REPEATS {
        let mut net = chalk::model::Network::new(s.clone(), material).map_err(bad)?;
        let t0 = Instant::now();
        net.solve(&loads).map_err(bad)?;
        firsts.push(t0.elapsed().as_secs_f64());
        let t1 = Instant::now();
        let sol = net.solve(&loads).map_err(bad)?;
        resolves.push(t1.elapsed().as_secs_f64());
        last = Some((net, sol));
    }
    let (net, sol) = last.expect("at least one repeat");
    let sparse_solve_s = median(&mut resolves);
    let first = median(&mut firsts);
    let (n, lower) = net.lower_triangle();
    let x_sparse: Vec<f64> = (0..s.stations_z_m.len()).filter(|&k| !net.clamped()[k]).flat_map(|k| sol.displacement[k]).collect();
    let mut row = fs::CostRow {
        stations: s.stations_z_m.len(),
        unknowns: n,
        nonzeros: lower.len(),
        sparse_factor_s: (first - sparse_solve_s).max(0.0),
        sparse_solve_s,
        dense_factor_s: None,
        dense_solve_s: None,
        difference: None,
    };
    if n <= DENSE_MAX_UNKNOWNS {
        let mut k = faer::Mat::<f64>::zeros(n, n);
        for &(r, c, v) in &lower {
            k[(r, c)] = v;
            k[(c, r)] = v;
        }
        let mut rhs = faer::Mat::<f64>::zeros(n, 1);
        rhs[(0, 0)] = 1.0;
        let (mut factors, mut solves) = (Vec::new(), Vec::new());
        let mut x = faer::Mat::<f64>::zeros(n, 1);
        for _ in 0..TIMING_REPEATS {
            let t2 = Instant::now();
            let llt = k.llt(faer::Side::Lower).map_err(|e| Failure::input(format!("the fracture study's dense solve: {e:?}")))?;
            factors.push(t2.elapsed().as_secs_f64());
            let t3 = Instant::now();
            x = llt.solve(&rhs);
            solves.push(t3.elapsed().as_secs_f64());
        }
        row.dense_factor_s = Some(median(&mut factors));
        row.dense_solve_s = Some(median(&mut solves));
        let big = x_sparse.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let diff = x_sparse.iter().enumerate().fold(0.0f64, |a, (i, v)| a.max((v - x[(i, 0)]).abs()));
        row.difference = Some(diff / big);
    }
    Ok(row)
}

/// `[study.fracture]` the stress along the stick before the break: each interface's largest bond
/// stress over the strength, against z.
fn fracture_plot(profile: &[(f64, f64)]) -> String {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 400)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let x0 = profile.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let x1 = profile.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        if x0.is_finite() && x1 > x0 {
            let chart = ChartBuilder::on(&root)
                .caption(format!("{MARK} fracture: stress along the stick at 99 % of the breaking load"), ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, 0.0..1.1);
            if let Ok(mut chart) = chart {
                let _ =
                    chart.configure_mesh().x_desc("body z (m): held end left, tip right").y_desc("largest bond stress / strength").draw();
                let _ = chart.draw_series(LineSeries::new(profile.to_vec(), BLUE.stroke_width(2)));
                let _ = chart.draw_series(LineSeries::new(vec![(x0, 1.0), (x1, 1.0)], RED));
            }
        }
        let _ = root.present();
    }
    svg
}

/// `[fracture.figure]` the stress along the snapping stick of `scenes/snap.toml` in the steps
/// before it broke (over the strength; the grip shaded), and below it the pieces after: the
/// cut-off one in the rose of `render.png` (`[fracture.pieces.shown]`), the held one in chalk
/// grey, the grip hatched. Distances from the tip's station, mm.
fn snap_plot(fig: &chalk::study::fracture::SnapFigure) -> String {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 560)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let (top, bottom) = root.split_vertically(400);
        let x1 = 1e3 * fig.span_m;
        let grip = 1e3 * fig.grip_edge_m;
        let y1 = fig.lines.iter().flat_map(|l| l.stress.iter().map(|p| p.1)).fold(1.0f64, f64::max) * 1.1;
        let chart = ChartBuilder::on(&top)
            .caption(format!("{MARK} fracture: scenes/snap.toml, stress along the stick before it snaps"), ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x1, 0.0..y1);
        if let Ok(mut chart) = chart {
            let _ = chart
                .configure_mesh()
                .x_desc("distance from the tip's station (mm): tip left, held end right")
                .y_desc("largest bond stress / strength")
                .draw();
            let _ = chart.draw_series(std::iter::once(Rectangle::new([(grip, 0.0), (x1, y1)], RGBColor(225, 225, 225).filled())));
            let _ = chart
                .draw_series(LineSeries::new(vec![(0.0, 1.0), (x1, 1.0)], RED))
                .map(|s| s.label("strength").legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED)));
            let n = fig.lines.len().max(1);
            for (k, l) in fig.lines.iter().enumerate() {
                let last = k + 1 == fig.lines.len();
                let shade = (200.0 * (1.0 - (k as f64 + 1.0) / n as f64)) as u8;
                let color = if last { RGBColor(196, 106, 154) } else { RGBColor(shade, shade, 255) };
                let pts: Vec<(f64, f64)> = l.stress.iter().map(|&(x, s)| (1e3 * x, s)).collect();
                let what = if last { " (breaks)" } else { "" };
                let _ = chart.draw_series(LineSeries::new(pts, color.stroke_width(2))).map(|s| {
                    s.label(format!("step {}, normal force {:.2} N{what}", l.step, l.normal_n))
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)))
                });
            }
            let _ = chart.draw_series(std::iter::once(Text::new("held", (grip + 1.0, y1 * 0.95), ("sans-serif", 13))));
            let _ = chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw();
        }
        let chart = ChartBuilder::on(&bottom)
            .caption("after the break: the pieces", ("sans-serif", 14))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x1, 0.0..1.0);
        if let Ok(mut chart) = chart {
            let _ = chart.configure_mesh().disable_y_mesh().disable_y_axis().disable_x_mesh().draw();
            for &(a, b, held) in &fig.pieces {
                let (fill, label) =
                    if held { (RGBColor(238, 236, 226), "in the hand") } else { (RGBColor(196, 106, 154), "cut off, left where it broke") };
                let _ = chart.draw_series(std::iter::once(Rectangle::new([(1e3 * a, 0.3), (1e3 * b, 0.7)], fill.filled())));
                let _ = chart.draw_series(std::iter::once(Rectangle::new([(1e3 * a, 0.3), (1e3 * b, 0.7)], BLACK)));
                let _ = chart.draw_series(std::iter::once(Text::new(label, (1e3 * a + 1.0, 0.9), ("sans-serif", 13))));
            }
            let hatch: Vec<PathElement<(f64, f64)>> = (0..)
                .map(|k| grip + 2.0 * k as f64)
                .take_while(|&x| x + 2.0 <= x1)
                .map(|x| PathElement::new(vec![(x, 0.3), (x + 2.0, 0.7)], BLACK.mix(0.4)))
                .collect();
            let _ = chart.draw_series(hatch);
            let _ = chart.draw_series(std::iter::once(Text::new("grip", (grip + 1.0, 0.15), ("sans-serif", 13))));
        }
        let _ = root.present();
    }
    svg
}

/// The convergence plot's axes, `(x0, x1, y0, y1)`: from half the smallest to twice the largest
/// of the points' wall times and errors (a factor of 2 of room on each log axis), or a fixed
/// frame when there are none.
fn plot_range(pts: &[(f64, f64)]) -> (f64, f64, f64, f64) {
    log_frame(pts, (2.0, 2.0), (1e-3, 1.0, 1e-6, 1.0))
}

/// A log plot's axes `(x0, x1, y0, y1)` around positive points: each axis from its smallest
/// over the axis' factor of `room` to its largest times it, or `empty` without points.
fn log_frame(pts: &[(f64, f64)], (rx, ry): (f64, f64), empty: (f64, f64, f64, f64)) -> (f64, f64, f64, f64) {
    if pts.is_empty() {
        return empty;
    }
    let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    (x0 / rx, x1 * rx, y0 / ry, y1 * ry)
}

/// A value a log axis can show: finite and positive.
fn on_log_axis(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// A log plot's frame `(x0, x1, y0, y1)` that can be drawn: every bound finite and positive,
/// each axis increasing. plotters keeps looping on a log axis that is not (a frame the wrong
/// way round, or an infinite one), so a plot whose frame is not drawable is left without axes.
fn drawable((x0, x1, y0, y1): (f64, f64, f64, f64)) -> bool {
    [x0, x1, y0, y1].into_iter().all(on_log_axis) && x0 < x1 && y0 < y1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[study.convergence]` the plot's axes: a factor of 2 beyond the points each way, on
    /// both axes; a fixed frame without points.
    #[test]
    fn the_plot_range_has_a_factor_of_two_of_room() {
        assert_eq!(plot_range(&[(0.5, 0.01), (4.0, 0.2), (1.0, 0.001)]), (0.25, 8.0, 0.0005, 0.4));
        assert_eq!(plot_range(&[]), (1e-3, 1.0, 1e-6, 1.0));
    }

    /// `[study.wear]` the wear plot's axes: a factor of 1.5 of room on the load or distance axis
    /// and 3 on the volume axis (tiny volumes, so that `/` as `%` would show); a fixed frame
    /// without points.
    #[test]
    fn the_wear_plots_frame_has_room_on_each_axis() {
        let f = log_frame(&[(0.3, 3e-12), (1.2, 6e-10)], (1.5, 3.0), (0.1, 10.0, 1e-12, 1e-6));
        assert_eq!(f, (0.3 / 1.5, 1.2 * 1.5, 3e-12 / 3.0, 6e-10 * 3.0));
        assert_eq!(log_frame(&[], (1.5, 3.0), (0.1, 10.0, 1e-12, 1e-6)), (0.1, 10.0, 1e-12, 1e-6));
    }

    /// `[study.convergence]` `[study.wear]` a log axis shows finite positive values only, and
    /// a frame is drawn only if each bound is one and each axis increases (plotters loops on
    /// any other frame).
    #[test]
    fn a_log_plot_draws_only_a_frame_it_can() {
        assert!(on_log_axis(1e-300) && on_log_axis(1e300));
        assert!([0.0, -0.0, -1.0, f64::INFINITY, f64::NAN].into_iter().all(|v| !on_log_axis(v)));
        let ok = (0.25, 8.0, 5e-4, 0.4);
        assert!(drawable(ok));
        for k in 0..4 {
            for bad in [0.0, -1.0, f64::INFINITY, f64::NAN] {
                let mut v = [ok.0, ok.1, ok.2, ok.3];
                v[k] = bad;
                assert!(!drawable((v[0], v[1], v[2], v[3])), "bound {k} as {bad}");
            }
        }
        assert!(!drawable((1.0, 1.0, 1.0, 2.0)) && !drawable((1.0, 2.0, 1.0, 1.0)));
        assert!(!drawable((2.0, 1.0, 1.0, 2.0)) && !drawable((1.0, 2.0, 2.0, 1.0)));
    }

    /// `[study.wear]` `wear.svg` leaves out a run whose volume is not finite (an infinite
    /// volume would make the frame infinite and the panel empty): the load panel draws the two
    /// finite runs as two dots, the distance panel none, as if the infinite run were not there.
    #[test]
    fn the_wear_plot_leaves_out_an_infinite_volume() {
        let row = |v: f64, n: f64| wear::WearRow {
            sweep: "load",
            value: n,
            reading: "literal".into(),
            worn_volume_m3: v,
            sliding_distance_m: 0.0,
            mean_normal_n: n,
            friction_work_j: 0.0,
            receded: 0,
            coverage: None,
            mean_speed_m_s: 0.0,
            steps: 1,
            timestep_s: 1e-5,
        };
        let svg = wear_plot(&[row(1e-12, 0.5), row(4e-12, 1.0), row(f64::INFINITY, 2.0)]);
        assert_eq!(svg.matches("<circle").count(), 2, "{svg}");
        // and the infinite run changes nothing else: the plot is the one of the finite runs
        assert_eq!(svg, wear_plot(&[row(1e-12, 0.5), row(4e-12, 1.0)]));
    }

    /// `[study.convergence]` a plot line takes the rungs of its own ladder only, as (wall time,
    /// error) of its quantity, leaving out rungs whose error is zero or missing.
    #[test]
    fn a_plot_line_is_its_ladders_rungs() {
        let s = Scene::from_toml_str("[run]\nduration_s = 0.04\n").unwrap();
        let m = study::run_metrics(&s).unwrap();
        let rung = |ladder: &'static str, wall: f64, e: Option<f64>| Rung {
            ladder,
            rung: 0,
            h: 1.0,
            timestep_s: 1.0,
            particles: 1,
            steps: 1,
            wall_s_median: wall,
            metrics: m.clone(),
            errors: vec![("a".into(), e), ("b".into(), Some(0.5))],
        };
        let rungs = [
            rung("timestep", 2.0, Some(0.1)),
            rung("resolution", 3.0, Some(0.2)),
            rung("timestep", 4.0, Some(0.0)),
            rung("timestep", 5.0, None),
        ];
        assert_eq!(error_series(&rungs, 0, "timestep"), [(2.0, 0.1)]);
        assert_eq!(error_series(&rungs, 0, "resolution"), [(3.0, 0.2)]);
        assert_eq!(error_series(&rungs, 1, "timestep"), [(2.0, 0.5), (4.0, 0.5), (5.0, 0.5)]);
    }
}
