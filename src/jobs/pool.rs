//! The compute pool: a fixed number of slots for CPU-bound work, shared by the workers'
//! trial processing and recomputes and by the stateless model endpoints that compute
//! (`/fit`, `/inverse-dynamics`), so that however many requests arrive, at most that many
//! computations run at once and the async threads stay free to answer (`/healthz` too).
//!
//! A computation holds its slot on its blocking thread, not in the future that waits for
//! it, so a slot is given back only when the computation has really stopped (a request
//! given up cancels its computation, which then stops within an iteration: see
//! [`crate::model::cancel`]). Workers wait for a slot as long as it takes; a request
//! waits at most [`REQUEST_WAIT`] and is then answered 503 with `Retry-After`. Slots are
//! handed out first come, first served, so a request waits behind at most the
//! computations already waiting, not behind a whole queue of jobs.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::Semaphore;
use tokio::task::JoinError;

/// The longest a request waits for a free slot before it is answered 503.
pub const REQUEST_WAIT: Duration = Duration::from_secs(1);

/// The `Retry-After` of a request that found every slot busy, seconds.
pub const BUSY_RETRY_AFTER_S: u64 = 1;

/// The slots (see the module doc).
#[derive(Debug)]
pub struct ComputePool {
    slots: Arc<Semaphore>,
    size: usize,
}

/// Every slot stayed busy for [`REQUEST_WAIT`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("every compute slot ({slots}) is busy; retry in {BUSY_RETRY_AFTER_S} s")]
pub struct Busy {
    pub slots: usize,
}

impl ComputePool {
    /// A pool of `size` slots (at least one).
    pub fn new(size: usize) -> ComputePool {
        let size = size.max(1);
        ComputePool {
            slots: Arc::new(Semaphore::new(size)),
            size,
        }
    }

    /// One slot per core: the work is CPU-bound, so more at once only adds memory.
    pub fn default_size() -> usize {
        std::thread::available_parallelism().map_or(2, |n| n.get())
    }

    pub fn size(&self) -> usize {
        self.size
    }

    /// Slots free now.
    pub fn free(&self) -> usize {
        self.slots.available_permits()
    }

    /// Run `f` on a blocking thread once a slot is free, however long that takes (the
    /// workers).
    pub async fn run<T, F>(&self, f: F) -> Result<T, JoinError>
    where
        F: FnOnce() -> T + Send + 'static,
        T: Send + 'static,
    {
        let slot = self
            .slots
            .clone()
            .acquire_owned()
            .await
            .expect("the pool's semaphore is never closed");
        tokio::task::spawn_blocking(move || {
            let _slot = slot;
            f()
        })
        .await
    }

    /// Run `f` as [`Self::run`] does, waiting at most `wait` for a slot (a request).
    pub async fn run_within<T, F>(&self, wait: Duration, f: F) -> Result<Result<T, JoinError>, Busy>
    where
        F: FnOnce() -> T + Send + 'static,
        T: Send + 'static,
    {
        let slot = tokio::time::timeout(wait, self.slots.clone().acquire_owned())
            .await
            .map_err(|_| Busy { slots: self.size })?
            .expect("the pool's semaphore is never closed");
        Ok(tokio::task::spawn_blocking(move || {
            let _slot = slot;
            f()
        })
        .await)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_full_pool_refuses_a_request_after_its_wait_and_a_slot_returns_when_the_work_ends() {
        let pool = Arc::new(ComputePool::new(1));
        let (started_tx, started_rx) = tokio::sync::oneshot::channel();
        let (release_tx, release_rx) = std::sync::mpsc::channel::<()>();
        let busy = {
            let pool = pool.clone();
            tokio::spawn(async move {
                pool.run(move || {
                    let _ = started_tx.send(());
                    let _ = release_rx.recv();
                })
                .await
            })
        };
        started_rx.await.expect("the first computation started");
        assert_eq!(pool.free(), 0);
        let refused = pool.run_within(Duration::from_millis(50), || 1).await;
        assert_eq!(refused.err(), Some(Busy { slots: 1 }));
        release_tx.send(()).expect("release");
        busy.await.expect("joined").expect("ran");
        assert_eq!(
            pool.run_within(Duration::from_secs(5), || 2)
                .await
                .expect("a slot")
                .expect("ran"),
            2
        );
    }
}
