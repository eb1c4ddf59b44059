//! Writes on both backends: a NULL float then a number through one statement, a writer
//! given up while it waits for the lock, the commit level after a derived write, SQLite's
//! write-ahead log copied in the background, and PostgreSQL's lz4 compression.

use std::time::Duration;

use horseback::db;

use crate::api_helpers::TestApp;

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

/// A writer given up while it waits for the write lock (its client gone, a request timeout)
/// leaves no transaction open behind it: the writers after it go on. On PostgreSQL the
/// server granted the lock to the abandoned session, whose connection went back to the pool
/// idle in that transaction, and every later writer waited for ever (found by
/// scripts/soak.sh on PostgreSQL).
#[tokio::test]
async fn a_writer_given_up_while_it_waits_for_the_lock_leaves_no_transaction_open() {
    let dir = tempfile::tempdir().expect("temp dir");
    let url = crate::api_helpers::test_database_url(&dir).await;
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
    db::trials::set_excluded(&pool, &trials[0].parse().expect("a trial id"), true)
        .await
        .expect("exclude");
    assert_eq!(level().await, durable, "trials::set_excluded");
    derived().await;
    db::trials::delete(&pool, &trials[1].parse().expect("a trial id"))
        .await
        .expect("delete trial");
    assert_eq!(level().await, durable, "trials::delete");
    derived().await;
    assert!(
        db::horses::delete(&pool, &horse.parse().expect("a horse id"))
            .await
            .expect("delete horse")
    );
    assert_eq!(level().await, durable, "horses::delete");
}

/// A server's pool copies SQLite's write-ahead log into the database file by itself, beside
/// the writers (`db::Checkpoints::InBackground`), instead of inside the commit that takes
/// the log past 1,000 pages. Seen from the file's size: 400 KB written in a few commits
/// reach the file within a few checkpoint periods in the background, and stay in the log
/// with SQLite's default (fewer than 1,000 pages).
#[tokio::test]
async fn a_servers_pool_copies_its_write_ahead_log_into_the_file_beside_the_writers() {
    if crate::api_helpers::sqlite_only("the write-ahead log's checkpoints") {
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
