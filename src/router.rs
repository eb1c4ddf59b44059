//! The whole HTTP service, composed (as crates.io's `router.rs`): the route list of the
//! JSON API ([`crate::api`]), the pages ([`crate::web`]), the OpenAPI document, and the
//! layers every request passes through.
//!
//! [`app`] builds the service as an axum [`Router`] (tests drive it with `oneshot`);
//! [`openapi`] is the OpenAPI 3.1 document it serves at `/openapi.json`, built from the same
//! route list (utoipa-axum's `OpenApiRouter`), so a route cannot be missing from it.
//!
//! Layers, outermost first: request id (`x-request-id`, the client's when it is at most 64
//! visible ASCII characters, else a new one) → request span → the id copied to the
//! response → security headers (CSP, `X-Frame-Options`, `Referrer-Policy`,
//! `Permissions-Policy`) → metrics by route → gzip compression → problem+json for
//! every error → catch panics (500) → timeout (503) → authentication and roles
//! ([`crate::http::access`]: 401, 403, the CSRF check of session writes) → body limit
//! (413) → the handlers. `Authorization`, `Cookie` and `Set-Cookie` are marked sensitive
//! first, so no layer's log shows them.

use axum::extract::DefaultBodyLimit;
use axum::http::{header, Request, StatusCode};
use axum::Router;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::sensitive_headers::{
    SetSensitiveRequestHeadersLayer, SetSensitiveResponseHeadersLayer,
};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::Level;
use utoipa::openapi::{Content, OpenApi as OpenApiDoc, Ref, RefOr, ResponseBuilder};
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

use crate::api::{
    horse_records, horses, jobs, model, ops, predictions, riders, schemas, tokens, trials,
};
use crate::app::AppState;
use crate::http::{access, error, layers, BODY_LIMIT_BYTES};

#[derive(OpenApi)]
#[openapi(
    info(
        title = "horseback",
        description = "Which horse suits which rider: upload gait trials of horses; horseback runs 2D inverse dynamics of the limbs and a spring-damper model of the back, fits the back model to measured back forces, and reports the forces the back passes on to a rider.\n\nEvery error is RFC 9457 `application/problem+json`; validation errors list `errors: [{field | column, line?, message}]`. Lists take `limit` (default 50, at most 500) and `after` (the previous page's `next`).",
        license(name = "MIT OR Apache-2.0"),
    ),
    tags(
        (name = "horses", description = "Horses and their summaries"),
        (name = "trials", description = "Trial uploads (docs/trial-format.md), their processing and results"),
        (name = "jobs", description = "The persistent job queue"),
        (name = "predictions", description = "Predicted back forces, breed models and horse-rider matching"),
        (name = "model", description = "Stateless model operations, for researchers, scripts and checks"),
        (name = "operations", description = "Health, readiness, metrics"),
        (name = "tokens", description = "API tokens (admin): list, make, revoke"),
        (name = "riders", description = "Riders and their needs, saved matches, sessions with outcomes (editor or admin: personal data)"),
    ),
    components(schemas(schemas::ProblemDoc, schemas::ProblemItemDoc))
)]
struct ApiDoc;

/// Every route, with its OpenAPI operation (one flat list: every path and its operation in one place).
fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(horses::list_horses, horses::create_horse))
        .routes(routes!(
            horses::find_horse,
            horses::update_horse,
            horses::delete_horse
        ))
        .routes(routes!(horse_records::list_horses_csv))
        .routes(routes!(horse_records::find_horse_history))
        .routes(routes!(horse_records::find_horse_history_plot))
        .routes(routes!(horse_records::find_compare_plot))
        .routes(routes!(trials::list_trials, trials::create_trial))
        .routes(routes!(
            trials::find_trial,
            trials::changes::update_trial,
            trials::changes::delete_trial
        ))
        .routes(routes!(trials::find_trial_series))
        .routes(routes!(trials::find_trial_raw))
        .routes(routes!(trials::reprocess_trial))
        .routes(routes!(trials::find_trial_plot))
        .routes(routes!(predictions::find_prediction))
        .routes(routes!(predictions::find_prediction_plot))
        .routes(routes!(predictions::list_breeds))
        .routes(routes!(predictions::create_match))
        .routes(routes!(jobs::find_job))
        .routes(routes!(model::simulate))
        .routes(routes!(model::fit))
        .routes(routes!(model::inverse_dynamics))
        .routes(routes!(ops::healthz))
        .routes(routes!(ops::readyz))
        .routes(routes!(ops::metrics))
        .routes(routes!(tokens::list_tokens, tokens::create_token))
        .routes(routes!(tokens::revoke_token))
        .routes(routes!(riders::list_riders, riders::create_rider))
        .routes(routes!(
            riders::find_rider,
            riders::update_rider,
            riders::delete_rider
        ))
        .routes(routes!(
            riders::list_rider_matches,
            riders::create_rider_match
        ))
        .routes(routes!(riders::find_rider_match))
        .routes(routes!(riders::find_rider_match_csv))
        .routes(routes!(
            riders::list_rider_sessions,
            riders::create_rider_session
        ))
        .routes(routes!(riders::list_rider_sessions_csv))
}

/// The OpenAPI 3.1 document of the API (what `/openapi.json` serves).
pub fn openapi() -> OpenApiDoc {
    let (_, api) = routes().split_for_parts();
    finish(api)
}

/// Add what every operation can answer, whatever the handler: 500 (an internal error),
/// 429 (the address is braked for failed sign-ins), 503 (a timeout, or the database busy), 414 (an address too long for hyper) and, for operations with a body, 413 (the
/// body limit), 400 (an unreadable body) and 415 (a Content-Type it does not take).
fn finish(mut api: OpenApiDoc) -> OpenApiDoc {
    api.info.version = env!("CARGO_PKG_VERSION").to_string();
    crate::api::security::document(&mut api);
    let problem = |description: &str| -> RefOr<utoipa::openapi::Response> {
        ResponseBuilder::new()
            .description(description)
            .content(
                error::PROBLEM_JSON,
                Content::new(Some(Ref::from_schema_name("Problem"))),
            )
            .build()
            .into()
    };
    for item in api.paths.paths.values_mut() {
        let ops = [
            &mut item.get,
            &mut item.delete,
            &mut item.post,
            &mut item.patch,
            &mut item.put,
        ];
        for op in ops {
            let Some(op) = op.as_mut() else { continue };
            let has_body = op.request_body.is_some();
            let r = &mut op.responses.responses;
            // Every error an operation declares is a problem: the operations give only the
            // status and what it means there, and the one problem body is added here.
            for (status, response) in r.iter_mut() {
                if let (true, RefOr::T(response)) = (is_problem_status(status), response) {
                    if response.content.is_empty() {
                        response.content.insert(
                            error::PROBLEM_JSON.to_string(),
                            Content::new(Some(Ref::from_schema_name("Problem"))),
                        );
                    }
                }
            }
            r.entry("500".into()).or_insert_with(|| {
                problem("An internal error (logged with the request id; the cause is not sent)")
            });
            r.entry("431".into())
                .or_insert_with(|| problem("The request's header fields are over 32 KiB in total"));
            // The brake on failed sign-ins, before any lookup (crate::auth::brake).
            r.entry("429".into()).or_insert_with(|| {
                problem("Too many bearer tokens or sign-ins that signed no one in came from this address; retry after `Retry-After` seconds")
            });
            r.entry("503".into()).or_insert_with(|| {
                problem("The request timed out, or the database was busy: retry")
            });
            // hyper answers this itself, before any layer of ours, with no body.
            r.entry("414".into()).or_insert_with(|| {
                ResponseBuilder::new()
                    .description("The address (path and query) is longer than the server reads (64 KiB); no body")
                    .build()
                    .into()
            });
            if has_body {
                r.entry("413".into())
                    .or_insert_with(|| problem("The body is larger than the server accepts"));
                r.entry("400".into())
                    .or_insert_with(|| problem("The body could not be read"));
                r.entry("415".into()).or_insert_with(|| {
                    problem("The body's Content-Type is not one this operation takes")
                });
            }
        }
    }
    api
}

/// Whether an answer of this status carries a problem body: every 4xx and 5xx but 414,
/// which hyper answers itself without one.
fn is_problem_status(status: &str) -> bool {
    status.starts_with(['4', '5']) && status != "414"
}

/// The whole HTTP service over `state`.
pub fn app(state: AppState) -> Router {
    let (router, api) = routes().split_for_parts();
    let api = finish(api);
    let timeout = state.config.request_timeout;
    router
        .merge(SwaggerUi::new("/docs").url("/openapi.json", api))
        .merge(crate::web::routes())
        // Unknown paths: an HTML page for browsers, problem+json for everyone else.
        .fallback(crate::web::help::not_found)
        .layer(
            ServiceBuilder::new()
                .layer(SetSensitiveRequestHeadersLayer::new([header::AUTHORIZATION, header::COOKIE]))
                .layer(SetSensitiveResponseHeadersLayer::new([header::SET_COOKIE]))
                // Before the request id is added: the limit is on what the client sent.
                .layer(axum::middleware::from_fn(layers::header_limit))
                .layer(axum::middleware::from_fn(layers::request_id_check))
                .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
                .layer(
                    TraceLayer::new_for_http()
                        .make_span_with(|req: &Request<axum::body::Body>| {
                            let id = req
                                .headers()
                                .get("x-request-id")
                                .and_then(|v| v.to_str().ok())
                                .unwrap_or("-");
                            tracing::info_span!("request", method = %req.method(), path = %req.uri().path(), request.id = %id)
                        })
                        .on_response(DefaultOnResponse::new().level(Level::INFO)),
                )
                .layer(PropagateRequestIdLayer::x_request_id())
                .layer(axum::middleware::from_fn(layers::security_headers))
                .layer(axum::middleware::from_fn_with_state(state.clone(), layers::track_metrics))
                // Fastest: a match answer over 10,000 horses is ~150 kB of JSON, and the
                // default gzip level cost 3 ms of CPU per answer (docs/PERFORMANCE.md).
                .layer(CompressionLayer::new().quality(tower_http::CompressionLevel::Fastest))
                .layer(axum::middleware::from_fn(layers::problem_json))
                .layer(CatchPanicLayer::custom(layers::panic_response))
                .layer(TimeoutLayer::with_status_code(StatusCode::SERVICE_UNAVAILABLE, timeout))
                .layer(axum::middleware::from_fn_with_state(state.clone(), access::authenticate))
                .layer(DefaultBodyLimit::max(BODY_LIMIT_BYTES))
                .layer(RequestBodyLimitLayer::new(BODY_LIMIT_BYTES)),
        )
        .with_state(state)
}
