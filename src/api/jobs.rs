//! `/api/v1/jobs/{id}`: a queued piece of work and how far it got.

use axum::extract::State;
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

use crate::app::AppState;
use crate::domain::{JobId, JobKind, Status, TrialId};
use crate::http::extract::IdPath;
use crate::http::ApiError;

/// A job.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Job {
    #[schema(format = Uuid)]
    pub id: JobId,
    pub kind: JobKind,
    /// The trial it processes.
    pub trial_id: Option<TrialId>,
    pub status: Status,
    /// 0 to 1.
    pub progress: f64,
    /// Runs so far (a transient failure is retried with backoff).
    pub attempts: i64,
    pub max_attempts: i64,
    /// Why it failed, or the last transient error while it is retried.
    pub error: Option<String>,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub started_at: Option<String>,
    #[schema(format = DateTime)]
    pub finished_at: Option<String>,
    /// Not run before this time (retry backoff).
    #[schema(format = DateTime)]
    pub run_after: String,
}

from_fields!(crate::service::jobs::Job => Job {
    id, kind, trial_id, status, progress, attempts, max_attempts, error,
    created_at, started_at, finished_at, run_after,
});

/// Where a job lives.
pub fn job_location(id: &JobId) -> String {
    format!("/api/v1/jobs/{id}")
}

/// Find a job.
#[utoipa::path(
    get, path = "/api/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job", body = Job),
        (status = 404, description = "No such job"),
    )
)]
pub async fn find_job(
    State(state): State<AppState>,
    IdPath(id): IdPath<JobId>,
) -> Result<Json<Job>, ApiError> {
    let job = crate::service::jobs::find(&state.db, &id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("there is no job `{id}`")))?;
    Ok(Json(job.into()))
}
