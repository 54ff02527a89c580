//! Independent jobs spread over the cores with scoped threads, only when they are big enough
//! that starting a thread (tens of µs) is small beside them. Every job computes exactly what
//! it would on one thread, so results never depend on the number of cores.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Samples a build stage needs before its jobs go to other cores. Chosen, not tuned: at this
/// size a stage's work is about a millisecond, against tens of µs to start a thread.
pub const PARALLEL_SAMPLES: usize = 20_000;

/// Cores this process may use, looked up once (the lookup reads cgroup files).
pub fn cores() -> usize {
    static CORES: OnceLock<usize> = OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// `[job(0), .., job(n - 1)]`. When `worth_it`, up to `cores()` threads (this one among them)
/// each take the next job no thread has taken, so list the biggest jobs first.
pub fn map_jobs<R: Send>(n: usize, worth_it: bool, job: impl Fn(usize) -> R + Sync) -> Vec<R> {
    let threads = if worth_it { cores().min(n) } else { 1 };
    if threads <= 1 {
        return (0..n).map(job).collect();
    }
    let next = AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                return done;
            }
            done.push((i, job(i)));
        }
    };
    let finished: Vec<Vec<(usize, R)>> = std::thread::scope(|scope| {
        let others: Vec<_> = (1..threads).map(|_| scope.spawn(work)).collect();
        let mut finished = vec![work()];
        // A job that panics is a bug; its panic goes on here rather than being hidden.
        finished.extend(others.into_iter().map(|t| t.join().unwrap()));
        finished
    });
    let mut slots: Vec<Option<R>> = (0..n).map(|_| None).collect();
    for (i, r) in finished.into_iter().flatten() {
        slots[i] = Some(r);
    }
    slots
        .into_iter()
        .map(|r| r.expect("every job index is taken exactly once"))
        .collect()
}

/// `(a(), b())`, with `b` on another thread when `worth_it` and there is a core for it.
pub fn join<A, B: Send>(
    worth_it: bool,
    a: impl FnOnce() -> A,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    if !worth_it || cores() < 2 {
        let first = a();
        return (first, b());
    }
    std::thread::scope(|scope| {
        let other = scope.spawn(b);
        let first = a();
        (first, other.join().unwrap())
    })
}

/// `[job(0), .., job(n - 1)]` for jobs whose work grows with `size(i)` (samples, say): spread
/// over the cores, biggest first, when they hold PARALLEL_SAMPLES in all.
pub fn map_by_size<R: Send>(
    n: usize,
    size: impl Fn(usize) -> usize,
    job: impl Fn(usize) -> R + Sync,
) -> Vec<R> {
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(size(i)));
    let worth_it = (0..n).map(&size).sum::<usize>() >= PARALLEL_SAMPLES;
    let mut slots: Vec<Option<R>> = (0..n).map(|_| None).collect();
    for (k, r) in map_jobs(n, worth_it, |k| job(order[k]))
        .into_iter()
        .enumerate()
    {
        slots[order[k]] = Some(r);
    }
    slots
        .into_iter()
        .map(|r| r.expect("order is a permutation"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_come_back_in_order_whether_or_not_threads_run() {
        for worth_it in [false, true] {
            for n in [0, 1, 2, 7] {
                let out = map_jobs(n, worth_it, |i| i * i);
                assert_eq!(out, (0..n).map(|i| i * i).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn join_gives_both_results_in_order() {
        for worth_it in [false, true] {
            assert_eq!(join(worth_it, || 1, || "two"), (1, "two"));
        }
    }

    #[test]
    fn every_job_runs_once() {
        let runs: Vec<AtomicUsize> = (0..50).map(|_| AtomicUsize::new(0)).collect();
        map_jobs(50, true, |i| runs[i].fetch_add(1, Ordering::Relaxed));
        assert!(runs.iter().all(|r| r.load(Ordering::Relaxed) == 1));
    }

    #[test]
    fn jobs_by_size_come_back_in_order_and_the_biggest_start_first() {
        // Below PARALLEL_SAMPLES in all, so on this thread: the start order is exact.
        let sizes = [3, 900, 3, 0, 900];
        let started = AtomicUsize::new(0);
        let out = map_by_size(
            5,
            |i| sizes[i],
            |i| (i, started.fetch_add(1, Ordering::SeqCst)),
        );
        assert_eq!(
            out.iter().map(|r| r.0).collect::<Vec<_>>(),
            vec![0, 1, 2, 3, 4]
        );
        assert_eq!(
            out.iter().map(|r| r.1).collect::<Vec<_>>(),
            vec![2, 0, 3, 4, 1]
        );
        // Above it, on the cores: the same results in the same order.
        let big = [30_000, 5, 30_000];
        let out = map_by_size(3, |i| big[i], |i| i * 10);
        assert_eq!(out, vec![0, 10, 20]);
    }
}
