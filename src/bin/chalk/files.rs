//! What every command shares: failures and their exit codes (`[cli.exit]`), reading the user's
//! files, and writing ours without losing theirs (`[cli.outputs.safety]`).

use std::io::{IsTerminal, Read};
use std::path::Path;
use std::process::ExitCode;

use chalk::RunError;
use chalk::geom::HullError;
use chalk::model::{Reading, Scene, SceneErrors, ValidScene};
use chalk::trace;

/// `[cli.exit]` exit code of a negative verdict (compare and check commands).
pub const EXIT_VERDICT: u8 = 1;
/// `[cli.exit]` exit code of bad input or usage.
pub const EXIT_INPUT: u8 = 2;
/// `[cli.exit]` exit code of a run that stopped on a non-finite value.
pub const EXIT_NON_FINITE: u8 = 3;
/// `[cli.exit]` exit status when stdout is closed before the output is all written (`chalk
/// hull-compare | head`): the reader has what it wanted, so no message, and the status a shell
/// gives a program ended by SIGPIPE.
pub const EXIT_BROKEN_PIPE: u8 = 141;
/// `[cli.exit]` exit status of `chalk conformance` ended by Ctrl-C, SIGTERM or SIGHUP (what a
/// shell reports for a program ended by SIGINT), after it ended the runs still going.
pub const EXIT_INTERRUPTED: u8 = 130;

/// `[cli.exit]` write to stdout with `write`, then flush, stopping at the first error: a reader
/// that went away is [`EXIT_BROKEN_PIPE`], quietly; any other failure (a full disk) is named.
pub fn to_stdout(write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>) -> Outcome {
    use std::io::Write;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    write(&mut out).and_then(|()| out.flush()).map_err(|e| stdout_failed(e.kind() == std::io::ErrorKind::BrokenPipe, e))
}

/// `[cli.exit]` the failure of a stdout that could not be written, the one mapping both
/// [`to_stdout`] and a failed `print!` (the panic `main` catches) use: a reader that went away
/// (`broken_pipe`) is [`EXIT_BROKEN_PIPE`], quietly; anything else is exit 2, naming `error`.
pub fn stdout_failed(broken_pipe: bool, error: impl std::fmt::Display) -> Failure {
    if broken_pipe { Failure::quiet(EXIT_BROKEN_PIPE) } else { Failure::input(format!("cannot write to stdout: {error}")) }
}

/// A command that did not succeed: what to print on stderr (each line after `chalk: `) and the
/// exit code.
#[derive(Debug)]
pub struct Failure {
    /// Exit code ([`EXIT_VERDICT`], [`EXIT_INPUT`], [`EXIT_NON_FINITE`], [`EXIT_BROKEN_PIPE`]).
    pub code: u8,
    /// The lines to print.
    pub lines: Vec<String>,
}

impl Failure {
    /// Bad input or usage: exit 2.
    pub fn input(msg: impl std::fmt::Display) -> Failure {
        Failure { code: EXIT_INPUT, lines: vec![msg.to_string()] }
    }

    /// A negative verdict: exit 1 (the verdict itself was printed already, or is `msg`).
    pub fn verdict(lines: Vec<String>) -> Failure {
        Failure { code: EXIT_VERDICT, lines }
    }

    /// A silent failure with this code (the output already says what happened).
    pub fn quiet(code: u8) -> Failure {
        Failure { code, lines: Vec::new() }
    }

    /// Print the lines and give the exit code.
    pub fn report(self) -> ExitCode {
        ExitCode::from(self.report_code())
    }

    /// Print the lines and give the exit code as a number.
    pub fn report_code(self) -> u8 {
        for l in &self.lines {
            eprintln!("chalk: {l}");
        }
        self.code
    }
}

/// The exit code a library error maps to, by its variant (`[cli.exit]`).
pub trait ExitStatus {
    /// The code.
    fn exit_code(&self) -> u8;
}

impl ExitStatus for SceneErrors {
    fn exit_code(&self) -> u8 {
        EXIT_INPUT
    }
}

impl ExitStatus for RunError {
    fn exit_code(&self) -> u8 {
        match self {
            RunError::Start(_) | RunError::Unreachable(_) => EXIT_INPUT,
        }
    }
}

impl ExitStatus for HullError {
    fn exit_code(&self) -> u8 {
        match self {
            // the float kernel decided inconsistently: a verdict on the kernel, not bad input
            HullError::Inconsistent { .. } => EXIT_VERDICT,
            _ => EXIT_INPUT,
        }
    }
}

/// A library error as a failure, with its context in front of the message.
pub fn failure<E: ExitStatus + std::fmt::Display>(context: &str, e: &E) -> Failure {
    let text = e.to_string();
    let lines = text.lines().map(|l| if context.is_empty() { l.to_string() } else { format!("{context}: {l}") }).collect();
    Failure { code: e.exit_code(), lines }
}

/// What a command returns: success, or a failure to report.
pub type Outcome = Result<(), Failure>;

/// Read a file (or stdin for `-`) as UTF-8 text.
pub fn read_text(path: &Path) -> Result<String, Failure> {
    let mut bytes = Vec::new();
    if path == Path::new("-") {
        std::io::stdin().read_to_end(&mut bytes).map_err(|e| Failure::input(format!("stdin: cannot read: {e}")))?;
    } else {
        bytes = std::fs::read(path).map_err(|e| Failure::input(format!("{}: cannot read: {e}", path.display())))?;
    }
    String::from_utf8(bytes).map_err(|_| Failure::input(format!("{}: not UTF-8 text", shown(path))))
}

/// A path as messages show it (`stdin` for `-`).
pub fn shown(path: &Path) -> String {
    if path == Path::new("-") { "stdin".into() } else { path.display().to_string() }
}

/// The scene at `path`, or the built-in scene (`[scene.builtin]`).
pub fn load_scene(path: Option<&Path>) -> Result<ValidScene, Failure> {
    let Some(path) = path else { return Ok(chalk::write::builtin()) };
    let text = read_text(path)?;
    Scene::from_toml_str(&text).map_err(|e| failure(&path.display().to_string(), &e))
}

/// How reports name the scene at `path`: its path, or "the built-in scene" (`[scene.builtin]`).
pub fn scene_name(path: Option<&Path>) -> String {
    path.map_or("the built-in scene".to_string(), |p| p.display().to_string())
}

/// The scene at `path` (or the default) with `--reading` applied.
pub fn load_scene_in(path: Option<&Path>, reading: Option<ReadingArg>) -> Result<ValidScene, Failure> {
    let s = load_scene(path)?;
    Ok(match reading {
        Some(r) => s.with_reading(r.reading()),
        None => s,
    })
}

/// A trace file, decoded.
pub fn read_trace(path: &Path) -> Result<trace::Decoded, Failure> {
    let text = read_text(path)?;
    trace::decode(&text).map_err(|e| Failure::input(format!("{}: {e}", path.display())))
}

/// `--reading`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ReadingArg {
    /// The paper's words.
    Literal,
    /// The physical fixes of spec/errata.md.
    Physical,
    /// The wear model beside the paper (spec/wear.md).
    Wear,
}

impl ReadingArg {
    /// The library's reading.
    pub fn reading(self) -> Reading {
        match self {
            ReadingArg::Literal => Reading::Literal,
            ReadingArg::Physical => Reading::Physical,
            ReadingArg::Wear => Reading::Wear,
        }
    }
}

/// Write `bytes` to `dir/name` through a temporary file and a rename, so a reader never sees a
/// half-written file and a failed run leaves the previous file intact.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Outcome {
    let tmp = dir.join(format!(".{name}.partial"));
    std::fs::write(&tmp, bytes).map_err(|e| Failure::input(format!("cannot write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, dir.join(name)).map_err(|e| Failure::input(format!("cannot write {}: {e}", dir.join(name).display())))
}

/// Refuse `dir/name` when it holds a file that `is_ours` does not recognise (a report of ours
/// carries a marker), so a report command never replaces the user's file: `[cli.outputs.safety]`.
pub fn refuse_foreign(dir: &Path, name: &str, is_ours: impl Fn(&str) -> bool, what: &str) -> Outcome {
    let p = dir.join(name);
    match std::fs::read_to_string(&p) {
        Ok(old) if is_ours(&old) => Ok(()),
        Err(_) if !p.exists() => Ok(()),
        _ => Err(Failure::input(format!("{}: exists and is not {what}; pick another --out", p.display()))),
    }
}

/// Create a report directory.
pub fn create_dir(dir: &Path) -> Outcome {
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("--out {}: cannot create: {e}", dir.display())))
}

/// `[cli.progress]` a progress bar of `len` items on stderr when it is a terminal (hidden otherwise).
pub fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    // a hidden bar still counts, so that `finish_progress` can check the count
    let target =
        if std::io::stderr().is_terminal() { indicatif::ProgressDrawTarget::stderr() } else { indicatif::ProgressDrawTarget::hidden() };
    let b = indicatif::ProgressBar::with_draw_target(Some(len), target);
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what} ({{eta}} left)"))
            .expect("template")
            .progress_chars("=> "),
    );
    b
}

/// Clear a finished [`progress_bar`]. Debug builds (the tests') check that it counted exactly the
/// items its length promised: a length that disagrees with the work shows a wrong bar and a
/// wrong time left.
pub fn finish_progress(pb: indicatif::ProgressBar) {
    debug_assert_eq!(Some(pb.position()), pb.length(), "a progress bar's length is the number of items it counts");
    pb.finish_and_clear();
}

/// What the binary's unit tests share: a directory of a test's own, and a script standing in for
/// a `chalk` build.
#[cfg(test)]
pub mod scratch {
    use std::path::{Path, PathBuf};

    /// A fresh, empty directory for the test `name` under the system's temporary directory
    /// (named with this process's id, so two test runs do not share it).
    pub fn fresh(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("chalk-unit-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("a scratch directory");
        d
    }

    /// An executable `sh` script `dir/name` running `body`, to run where a build's path goes.
    #[cfg(unix)]
    pub fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
        use std::os::unix::fs::PermissionsExt;
        let exe = dir.join(name);
        std::fs::write(&exe, format!("#!/bin/sh\n{body}\n")).expect("a script");
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).expect("an executable script");
        exe
    }

    /// A [`script`] that runs `body` only when given exactly the arguments `args` (joined by
    /// spaces); given others, it names them on stderr and exits 7.
    #[cfg(unix)]
    pub fn script_given(dir: &Path, name: &str, args: &str, body: &str) -> PathBuf {
        script(dir, name, &format!("[ \"$*\" = \"{args}\" ] || {{ echo \"wrong arguments: $*\" >&2; exit 7; }}\n{body}"))
    }
}
