//! The stateless model endpoints (`/simulate`, `/fit`, `/inverse-dynamics`): the same JSON
//! as the CLI, through [`crate::requests`]; their `InvalidInput` is a 422 naming the field.

use axum::Json;

use crate::http::ApiError;
use crate::http::extract::ApiJson;
use super::schemas::ProblemDoc;
use crate::requests::fit::{FitRequest, FitResponse};
use crate::requests::inverse_dynamics::{InverseDynamicsRequest, InverseDynamicsResponse};
use crate::requests::simulate::{SimulateRequest, SimulateResponse};

/// The back force for one stride of joint forces and given coefficients (docs/model.md#back-model).
#[utoipa::path(
    post, path = "/api/v1/simulate", tag = "model",
    request_body = SimulateRequest,
    responses(
        (status = 200, description = "The back force and its metrics", body = SimulateResponse),
        (status = 400, description = "The body is not JSON", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 415, description = "The body is not `application/json`", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "A field is missing or wrong (`errors` names it)", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn simulate(
    ApiJson(req): ApiJson<SimulateRequest>,
) -> Result<Json<SimulateResponse>, ApiError> {
    // Linear in the stride's samples (a few hundred): cheaper than a hop to the blocking pool.
    Ok(Json(crate::requests::simulate::simulate(req)?))
}

/// Fit the eight coefficients to a measured back force (docs/model.md#fitting).
#[utoipa::path(
    post, path = "/api/v1/fit", tag = "model",
    request_body = FitRequest,
    responses(
        (status = 200, description = "The fit", body = FitResponse),
        (status = 400, description = "The body is not JSON", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 415, description = "The body is not `application/json`", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "A field is missing or wrong (`errors` names it)", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn fit(ApiJson(req): ApiJson<FitRequest>) -> Result<Json<FitResponse>, ApiError> {
    // A multi-start least-squares fit takes milliseconds: off the async threads.
    let result = tokio::task::spawn_blocking(move || crate::requests::fit::fit(req)).await??;
    Ok(Json(result))
}

/// Joint forces and moments of any planar chain (docs/model.md#kinematics).
#[utoipa::path(
    post, path = "/api/v1/inverse-dynamics", tag = "model",
    request_body = InverseDynamicsRequest,
    responses(
        (status = 200, description = "Loads at each joint", body = InverseDynamicsResponse),
        (status = 400, description = "The body is not JSON", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 415, description = "The body is not `application/json`", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "A field is missing or wrong (`errors` names its path)", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn inverse_dynamics(
    ApiJson(req): ApiJson<InverseDynamicsRequest>,
) -> Result<Json<InverseDynamicsResponse>, ApiError> {
    let result = tokio::task::spawn_blocking(move || {
        crate::requests::inverse_dynamics::inverse_dynamics(&req)
    })
    .await??;
    Ok(Json(result))
}
