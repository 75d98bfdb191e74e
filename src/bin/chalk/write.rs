//! `chalk write "TEXT"` and `chalk write --svg FILE.svg` (`[write.*]`, `[cli.write]`): text in
//! the single-stroke font, or an SVG's paths, as the hand's strokes, run like `chalk run`, with
//! the scene it ran written beside the outputs (`scene.toml`).

use std::path::{Path, PathBuf};

use chalk::model::{Scene, ValidScene};
use chalk::write::{self, Strokes};

use crate::files::{Failure, Outcome, ReadingArg, failure, load_scene, read_text};

/// `chalk write`.
#[derive(clap::Args)]
pub struct WriteArgs {
    /// The text to write: printable ASCII, `\n` for a new line (give TEXT or --svg).
    #[arg(required_unless_present = "svg")]
    text: Option<String>,
    /// Draw the paths of this SVG file instead of text.
    #[arg(long, conflicts_with = "text")]
    svg: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, short = 'o')]
    out: PathBuf,
    /// Height of a capital letter (text) or of the drawing (SVG), m.
    #[arg(long, default_value_t = write::DEFAULT_HEIGHT_M)]
    height_m: f64,
    /// Override the base scene's reading (the built-in base writes in the wear reading).
    #[arg(long, value_enum)]
    reading: Option<ReadingArg>,
    /// Base scene: the stick, board, hand and run settings (its strokes are replaced); the
    /// built-in writing scene's when omitted.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Write into DIR even if it holds files chalk did not write.
    #[arg(long)]
    force: bool,
    /// Also write render.png: the stick on the board with the whole writing ([render.output]).
    #[arg(long)]
    render: bool,
}

/// Segments a curve is cut into per unit of its control polygon's length over the drawing's
/// size: 200 segments across the drawing keep the chord error far below a 0.4 mm strip at 5 cm.
const CURVE_SEGMENTS_PER_EXTENT: f64 = 200.0;

/// Most segments one curve is cut into.
const MAX_CURVE_SEGMENTS: usize = 64;

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

/// A Bezier curve's point at t (de Casteljau over its control points).
fn bezier(ctrl: &[[f64; 2]], t: f64) -> [f64; 2] {
    let mut pts = ctrl.to_vec();
    while pts.len() > 1 {
        pts = pts.windows(2).map(|w| lerp(w[0], w[1], t)).collect();
    }
    pts[0]
}

/// Every path of the SVG, flattened to polylines (y up), in document order.
fn svg_strokes(path: &Path) -> Result<Strokes, Failure> {
    let text = read_text(path)?;
    svg_text_strokes(&text).map_err(|e| Failure::input(format!("{}: not an SVG file chalk can read: {e}", path.display())))
}

/// [`svg_strokes`] of an SVG document's text.
fn svg_text_strokes(text: &str) -> Result<Strokes, usvg::Error> {
    let tree = usvg::Tree::from_str(text, &usvg::Options::default())?;
    let size = tree.size();
    let extent = f64::from(size.width().max(size.height()));
    let mut out = Vec::new();
    collect(tree.root(), extent, &mut out);
    Ok(out.into_iter().filter(|s| s.len() > 1).collect())
}

fn collect(g: &usvg::Group, extent: f64, out: &mut Strokes) {
    for node in g.children() {
        match node {
            usvg::Node::Group(g) => collect(g, extent, out),
            usvg::Node::Path(p) => flatten(p, extent, out),
            _ => {}
        }
    }
}

fn flatten(p: &usvg::Path, extent: f64, out: &mut Strokes) {
    use usvg::tiny_skia_path::PathSegment;
    let t = p.abs_transform();
    let map = |q: usvg::tiny_skia_path::Point| {
        let mut q = q;
        t.map_point(&mut q);
        [f64::from(q.x), -f64::from(q.y)]
    };
    let mut cur: Vec<[f64; 2]> = Vec::new();
    let curve = |ctrl: Vec<[f64; 2]>, cur: &mut Vec<[f64; 2]>| {
        let len: f64 = ctrl.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
        let n = ((len / extent * CURVE_SEGMENTS_PER_EXTENT).ceil() as usize).clamp(1, MAX_CURVE_SEGMENTS);
        cur.extend((1..=n).map(|k| bezier(&ctrl, k as f64 / n as f64)));
    };
    for seg in p.data().segments() {
        let last = cur.last().copied();
        match seg {
            PathSegment::MoveTo(a) => {
                out.push(std::mem::take(&mut cur));
                cur.push(map(a));
            }
            PathSegment::LineTo(a) => cur.push(map(a)),
            PathSegment::QuadTo(a, b) => curve(vec![last.unwrap_or(map(a)), map(a), map(b)], &mut cur),
            PathSegment::CubicTo(a, b, c) => curve(vec![last.unwrap_or(map(a)), map(a), map(b), map(c)], &mut cur),
            PathSegment::Close => {
                if let Some(&first) = cur.first() {
                    cur.push(first);
                }
            }
        }
    }
    out.push(cur);
}

/// The base scene: the user's, or the built-in writing scene, with `--reading` applied.
fn base(a: &WriteArgs) -> Result<ValidScene, Failure> {
    let s = match &a.scene {
        Some(p) => load_scene(Some(p))?,
        None => Scene::from_toml_str(write::BASE_SCENE).map_err(|e| failure("the built-in writing scene", &e))?,
    };
    Ok(match a.reading {
        Some(r) => s.with_reading(r.reading()),
        None => s,
    })
}

/// `chalk write`.
pub fn cmd_write(a: &WriteArgs) -> Outcome {
    let base = base(a)?;
    // clap asks for TEXT or --svg, not both; without either the text is empty, nothing to draw
    let strokes = match &a.svg {
        Some(svg) => {
            let raw = svg_strokes(svg)?;
            write::fit(&raw, a.height_m, [0.0, 0.0]).map_err(|e| match e {
                write::WriteError::TooWide { .. } => Failure::input(format!("--svg {}: --height-m {}: {e}", svg.display(), a.height_m)),
                e => Failure::input(format!("--svg {}: {e}", svg.display())),
            })?
        }
        None => {
            let text = a.text.as_deref().unwrap_or_default().replace("\\n", "\n");
            write::layout(&text, &write::FONT, a.height_m, [0.0, 0.0]).map_err(|e| Failure::input(format!("TEXT: {e}")))?
        }
    };
    let scene = write::scene(&base, strokes).map_err(|e| Failure::input(format!("the writing scene: {e}")))?;
    let toml = format!("# written by `chalk write` {}: the scene it ran ([write.scene])\n{}", env!("CARGO_PKG_VERSION"), scene.to_toml());
    let opts = crate::run::Options { force: a.force, render: a.render };
    crate::run::run_scene(&scene, a.scene.as_deref(), &a.out, &opts, &[("scene.toml", toml.as_bytes())])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn svg(d: &str) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1000\" height=\"1000\"><path d=\"{d}\" fill=\"none\" stroke=\"black\"/></svg>"
        )
    }

    /// `[hand.strokes]` `chalk write --svg`: a curve is cut into segments in proportion to its
    /// control polygon's length over the drawing's size (200 across the drawing, at most 64),
    /// y turned up: a small quadratic (polygon 2 hypot(1, 2) = 4.47 of 1000: 0.89 segments) is
    /// one segment, a large one (447 of 1000: 89.4) is 64; lines are kept as they are.
    #[test]
    fn curves_are_cut_by_their_length() {
        let small = svg_text_strokes(&svg("M 0 10 Q 1 12 2 10")).unwrap();
        assert_eq!(small, vec![vec![[0.0, -10.0], [2.0, -10.0]]]);
        let large = svg_text_strokes(&svg("M 0 10 Q 100 210 200 10")).unwrap();
        assert_eq!(large[0].len(), 1 + MAX_CURVE_SEGMENTS);
        let mid = large[0][MAX_CURVE_SEGMENTS / 2];
        assert!((mid[0] - 100.0).abs() < 1e-4 && (mid[1] + 110.0).abs() < 1e-4, "{mid:?}");
        let lines = svg_text_strokes(&svg("M 0 0 L 10 0 L 10 10 M 50 50 L 60 60")).unwrap();
        assert_eq!(lines, vec![vec![[0.0, 0.0], [10.0, 0.0], [10.0, -10.0]], vec![[50.0, -50.0], [60.0, -60.0]]]);
    }

    /// `[write.fit]` `chalk write --svg`: a move that draws nothing (a path's last `M`) is
    /// no stroke, so it puts no dot on the board; a closed move (`M x y Z`) draws a dot.
    #[test]
    fn a_lone_move_is_no_stroke() {
        let trailing = svg_text_strokes(&svg("M 0 0 L 10 0 M 5 5")).unwrap();
        assert_eq!(trailing, vec![vec![[0.0, 0.0], [10.0, 0.0]]]);
        let dot = svg_text_strokes(&svg("M 0 0 L 10 0 M 5 5 Z")).unwrap();
        assert_eq!(dot, vec![vec![[0.0, 0.0], [10.0, 0.0]], vec![[5.0, -5.0], [5.0, -5.0]]]);
    }
}
