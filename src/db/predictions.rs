//! The `predictions` table: each horse's stored [`Prediction`] (MODEL.md §8) and GRF
//! [`Symmetry`] (§9), and the population they are computed from.
//!
//! The `prediction` column holds a [`StoredPrediction`] as JSON: the prediction and, when
//! the horse has trials on both sides, its symmetry.

use serde::{Deserialize, Serialize};
use sqlx::SqlitePool;

use super::{begin_write, now, results};
use crate::model::matching::{HorseCandidate, PredictedNumbers};
use crate::model::prediction::{HorseData, Prediction, PredictionSource, Symmetry};
use crate::model::reference::breed_key;

/// The `source` column's text for a source (its CHECK constraint's values).
fn source_name(s: PredictionSource) -> &'static str {
    match s {
        PredictionSource::Fitted => "fitted",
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
/// read back; a result stored by an incompatible older version is left out).
pub async fn population(pool: &SqlitePool) -> Result<Vec<HorseData>, sqlx::Error> {
    let horses: Vec<(String, String, String, f64, Option<f64>)> =
        sqlx::query_as("SELECT id, name, breed, mass_kg, height_m FROM horses ORDER BY id")
            .fetch_all(pool)
            .await?;
    let trials: Vec<(String, String)> = sqlx::query_as(
        "SELECT t.id, t.horse_id FROM trials t JOIN trial_results r ON r.trial_id = t.id
         WHERE t.status = 'done' ORDER BY t.id",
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
        })
        .collect();
    for (trial_id, horse_id) in trials {
        let result = match results::find_full(pool, &trial_id).await {
            Ok(Some(r)) => r,
            Ok(None) | Err(sqlx::Error::Decode(_)) => continue,
            Err(e) => return Err(e),
        };
        if let Ok(i) = out.binary_search_by(|h| h.id.as_str().cmp(&horse_id)) {
            out[i].trials.push(result.summary(trial_id));
        }
    }
    Ok(out)
}

/// Replace every stored prediction by `rows` (horse id, stored prediction), in one short
/// transaction; horses not in `rows` lose theirs. Rows of horses deleted meanwhile are
/// skipped.
pub async fn replace_all(
    pool: &SqlitePool,
    rows: &[(String, StoredPrediction)],
) -> Result<(), sqlx::Error> {
    let encode = |e: serde_json::Error| sqlx::Error::Encode(Box::new(e));
    let encoded: Vec<(&str, &'static str, String, &str)> = rows
        .iter()
        .map(|(id, p)| {
            Ok((
                id.as_str(),
                source_name(p.prediction.source),
                serde_json::to_string(p).map_err(encode)?,
                p.prediction.model_version.as_str(),
            ))
        })
        .collect::<Result<_, sqlx::Error>>()?;
    let at = now();
    let mut tx = begin_write(pool).await?;
    sqlx::query("DELETE FROM predictions")
        .execute(&mut *tx)
        .await?;
    for (id, source, json, version) in encoded {
        sqlx::query(
            "INSERT INTO predictions (horse_id, source, prediction, model_version, updated_at)
             SELECT id, ?2, ?3, ?4, ?5 FROM horses WHERE id = ?1",
        )
        .bind(id)
        .bind(source)
        .bind(json)
        .bind(version)
        .bind(&at)
        .execute(&mut *tx)
        .await?;
    }
    tx.commit().await
}

/// The stored prediction of a horse, if any.
pub async fn find(
    pool: &SqlitePool,
    horse_id: &str,
) -> Result<Option<StoredPrediction>, sqlx::Error> {
    let row: Option<String> =
        sqlx::query_scalar("SELECT prediction FROM predictions WHERE horse_id = ?")
            .bind(horse_id)
            .fetch_optional(pool)
            .await?;
    row.map(|s| serde_json::from_str(&s).map_err(|e| sqlx::Error::Decode(Box::new(e))))
        .transpose()
}

/// Every stored prediction, by horse id.
pub async fn all(pool: &SqlitePool) -> Result<Vec<(String, StoredPrediction)>, sqlx::Error> {
    let rows: Vec<(String, String)> =
        sqlx::query_as("SELECT horse_id, prediction FROM predictions ORDER BY horse_id")
            .fetch_all(pool)
            .await?;
    rows.into_iter()
        .map(|(id, s)| {
            serde_json::from_str(&s)
                .map(|p| (id, p))
                .map_err(|e| sqlx::Error::Decode(Box::new(e)))
        })
        .collect()
}

/// Every stored horse as matching sees it: its record, stored prediction and symmetry.
pub async fn candidates(pool: &SqlitePool) -> Result<Vec<HorseCandidate>, sqlx::Error> {
    let horses: Vec<(String, String, String, f64, Option<f64>)> =
        sqlx::query_as("SELECT id, name, breed, mass_kg, height_m FROM horses ORDER BY id")
            .fetch_all(pool)
            .await?;
    let mut stored: std::collections::HashMap<String, StoredPrediction> =
        all(pool).await?.into_iter().collect();
    Ok(horses
        .into_iter()
        .map(|(id, name, breed, mass_kg, height_m)| {
            let p = stored.remove(&id);
            HorseCandidate {
                breed_key: breed_key(&breed),
                prediction: p
                    .as_ref()
                    .and_then(|p| PredictedNumbers::from_prediction(&p.prediction)),
                symmetry: p.and_then(|p| p.symmetry),
                horse_id: id,
                name,
                breed,
                mass_kg,
                height_m,
            }
        })
        .collect())
}
