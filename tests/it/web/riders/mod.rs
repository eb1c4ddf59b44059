//! The rider pages: the list, the form to add and edit a rider with the match form's
//! needs, the rider's page with their saved matches and sessions and the form to record
//! one, today's match with its save button, a saved match as it was, and the admin's
//! delete; who may see them; the CSRF check of every form. The helpers here (a signed-in
//! session's form posts, the rider tables' rows, a rider made through the API) and the
//! page helpers of `web/mod.rs` serve the files of this folder.

mod access;
mod form;
mod matches;
mod page;

use axum::body::Body;
use axum::http::{header, Method, Request};
use serde_json::Value;

use super::{html, page};
use crate::api_helpers::{Answer, TestApp, WebSession};

/// `application/x-www-form-urlencoded`: every byte but letters and digits escaped.
fn encoded(pairs: &[(&str, &str)]) -> String {
    let esc = |s: &str| -> String {
        s.bytes()
            .map(|b| {
                if b.is_ascii_alphanumeric() {
                    char::from(b).to_string()
                } else {
                    format!("%{b:02X}")
                }
            })
            .collect()
    };
    let parts: Vec<String> = pairs
        .iter()
        .map(|(k, v)| format!("{}={}", esc(k), esc(v)))
        .collect();
    parts.join("&")
}

/// A page or a form post in a signed-in session.
async fn as_session(
    app: &TestApp,
    s: &WebSession,
    method: Method,
    uri: &str,
    form: Option<&[(&str, &str)]>,
) -> Answer {
    let mut req = Request::builder()
        .method(method)
        .uri(uri)
        .header(header::COOKIE, &s.cookie)
        .header(header::ACCEPT, "text/html");
    let body = match form {
        Some(pairs) => {
            req = req.header(header::CONTENT_TYPE, "application/x-www-form-urlencoded");
            Body::from(encoded(pairs))
        }
        None => Body::empty(),
    };
    app.send(req.body(body).expect("request")).await
}

async fn post(app: &TestApp, s: &WebSession, uri: &str, pairs: &[(&str, &str)]) -> Answer {
    as_session(app, s, Method::POST, uri, Some(pairs)).await
}

fn location(a: &Answer) -> String {
    assert_eq!(a.status.as_u16(), 303, "{}", a.text());
    a.header("location").expect("a redirect").to_string()
}

async fn rider_rows(app: &TestApp) -> [i64; 3] {
    [
        app.count("riders").await,
        app.count("saved_matches").await,
        app.count("rider_sessions").await,
    ]
}

async fn api_rider(app: &TestApp, body: Value) -> String {
    let a = app.post_json("/api/v1/riders", &body).await;
    assert_eq!(a.status, 201, "{}", a.text());
    a.json()["id"].as_str().expect("id").to_string()
}
