//! `--jobs N`: the worker threads of the commands that run independent simulations at once
//! (`run`, `sweep`, `tune-sync`, `commission`, `demo`). Every run builds its plant and its
//! random signals from its own seed, so results do not depend on the thread count.

use anyhow::{Context, bail};

/// Most threads `--jobs` may ask for.
pub const MAX_JOBS: usize = 1024;

/// The `--jobs` flag, shared by the commands that take it.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct JobsArg {
    /// Worker threads (default: every core; at most 1024). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

impl JobsArg {
    /// The number of threads: `--jobs` checked, or every core.
    pub fn count(&self) -> anyhow::Result<usize> {
        resolve(self.jobs)
    }

    /// A thread pool of [`JobsArg::count`] threads.
    pub fn pool(&self) -> anyhow::Result<rayon::ThreadPool> {
        pool(self.count()?)
    }
}

/// `jobs` checked (1 ..= [`MAX_JOBS`]); None: every core.
pub fn resolve(jobs: Option<usize>) -> anyhow::Result<usize> {
    match jobs {
        Some(0) => bail!("--jobs must be at least 1"),
        Some(j) if j > MAX_JOBS => bail!("--jobs {j} is above the limit of {MAX_JOBS}"),
        Some(j) => Ok(j),
        None => Ok(std::thread::available_parallelism().map_or(1, |p| p.get())),
    }
}

/// A local thread pool of `jobs` threads (the commands run their procedure inside
/// `pool.install`).
pub fn pool(jobs: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")
}
