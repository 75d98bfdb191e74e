//! `chalk study`: `[study.convergence]` `[study.stability]` `[num.stability]`.

use std::process::Command;

use chalk::Scene;
use chalk::study::{self, Class, Metrics};

fn scene(toml: &str) -> chalk::model::ValidScene {
    Scene::from_toml_str(toml).unwrap()
}

/// `[study.convergence]` the fit recovers an order built into the data, exactly, from two
/// usable points up, and says nothing with fewer.
#[test]
fn order_fit_recovers_a_known_order() {
    let h = [0.1, 0.05, 0.025, 0.0125];
    let e: Vec<f64> = h.iter().map(|h: &f64| 3.0 * h.powf(1.5)).collect();
    let f = study::fit_order(&h, &e).unwrap();
    assert!((f.order - 1.5).abs() < 1e-12, "{f:?}");
    assert!((f.intercept - 3f64.ln()).abs() < 1e-12);
    assert!(f.residual < 1e-12);
    // one outlier: the order moves, and the residual says so
    let mut e2 = e.clone();
    e2[1] *= 10.0;
    let g = study::fit_order(&h, &e2).unwrap();
    assert!(g.residual > 0.5, "{g:?}");
    // zero and non-finite errors are left out
    assert!(study::fit_order(&h, &[0.0, 0.0, 0.0, 1.0]).is_none());
    assert!(study::fit_order(&[0.1, 0.1], &[1.0, 2.0]).is_none());
    // two distinct h are enough: the line through them, error 4 times at twice the h is order 2
    let two = study::fit_order(&[0.1, 0.2], &[1.0, 4.0]).unwrap();
    assert_eq!(two.points, 2);
    assert!((two.order - 2.0).abs() < 1e-12 && two.residual < 1e-12, "{two:?}");
    assert_eq!(study::fit_order(&h, &[f64::NAN, e[1], e[2], e[3]]).unwrap().points, 3);
    // so are a zero h (log 0 is not a point) and an infinite one; the rest still gives 1.5
    let z = study::fit_order(&[0.0, h[1], h[2], h[3], f64::INFINITY], &[1.0, e[1], e[2], e[3], 1.0]).unwrap();
    assert_eq!(z.points, 3);
    assert!((z.order - 1.5).abs() < 1e-12, "{z:?}");
}

/// `[study.convergence]` the ladders halve what they refine at each rung and keep the rest: the
/// timestep (the duration kept), or the tip and ring spacings and the particle radius together
/// with the ring's sides doubled and the uniform count times 8; h is the timestep or the tip
/// spacing (halving is exact in floats, so the rungs are compared exactly).
#[test]
fn the_ladders_halve_their_step_at_each_rung() {
    let base = Scene::paper().to_scene();
    let c0 = &base.chalk;
    let dt = study::dt_ladder(&base, 3);
    let res = study::resolution_ladder(&base, 3);
    assert_eq!((dt.len(), res.len()), (3, 3));
    for k in 0..3 {
        let half = 0.5f64.powi(k as i32);
        let (h, s) = &dt[k];
        assert_eq!((*h, s.run.timestep_s, s.run.duration_s), (base.run.timestep_s * half, base.run.timestep_s * half, base.run.duration_s));
        assert_eq!(s.chalk, base.chalk, "rung {k}: the timestep ladder keeps the stick");
        let (h, s) = &res[k];
        let c = &s.chalk;
        assert_eq!(*h, c0.tip_spacing_m * half, "rung {k}");
        assert_eq!(
            (c.tip_spacing_m, c.ring_spacing_m, c.particle_radius_m),
            (c0.tip_spacing_m * half, c0.ring_spacing_m * half, c0.particle_radius_m * half)
        );
        assert_eq!((c.sides, c.particles), (c0.sides << k, c0.particles << (3 * k)), "rung {k}");
        assert_eq!(s.run, base.run, "rung {k}: the resolution ladder keeps the run");
    }
}

fn metrics() -> Metrics {
    study::run_metrics(&scene("[chalk]\nradius_m = 0.005\nlength_m = 0.04\nparticle_radius_m = 0.0005\nsides = 12\ntip_spacing_m = 0.002\nring_spacing_m = 0.005\ncenter_m = [0.0, 0.0, 0.0205]\n[run]\nreading = \"physical\"\nduration_s = 0.2\n")).unwrap()
}

/// `[study.stability]` the classes follow their stated criteria, in order.
#[test]
fn classification_follows_the_stated_criteria() {
    let base = Metrics { finite: true, ke_growth: 0.5, final_height_m: 0.01, bound_hits: 0, ..metrics() };
    assert_eq!(study::classify(&base, 0.04).0, Class::Stable);
    let c = |f: &dyn Fn(&mut Metrics)| {
        let mut m = base.clone();
        f(&mut m);
        study::classify(&m, 0.04).0
    };
    assert_eq!(c(&|m| m.finite = false), Class::Unstable);
    // [run.finite] a held stick past its reach is a runaway, named so
    let mut ran_off = base.clone();
    (ran_off.finite, ran_off.left_reach_m) = (false, Some(450.0));
    let (class, why) = study::classify(&ran_off, 0.04);
    assert!(class == Class::Unstable && why.starts_with("runaway: 4.500e2 m from its start"), "{why}");
    assert_eq!(c(&|m| m.ke_growth = 10.5), Class::Unstable);
    assert_eq!(c(&|m| m.ke_growth = f64::NAN), Class::Unstable);
    assert_eq!(c(&|m| m.ke_growth = 1.5), Class::BoundedButWrong);
    assert_eq!(c(&|m| m.ke_growth = 1.005), Class::Stable);
    assert_eq!(c(&|m| m.final_height_m = -0.05), Class::BoundedButWrong);
    assert_eq!(c(&|m| m.final_height_m = -0.03), Class::Stable);
    assert_eq!(c(&|m| m.bound_hits = 1), Class::BoundedButWrong);
    // each bound belongs to the milder class: a growth of exactly KE_RUNAWAY is wrong but
    // bounded, one of exactly KE_SLACK is stable, ending exactly a stick's length behind the
    // board is not past it
    assert_eq!(c(&|m| m.ke_growth = study::stability::KE_RUNAWAY), Class::BoundedButWrong);
    assert_eq!(c(&|m| m.ke_growth = study::stability::KE_RUNAWAY.next_up()), Class::Unstable);
    assert_eq!(c(&|m| m.ke_growth = study::stability::KE_SLACK), Class::Stable);
    assert_eq!(c(&|m| m.ke_growth = study::stability::KE_SLACK.next_up()), Class::BoundedButWrong);
    assert_eq!(c(&|m| m.final_height_m = -0.04), Class::Stable);
    assert_eq!(c(&|m| m.final_height_m = (-0.04f64).next_down()), Class::BoundedButWrong);
}

/// `[study.stability]` the matrix: at least 200 named cases, unique names, every reading, every
/// one a valid scene.
#[test]
fn the_matrix_has_its_cases() {
    let cases = study::stability_cases();
    assert!(cases.len() >= 200, "{}", cases.len());
    let mut names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    for c in &cases {
        c.scene.clone().validate().unwrap_or_else(|e| panic!("{}: {e}", c.name));
    }
    let literal = cases.iter().filter(|c| c.scene.run.reading == chalk::model::Reading::Literal).count();
    assert_eq!(literal * 3, cases.len());
    // the spec's count, and each grid it names is there
    assert_eq!(cases.len(), 336);
    for grid in [
        "bond-x-timestep",
        "friction-x-orientation",
        "force-x-density",
        "radius-x-start-depth",
        "velocity-x-friction",
        "uniform",
        "misc",
        "grip-x-timestep",
    ] {
        assert!(cases.iter().any(|c| c.grid == grid), "no {grid} cases");
    }
    // radius-x-start-depth: particle radius 1e-6 m to just under the stick's radius, starts up to
    // 5 cm inside the board
    let rd: Vec<_> = cases.iter().filter(|c| c.grid == "radius-x-start-depth").collect();
    let radii: Vec<f64> = rd.iter().map(|c| c.scene.chalk.particle_radius_m).collect();
    assert_eq!(radii.iter().copied().fold(f64::INFINITY, f64::min), 1e-6);
    assert!(rd.iter().all(|c| c.scene.chalk.particle_radius_m < c.scene.chalk.radius_m));
    let z: Vec<f64> = rd.iter().map(|c| c.scene.chalk.center_m[2]).collect();
    let (hi, lo) = (z.iter().copied().fold(f64::MIN, f64::max), z.iter().copied().fold(f64::MAX, f64::min));
    approx::assert_relative_eq!(hi - lo, 0.05, max_relative = 1e-9);
    // bond-x-timestep: 0.2 s, or 2,000 steps where that is shorter
    let grid: Vec<_> = cases.iter().filter(|c| c.grid == "bond-x-timestep").collect();
    assert_eq!(grid.len(), 36 * 3);
    for c in grid {
        let steps = (c.scene.run.duration_s / c.scene.run.timestep_s).round();
        assert_eq!(steps, (0.2 / c.scene.run.timestep_s).round().min(2000.0), "{}", c.name);
    }
}

/// `[study.convergence]` the measured quantities: the marked length is the polyline through each
/// step's mark centroid, recomputed here from the trace; errors are 0 against oneself.
#[test]
fn metrics_match_the_trace() {
    let case = chalk::verify::conformance::cases().unwrap().into_iter().find(|c| c.name == "bonds-breaking").unwrap();
    let s = chalk::verify::conformance::scene_for(&case, chalk::model::Reading::Physical).unwrap();
    let m = study::run_metrics(&s).unwrap();
    let mut sim = chalk::Simulation::new(&s).unwrap();
    let (mut len, mut last, mut marks, mut receded) = (0.0, None::<[f64; 3]>, 0, 0);
    while let Some(r) = sim.step() {
        receded += r.receded.len();
        if r.marks.is_empty() {
            continue;
        }
        marks += r.marks.len();
        let n = r.marks.len() as f64;
        let c = [0, 1, 2].map(|k| r.marks.iter().map(|p| p[k]).sum::<f64>() / n);
        if let Some(p) = last {
            len += ((c[0] - p[0]).powi(2) + (c[1] - p[1]).powi(2) + (c[2] - p[2]).powi(2)).sqrt();
        }
        last = Some(c);
    }
    assert!(marks > 5 && m.marks as usize == marks && m.receded as usize == receded);
    approx::assert_relative_eq!(m.marked_length_m, len, max_relative = 1e-12);
    assert!(study::rel_errors(&m, &m).iter().all(|(_, e)| *e == Some(0.0)));
}

/// `[study.stability]` the kinetic-energy ratio is `(|v| / v_bound)^2` with
/// `v_bound = |v0| + (F / m + |g|) t`: in free flight far from the board it is 1, coasting at
/// the start speed without forces, falling from rest under gravity and pushed from rest by a
/// constant force without gravity alike.
#[test]
fn free_flight_meets_the_speed_bound() {
    let coast = "[chalk]\ncenter_m = [0.0, 0.0, 10.0]\nvelocity_m_s = [0.3, 0.0, 0.4]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\nduration_s = 0.1\n";
    let fall = "[chalk]\ncenter_m = [0.0, 0.0, 10.0]\n[motion]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\nduration_s = 0.1\n";
    let push = "[chalk]\ncenter_m = [0.0, 0.0, 10.0]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.05, 0.0, 0.0]]\n[run]\nduration_s = 0.1\n";
    for toml in [coast, fall, push] {
        let m = study::run_metrics(&scene(toml)).unwrap();
        approx::assert_relative_eq!(m.ke_growth, 1.0, max_relative = 1e-9);
    }
    // at rest with no force at all the bound is 0 and so is the speed: no growth (0, not 0/0)
    let rest = "[chalk]\ncenter_m = [0.0, 0.0, 10.0]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\nduration_s = 0.1\n";
    let m = study::run_metrics(&scene(rest)).unwrap();
    assert_eq!(m.ke_growth, 0.0);
    assert_eq!(study::classify(&m, 0.08).0, Class::Stable);
}

/// `[study.stability]` the stick's final height is measured from the board's plane, not from the
/// origin: moving the board 3 m along its normal lowers the height by 3 m, moving it within its
/// plane changes nothing (the stick coasts far from either board, so the runs are the same).
#[test]
fn the_final_height_is_measured_from_the_board() {
    let coast = |point: &str| {
        let toml = format!(
            "[board]\npoint_m = {point}\n[chalk]\ncenter_m = [0.0, 0.0, 10.0]\nvelocity_m_s = [0.3, 0.0, 0.4]\n[motion]\ngravity_m_s2 = [0.0, 0.0, 0.0]\napplied_force = [[0.0, 0.0, 0.0, 0.0]]\n[run]\nduration_s = 0.1\n"
        );
        study::run_metrics(&scene(&toml)).unwrap()
    };
    let (origin, up, aside) = (coast("[0.0, 0.0, 0.0]"), coast("[0.0, 0.0, 3.0]"), coast("[2.0, -1.0, 0.0]"));
    approx::assert_relative_eq!(origin.final_height_m, origin.final_center[2], max_relative = 1e-15);
    approx::assert_relative_eq!(origin.final_height_m - up.final_height_m, 3.0, max_relative = 1e-12);
    assert_eq!(aside.final_height_m, origin.final_height_m);
}

/// `[num.stability]` regression from the stability study: a mass so small that the trajectory
/// overflows is refused with an error naming the key, not run into NaN.
#[test]
fn an_impossibly_light_stick_is_refused() {
    let s = scene("[chalk]\ndensity_kg_m3 = 1e-300\n[motion]\napplied_force = [[0.0, 1e9, 0.0, -1e9]]\n");
    let e = chalk::Simulation::new(&s).expect_err("refused").to_string();
    assert!(e.starts_with("chalk.density_kg_m3:") && e.contains("1e150"), "{e}");
    let dir = std::env::temp_dir().join(format!("chalk-study-light-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("light.toml"), "[chalk]\ndensity_kg_m3 = 1e-300\n[motion]\napplied_force = [[0.0, 1e9, 0.0, -1e9]]\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_chalk")).args(["run", "light.toml", "--out", "o"]).current_dir(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("chalk.density_kg_m3"));
    assert!(!dir.join("o").exists(), "nothing written for a refused scene");
    // a light but possible stick runs and stays finite
    let light = scene("[chalk]\ndensity_kg_m3 = 1e-6\n[run]\nduration_s = 0.2\n");
    let m = study::run_metrics(&light).unwrap();
    assert!(m.finite);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[study.stability]` `[study.convergence]` the commands write their reports.
#[test]
fn study_commands_write_reports() {
    let dir = std::env::temp_dir().join(format!("chalk-study-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let chalk = || Command::new(env!("CARGO_BIN_EXE_chalk"));
    let o = chalk().args(["study", "stability", "--grid", "misc", "--grid", "uniform", "--out"]).arg(dir.join("s")).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.lines().last().unwrap().starts_with("33 cases: ") && out.contains(" 3 rejected"), "{out}");
    let csv = std::fs::read_to_string(dir.join("s/stability.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| !l.starts_with('#')).count(), 34);
    assert!(csv.lines().any(|l| l.contains("impossibly light") && l.contains(",rejected,") && l.contains("chalk.density_kg_m3")));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("s/stability.json")).unwrap()).unwrap();
    assert_eq!(j["cases"].as_array().unwrap().len(), 33);
    // stability.md: per grid, its cases by class, and a row per case with its class, as the
    // JSON gives them (classes kebab-case there; a refused scene's is null, "rejected" here)
    let md = std::fs::read_to_string(dir.join("s/stability.md")).unwrap();
    assert!(md.starts_with("# Stability study ("), "{md}");
    let cases = j["cases"].as_array().unwrap();
    let class = |c: &serde_json::Value| c["class"].as_str().unwrap_or("rejected").to_string();
    for grid in ["misc", "uniform"] {
        let of = |k: &str| cases.iter().filter(|c| c["grid"] == grid && class(c) == k).count();
        let n = cases.iter().filter(|c| c["grid"] == grid).count();
        let row = format!("| {grid} | {n} | {} | {} | {} | {} |\n", of("stable"), of("bounded-but-wrong"), of("unstable"), of("rejected"));
        assert!(n > 0 && md.contains(&row), "{row}{md}");
    }
    for c in cases {
        assert!(md.contains(&format!("\n| {} | {} | ", c["case"].as_str().unwrap(), class(c))), "{c}");
        // stability.csv's row of the same case, its fields in the header's order
        let f = |k: &str| c[k].to_string();
        let row = format!(
            "{},{},{},{},{},{},{},{},",
            c["grid"].as_str().unwrap(),
            f("case"),
            c["reading"].as_str().unwrap(),
            class(c),
            f("finished"),
            f("finite"),
            f("max_corrections"),
            f("bound_hit_steps")
        );
        assert!(csv.lines().any(|l| l.starts_with(&row)), "{row}\n{csv}");
        // a measured case's run is finished exactly when it stayed finite (a non-finite value
        // stops it), and a refused one has no steps
        if c["class"].is_null() {
            assert_eq!((c["finished"].as_bool(), c["steps"].as_u64()), (Some(false), Some(0)), "{c}");
        } else {
            assert_eq!(c["finished"], c["finite"], "{c}");
            assert!(c["steps"].as_u64().unwrap() > 0, "{c}");
        }
    }
    // the summary line's counts are the cases' (a run stays finite unless the row says not)
    let count = |k: &str| cases.iter().filter(|c| class(c) == k).count();
    let nonfinite = cases.iter().filter(|c| c["finite"] == false).count();
    let line = format!(
        "33 cases: {} stable, {} bounded-but-wrong, {} unstable, {nonfinite} non-finite, 0 hangs, {} rejected (slowest case ",
        count("stable"),
        count("bounded-but-wrong"),
        count("unstable"),
        count("rejected")
    );
    assert!(out.lines().last().unwrap().starts_with(&line), "{line}\n{out}");
    let slowest = cases.iter().map(|c| c["wall_s"].as_f64().unwrap()).fold(0.0, f64::max);
    assert!(out.trim_end().ends_with(&format!("(slowest case {slowest:.2} s)")), "{out}");
    let o = chalk().args(["study", "stability", "--grid", "nope", "--out"]).arg(dir.join("s")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));

    std::fs::write(
        dir.join("small.toml"),
        "[chalk]\nradius_m = 0.005\nlength_m = 0.04\nparticle_radius_m = 0.0005\nsides = 12\ntip_spacing_m = 0.002\nring_spacing_m = 0.005\ncenter_m = [0.0, 0.0, 0.0179]\naxis = [0.5, 0.0, -0.8660254037844386]\nbond_force_n = 0.08\n[run]\nreading = \"physical\"\nduration_s = 0.2\n",
    )
    .unwrap();
    let convergence = |dt: &str, resolution: &str, repeats: &str, out: &str| {
        chalk()
            .args([
                "study",
                "convergence",
                "small.toml",
                "--dt-rungs",
                dt,
                "--resolution-rungs",
                resolution,
                "--repeats",
                repeats,
                "--out",
                out,
            ])
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let o = convergence("4", "3", "1", "c");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("c/convergence.json")).unwrap()).unwrap();
    assert_eq!(j["rungs"].as_array().unwrap().len(), 7);
    assert_eq!(j["fits"].as_array().unwrap().len(), 8);
    let svg = std::fs::read_to_string(dir.join("c/convergence.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("relative error"));
    // every quantity with a positive error on a ladder has its line, labelled, and each quantity
    // its own colour (the strokes other than the axes' and text's black, and "none")
    let mut plotted = std::collections::BTreeSet::new();
    for r in j["rungs"].as_array().unwrap() {
        for e in r["errors"].as_array().unwrap() {
            if e[1].as_f64().is_some_and(|x| x > 0.0) {
                let (q, ladder) = (e[0].as_str().unwrap(), r["ladder"].as_str().unwrap());
                assert!(svg.contains(&format!("\n{q} ({ladder})\n</text>")), "{q} ({ladder})");
                plotted.insert(q.to_string());
            }
        }
    }
    let colours: std::collections::BTreeSet<&str> =
        svg.split("stroke=\"").skip(1).filter_map(|x| x.split('"').next()).filter(|c| *c != "#000000" && *c != "none").collect();
    assert_eq!((plotted.len(), colours.len()), (4, 4), "{colours:?}");
    assert!(std::fs::read_to_string(dir.join("c/convergence.md")).unwrap().contains("finest rung of each ladder is its reference"));
    // the user's own file named like a report is not overwritten
    std::fs::write(dir.join("c/convergence.md"), "mine\n").unwrap();
    let o = convergence("2", "2", "1", "c");
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(dir.join("c/convergence.md")).unwrap(), "mine\n");
    // two repeats: every rung runs twice (the progress bar counts both: debug builds check that
    // it ends full), and the report says how many
    let o = convergence("2", "2", "2", "c2");
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("c2/convergence.json")).unwrap()).unwrap();
    assert_eq!(j["repeats"], 2);
    assert_eq!(j["rungs"].as_array().unwrap().len(), 4);
    // each count just outside its range is refused by name, nothing written (the accepted ends
    // 2 and 2 are run above)
    for (dt, res, rep, says) in [
        ("1", "2", "1", "--dt-rungs must be in [2, 10] and --resolution-rungs in [2, 6]; got 1 and 2"),
        ("11", "2", "1", "got 11 and 2"),
        ("2", "1", "1", "got 2 and 1"),
        ("2", "7", "1", "got 2 and 7"),
        ("2", "2", "0", "--repeats must be in [1, 50]; got 0"),
        ("2", "2", "51", "--repeats must be in [1, 50]; got 51"),
    ] {
        let o = convergence(dt, res, rep, "refused");
        assert_eq!(o.status.code(), Some(2), "{dt} {res} {rep}");
        assert!(String::from_utf8_lossy(&o.stderr).contains(says), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(!dir.join("refused").exists());
    }
    // the upper ends are accepted: the counts pass, and the command goes on to read the scene
    let o = chalk()
        .args(["study", "convergence", "missing.toml", "--dt-rungs", "10", "--resolution-rungs", "6", "--repeats", "50", "--out", "m"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("missing.toml") && !err.contains("must be in"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[study.wear]` the fit: a power law is recovered exactly (exponent and R^2 = 1), also far from
/// 1 on both axes; noise lowers R^2; fewer than two distinct x (or an infinite one) give none.
#[test]
fn wear_power_fit() {
    let x = [0.25, 0.5, 1.0, 2.0, 4.0];
    let y: Vec<f64> = x.iter().map(|v: &f64| 3.0e-10 * v.powf(1.5)).collect();
    let f = chalk::study::wear::power_fit(&x, &y).unwrap();
    approx::assert_relative_eq!(f.exponent, 1.5, max_relative = 1e-12);
    approx::assert_relative_eq!(f.r2, 1.0, max_relative = 1e-12);
    assert_eq!(f.points, 5);
    // x whose logs do not centre on 0 (the mean is subtracted), and a point left out (y = 0)
    let x = [1.0, 2.0, 4.0, 8.0, 16.0, 3.0];
    let y: Vec<f64> = x.iter().map(|v: &f64| if *v == 3.0 { 0.0 } else { 2.0 * v.powf(-0.75) }).collect();
    let g = chalk::study::wear::power_fit(&x, &y).unwrap();
    approx::assert_relative_eq!(g.exponent, -0.75, max_relative = 1e-12);
    approx::assert_relative_eq!(g.r2, 1.0, max_relative = 1e-12);
    assert_eq!(g.points, 5);
    let noisy: Vec<f64> = y.iter().enumerate().map(|(i, v)| v * if i % 2 == 0 { 1.3 } else { 0.8 }).collect();
    assert!(chalk::study::wear::power_fit(&x, &noisy).unwrap().r2 < 0.99);
    // far from 1 and narrow (x over 4 % from 1e300, y near 1e-300): both logs are centred on
    // their means before they are multiplied, so the exponent and R^2 keep 10 digits (a product
    // with a mean added instead of subtracted, equal in exact arithmetic, is off by about 2e-7)
    let far: Vec<f64> = (0..5).map(|k| 1e300 * 1.01f64.powi(k)).collect();
    let tiny: Vec<f64> = far.iter().map(|v| 1e-300 * (v / 1e300).powf(1.5)).collect();
    let h = chalk::study::wear::power_fit(&far, &tiny).unwrap();
    approx::assert_relative_eq!(h.exponent, 1.5, max_relative = 1e-10);
    approx::assert_relative_eq!(h.r2, 1.0, max_relative = 1e-10);
    assert!(chalk::study::wear::power_fit(&[1.0, 1.0], &[1.0, 2.0]).is_none());
    // no point, one point, every point left out, an infinite x
    assert!(chalk::study::wear::power_fit(&[], &[]).is_none());
    assert!(chalk::study::wear::power_fit(&[2.0], &[3.0]).is_none());
    assert!(chalk::study::wear::power_fit(&[-1.0, 0.0, 2.0], &[1.0, 2.0, 0.0]).is_none());
    assert!(chalk::study::wear::power_fit(&[f64::INFINITY, 1.0, 2.0], &[1.0, 2.0, 3.0]).is_none());
    // x = 0 is left out like y = 0, and two points are enough: y = x through (1, 1), (2, 2)
    let two = chalk::study::wear::power_fit(&[0.0, 1.0, 2.0], &[5.0, 1.0, 2.0]).unwrap();
    assert_eq!(two.points, 2);
    approx::assert_relative_eq!(two.exponent, 1.0, max_relative = 1e-12);
    // a constant y lies on a line of slope 0 exactly: R^2 is 1, not 0/0 (y = 1: log y is 0, so
    // no rounding of the mean enters)
    let flat = chalk::study::wear::power_fit(&[1.0, 2.0, 4.0], &[1.0, 1.0, 1.0]).unwrap();
    assert_eq!((flat.exponent, flat.r2), (0.0, 1.0));
}

/// `[study.wear]` `[wear.bond]` the wear reading wears like chalk on the built-in stick: worn
/// volume goes as load and as sliding distance (exponents 1 +- 0.1, R^2 >= 0.95), twice the
/// distance in the same time wears twice the volume (within 10 %), and neither the particle
/// radius nor the tilt azimuth moves it by more than 10 %. The paper's physical reading does not:
/// its volume hardly grows with distance.
#[test]
fn the_wear_reading_obeys_archard() {
    let base = chalk::write::builtin();
    let cases = study::wear::wear_cases(&base).unwrap();
    assert_eq!(cases.len(), 3 * 18);
    // the twice-distance pair of each reading: twice the distance at twice the speed, so the stroke
    // takes the same time (the lowering and lifting, at the hand's speed, take less)
    let twice: Vec<_> = cases.iter().filter(|c| c.sweep == "twice-distance").collect();
    assert_eq!(twice.len(), 3 * 2);
    for p in twice.chunks(2) {
        let speed = |c: &study::wear::WearCase| c.scene.hand.as_ref().unwrap().speed_m_s;
        assert_eq!((p[1].value, speed(p[1])), (2.0 * p[0].value, 2.0 * speed(p[0])));
    }
    let rows: Vec<_> = cases
        .iter()
        .filter(|c| {
            c.scene.run.reading == chalk::model::Reading::Wear
                || (c.sweep == "distance" && c.scene.run.reading == chalk::model::Reading::Physical)
        })
        .map(|c| study::wear::run_wear_case(c).unwrap())
        .collect();
    let v = study::wear::verdicts(&rows);
    let wear = v.iter().find(|v| v.reading == "wear").unwrap();
    for f in [wear.load.unwrap(), wear.press.unwrap(), wear.distance.unwrap()] {
        assert!((f.exponent - 1.0).abs() <= 0.1 && f.r2 >= 0.95, "{wear:?}");
    }
    assert!((wear.twice_distance_ratio.unwrap() - 2.0).abs() <= 0.2, "{wear:?}");
    assert!(wear.radius_fine_spread.unwrap() <= 0.1 && wear.azimuth_spread.unwrap() <= 0.1, "{wear:?}");
    let physical = v.iter().find(|v| v.reading == "physical").unwrap();
    assert!(physical.distance.unwrap().exponent < 0.8, "{physical:?}");
}

/// `[study.stability]` the reversing strokes of the misc grid: the hand pushes +1 N then -1 N
/// along x, switching every period (keyframes at 0, T, 2T, ... 10T), for ten periods.
#[test]
fn the_reversing_strokes_reverse_every_period() {
    let cases = chalk::study::stability::stability_cases();
    for (label, period) in [("reversing stroke 0.1 s", 0.1), ("reversing stroke 0.02 s", 0.02)] {
        let c = cases.iter().find(|c| c.grid == "misc" && c.name.contains(label)).expect(label);
        let f = &c.scene.motion.applied_force;
        assert_eq!(f.len(), 11, "{label}");
        for (i, k) in f.iter().enumerate() {
            approx::assert_relative_eq!(k[0], i as f64 * period, max_relative = 1e-12);
            assert_eq!(k[1], if i % 2 == 0 { 1.0 } else { -1.0 });
        }
        approx::assert_relative_eq!(c.scene.run.duration_s, 10.0 * period, max_relative = 1e-12);
    }
}

/// `[study.stability]` the friction-by-orientation grid tilts the stick as its names say: its axis
/// at 90, 60 (30 from perpendicular), 3 and 0 degrees to the board, its tip toward the board
/// (the axis runs from the held end to the tip; the board's normal is +z), each with three frictions and two
/// timesteps, in each of the three readings.
#[test]
fn the_orientation_grid_tilts_as_named() {
    let cases = chalk::study::stability::stability_cases();
    for (name, degrees) in [("perpendicular", 90.0), ("tilted-30", 60.0), ("grazing-3deg", 3.0), ("parallel", 0.0)] {
        let of: Vec<_> = cases.iter().filter(|c| c.grid == "friction-x-orientation" && c.name.contains(&format!(" {name} "))).collect();
        assert_eq!(of.len(), 3 * 2 * 3, "{name}: three frictions, two timesteps, three readings");
        for c in of {
            let a = c.scene.chalk.axis.get();
            assert!(a[2] <= 0.0, "{}: {a:?}", c.name);
            approx::assert_abs_diff_eq!((-a[2]).asin().to_degrees(), degrees, epsilon = 0.01);
        }
    }
}

/// `[study.wear]` `chalk study wear`: its four reports (54 runs: 18 for each of 3 readings; the
/// plot with both panels), the verdicts on stdout without the table of runs; a file of the
/// user's named like a report is refused before anything runs, and left as it was.
#[test]
fn study_wear_writes_its_reports() {
    let dir = std::env::temp_dir().join(format!("chalk-study-wear-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let chalk = || Command::new(env!("CARGO_BIN_EXE_chalk"));
    let o = chalk().args(["study", "wear", "--out", "w"]).current_dir(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for reading in ["literal", "physical", "wear"] {
        assert!(out.contains(&format!("\n| {reading} | ")), "{out}");
    }
    assert!(!out.contains("| sweep |") && out.trim_end().ends_with("wear.{csv,json,md,svg}"), "{out}");
    let csv = std::fs::read_to_string(dir.join("w/wear.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("# ") && lines[0].ends_with(" wear") && lines[1].starts_with("sweep,value,reading,"), "{csv}");
    assert_eq!(lines.len(), 2 + 54);
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("w/wear.json")).unwrap()).unwrap();
    assert_eq!((j["rows"].as_array().unwrap().len(), j["verdicts"].as_array().unwrap().len()), (54, 3));
    assert_eq!(j["scene"], "the built-in scene");
    let md = std::fs::read_to_string(dir.join("w/wear.md")).unwrap();
    assert!(md.starts_with("# Wear study (") && md.lines().filter(|l| l.starts_with("| load |")).count() == 3 * 5, "{md}");
    assert!(md.contains("Base: the built-in scene. One straight stroke drawn by the hand (10 cm unless swept)"), "{md}");
    // each reading's verdicts from its rows, as spec/study.md `[study.wear]` defines them: the
    // twice-the-distance pair's volume ratio, (max - min) / max over the radii (all, and 0.1
    // against 0.05 mm) and over the azimuths; and wear.md's row says each of them
    let rows = j["rows"].as_array().unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    for v in j["verdicts"].as_array().unwrap() {
        let reading = v["reading"].as_str().unwrap();
        let vol = |sweep: &str, keep: &dyn Fn(f64) -> bool| -> Vec<f64> {
            rows.iter()
                .filter(|r| r["reading"] == reading && r["sweep"] == sweep && keep(f(&r["value"])))
                .map(|r| f(&r["worn_volume_m3"]))
                .collect()
        };
        let spread = |v: Vec<f64>| {
            let (lo, hi) = (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(0.0, f64::max));
            (hi > 0.0).then(|| (hi - lo) / hi)
        };
        let all = |_: f64| true;
        let twice = vol("twice-distance", &all);
        assert_eq!(twice.len(), 2, "{reading}");
        let ratio = (twice[0] > 0.0).then(|| twice[1] / twice[0]);
        let (radius, fine, azimuth) = (spread(vol("radius", &all)), spread(vol("radius", &|r| r < 1.5e-4)), spread(vol("azimuth", &all)));
        let got = |k: &str| v[k].as_f64();
        assert_eq!(
            (got("twice_distance_ratio"), got("radius_spread"), got("radius_fine_spread"), got("azimuth_spread")),
            (ratio, radius, fine, azimuth),
            "{reading}"
        );
        let pct = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{:.1} %", 100.0 * x));
        let fit = |k: &str| v[k].as_object().map_or("-".to_string(), |o| format!("{:.2} (R^2 {:.3})", f(&o["exponent"]), f(&o["r2"])));
        let row = format!(
            "| {reading} | {} | {} | {} | {} | {} | {} | {} |",
            fit("load"),
            fit("press"),
            fit("distance"),
            ratio.map_or("-".to_string(), |x| format!("{x:.3}")),
            pct(radius),
            pct(fine),
            pct(azimuth)
        );
        assert!(md.lines().any(|l| l == row), "{row}\n{md}");
    }
    let svg = std::fs::read_to_string(dir.join("w/wear.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("worn volume against load") && svg.contains("worn volume against distance"));
    assert!(svg.contains("mean normal force (N)") && svg.contains("sliding distance (m)"));
    std::fs::write(dir.join("w/wear.svg"), "mine\n").unwrap();
    let o = chalk().args(["study", "wear", "--out", "w"]).current_dir(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_to_string(dir.join("w/wear.svg")).unwrap(), "mine\n");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[study.line-study]` `chalk study line` needs a writing scene in the wear reading: a base in
/// another reading, or without a hand, is refused naming `run.reading`, before anything runs.
#[test]
fn the_line_study_refuses_a_base_that_cannot_write() {
    let dir = std::env::temp_dir().join(format!("chalk-study-line-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in [
        ("physical.toml", "[hand]\nstrokes = [[[0.0, 0.0], [0.01, 0.0]]]\n[run]\nreading = \"physical\"\n"),
        ("keyframes.toml", "[run]\nreading = \"wear\"\n"),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_chalk")).args(["study", "line", name, "--out", "l"]).current_dir(&dir).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{name}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("run.reading"), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(!dir.join("l").exists(), "{name}: nothing written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `[study.line-study]` the verdicts hold at their bounds and fail past them: a 1.6 mm line whose
/// facet is 2 mm across (a fifth off), its centre's p95 exactly 0.3 mm, passes; 1.49 mm fails
/// both the width (under 1.5 mm) and the facet (more than a quarter off).
#[test]
fn the_line_verdicts_hold_at_their_bounds() {
    use chalk::study::line::LineStats;
    use chalk::study::line_study::{LineRow, line_verdicts};
    let stats = |w: f64| LineStats {
        stations: 10,
        width_m: w,
        peak_opacity: 0.8,
        centre_p95_m: 3e-4,
        centre_wander_m: 0.0,
        centre_mean_m: 0.0,
        mean_opacity: 0.5,
        median_opacity: 0.5,
        p10_opacity: 0.35,
        gap_stations: 0,
        station_peaks: vec![],
    };
    let row = |w: f64| LineRow {
        sweep: "wear",
        value: 1.0,
        particles: 1,
        line: Some(stats(w)),
        facet_across_m: 2.0e-3,
        band_m: None,
        worn_volume_m3: 1e-9,
        dot_spacing_m: None,
    };
    let pass = |w: f64| line_verdicts(&[row(w)]).into_iter().map(|v| (v.what, v.pass)).collect::<Vec<_>>();
    assert!(pass(1.6e-3).iter().all(|v| v.1), "{:?}", pass(1.6e-3));
    assert_eq!(pass(1.6e-3).len(), 3);
    let failed: Vec<String> = pass(1.49e-3).into_iter().filter(|v| !v.1).map(|v| v.0).collect();
    assert_eq!(failed.len(), 2, "{failed:?}");
}

/// `[study.stability]` `[num.stability]` `[hand.implicit]` the grip grid: the physical reading's
/// explicit grip is stable exactly where `w dt` is below the damped bound 2 (sqrt 2 - 1) = 0.83
/// (its cases lie at 0.16, 0.63, 2.5 and beyond, none near it), and the wear reading's implicit
/// grip at every one.
#[test]
fn the_grip_grid_is_stable_where_the_bound_says() {
    let cases: Vec<_> = study::stability_cases().into_iter().filter(|c| c.grid == "grip-x-timestep").collect();
    assert_eq!(cases.len(), 24);
    for c in cases.iter().filter(|c| c.scene.run.reading != chalk::model::Reading::Literal) {
        let s = c.scene.clone().validate().unwrap();
        let wdt = std::f64::consts::TAU * s.hand.as_ref().unwrap().frequency_hz * s.run.timestep_s;
        let m = study::run_metrics(&s).unwrap();
        let (class, why) = study::classify(&m, s.chalk.length_m);
        let stable = class == Class::Stable;
        if s.run.reading == chalk::model::Reading::Wear {
            assert!(stable, "{}: {why}", c.name);
        } else {
            assert_eq!(stable, wdt < 2.0 * (2.0f64.sqrt() - 1.0), "{} (w dt {wdt}): {why}", c.name);
        }
    }
}
