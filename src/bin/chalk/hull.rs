//! `chalk hull`, `chalk check-hull` and `chalk hull-compare` (`[cli.hull]`): reading point and
//! mesh files, timing, printing. The geometry itself lives in the library (`chalk::geom`).

use chalk::num::vec::Vec3;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;

use chalk::geom::{self, ObjVertices};
use chalk::geom::{Exact, Float};
use chalk::geom::{Hull, HullError, HullOptions, Repair, convex_hull_with};
use chalk::geom::{Violation, validate, validate_mesh};

use crate::files::{Failure, Outcome, failure, read_text, shown, to_stdout};

/// Orientation kernel (`[hull.kernel]`).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum KernelArg {
    /// Shewchuk's adaptive exact orient3d.
    Exact,
    /// The plain f64 determinant (the paper's).
    Float,
}

/// The paper's silhouette repairs (`[hull.repair]`).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum RepairArg {
    /// A failed silhouette check is reported as a failure.
    None,
    /// Repairs A and B of paper section 4.
    Paper,
}

/// Which vertices the OBJ lists.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum VerticesArg {
    /// Every input point, in input order.
    All,
    /// Only the hull's vertices.
    Hull,
}

/// `chalk hull`.
#[derive(clap::Args)]
pub struct HullArgs {
    /// Point file, or `-` for stdin.
    input: PathBuf,
    /// Orientation kernel.
    #[arg(long, value_enum, default_value = "exact")]
    kernel: KernelArg,
    /// The paper's silhouette repairs (float kernel only).
    #[arg(long, value_enum, default_value = "none")]
    repair: RepairArg,
    /// Output OBJ file (stdout when omitted).
    #[arg(long, short = 'o')]
    out: Option<PathBuf>,
    /// Which points the OBJ lists as `v` lines (all: every input point, so face indices are
    /// input indices; above 100 000 points a note on stderr says so).
    #[arg(long, value_enum, default_value = "all")]
    vertices: VerticesArg,
    /// Also run the exact checker on the result (exit 1 if invalid).
    #[arg(long)]
    check: bool,
    /// Replace an existing -o file (a regular file only: never a directory, a device, a FIFO or
    /// a link).
    #[arg(long)]
    force: bool,
}

/// `chalk check-hull`.
#[derive(clap::Args)]
pub struct CheckHullArgs {
    /// Point file (plain or rbox format).
    points: PathBuf,
    /// Mesh file: OBJ, OFF (standard or as `qconvex o` writes it), or Qhull's `i` facet
    /// list (indices into POINTS).
    mesh: PathBuf,
    /// Reverse every face first (for meshes oriented clockwise seen from outside).
    #[arg(long)]
    flip: bool,
}

/// `chalk points`.
#[derive(clap::Args)]
pub struct PointsArgs {
    /// Kind of point set (`chalk points --list` names them).
    #[arg(required_unless_present = "list")]
    kind: Option<String>,
    /// Number of points (approximate for the chalk sticks and the lattice).
    #[arg(default_value_t = 1000)]
    n: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// List the kinds.
    #[arg(long)]
    list: bool,
}

/// `chalk hull-compare`.
#[derive(clap::Args)]
pub struct HullCompareArgs {
    /// Also write each point set (rbox format) and compare.json into DIR.
    dir: Option<PathBuf>,
    /// Size factor for the corpus (1: about 0.4 million points in all).
    #[arg(long, default_value_t = 1.0)]
    scale: f64,
    /// Add a point file of your own to the corpus (repeatable).
    #[arg(long)]
    add: Vec<PathBuf>,
}

/// `[cli.hull]` the longest line of a point file, bytes: three binary64 in full, with signs and
/// exponents, take under 100; 4096 is room for any spacing and a comment.
pub const MAX_POINT_LINE_BYTES: usize = 4096;

/// `[cli.hull]` the most bytes read of a point file: 4 GiB, about 50 million points of three
/// shortest round-trip decimals (the most `chalk points` writes is 50 million), so a file
/// with no end (`/dev/zero`, `yes`) is refused instead of read forever.
pub const MAX_POINT_FILE_BYTES: u64 = 4 << 30;

/// A point file, parsed.
fn read_points(path: &Path) -> Result<Vec<Vec3>, Failure> {
    let reader = crate::files::open_input(path)?;
    read_points_from(std::io::BufReader::new(reader.take(MAX_POINT_FILE_BYTES + 1)), path)
}

/// Stream the point file a line at a time ([`geom::PointParser`]), each line at most
/// [`MAX_POINT_LINE_BYTES`] and the file at most [`MAX_POINT_FILE_BYTES`]: a 10^6-point file is
/// never held whole, so peak memory is the points and the hull (`benches/qconvex.sh` measures it).
fn read_points_from(reader: impl BufRead, path: &Path) -> Result<Vec<Vec3>, Failure> {
    let mut parser = geom::PointParser::new();
    let bad = |e: geom::FormatError| Failure::input(format!("{}: {e}", shown(path)));
    let mut bytes = 0u64;
    for line in crate::files::BoundedLines::new(reader, MAX_POINT_LINE_BYTES) {
        let l = line.map_err(|(n, m)| Failure::input(format!("{}: line {n}: {m}", shown(path))))?;
        bytes += l.len() as u64 + 1;
        if bytes > MAX_POINT_FILE_BYTES {
            return Err(Failure::input(format!("{}: longer than {MAX_POINT_FILE_BYTES} bytes: not a point file chalk reads", shown(path))));
        }
        parser.line(&l).map_err(bad)?;
    }
    parser.finish().map_err(bad)
}

/// Run the hull with the chosen kernel.
pub fn run_hull(points: &[Vec3], kernel: KernelArg, repair: RepairArg) -> Result<Hull, HullError> {
    let opts = HullOptions { repair: if repair == RepairArg::Paper { Repair::Paper } else { Repair::None }, ..HullOptions::default() };
    match kernel {
        KernelArg::Exact => convex_hull_with::<Exact>(points, &opts),
        KernelArg::Float => convex_hull_with::<Float>(points, &opts),
    }
}

/// `[cli.outputs.safety]` where `-o` may write: nowhere but a new file, or an existing regular
/// file with `--force` (a directory, a device, a FIFO, a socket or a link is refused whatever
/// the flags: replacing `/dev/null` with a file is not writing to it). The directory and name.
fn out_place(o: &Path, force: bool) -> Result<(PathBuf, String), Failure> {
    if crate::files::output_target(o, "-o")?.is_some() && !force {
        return Err(Failure::input(format!("-o {}: exists; pass --force to replace it", o.display())));
    }
    let dir = match o.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = o.file_name().ok_or_else(|| Failure::input(format!("-o {}: not a file name", o.display())))?;
    Ok((dir, name.to_string_lossy().into_owned()))
}

/// Write the OBJ to `-o` (as given, and as its directory and file name) through a temporary
/// file (`[cli.outputs.safety]`; a failure names `-o`), or to stdout.
fn write_out(out: Option<(&Path, &(PathBuf, String))>, text: &str) -> Outcome {
    match out {
        Some((o, (dir, name))) => crate::files::write_atomic(dir, name, text.as_bytes()).map_err(|mut f| {
            f.lines = f.lines.into_iter().map(|l| format!("-o {}: {l}", o.display())).collect();
            f
        }),
        None => to_stdout(|out| out.write_all(text.as_bytes())),
    }
}

/// Inputs of more points than this (a count) get a note on stderr that `--vertices all`, the
/// default, writes every input point (for a 10^6-point ball, 62 MB of OBJ for 10^4 vertices).
const NOTE_ALL_VERTICES_ABOVE: usize = 100_000;

/// `chalk hull IN [--kernel] [--repair] [-o OUT] [--vertices] [--check]`.
pub fn cmd_hull(a: &HullArgs) -> Outcome {
    if a.repair == RepairArg::Paper && a.kernel == KernelArg::Exact {
        return Err(Failure::input("--repair paper applies to --kernel float only: the exact kernel never needs a repair"));
    }
    if let Some(o) = &a.out
        && a.input != Path::new("-")
        && let (Ok(x), Ok(y)) = (a.input.canonicalize(), o.canonicalize())
        && x == y
    {
        return Err(Failure::input(format!("-o {}: that is the input file; it would be overwritten", o.display())));
    }
    let place = a.out.as_deref().map(|o| out_place(o, a.force)).transpose()?;
    let points = read_points(&a.input)?;
    let kname = if a.kernel == KernelArg::Exact { "exact" } else { "float" };
    let (t0, cpu0) = (Instant::now(), thread_cpu_ns());
    let hull = run_hull(&points, a.kernel, a.repair).map_err(|e| match e {
        HullError::Inconsistent { .. } => Failure {
            code: failure("", &e).code,
            lines: vec![format!("{}: {kname} kernel failed: {e} ([hull.kernel.float]); no mesh written", shown(&a.input))],
        },
        _ => Failure {
            code: failure("", &e).code,
            lines: vec![format!("{}: no hull: {e} ([hull.degenerate], [hull.input.range])", shown(&a.input))],
        },
    })?;
    // the CPU clock is read first, so its interval lies inside the wall clock's
    let cpu1 = thread_cpu_ns();
    let secs = t0.elapsed().as_secs_f64();
    let cpu = match (cpu0, cpu1) {
        (Some(a), Some(b)) => format!(" (cpu {:.1} ms)", b.saturating_sub(a) as f64 * 1e-6),
        _ => String::new(),
    };
    let nv = hull.vertices().len();
    let comments = vec![
        format!(
            "convex hull by chalk {} ({kname} kernel, repair {})",
            env!("CARGO_PKG_VERSION"),
            if a.repair == RepairArg::Paper { "paper" } else { "none" }
        ),
        format!("{} input points, {nv} hull vertices, {} faces", points.len(), hull.faces.len()),
    ];
    let which = if a.vertices == VerticesArg::All { ObjVertices::All } else { ObjVertices::Hull };
    if a.vertices == VerticesArg::All && points.len() > NOTE_ALL_VERTICES_ABOVE {
        eprintln!(
            "chalk hull: note: writing every one of the {} input points as an OBJ vertex (--vertices all, the default), of which {nv} are on the hull; --vertices hull writes only those",
            points.len()
        );
    }
    let obj = geom::write_obj(&points, &hull.faces, which, &comments);
    let r = &hull.repairs;
    eprintln!(
        "chalk hull: {} points, {nv} vertices, {} faces, {kname} kernel, {:.1} ms{cpu}, repairs fired {} (A {}, B {}; checks failed {})",
        points.len(),
        hull.faces.len(),
        secs * 1e3,
        r.fired(),
        r.clusters_dropped,
        r.holes_filled,
        r.checks_failed
    );
    write_out(a.out.as_deref().zip(place.as_ref()), &obj)?;
    if a.check {
        let v = validate(&points, &hull.faces);
        report(&v, nv, hull.faces.len());
        if !v.is_empty() {
            return Err(Failure::verdict(Vec::new()));
        }
    }
    Ok(())
}

/// This thread's CPU time so far, ns, to set the hull's time beside Qhull's `CPU seconds to
/// compute hull (after input)` on a busy machine (`benches/qconvex.sh`): the `cpu-time` crate's
/// thread clock, `clock_gettime(CLOCK_THREAD_CPUTIME_ID)` on Unix (Windows' `GetThreadTimes` is
/// coarser); None when the clock gives an error. (Linux's `/proc/thread-self/schedstat`, read
/// before, advances only at the scheduler's ticks, 4 ms here: a hull of 0.3 ms read 0 in 19 of
/// 20 tries and 3.988 ms in the 20th.)
fn thread_cpu_ns() -> Option<u64> {
    cpu_time::ThreadTime::try_now().ok().map(|t| t.as_duration().as_nanos() as u64)
}

fn report(v: &[Violation], nv: usize, nf: usize) {
    if v.is_empty() {
        eprintln!("valid: {nv} vertices, {nf} faces; closed oriented 2-manifold, Euler 2, convex, all points inside ([hull.validate])");
    }
    for x in v {
        eprintln!("INVALID {}: {x}", x.property());
    }
}

/// `chalk check-hull POINTS MESH`.
pub fn cmd_check_hull(a: &CheckHullArgs) -> Outcome {
    let points = read_points(&a.points)?;
    let text = read_text(&a.mesh)?;
    let mut mesh = geom::parse_mesh(&text).map_err(|e| Failure::input(format!("{}: {e}", shown(&a.mesh))))?;
    if a.flip {
        for f in &mut mesh.faces {
            f.swap(1, 2);
        }
    }
    let v = validate_mesh(&points, &mesh.vertices, &mesh.faces);
    let mut used: Vec<u32> = mesh.faces.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    println!(
        "{}: {} points; {}: {} vertices used, {} triangles",
        shown(&a.points),
        points.len(),
        shown(&a.mesh),
        used.len(),
        mesh.faces.len()
    );
    if v.is_empty() {
        println!(
            "valid: closed oriented 2-manifold, twins consistent, Euler 2, no reflex edge, every point inside or on, every vertex an input point ([hull.validate])"
        );
        return Ok(());
    }
    for x in &v {
        println!("INVALID {}: {x}", x.property());
    }
    if v.iter().any(|x| matches!(x, Violation::Reflex { .. })) {
        let flipped: Vec<[u32; 3]> = mesh.faces.iter().map(|f| [f[0], f[2], f[1]]).collect();
        let w = validate_mesh(&points, &mesh.vertices, &flipped);
        if !w.iter().any(|x| matches!(x, Violation::Reflex { .. } | Violation::OpenOrNonManifoldEdge { .. })) {
            println!(
                "hint: with every face reversed there is no reflex edge: the mesh is oriented inward (clockwise seen from outside; `qconvex i` writes facets so); {} checks it reversed",
                if a.flip { "without --flip" } else { "--flip" }
            );
        }
    }
    Err(Failure::verdict(Vec::new()))
}

/// The corpus with the user's files added.
fn compare_sets(a: &HullCompareArgs) -> Result<Vec<chalk::verify::corpus::PointSet>, Failure> {
    if !(a.scale.is_finite() && (0.001..=100.0).contains(&a.scale)) {
        return Err(Failure::input(format!("--scale {}: allowed range 0.001 to 100", a.scale)));
    }
    let mut sets = chalk::verify::corpus::corpus(a.scale);
    for f in &a.add {
        let text = read_text(f)?;
        let points = geom::parse_points(&text).map_err(|e| Failure::input(format!("{}: {e}", f.display())))?;
        sets.push(chalk::verify::corpus::PointSet {
            name: f.file_stem().map_or("file".into(), |s| s.to_string_lossy().into_owned()),
            about: format!("from {}", f.display()),
            points,
        });
    }
    Ok(sets)
}

/// Write each set in rbox format into DIR (never over a file of someone else's).
fn write_sets(d: &Path, sets: &[chalk::verify::corpus::PointSet]) -> Outcome {
    std::fs::create_dir_all(d).map_err(|e| Failure::input(format!("{}: cannot create: {e}", d.display())))?;
    let names = std::iter::once("compare.json".to_string()).chain(sets.iter().map(|s| format!("{}.txt", s.name)));
    for p in names.map(|n| d.join(n)) {
        if crate::files::output_target(&p, "DIR")?.is_some() && !is_ours(&p) {
            return Err(Failure::input(format!("{}: exists and was not written by chalk hull-compare; pick another DIR", p.display())));
        }
    }
    for s in sets {
        let mut text = format!("3 chalk hull-compare {}: {}\n{}\n", s.name, s.about, s.points.len());
        for q in &s.points {
            text.push_str(&format!("{:?} {:?} {:?}\n", q[0], q[1], q[2]));
        }
        crate::files::write_atomic(d, &format!("{}.txt", s.name), text.as_bytes())?;
    }
    Ok(())
}

/// Hulls at most this slow (ms) are timed three times, the best kept.
const RETIME_BELOW_MS: f64 = 2000.0;

/// The best (ms) of up to three calls of `time`, each a timed run: once the best so far is
/// slower than [`RETIME_BELOW_MS`] (so every run so far was), none is repeated.
fn best_of_three(mut time: impl FnMut() -> f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        best = best.min(time());
        if best > RETIME_BELOW_MS {
            break;
        }
    }
    best
}

/// One variant on one set: the best of up to three timed runs, and its verdict.
fn compare_row(points: &[Vec3], k: KernelArg, r: RepairArg) -> (String, usize, usize, usize, f64) {
    let mut result = None;
    let best = best_of_three(|| {
        let t0 = Instant::now();
        let h = run_hull(points, k, r);
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        result = Some(h);
        ms
    });
    let (status, nv, nf, fired) = match result.expect("ran") {
        Ok(h) => {
            let v = validate(points, &h.faces);
            let st = if v.is_empty() {
                "valid".to_string()
            } else {
                format!("INVALID: {}", v.iter().map(|x| x.property()).collect::<Vec<_>>().join(", "))
            };
            (st, h.vertices().len(), h.faces.len(), h.repairs.fired())
        }
        Err(e @ HullError::Inconsistent { .. }) => (format!("FAILED: {e}"), 0, 0, 0),
        Err(e) => (format!("no hull: {e}"), 0, 0, 0),
    };
    (status, nv, nf, fired, best)
}

/// `chalk hull-compare [DIR] [--scale S] [--add FILE]`.
pub fn cmd_hull_compare(a: &HullCompareArgs) -> Outcome {
    let sets = compare_sets(a)?;
    if let Some(d) = &a.dir {
        write_sets(d, &sets)?;
    }
    let variants = [
        ("exact", KernelArg::Exact, RepairArg::None),
        ("float", KernelArg::Float, RepairArg::None),
        ("float+paper", KernelArg::Float, RepairArg::Paper),
    ];
    println!("| set | points | variant | result | vertices | faces | repairs fired | time ms | time / exact |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for s in &sets {
        let mut exact_ms = f64::NAN;
        for (name, k, r) in variants {
            let (status, nv, nf, fired, best) = compare_row(&s.points, k, r);
            if name == "exact" {
                exact_ms = best;
            }
            println!(
                "| {} | {} | {name} | {status} | {nv} | {nf} | {fired} | {best:.2} | {:.2} |",
                s.name,
                s.points.len(),
                best / exact_ms
            );
            rows.push(serde_json::json!({"set": s.name, "points": s.points.len(), "variant": name, "result": status,
                "vertices": nv, "faces": nf, "repairs_fired": fired, "time_ms": best, "time_over_exact": best / exact_ms}));
        }
    }
    if let Some(d) = &a.dir {
        let text = serde_json::to_string_pretty(&serde_json::json!({"generator": "chalk hull-compare", "scale": a.scale, "rows": rows}))
            .expect("json")
            + "\n";
        crate::files::write_atomic(d, "compare.json", text.as_bytes())?;
    }
    let exact_invalid =
        rows.iter().filter(|r| r["variant"] == "exact" && r["result"].as_str().is_some_and(|t| t.starts_with("INVALID"))).count();
    println!("{} sets; exact hull invalid on {exact_invalid}", sets.len());
    if exact_invalid > 0 { Err(Failure::verdict(Vec::new())) } else { Ok(()) }
}

/// What marks `compare.json` as written by `chalk hull-compare` (its `generator` field).
const COMPARE_JSON_MARK: &str = "\"generator\": \"chalk hull-compare\"";

/// Whether `p` was written by `chalk hull-compare`: a set file by its first line, the report by
/// its `generator` (its first key), both in its first [`crate::files::MARKER_PREFIX_BYTES`]
/// (a huge file there is never read whole).
fn is_ours(p: &Path) -> bool {
    let json = p.extension().is_some_and(|e| e == "json");
    let mut head = Vec::new();
    let read = std::fs::File::open(p).and_then(|f| f.take(crate::files::MARKER_PREFIX_BYTES).read_to_end(&mut head));
    let t = String::from_utf8_lossy(&head);
    read.is_ok() && if json { t.contains(COMPARE_JSON_MARK) } else { t.starts_with("3 chalk hull-compare") }
}

/// Most points `chalk points` writes.
const MAX_GENERATED_POINTS: usize = 50_000_000;

/// `chalk points KIND N [--seed S]`: rbox-format points on stdout.
pub fn cmd_points(a: &PointsArgs) -> Outcome {
    if a.list {
        for (k, about) in chalk::verify::corpus::KINDS {
            println!("{k:<16} {about}");
        }
        return Ok(());
    }
    let kind = a.kind.as_deref().expect("clap requires KIND");
    let n = a.n;
    if !(1..=MAX_GENERATED_POINTS).contains(&n) {
        return Err(Failure::input(format!("N = {n}: allowed range 1 to {MAX_GENERATED_POINTS}")));
    }
    let pts = chalk::verify::corpus::generate(kind, n, a.seed).map_err(Failure::input)?;
    to_stdout(|out| {
        writeln!(out, "3 chalk points {kind} {n} --seed {}", a.seed)?;
        writeln!(out, "{}", pts.len())?;
        pts.iter().try_for_each(|p| writeln!(out, "{:?} {:?} {:?}", p[0], p[1], p[2]))
    })
}

#[cfg(test)]
mod tests {
    use super::{RETIME_BELOW_MS, best_of_three};

    /// hull-compare's timing: a hull at most [`RETIME_BELOW_MS`] slow is timed three times and
    /// the best kept (a slow run after a fast one changes nothing); one slower than that at its
    /// first run is not timed again. Each case gives the timings the runs would take and
    /// checks the best and the runs made.
    #[test]
    fn a_hull_is_timed_again_only_while_at_most_the_limit() {
        let timed = |times: &[f64]| {
            let mut runs = 0;
            let best = best_of_three(|| {
                runs += 1;
                times[runs - 1]
            });
            (best, runs)
        };
        assert_eq!(timed(&[5.0, 3.0, 4.0]), (3.0, 3));
        assert_eq!(timed(&[5.0, 9000.0, 4.0]), (4.0, 3));
        assert_eq!(timed(&[RETIME_BELOW_MS, RETIME_BELOW_MS, 1.0]), (1.0, 3));
        assert_eq!(timed(&[RETIME_BELOW_MS.next_up()]), (RETIME_BELOW_MS.next_up(), 1));
        assert_eq!(timed(&[9000.0]), (9000.0, 1));
    }
}
