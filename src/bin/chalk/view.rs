//! `chalk view TRACE [OTHER] -o view.html` (`[view.cli]`, `[view.page]`): one self-contained
//! HTML page showing a trace step by step, or two side by side with their first divergence
//! marked. The scene comes from `--scene`, or is found among the built-in and the embedded
//! conformance scenes by the trace header's scene hash (`[view.scene]`).

use std::path::{Path, PathBuf};

use chalk::model::{Reading, ValidScene};
use chalk::render::view::{self, FirstDivergence};
use chalk::trace::Header;
use chalk::verify::compare::{self, Divergence, Mode, Policy};
use chalk::verify::conformance::{self, FailureView, Row};

use crate::files::{Failure, Outcome, TempFile, load_scene, refuse_foreign, stream_trace, trace_failure, write_atomic};

/// `chalk view`.
#[derive(clap::Args)]
pub struct ViewArgs {
    /// The trace (the reference, when OTHER is given).
    trace: PathBuf,
    /// A second trace of the same scene, shown beside the first with their first divergence.
    other: Option<PathBuf>,
    /// The page to write.
    #[arg(long, short = 'o')]
    out: PathBuf,
    /// The scene the trace ran (for the particles and the board); found by the trace's scene
    /// hash among the built-in and the conformance scenes when omitted.
    #[arg(long)]
    scene: Option<PathBuf>,
}

/// `[view.divergence]` a divergence in words.
pub fn divergence_text(d: &Divergence) -> FirstDivergence {
    FirstDivergence { step: d.step, what: format!("{} {}: {} against {}", d.field, d.entity, d.reference, d.other).replace("  ", " ") }
}

/// `[view.scene]` the scenes chalk knows: the built-in scene in each reading and every embedded
/// conformance scene in each of its readings.
fn known_scenes() -> Vec<ValidScene> {
    let mut out: Vec<ValidScene> =
        [Reading::Wear, Reading::Physical, Reading::Literal].iter().map(|&r| chalk::write::builtin().with_reading(r)).collect();
    for case in conformance::cases().unwrap_or_default() {
        for &r in &case.readings {
            if let Ok(s) = conformance::scene_for(&case, r) {
                out.push(s);
            }
        }
    }
    out
}

/// The scene for a trace: `--scene` (which must match), or a known scene with its hash.
fn scene_for(a: &ViewArgs, header: &Header) -> Result<Option<ValidScene>, Failure> {
    match &a.scene {
        Some(p) => {
            let s = load_scene(Some(p))?;
            let m = view::matching_scene(&s, header).ok_or_else(|| {
                Failure::input(format!(
                    "--scene {}: its hash is {}, the trace's header says {}: not the scene that made {}",
                    p.display(),
                    s.hash(),
                    header.scene_hash,
                    a.trace.display()
                ))
            })?;
            Ok(Some(m))
        }
        None => Ok(known_scenes().into_iter().find(|s| s.hash() == header.scene_hash)),
    }
}

fn name(p: &Path) -> String {
    p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// `[view.cli]` the view of a failing conformance row, `views/SCENE-READING.html` beside the
/// reports (`report.html` links it): the golden trace and the implementation's, opened at their
/// first divergence. A view that cannot be made or written is a warning; the reports still are.
pub fn row_view(out: &Path, row: &Row, v: &FailureView) {
    let d = row.first_divergence.as_ref().map(divergence_text);
    let dir = out.join("views");
    let file = &v.file;
    let page =
        view::html_from_text(("golden", v.reference.as_str()), Some(("implementation", v.other.as_str())), Some(&v.scene), d.as_ref());
    let written = match page {
        Ok(page) => std::fs::create_dir_all(&dir)
            .map_err(|e| Failure::input(format!("{}: {e}", dir.display())))
            .and_then(|()| refuse_foreign(&dir, file, |old| old.contains(view::GENERATOR), "a page written by chalk view"))
            .and_then(|()| write_atomic(&dir, file, page.as_bytes())),
        Err(e) => Err(Failure::input(e)),
    };
    if let Err(e) = written {
        eprintln!("chalk: warning: no view of the failing row {} {}: {}", row.scene, row.reading, e.lines.join("; "));
    }
}

/// `-o`'s directory and file name, checked (`[cli.outputs.safety]`): not an input, not
/// anything but a regular file (a FIFO, a device, a directory, a link are refused, never read or
/// replaced), and a file there only if `chalk view` wrote it (read no further than its marker).
fn out_target(a: &ViewArgs) -> Result<(PathBuf, String), Failure> {
    for input in std::iter::once(&a.trace).chain(a.other.as_ref()).chain(a.scene.as_ref()) {
        if let (Ok(i), Ok(o)) = (input.canonicalize(), a.out.canonicalize())
            && i == o
        {
            return Err(Failure::input(format!("-o {}: that is an input; pick another file", a.out.display())));
        }
    }
    let dir = match a.out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file =
        a.out.file_name().ok_or_else(|| Failure::input(format!("-o {}: not a file name", a.out.display())))?.to_string_lossy().into_owned();
    if !dir.is_dir() {
        return Err(Failure::input(format!("-o {}: the directory {} does not exist", a.out.display(), dir.display())));
    }
    refuse_foreign(&dir, &file, |old| old.contains(view::GENERATOR), "a page written by chalk view")?;
    Ok((dir, file))
}

/// `[view.data]` a trace's records read into its view, each record read once and dropped.
fn view_records<E>(
    view: &mut view::TraceView,
    records: impl Iterator<Item = Result<serde_json::Value, E>>,
    failed: impl Fn(E) -> Failure,
) -> impl Iterator<Item = Result<serde_json::Value, Failure>> {
    records.map(move |r| {
        let v = r.map_err(&failed)?;
        view.record(&v).map_err(|e| Failure::input(e.to_string()))?;
        Ok(v)
    })
}

/// `chalk view` (`[view.cli]`): each trace read as a stream, once, into its view (and, with
/// two, into their comparison at the same time), so a trace of any length is read in the memory
/// of its page's table; the page written in pieces to a temporary file and renamed into place.
pub fn cmd_view(a: &ViewArgs) -> Outcome {
    let (dir, file) = out_target(a)?;
    let (rh, rr) = stream_trace(&a.trace)?;
    let other = a.other.as_ref().map(|p| stream_trace(p)).transpose()?;
    let scene = scene_for(a, &rh)?;
    let (rn, on) = (name(&a.trace), a.other.as_deref().map(name));
    let other_head = other.as_ref().zip(on.as_deref()).map(|((h, _), n)| (n, h));
    let scene = view::page_scene((&rn, &rh), other_head, scene.as_ref()).map_err(|e| Failure::input(e.to_string()))?;
    let bad = |e: view::ViewError| Failure::input(e.to_string());
    let mut rv = view::TraceView::new(&rn, &rh, scene.as_ref()).map_err(bad)?;
    let named = |p: &Path| {
        let p = p.to_path_buf();
        move |e: chalk::trace::TraceError| trace_failure(&p, &e)
    };
    let (mut views, divergence) = match (other, on.as_deref()) {
        (Some((oh, or)), Some(on)) => {
            let mut ov = view::TraceView::new(on, &oh, scene.as_ref()).map_err(bad)?;
            let other_path = a.other.as_deref().expect("two traces");
            let c = compare::compare_streams(
                &rh,
                &oh,
                view_records(&mut rv, rr, named(&a.trace)),
                view_records(&mut ov, or, named(other_path)),
                &Policy::default(),
                Mode::Trajectory,
            )?;
            (vec![ov], c.first.as_ref().map(divergence_text))
        }
        _ => {
            view_records(&mut rv, rr, named(&a.trace)).try_for_each(|r| r.map(drop))?;
            (Vec::new(), None)
        }
    };
    views.insert(0, rv);
    let mut tmp = TempFile::create(&dir)?;
    for piece in view::page(scene.as_ref(), views, divergence.as_ref()) {
        tmp.write_all(piece.as_bytes())?;
    }
    tmp.persist(&dir.join(&file))?;
    let what = match (&divergence, scene.is_some()) {
        (Some(d), _) => format!("first divergence at step {}", d.step),
        (None, true) => "with the scene's particles".to_string(),
        (None, false) => "no scene found: no particles (give --scene)".to_string(),
    };
    eprintln!("chalk: {} ({what}) -> {}", rn, a.out.display());
    Ok(())
}
