//! Work split into numbered parts, done on several threads and taken in
//! order: the same results, in the same order, whatever the thread count.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Runs `work(k)` for k in 0..parts on `threads` threads, each taking the
/// next part when it finishes one, and gives each result to `take` on the
/// calling thread in order of k. Once `take` returns an error no part is
/// started any more, and that error is returned.
pub(super) fn in_order<R: Send, E>(
    threads: usize,
    parts: usize,
    work: impl Fn(usize) -> R + Sync,
    mut take: impl FnMut(R) -> Result<(), E>,
) -> Result<(), E> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (sender, results) = mpsc::channel::<(usize, R)>();
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, parts.max(1)) {
            let sender = sender.clone();
            let (next, stop, work) = (&next, &stop, &work);
            s.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= parts || sender.send((k, work(k))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(sender);
        // Results that came early wait here for those before them.
        let mut early = BTreeMap::new();
        let mut due = 0;
        for (k, r) in results.iter() {
            early.insert(k, r);
            while let Some(r) = early.remove(&due) {
                due += 1;
                if let Err(e) = take(r) {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_are_taken_in_order_on_any_thread_count() {
        for threads in [1, 2, 5] {
            let mut seen = Vec::new();
            let r: Result<(), ()> = in_order(
                threads,
                40,
                |k| {
                    // Later parts finish first.
                    std::thread::sleep(std::time::Duration::from_micros(((40 - k) * 50) as u64));
                    k
                },
                |k| {
                    seen.push(k);
                    Ok(())
                },
            );
            assert!(r.is_ok());
            assert_eq!(seen, (0..40).collect::<Vec<_>>(), "{threads} threads");
        }
    }

    #[test]
    fn the_first_error_in_order_stops_the_work() {
        let started = AtomicUsize::new(0);
        let r = in_order(
            2,
            1000,
            |k| {
                started.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(std::time::Duration::from_micros(200));
                k
            },
            |k| if k == 3 || k == 7 { Err(k) } else { Ok(()) },
        );
        assert_eq!(r, Err(3));
        let n = started.load(Ordering::Relaxed);
        assert!(n < 100, "{n} parts started after the error");
    }
}
