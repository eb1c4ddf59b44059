//! `PATCH /api/v1/trials/{id}` (leave a trial out of predictions, or take it back) and
//! `DELETE /api/v1/trials/{id}`, through [`crate::service::trials`].

use crate::domain::TrialId;
use axum::extract::State;
use axum::http::StatusCode;
use axum::Json;
use serde::Deserialize;
use utoipa::ToSchema;

use super::types::Trial;
use super::view::{trial_view, NoSuchTrial};
use crate::app::AppState;
use crate::http::extract::{ApiJson, IdPath};
use crate::http::ApiError;
use crate::service::trials;

/// `PATCH /trials/{id}` body.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrialChange {
    /// True: leave the trial out of the horse's prediction, its breed's model and the
    /// templates (it stays listed, with its results); false: use it again.
    pub excluded: bool,
}

/// Leave a trial out of predictions, or use it again; the predictions of its horse's breed
/// are recomputed.
#[utoipa::path(
    patch, path = "/api/v1/trials/{id}", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    request_body = TrialChange,
    responses(
        (status = 200, description = "The trial, with `excluded` as asked", body = Trial),
        NoSuchTrial,
        (status = 422, description = "The body is not `{\"excluded\": true|false}`"),
    )
)]
pub async fn update_trial(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
    ApiJson(body): ApiJson<TrialChange>,
) -> Result<Json<Trial>, ApiError> {
    trials::set_excluded(&state.db, &state.queue, &id, body.excluded).await?;
    Ok(Json(trial_view(&state, &id).await?))
}

/// Delete a trial with its upload, result, fit and jobs; the predictions of its horse's
/// breed are recomputed.
#[utoipa::path(
    delete, path = "/api/v1/trials/{id}", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    responses(
        (status = 204, description = "Deleted"),
        NoSuchTrial,
    )
)]
pub async fn delete_trial(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
) -> Result<StatusCode, ApiError> {
    trials::delete(&state.db, &state.queue, &id).await?;
    Ok(StatusCode::NO_CONTENT)
}
