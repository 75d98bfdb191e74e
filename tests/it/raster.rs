//! The board's images, pixel by pixel: `[board.raster]` (the paper's marks) and
//! `[board.deposit]` (the wear reading's chalk), with the expected pixels worked out by hand
//! from the clauses' words, and both images of a scene with chalk on it locked by a golden
//! (`golden/raster/`).

use chalk::model::Deposit;
use chalk::model::{DEPOSIT_CELL_M, Deposits, EMPTY_RASTER_SIDE, MAX_RASTER_SIDE, MAX_STRIP_M, Mark, Marks, Raster};
use sha2::{Digest, Sha256};

const BOARD: [u8; 3] = [38, 58, 45];

fn pixel(r: &Raster, x: usize, row: usize) -> [u8; 3] {
    let i = (row * r.width + x) * 3;
    [r.rgb[i], r.rgb[i + 1], r.rgb[i + 2]]
}

/// The pixels that are not the board's colour, as (x, row from the top).
fn chalk_pixels(r: &Raster) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for row in 0..r.height {
        for x in 0..r.width {
            if pixel(r, x, row) != BOARD {
                out.push((x, row));
            }
        }
    }
    out
}

fn marks(at: &[(f64, f64)]) -> Marks {
    Marks { marks: at.iter().map(|&(u, v)| Mark { u, v }).collect() }
}

/// `[board.raster]` one mark of radius 1 mm at the origin: r/2 = 0.5 mm a pixel; the box is the
/// mark's +-r plus 8 pixels, so 4 + 16 = 20 pixels a side with the corner at -1 mm - 8 * 0.5 mm
/// = -5 mm; the mark's centre is pixel coordinate (10, 10) and its radius 2 pixels, so the pixel
/// centres within 2 of it are the 4 at +-0.5 and the 8 at (+-1.5, +-0.5) and (+-0.5, +-1.5): 12
/// pixels, each `board + (chalk - board) * 0.6` = (162.2, 170.2, 162) rounded.
#[test]
fn one_mark_is_twelve_pixels_of_one_colour() {
    let r = marks(&[(0.0, 0.0)]).raster(1e-3, [9.0, 9.0]);
    assert_eq!((r.width, r.height), (20, 20));
    assert_eq!(r.m_per_px, 5e-4);
    assert_eq!(r.origin_uv, [-5e-3, -5e-3]);
    assert_eq!(r.rgb.len(), 20 * 20 * 3);
    let lit = chalk_pixels(&r);
    let mut want = Vec::new();
    for row in 0..20usize {
        for x in 0..20usize {
            let (dx, dy) = (x as f64 + 0.5 - 10.0, (19 - row) as f64 + 0.5 - 10.0);
            if dx * dx + dy * dy <= 4.0 {
                want.push((x, row));
            }
        }
    }
    assert_eq!(want.len(), 12);
    assert_eq!(lit, want);
    for &(x, row) in &lit {
        assert_eq!(pixel(&r, x, row), [162, 170, 162]);
    }
}

/// `[board.raster]` overlapping marks blend as `1 - 0.4^count`: two marks on one spot give
/// 0.84 of chalk, (211.88, 215.08, 208.8) rounded; v grows upward, so a mark 2 mm higher is 4
/// rows nearer the top, and one 2 mm to the right 4 columns to the right.
#[test]
fn marks_blend_and_the_image_is_upright() {
    let r = marks(&[(0.0, 0.0), (0.0, 0.0), (0.0, 2e-3), (2e-3, 0.0)]).raster(1e-3, [0.0, 0.0]);
    // box: u and v in [-1, 3] mm: 8 + 16 = 24 pixels, corner -5 mm
    assert_eq!((r.width, r.height), (24, 24));
    assert_eq!(r.origin_uv, [-5e-3, -5e-3]);
    // the mark at the origin: pixel column 10 (its centre at 10.5 - 0.5), row 24 - 1 - 10 = 13
    assert_eq!(pixel(&r, 10, 13), [212, 215, 209]);
    assert_eq!(pixel(&r, 10, 13 - 4), [162, 170, 162], "the higher mark, once");
    assert_eq!(pixel(&r, 10 + 4, 13), [162, 170, 162], "the mark to the right, once");
    assert_eq!(pixel(&r, 0, 0), BOARD);
    assert_eq!(pixel(&r, 23, 23), BOARD);
}

/// `[board.raster]` no marks: a blank 64 x 64 image centred on the given point at r/2 a pixel,
/// plus the margin; marks 20 m apart: the longest side is held at 4096 pixels, along u or v.
#[test]
fn a_blank_board_and_a_huge_one() {
    let r = Marks::default().raster(1e-3, [1.0, -2.0]);
    let side = EMPTY_RASTER_SIDE + 16;
    assert_eq!((r.width, r.height), (side, side));
    assert!(chalk_pixels(&r).is_empty());
    let half = EMPTY_RASTER_SIDE as f64 / 2.0 * 5e-4 + 8.0 * 5e-4;
    assert!((r.origin_uv[0] - (1.0 - half)).abs() < 1e-12 && (r.origin_uv[1] - (-2.0 - half)).abs() < 1e-12, "{:?}", r.origin_uv);
    let big = marks(&[(0.0, 0.0), (20.0, 1.0)]).raster(1e-3, [0.0, 0.0]);
    assert_eq!(big.width, MAX_RASTER_SIDE);
    assert!(big.height < 300, "{}", big.height);
    // the scale grows so that the box fills the side less the margins
    let want = (20.0 + 2e-3) / (MAX_RASTER_SIDE as f64 - 16.0);
    assert!((big.m_per_px - want).abs() < 1e-15, "{} against {want}", big.m_per_px);
    assert_eq!(chalk_pixels(&big).len(), 2, "each far mark at least its own pixel");
    // the same marks transposed: the height is held, by the same scale
    let tall = marks(&[(0.0, 0.0), (1.0, 20.0)]).raster(1e-3, [0.0, 0.0]);
    assert_eq!((tall.width, tall.height), (big.height, MAX_RASTER_SIDE));
    assert!((tall.m_per_px - want).abs() < 1e-15, "{} against {want}", tall.m_per_px);
}

fn strip(from: [f64; 2], to: [f64; 2], width_m: f64, volume_m3: f64) -> Deposit {
    Deposit { from, to, width_m, volume_m3, level: f64::NEG_INFINITY }
}

/// `[board.deposit]` a cell's coverage is the product of one-cell-wide ramps centred on the
/// strip's edges, taken at the cell's centre. A strip 0.4 mm (4 cells) wide from (0, 0.05 mm) to
/// (1 mm, 0.05 mm) has its long edges at v = -0.15 mm and 0.25 mm, through the middle of rows
/// j = -2 and j = 2: those rows are half covered, rows -1, 0 and 1 wholly; its ends lie on cell
/// edges, so columns 0 to 9 are wholly in and the columns beside them not at all. 50 cells, 40
/// cells' worth of coverage; the volume is spread in proportion, and a cell's opacity is
/// `1 - exp(-t / 1 um)`.
#[test]
fn a_strip_lays_its_volume_by_coverage() {
    let c = DEPOSIT_CELL_M;
    let mut d = Deposits::default();
    let vol = 4e-13;
    d.add(&strip([0.0, 0.5 * c], [1e-3, 0.5 * c], 4.0 * c, vol));
    assert_eq!(d.cells().len(), 50);
    let full = vol / 40.0;
    let at = |i: i64, j: i64| d.volume_at(i, j);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b;
    for i in 0..10 {
        for j in -1..=1 {
            assert!(close(at(i, j), full), "({i}, {j}): {} against {full}", at(i, j));
        }
        assert!(close(at(i, -2), full / 2.0) && close(at(i, 2), full / 2.0), "column {i}'s edge rows");
        assert_eq!((at(i, -3), at(i, 3)), (0.0, 0.0));
    }
    assert_eq!((at(-1, 0), at(10, 0)), (0.0, 0.0));
    assert!(close(d.total_m3(), vol));
    let t = full / (c * c);
    assert!((Deposits::opacity(full) - (1.0 - (-t / 1e-6f64).exp())).abs() < 1e-15);
    assert_eq!(Deposits::opacity(0.0), 0.0);
    // a strip of no volume lays nothing; coverage: nothing swept is None, then what was swept
    d.add(&strip([0.0, 5e-3], [1e-3, 5e-3], 4.0 * c, 0.0));
    assert_eq!(d.cells().len(), 50);
    assert_eq!(d.coverage(), None);
    d.sweep(&strip([0.0, 0.5 * c], [1e-3, 0.5 * c], 4.0 * c, 0.0));
    assert_eq!(d.swept_cells().len(), 50);
    // a full cell holds 1e-14 m^3 on 1e-8 m^2, 1 um: 1 - exp(-1) = 0.63 opaque, covered; a half
    // cell 1 - exp(-0.5) = 0.39, not: 30 of 50
    assert_eq!(d.coverage(), Some(0.6));
    // a strip with its edges on cell edges swept elsewhere, no chalk: 40 more cells, 30 of 90
    d.sweep(&strip([0.0, 5e-3], [1e-3, 5e-3], 4.0 * c, 0.0));
    assert_eq!(d.coverage(), Some(30.0 / 90.0));
}

/// `[board.deposit]` a diagonal strip, against a brute force over the grid: a cell whose centre is
/// more than half a cell inside the rectangle is swept, one whose centre is more than half a
/// cell outside it is not (the ramps are one cell wide, centred on the edges), in every row.
#[test]
fn a_diagonal_strip_covers_what_lies_inside() {
    let c = DEPOSIT_CELL_M;
    let (a, b, w) = ([-7.3 * c, -9.1 * c], [5.6 * c, 3.2 * c], 3.5 * c);
    let mut d = Deposits::default();
    d.sweep(&strip(a, b, w, 0.0));
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let e = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
    let (mut inside, mut outside) = (0, 0);
    for i in -30..30 {
        for j in -30..30 {
            let (x, y) = ((i as f64 + 0.5) * c - a[0], (j as f64 + 0.5) * c - a[1]);
            let (t, q) = (x * e[0] + y * e[1], y * e[0] - x * e[1]);
            let m = 0.51 * c;
            if q.abs() <= w / 2.0 - m && t >= m && t <= len - m {
                inside += 1;
                assert!(d.is_swept(i, j), "cell ({i}, {j}) is inside");
            } else if q.abs() >= w / 2.0 + m || t <= -m || t >= len + m {
                outside += 1;
                assert!(!d.is_swept(i, j), "cell ({i}, {j}) is outside");
            }
        }
    }
    assert!(inside > 30 && outside > 3000, "{inside} inside, {outside} outside");
}

/// `[board.deposit]` a strip thinner than a cell still covers the cell holding its middle: a
/// point-like strip (no length, 1e-13 m wide) on the corner of cells (3, 5), (2, 5), (3, 4) and
/// (2, 4) gives each a coverage below `MIN_COVER`, so only the cell holding it, (3, 5), is laid.
#[test]
fn a_strip_thinner_than_a_cell_covers_its_middle() {
    let c = DEPOSIT_CELL_M;
    let mut d = Deposits::default();
    d.add(&strip([3.0 * c, 5.0 * c], [3.0 * c, 5.0 * c], 1e-13, 1e-15));
    assert_eq!(d.cells().iter().map(|c| c.0).collect::<Vec<_>>(), [(3, 5)]);
    assert_eq!(d.volume_at(3, 5), 1e-15);
}

/// `[board.deposit]` a strip of exactly `MAX_STRIP_M` is still laid as a strip (its 500 cells'
/// length, 2 cells wide, ends on cell edges: 1,000 cells); one a cell longer is a jump, laid at
/// its end point as the `w x w` square (2 x 2 cells, centred on a cell corner).
#[test]
fn the_longest_strip_and_a_jump() {
    let c = DEPOSIT_CELL_M;
    let mut d = Deposits::default();
    d.sweep(&strip([0.0, 0.0], [MAX_STRIP_M, 0.0], 2.0 * c, 0.0));
    assert_eq!(d.swept_cells().len(), 1000);
    let mut jump = Deposits::default();
    jump.sweep(&strip([0.0, 0.0], [MAX_STRIP_M + c, 0.0], 2.0 * c, 0.0));
    let mut cells: Vec<(i64, i64)> = jump.swept_cells();
    cells.sort_unstable();
    assert_eq!(cells, [(500, -1), (500, 0), (501, -1), (501, 0)]);
}

/// `[board.deposit]` the image: one pixel a cell plus 8 of margin, v upward, each pixel the
/// chalk colour at its cell's opacity.
#[test]
fn the_deposit_image_is_one_pixel_a_cell() {
    // one cell (3, 5), opaque to 1 - e^-1
    let v = 1e-6 * DEPOSIT_CELL_M * DEPOSIT_CELL_M;
    let d = Deposits::with_cells([((3, 5), v), ((4, 7), 0.0)]);
    let r = d.raster([0.0, 0.0]);
    // cells i 3..=4, j 5..=7: 2 x 3 plus 16
    assert_eq!((r.width, r.height), (18, 19));
    assert_eq!(r.m_per_px, DEPOSIT_CELL_M);
    assert!((r.origin_uv[0] - (3.0 - 8.0) * 1e-4).abs() < 1e-18 && (r.origin_uv[1] - (5.0 - 8.0) * 1e-4).abs() < 1e-18);
    let a = 1.0 - (-1.0f64).exp();
    let want = [38.0 + 207.0 * a, 58.0 + 187.0 * a, 45.0 + 195.0 * a].map(|c: f64| c.round() as u8);
    // cell (3, 5): column 8, row 19 - 1 - 8 = 10
    assert_eq!(pixel(&r, 8, 10), want);
    assert_eq!(chalk_pixels(&r), vec![(8, 10)]);
    // nothing laid: the marks' blank square
    let blank = Deposits::default().raster([0.0, 0.0]);
    assert_eq!((blank.width, blank.height), (EMPTY_RASTER_SIDE + 16, EMPTY_RASTER_SIDE + 16));
    // far apart cells: k x k cells a pixel, the longest side within 4096
    let far = Deposits::with_cells([((0, 0), v), ((10_000, 0), v), ((10_000, 3_000), v)]);
    let r = far.raster([0.0, 0.0]);
    let k = 10_001usize.div_ceil(MAX_RASTER_SIDE - 16);
    assert_eq!(r.width, 10_001usize.div_ceil(k) + 16);
    assert!(r.width <= MAX_RASTER_SIDE);
    assert_eq!(r.m_per_px, DEPOSIT_CELL_M * k as f64);
    let dim = [38.0 + 207.0 * (1.0 - (-1.0 / (k * k) as f64).exp()), 0.0, 0.0][0].round() as u8;
    assert_eq!(pixel(&r, 8, r.height - 1 - 8)[0], dim, "a cell's chalk is spread over its pixel's k x k cells");
    // k = 3: cells 3,001 high make 1,001 rows; cell (i, j) is pixel ((i - i0) / k + 8, (j - j0) / k
    // + 8) counted from the bottom, and the origin is the margin's k cells a pixel below i0, j0
    assert_eq!((k, r.height), (3, 1001 + 16));
    assert_eq!(chalk_pixels(&r), vec![(10_000 / 3 + 8, r.height - 1 - (3_000 / 3 + 8)), (8, r.height - 9), (10_000 / 3 + 8, r.height - 9)]);
    assert_eq!(r.origin_uv, [(0 - 8 * 3) as f64 * DEPOSIT_CELL_M, (0 - 8 * 3) as f64 * DEPOSIT_CELL_M]);
    // the first span over the limit: 4,081 cells (4,080 apart) are drawn two a pixel
    let edge = Deposits::with_cells([((0, 0), v), ((4_080, 0), v)]);
    let r = edge.raster([0.0, 0.0]);
    assert_eq!((r.width, r.m_per_px), (4_081usize.div_ceil(2) + 16, 2.0 * DEPOSIT_CELL_M));
}

fn summary(r: &Raster) -> String {
    let hash: String = Sha256::digest(&r.rgb).iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "width {}\nheight {}\nm_per_px {:?}\norigin_uv {:?}\nchalk pixels {}\nrgb sha256 {hash}\n",
        r.width,
        r.height,
        r.m_per_px,
        r.origin_uv,
        chalk_pixels(r).len()
    )
}

/// `[board.raster]` `[board.deposit]` the images `chalk run` writes as board.png, for the paper's
/// writing scene (physical reading, marks) and the wear reading's writing-outputs scene, locked
/// by their pixel hashes: a change to either raster changes a golden.
#[test]
fn board_images_are_golden() {
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(concat!(env!("CARGO_MANIFEST_DIR"), "/golden/raster"));
    settings.set_prepend_module_to_snapshot(false);
    for (name, path, reading) in [
        ("writing-physical", "scenes/writing.toml", chalk::model::Reading::Physical),
        ("writing-outputs-wear", "scenes/conformance/writing-outputs.toml", chalk::model::Reading::Wear),
    ] {
        let scene = chalk::Scene::from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap().with_reading(reading);
        let mut sim = chalk::Simulation::new(&scene).unwrap();
        sim.run_to_end();
        let r = sim.board_raster();
        assert!(!chalk_pixels(&r).is_empty(), "{name} has chalk on the board");
        settings.bind(|| insta::assert_snapshot!(name, summary(&r)));
    }
}

/// `[board.frame]` `[board.mark]` a mark is kept in board coordinates:
/// `(dot(p - o, bu), dot(p - o, bv))` for the board's origin o and in-plane axes.
#[test]
fn a_mark_is_kept_in_board_coordinates() {
    use nalgebra::Vector3;
    let mut m = Marks::default();
    let frame = chalk::model::BoardFrame {
        origin: Vector3::new(1.0, 2.0, 3.0),
        u: Vector3::new(0.0, 1.0, 0.0),
        v: Vector3::new(0.0, 0.0, -1.0),
        n: Vector3::new(-1.0, 0.0, 0.0),
    };
    m.add(&Vector3::new(4.0, 7.0, -1.0), &frame);
    assert_eq!(m.marks, vec![Mark { u: 5.0, v: 4.0 }]);
}
