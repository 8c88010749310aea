//! An ordered parallel map: the one work queue of the project (evaluation episodes,
//! expert benchmarks, demonstration recording).
//!
//! Contract of [`map`]: `f` is called once per item, on at most `jobs` worker threads
//! (at least one), in no particular order; the results come back in input order. So a
//! caller whose `f` is deterministic per item gets the same output for every `jobs`.

use rayon::prelude::*;

/// Maps `f` over `items` on `jobs` worker threads; results in input order.
pub fn map<T: Sync, R: Send>(jobs: usize, items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let jobs = jobs.max(1);
    if jobs == 1 || items.len() <= 1 {
        return items.iter().map(f).collect();
    }
    match rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.min(items.len()))
        .thread_name(|i| format!("nsvla-worker-{i}"))
        .build()
    {
        Ok(pool) => pool.install(|| items.par_iter().with_max_len(1).map(&f).collect()),
        // No threads to be had: the same result, sequentially.
        Err(_) => items.iter().map(f).collect(),
    }
}

/// The number of worker threads to use by default: the cores available to this process.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_input_order_for_every_worker_count() {
        let items: Vec<u64> = (0..97).collect();
        let want: Vec<u64> = items.iter().map(|x| x * x).collect();
        for jobs in [0, 1, 2, 3, 8, 200] {
            assert_eq!(map(jobs, &items, |x| x * x), want, "jobs = {jobs}");
        }
    }

    #[test]
    fn every_item_is_mapped_exactly_once() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let calls = AtomicUsize::new(0);
        let items = vec![(); 50];
        map(4, &items, |_| calls.fetch_add(1, Ordering::SeqCst));
        assert_eq!(calls.load(Ordering::SeqCst), 50);
    }
}
