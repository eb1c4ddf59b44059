//! `/api/v1/horses/{id}/trials` and `/api/v1/trials/...`: uploads (validated at once,
//! stored as received, processed by a job), and everything a processed trial shows.

use std::collections::BTreeMap;

use axum::body::Bytes;
use axum::extract::{FromRequest, Multipart, Path, Request, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

use super::app::{App, AppState};
use super::error::ApiError;
use super::extract::{body_bytes, media_type, parse_id, QueryMap};
use super::horses::no_horse;
use super::schemas::{
    CoefficientSourceDoc, CoefficientsDoc, FitResultDoc, MetadataDoc, ModelKindDoc, PeaksDoc,
    ProblemDoc, ProfileMetricsDoc, SegmentDoc, SeriesDoc, StrideDoc,
};
use crate::db;
use crate::db::trials::{Format, NewTrial, Requeued, Stored};
use crate::ingest::{parse_c3d, parse_csv, parse_json, MAX_UPLOAD_BYTES};
use crate::jobs::TrialOptions;
use crate::pipeline::{precheck, ModelKind, ProcessError, Series};
use crate::problem::Problem;
use crate::plot::{parse_y_max, trial_plot_svg, Marks, TrialPlot};

/// Query parameters and form fields of an upload that are options of the request, not
/// trial metadata; everything else goes to ingest as metadata (which names any unknown one).
pub const UPLOAD_OPTIONS: &[&str] = &["file_name", "marker_map", "model", "back_model"];

/// The seconds a client is told to wait when the queue is full.
pub const QUEUE_FULL_RETRY_AFTER_S: u64 = 30;

/// An upload, read from the request.
#[derive(Debug, Clone)]
pub struct Upload {
    pub bytes: Bytes,
    pub format: Format,
    pub file_name: Option<String>,
    /// Metadata fields (query parameters and form fields, the form's winning).
    pub fields: BTreeMap<String, String>,
    pub options: TrialOptions,
}

/// What accepting an upload did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Accepted {
    Created {
        trial_id: String,
        job_id: String,
        warnings: Vec<String>,
    },
    Duplicate {
        trial_id: String,
    },
}

/// `202` answer to an upload: the trial and the job that will process it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialAccepted {
    #[schema(format = Uuid)]
    pub trial_id: String,
    #[schema(format = Uuid)]
    pub job_id: String,
    /// Always `queued`.
    pub status: String,
    /// What the validation noticed that did not stop the upload (gaps interpolated, a
    /// default assumed, or why the model will refuse the trial).
    pub warnings: Vec<String>,
}

/// A trial's status.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum TrialStatus {
    Queued,
    Running,
    Done,
    Failed,
}

impl TrialStatus {
    fn parse(s: &str) -> TrialStatus {
        match s {
            "running" => TrialStatus::Running,
            "done" => TrialStatus::Done,
            "failed" => TrialStatus::Failed,
            _ => TrialStatus::Queued,
        }
    }
}

/// What processing a trial produced (without the per-sample series: see `/series`).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialResults {
    #[schema(value_type = ModelKindDoc)]
    pub model: serde_json::Value,
    /// The observed side.
    pub side: String,
    /// The horse's mass when the trial was processed, kg.
    pub body_mass_kg: f64,
    /// The load on the back, kg (given, or the thesis's 12 kg).
    pub load_kg: f64,
    /// The back model of the metrics and the modelled series (docs/model.md#weight-anchor): `anchored`
    /// (the default) or `thesis`.
    #[schema(value_type = super::schemas::BackModelDoc)]
    pub back_model: serde_json::Value,
    /// The back sensors' gain, `mean(S_total) / (load_kg · 9.80665)` over the stride
    /// (docs/model.md#sensor-gain), for a trial with back sensors; 1 when they read the load's weight.
    /// Outside 0.9–1.1 `warnings` says what to check.
    pub sensor_gain: Option<f64>,
    #[schema(value_type = PeaksDoc)]
    pub peaks: serde_json::Value,
    /// Back-force metrics over the stride.
    #[schema(value_type = ProfileMetricsDoc)]
    pub metrics: serde_json::Value,
    /// The coefficients of the back force.
    #[schema(value_type = CoefficientsDoc)]
    pub coefficients: serde_json::Value,
    #[schema(value_type = CoefficientSourceDoc)]
    pub coefficients_source: serde_json::Value,
    #[schema(value_type = Vec<SegmentDoc>)]
    pub segments: serde_json::Value,
    pub ignored_columns: Vec<String>,
    pub warnings: Vec<String>,
    #[schema(format = DateTime)]
    pub computed_at: String,
}

/// Where to find a trial's parts.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialLinks {
    #[serde(rename = "self")]
    #[schema(rename = "self")]
    pub self_: String,
    pub horse: String,
    pub raw: String,
    pub series: String,
    pub plot: String,
    pub job: Option<String>,
}

/// A trial: its upload, status, and results once processed.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Trial {
    #[schema(format = Uuid)]
    pub id: String,
    #[schema(format = Uuid)]
    pub horse_id: String,
    pub status: TrialStatus,
    /// Why the trial failed (status `failed`), or the last transient error while retrying.
    pub error: Option<String>,
    pub file_name: Option<String>,
    /// The media type of the stored upload.
    pub content_type: String,
    /// `csv` or `json`.
    pub format: String,
    pub size_bytes: i64,
    /// SHA-256 of the upload, hex.
    pub sha256: String,
    #[schema(value_type = MetadataDoc)]
    pub metadata: serde_json::Value,
    /// The metadata fields as given.
    pub metadata_fields: BTreeMap<String, String>,
    /// Request options stored with the trial (`marker_map`, `model`).
    #[schema(value_type = Object)]
    pub options: serde_json::Value,
    pub side: String,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    /// What validation noticed at upload.
    pub warnings: Vec<String>,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub updated_at: String,
    /// The trial's latest job.
    pub job_id: Option<String>,
    /// The model version of the results (null until processed).
    pub model_version: Option<String>,
    #[schema(value_type = Option<StrideDoc>)]
    pub stride: Option<serde_json::Value>,
    pub results: Option<TrialResults>,
    /// The fit, when the trial had back sensors.
    #[schema(value_type = Option<FitResultDoc>)]
    pub fit: Option<serde_json::Value>,
    pub links: TrialLinks,
}

/// A trial in a list: its status and the figures worth comparing.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialListItem {
    #[schema(format = Uuid)]
    pub id: String,
    #[schema(format = Uuid)]
    pub horse_id: String,
    pub status: TrialStatus,
    pub error: Option<String>,
    pub file_name: Option<String>,
    pub side: String,
    pub sample_rate_hz: f64,
    pub row_count: i64,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub updated_at: String,
    pub job_id: Option<String>,
    pub model_version: Option<String>,
    pub back_force_peak_n: Option<f64>,
    pub dynamic_load_factor: Option<f64>,
    pub stride_time_s: Option<f64>,
    pub fit_r: Option<f64>,
}

/// A page of trials.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialPage {
    pub items: Vec<TrialListItem>,
    pub next: Option<String>,
}

/// Where a trial lives.
pub fn trial_location(id: &str) -> String {
    format!("/api/v1/trials/{id}")
}

/// 202 with `Location`: a trial whose job is queued (an upload or a reprocess).
fn queued(trial_id: String, job_id: String, warnings: Vec<String>) -> Response {
    let location = trial_location(&trial_id);
    let body = TrialAccepted { trial_id, job_id, status: "queued".to_string(), warnings };
    (StatusCode::ACCEPTED, [(header::LOCATION, location)], Json(body)).into_response()
}

fn queue_full() -> ApiError {
    ApiError::unavailable(
        "the processing queue is full; nothing was stored: send the upload again later",
        QUEUE_FULL_RETRY_AFTER_S,
    )
}

/// A problem from a model refusal message: messages that begin with a column name
/// (`grf_z_n: …`) name it.
fn process_problem(message: &str) -> Problem {
    let column = message.split_once(": ").map(|(head, _)| head).filter(|h| {
        !h.is_empty()
            && h.len() <= 40
            && h.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
    });
    Problem {
        field: column.is_none().then(|| "file".to_string()),
        column: column.map(str::to_string),
        line: None,
        message: message.to_string(),
    }
}

/// What validation of an upload found.
struct Validated {
    sha256: String,
    metadata: serde_json::Value,
    side: String,
    sample_rate_hz: f64,
    row_count: i64,
    warnings: Vec<String>,
}

fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Parse and pre-check an upload (blocking: a 32 MiB CSV takes a while).
fn validate(upload: &Upload, mass_kg: f64, breed: &str) -> Result<Validated, ApiError> {
    let ingest = upload.options.ingest();
    let trial = match upload.format {
        Format::Csv => parse_csv(&upload.bytes, &upload.fields, &ingest),
        Format::Json => parse_json(&upload.bytes, &upload.fields, &ingest),
        Format::C3d => parse_c3d(&upload.bytes, &upload.fields, &ingest),
    }?;
    let mut warnings = trial.warnings.clone();
    match precheck(&trial, &upload.options.process(mass_kg, breed)) {
        Ok(w) => warnings = w,
        // Stored, and refused with this reason when processed (docs/trial-format.md#metadata: "another gait
        // is stored and refused for modelling with a clear reason").
        Err(ProcessError::Refused(reason)) => {
            warnings.push(format!("the model will refuse this trial: {reason}"))
        }
        Err(ProcessError::Unusable(reason)) => {
            return Err(ApiError::invalid(
                format!("the trial cannot be processed: {reason}"),
                vec![process_problem(&reason)],
            ))
        }
    }
    Ok(Validated {
        sha256: sha256_hex(&upload.bytes),
        metadata: serde_json::to_value(&trial.metadata).map_err(ApiError::internal)?,
        side: match trial.metadata.side {
            crate::ingest::Side::Left => "left".to_string(),
            crate::ingest::Side::Right => "right".to_string(),
        },
        sample_rate_hz: trial.sample_rate_hz,
        row_count: trial.len() as i64,
        warnings,
    })
}

/// Accept an upload for a horse: validate it (nothing is stored when it is rejected),
/// store it as received with its job in one transaction, and wake a worker. The API and
/// the demo loader both come through here.
pub async fn accept_upload(
    app: &App,
    horse_id: &str,
    upload: Upload,
) -> Result<Accepted, ApiError> {
    let horse = db::horses::find(&app.db, horse_id)
        .await?
        .ok_or_else(|| no_horse(horse_id))?;
    if upload.bytes.len() > MAX_UPLOAD_BYTES {
        return Err(ApiError::too_large(format!(
            "the trial file is {} bytes; at most {MAX_UPLOAD_BYTES} ({} MiB) are accepted: split the recording into trials",
            upload.bytes.len(),
            MAX_UPLOAD_BYTES >> 20
        )));
    }
    if upload.bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(ApiError::field(
            "file",
            "the upload is empty: send a trial file (docs/trial-format.md)",
        ));
    }
    let sha = sha256_hex(&upload.bytes);
    if let Some(existing) = db::trials::find_by_hash(&app.db, horse_id, &sha).await? {
        return Ok(Accepted::Duplicate { trial_id: existing });
    }
    if db::jobs::queue_depth(&app.db).await? >= app.queue.config.queue_limit as i64 {
        return Err(queue_full());
    }
    let (mass_kg, breed) = (horse.mass_kg, horse.breed.clone());
    let upload = std::sync::Arc::new(upload);
    let checked = {
        let upload = upload.clone();
        tokio::task::spawn_blocking(move || validate(&upload, mass_kg, &breed)).await??
    };
    let new = NewTrial {
        horse_id: horse_id.to_string(),
        file_name: upload.file_name.clone(),
        content_type: match upload.format {
            Format::Csv => "text/csv".to_string(),
            Format::Json => "application/json".to_string(),
            Format::C3d => C3D_TYPE.to_string(),
        },
        format: upload.format,
        sha256: checked.sha256,
        raw: upload.bytes.to_vec(),
        metadata_fields: upload.fields.clone(),
        metadata: checked.metadata,
        options: serde_json::to_value(&upload.options).map_err(ApiError::internal)?,
        side: checked.side,
        sample_rate_hz: checked.sample_rate_hz,
        row_count: checked.row_count,
        warnings: checked.warnings.clone(),
    };
    let limits = &app.queue.config;
    match db::trials::insert_with_job(&app.db, &new, limits.max_attempts, limits.queue_limit)
        .await?
    {
        Stored::Created { trial_id, job_id } => {
            app.queue.wake();
            tracing::info!(trial.id = %trial_id, job.id = %job_id, horse.id = %horse_id, "trial accepted");
            Ok(Accepted::Created {
                trial_id,
                job_id,
                warnings: checked.warnings,
            })
        }
        Stored::Duplicate { trial_id } => Ok(Accepted::Duplicate { trial_id }),
        Stored::QueueFull => Err(queue_full()),
    }
}

/// Request options out of the metadata fields.
fn take_options(
    fields: &mut BTreeMap<String, String>,
) -> Result<(TrialOptions, Option<String>), ApiError> {
    let mut options = TrialOptions::default();
    if let Some(raw) = fields.remove("marker_map").filter(|s| !s.trim().is_empty()) {
        options.marker_map = serde_json::from_str(&raw).map_err(|e| {
            ApiError::field(
                "marker_map",
                format!("must be a JSON object of upload marker name → landmark name, e.g. {{\"LF_hoof\": \"fore_coffin\"}}: {e}"),
            )
        })?;
    }
    if let Some(raw) = fields.remove("model").filter(|s| !s.trim().is_empty()) {
        options.model = Some(match raw.trim().to_ascii_lowercase().as_str() {
            "full" => ModelKind::Full,
            "approximate" => ModelKind::Approximate,
            _ => {
                return Err(ApiError::field(
                    "model",
                    format!("`{raw}` is not a model: use `full` or `approximate`"),
                ))
            }
        });
    }
    if let Some(raw) = fields.remove("back_model").filter(|s| !s.trim().is_empty()) {
        options.back_model = Some(crate::model::back::BackModel::parse(&raw).ok_or_else(|| {
            ApiError::field(
                "back_model",
                format!("`{raw}` is not a back model: use `anchored` (the default: the force averages the load's weight) or `thesis` (the thesis's model as published)"),
            )
        })?);
    }
    let file_name = fields.remove("file_name").filter(|s| !s.trim().is_empty());
    Ok((options, file_name))
}

const CSV_TYPES: &[&str] = &[
    "text/csv",
    "text/plain",
    "application/csv",
    "text/tab-separated-values",
    "application/vnd.ms-excel",
];

/// A C3D file, as the body of an upload (OpenAPI documentation only).
#[derive(ToSchema)]
#[schema(value_type = String, format = Binary)]
#[allow(dead_code)]
pub struct C3dBodyDoc(Vec<u8>);

/// The media type a C3D upload is stored and served with.
pub const C3D_TYPE: &str = "application/octet-stream";

/// Media types of a C3D body: `application/octet-stream` (what clients send for a binary
/// file) and `application/x-c3d`/`application/c3d`.
const C3D_TYPES: &[&str] = &[C3D_TYPE, "application/x-c3d", "application/c3d"];

/// Whether the bytes look like a C3D file: a first byte naming the parameter block (a
/// small number, never printable text), 0x50 next, and at least the header block.
fn looks_like_c3d(bytes: &[u8]) -> bool {
    bytes.len() >= 512 && bytes[1] == 0x50 && (2..0x20).contains(&bytes[0])
}

/// The format a media type names, if it names one.
fn format_of_media_type(m: &str) -> Option<Format> {
    if C3D_TYPES.contains(&m) {
        Some(Format::C3d)
    } else if CSV_TYPES.contains(&m) {
        Some(Format::Csv)
    } else if m == "application/json" || (m.starts_with("application/") && m.ends_with("+json")) {
        Some(Format::Json)
    } else {
        None
    }
}

/// A form's file part: by its media type, else its file name, else its first bytes. A
/// part typed `application/octet-stream` (browsers' type for any unknown file) is told by
/// its name and bytes. This is the detection the web form's uploads go through too.
pub fn format_of_part(media: Option<&str>, file_name: Option<&str>, bytes: &[u8]) -> Format {
    if let Some(f) = media
        .map(|m| {
            m.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        })
        .filter(|m| m.as_str() != C3D_TYPE)
        .and_then(|m| format_of_media_type(&m))
    {
        return f;
    }
    match file_name
        .and_then(|n| n.rsplit_once('.'))
        .map(|(_, ext)| ext.to_ascii_lowercase())
    {
        Some(ext) if ext == "json" => return Format::Json,
        Some(ext) if ext == "c3d" => return Format::C3d,
        Some(ext) if ["csv", "txt", "tsv"].contains(&ext.as_str()) => return Format::Csv,
        _ => {}
    }
    if looks_like_c3d(bytes) {
        Format::C3d
    } else if bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{') {
        Format::Json
    } else {
        Format::Csv
    }
}

fn multipart_error(e: axum::extract::multipart::MultipartError) -> ApiError {
    if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::too_large(format!(
            "the form is larger than this server accepts; a trial file may be at most {} MiB",
            MAX_UPLOAD_BYTES >> 20
        ))
    } else {
        ApiError::bad_request(format!("the form could not be read: {}", e.body_text()))
    }
}

/// Read an upload from a request: a CSV or JSON body, or a multipart form with a `file`.
pub(crate) async fn read_upload(state: &AppState, query: QueryMap, req: Request) -> Result<Upload, ApiError> {
    let mut fields = query.0;
    let media = media_type(req.headers()).unwrap_or_default();
    let (bytes, format, part_name) = if media == "multipart/form-data" {
        let mut form = Multipart::from_request(req, state).await.map_err(|e| {
            ApiError::bad_request(format!("the form could not be read: {}", e.body_text()))
        })?;
        let mut file: Option<(Bytes, Format, Option<String>)> = None;
        while let Some(field) = form.next_field().await.map_err(multipart_error)? {
            let name = field.name().unwrap_or("").to_string();
            if name == "file" {
                if file.is_some() {
                    return Err(ApiError::field(
                        "file",
                        "the form has more than one `file`: upload one trial per request",
                    ));
                }
                let part_type = field.content_type().map(str::to_string);
                let part_name = field.file_name().map(str::to_string);
                let bytes = field.bytes().await.map_err(multipart_error)?;
                let format = format_of_part(part_type.as_deref(), part_name.as_deref(), &bytes);
                file = Some((bytes, format, part_name));
            } else {
                let text = field.text().await.map_err(multipart_error)?;
                fields.insert(name, text);
            }
        }
        file.ok_or_else(|| {
            ApiError::field(
                "file",
                "the form has no `file` field: add the trial file as `file`",
            )
        })?
    } else {
        let format = match format_of_media_type(&media) {
            Some(f) => f,
            None if media.is_empty() => {
                return Err(ApiError::unsupported_media_type(
                    "say what the body is with Content-Type: text/csv, application/json, application/octet-stream (a C3D file) or multipart/form-data",
                ))
            }
            None => {
                return Err(ApiError::unsupported_media_type(format!(
                    "`{media}` is not a trial format: send text/csv, application/json, application/octet-stream (a C3D file) or multipart/form-data (docs/trial-format.md)"
                )))
            }
        };
        (body_bytes(req, state).await?, format, None)
    };
    let (options, file_name) = take_options(&mut fields)?;
    Ok(Upload {
        bytes,
        format,
        file_name: file_name.or(part_name),
        fields,
        options,
    })
}

/// Upload a trial.
#[utoipa::path(
    post, path = "/api/v1/horses/{id}/trials", tag = "trials",
    params(
        ("id" = String, Path, description = "Horse id"),
        ("side" = Option<String>, Query, description = "Metadata (docs/trial-format.md): `left` or `right`"),
        ("gait" = Option<String>, Query, description = "Metadata: only `walk` is modelled"),
        ("speed_m_s" = Option<f64>, Query, description = "Metadata: walking speed, m/s"),
        ("condition" = Option<String>, Query, description = "Metadata: `unloaded`, `surcingle` or `loaded`"),
        ("load_kg" = Option<f64>, Query, description = "Metadata: load on the back, kg"),
        ("stride_time_s" = Option<f64>, Query, description = "Metadata: overrides stride detection, s"),
        ("filter_cutoff_hz" = Option<f64>, Query, description = "Metadata: marker low-pass cutoff, Hz"),
        ("grf_threshold_n" = Option<f64>, Query, description = "Metadata: stance detection threshold, N"),
        ("area_factor" = Option<f64>, Query, description = "Metadata: back sensor sum to total force"),
        ("recorded_at" = Option<String>, Query, description = "Metadata: when recorded"),
        ("notes" = Option<String>, Query, description = "Metadata: free text"),
        ("marker_map" = Option<String>, Query, description = "JSON object: upload marker name → landmark name"),
        ("model" = Option<String>, Query, description = "`full` or `approximate` (default: full when the trial has markers)"),
        ("back_model" = Option<String>, Query, description = "`anchored` (default: the back force averages the load's weight, docs/model.md#weight-anchor) or `thesis` (the thesis's model as published)"),
        ("file_name" = Option<String>, Query, description = "A name for a CSV, JSON or C3D body (a form's file part has its own)"),
        ("axes" = Option<String>, Query, description = "C3D only: the craniocaudal and vertical lab axes, e.g. `x,z` (default), `y,z`, `-x,y`"),
        ("travel" = Option<String>, Query, description = "C3D only: direction of travel along the craniocaudal axis, `+`, `-` or `auto` (default: from the markers)"),
    ),
    request_body(description = "The trial (docs/trial-format.md), as CSV, JSON, a C3D file (`application/octet-stream` or `application/x-c3d`; README \"C3D import\"), or a form with a `file` (a `.c3d` file name or C3D bytes are read as C3D) and metadata fields",
        content(
            (String = "text/csv"),
            (C3dBodyDoc = "application/octet-stream"),
            (super::schemas::TrialUploadJsonDoc = "application/json"),
            (super::schemas::TrialUploadFormDoc = "multipart/form-data"),
        )),
    responses(
        (status = 202, description = "Stored as received and queued", body = TrialAccepted,
         headers(("location" = String, description = "/api/v1/trials/{id}"))),
        (status = 200, description = "These bytes were already uploaded for this horse: the existing trial", body = Trial,
         headers(("location" = String, description = "/api/v1/trials/{id}"))),
        (status = 400, description = "The body is not readable as what its Content-Type says", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 404, description = "No such horse", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 413, description = "The file is larger than 32 MiB", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 415, description = "Not CSV, JSON, C3D or a form", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "The trial is invalid: `errors` names the column and line, or the metadata field", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 503, description = "The processing queue is full; retry after `Retry-After` seconds", body = ProblemDoc, content_type = "application/problem+json",
         headers(("retry-after" = u64, description = "Seconds"))),
    )
)]
pub async fn create_trial(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: QueryMap,
    req: Request,
) -> Result<Response, ApiError> {
    let horse_id = parse_id(&id, "horse")?;
    // A horse that does not exist is a 404 before the body is read.
    if db::horses::find(&state.db, &horse_id).await?.is_none() {
        return Err(no_horse(&horse_id));
    }
    let upload = read_upload(&state, query, req).await?;
    match accept_upload(&state, &horse_id, upload).await? {
        Accepted::Created {
            trial_id,
            job_id,
            warnings,
        } => Ok(queued(trial_id, job_id, warnings)),
        Accepted::Duplicate { trial_id } => {
            let trial = trial_view(&state, &trial_id).await?;
            Ok((
                StatusCode::OK,
                [(header::LOCATION, trial_location(&trial_id))],
                Json(trial),
            )
                .into_response())
        }
    }
}

/// List a horse's trials, oldest first.
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/trials", tag = "trials",
    params(
        ("id" = String, Path, description = "Horse id"),
        ("status" = Option<String>, Query, description = "Only trials with this status: queued, running, done or failed"),
        ("limit" = Option<u32>, Query, description = "Page size, 1 to 500 (default 50)"),
        ("after" = Option<String>, Query, description = "The `next` of the previous page"),
    ),
    responses(
        (status = 200, description = "A page of trials", body = TrialPage),
        (status = 404, description = "No such horse", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "A query parameter is wrong", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn list_trials(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: QueryMap,
) -> Result<Json<TrialPage>, ApiError> {
    let horse_id = parse_id(&id, "horse")?;
    query.only(&["status", "limit", "after"])?;
    let status = query.get("status");
    if let Some(s) = status {
        if !["queued", "running", "done", "failed"].contains(&s) {
            return Err(ApiError::field(
                "status",
                format!("`{s}` is not a status: use queued, running, done or failed"),
            ));
        }
    }
    let (after, limit) = (query.after()?, query.limit()?);
    if db::horses::find(&state.db, &horse_id).await?.is_none() {
        return Err(no_horse(&horse_id));
    }
    let page = db::trials::list_for_horse(&state.db, &horse_id, status, after, limit).await?;
    Ok(Json(TrialPage {
        items: page
            .items
            .into_iter()
            .map(|row| {
                let t = row.trial;
                TrialListItem {
                    status: TrialStatus::parse(&t.status),
                    id: t.id,
                    horse_id: t.horse_id,
                    error: t.error,
                    file_name: t.file_name,
                    side: t.side,
                    sample_rate_hz: t.sample_rate_hz,
                    row_count: t.row_count,
                    created_at: t.created_at,
                    updated_at: t.updated_at,
                    job_id: t.job_id,
                    model_version: row.model_version,
                    back_force_peak_n: row.back_force_peak_n,
                    dynamic_load_factor: row.dynamic_load_factor,
                    stride_time_s: row.stride_time_s,
                    fit_r: row.fit_r,
                }
            })
            .collect(),
        next: page.next,
    }))
}

pub(crate) fn no_trial(id: &str) -> ApiError {
    ApiError::not_found(format!("there is no trial `{id}`"))
}

/// A trial as the API shows it.
async fn trial_view(app: &App, id: &str) -> Result<Trial, ApiError> {
    let t = db::trials::find(&app.db, id)
        .await?
        .ok_or_else(|| no_trial(id))?;
    let stored = db::results::find_summary(&app.db, id).await?;
    let (mut stride, mut results, mut fit, mut model_version) = (None, None, None, None);
    if let Some(s) = stored {
        let mut m = s.summary;
        let mut take = |k: &str| m.remove(k).unwrap_or(serde_json::Value::Null);
        stride = Some(take("stride"));
        fit = match take("fit") {
            serde_json::Value::Null => None,
            mut f => {
                // The series carry the fitted back force (`back_force_model_n`).
                if let Some(o) = f.as_object_mut() {
                    o.remove("back_force_n");
                }
                Some(f)
            }
        };
        let strings =
            |v: serde_json::Value| -> Vec<String> { serde_json::from_value(v).unwrap_or_default() };
        results = Some(TrialResults {
            model: take("model"),
            side: take("side").as_str().unwrap_or_default().to_string(),
            body_mass_kg: s.body_mass_kg,
            load_kg: take("load_kg").as_f64().unwrap_or(f64::NAN),
            back_model: match take("back_model") {
                serde_json::Value::Null => serde_json::json!("thesis"),
                v => v,
            },
            sensor_gain: take("sensor_gain").as_f64(),
            peaks: take("peaks"),
            metrics: take("metrics"),
            coefficients: take("coefficients"),
            coefficients_source: take("coefficients_source"),
            segments: take("segments"),
            ignored_columns: strings(take("ignored_columns")),
            warnings: strings(take("warnings")),
            computed_at: s.computed_at,
        });
        model_version = Some(s.model_version);
    }
    let links = TrialLinks {
        self_: trial_location(&t.id),
        horse: super::horses::horse_location(&t.horse_id),
        raw: format!("{}/raw", trial_location(&t.id)),
        series: format!("{}/series", trial_location(&t.id)),
        plot: format!("{}/plot.svg", trial_location(&t.id)),
        job: t.job_id.as_ref().map(|j| super::jobs::job_location(j)),
    };
    Ok(Trial {
        status: TrialStatus::parse(&t.status),
        id: t.id,
        horse_id: t.horse_id,
        error: t.error,
        file_name: t.file_name,
        content_type: t.content_type,
        format: t.format,
        size_bytes: t.size_bytes,
        sha256: t.sha256,
        metadata: t.metadata,
        metadata_fields: t.metadata_fields,
        options: t.options,
        side: t.side,
        sample_rate_hz: t.sample_rate_hz,
        row_count: t.row_count,
        warnings: t.warnings,
        created_at: t.created_at,
        updated_at: t.updated_at,
        job_id: t.job_id,
        model_version,
        stride,
        results,
        fit,
        links,
    })
}

/// Find a trial.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    responses(
        (status = 200, description = "The trial", body = Trial),
        (status = 404, description = "No such trial", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_trial(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Trial>, ApiError> {
    let id = parse_id(&id, "trial")?;
    Ok(Json(trial_view(&state, &id).await?))
}

/// 409 for a trial that has no results (yet, or because it failed).
async fn not_processed(app: &App, id: &str) -> ApiError {
    match db::trials::find(&app.db, id).await {
        Ok(Some(t)) if t.status == "failed" => ApiError::conflict(format!(
            "trial `{id}` failed and has no results: {}",
            t.error.unwrap_or_default()
        )),
        Ok(Some(t)) => ApiError::conflict(format!(
            "trial `{id}` is `{}`: its results appear when its status is `done` (see /api/v1/trials/{id})",
            t.status
        )),
        Ok(None) => no_trial(id),
        Err(e) => e.into(),
    }
}

/// A text cell for a spreadsheet: one that a spreadsheet would read as a formula
/// (`=`, `+`, `-`, `@`, tab, CR) gets a leading `'`; quoted when it holds a separator.
pub fn csv_text(s: &str) -> String {
    let s = if s.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        format!("'{s}")
    } else {
        s.to_string()
    };
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// The series as CSV: one row per sample, one column per series (empty cells for a
/// series the trial does not have).
pub fn series_csv(s: &Series) -> String {
    let mut columns: Vec<(String, Option<&[f64]>)> = vec![
        ("phase_pct".into(), Some(&s.phase_pct)),
        ("fore_top_force_n".into(), s.fore_top_force_n.as_deref()),
        ("hip_force_n".into(), s.hip_force_n.as_deref()),
        ("fore_grf_y_n".into(), Some(&s.fore_grf_y_n)),
        ("fore_grf_z_n".into(), Some(&s.fore_grf_z_n)),
        ("hind_grf_y_n".into(), Some(&s.hind_grf_y_n)),
        ("hind_grf_z_n".into(), Some(&s.hind_grf_z_n)),
        ("back_force_model_n".into(), Some(&s.back_force_model_n)),
        ("back_force_offset_n".into(), Some(&s.back_force_offset_n)),
        (
            "back_force_peak_to_low_n".into(),
            Some(&s.back_force_peak_to_low_n),
        ),
        (
            "back_force_measured_n".into(),
            s.back_force_measured_n.as_deref(),
        ),
    ];
    for j in &s.joints {
        let chain = j.chain.as_str();
        let base = if j.name.starts_with(&format!("{chain}_")) {
            j.name.clone()
        } else {
            format!("{chain}_{}", j.name)
        };
        for (suffix, v) in [
            ("force_y_n", &j.force_y_n),
            ("force_z_n", &j.force_z_n),
            ("force_n", &j.force_n),
            ("moment_nm", &j.moment_nm),
        ] {
            columns.push((format!("{base}_{suffix}"), Some(v.as_slice())));
        }
    }
    let mut out = String::new();
    let header: Vec<String> = columns.iter().map(|(n, _)| csv_text(n)).collect();
    out.push_str(&header.join(","));
    out.push('\n');
    for i in 0..s.phase_pct.len() {
        for (k, (_, v)) in columns.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            if let Some(x) = v.and_then(|v| v.get(i)).filter(|x| x.is_finite()) {
                out.push_str(&x.to_string());
            }
        }
        out.push('\n');
    }
    out
}

/// A trial's per-sample series over one stride.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}/series", tag = "trials",
    params(
        ("id" = String, Path, description = "Trial id"),
        ("format" = Option<String>, Query, description = "`json` (default) or `csv`"),
    ),
    responses(
        (status = 200, description = "The series", content(
            (SeriesDoc = "application/json"),
            (String = "text/csv"),
        )),
        (status = 404, description = "No such trial", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 409, description = "The trial has no results (not processed yet, or failed)", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "An unknown format", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_trial_series(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id, "trial")?;
    query.only(&["format"])?;
    let format = query.get("format").unwrap_or("json").to_ascii_lowercase();
    if format != "json" && format != "csv" {
        return Err(ApiError::field(
            "format",
            format!("`{format}` is not a series format: use `json` or `csv`"),
        ));
    }
    let Some(json) = db::results::find_series_json(&state.db, &id).await? else {
        return Err(not_processed(&state, &id).await);
    };
    if format == "json" {
        return Ok((
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            )],
            json,
        )
            .into_response());
    }
    let csv = tokio::task::spawn_blocking(move || {
        serde_json::from_str::<Series>(&json).map(|s| series_csv(&s))
    })
    .await?
    .map_err(|e| {
        ApiError::internal(format!(
            "the stored series of trial {id} is unreadable: {e}"
        ))
    })?;
    let disposition = format!("attachment; filename=\"trial-{id}-series.csv\"");
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/csv; charset=utf-8"),
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::try_from(disposition).map_err(ApiError::internal)?,
            ),
        ],
        csv,
    )
        .into_response())
}

/// The upload as received.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}/raw", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    responses(
        (status = 200, description = "The bytes as uploaded", content(
            (String = "text/csv"),
            (super::schemas::TrialUploadJsonDoc = "application/json"),
        )),
        (status = 404, description = "No such trial", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_trial_raw(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id, "trial")?;
    let raw = db::trials::raw(&state.db, &id)
        .await?
        .ok_or_else(|| no_trial(&id))?;
    let ext = if raw.content_type == "application/json" {
        "json"
    } else if raw.content_type == C3D_TYPE {
        "c3d"
    } else {
        "csv"
    };
    // The stored name came from a client: keep only harmless characters in the header.
    let name: String = raw
        .file_name
        .unwrap_or_else(|| format!("trial-{id}.{ext}"))
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_'))
        .collect();
    let disposition = format!("attachment; filename=\"{name}\"");
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::try_from(raw.content_type).map_err(ApiError::internal)?,
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::try_from(disposition).map_err(ApiError::internal)?,
            ),
            (
                header::X_CONTENT_TYPE_OPTIONS,
                HeaderValue::from_static("nosniff"),
            ),
        ],
        raw.raw,
    )
        .into_response())
}

/// Process a trial again (e.g. after a model upgrade or a change to the horse).
#[utoipa::path(
    post, path = "/api/v1/trials/{id}/reprocess", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    responses(
        (status = 202, description = "Queued (or already queued or running: that job)", body = TrialAccepted,
         headers(("location" = String, description = "/api/v1/trials/{id}"))),
        (status = 404, description = "No such trial", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 503, description = "The processing queue is full", body = ProblemDoc, content_type = "application/problem+json",
         headers(("retry-after" = u64, description = "Seconds"))),
    )
)]
pub async fn reprocess_trial(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id, "trial")?;
    let limits = &state.queue.config;
    let job_id =
        match db::trials::requeue(&state.db, &id, limits.max_attempts, limits.queue_limit).await? {
            Requeued::Queued { job_id } => {
                state.queue.wake();
                job_id
            }
            Requeued::AlreadyActive { job_id } => job_id,
            Requeued::QueueFull => return Err(queue_full()),
            Requeued::NotFound => return Err(no_trial(&id)),
        };
    Ok(queued(id, job_id, Vec::new()))
}

/// A labelled SVG plot of a processed trial.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}/plot.svg", tag = "trials",
    params(
        ("id" = String, Path, description = "Trial id"),
        ("kind" = Option<String>, Query, description = "`back` (default: back force, model and measured), `jrf` (joint reaction forces) or `grf` (ground reaction forces)"),
        ("y_max" = Option<f64>, Query, description = "The top of the force axis, N (its bottom is then 0), so that several plots share one axis: a number above 0 and at most 100000. Default: fitted to the data"),
    ),
    responses(
        (status = 200, description = "The plot: force against % of the stride from the fore hoof's strike, the hind hoof's strike marked, and on the back plot a dashed line at the load's weight", content_type = "image/svg+xml", body = String),
        (status = 404, description = "No such trial", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 409, description = "The trial has no results", body = ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "An unknown kind, or a `y_max` that is not a positive number of newtons (at most 100000)", body = ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_trial_plot(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    let id = parse_id(&id, "trial")?;
    query.only(&["kind", "y_max"])?;
    let y_max_n = query
        .get("y_max")
        .map(|v| parse_y_max(v).map_err(|m| ApiError::field("y_max", m)))
        .transpose()?;
    let (kind, what) = match query
        .get("kind")
        .unwrap_or("back")
        .to_ascii_lowercase()
        .as_str()
    {
        "back" => (TrialPlot::Back, "back force"),
        "jrf" => (TrialPlot::Jrf, "joint reaction forces"),
        "grf" => (TrialPlot::Grf, "ground reaction forces"),
        other => {
            return Err(ApiError::field(
                "kind",
                format!("`{other}` is not a plot: use `back`, `jrf` or `grf`"),
            ));
        }
    };
    let Some(result) = db::results::find_full(&state.db, &id).await? else {
        return Err(not_processed(&state, &id).await);
    };
    let trial = db::trials::find(&state.db, &id)
        .await?
        .ok_or_else(|| no_trial(&id))?;
    let horse = db::horses::find(&state.db, &trial.horse_id).await?;
    let horse_name = horse.map(|h| h.name).unwrap_or_else(|| "the horse".to_string());
    let title = format!("{}{} of {horse_name}", what[..1].to_uppercase(), &what[1..]);
    let marks = Marks {
        subtitle: Some(match trial.file_name {
            Some(f) => format!("Trial {f}, {} side", trial.side),
            None => format!("Trial uploaded {}, {} side", trial.created_at.get(..10).unwrap_or(&trial.created_at), trial.side),
        }),
        y_max_n,
        ..Marks::default()
    };
    let svg = tokio::task::spawn_blocking(move || trial_plot_svg(&result, kind, &title, &marks)).await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("image/svg+xml"),
        )],
        svg,
    )
        .into_response())
}
