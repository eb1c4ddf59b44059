//! The persistent worker pool: N workers that claim jobs from the `jobs` table, run the
//! model off the async threads, and store what it produced.
//!
//! - Claiming is one SQL statement ([`db::jobs::claim`]); the queue lives in the database,
//!   so a restart or a crash loses nothing. At start, [`recover`] re-queues the jobs that a
//!   dead process left `running` (their attempts kept).
//! - The computation ([`crate::pipeline::process`]) runs in `spawn_blocking`; each worker
//!   runs one job at a time, so at most N computations run at once.
//! - Results are written in one short transaction after the computation
//!   ([`db::results::store`]); no write transaction is held while computing.
//! - A job that failed for a transient reason (database busy, I/O) is retried with
//!   exponential backoff up to its `max_attempts`; a model failure (the trial cannot be
//!   processed: [`crate::pipeline::ProcessError`]) fails the job and its trial with the
//!   reason at once.
//! - [`WorkerPool::shutdown`] stops claiming, waits for running jobs up to a deadline, and
//!   puts the rest back in the queue.
//!
//! `anyhow` is allowed here (STYLE.md): a worker's errors end in a log line and a job row.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use sqlx::SqlitePool;
use tokio::sync::{watch, Notify};
use tokio::task::JoinHandle;
use tracing::{error, info, warn, Instrument};

use crate::db;
use crate::db::jobs::Claimed;
use crate::db::trials::{Format, Work};
use crate::ingest::{parse_csv, parse_json, IngestOptions};
use crate::model::back::BackModel;
use crate::pipeline::{process, ModelKind, ProcessOptions, TrialResult};

/// The job kind that runs one trial through the model.
pub const PROCESS_TRIAL: &str = "process_trial";
pub use crate::db::jobs::RECOMPUTE_PREDICTIONS;

/// Options stored with a trial that are not its metadata: how to read and model it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialOptions {
    /// Upload marker name → model landmark name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub marker_map: BTreeMap<String, String>,
    /// Back-model inputs; `None`: full when the trial has markers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ModelKind>,
    /// The back model (docs/model.md#weight-anchor); `None`: the default, anchored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub back_model: Option<BackModel>,
}

impl TrialOptions {
    pub fn ingest(&self) -> IngestOptions {
        IngestOptions {
            marker_map: self.marker_map.clone(),
        }
    }

    /// The processing options for a horse of `mass_kg` and `breed`.
    pub fn process(&self, mass_kg: f64, breed: &str) -> ProcessOptions {
        let mut opts = ProcessOptions::new(mass_kg);
        opts.breed = Some(breed.to_string());
        opts.model = self.model;
        opts.back_model = self.back_model.unwrap_or_default();
        opts
    }
}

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
}

impl Default for QueueConfig {
    fn default() -> Self {
        QueueConfig {
            max_attempts: 5,
            queue_limit: 10_000,
            poll_interval: Duration::from_millis(500),
            retry_backoff: Duration::from_secs(1),
            max_backoff: Duration::from_secs(60),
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
}

impl Queue {
    pub fn new(config: QueueConfig) -> Arc<Queue> {
        Arc::new(Queue {
            instance: uuid::Uuid::new_v4().to_string(),
            config,
            notify: Notify::new(),
            outcomes: Outcomes::default(),
            recompute_outcomes: Outcomes::default(),
            alive: AtomicUsize::new(0),
            started: AtomicUsize::new(0),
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

    fn backoff(&self, attempts: i64) -> Duration {
        let exp = attempts.clamp(1, 20) as u32 - 1;
        self.config
            .retry_backoff
            .saturating_mul(1u32 << exp.min(16))
            .min(self.config.max_backoff)
    }
}

/// Put back in the queue what a dead process left running (call once at start, before the
/// pool starts). Returns (re-queued, failed because their attempts were used up).
pub async fn recover(db: &SqlitePool) -> Result<(u64, u64), sqlx::Error> {
    db::jobs::release_running(db, None).await
}

/// Called when a horse's trials or record changed (a trial processed or reprocessed, a
/// horse added, edited or deleted), with the breed keys concerned (the old and the new
/// one when the breed changed): queue a recompute of each breed's predictions
/// ([`RECOMPUTE_PREDICTIONS`], deduplicated per breed) and wake a worker. A failure is
/// logged; the next change, or the next start, queues it again.
pub async fn on_horse_changed(db: &SqlitePool, queue: &Queue, breed_keys: &[String]) {
    match db::jobs::enqueue_recompute(db, breed_keys).await {
        Ok(n) if n > 0 => queue.wake(),
        Ok(_) => {}
        Err(e) => {
            warn!(breeds = ?breed_keys, error = %e, "could not queue the prediction recompute; the next change or start retries it")
        }
    }
}

/// At start: reprocess every trial whose stored result another model version made
/// ([`reprocess_stale_trials`]), and queue one recompute of every horse
/// ([`db::jobs::RECOMPUTE_ALL`]) when the stored predictions may be stale (made by another
/// model version, missing breed models, or a horse without a prediction while processed
/// trials exist). A recompute a stopped process left running is re-queued with the other
/// running jobs, so it needs no help. `true` when anything was stale.
pub async fn recompute_if_stale(db: &SqlitePool, queue: &Queue) -> Result<bool, sqlx::Error> {
    let trials = reprocess_stale_trials(db, queue).await?;
    if !db::predictions::stale(db, crate::model::MODEL_VERSION).await? {
        return Ok(trials > 0);
    }
    let n = db::jobs::enqueue_recompute(db, &[db::jobs::RECOMPUTE_ALL.to_string()]).await?;
    if n > 0 {
        queue.wake();
    }
    Ok(true)
}

/// Queue a reprocess of every trial whose stored result was made by another model version
/// (its fit, series and metrics would differ now); returns how many were queued. The old
/// result stays readable until the new one replaces it; the trial jobs run before the
/// prediction recompute, and each queues its breed's recompute when it is stored. Stops
/// early, leaving the rest for the next start, when the queue is full.
pub async fn reprocess_stale_trials(db: &SqlitePool, queue: &Queue) -> Result<usize, sqlx::Error> {
    let stale = db::results::stale_trials(db, crate::model::MODEL_VERSION).await?;
    let mut queued = 0;
    for id in &stale {
        match db::trials::requeue(db, id, queue.config.max_attempts, queue.config.queue_limit).await? {
            db::trials::Requeued::Queued { .. } => queued += 1,
            db::trials::Requeued::QueueFull => {
                warn!(left = stale.len() - queued, "the queue is full: the remaining stale trials are reprocessed at a later start");
                break;
            }
            db::trials::Requeued::AlreadyActive { .. } | db::trials::Requeued::NotFound => {}
        }
    }
    if queued > 0 {
        info!(trials = queued, model_version = crate::model::MODEL_VERSION, "trials stored by another model version are queued for reprocessing");
        queue.wake();
    }
    Ok(queued)
}

/// Which horses a recompute for `breed_keys` re-predicts: the breeds' own horses (every
/// horse when they include [`db::jobs::RECOMPUTE_ALL`]), and every horse whose prediction
/// draws on the whole population (its breed has no fitted horse, so it uses the
/// all-horses model, or it has no trial with joint forces and its breed has none, so its
/// template is every horse's trials). Those change whenever any breed does.
pub fn recompute_scope(
    breed_keys: &[String],
    population: &[crate::model::prediction::HorseData],
    models: &[crate::model::prediction::BreedModel],
) -> Vec<usize> {
    use crate::model::prediction::BreedModelSource;
    use crate::model::reference::breed_key as key_of;
    let every = breed_keys.iter().any(|k| k == db::jobs::RECOMPUTE_ALL);
    let breeds_with_jrfs: std::collections::HashSet<String> = population
        .iter()
        .filter(|h| h.trials.iter().any(|t| t.jrfs().is_some()))
        .map(|h| key_of(&h.breed))
        .collect();
    let global_model: std::collections::HashSet<&str> = models
        .iter()
        .filter(|m| m.source != BreedModelSource::Breed)
        .map(|m| m.breed_key.as_str())
        .collect();
    population
        .iter()
        .enumerate()
        .filter(|(_, h)| {
            let key = key_of(&h.breed);
            every
                || breed_keys.contains(&key)
                || (h.fitted_coefficients().is_none() && global_model.contains(key.as_str()))
                || (!breeds_with_jrfs.contains(&key))
        })
        .map(|(i, _)| i)
        .collect()
}

/// Horses whose predictions a recompute writes per transaction: memory stays bounded by
/// this many encoded predictions (about 25 kB each), and other writers (uploads) wait for
/// one chunk at most, not for the whole recompute.
pub const RECOMPUTE_CHUNK: usize = 256;

/// One chunk of a recompute, ready to store.
struct RecomputeChunk {
    scope: Vec<String>,
    rows: Vec<db::predictions::EncodedPrediction>,
    /// Every breed model, with the first chunk.
    models: Option<Vec<crate::model::prediction::BreedModel>>,
}

/// Recompute the predictions and symmetry of the horses [`recompute_scope`] names for
/// `breed_keys`, and every breed model, and store them. Returns how many horses were in
/// scope.
///
/// The population is read once, then computed on a blocking thread that hands over
/// [`RECOMPUTE_CHUNK`] horses at a time; each chunk is stored in its own short
/// transaction (the breed models with the first). So while a recompute runs, a reader can
/// see some horses predicted from the new population and some still from the one before,
/// each prediction complete in itself; when it ends, all are current. A recompute that
/// stops half-way (an error, a killed process) leaves its job to be run again, which
/// writes everything anew.
pub async fn recompute_breeds(db: &SqlitePool, breed_keys: &[String]) -> anyhow::Result<usize> {
    // One recompute at a time in this process: a read made before another worker's write
    // must not overwrite what that worker stored after reading more.
    static RECOMPUTE: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());
    let _serial = RECOMPUTE.lock().await;
    let population = db::predictions::population(db).await?;
    let keys = breed_keys.to_vec();
    // Room for one chunk ahead: the next is computed while the last is written.
    let (send, mut chunks) = tokio::sync::mpsc::channel::<anyhow::Result<RecomputeChunk>>(1);
    let compute = tokio::task::spawn_blocking(move || {
        use crate::model::prediction::{breed_models, predict_with, symmetry, Templates};
        let models = breed_models(&population);
        let scope = recompute_scope(&keys, &population, &models);
        let templates = Templates::new(&population);
        let parts: Vec<&[usize]> = if scope.is_empty() {
            vec![&[]]
        } else {
            scope.chunks(RECOMPUTE_CHUNK).collect()
        };
        for (n, part) in parts.into_iter().enumerate() {
            let rows = part
                .iter()
                .filter_map(|&i| {
                    let h = &population[i];
                    let prediction = predict_with(h, &models, &templates, None)?;
                    let stored = db::predictions::StoredPrediction {
                        prediction,
                        symmetry: symmetry(h),
                    };
                    Some(stored.encode(&h.id).map_err(anyhow::Error::from))
                })
                .collect::<anyhow::Result<Vec<_>>>();
            let chunk = rows.map(|rows| RecomputeChunk {
                scope: part.iter().map(|&i| population[i].id.clone()).collect(),
                rows,
                models: (n == 0).then(|| models.clone()),
            });
            if send.blocking_send(chunk).is_err() {
                return; // the writer stopped (a failed write): nothing more to compute
            }
        }
    });
    let mut horses = 0;
    while let Some(chunk) = chunks.recv().await {
        let chunk = chunk?;
        db::predictions::replace_for(db, &chunk.scope, &chunk.rows, chunk.models.as_deref())
            .await?;
        horses += chunk.scope.len();
    }
    compute.await?;
    Ok(horses)
}

/// The running workers.
pub struct WorkerPool {
    handles: Vec<JoinHandle<()>>,
    stop: watch::Sender<bool>,
    queue: Arc<Queue>,
    db: SqlitePool,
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
    pub fn start(db: SqlitePool, queue: Arc<Queue>, workers: usize) -> WorkerPool {
        let (stop, stop_rx) = watch::channel(false);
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
            .collect();
        WorkerPool {
            handles,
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
        let requeued = match db::jobs::release_running(&self.db, Some(&self.queue.instance)).await {
            Ok((requeued, _)) => requeued,
            Err(e) => {
                error!(error = %e, "could not put the running jobs back in the queue; the next start will");
                0
            }
        };
        for h in late {
            h.abort();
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

async fn worker_loop(db: &SqlitePool, queue: &Queue, mut stop: watch::Receiver<bool>) {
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
pub async fn run_one(db: &SqlitePool, queue: &Queue) -> Result<bool, sqlx::Error> {
    let Some(job) = db::jobs::claim(db, &queue.instance).await? else {
        return Ok(false);
    };
    let span = tracing::info_span!("job", job.id = %job.id, job.kind = %job.kind, job.attempt = job.attempts);
    run_claimed(db, queue, &job).instrument(span).await;
    Ok(true)
}

/// Run jobs until none is runnable now; returns how many ran.
pub async fn run_until_idle(db: &SqlitePool, queue: &Queue) -> Result<usize, sqlx::Error> {
    let mut n = 0;
    while run_one(db, queue).await? {
        n += 1;
    }
    Ok(n)
}

/// Why a job did not succeed.
enum Failure {
    /// It may work later (database busy, I/O): retry.
    Transient(String),
    /// It cannot work: the reason, for the trial's `error`.
    Final(String),
}

async fn run_claimed(db: &SqlitePool, queue: &Queue, job: &Claimed) {
    let worker = queue.instance.as_str();
    let outcome = match (job.kind.as_str(), &job.trial_id) {
        (PROCESS_TRIAL, Some(trial_id)) => process_trial(db, queue, job, trial_id).await,
        (db::jobs::RECOMPUTE_PREDICTIONS, _) => recompute_job(db, queue, job).await,
        (kind, _) => Err(Failure::Final(format!(
            "this server cannot run jobs of kind `{kind}`"
        ))),
    };
    let outcomes = if job.kind == PROCESS_TRIAL {
        &queue.outcomes
    } else {
        &queue.recompute_outcomes
    };
    let recorded = match outcome {
        Ok(Some(breed_key)) => {
            outcomes.done.fetch_add(1, Ordering::Relaxed);
            info!("job done");
            if job.kind == PROCESS_TRIAL {
                on_horse_changed(db, queue, &[breed_key]).await;
            }
            return;
        }
        // Not held any more (released, or the trial deleted): nothing to record.
        Ok(None) => {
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

fn db_failure(what: &str, e: sqlx::Error) -> Failure {
    if db::is_transient(&e) {
        Failure::Transient(format!("{what}: {e}"))
    } else {
        error!(error = %e, "{what}");
        Failure::Final(format!("{what}: an internal database error (logged)"))
    }
}

/// Run a [`RECOMPUTE_PREDICTIONS`] job, together with every other recompute waiting now
/// (one read of the population covers them all), then mark them done.
/// `Ok(Some(breed_key))` when recorded, `Ok(None)` when the worker no longer held it.
async fn recompute_job(
    db: &SqlitePool,
    queue: &Queue,
    job: &Claimed,
) -> Result<Option<String>, Failure> {
    let Some(key) = job.subject.clone() else {
        return Err(Failure::Final(
            "a recompute job without a breed (its `subject`)".to_string(),
        ));
    };
    let waiting = db::jobs::queued_recomputes(db)
        .await
        .map_err(|e| db_failure("reading the queued recomputes", e))?;
    let mut keys = vec![key.clone()];
    keys.extend(waiting.iter().filter_map(|(_, s)| s.clone()));
    keys.sort();
    keys.dedup();
    match recompute_breeds(db, &keys).await {
        Ok(n) => info!(breed_keys = ?keys, horses = n, "predictions recomputed"),
        Err(e) => {
            return match e.downcast::<sqlx::Error>() {
                Ok(e) => Err(db_failure("recomputing predictions", e)),
                Err(e) => Err(Failure::Transient(format!(
                    "recomputing predictions: {e:#}"
                ))),
            }
        }
    }
    let ids: Vec<String> = waiting.into_iter().map(|(id, _)| id).collect();
    match db::jobs::finish_covered(db, &ids, &queue.instance).await {
        Ok(n) => {
            queue
                .recompute_outcomes
                .done
                .fetch_add(n, Ordering::Relaxed);
        }
        Err(e) => warn!(error = %e, "could not mark the covered recomputes done; they run again"),
    }
    match db::jobs::finish(db, job, &queue.instance).await {
        Ok(true) => Ok(Some(key)),
        Ok(false) => Ok(None),
        Err(e) => Err(db_failure("recording the recompute", e)),
    }
}

/// Process a trial; `Ok(Some(breed_key))` (its horse's) when the result was stored, `Ok(None)` when the
/// worker no longer held the job.
async fn process_trial(
    db: &SqlitePool,
    queue: &Queue,
    job: &Claimed,
    trial_id: &str,
) -> Result<Option<String>, Failure> {
    let worker = queue.instance.as_str();
    let work = match db::trials::work(db, trial_id).await {
        Ok(Some(w)) => w,
        Ok(None) => return Ok(None),
        Err(e) => return Err(db_failure("loading the trial", e)),
    };
    let _ = db::jobs::set_progress(db, &job.id, worker, 0.1).await;
    let (breed_key, mass_kg) = (
        crate::model::reference::breed_key(&work.breed),
        work.mass_kg,
    );
    let started = Instant::now();
    let computed = tokio::task::spawn_blocking(move || compute(&work)).await;
    queue
        .outcomes
        .compute_us
        .fetch_add(started.elapsed().as_micros() as u64, Ordering::Relaxed);
    let result = match computed {
        Ok(Ok(r)) => r,
        Ok(Err(reason)) => return Err(Failure::Final(reason)),
        Err(join) => {
            error!(error = %join, "processing the trial panicked");
            return Err(Failure::Final(
                "processing this trial hit an internal error (logged); reprocess it after an upgrade".to_string(),
            ));
        }
    };
    let _ = db::jobs::set_progress(db, &job.id, worker, 0.9).await;
    // The computation is done: retry a busy write a few times here rather than redo it.
    let mut tries = 0;
    loop {
        match db::results::store(db, job, worker, trial_id, mass_kg, &result).await {
            Ok(true) => return Ok(Some(breed_key)),
            Ok(false) => return Ok(None),
            Err(e) if db::is_transient(&e) && tries < 3 => {
                tries += 1;
                tokio::time::sleep(Duration::from_millis(100 << tries)).await;
            }
            Err(e) => return Err(db_failure("storing the result", e)),
        }
    }
}

/// Parse the stored upload and run the model (blocking: call off the async threads).
fn compute(work: &Work) -> Result<TrialResult, String> {
    let options: TrialOptions = serde_json::from_value(work.options.clone())
        .map_err(|e| format!("the trial's stored options are unreadable: {e}"))?;
    let ingest = options.ingest();
    let trial = match Format::parse(&work.format) {
        Some(Format::Csv) => parse_csv(&work.raw, &work.metadata_fields, &ingest),
        Some(Format::Json) => parse_json(&work.raw, &work.metadata_fields, &ingest),
        Some(Format::C3d) => crate::ingest::parse_c3d(&work.raw, &work.metadata_fields, &ingest),
        None => return Err(format!("unknown stored format `{}`", work.format)),
    }
    .map_err(|e| format!("the upload no longer passes validation: {e}"))?;
    process(&trial, &options.process(work.mass_kg, &work.breed)).map_err(|e| e.to_string())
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

    #[test]
    fn stored_options_round_trip_and_default_to_nothing() {
        let o: TrialOptions = serde_json::from_value(serde_json::json!({})).expect("empty");
        assert_eq!(o, TrialOptions::default());
        let o = TrialOptions {
            marker_map: [("LF_hoof".to_string(), "fore_coffin".to_string())].into(),
            model: Some(ModelKind::Approximate),
            back_model: Some(BackModel::Thesis),
        };
        let back: TrialOptions =
            serde_json::from_value(serde_json::to_value(&o).expect("ser")).expect("de");
        assert_eq!(back, o);
        assert_eq!(
            o.process(500.0, "Arabian").model,
            Some(ModelKind::Approximate)
        );
        assert_eq!(o.process(500.0, "Arabian").back_model, BackModel::Thesis);
        assert_eq!(
            TrialOptions::default().process(500.0, "Arabian").back_model,
            BackModel::Anchored
        );
        assert_eq!(
            serde_json::to_value(&o).expect("ser")["back_model"],
            serde_json::json!("thesis")
        );
    }
}
