//! A full disk and a read-only database: writes answer 503 problem+json with
//! `Retry-After`, reads keep working, and nothing accepted is lost (a job that hits the
//! full disk goes back to the queue and finishes once there is space).
//!
//! The disk is "full" through `PRAGMA max_page_count` (SQLite answers `SQLITE_FULL` when a
//! write needs a page past it) and read-only through `PRAGMA query_only` (`SQLITE_READONLY`),
//! both set on every connection of the service's pool.

use std::time::Duration;

use axum::http::Method;
use horseback::jobs::QueueConfig;
use serde_json::json;
use sqlx::SqlitePool;

use super::api_helpers::{synth_csv, Answer, TestApp};

/// Run `sql` on every connection the pool can hold (all acquired at once, so each is a
/// different one), as a pool-wide per-connection setting.
async fn on_every_connection(pool: &SqlitePool, sql: &str) {
    let mut held = Vec::new();
    for _ in 0..pool.options().get_max_connections() {
        held.push(pool.acquire().await.expect("a connection"));
    }
    for conn in &mut held {
        sqlx::query(sql).execute(&mut **conn).await.expect(sql);
    }
}

fn assert_unavailable(a: &Answer, what: &str) {
    let p = a.problem(503);
    assert_eq!(
        p["type"], "urn:horseback:problem:unavailable",
        "{what}: {p}"
    );
    let retry: u64 = a
        .header("retry-after")
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{what}: a 503 without Retry-After"));
    assert!(retry > 0, "{what}");
    assert!(
        p["detail"]
            .as_str()
            .is_some_and(|d| d.contains("nothing was stored")),
        "{what}: {p}"
    );
}

async fn upload(app: &TestApp, horse: &str, seed: u64) -> Answer {
    app.body(
        Method::POST,
        &format!("/api/v1/horses/{horse}/trials"),
        "text/csv",
        synth_csv(seed, "Quarter Horse", 500.0).into_bytes(),
    )
    .await
}

fn quick_retries() -> QueueConfig {
    QueueConfig {
        retry_backoff: Duration::ZERO,
        max_backoff: Duration::ZERO,
        ..QueueConfig::default()
    }
}

#[tokio::test]
async fn a_full_disk_refuses_writes_with_503_keeps_reads_and_loses_nothing_accepted() {
    let app = TestApp::with_queue(quick_retries()).await;
    let db = app.state.db.clone();
    let horse = app.horse("Full", "Quarter Horse", 500.0).await;
    let first = upload(&app, &horse, 901).await;
    assert_eq!(first.status.as_u16(), 202, "{}", first.text());
    let trial = first.json()["trial_id"].as_str().expect("id").to_string();
    let before = app.fingerprint().await;

    let pages: i64 = sqlx::query_scalar("PRAGMA page_count")
        .fetch_one(&db)
        .await
        .expect("page count");
    on_every_connection(&db, &format!("PRAGMA max_page_count = {pages}")).await;

    let a = upload(&app, &horse, 902).await;
    assert_unavailable(&a, "an upload on a full disk");
    let a = app
        .post_json(
            "/api/v1/horses",
            &json!({"name": "x".repeat(200_000), "breed": "Quarter Horse", "mass_kg": 500}),
        )
        .await;
    // A 200 kB name is refused for its length before any write, or by the full disk.
    assert!(
        a.status.as_u16() == 503 || a.status.as_u16() == 422,
        "{}",
        a.text()
    );
    if a.status.as_u16() == 503 {
        assert_unavailable(&a, "a horse on a full disk");
    }
    // A job that needs space goes back to the queue, with the reason.
    let ran = horseback::jobs::run_one(&db, &app.state.queue)
        .await
        .expect("the worker survives a full disk");
    assert!(ran, "the accepted trial's job ran");
    let t = app.get(&format!("/api/v1/trials/{trial}")).await;
    assert_eq!(
        t.status.as_u16(),
        200,
        "a read on a full disk: {}",
        t.text()
    );
    assert_ne!(t.json()["status"], "failed", "{}", t.text());
    assert_eq!(
        app.get(&format!("/api/v1/horses/{horse}"))
            .await
            .status
            .as_u16(),
        200
    );
    assert_eq!(app.get("/api/v1/horses").await.status.as_u16(), 200);
    let after = app.fingerprint().await;
    assert_eq!(
        before
            .iter()
            .filter(|(k, _)| !k.starts_with("jobs") && !k.starts_with("trials"))
            .collect::<Vec<_>>(),
        after
            .iter()
            .filter(|(k, _)| !k.starts_with("jobs") && !k.starts_with("trials"))
            .collect::<Vec<_>>(),
        "a refused write stored something"
    );

    // Space again: the accepted trial is processed; an upload is accepted.
    on_every_connection(&db, "PRAGMA max_page_count = 1073741823").await;
    app.run_jobs().await;
    let t = app.get(&format!("/api/v1/trials/{trial}")).await.json();
    assert_eq!(t["status"], "done", "{t}");
    let a = upload(&app, &horse, 902).await;
    assert_eq!(a.status.as_u16(), 202, "{}", a.text());
}

#[tokio::test]
async fn a_read_only_database_refuses_writes_with_503_and_keeps_reads() {
    let app = TestApp::with_queue(quick_retries()).await;
    let db = app.state.db.clone();
    let horse = app.horse("Read-only", "Quarter Horse", 500.0).await;
    let first = upload(&app, &horse, 903).await;
    assert_eq!(first.status.as_u16(), 202, "{}", first.text());
    let trial = first.json()["trial_id"].as_str().expect("id").to_string();
    app.run_jobs().await;
    let before = app.fingerprint().await;

    on_every_connection(&db, "PRAGMA query_only = ON").await;
    assert_unavailable(&upload(&app, &horse, 904).await, "an upload");
    assert_unavailable(
        &app.post_json(
            "/api/v1/horses",
            &json!({"name": "New", "breed": "Arabian", "mass_kg": 450}),
        )
        .await,
        "a new horse",
    );
    assert_unavailable(
        &app.patch_json(&format!("/api/v1/horses/{horse}"), &json!({"mass_kg": 510}))
            .await,
        "a horse change",
    );
    assert_unavailable(
        &app.body(
            Method::POST,
            &format!("/api/v1/trials/{trial}/reprocess"),
            "",
            Vec::new(),
        )
        .await,
        "a reprocess",
    );
    for path in [
        format!("/api/v1/horses/{horse}"),
        format!("/api/v1/trials/{trial}"),
        format!("/api/v1/trials/{trial}/series?format=csv"),
        format!("/api/v1/trials/{trial}/raw"),
        "/api/v1/horses".to_string(),
        "/healthz".to_string(),
    ] {
        let a = app.get(&path).await;
        assert_eq!(
            a.status.as_u16(),
            200,
            "GET {path} on a read-only database: {}",
            a.text()
        );
    }
    assert_eq!(
        before,
        app.fingerprint().await,
        "a refused write stored something"
    );

    on_every_connection(&db, "PRAGMA query_only = OFF").await;
    let a = upload(&app, &horse, 904).await;
    assert_eq!(a.status.as_u16(), 202, "writable again: {}", a.text());
}
