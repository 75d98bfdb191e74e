//! `[study.convergence]` the work-precision ladders (timestep and resolution), the relative
//! errors against the finest rung and the least-squares order fit.

use serde::Serialize;

use super::metrics::Metrics;
use crate::model::MAX_PARTICLES;
use crate::model::Scene;
use crate::num::vec::{Vec3, norm};

/// A least-squares fit `log e = c + p log h` (`[study.convergence]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fit {
    /// Observed order p.
    pub order: f64,
    /// log C.
    pub intercept: f64,
    /// Root-mean-square residual of the fit in log e.
    pub residual: f64,
    /// Points used.
    pub points: usize,
}

/// Fit the observed order of convergence over the points with a positive finite error (at least
/// two distinct h); None when there are too few. Solved with faer's QR least squares.
pub fn fit_order(h: &[f64], e: &[f64]) -> Option<Fit> {
    use faer::Mat;
    use faer::linalg::solvers::SolveLstsq;
    let pts: Vec<(f64, f64)> =
        h.iter().zip(e).filter(|(h, e)| **h > 0.0 && **e > 0.0 && e.is_finite() && h.is_finite()).map(|(h, e)| (h.ln(), e.ln())).collect();
    let distinct = pts.iter().map(|p| p.0.to_bits()).collect::<std::collections::BTreeSet<_>>().len();
    if pts.len() < 2 || distinct < 2 {
        return None;
    }
    let a = Mat::<f64>::from_fn(pts.len(), 2, |i, j| if j == 0 { 1.0 } else { pts[i].0 });
    let b = Mat::<f64>::from_fn(pts.len(), 1, |i, _| pts[i].1);
    let x = a.qr().solve_lstsq(&b);
    let (c, p) = (x[(0, 0)], x[(1, 0)]);
    let ss: f64 = pts.iter().map(|(lh, le)| (le - (c + p * lh)).powi(2)).sum();
    Some(Fit { order: p, intercept: c, residual: (ss / pts.len() as f64).sqrt(), points: pts.len() })
}

/// The quantities of `[study.convergence]`, their relative errors against a reference run.
pub fn rel_errors(m: &Metrics, reference: &Metrics) -> Vec<(&'static str, Option<f64>)> {
    let rel = |a: f64, b: f64| {
        if b.abs() > 0.0 {
            Some((a - b).abs() / b.abs())
        } else if a == 0.0 {
            Some(0.0)
        } else {
            None
        }
    };
    let dc = norm(&(Vec3::from(m.final_center) - Vec3::from(reference.final_center)));
    vec![
        ("final_position", if reference.displacement_m > 0.0 { Some(dc / reference.displacement_m) } else { None }),
        ("worn_volume", rel(m.worn_volume_m3, reference.worn_volume_m3)),
        ("marked_length", rel(m.marked_length_m, reference.marked_length_m)),
        ("mark_count", rel(m.marks as f64, reference.marks as f64)),
    ]
}

/// `[study.convergence]` the timestep ladder: `dt0 / 2^k` for k = 0..rungs, duration kept.
pub fn dt_ladder(scene: &Scene, rungs: u32) -> Vec<(f64, Scene)> {
    (0..rungs)
        .map(|k| {
            let mut s = scene.clone();
            s.run.timestep_s = scene.run.timestep_s / f64::from(1u32 << k);
            (s.run.timestep_s, s)
        })
        .collect()
}

/// `[study.convergence]` the resolution ladder: tip and ring spacings and particle radius scaled
/// together by 2^-k, the ring's sides by 2^k (particle count grows about 4x a rung), and the
/// uniform field's count by 8^k. The resolution h is the tip spacing.
pub fn resolution_ladder(scene: &Scene, rungs: u32) -> Vec<(f64, Scene)> {
    (0..rungs)
        .map(|k| {
            let f = f64::from(1u32 << k);
            let mut s = scene.clone();
            let c = &mut s.chalk;
            c.tip_spacing_m /= f;
            c.ring_spacing_m /= f;
            c.particle_radius_m /= f;
            c.sides = (f64::from(c.sides) * f).round().min(100_000.0) as u32;
            c.particles = (f64::from(c.particles) * f * f * f).min(MAX_PARTICLES as f64) as u32;
            (s.chalk.tip_spacing_m, s)
        })
        .collect()
}

/// The generator name every study report carries (so a re-run recognises its own files).
pub const MARK: &str = "chalk study";

/// The quantities whose errors the convergence study reports, in report order.
pub const QUANTITIES: [&str; 4] = ["final_position", "worn_volume", "marked_length", "mark_count"];

/// Relative error below which a ladder counts as converged to rounding, so no order is read
/// from it: a thousand times binary64's epsilon times the number of steps of a typical rung
/// (2.2e-16 * 1e3 * 5e3 = 1.1e-9), the rounding noise of the summed trajectory.
pub const ROUNDING_ERROR: f64 = 1e-9;

/// Order at or below which a ladder is called not convergent.
pub const NOT_CONVERGENT_ORDER: f64 = 0.1;

/// Residual (rms of log e) above which the errors are said to scatter about the fitted line.
pub const SCATTERED_RESIDUAL: f64 = 0.5;

/// One rung of a ladder, measured (the wall time comes from the caller's clock).
#[derive(Debug, Clone, Serialize)]
pub struct Rung {
    /// `timestep` or `resolution`.
    pub ladder: &'static str,
    /// Index in the ladder, 0 the coarsest.
    pub rung: usize,
    /// The rung's h (timestep, or tip spacing), s or m.
    pub h: f64,
    /// Its timestep, s.
    pub timestep_s: f64,
    /// Its particle count.
    pub particles: usize,
    /// Its steps.
    pub steps: u64,
    /// Median wall time of its runs, s.
    pub wall_s_median: f64,
    /// What the run measured.
    pub metrics: Metrics,
    /// Relative error of each of [`QUANTITIES`] against the ladder's reference.
    pub errors: Vec<(String, Option<f64>)>,
}

/// The fitted order of one quantity on one ladder, with what can be read from it.
#[derive(Debug, Clone, Serialize)]
pub struct FitRow {
    /// The ladder.
    pub ladder: &'static str,
    /// The quantity.
    pub quantity: String,
    /// The fit, when there are enough points.
    pub fit: Option<Fit>,
    /// What the fit means.
    pub note: String,
}

fn reference_value(m: &Metrics, quantity: &str) -> f64 {
    match quantity {
        "final_position" => m.displacement_m,
        "worn_volume" => m.worn_volume_m3,
        "marked_length" => m.marked_length_m,
        _ => m.marks as f64,
    }
}

/// Whether a quantity counts whole events: the marks always; the worn volume in the paper's
/// readings (whole recessions), not in the wear reading (the work over w, `[wear.bond]`).
pub fn is_discrete(quantity: &str, reading: crate::model::Reading) -> bool {
    match quantity {
        "mark_count" | "marked_length" => true,
        "worn_volume" => reading != crate::model::Reading::Wear,
        _ => false,
    }
}

/// `[study.convergence]` what a ladder's errors of one quantity say (`discrete`: it counts whole events).
pub fn fit_note(discrete: bool, reference: f64, errors: &[f64], fit: Option<&Fit>) -> String {
    if reference == 0.0 {
        return "the reference has none of it: the relative error is 0 where the coarse run has none too and undefined otherwise"
            .to_string();
    }
    if errors.iter().all(|&x| x == 0.0) {
        return "every rung equals the reference exactly".to_string();
    }
    if errors.iter().all(|&x| x < ROUNDING_ERROR) {
        return format!(
            "converged to rounding: every error is below {ROUNDING_ERROR:e} (largest {:.1e}), so no order can be read",
            errors.iter().copied().fold(0.0, f64::max)
        );
    }
    match fit {
        None => "too few rungs with a nonzero error to fit".to_string(),
        Some(f) if discrete => format!(
            "discrete events (marks and recessions happen whole): the order {:.2} (rms log residual {:.2}) describes this ladder, not a convergence guarantee",
            f.order, f.residual
        ),
        Some(f) if f.order <= NOT_CONVERGENT_ORDER => format!("not convergent on this ladder (order {:.2})", f.order),
        Some(f) if f.residual > SCATTERED_RESIDUAL => {
            format!("order {:.2}, but the errors scatter (rms log residual {:.2})", f.order, f.residual)
        }
        Some(f) => format!("observed order {:.2}", f.order),
    }
}

/// The fits of every quantity on both ladders (the last rung of each is its reference), for a
/// scene in `reading`.
pub fn fit_rows(rungs: &[Rung], reading: crate::model::Reading) -> Vec<FitRow> {
    let mut fits = Vec::new();
    for ladder in ["timestep", "resolution"] {
        let rs: Vec<&Rung> = rungs.iter().filter(|r| r.ladder == ladder).collect();
        let Some(reference) = rs.last() else { continue };
        for (qi, q) in QUANTITIES.iter().enumerate() {
            let pts: Vec<(f64, f64)> = rs[..rs.len() - 1].iter().filter_map(|r| r.errors[qi].1.map(|e| (r.h, e))).collect();
            let (h, e): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
            let fit = fit_order(&h, &e);
            let note = fit_note(is_discrete(q, reading), reference_value(&reference.metrics, q), &e, fit.as_ref());
            fits.push(FitRow { ladder, quantity: q.to_string(), fit, note });
        }
    }
    fits
}

/// `convergence.csv` (after its comment line).
pub fn render_csv(rungs: &[Rung]) -> String {
    let mut csv = String::from("ladder,rung,h,timestep_s,particles,steps,wall_s_median,is_reference");
    for q in QUANTITIES {
        csv += &format!(",{q}_rel_error");
    }
    csv += ",final_x_m,final_y_m,final_z_m,worn_volume_m3,marked_length_m,marks,receded\n";
    for r in rungs {
        let last = rungs.iter().filter(|x| x.ladder == r.ladder).count() - 1 == r.rung;
        csv += &format!("{},{},{:e},{:e},{},{},{:.6},{}", r.ladder, r.rung, r.h, r.timestep_s, r.particles, r.steps, r.wall_s_median, last);
        for (_, e) in &r.errors {
            csv += &e.map_or(",".to_string(), |x| format!(",{x:e}"));
        }
        let m = &r.metrics;
        csv += &format!(
            ",{:?},{:?},{:?},{:e},{:e},{},{}\n",
            m.final_center[0], m.final_center[1], m.final_center[2], m.worn_volume_m3, m.marked_length_m, m.marks, m.receded
        );
    }
    csv
}

/// What the convergence reports say about the scene they ran.
#[derive(Debug, Clone)]
pub struct ReportHeader<'a> {
    /// How the scene is named (its file, or the built-in scene).
    pub scene_name: &'a str,
    /// The scene.
    pub scene: &'a crate::model::ValidScene,
    /// Runs per rung.
    pub repeats: u32,
}

/// `convergence.md`.
pub fn render_md(h: &ReportHeader<'_>, rungs: &[Rung], fits: &[FitRow]) -> String {
    let mut md = format!(
        "# Convergence study ({MARK})\n\nScene: {} ({} reading), scene hash `{}`. Each rung run {} times; wall time is the median.\nThe finest rung of each ladder is its reference; errors are relative to it ([study.convergence]).\n\n",
        h.scene_name,
        h.scene.run.reading.as_str(),
        h.scene.hash(),
        h.repeats
    );
    for ladder in ["timestep", "resolution"] {
        md += &format!("## {ladder} ladder\n\n| rung | h | dt (s) | particles | steps | wall (s) |");
        for q in QUANTITIES {
            md += &format!(" {q} |");
        }
        md += "\n|---|---|---|---|---|---|---|---|---|---|\n";
        for r in rungs.iter().filter(|r| r.ladder == ladder) {
            md += &format!("| {} | {:.3e} | {:.3e} | {} | {} | {:.4} |", r.rung, r.h, r.timestep_s, r.particles, r.steps, r.wall_s_median);
            for (_, e) in &r.errors {
                md += &e.map_or(" undefined |".to_string(), |x| format!(" {x:.3e} |"));
            }
            md += "\n";
        }
        md += "\n| quantity | order | rms log residual | points | note |\n|---|---|---|---|---|\n";
        for f in fits.iter().filter(|f| f.ladder == ladder) {
            let (o, r, p) = f.fit.map_or(("-".into(), "-".into(), "0".into()), |x| {
                (format!("{:.2}", x.order), format!("{:.2}", x.residual), x.points.to_string())
            });
            md += &format!("| {} | {o} | {r} | {p} | {} |\n", f.quantity, f.note);
        }
        md += "\n";
    }
    md
}

/// `convergence.json`.
pub fn render_json(h: &ReportHeader<'_>, rungs: &[Rung], fits: &[FitRow]) -> serde_json::Value {
    serde_json::json!({
        "generator": MARK,
        "scene": h.scene_name,
        "scene_hash": h.scene.hash(),
        "reading": h.scene.run.reading.as_str(),
        "repeats": h.repeats,
        "reference": "the finest rung of each ladder is its reference; its own errors are 0 by definition",
        "rungs": rungs,
        "fits": fits,
    })
}

#[cfg(test)]
mod note_tests {
    use super::*;

    fn metrics(worn: f64, marks: u64, center: [f64; 3], displacement: f64) -> crate::study::Metrics {
        crate::study::Metrics {
            steps: 10,
            steps_taken: 10,
            finite: true,
            left_reach_m: None,
            max_corrections: 0,
            bound_hits: 0,
            crossing_mean: 0.0,
            crossing_max: 0,
            ke_growth: 0.0,
            marks,
            receded: 0,
            worn_volume_m3: worn,
            marked_length_m: 0.0,
            final_center: center,
            displacement_m: displacement,
            final_height_m: 0.0,
            particles: 100,
        }
    }

    /// `[study.convergence]` the relative errors: |a - b| / |b|; against a reference of 0, 0 where
    /// the run has none either and undefined otherwise; the final position over the reference's
    /// displacement (undefined when it did not move).
    #[test]
    fn relative_errors_against_a_reference() {
        let reference = metrics(2.0, 4, [1.0, 0.0, 0.0], 0.5);
        let e = rel_errors(&metrics(2.5, 3, [1.0, 0.1, 0.0], 0.4), &reference);
        let get = |k: &str| e.iter().find(|(q, _)| *q == k).unwrap().1;
        assert_eq!(e.iter().map(|x| x.0).collect::<Vec<_>>(), ["final_position", "worn_volume", "marked_length", "mark_count"]);
        assert!((get("final_position").unwrap() - 0.2).abs() < 1e-12);
        assert_eq!((get("worn_volume"), get("mark_count"), get("marked_length")), (Some(0.25), Some(0.25), Some(0.0)));
        let still = metrics(0.0, 0, [1.0, 0.0, 0.0], 0.0);
        let e = rel_errors(&metrics(1e-9, 0, [1.0, 0.0, 0.0], 0.0), &still);
        let get = |k: &str| e.iter().find(|(q, _)| *q == k).unwrap().1;
        assert_eq!((get("final_position"), get("worn_volume"), get("mark_count")), (None, None, Some(0.0)));
    }

    /// `[study.convergence]` which quantities count whole events: marks always, the worn volume
    /// in the paper's readings (whole recessions) but not in the wear reading (work over w),
    /// the final position never.
    #[test]
    fn discrete_quantities_by_reading() {
        use crate::model::Reading;
        for r in [Reading::Literal, Reading::Physical, Reading::Wear] {
            assert!(is_discrete("mark_count", r) && is_discrete("marked_length", r));
            assert!(!is_discrete("final_position", r));
            assert_eq!(is_discrete("worn_volume", r), r != Reading::Wear, "{r:?}");
        }
    }

    /// `[study.convergence]` `convergence.csv`: the header, then one row per rung with as many
    /// fields; the last rung of each ladder is its reference; an undefined error is an empty
    /// field.
    #[test]
    fn the_csv_has_a_row_per_rung_with_the_headers_fields() {
        let errs = |e: [Option<f64>; 4]| QUANTITIES.iter().zip(e).map(|(q, e)| (q.to_string(), e)).collect::<Vec<_>>();
        let rungs = [
            rung("timestep", 0, 1e-4, errs([Some(0.5), None, Some(0.0), Some(0.25)])),
            rung("timestep", 1, 5e-5, errs([Some(0.0); 4])),
            rung("resolution", 0, 2e-3, errs([Some(0.0); 4])),
        ];
        let csv = render_csv(&rungs);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4, "{csv}");
        assert_eq!(
            lines[0],
            "ladder,rung,h,timestep_s,particles,steps,wall_s_median,is_reference,final_position_rel_error,worn_volume_rel_error,marked_length_rel_error,mark_count_rel_error,final_x_m,final_y_m,final_z_m,worn_volume_m3,marked_length_m,marks,receded"
        );
        assert_eq!(lines[1], "timestep,0,1e-4,1e-5,100,10,0.250000,false,5e-1,,0e0,2.5e-1,1.0,0.5,0.25,2e0,0e0,4,0");
        assert!(lines[2].starts_with("timestep,1,5e-5,1e-5,100,10,0.250000,true,"), "{}", lines[2]);
        assert!(lines[3].starts_with("resolution,0,2e-3,1e-5,100,10,0.250000,true,"), "{}", lines[3]);
        assert!(lines.iter().all(|l| l.split(',').count() == 19));
        assert!(csv.ends_with('\n'));
    }

    /// A measured rung (the other fields fixed: 100 particles, 10 steps of 1e-5 s, 0.25 s).
    fn rung(ladder: &'static str, rung: usize, h: f64, errors: Vec<(String, Option<f64>)>) -> Rung {
        Rung {
            ladder,
            rung,
            h,
            timestep_s: 1e-5,
            particles: 100,
            steps: 10,
            wall_s_median: 0.25,
            metrics: metrics(2.0, 4, [1.0, 0.5, 0.25], 0.5),
            errors,
        }
    }

    /// The same relative error `e` for every quantity.
    fn all_errors(e: f64) -> Vec<(String, Option<f64>)> {
        QUANTITIES.iter().map(|q| (q.to_string(), Some(e))).collect()
    }

    /// `[study.convergence]` each ladder is fitted from its own rungs, its last the reference:
    /// errors `h` on the timestep ladder are order 1, `h^2` on the resolution ladder order 2,
    /// for every quantity. The reference is left out whatever its row says (here an error of 1,
    /// off both lines; a real reference's error against itself is 0).
    #[test]
    fn each_ladder_is_fitted_from_its_own_rungs() {
        let mut rungs = Vec::new();
        for (ladder, p) in [("timestep", 1), ("resolution", 2)] {
            for (i, h) in [0.4f64, 0.2, 0.1, 0.05].into_iter().enumerate() {
                rungs.push(rung(ladder, i, h, all_errors(if i == 3 { 1.0 } else { h.powi(p) })));
            }
        }
        let fits = fit_rows(&rungs, crate::model::Reading::Physical);
        assert_eq!(fits.len(), 2 * QUANTITIES.len());
        for (ladder, p) in [("timestep", 1.0), ("resolution", 2.0)] {
            let rows: Vec<&FitRow> = fits.iter().filter(|f| f.ladder == ladder).collect();
            assert_eq!(rows.iter().map(|f| f.quantity.as_str()).collect::<Vec<_>>(), QUANTITIES);
            for f in rows {
                let fit = f.fit.as_ref().expect("three errors to fit");
                assert_eq!(fit.points, 3, "{ladder} {}: the reference is not fitted", f.quantity);
                approx::assert_relative_eq!(fit.order, p, max_relative = 1e-9);
                // the note reads the reference's value: these rungs marked no length
                let none = f.note.starts_with("the reference has none of it");
                assert_eq!(none, f.quantity == "marked_length", "{ladder} {}: {}", f.quantity, f.note);
            }
        }
    }

    /// `[study.convergence]` the reference's value of each quantity (what "the reference has none
    /// of it" reads): its displacement, worn volume, marked length and mark count.
    #[test]
    fn the_reference_value_of_each_quantity() {
        let mut m = metrics(2.0, 4, [1.0, 0.5, 0.25], 0.5);
        m.marked_length_m = 0.75;
        assert_eq!(QUANTITIES.map(|q| reference_value(&m, q)), [0.5, 2.0, 0.75, 4.0]);
    }

    fn fit(order: f64, residual: f64) -> Fit {
        Fit { order, intercept: 0.0, residual, points: 3 }
    }

    /// `[study.convergence]` `convergence.md`: each ladder's section lists its own rungs and its
    /// own fits, not the other ladder's.
    #[test]
    fn each_ladders_section_has_its_own_rungs_and_fits() {
        let scene = crate::model::Scene::from_toml_str("[run]\nduration_s = 0.01\n").unwrap();
        let h = ReportHeader { scene_name: "s.toml", scene: &scene, repeats: 1 };
        let row = |ladder: &'static str, order: f64| FitRow {
            ladder,
            quantity: "final_position".into(),
            fit: Some(fit(order, 0.1)),
            note: format!("{ladder} note"),
        };
        let rungs = [rung("timestep", 0, 1.5e-4, all_errors(0.0)), rung("resolution", 0, 2.5e-3, all_errors(0.0))];
        let md = render_md(&h, &rungs, &[row("timestep", 1.0), row("resolution", 2.0)]);
        let (timestep, resolution) = md.split_once("## resolution ladder").expect("two sections");
        let timestep = timestep.split_once("## timestep ladder").expect("the timestep section").1;
        assert!(timestep.contains("| 0 | 1.500e-4 |") && !timestep.contains("2.500e-3"), "{timestep}");
        assert!(resolution.contains("| 0 | 2.500e-3 |") && !resolution.contains("1.500e-4"), "{resolution}");
        assert!(timestep.contains("| final_position | 1.00 | 0.10 | 3 | timestep note |") && !timestep.contains("resolution note"));
        assert!(resolution.contains("| final_position | 2.00 | 0.10 | 3 | resolution note |") && !resolution.contains("timestep note"));
    }

    /// `[study.convergence]` each verdict of a ladder's errors, at its boundaries: a reference with
    /// none of the quantity; every rung exact; every error below the rounding level (not at it);
    /// too few errors to fit; discrete events; an order at or below the non-convergent order
    /// (not above it); a residual above the scatter level (not at it); an observed order.
    #[test]
    fn fit_notes_at_their_boundaries() {
        let (e, f1) = ([0.1, 0.05], fit(1.0, 0.1));
        assert!(fit_note(false, 0.0, &e, Some(&f1)).starts_with("the reference has none of it"));
        assert_eq!(fit_note(false, 1.0, &[0.0, 0.0], Some(&f1)), "every rung equals the reference exactly");
        let n = fit_note(false, 1.0, &[0.0, 0.5e-9, 0.9e-9], None);
        assert!(n.starts_with("converged to rounding: every error is below 1e-9 (largest 9.0e-10)"), "{n}");
        assert_eq!(fit_note(false, 1.0, &[ROUNDING_ERROR, 0.0], None), "too few rungs with a nonzero error to fit");
        assert!(
            fit_note(true, 1.0, &e, Some(&fit(1.234, 0.25)))
                .starts_with("discrete events (marks and recessions happen whole): the order 1.23 (rms log residual 0.25)")
        );
        assert_eq!(fit_note(false, 1.0, &e, Some(&fit(NOT_CONVERGENT_ORDER, 0.1))), "not convergent on this ladder (order 0.10)");
        assert_eq!(fit_note(false, 1.0, &e, Some(&fit(0.11, 0.1))), "observed order 0.11");
        assert_eq!(fit_note(false, 1.0, &e, Some(&fit(2.0, 0.51))), "order 2.00, but the errors scatter (rms log residual 0.51)");
        assert_eq!(fit_note(false, 1.0, &e, Some(&fit(2.0, SCATTERED_RESIDUAL))), "observed order 2.00");
    }
}
