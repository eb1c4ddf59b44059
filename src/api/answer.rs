//! The answers several handlers give alike: a body already written as JSON or SVG, and a
//! JSON body with the `Location` of what it describes.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;

/// A body already written as JSON (stored text answered byte for byte, or JSON written off
/// the async threads), as `application/json`.
pub(crate) fn json_text(body: impl IntoResponse) -> Response {
    with_type("application/json", body)
}

/// An SVG plot, as `image/svg+xml`.
pub(crate) fn svg(body: String) -> Response {
    with_type("image/svg+xml", body)
}

fn with_type(content_type: &'static str, body: impl IntoResponse) -> Response {
    (
        [(header::CONTENT_TYPE, HeaderValue::from_static(content_type))],
        body,
    )
        .into_response()
}

/// `status` (201 for a resource made, 202 for one queued, 200 for one found again) with
/// `Location: location` and `body` as JSON.
pub(crate) fn located(status: StatusCode, location: String, body: impl Serialize) -> Response {
    (status, [(header::LOCATION, location)], Json(body)).into_response()
}
