//! A database server that cannot be reached, on either backend's URL.

use std::time::Duration;

use horseback::jobs::{Queue, QueueConfig};
use serde_json::json;

use crate::api_helpers::TestApp;

/// A database server that cannot be reached: every request that needs it answers 503 with
/// Retry-After (not 500), and `/readyz` fails, on either backend's URL.
#[tokio::test]
async fn an_unreachable_database_server_answers_503_with_retry_after() {
    let app = TestApp::new().await;
    // Nothing listens on a port just freed.
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("a free port");
        l.local_addr().expect("addr").port()
    };
    sqlx::any::install_default_drivers();
    let pool = sqlx::any::AnyPoolOptions::new()
        .max_connections(2)
        .acquire_timeout(Duration::from_secs(2))
        .connect_lazy(&format!(
            "postgres://horseback:x@127.0.0.1:{port}/horseback"
        ))
        .expect("a lazy pool");
    let state = horseback::app::AppState::with_auth(
        pool,
        Queue::new(QueueConfig::default()),
        horseback::app::ApiConfig::default(),
        horseback::auth::AuthConfig::default(),
    );
    let down = TestApp {
        router: horseback::router::app(state.clone()),
        state,
        dir: tempfile::tempdir().expect("temp dir"),
        admin_token: app.admin_token.clone(),
    };
    for a in [
        down.get("/api/v1/horses").await,
        down.post_json(
            "/api/v1/horses",
            &json!({"name": "New", "breed": "Arabian", "mass_kg": 450}),
        )
        .await,
        down.get("/readyz").await,
    ] {
        let p = a.problem(503);
        assert!(
            a.header("retry-after").is_some(),
            "Retry-After: {}",
            a.text()
        );
        assert!(p["detail"].as_str().is_some(), "{p}");
    }
}
