//! Server-rendered output for people: the web pages for centre
//! staff: horses, a horse, upload with job progress, a trial, match and breeds,
//! riders, horses compared side by side,
//! and the glossary they link their terms to ([`help`], which also draws the HTML 404).
//!
//! The pages call the same use cases ([`crate::service`]) as the JSON API: nothing here decides anything the API would decide differently.
//! Templates live in `templates/` and are checked at compile time by askama, which
//! escapes every value; the only unescaped markup is none (plots are the API's own SVG
//! endpoints, shown with `<img>`). Every POST form carries the session's CSRF token
//! ([`crate::auth::CSRF_FIELD`]) and its handler calls [`crate::auth::check_csrf`] before
//! it changes anything. The pages work with JavaScript off; `progress.js` only makes job
//! progress live (without it the progress page reloads itself).
//!
//! [`routes`] is merged into [`crate::router::app`], so the pages run behind the same
//! middleware stack as the API. The sign-in and sign-out pages are [`login`].

pub mod breeds;
pub mod compare;
mod form;
pub mod help;
pub mod horse;
pub mod horse_form;
pub mod horses;
pub mod job;
pub mod login;
mod match_answer;
pub mod matching;
mod page;
pub mod rider;
pub mod rider_form;
pub mod rider_match;
pub mod riders;
pub mod samples;
pub mod trial;
pub mod upload;
pub mod view;
pub mod words;

pub use page::{PageChrome, PageOf, PagePath};

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post, MethodRouter};
use axum::Router;

use crate::app::AppState;
use crate::domain::HorseId;
use crate::http::ApiError;
use view::Chrome;

/// The caller, when someone is signed in (the authentication layer puts it there).
pub type MaybePrincipal = Option<axum::Extension<crate::auth::Principal>>;

/// The most horses and trials a page lists (the API's largest page).
pub const PAGE_LIMIT: u32 = 500;

/// Whether the caller has at least `role` (no caller: access control is off, everyone may).
pub(crate) fn may(principal: &MaybePrincipal, role: crate::auth::Role) -> bool {
    principal
        .as_ref()
        .is_none_or(|axum::Extension(p)| p.role >= role)
}

/// A result on a page: its error (a database's, a use case's, anything that is an
/// [`ApiError`]) shown as the page's error, in the page's chrome:
/// `crate::service::horses::find(..).await.on_page(&chrome)?`.
pub(crate) trait OnPage<T> {
    fn on_page(self, chrome: &Chrome) -> Result<T, WebError>;
}

impl<T, E: Into<ApiError>> OnPage<T> for Result<T, E> {
    fn on_page(self, chrome: &Chrome) -> Result<T, WebError> {
        self.map_err(|e| WebError::api(e.into(), chrome))
    }
}

pub(crate) async fn find_horse(
    state: &AppState,
    id: &HorseId,
    chrome: &Chrome,
) -> Result<crate::service::horses::Horse, WebError> {
    crate::service::horses::find(&state.db, id)
        .await
        .on_page(chrome)?
        .ok_or_else(|| WebError::not_found("horse", chrome))
}

/// The embedded stylesheet (one small file, no CDN).
pub const STYLE_CSS: &str = include_str!("static/style.css");
/// The only script: follows jobs for the progress view and the horse page.
pub const PROGRESS_JS: &str = include_str!("static/progress.js");

/// Every page's route with its handlers: [`routes`] composes them, and the tests that
/// must cover every route (a session's write without its CSRF token, of each body type)
/// list them from here. Paths do not clash with `/api/v1`, `/docs`, `/openapi.json` or the
/// operations endpoints.
pub fn page_routes() -> Vec<(&'static str, MethodRouter<AppState>)> {
    let mut pages = login::page_routes();
    pages.extend([
        ("/", get(|| async { Redirect::to("/horses") })),
        (
            "/horses",
            get(horses::horses).post(horse_form::create_horse),
        ),
        ("/horses/new", get(horse_form::new_horse)),
        ("/horses/{id}", get(horse::horse)),
        (
            "/horses/{id}/edit",
            get(horse_form::edit_horse).post(horse_form::update_horse),
        ),
        (
            "/horses/{id}/upload",
            get(upload::upload_form).post(upload::upload),
        ),
        (
            "/horses/{id}/upload-phone",
            get(upload::phone_form).post(upload::upload_phone),
        ),
        ("/trials/{id}", get(trial::trial)),
        ("/trials/{id}/exclude", post(trial::exclude)),
        (
            "/trials/{id}/delete",
            get(trial::delete_confirm).post(trial::delete),
        ),
        ("/jobs/{id}", get(job::job)),
        ("/match", get(matching::matching)),
        ("/compare", get(compare::compare)),
        ("/breeds", get(breeds::breeds)),
        (
            "/riders",
            get(riders::riders).post(rider_form::create_rider),
        ),
        ("/riders/new", get(rider_form::new_rider)),
        ("/riders/{id}", get(rider::rider)),
        (
            "/riders/{id}/edit",
            get(rider_form::edit_rider).post(rider_form::update_rider),
        ),
        ("/riders/{id}/match", get(rider_match::rider_match)),
        ("/riders/{id}/matches", post(rider_match::save_match)),
        (
            "/riders/{id}/matches/{match_id}",
            get(rider_match::saved_match),
        ),
        ("/riders/{id}/sessions", post(rider::record_session)),
        (
            "/riders/{id}/delete",
            get(rider::confirm_delete).post(rider::delete_rider),
        ),
        ("/help", get(help::help)),
        ("/samples/lab-trial.csv", get(samples::lab_trial)),
        (
            "/samples/phone-recording.csv",
            get(samples::phone_recording),
        ),
        (
            "/static/style.css",
            get(|| async { asset(STYLE_CSS, "text/css; charset=utf-8") }),
        ),
        (
            "/static/progress.js",
            get(|| async { asset(PROGRESS_JS, "text/javascript; charset=utf-8") }),
        ),
    ]);
    pages
}

/// Every page's route ([`page_routes`]).
pub fn routes() -> Router<AppState> {
    page_routes()
        .into_iter()
        .fold(Router::new(), |router, (path, handlers)| {
            router.route(path, handlers)
        })
}

fn asset(body: &'static str, content_type: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, HeaderValue::from_static(content_type)),
            (
                header::CACHE_CONTROL,
                HeaderValue::from_static("max-age=300"),
            ),
        ],
        body,
    )
        .into_response()
}

/// A page that could not be shown: answered as an HTML page with its status, never as
/// JSON. The cause of a 5xx is logged by the middleware (as for the API), never shown.
#[derive(Debug)]
pub struct WebError {
    pub status: StatusCode,
    pub message: String,
    pub chrome: Box<view::Chrome>,
    cause: Option<String>,
}

impl WebError {
    pub fn new(status: StatusCode, message: impl Into<String>, chrome: &view::Chrome) -> Self {
        WebError {
            status,
            message: message.into(),
            chrome: Box::new(chrome.clone()),
            cause: None,
        }
    }

    /// From an API error: its status and detail (a 5xx keeps its cause out of the page).
    pub fn api(e: ApiError, chrome: &view::Chrome) -> Self {
        WebError {
            status: e.status,
            message: e.detail,
            chrome: Box::new(chrome.clone()),
            cause: e.cause,
        }
    }

    pub fn not_found(what: &str, chrome: &view::Chrome) -> Self {
        WebError::new(
            StatusCode::NOT_FOUND,
            format!("There is no {what} at this address. It may have been deleted."),
            chrome,
        )
    }

    /// 403 for a form whose CSRF token does not match the session's.
    pub fn csrf(e: crate::auth::CsrfError, chrome: &view::Chrome) -> Self {
        let mut message = e.to_string();
        if let Some(first) = message.get(0..1) {
            message = first.to_uppercase() + &message[1..];
        }
        WebError::new(StatusCode::FORBIDDEN, message + ".", chrome)
    }
}

impl IntoResponse for WebError {
    fn into_response(self) -> Response {
        let page = view::ErrorPage {
            title: match self.status {
                StatusCode::NOT_FOUND => "Page not found".to_string(),
                s => s.canonical_reason().unwrap_or("Error").to_string(),
            },
            message: if self.status.is_server_error()
                && self.status != StatusCode::SERVICE_UNAVAILABLE
            {
                "Something went wrong on the server. It has been logged; try again, and if it happens again tell whoever runs horseback.".to_string()
            } else {
                self.message
            },
            chrome: *self.chrome,
        };
        let mut response = (self.status, render(&page)).into_response();
        if let Some(cause) = self.cause {
            response
                .extensions_mut()
                .insert(crate::http::error::InternalCause(cause));
        }
        response
    }
}

/// Render a template to an HTML response (a template error is a logged 500 page).
pub fn render<T: askama::Template>(t: &T) -> Response {
    match t.render() {
        Ok(html) => Html(html).into_response(),
        Err(e) => {
            let mut r = (
                StatusCode::INTERNAL_SERVER_ERROR,
                Html("<!doctype html><title>Error</title><p>The page could not be drawn. It has been logged.</p>".to_string()),
            )
                .into_response();
            r.extensions_mut()
                .insert(crate::http::error::InternalCause(format!("template: {e}")));
            r
        }
    }
}
