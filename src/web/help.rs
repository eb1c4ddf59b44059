//! The glossary page (`/help`) that every term on the other pages links to, and the HTML
//! "page not found" answered to browsers on paths that match no route.
//!
//! The glossary's anchors are [`ANCHORS`]: a page links a term with
//! [`super::view::Item::help`] (or `/help#<anchor>` in a template), and the page tests check
//! that every anchor linked from a page exists here.

use askama::Template;
use axum::extract::Request;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Extension;

use super::view::Chrome;
use super::{render, WebError};
use crate::auth::Principal;

/// Every anchor of the glossary, in page order.
pub const ANCHORS: &[&str] = &[
    "back-force",
    "stride",
    "weight-anchor",
    "peak",
    "range",
    "dlf",
    "grf",
    "si",
    "soundness",
    "sources",
    "source-fitted",
    "source-phone",
    "source-breed-mass",
    "source-template",
    "uncertainty",
    "bands",
    "verdict",
    "linear-rider",
    "above-weight",
    "load-limit",
    "back-model",
    "fit",
    "sensor-gain",
    "model",
    "model-version",
    "outcome",
    "saved-match",
    "history",
    "feedback",
    "compare",
];

#[derive(Template)]
#[template(path = "help.html")]
pub struct HelpPage {
    pub chrome: Chrome,
    /// The sound limit of the symmetry index, %.
    pub sound_si_pct: f64,
    /// The reference load's weight, N (12 kg × g).
    pub reference_weight_n: String,
    /// This build's [`crate::model::MODEL_VERSION`], the glossary's example of one.
    pub model_version: &'static str,
}

/// `/help`: what the words and numbers on the pages mean.
pub async fn help(principal: Option<Extension<Principal>>) -> Response {
    let g = crate::plot::STANDARD_GRAVITY_M_S2;
    render(&HelpPage {
        chrome: Chrome::new(&principal, "help"),
        sound_si_pct: crate::model::prediction::SOUND_SI_PCT,
        reference_weight_n: format!("{:.1}", 12.0 * g),
        model_version: crate::model::MODEL_VERSION,
    })
}

/// Whether a request comes from a browser that asked for a page: `Accept` names
/// `text/html` (browsers send it for navigations; API clients and `curl` do not).
fn wants_html(req: &Request) -> bool {
    req.headers()
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|m| {
            m.split(';')
                .next()
                .is_some_and(|t| t.trim().eq_ignore_ascii_case("text/html"))
        })
}

/// The router's fallback: a path that matches no route. A browser gets an HTML page that
/// says so in words; the API (`/api/…`) and every other client get the bare 404, which
/// [`crate::http::layers::problem_json`] answers as problem+json.
///
/// The authentication layer runs first (an unmatched path needs a viewer, see
/// [`crate::auth::rules`]), so an anonymous browser is sent to sign in before it sees this.
pub async fn not_found(principal: Option<Extension<Principal>>, req: Request) -> Response {
    let path = req.uri().path();
    let api = path == "/api" || path.starts_with("/api/");
    if api || !wants_html(&req) {
        return StatusCode::NOT_FOUND.into_response();
    }
    let chrome = Chrome::new(&principal, "");
    WebError::new(
        StatusCode::NOT_FOUND,
        "There is no page at this address. It may have been mistyped, or what it showed may have been deleted.",
        &chrome,
    )
    .into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_anchor_is_an_id_of_the_page_once() {
        let html = HelpPage {
            chrome: Chrome::default(),
            sound_si_pct: 5.0,
            reference_weight_n: "117.7".into(),
            model_version: "horseback-model/9+9.9.9",
        }
        .render()
        .expect("the help page renders");
        for a in ANCHORS {
            assert_eq!(
                html.matches(&format!("id=\"{a}\"")).count(),
                1,
                "#{a} on the help page"
            );
        }
        assert!(
            html.contains("horseback-model/9+9.9.9"),
            "the model version's entry names this build's version"
        );
    }

    #[test]
    fn a_browser_navigation_wants_html_and_an_api_client_does_not() {
        let req = |accept: Option<&str>| {
            let mut b = Request::get("/nowhere");
            if let Some(a) = accept {
                b = b.header(header::ACCEPT, a);
            }
            b.body(axum::body::Body::empty()).expect("a request")
        };
        assert!(wants_html(&req(Some(
            "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"
        ))));
        assert!(!wants_html(&req(Some("application/json"))));
        assert!(!wants_html(&req(Some("*/*"))));
        assert!(!wants_html(&req(None)));
    }
}
