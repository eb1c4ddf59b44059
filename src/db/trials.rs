//! The `trials` and `trial_uploads` tables: an accepted upload (raw bytes, hash, metadata,
//! status) and, in the same transaction, the job that will process it; excluding a trial
//! from predictions, and deleting it.

use std::collections::BTreeMap;

use crate::db::Pool;
use crate::domain::{HorseId, JobId, JobKind, Status, TrialId};
use uuid::Uuid;

use super::{begin_write, now, Page};

pub use crate::ingest::Format;
pub use crate::model::Side;

/// An upload that passed validation, to store.
#[derive(Debug, Clone, PartialEq)]
pub struct NewTrial {
    pub horse_id: HorseId,
    pub file_name: Option<String>,
    pub content_type: String,
    pub format: Format,
    /// Lower-case hex SHA-256 of `raw`.
    pub sha256: String,
    /// The bytes as received, shared with the request's body rather than copied: a phone's
    /// long recording is tens of MB (docs/PERFORMANCE.md, "A long phone recording").
    pub raw: bytes::Bytes,
    /// The metadata fields as given (query parameters, form fields).
    pub metadata_fields: BTreeMap<String, String>,
    /// The parsed metadata (`ingest::Metadata` as JSON).
    pub metadata: serde_json::Value,
    /// Options that are not metadata (JSON object).
    pub options: serde_json::Value,
    /// The side the markers and platform saw; `None` for a phone recording.
    pub side: Option<Side>,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    pub warnings: Vec<String>,
}

/// What storing an upload did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stored {
    /// A new trial and its queued job.
    Created { trial_id: TrialId, job_id: JobId },
    /// This horse already has a trial with these bytes; nothing was stored.
    Duplicate { trial_id: TrialId },
    /// The queue holds `limit` jobs or more; nothing was stored.
    QueueFull,
}

/// A trial as stored (without its raw bytes and results).
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub id: TrialId,
    pub horse_id: HorseId,
    pub status: Status,
    pub error: Option<String>,
    pub file_name: Option<String>,
    pub content_type: String,
    pub format: Format,
    pub sha256: String,
    pub size_bytes: i64,
    pub metadata_fields: BTreeMap<String, String>,
    pub metadata: serde_json::Value,
    pub options: serde_json::Value,
    /// The side the markers and platform saw; `None` for a phone recording (stored as
    /// [`super::NO_SIDE`]).
    pub side: Option<Side>,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    pub warnings: Vec<String>,
    pub created_at: String,
    pub updated_at: String,
    /// Excluded from predictions by a person ([`set_excluded`]); still listed, with its
    /// results.
    pub excluded: bool,
    /// When it was recorded, normalised (ISO 8601, see `ingest::metadata`); `None` when not
    /// given, and for most trials stored before it was normalised, whose free text stays
    /// in `metadata`.
    pub recorded_at: Option<String>,
    /// The most recent job for this trial.
    pub job_id: Option<JobId>,
}

from_row!(Trial {
    id,
    horse_id,
    status,
    error,
    file_name,
    content_type,
    format,
    sha256,
    size_bytes,
    metadata_fields: json,
    metadata: json,
    options: json,
    side: side,
    sample_rate_hz,
    row_count,
    warnings: json,
    created_at,
    updated_at,
    excluded: flag,
    recorded_at,
    job_id
});

/// The figures a trial list shows beside each trial (from `trial_results`, when done).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialListItem {
    pub trial: Trial,
    // The figures below come from a lab result or, for a phone recording, its field analysis.
    pub model_version: Option<String>,
    pub back_force_peak_n: Option<f64>,
    pub dynamic_load_factor: Option<f64>,
    pub stride_time_s: Option<f64>,
    pub fit_r: Option<f64>,
}

from_row!(TrialListItem {
    trial: flatten,
    model_version,
    back_force_peak_n,
    dynamic_load_factor,
    stride_time_s,
    fit_r
});

/// A trial's upload as received.
#[derive(Debug, Clone, PartialEq)]
pub struct RawUpload {
    pub content_type: String,
    pub file_name: Option<String>,
    pub raw: Vec<u8>,
}

from_row!(RawUpload {
    content_type,
    file_name,
    raw
});

const SELECT: &str = "SELECT t.id, t.horse_id, t.status, t.error, t.file_name, t.content_type, t.format, t.sha256, t.size_bytes,
        t.metadata_fields, t.metadata, t.options, t.side, t.sample_rate_hz, t.row_count, t.warnings, t.created_at, t.updated_at,
        t.excluded, t.recorded_at,
        (SELECT j.id FROM jobs j WHERE j.trial_id = t.id ORDER BY j.id DESC LIMIT 1) AS job_id";

/// Store an upload and queue its job in one transaction, so that an accepted upload always
/// has its job; or find the same bytes already stored for this horse; or refuse when
/// `queue_limit` jobs are already waiting.
pub async fn insert_with_job(
    pool: &Pool,
    trial: &NewTrial,
    max_attempts: u32,
    queue_limit: u64,
) -> Result<Stored, sqlx::Error> {
    let trial_id = TrialId::fresh();
    let at = now();
    let mut tx = begin_write(pool).await?;
    // The insert comes first: a duplicate is answered even when the queue is full.
    let inserted: Option<TrialId> = sqlx::query_scalar(
        "INSERT INTO trials (id, horse_id, status, error, file_name, content_type, format, sha256, size_bytes,
                             metadata_fields, metadata, options, side, sample_rate_hz, row_count, warnings, created_at, updated_at,
                             recorded_at)
         VALUES ($1, $2, 'queued', NULL, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17)
         ON CONFLICT (horse_id, sha256) DO NOTHING
         RETURNING id",
    )
    .bind(trial_id)
    .bind(trial.horse_id)
    .bind(&trial.file_name)
    .bind(&trial.content_type)
    .bind(trial.format)
    .bind(&trial.sha256)
    .bind(trial.raw.len() as i64)
    .bind(super::json_text(&trial.metadata_fields)?)
    .bind(super::json_text(&trial.metadata)?)
    .bind(super::json_text(&trial.options)?)
    .bind(super::side_text(trial.side))
    .bind(trial.sample_rate_hz)
    .bind(trial.row_count)
    .bind(super::json_text(&trial.warnings)?)
    .bind(&at)
    .bind(&at)
    // The parsed metadata holds it normalised (ingest::Metadata::recorded_at).
    .bind(trial.metadata.get("recorded_at").and_then(|v| v.as_str()))
    .fetch_optional(&mut *tx)
    .await?;
    if inserted.is_none() {
        let existing: TrialId =
            sqlx::query_scalar("SELECT id FROM trials WHERE horse_id = $1 AND sha256 = $2")
                .bind(trial.horse_id)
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
    sqlx::query("INSERT INTO trial_uploads (trial_id, raw) VALUES ($1, $2)")
        .bind(trial_id)
        // As a slice: a `Vec<u8>` would be cloned into the arguments (sqlx's `Any` encodes
        // it by copy); the SQLite driver still copies the slice once to send it to its thread.
        .bind(trial.raw.as_ref())
        .execute(&mut *tx)
        .await?;
    let job_id =
        super::jobs::insert_in(&mut tx, JobKind::ProcessTrial, &trial_id, max_attempts, &at)
            .await?;
    tx.commit().await?;
    Ok(Stored::Created { trial_id, job_id })
}

/// The trial with this id, if any.
pub async fn find(pool: &Pool, id: &TrialId) -> Result<Option<Trial>, sqlx::Error> {
    super::optional_row(pool, &format!("{SELECT} FROM trials t WHERE t.id = $1"), id).await
}

/// One page of a horse's trials, oldest first, optionally only those with `status`.
pub async fn list_for_horse(
    pool: &Pool,
    horse_id: &HorseId,
    status: Option<&Status>,
    after: Option<Uuid>,
    limit: u32,
) -> Result<Page<TrialListItem>, sqlx::Error> {
    let sql = format!(
        "{SELECT}, COALESCE(r.model_version, i.model_version) AS model_version,
                COALESCE(r.back_force_peak_n, i.peak_n) AS back_force_peak_n,
                COALESCE(r.dynamic_load_factor, i.dynamic_load_factor) AS dynamic_load_factor,
                COALESCE(r.stride_time_s, 1.0 / i.stride_frequency_hz) AS stride_time_s, r.fit_r
         FROM trials t LEFT JOIN trial_results r ON r.trial_id = t.id
              LEFT JOIN imu_results i ON i.trial_id = t.id
         WHERE t.horse_id = $1 AND ($2 IS NULL OR t.status = $2) AND ($3 IS NULL OR t.id > $3)
         ORDER BY t.id LIMIT $4"
    );
    let query = sqlx::query_as::<_, TrialListItem>(&sql)
        .bind(horse_id)
        .bind(status)
        .bind(after.map(|a| a.to_string()));
    Page::fetch(pool, query, limit, |t| t.trial.id.to_string()).await
}

/// The upload as received.
pub async fn raw(pool: &Pool, id: &TrialId) -> Result<Option<RawUpload>, sqlx::Error> {
    super::optional_row(
        pool,
        "SELECT t.content_type, t.file_name, u.raw FROM trials t JOIN trial_uploads u ON u.trial_id = t.id WHERE t.id = $1",
        id,
    )
    .await
}

/// What asking to reprocess a trial did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Requeued {
    /// A new job was queued.
    Queued {
        job_id: JobId,
    },
    /// The trial already has a queued or running job: that one will do.
    AlreadyActive {
        job_id: JobId,
    },
    QueueFull,
    NotFound,
}

/// Queue the trial for processing again (its results stay until the new ones replace them).
pub async fn requeue(
    pool: &Pool,
    id: &TrialId,
    max_attempts: u32,
    queue_limit: u64,
) -> Result<Requeued, sqlx::Error> {
    let at = now();
    let mut tx = begin_write(pool).await?;
    // Write first (see `db` module doc): mark the trial queued unless a job is active.
    let changed = sqlx::query(
        "UPDATE trials SET status = 'queued', error = NULL, updated_at = $2
         WHERE id = $1 AND NOT EXISTS (SELECT 1 FROM jobs WHERE trial_id = $1 AND status IN ('queued', 'running'))",
    )
    .bind(id)
    .bind(&at)
    .execute(&mut *tx)
    .await?;
    if changed.rows_affected() == 0 {
        let active: Option<JobId> = sqlx::query_scalar(
            "SELECT id FROM jobs WHERE trial_id = $1 AND status IN ('queued', 'running') ORDER BY id DESC LIMIT 1",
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
    let job_id =
        super::jobs::insert_in(&mut tx, JobKind::ProcessTrial, id, max_attempts, &at).await?;
    tx.commit().await?;
    Ok(Requeued::Queued { job_id })
}

/// Everything a worker needs to process a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Work {
    pub trial_id: TrialId,
    pub horse_id: HorseId,
    pub format: Format,
    pub metadata_fields: BTreeMap<String, String>,
    pub options: serde_json::Value,
    pub raw: Vec<u8>,
    pub mass_kg: f64,
    pub breed: String,
}

from_row!(Work {
    trial_id,
    horse_id,
    format,
    metadata_fields: json,
    options: json,
    raw,
    mass_kg,
    breed
});

/// Load a trial's upload with its horse's mass and breed; `None` when the trial is gone.
///
/// A trial stored before `recorded_at` was parsed may hold free text there ("morning
/// session") that the parser now refuses. Such a trial has no normalised `recorded_at`
/// column, and its field is left out of the fields to re-parse, so that reprocessing it
/// still works; the text stays in the stored `metadata` and `metadata_fields`. (The
/// recording time does not enter the model.)
pub async fn work(pool: &Pool, trial_id: &TrialId) -> Result<Option<Work>, sqlx::Error> {
    struct Row {
        work: Work,
        recorded_at: Option<String>,
    }

    from_row!(Row {
        work: flatten,
        recorded_at
    });
    let row = sqlx::query_as::<_, Row>(
        "SELECT t.id AS trial_id, t.horse_id, t.format, t.metadata_fields, t.options, u.raw, h.mass_kg, h.breed,
                t.recorded_at
         FROM trials t JOIN trial_uploads u ON u.trial_id = t.id JOIN horses h ON h.id = t.horse_id
         WHERE t.id = $1",
    )
    .bind(trial_id)
    .fetch_optional(pool)
    .await?;
    Ok(row.map(
        |Row {
             mut work,
             recorded_at,
         }| {
            if recorded_at.is_none() {
                work.metadata_fields
                    .retain(|k, _| !k.trim().eq_ignore_ascii_case("recorded_at"));
            }
            work
        },
    ))
}

/// Exclude the trial from predictions, or include it again; its horse's id, or `None`
/// when there is no such trial. The caller queues the recompute of the horse's breed.
pub async fn set_excluded(
    pool: &Pool,
    trial_id: &TrialId,
    excluded: bool,
) -> Result<Option<HorseId>, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let r: Option<HorseId> = sqlx::query_scalar(
        "UPDATE trials SET excluded = $2, updated_at = $3 WHERE id = $1 RETURNING horse_id",
    )
    .bind(trial_id)
    .bind(i64::from(excluded))
    .bind(now())
    .fetch_optional(&mut *tx)
    .await?;
    tx.commit().await?;
    Ok(r)
}

/// Delete a trial and, by cascade, its upload, result, fit and jobs (a worker processing
/// it stores nothing: `results::store`); its horse's id, or `None` when there was no such
/// trial. The caller queues the recompute of the horse's breed.
pub async fn delete(pool: &Pool, trial_id: &TrialId) -> Result<Option<HorseId>, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let r: Option<HorseId> =
        sqlx::query_scalar("DELETE FROM trials WHERE id = $1 RETURNING horse_id")
            .bind(trial_id)
            .fetch_optional(&mut *tx)
            .await?;
    tx.commit().await?;
    Ok(r)
}

/// Row counts of every table, for tests that check a rejected request stored nothing.
pub async fn table_counts(pool: &Pool) -> Result<Vec<(&'static str, i64)>, sqlx::Error> {
    let mut out = Vec::new();
    for table in [
        "horses",
        "trials",
        "trial_uploads",
        "trial_results",
        "fits",
        "imu_results",
        "predictions",
        "jobs",
        "horse_changes",
        "riders",
        "saved_matches",
        "rider_sessions",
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
    pool: &Pool,
    horse_id: &HorseId,
    sha256: &str,
) -> Result<Option<TrialId>, sqlx::Error> {
    sqlx::query_scalar("SELECT id FROM trials WHERE horse_id = $1 AND sha256 = $2")
        .bind(horse_id)
        .bind(sha256)
        .fetch_optional(pool)
        .await
}

#[cfg(test)]
mod tests;
