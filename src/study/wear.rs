//! `[study.wear]` does the model wear like chalk? Worn volume against load, sliding distance,
//! particle radius and tilt azimuth, in each reading, on one straight stroke drawn by the hand;
//! Archard's law says the volume is proportional to load times distance and independent of how
//! the stick is discretised.

use serde::Serialize;

use super::metrics::StudyError;
use crate::model::{Direction, Reading, Scene, ValidScene};
use crate::model::{grip_limit_s, travel_limit_s};
use crate::num::vec::{cross, dot};
use crate::sim::Simulation;
use crate::write;

/// The presses of the load sweep, N.
pub const LOADS_N: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];
/// The stroke lengths of the distance sweep, m.
pub const DISTANCES_M: [f64; 4] = [0.02, 0.05, 0.1, 0.2];
/// The particle radii of the resolution sweep, m.
pub const RADII_M: [f64; 3] = [2.0e-4, 1.0e-4, 5.0e-5];
/// The tilt azimuths of the orientation sweep (the stick turned about the board's normal), deg.
pub const AZIMUTHS_DEG: [f64; 4] = [0.0, 15.0, 30.0, 45.0];
/// The stroke of the load, radius and azimuth sweeps, m.
pub const STROKE_M: f64 = 0.1;
/// The readings the study compares.
pub const READINGS: [Reading; 3] = [Reading::Literal, Reading::Physical, Reading::Wear];
/// A rung's timestep is this fraction of the largest inside `[num.stability]`'s limits.
pub const TIMESTEP_MARGIN: f64 = 0.8;

/// One run of the study.
#[derive(Debug, Clone)]
pub struct WearCase {
    /// `load`, `distance`, `twice-distance`, `radius` or `azimuth`.
    pub sweep: &'static str,
    /// The swept value (N, m, m, m, deg).
    pub value: f64,
    /// The scene (reading set).
    pub scene: ValidScene,
}

/// What one run wore.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WearRow {
    /// The sweep.
    pub sweep: &'static str,
    /// The swept value.
    pub value: f64,
    /// The reading.
    pub reading: String,
    /// Worn volume, m^3 (`[output.writing]`).
    pub worn_volume_m3: f64,
    /// Tangential path while touching, m.
    pub sliding_distance_m: f64,
    /// Mean normal force while touching, N.
    pub mean_normal_n: f64,
    /// Work against friction, J.
    pub friction_work_j: f64,
    /// Recessions.
    pub receded: u64,
    /// Coverage (`[board.coverage]`).
    pub coverage: Option<f64>,
    /// Mean sliding speed, m/s.
    pub mean_speed_m_s: f64,
    /// Steps.
    pub steps: u64,
    /// Timestep, s.
    pub timestep_s: f64,
}

/// `[num.stability]` the largest timestep inside both limits, times [`TIMESTEP_MARGIN`].
fn safe_timestep(s: &Scene, mass: f64) -> f64 {
    TIMESTEP_MARGIN * travel_limit_s(s, mass).min(grip_limit_s(s))
}

/// A straight stroke of length `d` along u, on `base` changed by `change`, at a timestep inside
/// the limits.
fn stroke_scene(base: &ValidScene, d: f64, change: impl FnOnce(&mut Scene)) -> Result<ValidScene, StudyError> {
    let mut s = base.to_scene();
    change(&mut s);
    // [plan.stages] the study needs no board image, so no deposit map
    s.output.board_png = false;
    s.output.mesh = false;
    s.output.trace = false;
    let particles = crate::model::generate(&s.chalk, s.run.reading, s.run.seed).len();
    let mass = crate::model::chalk_mass(&s, particles);
    s.run.timestep_s = safe_timestep(&s, mass);
    let v = s.clone().validate()?;
    Ok(write::scene(&v, vec![vec![[0.0, 0.0], [d, 0.0]]])?)
}

/// `[study.wear]` the cases: for each reading, the load sweep ([`LOADS_N`]), the distance sweep
/// ([`DISTANCES_M`]), the same duration at twice the distance (twice the speed), the radius sweep
/// ([`RADII_M`]) and the azimuth sweep ([`AZIMUTHS_DEG`]), each a straight stroke drawn by
/// `base`'s hand (its stick, board and grip; the built-in hand when it has none).
pub fn wear_cases(base: &ValidScene) -> Result<Vec<WearCase>, StudyError> {
    let mut out = Vec::new();
    for reading in READINGS {
        let b = base.with_reading(reading);
        let b = if b.hand.is_some() { b } else { write::scene(&b, vec![vec![[0.0, 0.0], [STROKE_M, 0.0]]])? };
        let hand = b.hand.clone().expect("a hand");
        for press in LOADS_N {
            let scene = stroke_scene(&b, STROKE_M, |s| s.hand.as_mut().expect("hand").press_n = press)?;
            out.push(WearCase { sweep: "load", value: press, scene });
        }
        for d in DISTANCES_M {
            out.push(WearCase { sweep: "distance", value: d, scene: stroke_scene(&b, d, |_| {})? });
        }
        for (d, speed) in [(STROKE_M, hand.speed_m_s), (2.0 * STROKE_M, 2.0 * hand.speed_m_s)] {
            let scene = stroke_scene(&b, d, |s| s.hand.as_mut().expect("hand").speed_m_s = speed)?;
            out.push(WearCase { sweep: "twice-distance", value: d, scene });
        }
        for r in RADII_M {
            out.push(WearCase { sweep: "radius", value: r, scene: stroke_scene(&b, STROKE_M, |s| s.chalk.particle_radius_m = r)? });
        }
        for az in AZIMUTHS_DEG {
            let scene = stroke_scene(&b, STROKE_M, |s| s.chalk.axis = turned(s.chalk.axis, s.board.normal, az))?;
            out.push(WearCase { sweep: "azimuth", value: az, scene });
        }
    }
    Ok(out)
}

/// `d` turned about the unit `n` by `deg` degrees (Rodrigues' rotation).
fn turned(d: Direction, n: Direction, deg: f64) -> Direction {
    let (d, n) = (d.vec3(), n.vec3());
    let (s, c) = (core_math::sin(deg.to_radians()), core_math::cos(deg.to_radians()));
    let r = d * c + cross(&n, &d) * s + n * (dot(&n, &d) * (1.0 - c));
    Direction::new([r.x, r.y, r.z]).expect("a turned direction is a direction")
}

/// Run one case.
pub fn run_wear_case(c: &WearCase) -> Result<WearRow, StudyError> {
    let mut sim = Simulation::new(&c.scene)?;
    while sim.step().is_some() {}
    let w = sim.writing();
    Ok(WearRow {
        sweep: c.sweep,
        value: c.value,
        reading: c.scene.run.reading.as_str().to_string(),
        worn_volume_m3: w.worn_volume_m3,
        sliding_distance_m: w.sliding_distance_m,
        mean_normal_n: w.mean_normal_n,
        friction_work_j: w.friction_work_j,
        receded: sim.summary().receded,
        coverage: w.coverage,
        mean_speed_m_s: w.mean_speed_m_s,
        steps: sim.summary().steps,
        timestep_s: c.scene.run.timestep_s,
    })
}

/// A power law `y = a x^p` fitted by least squares in logs, with its R^2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerFit {
    /// The exponent p.
    pub exponent: f64,
    /// R^2 of the fit in logs (1 when every point lies on the line).
    pub r2: f64,
    /// Points used (those with x > 0 and y > 0).
    pub points: usize,
}

/// Least squares of `log y = log a + p log x` over the points with positive x and y; `None`
/// with fewer than two distinct x (no spread in log x: none, one, or all alike) or an infinite
/// one (the spread is not a number).
pub fn power_fit(x: &[f64], y: &[f64]) -> Option<PowerFit> {
    let pts: Vec<(f64, f64)> = x.iter().zip(y).filter(|(a, b)| **a > 0.0 && **b > 0.0).map(|(a, b)| (a.ln(), b.ln())).collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my) * (p.1 - my)).sum();
    let p = sxy / sxx;
    let r2 = if syy > 0.0 { (sxy * sxy) / (sxx * syy) } else { 1.0 };
    Some(PowerFit { exponent: p, r2, points: pts.len() })
}

/// What one reading's runs say.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WearVerdict {
    /// The reading.
    pub reading: String,
    /// Worn volume against the mean normal force (the load sweep).
    pub load: Option<PowerFit>,
    /// Worn volume against the press the hand was given (the load sweep).
    pub press: Option<PowerFit>,
    /// Worn volume against the sliding distance (the distance sweep).
    pub distance: Option<PowerFit>,
    /// The same duration at twice the distance: the volume's ratio (2 by Archard's law).
    pub twice_distance_ratio: Option<f64>,
    /// Largest relative difference of the volume across the radius sweep (0 by Archard's law).
    pub radius_spread: Option<f64>,
    /// The same between the radii 0.1 and 0.05 mm.
    pub radius_fine_spread: Option<f64>,
    /// Largest relative difference across the azimuth sweep.
    pub azimuth_spread: Option<f64>,
}

fn spread(v: &[f64]) -> Option<f64> {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (v.len() > 1 && hi > 0.0).then(|| (hi - lo) / hi)
}

/// `[study.wear]` the verdicts, one a reading.
pub fn verdicts(rows: &[WearRow]) -> Vec<WearVerdict> {
    let mut out = Vec::new();
    for reading in READINGS {
        let of = |sweep: &str| -> Vec<&WearRow> { rows.iter().filter(|r| r.reading == reading.as_str() && r.sweep == sweep).collect() };
        let vol = |rs: &[&WearRow]| rs.iter().map(|r| r.worn_volume_m3).collect::<Vec<_>>();
        let load = of("load");
        let dist = of("distance");
        let twice = of("twice-distance");
        let radius = of("radius");
        let fine: Vec<&WearRow> = radius.iter().copied().filter(|r| r.value <= 1.0e-4 * (1.0 + 1e-9)).collect();
        out.push(WearVerdict {
            reading: reading.as_str().to_string(),
            load: power_fit(&load.iter().map(|r| r.mean_normal_n).collect::<Vec<_>>(), &vol(&load)),
            press: power_fit(&load.iter().map(|r| r.value).collect::<Vec<_>>(), &vol(&load)),
            distance: power_fit(&dist.iter().map(|r| r.sliding_distance_m).collect::<Vec<_>>(), &vol(&dist)),
            twice_distance_ratio: (twice.len() == 2 && twice[0].worn_volume_m3 > 0.0)
                .then(|| twice[1].worn_volume_m3 / twice[0].worn_volume_m3),
            radius_spread: spread(&vol(&radius)),
            radius_fine_spread: spread(&vol(&fine)),
            azimuth_spread: spread(&vol(&of("azimuth"))),
        });
    }
    out
}

/// `wear.csv` (after its comment line).
pub fn render_csv(rows: &[WearRow]) -> String {
    let mut csv = String::from(
        "sweep,value,reading,worn_volume_m3,sliding_distance_m,mean_normal_n,friction_work_j,receded,coverage,mean_speed_m_s,steps,timestep_s\n",
    );
    for r in rows {
        csv += &format!(
            "{},{:e},{},{:e},{:e},{:e},{:e},{},{},{:e},{},{:e}\n",
            r.sweep,
            r.value,
            r.reading,
            r.worn_volume_m3,
            r.sliding_distance_m,
            r.mean_normal_n,
            r.friction_work_j,
            r.receded,
            r.coverage.map_or(String::new(), |c| format!("{c:.4}")),
            r.mean_speed_m_s,
            r.steps,
            r.timestep_s
        );
    }
    csv
}

fn fit_text(f: &Option<PowerFit>) -> String {
    f.map_or("-".to_string(), |f| format!("{:.2} (R^2 {:.3})", f.exponent, f.r2))
}

fn pct(x: &Option<f64>) -> String {
    x.map_or("-".to_string(), |x| format!("{:.1} %", 100.0 * x))
}

/// `wear.md`.
pub fn render_md(scene_name: &str, rows: &[WearRow], verdicts: &[WearVerdict]) -> String {
    let mut md = format!(
        "# Wear study ({})\n\nBase: {scene_name}. One straight stroke drawn by the hand ({} cm unless swept), each reading; timesteps {} of the largest inside [num.stability]. Archard's law: worn volume proportional to load times sliding distance (exponents 1), independent of the particles ([study.wear]).\n\n",
        super::convergence::MARK,
        STROKE_M * 100.0,
        TIMESTEP_MARGIN
    );
    md += "| reading | exponent vs load (mean normal force) | vs press | vs sliding distance | twice the distance, same time: volume ratio | spread over r = 0.2, 0.1, 0.05 mm | over r = 0.1, 0.05 mm | over azimuths 0 to 45 deg |\n|---|---|---|---|---|---|---|---|\n";
    for v in verdicts {
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            v.reading,
            fit_text(&v.load),
            fit_text(&v.press),
            fit_text(&v.distance),
            v.twice_distance_ratio.map_or("-".to_string(), |x| format!("{x:.3}")),
            pct(&v.radius_spread),
            pct(&v.radius_fine_spread),
            pct(&v.azimuth_spread)
        );
    }
    md += "\n| sweep | value | reading | worn volume (m^3) | sliding (m) | mean normal (N) | recessions | coverage | mean speed (m/s) | steps |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        md += &format!(
            "| {} | {:e} | {} | {:.3e} | {:.4} | {:.3} | {} | {} | {:.3} | {} |\n",
            r.sweep,
            r.value,
            r.reading,
            r.worn_volume_m3,
            r.sliding_distance_m,
            r.mean_normal_n,
            r.receded,
            r.coverage.map_or("-".to_string(), |c| format!("{c:.3}")),
            r.mean_speed_m_s,
            r.steps
        );
    }
    md
}

/// `wear.json`.
pub fn render_json(scene_name: &str, rows: &[WearRow], verdicts: &[WearVerdict]) -> serde_json::Value {
    serde_json::json!({ "generator": super::convergence::MARK, "scene": scene_name, "verdicts": verdicts, "rows": rows })
}

#[cfg(test)]
mod timestep_tests {
    /// `[study.wear]` `[num.stability]` a stroke's timestep is [`super::TIMESTEP_MARGIN`] times
    /// the tighter of the travel and grip limits: in the physical reading the travel's for the
    /// writing hand at 1 Hz, the critically damped grip's (`2 (sqrt 2 - 1) / (2 pi f)` s) at
    /// 10 kHz; in the wear reading, whose grip is implicit (`[hand.implicit]`), the travel's at both.
    #[test]
    fn the_study_timestep_is_the_margin_times_the_tighter_limit() {
        use crate::model::{Reading, grip_limit_s, travel_limit_s};
        let base = crate::model::Scene::from_toml_str(crate::write::BASE_SCENE).expect("the base scene");
        for reading in [Reading::Physical, Reading::Wear] {
            let base = base.with_reading(reading);
            for hz in [1.0, 1e4] {
                let s = super::stroke_scene(&base, 0.01, |s| s.hand.as_mut().expect("hand").frequency_hz = hz).expect("a stroke");
                let particles = crate::model::generate(&s.chalk, s.run.reading, s.run.seed).len();
                let mass = crate::model::chalk_mass(&s, particles);
                let (travel, grip) = (travel_limit_s(&s, mass), grip_limit_s(&s));
                if reading == Reading::Wear {
                    assert_eq!(grip, f64::INFINITY);
                } else {
                    let want = 2.0 * (2.0f64.sqrt() - 1.0) / (std::f64::consts::TAU * hz);
                    assert!((grip - want).abs() <= 1e-15 * want, "{grip} against {want}");
                }
                assert_eq!(s.run.timestep_s, super::TIMESTEP_MARGIN * travel.min(grip), "{hz} Hz");
                assert_eq!(hz == 1e4 && reading == Reading::Physical, grip < travel, "{hz} Hz: grip {grip:e} s, travel {travel:e} s");
            }
        }
    }
}

#[cfg(test)]
mod turned_tests {
    use super::turned;
    use crate::model::Direction;

    /// `[study.wear]` the azimuth sweep turns the stick's axis about the board's normal: by 0
    /// degrees it is the axis itself, by 90 a tilted axis `(1, 0, 1)/sqrt 2` about `z` is
    /// `(0, 1, 1)/sqrt 2` (its tilt from the normal kept), by 180 `(-1, 0, 1)/sqrt 2`.
    #[test]
    fn the_azimuth_turns_the_axis_about_the_normal() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let d = Direction::new([h, 0.0, h]).unwrap();
        let z = Direction::new([0.0, 0.0, 1.0]).unwrap();
        for (deg, want) in [(0.0, [h, 0.0, h]), (90.0, [0.0, h, h]), (180.0, [-h, 0.0, h])] {
            let got = turned(d, z, deg).vec3();
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-15, "{deg} degrees: {got:?}, not {want:?}");
            }
        }
    }
}

#[cfg(test)]
mod spread_tests {
    use super::spread;

    /// `[study.wear]` a sweep's spread is (largest - smallest) / largest; one value, or no
    /// volume worn at all, has none (nothing to compare, not a spread of 0 or NaN).
    #[test]
    fn spread_needs_two_values_and_some_wear() {
        assert_eq!(spread(&[2.0, 1.0, 1.5]), Some(0.5));
        assert_eq!(spread(&[3.0]), None);
        assert_eq!(spread(&[0.0, 0.0]), None);
        assert_eq!(spread(&[]), None);
    }
}

#[cfg(test)]
mod render_tests {
    use super::*;

    fn row(sweep: &'static str, value: f64, reading: &str, vol: f64, dist: f64, normal: f64) -> WearRow {
        WearRow {
            sweep,
            value,
            reading: reading.to_string(),
            worn_volume_m3: vol,
            sliding_distance_m: dist,
            mean_normal_n: normal,
            friction_work_j: 0.5,
            receded: 3,
            coverage: Some(0.25),
            mean_speed_m_s: 0.1,
            steps: 10,
            timestep_s: 0.001,
        }
    }

    /// Rows on Archard's law for the wear reading (volume proportional to load and to distance,
    /// twice the distance twice the volume), a radius sweep 60 % apart over all three radii and
    /// 20 % over the two finest (at most 0.1 mm), nothing else.
    fn rows() -> Vec<WearRow> {
        vec![
            row("load", 1.0, "wear", 1e-9, 0.1, 1.0),
            row("load", 2.0, "wear", 2e-9, 0.1, 2.0),
            row("load", 4.0, "wear", 4e-9, 0.1, 4.0),
            row("distance", 0.1, "wear", 1e-9, 0.1, 1.0),
            row("distance", 0.2, "wear", 2e-9, 0.2, 1.0),
            row("twice-distance", 0.1, "wear", 1e-9, 0.1, 1.0),
            row("twice-distance", 0.2, "wear", 2e-9, 0.2, 1.0),
            row("radius", 2e-4, "wear", 2e-9, 0.1, 1.0),
            row("radius", 1e-4, "wear", 1e-9, 0.1, 1.0),
            row("radius", 5e-5, "wear", 0.8e-9, 0.1, 1.0),
        ]
    }

    /// `[study.wear]` the verdicts of rows worked out by hand: exponents 1 with R^2 1, a ratio of
    /// 2, a spread of 60 % over all radii ((2 - 0.8) / 2) and 20 % over the two finest; a reading
    /// without rows has none of them.
    #[test]
    fn verdicts_of_rows_on_archards_law() {
        let v = verdicts(&rows());
        assert_eq!(v.iter().map(|v| v.reading.as_str()).collect::<Vec<_>>(), ["literal", "physical", "wear"]);
        assert!(v[0].load.is_none() && v[1].distance.is_none() && v[0].radius_spread.is_none() && v[1].twice_distance_ratio.is_none());
        let w = &v[2];
        for f in [w.load, w.press, w.distance] {
            let f = f.expect("a fit");
            assert!((f.exponent - 1.0).abs() < 1e-12 && (f.r2 - 1.0).abs() < 1e-12, "{f:?}");
        }
        assert_eq!((w.load.unwrap().points, w.distance.unwrap().points), (3, 2));
        assert!((w.twice_distance_ratio.unwrap() - 2.0).abs() < 1e-12);
        assert!((w.radius_spread.unwrap() - 0.6).abs() < 1e-12 && (w.radius_fine_spread.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(w.azimuth_spread, None);
        // a shorter stroke that wore nothing gives no ratio (not an infinite one)
        let mut r = rows();
        r[5].worn_volume_m3 = 0.0;
        assert_eq!(verdicts(&r)[2].twice_distance_ratio, None);
    }

    /// `[study.wear]` `wear.csv`, `wear.md` and `wear.json` of those rows: the header and a row
    /// written out by hand, the verdict line and a table row, dashes for what has no value.
    #[test]
    fn the_wear_files_of_known_rows() {
        let (rows, v) = (rows(), verdicts(&rows()));
        let csv = render_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 11);
        assert_eq!(
            lines[0],
            "sweep,value,reading,worn_volume_m3,sliding_distance_m,mean_normal_n,friction_work_j,receded,coverage,mean_speed_m_s,steps,timestep_s"
        );
        assert_eq!(lines[2], "load,2e0,wear,2e-9,1e-1,2e0,5e-1,3,0.2500,1e-1,10,1e-3");
        let mut unmeasured = row("azimuth", 0.0, "physical", 1e-9, 0.1, 1.0);
        unmeasured.coverage = None;
        assert!(render_csv(&[unmeasured.clone()]).ends_with("\nazimuth,0e0,physical,1e-9,1e-1,1e0,5e-1,3,,1e-1,10,1e-3\n"));
        assert!(
            render_md("b", &[unmeasured], &[]).ends_with("| azimuth | 0e0 | physical | 1.000e-9 | 0.1000 | 1.000 | 3 | - | 0.100 | 10 |\n")
        );
        let md = render_md("base.toml", &rows, &v);
        assert!(md.starts_with("# Wear study (") && md.contains("Base: base.toml."), "{md}");
        assert!(md.contains("\n| wear | 1.00 (R^2 1.000) | 1.00 (R^2 1.000) | 1.00 (R^2 1.000) | 2.000 | 60.0 % | 20.0 % | - |\n"), "{md}");
        assert!(md.contains("\n| literal | - | - | - | - | - | - | - |\n"), "{md}");
        assert!(md.contains("\n| radius | 5e-5 | wear | 8.000e-10 | 0.1000 | 1.000 | 3 | 0.250 | 0.100 | 10 |\n"), "{md}");
        let j = render_json("base.toml", &rows, &v);
        assert_eq!((j["scene"].as_str(), j["rows"].as_array().map(Vec::len)), (Some("base.toml"), Some(10)));
        assert_eq!(j["generator"], super::super::convergence::MARK);
        assert_eq!(j["verdicts"][2]["twice_distance_ratio"].as_f64().map(|x| (x - 2.0).abs() < 1e-12), Some(true));
    }
}
