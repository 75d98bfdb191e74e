//! The hull commands (`[cli.hull]`, `[hull.format]`, `[hull.validate]`): `chalk hull` from a file
//! and from stdin, exit codes, and `chalk check-hull` flagging each kind of broken mesh.

use crate::common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

fn chalk(args: &[&str], dir: &Path, stdin: Option<&str>) -> (i32, String, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_chalk"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut si = c.stdin.take().unwrap();
    // chalk may stop reading early (bad input on line 1): a broken pipe then is expected, and
    // the exit code and stderr below are what is checked
    if let Err(e) = si.write_all(stdin.unwrap_or("").as_bytes()) {
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "writing chalk's stdin: {e}");
    }
    drop(si);
    let o = c.wait_with_output().unwrap();
    (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn tmp(name: &str) -> common::TempDir {
    common::TempDir::new("hullcli", name)
}

/// The wall and CPU milliseconds of `chalk hull`'s summary line (`kernel, W ms (cpu C ms)`),
/// None when it does not give both.
fn hull_times(err: &str) -> Option<(f64, f64)> {
    let ms = |after: &str| err.split(after).nth(1)?.split(" ms").next()?.parse::<f64>().ok();
    Some((ms("kernel, ")?, ms(" ms (cpu ")?))
}

/// A unit cube's 8 corners, its centre and a face centre, in rbox format.
const CUBE: &str = "3 rbox c plus two\n10\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n0.5 0.5 0.5\n0.5 0.5 1\n";

/// `[cli.hull]` `[hull.format]` `[hull.canonical]`: stdin in rbox format; the OBJ lists every
/// input point and 12 triangles over the 8 corners; the summary line goes to stderr.
#[test]
fn hull_reads_stdin_and_writes_obj() {
    let d = tmp("stdin");
    let (code, out, err) = chalk(&["hull", "-"], &d, Some(CUBE));
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().filter(|l| l.starts_with("v ")).count(), 10);
    let faces: Vec<&str> = out.lines().filter(|l| l.starts_with("f ")).collect();
    assert_eq!(faces.len(), 12);
    assert!(faces.iter().all(|f| f.split_whitespace().skip(1).all(|i| i.parse::<u32>().unwrap() <= 8)), "only corners: {faces:?}");
    assert!(err.contains("8 vertices, 12 faces, exact kernel"), "{err}");
    // the hull's CPU time that `benches/qconvex.sh` reads: at most the wall time printed
    // before it (both to 0.1 ms)
    let (wall, cpu) = hull_times(&err).expect("wall and CPU times");
    assert!(0.0 <= cpu && cpu <= wall + 0.1, "{err}");
    // the same as a file, -o, and checked by check-hull
    std::fs::write(d.join("cube.txt"), CUBE).unwrap();
    let (code, _, err) = chalk(&["hull", "cube.txt", "-o", "cube.obj", "--check"], &d, None);
    assert_eq!(code, 0, "{err}");
    let (code, out, _) = chalk(&["check-hull", "cube.txt", "cube.obj"], &d, None);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("valid"));
    // -o over the input is refused, and the input is intact
    let (code, _, err) = chalk(&["hull", "cube.txt", "-o", "cube.txt"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("input file"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("cube.txt")).unwrap(), CUBE);
}

/// `[cli.hull]` `[hull.degenerate]` `[hull.input.range]`: bad and degenerate input exit 2 with
/// the line or the reason.
#[test]
fn hull_rejects_bad_input() {
    let d = tmp("bad");
    for (input, needle) in [
        ("0 0 0\n1 0 0\n0 1 nan\n0 0 1\n", "line 3"),
        ("0 0 0\n1 0 0\n", "at least 4 points"),
        ("0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 3 0\n", "coplanar"),
        ("0 0 0\n1 1 1\n2 2 2\n3 3 3\n", "collinear"),
        ("3\n5\n0 0 0\n", "header says 5"),
        ("0 0 0\n1 0 0\n0 1 0\n0 0 1e301\n", "2^300"),
        ("0 0 0\n1 0 0\n0 1 0\n0 0 1e-250\n", "2^-200"),
        ("x y z\n", "not a number"),
    ] {
        let (code, _, err) = chalk(&["hull", "-"], &d, Some(input));
        assert_eq!(code, 2, "{input:?}: {err}");
        assert!(err.contains(needle), "{input:?}: {err}");
    }
    let (code, _, err) = chalk(&["hull", "missing.txt"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("missing.txt"), "{err}");
    let (code, _, err) = chalk(&["hull", "-", "--repair", "paper"], &d, Some(CUBE));
    assert_eq!(code, 2, "{err}");
}

/// `[hull.validate]` `[cli.hull]`: check-hull flags each defect of a broken mesh, with exit 1,
/// and exit 2 for an unreadable mesh.
#[test]
fn check_hull_flags_each_defect() {
    let d = tmp("broken");
    std::fs::write(d.join("cube.txt"), CUBE).unwrap();
    let (code, obj, _) = chalk(&["hull", "cube.txt", "--vertices", "all"], &d, None);
    assert_eq!(code, 0);
    let v: Vec<&str> = obj.lines().filter(|l| l.starts_with("v ")).collect();
    let f: Vec<&str> = obj.lines().filter(|l| l.starts_with("f ")).collect();
    let mesh = |v: &[&str], f: &[&str]| v.join("\n") + "\n" + &f.join("\n") + "\n";
    let check = |name: &str, text: String| {
        std::fs::write(d.join(name), text).unwrap();
        chalk(&["check-hull", "cube.txt", name], &d, None)
    };
    // a missing face: open edges
    let (code, out, _) = check("missing.obj", mesh(&v, &f[1..]));
    assert_eq!(code, 1);
    assert!(out.contains("INVALID not-manifold"), "{out}");
    // a flipped face: inconsistent orientation
    let mut flipped: Vec<String> = f.iter().map(|s| s.to_string()).collect();
    let t: Vec<&str> = f[0].split_whitespace().collect();
    flipped[0] = format!("f {} {} {}", t[1], t[3], t[2]);
    let fl: Vec<&str> = flipped.iter().map(|s| s.as_str()).collect();
    let (code, out, _) = check("flipped.obj", mesh(&v, &fl));
    assert_eq!(code, 1);
    assert!(out.contains("INVALID not-manifold"), "{out}");
    // every face reversed: reflex everywhere, and the hint says so; --flip accepts it
    let all_rev: Vec<String> = f
        .iter()
        .map(|s| {
            let t: Vec<&str> = s.split_whitespace().collect();
            format!("f {} {} {}", t[1], t[3], t[2])
        })
        .collect();
    let rv: Vec<&str> = all_rev.iter().map(|s| s.as_str()).collect();
    let (code, out, _) = check("inward.obj", mesh(&v, &rv));
    assert_eq!(code, 1);
    assert!(out.contains("INVALID reflex-edge") && out.contains("hint"), "{out}");
    let (code, _, _) = chalk(&["check-hull", "cube.txt", "inward.obj", "--flip"], &d, None);
    assert_eq!(code, 0);
    // a vertex moved inward: reflex edge, the point it was is outside, and it is no input point
    let mut dent: Vec<String> = v.iter().map(|s| s.to_string()).collect();
    dent[7] = "v 0.75 0.75 0.75".into();
    let dv: Vec<&str> = dent.iter().map(|s| s.as_str()).collect();
    let (code, out, _) = check("dent.obj", mesh(&dv, &f));
    assert_eq!(code, 1);
    for p in ["INVALID vertex-not-input", "INVALID reflex-edge", "INVALID point-outside"] {
        assert!(out.contains(p), "{p}: {out}");
    }
    // a degenerate face and a bad index
    let (code, out, _) = check("tri.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n".into());
    assert_eq!(code, 1);
    assert!(out.contains("INVALID degenerate-face"), "{out}");
    let (code, _, err) = check("bad.obj", "v 0 0 0\nf 1 2 3\n".into());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 2"), "{err}");
    // Qhull's `i` output (indices into the points), clockwise as qconvex writes it
    let qi = format!(
        "{}\n{}",
        f.len(),
        rv.iter()
            .map(|s| s[2..].split_whitespace().map(|i| (i.parse::<u32>().unwrap() - 1).to_string()).collect::<Vec<_>>().join(" "))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let (code, _, _) = check("q.i", qi + "\n");
    assert_eq!(code, 1);
    let (code, out, _) = chalk(&["check-hull", "cube.txt", "q.i", "--flip"], &d, None);
    assert_eq!(code, 0, "{out}");
}

/// `[hull.corpus]` `[cli.hull]`: points writes a generated set that hull reads back.
#[test]
fn points_feed_hull() {
    let d = tmp("points");
    let (code, out, err) = chalk(&["points", "pairs", "400"], &d, None);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = chalk(&["hull", "-", "--check", "-o", "p.obj"], &d, Some(&out));
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = chalk(&["points", "nosuch", "10"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("allowed"), "{err}");
}

/// `[hull.format]` `[cli.hull]`: a point file streamed a line at a time gives what the whole
/// text gives (CRLF line ends, comments, the rbox header split over two lines); above 100 000
/// points the default `--vertices all` says on stderr that every input point is written, and
/// `--vertices hull` does not.
#[test]
fn hull_streams_points_and_notes_all_vertices() {
    let d = tmp("stream");
    let crlf = CUBE.replace('\n', " # c\r\n");
    let (code, out_crlf, err) = chalk(&["hull", "-"], &d, Some(&crlf));
    assert_eq!(code, 0, "{err}");
    let (_, out, _) = chalk(&["hull", "-"], &d, Some(CUBE));
    assert_eq!(out_crlf, out);
    assert!(!err.contains("note:"), "{err}");
    let mut big = String::from("3\n100001\n");
    let mut g = chalk::num::rng::SplitMix64::new(5);
    for _ in 0..100_001 {
        big.push_str(&format!("{:?} {:?} {:?}\n", g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0), g.uniform(-1.0, 1.0)));
    }
    std::fs::write(d.join("big.txt"), &big).unwrap();
    let (code, _, err) = chalk(&["hull", "big.txt", "-o", "all.obj"], &d, None);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("note: writing every one of the 100001 input points"), "{err}");
    // exactly 100000 points are below the note's threshold
    let exact: String = std::iter::once("3\n100000\n").chain(big.lines().skip(2).take(100_000).flat_map(|l| [l, "\n"])).collect();
    std::fs::write(d.join("exact.txt"), &exact).unwrap();
    let (code, _, err) = chalk(&["hull", "exact.txt", "-o", "exact.obj"], &d, None);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("note:"), "{err}");
    let (code, _, err) = chalk(&["hull", "big.txt", "--vertices", "hull", "-o", "hull.obj"], &d, None);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("note:"), "{err}");
    // a hull of 100 001 points takes milliseconds of CPU: in milliseconds, at most the wall
    // time and more than a hundredth of it (a busy machine gives a thread a share of the wall)
    let (wall, cpu) = hull_times(&err).expect("wall and CPU times");
    assert!(wall / 100.0 < cpu && cpu <= wall + 0.1, "{err}");
    // a header that promises more points than follow, from a file
    std::fs::write(d.join("short.txt"), "3\n5\n0 0 0\n").unwrap();
    let (code, _, err) = chalk(&["hull", "short.txt"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("line 2: the header says 5 points but 1 follow"), "{err}");
}

/// `[cli.hull]` `[hull.corpus]` `chalk hull-compare`'s table: one row per set and variant, the
/// exact rows valid with the vertex and face counts of the library's exact hull of the same
/// set, the float rows' counts those of the library's float hull (or 0 when it fails); the last
/// line counts the invalid exact hulls.
#[test]
fn hull_compare_rows_are_the_library_hulls() {
    use chalk::geom::convex_hull;
    use chalk::geom::{Exact, Float};
    let d = tmp("compare-rows");
    let t0 = std::time::Instant::now();
    let (code, out, err) = chalk(&["hull-compare", "--scale", "0.05"], &d, None);
    let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
    assert_eq!(code, 0, "{err}");
    let rows: Vec<Vec<&str>> =
        out.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| set")).map(|l| l.split(" | ").collect()).collect();
    let sets = chalk::verify::corpus::corpus(0.05);
    assert_eq!(rows.len(), 3 * sets.len());
    for (s, three) in sets.iter().zip(rows.chunks(3)) {
        let names: Vec<&str> = three.iter().map(|r| r[2]).collect();
        assert_eq!(names, ["exact", "float", "float+paper"], "{}", s.name);
        assert!(three.iter().all(|r| r[0] == format!("| {}", s.name) && r[1] == s.points.len().to_string()));
        let counts = |r: &Vec<&str>| (r[4].parse::<usize>().unwrap(), r[5].parse::<usize>().unwrap());
        match convex_hull::<Exact>(&s.points) {
            Ok(h) => {
                assert_eq!(three[0][3], "valid", "{}", s.name);
                assert_eq!(counts(&three[0]), (h.vertices().len(), h.faces.len()), "{}", s.name);
            }
            Err(e) => assert_eq!(three[0][3], format!("no hull: {e}"), "{}", s.name),
        }
        let float = convex_hull::<Float>(&s.points).map(|h| (h.vertices().len(), h.faces.len())).unwrap_or((0, 0));
        assert_eq!(counts(&three[1]), float, "{}", s.name);
        let opts = chalk::geom::HullOptions { repair: chalk::geom::Repair::Paper, ..Default::default() };
        let (pv, pf, fired) = chalk::geom::convex_hull_with::<Float>(&s.points, &opts)
            .map(|h| (h.vertices().len(), h.faces.len(), h.repairs.fired()))
            .unwrap_or((0, 0, 0));
        assert_eq!((counts(&three[2]), three[2][6].parse::<usize>().unwrap()), ((pv, pf), fired), "{}", s.name);
    }
    // the last line counts the exact rows found invalid (none), not the float ones (some are)
    let invalid = |v: &str| rows.iter().filter(|r| r[2] == v && r[3].starts_with("INVALID")).count();
    assert!(invalid("float") > 0 && invalid("float+paper") > 0);
    assert_eq!(out.lines().last(), Some(format!("{} sets; exact hull invalid on {}", sets.len(), invalid("exact")).as_str()));
    // the corpus has a set where the paper's repairs fire, so the last column is tested
    assert!(rows.iter().any(|r| r[2] == "float+paper" && r[6] != "0"));
    // the times are milliseconds: the rows run one after another inside the command, so their
    // sum is at most its wall time, and the exact hull of the 5000-point ball takes some
    let ms: Vec<f64> = rows.iter().map(|r| r[7].parse().unwrap()).collect();
    assert!(ms.iter().all(|t| *t >= 0.0) && ms.iter().sum::<f64>() <= wall_ms, "{ms:?} in {wall_ms} ms");
    assert!(ms[0] > 0.0, "the ball's exact hull: {} ms", ms[0]);
}

/// `[cli.hull]` the hull commands' rarer failures and options: a file that is not UTF-8 (exit
/// 2), a float hull that fails (exit 1, named, no mesh written), an `-o` that cannot be
/// written (exit 2); `hull-compare`'s `--scale` range, its DIR of sets (with `--add`ed files,
/// rewritten on a second run, never over a file of the user's; each row's time over its set's
/// exact time); `points --list` and its N range.
#[test]
fn hull_commands_rarer_paths() {
    use chalk::geom::Float;
    use chalk::geom::{HullError, HullOptions, Repair, convex_hull, convex_hull_with};
    let d = tmp("rarer");
    std::fs::write(d.join("latin1.txt"), b"0 0 0\n1 0 0\n0 1 0\n0 0 1 \xe9\n").unwrap();
    let (code, _, err) = chalk(&["hull", "latin1.txt"], &d, None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("latin1.txt: line 4: not UTF-8 text"), "{err}");
    // a directory opens, and then cannot be read
    std::fs::create_dir_all(d.join("adir")).unwrap();
    let (code, _, err) = chalk(&["hull", "adir"], &d, None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("adir: line 1: cannot read: "), "{err}");
    // a corpus set the float kernel fails on
    let failing = chalk::verify::corpus::corpus(0.05)
        .into_iter()
        .find(|s| matches!(convex_hull::<Float>(&s.points), Err(HullError::Inconsistent { .. })))
        .expect("the corpus has a set the float hull fails on");
    let text: String = failing.points.iter().map(|q| format!("{:?} {:?} {:?}\n", q[0], q[1], q[2])).collect();
    std::fs::write(d.join("hard.txt"), text).unwrap();
    let (code, _, err) = chalk(&["hull", "hard.txt", "--kernel", "float", "-o", "hard.obj"], &d, None);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("hard.txt: float kernel failed: ") && err.contains("no mesh written"), "{err}");
    assert!(!d.join("hard.obj").exists());
    // a corpus set the float kernel builds a mesh of that is not its hull: `--check` says how,
    // exits 1, and the mesh is written all the same (to look at)
    for repair in [Repair::None, Repair::Paper] {
        let opts = HullOptions { repair, ..HullOptions::default() };
        let Some((set, wrong)) = chalk::verify::corpus::corpus(0.05).into_iter().find_map(|s| {
            let h = convex_hull_with::<Float>(&s.points, &opts).ok()?;
            let v = chalk::geom::validate(&s.points, &h.faces);
            (!v.is_empty()).then_some((s, v))
        }) else {
            panic!("the corpus has a set the float hull ({repair:?}) gets wrong")
        };
        let text: String = set.points.iter().map(|q| format!("{:?} {:?} {:?}\n", q[0], q[1], q[2])).collect();
        std::fs::write(d.join("wrong.txt"), text).unwrap();
        let r = if repair == Repair::None { "none" } else { "paper" };
        let (code, _, err) = chalk(&["hull", "wrong.txt", "--kernel", "float", "--repair", r, "--check", "-o", "wrong.obj"], &d, None);
        assert_eq!(code, 1, "{}: {err}", set.name);
        let invalid: Vec<&str> = err.lines().filter(|l| l.starts_with("INVALID ")).collect();
        assert_eq!(invalid.len(), wrong.len(), "{err}");
        for (line, v) in invalid.iter().zip(&wrong) {
            assert!(line.starts_with(&format!("INVALID {}: ", v.property())), "{line}");
        }
        assert!(!err.contains("valid: "), "{err}");
        assert!(std::fs::read_to_string(d.join("wrong.obj")).unwrap().contains("\nf "));
        std::fs::remove_file(d.join("wrong.obj")).unwrap();
    }
    let (code, _, err) = chalk(&["hull", "-", "-o", "no/such/dir/out.obj"], &d, Some(CUBE));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("-o no/such/dir/out.obj: cannot write"), "{err}");
    assert!(!d.join("no").exists());

    let (code, _, err) = chalk(&["hull-compare", "--scale", "1000"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("--scale 1000: allowed range 0.001 to 100"), "{err}");
    std::fs::write(d.join("mine.txt"), CUBE).unwrap();
    for _ in 0..2 {
        let (code, out, err) = chalk(&["hull-compare", "sets", "--scale", "0.05", "--add", "mine.txt"], &d, None);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("| mine | 10 | exact | valid | 8 | 12 |"), "{out}");
    }
    let n = chalk::verify::corpus::corpus(0.05).len();
    let written: Vec<String> =
        std::fs::read_dir(d.join("sets")).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(written.iter().filter(|f| f.ends_with(".txt")).count(), n + 1, "{written:?}");
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("sets/compare.json")).unwrap()).unwrap();
    assert_eq!((report["generator"].as_str(), report["rows"].as_array().map(Vec::len)), (Some("chalk hull-compare"), Some(3 * (n + 1))));
    // each row's time over its set's exact time (the set's first row, whose ratio is 1)
    for three in report["rows"].as_array().unwrap().chunks(3) {
        let exact_ms = three[0]["time_ms"].as_f64().unwrap();
        assert!(three[0]["variant"] == "exact" && exact_ms > 0.0, "{three:?}");
        for r in three {
            assert_eq!(r["time_over_exact"].as_f64(), Some(r["time_ms"].as_f64().unwrap() / exact_ms), "{r}");
        }
    }
    // a compare.json of the user's is not overwritten either
    std::fs::create_dir_all(d.join("theirs")).unwrap();
    std::fs::write(d.join("theirs/compare.json"), "{}\n").unwrap();
    let (code, _, err) = chalk(&["hull-compare", "theirs", "--scale", "0.05"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("compare.json: exists and was not written by chalk hull-compare"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("theirs/compare.json")).unwrap(), "{}\n");
    assert_eq!(std::fs::read_dir(d.join("theirs")).unwrap().count(), 1, "no set written beside it");
    let mine = std::fs::read_to_string(d.join("sets/mine.txt")).unwrap();
    assert!(mine.starts_with("3 chalk hull-compare mine: from mine.txt\n10\n"), "{mine}");
    std::fs::write(d.join("sets/mine.txt"), "my own notes\n").unwrap();
    let (code, _, err) = chalk(&["hull-compare", "sets", "--scale", "0.05", "--add", "mine.txt"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("mine.txt: exists and was not written by chalk hull-compare"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("sets/mine.txt")).unwrap(), "my own notes\n");
    // refused before any set is written: the sets before it in the list are as they were
    assert!(std::fs::read_to_string(d.join("sets/ball.txt")).unwrap().starts_with("3 chalk hull-compare ball: "));
    std::fs::write(d.join("sets/ball.txt"), "3 chalk hull-compare ball: left\n").unwrap();
    let (code, _, _) = chalk(&["hull-compare", "sets", "--scale", "0.05", "--add", "mine.txt"], &d, None);
    assert_eq!(code, 2);
    assert_eq!(std::fs::read_to_string(d.join("sets/ball.txt")).unwrap(), "3 chalk hull-compare ball: left\n");

    let (code, out, _) = chalk(&["points", "--list"], &d, None);
    assert_eq!(code, 0);
    assert_eq!(out.lines().count(), chalk::verify::corpus::KINDS.len());
    assert!(out.lines().next().unwrap().starts_with("ball ") && out.contains("uniform in the unit ball"), "{out}");
    let (code, _, err) = chalk(&["points", "ball", "0"], &d, None);
    assert_eq!(code, 2);
    assert!(err.contains("N = 0: allowed range 1 to 50000000"), "{err}");
}
