//! A horse's stored prediction: what its trials, its breed and its size say its back does.

use super::ServiceError;
use crate::db::{self, Pool};
use crate::domain::HorseId;

pub use crate::db::predictions::{CandidateCache, StoredPrediction};

/// The stored prediction of this horse, if it has one yet.
pub async fn find(db: &Pool, horse_id: &HorseId) -> Result<Option<StoredPrediction>, ServiceError> {
    Ok(db::predictions::find(db, horse_id).await?)
}
