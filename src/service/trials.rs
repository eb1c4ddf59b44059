//! A person's corrections to the stored trials (docs/api.md#trials): leave a trial out of
//! the predictions (it stays listed, with its results), take it back in, or delete it with
//! its upload, result and jobs. Each queues the prediction recompute of the horse's breed,
//! because a horse's trials feed its own prediction, its breed's model and the templates of
//! horses without trials. The API's `PATCH`/`DELETE /trials/{id}` and the trial page's
//! buttons both call these.

use crate::db::Pool;
use crate::domain::{HorseId, Status, TrialId};

use super::ServiceError;
use crate::db;
use crate::db::Page;
use crate::jobs::Queue;
use crate::pipeline::TrialResult;

pub use crate::db::imu_results::StoredField;
pub use crate::db::results::StoredSummary;
pub use crate::db::side_text;
pub use crate::db::trials::{RawUpload, Requeued, Trial, TrialListItem};

fn no_trial(id: impl std::fmt::Display) -> ServiceError {
    ServiceError::NotFound(format!("there is no trial `{id}`"))
}

/// Queue the recompute of the breed of the horse a trial belonged to.
async fn recompute_for(db: &Pool, queue: &Queue, horse_id: &HorseId) -> Result<(), ServiceError> {
    if let Some(h) = db::horses::find(db, horse_id).await? {
        crate::jobs::on_horse_changed(db, queue, &[h.breed_key]).await;
    }
    Ok(())
}

/// Leave the trial out of predictions (`excluded`), or use it again; the horse's id.
pub async fn set_excluded(
    db: &Pool,
    queue: &Queue,
    trial_id: &TrialId,
    excluded: bool,
) -> Result<HorseId, ServiceError> {
    let horse_id = db::trials::set_excluded(db, trial_id, excluded)
        .await?
        .ok_or_else(|| no_trial(trial_id))?;
    tracing::info!(trial.id = %trial_id, excluded, "trial exclusion changed");
    recompute_for(db, queue, &horse_id).await?;
    Ok(horse_id)
}

/// Delete the trial with its upload, result, fit and jobs; the horse's id.
pub async fn delete(db: &Pool, queue: &Queue, trial_id: &TrialId) -> Result<HorseId, ServiceError> {
    let horse_id = db::trials::delete(db, trial_id)
        .await?
        .ok_or_else(|| no_trial(trial_id))?;
    tracing::info!(trial.id = %trial_id, horse.id = %horse_id, "trial deleted");
    recompute_for(db, queue, &horse_id).await?;
    Ok(horse_id)
}

/// The trial with this id, if any.
pub async fn find(db: &Pool, id: &TrialId) -> Result<Option<Trial>, ServiceError> {
    Ok(db::trials::find(db, id).await?)
}

/// One page of a horse's trials with their headline results, oldest first; only those of
/// `status` when given.
pub async fn list_for_horse(
    db: &Pool,
    horse_id: &HorseId,
    status: Option<&Status>,
    after: Option<uuid::Uuid>,
    limit: u32,
) -> Result<Page<TrialListItem>, ServiceError> {
    Ok(db::trials::list_for_horse(db, horse_id, status, after, limit).await?)
}

/// The upload as it was received.
pub async fn raw(db: &Pool, id: &TrialId) -> Result<Option<RawUpload>, ServiceError> {
    Ok(db::trials::raw(db, id).await?)
}

/// Queue the trial to be processed again, unless a job for it is already waiting or running.
pub async fn requeue(
    db: &Pool,
    id: &TrialId,
    max_attempts: u32,
    queue_limit: u64,
) -> Result<Requeued, ServiceError> {
    Ok(db::trials::requeue(db, id, max_attempts, queue_limit).await?)
}

/// A lab trial's whole result, series included, if it has one.
pub async fn result(db: &Pool, id: &TrialId) -> Result<Option<TrialResult>, ServiceError> {
    Ok(db::results::find_full(db, id).await?)
}

/// A lab trial's result without its series, if it has one.
pub async fn summary(db: &Pool, id: &TrialId) -> Result<Option<StoredSummary>, ServiceError> {
    Ok(db::results::find_summary(db, id).await?)
}

/// A lab trial's series as the JSON text stored, if it has one.
pub async fn series_json(db: &Pool, id: &TrialId) -> Result<Option<String>, ServiceError> {
    Ok(db::results::find_series_json(db, id).await?)
}

/// A phone recording's field analysis, if it has one.
pub async fn field_result(db: &Pool, id: &TrialId) -> Result<Option<StoredField>, ServiceError> {
    Ok(db::imu_results::find(db, id).await?)
}
