//! The `horses` table: a horse's record, its normalised breed key, and its trial counts.
//! Creating a horse, and changing its mass or height, also writes its history
//! ([`super::horse_changes`]) in the same transaction.

use crate::db::Pool;
use crate::domain::HorseId;
use uuid::Uuid;

use super::{begin_write, horse_changes, now, Page, StatusCounts};
use crate::model::reference::breed_key;

/// A horse as stored, with the counts of its trials by status.
#[derive(Debug, Clone, PartialEq)]
pub struct Horse {
    pub id: HorseId,
    pub name: String,
    pub breed: String,
    pub breed_key: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub age_years: Option<f64>,
    pub sex: Option<String>,
    pub notes: Option<String>,
    pub demo: bool,
    pub created_at: String,
    pub updated_at: String,
    pub trials: StatusCounts,
}

from_row!(Horse {
    id,
    name,
    breed,
    breed_key,
    mass_kg,
    height_m,
    age_years,
    sex,
    notes,
    demo: flag,
    created_at,
    updated_at,
    trials: flatten
});

/// A horse to create; already validated by the caller.
#[derive(Debug, Clone, PartialEq)]
pub struct NewHorse {
    pub name: String,
    pub breed: String,
    pub mass_kg: f64,
    pub height_m: Option<f64>,
    pub age_years: Option<f64>,
    pub sex: Option<String>,
    pub notes: Option<String>,
    pub demo: bool,
}

/// Changes to a horse: `None` leaves a field as it is; `Some(None)` clears an optional one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HorseChanges {
    pub name: Option<String>,
    pub breed: Option<String>,
    pub mass_kg: Option<f64>,
    pub height_m: Option<Option<f64>>,
    pub age_years: Option<Option<f64>>,
    pub sex: Option<Option<String>>,
    pub notes: Option<Option<String>>,
}

/// Which horses to list, oldest first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HorseFilter {
    /// Only this normalised breed key.
    pub breed_key: Option<String>,
    /// Only horses whose name or notes contain this text (case-insensitive).
    pub q: Option<String>,
    /// Only horses created after this one (the previous page's `next`).
    pub after: Option<Uuid>,
    pub limit: u32,
}

/// The columns of a [`Horse`]: the horse `h` with its trials `t` counted by status; to be
/// followed by a `WHERE` and `GROUP BY h.id` (benches/db_backends.rs runs it too).
pub const SELECT: &str = "SELECT h.id, h.name, h.breed, h.breed_key, h.mass_kg, h.height_m, h.age_years, h.sex, h.notes, h.demo, h.created_at, h.updated_at,
        COUNT(CASE WHEN t.status = 'queued' THEN 1 END) AS queued,
        COUNT(CASE WHEN t.status = 'running' THEN 1 END) AS running,
        COUNT(CASE WHEN t.status = 'done' THEN 1 END) AS done,
        COUNT(CASE WHEN t.status = 'failed' THEN 1 END) AS failed
    FROM horses h LEFT JOIN trials t ON t.horse_id = h.id";

/// Store a new horse, and the first row of its history; its id is a fresh UUID v7.
pub async fn insert(pool: &Pool, horse: &NewHorse) -> Result<Horse, sqlx::Error> {
    let id = HorseId::fresh();
    let at = now();
    let mut tx = begin_write(pool).await?;
    sqlx::query(
        "INSERT INTO horses (id, name, breed, breed_key, mass_kg, height_m, age_years, sex, notes, demo, created_at, updated_at)
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12)",
    )
    .bind(id)
    .bind(&horse.name)
    .bind(&horse.breed)
    .bind(breed_key(&horse.breed))
    .bind(horse.mass_kg)
    .bind(super::real(horse.height_m))
    .bind(super::real(horse.age_years))
    .bind(&horse.sex)
    .bind(&horse.notes)
    .bind(i64::from(horse.demo))
    .bind(&at)
    .bind(&at)
    .execute(&mut *tx)
    .await?;
    horse_changes::record_in(&mut tx, &id, &at, horse.mass_kg, horse.height_m).await?;
    tx.commit().await?;
    find(pool, &id).await?.ok_or(sqlx::Error::RowNotFound)
}

/// Whether this process should load the demo set: the database has no horse and no process
/// has loaded it before. The mark (a row of `generations`) is taken in the same write
/// transaction as the count, so of several nodes starting on one empty database exactly
/// one loads it. A database made before the mark existed gets it on its next empty start.
pub async fn claim_demo_load(pool: &Pool) -> Result<bool, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let horses: i64 = sqlx::query_scalar("SELECT count(*) FROM horses")
        .fetch_one(&mut *tx)
        .await?;
    if horses > 0 {
        tx.rollback().await?;
        return Ok(false);
    }
    let marked = sqlx::query(
        "INSERT INTO generations (name, value) VALUES ('demo_loaded', 1) ON CONFLICT (name) DO NOTHING",
    )
    .execute(&mut *tx)
    .await?
    .rows_affected();
    tx.commit().await?;
    Ok(marked == 1)
}

/// The horse with this id, if any.
pub async fn find(pool: &Pool, id: &HorseId) -> Result<Option<Horse>, sqlx::Error> {
    super::optional_row(pool, &format!("{SELECT} WHERE h.id = $1 GROUP BY h.id"), id).await
}

/// One page of horses matching `filter`, oldest first.
///
/// The page's ids are chosen first (a subquery on `horses` alone, with only the conditions
/// the filter sets, so that the cursor is an index range), then their trials are counted.
/// Written as one statement with every condition and `GROUP BY` over the join, PostgreSQL's
/// generic plan counted the trials of every horse before the `LIMIT`: 7 ms a page at 500
/// horses, growing with the registry (docs/database.md, "Measured").
pub async fn list(pool: &Pool, filter: &HorseFilter) -> Result<Page<Horse>, sqlx::Error> {
    let mut conditions = Vec::new();
    let mut n = 0;
    let mut placeholder = || {
        n += 1;
        format!("${n}")
    };
    if filter.breed_key.is_some() {
        conditions.push(format!("breed_key = {}", placeholder()));
    }
    if filter.q.is_some() {
        let q = placeholder();
        conditions.push(format!(
            "(instr(lower(name), lower({q})) > 0 OR instr(lower(coalesce(notes, '')), lower({q})) > 0)"
        ));
    }
    if filter.after.is_some() {
        conditions.push(format!("id > {}", placeholder()));
    }
    let limit = placeholder();
    let filter_sql = if conditions.is_empty() {
        String::new()
    } else {
        format!("WHERE {}", conditions.join(" AND "))
    };
    let sql = format!(
        "{SELECT}
         WHERE h.id IN (SELECT id FROM horses {filter_sql} ORDER BY id LIMIT {limit})
         GROUP BY h.id ORDER BY h.id"
    );
    let mut query = sqlx::query_as::<_, Horse>(&sql);
    if let Some(breed_key) = &filter.breed_key {
        query = query.bind(breed_key);
    }
    if let Some(q) = &filter.q {
        query = query.bind(q);
    }
    if let Some(after) = filter.after {
        query = query.bind(after.to_string());
    }
    Page::fetch(pool, query, filter.limit, |h| h.id.to_string()).await
}

/// Apply `changes`; `None` when there is no such horse. When the mass or the height ends up
/// different from before, the new values join the horse's history, in the same
/// transaction.
pub async fn update(
    pool: &Pool,
    id: &HorseId,
    changes: &HorseChanges,
) -> Result<Option<Horse>, sqlx::Error> {
    let at = now();
    let mut tx = begin_write(pool).await?;
    let before: Option<(f64, Option<f64>)> =
        sqlx::query_as("SELECT mass_kg, height_m FROM horses WHERE id = $1")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
    let Some(before) = before else {
        tx.rollback().await?;
        return Ok(None);
    };
    // One statement: a field is replaced when its "given" flag is set, so a single prepared
    // statement covers every combination of changes.
    let after: (f64, Option<f64>) = sqlx::query_as(
        "UPDATE horses SET
            name = CASE WHEN $2 THEN $3 ELSE name END,
            breed = CASE WHEN $4 THEN $5 ELSE breed END,
            breed_key = CASE WHEN $4 THEN $6 ELSE breed_key END,
            mass_kg = CASE WHEN $7 THEN $8 ELSE mass_kg END,
            height_m = CASE WHEN $9 THEN $10 ELSE height_m END,
            age_years = CASE WHEN $11 THEN $12 ELSE age_years END,
            sex = CASE WHEN $13 THEN $14 ELSE sex END,
            notes = CASE WHEN $15 THEN $16 ELSE notes END,
            updated_at = $17
         WHERE id = $1
         RETURNING mass_kg, height_m",
    )
    .bind(id)
    .bind(changes.name.is_some())
    .bind(&changes.name)
    .bind(changes.breed.is_some())
    .bind(&changes.breed)
    .bind(changes.breed.as_deref().map(breed_key))
    .bind(changes.mass_kg.is_some())
    .bind(changes.mass_kg)
    .bind(changes.height_m.is_some())
    .bind(super::real(changes.height_m.flatten()))
    .bind(changes.age_years.is_some())
    .bind(super::real(changes.age_years.flatten()))
    .bind(changes.sex.is_some())
    .bind(changes.sex.clone().flatten())
    .bind(changes.notes.is_some())
    .bind(changes.notes.clone().flatten())
    .bind(&at)
    .fetch_one(&mut *tx)
    .await?;
    if after != before {
        horse_changes::record_in(&mut tx, id, &at, after.0, after.1).await?;
    }
    tx.commit().await?;
    find(pool, id).await
}

/// Delete a horse and, by cascade, its trials, uploads, results, fits, jobs, prediction and
/// history. Its riders' sessions stay, with the horse's name (`rider_sessions.horse_id`
/// becomes NULL). `false` when there was no such horse.
pub async fn delete(pool: &Pool, id: &HorseId) -> Result<bool, sqlx::Error> {
    super::write_one(pool, "DELETE FROM horses WHERE id = $1", id).await
}

/// How many horses there are (the demo set loads only into an empty database).
pub async fn count(pool: &Pool) -> Result<i64, sqlx::Error> {
    sqlx::query_scalar("SELECT count(*) FROM horses")
        .fetch_one(pool)
        .await
}
