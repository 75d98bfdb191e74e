//! The `chalk` command line: the only place that touches files, the terminal and the clock. It
//! uses the library's public API only.
//!
//! Exit codes (`[cli.exit]`): 0 success; 1 a negative verdict (compare and check commands);
//! 2 bad input or usage (and a stdout that cannot be written); 3 the simulation produced a
//! non-finite value and stopped; 130 `chalk conformance` interrupted (Ctrl-C, SIGTERM, SIGHUP);
//! 141 stdout closed by its reader before all was written.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `[cli.exit]` every line this command line prints on stderr goes through this macro, which
/// shadows the standard `eprintln!` in each of its modules (they are declared below it): a
/// stderr that cannot be written (`2>/dev/full`, a closed pipe) loses the line and nothing
/// else, where the standard macro panics (exit 101).
macro_rules! eprintln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod conformance;
mod differential;
mod figures;
mod files;
mod hull;
mod process;
mod run;
mod study;
mod trace;
mod view;
mod write;

#[derive(Parser)]
#[command(name = "chalk", version, about = "Reference implementation of a particle model of blackboard chalk")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (or the built-in scene) and write trace.jsonl, board.png, the mesh
    /// and summary.json into DIR.
    Run(run::RunArgs),
    /// Write text (in a single-stroke font) or an SVG drawing on the board: the hand follows the
    /// strokes; the outputs of `chalk run` plus the scene it ran (scene.toml) go into DIR.
    Write(write::WriteArgs),
    /// Run a scene and print its trace (trace.jsonl's format) on stdout, nothing else written:
    /// the shape `chalk conformance --impl` expects of an implementation.
    Trace(trace::TraceArgs),
    /// Compare a trace against a reference trace with the tolerances of spec/trace.md.
    /// Exit 0 within tolerance, 1 diverged, 2 unreadable input.
    Compare(trace::CompareArgs),
    /// Regenerate the paper's Figures 2 to 8 from the model: figure-N.png (and .svg), captions.
    Figures(figures::FiguresArgs),
    /// One self-contained HTML page showing a trace step by step (two: side by side, diverged).
    View(view::ViewArgs),
    /// Run every conformance scene against this crate (or, with --impl, a black-box
    /// implementation) and write report.json, report.md and report.html into DIR.
    /// Exit 0 only if nothing failed.
    Conformance(conformance::ConformanceArgs),
    /// Studies of the numerics: error against run time, and stability on stiff and extreme cases.
    Study {
        #[command(subcommand)]
        which: study::StudyCommand,
    },
    /// Check a scene without running it.
    Validate(run::ValidateArgs),
    /// Print the JSON Schema of the scene file (or, with --markdown, the table of keys that is
    /// spec/scene-keys.md).
    Schema {
        /// Print the keys as the Markdown table of spec/scene-keys.md instead.
        #[arg(long)]
        markdown: bool,
    },
    /// Print the built-in scene (what `chalk run` runs without a scene) as TOML.
    DefaultScene,
    /// Convex hull of a point file (plain `x y z` lines or rbox format; `-` for stdin), written
    /// as OBJ (stdout, or -o OUT). A one-line summary goes to stderr.
    Hull(hull::HullArgs),
    /// Check a mesh (OBJ or OFF, ours or another program's) as the convex hull of a point file.
    /// Exit 0 valid, 1 invalid, 2 unreadable input.
    CheckHull(hull::CheckHullArgs),
    /// Print a generated point set in rbox format (the kinds of the hull-compare corpus).
    Points(hull::PointsArgs),
    /// Run the exact hull, the float hull and the float hull with the paper's repairs on a
    /// generated corpus of hard point sets; print validity, repairs and time for each.
    HullCompare(hull::HullCompareArgs),
}

/// If a panic is the standard library's for printing to stdout that failed (`print!`), the
/// error: its message after "failed printing to stdout: ".
fn stdout_failure(payload: &(dyn std::any::Any + Send)) -> Option<String> {
    let msg = payload.downcast_ref::<String>().map(String::as_str).or_else(|| payload.downcast_ref::<&str>().copied());
    msg.and_then(|m| m.strip_prefix("failed printing to stdout: ")).map(str::to_string)
}

/// A panic hook that says nothing for a failed stdout (`main` then exits as
/// [`stdout_failure_exit`] says, after the unwinding has cleaned up, e.g. conformance's work
/// directory) and reports every other panic as the default hook does.
fn quiet_on_stdout_failure() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if stdout_failure(info.payload()).is_none() {
            default(info);
        }
    }));
}

/// Run one command.
fn dispatch(command: Command) -> files::Outcome {
    match command {
        Command::Run(a) => run::cmd_run(&a),
        Command::Validate(a) => run::cmd_validate(&a),
        Command::Write(a) => write::cmd_write(&a),
        Command::Trace(a) => trace::cmd_trace(&a),
        Command::Compare(a) => trace::cmd_compare(&a),
        Command::Conformance(a) => conformance::cmd_conformance(&a),
        Command::Figures(a) => figures::cmd_figures(&a),
        Command::View(a) => view::cmd_view(&a),
        Command::Study { which } => study::cmd_study(&which),
        Command::Schema { markdown: true } => {
            print!("{}", chalk::Scene::keys_markdown());
            Ok(())
        }
        Command::Schema { markdown: false } => {
            println!("{}", serde_json::to_string_pretty(&chalk::Scene::json_schema()).expect("schema"));
            Ok(())
        }
        Command::DefaultScene => {
            print!(
                "# the built-in scene ([scene.builtin]): `chalk write \"{}\"` on scenes/write-base.toml\n{}",
                chalk::write::BUILTIN_TEXT,
                chalk::write::builtin().to_toml()
            );
            Ok(())
        }
        Command::Hull(a) => hull::cmd_hull(&a),
        Command::CheckHull(a) => hull::cmd_check_hull(&a),
        Command::Points(a) => hull::cmd_points(&a),
        Command::HullCompare(a) => hull::cmd_hull_compare(&a),
    }
}

fn main() -> ExitCode {
    quiet_on_stdout_failure();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return clap_exit(&e),
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| dispatch(cli.command))) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(f)) => f.report(),
        Err(payload) => stdout_failure_exit(payload).unwrap_or_else(|p| std::panic::resume_unwind(p)),
    }
}

/// `[cli.exit]` what clap's own output ends in: usage errors exit 2; `--help` and `--version`
/// print on stdout and exit 0, unless stdout cannot take them (a full disk: 2; a closed pipe:
/// 141, quietly), as every other command's stdout.
fn clap_exit(e: &clap::Error) -> ExitCode {
    if e.use_stderr() {
        let _ = e.print();
        return ExitCode::from(files::EXIT_INPUT);
    }
    let text = e.render().to_string();
    match files::to_stdout(|w| w.write_all(text.as_bytes())) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => f.report(),
    }
}

/// `[cli.exit]` a panic's exit: a failed `print!` exits as [`files::stdout_failed`] says (the
/// same as [`files::to_stdout`] for the commands that stream); any other panic is handed back, to
/// go on unwinding.
fn stdout_failure_exit(payload: Box<dyn std::any::Any + Send>) -> Result<ExitCode, Box<dyn std::any::Any + Send>> {
    match stdout_failure(payload.as_ref()) {
        Some(e) => Ok(files::stdout_failed(e.contains("Broken pipe"), e).report()),
        None => Err(payload),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[cli.exit]` a broken stdout's panic exits with 141, whether its message is a `String` or
    /// a `&str`; a stdout that failed otherwise exits 2; any other panic, even one naming a
    /// broken pipe, goes on unwinding with its payload.
    #[test]
    fn only_a_failed_stdout_exits_without_a_panic() {
        let broken = "failed printing to stdout: Broken pipe (os error 32)";
        assert_eq!(stdout_failure_exit(Box::new(broken.to_string())).ok(), Some(ExitCode::from(141)));
        assert_eq!(stdout_failure_exit(Box::new(broken)).ok(), Some(ExitCode::from(141)));
        let full = "failed printing to stdout: No space left on device (os error 28)";
        assert_eq!(stdout_failure_exit(Box::new(full)).ok(), Some(ExitCode::from(2)));
        assert_eq!(stdout_failure(&full).as_deref(), Some("No space left on device (os error 28)"));
        for other in ["index out of bounds", "failed printing to stderr: Broken pipe", "Broken pipe"] {
            let back = stdout_failure_exit(Box::new(other)).expect_err("not a failed stdout");
            assert_eq!(back.downcast_ref::<&str>(), Some(&other));
        }
        assert!(stdout_failure_exit(Box::new(7_u32)).is_err(), "a payload that is not a message");
    }
}
