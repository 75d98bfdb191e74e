//! `[study.line-study]` what the wear reading's line looks like against use, resolution, press,
//! shape and hold: the cases (scenes and the path each measures), one run each, the measures of
//! `[study.line]` plus the worn facet's extent and a band's length, and the verdicts against the
//! numbers issue 31 set. Values in, values out: the clock and the files are the command line's.

use serde::Serialize;

use super::line::{LineStats, SAMPLE_M, measure};
use super::metrics::StudyError;
use crate::model::{DEPOSIT_CELL_M, Direction, ValidScene};
use crate::sim::Simulation;
use crate::write;

/// The pre-wear of the wear sweep: metres of writing before the measured stroke.
pub const PRE_WEAR_M: [f64; 3] = [0.2, 1.0, 3.0];
/// The tip spacings of the resolution sweep (after 1 m), m: the particle radius is half of it.
pub const SPACINGS_M: [f64; 3] = [4.0e-4, 2.0e-4, 1.0e-4];
/// The presses of the press sweep, N.
pub const PRESSES_N: [f64; 3] = [0.3, 1.0, 3.0];
/// The rolls of the stick laid on its side, deg.
pub const ROLLS_DEG: [f64; 2] = [1.0, 5.0];
/// Length of a pre-wear stroke and of the measured straight stroke, m.
pub const PRE_STROKE_M: f64 = 0.05;
/// The measured straight stroke, m; it is measured from 1 cm to 5 cm of it.
pub const MEASURED_M: f64 = 0.06;
/// The radius of the measured circle, m (a 2 cm circle).
pub const CIRCLE_R_M: f64 = 0.01;
/// Half the span sampled either side of a path, m.
pub const HALF_SPAN_M: f64 = 0.012;

/// One run of the study.
#[derive(Debug, Clone)]
pub struct LineCase {
    /// `wear`, `spacing`, `press`, `circle`, `side`, `push` or `drag`.
    pub sweep: &'static str,
    /// The swept value (m, m, N, m, deg, m, m).
    pub value: f64,
    /// The scene.
    pub scene: ValidScene,
    /// The measured path, board coordinates, m.
    pub path: Vec<[f64; 2]>,
    /// Arc lengths measured, m.
    pub from_m: f64,
    /// See `from_m`.
    pub to_m: f64,
}

/// What one run's line measured.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LineRow {
    /// The sweep.
    pub sweep: &'static str,
    /// The swept value.
    pub value: f64,
    /// Particles in the field.
    pub particles: usize,
    /// `[study.line]` the line's measures (none when no station shows chalk).
    pub line: Option<LineStats>,
    /// The worn facet's extent across the measured stroke's direction, m: the active particles
    /// within a particle diameter of the lowest (the contact patch's depth, `[wear.patch]`),
    /// after the run.
    pub facet_across_m: f64,
    /// `side`: the length (along the stick, across the stroke) of the band of cells at least
    /// 0.05 opaque within the last centimetre of the stroke, m.
    pub band_m: Option<f64>,
    /// Worn volume, m^3.
    pub worn_volume_m3: f64,
    /// The along-line spacing of a dotted line, m: the first autocorrelation peak of the
    /// stations' peak opacity (at least 0.3), if any.
    pub dot_spacing_m: Option<f64>,
}

/// Pre-wear strokes of `PRE_STROKE_M` along `dir` (`+1` or `-1` in u), `total_m` in all, each on
/// its own row above the measured stroke.
fn pre_wear(total_m: f64, dir: f64) -> Vec<Vec<[f64; 2]>> {
    let n = (total_m / PRE_STROKE_M).round() as usize;
    (0..n)
        .map(|k| {
            let v = 0.01 + 0.002 * (k % 10) as f64;
            if dir > 0.0 { vec![[0.0, v], [PRE_STROKE_M, v]] } else { vec![[PRE_STROKE_M, v], [0.0, v]] }
        })
        .collect()
}

/// A straight measured stroke along u at v = -1 cm, in direction `dir`.
fn straight(dir: f64) -> Vec<[f64; 2]> {
    if dir > 0.0 { vec![[0.0, -0.01], [MEASURED_M, -0.01]] } else { vec![[MEASURED_M, -0.01], [0.0, -0.01]] }
}

/// A 2 cm circle (radius [`CIRCLE_R_M`]) below the pre-wear rows, counter-clockwise from its
/// rightmost point, as 200 chords.
fn circle() -> Vec<[f64; 2]> {
    (0..=200)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 200.0;
            [0.03 + CIRCLE_R_M * t.cos(), -0.03 + CIRCLE_R_M * t.sin()]
        })
        .collect()
}

/// A case: `base` changed by `change`, the pre-wear strokes then `path`, measured between
/// `from_m` and `to_m`.
fn case(
    base: &ValidScene,
    sweep: &'static str,
    value: f64,
    change: impl FnOnce(&mut crate::model::Scene),
    mut strokes: Vec<Vec<[f64; 2]>>,
    path: Vec<[f64; 2]>,
    span: (f64, f64),
) -> Result<LineCase, StudyError> {
    let mut s = base.to_scene();
    change(&mut s);
    strokes.push(path.clone());
    let scene = write::scene(&s.validate()?, strokes)?;
    Ok(LineCase { sweep, value, scene, path, from_m: span.0, to_m: span.1 })
}

/// `[study.line-study]` the cases on `base` (a writing scene in the wear reading: the built-in
/// one by default). `quick` leaves out the 3 m pre-wear and the finest spacing.
pub fn line_cases(base: &ValidScene, quick: bool) -> Result<Vec<LineCase>, StudyError> {
    let mut out = Vec::new();
    let mid = (0.01, 0.05);
    for &m in PRE_WEAR_M.iter().filter(|&&m| !quick || m < 2.0) {
        out.push(case(base, "wear", m, |_| {}, pre_wear(m, 1.0), straight(1.0), mid)?);
    }
    for &sp in SPACINGS_M.iter().filter(|&&s| !quick || s > 1.5e-4) {
        let set = |s: &mut crate::model::Scene| {
            s.chalk.tip_spacing_m = sp;
            s.chalk.ring_spacing_m = sp;
            s.chalk.particle_radius_m = sp / 2.0;
            s.chalk.sides = ((75.0 * 4.0e-4 / sp) as u32).max(3);
        };
        out.push(case(base, "spacing", sp, set, pre_wear(1.0, 1.0), straight(1.0), mid)?);
    }
    for &p in &PRESSES_N {
        let set = |s: &mut crate::model::Scene| s.hand.as_mut().expect("a writing scene has a hand").press_n = p;
        out.push(case(base, "press", p, set, pre_wear(0.2, 1.0), straight(1.0), mid)?);
    }
    let len = std::f64::consts::TAU * CIRCLE_R_M;
    out.push(case(base, "circle", CIRCLE_R_M, |_| {}, pre_wear(1.0, 1.0), circle(), (0.1 * len, 0.9 * len))?);
    for &roll in &ROLLS_DEG {
        // on its side along v, one end `roll` degrees lower, dragged across its axis along u
        let t = roll.to_radians();
        let axis = Direction::new([0.0, t.cos(), -t.sin()]).expect("a unit axis");
        out.push(case(base, "side", roll, |s| s.chalk.axis = axis, Vec::new(), vec![[0.0, 0.0], [PRE_STROKE_M, 0.0]], (0.04, 0.05))?);
    }
    // the built-in stick leans with its tip toward +u: moving +u the hand pushes it, -u drags it
    for (sweep, dir) in [("push", 1.0), ("drag", -1.0)] {
        out.push(case(base, sweep, 0.2, |_| {}, pre_wear(0.2, dir), straight(dir), mid)?);
    }
    Ok(out)
}

/// The first peak (at least 0.3) of the autocorrelation of `x` (its mean removed), in samples.
fn first_peak(x: &[f64]) -> Option<usize> {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    let d: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let var: f64 = d.iter().map(|v| v * v).sum();
    if n < 8 || var <= 0.0 {
        return None;
    }
    let r: Vec<f64> = (0..n / 2).map(|lag| d.iter().zip(&d[lag..]).map(|(a, b)| a * b).sum::<f64>() / var).collect();
    (2..r.len().saturating_sub(1)).find(|&k| r[k] >= 0.3 && r[k] >= r[k - 1] && r[k] >= r[k + 1] && r[1..k].iter().any(|&v| v < 0.0))
}

/// `[study.line-study]` run one case and measure its line.
pub fn run_line_case(c: &LineCase) -> Result<LineRow, StudyError> {
    let mut sim = Simulation::new(&c.scene)?;
    while sim.step().is_some() {}
    let d = sim.deposits();
    let line = measure(d, &c.path, c.from_m, c.to_m, HALF_SPAN_M);
    // the facet: active particles within a diameter of the lowest, across the last segment's
    // direction
    let stick = sim.stick();
    let board = stick.board();
    let (act, world) = (stick.active(), stick.world_positions());
    let pts: Vec<(f64, [f64; 2])> = world.iter().zip(act).filter(|(_, a)| **a).map(|(p, _)| (board.height(p), board.uv(p))).collect();
    let low = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let depth = 2.0 * c.scene.chalk.particle_radius_m;
    let (a, b) = (c.path[c.path.len() - 2], c.path[c.path.len() - 1]);
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let across = [-(b[1] - a[1]) / len, (b[0] - a[0]) / len];
    let proj: Vec<f64> = pts.iter().filter(|p| p.0 <= low + depth).map(|p| p.1[0] * across[0] + p.1[1] * across[1]).collect();
    let facet_across_m = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max) - proj.iter().copied().fold(f64::INFINITY, f64::min);
    let band_m = (c.sweep == "side").then(|| side_band(&sim, c));
    let dot_spacing_m = line.as_ref().and_then(|l| first_peak(&l.station_peaks)).map(|k| k as f64 * SAMPLE_M);
    Ok(LineRow {
        sweep: c.sweep,
        value: c.value,
        particles: sim.field().len(),
        line,
        facet_across_m,
        band_m,
        worn_volume_m3: sim.writing().worn_volume_m3,
        dot_spacing_m,
    })
}

/// The band a stick on its side laid in the last centimetre of its stroke: the extent in v of the
/// cells at least 0.05 opaque with u in the stroke's last centimetre.
fn side_band(sim: &Simulation, c: &LineCase) -> f64 {
    let d = sim.deposits();
    let (u0, u1) = (c.path[0][0] + c.from_m, c.path[0][0] + c.to_m);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for ((i, j), _) in d.cells() {
        let u = (i as f64 + 0.5) * DEPOSIT_CELL_M;
        if u >= u0 && u <= u1 && d.cell_opacity(i, j) >= 0.05 {
            let v = (j as f64 + 0.5) * DEPOSIT_CELL_M;
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if hi >= lo { hi - lo + DEPOSIT_CELL_M } else { 0.0 }
}

/// A verdict against a number the issue set.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LineVerdict {
    /// What is measured.
    pub what: String,
    /// The measured value.
    pub value: f64,
    /// The bound, as text.
    pub bound: &'static str,
    /// Whether it holds.
    pub pass: bool,
}

/// `[study.line-study]` the verdicts over the rows present.
pub fn line_verdicts(rows: &[LineRow]) -> Vec<LineVerdict> {
    let get = |sweep: &str, value: f64| rows.iter().find(|r| r.sweep == sweep && (r.value - value).abs() <= 1e-12 * value.abs());
    let stat = |sweep: &str, value: f64| get(sweep, value).and_then(|r| r.line.clone());
    let mut out = Vec::new();
    let mut v = |what: String, value: f64, bound: &'static str, pass: bool| out.push(LineVerdict { what, value, bound, pass });
    if let (Some(r), Some(l)) = (get("wear", 1.0), stat("wear", 1.0)) {
        v("width after 1 m, mm".into(), l.width_m * 1e3, ">= 1.5", l.width_m >= 1.5e-3);
        let rel = (l.width_m - r.facet_across_m).abs() / r.facet_across_m;
        v("width against the facet across the stroke after 1 m, relative difference".into(), rel, "<= 0.25", rel <= 0.25);
        v("centre p95 after 1 m, mm".into(), l.centre_p95_m * 1e3, "<= 0.3", l.centre_p95_m <= 3e-4);
    }
    if let (Some(a), Some(b)) = (stat("wear", 0.2), stat("wear", 3.0)) {
        v("width after 3 m over width after 0.2 m".into(), b.width_m / a.width_m, ">= 1.3", b.width_m >= 1.3 * a.width_m);
    }
    let sp: Vec<LineStats> = SPACINGS_M.iter().filter_map(|&s| stat("spacing", s)).collect();
    if sp.len() >= 2 {
        let finest = sp[sp.len() - 1].width_m;
        let worst = sp.iter().map(|l| (l.width_m - finest).abs() / finest).fold(0.0, f64::max);
        v("widths across spacings, largest difference from the finest".into(), worst, "<= 0.15", worst <= 0.15);
        let means: Vec<f64> = sp.iter().map(|l| l.centre_mean_m).collect();
        let spread = means.iter().copied().fold(f64::NEG_INFINITY, f64::max) - means.iter().copied().fold(f64::INFINITY, f64::min);
        v("centre across spacings, spread, mm".into(), spread * 1e3, "<= 0.3", spread <= 3e-4);
    }
    let worn: Vec<f64> = SPACINGS_M.iter().filter_map(|&s| get("spacing", s).map(|r| r.worn_volume_m3)).collect();
    if worn.len() >= 2 {
        let max = worn.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let spread = (max - worn.iter().copied().fold(f64::INFINITY, f64::min)) / max;
        v("worn volume across spacings, (max - min) / max".into(), spread, "<= 0.05", spread <= 0.05);
    }
    if let Some(l) = stat("circle", CIRCLE_R_M) {
        v("centre p95 on the 2 cm circle, mm".into(), l.centre_p95_m * 1e3, "<= 0.3", l.centre_p95_m <= 3e-4);
    }
    for &roll in &ROLLS_DEG {
        if let Some(b) = get("side", roll).and_then(|r| r.band_m) {
            v(format!("band of a stick on its side rolled {roll} deg, mm"), b * 1e3, ">= 70", b >= 0.07);
        }
    }
    if let (Some(lo), Some(hi)) = (stat("press", 0.3), stat("press", 3.0)) {
        v(
            "mean opacity at 3 N over that at 0.3 N".into(),
            hi.mean_opacity / lo.mean_opacity,
            ">= 1.3",
            hi.mean_opacity >= 1.3 * lo.mean_opacity,
        );
        v("mean opacity at 3 N".into(), hi.mean_opacity, "<= 0.95", hi.mean_opacity <= 0.95);
        v("mean opacity at 0.3 N".into(), lo.mean_opacity, ">= 0.15", lo.mean_opacity >= 0.15);
    }
    for &p in &PRESSES_N {
        if let Some(l) = stat("press", p) {
            let g = l.p10_opacity / l.median_opacity;
            v(format!("grain at {p} N: 10th percentile over median opacity"), g, "<= 0.7", g <= 0.7);
        }
    }
    out
}

/// `line.csv`'s rows.
pub fn render_csv(rows: &[LineRow]) -> String {
    let mut s = String::from(
        "sweep,value,particles,width_m,facet_across_m,centre_p95_m,centre_wander_m,centre_mean_m,mean_opacity,median_opacity,p10_opacity,gap_stations,stations,band_m,dot_spacing_m,worn_volume_m3\n",
    );
    let o = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
    for r in rows {
        let l = r.line.as_ref();
        s.push_str(&format!(
            "{},{:e},{},{},{:e},{},{},{},{},{},{},{},{},{},{},{:e}\n",
            r.sweep,
            r.value,
            r.particles,
            o(l.map(|l| l.width_m)),
            r.facet_across_m,
            o(l.map(|l| l.centre_p95_m)),
            o(l.map(|l| l.centre_wander_m)),
            o(l.map(|l| l.centre_mean_m)),
            o(l.map(|l| l.mean_opacity)),
            o(l.map(|l| l.median_opacity)),
            o(l.map(|l| l.p10_opacity)),
            l.map_or(String::new(), |l| l.gap_stations.to_string()),
            l.map_or(String::new(), |l| l.stations.to_string()),
            o(r.band_m),
            o(r.dot_spacing_m),
            r.worn_volume_m3
        ));
    }
    s
}

/// `line.md`: the verdicts, then every row.
pub fn render_md(scene_name: &str, rows: &[LineRow], verdicts: &[LineVerdict]) -> String {
    let mut s = format!(
        "# chalk study line: {scene_name}\n\nWhat the wear reading's line looks like (`[study.line-study]`, `[study.line]`).\n\n| measure | value | bound | |\n|---|---|---|---|\n"
    );
    for v in verdicts {
        s.push_str(&format!("| {} | {:.3} | {} | {} |\n", v.what, v.value, v.bound, if v.pass { "ok" } else { "MISSED" }));
    }
    s.push_str("\n| sweep | value | particles | width mm | facet across mm | centre p95 mm | wander mm | mean opacity | p10 / median | gaps | band mm | dot spacing mm |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let mm = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.2}", v * 1e3));
    for r in rows {
        let l = r.line.as_ref();
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.2} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.sweep,
            r.value,
            r.particles,
            mm(l.map(|l| l.width_m)),
            r.facet_across_m * 1e3,
            mm(l.map(|l| l.centre_p95_m)),
            mm(l.map(|l| l.centre_wander_m)),
            l.map_or("-".to_string(), |l| format!("{:.3}", l.mean_opacity)),
            l.map_or("-".to_string(), |l| format!("{:.2}", l.p10_opacity / l.median_opacity)),
            l.map_or("-".to_string(), |l| format!("{}/{}", l.gap_stations, l.stations)),
            mm(r.band_m),
            mm(r.dot_spacing_m)
        ));
    }
    s
}

/// `line.json`.
pub fn render_json(scene_name: &str, rows: &[LineRow], verdicts: &[LineVerdict]) -> serde_json::Value {
    serde_json::json!({ "generator": "chalk study line", "scene": scene_name, "verdicts": verdicts, "rows": rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[study.line-study]` the autocorrelation finds a dotted line's period and nothing in a
    /// solid or a random-free ramp.
    #[test]
    fn a_dotted_line_reads_its_spacing() {
        let dots: Vec<f64> = (0..400).map(|k| if (k / 10) % 2 == 0 { 1.0 } else { 0.1 }).collect();
        assert_eq!(first_peak(&dots), Some(20));
        assert_eq!(first_peak(&vec![0.8; 400]), None);
        let ramp: Vec<f64> = (0..400).map(|k| k as f64).collect();
        assert_eq!(first_peak(&ramp), None);
    }

    /// `[study.line-study]` the cases: each sweep's values, the pre-wear as many 5 cm strokes as
    /// its metres ask, the measured path last, and `quick` leaving out the two costliest.
    #[test]
    fn the_cases_are_the_sweeps() {
        let base = write::builtin();
        let all = line_cases(&base, false).unwrap();
        let count = |v: &[LineCase], s: &str| v.iter().filter(|c| c.sweep == s).count();
        assert_eq!((count(&all, "wear"), count(&all, "spacing"), count(&all, "press"), count(&all, "side")), (3, 3, 3, 2));
        let three = all.iter().find(|c| c.sweep == "wear" && c.value == 3.0).unwrap();
        let strokes = &three.scene.hand.as_ref().unwrap().strokes;
        assert_eq!(strokes.len(), 61);
        assert_eq!(strokes.last().unwrap(), &three.path);
        let quick = line_cases(&base, true).unwrap();
        assert_eq!(all.len() - quick.len(), 2);
    }
}
