//! The worker pool of every experiment: rayon's work stealing, one job at a time per thread.
use crate::error::{Error, Result};

/// Runs `work` on each job on a pool of `threads` threads; stops starting jobs after an error
/// and returns one. Every job writes its own files, so the order they run in changes no byte of
/// the output.
pub(crate) fn parallel<T: Send>(
    jobs: Vec<T>,
    threads: usize,
    work: impl Fn(T) -> Result<()> + Sync,
) -> Result<()> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::stopped(format!("cannot start {threads} worker threads: {e}")))?;
    pool.install(|| jobs.into_par_iter().with_max_len(1).try_for_each(&work))
}
