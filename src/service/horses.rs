//! Horses as records (docs/api.md#horses): the bounds of each field, the checks of a new
//! horse and of a change, and the writes, each followed by the prediction recompute of the
//! breeds it touches (a horse's mass, breed and height feed the breed models and its
//! prediction). The API's `/horses` handlers and the pages' horse forms both call these.

use crate::db::Pool;
use crate::domain::plausible::{self, Plausible};
use crate::domain::{HorseId, RiderId};
use serde::Deserialize;
use utoipa::ToSchema;

use super::ServiceError;
use crate::db;
use crate::db::horses::HorseChanges;
use crate::db::Page;

pub use crate::db::horses::{Horse, HorseFilter, NewHorse};
use crate::jobs::Queue;
use crate::model::reference::breed_key;
use crate::problem::{InvalidInput, Problem};
use crate::requests::{present, problem};

/// Bounds on a horse's record, each with its reason. The numbers' hard ranges (both ends
/// inclusive) are those of [`crate::domain::plausible`] (docs/plausible-input.md).
pub mod bounds {
    use crate::domain::plausible;
    /// Body mass, kg.
    pub const MASS_KG: (f64, f64) = plausible::HORSE_MASS_KG.hard;
    /// Height at the withers, m.
    pub const HEIGHT_M: (f64, f64) = plausible::HORSE_HEIGHT_M.hard;
    /// Age, years.
    pub const AGE_YEARS: (f64, f64) = plausible::HORSE_AGE_YEARS.hard;
    pub const NAME_CHARS: usize = 200;
    pub const BREED_CHARS: usize = 100;
    pub const SEX_CHARS: usize = 50;
    pub const NOTES_CHARS: usize = 10_000;
}

/// `POST /horses` body.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateHorse {
    /// Not blank, at most 200 characters.
    #[schema(max_length = 200, pattern = r"[\S\x1c-\x1f]")]
    pub name: String,
    /// Free text with a letter or digit, at most 100 characters, stored with a normalised
    /// key (`Quarter Horse` → `quarter_horse`).
    #[schema(max_length = 100, pattern = r"[^\W_]")]
    pub breed: String,
    /// Body mass, kg, 25 to 1500; usually 150 to 1100 (docs/plausible-input.md).
    #[schema(minimum = 25, maximum = 1500)]
    pub mass_kg: f64,
    /// Height at the withers, m, 0.4 to 2.25; usually 0.95 to 1.9.
    #[schema(minimum = 0.4, maximum = 2.25)]
    pub height_m: Option<f64>,
    /// Age, years, 0 to 60; usually 2 to 32.
    #[schema(minimum = 0, maximum = 60)]
    pub age_years: Option<f64>,
    /// `mare`, `gelding`, `stallion`, … (free text, at most 50 characters).
    #[schema(max_length = 50)]
    pub sex: Option<String>,
    /// At most 10,000 characters.
    #[schema(max_length = 10000)]
    pub notes: Option<String>,
    /// A number outside its usual range (but inside its bounds) is refused unless this is
    /// true (docs/plausible-input.md). Not stored.
    #[serde(default)]
    pub confirm_unusual: bool,
}

/// `PATCH /horses/{id}` body: the fields to change; `null` clears an optional field.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UpdateHorse {
    /// Not blank, at most 200 characters. Required fields cannot be cleared: `null` is a
    /// 422.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = String, max_length = 200, pattern = r"[\S\x1c-\x1f]")]
    pub name: Option<Option<String>>,
    /// With a letter or digit, at most 100 characters; cannot be cleared.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = String, max_length = 100, pattern = r"[^\W_]")]
    pub breed: Option<Option<String>>,
    /// Body mass, kg, 25 to 1500 (usually 150 to 1100); cannot be cleared.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = f64, minimum = 25, maximum = 1500)]
    pub mass_kg: Option<Option<f64>>,
    /// Height at the withers, m, 0.4 to 2.25 (usually 0.95 to 1.9); `null` clears it.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<f64>, minimum = 0.4, maximum = 2.25)]
    pub height_m: Option<Option<f64>>,
    /// Age, years, 0 to 60 (usually 2 to 32); `null` clears it.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<f64>, minimum = 0, maximum = 60)]
    pub age_years: Option<Option<f64>>,
    /// At most 50 characters; `null` clears it.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<String>, max_length = 50)]
    pub sex: Option<Option<String>>,
    /// At most 10,000 characters; `null` clears it.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<String>, max_length = 10000)]
    pub notes: Option<Option<String>>,
    /// A number outside its usual range (but inside its bounds) is refused unless this is
    /// true (docs/plausible-input.md). Not stored.
    #[serde(default)]
    pub confirm_unusual: bool,
}

/// The problem, if any, with a typed number: outside its hard range, or, unless
/// confirmed, outside its usual one ([`plausible`], docs/plausible-input.md).
fn check_number(row: Plausible, v: f64, confirmed: bool, out: &mut Vec<Problem>) {
    out.extend(row.check(v, confirmed));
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

fn invalid(problems: Vec<Problem>) -> InvalidInput {
    InvalidInput { problems }
}

impl CreateHorse {
    /// Check every field at once.
    pub fn validate(self) -> Result<NewHorse, InvalidInput> {
        let mut p = Vec::new();
        check_text("name", &self.name, bounds::NAME_CHARS, true, &mut p);
        check_breed(&self.breed, &mut p);
        let sure = self.confirm_unusual;
        check_number(plausible::HORSE_MASS_KG, self.mass_kg, sure, &mut p);
        if let Some(h) = self.height_m {
            check_number(plausible::HORSE_HEIGHT_M, h, sure, &mut p);
        }
        if let Some(a) = self.age_years {
            check_number(plausible::HORSE_AGE_YEARS, a, sure, &mut p);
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
    pub fn validate(self) -> Result<HorseChanges, InvalidInput> {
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
        let sure = self.confirm_unusual;
        if let Some(Some(m)) = self.mass_kg {
            check_number(plausible::HORSE_MASS_KG, m, sure, &mut p);
        }
        if let Some(Some(h)) = self.height_m {
            check_number(plausible::HORSE_HEIGHT_M, h, sure, &mut p);
        }
        if let Some(Some(a)) = self.age_years {
            check_number(plausible::HORSE_AGE_YEARS, a, sure, &mut p);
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

/// Store a new horse. A new horse gets a breed-template prediction when trials exist (a
/// queued recompute).
pub async fn create(
    db: &Pool,
    queue: &Queue,
    body: CreateHorse,
) -> Result<db::horses::Horse, ServiceError> {
    let new = body.validate()?;
    let horse = db::horses::insert(db, &new).await?;
    crate::jobs::on_horse_changed(db, queue, std::slice::from_ref(&horse.breed_key)).await;
    Ok(horse)
}

/// Change some of a horse's fields; the recompute covers its old and new breed when the
/// breed changed.
pub async fn update(
    db: &Pool,
    queue: &Queue,
    id: &HorseId,
    body: UpdateHorse,
) -> Result<db::horses::Horse, ServiceError> {
    let changes = body.validate()?;
    let before = db::horses::find(db, id)
        .await?
        .ok_or_else(|| ServiceError::no_horse(id))?;
    let horse = db::horses::update(db, id, &changes)
        .await?
        .ok_or_else(|| ServiceError::no_horse(id))?;
    let mut breeds = vec![horse.breed_key.clone()];
    if before.breed_key != horse.breed_key {
        breeds.push(before.breed_key);
    }
    crate::jobs::on_horse_changed(db, queue, &breeds).await;
    Ok(horse)
}

/// Delete a horse with its trials, results, fits, jobs and prediction. Its trials fed its
/// breed's model and templates, so the others' predictions are recomputed.
pub async fn delete(db: &Pool, queue: &Queue, id: &HorseId) -> Result<(), ServiceError> {
    let before = db::horses::find(db, id).await?;
    if !db::horses::delete(db, id).await? {
        return Err(ServiceError::no_horse(id));
    }
    let breeds: Vec<String> = before.into_iter().map(|h| h.breed_key).collect();
    crate::jobs::on_horse_changed(db, queue, &breeds).await;
    Ok(())
}

/// A horse's history: its mass over time, each processed trial's dynamic load factor when
/// it was recorded (excluded ones marked), and the symmetry of each day with both sides
/// (docs/api.md#horse-history). A 404 when there is no such horse.
pub async fn history(
    db: &Pool,
    id: &HorseId,
) -> Result<crate::model::history::HorseHistory, ServiceError> {
    db::horses::find(db, id)
        .await?
        .ok_or_else(|| ServiceError::no_horse(id))?;
    Ok(db::horse_changes::history(db, id).await?)
}

/// The band a session on a horse is counted in: the intensity in its rider's needs as they
/// are now (a session does not record the needs it was ridden for), or none.
pub type FeedbackBand = Option<crate::model::bands::Intensity>;

/// What the sessions on a horse say: how many riders rode it, and the mean
/// outcome (1–5) per rider intensity band ([`FeedbackBand`]; riders without an intensity
/// preset last). It holds rider ids: only editors and admins may see more than
/// [`db::rider_sessions::OutcomeSummary::riders`] and `sessions`.
pub async fn feedback(
    db: &Pool,
    horse_id: &HorseId,
) -> Result<db::rider_sessions::OutcomeSummary<FeedbackBand>, ServiceError> {
    let rows = db::rider_sessions::outcomes_for_horse(db, horse_id).await?;
    let mut bands: std::collections::BTreeMap<RiderId, FeedbackBand> = Default::default();
    for r in &rows {
        if let std::collections::btree_map::Entry::Vacant(e) = bands.entry(r.rider_id) {
            let band = db::riders::find(db, &r.rider_id)
                .await?
                .and_then(|rider| rider.needs.intensity);
            e.insert(band);
        }
    }
    let mut summary = db::rider_sessions::summarise(&rows, |r| {
        // `None` sorts first; the page lists the presets first and "no preset" last.
        bands.get(&r.rider_id).copied().flatten()
    });
    let without_preset = summary
        .by_band
        .iter()
        .take_while(|b| b.band.is_none())
        .count();
    summary.by_band.rotate_left(without_preset);
    Ok(summary)
}

/// The horse with this id, if any.
pub async fn find(db: &Pool, id: &HorseId) -> Result<Option<Horse>, ServiceError> {
    Ok(db::horses::find(db, id).await?)
}

/// One page of the horses `filter` selects, oldest first.
pub async fn list(db: &Pool, filter: &HorseFilter) -> Result<Page<Horse>, ServiceError> {
    Ok(db::horses::list(db, filter).await?)
}

/// How many horses there are.
pub async fn count(db: &Pool) -> Result<i64, ServiceError> {
    Ok(db::horses::count(db).await?)
}
