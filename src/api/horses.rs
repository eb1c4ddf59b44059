//! `/api/v1/horses`: create, list, find, update and delete horses.

use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Deserializer, Serialize};
use utoipa::ToSchema;

use super::app::AppState;
use super::error::ApiError;
use super::extract::{parse_id, ApiJson, QueryMap};
use crate::db;
use crate::db::horses::{HorseChanges, HorseFilter, NewHorse};
use crate::model::reference::breed_key;
use crate::problem::Problem;

/// Bounds on a horse's record, each with its reason.
pub mod bounds {
    /// Body mass, kg: above 0 (a mass of 0 divides the model's scaling), at most 1500 (the
    /// heaviest draught horses weigh about 1,200 kg).
    pub const MASS_KG: (f64, f64) = (0.0, 1500.0);
    /// Height at the withers, m: above 0, at most 2.5 (the tallest recorded horse was 2.2 m).
    pub const HEIGHT_M: (f64, f64) = (0.0, 2.5);
    /// Age, years: 0 to 60 (the oldest recorded horse lived to 62).
    pub const AGE_YEARS: (f64, f64) = (0.0, 60.0);
    pub const NAME_CHARS: usize = 200;
    pub const BREED_CHARS: usize = 100;
    pub const SEX_CHARS: usize = 50;
    pub const NOTES_CHARS: usize = 10_000;
}

/// `POST /horses` body.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateHorse {
    pub name: String,
    /// Free text, stored with a normalised key (`Quarter Horse` → `quarter_horse`).
    pub breed: String,
    /// Body mass, kg, in (0, 1500].
    pub mass_kg: f64,
    /// Height at the withers, m, in (0, 2.5].
    pub height_m: Option<f64>,
    /// Age, years, in [0, 60].
    pub age_years: Option<f64>,
    /// `mare`, `gelding`, `stallion`, … (free text).
    pub sex: Option<String>,
    pub notes: Option<String>,
}

/// `PATCH /horses/{id}` body: the fields to change; `null` clears an optional field.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UpdateHorse {
    /// Required fields cannot be cleared: `null` is a 422.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<String>)]
    pub name: Option<Option<String>>,
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<String>)]
    pub breed: Option<Option<String>>,
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<f64>)]
    pub mass_kg: Option<Option<f64>>,
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<f64>)]
    pub height_m: Option<Option<f64>>,
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<f64>)]
    pub age_years: Option<Option<f64>>,
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<String>)]
    pub sex: Option<Option<String>>,
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<String>)]
    pub notes: Option<Option<String>>,
}

/// A field that is present (`Some`), maybe as `null` (`Some(None)`); absent is `None` by
/// `#[serde(default)]`.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}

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
    /// `fitted`, `breed_mass` or `breed_template`.
    pub source: String,
    #[schema(value_type = Object)]
    pub metrics: serde_json::Value,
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
    pub id: String,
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

impl From<db::horses::Horse> for Horse {
    fn from(h: db::horses::Horse) -> Self {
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
    fn with_prediction(mut self, p: Option<&db::predictions::StoredPrediction>) -> Self {
        if let Some(p) = p {
            let metrics =
                serde_json::to_value(&p.prediction.metrics).unwrap_or(serde_json::Value::Null);
            self.summary.prediction = Some(PredictionBrief {
                source: serde_json::to_value(p.prediction.source)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default(),
                metrics,
            });
            self.summary.symmetry_index = p.symmetry.as_ref().and_then(|s| s.si_max_pct);
        }
        self
    }

    /// A stored horse with its stored prediction.
    async fn load(state: &AppState, h: db::horses::Horse) -> Result<Self, ApiError> {
        let p = db::predictions::find(&state.db, &h.id).await?;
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

fn problem(field: &str, message: String) -> Problem {
    Problem {
        field: Some(field.to_string()),
        column: None,
        line: None,
        message,
    }
}

fn check_range(
    field: &str,
    v: f64,
    (low, high): (f64, f64),
    low_open: bool,
    unit: &str,
    out: &mut Vec<Problem>,
) {
    let ok = v.is_finite() && (if low_open { v > low } else { v >= low }) && v <= high;
    if !ok {
        let open = if low_open { "(" } else { "[" };
        out.push(problem(
            field,
            format!("{v} {unit} is out of range: give a value in {open}{low}, {high}] {unit}"),
        ));
    }
}

fn check_text(field: &str, v: &str, max: usize, required: bool, out: &mut Vec<Problem>) {
    if required && v.trim().is_empty() {
        out.push(problem(field, format!("`{field}` must not be empty")));
    } else if v.chars().count() > max {
        out.push(problem(
            field,
            format!("`{field}` is longer than {max} characters"),
        ));
    }
}

fn check_breed(v: &str, out: &mut Vec<Problem>) {
    check_text("breed", v, bounds::BREED_CHARS, true, out);
    if !v.trim().is_empty() && breed_key(v).is_empty() {
        out.push(problem(
            "breed",
            format!("`{v}` has no letter or digit to make a breed key from"),
        ));
    }
}

fn clean(v: Option<String>) -> Option<String> {
    v.map(|s| s.trim().to_string()).filter(|s| !s.is_empty())
}

fn invalid(problems: Vec<Problem>) -> ApiError {
    crate::problem::InvalidInput { problems }.into()
}

impl CreateHorse {
    /// Check every field at once.
    pub fn validate(self) -> Result<NewHorse, ApiError> {
        let mut p = Vec::new();
        check_text("name", &self.name, bounds::NAME_CHARS, true, &mut p);
        check_breed(&self.breed, &mut p);
        check_range("mass_kg", self.mass_kg, bounds::MASS_KG, true, "kg", &mut p);
        if let Some(h) = self.height_m {
            check_range("height_m", h, bounds::HEIGHT_M, true, "m", &mut p);
        }
        if let Some(a) = self.age_years {
            check_range("age_years", a, bounds::AGE_YEARS, false, "years", &mut p);
        }
        if let Some(s) = &self.sex {
            check_text("sex", s, bounds::SEX_CHARS, false, &mut p);
        }
        if let Some(n) = &self.notes {
            check_text("notes", n, bounds::NOTES_CHARS, false, &mut p);
        }
        if !p.is_empty() {
            return Err(invalid(p));
        }
        Ok(NewHorse {
            name: self.name.trim().to_string(),
            breed: self.breed.trim().to_string(),
            mass_kg: self.mass_kg,
            height_m: self.height_m,
            age_years: self.age_years,
            sex: clean(self.sex),
            notes: clean(self.notes),
            demo: false,
        })
    }
}

impl UpdateHorse {
    pub fn validate(self) -> Result<HorseChanges, ApiError> {
        let mut p = Vec::new();
        for (field, cleared) in [
            ("name", self.name == Some(None)),
            ("breed", self.breed == Some(None)),
            ("mass_kg", self.mass_kg == Some(None)),
        ] {
            if cleared {
                p.push(problem(
                    field,
                    format!(
                        "`{field}` is required and cannot be cleared: give a value or leave it out"
                    ),
                ));
            }
        }
        if let Some(Some(n)) = &self.name {
            check_text("name", n, bounds::NAME_CHARS, true, &mut p);
        }
        if let Some(Some(b)) = &self.breed {
            check_breed(b, &mut p);
        }
        if let Some(Some(m)) = self.mass_kg {
            check_range("mass_kg", m, bounds::MASS_KG, true, "kg", &mut p);
        }
        if let Some(Some(h)) = self.height_m {
            check_range("height_m", h, bounds::HEIGHT_M, true, "m", &mut p);
        }
        if let Some(Some(a)) = self.age_years {
            check_range("age_years", a, bounds::AGE_YEARS, false, "years", &mut p);
        }
        if let Some(Some(s)) = &self.sex {
            check_text("sex", s, bounds::SEX_CHARS, false, &mut p);
        }
        if let Some(Some(n)) = &self.notes {
            check_text("notes", n, bounds::NOTES_CHARS, false, &mut p);
        }
        if !p.is_empty() {
            return Err(invalid(p));
        }
        Ok(HorseChanges {
            name: self.name.flatten().map(|s| s.trim().to_string()),
            breed: self.breed.flatten().map(|s| s.trim().to_string()),
            mass_kg: self.mass_kg.flatten(),
            height_m: self.height_m,
            age_years: self.age_years,
            sex: self.sex.map(clean),
            notes: self.notes.map(clean),
        })
    }
}

/// Where a horse lives.
pub fn horse_location(id: &str) -> String {
    format!("/api/v1/horses/{id}")
}

/// Create a horse.
#[utoipa::path(
    post, path = "/api/v1/horses", tag = "horses",
    request_body = CreateHorse,
    responses(
        (status = 201, description = "The horse", body = Horse,
         headers(("location" = String, description = "/api/v1/horses/{id}"))),
        (status = 422, description = "A field is missing or out of bounds (`errors` names it)", body = super::schemas::ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn create_horse(
    State(state): State<AppState>,
    ApiJson(body): ApiJson<CreateHorse>,
) -> Result<Response, ApiError> {
    let new = body.validate()?;
    let horse = db::horses::insert(&state.db, &new).await?;
    // A new horse gets a breed-template prediction, when trials exist (a queued recompute).
    crate::jobs::on_horse_changed(&state.db, &state.queue, &[horse.breed_key.clone()]).await;
    let location = horse_location(&horse.id);
    let horse = Horse::load(&state, horse).await?;
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(horse),
    )
        .into_response())
}

/// List horses, oldest first.
#[utoipa::path(
    get, path = "/api/v1/horses", tag = "horses",
    params(
        ("breed" = Option<String>, Query, description = "Only this breed (normalised like the stored key: `Quarter Horse` = `quarter_horse`)"),
        ("q" = Option<String>, Query, description = "Only horses whose name or notes contain this text (case-insensitive)"),
        ("limit" = Option<u32>, Query, description = "Page size, 1 to 500 (default 50)"),
        ("after" = Option<String>, Query, description = "The `next` of the previous page"),
    ),
    responses(
        (status = 200, description = "A page of horses", body = HorsePage),
        (status = 422, description = "A query parameter is wrong", body = super::schemas::ProblemDoc, content_type = "application/problem+json"),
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
    let page = db::horses::list(&state.db, &filter).await?;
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
        (status = 404, description = "No such horse", body = super::schemas::ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn find_horse(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Horse>, ApiError> {
    let id = parse_id(&id, "horse")?;
    let horse = db::horses::find(&state.db, &id)
        .await?
        .ok_or_else(|| no_horse(&id))?;
    Ok(Json(Horse::load(&state, horse).await?))
}

pub(crate) fn no_horse(id: &str) -> ApiError {
    ApiError::not_found(format!("there is no horse `{id}`"))
}

/// Change some of a horse's fields.
#[utoipa::path(
    patch, path = "/api/v1/horses/{id}", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    request_body = UpdateHorse,
    responses(
        (status = 200, description = "The changed horse", body = Horse),
        (status = 404, description = "No such horse", body = super::schemas::ProblemDoc, content_type = "application/problem+json"),
        (status = 422, description = "A field is out of bounds (`errors` names it)", body = super::schemas::ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn update_horse(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ApiJson(body): ApiJson<UpdateHorse>,
) -> Result<Json<Horse>, ApiError> {
    let id = parse_id(&id, "horse")?;
    let changes = body.validate()?;
    let before = db::horses::find(&state.db, &id).await?.ok_or_else(|| no_horse(&id))?;
    let horse = db::horses::update(&state.db, &id, &changes)
        .await?
        .ok_or_else(|| no_horse(&id))?;
    // Its old and new breed (when it changed): mass, breed and height feed predictions.
    let mut breeds = vec![horse.breed_key.clone()];
    if before.breed_key != horse.breed_key {
        breeds.push(before.breed_key);
    }
    crate::jobs::on_horse_changed(&state.db, &state.queue, &breeds).await;
    Ok(Json(Horse::load(&state, horse).await?))
}

/// Delete a horse with its trials, results, fits, jobs and prediction.
#[utoipa::path(
    delete, path = "/api/v1/horses/{id}", tag = "horses",
    params(("id" = String, Path, description = "Horse id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 404, description = "No such horse", body = super::schemas::ProblemDoc, content_type = "application/problem+json"),
    )
)]
pub async fn delete_horse(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    let id = parse_id(&id, "horse")?;
    let before = db::horses::find(&state.db, &id).await?;
    if db::horses::delete(&state.db, &id).await? {
        // Its trials fed its breed's model and templates: the others' predictions change.
        let breeds: Vec<String> = before.into_iter().map(|h| h.breed_key).collect();
        crate::jobs::on_horse_changed(&state.db, &state.queue, &breeds).await;
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(no_horse(&id))
    }
}
