//! CSRF on every session write: every route that can change state (the OpenAPI
//! document's operations other than `GET`, and every page route, with every method that
//! writes), sent by a signed-in session without its CSRF token, in each body type a
//! browser or a script can send, is refused with 403 and changes nothing; and a page's
//! form (urlencoded, and an upload's multipart) without its token, or from a viewer's
//! session, is refused and changes nothing.

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use horseback::auth::{Principal, Role};
use serde_json::json;

use super::with_cookie;
use crate::api_helpers::{multipart, openapi_json, synth_csv, TestApp};

/// The bodies a write can come with: (content type, body).
fn bodies() -> Vec<(Option<String>, Vec<u8>)> {
    let csv = synth_csv(3, "Arabian", 450.0).into_bytes();
    let (form_type, form) = multipart("walk.csv", "text/csv", &csv, &[("side", "left")]);
    vec![
        (None, Vec::new()),
        (
            Some("application/x-www-form-urlencoded".into()),
            b"name=Forged&breed=Arabian&mass_kg=400&minutes=30".to_vec(),
        ),
        (Some(form_type), form),
        (
            Some("application/json".into()),
            json!({"name": "Forged", "breed": "Arabian", "mass_kg": 400, "role": "admin"})
                .to_string()
                .into_bytes(),
        ),
        (Some("text/plain".into()), b"name=Forged".to_vec()),
    ]
}

/// Every (method, route pattern) that may write: from the OpenAPI document and the page
/// routes, so that a route added later is covered without editing this test.
fn writing_routes() -> Vec<(Method, String)> {
    let mut out = Vec::new();
    let paths = openapi_json()["paths"].as_object().expect("paths");
    for (path, item) in paths {
        for method in ["post", "put", "patch", "delete"] {
            if item.get(method).is_some() {
                out.push((
                    method.to_uppercase().parse().expect("a method"),
                    path.clone(),
                ));
            }
        }
    }
    for (path, _) in horseback::web::page_routes() {
        for m in [Method::POST, Method::PUT, Method::PATCH, Method::DELETE] {
            out.push((m, path.to_string()));
        }
    }
    out
}

#[tokio::test]
async fn a_session_write_without_its_csrf_token_is_refused_on_every_route_and_body_type() {
    let app = TestApp::new().await;
    let horse = app.horse("Target", "Arabian", 450.0).await;
    let trial = app
        .upload_trial(
            &horse,
            "?side=left",
            "text/csv",
            synth_csv(4, "Arabian", 450.0).into_bytes(),
        )
        .await;
    assert_eq!(trial.status, StatusCode::ACCEPTED, "{}", trial.text());
    let trial = trial.json();
    let (trial_id, job_id) = (
        trial["trial_id"].as_str().expect("trial").to_string(),
        trial["job_id"].as_str().expect("job").to_string(),
    );
    let rider = app
        .post_json("/api/v1/riders", &json!({"name": "R", "mass_kg": 60}))
        .await
        .json()["id"]
        .as_str()
        .expect("rider")
        .to_string();
    let token_id: String = sqlx::query_scalar("SELECT id FROM tokens ORDER BY id LIMIT 1")
        .fetch_one(&app.state.db)
        .await
        .expect("a token");
    let session = app.login_cookie(Role::Admin).await;
    let before = app.fingerprint().await;

    let routes = writing_routes();
    assert!(routes
        .iter()
        .any(|(m, r)| *m == Method::POST && r == "/logout"));
    assert!(routes
        .iter()
        .any(|(m, r)| *m == Method::DELETE && r == "/api/v1/horses/{id}"));
    let mut sent = 0;
    for (method, route) in &routes {
        // Public routes change nothing a session owns (`/login` starts a session, and
        // checks the Origin instead; `/static/…` only answers GET).
        let access = horseback::auth::rules::required(method, Some(route), &Default::default());
        if access == horseback::auth::rules::Access::Public {
            continue;
        }
        let id = if route.contains("/trials/") {
            &trial_id
        } else if route.contains("/jobs/") {
            &job_id
        } else if route.contains("/riders/") {
            &rider
        } else if route.contains("/tokens/") {
            &token_id
        } else {
            &horse
        };
        let uri = route
            .replace("{id}", id)
            .replace("{match_id}", &uuid::Uuid::now_v7().to_string());
        for (content_type, body) in bodies() {
            let mut req = Request::builder()
                .method(method.clone())
                .uri(&uri)
                .header(header::COOKIE, &session.cookie);
            if let Some(ct) = &content_type {
                req = req.header(header::CONTENT_TYPE, ct);
            }
            let a = app
                .send_raw(req.body(Body::from(body)).expect("request"))
                .await;
            assert_eq!(
                a.status,
                StatusCode::FORBIDDEN,
                "{method} {route} as {content_type:?} without the CSRF token: {}",
                a.text()
            );
            sent += 1;
        }
    }
    assert!(sent > 200, "{sent} writes sent");
    assert_eq!(
        app.fingerprint().await,
        before,
        "a refused write changed the database"
    );
    let still = app
        .send_raw(
            Request::get("/api/v1/horses")
                .header(header::COOKIE, &session.cookie)
                .body(Body::empty())
                .expect("request"),
        )
        .await;
    assert_eq!(still.status, StatusCode::OK, "the session still signs in");
}

#[tokio::test]
async fn a_web_form_without_its_csrf_token_is_refused_and_changes_nothing() {
    let app = TestApp::new().await;
    let s = app.login_cookie(Role::Editor).await;
    let post = |uri: &str, content_type: &str, body: Vec<u8>| {
        let req = Request::post(uri).header(header::CONTENT_TYPE, content_type);
        with_cookie(&app, req, &s.cookie, Body::from(body))
    };
    let form = "application/x-www-form-urlencoded";
    let fields = "name=Web&breed=Arabian&mass_kg=400";
    let before = app.fingerprint().await;
    for body in [
        fields.to_string(),
        format!("{fields}&csrf_token="),
        format!("{fields}&csrf_token={}", "0".repeat(64)),
    ] {
        let a = post("/horses", form, body.clone().into_bytes()).await;
        assert_eq!(a.status, 403, "{body}: {}", a.text());
        assert_eq!(app.fingerprint().await, before, "{body}");
    }
    let a = post(
        "/horses",
        form,
        format!("{fields}&csrf_token={}", s.csrf).into_bytes(),
    )
    .await;
    assert!(a.status.as_u16() < 400, "{} {}", a.status, a.text());
    assert_eq!(app.count("horses").await, 1);
    // An upload form (multipart, checked by the page's handler) without the token.
    let horse: String = sqlx::query_scalar("SELECT id FROM horses")
        .fetch_one(&app.state.db)
        .await
        .expect("the horse");
    let before = app.fingerprint().await;
    let csv = synth_csv(3, "Arabian", 400.0);
    let (ct, body) =
        crate::api_helpers::multipart("t.csv", "text/csv", csv.as_bytes(), &[("side", "left")]);
    let a = post(&format!("/horses/{horse}/upload"), &ct, body).await;
    assert_eq!(a.status, 403, "{}", a.text());
    assert_eq!(app.fingerprint().await, before);
    // A viewer's session may not post the editor's form at all.
    let v = app.login_cookie(Role::Viewer).await;
    let a = with_cookie(
        &app,
        Request::post("/horses").header(header::CONTENT_TYPE, form),
        &v.cookie,
        Body::from(format!("{fields}&csrf_token={}", v.csrf)),
    )
    .await;
    assert_eq!(a.status, 403);
    assert!(a.text().contains("needs the editor role"), "{}", a.text());
}

#[test]
fn the_csrf_check_is_the_auth_seams() {
    let p = Principal {
        name: "x".into(),
        role: Role::Editor,
        csrf: Some("t".into()),
    };
    assert!(horseback::auth::check_csrf(Some(&p), Some("t")).is_ok());
    assert!(horseback::auth::check_csrf(Some(&p), Some("u")).is_err());
    assert!(horseback::auth::check_csrf(Some(&p), None).is_err());
}
