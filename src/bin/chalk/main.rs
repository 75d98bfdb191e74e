//! The `chalk` command line: the only place that touches files, the terminal and the clock. It
//! uses the library's public API only.
//!
//! Exit codes (`[cli.exit]`): 0 success; 1 a negative verdict (compare and check commands);
//! 2 bad input or usage; 3 the simulation produced a non-finite value and stopped.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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

use files::EXIT_BROKEN_PIPE;

/// Whether a panic's message is the standard library's for printing to a stdout whose reader
/// went away.
fn is_broken_pipe(payload: &(dyn std::any::Any + Send)) -> bool {
    let msg = payload.downcast_ref::<String>().map(String::as_str).or_else(|| payload.downcast_ref::<&str>().copied());
    msg.is_some_and(|m| m.starts_with("failed printing to stdout") && m.contains("Broken pipe"))
}

/// A panic hook that says nothing for a broken stdout (`main` then exits with
/// [`EXIT_BROKEN_PIPE`], after the unwinding has cleaned up, e.g. conformance's work directory)
/// and reports every other panic as the default hook does.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !is_broken_pipe(info.payload()) {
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
    quiet_on_broken_pipe();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { files::EXIT_INPUT } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| dispatch(cli.command))) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(f)) => f.report(),
        Err(payload) => broken_pipe_exit(payload).unwrap_or_else(|p| std::panic::resume_unwind(p)),
    }
}

/// A panic's exit: [`EXIT_BROKEN_PIPE`] for a broken stdout; any other panic is handed back,
/// to go on unwinding.
fn broken_pipe_exit(payload: Box<dyn std::any::Any + Send>) -> Result<ExitCode, Box<dyn std::any::Any + Send>> {
    if is_broken_pipe(payload.as_ref()) { Ok(ExitCode::from(EXIT_BROKEN_PIPE)) } else { Err(payload) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[cli.exit]` a broken stdout's panic exits with 141, whether its message is a `String` or
    /// a `&str`; any other panic, even one about stdout, goes on unwinding with its payload.
    #[test]
    fn only_a_broken_stdout_exits_quietly() {
        let broken = "failed printing to stdout: Broken pipe (os error 32)";
        assert_eq!(broken_pipe_exit(Box::new(broken.to_string())).ok(), Some(ExitCode::from(141)));
        assert_eq!(broken_pipe_exit(Box::new(broken)).ok(), Some(ExitCode::from(141)));
        for other in ["index out of bounds", "failed printing to stdout: Permission denied", "Broken pipe"] {
            let back = broken_pipe_exit(Box::new(other)).expect_err("not a broken pipe");
            assert_eq!(back.downcast_ref::<&str>(), Some(&other));
        }
        assert!(broken_pipe_exit(Box::new(7_u32)).is_err(), "a payload that is not a message");
    }
}
