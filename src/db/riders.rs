//! The `riders` table: a rider's pseudonym or initials, mass, height and therapy
//! needs, as validated by [`crate::requests::riders`].
//!
//! Personal data kept small: no diagnosis, no name unless the centre typed one, and
//! deleting a rider erases their sessions and saved matches with them (the foreign keys
//! cascade), with no soft delete. Nothing here logs a rider's fields.

use crate::db::Pool;
use crate::domain::RiderId;
use uuid::Uuid;

use super::{begin_write, now, Page};
use crate::model::matching::Needs;

/// A rider's fields, checked and normalised (by `crate::requests::riders`): what is stored.
#[derive(Debug, Clone, PartialEq)]
pub struct RiderFields {
    pub name: Option<String>,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    /// `Needs::default()` (`{}`) for none.
    pub needs: Needs,
}

/// Validated changes to a rider: `None` leaves a field as it is; `Some(None)` clears an
/// optional one; `needs: Some(Needs::default())` removes the needs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RiderChanges {
    pub name: Option<Option<String>>,
    pub mass_kg: Option<f64>,
    pub height_m: Option<Option<f64>>,
    pub needs: Option<Needs>,
}

/// A rider as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Rider {
    pub id: RiderId,
    pub name: Option<String>,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    /// `Needs::default()` when none were given.
    pub needs: Needs,
    pub created_at: String,
    pub updated_at: String,
}

from_row!(Rider {
    id,
    name,
    mass_kg,
    height_m,
    needs: json,
    created_at,
    updated_at
});

/// Which riders to list, oldest first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RiderFilter {
    /// Only riders whose name contains this text (case-insensitive).
    pub q: Option<String>,
    /// Only riders created after this one (the previous page's `next`).
    pub after: Option<Uuid>,
    pub limit: u32,
}

/// What deleting a rider erased with them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Erased {
    pub sessions: i64,
    pub saved_matches: i64,
}

const SELECT: &str =
    "SELECT id, name, mass_kg, height_m, needs, created_at, updated_at FROM riders";

fn needs_json(needs: &Needs) -> Result<String, sqlx::Error> {
    serde_json::to_string(needs).map_err(|e| sqlx::Error::Encode(Box::new(e)))
}

/// Store a new rider; its id is a fresh UUID v7.
pub async fn insert(pool: &Pool, rider: &RiderFields) -> Result<Rider, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let id = RiderId::fresh();
    let at = now();
    sqlx::query(
        "INSERT INTO riders (id, name, mass_kg, height_m, needs, created_at, updated_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7)",
    )
    .bind(id)
    .bind(&rider.name)
    .bind(rider.mass_kg)
    .bind(super::real(rider.height_m))
    .bind(needs_json(&rider.needs)?)
    .bind(&at)
    .bind(&at)
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    find(pool, &id).await?.ok_or(sqlx::Error::RowNotFound)
}

/// The rider with this id, if any.
pub async fn find(pool: &Pool, id: &RiderId) -> Result<Option<Rider>, sqlx::Error> {
    super::optional_row(pool, &format!("{SELECT} WHERE id = $1"), id).await
}

/// One page of riders matching `filter`, oldest first (the paging of
/// [`super::horses::list`]).
pub async fn list(pool: &Pool, filter: &RiderFilter) -> Result<Page<Rider>, sqlx::Error> {
    let sql = format!(
        "{SELECT}
         WHERE ($1 IS NULL OR instr(lower(coalesce(name, '')), lower($1)) > 0)
           AND ($2 IS NULL OR id > $2)
         ORDER BY id LIMIT $3"
    );
    let query = sqlx::query_as::<_, Rider>(&sql)
        .bind(&filter.q)
        .bind(filter.after.map(|a| a.to_string()));
    Page::fetch(pool, query, filter.limit, |r| r.id.to_string()).await
}

/// Apply `changes`; `None` when there is no such rider.
pub async fn update(
    pool: &Pool,
    id: &RiderId,
    changes: &RiderChanges,
) -> Result<Option<Rider>, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let needs = changes.needs.as_ref().map(needs_json).transpose()?;
    // As in horses::update: each field is replaced when its "given" flag is set.
    let done = sqlx::query(
        "UPDATE riders SET
            name = CASE WHEN $2 THEN $3 ELSE name END,
            mass_kg = CASE WHEN $4 THEN $5 ELSE mass_kg END,
            height_m = CASE WHEN $6 THEN $7 ELSE height_m END,
            needs = CASE WHEN $8 THEN $9 ELSE needs END,
            updated_at = $10
         WHERE id = $1",
    )
    .bind(id)
    .bind(changes.name.is_some())
    .bind(changes.name.clone().flatten())
    .bind(changes.mass_kg.is_some())
    .bind(changes.mass_kg)
    .bind(changes.height_m.is_some())
    .bind(super::real(changes.height_m.flatten()))
    .bind(needs.is_some())
    .bind(needs)
    .bind(now())
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    if done.rows_affected() == 0 {
        return Ok(None);
    }
    find(pool, id).await
}

/// Delete a rider and, by cascade, their sessions and saved matches, in one transaction;
/// `None` when there was no such rider. Nothing else is touched (horses keep their
/// records; a session is the rider's, not the horse's).
pub async fn delete(pool: &Pool, id: &RiderId) -> Result<Option<Erased>, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let erased: (i64, i64) = sqlx::query_as(
        "SELECT (SELECT count(*) FROM rider_sessions WHERE rider_id = $1),
                (SELECT count(*) FROM saved_matches WHERE rider_id = $1)",
    )
    .bind(id)
    .fetch_one(&mut *tx)
    .await?;
    let done = sqlx::query("DELETE FROM riders WHERE id = $1")
        .bind(id)
        .execute(&mut *tx)
        .await?;
    if done.rows_affected() == 0 {
        tx.rollback().await?;
        return Ok(None);
    }
    tx.commit().await?;
    Ok(Some(Erased {
        sessions: erased.0,
        saved_matches: erased.1,
    }))
}

/// A row that belongs to a rider (a session, a saved match): it goes with the rider
/// ([`delete`]), and [`page_for_rider`] lists a rider's rows.
pub trait RiderOwned: for<'r> sqlx::FromRow<'r, sqlx::any::AnyRow> + Send + Unpin {
    /// A query of the row's table, aliased [`Self::ALIAS`], that a `WHERE` ends.
    const SELECT: &'static str;
    const ALIAS: &'static str;
    /// The row's id, the cursor of the pages.
    const ID: fn(&Self) -> String;
}

/// One page of rider `rider_id`'s rows of `T` in the order they were stored (by id, paged
/// like [`super::horses::list`]): their sessions, their saved matches.
pub async fn page_for_rider<T: RiderOwned>(
    pool: &Pool,
    rider_id: &RiderId,
    after: Option<Uuid>,
    limit: u32,
) -> Result<Page<T>, sqlx::Error> {
    let (select, alias) = (T::SELECT, T::ALIAS);
    let sql = format!(
        "{select} WHERE {alias}.rider_id = $1 AND ($2 IS NULL OR {alias}.id > $2) ORDER BY {alias}.id LIMIT $3"
    );
    let query = sqlx::query_as(&sql)
        .bind(rider_id)
        .bind(after.map(|a| a.to_string()));
    Page::fetch(pool, query, limit, T::ID).await
}

/// What the tests of the centre-record modules share: a migrated in-memory database, a
/// horse and a rider.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use crate::db::horses::NewHorse;

    /// A fresh in-memory database with every migration.
    pub(crate) async fn memory() -> Pool {
        let pool = crate::db::connect("sqlite::memory:", 1)
            .await
            .expect("open");
        crate::db::migrate(&pool).await.expect("migrate");
        pool
    }

    /// The version of the migration that made the centre-record tables.
    pub(crate) const CENTRE_RECORDS: i64 = 20261216000001;

    /// A fresh in-memory database migrated up to, not including, the centre-record
    /// migration: what a database made before it looks like. [`crate::db::migrate`]
    /// applies the rest.
    pub(crate) async fn before_centre_records() -> Pool {
        let pool = crate::db::connect("sqlite::memory:", 1)
            .await
            .expect("open");
        let mut earlier = crate::db::migrations::SQLITE
            .migrator()
            .await
            .expect("the migrations read");
        let kept: Vec<_> = earlier
            .migrations
            .iter()
            .filter(|m| m.version < CENTRE_RECORDS)
            .cloned()
            .collect();
        assert!(
            kept.len() < earlier.migrations.len(),
            "the migration exists"
        );
        earlier.migrations = std::borrow::Cow::Owned(kept);
        earlier.run(&pool).await.expect("the earlier migrations");
        pool
    }

    pub(crate) fn bella() -> NewHorse {
        horse_named("Bella")
    }

    /// A quarter horse of 510 kg and 1.52 m.
    pub(crate) fn horse_named(name: &str) -> NewHorse {
        NewHorse {
            name: name.to_string(),
            breed: "Quarter Horse".to_string(),
            mass_kg: 510.0,
            height_m: Some(1.52),
            age_years: None,
            sex: None,
            notes: None,
            demo: false,
        }
    }

    /// [`rider`], stored.
    pub(crate) async fn stored_rider(pool: &Pool, name: &str, mass_kg: f64) -> Rider {
        insert(pool, &rider(name, mass_kg)).await.expect("rider")
    }

    pub(crate) fn rider(name: &str, mass_kg: f64) -> RiderFields {
        RiderFields {
            name: Some(name.to_string()),
            mass_kg,
            height_m: None,
            needs: Needs::default(),
        }
    }

    /// Rows in `table`.
    pub(crate) async fn count(pool: &Pool, table: &str) -> i64 {
        sqlx::query_scalar(&format!("SELECT count(*) FROM {table}"))
            .fetch_one(pool)
            .await
            .expect("count")
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{bella, count, memory, rider};
    use super::*;
    use crate::db::{horses, rider_sessions, saved_matches};
    use crate::model::bands::Intensity;

    fn session(horse_id: &crate::domain::HorseId) -> rider_sessions::SessionFields {
        rider_sessions::SessionFields {
            horse_id: *horse_id,
            date: time::macros::date!(2026 - 12 - 16),
            minutes: 30,
            outcome: 4,
            note: None,
        }
    }

    #[tokio::test]
    async fn a_rider_round_trips_with_their_needs() {
        let pool = memory().await;
        let fields = RiderFields {
            name: Some("R. K.".to_string()),
            mass_kg: 45.0,
            height_m: Some(1.42),
            needs: Needs {
                intensity: Some(Intensity::Gentle),
                ..Needs::default()
            },
        };
        let r = insert(&pool, &fields).await.expect("insert");
        assert_eq!(r.id.uuid().get_version_num(), 7);
        assert_eq!(r.name.as_deref(), Some("R. K."));
        assert_eq!((r.mass_kg, r.height_m), (45.0, Some(1.42)));
        assert_eq!(r.needs, fields.needs);
        assert_eq!(r.created_at, r.updated_at);
        assert_eq!(find(&pool, &r.id).await.expect("find"), Some(r));
        assert_eq!(find(&pool, &RiderId::fresh()).await.expect("find"), None);
    }

    #[tokio::test]
    async fn an_update_changes_what_it_names_and_clears_with_none() {
        let pool = memory().await;
        let r = insert(
            &pool,
            &RiderFields {
                height_m: Some(1.3),
                ..rider("Lou", 40.0)
            },
        )
        .await
        .expect("insert");
        let u = update(
            &pool,
            &r.id,
            &RiderChanges {
                mass_kg: Some(41.5),
                ..Default::default()
            },
        )
        .await
        .expect("update")
        .expect("found");
        assert_eq!(
            (u.name.as_deref(), u.mass_kg, u.height_m),
            (Some("Lou"), 41.5, Some(1.3))
        );
        let needs = Needs {
            exclude_demo: Some(true),
            ..Needs::default()
        };
        let u = update(
            &pool,
            &r.id,
            &RiderChanges {
                name: Some(None),
                height_m: Some(None),
                needs: Some(needs.clone()),
                ..Default::default()
            },
        )
        .await
        .expect("update")
        .expect("found");
        assert_eq!((u.name, u.mass_kg, u.height_m), (None, 41.5, None));
        assert_eq!(u.needs, needs);
        assert!(u.updated_at >= r.updated_at);
        let none = update(&pool, &RiderId::fresh(), &RiderChanges::default())
            .await
            .expect("update");
        assert_eq!(none, None);
    }

    #[tokio::test]
    async fn riders_page_oldest_first_with_the_cursor_and_filter_by_name() {
        let pool = memory().await;
        let mut ids = Vec::new();
        for name in ["Ann", "Ben", "Cleo", "Dan", "Anna"] {
            ids.push(insert(&pool, &rider(name, 40.0)).await.expect("insert").id);
        }
        let page = |after: Option<&String>, limit, q: Option<&str>| {
            let filter = RiderFilter {
                q: q.map(str::to_string),
                after: after.map(|a| Uuid::parse_str(a).expect("uuid")),
                limit,
            };
            let pool = pool.clone();
            async move { list(&pool, &filter).await.expect("list") }
        };
        let first = page(None, 2, None).await;
        assert_eq!(
            first.items.iter().map(|r| &r.id).collect::<Vec<_>>(),
            [&ids[0], &ids[1]]
        );
        assert_eq!(first.next, Some(ids[1].to_string()));
        let second = page(first.next.as_ref(), 2, None).await;
        assert_eq!(
            second.items.iter().map(|r| &r.id).collect::<Vec<_>>(),
            [&ids[2], &ids[3]]
        );
        let last = page(second.next.as_ref(), 2, None).await;
        assert_eq!(
            last.items.iter().map(|r| &r.id).collect::<Vec<_>>(),
            [&ids[4]]
        );
        assert_eq!(last.next, None);
        let ann = page(None, 10, Some("ANN")).await;
        assert_eq!(
            ann.items
                .iter()
                .map(|r| r.name.as_deref())
                .collect::<Vec<_>>(),
            [Some("Ann"), Some("Anna")]
        );
    }

    #[tokio::test]
    async fn deleting_a_rider_erases_their_sessions_and_saved_matches_and_nothing_else() {
        let pool = memory().await;
        let horse = horses::insert(&pool, &bella()).await.expect("horse");
        let gone = insert(&pool, &rider("Gone", 40.0)).await.expect("rider");
        let kept = insert(&pool, &rider("Kept", 50.0)).await.expect("rider");
        for r in [&gone, &kept] {
            rider_sessions::insert(&pool, &r.id, &session(&horse.id))
                .await
                .expect("session");
            saved_matches::insert(
                &pool,
                &r.id,
                r#"{"rider":{"mass_kg":40}}"#,
                r#"{"items":[]}"#,
                "2",
            )
            .await
            .expect("save");
        }
        rider_sessions::insert(&pool, &gone.id, &session(&horse.id))
            .await
            .expect("session");
        let before_horses = (
            count(&pool, "horses").await,
            count(&pool, "horse_changes").await,
        );
        let erased = delete(&pool, &gone.id).await.expect("delete");
        assert_eq!(
            erased,
            Some(Erased {
                sessions: 2,
                saved_matches: 1
            })
        );
        assert_eq!(find(&pool, &gone.id).await.expect("find"), None);
        let left: Vec<(String, i64)> = sqlx::query_as(
            "SELECT 'sessions', count(*) FROM rider_sessions WHERE rider_id = $1
             UNION ALL SELECT 'matches', count(*) FROM saved_matches WHERE rider_id = $1",
        )
        .bind(gone.id)
        .fetch_all(&pool)
        .await
        .expect("count");
        assert_eq!(
            left,
            [("sessions".to_string(), 0), ("matches".to_string(), 0)]
        );
        // The other rider, the horse and its history are untouched.
        assert!(find(&pool, &kept.id).await.expect("find").is_some());
        assert_eq!(count(&pool, "rider_sessions").await, 1);
        assert_eq!(count(&pool, "saved_matches").await, 1);
        assert_eq!(
            (
                count(&pool, "horses").await,
                count(&pool, "horse_changes").await
            ),
            before_horses
        );
        assert_eq!(delete(&pool, &gone.id).await.expect("again"), None);
    }

    #[tokio::test]
    async fn the_table_refuses_rows_outside_the_bounds() {
        let pool = memory().await;
        let raw = |name: Option<&str>, mass: f64, height: Option<f64>, needs: &str| {
            let pool = pool.clone();
            let (name, needs) = (name.map(str::to_string), needs.to_string());
            async move {
                sqlx::query("INSERT INTO riders (id, name, mass_kg, height_m, needs, created_at, updated_at) VALUES ($1, $2, $3, $4, $5, 't', 't')")
                    .bind(Uuid::now_v7().to_string())
                    .bind(name)
                    .bind(mass)
                    .bind(height)
                    .bind(needs)
                    .execute(&pool)
                    .await
            }
        };
        assert!(
            raw(None, 250.0, Some(2.5), "{}").await.is_ok(),
            "the bounds themselves"
        );
        for (what, result) in [
            ("mass 0", raw(None, 0.0, None, "{}").await),
            ("mass over 250", raw(None, 250.5, None, "{}").await),
            ("height 0", raw(None, 45.0, Some(0.0), "{}").await),
            ("height over 2.5", raw(None, 45.0, Some(2.6), "{}").await),
            ("empty name", raw(Some(""), 45.0, None, "{}").await),
            (
                "61-character name",
                raw(Some(&"x".repeat(61)), 45.0, None, "{}").await,
            ),
            ("needs not JSON", raw(None, 45.0, None, "gentle").await),
            ("needs not an object", raw(None, 45.0, None, "[]").await),
        ] {
            assert!(result.is_err(), "{what} was stored");
        }
    }
}
