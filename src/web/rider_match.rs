//! `/riders/{id}/match`: the match for a rider's current mass and needs (the ranking of
//! `/match`, shown the same way, [`super::match_answer::show_answer`]), with a button to save
//! it; and `/riders/{id}/matches/{match_id}`, a saved match exactly as it was answered
//! then (its stored request and answer, not a new ranking).

use std::ops::Deref;

use askama::Template;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};

use super::form::PageForm;
use super::match_answer::show_answer;
use super::matching::blank_page;
use super::riders::{find_rider, mass_words, needs_words, rider_name, short_time};
use super::view::{self, Chrome};
use super::PageOf;
use super::{render, MaybePrincipal, PagePath, WebError};
use crate::app::AppState;
use crate::domain::{RiderId, SavedMatchId};
use crate::http::ApiError;
use crate::requests::matching::{MatchRequest, MatchResponse};
use crate::service::riders;
use crate::service::riders::Rider;
use crate::service::ServiceError;

/// When a shown match was saved, and by which model.
#[derive(Debug, Clone)]
pub struct Saved {
    pub id: SavedMatchId,
    pub at: String,
    pub model_version: String,
}

#[derive(Template)]
#[template(path = "rider_match.html")]
pub struct RiderMatchPage {
    pub chrome: Chrome,
    pub id: RiderId,
    pub name: String,
    /// The rider's mass the match was for, in words.
    pub mass: String,
    /// The needs it was for, in words.
    pub needs: Vec<String>,
    /// A saved match: when and by which model; `None` for today's match.
    pub saved: Option<Saved>,
    /// Why there is no answer (the needs cannot be matched now), in words.
    pub problems: Vec<String>,
    /// The answer in words, as the match page shows it (the template's results partial
    /// reads its fields through [`Deref`]).
    pub answer: view::MatchPage,
}

impl Deref for RiderMatchPage {
    type Target = view::MatchPage;

    fn deref(&self) -> &view::MatchPage {
        &self.answer
    }
}

/// The page for rider `r`, asked `request`, answered `answer` (or refused with `error`).
fn page(
    chrome: Chrome,
    r: &Rider,
    request: &MatchRequest,
    answer: Result<MatchResponse, ApiError>,
    saved: Option<Saved>,
) -> (StatusCode, RiderMatchPage) {
    let mut shown = blank_page(chrome.clone());
    let (status, problems) = match answer {
        Ok(a) => {
            show_answer(&mut shown, a, request.rider.mass_kg);
            (StatusCode::OK, Vec::new())
        }
        Err(e) => (
            e.status,
            if e.errors.is_empty() {
                vec![view::sentence(&super::words::plain(&e.detail))]
            } else {
                e.errors.iter().map(view::problem_words).collect()
            },
        ),
    };
    (
        status,
        RiderMatchPage {
            chrome,
            id: r.id,
            name: rider_name(r),
            mass: mass_words(request.rider.mass_kg),
            needs: needs_words(&request.needs),
            saved,
            problems,
            answer: shown,
        },
    )
}

/// Today's match of a rider (nothing stored): its page, 422 when the needs cannot be
/// matched now.
async fn run(state: &AppState, chrome: Chrome, r: &Rider) -> Result<Response, WebError> {
    let chrome = chrome.printable(state, format!("Match report for {}", rider_name(r)));
    let request = riders::match_request(r);
    let answer = match riders::run_match(state, &r.id, false).await {
        Ok(m) => Ok(m.answer),
        Err(e @ ServiceError::Invalid { .. }) => Err(ApiError::from(e)),
        Err(e) => return Err(WebError::api(e.into(), &chrome)),
    };
    let (status, p) = page(chrome, r, &request, answer, None);
    Ok((status, render(&p)).into_response())
}

/// `GET /riders/{id}/match`: the horses for the rider as they are now.
pub async fn rider_match(
    State(state): State<AppState>,
    PageOf {
        chrome, record: r, ..
    }: PageOf<Rider>,
) -> Result<Response, WebError> {
    run(&state, chrome, &r).await
}

/// `POST /riders/{id}/matches`: run the rider's match again and save it (request, answer,
/// model version, time), then open the saved match.
pub async fn save_match(
    State(state): State<AppState>,
    PagePath(id): PagePath<RiderId>,
    PageForm { chrome, .. }: PageForm,
) -> Result<Response, WebError> {
    let r = find_rider(&state, &id, &chrome).await?;
    match riders::run_match(&state, &r.id, true).await {
        Ok(m) => {
            let saved = m.saved.ok_or_else(|| {
                WebError::api(
                    ApiError::internal("a saved match was not answered"),
                    &chrome,
                )
            })?;
            Ok(Redirect::to(&format!("/riders/{}/matches/{}", r.id, saved.id)).into_response())
        }
        // The needs cannot be matched now: the page says why, nothing was saved.
        Err(ServiceError::Invalid { .. }) => run(&state, chrome, &r).await,
        Err(e) => Err(WebError::api(e.into(), &chrome)),
    }
}

/// `GET /riders/{id}/matches/{match_id}`: a saved match as it was answered then.
pub async fn saved_match(
    State(state): State<AppState>,
    principal: MaybePrincipal,
    PagePath((id, match_id)): PagePath<(RiderId, SavedMatchId)>,
) -> Result<Response, WebError> {
    let chrome = Chrome::new(&principal, "riders");
    let r = find_rider(&state, &id, &chrome).await?;
    let m = match riders::saved_match(&state.db, &r.id, &match_id).await {
        Ok(m) => m,
        Err(ServiceError::NotFound(_)) => return Err(WebError::not_found("saved match", &chrome)),
        Err(e) => return Err(WebError::api(e.into(), &chrome)),
    };
    let unreadable = |e: ServiceError| WebError::api(e.into(), &chrome);
    let request: MatchRequest = serde_json::from_str(&m.request).map_err(|e| {
        unreadable(ServiceError::Internal(format!(
            "the saved match {} has a request that does not read: {e}",
            m.id
        )))
    })?;
    let answer = riders::saved_answer(&m).map_err(unreadable)?;
    let chrome = chrome.printable(
        &state,
        format!(
            "Saved match report for {}, saved on {} (UTC)",
            rider_name(&r),
            short_time(&m.created_at)
        ),
    );
    let saved = Saved {
        at: short_time(&m.created_at),
        model_version: m.model_version,
        id: m.id,
    };
    let (status, p) = page(chrome, &r, &request, Ok(answer), Some(saved));
    Ok((status, render(&p)).into_response())
}
