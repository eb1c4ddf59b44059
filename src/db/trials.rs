//! The `trials` and `trial_uploads` tables: an accepted upload (raw bytes, hash, metadata,
//! status) and, in the same transaction, the job that will process it.

use std::collections::BTreeMap;

use sqlx::SqlitePool;
use uuid::Uuid;

use super::{begin_write, now, Page};

pub use crate::ingest::Format;

/// An upload that passed validation, to store.
#[derive(Debug, Clone, PartialEq)]
pub struct NewTrial {
    pub horse_id: String,
    pub file_name: Option<String>,
    pub content_type: String,
    pub format: Format,
    /// Lower-case hex SHA-256 of `raw`.
    pub sha256: String,
    pub raw: Vec<u8>,
    /// The metadata fields as given (query parameters, form fields).
    pub metadata_fields: BTreeMap<String, String>,
    /// The parsed metadata (`ingest::Metadata` as JSON).
    pub metadata: serde_json::Value,
    /// Options that are not metadata (JSON object).
    pub options: serde_json::Value,
    pub side: String,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    pub warnings: Vec<String>,
}

/// What storing an upload did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stored {
    /// A new trial and its queued job.
    Created { trial_id: String, job_id: String },
    /// This horse already has a trial with these bytes; nothing was stored.
    Duplicate { trial_id: String },
    /// The queue holds `limit` jobs or more; nothing was stored.
    QueueFull,
}

/// A trial as stored (without its raw bytes and results).
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct Trial {
    pub id: String,
    pub horse_id: String,
    pub status: String,
    pub error: Option<String>,
    pub file_name: Option<String>,
    pub content_type: String,
    pub format: String,
    pub sha256: String,
    pub size_bytes: i64,
    #[sqlx(json)]
    pub metadata_fields: BTreeMap<String, String>,
    #[sqlx(json)]
    pub metadata: serde_json::Value,
    #[sqlx(json)]
    pub options: serde_json::Value,
    pub side: String,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    #[sqlx(json)]
    pub warnings: Vec<String>,
    pub created_at: String,
    pub updated_at: String,
    /// The most recent job for this trial.
    pub job_id: Option<String>,
}

/// The figures a trial list shows beside each trial (from `trial_results`, when done).
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct TrialListItem {
    #[sqlx(flatten)]
    pub trial: Trial,
    pub model_version: Option<String>,
    pub back_force_peak_n: Option<f64>,
    pub dynamic_load_factor: Option<f64>,
    pub stride_time_s: Option<f64>,
    pub fit_r: Option<f64>,
}

/// A trial's upload as received.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct RawUpload {
    pub content_type: String,
    pub file_name: Option<String>,
    pub raw: Vec<u8>,
}

const SELECT: &str = "SELECT t.id, t.horse_id, t.status, t.error, t.file_name, t.content_type, t.format, t.sha256, t.size_bytes,
        t.metadata_fields, t.metadata, t.options, t.side, t.sample_rate_hz, t.row_count, t.warnings, t.created_at, t.updated_at,
        (SELECT j.id FROM jobs j WHERE j.trial_id = t.id ORDER BY j.id DESC LIMIT 1) AS job_id";

/// Store an upload and queue its job in one transaction, so that an accepted upload always
/// has its job; or find the same bytes already stored for this horse; or refuse when
/// `queue_limit` jobs are already waiting.
pub async fn insert_with_job(
    pool: &SqlitePool,
    trial: &NewTrial,
    max_attempts: u32,
    queue_limit: u64,
) -> Result<Stored, sqlx::Error> {
    let trial_id = Uuid::now_v7().to_string();
    let at = now();
    let mut tx = begin_write(pool).await?;
    // The insert comes first: a duplicate is answered even when the queue is full.
    let inserted: Option<String> = sqlx::query_scalar(
        "INSERT INTO trials (id, horse_id, status, error, file_name, content_type, format, sha256, size_bytes,
                             metadata_fields, metadata, options, side, sample_rate_hz, row_count, warnings, created_at, updated_at)
         VALUES (?, ?, 'queued', NULL, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)
         ON CONFLICT (horse_id, sha256) DO NOTHING
         RETURNING id",
    )
    .bind(&trial_id)
    .bind(&trial.horse_id)
    .bind(&trial.file_name)
    .bind(&trial.content_type)
    .bind(trial.format.as_str())
    .bind(&trial.sha256)
    .bind(trial.raw.len() as i64)
    .bind(sqlx::types::Json(&trial.metadata_fields))
    .bind(sqlx::types::Json(&trial.metadata))
    .bind(sqlx::types::Json(&trial.options))
    .bind(&trial.side)
    .bind(trial.sample_rate_hz)
    .bind(trial.row_count)
    .bind(sqlx::types::Json(&trial.warnings))
    .bind(&at)
    .bind(&at)
    .fetch_optional(&mut *tx)
    .await?;
    if inserted.is_none() {
        let existing: String =
            sqlx::query_scalar("SELECT id FROM trials WHERE horse_id = ? AND sha256 = ?")
                .bind(&trial.horse_id)
                .bind(&trial.sha256)
                .fetch_one(&mut *tx)
                .await?;
        tx.rollback().await?;
        return Ok(Stored::Duplicate { trial_id: existing });
    }
    if super::jobs::queue_depth_in(&mut tx).await? >= queue_limit as i64 {
        tx.rollback().await?;
        return Ok(Stored::QueueFull);
    }
    sqlx::query("INSERT INTO trial_uploads (trial_id, raw) VALUES (?, ?)")
        .bind(&trial_id)
        .bind(&trial.raw)
        .execute(&mut *tx)
        .await?;
    let job_id =
        super::jobs::insert_in(&mut tx, "process_trial", &trial_id, max_attempts, &at).await?;
    tx.commit().await?;
    Ok(Stored::Created { trial_id, job_id })
}

/// The trial with this id, if any.
pub async fn find(pool: &SqlitePool, id: &str) -> Result<Option<Trial>, sqlx::Error> {
    sqlx::query_as::<_, Trial>(&format!("{SELECT} FROM trials t WHERE t.id = ?"))
        .bind(id)
        .fetch_optional(pool)
        .await
}

/// One page of a horse's trials, oldest first, optionally only those with `status`.
pub async fn list_for_horse(
    pool: &SqlitePool,
    horse_id: &str,
    status: Option<&str>,
    after: Option<Uuid>,
    limit: u32,
) -> Result<Page<TrialListItem>, sqlx::Error> {
    let rows = sqlx::query_as::<_, TrialListItem>(&format!(
        "{SELECT}, r.model_version, r.back_force_peak_n, r.dynamic_load_factor, r.stride_time_s, r.fit_r
         FROM trials t LEFT JOIN trial_results r ON r.trial_id = t.id
         WHERE t.horse_id = ?1 AND (?2 IS NULL OR t.status = ?2) AND (?3 IS NULL OR t.id > ?3)
         ORDER BY t.id LIMIT ?4"
    ))
    .bind(horse_id)
    .bind(status)
    .bind(after.map(|a| a.to_string()))
    .bind(i64::from(limit) + 1)
    .fetch_all(pool)
    .await?;
    Ok(Page::from_rows(rows, limit, |t| t.trial.id.clone()))
}

/// The upload as received.
pub async fn raw(pool: &SqlitePool, id: &str) -> Result<Option<RawUpload>, sqlx::Error> {
    sqlx::query_as::<_, RawUpload>(
        "SELECT t.content_type, t.file_name, u.raw FROM trials t JOIN trial_uploads u ON u.trial_id = t.id WHERE t.id = ?",
    )
    .bind(id)
    .fetch_optional(pool)
    .await
}

/// What asking to reprocess a trial did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Requeued {
    /// A new job was queued.
    Queued {
        job_id: String,
    },
    /// The trial already has a queued or running job: that one will do.
    AlreadyActive {
        job_id: String,
    },
    QueueFull,
    NotFound,
}

/// Queue the trial for processing again (its results stay until the new ones replace them).
pub async fn requeue(
    pool: &SqlitePool,
    id: &str,
    max_attempts: u32,
    queue_limit: u64,
) -> Result<Requeued, sqlx::Error> {
    let at = now();
    let mut tx = begin_write(pool).await?;
    // Write first (see `db` module doc): mark the trial queued unless a job is active.
    let changed = sqlx::query(
        "UPDATE trials SET status = 'queued', error = NULL, updated_at = ?2
         WHERE id = ?1 AND NOT EXISTS (SELECT 1 FROM jobs WHERE trial_id = ?1 AND status IN ('queued', 'running'))",
    )
    .bind(id)
    .bind(&at)
    .execute(&mut *tx)
    .await?;
    if changed.rows_affected() == 0 {
        let active: Option<String> = sqlx::query_scalar(
            "SELECT id FROM jobs WHERE trial_id = ? AND status IN ('queued', 'running') ORDER BY id DESC LIMIT 1",
        )
        .bind(id)
        .fetch_optional(&mut *tx)
        .await?;
        tx.rollback().await?;
        return Ok(match active {
            Some(job_id) => Requeued::AlreadyActive { job_id },
            None => Requeued::NotFound,
        });
    }
    if super::jobs::queue_depth_in(&mut tx).await? >= queue_limit as i64 {
        tx.rollback().await?;
        return Ok(Requeued::QueueFull);
    }
    let job_id = super::jobs::insert_in(&mut tx, "process_trial", id, max_attempts, &at).await?;
    tx.commit().await?;
    Ok(Requeued::Queued { job_id })
}

/// Everything a worker needs to process a trial.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct Work {
    pub trial_id: String,
    pub horse_id: String,
    pub format: String,
    #[sqlx(json)]
    pub metadata_fields: BTreeMap<String, String>,
    #[sqlx(json)]
    pub options: serde_json::Value,
    pub raw: Vec<u8>,
    pub mass_kg: f64,
    pub breed: String,
}

/// Load a trial's upload with its horse's mass and breed; `None` when the trial is gone.
pub async fn work(pool: &SqlitePool, trial_id: &str) -> Result<Option<Work>, sqlx::Error> {
    sqlx::query_as::<_, Work>(
        "SELECT t.id AS trial_id, t.horse_id, t.format, t.metadata_fields, t.options, u.raw, h.mass_kg, h.breed
         FROM trials t JOIN trial_uploads u ON u.trial_id = t.id JOIN horses h ON h.id = t.horse_id
         WHERE t.id = ?",
    )
    .bind(trial_id)
    .fetch_optional(pool)
    .await
}

/// Row counts of every table, for tests that check a rejected request stored nothing.
pub async fn table_counts(pool: &SqlitePool) -> Result<Vec<(&'static str, i64)>, sqlx::Error> {
    let mut out = Vec::new();
    for table in [
        "horses",
        "trials",
        "trial_uploads",
        "trial_results",
        "fits",
        "predictions",
        "jobs",
    ] {
        let n: i64 = sqlx::query_scalar(&format!("SELECT count(*) FROM {table}"))
            .fetch_one(pool)
            .await?;
        out.push((table, n));
    }
    Ok(out)
}

/// The trial of this horse with these bytes (by SHA-256), if any.
pub async fn find_by_hash(
    pool: &SqlitePool,
    horse_id: &str,
    sha256: &str,
) -> Result<Option<String>, sqlx::Error> {
    sqlx::query_scalar("SELECT id FROM trials WHERE horse_id = ? AND sha256 = ?")
        .bind(horse_id)
        .bind(sha256)
        .fetch_optional(pool)
        .await
}
