//! `chalk study fracture` (`[study.fracture]`): the elastic network of `spec/fracture.md` against
//! beam theory over a ladder of spacings, the observed orders, the neck sweep of
//! `[fracture.conditioning]`, the stress along the stick before the break, and the report. The
//! solve's cost is timed by the caller (the clock is the command line's) and handed in as rows.

use std::f64::consts::PI;
use std::fmt::Write;

use crate::model::{Chalk, FractureError, Material, Network, Reading, Shape, StationLoad, inset, z_back};
use crate::num::vec::Vec3;
use crate::study::convergence::{Fit, MARK, fit_order};

/// `[study.fracture]` the spacing ladder, m: the default 0.4 mm with two coarser and two finer.
pub const SPACING_LADDER_M: [f64; 5] = [0.0016, 0.0008, 0.0004, 0.0002, 0.0001];

/// `[study.fracture]` the tip load of the comparisons, N (the network is linear: any load gives
/// the same relative errors).
pub const TIP_LOAD_N: f64 = 1.0;

/// `[fracture.stations]` the network's shape for `chalk` at `spacing_m` in the wear reading, held
/// over `held_length_m`.
pub fn shape(chalk: &Chalk, spacing_m: f64, held_length_m: f64) -> Shape {
    let z_tip = chalk.length_m / 2.0 - inset(chalk, Reading::Wear);
    Shape::rings(chalk.radius_m, chalk.length_m, z_tip, z_back(chalk, Reading::Wear), spacing_m, chalk.sides, held_length_m)
}

/// A load `force` at station 0, nothing elsewhere.
pub fn tip_load(stations: usize, force: Vec3) -> Vec<StationLoad> {
    let mut loads = vec![StationLoad::zero(); stations];
    loads[0].force_n = force;
    loads
}

/// One rung of the beam comparison (`[fracture.cantilever]`).
#[derive(Debug, Clone, PartialEq)]
pub struct BeamRow {
    /// Spacing s, m.
    pub spacing_m: f64,
    /// Stations.
    pub stations: usize,
    /// The free length from the grip's edge, m (the closed forms' L).
    pub length_m: f64,
    /// The free length from the last clamped station, m.
    pub clamped_length_m: f64,
    /// Tip deflection of the network, m.
    pub deflection_m: f64,
    /// Euler–Bernoulli's `F L^3 / (3 E I)`, m.
    pub deflection_eb_m: f64,
    /// Timoshenko's limit over the clamped length, `F Lc^3 / (3 E I) + F Lc / (G A)`, m.
    pub deflection_limit_m: f64,
    /// The largest bond stress, Pa.
    pub stress_pa: f64,
    /// `32 F L / (pi d^3)`, Pa.
    pub stress_eb_pa: f64,
    /// `32 F Lc / (pi d^3)`, Pa.
    pub stress_limit_pa: f64,
    /// The breaking load of the network, N.
    pub breaking_n: f64,
    /// `sigma_t pi d^3 / (32 L)`, N.
    pub breaking_eb_n: f64,
    /// Whether at 1 % above the breaking load the stick split into two pieces at the interface in
    /// front of the grip, and not at 1 % below.
    pub snaps_at_grip: bool,
    /// Whether pressed along the axis by the breaking load no bond broke.
    pub axial_holds: bool,
}

impl BeamRow {
    /// Relative error of the deflection against Euler–Bernoulli.
    pub fn deflection_error(&self) -> f64 {
        rel(self.deflection_m, self.deflection_eb_m)
    }
    /// Relative error of the stress against Euler–Bernoulli.
    pub fn stress_error(&self) -> f64 {
        rel(self.stress_pa, self.stress_eb_pa)
    }
    /// Relative error of the breaking load.
    pub fn breaking_error(&self) -> f64 {
        rel(self.breaking_n, self.breaking_eb_n)
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `[study.fracture]` `[fracture.cantilever]` one rung: deflection, stress, breaking load and the
/// axial press.
pub fn beam_row(chalk: &Chalk, material: Material, held_length_m: f64, spacing_m: f64) -> Result<BeamRow, FractureError> {
    let s = shape(chalk, spacing_m, held_length_m);
    let stations = s.stations_z_m.len();
    let mut net = Network::new(s.clone(), material)?;
    let clamped = net.clamped().iter().position(|&c| c).expect("a network clamps a station");
    let (r, d, e) = (s.radius_m, 2.0 * s.radius_m, material.young_modulus_pa);
    let i = PI * r.powi(4) / 4.0;
    let l = s.stations_z_m[0] - s.grip_edge_z_m;
    let lc = s.stations_z_m[0] - s.stations_z_m[clamped];
    let f = TIP_LOAD_N;
    let sol = net.solve(&tip_load(stations, Vec3::new(f, 0.0, 0.0)))?;
    let stress_pa = sol.largest().map_or(0.0, |b| b.1);
    let breaking_n = material.strength_pa / (stress_pa / f);
    let below = Network::new(s.clone(), material)?.load(&tip_load(stations, Vec3::new(0.99 * breaking_n, 0.0, 0.0)))?;
    let above = Network::new(s.clone(), material)?.load(&tip_load(stations, Vec3::new(1.01 * breaking_n, 0.0, 0.0)))?;
    let n = s.sectors as usize;
    let snaps_at_grip = below.broken.is_empty()
        && above.pieces.len() == 2
        && above.pieces[0].last_station == clamped - 1
        && above.broken.iter().all(|id| id / n == clamped - 1);
    let axial = Network::new(s.clone(), material)?.load(&tip_load(stations, Vec3::new(0.0, 0.0, -breaking_n)))?;
    Ok(BeamRow {
        spacing_m,
        stations,
        length_m: l,
        clamped_length_m: lc,
        deflection_m: sol.displacement[0][0],
        deflection_eb_m: f * l.powi(3) / (3.0 * e * i),
        deflection_limit_m: f * lc.powi(3) / (3.0 * e * i) + f * lc / (material.shear_modulus_pa() * PI * r * r),
        stress_pa,
        stress_eb_pa: 32.0 * f * l / (PI * d.powi(3)),
        stress_limit_pa: 32.0 * f * lc / (PI * d.powi(3)),
        breaking_n,
        breaking_eb_n: material.strength_pa * PI * d.powi(3) / (32.0 * l),
        snaps_at_grip,
        axial_holds: axial.broken.is_empty(),
    })
}

/// `[study.fracture]` the observed orders over the ladder, against the limits the network tends
/// to over its clamped length (deflection: Timoshenko's; stress: `32 F Lc / (pi d^3)`).
pub fn orders(rows: &[BeamRow]) -> (Option<Fit>, Option<Fit>) {
    let h: Vec<f64> = rows.iter().map(|r| r.spacing_m).collect();
    let ed: Vec<f64> = rows.iter().map(|r| rel(r.deflection_m, r.deflection_limit_m)).collect();
    let es: Vec<f64> = rows.iter().map(|r| rel(r.stress_pa, r.stress_limit_pa)).collect();
    (fit_order(&h, &ed), fit_order(&h, &es))
}

/// One row of the neck sweep (`[fracture.conditioning]`): an interface in the middle of the free
/// length cut down to `sectors_left` of `sectors`, loaded across.
#[derive(Debug, Clone, PartialEq)]
pub struct NeckRow {
    /// Sectors of the stick.
    pub sectors: u32,
    /// Sectors left at the neck.
    pub sectors_left: u32,
    /// The solve's relative residual and condition estimate, or the error it reported.
    pub outcome: Result<(f64, f64), FractureError>,
    /// Whether every displacement came out finite (always, when the solve succeeded).
    pub finite: bool,
}

/// `[fracture.conditioning]` the sides of the finely cut stick of the neck sweep: one sector of
/// it left is a neck whose smallest second moment is 1e-10 of the disc's.
pub const FINE_SIDES: u32 = 2000;

/// `[fracture.conditioning]` the neck sweep: n, n/2, 4 and 1 sectors left of the stick's n, and 1
/// of [`FINE_SIDES`], under a small tip load across.
pub fn neck_rows(chalk: &Chalk, material: Material, held_length_m: f64) -> Result<Vec<NeckRow>, FractureError> {
    let n = chalk.sides;
    let mut rows = Vec::new();
    for (sectors, left) in [(n, n), (n, n / 2), (n, 4.min(n)), (n, 1), (FINE_SIDES, 1)] {
        let mut c = chalk.clone();
        c.sides = sectors;
        let s = shape(&c, chalk.ring_spacing_m, held_length_m);
        let mut net = Network::new(s.clone(), material)?;
        let k = net.clamped().iter().position(|&c| c).expect("clamped") / 2;
        for m in left..sectors {
            net.break_bond(k * sectors as usize + m as usize);
        }
        let out = net.solve(&tip_load(s.stations_z_m.len(), Vec3::new(1e-3, 1e-3, 0.0)));
        let finite = out.as_ref().is_ok_and(|sol| sol.displacement.iter().flatten().all(|x| x.is_finite()));
        rows.push(NeckRow { sectors, sectors_left: left, outcome: out.map(|sol| (sol.residual, sol.condition)), finite });
    }
    Ok(rows)
}

/// `[study.fracture]` the stress along the stick just below the breaking load: (body z of each
/// interface, its largest bond stress over the strength), from the tip.
pub fn stress_profile(chalk: &Chalk, material: Material, held_length_m: f64) -> Result<Vec<(f64, f64)>, FractureError> {
    let row = beam_row(chalk, material, held_length_m, chalk.ring_spacing_m)?;
    let s = shape(chalk, chalk.ring_spacing_m, held_length_m);
    let mut net = Network::new(s.clone(), material)?;
    let sol = net.solve(&tip_load(s.stations_z_m.len(), Vec3::new(0.99 * row.breaking_n, 0.0, 0.0)))?;
    let per = sol.interface_stress_pa(s.sectors);
    Ok(per.iter().enumerate().map(|(k, st)| ((s.stations_z_m[k] + s.stations_z_m[k + 1]) / 2.0, st / material.strength_pa)).collect())
}

/// `[study.fracture]` the cost of one network's solve, timed by the caller: sparse (faer's
/// sparse Cholesky) beside dense (faer's dense Cholesky of the same matrix).
#[derive(Debug, Clone, PartialEq)]
pub struct CostRow {
    /// Stations.
    pub stations: usize,
    /// Unknowns.
    pub unknowns: usize,
    /// Stored entries of the lower triangle.
    pub nonzeros: usize,
    /// Sparse assembly, factorisation and condition estimate (`[fracture.conditioning]`), s.
    pub sparse_factor_s: f64,
    /// Sparse re-solve, s.
    pub sparse_solve_s: f64,
    /// Dense factorisation, s (None when it was left out for its size).
    pub dense_factor_s: Option<f64>,
    /// Dense solve, s.
    pub dense_solve_s: Option<f64>,
    /// Largest difference of the two solutions over the largest displacement.
    pub difference: Option<f64>,
}

fn order_cell(f: &Option<Fit>) -> String {
    f.as_ref().map_or("-".to_string(), |f| format!("{:.3}", f.order))
}

/// `[study.fracture]` the report as Markdown.
pub fn render_md(chalk: &Chalk, material: Material, held_length_m: f64, rows: &[BeamRow], necks: &[NeckRow], costs: &[CostRow]) -> String {
    let mut md = format!("<!-- {MARK} fracture -->\n# Fracture study\n\n");
    let _ = writeln!(
        md,
        "Stick R = {} m, length {} m, {} sectors; E = {:e} Pa, sigma_t = {:e} Pa, nu = {}; held over {} m; tip load {} N across.\n",
        chalk.radius_m,
        chalk.length_m,
        chalk.sides,
        material.young_modulus_pa,
        material.strength_pa,
        material.poisson_ratio,
        held_length_m,
        TIP_LOAD_N
    );
    md.push_str("## Against beam theory (`[fracture.cantilever]`)\n\n");
    md.push_str("| spacing (m) | stations | L (m) | deflection (m) | F L^3/(3EI) (m) | error | stress (Pa) | 32FL/(pi d^3) (Pa) | error | breaking (N) | sigma_t pi d^3/(32L) (N) | error | snaps at grip | axial holds |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            md,
            "| {:e} | {} | {:.5} | {:.6e} | {:.6e} | {:.2} % | {:.6e} | {:.6e} | {:.2} % | {:.4} | {:.4} | {:.2} % | {} | {} |",
            r.spacing_m,
            r.stations,
            r.length_m,
            r.deflection_m,
            r.deflection_eb_m,
            100.0 * r.deflection_error(),
            r.stress_pa,
            r.stress_eb_pa,
            100.0 * r.stress_error(),
            r.breaking_n,
            r.breaking_eb_n,
            100.0 * r.breaking_error(),
            r.snaps_at_grip,
            r.axial_holds
        );
    }
    let (pd, ps) = orders(rows);
    let _ = writeln!(
        md,
        "\nObserved order in the spacing (errors against the limits over the clamped length Lc): deflection {} (against Timoshenko's F Lc^3/(3EI) + F Lc/(GA); the midpoint rule's 2), grip stress {} (the interface half a spacing in front of the grip: 1). Against Euler–Bernoulli the deflection keeps Timoshenko's shear, F L/(G A) over F L^3/(3 E I).\n",
        order_cell(&pd),
        order_cell(&ps)
    );
    md.push_str("## A nearly cut stick (`[fracture.conditioning]`)\n\n| sectors | left | relative residual | condition estimate | finite |\n|---|---|---|---|---|\n");
    for n in necks {
        let cells = match &n.outcome {
            Ok((r, c)) => format!("{r:.2e} | {c:.2e}"),
            Err(e) => format!("error: {e} | -"),
        };
        let _ = writeln!(md, "| {} | {} | {} | {} |", n.sectors, n.sectors_left, cells, n.finite);
    }
    md.push_str("\n## Cost of the solve\n\n| stations | unknowns | stored entries | sparse assembly + factor + condition estimate (s) | sparse re-solve (s) | dense factor (s) | dense solve (s) | difference |\n|---|---|---|---|---|---|---|---|\n");
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3e}"));
    for c in costs {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3e} | {:.3e} | {} | {} | {} |",
            c.stations,
            c.unknowns,
            c.nonzeros,
            c.sparse_factor_s,
            c.sparse_solve_s,
            opt(c.dense_factor_s),
            opt(c.dense_solve_s),
            opt(c.difference)
        );
    }
    md
}

/// `[fracture.figure]` the scene of the figure: `scenes/snap.toml`, built in.
pub const SNAP_SCENE: &str = include_str!("../../scenes/snap.toml");

/// `[fracture.figure]` the loads the figure draws the stress at, as fractions of the load of the
/// step that snapped, besides the step just before it and the breaking step itself.
pub const SNAP_FRACTIONS: [f64; 3] = [0.25, 0.5, 0.75];

/// `[fracture.figure]` the stress along the stick in one step of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct StressLine {
    /// The step.
    pub step: u64,
    /// The contact's normal force that step, N (`|f_normal|`).
    pub normal_n: f64,
    /// Per interface from the tip: (distance from the tip's station, m; largest bond stress over
    /// the strength).
    pub stress: Vec<(f64, f64)>,
}

/// `[fracture.figure]` a run that snaps, as the figure draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapFigure {
    /// The stick's length, m.
    pub length_m: f64,
    /// From the tip's station to the held end (body z `-L/2`), m.
    pub span_m: f64,
    /// From the tip's station to the grip's edge, m.
    pub grip_edge_m: f64,
    /// The strength, Pa.
    pub strength_pa: f64,
    /// The stress before the break: at [`SNAP_FRACTIONS`] of the breaking step's load (the first
    /// step at or above each), the step before the break, and the breaking step's first solve.
    pub lines: Vec<StressLine>,
    /// The pieces after the break, from the tip: (from, to) distance from the tip's station, m,
    /// and whether the hand holds it.
    pub pieces: Vec<(f64, f64, bool)>,
    /// The interfaces that broke through, distance from the tip's station, m.
    pub cut_at_m: Vec<f64>,
}

/// Why the figure could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SnapFigureError {
    /// The scene cannot be read or run.
    #[error(transparent)]
    Study(#[from] super::metrics::StudyError),
    /// The run has no network (no `[fracture]`, or not the wear reading).
    #[error("the figure's scene has no elastic network: it needs [fracture] in the wear reading")]
    NoNetwork,
    /// The run never snapped.
    #[error("the figure's scene never snaps in its {0} steps")]
    NoSnap(u64),
    /// A solve was refused (`[fracture.conditioning]`).
    #[error(transparent)]
    Fracture(#[from] FractureError),
}

/// `[fracture.figure]` run `scene` (a fracture run) to its end, keeping the stress along the stick
/// in the steps the figure draws (the network's first solve of each step,
/// [`Network::last_first_solve`]) and the pieces after the first break.
pub fn snap_figure(scene: &crate::model::ValidScene) -> Result<SnapFigure, SnapFigureError> {
    use crate::num::vec::norm;
    let line = |step: u64, normal_n: f64, net: &Network| -> Option<StressLine> {
        let sol = net.last_first_solve()?;
        let s = net.shape();
        let z0 = s.stations_z_m[0];
        let sigma = net.material().strength_pa;
        let per = sol.interface_stress_pa(s.sectors);
        let stress = per.iter().enumerate().map(|(k, st)| (z0 - (s.stations_z_m[k] + s.stations_z_m[k + 1]) / 2.0, st / sigma)).collect();
        Some(StressLine { step, normal_n, stress })
    };
    // first pass: the breaking step and its load
    let mut sim = crate::sim::Simulation::new(scene).map_err(super::metrics::StudyError::from)?;
    if sim.stick().network().is_none() {
        return Err(SnapFigureError::NoNetwork);
    }
    let mut history: Vec<(u64, f64)> = Vec::new();
    let mut broke = None;
    while let Some(r) = sim.step() {
        history.push((r.step, norm(&crate::num::vec::Vec3::from(r.f_normal))));
        if r.snapped.as_ref().is_some_and(|s| !s.is_empty()) {
            broke = Some(r.step);
            break;
        }
    }
    if let Some(e) = sim.stick().fracture_error() {
        return Err(e.clone().into());
    }
    let Some(break_step) = broke else { return Err(SnapFigureError::NoSnap(sim.total_steps())) };
    let break_load = history.last().map_or(0.0, |h| h.1);
    let mut wanted: Vec<u64> = SNAP_FRACTIONS
        .iter()
        .filter_map(|f| history.iter().find(|h| h.1 >= f * break_load).map(|h| h.0))
        .chain([break_step - 1, break_step])
        .collect();
    wanted.sort_unstable();
    wanted.dedup();
    // second pass: the same run (deterministic), read at the wanted steps
    let mut sim = crate::sim::Simulation::new(scene).map_err(super::metrics::StudyError::from)?;
    let mut lines = Vec::new();
    while let Some(r) = sim.step() {
        if wanted.contains(&r.step) {
            let net = sim.stick().network().ok_or(SnapFigureError::NoNetwork)?;
            lines.extend(line(r.step, norm(&crate::num::vec::Vec3::from(r.f_normal)), net));
        }
        if r.step == break_step {
            break;
        }
    }
    let net = sim.stick().network().ok_or(SnapFigureError::NoNetwork)?;
    let s = net.shape();
    let z0 = s.stations_z_m[0];
    let half = s.spacing_m / 2.0;
    let end = z0 + scene.chalk.length_m / 2.0;
    let pieces: Vec<(f64, f64, bool)> = net
        .pieces()
        .iter()
        .map(|p| {
            let from = if p.first_station == 0 { 0.0 } else { z0 - s.stations_z_m[p.first_station] - half };
            let to = if p.last_station + 1 == s.stations_z_m.len() { end } else { z0 - s.stations_z_m[p.last_station] + half };
            (from, to, p.held)
        })
        .collect();
    let cut_at_m = pieces.iter().skip(1).map(|p| p.0).collect();
    Ok(SnapFigure {
        length_m: scene.chalk.length_m,
        span_m: end,
        grip_edge_m: z0 - s.grip_edge_z_m,
        strength_pa: net.material().strength_pa,
        lines,
        pieces,
        cut_at_m,
    })
}

/// `[fracture.figure]` the run's section of `fracture.md`: each line's step, load, largest
/// stress and where, then the pieces.
pub fn render_snap_md(fig: &SnapFigure) -> String {
    let mut md = String::from(
        "\n## A stick that snaps in a run (`scenes/snap.toml`, `[fracture.figure]`)\n\n![stress along the stick before the break, and the pieces after](snap.svg)\n\n| step | normal force (N) | largest bond stress / strength | at (mm from the tip's station) |\n|---|---|---|---|\n",
    );
    for l in &fig.lines {
        let (at, top) = l.stress.iter().fold((0.0, f64::NEG_INFINITY), |b, &(x, s)| if s > b.1 { (x, s) } else { b });
        let _ = writeln!(md, "| {} | {:.4} | {:.4} | {:.2} |", l.step, l.normal_n, top, 1e3 * at);
    }
    let _ = writeln!(
        md,
        "\nThe grip's edge is {:.2} mm from the tip's station (the interfaces the grip clamps on both sides carry no stress: it takes the load); the stick broke through at {} mm. After the break:\n",
        1e3 * fig.grip_edge_m,
        fig.cut_at_m.iter().map(|c| format!("{:.2}", 1e3 * c)).collect::<Vec<_>>().join(", ")
    );
    md.push_str("| piece | from (mm) | to (mm) | |\n|---|---|---|---|\n");
    for (k, (a, b, held)) in fig.pieces.iter().enumerate() {
        let what = if *held { "in the hand" } else { "cut off, left where it broke ([fracture.pieces.shown])" };
        let _ = writeln!(md, "| {k} | {:.2} | {:.2} | {what} |", 1e3 * a, 1e3 * b);
    }
    md
}
