//! `/api/v1/horses`: create, list, find, update and delete horses.

use crate::domain::HorseId;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::Response;
use axum::Json;
use serde::Serialize;
use utoipa::ToSchema;

use super::answer::located;
use super::schemas::BadListQuery;
use crate::app::AppState;
use crate::http::extract::{ApiJson, IdPath, QueryMap};
use crate::http::ApiError;
use crate::model::metrics::ProfileMetrics;
use crate::model::prediction::PredictionSource;
use crate::model::reference::breed_key;
use crate::service::horses::HorseFilter;
use crate::service::horses::{self, CreateHorse, UpdateHorse};

/// Trial counts by status.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TrialCounts {
    pub queued: i64,
    pub running: i64,
    pub done: i64,
    pub failed: i64,
    pub total: i64,
}

/// A horse's prediction in brief: its source and metrics.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PredictionBrief {
    pub source: PredictionSource,
    pub metrics: ProfileMetrics,
}

/// What a horse's trials say, in brief.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct HorseSummary {
    pub trials: TrialCounts,
    /// Null until a prediction exists.
    pub prediction: Option<PredictionBrief>,
    /// The larger of the fore and hind GRF symmetry indices, % (docs/model.md#profile-metrics), where
    /// processed trials of both sides exist; null otherwise.
    pub symmetry_index: Option<f64>,
}

/// A horse.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Horse {
    #[schema(format = Uuid)]
    pub id: HorseId,
    pub name: String,
    pub breed: String,
    pub breed_key: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub age_years: Option<f64>,
    pub sex: Option<String>,
    pub notes: Option<String>,
    /// True for the demo set loaded into an empty database (synthetic trials).
    pub demo: bool,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub updated_at: String,
    pub summary: HorseSummary,
}

impl From<crate::service::horses::Horse> for Horse {
    fn from(h: crate::service::horses::Horse) -> Self {
        let t = h.trials;
        Horse {
            id: h.id,
            name: h.name,
            breed: h.breed,
            breed_key: h.breed_key,
            mass_kg: h.mass_kg,
            height_m: h.height_m,
            age_years: h.age_years,
            sex: h.sex,
            notes: h.notes,
            demo: h.demo,
            created_at: h.created_at,
            updated_at: h.updated_at,
            summary: HorseSummary {
                trials: TrialCounts {
                    queued: t.queued,
                    running: t.running,
                    done: t.done,
                    failed: t.failed,
                    total: t.queued + t.running + t.done + t.failed,
                },
                prediction: None,
                symmetry_index: None,
            },
        }
    }
}

impl Horse {
    /// Fill the summary's prediction and symmetry from the stored prediction, if any.
    fn with_prediction(
        mut self,
        p: Option<&crate::service::predictions::StoredPrediction>,
    ) -> Self {
        if let Some(p) = p {
            self.summary.prediction = Some(PredictionBrief {
                source: p.prediction.source,
                metrics: p.prediction.metrics.clone(),
            });
            self.summary.symmetry_index = p.symmetry.as_ref().and_then(|s| s.si_max_pct);
        }
        self
    }

    /// A stored horse with its stored prediction.
    async fn load(state: &AppState, h: crate::service::horses::Horse) -> Result<Self, ApiError> {
        let p = crate::service::predictions::find(&state.db, &h.id).await?;
        Ok(Horse::from(h).with_prediction(p.as_ref()))
    }
}

/// A page of horses.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct HorsePage {
    pub items: Vec<Horse>,
    /// Pass as `after` for the next page; null on the last page.
    pub next: Option<String>,
}

/// Where a horse lives.
pub fn horse_location(id: &HorseId) -> String {
    format!("/api/v1/horses/{id}")
}

/// Create a horse.
#[utoipa::path(
    post, path = "/api/v1/horses", tag = "horses",
    request_body = CreateHorse,
    responses(
        (status = 201, description = "The horse", body = Horse,
         headers(("location" = String, description = "/api/v1/horses/{id}"))),
        (status = 422, description = "A field is missing or out of bounds (`errors` names it)"),
    )
)]
pub async fn create_horse(
    State(state): State<AppState>,
    ApiJson(body): ApiJson<CreateHorse>,
) -> Result<Response, ApiError> {
    let horse = horses::create(&state.db, &state.queue, body).await?;
    let location = horse_location(&horse.id);
    let horse = Horse::load(&state, horse).await?;
    Ok(located(StatusCode::CREATED, location, horse))
}

/// List horses, oldest first.
#[utoipa::path(
    get, path = "/api/v1/horses", tag = "horses",
    params(
        ("breed" = Option<String>, Query, description = "Only this breed (normalised like the stored key: `Quarter Horse` = `quarter_horse`)"),
        ("q" = Option<String>, Query, pattern = r"^[^\u0000]*$", description = "Only horses whose name or notes contain this text (case-insensitive); a NUL character is refused (no text here can hold one)"),
        ("limit" = Option<u32>, Query, minimum = 1, maximum = 500, description = "Page size, 1 to 500 (default 50)"),
        ("after" = Option<String>, Query, pattern = r"^\s*([0-9a-fA-F]{8}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{4}-[0-9a-fA-F]{12})?\s*$", description = "The `next` of the previous page (an id); empty is none"),
    ),
    responses(
        (status = 200, description = "A page of horses", body = HorsePage),
        BadListQuery,
    )
)]
pub async fn list_horses(
    State(state): State<AppState>,
    query: QueryMap,
) -> Result<Json<HorsePage>, ApiError> {
    query.only(&["breed", "q", "limit", "after"])?;
    let filter = HorseFilter {
        breed_key: query.get("breed").map(breed_key),
        q: query.get("q").map(str::to_string),
        after: query.after()?,
        limit: query.limit()?,
    };
    let page = crate::service::horses::list(&state.db, &filter).await?;
    let mut items = Vec::with_capacity(page.items.len());
    for h in page.items {
        items.push(Horse::load(&state, h).await?);
    }
    Ok(Json(HorsePage {
        items,
        next: page.next,
    }))
}

/// Find a horse.
#[utoipa::path(
    get, path = "/api/v1/horses/{id}", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 200, description = "The horse", body = Horse),
        NoSuchHorse,
    )
)]
pub async fn find_horse(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
) -> Result<Json<Horse>, ApiError> {
    let horse = stored_horse(&state, &id).await?;
    Ok(Json(Horse::load(&state, horse).await?))
}

/// 404 for a horse id that names no horse.
pub(crate) fn no_horse(id: &HorseId) -> ApiError {
    crate::service::ServiceError::no_horse(id).into()
}

/// The answer [`no_horse`], as the operations on a horse's id document it.
#[derive(utoipa::IntoResponses)]
#[response(status = 404, description = "No such horse")]
pub struct NoSuchHorse;

/// The stored horse, or a 404.
pub(crate) async fn stored_horse(
    state: &AppState,
    id: &HorseId,
) -> Result<horses::Horse, ApiError> {
    horses::find(&state.db, id)
        .await?
        .ok_or_else(|| no_horse(id))
}

/// Change some of a horse's fields.
#[utoipa::path(
    patch, path = "/api/v1/horses/{id}", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    request_body = UpdateHorse,
    responses(
        (status = 200, description = "The changed horse", body = Horse),
        NoSuchHorse,
        (status = 422, description = "A field is out of bounds (`errors` names it)"),
    )
)]
pub async fn update_horse(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
    ApiJson(body): ApiJson<UpdateHorse>,
) -> Result<Json<Horse>, ApiError> {
    let horse = horses::update(&state.db, &state.queue, &id, body).await?;
    Ok(Json(Horse::load(&state, horse).await?))
}

/// Delete a horse with its trials, results, fits, jobs and prediction.
#[utoipa::path(
    delete, path = "/api/v1/horses/{id}", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 204, description = "Deleted"),
        NoSuchHorse,
    )
)]
pub async fn delete_horse(
    State(state): State<AppState>,
    IdPath(id): IdPath<HorseId>,
) -> Result<StatusCode, ApiError> {
    horses::delete(&state.db, &state.queue, &id).await?;
    Ok(StatusCode::NO_CONTENT)
}
