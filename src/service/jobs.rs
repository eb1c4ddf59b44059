//! The queue as the front ends see it: a job and how far it got, and the counts that the
//! health and metrics endpoints report.

use super::ServiceError;
use crate::db::{self, Pool, StatusCounts};
use crate::domain::JobId;

pub use crate::db::jobs::Job;

/// The job with this id, if any.
pub async fn find(db: &Pool, id: &JobId) -> Result<Option<Job>, ServiceError> {
    Ok(db::jobs::find(db, id).await?)
}

/// How many jobs wait to run.
pub async fn queue_depth(db: &Pool) -> Result<i64, ServiceError> {
    Ok(db::jobs::queue_depth(db).await?)
}

/// The trial jobs and the recompute jobs, each counted by status.
pub async fn counts(db: &Pool) -> Result<(StatusCounts, StatusCounts), ServiceError> {
    Ok((
        db::jobs::counts(db).await?,
        db::jobs::recompute_counts(db).await?,
    ))
}

/// Whether the database answers.
pub async fn ping(db: &Pool) -> Result<(), ServiceError> {
    Ok(db::ping(db).await?)
}
