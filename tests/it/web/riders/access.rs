//! Every rider page and form: a viewer gets the refusal page on each, and each form checks
//! its CSRF token before it changes anything.

use horseback::auth::Role;
use serde_json::json;

use super::{api_rider, html, page, post, rider_rows};
use crate::api_helpers::TestApp;

#[tokio::test]
async fn a_viewer_gets_the_refusal_page_on_every_rider_page() {
    let app = TestApp::new().await;
    let id = api_rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let m = app
        .post_json(
            &format!("/api/v1/riders/{id}/matches?save=true"),
            &json!({}),
        )
        .await
        .json();
    let mid = m["id"].as_str().expect("id");
    let v = app.login_cookie(Role::Viewer).await;
    for uri in [
        "/riders".to_string(),
        "/riders/new".to_string(),
        format!("/riders/{id}"),
        format!("/riders/{id}/edit"),
        format!("/riders/{id}/match"),
        format!("/riders/{id}/matches/{mid}"),
        format!("/riders/{id}/delete"),
    ] {
        let text = html(
            &page(&app, &v, &uri).await,
            403,
            &["Not allowed", "needs the editor role"],
        );
        assert!(!text.contains("R. K."), "{uri} shows the rider");
    }
    for uri in [
        "/riders".to_string(),
        format!("/riders/{id}/edit"),
        format!("/riders/{id}/sessions"),
        format!("/riders/{id}/matches"),
    ] {
        html(
            &post(
                &app,
                &v,
                &uri,
                &[("csrf_token", &v.csrf), ("mass_kg", "50")],
            )
            .await,
            403,
            &["needs the editor role"],
        );
    }
    assert_eq!(rider_rows(&app).await, [1, 1, 0]);
    // The main navigation offers the riders to everyone.
    html(
        &page(&app, &v, "/horses").await,
        200,
        &[r#"<a href="/riders""#],
    );
}

#[tokio::test]
async fn every_rider_form_checks_its_csrf_token_before_it_changes_anything() {
    let app = TestApp::new().await;
    let horse = app.horse("Bella", "Quarter Horse", 500.0).await;
    let id = api_rider(&app, json!({"name": "R. K.", "mass_kg": 45})).await;
    let admin = app.login_cookie(Role::Admin).await;
    let before = (
        rider_rows(&app).await,
        app.get(&format!("/api/v1/riders/{id}")).await.text(),
    );
    let session = [
        ("horse_id", horse.as_str()),
        ("date", "2026-01-05"),
        ("minutes", "30"),
        ("outcome", "4"),
    ];
    let zeros = "0".repeat(64);
    for (uri, fields) in [
        ("/riders".to_string(), vec![("mass_kg", "50")]),
        (format!("/riders/{id}/edit"), vec![("mass_kg", "50")]),
        (format!("/riders/{id}/sessions"), session.to_vec()),
        (format!("/riders/{id}/matches"), vec![]),
        (format!("/riders/{id}/delete"), vec![]),
    ] {
        for token in [None, Some(""), Some(zeros.as_str())] {
            let mut pairs = fields.clone();
            if let Some(t) = token {
                pairs.push(("csrf_token", t));
            }
            let a = post(&app, &admin, &uri, &pairs).await;
            assert_eq!(a.status, 403, "{uri} with {token:?}: {}", a.text());
            let now = (
                rider_rows(&app).await,
                app.get(&format!("/api/v1/riders/{id}")).await.text(),
            );
            assert_eq!(now, before, "{uri} with {token:?}");
        }
    }
    // With the token each works.
    let mut pairs = session.to_vec();
    pairs.push(("csrf_token", &admin.csrf));
    assert_eq!(
        post(&app, &admin, &format!("/riders/{id}/sessions"), &pairs)
            .await
            .status,
        303
    );
    assert_eq!(rider_rows(&app).await, [1, 0, 1]);
}
