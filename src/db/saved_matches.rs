//! The `saved_matches` table: a match run for a rider and saved, so that it reads
//! later exactly as it was answered then.
//!
//! The request and the answer are kept as the JSON text that was sent and answered, byte
//! for byte (re-encoding a `serde_json::Value` would reorder its keys), with the model
//! version that answered and the time. They go when the rider goes (the foreign key
//! cascades: [`super::riders::delete`]).

use crate::db::riders::RiderOwned;
use crate::db::Pool;
use crate::domain::{RiderId, SavedMatchId};

use super::{begin_write, now};

/// A saved match as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedMatch {
    pub id: SavedMatchId,
    pub rider_id: RiderId,
    /// The `POST /matches` request as JSON text.
    pub request: String,
    /// The answer as JSON text, exactly as it was answered.
    pub answer: String,
    pub model_version: String,
    pub created_at: String,
}

from_row!(SavedMatch {
    id,
    rider_id,
    request,
    answer,
    model_version,
    created_at
});

const SELECT: &str = "SELECT m.id, m.rider_id, m.request, m.answer, m.model_version, m.created_at
    FROM saved_matches m";

/// Save a match for rider `rider_id`: `request` and `answer` are JSON text, stored as
/// given (text that is not JSON is refused by the table). `None` when there is no such
/// rider.
pub async fn insert(
    pool: &Pool,
    rider_id: &RiderId,
    request: &str,
    answer: &str,
    model_version: &str,
) -> Result<Option<SavedMatch>, sqlx::Error> {
    let mut tx = begin_write(pool).await?;
    let id = SavedMatchId::fresh();
    // From the rider's row, so that a rider deleted meanwhile gets nothing (no foreign-key
    // error to tell apart from others).
    let done = sqlx::query(
        "INSERT INTO saved_matches (id, rider_id, request, answer, model_version, created_at)
         SELECT $1, id, $3, $4, $5, $6 FROM riders WHERE id = $2",
    )
    .bind(id)
    .bind(rider_id)
    .bind(request)
    .bind(answer)
    .bind(model_version)
    .bind(now())
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    if done.rows_affected() == 0 {
        return Ok(None);
    }
    find(pool, &id).await
}

/// The saved match with this id, if any (whichever rider's: a caller answering under a
/// rider's path checks `rider_id`).
pub async fn find(pool: &Pool, id: &SavedMatchId) -> Result<Option<SavedMatch>, sqlx::Error> {
    super::optional_row(pool, &format!("{SELECT} WHERE m.id = $1"), id).await
}

/// Saved matches are listed per rider, oldest first ([`super::riders::page_for_rider`]).
impl RiderOwned for SavedMatch {
    const SELECT: &'static str = SELECT;
    const ALIAS: &'static str = "m";
    const ID: fn(&Self) -> String = |m| m.id.to_string();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::db::riders::fixtures::{count, memory, stored_rider};
    use crate::db::riders::page_for_rider;
    use uuid::Uuid;

    #[tokio::test]
    async fn a_saved_match_reads_back_byte_for_byte() {
        let pool = memory().await;
        let r = stored_rider(&pool, "R. K.", 45.0).await;
        // Keys out of alphabetical order and spacing as sent: kept as they are.
        let request = r#"{"rider": {"mass_kg": 45}, "needs": {"intensity": "gentle"}}"#;
        let answer =
            r#"{"items":[{"horse_id":"h","score":0.9}],"ranked_total":1,"assumption":"linear"}"#;
        let saved = insert(&pool, &r.id, request, answer, "2")
            .await
            .expect("insert")
            .expect("rider exists");
        assert_eq!(
            (saved.request.as_str(), saved.answer.as_str()),
            (request, answer)
        );
        assert_eq!((saved.rider_id, saved.model_version.as_str()), (r.id, "2"));
        assert_eq!(find(&pool, &saved.id).await.expect("find"), Some(saved));
        assert_eq!(
            insert(&pool, &RiderId::fresh(), request, answer, "2")
                .await
                .expect("insert"),
            None
        );
        assert!(
            insert(&pool, &r.id, "not json", answer, "2").await.is_err(),
            "the table checks JSON"
        );
        assert_eq!(count(&pool, "saved_matches").await, 1);
    }

    #[tokio::test]
    async fn a_riders_saved_matches_page_oldest_first_and_only_theirs() {
        let pool = memory().await;
        let a = stored_rider(&pool, "A", 45.0).await;
        let b = stored_rider(&pool, "B", 45.0).await;
        let mut ids = Vec::new();
        for i in 0..3 {
            let json = format!(r#"{{"n":{i}}}"#);
            ids.push(
                insert(&pool, &a.id, &json, &json, "2")
                    .await
                    .expect("insert")
                    .expect("a")
                    .id,
            );
            insert(&pool, &b.id, &json, &json, "2")
                .await
                .expect("insert");
        }
        let first = page_for_rider::<SavedMatch>(&pool, &a.id, None, 2)
            .await
            .expect("list");
        assert_eq!(
            first.items.iter().map(|m| &m.id).collect::<Vec<_>>(),
            [&ids[0], &ids[1]]
        );
        let after = first
            .next
            .as_deref()
            .map(|n| Uuid::parse_str(n).expect("uuid"));
        let rest = page_for_rider::<SavedMatch>(&pool, &a.id, after, 2)
            .await
            .expect("list");
        assert_eq!(
            rest.items.iter().map(|m| &m.id).collect::<Vec<_>>(),
            [&ids[2]]
        );
        assert_eq!(rest.next, None);
        assert!(rest.items.iter().all(|m| m.rider_id == a.id));
    }
}
