//! A person's corrections to the stored trials (docs/api.md#trials): leave a trial out of
//! the predictions (it stays listed, with its results), take it back in, or delete it with
//! its upload, result and jobs. Each queues the prediction recompute of the horse's breed,
//! because a horse's trials feed its own prediction, its breed's model and the templates of
//! horses without trials. The API's `PATCH`/`DELETE /trials/{id}` and the trial page's
//! buttons both call these.

use crate::db::Pool;
use crate::domain::{HorseId, TrialId};

use super::ServiceError;
use crate::db;
use crate::jobs::Queue;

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
