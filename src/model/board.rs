//! The board's marks and their raster (`[board.mark]`, `[board.frame]`, `[board.raster]`).
//! Returns a pixel buffer; encoding it as PNG is `export`'s job, writing it is the CLI's.

use serde::Serialize;

use crate::model::texture::Texture;
use crate::num::vec::{Vec3, dot, orthonormal_basis};

/// `[board.frame]` the board's frame: a point on it, its in-plane basis `(u, v)` and its unit
/// normal `n` (out of the board, toward the chalk), `(u, v, n)` right-handed (`[place.basis]`
/// completes `n`). Every world -> board conversion of the crate goes through it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardFrame {
    /// A point on the board (`board.point_m`), m (world): board coordinates `(0, 0)`.
    pub origin: Vec3,
    /// The board's first in-plane axis (unit).
    pub u: Vec3,
    /// The board's second in-plane axis (unit).
    pub v: Vec3,
    /// The board's unit normal, out of the board.
    pub n: Vec3,
}

impl BoardFrame {
    /// The frame of the board through `origin` with unit normal `n`: `(u, v)` from
    /// `[place.basis]`.
    pub fn new(origin: Vec3, n: Vec3) -> BoardFrame {
        let (u, v) = orthonormal_basis(&n);
        BoardFrame { origin, u, v, n }
    }

    /// `[board.frame]` board coordinates `[u, v]` of a world point: `d = p - origin`, then
    /// `[dot(d, u), dot(d, v)]`.
    pub fn uv(&self, p: &Vec3) -> [f64; 2] {
        let d = p - self.origin;
        [dot(&d, &self.u), dot(&d, &self.v)]
    }

    /// `[contact.distance]` the signed distance of a world point from the board plane,
    /// `dot(p - origin, n)`.
    pub fn height(&self, p: &Vec3) -> f64 {
        dot(&(p - self.origin), &self.n)
    }

    /// The point of the board at board coordinates `uv`: `(origin + u uv[0]) + v uv[1]`.
    pub fn at(&self, uv: [f64; 2]) -> Vec3 {
        self.origin + self.u * uv[0] + self.v * uv[1]
    }

    /// The world point at board coordinates `(u, v)` and height `h` above the board (`uvh`):
    /// `((origin + u uvh.x) + v uvh.y) + n uvh.z`.
    pub fn world(&self, uvh: &Vec3) -> Vec3 {
        self.origin + self.u * uvh.x + self.v * uvh.y + self.n * uvh.z
    }

    /// A world vector (a velocity, a force) in the frame's components
    /// `[dot(w, u), dot(w, v), dot(w, n)]`.
    pub fn components(&self, w: &Vec3) -> Vec3 {
        Vec3::new(dot(w, &self.u), dot(w, &self.v), dot(w, &self.n))
    }
}

/// One mark in board coordinates (u, v), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mark {
    /// Along the board's first in-plane axis, m.
    pub u: f64,
    /// Along the board's second in-plane axis, m.
    pub v: f64,
}

/// All marks made so far, in the order made.
#[derive(Debug, Clone, Default)]
pub struct Marks {
    /// The marks.
    pub marks: Vec<Mark>,
}

/// `[board.raster]` side of the raster's longest edge, pixels, at most.
pub const MAX_RASTER_SIDE: usize = 4096;
/// `[board.raster]` pixels of margin around the marked region.
pub const RASTER_MARGIN_PX: f64 = 8.0;
/// Side of the raster when there are no marks, pixels.
pub const EMPTY_RASTER_SIDE: usize = 64;

/// An RGB raster of the board region touched, with its scale.
#[derive(Debug, Clone, Serialize)]
pub struct Raster {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Metres per pixel (square pixels).
    pub m_per_px: f64,
    /// Board coordinates (u, v) of the image's lower-left corner, m; u grows to the right,
    /// v grows upward.
    pub origin_uv: [f64; 2],
    /// Row-major RGB bytes, top row first.
    #[serde(skip)]
    pub rgb: Vec<u8>,
}

const BOARD_RGB: [f64; 3] = [38.0, 58.0, 45.0];
const CHALK_RGB: [f64; 3] = [245.0, 245.0, 240.0];
/// Opacity of one mark; overlapping marks build up as `1 - (1 - a)^count`.
const MARK_OPACITY: f64 = 0.6;

impl Marks {
    /// Record a mark made at world point `p` on the board `frame`.
    pub fn add(&mut self, p: &Vec3, frame: &BoardFrame) {
        let [u, v] = frame.uv(p);
        self.marks.push(Mark { u, v });
    }

    /// Rasterise: each mark is a disc of radius `mark_radius_m`; the image spans the marks'
    /// bounding box plus a margin, at `mark_radius_m / 2` per pixel unless that would exceed
    /// [`MAX_RASTER_SIDE`]. With no marks, a blank square centred on `center_uv`.
    pub fn raster(&self, mark_radius_m: f64, center_uv: [f64; 2]) -> Raster {
        let mut m_per_px = mark_radius_m / 2.0;
        if self.marks.is_empty() {
            let side = EMPTY_RASTER_SIDE + 2 * RASTER_MARGIN_PX as usize;
            let half = side as f64 / 2.0 * m_per_px;
            let rgb = BOARD_RGB.map(|c| c as u8).repeat(side * side);
            return Raster { width: side, height: side, m_per_px, origin_uv: [center_uv[0] - half, center_uv[1] - half], rgb };
        }
        let mut b = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for m in &self.marks {
            b = (b.0.min(m.u), b.1.max(m.u), b.2.min(m.v), b.3.max(m.v));
        }
        let pad = mark_radius_m;
        let (umin, umax, vmin, vmax) = (b.0 - pad, b.1 + pad, b.2 - pad, b.3 + pad);
        let extent = (umax - umin).max(vmax - vmin);
        let fit = extent / (MAX_RASTER_SIDE as f64 - 2.0 * RASTER_MARGIN_PX);
        if fit > m_per_px {
            m_per_px = fit;
        }
        let side = |extent: f64| ((extent / m_per_px).ceil() + 2.0 * RASTER_MARGIN_PX).clamp(1.0, MAX_RASTER_SIDE as f64) as usize;
        let (width, height) = (side(umax - umin), side(vmax - vmin));
        let origin = [umin - RASTER_MARGIN_PX * m_per_px, vmin - RASTER_MARGIN_PX * m_per_px];
        let mut count = vec![0u32; width * height];
        let rad_px = mark_radius_m / m_per_px;
        for m in &self.marks {
            let cx = (m.u - origin[0]) / m_per_px;
            let cy = (m.v - origin[1]) / m_per_px;
            // the disc's bounding box: a drawn pixel's centre is within max(sqrt(r max(r, 1/2)),
            // 1/2) < r + 1/2 of the mark (r > 0), so its index is above c - r - 1 and below c + r
            let x0 = (cx - rad_px).floor().max(0.0) as usize;
            let x1 = ((cx + rad_px).ceil().max(0.0) as usize).min(width);
            let y0 = (cy - rad_px).floor().max(0.0) as usize;
            let y1 = ((cy + rad_px).ceil().max(0.0) as usize).min(height);
            for y in y0..y1 {
                for x in x0..x1 {
                    let dx = x as f64 + 0.5 - cx;
                    let dy = y as f64 + 0.5 - cy;
                    // rasterise at least the pixel holding the mark, even for tiny marks
                    if dx * dx + dy * dy <= rad_px * rad_px.max(0.5) || (dx.abs() <= 0.5 && dy.abs() <= 0.5) {
                        let row = height - 1 - y;
                        count[row * width + x] += 1;
                    }
                }
            }
        }
        let mut rgb = Vec::with_capacity(width * height * 3);
        for c in count {
            let a = 1.0 - (1.0 - MARK_OPACITY).powi(c.min(1000) as i32);
            for k in 0..3 {
                rgb.push((BOARD_RGB[k] + (CHALK_RGB[k] - BOARD_RGB[k]) * a).round() as u8);
            }
        }
        Raster { width, height, m_per_px, origin_uv: origin, rgb }
    }
}

/// `[wear.deposit]` side of a cell of the board's deposit grid, m: a tenth of a millimetre,
/// a quarter of the default strip width (0.38 mm), so a strip's edges are antialiased over a few
/// cells. Changing it changes board.png, never the trace.
pub const DEPOSIT_CELL_M: f64 = 1.0e-4;

/// `[board.deposit]` the thickness of deposited chalk at which a cell is 63 % covered
/// (opacity `1 - exp(-t / T)`), m: one layer of fine chalk grains (1 to 10 um); at the default
/// press a single particle's strip lays about 13 um (opaque), a stick resting on a row of 9
/// particles about 1.4 um (three quarters opaque).
pub const OPAQUE_THICKNESS_M: f64 = 1.0e-6;

/// `[board.coverage]` a cell counts as covered when at least this fraction of it shows chalk.
pub const COVERED_OPACITY: f64 = 0.5;

/// Side of a tile of the board's grids, cells: the grids are square tiles of cells, hashed by
/// tile (a cell's tile found once per strip row, not once per cell), each a dense array.
const TILE: i64 = 32;

/// A sparse grid of cells `(i, j)` holding an `f64` each (present or absent), as hashed dense
/// tiles. Nothing depends on the hash order: every reader visits the cells sorted.
#[derive(Debug, Clone, Default)]
struct Grid {
    /// Each tile's place in `tiles`, by tile.
    index: crate::num::hash::FxMap<(i64, i64), u32>,
    tiles: Vec<Box<Tile>>,
    present: usize,
    /// The tile last found (its key and place): a strip's cells lie in one or two tiles, so
    /// most lookups end here without hashing.
    last: std::cell::Cell<Option<((i64, i64), u32)>>,
}

#[derive(Debug, Clone)]
struct Tile {
    value: [f64; (TILE * TILE) as usize],
    present: [bool; (TILE * TILE) as usize],
}

impl Grid {
    fn locate(i: i64, j: i64) -> ((i64, i64), usize) {
        ((i.div_euclid(TILE), j.div_euclid(TILE)), (j.rem_euclid(TILE) * TILE + i.rem_euclid(TILE)) as usize)
    }

    /// The place of tile `key` in `tiles`, if it has one.
    fn find(&self, key: (i64, i64)) -> Option<u32> {
        if let Some((k, at)) = self.last.get()
            && k == key
        {
            return Some(at);
        }
        let at = *self.index.get(&key)?;
        self.last.set(Some((key, at)));
        Some(at)
    }

    /// The cell's value, made present (0 at first).
    fn cell(&mut self, i: i64, j: i64) -> &mut f64 {
        let (key, at) = Grid::locate(i, j);
        let t = match self.find(key) {
            Some(t) => t,
            None => {
                let t = self.tiles.len() as u32;
                self.tiles.push(Box::new(Tile { value: [0.0; (TILE * TILE) as usize], present: [false; (TILE * TILE) as usize] }));
                self.index.insert(key, t);
                self.last.set(Some((key, t)));
                t
            }
        };
        let tile = &mut self.tiles[t as usize];
        if !tile.present[at] {
            tile.present[at] = true;
            self.present += 1;
        }
        &mut tile.value[at]
    }

    fn get(&self, i: i64, j: i64) -> Option<f64> {
        let (key, at) = Grid::locate(i, j);
        let t = &self.tiles[self.find(key)? as usize];
        t.present[at].then_some(t.value[at])
    }

    /// The present cells with their values, sorted by `(i, j)`: the tiles sorted by their key,
    /// then for each tile column `ti` and each cell column `di` in it, the tiles of that column in
    /// `tj` order and their cells in `dj` order (no sort of the cells themselves).
    fn sorted(&self) -> Vec<((i64, i64), f64)> {
        let mut keys: Vec<((i64, i64), u32)> = self.index.iter().map(|(&k, &t)| (k, t)).collect();
        keys.sort_unstable_by_key(|e| e.0);
        let mut out = Vec::with_capacity(self.present);
        let mut g = 0;
        while g < keys.len() {
            let ti = keys[g].0.0;
            let end = g + keys[g..].partition_point(|e| e.0.0 == ti);
            for di in 0..TILE {
                for &((_, tj), t) in &keys[g..end] {
                    let tile = &self.tiles[t as usize];
                    for dj in 0..TILE {
                        let at = (dj * TILE + di) as usize;
                        if tile.present[at] {
                            out.push(((ti * TILE + di, tj * TILE + dj), tile.value[at]));
                        }
                    }
                }
            }
            g = end;
        }
        out
    }
}

/// The chalk on the board: volume per cell of a grid of [`DEPOSIT_CELL_M`] (`[wear.deposit]`,
/// `[board.deposit]`), and the cells the touching particles swept (`[board.coverage]`). The
/// grids are hashed tiles (a sorted map cost 77 % of a long run), privately, and nothing depends
/// on their hash order: each cell's volume is summed in the order the strips came, coverage counts
/// cells, and every reader ([`Deposits::cells`], the image) visits the cells sorted.
#[derive(Debug, Clone, Default)]
pub struct Deposits {
    /// Chalk volume per cell `(i, j)` (cell i spans `[i, i + 1) * DEPOSIT_CELL_M` in u), m^3.
    volume: Grid,
    /// Cells any touching particle's strip covered (present; the value unused).
    swept: Grid,
    /// Total volume laid down, m^3.
    total_m3: f64,
    /// `[board.texture]` the board's surface (the wear reading's), its heights by cell so far and
    /// its lattice nodes' values so far.
    texture: Option<(Texture, Grid, Grid)>,
}

/// `[board.deposit]` the farthest from the board's point a strip may lie and still cover cells,
/// m: a billion metres, whose cell indices (1e13) fit an i64 with room to spare; a strip farther
/// (or not finite) lays no chalk.
pub const MAX_STRIP_COORD_M: f64 = 1.0e9;

/// `[board.deposit]` a cell's coverage below this is the rounding of a ramp that ends at the
/// cell's edge (the cell lies outside the strip): it takes no chalk.
pub const MIN_COVER: f64 = 1e-9;

/// `[board.deposit]` longest strip laid as a strip, m: a touching particle that moved further in
/// one step (a stick flying off in the paper's literal reading) lays its chalk at its end point.
pub const MAX_STRIP_M: f64 = 0.05;

/// The cells the strip from `a` to `b` of width `w` covers, each with its coverage in (0, 1]:
/// the strip is the rectangle swept by a segment of width `w` perpendicular to the motion
/// (flat ends, so the strips of consecutive steps tile the path; a strip of zero length is the
/// `w x w` square), and a cell's coverage is the product of one-cell-wide linear ramps across
/// its two edges (antialiasing). Only the cells within a cell of the rectangle are visited, row
/// by row. A strip thinner than a cell still covers the cell holding its middle.
fn strip_cells(a: [f64; 2], b: [f64; 2], w: f64) -> Vec<((i64, i64), f64)> {
    let c = DEPOSIT_CELL_M;
    // a strip beyond MAX_STRIP_COORD_M (a stick flung off by an unstable explicit grip,
    // [num.stability]) covers no cell: its cell indices would not fit an i64
    if ![a[0], a[1], b[0], b[1]].iter().all(|x| x.abs() <= MAX_STRIP_COORD_M) {
        return Vec::new();
    }
    // (|du| + |dv| bounds the length: a strip within half of it needs no hypot to say so)
    let short = (b[0] - a[0]).abs() + (b[1] - a[1]).abs() <= MAX_STRIP_M / 2.0;
    let a = if !short && (b[0] - a[0]).hypot(b[1] - a[1]) > MAX_STRIP_M { b } else { a };
    let (du, dv) = (b[0] - a[0], b[1] - a[1]);
    let len = du.hypot(dv);
    // a strip longer than MAX_STRIP_M was laid at its end above: a longer one here is a bug,
    // which would visit a cell per 0.1 mm of it (and in a test, hang rather than fail)
    // (NaN passes: a step that goes non-finite ends the run as [num.stability] says, not here)
    debug_assert!(len.is_nan() || len <= MAX_STRIP_M, "a strip of {len} m");
    // along e for `len` (or w for a square), across p for w
    let (e, p, along) = if len > 0.0 { ([du / len, dv / len], [-dv / len, du / len], len) } else { ([1.0, 0.0], [0.0, 1.0], w) };
    let start = if len > 0.0 { 0.0 } else { -w / 2.0 };
    // the rectangle grown by a cell on every side: its corners, for the rows' extents
    let (h, lo_t, hi_t) = (w / 2.0 + c, start - c, start + along + c);
    let corners: [[f64; 2]; 4] =
        [(lo_t, -h), (hi_t, -h), (hi_t, h), (lo_t, h)].map(|(t, q)| [a[0] + t * e[0] + q * p[0], a[1] + t * e[1] + q * p[1]]);
    let ramp = |x: f64| (0.5 + x / c).clamp(0.0, 1.0);
    let mut out = Vec::with_capacity(64);
    let j0 = (corners.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min) / c).floor() as i64;
    let j1 = (corners.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max) / c).floor() as i64;
    let u_min = corners.iter().map(|q| q[0]).fold(f64::INFINITY, f64::min);
    let u_max = corners.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
    for j in j0..=j1 {
        let (u0, u1) = row_extent(&corners, j as f64 * c, (j + 1) as f64 * c);
        // a convex polygon's extent in a band lies within its own u range (to rounding): one
        // beyond it is a bug, which would visit the cells out to it (in a test, hang, not fail).
        // An end band can miss the polygon by the rounding of j * c: its extent is
        // then empty, (inf, -inf), which passes both checks and visits nothing. Two checks,
        // not one of `&&`, so that neither half can be dropped unseen
        debug_assert!(u_min - 1e-9 <= u0, "row {j}: extent {u0}..{u1} starts before {u_min}");
        debug_assert!(u1 <= u_max + 1e-9, "row {j}: extent {u0}..{u1} ends after {u_max}");
        for i in (u0 / c).floor() as i64..=(u1 / c).floor() as i64 {
            let (x, y) = ((i as f64 + 0.5) * c - a[0], (j as f64 + 0.5) * c - a[1]);
            let t = x * e[0] + y * e[1] - start;
            let q = x * p[0] + y * p[1];
            let cover = ramp(w / 2.0 - q.abs()) * ramp(t.min(along - t));
            if takes_chalk(cover) {
                out.push(((i, j), cover));
            }
        }
    }
    if out.is_empty() {
        let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        out.push((((m[0] / c).floor() as i64, (m[1] / c).floor() as i64), 1.0));
    }
    out
}

/// `[board.deposit]` whether a cell of this coverage takes chalk: above [`MIN_COVER`].
fn takes_chalk(cover: f64) -> bool {
    cover > MIN_COVER
}

/// The u extent of the convex polygon `corners` within the band `y0 <= v <= y1`: its vertices in
/// the band and its edges' crossings of the band's two lines.
fn row_extent(corners: &[[f64; 2]], y0: f64, y1: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |u: f64| {
        lo = lo.min(u);
        hi = hi.max(u);
    };
    for k in 0..corners.len() {
        let (p, q) = (corners[k], corners[(k + 1) % corners.len()]);
        if (y0..=y1).contains(&p[1]) {
            take(p[0]);
        }
        for y in [y0, y1] {
            if (p[1] - y) * (q[1] - y) <= 0.0 && p[1] != q[1] {
                take(p[0] + (q[0] - p[0]) * (y - p[1]) / (q[1] - p[1]));
            }
        }
    }
    (lo, hi)
}

impl Deposits {
    /// `[board.texture]` an empty board with a texture: the wear reading's chalk lands where the
    /// pressed face reaches (`[board.contact]`).
    pub fn with_texture(texture: Texture) -> Deposits {
        Deposits { texture: Some((texture, Grid::default(), Grid::default())), ..Deposits::default() }
    }

    /// `[board.texture]` the height of cell `(i, j)`'s centre, in RMS heights (computed once).
    fn cell_height(texture: &Texture, heights: &mut Grid, nodes: &mut Grid, i: i64, j: i64) -> f64 {
        if let Some(z) = heights.get(i, j) {
            return z;
        }
        let mut node = |a: i64, b: i64| match nodes.get(a, b) {
            Some(g) => g,
            None => {
                let g = texture.node(a, b);
                *nodes.cell(a, b) = g;
                g
            }
        };
        let z = texture.height_with((i as f64 + 0.5) * DEPOSIT_CELL_M, (j as f64 + 0.5) * DEPOSIT_CELL_M, &mut node);
        *heights.cell(i, j) = z;
        z
    }

    /// A board holding the given volumes per cell (m^3; a cell given twice holds the sum), none
    /// swept: an image of chosen cells, or a board read back.
    pub fn with_cells(cells: impl IntoIterator<Item = ((i64, i64), f64)>) -> Deposits {
        let mut d = Deposits::default();
        for ((i, j), v) in cells {
            *d.volume.cell(i, j) += v;
            d.total_m3 += v;
        }
        d
    }

    /// Total chalk volume laid down, m^3, summed in the order the strips came.
    pub fn total_m3(&self) -> f64 {
        self.total_m3
    }

    /// The cells holding chalk with their volume, m^3, sorted by cell `(i, j)`.
    pub fn cells(&self) -> Vec<((i64, i64), f64)> {
        self.volume.sorted()
    }

    /// The chalk volume in cell `(i, j)`, m^3 (0 for a cell without chalk).
    pub fn volume_at(&self, i: i64, j: i64) -> f64 {
        self.volume.get(i, j).unwrap_or(0.0)
    }

    /// `[board.deposit]` the opacity of cell `(i, j)`: [`Deposits::opacity`] of its volume.
    pub fn cell_opacity(&self, i: i64, j: i64) -> f64 {
        Deposits::opacity(self.volume_at(i, j))
    }

    /// `[board.coverage]` the cells the touching particles swept, sorted.
    pub fn swept_cells(&self) -> Vec<(i64, i64)> {
        self.swept.sorted().into_iter().map(|c| c.0).collect()
    }

    /// `[board.coverage]` whether cell `(i, j)` was swept.
    pub fn is_swept(&self, i: i64, j: i64) -> bool {
        self.swept.get(i, j).is_some()
    }

    /// `[wear.deposit]` lay `volume_m3` evenly (by coverage) over the strip.
    pub fn add(&mut self, d: &crate::model::wear::Deposit) {
        self.spread(&strip_cells(d.from, d.to, d.width_m), d.volume_m3);
    }

    /// `[wear.deposit]` lay `volume_m3` over `cells` in proportion to their weights.
    fn spread(&mut self, cells: &[((i64, i64), f64)], volume_m3: f64) {
        if volume_m3 > 0.0 {
            let total: f64 = cells.iter().map(|c| c.1).sum();
            for &((i, j), cover) in cells {
                *self.volume.cell(i, j) += volume_m3 * cover / total;
            }
            self.total_m3 += volume_m3;
        }
    }

    /// `[board.coverage]` record `cells` as swept.
    fn mark_swept(&mut self, cells: &[((i64, i64), f64)]) {
        for &((i, j), _) in cells {
            self.swept.cell(i, j);
        }
    }

    /// `[wear.deposit]` `[board.coverage]` lay `volume_m3` over the strip and record it as swept
    /// (the wear reading's strips: each is both).
    pub fn lay(&mut self, d: &crate::model::wear::Deposit) {
        let mut cells = strip_cells(d.from, d.to, d.width_m);
        self.mark_swept(&cells);
        if let Some((texture, heights, nodes)) = self.texture.as_mut()
            && d.level.is_finite()
        {
            // [board.contact] only where the face reaches, in proportion to the local pressure:
            // the coverage times the cell's height above the level (its overlap with the pressed
            // layer), unless the face reaches no cell of the strip
            let reached: Vec<f64> = cells
                .iter()
                .map(|&((i, j), cover)| cover * (Deposits::cell_height(texture, heights, nodes, i, j) - d.level).max(0.0))
                .collect();
            if reached.iter().any(|&r| r > 0.0) {
                let mut k = 0;
                cells.retain_mut(|c| {
                    c.1 = reached[k];
                    k += 1;
                    c.1 > 0.0
                });
            }
        }
        self.spread(&cells, d.volume_m3);
    }

    /// `[board.coverage]` record the strip a touching particle swept.
    pub fn sweep(&mut self, d: &crate::model::wear::Deposit) {
        self.mark_swept(&strip_cells(d.from, d.to, d.width_m));
    }

    /// `[board.deposit]` a cell's opacity: `1 - exp(-t / OPAQUE_THICKNESS_M)`, t its volume over
    /// its area.
    pub fn opacity(volume_m3: f64) -> f64 {
        1.0 - (-(volume_m3 / (DEPOSIT_CELL_M * DEPOSIT_CELL_M)) / OPAQUE_THICKNESS_M).exp()
    }

    /// `[board.coverage]` the area that shows chalk (cells at least [`COVERED_OPACITY`] opaque)
    /// over the area the tip swept; in the wear reading (a board with a texture) the mean opacity
    /// of the swept cells (summed in cell order), so a faint band counts for what it shows;
    /// `None` when nothing was swept.
    pub fn coverage(&self) -> Option<f64> {
        if self.swept.present == 0 {
            return None;
        }
        if self.texture.is_some() {
            let shown: f64 = self.swept.sorted().iter().map(|c| self.cell_opacity(c.0.0, c.0.1)).sum();
            return Some(shown / self.swept.present as f64);
        }
        let covered = self.volume.sorted().iter().filter(|c| Deposits::opacity(c.1) >= COVERED_OPACITY).count();
        Some(covered as f64 / self.swept.present as f64)
    }

    /// `[board.deposit]` the image of the chalk: light chalk over the dark board, each pixel's
    /// opacity from the mean thickness of the cells it covers (pixels of `k x k` cells, k the
    /// smallest that keeps the longest side within [`MAX_RASTER_SIDE`]), plus a margin of
    /// [`RASTER_MARGIN_PX`]; with nothing deposited, the blank square of [`Marks::raster`].
    pub fn raster(&self, center_uv: [f64; 2]) -> Raster {
        let cells = self.cells();
        let (Some(i0), Some(i1)) = (cells.iter().map(|c| c.0.0).min(), cells.iter().map(|c| c.0.0).max()) else {
            return Marks::default().raster(DEPOSIT_CELL_M * 2.0, center_uv);
        };
        let j0 = cells.iter().map(|c| c.0.1).min().expect("non-empty");
        let j1 = cells.iter().map(|c| c.0.1).max().expect("non-empty");
        let margin = RASTER_MARGIN_PX as i64;
        let span = (i1 - i0 + 1).max(j1 - j0 + 1) as usize;
        let k = span.div_ceil(MAX_RASTER_SIDE - 2 * margin as usize).max(1) as i64;
        let width = ((i1 - i0 + 1) as usize).div_ceil(k as usize) + 2 * margin as usize;
        let height = ((j1 - j0 + 1) as usize).div_ceil(k as usize) + 2 * margin as usize;
        let mut sum = vec![0.0f64; width * height];
        for ((i, j), v) in cells {
            let x = ((i - i0) / k + margin) as usize;
            let y = ((j - j0) / k + margin) as usize;
            sum[(height - 1 - y) * width + x] += v;
        }
        let mut rgb = Vec::with_capacity(width * height * 3);
        for v in sum {
            let a = Deposits::opacity(v / (k * k) as f64);
            for c in 0..3 {
                rgb.push((BOARD_RGB[c] + (CHALK_RGB[c] - BOARD_RGB[c]) * a).round() as u8);
            }
        }
        let m_per_px = DEPOSIT_CELL_M * k as f64;
        let origin_uv = [(i0 - margin * k) as f64 * DEPOSIT_CELL_M, (j0 - margin * k) as f64 * DEPOSIT_CELL_M];
        Raster { width, height, m_per_px, origin_uv, rgb }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid's cells come out sorted by `(i, j)`, each once with its sum: cells drawn at
    /// random over several tiles either side of 0 (negative indices, tile edges), some twice,
    /// against a sort of the same cells.
    #[test]
    fn a_grid_lists_its_cells_in_order() {
        let mut g = crate::num::rng::SplitMix64::new(5);
        let mut grid = Grid::default();
        let mut want: std::collections::BTreeMap<(i64, i64), f64> = std::collections::BTreeMap::new();
        for k in 0..20_000 {
            let pick = |g: &mut crate::num::rng::SplitMix64| ((g.next_unit() - 0.5) * 5.0 * TILE as f64).floor() as i64;
            let (i, j) = if k % 7 == 0 { (TILE * (k % 3) - 1, -TILE) } else { (pick(&mut g), pick(&mut g)) };
            let v = g.next_unit();
            *grid.cell(i, j) += v;
            *want.entry((i, j)).or_insert(0.0) += v;
        }
        let got = grid.sorted();
        assert_eq!(got.len(), grid.present);
        assert_eq!(got, want.into_iter().collect::<Vec<_>>());
    }

    /// `[board.deposit]` a cell takes chalk from a coverage above [`MIN_COVER`], not at it.
    #[test]
    fn a_cell_takes_chalk_above_the_least_cover() {
        assert!(!takes_chalk(MIN_COVER) && !takes_chalk(0.0));
        assert!(takes_chalk(MIN_COVER.next_up()) && takes_chalk(1.0));
    }
}
