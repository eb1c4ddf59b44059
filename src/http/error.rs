//! The one HTTP error type, [`ApiError`], answered as RFC 9457 `application/problem+json`.
//!
//! Which error to use where:
//! - a handler returns `Result<_, ApiError>`; domain errors convert with `From`
//!   ([`InvalidInput`] → 422 naming field, column and line; [`sqlx::Error`] → 500, or 503
//!   with `Retry-After` when the database was only busy, or its disk is full, read-only or
//!   failing);
//! - an extractor's rejection is an `ApiError` too ([`super::extract`]);
//! - a response made by a layer outside the handlers (413 from the body limit, 404 from the
//!   router, a timeout) is turned into problem+json by [`super::layers::problem_json`].
//!
//! A 5xx answer never carries its cause: the cause rides in a response extension
//! ([`InternalCause`]) and is logged once, by the middleware, in the request's span.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::problem::{InvalidInput, Problem};
use crate::service::ServiceError;

/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// An error answered to the client.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    /// The last part of the problem `type` URI (`urn:horseback:problem:<slug>`).
    pub slug: &'static str,
    pub detail: String,
    /// What is wrong, item by item (validation errors).
    pub errors: Vec<Problem>,
    /// Seconds for a `Retry-After` header (503).
    pub retry_after_s: Option<u64>,
    /// For a 5xx: what went wrong, logged and never sent.
    pub cause: Option<String>,
}

/// The cause of a 5xx, for the logging middleware.
#[derive(Debug, Clone)]
pub struct InternalCause(pub String);

/// The problem+json body (RFC 9457).
#[derive(Debug, Serialize)]
pub struct ProblemBody<'a> {
    #[serde(rename = "type")]
    pub type_: String,
    pub title: &'a str,
    pub status: u16,
    pub detail: &'a str,
    #[serde(skip_serializing_if = "<[Problem]>::is_empty")]
    pub errors: &'a [Problem],
}

impl ApiError {
    pub fn new(status: StatusCode, slug: &'static str, detail: impl Into<String>) -> Self {
        ApiError {
            status,
            slug,
            detail: detail.into(),
            errors: Vec::new(),
            retry_after_s: None,
            cause: None,
        }
    }

    /// 422: the request is well-formed but its content is wrong; `errors` says where.
    pub fn invalid(detail: impl Into<String>, errors: Vec<Problem>) -> Self {
        ApiError {
            errors,
            ..ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid-input", detail)
        }
    }

    /// 422 for one named field.
    pub fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        let message = message.into();
        ApiError::invalid(
            message.clone(),
            vec![Problem {
                field: Some(field.into()),
                column: None,
                line: None,
                message,
            }],
        )
    }

    /// 400: the body could not be read as what it claims to be (malformed JSON, multipart).
    pub fn bad_request(detail: impl Into<String>) -> Self {
        ApiError::new(StatusCode::BAD_REQUEST, "malformed-request", detail)
    }

    pub fn not_found(detail: impl Into<String>) -> Self {
        ApiError::new(StatusCode::NOT_FOUND, "not-found", detail)
    }

    pub fn conflict(detail: impl Into<String>) -> Self {
        ApiError::new(StatusCode::CONFLICT, "conflict", detail)
    }

    pub fn unsupported_media_type(detail: impl Into<String>) -> Self {
        ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported-media-type",
            detail,
        )
    }

    pub fn too_large(detail: impl Into<String>) -> Self {
        ApiError::new(StatusCode::PAYLOAD_TOO_LARGE, "too-large", detail)
    }

    /// 429 with `Retry-After` (the brake on failed sign-ins).
    pub fn too_many(detail: impl Into<String>, retry_after_s: u64) -> Self {
        ApiError {
            retry_after_s: Some(retry_after_s),
            ..ApiError::new(StatusCode::TOO_MANY_REQUESTS, "too-many-requests", detail)
        }
    }

    /// 503 with `Retry-After`.
    pub fn unavailable(detail: impl Into<String>, retry_after_s: u64) -> Self {
        ApiError {
            retry_after_s: Some(retry_after_s),
            ..ApiError::new(StatusCode::SERVICE_UNAVAILABLE, "unavailable", detail)
        }
    }

    /// 500: something failed that the client cannot fix; `cause` is logged, not sent.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        ApiError {
            cause: Some(cause.to_string()),
            ..ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "An internal error occurred. It has been logged; quote the x-request-id response header when reporting it.",
            )
        }
    }

    /// The problem `type` URI.
    pub fn type_uri(&self) -> String {
        type_uri(self.slug)
    }
}

/// The `type` URI of a problem slug.
pub fn type_uri(slug: &str) -> String {
    format!("urn:horseback:problem:{slug}")
}

/// A problem+json response for `status` (used for errors made outside the handlers too).
pub fn problem_response(
    status: StatusCode,
    slug: &str,
    detail: &str,
    errors: &[Problem],
) -> Response {
    let body = ProblemBody {
        type_: type_uri(slug),
        title: status.canonical_reason().unwrap_or("Error"),
        status: status.as_u16(),
        detail,
        errors,
    };
    let bytes = serde_json::to_vec(&body).expect("a problem body always serialises");
    (
        status,
        [(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON))],
        bytes,
    )
        .into_response()
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut response = problem_response(self.status, self.slug, &self.detail, &self.errors);
        if let Some(s) = self.retry_after_s {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if let Some(cause) = self.cause {
            response.extensions_mut().insert(InternalCause(cause));
        }
        response
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}: {}", self.status.as_u16(), self.slug, self.detail)
    }
}

impl std::error::Error for ApiError {}

impl From<InvalidInput> for ApiError {
    fn from(e: InvalidInput) -> Self {
        let detail = match e.problems.len() {
            1 => e.problems[0].to_string(),
            n => format!("{n} problems: {e}"),
        };
        ApiError::invalid(detail, e.problems)
    }
}

/// PostgreSQL's refusal of a NUL character in text (`character_not_in_repertoire`, or in
/// JSON `untranslatable_character`).
fn is_nul_refused(e: &sqlx::Error) -> bool {
    let sqlx::Error::Database(db) = e else {
        return false;
    };
    db.try_downcast_ref::<sqlx::postgres::PgDatabaseError>()
        .is_some()
        && matches!(db.code().as_deref(), Some("22021") | Some("22P05"))
}

/// Seconds a client is told to wait when the database's storage refuses writes.
pub const STORAGE_RETRY_AFTER_S: u64 = 60;

/// A 503 for an error of the database's storage: the disk is full (`SQLITE_FULL`; on
/// PostgreSQL `disk_full`), the file or its directory is read-only (`SQLITE_READONLY`; a
/// read-only PostgreSQL transaction), cannot be opened (`SQLITE_CANTOPEN`) or failed to read
/// or write (`SQLITE_IOERR`; PostgreSQL's `io_error`). Nothing of the request was stored (its
/// transaction rolled back), and reads may still work; `None` for any other error.
fn storage_unavailable(e: &sqlx::Error) -> Option<ApiError> {
    let sqlx::Error::Database(db) = e else {
        return None;
    };
    if db
        .try_downcast_ref::<sqlx::postgres::PgDatabaseError>()
        .is_some()
    {
        let detail = match &*db.code()? {
            // disk_full, insufficient_resources
            "53100" | "53000" => "the disk holding the database is full: nothing was stored; try again once space has been freed",
            // read_only_sql_transaction (a standby, or default_transaction_read_only)
            "25006" => "the database is read-only at the moment: nothing was stored; reads still work, try again later",
            // io_error, data_corrupted
            "58030" | "XX001" => "the database's disk failed to read or write: nothing was stored; try again later",
            _ => return None,
        };
        return Some(ApiError {
            cause: Some(e.to_string()),
            ..ApiError::unavailable(detail, STORAGE_RETRY_AFTER_S)
        });
    }
    // SQLite: extended result codes carry the primary code in the low byte.
    let code = db.code().and_then(|c| c.parse::<i64>().ok())? & 0xff;
    let detail = match code {
        13 => "the disk holding the database is full: nothing was stored; try again once space has been freed",
        8 => "the database is read-only at the moment: nothing was stored; reads still work, try again later",
        14 => "the database file cannot be opened: nothing was stored; try again later",
        10 => "the database's disk failed to read or write: nothing was stored; try again later",
        _ => return None,
    };
    Some(ApiError {
        cause: Some(e.to_string()),
        ..ApiError::unavailable(detail, STORAGE_RETRY_AFTER_S)
    })
}

impl From<sqlx::Error> for ApiError {
    fn from(e: sqlx::Error) -> Self {
        if let Some(unavailable) = storage_unavailable(&e) {
            return unavailable;
        }
        if is_nul_refused(&e) {
            // The inputs refuse a NUL character where they read text; a text that reaches
            // PostgreSQL with one anyway (a web form's field) is still the client's.
            return ApiError {
                cause: Some(e.to_string()),
                ..ApiError::invalid(
                    "a text holds a NUL character (\\u0000 or %00), which cannot be stored: remove it",
                    Vec::new(),
                )
            };
        }
        if crate::db::is_transient(&e) {
            ApiError {
                cause: Some(e.to_string()),
                ..ApiError::unavailable("The database is busy; try again in a moment.", 1)
            }
        } else {
            ApiError::internal(format!("database: {e}"))
        }
    }
}

impl From<ServiceError> for ApiError {
    fn from(e: ServiceError) -> Self {
        match e {
            ServiceError::Invalid {
                detail: Some(detail),
                problems,
            } => ApiError::invalid(detail, problems),
            ServiceError::Invalid { problems, .. } => InvalidInput { problems }.into(),
            ServiceError::NotFound(detail) => ApiError::not_found(detail),
            ServiceError::TooLarge(detail) => ApiError::too_large(detail),
            ServiceError::Busy {
                detail,
                retry_after_s,
            } => ApiError::unavailable(detail, retry_after_s),
            ServiceError::Db(e) => e.into(),
            ServiceError::Internal(cause) => ApiError::internal(cause),
        }
    }
}

impl From<tokio::task::JoinError> for ApiError {
    fn from(e: tokio::task::JoinError) -> Self {
        ApiError::internal(format!("a blocking task failed: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn internal_errors_keep_their_cause_out_of_the_body() {
        let response = ApiError::internal("disk on fire at /var/secret").into_response();
        assert_eq!(response.status(), StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(response.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
        assert_eq!(
            response
                .extensions()
                .get::<InternalCause>()
                .map(|c| c.0.as_str()),
            Some("disk on fire at /var/secret")
        );
    }

    #[test]
    fn invalid_input_names_each_problem() {
        let e: ApiError = InvalidInput::column("time_s", Some(7), "not a number").into();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.errors[0].column.as_deref(), Some("time_s"));
        assert_eq!(e.errors[0].line, Some(7));
        assert!(e.detail.contains("line 7"), "{}", e.detail);
    }
}
