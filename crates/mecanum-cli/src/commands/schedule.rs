//! Longest-first scheduling of independent runs on the thread pool.
//!
//! `rayon`'s `par_iter` splits a list into halves, so which runs share a
//! thread depends on their order in the list, not on their length. Here
//! every thread takes the next run from one list sorted by estimated cost,
//! longest first (list scheduling), so a long run never starts last while
//! the other threads sit idle. The results come back in the jobs' order.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs `run` on every job on the current rayon pool, the costliest first
/// by `cost`; returns the results in the order of `jobs`. `done` is called
/// after each job (e.g. to advance a progress bar).
pub fn longest_first<J: Sync, R: Send>(
    jobs: &[J],
    cost: impl Fn(&J) -> f64,
    run: impl Fn(&J) -> R + Sync,
    done: impl Fn() + Sync,
) -> Vec<R> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    let costs: Vec<f64> = jobs.iter().map(&cost).collect();
    // Stable, so jobs of equal cost keep their order; NaN costs go last.
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]));
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let workers = rayon::current_num_threads().min(jobs.len()).max(1);
    rayon::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|_| {
                loop {
                    let taken = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&index) = order.get(taken) else {
                        break;
                    };
                    let result = run(&jobs[index]);
                    *slots[index].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
                    done();
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|slot| {
            slot.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every job ran")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_keep_the_jobs_order_and_runs_start_longest_first() {
        let jobs = [3.0, 10.0, 1.0, 7.0, 7.5];
        let started = Mutex::new(Vec::new());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let count = AtomicUsize::new(0);
        let results = pool.install(|| {
            longest_first(
                &jobs,
                |&c| c,
                |&c| {
                    started.lock().unwrap().push(c);
                    c * 2.0
                },
                || {
                    count.fetch_add(1, Ordering::Relaxed);
                },
            )
        });
        assert_eq!(results, vec![6.0, 20.0, 2.0, 14.0, 15.0]);
        assert_eq!(
            started.into_inner().unwrap(),
            vec![10.0, 7.5, 7.0, 3.0, 1.0]
        );
        assert_eq!(count.into_inner(), jobs.len());
    }

    #[test]
    fn every_job_runs_once_on_several_threads() {
        let jobs: Vec<u64> = (0..50).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let results = pool.install(|| longest_first(&jobs, |&j| (j % 7) as f64, |&j| j * j, || ()));
        assert_eq!(results, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
        let empty: Vec<u64> = Vec::new();
        assert!(longest_first(&empty, |_| 1.0, |&j| j, || ()).is_empty());
    }
}
