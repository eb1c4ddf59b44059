//! Reading a trial upload out of an HTTP request (docs/api.md#trials): a CSV, JSON or C3D
//! body with metadata in the query string, or a multipart form with a `file` part and
//! metadata fields. What is read goes to [`crate::service::intake::accept`]; the API's
//! upload and the web form both read through here.
//!
//! **The memory budget.** All uploads in flight share one [`UploadBudget`] (the byte
//! semaphore in the app's state), charged before a body is read with what the upload may come to hold (its
//! declared length, [`BODY_FACTOR`] times: the bytes, their parse, the stored copy), and
//! again, once the bytes are seen to be a zip, with what unpacking it may take
//! ([`UNPACK_BYTES`]). An upload that cannot get its share within [`BUDGET_WAIT`] is
//! answered 503 with `Retry-After`. The charge is held until the upload is stored or
//! refused, also when its client leaves meanwhile ([`accept_charged`]), so the budget
//! bounds the sum of what every upload holds, whatever one upload's own bound is.

use std::collections::BTreeMap;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::{FromRequest, Multipart, Request};
use axum::http::{HeaderMap, StatusCode};

use super::error::ApiError;
use super::extract::{body_bytes, content_length, media_type, QueryMap};
use crate::app::{BudgetFull, Charge, UploadBudget};
use crate::ingest::{Format, MAX_UPLOAD_BYTES};
use crate::pipeline::ModelKind;
use crate::pipeline::TrialOptions;
use crate::service::intake::{self, Accepted, Upload};

/// What an upload may hold beyond its body's bytes, as a multiple of them: the bytes
/// themselves, their parse into columns of numbers, and the copy stored.
pub const BODY_FACTOR: usize = 3;

/// What unpacking a zip may take: the most all of one upload's entries may unpack to
/// together ([`crate::ingest::imu::archive::MAX_UNPACKED_BYTES`]; each is read as it is
/// unpacked, a MiB at a time, so this is a bound the reader never comes near for a bomb,
/// which is refused within its first MiB).
pub const UNPACK_BYTES: usize = crate::ingest::imu::archive::MAX_UNPACKED_BYTES as usize;

/// How long an upload waits for its share of the budget before it is answered 503.
pub const BUDGET_WAIT: Duration = Duration::from_secs(2);

/// The `Retry-After` of an upload refused for want of memory, seconds.
pub const BUDGET_RETRY_AFTER_S: u64 = 2;

/// Wait up to [`BUDGET_WAIT`] for `bytes` of the budget (all of it, if `bytes` is more:
/// such an upload runs alone); else a 503.
async fn charge(budget: &UploadBudget, bytes: usize) -> Result<Charge, ApiError> {
    budget
        .charge(bytes, BUDGET_WAIT)
        .await
        .map_err(|BudgetFull| budget_full(budget))
}

/// Add `bytes` to `charge`, as [`charge`] does (the total kept within the budget).
async fn extend(budget: &UploadBudget, charge: &mut Charge, bytes: usize) -> Result<(), ApiError> {
    budget
        .extend(charge, bytes, BUDGET_WAIT)
        .await
        .map_err(|BudgetFull| budget_full(budget))
}

fn budget_full(budget: &UploadBudget) -> ApiError {
    ApiError::unavailable(
        format!(
            "the server is holding as many uploads as its memory allows ({} MiB for all uploads at once); send this one again in a moment",
            budget.bytes() >> 20
        ),
        BUDGET_RETRY_AFTER_S,
    )
}

/// The body's declared length (`Content-Length`), else the largest body taken.
fn declared_length(headers: &HeaderMap) -> usize {
    content_length(headers).map_or(super::BODY_LIMIT_BYTES, |n| {
        n.min(super::BODY_LIMIT_BYTES as u64) as usize
    })
}

/// Store or refuse `upload` ([`intake::accept`]) in a task of its own that holds
/// `charge` to its end: a client that leaves meanwhile cannot give the budget back while
/// its upload is still being checked.
pub async fn accept_charged(
    state: &crate::app::AppState,
    horse: crate::db::horses::Horse,
    upload: Upload,
    charge: Charge,
) -> Result<Accepted, ApiError> {
    let state = state.clone();
    tokio::spawn(async move {
        let _charge = charge;
        intake::accept(&state.db, &state.queue, &horse, upload).await
    })
    .await?
    .map_err(ApiError::from)
}

/// Query parameters and form fields of an upload that are options of the request, not
/// trial metadata; everything else goes to ingest as metadata (which names any unknown one).
pub const UPLOAD_OPTIONS: &[&str] = &["file_name", "marker_map", "model", "back_model", "kind"];

/// What an upload is: a lab trial (the default) or a phone recording (`kind=imu`). A zip
/// (`zip`: its media type, name or bytes said so) is a phone app's export, so it is a phone
/// recording unless `kind` says otherwise, which is refused.
fn take_kind(fields: &mut BTreeMap<String, String>, zip: bool) -> Result<bool, ApiError> {
    match fields.remove("kind").map(|k| k.trim().to_ascii_lowercase()).as_deref() {
        None | Some("") => Ok(zip),
        Some("lab") if zip => Err(ApiError::field(
            "kind",
            "a zip is read only as a phone app's export (phyphox or Sensor Logger): upload it with `kind=imu`, or upload a lab trial as CSV, JSON or C3D",
        )),
        Some("lab") => Ok(false),
        Some("imu") | Some("phone") => Ok(true),
        Some(other) => Err(ApiError::field(
            "kind",
            format!("`{other}` is not a kind of upload: use `lab` (markers, force plates, back sensors; the default) or `imu` (a phone or IMU on the saddle)"),
        )),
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

/// Read an upload from a request: a CSV or JSON body, or a multipart form with a `file`;
/// with its charge on `budget` (see the module doc), to be held until it is stored.
pub async fn read_upload<S: Send + Sync>(
    state: &S,
    budget: &UploadBudget,
    query: QueryMap,
    req: Request,
) -> Result<(Upload, Charge), ApiError> {
    let mut charge = charge(
        budget,
        BODY_FACTOR.saturating_mul(declared_length(req.headers())),
    )
    .await?;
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
                let format = Format::of_part(part_type.as_deref(), part_name.as_deref(), &bytes);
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
        let format = match Format::of_media_type(&media) {
            Some(f) => f,
            None if media.is_empty() => {
                return Err(ApiError::unsupported_media_type(
                    "say what the body is with Content-Type: text/csv, application/json, application/octet-stream (a C3D file), application/zip (a phone app's export) or multipart/form-data",
                ))
            }
            None => {
                return Err(ApiError::unsupported_media_type(format!(
                    "`{media}` is not a trial format: send text/csv, application/json, application/octet-stream (a C3D file), application/zip (a phone app's export) or multipart/form-data (docs/trial-format.md)"
                )))
            }
        };
        (body_bytes(req).await?, format, None)
    };
    // A zip sent as `application/octet-stream` (what clients send for any binary file) is
    // told by its first bytes, not taken for a C3D file.
    let format = if format == Format::C3d && crate::ingest::imu::archive::is_zip(&bytes) {
        Format::Imu
    } else {
        format
    };
    // A picture, a PDF or an Office file is named before anything else is read of it.
    crate::ingest::sniff::check(&bytes, true)?;
    if crate::ingest::imu::archive::is_zip(&bytes) {
        extend(budget, &mut charge, UNPACK_BYTES).await?;
    }
    super::extract::refuse_nul(&fields)?;
    let imu = take_kind(&mut fields, format == Format::Imu)?;
    let (options, file_name) = take_options(&mut fields)?;
    if imu && options != TrialOptions::default() {
        return Err(ApiError::field(
            "kind",
            "`marker_map`, `model` and `back_model` apply to lab trials only: leave them out of a phone recording",
        ));
    }
    let upload = Upload {
        bytes,
        // A phone's export is a CSV like a lab trial's: only `kind` tells them apart.
        format: if imu { Format::Imu } else { format },
        file_name: file_name.or(part_name),
        fields,
        options,
    };
    Ok((upload, charge))
}
