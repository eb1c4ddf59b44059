//! The use cases that more than one front end runs: the JSON API ([`crate::api`]), the
//! pages ([`crate::web`]), the command line ([`crate::cli`]), the demo loader
//! ([`crate::server`]). Each takes the pieces of
//! the state it needs and answers a typed [`ServiceError`], which the HTTP layer turns
//! into problem+json ([`crate::http::ApiError`]) and the pages into a page. Nothing here
//! knows of requests, responses or HTML.
//!
//! - [`intake`]: accept a trial upload: check it, store it as received with its job, wake
//!   a worker.
//! - [`horses`]: create, change and delete a horse, with the bounds of its record, and
//!   queue the prediction recompute that follows.
//! - [`matching`]: rank the stored horses for a rider, one match per core at a time.
//! - [`riders`]: riders and their needs, the matches saved for them, their sessions.
//! - [`compare`]: up to four horses side by side, with their predictions and bands.
//! - [`trials`]: a trial, its upload and its results; leave it out of predictions, take it
//!   back, reprocess or delete it.
//! - [`jobs`], [`predictions`], [`tokens`]: a job's progress and the queue's counts, a
//!   horse's stored prediction, the API tokens.
//! - [`store`]: the database as a whole (open, migrate, back up, restore), for the
//!   command line.
//!
//! The front ends (the API, the pages and the command line) reach the database only through here: every read they show and every
//! write they make is a function of this module (docs/ARCHITECTURE.md, "One way in").

pub mod compare;
pub mod horses;
pub mod intake;
pub mod jobs;
pub mod matching;
pub mod predictions;
pub mod riders;
pub mod store;
pub mod tokens;
pub mod trials;

pub use crate::db::{Page, Pool, StatusCounts};

use crate::problem::{InvalidInput, Problem};

/// Why a use case did not do what it was asked. Each variant says what the caller can do
/// about it; the HTTP status it maps to is in parentheses.
#[derive(Debug)]
pub enum ServiceError {
    /// The input is wrong (HTTP 422); `problems` names each field, column or line. `detail`
    /// replaces the summary made from the problems when given.
    Invalid {
        detail: Option<String>,
        problems: Vec<Problem>,
    },
    /// The thing asked for does not exist (HTTP 404); the message names it.
    NotFound(String),
    /// The input is larger than accepted (HTTP 413); the message gives the bound.
    TooLarge(String),
    /// Try again later (HTTP 503 with Retry-After): nothing was stored.
    Busy { detail: String, retry_after_s: u64 },
    /// The database failed (HTTP 500, or 503 when it was only busy or its storage refuses writes).
    Db(sqlx::Error),
    /// A bug or a failed task (HTTP 500); the cause is logged, never shown.
    Internal(String),
}

impl ServiceError {
    /// One named field is wrong.
    pub fn field(field: &str, message: impl Into<String>) -> Self {
        ServiceError::Invalid {
            detail: None,
            problems: vec![Problem {
                field: Some(field.to_string()),
                column: None,
                line: None,
                message: message.into(),
            }],
        }
    }

    /// There is no horse with this id.
    pub fn no_horse(id: impl std::fmt::Display) -> Self {
        ServiceError::NotFound(format!("there is no horse `{id}`"))
    }
}

impl From<InvalidInput> for ServiceError {
    fn from(e: InvalidInput) -> Self {
        ServiceError::Invalid {
            detail: None,
            problems: e.problems,
        }
    }
}

impl From<sqlx::Error> for ServiceError {
    fn from(e: sqlx::Error) -> Self {
        ServiceError::Db(e)
    }
}

impl From<tokio::task::JoinError> for ServiceError {
    fn from(e: tokio::task::JoinError) -> Self {
        ServiceError::Internal(format!("a blocking task failed: {e}"))
    }
}

impl std::fmt::Display for ServiceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ServiceError::Invalid {
                detail: Some(d), ..
            } => f.write_str(d),
            ServiceError::Invalid { problems, .. } => {
                let parts: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
                f.write_str(&parts.join("; "))
            }
            ServiceError::NotFound(m) | ServiceError::TooLarge(m) | ServiceError::Internal(m) => {
                f.write_str(m)
            }
            ServiceError::Busy { detail, .. } => f.write_str(detail),
            ServiceError::Db(e) => write!(f, "database: {e}"),
        }
    }
}

impl std::error::Error for ServiceError {}
