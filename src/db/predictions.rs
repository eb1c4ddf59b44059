//! The `predictions` table: each horse's stored [`Prediction`] (docs/model.md#predictions) and GRF
//! [`Symmetry`] (docs/model.md#profile-metrics), and the population they are computed from.
//!
//! The `prediction` column holds a [`StoredPrediction`] as JSON: the prediction and, when
//! the horse has trials on both sides, its symmetry.

use crate::db::Pool;
use crate::domain::{HorseId, TrialId};
use serde::{Deserialize, Serialize};

use super::{begin_write_derived, now, results};
use crate::model::matching::{Candidates, HorseCandidate, PredictedNumbers};
use crate::model::prediction::{
    BreedModel, HorseData, Prediction, PredictionSource, RecordingSummary, Symmetry, TrialSummary,
};
use crate::model::reference::breed_key;

/// The `source` column's text for a source (its CHECK constraint's values).
fn source_name(s: PredictionSource) -> &'static str {
    match s {
        PredictionSource::Fitted => "fitted",
        PredictionSource::MeasuredImu => "measured_imu",
        PredictionSource::BreedMass => "breed_mass",
        PredictionSource::BreedTemplate => "breed_template",
    }
}

/// What one `predictions` row holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredPrediction {
    pub prediction: Prediction,
    #[serde(default)]
    pub symmetry: Option<Symmetry>,
}

/// Every horse with the summaries of its `done` trials (those whose stored result can be
/// read back; a result stored by an incompatible older version is left out). Trials a
/// person excluded from predictions (`db::trials::set_excluded`) are left out too.
///
/// A read only: a result stored without its prediction input (before that column), or
/// with one that no longer decodes, is summarised here from the full result; the recompute
/// job stores those summaries ([`population_to_fill`], [`store_inputs`]) so that the next
/// read is cheap.
pub async fn population(pool: &Pool) -> Result<Vec<HorseData>, sqlx::Error> {
    population_to_fill(pool).await.map(|(horses, _)| horses)
}

/// [`population`], and the summaries it had to make from full results (trial id,
/// summary): what [`store_inputs`] writes.
pub async fn population_to_fill(
    pool: &Pool,
) -> Result<(Vec<HorseData>, Vec<(TrialId, TrialSummary)>), sqlx::Error> {
    let horses: Vec<(String, String, String, f64, Option<f64>)> =
        sqlx::query_as("SELECT id, name, breed, mass_kg, height_m FROM horses ORDER BY id")
            .fetch_all(pool)
            .await?;
    let trials: Vec<(TrialId, HorseId, Option<String>)> = sqlx::query_as(
        "SELECT t.id, t.horse_id, r.prediction_input FROM trials t
         JOIN trial_results r ON r.trial_id = t.id
         WHERE t.status = 'done' AND t.excluded = 0 ORDER BY t.id",
    )
    .fetch_all(pool)
    .await?;
    let mut out: Vec<HorseData> = horses
        .into_iter()
        .map(|(id, name, breed, mass_kg, height_m)| HorseData {
            id,
            name,
            breed,
            mass_kg,
            height_m,
            trials: Vec::new(),
            recordings: Vec::new(),
        })
        .collect();
    let mut derived = Vec::new();
    for (trial_id, horse_id, input) in trials {
        let stored = input.and_then(|s| serde_json::from_str::<TrialSummary>(&s).ok());
        let summary = match stored {
            Some(s) => s,
            None => match summary_from_result(pool, &trial_id).await? {
                Some(s) => {
                    derived.push((trial_id, s.clone()));
                    s
                }
                None => continue,
            },
        };
        let horse_id = horse_id.to_string();
        if let Ok(i) = out.binary_search_by(|h| h.id.as_str().cmp(&horse_id)) {
            out[i].trials.push(summary);
        }
    }
    // Phone recordings (docs/model.md#field-measurement): their measured profiles.
    for (horse_id, field) in super::imu_results::usable_by_horse(pool).await? {
        let p = &field.result.profile;
        let recording = RecordingSummary {
            trial_id: field.trial_id.to_string(),
            force_n: p.force_n.clone(),
            spread_n: p.spread_n.clone(),
            load_kg: p
                .metrics
                .load_kg
                .unwrap_or(crate::model::imu::REFERENCE_LOAD_KG),
            stride_time_s: p.metrics.stride_time_s,
            strides: p.strides,
        };
        let horse_id = horse_id.to_string();
        if let Ok(i) = out.binary_search_by(|h| h.id.as_str().cmp(&horse_id)) {
            out[i].recordings.push(recording);
        }
    }
    Ok((out, derived))
}

/// Store the prediction inputs that [`population_to_fill`] made from full results.
pub async fn store_inputs(
    pool: &Pool,
    derived: &[(TrialId, TrialSummary)],
) -> Result<(), sqlx::Error> {
    for (trial_id, summary) in derived {
        let json = serde_json::to_string(summary).map_err(|e| sqlx::Error::Encode(Box::new(e)))?;
        sqlx::query("UPDATE trial_results SET prediction_input = $1 WHERE trial_id = $2")
            .bind(json)
            .bind(trial_id)
            .execute(pool)
            .await?;
    }
    Ok(())
}

/// The prediction input of a stored result, from the full result; `None` when the result
/// is gone or does not decode.
async fn summary_from_result(
    pool: &Pool,
    trial_id: &TrialId,
) -> Result<Option<TrialSummary>, sqlx::Error> {
    match results::find_full(pool, trial_id).await {
        Ok(Some(r)) => Ok(Some(r.summary(trial_id.to_string()))),
        Ok(None) | Err(sqlx::Error::Decode(_)) => Ok(None),
        Err(e) => Err(e),
    }
}

/// What matching reads of a stored prediction (the `candidate` column): its numbers and
/// the horse's symmetry, without the profile and provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct CandidateColumn {
    prediction: Option<PredictedNumbers>,
    symmetry: Option<Symmetry>,
}

/// A [`StoredPrediction`] encoded for its row: made where the prediction is computed (off
/// the async threads), so that a recompute holds compact text, not the structs.
#[derive(Debug, Clone)]
pub struct EncodedPrediction {
    horse_id: HorseId,
    source: &'static str,
    json: String,
    candidate: String,
    model_version: String,
}

impl StoredPrediction {
    /// The row of horse `horse_id`'s prediction.
    pub fn encode(&self, horse_id: &HorseId) -> Result<EncodedPrediction, serde_json::Error> {
        let candidate = CandidateColumn {
            prediction: PredictedNumbers::from_prediction(&self.prediction),
            symmetry: self.symmetry.clone(),
        };
        Ok(EncodedPrediction {
            horse_id: *horse_id,
            source: source_name(self.prediction.source),
            json: serde_json::to_string(self)?,
            candidate: serde_json::to_string(&candidate)?,
            model_version: self.prediction.model_version.clone(),
        })
    }
}

/// Rows per statement in [`replace_for`]: six parameters a row, far under either
/// backend's limit on the parameters of a statement (SQLite 32,766, PostgreSQL 65,535).
/// 200 rows were no faster than 25, and the bound copies of 200 predictions (25 KB each)
/// stayed in the allocator of each connection's thread: the server's peak memory rose by
/// 70 MB on 10,000 horses, against 15 MB with 25 (docs/PERFORMANCE.md, "SQLite and
/// PostgreSQL side by side, again").
const ROWS_PER_STATEMENT: usize = 25;
/// The columns of a prediction's row that [`replace_for`] binds.
const PREDICTION_COLUMNS: usize = 6;

/// `n` placeholders numbered on from `before` parameters: `$before+1, …, $before+n` (both
/// backends number them so through the `Any` driver).
fn placeholders(n: usize, before: usize) -> String {
    (1..=n)
        .map(|i| format!("${}", before + i))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `rows` with one row per horse, the last given (as a row per statement left it): one
/// statement must not upsert a horse twice (PostgreSQL refuses it).
fn last_of_each_horse(rows: &[EncodedPrediction]) -> Vec<&EncodedPrediction> {
    let mut last = std::collections::HashMap::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        last.insert(row.horse_id, i);
    }
    rows.iter()
        .enumerate()
        .filter(|(i, row)| last[&row.horse_id] == *i)
        .map(|(_, row)| row)
        .collect()
}

/// Replace the stored predictions of the horses in `scope` by `rows`, and, when `models`
/// is given, the stored breed models by them, in one short transaction. Horses of `scope`
/// not in `rows` lose theirs (nothing can be predicted for them); horses outside `scope`
/// keep theirs. Rows of horses deleted meanwhile are skipped.
pub async fn replace_for(
    pool: &Pool,
    scope: &[String],
    rows: &[EncodedPrediction],
    models: Option<&[BreedModel]>,
) -> Result<(), sqlx::Error> {
    let encode = |e: serde_json::Error| sqlx::Error::Encode(Box::new(e));
    let models: Option<Vec<(&str, String)>> = models
        .map(|models| {
            models
                .iter()
                .map(|m| {
                    Ok((
                        m.breed_key.as_str(),
                        serde_json::to_string(m).map_err(encode)?,
                    ))
                })
                .collect::<Result<_, sqlx::Error>>()
        })
        .transpose()?;
    let at = now();
    let mut tx = begin_write_derived(pool).await?;
    // Many rows per statement: a breed's recompute replaces a prediction per horse, and a
    // statement per row was a round trip per row, with the write lock held throughout (on
    // PostgreSQL 3,400 round trips for 1,700 horses, which kept every other writer waiting).
    // Not kept in the connections' statement caches: the last chunk's length differs from
    // one recompute to the next, and each length would take a place in every connection's.
    for ids in scope.chunks(ROWS_PER_STATEMENT) {
        let sql = format!(
            "DELETE FROM predictions WHERE horse_id IN ({})",
            placeholders(ids.len(), 0)
        );
        let mut q = sqlx::query(&sql).persistent(false);
        for id in ids {
            q = q.bind(id);
        }
        q.execute(&mut *tx).await?;
    }
    for chunk in last_of_each_horse(rows).chunks(ROWS_PER_STATEMENT) {
        let values = (0..chunk.len())
            .map(|r| {
                format!(
                    "({})",
                    placeholders(PREDICTION_COLUMNS, r * PREDICTION_COLUMNS)
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        // A VALUES list's columns are column1, column2, … on both backends; the join keeps
        // a horse deleted meanwhile out, and `WHERE true` is SQLite's rule for an upsert
        // after a join.
        let sql = format!(
            "INSERT INTO predictions (horse_id, source, prediction, model_version, updated_at, candidate)
             SELECT h.id, v.column2, v.column3, v.column4, v.column5, v.column6
             FROM (VALUES {values}) AS v JOIN horses h ON h.id = v.column1 WHERE true
             ON CONFLICT (horse_id) DO UPDATE SET source = excluded.source, prediction = excluded.prediction,
                 model_version = excluded.model_version, updated_at = excluded.updated_at, candidate = excluded.candidate"
        );
        let mut q = sqlx::query(&sql).persistent(false);
        for row in chunk {
            q = q
                .bind(row.horse_id)
                .bind(row.source)
                .bind(&row.json)
                .bind(&row.model_version)
                .bind(&at)
                .bind(&row.candidate);
        }
        q.execute(&mut *tx).await?;
    }
    if models.is_some() {
        sqlx::query("DELETE FROM breed_models")
            .execute(&mut *tx)
            .await?;
    }
    for (position, (key, json)) in models.into_iter().flatten().enumerate() {
        sqlx::query(
            "INSERT INTO breed_models (breed_key, position, model, updated_at) VALUES ($1, $2, $3, $4)",
        )
        .bind(key)
        .bind(position as i64)
        .bind(json)
        .bind(&at)
        .execute(&mut *tx)
        .await?;
    }
    tx.commit().await
}

/// The stored breed models, in the order the recompute made them (by breed key, then the
/// all-horses model).
pub async fn breed_models(pool: &Pool) -> Result<Vec<BreedModel>, sqlx::Error> {
    let rows: Vec<String> = sqlx::query_scalar("SELECT model FROM breed_models ORDER BY position")
        .fetch_all(pool)
        .await?;
    rows.iter()
        .map(|s| serde_json::from_str(s).map_err(|e| sqlx::Error::Decode(Box::new(e))))
        .collect()
}

/// The counter that moves with every change to horses or predictions (a trigger keeps it):
/// what an in-memory copy of [`candidates`] is checked against.
pub async fn generation(pool: &Pool) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar("SELECT value FROM generations WHERE name = 'candidates'")
        .fetch_one(pool)
        .await
}

/// Whether the stored predictions may be stale: one was made by a model version other
/// than `model_version`, horses exist but no breed model is stored, or a horse has no
/// prediction while processed trials exist (so one may be possible).
pub async fn stale(pool: &Pool, model_version: &str) -> Result<bool, sqlx::Error> {
    let stale: i64 = sqlx::query_scalar(
        "SELECT CASE WHEN EXISTS (SELECT 1 FROM predictions WHERE model_version != $1)
             OR (EXISTS (SELECT 1 FROM horses) AND NOT EXISTS (SELECT 1 FROM breed_models))
             OR (EXISTS (SELECT 1 FROM trial_results)
                 AND EXISTS (SELECT 1 FROM horses h
                             WHERE NOT EXISTS (SELECT 1 FROM predictions p WHERE p.horse_id = h.id)))
         THEN 1 ELSE 0 END",
    )
    .bind(model_version)
    .fetch_one(pool)
    .await?;
    Ok(stale != 0)
}

/// The stored prediction of a horse, if any.
pub async fn find(
    pool: &Pool,
    horse_id: &HorseId,
) -> Result<Option<StoredPrediction>, sqlx::Error> {
    let row: Option<String> =
        sqlx::query_scalar("SELECT prediction FROM predictions WHERE horse_id = $1")
            .bind(horse_id)
            .fetch_optional(pool)
            .await?;
    row.map(|s| serde_json::from_str(&s).map_err(|e| sqlx::Error::Decode(Box::new(e))))
        .transpose()
}

/// Every stored horse as matching sees it: its record, predicted numbers and symmetry
/// (one query over the compact `candidate` column).
pub async fn candidates(pool: &Pool) -> Result<Vec<HorseCandidate>, sqlx::Error> {
    type Row = (
        String,
        String,
        String,
        f64,
        Option<f64>,
        i64,
        Option<String>,
    );
    let rows: Vec<Row> = sqlx::query_as(
        "SELECT h.id, h.name, h.breed, h.mass_kg, h.height_m, h.demo, p.candidate
         FROM horses h LEFT JOIN predictions p ON p.horse_id = h.id ORDER BY h.id",
    )
    .fetch_all(pool)
    .await?;
    rows.into_iter()
        .map(|(id, name, breed, mass_kg, height_m, demo, candidate)| {
            let c: Option<CandidateColumn> = candidate
                .map(|s| serde_json::from_str(&s).map_err(|e| sqlx::Error::Decode(Box::new(e))))
                .transpose()?;
            let (prediction, symmetry) = c.map_or((None, None), |c| (c.prediction, c.symmetry));
            Ok(HorseCandidate {
                breed_key: breed_key(&breed),
                prediction,
                symmetry,
                horse_id: id,
                name,
                breed,
                mass_kg,
                height_m,
                demo: demo != 0,
            })
        })
        .collect()
}

/// The candidates held in memory, reloaded when the database's [`generation`] moved since
/// they were read (whichever process changed horses or predictions). A match then costs
/// one tiny query and the scoring, not a read of every horse.
#[derive(Debug, Default)]
pub struct CandidateCache {
    held: tokio::sync::RwLock<Option<(i64, std::sync::Arc<Candidates>)>>,
    /// One reload at a time: concurrent requests that find it stale wait for that one.
    reload: tokio::sync::Mutex<()>,
}

impl CandidateCache {
    /// The current candidates.
    pub async fn get(&self, pool: &Pool) -> Result<std::sync::Arc<Candidates>, sqlx::Error> {
        let now = generation(pool).await?;
        if let Some((g, c)) = self.held.read().await.as_ref() {
            if *g == now {
                return Ok(c.clone());
            }
        }
        let _one = self.reload.lock().await;
        if let Some((g, c)) = self.held.read().await.as_ref() {
            if *g >= now {
                return Ok(c.clone());
            }
        }
        // Read the generation before the rows: a change in between makes the next call
        // reload again rather than keep rows older than the generation they are filed under.
        let g = generation(pool).await?;
        let fresh = std::sync::Arc::new(Candidates::new(candidates(pool).await?));
        *self.held.write().await = Some((g, fresh.clone()));
        Ok(fresh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(horse_id: &HorseId, json: &str) -> EncodedPrediction {
        EncodedPrediction {
            horse_id: *horse_id,
            source: "breed_mass",
            json: json.into(),
            candidate: String::new(),
            model_version: "v".into(),
        }
    }

    #[test]
    fn one_row_per_horse_the_last_given_in_the_order_given() {
        let (a, b, c) = (HorseId::fresh(), HorseId::fresh(), HorseId::fresh());
        let rows = [row(&a, "1"), row(&b, "2"), row(&a, "3"), row(&c, "4")];
        let kept: Vec<(HorseId, &str)> = last_of_each_horse(&rows)
            .iter()
            .map(|r| (r.horse_id, r.json.as_str()))
            .collect();
        assert_eq!(kept, [(b, "2"), (a, "3"), (c, "4")]);
    }

    #[test]
    fn placeholders_number_on_from_those_before() {
        assert_eq!(placeholders(3, 0), "$1, $2, $3");
        assert_eq!(placeholders(2, PREDICTION_COLUMNS), "$7, $8");
        assert_eq!(placeholders(0, 5), "");
    }
}
