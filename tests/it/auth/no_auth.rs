//! `--no-auth`: everyone is an admin, every answer says so, and the service says loudly
//! on stderr that authentication is off.

use axum::body::Body;
use axum::http::Request;

use super::first_start_token;
use crate::api_helpers::TestApp;
use crate::service_helpers::{spawn_logged, stop, ServerAt};

#[tokio::test]
async fn without_auth_everyone_is_an_admin_and_every_answer_says_so() {
    let app = TestApp::new().without_auth().await;
    let horse = app.horse("Open", "Arabian", 400.0).await;
    let a = app
        .send_raw(
            Request::delete(format!("/api/v1/horses/{horse}"))
                .body(Body::empty())
                .expect("r"),
        )
        .await;
    assert_eq!(a.status, 204);
    assert_eq!(a.header("x-horseback-auth"), Some("off"));
    let a = app
        .send_raw(Request::get("/healthz").body(Body::empty()).expect("r"))
        .await;
    assert_eq!(a.header("x-horseback-auth"), Some("off"));
    let a = app
        .send_raw(Request::get("/login").body(Body::empty()).expect("r"))
        .await;
    assert!(a.text().contains("Authentication is off"));
}

#[test]
fn no_auth_says_loudly_that_it_is_on() {
    let dir = tempfile::tempdir().expect("dir");
    let db = dir.path().join("open.db");
    let (child, addr, err_path) = spawn_logged(&db, &["--no-auth", "--log", "warn"]);
    let server = ServerAt { addr };
    let r = server.call("GET", "/api/v1/horses", &[], b"");
    assert_eq!(r.0, 200);
    assert!(r
        .1
        .iter()
        .any(|(k, v)| k.eq_ignore_ascii_case("x-horseback-auth") && v == "off"));
    stop(child);
    let stderr = std::fs::read_to_string(&err_path).expect("stderr");
    assert!(stderr.contains("AUTHENTICATION IS OFF"), "{stderr}");
    assert!(
        first_start_token(&db).is_none() && !stderr.contains("admin-token"),
        "no token is made with auth off"
    );
}
