//! Running an outside implementation (`[conformance.impl]`): one process per scene file, in a
//! process group of its own, with a timeout; what an interrupt ends (those groups, and this
//! build's own commands) and removes (the work directory the scene files go to); and the
//! implementation under test as the library's `Implementation`: a scene text written to a file
//! of the work directory, the command run on it.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, mpsc};
use std::time::{Duration, Instant};

use chalk::verify::conformance::{Implementation, RunFailure};

use crate::files::Failure;

/// `[conformance.impl]` the implementation under test, `--impl CMD`: each run writes the scene
/// text to a new file of the work directory and runs CMD on it ([`run_cmd`]).
pub struct Process<'w> {
    /// `--impl`, split on whitespace (not empty).
    pub cmd: Vec<String>,
    /// Where the scene files go.
    pub work: &'w WorkDir,
    /// `--batch`: it reads batch files (`[conformance.batch]`), their later starts as changes
    /// (`Some(true)`) or whole (`Some(false)`).
    pub batch: Option<bool>,
}

impl Implementation for Process<'_> {
    fn run(&self, scene_text: &str, limit: Duration) -> Result<String, RunFailure> {
        let path = self.work.scene_file(scene_text).map_err(RunFailure::NoRun)?;
        run_cmd(&self.cmd, &path, limit)
    }

    fn reads_batches(&self) -> bool {
        self.batch.is_some()
    }

    fn batch_changes(&self) -> bool {
        self.batch != Some(false)
    }
}

/// `$TMPDIR/chalk-conformance-` and a random name, created exclusively and readable by this
/// user only (`[cli.outputs.safety]`: no one can plant it or a link in it first): the scene
/// files handed to the implementation and the outputs of this build's own commands. Removed
/// when dropped, however the command ends.
pub struct WorkDir {
    path: PathBuf,
    serial: AtomicUsize,
}

impl WorkDir {
    /// Create it (an interrupt removes it too: [`end_runs_on_interrupt`]).
    pub fn create() -> Result<WorkDir, Failure> {
        let mut builder = std::fs::DirBuilder::new();
        #[cfg(unix)]
        std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
        loop {
            let path = std::env::temp_dir().join(format!("chalk-conformance-{}", crate::files::random_suffix()));
            // created and listed under one lock, so an interrupt removes it whenever it comes
            let mut l = live();
            match builder.create(&path) {
                Ok(()) => {
                    l.dirs.push(path.clone());
                    return Ok(WorkDir { path, serial: AtomicUsize::new(0) });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Failure::input(format!("cannot create {}: {e}", path.display()))),
            }
        }
    }

    /// A path inside it.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }

    /// A number no other caller gets (for file names).
    pub fn serial(&self) -> usize {
        self.serial.fetch_add(1, Ordering::Relaxed) + 1
    }

    /// Write `text` to a new scene file and return its path.
    pub fn scene_file(&self, text: &str) -> Result<PathBuf, String> {
        let p = self.join(format!("scene-{}.toml", self.serial()));
        let written = std::fs::OpenOptions::new().write(true).create_new(true).open(&p).and_then(|mut f| f.write_all(text.as_bytes()));
        written.map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        Ok(p)
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let mut l = live();
        l.dirs.retain(|d| d != &self.path);
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// `[conformance.impl]` what an interrupt must end and remove: the process groups of the runs
/// still going (the implementation's and this build's own commands; each group's id is its
/// leader's pid) and the work directories.
struct Live {
    /// An interrupt came: start no more runs.
    stopping: bool,
    /// Every run has ended (the rows, a `--random` scene's shrinking): `shrunk/` and the
    /// reports are being written, an interrupt is too late to stop them.
    reporting: bool,
    /// Groups of the runs going.
    groups: Vec<u32>,
    /// Work directories not yet removed.
    dirs: Vec<PathBuf>,
}

static LIVE: Mutex<Live> = Mutex::new(Live { stopping: false, reporting: false, groups: Vec::new(), dirs: Vec::new() });

fn live() -> MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// `[conformance.impl]` `[cli.exit]` on Ctrl-C (SIGINT), SIGTERM or SIGHUP while runs go, end
/// every run still going with its process group (which is not the terminal's, so Ctrl-C alone
/// would not reach it), start no more, remove the work directory, say so and exit 130, with no
/// report written. Once [`runs_done`], an interrupt is ignored: `shrunk/` and the reports are being written
/// (each through a rename), and the command ends as they say.
pub fn end_runs_on_interrupt() {
    // the handler runs on a thread of its own, so it may lock; nothing in it may panic (a
    // panic would end that thread, and with it every later interrupt)
    let _ = ctrlc::set_handler(|| {
        let mut l = live();
        if l.reporting {
            return;
        }
        l.stopping = true;
        for &g in &l.groups {
            kill_group_id(g);
        }
        end_escaped_but(&[]);
        crate::files::remove_listed();
        for d in &l.dirs {
            let _ = std::fs::remove_dir_all(d);
        }
        let ended = l.groups.len();
        let _ = writeln!(std::io::stderr(), "chalk: interrupted: {ended} running processes ended, no report written");
        std::process::exit(i32::from(crate::files::EXIT_INTERRUPTED));
    });
}

/// `[conformance.impl]` every run has ended (the rows, and a `--random` scene's shrinking):
/// from here an interrupt no longer ends the command ([`end_runs_on_interrupt`]), so what it
/// writes next (`shrunk/`, the reports) is written whole. Called again, it does nothing more.
pub fn runs_done() {
    live().reporting = true;
}

/// Whether [`runs_done`] was called: an interrupt is ignored from then on.
#[cfg(test)]
pub fn interrupts_ignored() -> bool {
    live().reporting
}

/// The unit tests that touch the global list of runs (by running a command) or its flags hold
/// this lock, so that none sees another's entries (`cargo test` runs them as threads of one
/// process); it starts them from no interrupt and no reporting, as a command starts.
#[cfg(test)]
pub fn global_state_for_test() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    let guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let mut l = live();
    (l.stopping, l.reporting) = (false, false);
    guard
}

/// Start `command` in a process group of its own and list the group for an interrupt, under
/// one lock, so an interrupt ends every run it did not stop from starting. Err(None): an
/// interrupt came, nothing started.
fn start_listed(command: &mut Command) -> Result<Child, Option<std::io::Error>> {
    let mut l = live();
    if l.stopping {
        return Err(None);
    }
    let c = in_own_group(command).spawn().map_err(Some)?;
    l.groups.push(c.id());
    Ok(c)
}

/// Take a run's group off the list (one entry: should its id come back for a later run, that
/// run's entry stays).
fn unlist(id: u32) {
    let mut l = live();
    if let Some(k) = l.groups.iter().position(|&g| g == id) {
        l.groups.swap_remove(k);
    }
}

/// Run one of this build's own commands (a self-check row's `chalk trace`, `hull`, `run`) to its
/// end, stdin empty, stdout and stderr captured, listed as [`run_cmd`] lists the
/// implementation's runs so that an interrupt ends it too.
pub fn run_own(command: &mut Command) -> std::io::Result<std::process::Output> {
    command.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let child = start_listed(command).map_err(|e| e.unwrap_or_else(|| std::io::Error::other("interrupted")))?;
    let id = child.id();
    let out = child.wait_with_output();
    unlist(id);
    out
}

/// Start the implementation in a process group of its own (`[conformance.impl]`), so that a
/// timeout ends it together with everything it started (a wrapper script's children).
fn in_own_group(command: &mut Command) -> &mut Command {
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(command, 0);
    command
}

/// End the implementation and every process of its group, then reap it. The group's id is
/// the child's pid (`process_group(0)`); the child is not reaped yet, so the id is still its.
fn kill_group(child: &mut Child) {
    kill_group_id(child.id());
    let _ = child.kill();
    let _ = child.wait();
}

/// Send SIGKILL to the process group `id` (`killpg`; an id that is no group's is an error,
/// ignored).
fn kill_group_id(id: u32) {
    #[cfg(unix)]
    if let Ok(g) = i32::try_from(id) {
        let _ = nix::sys::signal::killpg(nix::unistd::Pid::from_raw(g), nix::sys::signal::Signal::SIGKILL);
    }
    #[cfg(not(unix))]
    let _ = id;
}

/// `[conformance.impl]` the most bytes of a run's stdout the harness keeps: 256 MiB, over a
/// thousand times the longest trace of the suite (the long-run scene's, 187 kB; a batch of a
/// million ids prints one record a start), so only a flood reaches it. A run that prints more
/// is ended with its group and is an ERROR showing its first bytes.
pub const MAX_STDOUT_BYTES: usize = 256 << 20;

/// `[conformance.impl]` the most bytes of a run's stderr the harness keeps: 1 MiB (a row quotes
/// its last three lines; a refusal is a line or two).
pub const MAX_STDERR_BYTES: usize = 1 << 20;

/// How often, at most, the harness looks again for a run's end, its pipes' ends and processes
/// that escaped its group (ms): the first looks come sooner (from 1 ms, doubling).
const POLL_MAX_MS: u64 = 20;

/// What a reader thread kept of a pipe.
struct Kept {
    /// 0 stdout, 1 stderr.
    which: usize,
    bytes: Vec<u8>,
    /// It printed more than its cap: the group was ended.
    flooded: bool,
}

/// `[conformance.impl]` read a pipe on a thread of its own (so a full stderr cannot block
/// stdout), keeping at most `cap` bytes: past them the run's group `group` is ended and the
/// reading stops. What was kept goes to `done`.
fn read_capped(mut pipe: impl Read + Send + 'static, which: usize, cap: usize, group: u32, done: mpsc::Sender<Kept>) {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut flooded = false;
        loop {
            match pipe.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) if bytes.len() + n > cap => {
                    bytes.extend_from_slice(&buf[..cap - bytes.len()]);
                    flooded = true;
                    kill_group_id(group);
                    break;
                }
                Ok(n) => bytes.extend_from_slice(&buf[..n]),
            }
        }
        let _ = done.send(Kept { which, bytes, flooded });
    });
}

/// Run `cmd` with `scene` as its last argument, within `timeout`: its stdout after exit 0, or
/// how it failed.
pub fn run_cmd(cmd: &[String], scene: &Path, timeout: Duration) -> Result<String, RunFailure> {
    let mut command = Command::new(&cmd[0]);
    command.args(&cmd[1..]).arg(scene).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = match start_listed(&mut command) {
        Ok(c) => c,
        Err(None) => return Err(RunFailure::NoRun("interrupted".to_string())),
        Err(Some(e)) => return Err(RunFailure::NoRun(format!("cannot start {:?}: {e}", cmd[0]))),
    };
    let status = wait_within(&mut child, cmd, Instant::now() + timeout, timeout);
    unlist(child.id());
    end_escaped();
    status
}

/// `[conformance.impl]` the rest of [`run_cmd`]: the run ends when its process exits (its group
/// is then ended, whatever it left running), when it floods a pipe, or at `deadline`, whatever
/// its children do: a child holding a pipe open, or one that left the group for a session of
/// its own (found as the harness's orphan, [`end_escaped`]), does not hold the row past it.
fn wait_within(child: &mut Child, cmd: &[String], deadline: Instant, limit: Duration) -> Result<String, RunFailure> {
    let (tx, rx) = mpsc::channel();
    read_capped(child.stdout.take().expect("piped"), 0, MAX_STDOUT_BYTES, child.id(), tx.clone());
    read_capped(child.stderr.take().expect("piped"), 1, MAX_STDERR_BYTES, child.id(), tx);
    if !exited_by(child, deadline) {
        kill_group(child);
        return Err(RunFailure::Timeout { limit });
    }
    kill_group_id(child.id());
    let status = match child.wait() {
        Ok(s) => s,
        Err(e) => return Err(RunFailure::NoRun(format!("waiting for {:?}: {e}", cmd[0]))),
    };
    let mut kept: [Option<Kept>; 2] = [None, None];
    let mut wait_ms = 1;
    while kept.iter().any(Option::is_none) {
        let now = Instant::now();
        if now >= deadline {
            return Err(RunFailure::Timeout { limit });
        }
        match rx.recv_timeout((deadline - now).min(Duration::from_millis(wait_ms))) {
            Ok(k) => {
                let which = k.which;
                kept[which] = Some(k);
            }
            Err(mpsc::RecvTimeoutError::Timeout) => end_escaped(),
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        wait_ms = (wait_ms * 2).min(POLL_MAX_MS);
    }
    let [out, err] = kept.map(|k| k.unwrap_or(Kept { which: 0, bytes: Vec::new(), flooded: false }));
    for (k, name, cap) in [(&out, "stdout", MAX_STDOUT_BYTES), (&err, "stderr", MAX_STDERR_BYTES)] {
        if k.flooded {
            let head = String::from_utf8_lossy(&k.bytes[..k.bytes.len().min(FLOOD_HEAD_BYTES)]).into_owned();
            return Err(RunFailure::Flood { stream: name.to_string(), limit: cap, head });
        }
    }
    let stdout = String::from_utf8_lossy(&out.bytes).into_owned();
    let stderr = String::from_utf8_lossy(&err.bytes).into_owned();
    if status.success() { Ok(stdout) } else { Err(RunFailure::Exit { code: status.code(), stderr }) }
}

/// The first bytes of a flood a row shows.
const FLOOD_HEAD_BYTES: usize = 200;

/// Whether `child` exited before `deadline`, looked at without reaping it (so its pid, its
/// group's id, stays its own until [`kill_group_id`] has ended the group).
fn exited_by(child: &mut Child, deadline: Instant) -> bool {
    let mut wait_ms = 1;
    loop {
        if exited_unreaped(child) {
            return true;
        }
        let now = Instant::now();
        if now >= deadline {
            return false;
        }
        std::thread::sleep((deadline - now).min(Duration::from_millis(wait_ms)));
        wait_ms = (wait_ms * 2).min(POLL_MAX_MS);
    }
}

/// Whether the child has exited, without reaping it (`waitid` with `WNOWAIT`).
#[cfg(unix)]
fn exited_unreaped(child: &Child) -> bool {
    use nix::sys::wait::{Id, WaitPidFlag, WaitStatus, waitid};
    let pid = nix::unistd::Pid::from_raw(i32::try_from(child.id()).unwrap_or(i32::MAX));
    match waitid(Id::Pid(pid), WaitPidFlag::WEXITED | WaitPidFlag::WNOWAIT | WaitPidFlag::WNOHANG) {
        Ok(WaitStatus::StillAlive) => false,
        Ok(_) | Err(_) => true,
    }
}

#[cfg(not(unix))]
fn exited_unreaped(child: &mut Child) -> bool {
    matches!(child.try_wait(), Ok(Some(_)) | Err(_))
}

/// `[conformance.impl]` make the harness its descendants' reaper (Linux:
/// `prctl(PR_SET_CHILD_SUBREAPER)`): a process of a run that left its group for a session of
/// its own, once its parent is gone, becomes the harness's child, where [`end_escaped`] finds it.
pub fn become_subreaper() {
    #[cfg(target_os = "linux")]
    let _ = nix::sys::prctl::set_child_subreaper(true);
}

/// `[conformance.impl]` end and reap every child of the harness that is not the leader of a run
/// going (`live`, the groups listed) nor in one of their groups: what a run left behind in a
/// session of its own (a daemon), re-parented to the harness ([`become_subreaper`]). Read from
/// `/proc` (Linux; elsewhere nothing is found). The list of runs stays locked throughout, as
/// [`start_listed`] holds it from a run's start to its listing: a run another thread starts
/// meanwhile is never taken for an escaped process (killed, and reaped from under its waiter).
pub fn end_escaped() {
    let l = live();
    end_escaped_but(&l.groups);
}

/// [`end_escaped`] with the list of runs `going` (its caller holds the lock on it).
fn end_escaped_but(going: &[u32]) {
    #[cfg(target_os = "linux")]
    for (pid, pgrp) in children_of(std::process::id()) {
        if going.contains(&pid) || going.contains(&pgrp) {
            continue;
        }
        let p = nix::unistd::Pid::from_raw(pid as i32);
        let _ = nix::sys::signal::kill(p, nix::sys::signal::Signal::SIGKILL);
        let _ = nix::sys::wait::waitpid(p, None);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = going;
}

/// The children of `parent` (pid and process group), from `/proc/PID/stat` (the fields after
/// the command's closing parenthesis: state, ppid, pgrp).
#[cfg(target_os = "linux")]
fn children_of(parent: u32) -> Vec<(u32, u32)> {
    let Ok(dir) = std::fs::read_dir("/proc") else { return Vec::new() };
    let mut out = Vec::new();
    for e in dir.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()) else { continue };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else { continue };
        let Some((_, rest)) = stat.rsplit_once(')') else { continue };
        let f: Vec<&str> = rest.split_whitespace().collect();
        if let (Some(Ok(ppid)), Some(Ok(pgrp))) = (f.get(1).map(|x| x.parse::<u32>()), f.get(2).map(|x| x.parse::<u32>()))
            && ppid == parent
        {
            out.push((pid, pgrp));
        }
    }
    out
}

/// `--jobs` by default: the machine's cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[conformance.impl]` how a run of the implementation ends, as the library judges it: exit 0
    /// gives its stdout; another status its code and its whole stderr; a signal no code; a
    /// command that does not exist cannot start. The scene's path is its last argument.
    #[cfg(unix)]
    #[test]
    fn a_runs_end_is_its_stdout_or_a_typed_failure() {
        let _g = global_state_for_test();
        let sh = |s: &str| vec!["sh".to_string(), "-c".to_string(), s.to_string(), "sh".to_string()];
        let run = |s: &str| run_cmd(&sh(s), Path::new("scene.toml"), Duration::from_secs(30));
        assert_eq!(run("echo \"got $1\""), Ok("got scene.toml\n".to_string()));
        assert_eq!(run("echo a >&2; echo b >&2; exit 3"), Err(RunFailure::Exit { code: Some(3), stderr: "a\nb\n".to_string() }));
        assert_eq!(run("kill -s KILL $$"), Err(RunFailure::Exit { code: None, stderr: String::new() }));
        let missing = run_cmd(&["/no/such/implementation".to_string()], Path::new("scene.toml"), Duration::from_secs(30));
        assert!(
            matches!(&missing, Err(RunFailure::NoRun(m)) if m.starts_with("cannot start \"/no/such/implementation\": ")),
            "{missing:?}"
        );
    }

    /// `[conformance.impl]` runs on several threads at once (`--jobs`) never end each other: the
    /// search for escaped processes after one run ends does not take another thread's run,
    /// started a moment before, for one (it used to kill it and reap it from under its waiter:
    /// "waiting for ...: No child processes").
    #[cfg(unix)]
    #[test]
    fn runs_on_several_threads_do_not_end_each_other() {
        let _g = global_state_for_test();
        let cmd = vec!["sh".to_string(), "-c".to_string(), "exit 0".to_string(), "sh".to_string()];
        let threads: Vec<_> = (0..4)
            .map(|_| {
                let cmd = cmd.clone();
                std::thread::spawn(move || {
                    (0..40)
                        .map(|_| run_cmd(&cmd, Path::new("scene.toml"), Duration::from_secs(30)))
                        .filter(Result::is_err)
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for t in threads {
            let failed = t.join().unwrap();
            assert!(failed.is_empty(), "{failed:?}");
        }
    }

    /// `[conformance.impl]` once every run has ended, an interrupt is ignored, so the reports are
    /// all written and the command ends as they say: here the handler is installed in this
    /// test binary, the runs declared done and SIGINT raised, and the binary lives on (the
    /// handler would end it with 130).
    #[cfg(unix)]
    #[test]
    fn an_interrupt_after_the_rows_is_ignored() {
        let _g = global_state_for_test();
        end_runs_on_interrupt();
        runs_done();
        nix::sys::signal::raise(nix::sys::signal::Signal::SIGINT).unwrap();
        std::thread::sleep(Duration::from_secs(1));
        assert!(live().reporting, "still here, still reporting");
    }

    /// `[conformance.impl]` a run's process group is listed for an interrupt while the run goes,
    /// and not after it ended, by itself or out of time; a work directory while it exists; once
    /// an interrupt came, no run starts. (Under [`global_state_for_test`], since other tests
    /// run commands too.)
    #[cfg(unix)]
    #[test]
    fn runs_and_work_directories_are_listed_while_they_last() {
        let _g = global_state_for_test();
        let cmd = |s: &str| vec!["sh".to_string(), "-c".to_string(), s.to_string()];
        let run = std::thread::spawn(move || run_cmd(&cmd("sleep 0.5"), Path::new("scene.toml"), Duration::from_secs(30)));
        let t = std::time::Instant::now();
        while live().groups.is_empty() && t.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert_eq!(live().groups.len(), 1, "listed while it runs");
        assert!(run.join().unwrap().is_ok());
        assert!(live().groups.is_empty(), "still listed after it ended");
        let limit = Duration::from_millis(100);
        assert_eq!(run_cmd(&cmd("sleep 5"), Path::new("scene.toml"), limit), Err(RunFailure::Timeout { limit }));
        assert!(live().groups.is_empty(), "still listed after its timeout");
        let w = WorkDir::create().unwrap();
        assert_eq!(live().dirs, std::slice::from_ref(&w.path));
        drop(w);
        assert!(live().dirs.is_empty());
        // after an interrupt no run starts
        live().stopping = true;
        let r = run_cmd(&cmd("exit 0"), Path::new("scene.toml"), Duration::from_secs(30));
        live().stopping = false;
        assert_eq!(r, Err(RunFailure::NoRun("interrupted".to_string())));
    }
}
