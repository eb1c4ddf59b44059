//! `/api/v1/jobs/{id}`: a queued piece of work and how far it got.

use axum::extract::{Path, State};
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::schemas::ProblemDoc;
use crate::app::AppState;
use crate::db;
use crate::http::extract::parse_id;
use crate::http::ApiError;

/// What a job does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobKind {
    /// Process one trial (its `trial_id`).
    ProcessTrial,
    /// Recompute the predictions of a breed's horses and the breed models.
    RecomputePredictions,
}

/// Where a job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Queued,
    Running,
    Done,
    Failed,
}

/// A job.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Job {
    #[schema(format = Uuid)]
    pub id: String,
    pub kind: JobKind,
    /// The trial it processes.
    pub trial_id: Option<String>,
    pub status: JobStatus,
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

/// A stored name (`process_trial`, `done`) as its enum; another is a 500 naming the job.
fn stored<T: serde::de::DeserializeOwned>(job: &str, name: &str) -> Result<T, ApiError> {
    serde_json::from_value(serde_json::Value::String(name.to_string()))
        .map_err(|e| ApiError::internal(format!("job {job} has `{name}` stored: {e}")))
}

impl TryFrom<db::jobs::Job> for Job {
    type Error = ApiError;

    fn try_from(j: db::jobs::Job) -> Result<Self, ApiError> {
        Ok(Job {
            kind: stored(&j.id, &j.kind)?,
            status: stored(&j.id, &j.status)?,
            id: j.id,
            trial_id: j.trial_id,
            progress: j.progress,
            attempts: j.attempts,
            max_attempts: j.max_attempts,
            error: j.error,
            created_at: j.created_at,
            started_at: j.started_at,
            finished_at: j.finished_at,
            run_after: j.run_after,
        })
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
    Ok(Json(job.try_into()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_job_kinds_are_the_names_the_queue_stores() {
        for (kind, name) in [
            (JobKind::ProcessTrial, crate::jobs::PROCESS_TRIAL),
            (
                JobKind::RecomputePredictions,
                db::jobs::RECOMPUTE_PREDICTIONS,
            ),
        ] {
            assert_eq!(stored::<JobKind>("j", name).ok(), Some(kind));
        }
        assert!(stored::<JobKind>("j", "something_else").is_err());
    }
}
