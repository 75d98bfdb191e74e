//! Writing (`[write.*]`): text laid out in a single-stroke Hershey font, or any polylines,
//! fitted onto the board as the hand's strokes, and the scene that writes them. Values in,
//! values out: the command line reads SVG files and writes the outputs.
//!
//! ```
//! use chalk::write::{FONT, builtin, layout, scene};
//! let strokes = layout("hi", &FONT, 0.05, [0.0, 0.0]).unwrap();
//! let writing = scene(&builtin(), strokes).unwrap();
//! assert!(writing.hand.as_ref().unwrap().strokes.len() >= 3);
//! ```

mod font;

pub use font::{FONT, Font, Glyph};

use crate::model::Stick;
use crate::model::generate;
use crate::model::{Hand, Scene, SceneErrors, ValidScene};
use crate::num::vec::Vec3;

/// Why a text or a drawing cannot be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WriteError {
    /// A character the font does not have.
    #[error("the text has {found:?} at character {index}; the font has the printable ASCII characters (space to ~) and newlines")]
    Character {
        /// 0-based index in the text (in characters).
        index: usize,
        /// The character.
        found: char,
    },
    /// Nothing to draw.
    #[error("{0}: nothing to draw")]
    Empty(&'static str),
    /// A height out of range.
    #[error("the height must be a finite number in [{MIN_HEIGHT_M}, {MAX_HEIGHT_M}] m; got {0}")]
    Height(f64),
    /// `[write.fit]` a drawing so flat that fitted to its height it would be wider than
    /// [`MAX_WIDTH_M`] (a horizontal line has no height at all).
    #[error(
        "the drawing is {width:e} wide and {height:e} high (its own units): fitted to a height of {height_m} m it would be {width_m:e} m wide, more than {MAX_WIDTH_M} m; a drawing this flat cannot be fitted by its height (draw it taller, or give a smaller height)"
    )]
    TooWide {
        /// Its width, in its own units.
        width: f64,
        /// Its height, in its own units.
        height: f64,
        /// The height asked for, m.
        height_m: f64,
        /// The width it would have, m (infinite for a drawing of no height).
        width_m: f64,
    },
    /// The writing scene is not valid (the strokes do not fit the scene's ranges).
    #[error(transparent)]
    Scene(#[from] SceneErrors),
}

/// `[write.fit]` the widest a fitted drawing may be, m: a blackboard's width. (Before, a drawing
/// of no height was fitted by a thousandth of its width: a horizontal line at 0.05 m became a
/// 50 m stroke.)
pub const MAX_WIDTH_M: f64 = 5.0;

/// `[write.text]` the default capital height of `chalk write`, m: chalkboard lettering.
pub const DEFAULT_HEIGHT_M: f64 = 0.05;

/// `[write.scene]` the built-in writing scene's stick, board, hand and run: a stick held 30
/// degrees from the board's normal, turned 20 degrees off the rows of its tip grid (so one rim
/// particle, not a whole grid row, touches first), pressed with 1 N by a 50 Hz grip, in the wear
/// reading, at a timestep inside the limit of `[num.stability]`. Its strokes are replaced.
pub const BASE_SCENE: &str = include_str!("../../scenes/write-base.toml");

/// `[scene.builtin]` what the built-in scene writes.
pub const BUILTIN_TEXT: &str = "chalk";

/// `[scene.builtin]` the built-in scene (`chalk run` without a scene, README's first command):
/// [`BUILTIN_TEXT`] in the font at [`DEFAULT_HEIGHT_M`], written on the [`BASE_SCENE`].
pub fn builtin() -> ValidScene {
    let base = Scene::from_toml_str(BASE_SCENE).expect("the base writing scene is valid");
    let strokes = layout(BUILTIN_TEXT, &FONT, DEFAULT_HEIGHT_M, [0.0, 0.0]).expect("the built-in text lays out");
    scene(&base, strokes).expect("the built-in scene is valid")
}

/// Smallest letter height `chalk write` lays out, m: below two tip spacings a letter's strokes
/// merge.
pub const MIN_HEIGHT_M: f64 = 1.0e-3;
/// Largest, m: a board's height.
pub const MAX_HEIGHT_M: f64 = 2.0;

/// A drawing: polylines in board coordinates `[u, v]`, m.
pub type Strokes = Vec<Vec<[f64; 2]>>;

/// `[write.text]` lay `text` out in `font` with capital height `height_m`, the first line's
/// baseline starting at `origin` (board coordinates, m); lines go down by the font's line
/// spacing. Spaces advance the pen; a character outside the font is an error naming it.
pub fn layout(text: &str, font: &Font, height_m: f64, origin: [f64; 2]) -> Result<Strokes, WriteError> {
    if !(height_m.is_finite() && (MIN_HEIGHT_M..=MAX_HEIGHT_M).contains(&height_m)) {
        return Err(WriteError::Height(height_m));
    }
    let scale = height_m / font.cap_height;
    let mut out = Vec::new();
    let (mut pen, mut line) = (0.0, 0.0);
    for (index, ch) in text.chars().enumerate() {
        if ch == '\n' {
            pen = 0.0;
            line += font.line_spacing;
            continue;
        }
        let glyph = font.glyph(ch).ok_or(WriteError::Character { index, found: ch })?;
        for stroke in &glyph.strokes {
            out.push(
                stroke.iter().map(|p| [origin[0] + (pen + p[0]) * scale, origin[1] - (line + p[1] - font.baseline) * scale]).collect(),
            );
        }
        pen += glyph.advance;
    }
    if out.is_empty() {
        return Err(WriteError::Empty("the text"));
    }
    Ok(out)
}

/// `[write.fit]` scale and move a drawing (in any units, y up) so its bounding box is
/// `height_m` high with its lower-left corner at `origin`, keeping its proportions.
pub fn fit(strokes: &[Vec<[f64; 2]>], height_m: f64, origin: [f64; 2]) -> Result<Strokes, WriteError> {
    if !(height_m.is_finite() && (MIN_HEIGHT_M..=MAX_HEIGHT_M).contains(&height_m)) {
        return Err(WriteError::Height(height_m));
    }
    let pts = || strokes.iter().flatten();
    let (Some(u0), Some(v0)) = (pts().map(|p| p[0]).reduce(f64::min), pts().map(|p| p[1]).reduce(f64::min)) else {
        return Err(WriteError::Empty("the drawing"));
    };
    let v1 = pts().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
    let u1 = pts().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
    let (width, height) = (u1 - u0, v1 - v0);
    if !(width.is_finite() && height.is_finite()) || (width <= 0.0 && height <= 0.0) {
        return Err(WriteError::Empty("the drawing (a single point)"));
    }
    let width_m = if height > 0.0 { width * (height_m / height) } else { f64::INFINITY };
    if width_m > MAX_WIDTH_M {
        return Err(WriteError::TooWide { width, height, height_m, width_m });
    }
    let s = height_m / height;
    Ok(strokes.iter().map(|st| st.iter().map(|p| [origin[0] + (p[0] - u0) * s, origin[1] + (p[1] - v0) * s]).collect()).collect())
}

/// `[write.scene]` the scene that writes `strokes`: `base` (its stick, board, run settings) with
/// a hand drawing the strokes, the stick placed with its tip `lift_m` above the first stroke's
/// start, and the run long enough for the whole schedule plus [`SETTLE_S`].
pub fn scene(base: &ValidScene, strokes: Strokes) -> Result<ValidScene, WriteError> {
    if strokes.iter().all(Vec::is_empty) {
        return Err(WriteError::Empty("the strokes"));
    }
    let strokes: Strokes = strokes.into_iter().filter(|s| !s.is_empty()).collect();
    let mut s = base.to_scene();
    let hand = match s.hand.take() {
        Some(h) => Hand { strokes, ..h },
        None => Hand::paper_defaults(strokes),
    };
    s.hand = Some(hand.clone());
    // place the tip above the first point: a trial placement gives the tip's offset
    let trial = s.clone().validate()?;
    let field = generate(&trial.chalk, trial.run.reading, trial.run.seed);
    let stick = Stick::new(&trial, &field);
    let tip = stick.tip();
    let first = hand.strokes[0][0];
    let board = stick.board();
    let shift = board.world(&Vec3::new(first[0] - tip[0], first[1] - tip[1], hand.lift_m - tip[2])) - board.world(&Vec3::zeros());
    for k in 0..3 {
        s.chalk.center_m[k] += shift[k];
    }
    s.chalk.velocity_m_s = [0.0; 3];
    let placed = s.clone().validate()?;
    let stick = Stick::new(&placed, &generate(&placed.chalk, placed.run.reading, placed.run.seed));
    let end = stick.hand().map_or(0.0, |h| h.end_s());
    s.run.duration_s = ((end + SETTLE_S) / s.run.timestep_s).ceil() * s.run.timestep_s;
    Ok(s.validate()?)
}

/// `[write.scene]` time the run goes on after the hand's last lift, s: the grip settles (many
/// times 1 / (2 pi f) at the default 50 Hz).
pub const SETTLE_S: f64 = 0.05;

impl Hand {
    /// A hand with every key but the strokes at its default.
    pub fn paper_defaults(strokes: Strokes) -> Hand {
        let text = "[hand]\nstrokes = [[[0.0, 0.0]]]\n";
        let mut h = Scene::from_toml_str(text).expect("a one-point stroke is valid").to_scene().hand.expect("the scene has a hand");
        h.strokes = strokes;
        h
    }
}
