//! Running the oracle's independent jobs at once (`[conformance.impl]`: `--jobs`): the rows of a
//! conformance check, the steps of a teacher-forced row, the candidates of a shrink. The one
//! place in the library that starts threads (scoped: every one has ended when [`par_map`]
//! returns); the model and the simulation never do, so a result never depends on them.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `[conformance.impl]` `f` on every item, on at most `jobs` threads, the results in the items'
/// order. One job, or one item, runs on the calling thread. A panic in `f` ends the call with a
/// panic once the other threads have ended.
pub(super) fn par_map<T: Sync, R: Send>(jobs: usize, items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    /// `[conformance.impl]` `--jobs` of more than one runs items at the same time: item 0 waits
    /// for item 1 to start, which one thread taking the items in turn could never give (it
    /// would wait the full 30 s); one job, or one item, runs on the calling thread. Results keep
    /// the items' order.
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
            rx.lock().unwrap().recv_timeout(core::time::Duration::from_secs(30)).map_or(-1, |()| 0)
        });
        assert_eq!(out, [0, 10], "item 0 saw item 1 start (0), or timed out (-1)");
    }
}
