//! Predictions, breed models and horse–rider matching (API.md "Predictions and breeds",
//! "Matching"): read the predictions the workers stored ([`crate::jobs::on_horse_changed`])
//! and run the pure model on them.

use axum::extract::{Path, State};
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use axum::Json;

use super::error::ApiError;
use super::extract::{parse_id, ApiJson};
use super::horses::no_horse;
use super::schemas::ProblemDoc;
use super::AppState;
use crate::db;
use crate::model::prediction::{breed_models, BreedModel, Prediction};
use crate::requests::matching::{run_match, MatchRequest, MatchResponse};
use crate::web::plot::profile_plot_svg;

/// The stored prediction of a horse, or a 404 saying why there is none.
async fn stored(state: &AppState, id: &str) -> Result<(String, Prediction), ApiError> {
    let horse = db::horses::find(&state.db, id)
        .await?
        .ok_or_else(|| no_horse(id))?;
    match db::predictions::find(&state.db, id).await? {
        Some(p) => Ok((horse.name, p.prediction)),
        None => Err(ApiError::not_found(format!(
            "horse `{id}` has no prediction yet: nothing can be predicted until a trial with joint forces \
             (a processed trial with markers) exists for it, its breed or any horse; {} of its trials are queued or running",
            horse.trials.queued + horse.trials.running
        ))),
    }
}

/// A horse's predicted back force (MODEL.md §8).
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/prediction", tag = "predictions",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 200, description = "The prediction: source, coefficients, 101-point profile, metrics, load, uncertainty, provenance", body = serde_json::Value),
        (status = 404, description = "No such horse, or nothing can be predicted yet (the reason says which)", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_prediction(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Prediction>, ApiError> {
    let id = parse_id(&id, "horse")?;
    Ok(Json(stored(&state, &id).await?.1))
}

/// A labelled SVG plot of a horse's predicted back force, with its uncertainty band.
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/prediction/plot.svg", tag = "predictions",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 200, description = "The plot", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such horse, or no prediction yet", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_prediction_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id, "horse")?;
    let (name, p) = stored(&state, &id).await?;
    let title = format!("{name}: predicted back force ({:?})", p.source);
    let svg = tokio::task::spawn_blocking(move || {
        let band = p
            .uncertainty
            .band
            .as_ref()
            .map(|b| (b.lower_n.as_slice(), b.upper_n.as_slice()));
        profile_plot_svg(&p.profile.phase_pct, &p.profile.back_force_n, band, &title)
    })
    .await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("image/svg+xml"),
        )],
        svg,
    )
        .into_response())
}

/// The breed models of the stored population.
#[utoipa::path(
    get, path = "/api/v1/breeds", tag = "predictions",
    responses(
        (status = 200, description = "Per breed: horse and fitted-horse counts, κ springs (k = κ·M), damper means, spreads, and the horses they came from", body = serde_json::Value),
    )
)]
pub async fn list_breeds(State(state): State<AppState>) -> Result<Json<Vec<BreedModel>>, ApiError> {
    let population = db::predictions::population(&state.db).await?;
    let models = tokio::task::spawn_blocking(move || breed_models(&population)).await?;
    Ok(Json(models))
}

/// Rank the stored horses for a rider (API.md "Matching").
#[utoipa::path(
    post, path = "/api/v1/matches", tag = "predictions",
    request_body = serde_json::Value,
    responses(
        (status = 200, description = "Ranked horses, best first, and excluded horses with their reasons", body = serde_json::Value),
        (status = 400, description = "The body is not JSON", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 415, description = "The body is not `application/json`", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "A field is missing or wrong (`errors` names it)", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn create_match(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<MatchRequest>,
) -> Result<Json<MatchResponse>, ApiError> {
    let candidates = db::predictions::candidates(&state.db).await?;
    let response = tokio::task::spawn_blocking(move || run_match(&req, &candidates)).await??;
    Ok(Json(response))
}
