//! `/api/v1/jobs/{id}`: a queued piece of work and how far it got.

use axum::extract::{Path, State};
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

use crate::app::AppState;
use crate::http::ApiError;
use crate::http::extract::parse_id;
use super::schemas::ProblemDoc;
use crate::db;

/// A job.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Job {
    #[schema(format = Uuid)]
    pub id: String,
    /// `process_trial`.
    pub kind: String,
    /// The trial it processes.
    pub trial_id: Option<String>,
    /// `queued`, `running`, `done` or `failed`.
    pub status: String,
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

impl From<db::jobs::Job> for Job {
    fn from(j: db::jobs::Job) -> Self {
        Job {
            id: j.id,
            kind: j.kind,
            trial_id: j.trial_id,
            status: j.status,
            progress: j.progress,
            attempts: j.attempts,
            max_attempts: j.max_attempts,
            error: j.error,
            created_at: j.created_at,
            started_at: j.started_at,
            finished_at: j.finished_at,
            run_after: j.run_after,
        }
    }
}

/// Where a job lives.
pub fn job_location(id: &str) -> String {
    format!("/api/v1/jobs/{id}")
}

/// Find a job.
#[utoipa::path(
    get, path = "/api/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job", body = Job),
        (status = 404, description = "No such job", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_job(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Job>, ApiError> {
    let id = parse_id(&id, "job")?;
    let job = db::jobs::find(&state.db, &id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("there is no job `{id}`")))?;
    Ok(Json(job.into()))
}
