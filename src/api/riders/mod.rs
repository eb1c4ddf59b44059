//! `/api/v1/riders` (docs/api.md#riders): riders and their needs, the matches run
//! and saved for them, their sessions, and the CSV downloads of a rider's sessions and of
//! a saved match. Editors and admins only ([`crate::auth::rules`]): a rider is personal
//! data. The use cases are [`crate::service::riders`]; these handlers log ids only.

use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Deserialize;

use super::answer::{json_text, located};
use super::schemas::BadListQuery;
use super::trials::{csv_download, csv_text};
use crate::app::AppState;
use crate::domain::{RiderId, SavedMatchId};
use crate::http::extract::{ApiJson, IdPath, QueryMap};
use crate::http::ApiError;
use crate::model::matching::Confidence;
use crate::requests::matching::MatchResponse;
use crate::requests::riders::{NewRider, NewSession, RiderPatch};
use crate::service::riders;
use crate::service::riders::RiderFilter;

mod types;
pub use types::*;

/// `after` and `limit` of a list's query, which takes no other parameter.
fn page_of(query: &QueryMap) -> Result<(Option<uuid::Uuid>, u32), ApiError> {
    query.only(&["limit", "after"])?;
    Ok((query.after()?, query.limit()?))
}

/// Where a rider lives.
pub fn rider_location(id: &RiderId) -> String {
    format!("/api/v1/riders/{id}")
}

/// Where a rider's saved match lives.
pub fn saved_match_location(rider_id: &RiderId, match_id: &SavedMatchId) -> String {
    format!("/api/v1/riders/{rider_id}/matches/{match_id}")
}

/// `head` (a JSON object) with `raw` JSON texts appended as its last members, so that
/// stored JSON is answered byte for byte (re-encoding it would reorder its keys).
fn with_raw(head: serde_json::Value, raw: &[(&str, &str)]) -> String {
    let mut out = head.to_string();
    out.pop(); // the closing brace
    for (key, text) in raw {
        if out.len() > 1 {
            out.push(',');
        }
        out.push_str(&serde_json::Value::from(*key).to_string());
        out.push(':');
        out.push_str(text);
    }
    out.push('}');
    out
}

/// The members of a saved match other than the stored JSON.
fn saved_head(m: &crate::service::riders::SavedMatch) -> serde_json::Value {
    serde_json::json!({
        "id": m.id,
        "rider_id": m.rider_id,
        "model_version": m.model_version,
        "created_at": m.created_at,
    })
}

/// A saved match as JSON text: its request and answer as stored.
fn saved_json(m: &crate::service::riders::SavedMatch) -> String {
    with_raw(
        saved_head(m),
        &[("request", &m.request), ("answer", &m.answer)],
    )
}

/// What a list shows of a stored answer.
#[derive(Deserialize)]
struct AnswerBrief {
    ranked_total: usize,
    items: Vec<ItemBrief>,
}

#[derive(Deserialize)]
struct ItemBrief {
    horse: HorseBrief,
}

#[derive(Deserialize)]
struct HorseBrief {
    name: String,
}

/// A saved match in a list, as JSON text: the request as stored, the answer in brief.
fn saved_brief_json(m: &crate::service::riders::SavedMatch) -> Result<String, ApiError> {
    let brief: AnswerBrief = serde_json::from_str(&m.answer)
        .map_err(|e| ApiError::internal(format!("the saved match {} does not read: {e}", m.id)))?;
    let mut head = saved_head(m);
    head["ranked_total"] = brief.ranked_total.into();
    head["best"] = brief.items.first().map(|i| i.horse.name.clone()).into();
    Ok(with_raw(head, &[("request", &m.request)]))
}

/// Add a rider.
#[utoipa::path(
    post, path = "/api/v1/riders", tag = "riders",
    request_body = NewRider,
    responses(
        (status = 201, description = "The rider", body = RiderRecord,
         headers(("location" = String, description = "/api/v1/riders/{id}"))),
        (status = 422, description = "A field is missing or out of bounds (`errors` names it); nothing is stored"),
    )
)]
pub async fn create_rider(
    State(state): State<AppState>,
    ApiJson(body): ApiJson<NewRider>,
) -> Result<Response, ApiError> {
    let rider = riders::create(&state.db, &body).await?;
    let location = rider_location(&rider.id);
    Ok(located(
        StatusCode::CREATED,
        location,
        RiderRecord::from(rider),
    ))
}

/// List riders, oldest first.
#[utoipa::path(
    get, path = "/api/v1/riders", tag = "riders",
    params(
        ("q" = Option<String>, Query, description = "Only riders whose name contains this text (case-insensitive)"),
        PageQuery,
    ),
    responses(
        (status = 200, description = "A page of riders", body = RiderPage),
        BadListQuery,
    )
)]
pub async fn list_riders(
    State(state): State<AppState>,
    query: QueryMap,
) -> Result<Json<RiderPage>, ApiError> {
    query.only(&["q", "limit", "after"])?;
    let filter = RiderFilter {
        q: query.get("q").map(str::to_string),
        after: query.after()?,
        limit: query.limit()?,
    };
    let page = riders::list(&state.db, &filter).await?;
    Ok(Json(RiderPage {
        items: page.items.into_iter().map(RiderRecord::from).collect(),
        next: page.next,
    }))
}

/// Find a rider.
#[utoipa::path(
    get, path = "/api/v1/riders/{id}", tag = "riders",
    params(("id" = String, Path, format = Uuid, description = "Rider id")),
    responses(
        (status = 200, description = "The rider", body = RiderRecord),
        NoSuchRider,
    )
)]
pub async fn find_rider(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
) -> Result<Json<RiderRecord>, ApiError> {
    Ok(Json(riders::find(&state.db, &id).await?.into()))
}

/// Change some of a rider's fields (`needs` is replaced as a whole; `null` clears `name`,
/// `height_m` and `needs`).
#[utoipa::path(
    patch, path = "/api/v1/riders/{id}", tag = "riders",
    params(("id" = String, Path, format = Uuid, description = "Rider id")),
    request_body = RiderPatch,
    responses(
        (status = 200, description = "The changed rider", body = RiderRecord),
        NoSuchRider,
        (status = 422, description = "A field is out of bounds (`errors` names it); nothing is changed"),
    )
)]
pub async fn update_rider(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
    ApiJson(body): ApiJson<RiderPatch>,
) -> Result<Json<RiderRecord>, ApiError> {
    Ok(Json(riders::update(&state.db, &id, &body).await?.into()))
}

/// Delete a rider with their sessions and saved matches (nothing is kept).
#[utoipa::path(
    delete, path = "/api/v1/riders/{id}", tag = "riders",
    params(("id" = String, Path, format = Uuid, description = "Rider id")),
    responses(
        (status = 204, description = "Deleted, with the rider's sessions and saved matches"),
        NoSuchRider,
    )
)]
pub async fn delete_rider(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
) -> Result<StatusCode, ApiError> {
    riders::delete(&state.db, &id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// `save` of the query: `true` or `false` (default).
fn save_flag(query: &QueryMap) -> Result<bool, ApiError> {
    query.only(&["save"])?;
    match query.given("save") {
        None | Some("false") => Ok(false),
        Some("true") => Ok(true),
        Some(v) => Err(ApiError::field(
            "save",
            format!("`{v}` is not `true` or `false`"),
        )),
    }
}

/// Run the match for the rider's current mass, height and needs (the ranking of
/// `POST /matches`); with `save=true`, store it.
#[utoipa::path(
    post, path = "/api/v1/riders/{id}/matches", tag = "riders",
    params(
        ("id" = String, Path, format = Uuid, description = "Rider id"),
        ("save" = Option<bool>, Query, description = "`true`: store the request, the answer, the model version and the time, and answer 201 with the saved match; `false` (default): answer the match, store nothing"),
    ),
    responses(
        (status = 200, description = "The match answer, as `POST /matches` answers it (nothing stored)", body = MatchResponse),
        (status = 201, description = "The saved match", body = SavedMatchDoc,
         headers(("location" = String, description = "/api/v1/riders/{id}/matches/{match_id}"))),
        NoSuchRider,
        (status = 422, description = "`save` is not true or false, or the rider's needs cannot be matched now (an intensity with fewer than three horses with a prediction)"),
    )
)]
pub async fn create_rider_match(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    let save = save_flag(&query)?;
    let ran = riders::run_match(&state, &id, save).await?;
    Ok(match ran.saved {
        Some(saved) => (
            StatusCode::CREATED,
            [(header::LOCATION, saved_match_location(&id, &saved.id))],
            json_text(saved_json(&saved)),
        )
            .into_response(),
        None => json_text(ran.answer_json),
    })
}

/// List a rider's saved matches, oldest first.
#[utoipa::path(
    get, path = "/api/v1/riders/{id}/matches", tag = "riders",
    params(
        ("id" = String, Path, format = Uuid, description = "Rider id"),
        PageQuery,
    ),
    responses(
        (status = 200, description = "A page of saved matches in brief", body = SavedMatchPage),
        NoSuchRider,
        BadListQuery,
    )
)]
pub async fn list_rider_matches(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
    query: QueryMap,
) -> Result<Response, ApiError> {
    let (after, limit) = page_of(&query)?;
    let page = riders::saved_matches(&state.db, &id, after, limit).await?;
    let items = page
        .items
        .iter()
        .map(saved_brief_json)
        .collect::<Result<Vec<_>, _>>()?;
    let head = serde_json::json!({ "next": page.next });
    let body = with_raw(head, &[("items", &format!("[{}]", items.join(",")))]);
    Ok(json_text(body))
}

/// A rider's saved match: the request and the answer exactly as they were then.
#[utoipa::path(
    get, path = "/api/v1/riders/{id}/matches/{match_id}", tag = "riders",
    params(
        ("id" = String, Path, format = Uuid, description = "Rider id"),
        ("match_id" = String, Path, format = Uuid, description = "Saved match id"),
    ),
    responses(
        (status = 200, description = "The saved match", body = SavedMatchDoc),
        (status = 404, description = "No such rider, or no such saved match of this rider"),
    )
)]
pub async fn find_rider_match(
    State(state): State<AppState>,
    IdPath((id, match_id)): IdPath<(RiderId, SavedMatchId)>,
) -> Result<Response, ApiError> {
    let saved = riders::saved_match(&state.db, &id, &match_id).await?;
    Ok(json_text(saved_json(&saved)))
}

/// A prediction source as the API writes it (`fitted`, `breed_mass`, `breed_template`).
fn source_key(s: crate::model::prediction::PredictionSource) -> String {
    serde_json::to_value(s)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The confidence as the CSV writes it.
fn confidence_key(c: Confidence) -> &'static str {
    match c {
        Confidence::High => "high",
        Confidence::Moderate => "moderate",
        Confidence::Low => "low",
    }
}

/// The verdict's key in a CSV.
fn fit_key(f: crate::model::matching::Fit) -> &'static str {
    use crate::model::matching::Fit;
    match f {
        Fit::Fits => "fits",
        Fit::FitsPartly => "fits_partly",
        Fit::DoesNotFit => "does_not_fit",
    }
}

/// A saved match's ranked horses as CSV: one row per horse, best first, with its figures
/// for the rider and the reasons in words (the verdict, the targets it misses, how far to
/// trust it).
pub fn saved_match_csv(answer: &MatchResponse) -> String {
    let mut out = String::from(
        "rank,horse_id,horse_name,breed,demo,score,meets_all_targets,missed_targets,headline,source,confidence,confidence_note,peak_force_n,range_n,dynamic_load_factor,stride_frequency_hz,dynamic_load_factor_band,range_band,fit,intensity\n",
    );
    for (i, m) in answer.items.iter().enumerate() {
        let missed: Vec<&str> = m
            .checks
            .iter()
            .filter(|c| !c.hard && c.pass == Some(false))
            .map(|c| c.criterion.words())
            .collect();
        let p = &m.predicted;
        let (dlf_band, range_band) = m
            .bands
            .map_or(("", ""), |b| (b.dynamic_load_factor.word(), b.range.word()));
        let cells = [
            (i + 1).to_string(),
            csv_text(&m.horse.id),
            csv_text(&m.horse.name),
            csv_text(&m.horse.breed),
            m.horse.demo.to_string(),
            format!("{:.4}", m.score),
            m.meets_all_targets.to_string(),
            csv_text(&missed.join("; ")),
            csv_text(&m.headline),
            source_key(m.source),
            confidence_key(m.confidence).to_string(),
            csv_text(&m.confidence_note),
            format!("{:.1}", p.peak_force_n),
            format!("{:.1}", p.range_n),
            format!("{:.3}", p.dynamic_load_factor),
            format!("{:.3}", p.stride_frequency_hz),
            dlf_band.to_string(),
            range_band.to_string(),
            m.fit.map_or("", fit_key).to_string(),
            m.intensity.map_or("", |i| i.word()).to_string(),
        ];
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// A saved match's ranked horses as a CSV download.
#[utoipa::path(
    get, path = "/api/v1/riders/{id}/matches/{match_id}/ranking.csv", tag = "riders",
    params(
        ("id" = String, Path, format = Uuid, description = "Rider id"),
        ("match_id" = String, Path, format = Uuid, description = "Saved match id"),
    ),
    responses(
        (status = 200, description = "One row per ranked horse, best first: rank, horse, score, whether it meets every target, the targets it misses, the verdict, the prediction's source and confidence, its figures for the rider and its bands. A cell a spreadsheet would read as a formula gets a leading `'`", body = String, content_type = "text/csv"),
        (status = 404, description = "No such rider, or no such saved match of this rider"),
    )
)]
pub async fn find_rider_match_csv(
    State(state): State<AppState>,
    IdPath((id, match_id)): IdPath<(RiderId, SavedMatchId)>,
) -> Result<Response, ApiError> {
    let saved = riders::saved_match(&state.db, &id, &match_id).await?;
    let answer = riders::saved_answer(&saved)?;
    csv_download(
        &format!("saved-match-{match_id}.csv"),
        saved_match_csv(&answer),
    )
}

/// Record a session of the rider.
#[utoipa::path(
    post, path = "/api/v1/riders/{id}/sessions", tag = "riders",
    params(("id" = String, Path, format = Uuid, description = "Rider id")),
    request_body = NewSession,
    responses(
        (status = 201, description = "The session", body = SessionRecord),
        NoSuchRider,
        (status = 422, description = "A field is wrong, or no horse has this `horse_id` (`errors` names it); nothing is stored"),
    )
)]
pub async fn create_rider_session(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
    ApiJson(body): ApiJson<NewSession>,
) -> Result<Response, ApiError> {
    let session = riders::record_session(&state.db, &id, &body).await?;
    Ok((StatusCode::CREATED, Json(SessionRecord::from(session))).into_response())
}

/// List a rider's sessions in the order they were recorded.
#[utoipa::path(
    get, path = "/api/v1/riders/{id}/sessions", tag = "riders",
    params(
        ("id" = String, Path, format = Uuid, description = "Rider id"),
        PageQuery,
    ),
    responses(
        (status = 200, description = "A page of sessions", body = SessionPage),
        NoSuchRider,
        BadListQuery,
    )
)]
pub async fn list_rider_sessions(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
    query: QueryMap,
) -> Result<Json<SessionPage>, ApiError> {
    let (after, limit) = page_of(&query)?;
    let page = riders::sessions(&state.db, &id, after, limit).await?;
    Ok(Json(SessionPage {
        items: page.items.into_iter().map(SessionRecord::from).collect(),
        next: page.next,
    }))
}

/// Every session of a rider as CSV: one row per session, in the order recorded.
pub fn sessions_csv(sessions: &[crate::service::riders::RiderSession]) -> String {
    let mut out = String::from(
        "date,horse_id,horse_name,minutes,outcome,outcome_in_words,note,recorded_at\n",
    );
    for s in sessions {
        let cells = [
            s.date.clone(),
            s.horse_id
                .map(|h| csv_text(&h.to_string()))
                .unwrap_or_default(),
            csv_text(&s.horse_name),
            s.minutes.to_string(),
            s.outcome.to_string(),
            riders::outcome_words(s.outcome).to_string(),
            s.note.as_deref().map(csv_text).unwrap_or_default(),
            s.created_at.clone(),
        ];
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// Every session of a rider as a CSV download.
#[utoipa::path(
    get, path = "/api/v1/riders/{id}/sessions.csv", tag = "riders",
    params(("id" = String, Path, format = Uuid, description = "Rider id")),
    responses(
        (status = 200, description = "One row per session, in the order recorded: date, horse, minutes, outcome (1 to 5, and in words), note, when it was recorded. A cell a spreadsheet would read as a formula gets a leading `'`", body = String, content_type = "text/csv"),
        NoSuchRider,
    )
)]
pub async fn list_rider_sessions_csv(
    State(state): State<AppState>,
    IdPath(id): IdPath<RiderId>,
) -> Result<Response, ApiError> {
    let sessions = riders::all_sessions(&state.db, &id).await?;
    csv_download(&format!("rider-{id}-sessions.csv"), sessions_csv(&sessions))
}
