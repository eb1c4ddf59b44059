//! Horse–rider matching over the stored horses (docs/api.md#matching): the candidates as
//! the database holds them now (cached in memory while current), one match per core at a
//! time, the ranking run off the async threads. The API's `POST /matches` and the match
//! page both come through here.

use std::sync::Arc;

use super::ServiceError;
use crate::app::App;
use crate::model::matching::Candidates;
use crate::requests::matching::{run_match, MatchRequest, MatchResponse};

/// Run `f` on the current candidates while holding a match slot, off the async threads.
/// A match is CPU work, so more at once than there are cores only adds memory.
pub async fn with_candidates<T, F>(app: &App, f: F) -> Result<T, ServiceError>
where
    T: Send + 'static,
    F: FnOnce(&Candidates) -> Result<T, ServiceError> + Send + 'static,
{
    let candidates: Arc<Candidates> = app.candidates.get(&app.db).await?;
    let _slot = app
        .match_slots
        .acquire()
        .await
        .map_err(|e| ServiceError::Internal(format!("the match slots are closed: {e}")))?;
    tokio::task::spawn_blocking(move || f(&candidates)).await?
}

/// The ranked answer for a request (nothing stored).
/// Every stored horse as a matching candidate, read afresh (the command line's match; the
/// server keeps them cached in [`App`]).
pub async fn candidates(
    db: &crate::db::Pool,
) -> Result<crate::model::matching::Candidates, ServiceError> {
    Ok(crate::model::matching::Candidates::new(
        crate::db::predictions::candidates(db).await?,
    ))
}

pub async fn answer(app: &App, req: MatchRequest) -> Result<MatchResponse, ServiceError> {
    with_candidates(app, move |c| Ok(run_match(&req, c)?)).await
}

/// The breed models of the stored population: as the last recompute stored them, or, on a
/// new database that has not recomputed yet, computed now from what is there.
pub async fn breed_models(
    db: &crate::db::Pool,
) -> Result<Vec<crate::model::prediction::BreedModel>, ServiceError> {
    let stored = crate::db::predictions::breed_models(db).await?;
    if !stored.is_empty() {
        return Ok(stored);
    }
    let population = crate::db::predictions::population(db).await?;
    Ok(
        tokio::task::spawn_blocking(move || crate::model::prediction::breed_models(&population))
            .await?,
    )
}
