//! The `jobs` table: the persistent queue the worker pool claims from.
//!
//! A job's life: `queued` → (claimed) `running` → `done` | `failed`, or back to `queued`
//! with a later `run_after` when it failed for a transient reason, or when the server
//! stopped before it finished. The trial a job processes carries the same status.

use crate::domain::{JobId, JobKind, Status, TrialId, UnknownName};
use sqlx::AnyConnection;

use super::{Backend, Pool, Tx};
use uuid::Uuid;

use super::{begin_write, begin_write_derived, now, StatusCounts};

/// A job as the API shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub id: JobId,
    pub kind: JobKind,
    pub trial_id: Option<TrialId>,
    pub status: Status,
    pub progress: f64,
    pub attempts: i64,
    pub max_attempts: i64,
    pub error: Option<String>,
    pub run_after: String,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
}

from_row!(Job {
    id,
    kind,
    trial_id,
    status,
    progress,
    attempts,
    max_attempts,
    error,
    run_after,
    created_at,
    started_at,
    finished_at
});

/// A job a worker has claimed: `attempts` already counts this run.
#[derive(Debug, Clone, PartialEq)]
pub struct Claimed {
    pub id: JobId,
    /// Its kind, or the name stored when this server knows no such kind (a newer server's
    /// job on a shared database): the worker fails that job, saying so.
    pub kind: Result<JobKind, UnknownName>,
    pub trial_id: Option<TrialId>,
    /// What a job that is not about one trial is about (a breed key for
    /// [`JobKind::RecomputePredictions`]).
    pub subject: Option<String>,
    pub attempts: i64,
    pub max_attempts: i64,
}

impl Claimed {
    /// Its kind's name, known or not.
    pub fn kind_name(&self) -> &str {
        match &self.kind {
            Ok(k) => k.as_str(),
            Err(unknown) => &unknown.name,
        }
    }
}

impl<'r> sqlx::FromRow<'r, sqlx::any::AnyRow> for Claimed {
    fn from_row(row: &'r sqlx::any::AnyRow) -> Result<Self, sqlx::Error> {
        use sqlx::Row;
        Ok(Claimed {
            id: row.try_get("id")?,
            kind: row.try_get::<String, _>("kind")?.parse(),
            trial_id: row.try_get("trial_id")?,
            subject: row.try_get("subject")?,
            attempts: row.try_get("attempts")?,
            max_attempts: row.try_get("max_attempts")?,
        })
    }
}

/// Queue a job inside the caller's transaction; returns its id.
pub(crate) async fn insert_in(
    tx: &mut Tx,
    kind: JobKind,
    trial_id: &TrialId,
    max_attempts: u32,
    at: &str,
) -> Result<JobId, sqlx::Error> {
    let id = JobId::fresh();
    sqlx::query(
        "INSERT INTO jobs (id, kind, trial_id, status, progress, attempts, max_attempts, run_after, created_at)
         VALUES ($1, $2, $3, 'queued', 0, 0, $4, $5, $6)",
    )
    .bind(id)
    .bind(kind)
    .bind(trial_id)
    .bind(i64::from(max_attempts.max(1)))
    .bind(at)
    .bind(at)
    .execute(&mut **tx)
    .await?;
    Ok(id)
}

/// The subject of a recompute of every horse (the key of the all-horses model, which no
/// breed key can equal).
pub const RECOMPUTE_ALL: &str = crate::model::prediction::ALL_HORSES_KEY;

/// Queue a [`JobKind::RecomputePredictions`] (its `subject` the breed key, [`RECOMPUTE_ALL`] for every horse) job for each breed key in `breed_keys`, unless one for
/// that breed is already waiting (deduplicated: a burst of changes to a breed costs one
/// recompute). Not bounded by the upload queue's depth: there is at most one waiting job
/// per breed. Returns how many were queued.
pub async fn enqueue_recompute(pool: &Pool, breed_keys: &[String]) -> Result<usize, sqlx::Error> {
    if breed_keys.is_empty() {
        return Ok(0);
    }
    let at = now();
    let mut tx = begin_write(pool).await?;
    let queued = enqueue_recompute_in(&mut tx, breed_keys, &at).await?;
    tx.commit().await?;
    Ok(queued)
}

/// [`enqueue_recompute`] inside the caller's write transaction (a stored result queues its
/// breed's recompute with it: `results::store`), at time `at`.
///
/// A recompute already waiting is not duplicated. This transaction counts on it instead, so
/// it *touches* the job (`touches + 1`), and that guards the two ways the job could end
/// without seeing what this transaction writes:
/// - **Claimed before the commit.** The `UPDATE` locks the row until the caller's
///   transaction ends. On SQLite the write lock already orders any claim after the commit.
///   On PostgreSQL a claim takes no write lock (`claim`: `FOR UPDATE SKIP LOCKED`): without
///   the row lock, another node could claim the waiting recompute and read the population
///   between this transaction's check and its commit. With it, a claim skips the row until
///   the commit; and a claim already under way makes the `UPDATE` wait, then find the job
///   running, so a new one is queued.
/// - **Covered by a recompute that read the population too early.** A running recompute
///   marks done the recomputes it found waiting ([`queued_recomputes`]) when it ends
///   ([`finish_covered`]), but only those whose touch count is still the one it read. A job
///   this transaction touched after that read stays queued and runs.
pub async fn enqueue_recompute_in(
    tx: &mut Tx,
    breed_keys: &[impl AsRef<str>],
    at: &str,
) -> Result<usize, sqlx::Error> {
    let mut queued = 0;
    for key in breed_keys {
        let waiting = sqlx::query(
            "UPDATE jobs SET touches = touches + 1 WHERE kind = $1 AND subject = $2 AND status = 'queued'",
        )
        .bind(JobKind::RecomputePredictions)
        .bind(key.as_ref())
        .execute(&mut **tx)
        .await?;
        if waiting.rows_affected() > 0 {
            continue;
        }
        // Write transactions run one at a time (`begin_write`), so none queues the same
        // breed between the update above and this insert.
        sqlx::query(
            "INSERT INTO jobs (id, kind, subject, status, progress, attempts, max_attempts, run_after, created_at)
             VALUES ($1, $2, $3, 'queued', 0, 0, 3, $4, $4)",
        )
        .bind(Uuid::now_v7().to_string())
        .bind(JobKind::RecomputePredictions)
        .bind(key.as_ref())
        .bind(at)
        .execute(&mut **tx)
        .await?;
        queued += 1;
    }
    Ok(queued)
}

/// A recompute job waiting in the queue, as a running recompute reads it
/// ([`queued_recomputes`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WaitingRecompute {
    pub id: JobId,
    /// The breed key (`None` only on a malformed row).
    pub subject: Option<String>,
    /// How many stores had counted on it when it was read ([`enqueue_recompute_in`]).
    pub touches: i64,
}

from_row!(WaitingRecompute {
    id,
    subject,
    touches
});

/// The recompute jobs waiting and runnable now: a recompute that reads the population after
/// this call covers them, unless a store touches them meanwhile (see [`finish_covered`]).
pub async fn queued_recomputes(pool: &Pool) -> Result<Vec<WaitingRecompute>, sqlx::Error> {
    sqlx::query_as(
        "SELECT id, subject, touches FROM jobs WHERE kind = $1 AND status = 'queued' AND run_after <= $2 ORDER BY id",
    )
    .bind(JobKind::RecomputePredictions)
    .bind(now())
    .fetch_all(pool)
    .await
}

/// Mark the `covered` jobs `done` if they are still waiting *and untouched* since they were
/// read: a recompute by `worker` read the population after [`queued_recomputes`] read them,
/// so it covered their breeds, except for what a store committed after that read. A store
/// that counted on one of them touched it ([`enqueue_recompute_in`]), and that one stays
/// queued and runs. Write transactions run one at a time (`begin_write`), so a store still
/// open makes this wait for its commit, then see its count. Returns how many it marked (one claimed meanwhile by
/// another worker runs as usual).
pub async fn finish_covered(
    pool: &Pool,
    covered: &[WaitingRecompute],
    worker: &str,
) -> Result<u64, sqlx::Error> {
    if covered.is_empty() {
        return Ok(0);
    }
    let at = now();
    let mut tx = begin_write_derived(pool).await?;
    let mut n = 0;
    for job in covered {
        n += sqlx::query(
            "UPDATE jobs SET status = 'done', progress = 1, error = NULL, started_at = $1, finished_at = $1,
                             claimed_by = $2, heartbeat_at = $1
             WHERE id = $3 AND status = 'queued' AND touches = $4",
        )
        .bind(&at)
        .bind(worker)
        .bind(job.id)
        .bind(job.touches)
        .execute(&mut *tx)
        .await?
        .rows_affected();
    }
    tx.commit().await?;
    Ok(n)
}

/// Mark a running job that has no trial `done`. `false` when this worker no longer holds it.
pub async fn finish(pool: &Pool, job: &Claimed, worker: &str) -> Result<bool, sqlx::Error> {
    let at = now();
    let done = sqlx::query(
        "UPDATE jobs SET status = 'done', progress = 1, error = NULL, finished_at = $1, heartbeat_at = $1
         WHERE id = $2 AND status = 'running' AND claimed_by = $3",
    )
    .bind(&at)
    .bind(job.id)
    .bind(worker)
    .execute(pool)
    .await?;
    Ok(done.rows_affected() == 1)
}

/// Trial jobs waiting to run (the bounded queue's depth). Recompute jobs do not count:
/// there is at most one waiting per breed, and a change must never be refused for them.
pub(crate) async fn queue_depth_in(conn: &mut AnyConnection) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar("SELECT count(*) FROM jobs WHERE status = 'queued' AND trial_id IS NOT NULL")
        .fetch_one(conn)
        .await
}

/// Trial jobs waiting to run (see [`queue_depth_in`]).
pub async fn queue_depth(pool: &Pool) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar("SELECT count(*) FROM jobs WHERE status = 'queued' AND trial_id IS NOT NULL")
        .fetch_one(pool)
        .await
}

/// Trial jobs by status (recompute jobs are not counted: `/metrics` and `/readyz` speak of
/// the upload queue).
pub async fn counts(pool: &Pool) -> Result<StatusCounts, sqlx::Error> {
    counts_where(pool, "trial_id IS NOT NULL").await
}

/// Recompute jobs (predictions and breed models) by status, for `/metrics`: a benchmark
/// or an operator waits on them to know that every prediction is current.
pub async fn recompute_counts(pool: &Pool) -> Result<StatusCounts, sqlx::Error> {
    counts_where(pool, "trial_id IS NULL").await
}

async fn counts_where(pool: &Pool, filter: &'static str) -> Result<StatusCounts, sqlx::Error> {
    sqlx::query_as::<_, StatusCounts>(&format!(
        "SELECT COUNT(CASE WHEN status = 'queued' THEN 1 END) AS queued, COUNT(CASE WHEN status = 'running' THEN 1 END) AS running,
                COUNT(CASE WHEN status = 'done' THEN 1 END) AS done, COUNT(CASE WHEN status = 'failed' THEN 1 END) AS failed
         FROM jobs WHERE {filter}"
    ))
    .fetch_one(pool)
    .await
}

/// The job with this id, if any.
pub async fn find(pool: &Pool, id: &JobId) -> Result<Option<Job>, sqlx::Error> {
    super::optional_row(
        pool,
        "SELECT id, kind, trial_id, status, progress, attempts, max_attempts, error, run_after, created_at, started_at, finished_at
         FROM jobs WHERE id = $1",
        id,
    )
    .await
}

/// Claim the oldest runnable job for server instance `worker`, marking it and its trial
/// `running`; `None` when nothing is runnable now.
pub async fn claim(pool: &Pool, worker: &str) -> Result<Option<Claimed>, sqlx::Error> {
    let at = now();
    // A read first, so that idle workers polling an empty queue take no write lock.
    let runnable: Option<i64> = sqlx::query_scalar(
        "SELECT 1 FROM jobs WHERE status = 'queued' AND run_after <= $1 LIMIT 1",
    )
    .bind(&at)
    .fetch_optional(pool)
    .await?;
    if runnable.is_none() {
        return Ok(None);
    }
    // One statement picks and marks the job. SQLite has no `SKIP LOCKED`, but the write lock
    // makes the sub-select and the update one step, so two workers never get the same job.
    // PostgreSQL: many nodes claim at once without the write lock; `FOR UPDATE SKIP LOCKED`
    // gives each its own row (a row another claimer holds is skipped, not waited for), and
    // `status = 'queued'` is checked again on the row as updated.
    let (mut tx, lock) = match Backend::of(pool) {
        Backend::Sqlite => (begin_write_derived(pool).await?, ""),
        Backend::Postgres => (
            Tx::begin_unlocked_derived(pool).await?,
            "FOR UPDATE SKIP LOCKED",
        ),
    };
    // Trial jobs go first: a recompute waits for the trials queued before and after it, so
    // that one recompute covers a whole burst of uploads.
    let claimed = sqlx::query_as::<_, Claimed>(&format!(
        "UPDATE jobs SET status = 'running', attempts = attempts + 1, progress = 0, started_at = $1,
                         finished_at = NULL, claimed_by = $2, heartbeat_at = $1
         WHERE status = 'queued'
           AND id = (SELECT id FROM jobs WHERE status = 'queued' AND run_after <= $1
                     ORDER BY trial_id IS NULL, run_after, id LIMIT 1 {lock})
         RETURNING id, kind, trial_id, subject, attempts, max_attempts",
    ))
    .bind(&at)
    .bind(worker)
    .fetch_optional(&mut *tx)
    .await?;
    if let Some(Claimed {
        trial_id: Some(trial_id),
        ..
    }) = &claimed
    {
        sqlx::query("UPDATE trials SET status = 'running', updated_at = $1 WHERE id = $2")
            .bind(&at)
            .bind(trial_id)
            .execute(&mut *tx)
            .await?;
    }
    tx.commit().await?;
    Ok(claimed)
}

/// Renew the lease of a job this worker runs (see [`Release::LeaseExpiredBefore`]); `false`
/// when the job is no longer this worker's.
pub async fn heartbeat(pool: &Pool, id: &JobId, worker: &str) -> Result<bool, sqlx::Error> {
    let done = sqlx::query(
        "UPDATE jobs SET heartbeat_at = $1 WHERE id = $2 AND status = 'running' AND claimed_by = $3",
    )
    .bind(now())
    .bind(id)
    .bind(worker)
    .execute(pool)
    .await?;
    Ok(done.rows_affected() == 1)
}

/// Mark a running job and its trial `failed` with `reason`. `false` when this worker no
/// longer holds the job (it was released, or the trial deleted).
pub async fn fail(
    pool: &Pool,
    job: &Claimed,
    worker: &str,
    reason: &str,
) -> Result<bool, sqlx::Error> {
    let at = now();
    let job_update = sqlx::query(
        "UPDATE jobs SET status = 'failed', error = $1, finished_at = $2, heartbeat_at = $3
         WHERE id = $4 AND status = 'running' AND claimed_by = $5",
    )
    .bind(reason)
    .bind(&at)
    .bind(&at)
    .bind(job.id)
    .bind(worker);
    let trial_update = job.trial_id.as_ref().map(|trial_id| {
        sqlx::query(
            "UPDATE trials SET status = 'failed', error = $1, updated_at = $2 WHERE id = $3",
        )
        .bind(reason)
        .bind(&at)
        .bind(trial_id)
    });
    end_run(pool, job_update, trial_update).await
}

/// Put a running job back in the queue to run again after `run_after`, noting `error`.
pub async fn retry_later(
    pool: &Pool,
    job: &Claimed,
    worker: &str,
    error: &str,
    run_after: &str,
) -> Result<bool, sqlx::Error> {
    let at = now();
    let job_update = sqlx::query(
        "UPDATE jobs SET status = 'queued', error = $1, run_after = $2, progress = 0, claimed_by = NULL, heartbeat_at = $3
         WHERE id = $4 AND status = 'running' AND claimed_by = $5",
    )
    .bind(error)
    .bind(run_after)
    .bind(&at)
    .bind(job.id)
    .bind(worker);
    let trial_update = job.trial_id.as_ref().map(|trial_id| {
        sqlx::query("UPDATE trials SET status = 'queued', updated_at = $1 WHERE id = $2")
            .bind(&at)
            .bind(trial_id)
    });
    end_run(pool, job_update, trial_update).await
}

/// A statement of the `Any` driver with its arguments bound.
type Bound<'q> = sqlx::query::Query<'q, sqlx::Any, sqlx::any::AnyArguments<'q>>;

/// End a run in one transaction: the job's row, if this worker still holds it (its
/// `WHERE` says so), then its trial's. `false`, with nothing changed, when the job was not
/// this worker's any more (its lease ran out and another took it).
async fn end_run(
    pool: &Pool,
    job_update: Bound<'_>,
    trial_update: Option<Bound<'_>>,
) -> Result<bool, sqlx::Error> {
    let mut tx = begin_write_derived(pool).await?;
    if job_update.execute(&mut *tx).await?.rows_affected() == 0 {
        tx.rollback().await?;
        return Ok(false);
    }
    if let Some(update) = trial_update {
        update.execute(&mut *tx).await?;
    }
    tx.commit().await?;
    Ok(true)
}

/// Which running jobs [`release_running`] puts back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Release<'a> {
    /// Those of this server instance (at shutdown, after the grace period).
    Instance(&'a str),
    /// Those whose worker last reported before this time (`db::timestamp`): their lease ran
    /// out, so the node that ran them is dead or cut off. Any node's sweeper does this, at
    /// start and then periodically ([`crate::jobs::WorkerPool`]); a live worker renews its
    /// lease while it works ([`heartbeat`]), so its jobs are never taken from it.
    LeaseExpiredBefore(&'a str),
}

/// Put back in the queue the jobs that `running` rows say are running but whose worker is
/// gone (see [`Release`]). Attempts are kept, so a job that kills its process every time
/// ends `failed` once its attempts are used up. Returns (re-queued, failed).
///
/// Not every running job at start: with several nodes on one database, the others' jobs are
/// alive (docs/database.md, "What holds the same on both backends"); a node that restarts gets its own back when their lease runs out.
pub async fn release_running(pool: &Pool, which: Release<'_>) -> Result<(u64, u64), sqlx::Error> {
    let at = now();
    let (filter, key) = match which {
        Release::Instance(id) => ("claimed_by = $3", id),
        Release::LeaseExpiredBefore(cutoff) => {
            ("COALESCE(heartbeat_at, started_at, '') < $3", cutoff)
        }
    };
    let mut tx = begin_write_derived(pool).await?;
    let reason = "the server stopped while this job ran, and its attempts are used up";
    let failed = sqlx::query(&format!(
        "UPDATE jobs SET status = 'failed', error = $1, finished_at = $2
         WHERE status = 'running' AND {filter} AND attempts >= max_attempts"
    ))
    .bind(reason)
    .bind(&at)
    .bind(key)
    .execute(&mut *tx)
    .await?
    .rows_affected();
    let requeued = sqlx::query(&format!(
        "UPDATE jobs SET status = 'queued', progress = 0, claimed_by = NULL, run_after = $1
         WHERE status = 'running' AND {}",
        filter.replace("$3", "$2")
    ))
    .bind(&at)
    .bind(key)
    .execute(&mut *tx)
    .await?
    .rows_affected();
    // Trials follow their latest job.
    sqlx::query(
        "UPDATE trials SET status = j.status, error = CASE WHEN j.status = 'failed' THEN j.error ELSE trials.error END, updated_at = $1
         FROM (SELECT trial_id, status, error FROM jobs WHERE id IN (SELECT max(id) FROM jobs GROUP BY trial_id)) AS j
         WHERE j.trial_id = trials.id AND trials.status = 'running' AND j.status IN ('queued', 'failed')",
    )
    .bind(&at)
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    Ok((requeued, failed))
}
