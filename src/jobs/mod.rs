//! The persistent worker pool: N workers that claim jobs from the `jobs` table, run the
//! model off the async threads, and store what it produced.
//!
//! - Claiming is one SQL statement ([`db::jobs::claim`]); the queue lives in the database,
//!   so a restart or a crash loses nothing. At start, [`recover`] re-queues the jobs that a
//!   dead process left `running` (their attempts kept).
//! - The computation ([`crate::pipeline::process`]) runs on the compute pool's blocking
//!   threads ([`pool`], one slot per core by default, shared with the model endpoints of
//!   the API); each worker runs one job at a time.
//! - Results are encoded beside the computation and written in one short transaction
//!   after it, which also marks the job done and queues the breed's prediction recompute
//!   ([`db::results::store`]); no write transaction is held while computing.
//! - A job that failed for a transient reason (database busy, I/O) is retried with
//!   exponential backoff up to its `max_attempts`; a model failure (the trial cannot be
//!   processed: [`crate::pipeline::ProcessError`]) fails the job and its trial with the
//!   reason at once.
//! - [`WorkerPool::shutdown`] stops claiming, waits for running jobs up to a deadline, and
//!   puts the rest back in the queue.
//!
//! One file per job kind: [`trial`] (`process_trial`: a trial through the model, and the
//! reprocessing of trials another model version stored) and [`recompute`]
//! (`recompute_predictions`: the predictions and breed models after a change). This file
//! holds what every kind shares: the queue, the pool, claiming and the outcome records.
//!
//! `anyhow` is allowed here: a worker's errors end in a log line and a job row.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::db::Pool;
use crate::domain::JobKind;
use tokio::sync::{watch, Notify};
use tokio::task::JoinHandle;
use tracing::{error, info, warn, Instrument};

use crate::db;
use crate::db::jobs::Claimed;

pub mod pool;
mod recompute;
mod trial;

use recompute::recompute_job;
pub use recompute::{
    on_horse_changed, recompute_breeds, recompute_if_stale, recompute_scope, RECOMPUTE_CHUNK,
};
use trial::process_trial;
pub use trial::reprocess_stale_trials;

/// How the queue behaves; shared by the API (which fills it) and the workers.
#[derive(Debug, Clone, PartialEq)]
pub struct QueueConfig {
    /// Attempts a job gets before a transient failure becomes final.
    pub max_attempts: u32,
    /// Uploads are refused (503) while this many jobs are queued.
    pub queue_limit: u64,
    /// How often an idle worker looks for runnable jobs without being woken (retries
    /// become runnable by time, not by a wake-up).
    pub poll_interval: Duration,
    /// The first retry's delay; each further retry doubles it, up to [`Self::max_backoff`].
    pub retry_backoff: Duration,
    pub max_backoff: Duration,
    /// How long a running job stays its worker's without a heartbeat: a worker renews it every
    /// third of this while the job runs; a job whose lease ran out (its node was killed or cut
    /// off) goes back to the queue for any node (`db::jobs::Release`).
    pub lease: Duration,
    /// Computations at once, the workers' and the model endpoints' together ([`pool`]).
    pub compute_slots: usize,
}

impl Default for QueueConfig {
    fn default() -> Self {
        QueueConfig {
            max_attempts: 5,
            queue_limit: 10_000,
            poll_interval: Duration::from_millis(500),
            retry_backoff: Duration::from_secs(1),
            max_backoff: Duration::from_secs(60),
            lease: Duration::from_secs(30),
            compute_slots: pool::ComputePool::default_size(),
        }
    }
}

/// Counters of what the workers did since start (exported at `/metrics`).
#[derive(Debug, Default)]
pub struct Outcomes {
    pub done: AtomicU64,
    pub failed: AtomicU64,
    pub retried: AtomicU64,
    /// Jobs whose result was not stored because the worker no longer held them.
    pub lost: AtomicU64,
    /// Total time spent computing, µs, over `done + failed` jobs.
    pub compute_us: AtomicU64,
}

/// The queue's shared state: who this server instance is, how to wake idle workers, and
/// the counters.
#[derive(Debug)]
pub struct Queue {
    /// This server process's id, written to `jobs.claimed_by`.
    pub instance: String,
    pub config: QueueConfig,
    /// Wakes idle workers when a job is queued.
    notify: Notify,
    pub outcomes: Outcomes,
    /// The same for prediction recompute jobs (kept apart: `outcomes` counts trials).
    pub recompute_outcomes: Outcomes,
    /// Workers currently running their loop, and how many were started.
    alive: AtomicUsize,
    started: AtomicUsize,
    /// Started with no workers on purpose (`--workers 0`): this node serves HTTP only.
    http_only: std::sync::atomic::AtomicBool,
    /// The slots of CPU-bound work, shared by the workers and the API ([`pool`]).
    pub compute: pool::ComputePool,
}

impl Queue {
    pub fn new(config: QueueConfig) -> Arc<Queue> {
        Arc::new(Queue {
            instance: uuid::Uuid::new_v4().to_string(),
            notify: Notify::new(),
            outcomes: Outcomes::default(),
            recompute_outcomes: Outcomes::default(),
            alive: AtomicUsize::new(0),
            started: AtomicUsize::new(0),
            http_only: std::sync::atomic::AtomicBool::new(false),
            compute: pool::ComputePool::new(config.compute_slots),
            config,
        })
    }

    /// Tell idle workers that a job was queued.
    pub fn wake(&self) {
        self.notify.notify_waiters();
    }

    /// (alive, started) worker counts: the pool is healthy when they are equal and non-zero.
    pub fn workers(&self) -> (usize, usize) {
        (
            self.alive.load(Ordering::SeqCst),
            self.started.load(Ordering::SeqCst),
        )
    }

    /// Whether this node was started without workers on purpose (`--workers 0`).
    pub fn http_only(&self) -> bool {
        self.http_only.load(Ordering::SeqCst)
    }

    fn backoff(&self, attempts: i64) -> Duration {
        let exp = attempts.clamp(1, 20) as u32 - 1;
        self.config
            .retry_backoff
            .saturating_mul(1u32 << exp.min(16))
            .min(self.config.max_backoff)
    }
}

/// Put back in the queue what a dead process left running: the jobs whose lease ran out
/// (called at start, and then by every worker pool's sweeper). A job of a node that is still
/// alive keeps its lease and is left alone, so this is safe with several nodes; after a
/// `kill -9` and restart of a lone node, its jobs run again within `lease`.
/// Returns (re-queued, failed because their attempts were used up).
pub async fn recover(db: &Pool, lease: Duration) -> Result<(u64, u64), sqlx::Error> {
    let cutoff = time::OffsetDateTime::now_utc() - lease;
    db::jobs::release_running(
        db,
        db::jobs::Release::LeaseExpiredBefore(&db::timestamp(cutoff)),
    )
    .await
}

/// The running workers.
pub struct WorkerPool {
    handles: Vec<JoinHandle<()>>,
    sweeper: Option<JoinHandle<()>>,
    stop: watch::Sender<bool>,
    queue: Arc<Queue>,
    db: Pool,
}

/// What [`WorkerPool::shutdown`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShutdownReport {
    /// Workers that finished their job (or were idle) within the deadline.
    pub finished: usize,
    /// Jobs put back in the queue because they were still running at the deadline.
    pub requeued: u64,
}

impl WorkerPool {
    /// Start `workers` workers.
    pub fn start(db: Pool, queue: Arc<Queue>, workers: usize) -> WorkerPool {
        let (stop, stop_rx) = watch::channel(false);
        queue.http_only.store(workers == 0, Ordering::SeqCst);
        let handles = (0..workers)
            .map(|i| {
                queue.started.fetch_add(1, Ordering::SeqCst);
                queue.alive.fetch_add(1, Ordering::SeqCst);
                let (db, queue, stop_rx) = (db.clone(), queue.clone(), stop_rx.clone());
                tokio::spawn(
                    async move {
                        let _alive = AliveGuard(queue.clone());
                        worker_loop(&db, &queue, stop_rx).await;
                    }
                    .instrument(tracing::info_span!("worker", worker.index = i)),
                )
            })
            .collect::<Vec<_>>();
        // A node with workers also sweeps the jobs whose lease ran out.
        let sweeper = (workers > 0).then(|| {
            let (db, queue, stop_rx) = (db.clone(), queue.clone(), stop_rx.clone());
            tokio::spawn(
                async move { sweep_loop(&db, &queue, stop_rx).await }
                    .instrument(tracing::info_span!("lease_sweeper")),
            )
        });
        WorkerPool {
            handles,
            sweeper,
            stop,
            queue,
            db,
        }
    }

    /// Stop claiming; wait up to `grace` for running jobs to finish; put the jobs still
    /// running back in the queue (their attempts kept).
    pub async fn shutdown(self, grace: Duration) -> ShutdownReport {
        let _ = self.stop.send(true);
        let deadline = tokio::time::Instant::now() + grace;
        let mut finished = 0;
        let mut late = Vec::new();
        for mut h in self.handles {
            match tokio::time::timeout_at(deadline, &mut h).await {
                Ok(_) => finished += 1,
                Err(_) => late.push(h),
            }
        }
        let mine = db::jobs::Release::Instance(&self.queue.instance);
        let requeued = match db::jobs::release_running(&self.db, mine).await {
            Ok((requeued, _)) => requeued,
            Err(e) => {
                error!(error = %e, "could not put the running jobs back in the queue; the next start will");
                0
            }
        };
        for h in late {
            h.abort();
        }
        if let Some(s) = self.sweeper {
            s.abort();
        }
        ShutdownReport { finished, requeued }
    }
}

struct AliveGuard(Arc<Queue>);

impl Drop for AliveGuard {
    fn drop(&mut self) {
        self.0.alive.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Every half lease, put back the jobs whose lease ran out (a node died while running
/// them), and wake the workers if there were any.
async fn sweep_loop(db: &Pool, queue: &Queue, mut stop: watch::Receiver<bool>) {
    loop {
        tokio::select! {
            _ = tokio::time::sleep(queue.config.lease / 2) => {}
            _ = stop.changed() => return,
        }
        match recover(db, queue.config.lease).await {
            Ok((0, 0)) => {}
            Ok((requeued, failed)) => {
                warn!(requeued, failed, "jobs whose lease ran out (their node stopped) were re-queued, or failed when out of attempts");
                queue.wake();
            }
            Err(e) => {
                warn!(error = %e, "sweeping jobs whose lease ran out failed; trying again later")
            }
        }
    }
}

async fn worker_loop(db: &Pool, queue: &Queue, mut stop: watch::Receiver<bool>) {
    loop {
        if *stop.borrow() {
            return;
        }
        // Registered before looking, so a wake-up between "nothing to do" and the wait is not lost.
        let notified = queue.notify.notified();
        tokio::pin!(notified);
        notified.as_mut().enable();
        match run_one(db, queue).await {
            Ok(true) => continue,
            Ok(false) => {}
            Err(e) => error!(error = %e, "claiming a job failed"),
        }
        tokio::select! {
            _ = &mut notified => {}
            _ = tokio::time::sleep(queue.config.poll_interval) => {}
            _ = stop.changed() => {}
        }
    }
}

/// Claim and run one job; `false` when nothing was runnable. Tests use it (with
/// [`run_until_idle`]) to process the queue without a pool.
pub async fn run_one(db: &Pool, queue: &Queue) -> Result<bool, sqlx::Error> {
    let Some(job) = db::jobs::claim(db, &queue.instance).await? else {
        return Ok(false);
    };
    let span = tracing::info_span!("job", job.id = %job.id, job.kind = job.kind_name(), job.attempt = job.attempts);
    run_claimed(db, queue, &job).instrument(span).await;
    Ok(true)
}

/// Run jobs until none is runnable now; returns how many ran.
pub async fn run_until_idle(db: &Pool, queue: &Queue) -> Result<usize, sqlx::Error> {
    let mut n = 0;
    while run_one(db, queue).await? {
        n += 1;
    }
    Ok(n)
}

/// Why a job did not succeed.
pub(super) enum Failure {
    /// It may work later (database busy, I/O): retry.
    Transient(String),
    /// It cannot work: the reason, for the trial's `error`.
    Final(String),
}

async fn run_claimed(db: &Pool, queue: &Queue, job: &Claimed) {
    let worker = queue.instance.as_str();
    let work = async {
        match (&job.kind, &job.trial_id) {
            (Ok(JobKind::ProcessTrial), Some(trial_id)) => {
                process_trial(db, queue, job, trial_id).await
            }
            (Ok(JobKind::RecomputePredictions), _) => recompute_job(db, queue, job).await,
            (Ok(JobKind::ProcessTrial), None) => {
                Err(Failure::Final("this trial job names no trial".to_string()))
            }
            (Err(unknown), _) => Err(Failure::Final(format!(
                "this server cannot run jobs of kind `{}`",
                unknown.name
            ))),
        }
    };
    // The lease is renewed while the job runs (the work itself runs on blocking threads).
    tokio::pin!(work);
    let mut renew = tokio::time::interval(queue.config.lease / 3);
    renew.tick().await;
    let outcome = loop {
        tokio::select! {
            outcome = &mut work => break outcome,
            _ = renew.tick() => {
                if let Err(e) = db::jobs::heartbeat(db, &job.id, worker).await {
                    warn!(error = %e, "renewing the job's lease failed");
                }
            }
        }
    };
    let outcomes = if job.kind == Ok(JobKind::ProcessTrial) {
        &queue.outcomes
    } else {
        &queue.recompute_outcomes
    };
    let recorded = match outcome {
        // (a processed trial queued its breed's recompute when it was stored)
        Ok(true) => {
            outcomes.done.fetch_add(1, Ordering::Relaxed);
            info!("job done");
            return;
        }
        // Not held any more (released, or the trial deleted): nothing to record.
        Ok(false) => {
            outcomes.lost.fetch_add(1, Ordering::Relaxed);
            warn!("job result not stored: the job is no longer held by this worker (released, or its trial deleted)");
            return;
        }
        Err(Failure::Final(reason)) => {
            outcomes.failed.fetch_add(1, Ordering::Relaxed);
            info!(reason = %reason, "job failed");
            db::jobs::fail(db, job, worker, &reason).await
        }
        Err(Failure::Transient(e)) if job.attempts < job.max_attempts => {
            outcomes.retried.fetch_add(1, Ordering::Relaxed);
            let delay = queue.backoff(job.attempts);
            warn!(error = %e, retry_in_s = delay.as_secs_f64(), "job failed for a transient reason; retrying");
            let at = db::timestamp(time::OffsetDateTime::now_utc() + delay);
            let note = format!(
                "attempt {} of {} failed: {e}; retrying",
                job.attempts, job.max_attempts
            );
            db::jobs::retry_later(db, job, worker, &note, &at).await
        }
        Err(Failure::Transient(e)) => {
            outcomes.failed.fetch_add(1, Ordering::Relaxed);
            let reason = format!(
                "gave up after {} attempts; the last failed with: {e}",
                job.attempts
            );
            warn!(reason = %reason, "job failed");
            db::jobs::fail(db, job, worker, &reason).await
        }
    };
    if let Err(e) = recorded {
        // The job stays `running` in the table; the next start re-queues it.
        error!(error = %e, "could not record the job's outcome");
    }
}

pub(super) fn db_failure(what: &str, e: sqlx::Error) -> Failure {
    if db::is_transient(&e) {
        Failure::Transient(format!("{what}: {e}"))
    } else {
        error!(error = %e, "{what}");
        Failure::Final(format!("{what}: an internal database error (logged)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retries_back_off_exponentially_up_to_the_cap() {
        let q = Queue::new(QueueConfig::default());
        let s = |a| q.backoff(a).as_secs();
        assert_eq!([s(1), s(2), s(3), s(4)], [1, 2, 4, 8]);
        assert_eq!(s(7), 60);
        assert_eq!(s(1000), 60);
    }
}
