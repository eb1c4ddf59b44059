//! The `imu_results` table: the field analysis of a phone recording
//! ([`crate::pipeline::field::FieldResult`]), written in one short transaction together
//! with the job's and the trial's `done`, as a lab result is ([`super::results::store`]).

use crate::db::Pool;
use crate::domain::{HorseId, TrialId};

use super::jobs::Claimed;
use super::results::Stored;
use super::{begin_write_derived, now};
use crate::pipeline::field::FieldResult;

/// A stored field analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredField {
    pub trial_id: TrialId,
    pub model_version: String,
    pub computed_at: String,
    pub result: FieldResult,
}

/// Store the field analysis of a claimed job, mark the job and its trial `done`, and queue
/// the recompute of `breed_key`'s predictions, in one transaction, as a lab result is
/// ([`super::results::store`]); [`Stored::NotHeld`] when this worker no longer holds the
/// job: nothing stored.
pub async fn store(
    pool: &Pool,
    job: &Claimed,
    worker: &str,
    trial_id: &TrialId,
    model_version: &str,
    result: &FieldResult,
    breed_key: &str,
) -> Result<Stored, sqlx::Error> {
    let encoded = serde_json::to_string(result).map_err(|e| sqlx::Error::Encode(Box::new(e)))?;
    let m = &result.profile.metrics;
    let at = now();
    let mut tx = begin_write_derived(pool).await?;
    if !super::results::mark_done(&mut tx, job, worker, trial_id, &at).await? {
        tx.rollback().await?;
        return Ok(Stored::NotHeld);
    }
    sqlx::query(
        "INSERT INTO imu_results (trial_id, model_version, source_format, load_kg, stride_frequency_hz,
            peak_n, mean_n, range_n, dynamic_load_factor, strides, profile, computed_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12)
         ON CONFLICT (trial_id) DO UPDATE SET
            model_version = excluded.model_version, source_format = excluded.source_format,
            load_kg = excluded.load_kg, stride_frequency_hz = excluded.stride_frequency_hz,
            peak_n = excluded.peak_n, mean_n = excluded.mean_n, range_n = excluded.range_n,
            dynamic_load_factor = excluded.dynamic_load_factor, strides = excluded.strides,
            profile = excluded.profile, computed_at = excluded.computed_at",
    )
    .bind(trial_id)
    .bind(model_version)
    .bind(result.format.as_str())
    .bind(m.load_kg.unwrap_or(crate::model::imu::REFERENCE_LOAD_KG))
    .bind(m.stride_frequency_hz)
    .bind(m.peak_n)
    .bind(m.mean_n)
    .bind(m.range_n)
    .bind(super::real(m.dynamic_load_factor.filter(|v| v.is_finite())))
    .bind(result.profile.strides as i64)
    .bind(&encoded)
    .bind(&at)
    .execute(&mut *tx)
    .await?;
    super::results::commit_stored(tx, breed_key, &at).await
}

fn decode(
    trial_id: TrialId,
    model_version: String,
    computed_at: String,
    json: &str,
) -> Result<StoredField, sqlx::Error> {
    let result = serde_json::from_str(json).map_err(|e| sqlx::Error::Decode(Box::new(e)))?;
    Ok(StoredField {
        trial_id,
        model_version,
        computed_at,
        result,
    })
}

/// The stored field analysis of a trial, if it has one.
pub async fn find(pool: &Pool, trial_id: &TrialId) -> Result<Option<StoredField>, sqlx::Error> {
    let row: Option<(TrialId, String, String, String)> = super::optional_row(
        pool,
        "SELECT trial_id, model_version, computed_at, profile FROM imu_results WHERE trial_id = $1",
        trial_id,
    )
    .await?;
    row.map(|(t, v, c, p)| decode(t, v, c, &p)).transpose()
}

/// The field analyses of every horse's phone recordings that are done and not left out
/// of the predictions, by horse then trial id: what a prediction draws on.
pub async fn usable_by_horse(pool: &Pool) -> Result<Vec<(HorseId, StoredField)>, sqlx::Error> {
    let rows: Vec<(HorseId, TrialId, String, String, String)> = sqlx::query_as(
        "SELECT t.horse_id, r.trial_id, r.model_version, r.computed_at, r.profile
         FROM imu_results r JOIN trials t ON t.id = r.trial_id
         WHERE t.status = 'done' AND t.excluded = 0
         ORDER BY t.horse_id, r.trial_id",
    )
    .fetch_all(pool)
    .await?;
    rows.into_iter()
        .map(|(h, t, v, c, p)| Ok((h, decode(t, v, c, &p)?)))
        .collect()
}
