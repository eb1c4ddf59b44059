//! A centre's records of its trials: a trial left out of predictions or
//! deleted (API and trial page), with the recompute that follows.

use axum::body::Body;
use axum::http::{header, Method, Request, StatusCode};
use serde_json::{json, Value};

use super::api_helpers::TestApp;
use horseback::auth::Role;
use horseback::synth::SynthParams;

/// A horse with two processed trials (left and right, back sensors); its id and the trials'.
async fn horse_with_two_trials(app: &TestApp) -> (String, String, String) {
    let h = app.horse("Bella", "Arabian", 450.0).await;
    let mut p = SynthParams::new(7, "Arabian", 450.0);
    p.noise_n = 1.0;
    let a = app.upload_generated(&h, &p).await;
    let mut q = SynthParams::new(8, "Arabian", 450.0);
    q.noise_n = 1.0;
    q.side = horseback::ingest::Side::Right;
    let b = app.upload_generated(&h, &q).await;
    (h, a, b)
}

async fn prediction_trials(app: &TestApp, horse: &str) -> Vec<String> {
    let p = app.get(&format!("/api/v1/horses/{horse}/prediction")).await;
    assert_eq!(p.status, StatusCode::OK, "{}", p.text());
    p.json()["from_trials"]
        .as_array()
        .expect("from_trials")
        .iter()
        .map(|v| v.as_str().expect("an id").to_string())
        .collect()
}

#[tokio::test]
async fn a_trial_left_out_stops_counting_and_counts_again_when_taken_back() {
    let app = TestApp::new().await;
    let (h, a, b) = horse_with_two_trials(&app).await;
    let mut both = prediction_trials(&app, &h).await;
    both.sort();
    let mut want = vec![a.clone(), b.clone()];
    want.sort();
    assert_eq!(both, want, "both trials feed the prediction at first");

    let r = app
        .patch_json(&format!("/api/v1/trials/{a}"), &json!({"excluded": true}))
        .await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.text());
    assert_eq!(r.json()["excluded"], true);
    app.run_jobs().await;
    assert_eq!(prediction_trials(&app, &h).await, vec![b.clone()]);
    // Still listed, with its results.
    let t = app.get(&format!("/api/v1/trials/{a}")).await.json();
    assert_eq!(t["status"], "done");
    assert_eq!(t["excluded"], true);

    let r = app
        .patch_json(&format!("/api/v1/trials/{a}"), &json!({"excluded": false}))
        .await;
    assert_eq!(r.status, StatusCode::OK);
    app.run_jobs().await;
    let mut again = prediction_trials(&app, &h).await;
    again.sort();
    assert_eq!(again, want);
}

#[tokio::test]
async fn a_wrong_change_is_refused_naming_the_field_and_changes_nothing() {
    let app = TestApp::new().await;
    let (_, a, _) = horse_with_two_trials(&app).await;
    let before = app.fingerprint().await;
    for body in [
        json!({"excluded": "yes"}),
        json!({}),
        json!({"excluded": true, "status": "done"}),
    ] {
        let r = app.patch_json(&format!("/api/v1/trials/{a}"), &body).await;
        let p = r.problem(422);
        assert!(
            p.to_string().contains("excluded") || p.to_string().contains("status"),
            "{p}"
        );
    }
    let r = app
        .patch_json(
            "/api/v1/trials/0191d2a4-0000-7000-8000-000000000000",
            &json!({"excluded": true}),
        )
        .await;
    r.problem(404);
    assert_eq!(app.fingerprint().await, before);
}

#[tokio::test]
async fn only_an_admin_deletes_a_trial_and_the_prediction_follows() {
    let app = TestApp::new().await;
    let (h, a, b) = horse_with_two_trials(&app).await;
    for role in [Role::Viewer, Role::Editor] {
        let token = app.token(role).await;
        let r = app
            .send(
                Request::delete(format!("/api/v1/trials/{a}"))
                    .header(header::AUTHORIZATION, format!("Bearer {token}"))
                    .body(Body::empty())
                    .expect("request"),
            )
            .await;
        assert_eq!(r.status, StatusCode::FORBIDDEN, "{role}");
    }
    let viewer = app.token(Role::Viewer).await;
    let r = app
        .send(
            Request::patch(format!("/api/v1/trials/{a}"))
                .header(header::AUTHORIZATION, format!("Bearer {viewer}"))
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from(r#"{"excluded": true}"#))
                .expect("request"),
        )
        .await;
    assert_eq!(
        r.status,
        StatusCode::FORBIDDEN,
        "a viewer cannot leave a trial out"
    );
    assert_eq!(app.count("trials").await, 2);

    let r = app.delete(&format!("/api/v1/trials/{a}")).await;
    assert_eq!(r.status, StatusCode::NO_CONTENT, "{}", r.text());
    app.get(&format!("/api/v1/trials/{a}")).await.problem(404);
    assert_eq!(app.count("trials").await, 1);
    assert_eq!(app.count("trial_uploads").await, 1);
    app.run_jobs().await;
    assert_eq!(prediction_trials(&app, &h).await, vec![b]);
    app.delete(&format!("/api/v1/trials/{a}"))
        .await
        .problem(404);
}

/// A form post with the session's cookie and CSRF token.
async fn form(app: &TestApp, cookie: &str, uri: &str, body: String) -> super::api_helpers::Answer {
    app.send_raw(
        Request::builder()
            .method(Method::POST)
            .uri(uri)
            .header(header::COOKIE, cookie)
            .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
            .body(Body::from(body))
            .expect("request"),
    )
    .await
}

async fn page(app: &TestApp, cookie: &str, uri: &str) -> super::api_helpers::Answer {
    app.send_raw(
        Request::get(uri)
            .header(header::COOKIE, cookie)
            .body(Body::empty())
            .expect("request"),
    )
    .await
}

#[tokio::test]
async fn the_trial_page_leaves_a_trial_out_and_an_admin_deletes_it_after_asking() {
    let app = TestApp::new().await;
    let (h, a, _) = horse_with_two_trials(&app).await;
    let editor = app.login_cookie(Role::Editor).await;
    let html = page(&app, &editor.cookie, &format!("/trials/{a}"))
        .await
        .text();
    assert!(
        html.contains("Leave this trial out of predictions"),
        "{html}"
    );
    assert!(
        !html.contains("Delete this trial"),
        "only admins see the delete link"
    );

    // Without the session's CSRF token nothing changes.
    let r = form(
        &app,
        &editor.cookie,
        &format!("/trials/{a}/exclude"),
        "excluded=1".into(),
    )
    .await;
    assert_eq!(r.status, StatusCode::FORBIDDEN);
    let t: Value = app.get(&format!("/api/v1/trials/{a}")).await.json();
    assert_eq!(t["excluded"], false);

    let r = form(
        &app,
        &editor.cookie,
        &format!("/trials/{a}/exclude"),
        format!("csrf_token={}&excluded=1", editor.csrf),
    )
    .await;
    assert_eq!(r.status, StatusCode::SEE_OTHER, "{}", r.text());
    let html = page(&app, &editor.cookie, &format!("/trials/{a}"))
        .await
        .text();
    assert!(
        html.contains("left out") && html.contains("Use this trial again"),
        "{html}"
    );

    // An editor cannot delete; an admin is asked first, then it is gone.
    let r = form(
        &app,
        &editor.cookie,
        &format!("/trials/{a}/delete"),
        format!("csrf_token={}", editor.csrf),
    )
    .await;
    assert_eq!(r.status, StatusCode::FORBIDDEN);
    let admin = app.login_cookie(Role::Admin).await;
    let ask = page(&app, &admin.cookie, &format!("/trials/{a}/delete")).await;
    assert_eq!(ask.status, StatusCode::OK);
    assert!(ask.text().contains("cannot be undone"), "{}", ask.text());
    assert_eq!(app.count("trials").await, 2, "asking deletes nothing");
    let r = form(
        &app,
        &admin.cookie,
        &format!("/trials/{a}/delete"),
        format!("csrf_token={}", admin.csrf),
    )
    .await;
    assert_eq!(r.status, StatusCode::SEE_OTHER);
    assert_eq!(r.header("location"), Some(format!("/horses/{h}").as_str()));
    assert_eq!(app.count("trials").await, 1);
}
