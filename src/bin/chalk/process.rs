//! Running an outside implementation (`[conformance.impl]`): one process per scene file, in a
//! process group of its own, with a timeout; the work directory the scene files go to; and a
//! small pool that runs independent jobs on `--jobs` threads, results in input order.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use wait_timeout::ChildExt;

use crate::files::Failure;

/// `$TMPDIR/chalk-conformance-PID`: the scene files handed to the implementation and the
/// outputs of this build's own commands. Removed when dropped, however the command ends.
pub struct WorkDir {
    path: PathBuf,
    serial: AtomicUsize,
}

impl WorkDir {
    /// Create it.
    pub fn create() -> Result<WorkDir, Failure> {
        let path = std::env::temp_dir().join(format!("chalk-conformance-{}", std::process::id()));
        std::fs::create_dir_all(&path).map_err(|e| Failure::input(format!("cannot create {}: {e}", path.display())))?;
        Ok(WorkDir { path, serial: AtomicUsize::new(0) })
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
        std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        Ok(p)
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// How one run of the implementation ended.
pub enum Ran {
    /// Exit status 0 and its stdout.
    Ok(String),
    /// Non-zero exit: code (None if killed by a signal) and stderr.
    Failed(Option<i32>, String),
    /// Could not start.
    NoStart(String),
    /// Out of time.
    Timeout,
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
    #[cfg(unix)]
    {
        let group = format!("-{}", child.id());
        let quiet = |c: &mut Command| c.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null()).status();
        // POSIX kill: a negative id after `--` is a process group; the shell's builtin where
        // there is no kill(1) (dash's takes `-s KILL --`, not `-KILL --`)
        if quiet(Command::new("kill").args(["-s", "KILL", "--", &group])).is_err() {
            let _ = quiet(Command::new("sh").args(["-c", &format!("kill -s KILL -- {group}")]));
        }
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// A pipe read to its end on a thread of its own (so a full stderr cannot block stdout).
fn read_all(mut pipe: impl Read + Send + 'static) -> JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = pipe.read_to_end(&mut s);
        s
    })
}

/// Run `cmd` with `scene` as its last argument, within `timeout`.
pub fn run_cmd(cmd: &[String], scene: &Path, timeout: Duration) -> Ran {
    let mut command = Command::new(&cmd[0]);
    command.args(&cmd[1..]).arg(scene).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = match in_own_group(&mut command).spawn() {
        Ok(c) => c,
        Err(e) => return Ran::NoStart(format!("cannot start {:?}: {e}", cmd[0])),
    };
    let t_out = read_all(child.stdout.take().expect("piped"));
    let t_err = read_all(child.stderr.take().expect("piped"));
    let status = match child.wait_timeout(timeout) {
        Ok(Some(s)) => s,
        Ok(None) => {
            kill_group(&mut child);
            return Ran::Timeout;
        }
        Err(e) => {
            kill_group(&mut child);
            return Ran::NoStart(format!("waiting for {:?}: {e}", cmd[0]));
        }
    };
    let stdout = String::from_utf8_lossy(&t_out.join().unwrap_or_default()).into_owned();
    let stderr = String::from_utf8_lossy(&t_err.join().unwrap_or_default()).into_owned();
    if status.success() { Ran::Ok(stdout) } else { Ran::Failed(status.code(), stderr) }
}

/// The last three lines of an output, joined.
pub fn tail(s: &str) -> String {
    let t: Vec<&str> = s.lines().rev().take(3).collect();
    t.into_iter().rev().collect::<Vec<_>>().join(" / ")
}

/// `--jobs`: `f` on every item, on at most `jobs` threads, results in the items' order.
pub fn par_map<T: Sync, R: Send>(jobs: usize, items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    if jobs <= 1 || items.len() <= 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(items.len()) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    out.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                }
            });
        }
    });
    out.into_inner().unwrap_or_else(|e| e.into_inner()).into_iter().map(|r| r.expect("every item ran")).collect()
}

/// `--jobs` by default: the machine's cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    /// `--jobs` of more than one runs items at the same time: item 0 waits for item 1 to start,
    /// which one thread taking the items in turn could never give (it would wait the full 30 s);
    /// one job, or one item, runs on the calling thread. Results keep the items' order.
    #[test]
    fn par_map_runs_items_at_once_with_jobs_and_in_order() {
        let here = std::thread::current().id();
        let on = |jobs: usize, items: &[u32]| par_map(jobs, items, |&i| (i * 2, std::thread::current().id() == here));
        assert_eq!(on(1, &[1, 2, 3]), [(2, true), (4, true), (6, true)]);
        assert_eq!(on(4, &[5]), [(10, true)]);
        assert!(on(3, &[1, 2, 3]).iter().all(|&(_, main)| !main), "several items run on the workers");
        let (tx, rx) = mpsc::channel::<()>();
        let (tx, rx) = (Mutex::new(tx), Mutex::new(rx));
        let out = par_map(2, &[0, 1], |&i| {
            if i == 1 {
                tx.lock().unwrap().send(()).unwrap();
                return 10;
            }
            rx.lock().unwrap().recv_timeout(Duration::from_secs(30)).map_or(-1, |()| 0)
        });
        assert_eq!(out, [0, 10], "item 0 saw item 1 start (0), or timed out (-1)");
    }
}
