//! What the two database backends must agree on beyond the API suite (which runs on both):
//! the NULL-float workaround, an unreachable server, job leases, the demo loaded once by
//! several nodes, and an HTTP-only node.

use std::time::Duration;

use horseback::db::{self, jobs::Release};
use horseback::jobs::{Queue, QueueConfig, WorkerPool};
use serde_json::json;

use super::api_helpers::{synth_csv, TestApp};

/// `db::real`: a NULL `f64` and then a number through the same (cached, prepared)
/// statement. With sqlx's own `Option<f64>` the second call fails on PostgreSQL ("incorrect
/// binary data format"); this fails if an upgrade of sqlx changes what `db::real` relies on.
#[tokio::test]
async fn a_null_number_then_a_number_bind_through_one_statement() {
    let app = TestApp::new().await;
    let horse = app.horse("Nulls", "Arabian", 420.0).await;
    for height in [None, Some(1.52), None, Some(1.6)] {
        sqlx::query("UPDATE horses SET height_m = $1 WHERE id = $2")
            .bind(db::real(height))
            .bind(&horse)
            .execute(&app.state.db)
            .await
            .unwrap_or_else(|e| panic!("height {height:?}: {e}"));
        let stored: Option<f64> = sqlx::query_scalar("SELECT height_m FROM horses WHERE id = $1")
            .bind(&horse)
            .fetch_one(&app.state.db)
            .await
            .expect("read back");
        assert_eq!(stored, height);
    }
}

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

/// A running job whose worker renews its lease is left alone by any node's sweep; one whose
/// lease ran out goes back to the queue (and its trial with it), attempts kept.
#[tokio::test]
async fn only_jobs_whose_lease_ran_out_go_back_to_the_queue() {
    let app = TestApp::new().await;
    let horse = app.horse("Lease", "Quarter Horse", 500.0).await;
    for seed in [1, 2] {
        let a = app
            .send(
                axum::http::Request::post(format!("/api/v1/horses/{horse}/trials"))
                    .header("content-type", "text/csv")
                    .body(axum::body::Body::from(synth_csv(
                        seed,
                        "Quarter Horse",
                        500.0,
                    )))
                    .expect("request"),
            )
            .await;
        assert_eq!(a.status.as_u16(), 202, "{}", a.text());
    }
    let alive = db::jobs::claim(&app.state.db, "alive node")
        .await
        .expect("claim")
        .expect("a job");
    let dead = db::jobs::claim(&app.state.db, "dead node")
        .await
        .expect("claim")
        .expect("a job");
    // The dead node last reported a minute ago; the live one just now.
    sqlx::query("UPDATE jobs SET heartbeat_at = $1 WHERE id = $2")
        .bind(db::timestamp(
            time::OffsetDateTime::now_utc() - time::Duration::minutes(1),
        ))
        .bind(&dead.id)
        .execute(&app.state.db)
        .await
        .expect("age the dead node's lease");
    assert!(db::jobs::heartbeat(&app.state.db, &alive.id, "alive node")
        .await
        .expect("renew"));
    assert!(
        !db::jobs::heartbeat(&app.state.db, &alive.id, "dead node")
            .await
            .expect("renew"),
        "a node cannot renew another's job"
    );
    let (requeued, failed) = horseback::jobs::recover(&app.state.db, Duration::from_secs(30))
        .await
        .expect("sweep");
    assert_eq!((requeued, failed), (1, 0));
    let job = |id: String| {
        let app = &app;
        async move { app.get(&format!("/api/v1/jobs/{id}")).await.json() }
    };
    assert_eq!(job(alive.id.clone()).await["status"], "running");
    let d = job(dead.id.clone()).await;
    assert_eq!(d["status"], "queued", "{d}");
    assert_eq!(d["attempts"], 1, "attempts are kept: {d}");
    let trial = dead.trial_id.clone().expect("a trial job");
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "queued"
    );
    // The dead node's late result is not stored: the job is not its any more.
    assert!(!db::jobs::finish(&app.state.db, &dead, "dead node")
        .await
        .expect("finish"));
    // Its own instance's release takes only its own.
    let (requeued, _) = db::jobs::release_running(&app.state.db, Release::Instance("alive node"))
        .await
        .expect("release");
    assert_eq!(requeued, 1);
}

/// Several nodes starting at once on one empty database: exactly one loads the demo set.
#[tokio::test]
async fn nodes_starting_together_on_an_empty_database_load_the_demo_once() {
    let app = TestApp::new().await;
    let (a, b, c) = tokio::join!(
        horseback::server::load_demo(&app.state),
        horseback::server::load_demo(&app.state),
        horseback::server::load_demo(&app.state),
    );
    let loaded: Vec<usize> = [a, b, c].into_iter().map(|r| r.expect("load")).collect();
    assert_eq!(loaded.iter().filter(|n| **n > 0).count(), 1, "{loaded:?}");
    assert_eq!(
        app.count("horses").await as usize,
        loaded.iter().sum::<usize>()
    );
}

/// `--workers 0`: the node is ready (it serves HTTP) and runs no job.
#[tokio::test]
async fn a_node_without_workers_is_ready_and_leaves_the_jobs_to_others() {
    let app = TestApp::new().await;
    let pool = WorkerPool::start(app.state.db.clone(), app.state.queue.clone(), 0);
    let horse = app.horse("Http only", "Arabian", 420.0).await;
    let a = app
        .send(
            axum::http::Request::post(format!("/api/v1/horses/{horse}/trials"))
                .header("content-type", "text/csv")
                .body(axum::body::Body::from(synth_csv(7, "Arabian", 420.0)))
                .expect("request"),
        )
        .await;
    assert_eq!(a.status.as_u16(), 202, "{}", a.text());
    let r = app.get("/readyz").await;
    assert_eq!(r.status.as_u16(), 200, "{}", r.text());
    tokio::time::sleep(Duration::from_millis(300)).await;
    let trial = a.json()["trial_id"].as_str().expect("id").to_string();
    assert_eq!(
        app.get(&format!("/api/v1/trials/{trial}")).await.json()["status"],
        "queued"
    );
    pool.shutdown(Duration::from_secs(1)).await;
}

/// `horseback backup` and `restore` copy a SQLite file; on a PostgreSQL URL they say to use
/// pg_dump and pg_restore, and touch nothing.
#[test]
fn backup_and_restore_of_a_postgres_registry_point_to_pg_dump() {
    let dir = tempfile::tempdir().expect("temp dir");
    let dest = dir.path().join("copy.db");
    for args in [
        vec!["backup".to_string(), dest.display().to_string()],
        vec!["restore".to_string(), dest.display().to_string()],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_horseback"))
            .args(&args)
            .args([
                "--database-url",
                "postgres://horseback:secret@127.0.0.1:1/horseback",
            ])
            .output()
            .expect("run horseback");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("pg_dump") && err.contains("PostgreSQL"),
            "{err}"
        );
        assert!(!err.contains("secret"), "the password is not echoed: {err}");
        assert!(!dest.exists());
    }
}

/// A writer given up while it waits for the write lock (its client gone, a request timeout)
/// leaves no transaction open behind it: the writers after it go on. On PostgreSQL the
/// server granted the lock to the abandoned session, whose connection went back to the pool
/// idle in that transaction, and every later writer waited for ever (found by
/// scripts/soak.sh on PostgreSQL).
#[tokio::test]
async fn a_writer_given_up_while_it_waits_for_the_lock_leaves_no_transaction_open() {
    let dir = tempfile::tempdir().expect("temp dir");
    let url = super::api_helpers::test_database_url(&dir).await;
    let pool = db::connect(&url, 4).await.expect("connect");
    db::migrate(&pool).await.expect("migrate");
    for round in 0..3 {
        let holder = db::begin_write(&pool).await.expect("the first writer");
        let gave_up =
            tokio::time::timeout(Duration::from_millis(100), db::begin_write(&pool)).await;
        assert!(
            gave_up.is_err(),
            "round {round}: the second writer did not wait for the first"
        );
        holder.commit().await.expect("commit");
        tokio::time::sleep(Duration::from_millis(100)).await;
        // Writers on every connection of the pool get the lock, each within seconds.
        for k in 0..4 {
            let tx = tokio::time::timeout(Duration::from_secs(5), db::begin_write(&pool))
                .await
                .unwrap_or_else(|_| {
                    panic!("round {round}, writer {k}: waiting for a lock that nobody should hold")
                })
                .expect("begin");
            tx.commit().await.expect("commit");
        }
    }
}

/// PostgreSQL: a claim takes no write lock, so a recompute that a storing transaction found
/// waiting (and so queued none) must not start before that store commits, or it would read
/// a population without the stored result (`db::jobs::enqueue_recompute_in` locks its row).
#[tokio::test]
async fn a_waiting_recompute_that_a_store_counts_on_is_not_claimed_before_the_store_commits() {
    let dir = tempfile::tempdir().expect("temp dir");
    let url = super::api_helpers::test_database_url(&dir).await;
    let pool = db::connect(&url, 4).await.expect("connect");
    db::migrate(&pool).await.expect("migrate");
    if db::Backend::of(&pool) != db::Backend::Postgres {
        eprintln!(
            "skipped: PostgreSQL only (on SQLite the write lock orders any claim after the store)"
        );
        return;
    }
    let arab = ["arab".to_string()];
    assert_eq!(
        db::jobs::enqueue_recompute(&pool, &arab)
            .await
            .expect("queue"),
        1
    );
    let mut store = db::begin_write(&pool).await.expect("a store's transaction");
    let queued = db::jobs::enqueue_recompute_in(&mut store, &arab, &db::now())
        .await
        .expect("queue in");
    assert_eq!(
        queued, 0,
        "the waiting recompute is found, and none is added"
    );
    // Another node's claim passes it over while the store is open, without waiting...
    let claimed =
        tokio::time::timeout(Duration::from_secs(5), db::jobs::claim(&pool, "other-node"))
            .await
            .expect("the claim does not wait for the store")
            .expect("claim");
    assert_eq!(
        claimed, None,
        "the recompute started before the result it must cover was visible"
    );
    store.commit().await.expect("commit");
    // ...and takes it once the store is committed.
    let claimed = db::jobs::claim(&pool, "other-node")
        .await
        .expect("claim")
        .expect("the recompute");
    assert_eq!(claimed.subject.as_deref(), Some("arab"));
}

/// A running recompute reads the waiting recomputes, then the population, and at its end
/// marks the ones it read done (`finish_covered`). A store that commits between that read of
/// the population and that mark, and counts on one of them, is in no recompute, so that one
/// must stay queued and run; one that no store touched is covered. Both backends.
#[tokio::test]
async fn a_waiting_recompute_that_a_store_counts_on_after_a_recompute_read_it_stays_queued() {
    let dir = tempfile::tempdir().expect("temp dir");
    let url = super::api_helpers::test_database_url(&dir).await;
    let pool = db::connect(&url, 4).await.expect("connect");
    db::migrate(&pool).await.expect("migrate");
    let arab = ["arab".to_string()];
    let queued = db::jobs::enqueue_recompute(&pool, &["arab".to_string(), "haflinger".to_string()])
        .await
        .expect("queue");
    assert_eq!(queued, 2);
    // The running recompute's read of what waits (its read of the population follows).
    let read = db::jobs::queued_recomputes(&pool)
        .await
        .expect("read the waiting");
    assert_eq!(read.len(), 2);
    // A store after that read counts on the arab recompute instead of queueing its own.
    let mut store = db::begin_write(&pool).await.expect("a store's transaction");
    let added = db::jobs::enqueue_recompute_in(&mut store, &arab, &db::now())
        .await
        .expect("queue in");
    assert_eq!(
        added, 0,
        "the waiting recompute is found, and none is added"
    );
    store.commit().await.expect("commit");
    // The recompute ends: the untouched haflinger job is covered, the arab one is not.
    let marked = db::jobs::finish_covered(&pool, &read, "node-a")
        .await
        .expect("finish covered");
    assert_eq!(
        marked, 1,
        "only the recompute no store touched after the read is covered"
    );
    let left = db::jobs::queued_recomputes(&pool)
        .await
        .expect("read again");
    assert_eq!(left.len(), 1, "the arab recompute still waits: {left:?}");
    assert_eq!(left[0].subject.as_deref(), Some("arab"));
    // A recompute that reads it now covers it (nothing touched it since).
    assert_eq!(
        db::jobs::finish_covered(&pool, &left, "node-a")
            .await
            .expect("finish"),
        1
    );
    assert!(db::jobs::queued_recomputes(&pool)
        .await
        .expect("read")
        .is_empty());
}

/// The level a connection of `pool` commits at: SQLite's `synchronous` (2 FULL, 1 NORMAL)
/// or PostgreSQL's `synchronous_commit` ("on", "off").
async fn commit_level(conn: &mut sqlx::AnyConnection, on_postgres: bool) -> String {
    use sqlx::Row;
    if on_postgres {
        let row = sqlx::query("SHOW synchronous_commit")
            .fetch_one(conn)
            .await
            .expect("SHOW");
        row.try_get::<String, _>(0).expect("text")
    } else {
        let row = sqlx::query("PRAGMA synchronous")
            .fetch_one(conn)
            .await
            .expect("PRAGMA");
        row.try_get::<i64, _>(0).expect("integer").to_string()
    }
}

/// A derived write (a job claimed or ended, a result stored) commits without waiting for the
/// disk, and nothing after it inherits that: the connection's next write of data a user gave
/// commits durably (docs/database.md, "Durability"). On SQLite the level belongs to the
/// connection, so each function that stores such data is run on a pool of one connection
/// right after a derived write, and must leave the connection at FULL: a function that
/// wrote outside `begin_write` would leave it at NORMAL. On PostgreSQL the level is the
/// transaction's alone.
#[tokio::test]
async fn a_derived_write_commits_lazily_and_the_next_write_of_user_data_durably() {
    use horseback::requests::riders::{RiderChanges, RiderFields};
    let app = TestApp::new().await;
    let pg = app.on_postgres();
    let horse = app.horse("Durable", "Haflinger", 450.0).await;
    let mut trials = Vec::new();
    for seed in 0..2 {
        trials.push(
            app.upload_generated(
                &horse,
                &horseback::synth::SynthParams::new(seed, "Haflinger", 450.0),
            )
            .await,
        );
    }
    let pool = db::connect(&app.database_url(), 1)
        .await
        .expect("a pool of one connection");
    let (lazy, durable) = if pg { ("off", "on") } else { ("1", "2") };
    if pg {
        // The test server runs with synchronous_commit off (scripts/pg_test_server.sh); this
        // session is durable, as a production server is by default.
        let mut conn = pool.acquire().await.expect("acquire");
        sqlx::query("SET synchronous_commit = on")
            .execute(&mut *conn)
            .await
            .expect("SET");
    }

    // Inside a derived transaction, and after it.
    let mut tx = db::begin_write_derived(&pool).await.expect("begin derived");
    assert_eq!(
        commit_level(&mut tx, pg).await,
        lazy,
        "inside a derived transaction"
    );
    tx.commit().await.expect("commit");
    let mut tx = db::begin_write(&pool).await.expect("begin");
    assert_eq!(
        commit_level(&mut tx, pg).await,
        durable,
        "inside a durable transaction after a derived one"
    );
    tx.commit().await.expect("commit");

    // Each store of user data, right after a derived write on the same connection.
    let derived = || async {
        db::begin_write_derived(&pool)
            .await
            .expect("begin derived")
            .commit()
            .await
            .expect("commit");
    };
    let level = || async { commit_level(&mut pool.acquire().await.expect("acquire"), pg).await };
    let fields = RiderFields {
        name: Some("Ada".into()),
        mass_kg: 60.0,
        height_m: None,
        needs: Default::default(),
    };
    derived().await;
    let rider = db::riders::insert(&pool, &fields).await.expect("rider");
    assert_eq!(level().await, durable, "riders::insert");
    derived().await;
    db::riders::update(
        &pool,
        &rider.id,
        &RiderChanges {
            mass_kg: Some(61.0),
            ..Default::default()
        },
    )
    .await
    .expect("update");
    assert_eq!(level().await, durable, "riders::update");
    derived().await;
    db::saved_matches::insert(&pool, &rider.id, "{}", "{}", "test")
        .await
        .expect("saved match");
    assert_eq!(level().await, durable, "saved_matches::insert");
    derived().await;
    db::tokens::insert(&pool, "durable", "editor", "hash-of-a-token")
        .await
        .expect("token");
    assert_eq!(level().await, durable, "tokens::insert");
    derived().await;
    db::tokens::delete_session(&pool, "no such session")
        .await
        .expect("sign out");
    assert_eq!(level().await, durable, "tokens::delete_session");
    derived().await;
    db::trials::set_excluded(&pool, &trials[0], true)
        .await
        .expect("exclude");
    assert_eq!(level().await, durable, "trials::set_excluded");
    derived().await;
    db::trials::delete(&pool, &trials[1])
        .await
        .expect("delete trial");
    assert_eq!(level().await, durable, "trials::delete");
    derived().await;
    assert!(db::horses::delete(&pool, &horse)
        .await
        .expect("delete horse"));
    assert_eq!(level().await, durable, "horses::delete");
}

/// A server's pool copies SQLite's write-ahead log into the database file by itself, beside
/// the writers (`db::Checkpoints::InBackground`), instead of inside the commit that takes
/// the log past 1,000 pages. Seen from the file's size: 400 KB written in a few commits
/// reach the file within a few checkpoint periods in the background, and stay in the log
/// with SQLite's default (fewer than 1,000 pages).
#[tokio::test]
async fn a_servers_pool_copies_its_write_ahead_log_into_the_file_beside_the_writers() {
    if super::api_helpers::sqlite_only("the write-ahead log's checkpoints") {
        return;
    }
    for (checkpoints, copied) in [
        (db::Checkpoints::OnCommit, false),
        (db::Checkpoints::InBackground, true),
    ] {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("checkpoints.db");
        let pool = db::connect_with(&format!("sqlite://{}", file.display()), 4, checkpoints)
            .await
            .expect("connect");
        // And no commit checkpoints within itself where the pool's task does it.
        let autocheckpoint: i64 = sqlx::query_scalar("PRAGMA wal_autocheckpoint")
            .fetch_one(&pool)
            .await
            .expect("wal_autocheckpoint");
        assert_eq!(
            autocheckpoint,
            if copied { 0 } else { 1000 },
            "{checkpoints:?}: the commits' checkpoint threshold"
        );
        sqlx::query("CREATE TABLE blobs (b BLOB NOT NULL)")
            .execute(&pool)
            .await
            .expect("create");
        for _ in 0..4 {
            let mut tx = db::begin_write(&pool).await.expect("begin");
            sqlx::query("INSERT INTO blobs (b) VALUES (randomblob(100000))")
                .execute(&mut *tx)
                .await
                .expect("insert");
            tx.commit().await.expect("commit");
        }
        tokio::time::sleep(db::CHECKPOINT_EVERY * 6).await;
        let size = std::fs::metadata(&file).expect("the database file").len();
        assert_eq!(
            size >= 400_000,
            copied,
            "{checkpoints:?}: the database file holds {size} bytes"
        );
        pool.close().await;
    }
}

/// A breed's recompute writes its predictions many rows per statement
/// (`db::predictions::replace_for`): 451 horses of one breed, more than one statement's rows
/// in each of its transactions, get one prediction each, on both backends, the first time
/// (inserts) and again (the rows replaced), with a horse deleted in between left out.
#[tokio::test]
async fn a_recompute_over_hundreds_of_horses_gives_each_one_prediction() {
    let app = TestApp::new().await;
    // One measured horse gives the breed a template for the others' predictions.
    let measured = app.horse("Measured", "Thoroughbred", 500.0).await;
    app.upload_generated(
        &measured,
        &horseback::synth::SynthParams::new(1, "Thoroughbred", 500.0),
    )
    .await;
    app.run_jobs().await;
    app.many_horses(450, |_| "Thoroughbred").await;
    let key = horseback::model::reference::breed_key("Thoroughbred");
    let per_horse = "SELECT count(*) FROM horses h WHERE (SELECT count(*) FROM predictions p WHERE p.horse_id = h.id) = 1";
    for round in 0..2 {
        if round == 1 {
            let gone: String = sqlx::query_scalar("SELECT id FROM horses WHERE name = 'Horse 000'")
                .fetch_one(&app.state.db)
                .await
                .expect("a horse");
            assert!(db::horses::delete(&app.state.db, &gone)
                .await
                .expect("delete"));
        }
        db::jobs::enqueue_recompute(&app.state.db, std::slice::from_ref(&key))
            .await
            .expect("enqueue");
        horseback::jobs::run_until_idle(&app.state.db, &app.state.queue)
            .await
            .expect("run the recompute");
        let horses = 451 - round;
        let with_one: i64 = sqlx::query_scalar(per_horse)
            .fetch_one(&app.state.db)
            .await
            .expect("count");
        assert_eq!(
            with_one, horses,
            "round {round}: horses with exactly one prediction"
        );
        assert_eq!(
            app.count("predictions").await,
            horses,
            "round {round}: no prediction without its horse"
        );
    }
}

/// On PostgreSQL the large values are compressed with lz4 (migration
/// `20261222090001_lz4_toast.sql`): pglz took 7 times the CPU for the same bytes.
#[tokio::test]
async fn postgres_compresses_an_uploads_bytes_and_series_with_lz4() {
    let app = TestApp::new().await;
    if !app.on_postgres() {
        eprintln!("SKIP: PostgreSQL's compression of large values (HORSEBACK_TEST_POSTGRES_URL is not set)");
        return;
    }
    let horse = app.horse("Packed", "Thoroughbred", 500.0).await;
    let trial = app
        .upload_generated(
            &horse,
            &horseback::synth::SynthParams::new(3, "Thoroughbred", 500.0),
        )
        .await;
    app.run_jobs().await;
    let methods: (Option<String>, Option<String>) = sqlx::query_as(
        "SELECT pg_column_compression(u.raw), pg_column_compression(r.series) \
         FROM trial_uploads u JOIN trial_results r ON r.trial_id = u.trial_id WHERE u.trial_id = $1",
    )
    .bind(&trial)
    .fetch_one(&app.state.db)
    .await
    .expect("the stored trial");
    assert_eq!(
        methods,
        (Some("lz4".into()), Some("lz4".into())),
        "raw bytes and series"
    );
}
