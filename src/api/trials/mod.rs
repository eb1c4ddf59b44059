//! `/api/v1/horses/{id}/trials` and `/api/v1/trials/...`: uploads (read by
//! [`crate::http::upload`], accepted by [`crate::service::intake`]), and everything a
//! processed trial shows. The wire shapes are in [`types`], the reading of a stored trial
//! into them in [`view`], the CSV export in [`export`].

pub mod changes;
pub mod export;
pub mod types;
pub mod view;

use axum::extract::{Request, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;

pub use export::{csv_download, csv_text, series_csv};
pub use types::*;
pub(crate) use view::no_trial;
use view::{not_processed, stored_trial, trial_view, NoSuchTrial};

use super::answer::{json_text, located, svg};
use super::horses::{stored_horse, NoSuchHorse};
use super::predictions::y_max_of;
use super::schemas::{
    BadListQuery, C3dBodyDoc, PlotKind, SeriesFormat, TrialUploadFormDoc, TrialUploadJsonDoc,
};
use crate::app::AppState;
use crate::domain::{HorseId, JobId, Status, TrialId};
use crate::http::extract::{IdPath, QueryMap};
use crate::http::upload::{accept_charged, read_upload};
use crate::http::ApiError;
use crate::ingest::{Condition, C3D_TYPE};
use crate::model::back::BackModel;
use crate::model::Side;
use crate::pipeline::{ModelKind, Series};
use crate::plot::{trial_plot_svg, Marks, TrialPlot};
use crate::service::intake::{self, Accepted};
use crate::service::trials::Requeued;

/// 202 with `Location`: a trial whose job is queued (an upload or a reprocess).
fn queued(trial_id: TrialId, job_id: JobId, warnings: Vec<String>) -> Response {
    let location = trial_location(&trial_id);
    let body = TrialAccepted {
        trial_id,
        job_id,
        status: "queued".to_string(),
        warnings,
    };
    located(StatusCode::ACCEPTED, location, body)
}

/// Upload a trial.
#[utoipa::path(
    post, path = "/api/v1/horses/{id}/trials", tag = "trials",
    params(
        ("id" = String, Path, description = "Horse id"),
        ("side" = Option<Side>, Query, description = "Metadata (docs/trial-format.md): `left` or `right`"),
        ("gait" = Option<String>, Query, max_length = 100, description = "Metadata: only `walk` is modelled"),
        ("speed_m_s" = Option<f64>, Query, minimum = 0, maximum = 10, description = "Metadata: walking speed, m/s, 0 to 10"),
        ("condition" = Option<Condition>, Query, description = "Metadata: `unloaded`, `surcingle` or `loaded`"),
        ("load_kg" = Option<f64>, Query, exclusive_minimum = 0, maximum = 200, description = "Metadata: load on the back, kg, above 0 and at most 200"),
        ("stride_time_s" = Option<f64>, Query, minimum = 0.3, maximum = 5, description = "Metadata: overrides stride detection, s, 0.3 to 5"),
        ("filter_cutoff_hz" = Option<f64>, Query, minimum = 0, maximum = 100, description = "Metadata: marker low-pass cutoff, Hz, 0 (none) to 100"),
        ("grf_threshold_n" = Option<f64>, Query, exclusive_minimum = 0, maximum = 10000, description = "Metadata: stance detection threshold, N, above 0 and at most 10000"),
        ("area_factor" = Option<f64>, Query, exclusive_minimum = 0, maximum = 1000, description = "Metadata: back sensor sum to total force, above 0 and at most 1000"),
        ("recorded_at" = Option<String>, Query, description = "Metadata: when recorded (2026-12-16, 2026-12-16T09:30, 16.12.2026, …; docs/trial-format.md#metadata)"),
        ("notes" = Option<String>, Query, max_length = 10000, description = "Metadata: free text"),
        ("marker_map" = Option<String>, Query, description = "JSON object: upload marker name → landmark name"),
        ("model" = Option<ModelKind>, Query, description = "`full` or `approximate` (default: full when the trial has markers)"),
        ("back_model" = Option<BackModel>, Query, description = "`anchored` (default: the back force averages the load's weight, docs/model.md#weight-anchor) or `thesis` (the thesis's model as published)"),
        ("file_name" = Option<String>, Query, description = "A name for a CSV, JSON or C3D body (a form's file part has its own)"),
        ("axes" = Option<String>, Query, description = "C3D only: the craniocaudal and vertical lab axes, e.g. `x,z` (default), `y,z`, `-x,y`"),
        ("travel" = Option<String>, Query, description = "C3D only: direction of travel along the craniocaudal axis, `+`, `-` or `auto` (default: from the markers)"),
    ),
    request_body(description = "The trial (docs/trial-format.md), as CSV, JSON, a C3D file (`application/octet-stream` or `application/x-c3d`; README \"C3D import\"), or a form with a `file` (a `.c3d` file name or C3D bytes are read as C3D) and metadata fields",
        content(
            (String = "text/csv"),
            (C3dBodyDoc = "application/octet-stream"),
            (TrialUploadJsonDoc = "application/json"),
            (TrialUploadFormDoc = "multipart/form-data"),
        )),
    responses(
        (status = 202, description = "Stored as received and queued", body = TrialAccepted,
         headers(("location" = String, description = "/api/v1/trials/{id}"))),
        (status = 200, description = "These bytes were already uploaded for this horse: the existing trial", body = Trial,
         headers(("location" = String, description = "/api/v1/trials/{id}"))),
        (status = 400, description = "The body is not readable as what its Content-Type says"),
        NoSuchHorse,
        (status = 413, description = "The file is larger than 64 MiB"),
        (status = 415, description = "Not CSV, JSON, C3D or a form"),
        (status = 422, description = "The trial is invalid: `errors` names the column and line, or the metadata field"),
        (status = 503, description = "The processing queue is full; retry after `Retry-After` seconds",
         headers(("retry-after" = u64, description = "Seconds"))),
    )
)]
pub async fn create_trial(
    State(state): State<AppState>,
    IdPath(horse_id): IdPath<HorseId>,
    query: QueryMap,
    req: Request,
) -> Result<Response, ApiError> {
    // A horse that does not exist is a 404 before the body is read.
    let horse = stored_horse(&state, &horse_id).await?;
    let (upload, charge) = read_upload(&state, &state.upload_budget, query, req).await?;
    match accept_charged(&state, horse, upload, charge).await? {
        Accepted::Created {
            trial_id,
            job_id,
            warnings,
        } => Ok(queued(trial_id, job_id, warnings)),
        Accepted::Duplicate { trial_id } => {
            let trial = trial_view(&state, &trial_id).await?;
            Ok(located(StatusCode::OK, trial_location(&trial_id), trial))
        }
    }
}

/// List a horse's trials, oldest first.
#[utoipa::path(
    get, path = "/api/v1/horses/{id}/trials", tag = "trials",
    params(
        ("id" = String, Path, description = "Horse id"),
        ("status" = Option<Status>, Query, description = "Only trials with this status: queued, running, done or failed"),
        ("limit" = Option<u32>, Query, minimum = 1, maximum = 500, description = "Page size, 1 to 500 (default 50)"),
        ("after" = Option<String>, Query, pattern = r"^\s*([0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12})?\s*$", description = "The `next` of the previous page (an id); empty is none"),
    ),
    responses(
        (status = 200, description = "A page of trials", body = TrialPage),
        NoSuchHorse,
        BadListQuery,
    )
)]
pub async fn list_trials(
    State(state): State<AppState>,
    IdPath(horse_id): IdPath<HorseId>,
    query: QueryMap,
) -> Result<Json<TrialPage>, ApiError> {
    query.only(&["status", "limit", "after"])?;
    // Given but empty (`status=`) is no status, and refused like any other non-status.
    let status = query
        .given("status")
        .map(|s| {
            s.parse::<Status>().map_err(|_| {
                ApiError::field(
                    "status",
                    format!("`{s}` is not a status: use queued, running, done or failed"),
                )
            })
        })
        .transpose()?;
    let (after, limit) = (query.after()?, query.limit()?);
    stored_horse(&state, &horse_id).await?;
    let page =
        crate::service::trials::list_for_horse(&state.db, &horse_id, status.as_ref(), after, limit)
            .await?;
    Ok(Json(TrialPage {
        items: page
            .items
            .into_iter()
            .map(|row| {
                let t = row.trial;
                TrialListItem {
                    status: t.status,
                    id: t.id,
                    horse_id: t.horse_id,
                    error: t.error,
                    file_name: t.file_name,
                    format: t.format,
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

/// Find a trial.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    responses(
        (status = 200, description = "The trial", body = Trial),
        NoSuchTrial,
    )
)]
pub async fn find_trial(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
) -> Result<Json<Trial>, ApiError> {
    Ok(Json(trial_view(&state, &id).await?))
}

/// A trial's per-sample series over one stride.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}/series", tag = "trials",
    params(
        ("id" = String, Path, description = "Trial id"),
        ("format" = inline(Option<SeriesFormat>), Query, description = "`json` (default) or `csv`"),
    ),
    responses(
        (status = 200, description = "The series", content(
            (Series = "application/json"),
            (String = "text/csv"),
        )),
        NoSuchTrial,
        (status = 409, description = "The trial has no results (not processed yet, or failed)"),
        (status = 422, description = "An unknown format"),
    )
)]
pub async fn find_trial_series(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    query.only(&["format"])?;
    let format = query.given("format").unwrap_or("json").to_ascii_lowercase();
    if format != "json" && format != "csv" {
        return Err(ApiError::field(
            "format",
            format!("`{format}` is not a series format: use `json` or `csv`"),
        ));
    }
    let Some(json) = crate::service::trials::series_json(&state.db, &id).await? else {
        if crate::service::trials::field_result(&state.db, &id)
            .await?
            .is_some()
        {
            return Err(ApiError::conflict(format!(
                "trial `{id}` is a phone recording: it has no lab series; its stride profile is `phone.result.profile` of /api/v1/trials/{id}, and its raw readings are /api/v1/trials/{id}/raw"
            )));
        }
        return Err(not_processed(&state, &id).await);
    };
    if format == "json" {
        return Ok(json_text(json));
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
    csv_download(&format!("trial-{id}-series.csv"), csv)
}

/// The upload as received.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}/raw", tag = "trials",
    params(("id" = String, Path, description = "Trial id")),
    responses(
        (status = 200, description = "The bytes as uploaded", content(
            (String = "text/csv"),
            (TrialUploadJsonDoc = "application/json"),
        )),
        NoSuchTrial,
    )
)]
pub async fn find_trial_raw(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
) -> Result<Response, ApiError> {
    let raw = crate::service::trials::raw(&state.db, &id)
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
        NoSuchTrial,
        (status = 503, description = "The processing queue is full",
         headers(("retry-after" = u64, description = "Seconds"))),
    )
)]
pub async fn reprocess_trial(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
) -> Result<Response, ApiError> {
    let limits = &state.queue.config;
    let job_id = match crate::service::trials::requeue(
        &state.db,
        &id,
        limits.max_attempts,
        limits.queue_limit,
    )
    .await?
    {
        Requeued::Queued { job_id } => {
            state.queue.wake();
            job_id
        }
        Requeued::AlreadyActive { job_id } => job_id,
        Requeued::QueueFull => return Err(intake::queue_full().into()),
        Requeued::NotFound => return Err(no_trial(&id)),
    };
    Ok(queued(id, job_id, Vec::new()))
}

/// A labelled SVG plot of a processed trial.
#[utoipa::path(
    get, path = "/api/v1/trials/{id}/plot.svg", tag = "trials",
    params(
        ("id" = String, Path, description = "Trial id"),
        ("kind" = inline(Option<PlotKind>), Query, description = "`back` (default: back force, model and measured), `jrf` (joint reaction forces), `grf` (ground reaction forces), or for a phone recording `timeline` (the vertical acceleration over the whole recording, each stretch shaded by what it held, the walks used marked)"),
        ("y_max" = Option<f64>, Query, exclusive_minimum = 0, maximum = 100000, description = "The top of the force axis, N (its bottom is then 0), so that several plots share one axis: a number above 0 and at most 100000. Default: fitted to the data"),
    ),
    responses(
        (status = 200, description = "The plot: force against % of the stride from the fore hoof's strike, the hind hoof's strike marked, and on the back plot a dashed line at the load's weight", content_type = "image/svg+xml", body = String),
        NoSuchTrial,
        (status = 409, description = "The trial has no results"),
        (status = 422, description = "An unknown kind, or a `y_max` that is not a positive number of newtons (at most 100000)"),
    )
)]
pub async fn find_trial_plot(
    State(state): State<AppState>,
    IdPath(id): IdPath<TrialId>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    query.only(&["kind", "y_max"])?;
    let y_max_n = y_max_of(&query)?;
    let (kind, what) = match query
        .get("kind")
        .unwrap_or("back")
        .to_ascii_lowercase()
        .as_str()
    {
        "back" => (TrialPlot::Back, "back force"),
        "jrf" => (TrialPlot::Jrf, "joint reaction forces"),
        "grf" => (TrialPlot::Grf, "ground reaction forces"),
        "timeline" => return timeline_plot(&state, &id).await,
        other => {
            return Err(ApiError::field(
                "kind",
                format!("`{other}` is not a plot: use `back`, `jrf`, `grf` or (a phone recording's) `timeline`"),
            ));
        }
    };
    let Some(result) = crate::service::trials::result(&state.db, &id).await? else {
        // No lab result: a phone recording's, or none yet.
        if let Some(field) = crate::service::trials::field_result(&state.db, &id).await? {
            if kind != TrialPlot::Back {
                return Err(ApiError::field(
                    "kind",
                    "a phone recording has only the back force (`back`): it measures no joint or ground forces",
                ));
            }
            return phone_plot(&state, &id, field, y_max_n).await;
        }
        return Err(not_processed(&state, &id).await);
    };
    let (trial, horse_name) = trial_of_horse(&state, &id).await?;
    let side = crate::service::trials::side_text(trial.side);
    let title = format!("{}{} of {horse_name}", what[..1].to_uppercase(), &what[1..]);
    let marks = Marks {
        subtitle: Some(match trial.file_name {
            Some(f) => format!("Trial {f}, {side} side"),
            None => format!(
                "Trial uploaded {}, {side} side",
                trial.created_at.get(..10).unwrap_or(&trial.created_at),
            ),
        }),
        y_max_n,
        ..Marks::default()
    };
    let body =
        tokio::task::spawn_blocking(move || trial_plot_svg(&result, kind, &title, &marks)).await?;
    Ok(svg(body))
}

/// A stored trial and the name of its horse for a plot's title (`the horse` if it is gone).
async fn trial_of_horse(
    state: &AppState,
    id: &TrialId,
) -> Result<(crate::service::trials::Trial, String), ApiError> {
    let trial = stored_trial(state, id).await?;
    let horse_name = crate::service::horses::find(&state.db, &trial.horse_id)
        .await?
        .map(|h| h.name)
        .unwrap_or_else(|| "the horse".to_string());
    Ok((trial, horse_name))
}

/// A phone recording's timeline (docs/model.md#segments): what each stretch held, and the
/// walks used.
async fn timeline_plot(state: &AppState, id: &TrialId) -> Result<Response, ApiError> {
    let Some(field) = crate::service::trials::field_result(&state.db, id).await? else {
        if crate::service::trials::result(&state.db, id)
            .await?
            .is_some()
        {
            return Err(ApiError::field("kind", "a lab trial has no timeline: it is one stride on the force plates (`back`, `jrf` or `grf`)"));
        }
        return Err(not_processed(state, id).await);
    };
    let r = field.result;
    let title = "What the recording holds, second by second".to_string();
    let body = tokio::task::spawn_blocking(move || {
        crate::plot::timeline_plot_svg(&title, r.duration_s, &r.trace, &r.segments, &r.bouts)
    })
    .await?;
    Ok(svg(body))
}

/// The plot of a phone recording's profile (docs/model.md#field-measurement): the force
/// under the 12 kg reference over one stride from its lowest point, with the strides'
/// spread as the band.
async fn phone_plot(
    state: &AppState,
    id: &TrialId,
    field: crate::service::trials::StoredField,
    y_max_n: Option<f64>,
) -> Result<Response, ApiError> {
    let (trial, horse_name) = trial_of_horse(state, id).await?;
    let p = field.result.profile;
    let when = trial
        .recorded_at
        .as_deref()
        .unwrap_or(trial.created_at.get(..10).unwrap_or(&trial.created_at))
        .to_string();
    let marks = Marks {
        subtitle: Some(format!(
            "Measured with a phone on the saddle, {when}, over {} strides",
            p.strides
        )),
        weight: Marks::load_weight(crate::model::imu::REFERENCE_LOAD_KG, "the load"),
        y_max_n,
        ..Marks::default()
    };
    let title = format!("Back force of {horse_name} under a 12 kg load");
    let body = tokio::task::spawn_blocking(move || {
        crate::plot::measured_profile_plot_svg(&p.force_n, &p.spread_n, &title, &marks)
    })
    .await?;
    Ok(svg(body))
}
