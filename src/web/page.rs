//! What every page handler starts from, read from the request before the handler runs:
//! the caller and the page's chrome ([`PageChrome`]), the typed ids of its path
//! ([`PagePath`]), and the horse or rider the path names ([`PageOf`]), each a page's 404
//! when the id names nothing.

use std::future::Future;

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::Extensions;

use super::view::Chrome;
use super::{MaybePrincipal, OnPage, WebError};
use crate::app::AppState;
use crate::domain::{HorseId, RecordId, RiderId};
use crate::http::extract::{path_params, PathIds};
use crate::http::ApiError;
use crate::service::horses::Horse;
use crate::service::riders::Rider;
use crate::service::ServiceError;

/// The caller the authentication layer put in the request, if anyone is signed in.
pub(super) fn principal_of(extensions: &Extensions) -> MaybePrincipal {
    extensions
        .get::<crate::auth::Principal>()
        .cloned()
        .map(axum::Extension)
}

/// The navigation entry a page's path belongs to.
pub(super) fn nav_of(path: &str) -> &'static str {
    let top = path.trim_start_matches('/').split('/').next().unwrap_or("");
    match top {
        "riders" => "riders",
        "match" => "match",
        "breeds" => "breeds",
        _ => "horses",
    }
}

/// A page's caller and its chrome, with the navigation entry its path belongs to.
pub struct PageChrome {
    pub principal: MaybePrincipal,
    pub chrome: Chrome,
}

impl PageChrome {
    fn of(parts: &Parts) -> PageChrome {
        let principal = principal_of(&parts.extensions);
        let mut chrome = Chrome::new(&principal, nav_of(parts.uri.path()));
        chrome.notice = parts.uri.query().and_then(notice_of);
        PageChrome { principal, chrome }
    }
}

/// Where a form sends the browser once it has saved: the record's page with `?saved=…`,
/// which the page confirms in words (`?saved=horse-added`).
pub(super) fn saved_at(path: &str, what: &str) -> String {
    format!("{path}?saved={what}")
}

/// The confirmation a page shows for the `saved` parameter of its query: one of a fixed
/// few, never the parameter's own text.
fn notice_of(query: &str) -> Option<&'static str> {
    let saved = query
        .split('&')
        .find_map(|pair| pair.strip_prefix("saved="))?;
    match saved {
        "horse-added" => Some("The horse is saved. Upload a trial or a phone recording next."),
        "horse-changed" => Some("The changes to the horse are saved."),
        "rider-added" => Some("The rider is saved. Find the horses for them with “Match”."),
        "rider-changed" => Some("The changes to the rider are saved."),
        _ => None,
    }
}

impl<S: Send + Sync> FromRequestParts<S> for PageChrome {
    type Rejection = std::convert::Infallible;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, Self::Rejection> {
        Ok(PageChrome::of(parts))
    }
}

/// The typed ids of a page's path (`PagePath(id): PagePath<HorseId>`); a parameter that is
/// not a UUID is the same 404 page as an id that names nothing.
#[derive(Debug, Clone, Copy)]
pub struct PagePath<T>(pub T);

impl<S: Send + Sync, T: PathIds> FromRequestParts<S> for PagePath<T> {
    type Rejection = WebError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, WebError> {
        let chrome = Chrome::new(&principal_of(&parts.extensions), "");
        let params = path_params(parts).await.on_page(&chrome)?;
        T::from_params(&params)
            .map(PagePath)
            .map_err(|e| WebError::not_found(e.what, &chrome))
    }
}

/// A record a page's path names, found through the service.
pub trait PageRecord: Sized {
    type Id: RecordId + Send;
    fn find(
        state: &AppState,
        id: Self::Id,
    ) -> impl Future<Output = Result<Option<Self>, ApiError>> + Send;
}

impl PageRecord for Horse {
    type Id = HorseId;
    async fn find(state: &AppState, id: HorseId) -> Result<Option<Horse>, ApiError> {
        Ok(crate::service::horses::find(&state.db, &id).await?)
    }
}

impl PageRecord for Rider {
    type Id = RiderId;
    async fn find(state: &AppState, id: RiderId) -> Result<Option<Rider>, ApiError> {
        match crate::service::riders::find(&state.db, &id).await {
            Ok(r) => Ok(Some(r)),
            Err(ServiceError::NotFound(_)) => Ok(None),
            Err(e) => Err(e.into()),
        }
    }
}

/// The horse or rider a page's path names, with the page's caller and chrome
/// (`PageOf { chrome, record, .. }: PageOf<Horse>`): a page that shows or offers to change
/// one record starts from it. An id that names nothing is the 404 page.
pub struct PageOf<T> {
    pub principal: MaybePrincipal,
    pub chrome: Chrome,
    pub record: T,
}

impl<T: PageRecord> FromRequestParts<AppState> for PageOf<T> {
    type Rejection = WebError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, WebError> {
        let PageChrome { principal, chrome } = PageChrome::of(parts);
        let params = path_params(parts).await.on_page(&chrome)?;
        let id = T::Id::from_params(&params).map_err(|e| WebError::not_found(e.what, &chrome))?;
        let record = T::find(state, id)
            .await
            .on_page(&chrome)?
            .ok_or_else(|| WebError::not_found(<T::Id as RecordId>::WHAT, &chrome))?;
        Ok(PageOf {
            principal,
            chrome,
            record,
        })
    }
}
