//! The `horse_changes` table: each horse's mass and height over time, for the history on
//! its page.
//!
//! [`super::horses::insert`] writes the first row and [`super::horses::update`] one more
//! each time it changes the mass or the height (not when it sets them to what they were),
//! in the same transaction as the horse. A row holds the values from its `changed_at` on.
//! Horses stored before this table got their first row from the migration, at their
//! `created_at`.
//!
//! [`history`] reads the whole history of a horse as its page and the API show it: these
//! rows with its processed trials' figures ([`crate::model::history`]).

use super::{Pool, Tx};
use crate::domain::HorseId;
use uuid::Uuid;

use crate::model::history::{DatedBy, HorseHistory, MassPoint, TrialPoint};
use crate::model::Side;

/// A horse's mass and height from `changed_at` on.
#[derive(Debug, Clone, PartialEq)]
pub struct HorseChange {
    pub id: String,
    pub horse_id: HorseId,
    pub changed_at: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
}

from_row!(HorseChange {
    id,
    horse_id,
    changed_at,
    mass_kg,
    height_m
});

/// A horse's history, oldest first (empty when there is no such horse).
pub async fn list_for_horse(
    pool: &Pool,
    horse_id: &HorseId,
) -> Result<Vec<HorseChange>, sqlx::Error> {
    sqlx::query_as::<_, HorseChange>(
        "SELECT id, horse_id, changed_at, mass_kg, height_m FROM horse_changes
         WHERE horse_id = $1 ORDER BY changed_at, id",
    )
    .bind(horse_id)
    .fetch_all(pool)
    .await
}

/// A horse's history: its mass changes and its processed trials (excluded ones marked),
/// with the symmetry of each day worked out ([`HorseHistory::new`]). Empty lists when
/// there is no such horse; the caller checks that it exists.
pub async fn history(pool: &Pool, horse_id: &HorseId) -> Result<HorseHistory, sqlx::Error> {
    let mass = list_for_horse(pool, horse_id)
        .await?
        .into_iter()
        .map(|c| MassPoint {
            at: c.changed_at,
            mass_kg: c.mass_kg,
            height_m: c.height_m,
        })
        .collect();
    type Row = (
        String,
        Option<String>,
        String,
        Side,
        i64,
        f64,
        Option<f64>,
        f64,
        f64,
    );
    let rows: Vec<Row> = sqlx::query_as(
        "SELECT t.id, t.recorded_at, t.created_at, r.side, t.excluded, r.load_kg, r.dynamic_load_factor,
                r.fore_grf_z_peak_n, r.hind_grf_z_peak_n
         FROM trials t JOIN trial_results r ON r.trial_id = t.id
         WHERE t.horse_id = $1 AND t.status = 'done' ORDER BY t.id",
    )
    .bind(horse_id)
    .fetch_all(pool)
    .await?;
    let trials = rows
        .into_iter()
        .map(
            |(id, recorded_at, created_at, side, excluded, load_kg, dlf, fore, hind)| {
                let (at, dated_by) = match recorded_at {
                    Some(at) => (at, DatedBy::Recorded),
                    None => (created_at, DatedBy::Uploaded),
                };
                TrialPoint {
                    trial_id: id,
                    at,
                    dated_by,
                    side,
                    excluded: excluded != 0,
                    load_kg,
                    dynamic_load_factor: dlf,
                    fore_grf_z_peak_n: fore,
                    hind_grf_z_peak_n: hind,
                }
            },
        )
        .collect();
    Ok(HorseHistory::new(&horse_id.to_string(), mass, trials))
}

/// Record that horse `horse_id` has this mass and height from `at` on.
pub(crate) async fn record_in(
    tx: &mut Tx,
    horse_id: &HorseId,
    at: &str,
    mass_kg: f64,
    height_m: Option<f64>,
) -> Result<(), sqlx::Error> {
    sqlx::query(
        "INSERT INTO horse_changes (id, horse_id, changed_at, mass_kg, height_m) VALUES ($1, $2, $3, $4, $5)",
    )
    .bind(Uuid::now_v7().to_string())
    .bind(horse_id)
    .bind(at)
    .bind(mass_kg)
    .bind(super::real(height_m))
    .execute(&mut **tx)
    .await
    .map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::db::horses::{self, HorseChanges};
    use crate::db::riders::fixtures::{before_centre_records, bella, count, horse_named, memory};

    fn values(rows: &[HorseChange]) -> Vec<(f64, Option<f64>)> {
        rows.iter().map(|r| (r.mass_kg, r.height_m)).collect()
    }

    #[tokio::test]
    async fn a_new_horse_has_one_row_with_its_mass_and_height_at_its_creation() {
        let pool = memory().await;
        let h = horses::insert(&pool, &bella()).await.expect("insert");
        let rows = list_for_horse(&pool, &h.id).await.expect("list");
        assert_eq!(values(&rows), [(510.0, Some(1.52))]);
        assert_eq!(rows[0].changed_at, h.created_at);
        assert_eq!(rows[0].horse_id, h.id);
    }

    #[tokio::test]
    async fn an_update_of_mass_or_height_adds_a_row_and_other_updates_do_not() {
        let pool = memory().await;
        let h = horses::insert(&pool, &bella()).await.expect("insert");
        let other = horses::insert(&pool, &horse_named("Max"))
            .await
            .expect("insert");
        let update = |changes: HorseChanges| {
            let (pool, id) = (pool.clone(), h.id);
            async move {
                horses::update(&pool, &id, &changes)
                    .await
                    .expect("update")
                    .expect("found")
            }
        };
        // Neither mass nor height: no row.
        update(HorseChanges {
            name: Some("Bella II".to_string()),
            notes: Some(Some("calm".to_string())),
            ..Default::default()
        })
        .await;
        // The same mass and height again: no row either.
        update(HorseChanges {
            mass_kg: Some(510.0),
            height_m: Some(Some(1.52)),
            ..Default::default()
        })
        .await;
        assert_eq!(list_for_horse(&pool, &h.id).await.expect("list").len(), 1);
        // The mass changes: a row with the new mass and the height kept.
        let after = update(HorseChanges {
            mass_kg: Some(498.5),
            ..Default::default()
        })
        .await;
        // The height is cleared: another row.
        update(HorseChanges {
            height_m: Some(None),
            ..Default::default()
        })
        .await;
        let rows = list_for_horse(&pool, &h.id).await.expect("list");
        assert_eq!(
            values(&rows),
            [(510.0, Some(1.52)), (498.5, Some(1.52)), (498.5, None)]
        );
        assert_eq!(rows[1].changed_at, after.updated_at);
        // The other horse's history is its own.
        assert_eq!(
            values(&list_for_horse(&pool, &other.id).await.expect("list")),
            [(510.0, Some(1.52))]
        );
        // No such horse: nothing changed, nothing recorded.
        let none = horses::update(
            &pool,
            &HorseId::fresh(),
            &HorseChanges {
                mass_kg: Some(1.0),
                ..Default::default()
            },
        )
        .await
        .expect("update");
        assert_eq!(none, None);
        assert_eq!(count(&pool, "horse_changes").await, 4);
    }

    #[tokio::test]
    async fn the_migration_gives_each_existing_horse_one_row_of_its_current_values() {
        let pool = before_centre_records().await;
        let (h1_id, h2_id): (HorseId, HorseId) = (
            "0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e01".parse().unwrap(),
            "0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e02".parse().unwrap(),
        );
        for sql in [
            "INSERT INTO horses VALUES ('0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e01', 'Bella', 'QH', 'qh', 510, 1.52, NULL, NULL, NULL, 0, '2026-01-02T03:04:05.006Z', '2026-06-01T00:00:00.000Z')",
            "INSERT INTO horses VALUES ('0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e02', 'Max', 'QH', 'qh', 480, NULL, NULL, NULL, NULL, 1, '2026-02-03T00:00:00.000Z', '2026-02-03T00:00:00.000Z')",
        ] {
            sqlx::query(sql).execute(&pool).await.expect(sql);
        }
        crate::db::migrate(&pool)
            .await
            .expect("the centre-record migration");
        let h1 = list_for_horse(&pool, &h1_id).await.expect("list");
        assert_eq!(
            h1,
            [HorseChange {
                id: "0190b5c2-7e1d-7c3a-9f55-3c4a1b2d9e01".to_string(),
                horse_id: h1_id,
                changed_at: "2026-01-02T03:04:05.006Z".to_string(),
                mass_kg: 510.0,
                height_m: Some(1.52),
            }]
        );
        assert_eq!(
            values(&list_for_horse(&pool, &h2_id).await.expect("list")),
            [(480.0, None)]
        );
        assert_eq!(count(&pool, "horse_changes").await, 2);
        // A later change adds to the backfilled row.
        horses::update(
            &pool,
            &h2_id,
            &HorseChanges {
                height_m: Some(Some(1.6)),
                ..Default::default()
            },
        )
        .await
        .expect("update");
        assert_eq!(
            values(&list_for_horse(&pool, &h2_id).await.expect("list")),
            [(480.0, None), (480.0, Some(1.6))]
        );
    }

    #[tokio::test]
    async fn deleting_a_horse_deletes_its_history() {
        let pool = memory().await;
        let h = horses::insert(&pool, &bella()).await.expect("insert");
        assert!(horses::delete(&pool, &h.id).await.expect("delete"));
        assert!(list_for_horse(&pool, &h.id).await.expect("list").is_empty());
    }
}
