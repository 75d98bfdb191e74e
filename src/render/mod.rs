//! Pictures of the model (`spec/pictures.md`): a small renderer of its own (an orthographic
//! camera, antialiased triangles, discs and lines on a raster or in SVG, labels in the Hershey
//! font), the worn stick on the board (`render.png`, `[render.output]`), the paper's Figures 2
//! to 8 regenerated from named scenes (`[figures.*]`), and the self-contained HTML viewer of a
//! trace (`[view.*]`).
//!
//! *Invariant:* values in, values out, like the rest of the library: a picture is a
//! [`Raster`](crate::model::Raster) or an SVG string, a page is a string; the command
//! line writes them. Nothing here changes the model: it reads a `Simulation`, a stick, a field
//! or a trace. No clock, no threads, no hash-map order, so the same input gives the same bytes.

//!
//! The API is what this module re-exports (its files are private): [`stick_on_board`] for
//! `render.png`, [`figure`] for the paper's figures, and the trace viewer's page
//! ([`view::html`]):
//!
//! ```
//! let fig = chalk::render::figure(4).unwrap();
//! assert_eq!((fig.number, fig.name), (4, "tip-rings"));
//! assert!(fig.png.width > 0 && fig.caption.contains("[figures.tip-rings]"));
//! ```

mod camera;
mod collision;
mod draw;
mod figures;
mod layout;
mod paint;
mod stick;
#[cfg(test)]
mod tests;
pub mod view;

pub use figures::{Figure, FigureError, HULL_ITERATIONS, NUMBERS as FIGURE_NUMBERS, SCENES as FIGURE_SCENES};
pub use paint::Rgb;
pub use stick::{CUT_RGB, MARK_RGB, RENDER_SIZE, stick_on_board};

/// `[figures.scenes]` the paper's figure `n` (2 to 8, [`figures::NUMBERS`]) regenerated: the
/// particle fields from `figures`, the collision, the displaced surface and the final rendering
/// from `collision`.
pub fn figure(n: u32) -> Result<Figure, FigureError> {
    match n {
        5 => collision::figure(),
        7 => collision::displaced(),
        8 => collision::final_rendering(),
        _ => figures::field_figure(n).unwrap_or(Err(FigureError::Unknown(n))),
    }
}
