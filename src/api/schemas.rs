//! OpenAPI shapes that exist only in the document: the problem answer (written by
//! [`crate::http::ApiError`] by hand, not by serde), the upload bodies (read by
//! [`crate::http::upload`] from CSV, JSON, C3D or a form, not deserialised as one type) and
//! the values of a few query parameters (checked in their handlers), and the error answers
//! that several operations give for the same reason (a body that is not JSON, one over
//! the stride limit, a compute pool that stays full).
//!
//! Every other wire type derives `ToSchema` where it is defined (`model`, `pipeline`,
//! `ingest`, `requests`, `api`), so the document cannot drift from what serde writes.
//! The integration tests check real answers against the document
//! (`api_helpers::assert_documented`, used throughout `tests/it/api/`), and
//! `tests/it/schema_constraints.rs` checks that it states the server's bounds.

#![allow(dead_code)]

use std::collections::BTreeMap;

use utoipa::ToSchema;

use crate::ingest::Condition;
use crate::model::back::BackModel;
use crate::model::Side;
use crate::pipeline::ModelKind;

/// An RFC 9457 problem: every error answer of this API (`application/problem+json`).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = Problem)]
pub struct ProblemDoc {
    /// A URI naming the kind of problem (`urn:horseback:problem:invalid-input`, …).
    #[serde(rename = "type")]
    pub type_: String,
    /// The HTTP status's reason phrase.
    pub title: String,
    pub status: u16,
    /// What is wrong and how to fix it, in words.
    pub detail: String,
    /// For validation errors: each problem, naming the request field or the trial's
    /// column and line.
    pub errors: Option<Vec<ProblemItemDoc>>,
}

/// One problem with a request: `field` names a request field or metadata field, `column`
/// a trial column, `line` the 1-based line of a CSV upload (header = line 1).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = ProblemItem)]
pub struct ProblemItemDoc {
    pub field: Option<String>,
    pub column: Option<String>,
    pub line: Option<u64>,
    pub message: String,
}

/// A trial upload as JSON (docs/trial-format.md): metadata and named columns.
#[derive(ToSchema, serde::Serialize)]
#[schema(as = TrialUploadJson)]
pub struct TrialUploadJsonDoc {
    /// Metadata fields (docs/trial-format.md#metadata).
    pub metadata: Option<BTreeMap<String, serde_json::Value>>,
    /// Column name → one value per sample.
    pub columns: BTreeMap<String, Vec<Option<f64>>>,
}

/// A trial upload as a web form: the file, and metadata fields beside it (their bounds
/// are those of the query parameters of the same names).
#[derive(ToSchema, serde::Serialize)]
#[schema(as = TrialUploadForm)]
pub struct TrialUploadFormDoc {
    /// The trial file, CSV, JSON or C3D.
    #[schema(value_type = String, format = Binary)]
    pub file: Vec<u8>,
    pub side: Option<Side>,
    #[schema(max_length = 100)]
    pub gait: Option<String>,
    pub speed_m_s: Option<String>,
    pub condition: Option<Condition>,
    pub load_kg: Option<String>,
    pub stride_time_s: Option<String>,
    pub filter_cutoff_hz: Option<String>,
    pub grf_threshold_n: Option<String>,
    pub area_factor: Option<String>,
    pub recorded_at: Option<String>,
    #[schema(max_length = 10000)]
    pub notes: Option<String>,
    /// JSON object: upload marker name → landmark name.
    pub marker_map: Option<String>,
    pub model: Option<ModelKind>,
    /// `anchored` (default) or `thesis` (docs/model.md#weight-anchor).
    pub back_model: Option<BackModel>,
}

/// A C3D file, as the body of an upload.
#[derive(ToSchema)]
#[schema(as = C3dBody, value_type = String, format = Binary)]
pub struct C3dBodyDoc(Vec<u8>);

/// Which plot `GET /trials/{id}/plot.svg` draws (`kind`).
#[derive(ToSchema, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlotKind {
    /// The back force, model and measured (the default).
    Back,
    /// The joint reaction forces.
    Jrf,
    /// The ground reaction forces.
    Grf,
    /// A phone recording's timeline: what each stretch held, and the walks used.
    Timeline,
}

/// What `GET /trials/{id}/series` answers in (`format`).
#[derive(ToSchema, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SeriesFormat {
    /// JSON (the default).
    Json,
    /// CSV, one row per sample.
    Csv,
}

/// What [`crate::http::extract::ApiJson`] answers to a body it does not read as JSON.
#[derive(utoipa::IntoResponses)]
pub enum JsonBodyRefused {
    #[response(status = 400, description = "The body is not JSON")]
    NotJson,
    #[response(status = 415, description = "The body is not `application/json`")]
    NotJsonType,
}

/// What `ApiJson<_, STRIDE_BODY_LIMIT_BYTES>` answers to a body over its limit.
#[derive(utoipa::IntoResponses)]
#[response(
    status = 413,
    description = "The body is over 2 MiB (`http::extract::STRIDE_BODY_LIMIT_BYTES`): more than one stride"
)]
pub struct OverOneStride;

/// What a model endpoint that computes on the shared pool ([`crate::jobs::pool`]) answers
/// when no slot frees in time.
#[derive(utoipa::IntoResponses)]
#[response(
    status = 503,
    description = "Every compute slot stayed busy for a second, or the request timed out; retry after `Retry-After` seconds",
    headers(("retry-after" = u64, description = "Seconds"))
)]
pub struct ComputeBusy;

/// What a list answers to a query parameter it does not take, or one it cannot read
/// (`limit`, `after`, a filter).
#[derive(utoipa::IntoResponses)]
#[response(status = 422, description = "A query parameter is wrong")]
pub struct BadListQuery;

/// What an operation that takes no query parameter (or only named ones) answers to another.
#[derive(utoipa::IntoResponses)]
#[response(status = 422, description = "An unknown query parameter")]
pub struct UnknownQueryParameter;
