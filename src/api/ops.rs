//! Operations: liveness, readiness, metrics.

use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

use crate::app::AppState;
use crate::http::ApiError;

/// The process is up.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: String,
    /// The crate version.
    pub version: String,
}

/// Live workers of the pool.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct WorkerCounts {
    pub alive: usize,
    pub started: usize,
}

/// Ready to serve: the database answers and the workers run.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Readiness {
    /// `ready`.
    pub status: String,
    pub workers: WorkerCounts,
    /// Jobs waiting to run.
    pub queue_depth: i64,
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Up", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok".to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
    })
}

/// Readiness: the database is reachable and the worker pool is running.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Ready", body = Readiness),
        (status = 503, description = "Not ready: the database does not answer, the workers stopped, or the server is shutting down"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Readiness>, ApiError> {
    if state.shutting_down.load(Ordering::SeqCst) {
        return Err(ApiError::unavailable("the server is shutting down", 5));
    }
    let queue_depth = match crate::service::jobs::ping(&state.db).await {
        Ok(()) => crate::service::jobs::queue_depth(&state.db).await?,
        Err(e) => {
            return Err(ApiError {
                cause: Some(e.to_string()),
                ..ApiError::unavailable("the database does not answer", 5)
            })
        }
    };
    let (alive, started) = state.queue.workers();
    if (started == 0 && !state.queue.http_only()) || alive < started {
        return Err(ApiError::unavailable(
            format!("{alive} of {started} workers are running; uploads would not be processed"),
            5,
        ));
    }
    Ok(Json(Readiness {
        status: "ready".to_string(),
        workers: WorkerCounts { alive, started },
        queue_depth,
    }))
}

/// Prometheus metrics (text exposition format 0.0.4).
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Requests and latency by route and status, queue depth, trial and recompute jobs by status, outcomes", content_type = "text/plain", body = String)))]
pub async fn metrics(State(state): State<AppState>) -> Result<Response, ApiError> {
    let (jobs, recompute) = crate::service::jobs::counts(&state.db).await?;
    let text = crate::telemetry::render(&state.metrics, &state.queue, jobs, recompute);
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
        )],
        text,
    )
        .into_response())
}
