//! The JSON API under `/api/v1` (docs/api.md): one handler per operation, each with its
//! OpenAPI annotation, and the wire shapes they answer. The handlers parse the request,
//! call the database, the pure model or a use case of [`crate::service`], and answer JSON;
//! errors are [`crate::http::ApiError`] (problem+json). [`crate::router`] lists the routes
//! and builds the OpenAPI document from these annotations.

/// `impl From<$from> for $to` where each field of the wire shape `$to` is the field of the
/// same name of `$from`, as it is (the compiler checks that every field is named).
macro_rules! from_fields {
    ($from:ty => $to:ident { $($field:ident),+ $(,)? }) => {
        impl From<$from> for $to {
            fn from(v: $from) -> Self {
                $to { $($field: v.$field),+ }
            }
        }
    };
}

pub(crate) mod answer;
pub mod horse_records;
pub mod horses;
pub mod jobs;
pub mod model;
pub mod ops;
pub mod predictions;
pub mod riders;
pub mod schemas;
pub mod security;
pub mod tokens;
pub mod trials;
