//! `/help`, the glossary that every page links its terms to, and the HTML 404 page it also
//! draws (for a browser; the API and other clients get problem+json).

use axum::body::Body;
use axum::http::{header, Request, StatusCode};
use horseback::auth::Role;

use super::assert_page;
use crate::api_helpers::{horse_with_trial, TestApp};

#[tokio::test]
async fn the_help_page_explains_every_term_and_the_pages_link_to_it() {
    let app = TestApp::new().await;
    let (id, trial, _) = horse_with_trial(&app, "Bella").await;
    let help = app.get("/help").await;
    assert_page(
        &help,
        200,
        &[
            "Dynamic load factor (DLF)",
            "1.15 to 1.30",
            "1.0 would mean no extra force",
            "peak minus the lowest force",
            "Symmetry index (SI)",
            "Below 5 % counts as symmetric",
            "Ground reaction force (GRF)",
            "Measured and fitted on this horse",
            "From its breed and body mass, applied to its own trials",
            "No trial of its own yet",
            "Lower confidence",
            "fixed thresholds that are the same for every centre",
            "its thoroughbreds peaked at 1.16, its quarter horses at 1.22 and its paso fino at 1.30",
            "gentler than 7 of the 8 other horses here",
            "Fits, fits partly, does not fit",
            "a horse that misses a target by more than 5 % stays below 90 %",
            "the horse's factor times the rider's weight",
            "responds linearly to the load",
            "averages exactly the load's weight",
            "117.7 N",
            "pushes the rider up by more than their weight",
            "0 % would be sitting still",
            "The limit is a percentage of the horse's mass",
        ],
    );
    let html = help.text();
    for anchor in horseback::web::help::ANCHORS {
        assert!(
            html.contains(&format!("id=\"{anchor}\"")),
            "#{anchor} is missing"
        );
    }
    // The pages link their terms to anchors that exist.
    for uri in [
        "/horses".to_string(),
        format!("/horses/{id}"),
        format!("/trials/{trial}"),
    ] {
        let text = app.get(&uri).await.text();
        let links: Vec<&str> = text
            .split("href=\"/help#")
            .skip(1)
            .filter_map(|s| s.split('"').next())
            .collect();
        assert!(links.len() >= 3, "{uri} links {links:?}");
        for l in &links {
            assert!(
                horseback::web::help::ANCHORS.contains(l),
                "{uri} links to #{l}, which /help lacks"
            );
        }
        assert!(
            links.contains(&"dlf"),
            "{uri} does not explain the dynamic load factor"
        );
    }
    let horse = app.get(&format!("/horses/{id}")).await.text();
    for anchor in ["si", "weight-anchor", "range", "peak", "source-fitted"] {
        assert!(
            horse.contains(&format!("href=\"/help#{anchor}\""))
                || anchor == "source-fitted" && horse.contains("href=\"/help#source-"),
            "the horse page does not link #{anchor}"
        );
    }
    // A form hint in words.
    assert_page(
        &app.get("/horses/new").await,
        200,
        &["From 25 to 1,500 kg, usually 150 to 1,100 kg"],
    );
}

#[tokio::test]
async fn an_unknown_path_is_an_html_page_for_a_browser_and_a_problem_for_the_api() {
    let app = TestApp::new().await;
    let browser = |uri: &str| {
        Request::get(uri)
            .header(
                header::ACCEPT,
                "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8",
            )
            .body(Body::empty())
            .expect("request")
    };
    let a = app.send(browser("/no/such/page")).await;
    assert_page(
        &a,
        404,
        &[
            "Page not found",
            "There is no page at this address",
            "href=\"/help\"",
        ],
    );
    // The API answers problem+json, whatever the client accepts.
    app.send(browser("/api/v1/no-such-thing"))
        .await
        .problem(404);
    app.get("/api/v1/no-such-thing").await.problem(404);
    // A client that does not ask for HTML gets the problem too.
    app.get("/no/such/page").await.problem(404);
    let json = Request::get("/no/such/page")
        .header(header::ACCEPT, "application/json")
        .body(Body::empty())
        .expect("request");
    app.send(json).await.problem(404);
    // Anonymous browsers are sent to sign in first (an unmatched path needs a viewer).
    let a = app.send_raw(browser("/no/such/page")).await;
    assert_eq!(a.status, StatusCode::SEE_OTHER, "{}", a.text());
    assert!(a
        .header("location")
        .is_some_and(|l| l.starts_with("/login")));
    // A signed-in browser (a session cookie) sees the page.
    let session = app.login_cookie(Role::Viewer).await;
    let req = Request::get("/no/such/page")
        .header(header::ACCEPT, "text/html")
        .header(header::COOKIE, &session.cookie)
        .body(Body::empty())
        .expect("request");
    assert_page(&app.send(req).await, 404, &["Page not found", "Sign out"]);
}

/// The help says the demo horses' load factors are about 1.07 to 1.18, below the thesis's
/// measured 1.15 to 1.30, and why: the figure is the demo herd's own.
#[tokio::test]
async fn the_help_gives_the_demo_horses_load_factors_as_they_are() {
    let app = TestApp::demo().await;
    let help = app.get("/help").await.text();
    assert!(
        help.contains("1.15 to 1.30") && help.contains("about 1.07 to 1.18"),
        "{help}"
    );
    let horses = app.get("/api/v1/horses?limit=50").await.json();
    let dlf: Vec<f64> = horses["items"]
        .as_array()
        .expect("items")
        .iter()
        .filter_map(|h| h["summary"]["prediction"]["metrics"]["dynamic_load_factor"].as_f64())
        .collect();
    assert_eq!(dlf.len(), 7, "every demo horse has a prediction");
    let (low, high) = dlf
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
    // "About": the stated ends within 0.01 of the herd's, rounded to two decimals.
    assert!(
        (low - 1.07).abs() <= 0.015 && (high - 1.18).abs() <= 0.015,
        "the demo herd's load factors are {low:.3} to {high:.3}"
    );
}
