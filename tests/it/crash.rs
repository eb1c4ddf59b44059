//! A full disk and a read-only database: writes answer 503 problem+json with
//! `Retry-After`, reads keep working, and nothing accepted is lost (a job that hits the
//! full disk goes back to the queue and finishes once there is space).
//!
//! The disk is "full" through `PRAGMA max_page_count` (SQLite answers `SQLITE_FULL` when a
//! write needs a page past it) and read-only through `PRAGMA query_only` (`SQLITE_READONLY`),
//! both set on every connection of the service's pool. A disk that fails to write
//! (`SQLITE_IOERR`) is a real server whose file size limit makes the write fail with
//! `EFBIG`; a database that cannot be opened (`SQLITE_CANTOPEN`) is a pool whose file's
//! directory is gone (an unmounted volume).

use std::time::Duration;

use axum::http::Method;
use horseback::db::Pool;
use horseback::jobs::QueueConfig;
use serde_json::json;

use super::api_helpers::{synth_csv, Answer, TestApp};

/// Run `sql` on every connection the pool can hold (all acquired at once, so each is a
/// different one), as a pool-wide per-connection setting.
async fn on_every_connection(pool: &Pool, sql: &str) {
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
    if super::api_helpers::sqlite_only("a full disk or read-only file (SQLite pragmas)") {
        return;
    }
    let app = TestApp::new().queue(|q| *q = quick_retries()).await;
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
    // The same database through a pool whose every connection, also one opened later (the
    // pool replaces a connection that a failed write left in a broken transaction), may not
    // grow the file: a full disk.
    let file = format!("sqlite://{}", app.dir.path().join("test.db").display());
    let max_pages = std::sync::Arc::new(std::sync::atomic::AtomicI64::new(pages));
    let limit = max_pages.clone();
    let db = sqlx::any::AnyPoolOptions::new()
        .max_connections(4)
        .after_connect(move |conn, _| {
            let pages = limit.load(std::sync::atomic::Ordering::SeqCst);
            Box::pin(async move {
                let sql = format!("PRAGMA foreign_keys = ON; PRAGMA busy_timeout = 5000; PRAGMA max_page_count = {pages};");
                sqlx::Executor::execute(&mut *conn, sql.as_str()).await?;
                Ok(())
            })
        })
        .connect(&file)
        .await
        .expect("the full disk's pool");
    let state = horseback::app::AppState::with_auth(
        db.clone(),
        app.state.queue.clone(),
        horseback::app::ApiConfig::default(),
        horseback::auth::AuthConfig::default(),
    );
    let app = TestApp {
        router: horseback::router::app(state.clone()),
        state,
        dir: app.dir,
        admin_token: app.admin_token,
    };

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
    max_pages.store(1_073_741_823, std::sync::atomic::Ordering::SeqCst);
    on_every_connection(&db, "PRAGMA max_page_count = 1073741823").await;
    app.run_jobs().await;
    let t = app.get(&format!("/api/v1/trials/{trial}")).await.json();
    assert_eq!(t["status"], "done", "{t}");
    let a = upload(&app, &horse, 902).await;
    assert_eq!(a.status.as_u16(), 202, "{}", a.text());
}

#[tokio::test]
async fn a_read_only_database_refuses_writes_with_503_and_keeps_reads() {
    if super::api_helpers::sqlite_only("a full disk or read-only file (SQLite pragmas)") {
        return;
    }
    let app = TestApp::new().queue(|q| *q = quick_retries()).await;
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

#[test]
fn a_disk_that_fails_to_write_answers_503_with_retry_after_and_keeps_reads() {
    use super::service_helpers::{create_token, Server};

    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("ioerr.db");
    // Made and migrated first, so that the limit can be set just past what it holds.
    create_token(&db, "viewer", "sizing");
    let size = |suffix: &str| {
        std::fs::metadata(dir.path().join(format!("ioerr.db{suffix}"))).map_or(0, |m| m.len())
    };
    let csv = synth_csv(905, "Quarter Horse", 500.0);
    // Room for a horse and a few trials (each stored raw, then with its result).
    let limit = size("") + size("-wal") + 4 * csv.len() as u64;
    let server = Server::start_with_file_limit(&db, 1, limit);
    let horse = server.create_horse("Failing disk", "Quarter Horse", 500.0);
    let path = format!("/api/v1/horses/{horse}/trials");
    let mut refused = None;
    for i in 0..40 {
        let body = format!("# upload {i}\n{csv}");
        let a = server.request("POST", &path, Some("text/csv"), body.as_bytes());
        match a.status {
            202 => continue,
            503 => {
                refused = Some(a);
                break;
            }
            s => panic!("upload {i}: {s} {}", a.text()),
        }
    }
    let a = refused.expect("40 uploads past the file size limit were all accepted");
    assert_eq!(a.header("retry-after"), Some("60"), "{:?}", a.headers);
    assert_eq!(
        a.header("content-type"),
        Some("application/problem+json"),
        "{}",
        a.text()
    );
    let p = a.json();
    assert_eq!(p["type"], "urn:horseback:problem:unavailable", "{p}");
    let detail = p["detail"].as_str().expect("detail");
    assert!(
        detail.contains("failed to read or write") && detail.contains("nothing was stored"),
        "not the disk-failure answer (SQLITE_IOERR): {p}"
    );
    for read in [format!("/api/v1/horses/{horse}"), "/healthz".to_string()] {
        let r = server.get(&read);
        assert_eq!(
            r.status,
            200,
            "GET {read} after the failed write: {}",
            r.text()
        );
    }
}

#[tokio::test]
async fn a_database_that_cannot_be_opened_answers_503_with_retry_after() {
    use horseback::app::{ApiConfig, AppState};
    use horseback::auth::AuthConfig;
    use horseback::jobs::Queue;

    let app = TestApp::new().await;
    if app.on_postgres() {
        eprintln!("SKIP: SQLite's CANTOPEN; on PostgreSQL see an_unreachable_database_server_answers_503_with_retry_after");
        return;
    }
    // The database's directory is gone (an unmounted volume): every new connection fails.
    let gone = app.dir.path().join("unmounted").join("horseback.db");
    sqlx::any::install_default_drivers();
    let pool = sqlx::any::AnyPoolOptions::new()
        .max_connections(1)
        .connect_lazy(&format!("sqlite://{}?mode=rwc", gone.display()))
        .expect("a lazy pool");
    let e = sqlx::query("SELECT 1")
        .execute(&pool)
        .await
        .expect_err("no directory");
    let code = e
        .as_database_error()
        .and_then(|d| d.code())
        .map(|c| c.to_string());
    assert_eq!(
        code.as_deref(),
        Some("14"),
        "SQLITE_CANTOPEN expected: {e:?}"
    );
    for auth in [
        AuthConfig::default(),
        AuthConfig {
            enabled: false,
            ..AuthConfig::default()
        },
    ] {
        let state = AppState::with_auth(
            pool.clone(),
            Queue::new(QueueConfig::default()),
            ApiConfig::default(),
            auth.clone(),
        );
        let broken = TestApp {
            router: horseback::router::app(state.clone()),
            state,
            dir: tempfile::tempdir().expect("temp dir"),
            admin_token: app.admin_token.clone(),
        };
        // With authentication on, the token's lookup meets the error; off, the handler's
        // read and write do.
        let what = if auth.enabled {
            "the token's lookup"
        } else {
            "a handler"
        };
        for a in [
            broken.get("/api/v1/horses").await,
            broken
                .post_json(
                    "/api/v1/horses",
                    &json!({"name": "New", "breed": "Arabian", "mass_kg": 450}),
                )
                .await,
        ] {
            assert_unavailable(&a, what);
            assert_eq!(a.header("retry-after"), Some("60"), "{what}");
            assert!(
                a.json()["detail"]
                    .as_str()
                    .unwrap_or("")
                    .contains("cannot be opened"),
                "{what}: {}",
                a.text()
            );
        }
    }
}

/// The CI-sized crash test (`scripts/crash_test.sh` runs 200 trials and 10 kills): 20
/// trials uploaded in two bursts, `kill -9` during each, a restart after each. Every
/// accepted upload ends `done` exactly once, with one job and one result, and the database
/// passes `PRAGMA integrity_check`.
#[test]
fn two_kill_9s_during_uploads_and_processing_lose_nothing_and_process_nothing_twice() {
    use super::service_helpers::Server;
    use std::collections::BTreeSet;

    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("crash.db");
    let mut server = Server::start(&db, 2);
    let horse = server.create_horse("Crash", "Quarter Horse", 500.0);
    let path = format!("/api/v1/horses/{horse}/trials");
    let mut accepted = BTreeSet::new();
    let mut reruns_possible = 0;
    for round in 0..2u64 {
        let files: Vec<String> = (0..10)
            .map(|i| synth_csv(1200 + round * 10 + i, "Quarter Horse", 500.0))
            .collect();
        let (first, rest) = files.split_at(6);
        // Six in a burst from two clients, then the kill while they are processed.
        std::thread::scope(|scope| {
            let handles: Vec<_> = first
                .chunks(3)
                .map(|chunk| {
                    let (server, path) = (&server, &path);
                    scope.spawn(move || {
                        chunk
                            .iter()
                            .map(|csv| {
                                let a =
                                    server.request("POST", path, Some("text/csv"), csv.as_bytes());
                                assert_eq!(a.status, 202, "{}", a.text());
                                a.json()["trial_id"].as_str().expect("id").to_string()
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for h in handles {
                accepted.extend(h.join().expect("uploader"));
            }
        });
        let pending =
            server.get(&format!("/api/v1/horses/{horse}")).json()["summary"]["trials"].clone();
        reruns_possible += pending["running"].as_i64().unwrap_or(0);
        server.kill9();
        server = Server::start(&db, 2);
        for csv in rest {
            let a = server.request("POST", &path, Some("text/csv"), csv.as_bytes());
            assert_eq!(a.status, 202, "{}", a.text());
            accepted.insert(a.json()["trial_id"].as_str().expect("id").to_string());
        }
    }
    let items = server.wait_trials_finished(&path, Duration::from_secs(120));
    let listed: BTreeSet<String> = items
        .iter()
        .map(|t| t["id"].as_str().expect("id").to_string())
        .collect();
    assert_eq!(
        listed, accepted,
        "an accepted trial was lost, or an unknown one appeared"
    );
    assert!(items.iter().all(|t| t["status"] == "done"), "{items:?}");
    assert!(server.terminate().success());
    eprintln!("2 kills, 20 trials, {reruns_possible} running at the kills");

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let pool = horseback::db::connect(&format!("sqlite://{}", db.display()), 1).await.expect("open");
        let one = |sql: &'static str| {
            let pool = pool.clone();
            async move { sqlx::query_scalar::<_, i64>(sql).fetch_one(&pool).await.expect(sql) }
        };
        assert_eq!(one("SELECT count(*) FROM trials").await, 20);
        assert_eq!(
            one("SELECT count(*) FROM (SELECT trial_id FROM jobs WHERE kind = 'process_trial' GROUP BY trial_id HAVING count(*) = 1)").await,
            20,
            "one processing job per trial"
        );
        assert_eq!(one("SELECT count(*) FROM jobs WHERE kind = 'process_trial' AND status != 'done'").await, 0);
        assert_eq!(one("SELECT count(*) FROM trial_results").await, 20);
        let verdict: String = sqlx::query_scalar("PRAGMA integrity_check").fetch_one(&pool).await.expect("integrity");
        assert_eq!(verdict, "ok");
    });
}
