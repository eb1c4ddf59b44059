//! The middleware of our own (tower-http supplies the rest; [`crate::router::app`] stacks
//! them): metrics per route, problem+json for every error whoever made it, the log line for
//! 5xx causes. Authentication is [`super::access::authenticate`].

use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::http::{header, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::{problem_response, InternalCause, PROBLEM_JSON};
use crate::app::AppState;

/// Count the request and its latency under its route pattern.
pub async fn track_metrics(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let started = Instant::now();
    let method = req.method().clone();
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str().to_string())
        .unwrap_or_else(|| "unmatched".to_string());
    let response = next.run(req).await;
    state.metrics.record(
        method.as_str(),
        &route,
        response.status().as_u16(),
        started.elapsed().as_secs_f64(),
    );
    response
}

/// The total size of a request's header fields as sent: name, `": "`, value, CRLF each.
pub fn header_bytes(headers: &axum::http::HeaderMap) -> usize {
    headers
        .iter()
        .map(|(name, value)| name.as_str().len() + value.len() + 4)
        .sum()
}

/// Answer 431 when the request's header fields are over [`super::HEADER_LIMIT_BYTES`] in
/// total, before anything reads them (the authentication layer looks tokens up) and
/// before the request id is added (the limit is on what the client sent), so the answer is
/// logged here, without the request's span.
pub async fn header_limit(req: Request, next: Next) -> Response {
    let size = header_bytes(req.headers());
    if size > super::HEADER_LIMIT_BYTES {
        tracing::info!(method = %req.method(), path = %req.uri().path(), header_bytes = size, status = 431, "request headers too large");
        return super::ApiError::new(
            StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            "headers-too-large",
            format!(
                "the request's header fields are {size} bytes in total; this server takes at most {} bytes ({} KiB): send fewer or shorter headers (a large Cookie header, perhaps: clear this site's cookies)",
                super::HEADER_LIMIT_BYTES,
                super::HEADER_LIMIT_BYTES >> 10
            ),
        )
        .into_response();
    }
    next.run(req).await
}

/// The Content-Security-Policy of every answer. The pages load their one stylesheet and
/// one script from `/static/` and have no inline script, style or event handler; their
/// plots are images from this server. The API documentation (`/docs`, Swagger UI) loads
/// its scripts and styles from `/docs/` and draws its icons from `data:` images. Nothing
/// may frame a page (`frame-ancestors`), and forms post only here.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; img-src 'self' data:; object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// The policy of `/docs…`: [`CONTENT_SECURITY_POLICY`] and the one inline style that
/// Swagger UI's bundle (utoipa-swagger-ui's vendored copy) injects, allowed by its hash
/// alone. A new Swagger UI with another style shows as a violation in the Chromium test.
pub const DOCS_CONTENT_SECURITY_POLICY: &str = "default-src 'self'; img-src 'self' data:; style-src 'self' 'sha256-RL3ie0nH+Lzz2YNqQN83mnU0J1ot4QL7b99vMdIX99w='; object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// The browser features no page uses, turned off for this origin and anything it embeds.
pub const PERMISSIONS_POLICY: &str = "camera=(), microphone=(), geolocation=(), payment=(), usb=()";

/// Security headers on every answer (a handler's own value wins): the CSP above,
/// `X-Frame-Options: DENY` for browsers that predate `frame-ancestors`, no referrer sent
/// to other sites (a horse's or rider's id is in the path), and the permissions policy.
pub async fn security_headers(req: Request, next: Next) -> Response {
    let docs = req.uri().path() == "/docs" || req.uri().path().starts_with("/docs/");
    let mut response = next.run(req).await;
    let h = response.headers_mut();
    let csp = if docs {
        DOCS_CONTENT_SECURITY_POLICY
    } else {
        CONTENT_SECURITY_POLICY
    };
    for (name, value) in [
        (header::CONTENT_SECURITY_POLICY, csp),
        (header::X_FRAME_OPTIONS, "DENY"),
        (header::REFERRER_POLICY, "strict-origin-when-cross-origin"),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        (
            header::HeaderName::from_static("permissions-policy"),
            PERMISSIONS_POLICY,
        ),
    ] {
        if !h.contains_key(&name) {
            h.insert(name, axum::http::HeaderValue::from_static(value));
        }
    }
    response
}

/// The longest request id taken from a client (`x-request-id`), characters.
pub const REQUEST_ID_MAX_CHARS: usize = 64;

/// Whether a client's request id is kept: 1 to [`REQUEST_ID_MAX_CHARS`] visible ASCII
/// characters (`!` to `~`). Anything else (a 30,000-character id, spaces that would start
/// a log field of their own) is dropped, and the next layer makes a fresh one.
pub fn acceptable_request_id(value: &[u8]) -> bool {
    (1..=REQUEST_ID_MAX_CHARS).contains(&value.len()) && value.iter().all(|b| b.is_ascii_graphic())
}

/// Drop a request id that [`acceptable_request_id`] refuses, so that a fresh one is made,
/// logged and answered instead of the client's.
pub async fn request_id_check(mut req: Request, next: Next) -> Response {
    let ids = req.headers().get_all(X_REQUEST_ID);
    let mut ids = ids.iter();
    let keep = match (ids.next(), ids.next()) {
        (Some(id), None) => acceptable_request_id(id.as_bytes()),
        (None, _) => true,
        // Two ids: which would be logged is anyone's guess.
        (Some(_), Some(_)) => false,
    };
    if !keep {
        req.headers_mut().remove(X_REQUEST_ID);
    }
    next.run(req).await
}

const X_REQUEST_ID: &str = "x-request-id";

/// Make every error answer problem+json (RFC 9457), including those made by layers and the
/// router (413 from the body limit, 404, 405, a timeout); log the cause of a 5xx once.
pub async fn problem_json(req: Request, next: Next) -> Response {
    let method = req.method().clone();
    let path = req.uri().path().to_string();
    let response = next.run(req).await;
    let status = response.status();
    if let Some(cause) = response.extensions().get::<InternalCause>() {
        tracing::error!(status = status.as_u16(), cause = %cause.0, "request failed");
    }
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    // A web page (src/web) answers its own errors as HTML for people: keep it.
    let is_page = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"text/html"));
    if is_problem || is_page {
        return response;
    }
    let (parts, body) = response.into_parts();
    let text = axum::body::to_bytes(body, 4096)
        .await
        .map(|b| String::from_utf8_lossy(&b).trim().to_string())
        .unwrap_or_default();
    if status.is_server_error() && status != StatusCode::SERVICE_UNAVAILABLE {
        tracing::error!(status = status.as_u16(), body = %text, "request failed outside a handler");
    }
    let (slug, detail) = match status {
        StatusCode::NOT_FOUND => ("not-found", format!("there is nothing at `{path}`; the API is under /api/v1 (see /docs)")),
        StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", format!("`{method}` is not allowed on `{path}` (see /docs)")),
        StatusCode::PAYLOAD_TOO_LARGE => (
            "too-large",
            format!(
                "the request body is larger than this server accepts ({} MiB); a trial file may be at most {} MiB",
                super::BODY_LIMIT_BYTES >> 20,
                crate::ingest::MAX_UPLOAD_BYTES >> 20
            ),
        ),
        StatusCode::SERVICE_UNAVAILABLE => ("unavailable", "the request took too long and was stopped; try again".to_string()),
        s if s.is_server_error() => (
            "internal",
            "An internal error occurred. It has been logged; quote the x-request-id response header when reporting it."
                .to_string(),
        ),
        _ if !text.is_empty() => ("bad-request", text),
        s => ("bad-request", s.canonical_reason().unwrap_or("bad request").to_string()),
    };
    let mut problem = problem_response(status, slug, &detail, &[]);
    // Keep the headers the layer set (Allow, Retry-After, x-request-id) but the body's own.
    for (name, value) in parts.headers.iter() {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            problem.headers_mut().insert(name.clone(), value.clone());
        }
    }
    problem
}

/// The answer to a panic in a handler: a 500 problem, the panic message logged.
pub fn panic_response(panic: Box<dyn std::any::Any + Send + 'static>) -> Response {
    let message = panic
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| panic.downcast_ref::<&str>().copied())
        .unwrap_or("(no message)");
    super::error::ApiError::internal(format!("a handler panicked: {message}")).into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_id_is_kept_only_when_short_and_visible_ascii() {
        assert!(acceptable_request_id(
            b"0193f0a2-7c1e-7d3a-9b1e-2f3a4b5c6d7e"
        ));
        assert!(acceptable_request_id(&[b'a'; 64]));
        assert!(!acceptable_request_id(&[b'a'; 65]));
        assert!(!acceptable_request_id(b""));
        assert!(!acceptable_request_id(b"abc\" principal=admin"));
        assert!(!acceptable_request_id(b"tab\there"));
        assert!(!acceptable_request_id("caf\u{e9}".as_bytes()));
    }

    #[test]
    fn header_bytes_count_each_field_as_it_is_sent() {
        let mut h = axum::http::HeaderMap::new();
        assert_eq!(header_bytes(&h), 0);
        // "host: a\r\n" is 9 bytes; "x-a: bc\r\n" is 9.
        h.insert("host", axum::http::HeaderValue::from_static("a"));
        h.append("x-a", axum::http::HeaderValue::from_static("bc"));
        assert_eq!(header_bytes(&h), 9 + 9);
    }

    #[test]
    fn a_panic_is_a_500_problem_whose_message_is_logged_not_sent() {
        let r = panic_response(Box::new("index out of bounds: secret"));
        assert_eq!(r.status(), StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(r.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
        let cause = r
            .extensions()
            .get::<InternalCause>()
            .expect("cause kept for the log");
        assert!(cause.0.contains("secret"));
    }
}
