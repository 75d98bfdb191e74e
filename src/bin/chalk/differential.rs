//! `chalk conformance --random N` (`[conformance.random]`): the generated scenes are judged and
//! the first failing one shrunk by `chalk::verify::differential`; here the shrunk scene and both
//! traces are written to `OUT/shrunk/`, never over a directory chalk did not write.

use std::path::Path;

use chalk::verify::conformance::{Implementation, Row, Settings};
use chalk::verify::differential::{Shrunk, check_random};

use crate::files::{self, Failure};

/// Where the shrunk scene and its traces go, under `--out`.
const SHRUNK_DIR: &str = "shrunk";
/// The marker that says `SHRUNK_DIR` is ours to overwrite.
const SHRUNK_MARKER: &str = ".chalk-shrunk";

/// `chalk conformance --random N --seed S`: the rows (each handed to `on_row` as it is judged),
/// and a note on the shrunk scene written under `out`.
pub fn random_rows(
    imp: &dyn Implementation,
    settings: &Settings,
    n: u64,
    seed: u64,
    out: &Path,
    on_row: &(dyn Fn(&Row) + Sync),
) -> Result<(Vec<Row>, Vec<String>), Failure> {
    let dir = out.join(SHRUNK_DIR);
    check_shrunk_dir(&dir)?;
    let run = check_random(imp, settings, n, seed, on_row);
    let notes = match &run.shrunk {
        Some(s) => vec![write_shrunk(&dir, s)?],
        None => Vec::new(),
    };
    Ok((run.rows, notes))
}

/// Refuse a `shrunk/` directory that holds files but not our marker.
fn check_shrunk_dir(dir: &Path) -> Result<(), Failure> {
    let entries = std::fs::read_dir(dir).map(|d| d.count()).unwrap_or(0);
    if entries > 0 && !dir.join(SHRUNK_MARKER).exists() {
        return Err(Failure::input(format!(
            "{}: exists and was not written by chalk conformance --random; pick another --out",
            dir.display()
        )));
    }
    Ok(())
}

/// Write the shrunk scene and both traces under `dir` and say where: the last runs have ended,
/// so from here an interrupt is ignored and the files (and then the reports) are written whole
/// (`[conformance.impl]`).
fn write_shrunk(dir: &Path, shrunk: &Shrunk) -> Result<String, Failure> {
    crate::process::runs_done();
    files::create_dir(dir)?;
    files::write_atomic(dir, SHRUNK_MARKER, b"written by chalk conformance --random\n")?;
    for (name, text) in shrunk.files() {
        files::write_atomic(dir, name, text.as_bytes())?;
    }
    Ok(shrunk.note(&dir.display().to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use chalk::verify::conformance::{Case, Expect, Status};
    use chalk::verify::differential::Outcome;
    use chalk::verify::random::Generated;

    /// `[conformance.random]` `[cli.outputs.safety]` `shrunk/` may be written when it is
    /// missing, empty, or ours (it holds the marker); one holding a file of someone else's is
    /// refused.
    #[test]
    fn shrunk_is_refused_only_when_it_holds_a_strangers_files() {
        let d = crate::files::scratch::fresh("shrunk-dir");
        assert!(check_shrunk_dir(&d.join("missing")).is_ok());
        std::fs::create_dir_all(d.join("empty")).unwrap();
        assert!(check_shrunk_dir(&d.join("empty")).is_ok(), "an empty directory");
        std::fs::create_dir_all(d.join("ours")).unwrap();
        std::fs::write(d.join("ours").join(SHRUNK_MARKER), "").unwrap();
        std::fs::write(d.join("ours/scene.toml"), "").unwrap();
        assert!(check_shrunk_dir(&d.join("ours")).is_ok());
        std::fs::create_dir_all(d.join("theirs")).unwrap();
        std::fs::write(d.join("theirs/notes.txt"), "mine").unwrap();
        assert!(check_shrunk_dir(&d.join("theirs")).is_err());
        let _ = std::fs::remove_dir_all(&d);
    }

    /// `[conformance.impl]` `[conformance.random]` writing `shrunk/` comes after the last run,
    /// so it first makes an interrupt ignored: the files are written whole. They are the
    /// marker and the four named files, as the library gives them, and the note names the
    /// directory. (Under [`crate::process::global_state_for_test`], which starts it with
    /// interrupts not ignored.)
    #[test]
    fn writing_the_shrunk_scene_ignores_interrupts_and_writes_every_file() {
        let _g = crate::process::global_state_for_test();
        assert!(!crate::process::interrupts_ignored());
        let d = crate::files::scratch::fresh("shrunk-write");
        let s = chalk::model::Scene::from_toml_str("[run]\nduration_s = 0.01\ntimestep_s = 0.001\n").unwrap();
        let reading = s.run.reading;
        let g = Generated { name: "random-1-0".into(), scene: s, about: "a test".into() };
        let case = Case {
            name: g.name.clone(),
            about: g.about.clone(),
            clauses: Vec::new(),
            readings: vec![reading],
            expect: Expect::Trace,
            text: String::new(),
        };
        let row = Row::plain(&case, reading, Status::Error, "it broke");
        let outcome = Outcome { row, ours: "our trace".into(), theirs: "their output".into() };
        let shrunk = Shrunk { original: g.clone(), scene: g, outcome, tries: 3 };
        let note = write_shrunk(&d, &shrunk).unwrap();
        assert!(crate::process::interrupts_ignored());
        assert_eq!(note, shrunk.note(&d.display().to_string()));
        assert!(d.join(SHRUNK_MARKER).exists());
        for (name, text) in shrunk.files() {
            assert_eq!(std::fs::read_to_string(d.join(name)).unwrap(), text, "{name}");
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
