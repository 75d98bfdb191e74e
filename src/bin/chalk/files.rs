//! What every command shares: failures and their exit codes (`[cli.exit]`), reading the user's
//! files, and writing ours without losing theirs (`[cli.outputs.safety]`).

use std::io::{BufRead, IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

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

/// `[scene.format]` the most bytes of a text file read whole (a scene, a batch of starts, a mesh,
/// an SVG): 256 MiB, far above any of the suite's (a batch of a million ids is about 10 MB), so
/// a file with no end (`/dev/zero`) is refused instead of filling the memory.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Read a file (or stdin for `-`) as UTF-8 text, at most [`MAX_TEXT_BYTES`].
pub fn read_text(path: &Path) -> Result<String, Failure> {
    let mut bytes = Vec::new();
    let mut input = open_input(path)?.take(MAX_TEXT_BYTES + 1);
    input.read_to_end(&mut bytes).map_err(|e| Failure::input(format!("{}: cannot read: {e}", shown(path))))?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(Failure::input(format!("{}: longer than {MAX_TEXT_BYTES} bytes: not a file chalk reads whole", shown(path))));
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

/// A file's lines, each read with a bound on its length (`[trace.format]`, `[cli.hull]`): a line
/// longer than `max` bytes, one that is not UTF-8, or a read that fails is an error naming the
/// line (1-based), and ends the lines. A `\n` or `\r\n` line end is taken off.
pub struct BoundedLines<R> {
    reader: R,
    line: usize,
    max: usize,
    done: bool,
}

impl<R: BufRead> BoundedLines<R> {
    /// The lines of `reader`, none longer than `max` bytes.
    pub fn new(reader: R, max: usize) -> BoundedLines<R> {
        BoundedLines { reader, line: 0, max, done: false }
    }
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    /// A line, or (line number, what is wrong).
    type Item = Result<String, (usize, String)>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        self.line += 1;
        let mut buf = Vec::new();
        let limit = u64::try_from(self.max).unwrap_or(u64::MAX).saturating_add(2);
        let got = (&mut self.reader).take(limit).read_until(b'\n', &mut buf);
        let fail = |s: &mut Self, m: String| {
            s.done = true;
            Some(Err((s.line, m)))
        };
        match got {
            Ok(0) => {
                self.done = true;
                None
            }
            Err(e) => fail(self, format!("cannot read: {e}")),
            Ok(_) => {
                let ends = buf.last() == Some(&b'\n');
                if ends {
                    buf.pop();
                    if buf.last() == Some(&b'\r') {
                        buf.pop();
                    }
                }
                if buf.len() > self.max || (!ends && buf.len() as u64 >= limit) {
                    return fail(self, format!("longer than {} bytes: not a line this file can hold", self.max));
                }
                match String::from_utf8(buf) {
                    Ok(t) => Some(Ok(t)),
                    Err(_) => fail(self, "not UTF-8 text".to_string()),
                }
            }
        }
    }
}

/// Open a file (stdin for `-`) for reading, buffered.
pub fn open_input(path: &Path) -> Result<Box<dyn BufRead>, Failure> {
    if path == Path::new("-") {
        return Ok(Box::new(std::io::BufReader::new(std::io::stdin())));
    }
    let f = std::fs::File::open(path).map_err(|e| Failure::input(format!("{}: cannot read: {e}", path.display())))?;
    Ok(Box::new(std::io::BufReader::with_capacity(1 << 16, f)))
}

/// A trace file's lines, each at most [`trace::MAX_LINE_BYTES`], as `trace::read` takes them.
pub type TraceLines = std::iter::Map<BoundedLines<Box<dyn BufRead>>, ToTraceError>;

/// A line of [`BoundedLines`] as `trace::read` takes it.
pub type ToTraceError = fn(Result<String, (usize, String)>) -> Result<String, trace::TraceError>;

/// `[trace.format]` a trace file read as a stream (`trace::read`): its header and its records one
/// at a time, so a trace of any length is read in the memory of one record.
pub fn stream_trace(path: &Path) -> Result<(trace::Header, trace::Records<TraceLines>), Failure> {
    fn as_trace_error(r: Result<String, (usize, String)>) -> Result<String, trace::TraceError> {
        r.map_err(|(line, message)| trace::TraceError::Line { line, message })
    }
    let convert: ToTraceError = as_trace_error;
    let lines: TraceLines = BoundedLines::new(open_input(path)?, trace::MAX_LINE_BYTES).map(convert);
    trace::read(lines).map_err(|e| trace_failure(path, &e))
}

/// A trace that cannot be read, as a failure naming the file (and the line).
pub fn trace_failure(path: &Path, e: &trace::TraceError) -> Failure {
    Failure::input(format!("{}: {e}", shown(path)))
}

/// A trace file, decoded (read as [`stream_trace`] does, the records kept).
pub fn read_trace(path: &Path) -> Result<trace::Decoded, Failure> {
    let (header, records) = stream_trace(path)?;
    let records = records.collect::<Result<Vec<_>, _>>().map_err(|e| trace_failure(path, &e))?;
    Ok(trace::Decoded { header, records })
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

/// `[cli.outputs.safety]` an unpredictable name for a temporary file or directory of ours: the
/// standard library's `RandomState` (keyed from the system's random source) hashing a counter
/// and this process's id, as 16 hex digits.
pub fn random_suffix() -> String {
    use std::hash::{BuildHasher, Hasher};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    format!("{:016x}", h.finish())
}

/// How many names [`TempFile::create`] tries before it gives up (each a fresh random name: a
/// clash means someone is planting names, or the directory is full of ours).
const NAME_TRIES: usize = 16;

/// `[cli.outputs.safety]` a temporary file of ours: created exclusively (`create_new`, so never
/// through a symbolic link or over anything) under an unpredictable name in the directory its
/// file goes to, listed for an interrupt ([`end_on_interrupt`]), renamed into place by
/// [`TempFile::persist`], and removed when dropped unpersisted (a failed write, an error, a
/// panic's unwinding).
pub struct TempFile {
    path: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl TempFile {
    /// A new temporary file in `dir`.
    pub fn create(dir: &Path) -> Result<TempFile, Failure> {
        let mut last = None;
        for _ in 0..NAME_TRIES {
            let path = dir.join(format!(".chalk-tmp-{}", random_suffix()));
            let mut l = cleanup();
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(f) => {
                    l.paths.push(path.clone());
                    return Ok(TempFile { path, out: Some(std::io::BufWriter::with_capacity(1 << 16, f)) });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(Failure::input(format!("cannot write in {}: {e}", dir.display()))),
            }
        }
        Err(Failure::input(format!("cannot write in {}: no free temporary name ({:?})", dir.display(), last)))
    }

    fn failed(&self, e: std::io::Error) -> Failure {
        Failure::input(format!("cannot write {}: {e}", self.path.display()))
    }

    /// Append bytes.
    pub fn write_all(&mut self, bytes: &[u8]) -> Outcome {
        let r = self.out.as_mut().expect("open until persisted").write_all(bytes);
        r.map_err(|e| self.failed(e))
    }

    /// Flush, sync and rename it to `target` (which, if it exists, is replaced whole: a
    /// symbolic link there is replaced, never followed).
    pub fn persist(mut self, target: &Path) -> Outcome {
        let out = self.out.take().expect("open until persisted");
        let f = out.into_inner().map_err(|e| self.failed(e.into_error()))?;
        f.sync_all().map_err(|e| self.failed(e))?;
        drop(f);
        std::fs::rename(&self.path, target).map_err(|e| Failure::input(format!("cannot write {}: {e}", target.display())))?;
        unlist(&self.path);
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.path);
            unlist(&self.path);
        }
    }
}

/// `[cli.outputs.safety]` write `bytes` to `dir/name` through a [`TempFile`] and a rename, so a
/// reader never sees a half-written file, a failed write leaves the previous file whole, and
/// nothing is written through a link planted at either name.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> Outcome {
    let mut t = TempFile::create(dir)?;
    t.write_all(bytes)?;
    t.persist(&dir.join(name))
}

/// `[cli.outputs.safety]` the most bytes read of an existing output to find chalk's marker in it
/// (a page's generator line, a report's manifest hash, all in their first few hundred bytes):
/// a huge file there (`/dev/zero` behind a name) is never read whole.
pub const MARKER_PREFIX_BYTES: u64 = 64 * 1024;

/// `[cli.outputs.safety]` what stands at an output's path: nothing, a regular file, or
/// something chalk never writes over (a directory, a FIFO, a device, a socket, a symbolic
/// link), as an error naming it and `flag`.
pub fn output_target(path: &Path, flag: &str) -> Result<Option<std::fs::Metadata>, Failure> {
    let m = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Failure::input(format!("{flag} {}: cannot look at it: {e}", path.display()))),
    };
    let t = m.file_type();
    let what = if t.is_file() {
        return Ok(Some(m));
    } else if t.is_dir() {
        "a directory"
    } else if t.is_symlink() {
        "a symbolic link (chalk never writes through one)"
    } else {
        "not a regular file (a FIFO, a device or a socket)"
    };
    Err(Failure::input(format!("{flag} {}: exists and is {what}; pick another file", path.display())))
}

/// Refuse `dir/name` when it holds a file that `is_ours` does not recognise in its first
/// [`MARKER_PREFIX_BYTES`] (a report of ours carries a marker), or anything but a regular file,
/// so a report command never replaces the user's file: `[cli.outputs.safety]`.
pub fn refuse_foreign(dir: &Path, name: &str, is_ours: impl Fn(&str) -> bool, what: &str) -> Outcome {
    let p = dir.join(name);
    if output_target(&p, "-o")?.is_none() {
        return Ok(());
    }
    let mut head = Vec::new();
    let read = std::fs::File::open(&p).and_then(|f| f.take(MARKER_PREFIX_BYTES).read_to_end(&mut head));
    match read {
        Ok(_) if is_ours(&String::from_utf8_lossy(&head)) => Ok(()),
        _ => Err(Failure::input(format!("{}: exists and is not {what}; pick another --out", p.display()))),
    }
}

/// `[cli.outputs.safety]` the temporary files and staging directories of this process, removed
/// by an interrupt ([`end_on_interrupt`]); `committing` while a set is being moved into place.
struct Cleanup {
    paths: Vec<PathBuf>,
    committing: bool,
}

static CLEANUP: Mutex<Cleanup> = Mutex::new(Cleanup { paths: Vec::new(), committing: false });

fn cleanup() -> MutexGuard<'static, Cleanup> {
    CLEANUP.lock().unwrap_or_else(|e| e.into_inner())
}

/// List a staging directory for an interrupt to remove.
pub fn list_for_interrupt(path: &Path) {
    cleanup().paths.push(path.to_path_buf());
}

/// Take a path off the interrupt's list.
pub fn unlist(path: &Path) {
    cleanup().paths.retain(|p| p != path);
}

/// `[cli.outputs.safety]` remove every listed temporary file and staging directory (what an
/// interrupt does): no partial file is left. Returns false, removing nothing, while a set is
/// being committed (the commit is a few renames; the interrupt then waits for it).
pub fn remove_listed() -> bool {
    let mut l = cleanup();
    if l.committing {
        return false;
    }
    for p in l.paths.drain(..) {
        let _ = if p.is_dir() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
    }
    true
}

/// `[cli.outputs.safety]` mark a set's commit begun or ended (an interrupt waits for it).
pub fn set_committing(on: bool) {
    cleanup().committing = on;
}

/// `[cli.outputs.safety]` `[cli.exit]` on Ctrl-C (SIGINT), SIGTERM or SIGHUP during `chalk run`
/// or `chalk write`: remove the temporary files and the staging directory (the previous output
/// set stays whole), say so and exit 130. During a commit the interrupt waits for it.
pub fn end_on_interrupt() {
    let _ = ctrlc::set_handler(|| {
        while !remove_listed() {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let _ = writeln!(std::io::stderr(), "chalk: interrupted: no output written, the previous outputs left as they were");
        std::process::exit(i32::from(EXIT_INTERRUPTED));
    });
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
