//! The stateless model endpoints (`/simulate`, `/fit`, `/inverse-dynamics`): the same JSON
//! as the CLI, through [`crate::requests`]; their `InvalidInput` is a 422 naming the field.
//!
//! Their inputs are bounded by what a trial can hold (the request types say how far), and
//! the two that compute for long (`/fit`, `/inverse-dynamics`) run on the compute pool
//! shared with the workers ([`crate::jobs::pool`]): a full pool answers 503 with
//! `Retry-After`. A fit given up (its client gone, or the request timed out) is cancelled
//! when the handler's future is dropped, and stops within one iteration.

use axum::extract::State;
use axum::Json;

use super::schemas::{ComputeBusy, JsonBodyRefused, OverOneStride};
use crate::app::AppState;
use crate::jobs::pool::{Busy, BUSY_RETRY_AFTER_S, REQUEST_WAIT};
use crate::model::cancel::Cancel;

use crate::http::extract::{ApiJson, STRIDE_BODY_LIMIT_BYTES};
use crate::http::ApiError;
use crate::requests::fit::{FitRequest, FitResponse};
use crate::requests::inverse_dynamics::{InverseDynamicsRequest, InverseDynamicsResponse};
use crate::requests::simulate::{SimulateRequest, SimulateResponse};

/// The back force for one stride of joint forces and given coefficients (docs/model.md#back-model).
#[utoipa::path(
    post, path = "/api/v1/simulate", tag = "model",
    request_body = SimulateRequest,
    responses(
        (status = 200, description = "The back force and its metrics", body = SimulateResponse),
        (status = 422, description = "A field is missing or wrong (`errors` names it); more than 10,000 samples"),
        JsonBodyRefused, OverOneStride,
    )
)]
pub async fn simulate(
    ApiJson(req): ApiJson<SimulateRequest, STRIDE_BODY_LIMIT_BYTES>,
) -> Result<Json<SimulateResponse>, ApiError> {
    // Linear in the stride's samples (a few hundred, at most 10,000: well under a
    // millisecond): cheaper than a hop to the compute pool.
    Ok(Json(crate::requests::simulate::simulate(req)?))
}

/// Fit the eight coefficients to a measured back force (docs/model.md#fitting).
#[utoipa::path(
    post, path = "/api/v1/fit", tag = "model",
    request_body = FitRequest,
    responses(
        (status = 200, description = "The fit", body = FitResponse),
        (status = 422, description = "A field is missing or wrong (`errors` names it); more than 10,000 samples"),
        JsonBodyRefused, OverOneStride, ComputeBusy,
    )
)]
pub async fn fit(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<FitRequest, STRIDE_BODY_LIMIT_BYTES>,
) -> Result<Json<FitResponse>, ApiError> {
    // A multi-start least-squares fit takes milliseconds to seconds: off the async threads,
    // and stopped if this future is dropped.
    let cancel = Cancel::new();
    let _stop_when_dropped = cancel.on_drop();
    let run = move || crate::requests::fit::fit_until(req, Some(cancel));
    Ok(Json(on_pool(&state, run).await?))
}

/// `run` on the compute pool, waiting at most [`REQUEST_WAIT`] for a slot: a pool that
/// stays full is a 503 with `Retry-After`.
async fn on_pool<T, E>(
    state: &AppState,
    run: impl FnOnce() -> Result<T, E> + Send + 'static,
) -> Result<T, ApiError>
where
    T: Send + 'static,
    E: Send + 'static,
    ApiError: From<E>,
{
    let busy = |e: Busy| {
        ApiError::unavailable(
            format!("the server is computing as much as it can at once ({e}); try again"),
            BUSY_RETRY_AFTER_S,
        )
    };
    Ok(state
        .queue
        .compute
        .run_within(REQUEST_WAIT, run)
        .await
        .map_err(busy)???)
}

/// Joint forces and moments of any planar chain (docs/model.md#kinematics).
#[utoipa::path(
    post, path = "/api/v1/inverse-dynamics", tag = "model",
    request_body = InverseDynamicsRequest,
    responses(
        (status = 200, description = "Loads at each joint", body = InverseDynamicsResponse),
        (status = 422, description = "A field is missing or wrong (`errors` names its path); more than 1,000,000 frames or 32 segments"),
        JsonBodyRefused, ComputeBusy,
    )
)]
pub async fn inverse_dynamics(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<InverseDynamicsRequest>,
) -> Result<Json<InverseDynamicsResponse>, ApiError> {
    // Linear in frames × segments, both bounded: not worth a cancellation check.
    let run = move || crate::requests::inverse_dynamics::inverse_dynamics(&req);
    Ok(Json(on_pool(&state, run).await?))
}
