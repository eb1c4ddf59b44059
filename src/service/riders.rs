//! Riders as records (docs/api.md#riders): a pseudonym or initials, a mass, an
//! optional height and the therapy needs; the matches run for a rider and saved as they
//! were answered; the sessions a rider rode, with how they went. The API's `/riders`
//! handlers and the rider pages both call these.
//!
//! Personal data kept small: the bodies are validated by [`crate::requests::riders`] (no
//! field beyond those), deleting a rider erases their sessions and saved matches, and
//! nothing here logs a rider's fields (ids only).

use crate::db::Pool;
use crate::domain::{RiderId, SavedMatchId};
use uuid::Uuid;

use super::ServiceError;
use crate::app::App;
use crate::db::rider_sessions::SessionStored;

pub use crate::db::rider_sessions::RiderSession;
pub use crate::db::riders::{Erased, Rider, RiderFilter};
pub use crate::db::saved_matches::SavedMatch;
use crate::db::{self, Page};
use crate::requests::matching::{
    run_match as rank, MatchRequest, MatchResponse, Rider as MatchRider,
};
use crate::requests::riders::{NewRider, NewSession, RiderPatch};

impl ServiceError {
    /// There is no rider with this id.
    pub fn no_rider(id: impl std::fmt::Display) -> Self {
        ServiceError::NotFound(format!("there is no rider `{id}`"))
    }
}

/// Store a new rider.
pub async fn create(db: &Pool, body: &NewRider) -> Result<Rider, ServiceError> {
    let fields = body.validate()?;
    let rider = db::riders::insert(db, &fields).await?;
    tracing::info!(rider = %rider.id, "rider added");
    Ok(rider)
}

/// The rider with this id, or a 404.
pub async fn find(db: &Pool, id: &RiderId) -> Result<Rider, ServiceError> {
    db::riders::find(db, id)
        .await?
        .ok_or_else(|| ServiceError::no_rider(id))
}

/// One page of riders, oldest first.
pub async fn list(db: &Pool, filter: &RiderFilter) -> Result<Page<Rider>, ServiceError> {
    Ok(db::riders::list(db, filter).await?)
}

/// Change some of a rider's fields (`needs` is replaced as a whole).
pub async fn update(db: &Pool, id: &RiderId, body: &RiderPatch) -> Result<Rider, ServiceError> {
    let changes = body.validate()?;
    let rider = db::riders::update(db, id, &changes)
        .await?
        .ok_or_else(|| ServiceError::no_rider(id))?;
    tracing::info!(rider = %rider.id, "rider changed");
    Ok(rider)
}

/// Delete a rider with their sessions and saved matches (no soft delete).
pub async fn delete(db: &Pool, id: &RiderId) -> Result<Erased, ServiceError> {
    let erased = db::riders::delete(db, id)
        .await?
        .ok_or_else(|| ServiceError::no_rider(id))?;
    tracing::info!(
        rider = %id,
        sessions = erased.sessions,
        saved_matches = erased.saved_matches,
        "rider deleted with their sessions and saved matches"
    );
    Ok(erased)
}

/// The `POST /matches` request for a rider as they are now: their mass, height and needs,
/// the default list sizes.
pub fn match_request(rider: &Rider) -> MatchRequest {
    MatchRequest {
        rider: MatchRider {
            mass_kg: rider.mass_kg,
            height_m: rider.height_m,
        },
        needs: rider.needs.clone(),
        limit: None,
        excluded_limit: None,
    }
}

/// A match run for a rider.
#[derive(Debug, Clone)]
pub struct RiderMatch {
    pub request: MatchRequest,
    pub answer: MatchResponse,
    /// The answer as JSON text, as `POST /matches` writes it.
    pub answer_json: String,
    /// With `save`: the match as stored (request and `answer_json` byte for byte).
    pub saved: Option<SavedMatch>,
}

/// Run the match for a rider's current mass, height and needs through
/// [`super::matching`] (the ranking of `POST /matches`); with `save`, store the request,
/// the answer as answered, the model version and the time.
pub async fn run_match(
    app: &App,
    rider_id: &RiderId,
    save: bool,
) -> Result<RiderMatch, ServiceError> {
    let rider = find(&app.db, rider_id).await?;
    let request = match_request(&rider);
    let req = request.clone();
    let (answer, answer_json) = super::matching::with_candidates(app, move |candidates| {
        let answer = rank(&req, candidates)?;
        let json = serde_json::to_string(&answer)
            .map_err(|e| ServiceError::Internal(format!("writing the match answer: {e}")))?;
        Ok((answer, json))
    })
    .await?;
    let saved = if save {
        let request_json = serde_json::to_string(&request)
            .map_err(|e| ServiceError::Internal(format!("writing the match request: {e}")))?;
        let saved = db::saved_matches::insert(
            &app.db,
            &rider.id,
            &request_json,
            &answer_json,
            crate::model::MODEL_VERSION,
        )
        .await?
        .ok_or_else(|| ServiceError::no_rider(rider_id))?;
        tracing::info!(rider = %rider.id, saved_match = %saved.id, "match saved");
        Some(saved)
    } else {
        None
    };
    Ok(RiderMatch {
        request,
        answer,
        answer_json,
        saved,
    })
}

/// One page of a rider's saved matches, oldest first (404 for no such rider).
pub async fn saved_matches(
    db: &Pool,
    rider_id: &RiderId,
    after: Option<Uuid>,
    limit: u32,
) -> Result<Page<SavedMatch>, ServiceError> {
    find(db, rider_id).await?;
    Ok(db::riders::page_for_rider::<SavedMatch>(db, rider_id, after, limit).await?)
}

/// A rider's saved match as stored; 404 for no such rider, or a match that is not theirs.
pub async fn saved_match(
    db: &Pool,
    rider_id: &RiderId,
    match_id: &SavedMatchId,
) -> Result<SavedMatch, ServiceError> {
    find(db, rider_id).await?;
    db::saved_matches::find(db, match_id)
        .await?
        .filter(|m| m.rider_id == *rider_id)
        .ok_or_else(|| {
            ServiceError::NotFound(format!(
                "rider `{rider_id}` has no saved match `{match_id}`"
            ))
        })
}

/// A saved match's answer read back into its shape (for the pages and the CSV); a stored
/// answer that no longer reads (an older answer version) is an internal error naming it.
pub fn saved_answer(saved: &SavedMatch) -> Result<MatchResponse, ServiceError> {
    serde_json::from_str(&saved.answer).map_err(|e| {
        ServiceError::Internal(format!(
            "the saved match {} (model {}) no longer reads as a match answer: {e}",
            saved.id, saved.model_version
        ))
    })
}

/// Record a session of a rider: 404 for no such rider, 422 on `horse_id` for no such horse,
/// nothing stored then.
pub async fn record_session(
    db: &Pool,
    rider_id: &RiderId,
    body: &NewSession,
) -> Result<RiderSession, ServiceError> {
    let fields = body.validate_now()?;
    match db::rider_sessions::insert(db, rider_id, &fields).await? {
        SessionStored::Created(s) => {
            tracing::info!(rider = %rider_id, session = %s.id, "session recorded");
            Ok(s)
        }
        SessionStored::NoRider => Err(ServiceError::no_rider(rider_id)),
        SessionStored::NoHorse => Err(ServiceError::field(
            "horse_id",
            format!(
                "there is no horse `{}`: give the `id` of one of the centre's horses",
                fields.horse_id
            ),
        )),
    }
}

/// One page of a rider's sessions, in the order they were recorded (404 for no such rider).
pub async fn sessions(
    db: &Pool,
    rider_id: &RiderId,
    after: Option<Uuid>,
    limit: u32,
) -> Result<Page<RiderSession>, ServiceError> {
    find(db, rider_id).await?;
    Ok(db::riders::page_for_rider::<RiderSession>(db, rider_id, after, limit).await?)
}

/// A session's outcome in words: 1 "went badly" to 5 "went very well".
pub fn outcome_words(outcome: i64) -> &'static str {
    match outcome {
        1 => "went badly",
        2 => "went rather badly",
        3 => "went neither well nor badly",
        4 => "went well",
        5 => "went very well",
        _ => "not on the scale",
    }
}

/// Every session of a rider, in the order they were recorded (for the CSV download).
pub async fn all_sessions(
    db: &Pool,
    rider_id: &RiderId,
) -> Result<Vec<RiderSession>, ServiceError> {
    find(db, rider_id).await?;
    let mut all = Vec::new();
    let mut after = None;
    loop {
        let page = db::riders::page_for_rider::<RiderSession>(db, rider_id, after, 500).await?;
        all.extend(page.items);
        match page.next.as_deref().map(Uuid::parse_str) {
            Some(Ok(next)) => after = Some(next),
            _ => return Ok(all),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::db::riders::fixtures::{count, memory};
    use crate::model::bands::Intensity;
    use crate::requests::matching::Needs;

    fn rk() -> NewRider {
        NewRider {
            name: Some("  R. K. ".into()),
            mass_kg: 45.0,
            height_m: Some(1.42),
            needs: Some(Needs {
                intensity: Some(Intensity::Gentle),
                ..Needs::default()
            }),
            confirm_unusual: false,
        }
    }

    #[tokio::test]
    async fn the_match_request_is_the_riders_mass_height_and_needs() {
        let pool = memory().await;
        let r = create(&pool, &rk()).await.expect("create");
        assert_eq!(r.name.as_deref(), Some("R. K."), "trimmed");
        let req = match_request(&r);
        assert_eq!((req.rider.mass_kg, req.rider.height_m), (45.0, Some(1.42)));
        assert_eq!(req.needs.intensity, Some(Intensity::Gentle));
        assert_eq!((req.limit, req.excluded_limit), (None, None));
    }

    #[tokio::test]
    async fn a_missing_rider_is_not_found_and_a_bad_body_stores_nothing() {
        let pool = memory().await;
        let nobody = RiderId::fresh();
        for e in [
            find(&pool, &nobody).await.expect_err("none"),
            update(&pool, &nobody, &RiderPatch::default())
                .await
                .expect_err("none"),
            delete(&pool, &nobody).await.expect_err("none"),
            sessions(&pool, &nobody, None, 10).await.expect_err("none"),
            saved_matches(&pool, &nobody, None, 10)
                .await
                .expect_err("none"),
        ] {
            assert!(matches!(e, ServiceError::NotFound(_)), "{e}");
        }
        let bad = NewRider {
            mass_kg: 0.0,
            ..rk()
        };
        assert!(matches!(
            create(&pool, &bad).await,
            Err(ServiceError::Invalid { .. })
        ));
        assert_eq!(count(&pool, "riders").await, 0);
    }

    #[tokio::test]
    async fn a_session_on_a_missing_horse_names_horse_id() {
        let pool = memory().await;
        let r = create(&pool, &rk()).await.expect("create");
        let body = NewSession {
            horse_id: crate::domain::HorseId::fresh().to_string(),
            date: "2026-01-05".into(),
            minutes: 30,
            outcome: 4,
            note: None,
            confirm_unusual: false,
        };
        match record_session(&pool, &r.id, &body).await {
            Err(ServiceError::Invalid { problems, .. }) => {
                assert_eq!(problems[0].field.as_deref(), Some("horse_id"))
            }
            other => panic!("{other:?}"),
        }
        match record_session(&pool, &RiderId::fresh(), &body).await {
            Err(ServiceError::NotFound(_)) => {}
            other => panic!("{other:?}"),
        }
    }
}
