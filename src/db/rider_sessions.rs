//! The `rider_sessions` table: which horse a rider rode, on which day, for how
//! long, and how it went (1 to 5, with a note), as validated by
//! [`crate::requests::riders::NewSession`].
//!
//! A session is part of the rider's history: deleting the rider deletes it (cascade);
//! deleting the horse keeps it, with `horse_id` NULL and the horse's name as it was when
//! the session was recorded. While the horse exists, reads give its current name.
//!
//! For a horse's page, [`outcomes_for_horse`] gives the plain rows and [`summarise`] counts
//! the riders and means the outcomes per band, the band of a row being the caller's
//! (for example the intensity in the rider's needs).

use crate::domain::{HorseId, RiderId, RiderSessionId};
use std::collections::{BTreeMap, BTreeSet};

use crate::db::riders::RiderOwned;
use crate::db::Pool;

use super::{begin_write, now};

/// A session's fields, validated and normalised: what is stored.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionFields {
    /// The horse's id.
    pub horse_id: HorseId,
    pub date: time::Date,
    pub minutes: u16,
    pub outcome: u8,
    pub note: Option<String>,
}

/// A session as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct RiderSession {
    pub id: RiderSessionId,
    pub rider_id: RiderId,
    /// `None` once the horse was deleted.
    pub horse_id: Option<HorseId>,
    /// The horse's current name, or its name when the session was recorded if it is gone.
    pub horse_name: String,
    /// `YYYY-MM-DD`.
    pub date: String,
    pub minutes: i64,
    /// 1 (went badly) to 5 (went very well).
    pub outcome: i64,
    pub note: Option<String>,
    pub created_at: String,
}

from_row!(RiderSession {
    id,
    rider_id,
    horse_id,
    horse_name,
    date,
    minutes,
    outcome,
    note,
    created_at
});

/// What storing a session did.
#[derive(Debug, Clone, PartialEq)]
pub enum SessionStored {
    Created(RiderSession),
    /// No rider with this id: nothing stored.
    NoRider,
    /// No horse with the session's `horse_id`: nothing stored.
    NoHorse,
}

const SELECT: &str =
    "SELECT s.id, s.rider_id, s.horse_id, coalesce(h.name, s.horse_name) AS horse_name,
        s.date, s.minutes, s.outcome, s.note, s.created_at
    FROM rider_sessions s LEFT JOIN horses h ON h.id = s.horse_id";

/// Store a session of rider `rider_id`, or say which of the rider and the horse does not
/// exist (nothing stored then).
pub async fn insert(
    pool: &Pool,
    rider_id: &RiderId,
    session: &SessionFields,
) -> Result<SessionStored, sqlx::Error> {
    let id = RiderSessionId::fresh();
    let mut tx = begin_write(pool).await?;
    let done = sqlx::query(
        "INSERT INTO rider_sessions (id, rider_id, horse_id, horse_name, date, minutes, outcome, note, created_at)
         SELECT $1, r.id, h.id, h.name, $4, $5, $6, $7, $8
         FROM riders r JOIN horses h ON h.id = $3 WHERE r.id = $2",
    )
    .bind(id)
    .bind(rider_id)
    .bind(session.horse_id)
    .bind(session.date_text())
    .bind(i64::from(session.minutes))
    .bind(i64::from(session.outcome))
    .bind(&session.note)
    .bind(now())
    .execute(&mut *tx)
    .await?;
    if done.rows_affected() == 0 {
        let rider: i64 = sqlx::query_scalar("SELECT count(*) FROM riders WHERE id = $1")
            .bind(rider_id)
            .fetch_one(&mut *tx)
            .await?;
        tx.rollback().await?;
        return Ok(if rider > 0 {
            SessionStored::NoHorse
        } else {
            SessionStored::NoRider
        });
    }
    tx.commit().await?;
    find(pool, &id)
        .await?
        .map(SessionStored::Created)
        .ok_or(sqlx::Error::RowNotFound)
}

/// The session with this id, if any.
pub async fn find(pool: &Pool, id: &RiderSessionId) -> Result<Option<RiderSession>, sqlx::Error> {
    super::optional_row(pool, &format!("{SELECT} WHERE s.id = $1"), id).await
}

/// Sessions are listed per rider in the order they were recorded
/// ([`super::riders::page_for_rider`], by id; `date` is the day of the session, which may
/// be earlier).
impl RiderOwned for RiderSession {
    const SELECT: &'static str = SELECT;
    const ALIAS: &'static str = "s";
    const ID: fn(&Self) -> String = |s| s.id.to_string();
}

/// One session on a horse, as its summary needs it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HorseOutcome {
    pub rider_id: RiderId,
    pub outcome: i64,
    /// `YYYY-MM-DD`.
    pub date: String,
}

from_row!(HorseOutcome {
    rider_id,
    outcome,
    date
});

/// Every session on horse `horse_id`, by date (then as recorded).
pub async fn outcomes_for_horse(
    pool: &Pool,
    horse_id: &HorseId,
) -> Result<Vec<HorseOutcome>, sqlx::Error> {
    sqlx::query_as::<_, HorseOutcome>(
        "SELECT rider_id, outcome, date FROM rider_sessions WHERE horse_id = $1 ORDER BY date, id",
    )
    .bind(horse_id)
    .fetch_all(pool)
    .await
}

/// The sessions of one band on a horse.
#[derive(Debug, Clone, PartialEq)]
pub struct BandOutcome<L> {
    pub band: L,
    pub sessions: usize,
    /// Different riders among them.
    pub riders: usize,
    pub mean_outcome: f64,
}

/// What a horse's sessions say: how many riders rode it, and per band the mean outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct OutcomeSummary<L> {
    pub sessions: usize,
    /// Different riders over all bands.
    pub riders: usize,
    /// In the order of the band labels.
    pub by_band: Vec<BandOutcome<L>>,
}

/// Summarise a horse's sessions, each in the band `band_of` gives it.
pub fn summarise<L: Ord + Clone>(
    rows: &[HorseOutcome],
    band_of: impl Fn(&HorseOutcome) -> L,
) -> OutcomeSummary<L> {
    let mut bands: BTreeMap<L, (usize, i64, BTreeSet<&RiderId>)> = BTreeMap::new();
    for row in rows {
        let (n, sum, riders) = bands.entry(band_of(row)).or_default();
        *n += 1;
        *sum += row.outcome;
        riders.insert(&row.rider_id);
    }
    let riders: BTreeSet<&RiderId> = rows.iter().map(|r| &r.rider_id).collect();
    OutcomeSummary {
        sessions: rows.len(),
        riders: riders.len(),
        by_band: bands
            .into_iter()
            .map(|(band, (n, sum, riders))| BandOutcome {
                band,
                sessions: n,
                riders: riders.len(),
                mean_outcome: sum as f64 / n as f64,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::db::horses;
    use crate::db::riders::fixtures::{bella, count, horse_named, memory, stored_rider};
    use crate::db::riders::{page_for_rider, Rider};
    use uuid::Uuid;

    /// A session on `date` (`YYYY-MM-DD`) with this outcome.
    fn fields(horse_id: &HorseId, date: &str, outcome: i64) -> SessionFields {
        let part = |i: usize| -> i64 { date.split('-').nth(i).unwrap().parse().unwrap() };
        let month = time::Month::try_from(part(1) as u8).expect("a month");
        SessionFields {
            horse_id: *horse_id,
            date: time::Date::from_calendar_date(part(0) as i32, month, part(2) as u8)
                .expect("a date"),
            minutes: 45,
            outcome: outcome as u8,
            note: Some("settled".to_string()),
        }
    }

    /// A fresh database with the horse Bella and the rider "R. K.".
    async fn bella_and_a_rider() -> (Pool, horses::Horse, Rider) {
        let pool = memory().await;
        let h = horses::insert(&pool, &bella()).await.expect("horse");
        let r = stored_rider(&pool, "R. K.", 45.0).await;
        (pool, h, r)
    }

    async fn created(pool: &Pool, r: &Rider, s: &SessionFields) -> RiderSession {
        match insert(pool, &r.id, s).await.expect("insert") {
            SessionStored::Created(s) => s,
            other => panic!("not stored: {other:?}"),
        }
    }

    #[tokio::test]
    async fn a_session_is_stored_and_listed_for_its_rider() {
        let (pool, h, r) = bella_and_a_rider().await;
        let other = stored_rider(&pool, "Lou", 40.0).await;
        let s = created(&pool, &r, &fields(&h.id, "2026-12-16", 4)).await;
        assert_eq!(s.horse_id, Some(h.id));
        assert_eq!(
            (s.horse_name.as_str(), s.date.as_str(), s.minutes, s.outcome),
            ("Bella", "2026-12-16", 45, 4)
        );
        assert_eq!(s.note.as_deref(), Some("settled"));
        created(&pool, &other, &fields(&h.id, "2026-12-16", 2)).await;
        let s2 = created(&pool, &r, &fields(&h.id, "2026-12-01", 5)).await;
        let page = page_for_rider::<RiderSession>(&pool, &r.id, None, 10)
            .await
            .expect("list");
        assert_eq!(page.items, [s.clone(), s2]);
        let first = page_for_rider::<RiderSession>(&pool, &r.id, None, 1)
            .await
            .expect("list");
        assert_eq!(first.next, Some(s.id.to_string()));
    }

    #[tokio::test]
    async fn a_missing_rider_or_horse_stores_nothing_and_says_which() {
        let (pool, h, r) = bella_and_a_rider().await;
        let no_rider = insert(&pool, &RiderId::fresh(), &fields(&h.id, "2026-12-16", 3))
            .await
            .expect("insert");
        assert_eq!(no_rider, SessionStored::NoRider);
        let no_horse = insert(&pool, &r.id, &fields(&HorseId::fresh(), "2026-12-16", 3))
            .await
            .expect("insert");
        assert_eq!(no_horse, SessionStored::NoHorse);
        assert_eq!(count(&pool, "rider_sessions").await, 0);
    }

    #[tokio::test]
    async fn a_deleted_horse_leaves_the_session_with_its_last_name() {
        let (pool, h, r) = bella_and_a_rider().await;
        let s = created(&pool, &r, &fields(&h.id, "2026-12-16", 4)).await;
        let renamed = horses::HorseChanges {
            name: Some("Bella Blue".to_string()),
            ..Default::default()
        };
        horses::update(&pool, &h.id, &renamed)
            .await
            .expect("rename");
        assert_eq!(
            find(&pool, &s.id)
                .await
                .expect("find")
                .expect("there")
                .horse_name,
            "Bella Blue"
        );
        assert!(horses::delete(&pool, &h.id).await.expect("delete"));
        let kept = find(&pool, &s.id).await.expect("find").expect("kept");
        assert_eq!(kept.horse_id, None);
        assert_eq!(
            kept.horse_name, "Bella",
            "the name when the session was recorded"
        );
        assert!(outcomes_for_horse(&pool, &h.id)
            .await
            .expect("rows")
            .is_empty());
    }

    #[tokio::test]
    async fn the_table_refuses_rows_outside_the_bounds() {
        let (pool, h, r) = bella_and_a_rider().await;
        let raw = |date: &str, minutes: i64, outcome: i64, note: Option<String>| {
            let (pool, h, r, date) = (pool.clone(), h.id, r.id, date.to_string());
            async move {
                sqlx::query(
                    "INSERT INTO rider_sessions VALUES ($1, $2, $3, 'Bella', $4, $5, $6, $7, 't')",
                )
                .bind(Uuid::now_v7().to_string())
                .bind(r)
                .bind(h)
                .bind(date)
                .bind(minutes)
                .bind(outcome)
                .bind(note)
                .execute(&pool)
                .await
            }
        };
        assert!(
            raw("2024-02-29", 1, 1, Some("x".repeat(500))).await.is_ok(),
            "the bounds themselves"
        );
        assert!(
            raw("2026-12-16", 600, 5, None).await.is_ok(),
            "the upper bounds"
        );
        for (what, result) in [
            ("no 31 February", raw("2026-02-31", 30, 3, None).await),
            ("no month 13", raw("2026-13-01", 30, 3, None).await),
            ("not YYYY-MM-DD", raw("16.12.2026", 30, 3, None).await),
            ("a date-time", raw("2026-12-16 10:00", 30, 3, None).await),
            ("0 minutes", raw("2026-12-16", 0, 3, None).await),
            ("601 minutes", raw("2026-12-16", 601, 3, None).await),
            ("outcome 0", raw("2026-12-16", 30, 0, None).await),
            ("outcome 6", raw("2026-12-16", 30, 6, None).await),
            (
                "an empty note",
                raw("2026-12-16", 30, 3, Some(String::new())).await,
            ),
            (
                "a 501-character note",
                raw("2026-12-16", 30, 3, Some("x".repeat(501))).await,
            ),
        ] {
            assert!(result.is_err(), "{what} was stored");
        }
        assert_eq!(count(&pool, "rider_sessions").await, 2);
    }

    #[tokio::test]
    async fn a_horses_outcomes_are_its_own_by_date_and_summarise_per_band() {
        let pool = memory().await;
        let h = horses::insert(&pool, &bella()).await.expect("horse");
        let other = horses::insert(&pool, &horse_named("Max"))
            .await
            .expect("horse");
        let gentle = stored_rider(&pool, "G", 40.0).await;
        let strong = stored_rider(&pool, "S", 60.0).await;
        created(&pool, &gentle, &fields(&h.id, "2026-12-10", 5)).await;
        created(&pool, &gentle, &fields(&h.id, "2026-12-03", 4)).await;
        created(&pool, &strong, &fields(&h.id, "2026-12-05", 2)).await;
        created(&pool, &strong, &fields(&other.id, "2026-12-05", 1)).await;
        let rows = outcomes_for_horse(&pool, &h.id).await.expect("rows");
        let dates: Vec<&str> = rows.iter().map(|r| r.date.as_str()).collect();
        assert_eq!(dates, ["2026-12-03", "2026-12-05", "2026-12-10"]);
        let band = |row: &HorseOutcome| {
            if row.rider_id == gentle.id {
                "gentle"
            } else {
                "strong"
            }
        };
        let s = summarise(&rows, band);
        assert_eq!((s.sessions, s.riders), (3, 2));
        // gentle: outcomes 4 and 5 by one rider, mean 4.5; strong: one session, 2.
        assert_eq!(
            s.by_band,
            [
                BandOutcome {
                    band: "gentle",
                    sessions: 2,
                    riders: 1,
                    mean_outcome: 4.5
                },
                BandOutcome {
                    band: "strong",
                    sessions: 1,
                    riders: 1,
                    mean_outcome: 2.0
                },
            ]
        );
        let empty = summarise(&[], band);
        assert_eq!(
            (empty.sessions, empty.riders, empty.by_band.len()),
            (0, 0, 0)
        );
    }
}
